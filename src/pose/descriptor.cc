// Pose descriptor (definition in include/kinesphere/descriptor.h).
#include "kinesphere/descriptor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "util/vec3.h"

namespace kinesphere {
namespace {

using J = CanonicalJoint;
using internal::Norm;
using internal::Sub;
using internal::Vec3;
using Body = std::array<Vec3, kCanonicalJointCount>;

int Idx(J j) { return static_cast<int>(j); }

// Centroids of the canonical joints in metres, file axes. An entry -1-i in
// SkeletonMap::points subtracts point i (an estimated joint: every one of its
// points must be present); repeated entries are weights.
Status JointPositions(const double* frame, std::size_t point_count,
                      const std::uint8_t* present, const SkeletonMap& map,
                      Unit unit, Body* body) {
  const double scale = MetresPer(unit);
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    Vec3 sum = {0, 0, 0};
    int n = 0;
    bool estimated = false;
    bool incomplete = false;
    for (int entry : map.points[j]) {
      const int p = entry >= 0 ? entry : -1 - entry;
      const int w = entry >= 0 ? 1 : -1;
      if (entry < 0) estimated = true;
      if (static_cast<std::size_t>(p) >= point_count) {
        return Status::InvalidArgument(
            "skeleton map does not fit the frame: point index " +
            std::to_string(p) + " for " +
            std::string(CanonicalJointName(static_cast<J>(j))) + " but only " +
            std::to_string(point_count) + " points");
      }
      const double* v = frame + static_cast<std::size_t>(p) * 3;
      if ((present != nullptr && present[p] == 0) || !std::isfinite(v[0]) ||
          !std::isfinite(v[1]) || !std::isfinite(v[2])) {
        incomplete = true;
        continue;
      }
      for (int a = 0; a < 3; ++a) sum[a] += w * v[a];
      n += w;
    }
    if (n <= 0 || (estimated && incomplete)) {
      return Status::InvalidArgument(
          "no present point for canonical joint " +
          std::string(CanonicalJointName(static_cast<J>(j))) +
          (estimated && incomplete ? " (estimated from points of which some "
                                     "are missing)"
                                   : ""));
    }
    for (int a = 0; a < 3; ++a) (*body)[j][a] = sum[a] / n * scale;
  }
  return Status::Ok();
}

double BoneSum(const Body& body) {
  double s = 0;
  for (const auto& bone : CanonicalBones())
    s += Norm(Sub(body[Idx(bone.second)], body[Idx(bone.first)]));
  return s;
}

// The heading on the floor (x-z, y-up): (right hip - left hip) + (right
// shoulder - left shoulder), or the hips alone when that sum vanishes.
std::array<double, 2> HeadingXZ(const Body& body) {
  const Vec3 hips = Sub(body[Idx(J::kRightHip)], body[Idx(J::kLeftHip)]);
  const Vec3 shoulders =
      Sub(body[Idx(J::kRightShoulder)], body[Idx(J::kLeftShoulder)]);
  const double hx = hips[0] + shoulders[0];
  const double hz = hips[2] + shoulders[2];
  if (std::hypot(hx, hz) < 1e-9) return {hips[0], hips[2]};
  return {hx, hz};
}

}  // namespace

Result<double> FrameBodySize(const double* frame, std::size_t point_count,
                             const std::uint8_t* present,
                             const SkeletonMap& map, Unit unit) {
  Body body;
  KINESPHERE_RETURN_IF_ERROR(
      JointPositions(frame, point_count, present, map, unit, &body));
  const double s = BoneSum(body);
  if (!(s > 0) || !std::isfinite(s)) {
    return Status::InvalidArgument(
        "body size is zero (all canonical joints "
        "coincide)");
  }
  return s;
}

Result<double> TakeBodySize(const Motion& motion, const SkeletonMap& map,
                            int max_samples) {
  if (motion.frame_count <= 0 || motion.point_count() == 0) {
    return Status::InvalidArgument("cannot measure the body size: no frames");
  }
  const int samples = std::max(1, std::min(max_samples, motion.frame_count));
  std::vector<double> sizes;
  sizes.reserve(samples);
  for (int k = 0; k < samples; ++k) {
    const int f = static_cast<int>(static_cast<long long>(k) *
                                   motion.frame_count / samples);
    const std::uint8_t* present = motion.present_row(f);
    Result<double> s = FrameBodySize(motion.frame(f), motion.point_count(),
                                     present, map, motion.unit);
    if (s.ok()) sizes.push_back(*s);
  }
  if (sizes.empty()) {
    return Status::InvalidArgument(
        "cannot measure the body size: no sampled frame has every canonical "
        "joint");
  }
  std::nth_element(sizes.begin(), sizes.begin() + sizes.size() / 2,
                   sizes.end());
  return sizes[sizes.size() / 2];
}

