// What a pose query searches with (internal): FindPose's pose, from a
// key-frame of the catalog, a frame of a motion file or joint positions in
// JSON (search/pose_json.h); FindSimilar's key poses, a performance's or a
// motion file's selected key-frames; and the query's own recording, the
// performances that hold its content.
#ifndef KINESPHERE_SEARCH_QUERY_POSE_H_
#define KINESPHERE_SEARCH_QUERY_POSE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/motion.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/pose_track.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// The form a search of descriptor `version` compares: version 1's own;
// version 2's context form for a pose with time around it, else its
// single-pose form.
PoseForm FormFor(int version, bool has_time);

// The left-right mirror image of a descriptor of `form`.
std::vector<float> Mirror(const std::vector<float>& d, PoseForm form);

// FindPose's query pose: its descriptor and form, what it is for people,
// and its own recording (empty for a pose in JSON).
struct QueryPose {
  std::vector<float> descriptor;
  PoseForm form = PoseForm::kContext;
  std::string what;
  std::vector<std::int64_t> self;
  // The mean of the query's take (search/centring.h): the key-frame's
  // take's as stored, the file's computed; empty for a pose in JSON, a take
  // of one frame, or a take indexed before the means were stored.
  std::vector<float> take_mean;
};
// The pose of key-frame `id`, which must have a descriptor of `version`.
Result<QueryPose> FromKeyframe(Catalog& cat, std::int64_t id, int version);
// The pose of options.file at options.frame or options.time_s.
Result<QueryPose> FromFile(Catalog& cat, const PoseQueryOptions& options,
                           int version);
// The pose in the --pose-json file at `path` (the single-pose form).
Result<QueryPose> FromJson(const std::string& path, int version);

// FindSimilar's query: its selected key-frames' descriptors of the
// context form, with the query's recording.
struct QueryKeyPoses {
  std::string what;     // for people
  std::int64_t id = 0;  // a performance of the catalog, or 0 (a file)
  std::string path;     // its path ("" for a file)
  std::vector<std::int64_t> self;
  // (frame, descriptor) per selected key-frame with a descriptor.
  std::vector<std::pair<int, std::vector<float>>> poses;
  // Its 10 fps rows and take mean (no rows, and no mean, for a take indexed
  // before they were stored).
  PoseTrack track;
};
// A performance of the catalog (an id, a path, or a unique suffix: what a
// person typed), which must have descriptors of `version`.
Result<QueryKeyPoses> KeyPosesOfPerformance(Catalog& cat,
                                            const std::string& spec,
                                            int version);
// A motion file read and its key-frames selected as the indexer would,
// described in `form` of `version`.
Result<QueryKeyPoses> KeyPosesOfFile(Catalog& cat, const std::string& path,
                                     std::optional<Unit> unit,
                                     std::optional<UpAxis> up, int version,
                                     PoseForm form);

// Phrase search's query take: its 10 fps rows, rate and length, and its
// recording.
struct QueryTrack {
  std::string what;     // for people
  std::int64_t id = 0;  // a performance of the catalog, or 0 (a file)
  std::string path;     // its path ("" for a file)
  double fps = 0;
  int frames = 0;
  std::vector<std::int64_t> self;
  PoseTrack track;
};
// A performance of the catalog (what a person typed); NotFound when it has
// no rows stored (indexed before they were, or its file no longer reads).
Result<QueryTrack> TrackOfPerformance(Catalog& cat, const std::string& spec);
// A motion file read, its rows made as the indexer would.
Result<QueryTrack> TrackOfFile(Catalog& cat, const std::string& path,
                               std::optional<Unit> unit,
                               std::optional<UpAxis> up);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_QUERY_POSE_H_
