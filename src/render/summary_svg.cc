// RenderSummarySvg (kinesphere/summary_svg.h).
//
// The page is laid out top to bottom: header (title, facts, legend), the
// volume plot (markers and their numbers placed clear of the curve), the
// figures heading, then a grid of cells, one per drawn key-frame, each with
// a front and a side view. Every text goes through Page::Text, which records
// its box; the layout keeps the boxes apart by construction (rows, cells
// sized to their texts) or by search (the numbers on the curve).
//
// RenderSummarySvg lays the sections out first (LayOut*: the header, the
// plot's ranges, the figure grid, the figures' heading), since the page's
// height and the plot's place depend on all of them, then writes them in
// order (Write*). The stick figures' views, and RenderFigureSvg that draws
// one alone, are in render/figure_svg.cc.
#include "kinesphere/summary_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "kinesphere/volume.h"
#include "render/figure_svg.h"
#include "render/svg_text.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

using internal::NiceStep;
using internal::TickLabel;

using internal::EscapeXml;
using internal::FitText;
using internal::kSvgAscent;
using internal::kSvgDescent;
using internal::kSvgFontFamily;
using internal::SanitizeText;
using internal::TextWidth;
using internal::WrapText;

using internal::DrawViews;
using internal::InTimeOrder;
using internal::KindColour;
using internal::kViewGap;
using internal::LowestPoint;
using internal::NeighbourTree;
using internal::PrepareStickFigure;
using internal::StickFigure;
using internal::SvgNum;
using internal::ViewFrame;

constexpr double kWidth = 1200;
constexpr double kMarginLeft = 80;
constexpr double kMarginRight = 30;
constexpr double kUsableWidth = kWidth - kMarginLeft - kMarginRight;
constexpr double kPlotHeight = 340;
// Room above the highest and below the lowest point of the curve for a
// marker and two rows of numbers.
constexpr double kPlotPad = 44;
constexpr double kMarkerHalf = 6;     // half the width of a triangle
constexpr double kMarkerHeight = 10;  // its height
constexpr double kLabelPx = 11;       // numbers on the curve
constexpr double kFigurePx = 150;     // the tallest figure's height
constexpr double kCellPad = 8;
constexpr double kCellGap = 8;
constexpr double kLinePx = 15;  // line pitch of the cell labels
constexpr const char* kOtherColour = "#999";
constexpr const char* kNoteColour = "#a04000";

struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool Hits(const Box& o) const {
    return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
};

enum class Anchor { kStart, kMiddle, kEnd };

// The document being written, and the boxes of the texts placed so far.
class Page {
 public:
  std::ostringstream out;

  // The box `text` (sanitized) would take with its baseline at y.
  static Box TextBox(double x, double y, const std::string& text, double px,
                     Anchor a) {
    const double w = TextWidth(text, px);
    const double x0 = a == Anchor::kStart    ? x
                      : a == Anchor::kMiddle ? x - w / 2
                                             : x - w;
    return {x0, y - kSvgAscent * px, x0 + w, y + kSvgDescent * px};
  }

  // Writes `text` (sanitized, not escaped) as one <text> element; `attrs`
  // are further attributes (fill, class, weight).
  void Text(double x, double y, const std::string& text, double px, Anchor a,
            const std::string& attrs = "") {
    out << "<text x=\"" << SvgNum(x) << "\" y=\"" << SvgNum(y) << "\"";
    if (px != 12) out << " font-size=\"" << px << "\"";
    if (a == Anchor::kMiddle) out << " text-anchor=\"middle\"";
    if (a == Anchor::kEnd) out << " text-anchor=\"end\"";
    if (!attrs.empty()) out << " " << attrs;
    out << ">" << EscapeXml(text) << "</text>\n";
    boxes_.push_back(TextBox(x, y, text, px, a));
  }

  bool Free(const Box& b) const {
    for (const Box& o : boxes_) {
      if (o.Hits(b)) return false;
    }
    return true;
  }

 private:
  std::vector<Box> boxes_;
};

// Triangle pointing up (max) or down (min) with its base on y = base; a
// diamond below y = base for a slope.
std::string Triangle(double x, double base, ExtremumKind k) {
  if (k == ExtremumKind::kSlope)
    return SvgNum(x) + "," + SvgNum(base) + " " + SvgNum(x + kMarkerHalf) +
           "," + SvgNum(base + kMarkerHeight / 2) + " " + SvgNum(x) + "," +
           SvgNum(base + kMarkerHeight) + " " + SvgNum(x - kMarkerHalf) + "," +
           SvgNum(base + kMarkerHeight / 2);
  const double d = k == ExtremumKind::kMax ? -1 : 1;  // apex direction
  return SvgNum(x - kMarkerHalf) + "," + SvgNum(base) + " " +
         SvgNum(x + kMarkerHalf) + "," + SvgNum(base) + " " + SvgNum(x) + "," +
         SvgNum(base + d * kMarkerHeight);
}

