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

using Have = std::array<bool, kCanonicalJointCount>;

// Centroids of the canonical joints in metres, file axes; (*have)[j] false
// for a joint that cannot be formed (no present point, an estimate missing
// one of its points, or none in the map). An entry -1-i in
// SkeletonMap::points subtracts point i (an estimated joint: every one of
// its points must be present); repeated entries are weights. Errors only
// for a map that does not fit the frame.
Status FormJoints(const double* frame, std::size_t point_count,
                  const std::uint8_t* present, const SkeletonMap& map,
                  Unit unit, Body* body, Have* have) {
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
    (*have)[j] = n > 0 && !(estimated && incomplete);
    if ((*have)[j])
      for (int a = 0; a < 3; ++a) (*body)[j][a] = sum[a] / n * scale;
    else
      (*body)[j] = {0, 0, 0};
  }
  return Status::Ok();
}

// FormJoints, failing for the first canonical joint that cannot be formed.
Status JointPositions(const double* frame, std::size_t point_count,
                      const std::uint8_t* present, const SkeletonMap& map,
                      Unit unit, Body* body) {
  Have have;
  KINESPHERE_RETURN_IF_ERROR(
      FormJoints(frame, point_count, present, map, unit, body, &have));
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    if (have[j]) continue;
    const bool estimated =
        std::any_of(map.points[j].begin(), map.points[j].end(),
                    [](int e) { return e < 0; });
    return Status::InvalidArgument(
        "no present point for canonical joint " +
        std::string(CanonicalJointName(static_cast<J>(j))) +
        (estimated ? " (estimated from points of which some are missing)"
                   : ""));
  }
  return Status::Ok();
}

// The bones of `body` present: both joints formed, at least 1e-9 m long.
std::uint32_t BonesOf(const Body& body, const Have& have) {
  std::uint32_t mask = 0;
  int b = 0;
  for (const auto& [parent, child] : CanonicalBones()) {
    if (have[Idx(parent)] && have[Idx(child)] &&
        Norm(Sub(body[Idx(child)], body[Idx(parent)])) >= 1e-9)
      mask |= 1u << b;
    ++b;
  }
  return mask;
}

double BoneSum(const Body& body) {
  double s = 0;
  for (const auto& bone : CanonicalBones())
    s += Norm(Sub(body[Idx(bone.second)], body[Idx(bone.first)]));
  return s;
}

