// RenderSummarySvg (kinesphere/summary_svg.h).
//
// The page is laid out top to bottom: header (title, facts, legend), the
// volume plot (markers and their numbers placed clear of the curve), the
// figures heading, then a grid of cells, one per drawn key-frame, each with
// a front and a side view. Every text goes through Page::Text, which records
// its box; the layout keeps the boxes apart by construction (rows, cells
// sized to their texts) or by search (the numbers on the curve).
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

using P3 = std::array<double, 3>;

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
constexpr double kViewGap = 14;  // between the front and the side view
constexpr double kLinePx = 15;   // line pitch of the cell labels
constexpr double kElevation = 15 * M_PI / 180;  // the views look down by this
constexpr const char* kMaxColour = "#d62728";
constexpr const char* kMinColour = "#1f77b4";
constexpr const char* kOtherColour = "#999";
constexpr const char* kNoteColour = "#a04000";

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", std::fabs(x) < 0.05 ? 0.0 : x);
  return buf;
}

const char* Colour(ExtremumKind k) {
  return k == ExtremumKind::kMax ? kMaxColour : kMinColour;
}

bool Finite(const P3& q) {
  return std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
}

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
    out << "<text x=\"" << Num(x) << "\" y=\"" << Num(y) << "\"";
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

// Triangle pointing up (max) or down (min) with its base on y = base.
std::string Triangle(double x, double base, ExtremumKind k) {
  const double d = k == ExtremumKind::kMax ? -1 : 1;  // apex direction
  return Num(x - kMarkerHalf) + "," + Num(base) + " " + Num(x + kMarkerHalf) +
         "," + Num(base) + " " + Num(x) + "," + Num(base + d * kMarkerHeight);
}

// The picture's key-frames in time order, and which of them are drawn.
struct Chosen {
  std::vector<SummaryKeyframe> all;  // time order
  std::vector<int> drawn;            // indices into `all`, time order
};

Chosen Choose(const SummaryPicture& p) {
  Chosen c;
  c.all = p.keyframes;
  std::stable_sort(c.all.begin(), c.all.end(),
                   [](const SummaryKeyframe& a, const SummaryKeyframe& b) {
                     return a.time_s < b.time_s;
                   });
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

// ----- Figures.

// One view of the body: screen-horizontal h and screen-up u in metres,
// relative to the key-frame's floor centre, and a depth (larger = nearer).
struct View {
  static void Project(int view, const P3& q, double* h, double* u,
                      double* depth) {
    const double ce = std::cos(kElevation), se = std::sin(kElevation);
    if (view == 0) {  // front: the viewer at +z, looking down
      *h = q[0];
      *u = q[1] * ce - q[2] * se;
      *depth = q[2];
    } else {  // the performer's right side: the viewer at -x
      *h = q[2];
      *u = q[1] * ce + q[0] * se;
      *depth = -q[0];
    }
  }
};

// The nearest-neighbour tree of the points (Kruskal on the median distance
// of each pair over up to 15 of the key-frames).
std::vector<std::pair<int, int>> NeighbourTree(
    const std::vector<const SummaryKeyframe*>& kfs) {
  std::size_t n = 0;
  for (const SummaryKeyframe* k : kfs) n = std::max(n, k->points.size());
  if (n < 2 || n > 400) return {};
  std::vector<const SummaryKeyframe*> sample;
  const std::size_t step = std::max<std::size_t>(1, (kfs.size() + 14) / 15);
  for (std::size_t i = 0; i < kfs.size(); i += step) sample.push_back(kfs[i]);
  struct Pair {
    double d;
    int a, b;
  };
  std::vector<Pair> pairs;
  std::vector<double> ds;
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      ds.clear();
      for (const SummaryKeyframe* k : sample) {
        if (b >= k->points.size()) continue;
        const P3& p = k->points[a];
        const P3& q = k->points[b];
        if (!Finite(p) || !Finite(q)) continue;
        ds.push_back(std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
      }
      if (ds.empty()) continue;
      std::nth_element(ds.begin(), ds.begin() + ds.size() / 2, ds.end());
      pairs.push_back(
          {ds[ds.size() / 2], static_cast<int>(a), static_cast<int>(b)});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
    return x.d < y.d ||
           (x.d == y.d && (x.a < y.a || (x.a == y.a && x.b < y.b)));
  });
  std::vector<int> root(n);
  std::iota(root.begin(), root.end(), 0);
  const auto find = [&](int i) {
    while (root[i] != i) i = root[i] = root[root[i]];
    return i;
  };
  std::vector<std::pair<int, int>> tree;
  for (const Pair& e : pairs) {
    const int ra = find(e.a), rb = find(e.b);
    if (ra == rb) continue;
    root[ra] = rb;
    tree.emplace_back(e.a, e.b);
  }
  return tree;
}