// The picture's key-frames in time order, and which of them are drawn.
struct Chosen {
  std::vector<SummaryKeyframe> all;  // time order
  std::vector<int> drawn;            // indices into `all`, time order
};

Chosen Choose(const SummaryPicture& p) {
  Chosen c;
  c.all = InTimeOrder(p.keyframes);
  std::vector<int> order(c.all.size());
  std::iota(order.begin(), order.end(), 0);
  const auto prom = [&](int i) {
    const double v = c.all[i].prominence_l;
    return std::isfinite(v) ? v : -std::numeric_limits<double>::infinity();
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return prom(a) > prom(b); });
  const std::size_t n =
      p.max_keyframes > 0
          ? std::min(order.size(), static_cast<std::size_t>(p.max_keyframes))
          : order.size();
  c.drawn.assign(order.begin(), order.begin() + n);
  std::sort(c.drawn.begin(), c.drawn.end());
  return c;
}

// The curve's screen extent per 1-px column of the plot: the highest and
// lowest y the polyline reaches there (+inf / -inf where it has none).
struct Envelope {
  double left = 0;
  std::vector<double> top, bottom;

  void Add(double x, double y) {
    const long c = std::lround(std::floor(x - left));
    if (c < 0 || c >= static_cast<long>(top.size())) return;
    top[c] = std::min(top[c], y);
    bottom[c] = std::max(bottom[c], y);
  }
  // Segment (xa, ya)-(xb, yb), xa <= xb: every column it crosses.
  void AddSegment(double xa, double ya, double xb, double yb) {
    Add(xa, ya);
    Add(xb, yb);
    for (double cx = std::floor(xa) + 1; cx <= xb; cx += 1) {
      const double y = ya + (yb - ya) * (cx - xa) / (xb - xa);
      Add(cx, y);        // the column starting at cx
      Add(cx - 0.5, y);  // and the one ending there
    }
  }
  // The highest (Top) / lowest (Bottom) point over [x0, x1], widened by the
  // line's width.
  double Top(double x0, double x1) const {
    double y = std::numeric_limits<double>::infinity();
    ForColumns(x0, x1, [&](std::size_t c) { y = std::min(y, top[c]); });
    return y - 1.5;
  }
  double Bottom(double x0, double x1) const {
    double y = -std::numeric_limits<double>::infinity();
    ForColumns(x0, x1, [&](std::size_t c) { y = std::max(y, bottom[c]); });
    return y + 1.5;
  }

 private:
  template <typename F>
  void ForColumns(double x0, double x1, F f) const {
    const long a = std::max(0L, std::lround(std::floor(x0 - left)) - 1);
    const long b = std::min(static_cast<long>(top.size()) - 1,
                            std::lround(std::floor(x1 - left)) + 1);
    for (long c = a; c <= b; ++c) f(static_cast<std::size_t>(c));
  }
};

// The three lines under a figure.
std::array<std::string, 3> CellLines(const SummaryKeyframe& k, int number) {
  char buf[3][128];
  if (k.id > 0) {
    std::snprintf(buf[0], sizeof buf[0], "#%d  id %lld", number,
                  static_cast<long long>(k.id));
  } else {
    std::snprintf(buf[0], sizeof buf[0], "#%d", number);
  }
  std::snprintf(buf[1], sizeof buf[1], "frame %d, %.2f s", k.frame, k.time_s);
  if (std::isfinite(k.volume_l)) {
    std::snprintf(buf[2], sizeof buf[2], "%s, %.0f L",
                  ExtremumKindName(k.kind).data(), k.volume_l);
  } else {
    std::snprintf(buf[2], sizeof buf[2], "%s", ExtremumKindName(k.kind).data());
  }
  return {buf[0], buf[1], buf[2]};
}

// A scale bar of 1, 0.5, 0.2, 0.1 ... m, at most `max_px` long.
double BarMetres(double scale, double max_px) {
  double m = 1;
  for (int i = 0; i < 12 && m * scale > max_px; ++i) {
    m /= (i % 3 == 0) ? 2 : (i % 3 == 1) ? 2.5 : 2;
  }
  return m;
}

// ----- Header: title, facts, legend.

struct LegendItem {
  const char* what;  // "max", "min", "slope" or "other"
  std::string text;
};

