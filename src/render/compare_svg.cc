// RenderCompareSvg (kinesphere/compare_svg.h).
#include "kinesphere/compare_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "render/svg_text.h"

namespace kinesphere {
namespace {

using internal::NiceStep;
using internal::TickLabel;

constexpr double kWidth = 1200;
constexpr double kLeft = 80;
constexpr double kRight = 30;
constexpr double kPanelHeight = 220;
constexpr double kTopA = 104;
constexpr double kGap = 110;  // between the two panels (the warp lines)
constexpr double kFigureHeight = 120;  // px for the body height
constexpr double kMinCellWidth = 100;
constexpr const char* kColourA = "#222";
constexpr const char* kColourB = "#e6550d";
constexpr const char* kMaxColour = "#d62728";
constexpr const char* kMinColour = "#1f77b4";
constexpr const char* kSlopeColour = "#2ca02c";

// Catalog strings (paths, labels) as XML text: sanitized (invalid UTF-8,
// control characters), then escaped, as the summary picture does.
std::string Escape(const std::string& s) {
  return internal::EscapeXml(internal::SanitizeText(s));
}

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", x);
  return buf;
}

const char* KindColour(ExtremumKind k) {
  return k == ExtremumKind::kMax   ? kMaxColour
         : k == ExtremumKind::kMin ? kMinColour
                                   : kSlopeColour;
}

// A triangle pointing up (max) or down (min) about (x, y); a diamond for a
// slope.
std::string Triangle(double x, double y, ExtremumKind k, double r) {
  if (k == ExtremumKind::kSlope)
    return Num(x) + "," + Num(y - r) + " " + Num(x + r * 0.7) + "," + Num(y) +
           " " + Num(x) + "," + Num(y + r) + " " + Num(x - r * 0.7) + "," +
           Num(y);
  const double d = k == ExtremumKind::kMax ? -1 : 1;
  return Num(x) + "," + Num(y + d * r) + " " + Num(x - r) + "," +
         Num(y - d * r * 0.6) + " " + Num(x + r) + "," + Num(y - d * r * 0.6);
}

bool Finite(const std::array<double, 3>& q) {
  return std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
}

// A value of the curve at `t` seconds (linear between frames; NaN outside
// or next to a frame without volume).
double CurveAt(const ComparePictureTake& t, double s) {
  const int n = static_cast<int>(t.volume_l.size());
  if (n == 0 || !(t.fps > 0)) return std::numeric_limits<double>::quiet_NaN();
  const double u = std::clamp(s * t.fps, 0.0, n - 1.0);
  const int f0 = static_cast<int>(u), f1 = std::min(f0 + 1, n - 1);
  return t.volume_l[f0] + (u - f0) * (t.volume_l[f1] - t.volume_l[f0]);
}

// B time of A time `a` through the warp (linear, held at the ends).
double Warp(const std::vector<std::pair<double, double>>& w, double a) {
  if (w.empty()) return a;
  if (a <= w.front().first) return w.front().second;
  if (a >= w.back().first) return w.back().second;
  auto it = std::lower_bound(
      w.begin(), w.end(), a,
      [](const std::pair<double, double>& p, double x) { return p.first < x; });
  const auto& [a1, b1] = *it;
  const auto& [a0, b0] = *(it - 1);
  return a1 > a0 ? b0 + (a - a0) / (a1 - a0) * (b1 - b0) : b1;
}

// One panel's frame: x axis in seconds [0, x1], y in litres [y0, y1].
struct Panel {
  double top = 0, x1 = 1, y0 = 0, y1 = 1;
  double plot_w = kWidth - kLeft - kRight;
  double px(double t) const { return kLeft + t / x1 * plot_w; }
  double py(double v) const {
    return top + kPanelHeight - (v - y0) / (y1 - y0) * kPanelHeight;
  }
};

void Axes(std::ostringstream& s, const Panel& p, double xstep, double ystep,
          const std::string& xlabel) {
  s << "<g class=\"axes\" stroke=\"#000\" stroke-width=\"1\">\n";
  for (double v = p.y0; v <= p.y1 + ystep * 1e-6; v += ystep) {
    const double y = p.py(v);
    s << "<line x1=\"" << kLeft << "\" y1=\"" << Num(y) << "\" x2=\""
      << Num(kLeft + p.plot_w) << "\" y2=\"" << Num(y)
      << "\" stroke=\"#e8e8e8\"/>\n<text x=\"" << kLeft - 8 << "\" y=\""
      << Num(y + 4) << "\" text-anchor=\"end\" stroke=\"none\">"
      << TickLabel(v, ystep) << "</text>\n";
  }
  const double yb = p.top + kPanelHeight;
  for (double t = 0; t <= p.x1 + xstep * 1e-6; t += xstep) {
    const double x = p.px(t);
    s << "<line x1=\"" << Num(x) << "\" y1=\"" << yb << "\" x2=\"" << Num(x)
      << "\" y2=\"" << yb + 5 << "\"/>\n<text x=\"" << Num(x) << "\" y=\""
      << yb + 18 << "\" text-anchor=\"middle\" stroke=\"none\">"
      << TickLabel(t, xstep) << "</text>\n";
  }
  s << "<rect x=\"" << kLeft << "\" y=\"" << p.top << "\" width=\""
    << Num(p.plot_w) << "\" height=\"" << kPanelHeight
    << "\" fill=\"none\"/>\n</g>\n";
  s << "<text x=\"" << Num(kLeft + p.plot_w) << "\" y=\"" << yb + 34
    << "\" text-anchor=\"end\" fill=\"#555\">" << Escape(xlabel)
    << "</text>\n<text transform=\"translate(24,"
    << Num(p.top + kPanelHeight / 2)
    << ") rotate(-90)\" text-anchor=\"middle\">volume (L)</text>\n";
}

// A polyline of (time, litres) points, broken at NaN.
void Curve(std::ostringstream& s, const Panel& p,
           const std::vector<std::pair<double, double>>& pts, const char* cls,
           const char* colour, const char* extra) {
  s << "<path class=\"" << cls << "\" fill=\"none\" stroke=\"" << colour
    << "\" stroke-width=\"1.4\" stroke-linejoin=\"round\" " << extra << " d=\"";
  bool down = false;
  for (const auto& [t, v] : pts) {
    if (!std::isfinite(v)) {
      down = false;
      continue;
    }
    s << (down ? "L" : "M") << Num(p.px(t)) << " " << Num(p.py(v)) << " ";
    down = true;
  }
  s << "\"/>\n";
}

// Key-frame markers of one take on its panel: labelled when paired.
void Markers(std::ostringstream& s, const Panel& p,
             const ComparePictureTake& take,
             const std::vector<std::pair<double, std::string>>& labels,
             const char* which) {
  for (const SummaryKeyframe& k : take.keyframes) {
    const bool is_max = k.kind == ExtremumKind::kMax;
    const double x = p.px(k.time_s);
    const double y =
        std::isfinite(k.volume_l) ? p.py(k.volume_l) : p.top + kPanelHeight;
    std::string label;
    for (const auto& [t, l] : labels)
      if (std::abs(t - k.time_s) < 1e-9) label = l;
    const char* colour = KindColour(k.kind);
    s << "<polygon class=\"kf-marker " << which
      << (label.empty() ? " unpaired" : "") << "\" points=\""
      << Triangle(x, y + (is_max ? -7 : 7), k.kind, 6) << "\" fill=\""
      << (label.empty() ? "white" : colour) << "\" stroke=\"" << colour
      << "\" stroke-width=\"1.2\"><title>"
      << (label.empty() ? "unpaired" : "pair " + label) << ": "
      << ExtremumKindName(k.kind) << " t=" << Num(k.time_s) << " s, "
      << Num(k.volume_l) << " L</title></polygon>\n";
    if (!label.empty()) {
      double ly = is_max ? y - 18 : y + 26;
      if (ly > p.top + kPanelHeight - 3) ly = y - 18;
      if (ly < p.top + 10) ly = y + 26;
      s << "<text class=\"pair-label\" x=\"" << Num(x) << "\" y=\"" << Num(ly)
        << "\" text-anchor=\"middle\" font-weight=\"bold\" font-size=\"13\" "
           "stroke=\"white\" stroke-width=\"3\" paint-order=\"stroke\" "
           "fill=\""
        << colour << "\">" << Escape(label) << "</text>\n";
    }
  }
}

// Both panels' frames: one volume scale for both, each on its own take's
// time.
struct Panels {
  Panel a, b;
  double dur_a = 1;  // A's duration, seconds (1 when it has none)
  double xstep_a = 1, xstep_b = 1, ystep = 1;
};

Panels LayOutPanels(const ComparePicture& p) {
  Panels ps;
  ps.dur_a = p.a.fps > 0 && p.a.volume_l.size() > 1
                 ? (p.a.volume_l.size() - 1) / p.a.fps
                 : 1;
  const double dur_b = p.b.fps > 0 && p.b.volume_l.size() > 1
                           ? (p.b.volume_l.size() - 1) / p.b.fps
                           : 1;
  // One volume scale for both panels.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* t : {&p.a, &p.b})
    for (double v : t->volume_l)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(hi >= lo)) lo = 0, hi = 1;
  if (hi - lo < 1e-9) lo -= 1, hi += 1;
  ps.ystep = NiceStep(hi - lo, 5);
  Panel& pa = ps.a;
  Panel& pb = ps.b;
  pa.top = kTopA;
  pb.top = kTopA + kPanelHeight + kGap;
  pa.y0 = pb.y0 = std::floor(lo / ps.ystep) * ps.ystep;
  pa.y1 = pb.y1 = std::ceil(hi / ps.ystep) * ps.ystep;
  ps.xstep_a = NiceStep(ps.dur_a, 10);
  ps.xstep_b = NiceStep(dur_b, 10);
  pa.x1 = std::max(ps.xstep_a,
                   std::ceil(ps.dur_a / ps.xstep_a - 1e-9) * ps.xstep_a);
  pb.x1 =
      std::max(ps.xstep_b, std::ceil(dur_b / ps.xstep_b - 1e-9) * ps.xstep_b);
  return ps;
}

