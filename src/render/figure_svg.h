// The stick figures of the summary pictures (internal): a key-frame's body
// made ready to draw (its points relative to its floor centre, its floor
// hull, the extent of each view), and its front and side views drawn at a
// given scale. RenderSummarySvg draws one cell of views per drawn
// key-frame, all at one scale; RenderFigureSvg (figure_svg.cc) draws one
// alone.
//
// Pure functions; thread-safe.
#ifndef KINESPHERE_RENDER_FIGURE_SVG_H_
#define KINESPHERE_RENDER_FIGURE_SVG_H_

#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/keyframes.h"
#include "kinesphere/summary_svg.h"

namespace kinesphere::internal {

inline constexpr double kViewGap = 14;  // between the front and the side view
inline constexpr const char* kMaxColour = "#d62728";
inline constexpr const char* kMinColour = "#1f77b4";
inline constexpr const char* kSlopeColour = "#2ca02c";

// "%.1f" of `x`, 0.0 when |x| < 0.05 (never "-0.0"): every coordinate and
// length the summary pictures write.
inline std::string SvgNum(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", std::fabs(x) < 0.05 ? 0.0 : x);
  return buf;
}

// Red for a maximum, blue for a minimum, green for a slope.
inline const char* KindColour(ExtremumKind k) {
  return k == ExtremumKind::kMax   ? kMaxColour
         : k == ExtremumKind::kMin ? kMinColour
                                   : kSlopeColour;
}

// False for a missing point (a non-finite coordinate).
inline bool AllFinite(const std::array<double, 3>& q) {
  return std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
}

// `kfs` in time order (stable: ties keep their order): the order a
// picture draws its key-frames in.
std::vector<SummaryKeyframe> InTimeOrder(
    const std::vector<SummaryKeyframe>& kfs);

// The floor the figures of `kfs` stand on: the lowest y of their present
// points and joints, 0 when none is present.
double LowestPoint(const std::vector<const SummaryKeyframe*>& kfs);

// The nearest-neighbour tree of the points (Kruskal on the median distance
// of each pair over up to 15 of the key-frames), for bodies without bones;
// none for fewer than 2 or more than 400 points.
std::vector<std::pair<int, int>> NeighbourTree(
    const std::vector<const SummaryKeyframe*>& kfs);

// A key-frame made ready to draw: its points relative to its floor centre,
// its floor hull, and the extent of each view.
struct StickFigure {
  std::vector<std::array<double, 3>> points, joints;
  std::vector<std::pair<int, int>> edges;  // the key-frame's own bones
  // Floor polygon, counter-clockwise.
  std::vector<std::array<double, 3>> hull;
  // Per view (0 front, 1 side): h extent and u extent, metres.
  double h_lo[2], h_hi[2], u_lo[2], u_hi[2];
  bool any = false;  // some point, joint or hull corner is present
};

// `k` standing on the floor at height `floor`.
StickFigure PrepareStickFigure(const SummaryKeyframe& k, double floor);

// Where a figure's views go: one scale for all figures of a page, the
// extent of each view, the top of the views (the highest point's u).
struct ViewFrame {
  double scale;  // px per metre
  double h_lo[2];
  double view_w[2];
  double u_hi;
};

// The front and the side view of figure `f`, side by side from x = vx0,
// their highest point at y = top, in `kind`'s colour; `tree` joins the
// points of a body without bones (NeighbourTree).
void DrawViews(std::ostringstream& s, const SummaryPicture& p,
               const StickFigure& f, ExtremumKind kind,
               const std::vector<std::pair<int, int>>& tree, double vx0,
               double top, const ViewFrame& vf);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_RENDER_FIGURE_SVG_H_