// The header's texts, and where they put the plot.
struct HeaderLayout {
  std::string title;        // sanitized: the tooltip
  std::string shown_title;  // its end, as much as fits the page
  std::string facts;
  std::vector<LegendItem> legend;
  double legend_w = 0;
  double legend_y = 0;  // beside the facts when there is room, else below
  double plot_top = 0;
  double plot_bottom = 0;
};

constexpr double kFactsY = 50;

HeaderLayout LayOutHeader(const SummaryPicture& p, const Chosen& chosen) {
  HeaderLayout h;
  const int n = static_cast<int>(p.volume_l.size());
  const std::size_t hidden = chosen.all.size() - chosen.drawn.size();
  h.title = SanitizeText(p.title);
  h.shown_title = FitText(h.title, 16, kUsableWidth, /*keep_end=*/true);
  {
    char buf[200];
    // As the tables say it (util/text_output.h).
    h.facts =
        internal::Count(n, "frame") + " at " + internal::FpsText(p.fps) +
        " fps (" + internal::DurationText(n, p.fps) + " s), " +
        internal::Count(static_cast<long long>(chosen.all.size()), "key-frame");
    if (hidden > 0) {
      std::snprintf(buf, sizeof buf, "; the %zu most prominent are drawn",
                    chosen.drawn.size());
      h.facts += buf;
    }
    if (!p.coverage_note.empty()) h.facts += "; " + p.coverage_note;
    if (!p.names.empty()) h.facts = SanitizeText(p.names) + "; " + h.facts;
  }
  h.legend = {{"max", "maximum of volume"}, {"min", "minimum of volume"}};
  if (std::any_of(chosen.all.begin(), chosen.all.end(),
                  [](const SummaryKeyframe& k) {
                    return k.kind == ExtremumKind::kSlope;
                  }))
    h.legend.push_back({"slope", "steepest change"});
  if (hidden > 0) h.legend.push_back({"other", "key-frame not drawn"});
  for (const LegendItem& it : h.legend) {
    h.legend_w += 16 + TextWidth(it.text, 12) + 18;
  }
  h.legend_w -= 18;
  const bool legend_beside =
      kMarginLeft + TextWidth(h.facts, 12) + 24 + h.legend_w <=
      kWidth - kMarginRight;
  h.legend_y = legend_beside ? kFactsY : kFactsY + 20;
  h.plot_top = h.legend_y + 22;
  h.plot_bottom = h.plot_top + kPlotHeight;
  return h;
}

// The document's start (its height is known once every section is laid
// out), then the title, the facts and the legend.
void WriteHeader(Page& page, const HeaderLayout& h, double height) {
  std::ostringstream& s = page.out;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth
    << "\" height=\"" << SvgNum(height) << "\" viewBox=\"0 0 " << kWidth << " "
    << SvgNum(height) << "\" font-family=\"" << kSvgFontFamily
    << "\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<g class=\"title\"><title>" << EscapeXml(h.title) << "</title>\n";
  page.Text(kMarginLeft, 28, h.shown_title, 16, Anchor::kStart,
            "font-weight=\"bold\"");
  s << "</g>\n";
  page.Text(kMarginLeft, kFactsY, h.facts, 12, Anchor::kStart, "fill=\"#555\"");
  s << "<g class=\"legend\">\n";
  double x = kWidth - kMarginRight - h.legend_w;
  for (const LegendItem& it : h.legend) {
    const std::string what = it.what;
    if (what == "other") {
      s << "<circle cx=\"" << SvgNum(x + 6) << "\" cy=\""
        << SvgNum(h.legend_y - 4) << "\" r=\"3\" fill=\"" << kOtherColour
        << "\"/>\n";
    } else {
      const ExtremumKind k =
          ParseExtremumKind(what).value_or(ExtremumKind::kMin);
      const double base =
          k == ExtremumKind::kMax ? h.legend_y + 1 : h.legend_y - 9;
      s << "<polygon points=\"" << Triangle(x + 6, base, k) << "\" fill=\""
        << KindColour(k) << "\"/>\n";
    }
    page.Text(x + 16, h.legend_y, it.text, 12, Anchor::kStart);
    x += 16 + TextWidth(it.text, 12) + 18;
  }
  s << "</g>\n";
}

// ----- Curve ranges: the plot's litres and seconds on the page.
struct Plot {
  double top = 0, bottom = 0;
  double fps = 1;     // of the curve, > 0
  double vlo = 0;     // the lowest volume (no negative ticks when >= 0)
  double dom_lo = 0;  // litres at the bottom of the plot
  double dom_hi = 0;  // and at its top
  double litre_px = 0;
  double ystep = 0;  // between volume ticks
  double x1 = 1;     // seconds at the right end
  double xstep = 0;  // between time ticks
  double width = kUsableWidth;