// A key-frame made ready to draw: its points relative to its floor centre,
// its floor hull, and the extent of each view.
struct Figure {
  std::vector<P3> points, joints;
  std::vector<std::pair<int, int>> edges;  // the key-frame's own bones
  std::vector<P3> hull;                    // floor polygon, counter-clockwise
  // Per view: h extent and u extent, metres.
  double h_lo[2], h_hi[2], u_lo[2], u_hi[2];
  bool any = false;
};

Figure Prepare(const SummaryKeyframe& k, double floor) {
  Figure f;
  double xl = std::numeric_limits<double>::infinity(), xh = -xl;
  double zl = xl, zh = -xl;
  const auto extend = [&](const std::vector<P3>& v) {
    for (const P3& q : v) {
      if (!Finite(q)) continue;
      xl = std::min(xl, q[0]), xh = std::max(xh, q[0]);
      zl = std::min(zl, q[2]), zh = std::max(zh, q[2]);
    }
  };
  extend(k.points);
  if (!(xh >= xl)) extend(k.joints);
  const double cx = xh >= xl ? (xl + xh) / 2 : 0;
  const double cz = zh >= zl ? (zl + zh) / 2 : 0;
  const auto rel = [&](const P3& q) -> P3 {
    return {q[0] - cx, q[1] - floor, q[2] - cz};
  };
  for (const P3& q : k.points) f.points.push_back(rel(q));
  for (const P3& q : k.joints) f.joints.push_back(rel(q));
  f.edges = k.edges;
  std::vector<std::array<double, 2>> floor_pts;
  for (const P3& q : f.points) {
    if (Finite(q)) floor_pts.push_back({q[0], q[2]});
  }
  for (int i : ConvexHull2D(floor_pts)) {
    f.hull.push_back({floor_pts[i][0], 0, floor_pts[i][1]});
  }
  for (int v = 0; v < 2; ++v) {
    f.h_lo[v] = f.u_lo[v] = std::numeric_limits<double>::infinity();
    f.h_hi[v] = f.u_hi[v] = -std::numeric_limits<double>::infinity();
    for (const std::vector<P3>* set : {&f.points, &f.joints, &f.hull}) {
      for (const P3& q : *set) {
        if (!Finite(q)) continue;
        double h, u, d;
        View::Project(v, q, &h, &u, &d);
        f.h_lo[v] = std::min(f.h_lo[v], h), f.h_hi[v] = std::max(f.h_hi[v], h);
        f.u_lo[v] = std::min(f.u_lo[v], u), f.u_hi[v] = std::max(f.u_hi[v], u);
        f.any = true;
      }
    }
  }
  return f;
}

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

// Where a figure's views go: one scale for all figures of a page, the
// extent of each view, the top of the views (the highest point's u).
struct ViewFrame {
  double scale;  // px per metre
  double h_lo[2];
  double view_w[2];
  double u_hi;
};

