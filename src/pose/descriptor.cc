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

// The rotation about +y that turns the heading (HeadingXZ) onto +x:
// x' = x cos t + z sin t, z' = -x sin t + z cos t with cos t = hx / |h|,
// sin t = hz / |h|; the identity when the heading is degenerate.
struct Heading {
  double c = 1, s = 0;
  Vec3 Turn(const Vec3& v) const {
    return {v[0] * c + v[2] * s, v[1], -v[0] * s + v[2] * c};
  }
};

Heading HeadingOf(const Body& body) {
  const auto [hx, hz] = HeadingXZ(body);
  const double len = std::hypot(hx, hz);
  Heading h;
  if (len >= 1e-9) {
    h.c = hx / len;
    h.s = hz / len;
  }
  return h;
}

// The canonical joints of `frame`, metres, y-up.
Status YUpBody(const double* frame, std::size_t point_count,
               const std::uint8_t* present, const SkeletonMap& map, Unit unit,
               UpAxis up, Body* body) {
  KINESPHERE_RETURN_IF_ERROR(
      JointPositions(frame, point_count, present, map, unit, body));
  for (Vec3& v : *body) v = ToYUp(v, up);
  return Status::Ok();
}

// P(f; t) of descriptor.h: the weighted bone directions of `body` turned by
// `h`, appended to `out` times `scale`.
void AppendBones(const Body& body, const Heading& h, double scale,
                 std::vector<float>* out) {
  int b = 0;
  for (const auto& [parent, child] : CanonicalBones()) {
    const Vec3 v = h.Turn(Sub(body[Idx(child)], body[Idx(parent)]));
    const double len = Norm(v);
    const double w = (b < 3 ? kTrunkBoneWeight : 1.0) * scale;
    for (int a = 0; a < 3; ++a)
      out->push_back(len >= 1e-9 ? static_cast<float>(w * v[a] / len) : 0.f);
    ++b;
  }
}

Status CheckFrame(const Motion& motion, int f) {
  if (f < 0 || f >= motion.frame_count) {
    return Status::InvalidArgument(
        "frame " + std::to_string(f) + " out of range (the take has " +
        std::to_string(motion.frame_count) + " frames)");
  }
  return Status::Ok();
}

Status MotionBody(const Motion& m, const SkeletonMap& map, int f, Body* body) {
  return YUpBody(m.frame(f), m.point_count(), m.present_row(f), map, m.unit,
                 m.up, body);
}

// For each bone, its mirror image's index in CanonicalBones.
const std::array<int, kBoneCount>& MirrorBones() {
  static const std::array<int, kBoneCount> mirror = [] {
    std::array<int, kBoneCount> m{};
    const auto& bones = CanonicalBones();
    for (int b = 0; b < kBoneCount; ++b) {
      const auto want = std::make_pair(MirrorJoint(bones[b].first),
                                       MirrorJoint(bones[b].second));
      for (int o = 0; o < kBoneCount; ++o)
        if (bones[o] == want) m[b] = o;
    }
    return m;
  }();
  return mirror;
}

}  // namespace

Result<std::vector<float>> PoseDescriptor(const double* frame,
                                          std::size_t point_count,
                                          const std::uint8_t* present,
                                          const SkeletonMap& map, Unit unit,
                                          UpAxis up) {
  Body body;
  KINESPHERE_RETURN_IF_ERROR(
      YUpBody(frame, point_count, present, map, unit, up, &body));
  std::vector<float> out;
  out.reserve(kPoseDim);
  AppendBones(body, HeadingOf(body), 1.0, &out);
  return out;
}

Result<std::vector<float>> FrameDescriptor(const Motion& motion,
                                           const SkeletonMap& map, int f) {
  KINESPHERE_RETURN_IF_ERROR(CheckFrame(motion, f));
  Body centre;
  if (Status st = MotionBody(motion, map, f, &centre); !st.ok())
    return st.WithContext("frame " + std::to_string(f));
  const Heading h = HeadingOf(centre);
  const int d =
      std::max(1, static_cast<int>(std::lround(kContextOffsetS * motion.fps)));
  const double scale = 1.0 / std::sqrt(static_cast<double>(kContextSamples));
  std::vector<float> out;
  out.reserve(kDescriptorDim);
  for (int step : {-1, 0, 1}) {
    if (step == 0) {
      AppendBones(centre, h, scale, &out);
      continue;
    }
    // Clamped to the take, then walked back toward f past frames that
    // cannot be measured (f itself can).
    int g = std::clamp(f + step * d, 0, motion.frame_count - 1);
    Body body;
    while (g != f && !MotionBody(motion, map, g, &body).ok()) g -= step;
    AppendBones(g == f ? centre : body, h, scale, &out);
  }
  return out;
}

