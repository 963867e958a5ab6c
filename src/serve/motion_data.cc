// The motion API's answer and its cache (serve/motion_data.h).
#include "serve/motion_data.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "formats/readers.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/read.h"
#include "util/huge_pages.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace {

using P3 = std::array<double, 3>;
constexpr std::int16_t kMissing = std::numeric_limits<std::int16_t>::min();

bool Finite(const P3& q) {
  return std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
}

// A sample's int16 grid: origin + step * q covers the sample's points.
struct Grid {
  double origin[3] = {0, 0, 0};
  double step = 1e-5;
  double per_step = 1e5;  // 1 / step
  std::int16_t Q(double v, int axis) const {
    if (!std::isfinite(v)) return kMissing;
    double t = (v - origin[axis]) * per_step;
    t = std::clamp(t, -32767.0, 32767.0);
    // Half away from zero, as lround, without its call.
    return static_cast<std::int16_t>(t + (t < 0 ? -0.5 : 0.5));
  }
};

// The grid of the finite points among `a` and `b`.
Grid GridOf(const std::vector<P3>& a, const P3* b, std::size_t b_count) {
  double lo[3], hi[3];
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::numeric_limits<double>::infinity();
    hi[i] = -lo[i];
  }
  auto add = [&](const P3& q) {
    if (!Finite(q)) return;
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], q[i]);
      hi[i] = std::max(hi[i], q[i]);
    }
  };
  for (const P3& q : a) add(q);
  for (std::size_t j = 0; j < b_count; ++j) add(b[j]);
  Grid g;
  double half = 0;
  for (int i = 0; i < 3; ++i) {
    if (!(lo[i] <= hi[i])) lo[i] = hi[i] = 0;
    g.origin[i] = (lo[i] + hi[i]) / 2;
    half = std::max(half, (hi[i] - lo[i]) / 2);
  }
  // 32000 of the 32767 steps: the float32 origin and step the answer
  // carries round by less than the rest.
  g.step = std::max(half / 32000.0, 1e-5);
  g.per_step = 1 / g.step;
  return g;
}