  double px(double t) const { return kMarginLeft + t / x1 * width; }
  double py(double v) const { return bottom - (v - dom_lo) * litre_px; }
};

Plot LayOutPlot(const SummaryPicture& p,
                const std::vector<SummaryKeyframe>& kfs,
                const HeaderLayout& h) {
  Plot plot;
  plot.top = h.plot_top;
  plot.bottom = h.plot_bottom;
  plot.fps = p.fps > 0 ? p.fps : 1;
  const int n = static_cast<int>(p.volume_l.size());
  double vlo = std::numeric_limits<double>::infinity(), vhi = -vlo;
  for (double v : p.volume_l) {
    if (std::isfinite(v)) vlo = std::min(vlo, v), vhi = std::max(vhi, v);
  }
  for (const SummaryKeyframe& k : kfs) {
    if (std::isfinite(k.volume_l)) {
      vlo = std::min(vlo, k.volume_l), vhi = std::max(vhi, k.volume_l);
    }
  }
  if (!(vhi >= vlo)) vlo = 0, vhi = 1;
  if (vhi - vlo < 1e-9) vlo -= 1, vhi += 1;
  plot.vlo = vlo;
  // [vlo, vhi] fills the plot less kPlotPad at either end.
  plot.litre_px = (kPlotHeight - 2 * kPlotPad) / (vhi - vlo);
  plot.dom_lo = vlo - kPlotPad / plot.litre_px;
  plot.dom_hi = vhi + kPlotPad / plot.litre_px;
  plot.ystep = NiceStep(plot.dom_hi - plot.dom_lo, 6);
  double duration = n > 1 ? (n - 1) / plot.fps : 0;
  for (const SummaryKeyframe& k : kfs) duration = std::max(duration, k.time_s);
  if (!(duration > 0)) duration = 1;
  plot.xstep = NiceStep(duration, 10);
  plot.x1 = std::ceil(duration / plot.xstep - 1e-9) * plot.xstep;
  return plot;
}

// ----- Axes, grid, ticks.
void WriteAxes(Page& page, const Plot& plot) {
  std::ostringstream& s = page.out;
  const double plot_top = plot.top, plot_bottom = plot.bottom;
  const double plot_w = plot.width;
  const double ystep = plot.ystep, xstep = plot.xstep;
  struct Tick {
    double at;
    std::string label;
  };
  std::vector<Tick> vticks, tticks;
  for (double v = std::ceil(plot.dom_lo / ystep - 1e-9) * ystep;
       v <= plot.dom_hi + ystep * 1e-6; v += ystep) {
    if (v < -ystep * 1e-6 && plot.vlo >= 0) continue;  // no negative litres
    vticks.push_back({plot.py(v), TickLabel(v, ystep)});
  }
  for (double t = 0; t <= plot.x1 + xstep * 1e-6; t += xstep) {
    tticks.push_back({plot.px(t), TickLabel(t, xstep)});
  }
  s << "<g class=\"axes\" stroke=\"#000\" stroke-width=\"1\">\n";
  for (const Tick& t : vticks) {
    s << "<line x1=\"" << kMarginLeft << "\" y1=\"" << SvgNum(t.at)
      << "\" x2=\"" << SvgNum(kMarginLeft + plot_w) << "\" y2=\""
      << SvgNum(t.at) << "\" stroke=\"#e5e5e5\"/>\n"
      << "<line x1=\"" << kMarginLeft - 5 << "\" y1=\"" << SvgNum(t.at)
      << "\" x2=\"" << kMarginLeft << "\" y2=\"" << SvgNum(t.at) << "\"/>\n";
  }
  for (const Tick& t : tticks) {
    s << "<line x1=\"" << SvgNum(t.at) << "\" y1=\"" << SvgNum(plot_top)
      << "\" x2=\"" << SvgNum(t.at) << "\" y2=\"" << SvgNum(plot_bottom)
      << "\" stroke=\"#f0f0f0\"/>\n"
      << "<line x1=\"" << SvgNum(t.at) << "\" y1=\"" << SvgNum(plot_bottom)
      << "\" x2=\"" << SvgNum(t.at) << "\" y2=\"" << SvgNum(plot_bottom + 5)
      << "\"/>\n";
  }
  s << "<rect x=\"" << kMarginLeft << "\" y=\"" << SvgNum(plot_top)
    << "\" width=\"" << SvgNum(plot_w) << "\" height=\"" << kPlotHeight
    << "\" fill=\"none\"/>\n"
    << "</g>\n";
  for (const Tick& t : vticks) {
    page.Text(kMarginLeft - 8, t.at + 4, t.label, 12, Anchor::kEnd);
  }
  for (const Tick& t : tticks) {
    page.Text(t.at, plot_bottom + 19, t.label, 12, Anchor::kMiddle);
  }
  page.Text(kMarginLeft + plot_w / 2, plot_bottom + 40, "time (s)", 12,
            Anchor::kMiddle);
  // The rotated axis title: written by hand, its box is the rotated one.
  s << "<text transform=\"rotate(-90 22 " << SvgNum(plot_top + kPlotHeight / 2)
    << ")\" x=\"22\" y=\"" << SvgNum(plot_top + kPlotHeight / 2)
    << "\" text-anchor=\"middle\">volume (L)</text>\n";
}