Result<FramePose> FramePoseOf(const Motion& motion, const SkeletonMap& map,
                              int f) {
  KINESPHERE_RETURN_IF_ERROR(CheckFrame(motion, f));
  Body body;
  if (Status st = MotionBody(motion, map, f, &body); !st.ok())
    return st.WithContext("frame " + std::to_string(f));
  const Heading h = HeadingOf(body);
  FramePose out;
  out.pose.reserve(kPoseDim);
  AppendBones(body, h, 1.0, &out.pose);
  out.heading = std::atan2(h.s, h.c);
  return out;
}

std::vector<float> SinglePoseOf(const std::vector<float>& d) {
  if (d.size() != static_cast<std::size_t>(kDescriptorDim)) return d;
  const float scale = std::sqrt(static_cast<float>(kContextSamples));
  std::vector<float> out(d.begin() + kPoseDim, d.begin() + 2 * kPoseDim);
  for (float& v : out) v *= scale;
  return out;
}

std::vector<float> MirrorDescriptor(const std::vector<float>& d) {
  if (d.size() != static_cast<std::size_t>(kPoseDim) &&
      d.size() != static_cast<std::size_t>(kDescriptorDim))
    return d;
  const std::array<int, kBoneCount>& mirror = MirrorBones();
  std::vector<float> out(d.size());
  for (std::size_t base = 0; base < d.size(); base += kPoseDim)
    for (int b = 0; b < kBoneCount; ++b) {
      const std::size_t src = base + static_cast<std::size_t>(b) * 3;
      const std::size_t dst = base + static_cast<std::size_t>(mirror[b]) * 3;
      out[dst + 0] = -d[src + 0];
      out[dst + 1] = d[src + 1];
      out[dst + 2] = d[src + 2];
    }
  return out;
}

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

Result<std::vector<float>> ComputeDescriptorV1(
    const double* frame, std::size_t point_count, const std::uint8_t* present,
    const SkeletonMap& map, Unit unit, UpAxis up, double body_size_m) {
  Body body;
  KINESPHERE_RETURN_IF_ERROR(
      JointPositions(frame, point_count, present, map, unit, &body));
  double size = body_size_m;
  if (!(size > 0)) size = BoneSum(body);
  if (!(size > 0) || !std::isfinite(size)) {
    return Status::InvalidArgument(
        "body size is zero (all canonical joints coincide)");
  }
  for (Vec3& v : body) v = ToYUp(v, up);
  const Vec3 pelvis = body[Idx(J::kPelvis)];
  for (Vec3& v : body) v = Sub(v, pelvis);
  const Heading h = HeadingOf(body);
  std::vector<float> out;
  out.reserve(kDescriptorV1Dim);
  for (int j = 1; j < kCanonicalJointCount; ++j) {
    const Vec3 v = h.Turn(body[j]);
    for (int a = 0; a < 3; ++a) out.push_back(static_cast<float>(v[a] / size));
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

Result<std::vector<float>> FrameDescriptorV1(const Motion& motion,
                                             const SkeletonMap& map, int f,
                                             double body_size_m) {
  KINESPHERE_RETURN_IF_ERROR(CheckFrame(motion, f));
  Result<std::vector<float>> d = ComputeDescriptorV1(
      motion.frame(f), motion.point_count(), motion.present_row(f), map,
      motion.unit, motion.up, body_size_m);
  if (!d.ok()) return d.status().WithContext("frame " + std::to_string(f));
  return d;
}

std::vector<float> MirrorDescriptorV1(const std::vector<float>& d) {
  if (d.size() != static_cast<std::size_t>(kDescriptorV1Dim)) return d;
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