// The pairs' figures: one scale for all, from their height and width, in
// columns that wrap to the page width.
struct PairGrid {
  double fy_lo = 0;  // the lowest point of every figure: their ground
  double scale = 0;  // px per metre
  std::vector<std::array<double, 2>> mids;  // per pair, A's and B's x middle
  double cell_w = 0, cell_h = 0, fig_h = 0;
  int per_row = 1;
  double top = 0;     // of the first row
  double height = 0;  // of the page
};

PairGrid LayOutPairs(const ComparePicture& p, const Panels& ps) {
  PairGrid g;
  double fy_lo = std::numeric_limits<double>::infinity(), fy_hi = -fy_lo;
  double max_w = 0;
  auto extent = [&](const SummaryKeyframe& k, double* mid) {
    double xl = std::numeric_limits<double>::infinity(), xh = -xl;
    for (const auto& q : k.points) {
      if (!Finite(q)) continue;
      fy_lo = std::min(fy_lo, q[1]), fy_hi = std::max(fy_hi, q[1]);
      xl = std::min(xl, q[0]), xh = std::max(xh, q[0]);
    }
    if (xh >= xl) max_w = std::max(max_w, xh - xl);
    *mid = xh >= xl ? (xl + xh) / 2 : 0;
  };
  g.mids.resize(p.pairs.size());
  for (std::size_t i = 0; i < p.pairs.size(); ++i) {
    extent(p.pairs[i].a, &g.mids[i][0]);
    extent(p.pairs[i].b, &g.mids[i][1]);
  }
  g.fy_lo = fy_lo;
  // Each take's figures stand on their own ground: one body height.
  const double body_h = fy_hi >= fy_lo ? std::max(fy_hi - fy_lo, 1e-3) : 1;
  const double plot_w = kWidth - kLeft - kRight;
  g.scale = kFigureHeight / body_h;
  if (max_w * g.scale + 16 > plot_w) g.scale = (plot_w - 16) / max_w;
  g.cell_w = std::max(kMinCellWidth, max_w * g.scale + 16);
  g.per_row = std::max(1, static_cast<int>(plot_w / g.cell_w));
  g.fig_h = body_h * g.scale;
  g.cell_h = 22 + g.fig_h + 14 + g.fig_h + 48;
  const int rows =
      static_cast<int>((p.pairs.size() + g.per_row - 1) / g.per_row);
  g.top = ps.b.top + kPanelHeight + 80;
  g.height = g.top + (p.pairs.empty() ? 30 : rows * g.cell_h + 20);
  return g;
}