// ----- The curve, broken at NaN; returns where it runs, for the markers
// and numbers to keep clear of.
Envelope WriteCurve(Page& page, const SummaryPicture& p, const Plot& plot) {
  std::ostringstream& s = page.out;
  const int n = static_cast<int>(p.volume_l.size());
  Envelope env;
  env.left = kMarginLeft;
  env.top.assign(static_cast<std::size_t>(plot.width) + 1,
                 std::numeric_limits<double>::infinity());
  env.bottom.assign(env.top.size(), -std::numeric_limits<double>::infinity());
  s << "<path class=\"volume-curve\" fill=\"none\" stroke=\"#333\" "
       "stroke-width=\"1.3\" stroke-linejoin=\"round\" d=\"";
  bool pen_down = false;
  double last_x = 0, last_y = 0;
  for (int i = 0; i < n; ++i) {
    const double v = p.volume_l[i];
    if (!std::isfinite(v)) {
      pen_down = false;
      continue;
    }
    const double x = plot.px(i / plot.fps), y = plot.py(v);
    s << (pen_down ? "L" : "M") << SvgNum(x) << " " << SvgNum(y) << " ";
    if (pen_down) {
      env.AddSegment(last_x, last_y, x, y);
    } else {
      env.Add(x, y);
    }
    last_x = x, last_y = y;
    pen_down = true;
  }
  s << "\"/>\n";
  return env;
}

// ----- Key-frames not drawn: grey dots on the curve.
void WriteUndrawn(Page& page, const Chosen& chosen, const Plot& plot) {
  const std::vector<SummaryKeyframe>& kfs = chosen.all;
  std::vector<bool> is_drawn(kfs.size(), false);
  for (int i : chosen.drawn) is_drawn[i] = true;
  for (std::size_t i = 0; i < kfs.size(); ++i) {
    if (is_drawn[i] || !std::isfinite(kfs[i].volume_l)) continue;
    page.out << "<circle class=\"kf-other\" cx=\""
             << SvgNum(plot.px(kfs[i].time_s)) << "\" cy=\""
             << SvgNum(plot.py(kfs[i].volume_l)) << "\" r=\"2.2\" fill=\""
             << kOtherColour << "\"/>\n";
  }
}

// ----- Markers: just outside the curve (above a maximum, below a
// minimum), clear of the line over the triangle's width. Returns their
// boxes, one per drawn key-frame.
std::vector<Box> WriteMarkers(Page& page,
                              const std::vector<const SummaryKeyframe*>& drawn,
                              const Plot& plot, const Envelope& env) {
  std::ostringstream& s = page.out;
  std::vector<Box> marker_boxes;
  for (std::size_t j = 0; j < drawn.size(); ++j) {
    const SummaryKeyframe& k = *drawn[j];
    const bool is_max = k.kind == ExtremumKind::kMax;
    const double x = plot.px(k.time_s);
    const double y =
        std::isfinite(k.volume_l) ? plot.py(k.volume_l) : plot.bottom;
    double base;
    if (is_max) {
      base = std::min(y, env.Top(x - kMarkerHalf, x + kMarkerHalf)) - 1;
      base = std::max(base, plot.top + kMarkerHeight + 1);
      marker_boxes.push_back(
          {x - kMarkerHalf, base - kMarkerHeight, x + kMarkerHalf, base});
    } else {
      base = std::max(y, env.Bottom(x - kMarkerHalf, x + kMarkerHalf)) + 1;
      base = std::min(base, plot.bottom - kMarkerHeight - 1);
      marker_boxes.push_back(
          {x - kMarkerHalf, base, x + kMarkerHalf, base + kMarkerHeight});
    }
    char tip[200];
    std::snprintf(tip, sizeof tip,
                  "#%zu, id %lld: %s at frame %d, %.2f s, %.1f L", j + 1,
                  static_cast<long long>(k.id), ExtremumKindName(k.kind).data(),
                  k.frame, k.time_s, k.volume_l);
    s << "<polygon class=\"kf-marker " << ExtremumKindName(k.kind)
      << "\" data-frame=\"" << k.frame << "\" points=\""
      << Triangle(x, base, k.kind) << "\" fill=\"" << KindColour(k.kind)
      << "\"><title>" << tip << "</title></polygon>\n";
  }
  return marker_boxes;
}