double Cross(const std::array<double, 2>& o, const std::array<double, 2>& a,
             const std::array<double, 2>& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// The convex hull of `pts`, sorted by (x, z), into `hull` (counter-
// clockwise, no collinear vertices: Andrew's monotone chain, as
// ConvexHull2D).
void Hull(std::vector<std::array<double, 2>>* pts,
          std::vector<std::array<double, 2>>* hull) {
  hull->clear();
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

// The one frame of a take as the encoder reads it: its points in the
// file's units and axes, and their presence (nullptr: all present).
struct FrameView {
  const double* points = nullptr;
  std::size_t point_count = 0;
  const std::uint8_t* present = nullptr;
};

// What the answer holds, and where each section starts.
struct Layout {
  MotionSampling at;
  bool canonical = false;
  std::size_t P = 0, N = 0;
  std::vector<std::pair<int, int>> bones;
  std::vector<int> frames;  // the take's frame of each sample
  std::size_t vol = 0, frame = 0, grid = 0, pts = 0, ys = 0, fixed = 0;
};

// The layout of an answer to `r` for a take of `frames` at `fps` whose
// points are `header`'s. InvalidArgument when it would pass `max_bytes`.
Result<Layout> LayoutOf(const Motion& header, int frames,
                        const Result<SkeletonMap>& map, const MotionRequest& r,
                        std::size_t max_bytes) {
  Layout l;
  l.at = SamplingOf(frames, header.fps, r);
  if (l.at.samples <= 0)
    return Status::InvalidArgument("the take has no frames to send");
  l.canonical = map.ok() && !r.file_points;
  l.bones = header.edges;
  if (l.canonical) {
    l.bones.clear();
    for (const auto& [a, b] : CanonicalBones())
      l.bones.emplace_back(static_cast<int>(a), static_cast<int>(b));
  }
  l.P = l.canonical ? kCanonicalJointCount : header.point_count();
  l.N = static_cast<std::size_t>(l.at.samples);
  l.fixed = MotionBytesAtLeast(l.at.samples, static_cast<int>(l.P),
                               static_cast<int>(l.bones.size())) -
            l.N;  // hull_n follows the hull
  if (l.fixed + l.N > max_bytes)
    return Status::InvalidArgument(
        "the motion would be at least " + std::to_string(l.fixed + l.N) +
        " bytes; the server sends at most " + std::to_string(max_bytes));
  l.frames.resize(l.N);
  for (std::size_t k = 0; k < l.N; ++k)
    l.frames[k] = std::min(
        frames - 1,
        l.at.first + static_cast<int>(std::lround(k * header.fps / l.at.rate)));
  l.vol = kMotionHeaderBytes + 4 * l.bones.size();
  l.frame = l.vol + 4 * l.N;
  l.grid = l.frame + 4 * l.N;
  l.pts = l.grid + 16 * l.N;
  l.ys = l.pts + 6 * l.P * l.N;
  return l;
}

// Writes the answer sample by sample: each sample's body points (y up,
// metres), its canonical joints, its grid, its height and floor hull.
class SampleWriter {
 public:
  SampleWriter(Layout layout, const Motion& header, SkeletonMap map,
               const std::vector<double>& volume_l)
      : l_(std::move(layout)),
        map_(std::move(map)),
        volume_l_(volume_l),
        unit_(header.unit),
        up_(header.up),
        metres_(MetresPer(header.unit)),
        fps_(header.fps) {
    out_.reserve(l_.fixed + 4 * 16 * l_.N + l_.N);  // hulls of <= 16
    AdviseHugePages(out_.data(), out_.capacity());
    out_.resize(l_.fixed);
    hull_n_.reserve(l_.N);
  }

  const Layout& layout() const { return l_; }

  // Sample k (the take's frame layout().frames[k]).
  void Sample(std::size_t k, const FrameView& v) {
    Points(v);
    if (l_.canonical) Joints(v);
    const P3* own = l_.canonical ? joints_.data() : file_pts_.data();
    const Grid g = GridOf(file_pts_, l_.canonical ? joints_.data() : nullptr,
                          l_.canonical ? joints_.size() : 0);
    const int f = l_.frames[k];
    const float vol = static_cast<std::size_t>(f) < volume_l_.size() &&
                              std::isfinite(volume_l_[f])
                          ? static_cast<float>(volume_l_[f])
                          : std::numeric_limits<float>::quiet_NaN();
    char* o = out_.data();
    Put<float>(o + l_.vol + 4 * k, vol);
    Put<std::uint32_t>(o + l_.frame + 4 * k, static_cast<std::uint32_t>(f));
    const float grid[4] = {
        static_cast<float>(g.origin[0]), static_cast<float>(g.origin[1]),
        static_cast<float>(g.origin[2]), static_cast<float>(g.step)};
    std::memcpy(o + l_.grid + 16 * k, grid, sizeof grid);
    char* q = o + l_.pts + 6 * k * l_.P;
    for (std::size_t p = 0; p < l_.P; ++p) {
      const P3& x = own[p];
      const bool ok = Finite(x);
      std::int16_t c[3];
      for (int a = 0; a < 3; ++a) c[a] = ok ? g.Q(x[a], a) : kMissing;
      std::memcpy(q + 6 * p, c, sizeof c);
    }
    Floor(g, o + l_.ys + 4 * k);
  }

  // The answer, once every sample is written. InvalidArgument when its
  // hulls made it pass `max_bytes`.
  Result<std::string> Finish(std::size_t max_bytes) {
    const std::size_t vertices = (out_.size() - l_.fixed) / 4;
    const std::size_t total = l_.fixed + 4 * vertices + l_.N;
    if (total > max_bytes)
      return Status::InvalidArgument(
          "the motion would be " + std::to_string(total) +
          " bytes; the server sends at most " + std::to_string(max_bytes));
    WriteHeader(static_cast<std::uint32_t>(vertices));
    out_.append(reinterpret_cast<const char*>(hull_n_.data()), l_.N);
    return std::move(out_);
  }

 private:
  void Points(const FrameView& v) {
    file_pts_.resize(v.point_count);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double* x = v.points;
    for (std::size_t p = 0; p < v.point_count; ++p, x += 3)
      file_pts_[p] =
          v.present != nullptr && v.present[p] == 0
              ? P3{nan, nan, nan}
              : ToYUp({x[0] * metres_, x[1] * metres_, x[2] * metres_}, up_);
  }

  // The canonical joints, y up: all at once, or (markers missing) each
  // joint on its own from the points present, NaN when it cannot be formed.
  void Joints(const FrameView& v) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    auto all = CanonicalJointPositions(v.points, v.point_count, v.present, map_,
                                       unit_);
    if (all.ok()) {
      for (int j = 0; j < kCanonicalJointCount; ++j)
        joints_[j] = ToYUp((*all)[j], up_);
      return;
    }
    for (int j = 0; j < kCanonicalJointCount; ++j) {
      SkeletonMap one = map_;
      one.points.fill(map_.points[j]);
      auto r = CanonicalJointPositions(v.points, v.point_count, v.present, one,
                                       unit_);
      joints_[j] = r.ok() ? ToYUp((*r)[j], up_) : P3{nan, nan, nan};
    }
  }

  // The sample's height's ends (into `ys`) and its floor hull (S_c, of
  // every body point present, as the volume curve takes them): vertices
  // appended to out_, their count to hull_n_.
  void Floor(const Grid& g, char* ys) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const P3& p : file_pts_) {
      if (!Finite(p)) continue;
      lo = std::min(lo, p[1]);
      hi = std::max(hi, p[1]);
    }
    SortedFloorPoints();
    Put<std::int16_t>(ys, g.Q(lo, 1));
    Put<std::int16_t>(ys + 2, g.Q(hi, 1));
    Hull(&xz_, &chain_);
    const std::size_t n = std::min<std::size_t>(chain_.size(), 255);
    q_.resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      q_[2 * i] = g.Q(chain_[i][0], 0);
      q_[2 * i + 1] = g.Q(chain_[i][1], 2);
    }
    out_.append(reinterpret_cast<const char*>(q_.data()), 4 * n);
    hull_n_.push_back(static_cast<std::uint8_t>(n));
  }

  // The floor points (x, z) of the body points present into xz_, sorted
  // by (x, z). The points' order is kept from sample to sample (order_),
  // where it changes little, so that an insertion sort does little.
  void SortedFloorPoints() {
    const std::size_t n = file_pts_.size();
    if (order_.size() != n) {
      order_.resize(n);
      for (std::size_t i = 0; i < n; ++i) order_[i] = i;
    }
    const auto before = [&](std::size_t a, std::size_t b) {
      const P3 &p = file_pts_[a], &q = file_pts_[b];
      const bool pf = Finite(p), qf = Finite(q);
      if (pf != qf) return pf;  // missing points last
      return pf && (p[0] < q[0] || (p[0] == q[0] && p[2] < q[2]));
    };
    for (std::size_t i = 1; i < n; ++i) {
      const std::size_t v = order_[i];
      std::size_t j = i;
      for (; j > 0 && before(v, order_[j - 1]); --j) order_[j] = order_[j - 1];
      order_[j] = v;
    }
    xz_.clear();
    for (std::size_t i : order_) {
      const P3& p = file_pts_[i];
      if (!Finite(p)) break;
      xz_.push_back({p[0], p[2]});
    }
  }

  void WriteHeader(std::uint32_t hull_vertices) {
    char* out = out_.data();
    std::memcpy(out, "KSMO", 4);
    Put<std::uint32_t>(out + 4, kMotionVersion);
    Put<std::uint32_t>(out + 8, static_cast<std::uint32_t>(l_.N));
    Put<std::uint32_t>(out + 12, static_cast<std::uint32_t>(l_.P));
    Put<std::uint32_t>(out + 16, static_cast<std::uint32_t>(l_.bones.size()));
    Put<std::uint32_t>(out + 20, hull_vertices);
    Put<float>(out + 24, static_cast<float>(l_.at.rate));
    Put<float>(out + 28, static_cast<float>(fps_));
    std::memset(out + 32, 0, 16);
    Put<std::uint32_t>(out + 48, l_.canonical ? 1u : 0u);
    std::memset(out + 52, 0, 12);
    char* b = out + kMotionHeaderBytes;
    for (const auto& [parent, child] : l_.bones) {
      Put<std::uint16_t>(b, static_cast<std::uint16_t>(parent));
      Put<std::uint16_t>(b + 2, static_cast<std::uint16_t>(child));
      b += 4;
    }
  }

  const Layout l_;
  const SkeletonMap map_;
  const std::vector<double>& volume_l_;
  const Unit unit_;
  const UpAxis up_;
  const double metres_, fps_;
  std::string out_;
  std::vector<std::uint8_t> hull_n_;
  // Scratch, per sample.
  std::vector<P3> file_pts_;
  std::array<P3, kCanonicalJointCount> joints_;
  std::vector<std::array<double, 2>> xz_, chain_;
  std::vector<std::size_t> order_;
  std::vector<std::int16_t> q_;
};

