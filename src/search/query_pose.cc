// What a pose query searches with (src/search/query_pose.h).
#include "search/query_pose.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "search/pose_json.h"
#include "util/file_io.h"
#include "util/nearest_name.h"

namespace kinesphere::internal {
namespace {

namespace fs = std::filesystem;

// A motion file read for a query, with its content hash and real path.
struct QueryTake {
  Motion motion;
  std::string hash;
  std::string real_path;
};

Result<QueryTake> ReadQueryTake(const std::string& path,
                                std::optional<Unit> unit,
                                std::optional<UpAxis> up) {
  ReadOptions ro;
  ro.unit = unit;
  ro.up = up;
  Result<TakeFiles> files = ReadTakeFiles(path, CompanionFiles(path, ro));
  if (!files.ok()) return files.status();
  QueryTake t;
  t.hash = files->content_hash;
  Result<Motion> m =
      ReadMotionFromBuffers(path, files->bytes, files->companions, ro);
  if (!m.ok()) return m.status();
  if (m->frame_count == 0)
    return Status::InvalidArgument(path + ": the take has no frames");
  t.motion = std::move(m).value();
  std::error_code ec;
  const fs::path real = fs::weakly_canonical(fs::absolute(path, ec), ec);
  t.real_path = ec ? std::string() : real.string();
  return t;
}

// The query's own recording: the performances with its content hash, and
// the one stored under its real path.
Result<std::vector<std::int64_t>> SelfOf(Catalog& cat, const std::string& hash,
                                         const std::string& real_path) {
  Result<std::vector<std::int64_t>> same = cat.PerformancesWithHash(hash);
  if (!same.ok()) return same.status();
  std::set<std::int64_t> self(same->begin(), same->end());
  if (!real_path.empty()) {
    Result<std::int64_t> at = cat.IdOfPath(real_path);
    if (!at.ok()) return at.status();
    if (*at != 0) self.insert(*at);
  }
  return std::vector<std::int64_t>(self.begin(), self.end());
}

// The descriptor of frame `f` of a take for a search of `version`: the
// context form when the take has time around the frame, else the single
// form (version 2); version 1's own.
Result<std::vector<float>> DescribeFrame(const Motion& m,
                                         const SkeletonMap& map, int f,
                                         int version, PoseForm* form) {
  *form = FormFor(version, m.frame_count > 1);
  if (*form == PoseForm::kV1) {
    Result<double> size = TakeBodySize(m, map);
    if (!size.ok()) return size.status();
    return FrameDescriptorV1(m, map, f, *size);
  }
  if (*form == PoseForm::kSingle)
    return PoseDescriptor(m.frame(f), m.point_count(), m.present_row(f), map,
                          m.unit, m.up);
  return FrameDescriptor(m, map, f);
}

}  // namespace

PoseForm FormFor(int version, bool has_time) {
  if (version < 2) return PoseForm::kV1;
  return has_time ? PoseForm::kContext : PoseForm::kSingle;
}

std::vector<float> Mirror(const std::vector<float>& d, PoseForm form) {
  return form == PoseForm::kV1 ? MirrorDescriptorV1(d) : MirrorDescriptor(d);
}

Result<QueryPose> FromKeyframe(Catalog& cat, std::int64_t id, int version) {
  Result<KeyframeRecord> k = cat.Keyframe(id);
  if (!k.ok()) return k.status();
  Result<PerformanceRecord> p = cat.GetWithoutCounts(k->performance_id);
  if (!p.ok()) return p.status();
  if (k->descriptor.empty())
    return Status::InvalidArgument(
        "key-frame " + std::to_string(id) + " (" + p->path +
        ") has no pose descriptor: " +
        p->descriptor_note.value_or("its pose could not be measured"));
  if (p->descriptor_version != version)
    return Status::InvalidArgument(
        "key-frame " + std::to_string(id) + " (" + p->path +
        ") has a version-" + std::to_string(p->descriptor_version) +
        " pose descriptor and the catalog is searched with version " +
        std::to_string(version) + ": re-index that take (kinesphere-index " +
        p->path + ")");
  QueryPose q;
  q.descriptor = k->descriptor;
  q.form = FormFor(version, true);
  q.what = "key-frame " + std::to_string(id) + " of " + p->path + " (frame " +
           std::to_string(k->frame) + ")";
  Result<std::vector<float>> mean = cat.TakeMean(p->id);
  if (!mean.ok()) return mean.status();
  q.take_mean = std::move(mean).value();
  Result<std::vector<std::int64_t>> self =
      SelfOf(cat, p->content_hash, p->path);
  if (!self.ok()) return self.status();
  q.self = std::move(self).value();
  return q;
}

Result<QueryPose> FromFile(Catalog& cat, const PoseQueryOptions& o,
                           int version) {
  Result<QueryTake> t = ReadQueryTake(o.file, o.unit, o.up);
  if (!t.ok()) return t.status();
  const Motion& m = t->motion;
  const double duration = m.frame_count / m.fps;
  int frame = 0;
  if (o.frame) {
    frame = *o.frame;
  } else if (o.time_s) {
    const double last_s = (m.frame_count - 1) / m.fps;
    if (!std::isfinite(*o.time_s) || *o.time_s < 0 ||
        *o.time_s > last_s + 0.5 / m.fps) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    ": --time %g is out of range: the take lasts %.3f s "
                    "(frames 0 to %d at %.4g fps)",
                    *o.time_s, duration, m.frame_count - 1, m.fps);
      return Status::InvalidArgument(o.file + buf);
    }
    frame = std::min(m.frame_count - 1,
                     static_cast<int>(std::lround(*o.time_s * m.fps)));
  } else {
    return Status::InvalidArgument("--file needs --frame N or --time S");
  }
  if (frame < 0 || frame >= m.frame_count) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  ": frame %d is out of range: the take has frames 0 to %d "
                  "(%.3f s at %.4g fps)",
                  frame, m.frame_count - 1, duration, m.fps);
    return Status::InvalidArgument(o.file + buf);
  }
  Result<SkeletonMap> map = MapSkeleton(m.point_names);
  if (!map.ok()) return map.status().WithContext(o.file);
  QueryPose q;
  Result<std::vector<float>> d =
      DescribeFrame(m, *map, frame, version, &q.form);
  if (!d.ok()) return d.status().WithContext(o.file);
  q.descriptor = std::move(d).value();
  if (q.form == PoseForm::kContext) q.take_mean = MakePoseTrack(m, *map).mean;
  char when[64];
  std::snprintf(when, sizeof when, " frame %d (%.3f s)", frame, frame / m.fps);
  q.what = o.file + when;
  Result<std::vector<std::int64_t>> self = SelfOf(cat, t->hash, t->real_path);
  if (!self.ok()) return self.status();
  q.self = std::move(self).value();
  return q;
}

