#include "query/figures.h"

#include <cmath>
#include <cstdint>
#include <limits>

namespace kinesphere::internal {
namespace {

using P3 = std::array<double, 3>;

// The canonical joints of one frame (y-up metres) that can be formed from
// the points present: each joint on its own, so that a frame missing some
// markers still shows the rest of the body. Missing joints are NaN.
std::vector<P3> PartialJoints(const std::vector<double>& yup,
                              const std::vector<std::uint8_t>& present,
                              const SkeletonMap& map) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<P3> joints(kCanonicalJointCount, {nan, nan, nan});
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    SkeletonMap one = map;
    one.points.fill(map.points[j]);  // every joint is joint j
    auto r = CanonicalJointPositions(yup.data(), present.size(), present.data(),
                                     one, Unit::kMetre);
    if (r.ok()) joints[j] = (*r)[j];
  }
  return joints;
}

}  // namespace

FigureBody FigureBodyOf(const std::vector<SkeletonPoint>& skeleton,
                        const std::string& up) {
  FigureBody body;
  for (std::size_t i = 0; i < skeleton.size(); ++i) {
    body.point_names.push_back(skeleton[i].name);
    if (skeleton[i].parent >= 0)
      body.bones.emplace_back(skeleton[i].parent, static_cast<int>(i));
  }
  body.markers = body.bones.empty();
  body.up = ParseUpAxis(up).value_or(UpAxis::kY);
  Result<SkeletonMap> map = MapSkeleton(body.point_names);
  if (map.ok())
    body.map = std::move(*map);
  else
    body.unmapped_why = map.status().message();
  return body;
}

Figure FigureOf(const FigureBody& body, const std::vector<float>& points) {
  std::vector<double> yup;
  std::vector<std::uint8_t> present;
  for (std::size_t i = 0; i + 2 < points.size(); i += 3) {
    const double x = points[i], y = points[i + 1], z = points[i + 2];
    const P3 q = ToYUp({x, y, z}, body.up);
    yup.insert(yup.end(), q.begin(), q.end());
    present.push_back(std::isfinite(x) && std::isfinite(y) && std::isfinite(z));
  }
  std::array<double, 2> turn = {1, 0};
  if (body.map) {
    Result<std::array<double, 2>> r = FrontViewRotation(
        yup.data(), present.size(), present.data(), *body.map);
    if (r.ok()) turn = *r;
  }
  const auto turned = [&](double x, double y, double z) -> P3 {
    return {x * turn[0] + z * turn[1], y, -x * turn[1] + z * turn[0]};
  };
  Figure f;
  for (std::size_t i = 0; i + 2 < yup.size(); i += 3)
    f.points.push_back(turned(yup[i], yup[i + 1], yup[i + 2]));
  if (body.map && body.markers)
    for (const P3& j : PartialJoints(yup, present, *body.map))
      f.joints.push_back(turned(j[0], j[1], j[2]));
  return f;
}

}  // namespace kinesphere::internal
