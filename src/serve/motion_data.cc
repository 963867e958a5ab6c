// The motion API's answer and its cache (serve/motion_data.h).
#include "serve/motion_data.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "kinesphere/descriptor.h"
#include "kinesphere/volume.h"

namespace kinesphere::internal {
namespace {

using P3 = std::array<double, 3>;
constexpr std::int16_t kMissing = std::numeric_limits<std::int16_t>::min();

// The sampled body, in metres, y up, before quantising.
struct Sampled {
  bool canonical = false;
  int points = 0;
  std::vector<std::pair<int, int>> bones;
  std::vector<std::uint32_t> frame;
  std::vector<P3> xyz;                    // samples x points, NaN missing
  std::vector<std::array<double, 2>> ys;  // lowest, highest (NaN none)
  std::vector<std::array<double, 2>> hull;
  std::vector<std::uint8_t> hull_n;
};

// Canonical joints of one frame: all at once, or (markers missing) each
// joint on its own from the points present, NaN when it cannot be formed.
void CanonicalJoints(const Motion& m, const SkeletonMap& map, int f,
                     std::vector<P3>* out) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto put = [&](const std::array<P3, kCanonicalJointCount>& j,
                       int only) {
    for (int i = 0; i < kCanonicalJointCount; ++i)
      if (only < 0 || i == only)
        (*out)[(out->size() - kCanonicalJointCount) + i] = ToYUp(j[i], m.up);
  };
  out->resize(out->size() + kCanonicalJointCount, {nan, nan, nan});
  auto all = CanonicalJointPositions(m.frame(f), m.point_count(),
                                     m.present_row(f), map, m.unit);
  if (all.ok()) {
    put(*all, -1);
    return;
  }
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    SkeletonMap one = map;
    one.points.fill(map.points[j]);
    auto r = CanonicalJointPositions(m.frame(f), m.point_count(),
                                     m.present_row(f), one, m.unit);
    if (r.ok()) put(*r, j);
  }
}

// The floor hull (x, z) and the lowest and highest y of every present
// point of frame f, y up, metres.
void FloorAndHeight(const Motion& m, int f, Sampled* s,
                    std::vector<std::array<double, 2>>* floor) {
  const double metres = MetresPer(m.unit);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  floor->clear();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const double* x = m.frame(f);
  for (std::size_t p = 0; p < m.point_count(); ++p) {
    if (!m.is_present(f, p)) continue;
    const P3 q =
        ToYUp({x[3 * p] * metres, x[3 * p + 1] * metres, x[3 * p + 2] * metres},
              m.up);
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2]))
      continue;
    floor->push_back({q[0], q[2]});
    lo = std::min(lo, q[1]);
    hi = std::max(hi, q[1]);
  }
  s->ys.push_back(floor->empty() ? std::array<double, 2>{nan, nan}
                                 : std::array<double, 2>{lo, hi});
  const std::vector<int> h =
      floor->size() >= 3 ? ConvexHull2D(*floor) : std::vector<int>{};
  const std::size_t n = std::min<std::size_t>(h.size(), 255);
  for (std::size_t i = 0; i < n; ++i) s->hull.push_back((*floor)[h[i]]);
  s->hull_n.push_back(static_cast<std::uint8_t>(n));
}

Sampled Sample(const Motion& m, const MotionRequest& r,
               const MotionSampling& at) {
  Sampled s;
  Result<SkeletonMap> map = MapSkeleton(m.point_names);
  s.canonical = map.ok() && !r.file_points;
  if (s.canonical) {
    s.points = kCanonicalJointCount;
    for (const auto& [a, b] : CanonicalBones())
      s.bones.emplace_back(static_cast<int>(a), static_cast<int>(b));
  } else {
    s.points = static_cast<int>(m.point_count());
    s.bones = m.edges;
  }
  const double metres = MetresPer(m.unit);
  std::vector<std::array<double, 2>> floor;
  s.xyz.reserve(static_cast<std::size_t>(at.samples) * s.points);
  for (int k = 0; k < at.samples; ++k) {
    const int f = std::min(m.frame_count - 1,
                           static_cast<int>(std::lround(k * m.fps / at.rate)));
    s.frame.push_back(static_cast<std::uint32_t>(f));
    if (s.canonical) {
      CanonicalJoints(m, *map, f, &s.xyz);
    } else {
      const double* x = m.frame(f);
      const double nan = std::numeric_limits<double>::quiet_NaN();
      for (std::size_t p = 0; p < m.point_count(); ++p)
        s.xyz.push_back(m.is_present(f, p)
                            ? ToYUp({x[3 * p] * metres, x[3 * p + 1] * metres,
                                     x[3 * p + 2] * metres},
                                    m.up)
                            : P3{nan, nan, nan});
    }
    FloorAndHeight(m, f, &s, &floor);
  }
  return s;
}

template <typename T>
void Append(std::string* out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // little-endian hosts (x86-64, AArch64)
  out->append(b, sizeof(T));
}

}  // namespace

MotionSampling SamplingOf(int frames, double fps, const MotionRequest& r) {
  MotionSampling s;
  s.rate = r.fps > 0 && r.fps < fps ? r.fps : fps;
  if (frames <= 0 || !(fps > 0)) return s;
  // Samples k / rate for every k whose time is within the take.
  s.samples =
      1 + static_cast<int>(std::floor((frames - 1) * s.rate / fps + 1e-9));
  return s;
}