Result<QueryPose> FromJson(const std::string& path, int version) {
  std::string text;
  KINESPHERE_RETURN_IF_ERROR(ReadFileBytes(path, &text));
  Result<Motion> m = ParsePoseJson(text, path);
  if (!m.ok()) return m.status();
  if (version < 2) {  // version 1 knows whole bodies only
    Result<SkeletonMap> map = MapSkeleton(m->point_names);
    if (!map.ok()) return map.status().WithContext(path);
    QueryPose q;
    Result<std::vector<float>> d = DescribeFrame(*m, *map, 0, version, &q.form);
    if (!d.ok()) return d.status().WithContext(path);
    q.descriptor = std::move(d).value();
    q.what = "the pose in " + path;
    return q;
  }
  std::vector<std::string> unused;
  Result<SkeletonMap> map = MapPartialSkeleton(m->point_names, &unused);
  if (!map.ok()) return map.status().WithContext(path);
  if (!unused.empty()) {
    // A partial pose with a name that forms nothing: a slip, most likely.
    std::vector<std::string> accepted = AcceptedJointNames();
    for (int j = 0; j < kCanonicalJointCount; ++j)
      accepted.emplace_back(CanonicalJointName(static_cast<CanonicalJoint>(j)));
    const std::string near = NearestName(unused.front(), accepted);
    std::string list;
    for (std::size_t i = 0; i < AcceptedJointNames().size(); ++i)
      list += (i ? ", " : "") + AcceptedJointNames()[i];
    return Status::InvalidArgument(
        path + ": '" + unused.front() + "' is not a joint name" +
        (near.empty() ? "" : "; did you mean '" + near + "'?") +
        " (accepted: the joint names of a BVH skeleton or the marker labels "
        "kinesphere knows, e.g. " +
        list + ")");
  }
  QueryPose q;
  q.form = FormFor(version, false);
  Result<std::vector<float>> d =
      PoseDescriptor(m->frame(0), m->point_count(), m->present_row(0), *map,
                     m->unit, m->up, kBoneCount - 1);
  if (!d.ok()) return d.status().WithContext(path);
  q.descriptor = std::move(d).value();
  q.what = "the pose in " + path;
  return q;
}