Result<std::vector<float>> ComputeDescriptor(const double* frame,
                                             std::size_t point_count,
                                             const std::uint8_t* present,
                                             const SkeletonMap& map, Unit unit,
                                             UpAxis up, double body_size_m) {
  Body body;
  KINESPHERE_RETURN_IF_ERROR(
      JointPositions(frame, point_count, present, map, unit, &body));
  double size = body_size_m;
  if (!(size > 0)) size = BoneSum(body);
  if (!(size > 0) || !std::isfinite(size)) {
    return Status::InvalidArgument(
        "body size is zero (all canonical joints coincide)");
  }
  // y-up.
  for (Vec3& v : body) v = ToYUp(v, up);
  // Pelvis-relative.
  const Vec3 pelvis = body[Idx(J::kPelvis)];
  for (Vec3& v : body) v = Sub(v, pelvis);
  // Heading.
  const auto [hx, hz] = HeadingXZ(body);
  const double len = std::hypot(hx, hz);
  double c = 1, s = 0;  // rotation about +y taking (hx, hz) to (len, 0)
  if (len >= 1e-9) {
    c = hx / len;
    s = hz / len;
  }
  // Rotation about y by angle t: x' = x cos t + z sin t, z' = -x sin t +
  // z cos t. With cos t = hx/len, sin t = hz/len, (hx, hz) -> (len, 0).
  std::vector<float> out;
  out.reserve(kDescriptorDim);
  for (int j = 1; j < kCanonicalJointCount; ++j) {
    const Vec3& v = body[j];
    const double x = v[0] * c + v[2] * s;
    const double z = -v[0] * s + v[2] * c;
    out.push_back(static_cast<float>(x / size));
    out.push_back(static_cast<float>(v[1] / size));
    out.push_back(static_cast<float>(z / size));
  }
  return out;
}

Result<std::array<std::array<double, 3>, kCanonicalJointCount>>
CanonicalJointPositions(const double* frame, std::size_t point_count,
                        const std::uint8_t* present, const SkeletonMap& map,
                        Unit unit) {
  Body body;
  KINESPHERE_RETURN_IF_ERROR(
      JointPositions(frame, point_count, present, map, unit, &body));
  return body;
}

Result<std::array<double, 2>> FrontViewRotation(const double* frame,
                                                std::size_t point_count,
                                                const std::uint8_t* present,
                                                const SkeletonMap& map) {
  Body body;
  KINESPHERE_RETURN_IF_ERROR(
      JointPositions(frame, point_count, present, map, Unit::kMetre, &body));
  const auto [hx, hz] = HeadingXZ(body);
  const double len = std::hypot(hx, hz);
  if (len < 1e-9) return std::array<double, 2>{1, 0};
  // The descriptor's rotation takes left-to-right onto +x (the performer
  // faces -z, away from the viewer); half a turn more faces the viewer.
  return std::array<double, 2>{-hx / len, -hz / len};
}

Result<std::vector<float>> FrameDescriptor(const Motion& motion,
                                           const SkeletonMap& map, int f,
                                           double body_size_m) {
  if (f < 0 || f >= motion.frame_count) {
    return Status::InvalidArgument(
        "frame " + std::to_string(f) + " out of range (the take has " +
        std::to_string(motion.frame_count) + " frames)");
  }
  Result<std::vector<float>> d = ComputeDescriptor(
      motion.frame(f), motion.point_count(), motion.present_row(f), map,
      motion.unit, motion.up, body_size_m);
  if (!d.ok()) return d.status().WithContext("frame " + std::to_string(f));
  return d;
}

std::vector<float> MirrorDescriptor(const std::vector<float>& d) {
  if (d.size() != static_cast<std::size_t>(kDescriptorDim)) return d;
  std::vector<float> out(d.size());
  for (int j = 1; j < kCanonicalJointCount; ++j) {
    const int m = Idx(MirrorJoint(static_cast<J>(j)));
    const std::size_t src = static_cast<std::size_t>(j - 1) * 3;
    const std::size_t dst = static_cast<std::size_t>(m - 1) * 3;
    out[dst + 0] = -d[src + 0];
    out[dst + 1] = d[src + 1];
    out[dst + 2] = d[src + 2];
  }
  return out;
}

float DescriptorDistance(const std::vector<float>& a,
                         const std::vector<float>& b) {
  if (a.size() != b.size()) return std::numeric_limits<float>::infinity();
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    s += d * d;
  }
  return static_cast<float>(std::sqrt(s));
}

}  // namespace kinesphere
