#include "compare/features.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kinesphere/descriptor.h"
#include "kinesphere/selection.h"

namespace kinesphere::internal {
namespace {

// The q-quantile (0..1) of `v` (reordered), by linear interpolation; O(n).
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double x = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(x);
  std::nth_element(v.begin(), v.begin() + i, v.end());
  if (i + 1 >= v.size()) return v[i];
  const double next = *std::min_element(v.begin() + i + 1, v.end());
  return v[i] + (x - i) * (next - v[i]);
}

}  // namespace

std::vector<double> RobustVolumeZ(const std::vector<double>& volume_l) {
  const int frames = static_cast<int>(volume_l.size());
  std::vector<double> v(frames, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> finite;
  for (int f = 0; f < frames; ++f)
    if (std::isfinite(volume_l[f])) {
      v[f] = volume_l[f];
      finite.push_back(v[f]);
    }
  if (finite.empty()) return {};
  const double median = Quantile(finite, 0.5);
  double iqr = Quantile(finite, 0.75) - Quantile(finite, 0.25);
  if (!(iqr > 0)) iqr = Quantile(finite, 1) - Quantile(finite, 0);
  if (!(iqr > 0)) iqr = 1;
  int prev = -1;
  for (int f = 0; f <= frames; ++f) {
    if (f < frames && !std::isfinite(v[f])) continue;
    // Frames prev+1 .. f-1 are gaps.
    for (int g = prev + 1; g < f; ++g) {
      if (prev < 0)
        v[g] = v[f];
      else if (f == frames)
        v[g] = v[prev];
      else
        v[g] = v[prev] + (v[f] - v[prev]) * (g - prev) / double(f - prev);
    }
    prev = f;
  }
  for (double& x : v) x = (x - median) / iqr;
  return v;
}

Result<std::vector<std::vector<float>>> VolumeFrameFeatures(
    const std::vector<double>& volume_l, double fps, double slope_s,
    double smooth_s) {
  const std::vector<double> z = RobustVolumeZ(volume_l);
  if (z.empty())
    return Status::InvalidArgument(
        "no frame has a volume, so the volume curves cannot be compared");
  const std::vector<double> smooth = SmoothCurve(z, smooth_s * fps);
  const int n = static_cast<int>(z.size());
  std::vector<std::vector<float>> out(n);
  for (int f = 0; f < n; ++f) {
    const int f0 = std::max(f - 1, 0), f1 = std::min(f + 1, n - 1);
    const double slope =
        f1 > f0 ? (smooth[f1] - smooth[f0]) * fps / (f1 - f0) : 0;
    out[f] = {static_cast<float>(z[f]), static_cast<float>(slope_s * slope)};
  }
  return out;
}

Result<std::vector<std::vector<float>>> FramePoseFeatures(
    const Motion& motion) {
  Result<SkeletonMap> map = MapSkeleton(motion.point_names);
  if (!map.ok()) return map.status();
  std::vector<std::vector<float>> out(motion.frame_count);
  int measured = 0;
  for (int f = 0; f < motion.frame_count; ++f) {
    Result<std::vector<float>> d =
        PoseDescriptor(motion.frame(f), motion.point_count(),
                       motion.present_row(f), *map, motion.unit, motion.up);
    if (!d.ok()) continue;
    out[f] = std::move(d).value();
    ++measured;
  }
  if (measured == 0)
    return Status::InvalidArgument(
        "no frame has every canonical joint present, so no pose can be "
        "measured");
  return out;
}

std::vector<std::vector<float>> FillPoseGaps(
    std::vector<std::vector<float>> pose) {
  const int n = static_cast<int>(pose.size());
  std::vector<int> source(n, -1);
  int last = -1;
  for (int f = 0; f < n; ++f) {
    if (!pose[f].empty()) last = f;
    source[f] = last;
  }
  int next = -1;
  for (int f = n - 1; f >= 0; --f) {
    if (!pose[f].empty()) {
      next = f;
      continue;
    }
    if (next >= 0 && (source[f] < 0 || next - f < f - source[f]))
      source[f] = next;
  }
  for (int f = 0; f < n; ++f)
    if (pose[f].empty() && source[f] >= 0) pose[f] = pose[source[f]];
  return pose;
}

FeatureTrack ResampleTake(const std::vector<std::vector<float>>& raw_pose,
                          const std::vector<double>& volume_l, double fps,
                          double rate_hz) {
  const std::vector<std::vector<float>> pose = FillPoseGaps(raw_pose);
  const int frames = static_cast<int>(pose.size());
  FeatureTrack t;
  t.rate_hz = rate_hz;
  t.dim = frames > 0 ? static_cast<int>(pose.front().size()) : 0;
  t.n = frames > 0 ? static_cast<int>(std::floor(
                         (frames - 1) / fps * rate_hz * (1 + 2e-6) + 1e-3)) +
                         1
                   : 0;
  std::vector<double> v = RobustVolumeZ(std::vector<double>(
      volume_l.begin(),
      volume_l.begin() + std::min<std::size_t>(volume_l.size(), frames)));
  t.has_volume = !v.empty();
  v.resize(frames, v.empty() ? 0 : v.back());
  t.pose.resize(static_cast<std::size_t>(t.n) * t.dim);
  t.volume.assign(t.n, 0.f);
  for (int k = 0; k < t.n; ++k) {
    const double u = std::min(k / rate_hz * fps, frames - 1.0);
    const int f0 = static_cast<int>(u);
    const int f1 = std::min(f0 + 1, frames - 1);
    const float a = static_cast<float>(u - f0);
    const std::vector<float>& p0 = pose[f0];
    const std::vector<float>& p1 = pose[f1];
    float* out = &t.pose[static_cast<std::size_t>(k) * t.dim];
    for (int d = 0; d < t.dim; ++d) out[d] = p0[d] + a * (p1[d] - p0[d]);
    if (t.has_volume)
      t.volume[k] = static_cast<float>(v[f0] + a * (v[f1] - v[f0]));
  }
  return t;
}

StillEnds FindStillEnds(const FeatureTrack& t, double fraction,
                        double max_share, double smooth_s) {
  StillEnds ends;
  if (t.n < 3 || t.dim == 0) return ends;
  std::vector<double> speed(t.n);
  for (int k = 0; k < t.n; ++k) {
    const int k0 = std::max(k - 1, 0), k1 = std::min(k + 1, t.n - 1);
    const float* p0 = &t.pose[static_cast<std::size_t>(k0) * t.dim];
    const float* p1 = &t.pose[static_cast<std::size_t>(k1) * t.dim];
    double s = 0;
    for (int d = 0; d < t.dim; ++d) s += (p1[d] - p0[d]) * (p1[d] - p0[d]);
    speed[k] = std::sqrt(s) * t.rate_hz / (k1 - k0);
  }
  const int half = std::max(0, static_cast<int>(smooth_s * t.rate_hz / 2));
  std::vector<double> prefix(t.n + 1, 0);
  for (int k = 0; k < t.n; ++k) prefix[k + 1] = prefix[k] + speed[k];
  std::vector<double> smooth(t.n);
  for (int k = 0; k < t.n; ++k) {
    const int lo = std::max(0, k - half), hi = std::min(t.n - 1, k + half);
    smooth[k] = (prefix[hi + 1] - prefix[lo]) / (hi - lo + 1);
  }
  const double threshold = fraction * Quantile(smooth, 0.9);
  const int cap = static_cast<int>(max_share * t.n);
  while (ends.lead < cap && smooth[ends.lead] < threshold) ++ends.lead;
  while (ends.tail < cap && smooth[t.n - 1 - ends.tail] < threshold)
    ++ends.tail;
  return ends;
}

}  // namespace kinesphere::internal
