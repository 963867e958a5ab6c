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
// Room round the file's points for canonical joints that are estimates
// (extrapolated, SkeletonMap) and may lie outside them, metres.
constexpr double kMargin = 0.5;

bool Finite(const P3& q) {
  return std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
}

// Point p of frame f in metres, y up (NaN when missing).
P3 PointOf(const Motion& m, int f, std::size_t p, double metres) {
  if (!m.is_present(f, p)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  const double* x = m.frame(f) + 3 * p;
  return ToYUp({x[0] * metres, x[1] * metres, x[2] * metres}, m.up);
}

// The int16 grid of the answer: origin + step * q covers every sampled
// point of the file (and kMargin round them).
struct Grid {
  double origin[3] = {0, 0, 0};
  double step = 1e-5;
  std::int16_t Q(double v, int axis) const {
    if (!std::isfinite(v)) return kMissing;
    const long r = std::lround((v - origin[axis]) / step);
    return static_cast<std::int16_t>(std::clamp(r, -32767L, 32767L));
  }
};
Grid GridOf(const Motion& m, const std::vector<int>& frames) {
  const double metres = MetresPer(m.unit);
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<double>::infinity();
    hi[a] = -lo[a];
  }
  for (int f : frames)
    for (std::size_t p = 0; p < m.point_count(); ++p) {
      const P3 q = PointOf(m, f, p, metres);
      if (!Finite(q)) continue;
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], q[a]);
        hi[a] = std::max(hi[a], q[a]);
      }
    }
  Grid g;
  double half = 0;
  for (int a = 0; a < 3; ++a) {
    if (!(lo[a] <= hi[a])) lo[a] = hi[a] = 0;
    g.origin[a] = (lo[a] + hi[a]) / 2;
    half = std::max(half, (hi[a] - lo[a]) / 2 + kMargin);
  }
  g.step = std::max(half / 32000.0, 1e-5);
  return g;
}

// The canonical joints of frame f, y up: all at once, or (markers missing)
// each joint on its own from the points present, NaN when it cannot be
// formed.
void CanonicalJoints(const Motion& m, const SkeletonMap& map, int f,
                     std::array<P3, kCanonicalJointCount>* out) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto all = CanonicalJointPositions(m.frame(f), m.point_count(),
                                     m.present_row(f), map, m.unit);
  if (all.ok()) {
    for (int j = 0; j < kCanonicalJointCount; ++j)
      (*out)[j] = ToYUp((*all)[j], m.up);
    return;
  }
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    SkeletonMap one = map;
    one.points.fill(map.points[j]);
    auto r = CanonicalJointPositions(m.frame(f), m.point_count(),
                                     m.present_row(f), one, m.unit);
    (*out)[j] = r.ok() ? ToYUp((*r)[j], m.up) : P3{nan, nan, nan};
  }
}

double Cross(const std::array<double, 2>& o, const std::array<double, 2>& a,
             const std::array<double, 2>& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// The convex hull of `pts` (sorted here; counter-clockwise, no collinear
// vertices: Andrew's monotone chain, as ConvexHull2D) into `hull`.
void Hull(std::vector<std::array<double, 2>>* pts,
          std::vector<std::array<double, 2>>* hull) {
  hull->clear();
  std::sort(pts->begin(), pts->end());
  pts->erase(std::unique(pts->begin(), pts->end()), pts->end());
  const int n = static_cast<int>(pts->size());
  if (n < 3) return;
  hull->resize(2 * n);
  int k = 0;
  for (int i = 0; i < n; ++i) {
    while (k >= 2 && Cross((*hull)[k - 2], (*hull)[k - 1], (*pts)[i]) <= 0) --k;
    (*hull)[k++] = (*pts)[i];
  }
  for (int i = n - 2, t = k + 1; i >= 0; --i) {
    while (k >= t && Cross((*hull)[k - 2], (*hull)[k - 1], (*pts)[i]) <= 0) --k;
    (*hull)[k++] = (*pts)[i];
  }
  hull->resize(k - 1);
}

// Appends `v` little-endian (x86-64 and AArch64 are).
template <typename T>
void Put(char* at, T v) {
  std::memcpy(at, &v, sizeof(T));
}

// The sections that follow the points, of one sample: its height's ends
// (into `ys`), its floor hull's vertices and their count.
struct Floor {
  std::vector<std::int16_t> hull;
  std::vector<std::uint8_t> hull_n;
  std::vector<std::array<double, 2>> pts, chain;  // scratch
};
void FloorOf(const Motion& m, int f, const Grid& g, char* ys, Floor* fl) {
  const double metres = MetresPer(m.unit);
  fl->pts.clear();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t p = 0; p < m.point_count(); ++p) {
    const P3 q = PointOf(m, f, p, metres);
    if (!Finite(q)) continue;
    fl->pts.push_back({q[0], q[2]});
    lo = std::min(lo, q[1]);
    hi = std::max(hi, q[1]);
  }
  Put<std::int16_t>(ys, g.Q(lo, 1));
  Put<std::int16_t>(ys + 2, g.Q(hi, 1));
  Hull(&fl->pts, &fl->chain);
  const std::size_t n = std::min<std::size_t>(fl->chain.size(), 255);
  for (std::size_t i = 0; i < n; ++i) {
    fl->hull.push_back(g.Q(fl->chain[i][0], 0));
    fl->hull.push_back(g.Q(fl->chain[i][1], 2));
  }
  fl->hull_n.push_back(static_cast<std::uint8_t>(n));
}