// ----- Numbers, most prominent first: the first free place of up to
// three rows beyond the marker, clear of the curve, the markers and every
// number placed before.
void WriteNumbers(Page& page, const std::vector<const SummaryKeyframe*>& drawn,
                  const Plot& plot, const Envelope& env,
                  const std::vector<Box>& marker_boxes) {
  std::vector<std::size_t> order(drawn.size());
  std::iota(order.begin(), order.end(), 0);
  const auto prom = [&](std::size_t j) {
    const double v = drawn[j]->prominence_l;
    return std::isfinite(v) ? v : -std::numeric_limits<double>::infinity();
  };
  std::stable_sort(
      order.begin(), order.end(),
      [&](std::size_t a, std::size_t b) { return prom(a) > prom(b); });
  const double lh = (kSvgAscent + kSvgDescent) * kLabelPx + 2;  // + gap
  for (std::size_t j : order) {
    const SummaryKeyframe& k = *drawn[j];
    const bool is_max = k.kind == ExtremumKind::kMax;
    const std::string label = std::to_string(j + 1);
    const double w = TextWidth(label, kLabelPx) + 2;  // + halo
    const double x = plot.px(k.time_s);
    const Box& m = marker_boxes[j];
    for (int level = 0; level < 3; ++level) {
      double baseline;
      if (is_max) {
        const double bottom =
            std::min(m.y0, env.Top(x - w / 2, x + w / 2)) - 1 - level * lh;
        baseline = bottom - kSvgDescent * kLabelPx;
      } else {
        const double top =
            std::max(m.y1, env.Bottom(x - w / 2, x + w / 2)) + 1 + level * lh;
        baseline = top + kSvgAscent * kLabelPx;
      }
      Box b = Page::TextBox(x, baseline, label, kLabelPx, Anchor::kMiddle);
      b.x0 -= 1, b.x1 += 1, b.y0 -= 1, b.y1 += 1;  // + rounding, halo
      if (b.y0 < plot.top + 1 || b.y1 > plot.bottom - 1 || b.x0 < kMarginLeft ||
          b.x1 > kMarginLeft + plot.width) {
        continue;
      }
      bool free = page.Free(b);
      for (std::size_t o = 0; free && o < marker_boxes.size(); ++o) {
        free = !marker_boxes[o].Hits(b);
      }
      if (!free) continue;
      char attrs[160];
      std::snprintf(attrs, sizeof attrs,
                    "class=\"kf-label\" font-weight=\"bold\" fill=\"%s\" "
                    "stroke=\"white\" stroke-width=\"3\" "
                    "paint-order=\"stroke\"",
                    KindColour(k.kind));
      page.Text(x, baseline, label, kLabelPx, Anchor::kMiddle, attrs);
      break;
    }
  }
}

// ----- Figure layout: one scale for every figure, cells as wide as their
// views or their labels.
struct FigureGrid {
  std::vector<const SummaryKeyframe*> drawn;      // time order
  std::vector<StickFigure> figs;                  // one per drawn
  std::vector<std::array<std::string, 3>> lines;  // the labels of each
  double h_lo[2] = {0, 0};  // the views' extents over every figure, metres
  double u_hi = 0;
  double scale = 0;  // px per metre
  double view_w[2] = {0, 0};
  double figure_px = 0;  // the body's height on the page
  double cell_w = 0, cell_h = 0;
  int per_row = 1, rows = 0;
};