// The document's start, both titles and the subtitle.
void WriteHeader(std::ostringstream& s, const ComparePicture& p,
                 double height) {
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth
    << "\" height=\"" << Num(height) << "\" viewBox=\"0 0 " << kWidth << " "
    << Num(height) << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text class=\"title\" x=\"" << kLeft
    << "\" y=\"24\" font-size=\"15\" font-weight=\"bold\" fill=\"" << kColourA
    << "\">" << Escape(p.a.title) << "</text>\n"
    << "<text class=\"title\" x=\"" << kLeft
    << "\" y=\"44\" font-size=\"15\" font-weight=\"bold\" fill=\"" << kColourB
    << "\">" << Escape(p.b.title) << "</text>\n";
  char buf[200];
  if (p.sync_offset_s)
    std::snprintf(buf, sizeof buf, "in sync: B's time is A's %+.2f s (no warp)",
                  *p.sync_offset_s);
  else
    std::snprintf(buf, sizeof buf, "B takes %.3f s per second of A",
                  p.tempo_ratio);
  std::string subtitle = buf;
  std::snprintf(
      buf, sizeof buf, "; mean %s distance %.3f; %zu pairs of key-frames",
      p.by == "volume" ? "volume-feature" : "pose", p.cost, p.pairs.size());
  subtitle += buf;
  if (p.by == "volume") subtitle += "; compared by volume";
  if (!p.verdict.empty()) subtitle += "; " + p.verdict;
  s << "<text x=\"" << kLeft << "\" y=\"64\" fill=\"#555\">" << Escape(subtitle)
    << "</text>\n";
}

