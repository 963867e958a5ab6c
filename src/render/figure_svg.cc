// The stick figures of the summary pictures (render/figure_svg.h), and
// RenderFigureSvg (kinesphere/summary_svg.h): one figure alone.
#include "render/figure_svg.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>

#include "kinesphere/volume.h"
#include "render/svg_text.h"

namespace kinesphere::internal {
namespace {

using P3 = std::array<double, 3>;

constexpr double kElevation = 15 * M_PI / 180;  // the views look down by this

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

// One view placed on the page: where a point of the body goes.
struct Screen {
  int view;       // 0 front, 1 side (View::Project)
  double origin;  // screen x of h = 0
  double base;    // screen y of u = 0
  double scale;   // px per metre
  void Place(const P3& q, double* sx, double* sy, double* depth) const {
    double h, u;
    View::Project(view, q, &h, &u, depth);
    *sx = origin + h * scale;
    *sy = base - u * scale;
  }
};

// The figure's floor hull, shaded (none for fewer than 3 corners).
void DrawFloorHull(std::ostringstream& s, const StickFigure& f,
                   const Screen& screen) {
  if (f.hull.size() < 3) return;
  s << "<polygon class=\"floor-hull\" points=\"";
  for (const P3& q : f.hull) {
    double sx, sy, d;
    screen.Place(q, &sx, &sy, &d);
    s << SvgNum(sx) << "," << SvgNum(sy) << " ";
  }
  s << "\" fill=\"#d9d9d9\" stroke=\"#aaa\" stroke-width=\"1\"/>\n";
}

// The figure's bones (the picture's, its own, the joints' and `tree`),
// farthest first, those behind the body's middle lighter.
void DrawBones(std::ostringstream& s, const SummaryPicture& p,
               const StickFigure& f,
               const std::vector<std::pair<int, int>>& tree,
               const Screen& screen, const char* colour) {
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
      if (!AllFinite(pts[a]) || !AllFinite(pts[b])) continue;
      Seg g;
      double da, db;
      screen.Place(pts[a], &g.x1, &g.y1, &da);
      screen.Place(pts[b], &g.x2, &g.y2, &db);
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
    s << "<line x1=\"" << SvgNum(g.x1) << "\" y1=\"" << SvgNum(g.y1)
      << "\" x2=\"" << SvgNum(g.x2) << "\" y2=\"" << SvgNum(g.y2)
      << "\" stroke-width=\"" << g.width << "\"";
    if (g.depth < -0.03) s << " stroke-opacity=\"0.4\"";
    s << "/>\n";
  }
  s << "</g>\n";
}

// The points as dots of colour `dot`; in the front view each with its name
// as a tooltip.
void DrawDots(std::ostringstream& s, const SummaryPicture& p,
              const StickFigure& f, const Screen& screen, const char* dot) {
  for (std::size_t q = 0; q < f.points.size(); ++q) {
    if (!AllFinite(f.points[q])) continue;
    double sx, sy, d;
    screen.Place(f.points[q], &sx, &sy, &d);
    s << "<circle cx=\"" << SvgNum(sx) << "\" cy=\"" << SvgNum(sy)
      << "\" r=\"1.6\" fill=\"" << dot << "\"";
    if (screen.view == 0 && q < p.point_names.size()) {
      s << "><title>" << EscapeXml(SanitizeText(p.point_names[q]))
        << "</title></circle>\n";
    } else {
      s << "/>\n";
    }
  }
}

}  // namespace

double LowestPoint(const std::vector<const SummaryKeyframe*>& kfs) {
  double floor = std::numeric_limits<double>::infinity();
  for (const SummaryKeyframe* k : kfs) {
    for (const std::vector<P3>* set : {&k->points, &k->joints}) {
      for (const P3& q : *set) {
        if (AllFinite(q)) floor = std::min(floor, q[1]);
      }
    }
  }
  if (!std::isfinite(floor)) floor = 0;
  return floor;
}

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
        if (!AllFinite(p) || !AllFinite(q)) continue;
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