FigureGrid LayOutFigures(const Chosen& chosen) {
  FigureGrid g;
  for (int i : chosen.drawn) g.drawn.push_back(&chosen.all[i]);
  const double floor = LowestPoint(g.drawn);
  double h_hi[2] = {0, 0}, u_lo = 0;
  for (const SummaryKeyframe* k : g.drawn) {
    g.figs.push_back(PrepareStickFigure(*k, floor));
    const StickFigure& f = g.figs.back();
    if (!f.any) continue;
    for (int v = 0; v < 2; ++v) {
      g.h_lo[v] = std::min(g.h_lo[v], f.h_lo[v]);
      h_hi[v] = std::max(h_hi[v], f.h_hi[v]);
      u_lo = std::min(u_lo, f.u_lo[v]);
      g.u_hi = std::max(g.u_hi, f.u_hi[v]);
    }
  }
  const double body_h = std::max(g.u_hi - u_lo, 1e-3);
  g.scale = kFigurePx / body_h;
  const double views_w = (h_hi[0] - g.h_lo[0]) + (h_hi[1] - g.h_lo[1]);
  const double max_views_px = kUsableWidth - 2 * kCellPad - kViewGap;
  if (views_w * g.scale > max_views_px) g.scale = max_views_px / views_w;
  for (int v = 0; v < 2; ++v)
    g.view_w[v] = std::max(20.0, (h_hi[v] - g.h_lo[v]) * g.scale);
  double label_w = 0;
  for (std::size_t i = 0; i < g.drawn.size(); ++i) {
    g.lines.push_back(CellLines(*g.drawn[i], static_cast<int>(i) + 1));
    label_w = std::max({label_w, TextWidth(g.lines.back()[0], 12),
                        TextWidth(g.lines.back()[1], 11),
                        TextWidth(g.lines.back()[2], 11)});
  }
  g.cell_w = std::min(
      kUsableWidth,
      std::max(g.view_w[0] + kViewGap + g.view_w[1], label_w) + 2 * kCellPad);
  g.per_row = std::max(
      1, static_cast<int>((kUsableWidth + kCellGap) / (g.cell_w + kCellGap)));
  g.figure_px = body_h * g.scale;
  g.cell_h = kCellPad + g.figure_px + 8 + 3 * kLinePx + kCellPad;
  g.rows = static_cast<int>((g.drawn.size() + g.per_row - 1) / g.per_row);
  return g;
}

// ----- The figures' heading: wrapped text, then the scale bar and the
// body note.
struct FiguresHeading {
  double bar_m = 0;  // the scale bar's length, metres
  std::string bar_label;
  std::vector<std::string> lines, note_lines;
  double top = 0;          // the baseline of its first line
  double figures_top = 0;  // the top of the first row of cells
};

FiguresHeading LayOutFiguresHeading(const SummaryPicture& p,
                                    const Chosen& chosen, const FigureGrid& g,
                                    double plot_bottom) {
  FiguresHeading h;
  h.bar_m = BarMetres(g.scale, 120);
  char bar_label[32];
  std::snprintf(bar_label, sizeof bar_label, "%g m", h.bar_m);
  h.bar_label = bar_label;
  std::string heading;
  {
    char buf[160];
    if (chosen.all.size() > g.drawn.size()) {
      std::snprintf(buf, sizeof buf,
                    "The %zu most prominent of the %zu key-frames",
                    g.drawn.size(), chosen.all.size());
    } else {
      std::snprintf(buf, sizeof buf, "The %zu key-frames", g.drawn.size());
    }
    heading = std::string(buf) +
              " in time order, from the front and from the performer's "
              "right, seen from 15\xC2\xB0 above, standing on the floor "
              "hull whose area the volume measures (shaded). Bones behind "
              "the body's middle are lighter.";
  }
  const double bar_space = 60 + TextWidth(h.bar_label, 12) + 8;
  h.lines = WrapText(heading, 12, kUsableWidth - bar_space);
  h.note_lines = WrapText(SanitizeText(p.body_note), 12, kUsableWidth);
  h.top = plot_bottom + 62;
  h.figures_top =
      h.top + kLinePx * h.lines.size() + kLinePx * h.note_lines.size() + 10;
  return h;
}

void WriteFiguresHeading(Page& page, const FiguresHeading& h, double scale) {
  double y = h.top;
  for (std::size_t i = 0; i < h.lines.size(); ++i, y += kLinePx) {
    page.Text(kMarginLeft, y, h.lines[i], 12, Anchor::kStart,
              i == 0 ? "class=\"figures-heading\"" : "");
  }
  for (const std::string& line : h.note_lines) {
    page.Text(kMarginLeft, y, line, 12, Anchor::kStart,
              std::string("class=\"body-note\" fill=\"") + kNoteColour + "\"");
    y += kLinePx;
  }
  // The scale bar, right-aligned on the heading's first line.
  const double bar_px = h.bar_m * scale;
  const double bx1 = kWidth - kMarginRight - TextWidth(h.bar_label, 12) - 6;
  page.out << "<line class=\"scale-bar\" x1=\"" << SvgNum(bx1 - bar_px)
           << "\" y1=\"" << SvgNum(h.top - 4) << "\" x2=\"" << SvgNum(bx1)
           << "\" y2=\"" << SvgNum(h.top - 4)
           << "\" stroke=\"#000\" stroke-width=\"2\"/>\n";
  page.Text(kWidth - kMarginRight, h.top, h.bar_label, 12, Anchor::kEnd);
}