// A take that reads as `read` frames, indexed with `indexed`.
Status FramesDiffer(const std::string& path, int read, int indexed) {
  return Status::Corrupt(
      EscapeControl(path) + ": reads as " + std::to_string(read) +
      " frames but was indexed with " + std::to_string(indexed) +
      " (an indexer of another version?); re-run kinesphere-index --force");
}

// StreamBvh's frames into a SampleWriter.
class StreamEncoder : public BvhFrameSink {
 public:
  StreamEncoder(int frames, Unit unit, UpAxis up,
                const std::vector<double>& volume_l, const MotionRequest& r,
                std::size_t max_bytes)
      : frames_(frames),
        unit_(unit),
        up_(up),
        volume_l_(volume_l),
        r_(r),
        max_bytes_(max_bytes) {}

  Status Begin(const Motion& header) override {
    Motion h = header;
    h.unit = unit_;
    h.up = up_;
    Result<SkeletonMap> map = MapSkeleton(h.point_names);
    Result<Layout> l = LayoutOf(h, frames_, map, r_, max_bytes_);
    if (!l.ok()) return l.status();
    point_count_ = h.point_count();
    writer_.emplace(std::move(l).value(), h,
                    map.ok() ? std::move(map).value() : SkeletonMap{},
                    volume_l_);
    return Status::Ok();
  }
  bool Wants(int f) const override {
    return next_ < writer_->layout().N && writer_->layout().frames[next_] == f;
  }
  void Frame(int, const double* points) override {
    writer_->Sample(next_++, FrameView{points, point_count_, nullptr});
  }