// Top panel: A, and B through the warp, on A's time; then B's panel.
void WritePanels(std::ostringstream& s, const ComparePicture& p,
                 const Panels& ps) {
  Axes(s, ps.a, ps.xstep_a, ps.ystep, "time of A (s)");
  std::vector<std::pair<double, double>> curve_a, warped;
  for (std::size_t f = 0; f < p.a.volume_l.size(); ++f)
    curve_a.emplace_back(f / p.a.fps, p.a.volume_l[f]);
  for (const auto& [ta, tb] : p.warp) {
    (void)tb;
    warped.emplace_back(ta, CurveAt(p.b, Warp(p.warp, ta)));
  }
  warped.erase(std::unique(warped.begin(), warped.end(),
                           [](const auto& x, const auto& y) {
                             return x.first == y.first;
                           }),
               warped.end());
  Curve(s, ps.a, curve_a, "curve-a", kColourA, "");
  Curve(s, ps.a, warped, "curve-b-warped", kColourB,
        "stroke-dasharray=\"5 3\"");
  std::vector<std::pair<double, double>> curve_b;
  for (std::size_t f = 0; f < p.b.volume_l.size(); ++f)
    curve_b.emplace_back(f / p.b.fps, p.b.volume_l[f]);
  Axes(s, ps.b, ps.xstep_b, ps.ystep, "time of B (s)");
  Curve(s, ps.b, curve_b, "curve-b", kColourB, "");
}