// The query's key poses of a performance of the catalog.
Result<QueryKeyPoses> KeyPosesOfPerformance(Catalog& cat,
                                            const std::string& spec,
                                            int version) {
  Result<PerformanceRecord> found = cat.FindOne(spec);
  if (!found.ok()) return found.status();
  const PerformanceRecord& p = *found;
  QueryKeyPoses q;
  q.what = "performance " + std::to_string(p.id) + " (" + p.path + ")";
  q.id = p.id;
  q.path = p.path;
  if (p.descriptor_note)
    return Status::InvalidArgument(
        q.what + " has no pose descriptors: " + *p.descriptor_note);
  if (p.descriptor_version != version)
    return Status::InvalidArgument(
        q.what + " has version-" + std::to_string(p.descriptor_version) +
        " pose descriptors and the catalog is searched with version " +
        std::to_string(version) + ": re-index it (kinesphere-index " + p.path +
        ")");
  Result<std::vector<KeyframeRecord>> kfs = cat.Keyframes(p.id, true);
  if (!kfs.ok()) return kfs.status();
  for (KeyframeRecord& k : *kfs)
    if (!k.descriptor.empty())
      q.poses.emplace_back(k.frame, std::move(k.descriptor));
  if (Result<PoseTrack> track = cat.Track(p.id); track.ok())
    q.track = std::move(track).value();
  else if (track.status().code() != Status::Code::kNotFound)
    return track.status();
  Result<std::vector<std::int64_t>> self = SelfOf(cat, p.content_hash, p.path);
  if (!self.ok()) return self.status();
  q.self = std::move(self).value();
  return q;
}

Result<QueryKeyPoses> KeyPosesOfFile(Catalog& cat, const std::string& path,
                                     std::optional<Unit> unit,
                                     std::optional<UpAxis> up, int version,
                                     PoseForm form) {
  Result<QueryTake> t = ReadQueryTake(path, unit, up);
  if (!t.ok()) return t.status();
  QueryKeyPoses q;
  q.what = path;
  Result<SkeletonMap> map = MapSkeleton(t->motion.point_names);
  if (!map.ok()) return map.status().WithContext(path);
  IndexedTake take = BuildTake(t->motion, TakeOptions{});
  q.track = std::move(take.track);
  for (const KeyframeRecord& k : take.keyframes) {
    if (!k.selected) continue;
    PoseForm described;
    Result<std::vector<float>> d =
        DescribeFrame(t->motion, *map, k.frame, version, &described);
    if (d.ok() && described == form)
      q.poses.emplace_back(k.frame, std::move(d).value());
  }
  Result<std::vector<std::int64_t>> self = SelfOf(cat, t->hash, t->real_path);
  if (!self.ok()) return self.status();
  q.self = std::move(self).value();
  return q;
}

Result<QueryTrack> TrackOfPerformance(Catalog& cat, const std::string& spec) {
  Result<PerformanceRecord> found = cat.FindOne(spec);
  if (!found.ok()) return found.status();
  const PerformanceRecord& p = *found;
  QueryTrack q;
  q.what = "performance " + std::to_string(p.id) + " (" + p.path + ")";
  q.id = p.id;
  q.path = p.path;
  q.fps = p.fps;
  q.frames = p.frames;
  Result<PoseTrack> track = cat.Track(p.id);
  if (!track.ok() && track.status().code() != Status::Code::kNotFound)
    return track.status();
  if (!track.ok() || track->size() == 0)
    return Status::NotFound(
        q.what +
        " has no 10 fps rows stored: it was indexed by an older "
        "kinesphere-index, or its file no longer reads, or no frame has every "
        "canonical joint; re-index it (kinesphere-index " +
        p.path + ")");
  q.track = std::move(track).value();
  Result<std::vector<std::int64_t>> self = SelfOf(cat, p.content_hash, p.path);
  if (!self.ok()) return self.status();
  q.self = std::move(self).value();
  return q;
}

Result<QueryTrack> TrackOfFile(Catalog& cat, const std::string& path,
                               std::optional<Unit> unit,
                               std::optional<UpAxis> up) {
  Result<QueryTake> t = ReadQueryTake(path, unit, up);
  if (!t.ok()) return t.status();
  QueryTrack q;
  q.what = path;
  q.fps = t->motion.fps;
  q.frames = t->motion.frame_count;
  Result<SkeletonMap> map = MapSkeleton(t->motion.point_names);
  if (!map.ok()) return map.status().WithContext(path);
  // As the indexer makes them (glitched points interpolated), so that a
  // file and its catalog take give the same rows.
  q.track = BuildTake(t->motion, TakeOptions{}).track;
  Result<std::vector<std::int64_t>> self = SelfOf(cat, t->hash, t->real_path);
  if (!self.ok()) return self.status();
  q.self = std::move(self).value();
  return q;
}

}  // namespace kinesphere::internal