// ----- Figures: one cell per drawn key-frame, in rows.
void WriteFigures(Page& page, const SummaryPicture& p, const FigureGrid& g,
                  double figures_top) {
  std::ostringstream& s = page.out;
  std::vector<std::pair<int, int>> tree;
  bool joined = !p.bones.empty() || !p.joint_bones.empty();
  for (const SummaryKeyframe* k : g.drawn) joined = joined || !k->edges.empty();
  if (!joined) tree = NeighbourTree(g.drawn);
  const int per_row = g.per_row;
  const double cell_w = g.cell_w, cell_h = g.cell_h;
  const double grid_gap =
      per_row > 1 ? std::min(3 * kCellGap,
                             (kUsableWidth - per_row * cell_w) / (per_row - 1))
                  : 0;
  for (std::size_t i = 0; i < g.drawn.size(); ++i) {
    const SummaryKeyframe& k = *g.drawn[i];
    const int row = static_cast<int>(i) / per_row;
    const int col = static_cast<int>(i) % per_row;
    const double x0 = kMarginLeft + col * (cell_w + grid_gap);
    const double y0 = figures_top + row * (cell_h + kCellGap);
    const char* colour = KindColour(k.kind);
    char tip[240];
    std::snprintf(tip, sizeof tip,
                  "#%zu, key-frame id %lld: %s at frame %d, %.3f s; "
                  "%.1f L = %.3f m\xC2\xB2 floor hull x %.3f m height",
                  i + 1, static_cast<long long>(k.id),
                  ExtremumKindName(k.kind).data(), k.frame, k.time_s,
                  k.volume_l, k.area_m2, k.height_m);
    s << "<g class=\"figure " << ExtremumKindName(k.kind) << "\" data-frame=\""
      << k.frame << "\">\n<title>" << tip << "</title>\n"
      << "<rect x=\"" << SvgNum(x0) << "\" y=\"" << SvgNum(y0) << "\" width=\""
      << SvgNum(cell_w) << "\" height=\"" << SvgNum(cell_h)
      << "\" rx=\"4\" fill=\"#fafafa\" stroke=\"#e8e8e8\"/>\n";
    const double views_px = g.view_w[0] + kViewGap + g.view_w[1];
    const double vx0 = x0 + (cell_w - views_px) / 2;
    DrawViews(
        s, p, g.figs[i], k.kind, tree, vx0, y0 + kCellPad,
        {g.scale, {g.h_lo[0], g.h_lo[1]}, {g.view_w[0], g.view_w[1]}, g.u_hi});
    const double cx = x0 + cell_w / 2;
    const double ty = y0 + kCellPad + g.figure_px + 8 + kSvgAscent * 12;
    page.Text(cx, ty, g.lines[i][0], 12, Anchor::kMiddle,
              "font-weight=\"bold\"");
    page.Text(cx, ty + kLinePx, g.lines[i][1], 11, Anchor::kMiddle,
              "fill=\"#333\"");
    page.Text(cx, ty + 2 * kLinePx, g.lines[i][2], 11, Anchor::kMiddle,
              std::string("fill=\"") + colour + "\"");
    s << "</g>\n";
  }
}

}  // namespace

std::string RenderSummarySvg(const SummaryPicture& p) {
  const Chosen chosen = Choose(p);
  const HeaderLayout header = LayOutHeader(p, chosen);
  const Plot plot = LayOutPlot(p, chosen.all, header);
  const FigureGrid grid = LayOutFigures(chosen);
  const FiguresHeading heading =
      LayOutFiguresHeading(p, chosen, grid, plot.bottom);
  const double height =
      grid.drawn.empty()
          ? plot.bottom + 70
          : heading.figures_top + grid.rows * (grid.cell_h + kCellGap) + 20;

  // The sections in the order their texts claim their places (the numbers
  // keep clear of every text placed before them).
  Page page;
  WriteHeader(page, header, height);
  WriteAxes(page, plot);
  const Envelope env = WriteCurve(page, p, plot);
  WriteUndrawn(page, chosen, plot);
  const std::vector<Box> markers = WriteMarkers(page, grid.drawn, plot, env);
  WriteNumbers(page, grid.drawn, plot, env, markers);
  if (!grid.drawn.empty()) WriteFiguresHeading(page, heading, grid.scale);
  WriteFigures(page, p, grid, heading.figures_top);
  page.out << "</svg>\n";
  return page.out.str();
}

}  // namespace kinesphere