// A's and B's lines, then the markers' kinds (a slope's only when a
// key-frame of either take is one).
void WriteLegend(std::ostringstream& s, const ComparePicture& p,
                 const Panel& pa) {
  const double lx = kLeft, ly = pa.top - 12;
  const auto slope = [](const ComparePictureTake& t) {
    return std::any_of(t.keyframes.begin(), t.keyframes.end(),
                       [](const SummaryKeyframe& k) {
                         return k.kind == ExtremumKind::kSlope;
                       });
  };
  s << "<g class=\"legend\"><line x1=\"" << lx << "\" y1=\"" << ly - 4
    << "\" x2=\"" << lx + 24 << "\" y2=\"" << ly - 4 << "\" stroke=\""
    << kColourA << "\" stroke-width=\"2\"/><text x=\"" << lx + 30 << "\" y=\""
    << ly << "\">A</text><line x1=\"" << lx + 50 << "\" y1=\"" << ly - 4
    << "\" x2=\"" << lx + 74 << "\" y2=\"" << ly - 4 << "\" stroke=\""
    << kColourB << "\" stroke-width=\"2\" stroke-dasharray=\"5 3\"/><text x=\""
    << lx + 80 << "\" y=\"" << ly << "\">B on A's time ("
    << (p.sync_offset_s ? "in sync" : "through the warp")
    << ")</text><polygon points=\""
    << Triangle(lx + 300, ly - 4, ExtremumKind::kMax, 5) << "\" fill=\""
    << kMaxColour << "\"/><text x=\"" << lx + 310 << "\" y=\"" << ly
    << "\">max</text><polygon points=\""
    << Triangle(lx + 350, ly - 4, ExtremumKind::kMin, 5) << "\" fill=\""
    << kMinColour << "\"/><text x=\"" << lx + 360 << "\" y=\"" << ly
    << "\">min (hollow: unpaired)</text>";
  if (slope(p.a) || slope(p.b))
    s << "<polygon points=\""
      << Triangle(lx + 520, ly - 4, ExtremumKind::kSlope, 5) << "\" fill=\""
      << kSlopeColour << "\"/><text x=\"" << lx + 530 << "\" y=\"" << ly
      << "\">slope (steepest change)</text>";
  s << "</g>\n";
}

// Lines joining aligned moments, every second of A (about 60 at most),
// then the pairs.
void WriteWarpLines(std::ostringstream& s, const ComparePicture& p,
                    const Panels& ps) {
  const Panel& pa = ps.a;
  const Panel& pb = ps.b;
  const double y_from = pa.top + kPanelHeight + 40;  // below the axis label
  const double y_to = pb.top - 4;
  const double every = std::max(1.0, NiceStep(ps.dur_a, 60));
  s << "<g class=\"warp-lines\" stroke=\"#bbb\" stroke-width=\"0.8\">\n";
  for (double t = 0; t <= ps.dur_a + 1e-9 && !p.warp.empty(); t += every)
    s << "<line class=\"warp-line\" x1=\"" << Num(pa.px(t)) << "\" y1=\""
      << Num(y_from) << "\" x2=\"" << Num(pb.px(Warp(p.warp, t))) << "\" y2=\""
      << Num(y_to) << "\"/>\n";
  s << "</g>\n";
  for (const ComparePair& pr : p.pairs)
    s << "<line class=\"pair-line\" x1=\"" << Num(pa.px(pr.a.time_s))
      << "\" y1=\"" << Num(y_from) << "\" x2=\"" << Num(pb.px(pr.b.time_s))
      << "\" y2=\"" << Num(y_to) << "\" stroke=\"" << KindColour(pr.a.kind)
      << "\" stroke-width=\"1.6\"/>\n";
}

