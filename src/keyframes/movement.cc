// BodySpeed, MovingFrames and KeyframeCoverage (kinesphere/movement.h).
#include "kinesphere/movement.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kinesphere/selection.h"

namespace kinesphere {

std::vector<double> BodySpeed(const Motion& m, const MovementOptions& opt,
                              const FrameFlags& excluded) {
  const int n = m.frame_count;
  const std::size_t P = m.point_count();
  std::vector<double> speed(n, std::numeric_limits<double>::quiet_NaN());
  if (n < 2 || P == 0 || !(m.fps > 0)) return speed;
  const int h =
      std::max(1, static_cast<int>(std::lround(opt.speed_step_s * m.fps)));
  const double metres = MetresPer(m.unit);
  const double q = std::clamp(opt.point_quantile, 0.0, 1.0);
  auto usable = [&](int f) {
    return static_cast<std::size_t>(f) >= excluded.size() || !excluded[f];
  };
  std::vector<double> speeds;
  speeds.reserve(P);
  for (int f = 0; f < n; ++f) {
    const int a = std::max(0, f - h), b = std::min(n - 1, f + h);
    if (a == b || !usable(a) || !usable(b)) continue;
    const double dt = (b - a) / m.fps;
    const double* xa = m.frame(a);
    const double* xb = m.frame(b);
    speeds.clear();
    for (std::size_t p = 0; p < P; ++p) {
      if (!m.is_present(a, p) || !m.is_present(b, p)) continue;
      const double dx = xb[3 * p] - xa[3 * p],
                   dy = xb[3 * p + 1] - xa[3 * p + 1],
                   dz = xb[3 * p + 2] - xa[3 * p + 2];
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz) * metres;
      if (std::isfinite(d)) speeds.push_back(d / dt);
    }
    if (speeds.empty()) continue;
    const auto k = static_cast<std::ptrdiff_t>(
        std::lround(q * static_cast<double>(speeds.size() - 1)));
    std::nth_element(speeds.begin(), speeds.begin() + k, speeds.end());
    speed[f] = speeds[k];
  }
  return SmoothCurve(speed, opt.smoothing_s * m.fps);
}

FrameFlags MovingFrames(const Motion& m, const MovementOptions& opt,
                        const FrameFlags& excluded) {
  const std::vector<double> speed = BodySpeed(m, opt, excluded);
  FrameFlags moving(speed.size(), 0);
  for (std::size_t f = 0; f < speed.size(); ++f)
    moving[f] = speed[f] >= opt.speed_threshold_m_s;
  return moving;
}

Coverage KeyframeCoverage(const FrameFlags& moving, double fps,
                          const std::vector<int>& keyframes, double radius_s) {
  Coverage c;
  if (!(fps > 0)) return c;
  std::vector<int> frames = keyframes;
  std::sort(frames.begin(), frames.end());
  const double radius = radius_s * fps + 1e-9;
  long moving_frames = 0, covered = 0;
  std::size_t next = 0;  // the first key-frame at or after f
  for (int f = 0; f < static_cast<int>(moving.size()); ++f) {
    if (!moving[f]) continue;
    ++moving_frames;
    while (next < frames.size() && frames[next] < f) ++next;
    const bool after = next < frames.size() && frames[next] - f <= radius;
    const bool before = next > 0 && f - frames[next - 1] <= radius;
    covered += after || before;
  }
  c.moving_s = moving_frames / fps;
  c.covered_s = covered / fps;
  if (moving_frames > 0)
    c.share = static_cast<double>(covered) / static_cast<double>(moving_frames);
  return c;
}

}  // namespace kinesphere