std::size_t MotionBytesAtLeast(int samples, int points, int bones) {
  return kMotionHeaderBytes + 4 * static_cast<std::size_t>(bones) +
         static_cast<std::size_t>(samples) *
             (4 + 4 + 6 * static_cast<std::size_t>(points) + 4 + 1);
}

Result<std::string> EncodeMotion(const Motion& m,
                                 const std::vector<double>& volume_l,
                                 const MotionRequest& r,
                                 std::size_t max_bytes) {
  const MotionSampling at = SamplingOf(m.frame_count, m.fps, r);
  if (at.samples <= 0)
    return Status::InvalidArgument("the take has no frames to send");
  const Sampled s = Sample(m, r, at);
  const std::size_t bytes =
      MotionBytesAtLeast(at.samples, s.points,
                         static_cast<int>(s.bones.size())) +
      4 * s.hull.size();
  if (bytes > max_bytes)
    return Status::InvalidArgument(
        "the motion would be " + std::to_string(bytes) +
        " bytes; the server sends at most " + std::to_string(max_bytes));
  // The bounds of every coordinate sent, for the int16 step.
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<double>::infinity();
    hi[a] = -lo[a];
  }
  const auto widen = [&](double x, double y, double z) {
    const double v[3] = {x, y, z};
    for (int a = 0; a < 3; ++a)
      if (std::isfinite(v[a])) {
        lo[a] = std::min(lo[a], v[a]);
        hi[a] = std::max(hi[a], v[a]);
      }
  };
  for (const P3& q : s.xyz) widen(q[0], q[1], q[2]);
  for (const auto& h : s.hull) widen(h[0], std::nan(""), h[1]);
  for (const auto& y : s.ys) widen(std::nan(""), y[0], std::nan(""));
  for (const auto& y : s.ys) widen(std::nan(""), y[1], std::nan(""));
  double origin[3], half = 0;
  for (int a = 0; a < 3; ++a) {
    if (!(lo[a] <= hi[a])) lo[a] = hi[a] = 0;
    origin[a] = (lo[a] + hi[a]) / 2;
    half = std::max(half, (hi[a] - lo[a]) / 2);
  }
  const float step = static_cast<float>(std::max(half / 32000.0, 1e-5));
  const auto q = [&](double v, int axis) -> std::int16_t {
    if (!std::isfinite(v)) return kMissing;
    const long r = std::lround((v - origin[axis]) / step);
    return static_cast<std::int16_t>(std::clamp(r, -32767L, 32767L));
  };
  std::string out;
  out.reserve(bytes);
  out.append("KSMO", 4);
  Append<std::uint32_t>(&out, 1);
  Append<std::uint32_t>(&out, static_cast<std::uint32_t>(at.samples));
  Append<std::uint32_t>(&out, static_cast<std::uint32_t>(s.points));
  Append<std::uint32_t>(&out, static_cast<std::uint32_t>(s.bones.size()));
  Append<std::uint32_t>(&out, static_cast<std::uint32_t>(s.hull.size()));
  Append<float>(&out, static_cast<float>(at.rate));
  Append<float>(&out, static_cast<float>(m.fps));
  Append<float>(&out, step);
  for (double o : origin) Append<float>(&out, static_cast<float>(o));
  Append<std::uint32_t>(&out, s.canonical ? 1u : 0u);
  out.append(12, '\0');
  for (const auto& [a, b] : s.bones) {
    Append<std::uint16_t>(&out, static_cast<std::uint16_t>(a));
    Append<std::uint16_t>(&out, static_cast<std::uint16_t>(b));
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::uint32_t f : s.frame)
    Append<float>(&out, f < volume_l.size() && std::isfinite(volume_l[f])
                            ? static_cast<float>(volume_l[f])
                            : nan);
  for (std::uint32_t f : s.frame) Append<std::uint32_t>(&out, f);
  for (const P3& p : s.xyz) {
    const bool missing =
        !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]);
    Append<std::int16_t>(&out, missing ? kMissing : q(p[0], 0));
    Append<std::int16_t>(&out, missing ? kMissing : q(p[1], 1));
    Append<std::int16_t>(&out, missing ? kMissing : q(p[2], 2));
  }
  for (const auto& y : s.ys) {
    Append<std::int16_t>(&out, q(y[0], 1));
    Append<std::int16_t>(&out, q(y[1], 1));
  }
  for (const auto& h : s.hull) {
    Append<std::int16_t>(&out, q(h[0], 0));
    Append<std::int16_t>(&out, q(h[1], 2));
  }
  out.append(reinterpret_cast<const char*>(s.hull_n.data()), s.hull_n.size());
  return out;
}

std::shared_ptr<const std::string> MotionCache::Get(const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = index_.find(key);
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->second;
}

void MotionCache::Put(const std::string& key,
                      std::shared_ptr<const std::string> bytes) {
  if (bytes == nullptr || bytes->size() > budget_) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (index_.count(key) > 0) return;
  bytes_ += bytes->size();
  lru_.emplace_front(key, std::move(bytes));
  index_[key] = lru_.begin();
  while (bytes_ > budget_ && !lru_.empty()) {
    bytes_ -= lru_.back().second->size();
    index_.erase(lru_.back().first);
    lru_.pop_back();
  }
}

std::size_t MotionCache::bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return bytes_;
}

}  // namespace kinesphere::internal
