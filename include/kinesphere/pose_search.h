// Query by pose: which performances of the catalog contain a characteristic
// pose like a given one, and where.
//
// The pose index (a FLANN randomized k-d forest over every key-frame's pose
// descriptor, see pose_index.h) is kept beside the catalog as
// `<db>.poses-selected.idx` (selected key-frames) and `<db>.poses-all.idx`
// (every raw extremum), with its own copy of the descriptors. It is used only
// when its tag names the catalog's id and current generation; otherwise (the
// archive changed, the file is another catalog's, damaged or old) it is
// rebuilt from the catalog and saved once, and the answer says so. Results
// are never stale. A query reads the catalog in one snapshot.
#ifndef KINESPHERE_POSE_SEARCH_H_
#define KINESPHERE_POSE_SEARCH_H_

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>

#include "kinesphere/motion.h"
#include "kinesphere/query.h"
#include "kinesphere/status.h"

namespace kinesphere {

struct PoseQueryOptions {
  std::string db_path = "kinesphere.db";
  // Exactly one pose source:
  std::string file;                      // a motion file, with frame or time
  std::optional<int> frame;              // 0-based
  std::optional<double> time_s;          // seconds: the nearest frame
  std::optional<std::int64_t> keyframe;  // a key-frame id of the catalog
  std::string pose_json;     // {"unit","up","joints":{name:[x,y,z]}}
  std::optional<Unit> unit;  // overrides for --file
  std::optional<UpAxis> up;

  int n = 10;                 // performances to return
  bool exclude_self = false;  // drop the query's own performance
  bool mirror = false;        // also match the left-right mirrored pose
  bool all_extrema = false;   // search every raw extremum, not the selection
  bool exact = false;         // brute-force scan instead of the index
  // A performance's key-frames within this distance of the query (body-size
  // units, see descriptor.h) are counted as its matches.
  double match_radius = 0.1;
  OutputFormat format = OutputFormat::kTable;
  // Where "pose index rebuilt ..." notes go (nullptr: nowhere).
  std::ostream* notes = nullptr;
};

struct PoseMatch {
  std::int64_t performance_id = 0;
  std::string path;
  std::int64_t keyframe_id = 0;
  int frame = 0;
  double time_s = 0;
  double distance = 0;    // plain L2 between descriptors, body-size units
  bool mirrored = false;  // the best match was with the mirrored pose
  int matches = 0;        // key-frames of this performance within the radius
};

struct PoseAnswer {
  std::string query;  // what the pose was, for people
  std::optional<std::int64_t> query_performance;
  std::vector<PoseMatch> results;  // best first, one per performance
  bool index_rebuilt = false;
};

// Runs the query. Bad input (unknown key-frame, frame out of range, a file
// that does not read, JSON with missing joints or an unknown unit, no
// descriptors in the catalog) is a non-OK Status saying so.
Result<PoseAnswer> FindPose(const PoseQueryOptions& options);

// FindPose, then writes the answer to `out` in `options.format`.
Status RunPose(const PoseQueryOptions& options, std::ostream& out);

}  // namespace kinesphere

#endif  // KINESPHERE_POSE_SEARCH_H_