void WriteHeader(const MotionSampling& at, double fps, std::uint32_t points,
                 const std::vector<std::pair<int, int>>& bones,
                 std::uint32_t hull_vertices, const Grid& g, bool canonical,
                 char* out) {
  std::memcpy(out, "KSMO", 4);
  Put<std::uint32_t>(out + 4, 1);
  Put<std::uint32_t>(out + 8, static_cast<std::uint32_t>(at.samples));
  Put<std::uint32_t>(out + 12, points);
  Put<std::uint32_t>(out + 16, static_cast<std::uint32_t>(bones.size()));
  Put<std::uint32_t>(out + 20, hull_vertices);
  Put<float>(out + 24, static_cast<float>(at.rate));
  Put<float>(out + 28, static_cast<float>(fps));
  Put<float>(out + 32, static_cast<float>(g.step));
  for (int a = 0; a < 3; ++a)
    Put<float>(out + 36 + 4 * a, static_cast<float>(g.origin[a]));
  Put<std::uint32_t>(out + 48, canonical ? 1u : 0u);
  char* b = out + kMotionHeaderBytes;
  for (const auto& [parent, child] : bones) {
    Put<std::uint16_t>(b, static_cast<std::uint16_t>(parent));
    Put<std::uint16_t>(b + 2, static_cast<std::uint16_t>(child));
    b += 4;
  }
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
  Result<SkeletonMap> map = MapSkeleton(m.point_names);
  const bool canonical = map.ok() && !r.file_points;
  std::vector<std::pair<int, int>> bones = m.edges;
  if (canonical) {
    bones.clear();
    for (const auto& [a, b] : CanonicalBones())
      bones.emplace_back(static_cast<int>(a), static_cast<int>(b));
  }
  const std::size_t P = canonical ? kCanonicalJointCount : m.point_count();
  const std::size_t N = static_cast<std::size_t>(at.samples);
  const std::size_t fixed = MotionBytesAtLeast(at.samples, static_cast<int>(P),
                                               static_cast<int>(bones.size())) -
                            N;  // hull_n follows the hull
  if (fixed + N > max_bytes)
    return Status::InvalidArgument(
        "the motion would be at least " + std::to_string(fixed + N) +
        " bytes; the server sends at most " + std::to_string(max_bytes));
  std::vector<int> frames(N);
  for (std::size_t k = 0; k < N; ++k)
    frames[k] = std::min(m.frame_count - 1,
                         static_cast<int>(std::lround(k * m.fps / at.rate)));
  const Grid g = GridOf(m, frames);
  std::string out;
  out.reserve(fixed + 4 * 16 * N + N);  // hulls of up to 16 vertices
  out.resize(fixed);
  char* vol = out.data() + kMotionHeaderBytes + 4 * bones.size();
  char* frame = vol + 4 * N;
  char* pts = frame + 4 * N;
  char* ys = pts + 6 * P * N;
  Floor fl;
  fl.hull.reserve(2 * 16 * N);
  fl.hull_n.reserve(N);
  const double metres = MetresPer(m.unit);
  std::array<P3, kCanonicalJointCount> joints;
  for (std::size_t k = 0; k < N; ++k) {
    const int f = frames[k];
    const float v = static_cast<std::size_t>(f) < volume_l.size() &&
                            std::isfinite(volume_l[f])
                        ? static_cast<float>(volume_l[f])
                        : std::numeric_limits<float>::quiet_NaN();
    Put<float>(vol + 4 * k, v);
    Put<std::uint32_t>(frame + 4 * k, static_cast<std::uint32_t>(f));
    if (canonical) CanonicalJoints(m, *map, f, &joints);
    for (std::size_t p = 0; p < P; ++p) {
      const P3 q = canonical ? joints[p] : PointOf(m, f, p, metres);
      char* at_p = pts + 6 * (k * P + p);
      const bool ok = Finite(q);
      for (int a = 0; a < 3; ++a)
        Put<std::int16_t>(at_p + 2 * a, ok ? g.Q(q[a], a) : kMissing);
    }
    FloorOf(m, f, g, ys + 4 * k, &fl);
  }
  const std::size_t vertices = fl.hull.size() / 2;
  if (fixed + 4 * vertices + N > max_bytes)
    return Status::InvalidArgument(
        "the motion would be " + std::to_string(fixed + 4 * vertices + N) +
        " bytes; the server sends at most " + std::to_string(max_bytes));
  WriteHeader(at, m.fps, static_cast<std::uint32_t>(P), bones,
              static_cast<std::uint32_t>(vertices), g, canonical, out.data());
  out.append(reinterpret_cast<const char*>(fl.hull.data()), 2 * fl.hull.size());
  out.append(reinterpret_cast<const char*>(fl.hull_n.data()), N);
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
