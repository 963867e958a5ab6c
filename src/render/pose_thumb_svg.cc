// RenderPoseThumbSvg (kinesphere/summary_svg.h): a key pose as a list's
// thumbnail, the front view alone in a few elements.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "render/figure_svg.h"
#include "render/svg_text.h"

namespace kinesphere {

using internal::AllFinite;
using internal::KindColour;
using internal::SvgNum;
using P3 = std::array<double, 3>;

namespace {

constexpr double kElevation = 15 * M_PI / 180;  // as RenderFigureSvg's views

// The front view: screen-horizontal h, screen-up u (metres), depth.
void Front(const P3& q, double* h, double* u, double* depth) {
  *h = q[0];
  *u = q[1] * std::cos(kElevation) - q[2] * std::sin(kElevation);
  *depth = q[2];
}

}  // namespace

std::string RenderPoseThumbSvg(const SummaryPicture& p, double height_px) {
  const std::vector<SummaryKeyframe> kfs = internal::InTimeOrder(p.keyframes);
  std::ostringstream s;
  if (kfs.empty()) {
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"pose-figure "
         "pose-thumb\" width=\"20\" height=\"20\" viewBox=\"0 0 20 20\"></svg>";
    return s.str();
  }
  const SummaryKeyframe& k = kfs.front();
  const std::vector<const SummaryKeyframe*> one = {&k};
  const internal::StickFigure f =
      internal::PrepareStickFigure(k, internal::LowestPoint(one));
  const double pad = 2;
  const double h_lo = f.any ? f.h_lo[0] : 0, h_hi = f.any ? f.h_hi[0] : 0;
  const double u_lo = f.any ? std::min(0.0, f.u_lo[0]) : 0;
  const double u_hi = f.any ? f.u_hi[0] : 0;
  const double scale =
      std::max(height_px - 2 * pad, 8.0) / std::max(u_hi - u_lo, 1e-3);
  const double w = std::max(12.0, (h_hi - h_lo) * scale) + 2 * pad;
  const double h = (u_hi - u_lo) * scale + 2 * pad;
  const auto place = [&](const P3& q, double* x, double* y, double* d) {
    double hh, uu;
    Front(q, &hh, &uu, d);
    *x = pad + (hh - h_lo) * scale + (w - 2 * pad - (h_hi - h_lo) * scale) / 2;
    *y = pad + (u_hi - uu) * scale;
  };
  char tip[200];
  std::snprintf(tip, sizeof tip, "key-frame id %lld: %s at frame %d, %.3f s",
                static_cast<long long>(k.id), ExtremumKindName(k.kind).data(),
                k.frame, k.time_s);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"pose-figure "
       "pose-thumb "
    << ExtremumKindName(k.kind) << "\" width=\"" << SvgNum(w) << "\" height=\""
    << SvgNum(h) << "\" viewBox=\"0 0 " << SvgNum(w) << " " << SvgNum(h)
    << "\" role=\"img\"><title>" << tip;
  if (!p.body_note.empty())
    s << ". " << internal::EscapeXml(internal::SanitizeText(p.body_note));
  s << "</title>";
  if (f.hull.size() >= 3) {
    s << "<polygon points=\"";
    for (const P3& q : f.hull) {
      double x, y, d;
      place(q, &x, &y, &d);
      s << SvgNum(x) << "," << SvgNum(y) << " ";
    }
    s << "\" fill=\"#dcdcdc\"/>";
  }
  // The bones, split by depth into two paths.
  std::ostringstream front, back;
  const auto add = [&](const std::vector<P3>& pts,
                       const std::vector<std::pair<int, int>>& edges) {
    const int np = static_cast<int>(pts.size());
    for (const auto& [a, b] : edges) {
      if (a < 0 || b < 0 || a >= np || b >= np) continue;
      if (!AllFinite(pts[a]) || !AllFinite(pts[b])) continue;
      double x1, y1, d1, x2, y2, d2;
      place(pts[a], &x1, &y1, &d1);
      place(pts[b], &x2, &y2, &d2);
      ((d1 + d2) / 2 < -0.03 ? back : front)
          << "M" << SvgNum(x1) << " " << SvgNum(y1) << "L" << SvgNum(x2) << " "
          << SvgNum(y2);
    }
  };
  add(f.points, p.bones);
  add(f.points, f.edges);
  add(f.joints, p.joint_bones);
  if (p.bones.empty() && p.joint_bones.empty() && k.edges.empty())
    add(f.points, internal::NeighbourTree(one));
  const char* colour = KindColour(k.kind);
  const std::string b = back.str(), fr = front.str();
  if (!b.empty())
    s << "<path d=\"" << b << "\" stroke=\"" << colour
      << "\" stroke-opacity=\"0.4\" stroke-width=\"1.6\" "
         "stroke-linecap=\"round\" fill=\"none\"/>";
  if (!fr.empty())
    s << "<path d=\"" << fr << "\" stroke=\"" << colour
      << "\" stroke-width=\"1.6\" stroke-linecap=\"round\" fill=\"none\"/>";
  s << "</svg>";
  return s.str();
}

}  // namespace kinesphere