// The heading on the floor (x-z, y-up): (right hip - left hip) + (right
// shoulder - left shoulder), or the hips alone when that sum vanishes. A
// pair that is not present (partial bodies; `have` nullptr: all present)
// counts as zero.
std::array<double, 2> HeadingXZ(const Body& body, const Have* have = nullptr) {
  const auto pair = [&](J right, J left) -> Vec3 {
    if (have && !((*have)[Idx(right)] && (*have)[Idx(left)])) return {0, 0, 0};
    return Sub(body[Idx(right)], body[Idx(left)]);
  };
  const Vec3 hips = pair(J::kRightHip, J::kLeftHip);
  const Vec3 shoulders = pair(J::kRightShoulder, J::kLeftShoulder);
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

Heading HeadingOf(const Body& body, const Have* have = nullptr) {
  const auto [hx, hz] = HeadingXZ(body, have);
  const double len = std::hypot(hx, hz);
  Heading h;
  if (len >= 1e-9) {
    h.c = hx / len;
    h.s = hz / len;
  }
  return h;
}

// The canonical joints of `frame` that can be formed, metres, y-up, and
// the bones present among them.
struct PartialBody {
  Body body;
  Have have;
  std::uint32_t bones = 0;
};
Status YUpBody(const double* frame, std::size_t point_count,
               const std::uint8_t* present, const SkeletonMap& map, Unit unit,
               UpAxis up, PartialBody* out) {
  KINESPHERE_RETURN_IF_ERROR(FormJoints(frame, point_count, present, map, unit,
                                        &out->body, &out->have));
  for (Vec3& v : out->body) v = ToYUp(v, up);
  out->bones = BonesOf(out->body, out->have);
  return Status::Ok();
}

// Whether `b` may be described: at most `max_missing` bones missing, and a
// heading (both hips or both shoulders).
Status Describable(const PartialBody& b, int max_missing) {
  const std::uint32_t missing = kAllBones & ~b.bones;
  if (BonesIn(missing) > max_missing)
    return Status::InvalidArgument(std::to_string(BonesIn(missing)) +
                                   " of the " + std::to_string(kBoneCount) +
                                   " bones missing (" +
                                   MissingBonesText(b.bones) + "; at most " +
                                   std::to_string(max_missing) + " may be)");
  const auto both = [&](J l, J r) { return b.have[Idx(l)] && b.have[Idx(r)]; };
  if (!both(J::kLeftHip, J::kRightHip) &&
      !both(J::kLeftShoulder, J::kRightShoulder))
    return Status::InvalidArgument(
        "no heading: neither both hips nor both shoulders are present");
  return Status::Ok();
}

// P(f; t) of descriptor.h: the weighted bone directions of `body` turned by
// `h`, appended to `out` times `scale`.
// Bones outside `bones` are 0.
void AppendBones(const Body& body, std::uint32_t bones, const Heading& h,
                 double scale, std::vector<float>* out) {
  int b = 0;
  for (const auto& [parent, child] : CanonicalBones()) {
    const Vec3 v = h.Turn(Sub(body[Idx(child)], body[Idx(parent)]));
    const double len = Norm(v);
    const double w = (b < 3 ? kTrunkBoneWeight : 1.0) * scale;
    const bool on = (bones >> b & 1u) != 0 && len >= 1e-9;
    for (int a = 0; a < 3; ++a)
      out->push_back(on ? static_cast<float>(w * v[a] / len) : 0.f);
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

Status MotionBody(const Motion& m, const SkeletonMap& map, int f,
                  PartialBody* body) {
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
                                          UpAxis up, int max_missing) {
  PartialBody body;
  KINESPHERE_RETURN_IF_ERROR(
      YUpBody(frame, point_count, present, map, unit, up, &body));
  KINESPHERE_RETURN_IF_ERROR(Describable(body, max_missing));
  std::vector<float> out;
  out.reserve(kPoseDim);
  AppendBones(body.body, body.bones, HeadingOf(body.body, &body.have), 1.0,
              &out);
  return out;
}

Result<std::vector<float>> FrameDescriptor(const Motion& motion,
                                           const SkeletonMap& map, int f) {
  KINESPHERE_RETURN_IF_ERROR(CheckFrame(motion, f));
  PartialBody centre;
  Status st = MotionBody(motion, map, f, &centre);
  if (st.ok()) st = Describable(centre, kMaxMissingBones);
  if (!st.ok()) return st.WithContext("frame " + std::to_string(f));
  const Heading h = HeadingOf(centre.body, &centre.have);
  const std::uint32_t bones = centre.bones;
  const int d =
      std::max(1, static_cast<int>(std::lround(kContextOffsetS * motion.fps)));
  const double scale = 1.0 / std::sqrt(static_cast<double>(kContextSamples));
  std::vector<float> out;
  out.reserve(kDescriptorDim);
  for (int step : {-1, 0, 1}) {
    if (step == 0) {
      AppendBones(centre.body, bones, h, scale, &out);
      continue;
    }
    // Clamped to the take, then walked back toward f past frames that lack
    // a bone of f's.
    int g = std::clamp(f + step * d, 0, motion.frame_count - 1);
    PartialBody body;
    while (g != f && !(MotionBody(motion, map, g, &body).ok() &&
                       (body.bones & bones) == bones))
      g -= step;
    AppendBones(g == f ? centre.body : body.body, bones, h, scale, &out);
  }
  return out;
}

Result<FramePose> FramePoseOf(const Motion& motion, const SkeletonMap& map,
                              int f) {
  KINESPHERE_RETURN_IF_ERROR(CheckFrame(motion, f));
  // A missing bone is 0, as in FrameDescriptor (track_codec.h stores it as
  // the zero direction).
  PartialBody body;
  Status st = MotionBody(motion, map, f, &body);
  if (st.ok()) st = Describable(body, kMaxMissingBones);
  if (!st.ok()) return st.WithContext("frame " + std::to_string(f));
  const Heading h = HeadingOf(body.body, &body.have);
  FramePose out;
  out.pose.reserve(kPoseDim);
  AppendBones(body.body, body.bones, h, 1.0, &out.pose);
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
  return static_cast<float>(MaskedDistance(a.data(), b.data(), a.size()));
}

double MaskedDistance(const float* a, const float* b, std::size_t dim) {
  const std::uint32_t shared = BoneMaskOf(a, dim) & BoneMaskOf(b, dim);
  double s = 0;
  if (shared == kAllBones) {
    for (std::size_t i = 0; i < dim; ++i) {
      const double d = static_cast<double>(a[i]) - b[i];
      s += d * d;
    }
    return std::sqrt(s);
  }
  if (shared == 0) return std::numeric_limits<double>::infinity();
  double weight = 0, total = 0;
  for (int bone = 0; bone < kBoneCount; ++bone) {
    const double w = bone < 3 ? kTrunkBoneWeight * kTrunkBoneWeight : 1.0;
    total += w;
    if ((shared >> bone & 1u) == 0) continue;
    weight += w;
    for (std::size_t base = 0; base < dim; base += kPoseDim)
      for (int c = 0; c < 3; ++c) {
        const std::size_t i = base + static_cast<std::size_t>(bone) * 3 + c;
        const double d = static_cast<double>(a[i]) - b[i];
        s += d * d;
      }
  }
  return std::sqrt(s * total / weight);
}

std::uint32_t BoneMaskOf(const float* d, std::size_t dim) {
  if (dim != static_cast<std::size_t>(kPoseDim) &&
      dim != static_cast<std::size_t>(kDescriptorDim))
    return kAllBones;
  const float* sample = dim == static_cast<std::size_t>(kPoseDim)
                            ? d
                            : d + kPoseDim;  // the middle one
  std::uint32_t mask = 0;
  for (int b = 0; b < kBoneCount; ++b)
    if (sample[3 * b] != 0 || sample[3 * b + 1] != 0 || sample[3 * b + 2] != 0)
      mask |= 1u << b;
  return mask;
}

std::string BoneName(int bone) {
  const auto& bones = CanonicalBones();
  if (bone < 0 || bone >= static_cast<int>(bones.size())) return "?";
  return std::string(CanonicalJointName(bones[bone].first)) + "-" +
         std::string(CanonicalJointName(bones[bone].second));
}

std::string MissingBonesText(std::uint32_t mask) {
  std::string out;
  for (int b = 0; b < kBoneCount; ++b) {
    if (mask >> b & 1u) continue;
    if (!out.empty()) out += ", ";
    out += BoneName(b);
  }
  return out;
}

int MaxBridgedGap(double fps) {
  const double frames = std::round(kMaxBridgedGapS * fps);
  return std::max(kMinBridgedGapFrames,
                  frames > 1e6 ? 1000000 : static_cast<int>(frames));
}

Motion BridgeGaps(const Motion& m, int max_frames, int* bridged) {
  Motion out = m;
  int filled = 0;
  const std::size_t P = m.point_count();
  if (!m.present.empty() && max_frames > 0) {
    for (std::size_t p = 0; p < P; ++p) {
      int last = -1;  // the last frame with the point present
      for (int f = 0; f < m.frame_count; ++f) {
        if (!m.is_present(f, p)) continue;
        const int gap = f - last - 1;
        if (last >= 0 && gap > 0 && gap <= max_frames) {
          const double* a = m.frame(last) + 3 * p;
          const double* b = m.frame(f) + 3 * p;
          for (int g = last + 1; g < f; ++g) {
            const double t = static_cast<double>(g - last) / (f - last);
            double* x = out.positions.data() +
                        (static_cast<std::size_t>(g) * P + p) * 3;
            for (int c = 0; c < 3; ++c) x[c] = a[c] + t * (b[c] - a[c]);
            out.present[static_cast<std::size_t>(g) * P + p] = 1;
          }
          ++filled;
        }
        last = f;
      }
    }
  }
  if (bridged) *bridged = filled;
  return out;
}

int BonesIn(std::uint32_t mask) {
  int n = 0;
  for (; mask; mask &= mask - 1) ++n;
  return n;
}

}  // namespace kinesphere