// The front and the side view of figure `f`, side by side from x = vx0,
// their highest point at y = top.
void DrawViews(std::ostringstream& s, const SummaryPicture& p, const Figure& f,
               ExtremumKind kind, const std::vector<std::pair<int, int>>& tree,
               double vx0, double top, const ViewFrame& vf) {
  const double scale = vf.scale;
  const double* h_lo = vf.h_lo;
  const double* view_w = vf.view_w;
  const double base = top + vf.u_hi * scale;  // screen y of u = 0
  const char* colour = Colour(kind);
  const bool joined =
      !p.bones.empty() || !p.joint_bones.empty() || !f.edges.empty();
  for (int v = 0; v < 2; ++v) {
    const double origin =
        (v == 0 ? vx0 : vx0 + view_w[0] + kViewGap) - h_lo[v] * scale;
    const auto screen = [&](const P3& q, double* sx, double* sy,
                            double* depth) {
      double h, u;
      View::Project(v, q, &h, &u, depth);
      *sx = origin + h * scale;
      *sy = base - u * scale;
    };
    s << "<g class=\"" << (v == 0 ? "front" : "side") << "\">\n";
    if (f.hull.size() >= 3) {
      s << "<polygon class=\"floor-hull\" points=\"";
      for (const P3& q : f.hull) {
        double sx, sy, d;
        screen(q, &sx, &sy, &d);
        s << Num(sx) << "," << Num(sy) << " ";
      }
      s << "\" fill=\"#d9d9d9\" stroke=\"#aaa\" stroke-width=\"1\"/>\n";
    }
    struct Seg {
      double depth, x1, y1, x2, y2, width;
    };
    std::vector<Seg> segs;
    const auto add = [&](const std::vector<P3>& pts,
                         const std::vector<std::pair<int, int>>& edges,
                         double width) {
      const int np = static_cast<int>(pts.size());
      for (const auto& [a, b] : edges) {
        if (a < 0 || b < 0 || a >= np || b >= np) continue;
        if (!Finite(pts[a]) || !Finite(pts[b])) continue;
        Seg g;
        double da, db;
        screen(pts[a], &g.x1, &g.y1, &da);
        screen(pts[b], &g.x2, &g.y2, &db);
        g.depth = (da + db) / 2;
        g.width = width;
        segs.push_back(g);
      }
    };
    add(f.points, p.bones, 2);
    add(f.points, f.edges, 2);
    add(f.joints, p.joint_bones, 2.2);
    add(f.points, tree, 1.2);
    std::stable_sort(segs.begin(), segs.end(), [](const Seg& a, const Seg& b) {
      return a.depth < b.depth;
    });
    s << "<g stroke=\"" << colour << "\" stroke-linecap=\"round\">\n";
    for (const Seg& g : segs) {
      s << "<line x1=\"" << Num(g.x1) << "\" y1=\"" << Num(g.y1) << "\" x2=\""
        << Num(g.x2) << "\" y2=\"" << Num(g.y2) << "\" stroke-width=\""
        << g.width << "\"";
      if (g.depth < -0.03) s << " stroke-opacity=\"0.4\"";
      s << "/>\n";
    }
    s << "</g>\n";
    if (p.markers) {
      const char* dot = joined ? "#777" : colour;
      for (std::size_t q = 0; q < f.points.size(); ++q) {
        if (!Finite(f.points[q])) continue;
        double sx, sy, d;
        screen(f.points[q], &sx, &sy, &d);
        s << "<circle cx=\"" << Num(sx) << "\" cy=\"" << Num(sy)
          << "\" r=\"1.6\" fill=\"" << dot << "\"";
        if (v == 0 && q < p.point_names.size()) {
          s << "><title>" << EscapeXml(SanitizeText(p.point_names[q]))
            << "</title></circle>\n";
        } else {
          s << "/>\n";
        }
      }
    }
    s << "</g>\n";
  }
}

}  // namespace

