// The kinesphere volume curve of a take (Hachimura): per frame, the body
// points are projected onto the floor plane (normal to the up axis); S_c is
// the area of their 2-D convex hull, H_b the extent along the up axis, and
// V = S_c * H_b the volume of the hull prism. With HullKind::k3d, V is the
// volume of the 3-D convex hull of the points instead (S_c and H_b are still
// reported).
//
// Pure functions of their inputs; thread-safe.
#ifndef KINESPHERE_VOLUME_H_
#define KINESPHERE_VOLUME_H_

#include <array>
#include <optional>
#include <string_view>
#include <vector>

#include "kinesphere/motion.h"

namespace kinesphere {

enum class HullKind { kPrism, k3d };
std::string_view HullKindName(HullKind h);  // "prism", "3d"
std::optional<HullKind> ParseHullKind(std::string_view name);

struct VolumeCurve {
  // One entry per frame. NaN where the frame has too few present points to
  // span a floor area (fewer than 3): such a frame has no volume.
  std::vector<double> volume_l;  // litres
  std::vector<double> area_m2;   // S_c, square metres
  std::vector<double> height_m;  // H_b, metres
  int frames_with_gaps = 0;      // frames where some point was missing
};

// Computes the curve over all frames of `motion` (its unit and up axis as
// stated in it).
VolumeCurve ComputeVolumeCurve(const Motion& motion,
                               HullKind hull = HullKind::kPrism);

// Area of the convex hull of 2-D points (any order, duplicates allowed).
// Fewer than 3 distinct points or collinear points give 0, never NaN.
double ConvexHullArea(std::vector<std::array<double, 2>> points);

// Indices into `points` of the convex hull's vertices, counter-clockwise,
// without collinear points (Andrew's monotone chain).
std::vector<int> ConvexHull2D(const std::vector<std::array<double, 2>>& points);

// Volume of the 3-D convex hull of `points` (Qhull). Degenerate sets (fewer
// than 4 points, coplanar) give 0.
double ConvexHullVolume(const std::vector<std::array<double, 3>>& points);

}  // namespace kinesphere

#endif  // KINESPHERE_VOLUME_H_
