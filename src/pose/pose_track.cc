// The 10 fps rows of a take as a pose track (include/kinesphere/pose_track.h).
#include "kinesphere/pose_track.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <unordered_map>

namespace kinesphere {

int RowStep(double fps) {
  return std::max(1, static_cast<int>(std::lround(fps / kRowRateHz)));
}

namespace {

// The poses of the frames a track asks for, each computed once.
class PoseCache {
 public:
  PoseCache(const Motion& m, const SkeletonMap& map) : m_(m), map_(map) {}
  const FramePose* At(int f) { return Get(f).pose ? &*Get(f).pose : nullptr; }
  // The bones of frame f's pose (0 without one).
  std::uint32_t Bones(int f) { return Get(f).bones; }

 private:
  struct Entry {
    std::optional<FramePose> pose;
    std::uint32_t bones = 0;
  };
  const Entry& Get(int f) {
    auto it = poses_.find(f);
    if (it == poses_.end()) {
      Entry e;
      if (Result<FramePose> p = FramePoseOf(m_, map_, f); p.ok()) {
        e.bones = BoneMaskOf(p->pose.data(), p->pose.size());
        e.pose = std::move(p).value();
      }
      it = poses_.emplace(f, std::move(e)).first;
    }
    return it->second;
  }
  const Motion& m_;
  const SkeletonMap& map_;
  std::unordered_map<int, Entry> poses_;
};

// The context frame FrameDescriptor uses for frame t on side `side`:
// clamped to the take, then walked back toward t past frames without a
// pose or lacking a bone of t's.
int ContextFrame(PoseCache& cache, int t, int side, int d, int frames) {
  const std::uint32_t bones = cache.Bones(t);
  int g = std::clamp(t + side * d, 0, frames - 1);
  while (g != t && (cache.Bones(g) & bones) != bones) g -= side;
  return g;
}

}  // namespace

PoseTrack MakePoseTrack(const Motion& m, const SkeletonMap& map) {
  PoseTrack track;
  track.step = RowStep(m.fps);
  if (m.frame_count <= 0) return track;
  const int d =
      std::max(1, static_cast<int>(std::lround(kContextOffsetS * m.fps)));
  PoseCache cache(m, map);
  struct Frames {
    int before, centre, after;
  };
  std::vector<Frames> rows;
  for (int t = 0; t < m.frame_count; t += track.step) {
    if (cache.At(t) == nullptr) continue;
    rows.push_back({ContextFrame(cache, t, -1, d, m.frame_count), t,
                    ContextFrame(cache, t, 1, d, m.frame_count)});
  }
  for (const Frames& r : rows)
    for (int f : {r.before, r.centre, r.after}) track.frames.push_back(f);
  std::sort(track.frames.begin(), track.frames.end());
  track.frames.erase(std::unique(track.frames.begin(), track.frames.end()),
                     track.frames.end());
  const auto index = [&](int f) {
    return static_cast<std::uint32_t>(
        std::lower_bound(track.frames.begin(), track.frames.end(), f) -
        track.frames.begin());
  };
  track.poses.reserve(track.frames.size() * kPoseDim);
  for (int f : track.frames) {
    const FramePose* p = cache.At(f);
    track.poses.insert(track.poses.end(), p->pose.begin(), p->pose.end());
    track.headings.push_back(static_cast<float>(p->heading));
  }
  for (const Frames& r : rows)
    track.rows.push_back({index(r.before), index(r.centre), index(r.after)});
  const std::vector<float> all = TrackRows(track);
  track.mean = RowsMean(all.data(), track.rows.size());
  return track;
}

void TrackRow(const PoseTrack& t, std::size_t r, float* out) {
  const PoseTrack::Row& row = t.rows[r];
  const double scale = 1.0 / std::sqrt(static_cast<double>(kContextSamples));
  const double centre = t.headings[row.centre];
  const std::uint32_t parts[3] = {row.before, row.centre, row.after};
  // The context poses keep only the centre's bones (FrameDescriptor).
  const std::uint32_t bones = BoneMaskOf(
      t.poses.data() + static_cast<std::size_t>(row.centre) * kPoseDim,
      kPoseDim);
  for (int part = 0; part < kContextSamples; ++part) {
    const std::uint32_t g = parts[part];
    const float* p = t.poses.data() + static_cast<std::size_t>(g) * kPoseDim;
    float* o = out + part * kPoseDim;
    const double turn = centre - t.headings[g];
    const double c = std::cos(turn), s = std::sin(turn);
    for (int b = 0; b < kBoneCount; ++b) {
      if ((bones >> b & 1u) == 0) {
        o[3 * b] = o[3 * b + 1] = o[3 * b + 2] = 0.f;
        continue;
      }
      const double x = p[3 * b], y = p[3 * b + 1], z = p[3 * b + 2];
      o[3 * b] = static_cast<float>((x * c + z * s) * scale);
      o[3 * b + 1] = static_cast<float>(y * scale);
      o[3 * b + 2] = static_cast<float>((-x * s + z * c) * scale);
    }
  }
}

std::vector<float> TrackRows(const PoseTrack& t) {
  std::vector<float> out(t.rows.size() * kDescriptorDim);
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    TrackRow(t, r, out.data() + r * kDescriptorDim);
  return out;
}

std::vector<float> RowsMean(const float* rows, std::size_t n) {
  if (n == 0) return {};
  std::vector<double> sum(kDescriptorDim, 0.0);
  std::vector<std::size_t> count(kBoneCount, 0);
  for (std::size_t r = 0; r < n; ++r) {
    const float* row = rows + r * kDescriptorDim;
    const std::uint32_t bones = BoneMaskOf(row, kDescriptorDim);
    for (int b = 0; b < kBoneCount; ++b) {
      if ((bones >> b & 1u) == 0) continue;
      ++count[b];
      for (int base = 0; base < kDescriptorDim; base += kPoseDim)
        for (int c = 0; c < 3; ++c)
          sum[base + 3 * b + c] += row[base + 3 * b + c];
    }
  }
  std::vector<float> mean(kDescriptorDim, 0.f);
  for (int a = 0; a < kDescriptorDim; ++a) {
    const std::size_t k = count[(a % kPoseDim) / 3];
    if (k > 0) mean[a] = static_cast<float>(sum[a] / static_cast<double>(k));
  }
  return mean;
}

}  // namespace kinesphere