std::string RenderSummarySvg(const SummaryPicture& p) {
  const Chosen chosen = Choose(p);
  const std::vector<SummaryKeyframe>& kfs = chosen.all;
  std::vector<bool> is_drawn(kfs.size(), false);
  for (int i : chosen.drawn) is_drawn[i] = true;
  const double fps = p.fps > 0 ? p.fps : 1;
  const int n = static_cast<int>(p.volume_l.size());
  const std::size_t hidden = kfs.size() - chosen.drawn.size();
  Page page;
  std::ostringstream& s = page.out;

  // ----- Header: title, facts, legend.
  const std::string title = SanitizeText(p.title);
  const std::string shown_title =
      FitText(title, 16, kUsableWidth, /*keep_end=*/true);
  std::string facts;
  {
    char buf[200];
    // As the tables say it (util/text_output.h).
    facts = internal::Count(n, "frame") + " at " + internal::FpsText(p.fps) +
            " fps (" + internal::DurationText(n, p.fps) + " s), " +
            internal::Count(static_cast<long long>(kfs.size()), "key-frame");
    if (hidden > 0) {
      std::snprintf(buf, sizeof buf, "; the %zu most prominent are drawn",
                    chosen.drawn.size());
      facts += buf;
    }
  }
  struct LegendItem {
    const char* what;
    std::string text;
  };
  std::vector<LegendItem> legend = {{"max", "maximum of volume"},
                                    {"min", "minimum of volume"}};
  if (hidden > 0) legend.push_back({"other", "key-frame not drawn"});
  double legend_w = 0;
  for (const LegendItem& it : legend) {
    legend_w += 16 + TextWidth(it.text, 12) + 18;
  }
  legend_w -= 18;
  const double facts_y = 50;
  const bool legend_beside =
      kMarginLeft + TextWidth(facts, 12) + 24 + legend_w <=
      kWidth - kMarginRight;
  const double legend_y = legend_beside ? facts_y : facts_y + 20;
  const double plot_top = legend_y + 22;
  const double plot_bottom = plot_top + kPlotHeight;

  // ----- Curve ranges.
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
  // [vlo, vhi] fills the plot less kPlotPad at either end.
  const double litre_px = (kPlotHeight - 2 * kPlotPad) / (vhi - vlo);
  const double dom_lo = vlo - kPlotPad / litre_px;
  const double dom_hi = vhi + kPlotPad / litre_px;
  const double ystep = NiceStep(dom_hi - dom_lo, 6);
  double duration = n > 1 ? (n - 1) / fps : 0;
  for (const SummaryKeyframe& k : kfs) duration = std::max(duration, k.time_s);
  if (!(duration > 0)) duration = 1;
  const double xstep = NiceStep(duration, 10);
  const double x1 = std::ceil(duration / xstep - 1e-9) * xstep;
  const double plot_w = kUsableWidth;
  auto px = [&](double t) { return kMarginLeft + t / x1 * plot_w; };
  auto py = [&](double v) { return plot_bottom - (v - dom_lo) * litre_px; };

  // ----- Figure layout: one scale for every figure.
  std::vector<const SummaryKeyframe*> drawn;
  for (int i : chosen.drawn) drawn.push_back(&kfs[i]);
  double floor = std::numeric_limits<double>::infinity();
  for (const SummaryKeyframe* k : drawn) {
    for (const std::vector<P3>* set : {&k->points, &k->joints}) {
      for (const P3& q : *set) {
        if (Finite(q)) floor = std::min(floor, q[1]);
      }
    }
  }
  if (!std::isfinite(floor)) floor = 0;
  std::vector<Figure> figs;
  double h_lo[2] = {0, 0}, h_hi[2] = {0, 0}, u_lo = 0, u_hi = 0;
  for (const SummaryKeyframe* k : drawn) {
    figs.push_back(Prepare(*k, floor));
    const Figure& f = figs.back();
    if (!f.any) continue;
    for (int v = 0; v < 2; ++v) {
      h_lo[v] = std::min(h_lo[v], f.h_lo[v]);
      h_hi[v] = std::max(h_hi[v], f.h_hi[v]);
      u_lo = std::min(u_lo, f.u_lo[v]);
      u_hi = std::max(u_hi, f.u_hi[v]);
    }
  }
  const double body_h = std::max(u_hi - u_lo, 1e-3);
  double scale = kFigurePx / body_h;  // px per metre
  const double views_w = (h_hi[0] - h_lo[0]) + (h_hi[1] - h_lo[1]);
  const double max_views_px = kUsableWidth - 2 * kCellPad - kViewGap;
  if (views_w * scale > max_views_px) scale = max_views_px / views_w;
  const double view_w[2] = {std::max(20.0, (h_hi[0] - h_lo[0]) * scale),
                            std::max(20.0, (h_hi[1] - h_lo[1]) * scale)};
  std::vector<std::array<std::string, 3>> lines;
  double label_w = 0;
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    lines.push_back(CellLines(*drawn[i], static_cast<int>(i) + 1));
    label_w = std::max({label_w, TextWidth(lines.back()[0], 12),
                        TextWidth(lines.back()[1], 11),
                        TextWidth(lines.back()[2], 11)});
  }
  const double cell_w = std::min(
      kUsableWidth,
      std::max(view_w[0] + kViewGap + view_w[1], label_w) + 2 * kCellPad);
  const int per_row = std::max(
      1, static_cast<int>((kUsableWidth + kCellGap) / (cell_w + kCellGap)));
  const double figure_px = body_h * scale;
  const double cell_h = kCellPad + figure_px + 8 + 3 * kLinePx + kCellPad;
  const int rows = static_cast<int>((drawn.size() + per_row - 1) / per_row);

  // Figures heading: wrapped text, then the scale bar and the body note.
  const double bar_m = BarMetres(scale, 120);
  char bar_label[32];
  std::snprintf(bar_label, sizeof bar_label, "%g m", bar_m);
  std::string heading;
  {
    char buf[160];
    if (hidden > 0) {
      std::snprintf(buf, sizeof buf,
                    "The %zu most prominent of the %zu key-frames",
                    drawn.size(), kfs.size());
    } else {
      std::snprintf(buf, sizeof buf, "The %zu key-frames", drawn.size());
    }
    heading = std::string(buf) +
              " in time order, from the front and from the performer's "
              "right, seen from 15\xC2\xB0 above, standing on the floor "
              "hull whose area the volume measures (shaded). Bones behind "
              "the body's middle are lighter.";
  }
  const double bar_space = 60 + TextWidth(bar_label, 12) + 8;
  const std::vector<std::string> heading_lines =
      WrapText(heading, 12, kUsableWidth - bar_space);
  const std::vector<std::string> note_lines =
      WrapText(SanitizeText(p.body_note), 12, kUsableWidth);
  const double heading_top = plot_bottom + 62;
  double figures_top = heading_top + kLinePx * heading_lines.size() +
                       kLinePx * note_lines.size() + 10;
  const double height = drawn.empty()
                            ? plot_bottom + 70
                            : figures_top + rows * (cell_h + kCellGap) + 20;

  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth
    << "\" height=\"" << Num(height) << "\" viewBox=\"0 0 " << kWidth << " "
    << Num(height) << "\" font-family=\"" << kSvgFontFamily
    << "\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<g class=\"title\"><title>" << EscapeXml(title) << "</title>\n";
  page.Text(kMarginLeft, 28, shown_title, 16, Anchor::kStart,
            "font-weight=\"bold\"");
  s << "</g>\n";
  page.Text(kMarginLeft, facts_y, facts, 12, Anchor::kStart, "fill=\"#555\"");
  {
    s << "<g class=\"legend\">\n";
    double x = kWidth - kMarginRight - legend_w;
    for (const LegendItem& it : legend) {
      const std::string what = it.what;
      if (what == "other") {
        s << "<circle cx=\"" << Num(x + 6) << "\" cy=\"" << Num(legend_y - 4)
          << "\" r=\"3\" fill=\"" << kOtherColour << "\"/>\n";
      } else {
        const ExtremumKind k =
            what == "max" ? ExtremumKind::kMax : ExtremumKind::kMin;
        const double base =
            k == ExtremumKind::kMax ? legend_y + 1 : legend_y - 9;
        s << "<polygon points=\"" << Triangle(x + 6, base, k) << "\" fill=\""
          << Colour(k) << "\"/>\n";
      }
      page.Text(x + 16, legend_y, it.text, 12, Anchor::kStart);
      x += 16 + TextWidth(it.text, 12) + 18;
    }
    s << "</g>\n";
  }

  // ----- Axes, grid, ticks.
  struct Tick {
    double at;
    std::string label;
  };
  std::vector<Tick> vticks, tticks;
  for (double v = std::ceil(dom_lo / ystep - 1e-9) * ystep;
       v <= dom_hi + ystep * 1e-6; v += ystep) {
    if (v < -ystep * 1e-6 && vlo >= 0) continue;  // no negative litres
    vticks.push_back({py(v), TickLabel(v, ystep)});
  }
  for (double t = 0; t <= x1 + xstep * 1e-6; t += xstep) {
    tticks.push_back({px(t), TickLabel(t, xstep)});
  }
  s << "<g class=\"axes\" stroke=\"#000\" stroke-width=\"1\">\n";
  for (const Tick& t : vticks) {
    s << "<line x1=\"" << kMarginLeft << "\" y1=\"" << Num(t.at) << "\" x2=\""
      << Num(kMarginLeft + plot_w) << "\" y2=\"" << Num(t.at)
      << "\" stroke=\"#e5e5e5\"/>\n"
      << "<line x1=\"" << kMarginLeft - 5 << "\" y1=\"" << Num(t.at)
      << "\" x2=\"" << kMarginLeft << "\" y2=\"" << Num(t.at) << "\"/>\n";
  }
  for (const Tick& t : tticks) {
    s << "<line x1=\"" << Num(t.at) << "\" y1=\"" << Num(plot_top) << "\" x2=\""
      << Num(t.at) << "\" y2=\"" << Num(plot_bottom)
      << "\" stroke=\"#f0f0f0\"/>\n"
      << "<line x1=\"" << Num(t.at) << "\" y1=\"" << Num(plot_bottom)
      << "\" x2=\"" << Num(t.at) << "\" y2=\"" << Num(plot_bottom + 5)
      << "\"/>\n";
  }
  s << "<rect x=\"" << kMarginLeft << "\" y=\"" << Num(plot_top)
    << "\" width=\"" << Num(plot_w) << "\" height=\"" << kPlotHeight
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
  s << "<text transform=\"rotate(-90 22 " << Num(plot_top + kPlotHeight / 2)
    << ")\" x=\"22\" y=\"" << Num(plot_top + kPlotHeight / 2)
    << "\" text-anchor=\"middle\">volume (L)</text>\n";

  // ----- The curve, broken at NaN.
  Envelope env;
  env.left = kMarginLeft;
  env.top.assign(static_cast<std::size_t>(plot_w) + 1,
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
    const double x = px(i / fps), y = py(v);
    s << (pen_down ? "L" : "M") << Num(x) << " " << Num(y) << " ";
    if (pen_down) {
      env.AddSegment(last_x, last_y, x, y);
    } else {
      env.Add(x, y);
    }
    last_x = x, last_y = y;
    pen_down = true;
  }
  s << "\"/>\n";

  // ----- Key-frames not drawn: grey dots on the curve.
  for (std::size_t i = 0; i < kfs.size(); ++i) {
    if (is_drawn[i] || !std::isfinite(kfs[i].volume_l)) continue;
    s << "<circle class=\"kf-other\" cx=\"" << Num(px(kfs[i].time_s))
      << "\" cy=\"" << Num(py(kfs[i].volume_l)) << "\" r=\"2.2\" fill=\""
      << kOtherColour << "\"/>\n";
  }

  // ----- Markers: just outside the curve (above a maximum, below a
  // minimum), clear of the line over the triangle's width.
  std::vector<Box> marker_boxes;
  for (std::size_t j = 0; j < drawn.size(); ++j) {
    const SummaryKeyframe& k = *drawn[j];
    const bool is_max = k.kind == ExtremumKind::kMax;
    const double x = px(k.time_s);
    const double y = std::isfinite(k.volume_l) ? py(k.volume_l) : plot_bottom;
    double base;
    if (is_max) {
      base = std::min(y, env.Top(x - kMarkerHalf, x + kMarkerHalf)) - 1;
      base = std::max(base, plot_top + kMarkerHeight + 1);
      marker_boxes.push_back(
          {x - kMarkerHalf, base - kMarkerHeight, x + kMarkerHalf, base});
    } else {
      base = std::max(y, env.Bottom(x - kMarkerHalf, x + kMarkerHalf)) + 1;
      base = std::min(base, plot_bottom - kMarkerHeight - 1);
      marker_boxes.push_back(
          {x - kMarkerHalf, base, x + kMarkerHalf, base + kMarkerHeight});
    }
    char tip[200];
    std::snprintf(tip, sizeof tip,
                  "#%zu, id %lld: %s at frame %d, %.2f s, %.1f L", j + 1,
                  static_cast<long long>(k.id), ExtremumKindName(k.kind).data(),
                  k.frame, k.time_s, k.volume_l);
    s << "<polygon class=\"kf-marker " << (is_max ? "max" : "min")
      << "\" points=\"" << Triangle(x, base, k.kind) << "\" fill=\""
      << Colour(k.kind) << "\"><title>" << tip << "</title></polygon>\n";
  }

  // ----- Numbers, most prominent first: the first free place of up to
  // three rows beyond the marker, clear of the curve, the markers and every
  // number placed before.
  {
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
      const double x = px(k.time_s);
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
        if (b.y0 < plot_top + 1 || b.y1 > plot_bottom - 1 ||
            b.x0 < kMarginLeft || b.x1 > kMarginLeft + plot_w) {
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
                      Colour(k.kind));
        page.Text(x, baseline, label, kLabelPx, Anchor::kMiddle, attrs);
        break;
      }
    }
  }

  // ----- Figures.
  if (!drawn.empty()) {
    double y = heading_top;
    for (std::size_t i = 0; i < heading_lines.size(); ++i, y += kLinePx) {
      page.Text(kMarginLeft, y, heading_lines[i], 12, Anchor::kStart,
                i == 0 ? "class=\"figures-heading\"" : "");
    }
    for (const std::string& line : note_lines) {
      page.Text(
          kMarginLeft, y, line, 12, Anchor::kStart,
          std::string("class=\"body-note\" fill=\"") + kNoteColour + "\"");
      y += kLinePx;
    }
    // The scale bar, right-aligned on the heading's first line.
    const double bar_px = bar_m * scale;
    const double bx1 = kWidth - kMarginRight - TextWidth(bar_label, 12) - 6;
    s << "<line class=\"scale-bar\" x1=\"" << Num(bx1 - bar_px) << "\" y1=\""
      << Num(heading_top - 4) << "\" x2=\"" << Num(bx1) << "\" y2=\""
      << Num(heading_top - 4) << "\" stroke=\"#000\" stroke-width=\"2\"/>\n";
    page.Text(kWidth - kMarginRight, heading_top, bar_label, 12, Anchor::kEnd);
  }
  std::vector<std::pair<int, int>> tree;
  bool joined = !p.bones.empty() || !p.joint_bones.empty();
  for (const SummaryKeyframe* k : drawn) joined = joined || !k->edges.empty();
  if (!joined) tree = NeighbourTree(drawn);
  const double grid_gap =
      per_row > 1 ? std::min(3 * kCellGap,
                             (kUsableWidth - per_row * cell_w) / (per_row - 1))
                  : 0;
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    const SummaryKeyframe& k = *drawn[i];
    const Figure& f = figs[i];
    const int row = static_cast<int>(i) / per_row;
    const int col = static_cast<int>(i) % per_row;
    const double x0 = kMarginLeft + col * (cell_w + grid_gap);
    const double y0 = figures_top + row * (cell_h + kCellGap);
    const char* colour = Colour(k.kind);
    char tip[240];
    std::snprintf(tip, sizeof tip,
                  "#%zu, key-frame id %lld: %s at frame %d, %.3f s; "
                  "%.1f L = %.3f m\xC2\xB2 floor hull x %.3f m height",
                  i + 1, static_cast<long long>(k.id),
                  ExtremumKindName(k.kind).data(), k.frame, k.time_s,
                  k.volume_l, k.area_m2, k.height_m);
    s << "<g class=\"figure " << ExtremumKindName(k.kind) << "\">\n<title>"
      << tip << "</title>\n"
      << "<rect x=\"" << Num(x0) << "\" y=\"" << Num(y0) << "\" width=\""
      << Num(cell_w) << "\" height=\"" << Num(cell_h)
      << "\" rx=\"4\" fill=\"#fafafa\" stroke=\"#e8e8e8\"/>\n";
    const double views_px = view_w[0] + kViewGap + view_w[1];
    const double vx0 = x0 + (cell_w - views_px) / 2;
    DrawViews(s, p, f, k.kind, tree, vx0, y0 + kCellPad,
              {scale, {h_lo[0], h_lo[1]}, {view_w[0], view_w[1]}, u_hi});
    const double cx = x0 + cell_w / 2;
    const double ty = y0 + kCellPad + figure_px + 8 + kSvgAscent * 12;
    page.Text(cx, ty, lines[i][0], 12, Anchor::kMiddle, "font-weight=\"bold\"");
    page.Text(cx, ty + kLinePx, lines[i][1], 11, Anchor::kMiddle,
              "fill=\"#333\"");
    page.Text(cx, ty + 2 * kLinePx, lines[i][2], 11, Anchor::kMiddle,
              std::string("fill=\"") + colour + "\"");
    s << "</g>\n";
  }
  s << "</svg>\n";
  return s.str();
}