// One take's stick figure of a pair, seen from the front (w: 0 A, 1 B),
// standing on its ground line at y = ground, centred on cx.
void WriteFigure(std::ostringstream& s, const SummaryKeyframe& k, int w,
                 double cx, double ground, double xmid, const PairGrid& g) {
  auto fx = [&](double x) { return cx + (x - xmid) * g.scale; };
  auto fy = [&](double y) { return ground - (y - g.fy_lo) * g.scale; };
  const char* colour = w == 0 ? kColourA : kColourB;
  s << "<g class=\"figure " << (w == 0 ? "a" : "b") << "\">\n<line x1=\""
    << Num(cx - g.cell_w / 2 + 8) << "\" y1=\"" << Num(ground) << "\" x2=\""
    << Num(cx + g.cell_w / 2 - 8) << "\" y2=\"" << Num(ground)
    << "\" stroke=\"#ccc\"/>\n<g stroke=\"" << colour
    << "\" stroke-width=\"2\" stroke-linecap=\"round\">\n";
  const int np = static_cast<int>(k.points.size());
  for (const auto& [e0, e1] : k.edges) {
    if (e0 < 0 || e1 < 0 || e0 >= np || e1 >= np) continue;
    const auto& q0 = k.points[e0];
    const auto& q1 = k.points[e1];
    if (!Finite(q0) || !Finite(q1)) continue;
    s << "<line x1=\"" << Num(fx(q0[0])) << "\" y1=\"" << Num(fy(q0[1]))
      << "\" x2=\"" << Num(fx(q1[0])) << "\" y2=\"" << Num(fy(q1[1]))
      << "\"/>\n";
  }
  s << "</g>\n";
  if (k.edges.empty())
    for (const auto& q : k.points)
      if (Finite(q))
        s << "<circle cx=\"" << Num(fx(q[0])) << "\" cy=\"" << Num(fy(q[1]))
          << "\" r=\"1.8\" fill=\"" << colour << "\"/>\n";
  s << "</g>\n";
}

// The pairs' figures: A above B, with the pair's letter, both times and
// the pose distance.
void WritePairFigures(std::ostringstream& s, const ComparePicture& p,
                      const PairGrid& g) {
  if (!p.pairs.empty())
    s << "<text x=\"" << kLeft << "\" y=\"" << Num(g.top - 16)
      << "\" font-weight=\"bold\">Paired key-frames, seen from the front "
         "(A above, B below; one scale)</text>\n";
  for (std::size_t i = 0; i < p.pairs.size(); ++i) {
    const ComparePair& pr = p.pairs[i];
    const int row = static_cast<int>(i) / g.per_row;
    const int col = static_cast<int>(i) % g.per_row;
    const double cx = kLeft + (col + 0.5) * g.cell_w;
    const double top = g.top + row * g.cell_h;
    s << "<text x=\"" << Num(cx) << "\" y=\"" << Num(top + 12)
      << "\" text-anchor=\"middle\" font-weight=\"bold\" font-size=\"14\" "
         "fill=\""
      << KindColour(pr.a.kind) << "\">" << Escape(pr.label) << "</text>\n";
    for (int w = 0; w < 2; ++w) {
      const double ground = top + 22 + g.fig_h + w * (g.fig_h + 14);
      WriteFigure(s, w == 0 ? pr.a : pr.b, w, cx, ground, g.mids[i][w], g);
    }
    char buf[96];
    std::snprintf(buf, sizeof buf, "A %.2f s / B %.2f s", pr.a.time_s,
                  pr.b.time_s);
    const double below = top + 22 + 2 * g.fig_h + 14;
    s << "<text x=\"" << Num(cx) << "\" y=\"" << Num(below + 16)
      << "\" text-anchor=\"middle\" font-size=\"11\">" << buf << "</text>\n";
    std::snprintf(buf, sizeof buf, "%s, distance %.2f",
                  ExtremumKindName(pr.a.kind).data(), pr.distance);
    s << "<text x=\"" << Num(cx) << "\" y=\"" << Num(below + 30)
      << "\" text-anchor=\"middle\" font-size=\"11\" fill=\""
      << KindColour(pr.a.kind) << "\">" << buf << "</text>\n";
  }
}

}  // namespace

std::string RenderCompareSvg(const ComparePicture& p) {
  const Panels panels = LayOutPanels(p);
  const PairGrid grid = LayOutPairs(p, panels);
  std::ostringstream s;
  WriteHeader(s, p, grid.height);
  WritePanels(s, p, panels);
  WriteLegend(s, p, panels.a);
  WriteWarpLines(s, p, panels);
  std::vector<std::pair<double, std::string>> la, lb;
  for (const ComparePair& pr : p.pairs) {
    la.emplace_back(pr.a.time_s, pr.label);
    lb.emplace_back(pr.b.time_s, pr.label);
  }
  Markers(s, panels.a, p.a, la, "a");
  Markers(s, panels.b, p.b, lb, "b");
  WritePairFigures(s, p, grid);
  s << "</svg>\n";
  return s.str();
}

}  // namespace kinesphere