StickFigure PrepareStickFigure(const SummaryKeyframe& k, double floor) {
  StickFigure f;
  double xl = std::numeric_limits<double>::infinity(), xh = -xl;
  double zl = xl, zh = -xl;
  const auto extend = [&](const std::vector<P3>& v) {
    for (const P3& q : v) {
      if (!AllFinite(q)) continue;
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
    if (AllFinite(q)) floor_pts.push_back({q[0], q[2]});
  }
  for (int i : ConvexHull2D(floor_pts)) {
    f.hull.push_back({floor_pts[i][0], 0, floor_pts[i][1]});
  }
  for (int v = 0; v < 2; ++v) {
    f.h_lo[v] = f.u_lo[v] = std::numeric_limits<double>::infinity();
    f.h_hi[v] = f.u_hi[v] = -std::numeric_limits<double>::infinity();
    for (const std::vector<P3>* set : {&f.points, &f.joints, &f.hull}) {
      for (const P3& q : *set) {
        if (!AllFinite(q)) continue;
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

void DrawViews(std::ostringstream& s, const SummaryPicture& p,
               const StickFigure& f, ExtremumKind kind,
               const std::vector<std::pair<int, int>>& tree, double vx0,
               double top, const ViewFrame& vf) {
  const double scale = vf.scale;
  const double base = top + vf.u_hi * scale;  // screen y of u = 0
  const char* colour = KindColour(kind);
  const bool joined =
      !p.bones.empty() || !p.joint_bones.empty() || !f.edges.empty();
  for (int v = 0; v < 2; ++v) {
    const double origin =
        (v == 0 ? vx0 : vx0 + vf.view_w[0] + kViewGap) - vf.h_lo[v] * scale;
    const Screen screen{v, origin, base, scale};
    s << "<g class=\"" << (v == 0 ? "front" : "side") << "\">\n";
    DrawFloorHull(s, f, screen);
    DrawBones(s, p, f, tree, screen, colour);
    if (p.markers) DrawDots(s, p, f, screen, joined ? "#777" : colour);
    s << "</g>\n";
  }
}

std::vector<SummaryKeyframe> InTimeOrder(
    const std::vector<SummaryKeyframe>& kfs) {
  std::vector<SummaryKeyframe> out = kfs;
  std::stable_sort(out.begin(), out.end(),
                   [](const SummaryKeyframe& a, const SummaryKeyframe& b) {
                     return a.time_s < b.time_s;
                   });
  return out;
}

}  // namespace kinesphere::internal

namespace kinesphere {
namespace {

using internal::DrawViews;
using internal::EscapeXml;
using internal::InTimeOrder;
using internal::kViewGap;
using internal::LowestPoint;
using internal::NeighbourTree;
using internal::PrepareStickFigure;
using internal::SanitizeText;
using internal::StickFigure;
using internal::SvgNum;
using internal::ViewFrame;

}  // namespace

std::string RenderFigureSvg(const SummaryPicture& p, double height_px) {
  const std::vector<SummaryKeyframe> kfs = InTimeOrder(p.keyframes);
  std::ostringstream s;
  if (kfs.empty()) {
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"pose-figure\" "
         "width=\"40\" height=\"40\" viewBox=\"0 0 40 40\"></svg>\n";
    return s.str();
  }
  const SummaryKeyframe& k = kfs.front();
  std::vector<const SummaryKeyframe*> one = {&k};
  const StickFigure f = PrepareStickFigure(k, LowestPoint(one));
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
  std::vector<std::pair<int, int>> tree;
  if (p.bones.empty() && p.joint_bones.empty() && k.edges.empty())
    tree = NeighbourTree(one);
  char tip[200];
  std::snprintf(tip, sizeof tip, "key-frame id %lld: %s at frame %d, %.3f s",
                static_cast<long long>(k.id), ExtremumKindName(k.kind).data(),
                k.frame, k.time_s);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"pose-figure "
    << ExtremumKindName(k.kind) << "\" width=\"" << SvgNum(w) << "\" height=\""
    << SvgNum(h) << "\" viewBox=\"0 0 " << SvgNum(w) << " " << SvgNum(h)
    << "\" role=\"img\">\n<title>" << tip;
  if (!p.body_note.empty()) s << ". " << EscapeXml(SanitizeText(p.body_note));
  s << "</title>\n";
  DrawViews(s, p, f, k.kind, tree, pad, pad, vf);
  s << "</svg>\n";
  return s.str();
}

}  // namespace kinesphere