std::string RenderFigureSvg(const SummaryPicture& p, double height_px) {
  const Chosen chosen = Choose(p);
  std::ostringstream s;
  if (chosen.all.empty()) {
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"pose-figure\" "
         "width=\"40\" height=\"40\" viewBox=\"0 0 40 40\"></svg>\n";
    return s.str();
  }
  const SummaryKeyframe& k = chosen.all.front();
  double floor = std::numeric_limits<double>::infinity();
  for (const std::vector<P3>* set : {&k.points, &k.joints}) {
    for (const P3& q : *set) {
      if (Finite(q)) floor = std::min(floor, q[1]);
    }
  }
  if (!std::isfinite(floor)) floor = 0;
  const Figure f = Prepare(k, floor);
  ViewFrame vf{};
  double u_lo = 0, u_hi = 0;
  for (int v = 0; v < 2; ++v) {
    vf.h_lo[v] = f.any ? f.h_lo[v] : 0;
    const double w = f.any ? f.h_hi[v] - f.h_lo[v] : 0;
    vf.view_w[v] = w;
    if (f.any)
      u_lo = std::min(u_lo, f.u_lo[v]), u_hi = std::max(u_hi, f.u_hi[v]);
  }
  const double body_h = std::max(u_hi - u_lo, 1e-3);
  vf.scale = std::max(height_px, 10.0) / body_h;
  vf.u_hi = u_hi;
  for (int v = 0; v < 2; ++v)
    vf.view_w[v] = std::max(20.0, vf.view_w[v] * vf.scale);
  const double pad = 4;
  const double w = vf.view_w[0] + kViewGap + vf.view_w[1] + 2 * pad;
  const double h = body_h * vf.scale + 2 * pad;
  std::vector<const SummaryKeyframe*> one = {&k};
  std::vector<std::pair<int, int>> tree;
  if (p.bones.empty() && p.joint_bones.empty() && k.edges.empty())
    tree = NeighbourTree(one);
  char tip[200];
  std::snprintf(tip, sizeof tip, "key-frame id %lld: %s at frame %d, %.3f s",
                static_cast<long long>(k.id), ExtremumKindName(k.kind).data(),
                k.frame, k.time_s);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"pose-figure "
    << ExtremumKindName(k.kind) << "\" width=\"" << Num(w) << "\" height=\""
    << Num(h) << "\" viewBox=\"0 0 " << Num(w) << " " << Num(h)
    << "\" role=\"img\">\n<title>" << tip;
  if (!p.body_note.empty()) s << ". " << EscapeXml(SanitizeText(p.body_note));
  s << "</title>\n";
  DrawViews(s, p, f, k.kind, tree, pad, pad, vf);
  s << "</svg>\n";
  return s.str();
}

}  // namespace kinesphere