  // The answer once the take is read (`read`: its frames).
  Result<std::string> Finish(const std::string& path, int read) {
    if (read != frames_ || !writer_ || next_ != writer_->layout().N)
      return FramesDiffer(path, read, frames_);
    return writer_->Finish(max_bytes_);
  }

 private:
  const int frames_;
  const Unit unit_;
  const UpAxis up_;
  const std::vector<double>& volume_l_;
  const MotionRequest r_;
  const std::size_t max_bytes_;
  std::size_t point_count_ = 0, next_ = 0;
  std::optional<SampleWriter> writer_;
};

}  // namespace

MotionSampling SamplingOf(int frames, double fps, const MotionRequest& r) {
  MotionSampling s;
  s.rate = r.fps > 0 && r.fps < fps ? r.fps : fps;
  if (frames <= 0 || !(fps > 0)) return s;
  const double from = std::ceil(std::max(0.0, r.from_s) * fps - 1e-9);
  const double to =
      r.to_s < 0 ? frames - 1.0
                 : std::min(frames - 1.0, std::floor(r.to_s * fps + 1e-9));
  if (!(from <= to)) return s;  // an empty window: no samples
  s.first = static_cast<int>(from);
  // Samples k / rate after the first for every k within the window.
  s.samples =
      1 + static_cast<int>(std::floor((to - from) * s.rate / fps + 1e-9));
  return s;
}

std::size_t MotionBytesAtLeast(int samples, int points, int bones) {
  return kMotionHeaderBytes + 4 * static_cast<std::size_t>(bones) +
         static_cast<std::size_t>(samples) *
             (4 + 4 + 16 + 6 * static_cast<std::size_t>(points) + 4 + 1);
}

Result<std::string> EncodeMotion(const Motion& m,
                                 const std::vector<double>& volume_l,
                                 const MotionRequest& r,
                                 std::size_t max_bytes) {
  Result<SkeletonMap> map = MapSkeleton(m.point_names);
  Result<Layout> l = LayoutOf(m, m.frame_count, map, r, max_bytes);
  if (!l.ok()) return l.status();
  SampleWriter w(std::move(l).value(), m,
                 map.ok() ? std::move(map).value() : SkeletonMap{}, volume_l);
  for (std::size_t k = 0; k < w.layout().N; ++k) {
    const int f = w.layout().frames[k];
    w.Sample(k, FrameView{m.frame(f), m.point_count(), m.present_row(f)});
  }
  return w.Finish(max_bytes);
}

Result<std::string> EncodeBvhMotion(const std::string& path,
                                    std::string_view text, int frames,
                                    Unit unit, UpAxis up,
                                    const std::vector<double>& volume_l,
                                    const MotionRequest& r,
                                    std::size_t max_bytes) {
  StreamEncoder enc(frames, unit, up, volume_l, r, max_bytes);
  Result<int> read = StreamBvh(path, text, &enc);
  // Messages quote the file's names and bytes: one line each (as
  // ReadMotionFromBuffers says them).
  if (!read.ok())
    return read.status().WithMessage(EscapeControl(read.status().message()));
  return enc.Finish(path, *read);
}

Result<std::string> EncodeTakeMotion(const PerformanceRecord& p,
                                     const TakeFiles& files,
                                     const std::vector<double>& volume_l,
                                     const MotionRequest& r,
                                     std::size_t max_bytes) {
  const std::optional<Unit> unit = ParseUnit(p.unit);
  const std::optional<UpAxis> up = ParseUpAxis(p.up);
  if (p.format == "bvh" && files.companions.empty() && unit && up) {
    Result<std::string> enc = EncodeBvhMotion(
        p.path, files.bytes, p.frames, *unit, *up, volume_l, r, max_bytes);
    if (enc.ok() || enc.status().code() != Status::Code::kUnsupported)
      return enc;
  }
  Result<Motion> m = ReadMotionFromBuffers(p.path, files.bytes,
                                           files.companions, RereadOptions(p));
  if (!m.ok()) return m.status();
  if (m->frame_count != p.frames)
    return FramesDiffer(p.path, m->frame_count, p.frames);
  return EncodeMotion(*m, volume_l, r, max_bytes);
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
