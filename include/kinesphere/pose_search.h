// Query by pose: which performances of the catalog contain a characteristic
// pose like a given one, and where (FindPose); which performances are other
// performances of the same dance, judged by all their key poses at once
// (FindSimilar).
//
// The descriptors searched are those of the catalog's newest descriptor
// version (descriptor.h); performances still described with an older one
// are left out and the answer says so (re-index them). Two forms of version
// 2 are searched: the context form (a pose with the moments 0.7 s before and
// after it) when the query pose has time around it (a key-frame, a frame of
// a take), the single-pose form when it has none (--pose-json, a take of
// one frame); the answer names the form.
//
// Below kExactScanBelow key-frames every query scans all descriptors
// exactly (that costs less than opening an index). Above, the pose index (a
// FLANN randomized k-d forest, see pose_index.h) is kept beside the catalog
// as `<db>.poses-<selected|all>-<form>.idx` with its own copy of the
// descriptors. It is used only when its tag names the catalog's identity,
// current state and the form; otherwise (the archive changed, the file is
// another catalog's, damaged or old) it is rebuilt from the catalog and
// saved once, and the answer says so. Results are never stale. A query
// reads the catalog in one snapshot.
//
// These functions return plain values; kinesphere::RunPose / RunSimilar
// (query.h) print them.
#ifndef KINESPHERE_POSE_SEARCH_H_
#define KINESPHERE_POSE_SEARCH_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/metadata.h"
#include "kinesphere/motion.h"
#include "kinesphere/pose_index_cache.h"
#include "kinesphere/status.h"

namespace kinesphere {

class Catalog;

// The largest -n a query takes.
inline constexpr int kMaxResults = 1000;
// Catalogs with fewer key-frames than this (in the searched set) are
// scanned exactly instead of through the index (bench/README.md).
inline constexpr std::size_t kExactScanBelow = 8000;
// A metadata filter keeping fewer than 1/kPrefilterBelow of the searchable
// performances is answered by an exact scan of theirs (bench/README.md).
inline constexpr std::size_t kPrefilterBelow = 8;

// "Nothing close": a best match farther than this (DescriptorDistance of
// the form searched) is farther than 99% of the distances from a key-frame
// of the Bandai benchmark to the nearest key-frame of the same movement
// performed in another style (bench/README.md, retrieval_bench). Such
// results are marked `far`: the archive has no pose like the query's.
inline constexpr double kNothingCloseContext = 2.3;
inline constexpr double kNothingCloseSingle = 2.0;
inline constexpr double kNothingCloseV1 = 0.19;
// The default match radius: the median of the same distances (half of the
// key poses of one movement in another style lie this close).
inline constexpr double kMatchRadiusContext = 1.0;
inline constexpr double kMatchRadiusSingle = 0.75;
inline constexpr double kMatchRadiusV1 = 0.07;
// The same two thresholds for centred context descriptors (each minus its
// take's mean, see PoseQueryOptions::uncentred), measured the same way
// (p99 1.77, median 0.66): centring brings one movement's key poses closer
// across styles, so both thresholds are smaller than the uncentred ones.
inline constexpr double kNothingCloseCentred = 1.8;
inline constexpr double kMatchRadiusCentred = 0.65;
// similar: the takes of the first stage (the symmetric key-pose score)
// re-ranked by their movement (SimilarMatch::movement_score).
inline constexpr int kRerankTakes = 10;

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

  int n = 10;  // performances to return, 1 to kMaxResults
  // Drop the query's own recording: every performance whose content hash is
  // the query's (a byte-identical copy at another path, a symlinked path,
  // the query file itself when it is in the catalog).
  bool exclude_self = false;
  bool mirror = false;       // also match the left-right mirrored pose
  bool all_extrema = false;  // search every raw extremum, not the selection
  bool exact = false;        // brute-force scan instead of the index
  // By default a pose with time around it (--keyframe, --file) is compared
  // centred: its descriptor minus its own take's mean (the mean of the
  // take's 10 fps rows) with every key-frame's minus its take's, so that a
  // performer's constant posture (a stoop, a lean) counts for nothing. With
  // `uncentred` the descriptors are compared as they are (the behaviour
  // before issue 21). A single pose (--pose-json) has no take and is
  // always compared uncentred; the answer says which (PoseAnswer::centred).
  bool uncentred = false;
  // Sets smaller than this are scanned exactly; tests and benchmarks lower
  // it to exercise the index on small catalogs.
  std::size_t exact_scan_below = kExactScanBelow;
  // A performance's key-frames within this distance of the query (units of
  // the form searched, see descriptor.h) are counted as its matches; unset:
  // the form's kMatchRadius*.
  std::optional<double> match_radius;
  // Only performances that pass (--where, --tag): the n best of those,
  // not the n best filtered afterwards. A filter keeping fewer than
  // 1/kPrefilterBelow of the searchable performances scans their
  // key-frames exactly (no index is opened); a wider one searches the
  // index, skipping the others.
  MetadataFilter filter;
  // Where "pose index rebuilt ..." notes go (nullptr: nowhere).
  std::ostream* notes = nullptr;
  // An open catalog to read instead of opening db_path (the caller keeps it
  // open and uses it from one thread at a time; a read-only one will do).
  Catalog* catalog = nullptr;
  // Indexes kept in memory here instead of files beside the catalog (see
  // PoseIndexCache); nullptr: the files.
  PoseIndexCache* index_cache = nullptr;
};

struct PoseMatch {
  std::int64_t performance_id = 0;
  std::string path;
  std::int64_t keyframe_id = 0;
  int frame = 0;
  double time_s = 0;
  double distance = 0;    // DescriptorDistance of `form`
  bool mirrored = false;  // the best match was with the mirrored pose
  bool far = false;       // beyond the form's kNothingClose* distance
  int matches = 0;        // key-frames of this performance within the radius
  // The bones the distance was taken over (descriptor.h: bit b for
  // CanonicalBones()[b]): those the query and the matched key-frame both
  // have; kAllBones unless one of them is partial.
  std::uint32_t bones = kAllBones;
  // Other performances of the same recording (byte-identical content at
  // other paths): answered once, here, by their paths.
  std::vector<std::string> same_recording;
  Metadata metadata;  // the performance's (manifests, metadata.h)
};

struct PoseAnswer {
  std::string query;  // what the pose was, for people
  // The query's own recording (the performances sharing its content hash),
  // whether or not they were excluded.
  std::vector<std::int64_t> self;
  PoseForm form = PoseForm::kContext;
  bool centred = false;  // descriptors minus their take means (see uncentred)
  // The bones the query pose has (a partial pose: --pose-json with some
  // joints, a key-frame with markers missing): the search is over these.
  std::uint32_t query_bones = kAllBones;
  int descriptor_version = 0;
  int searched = 0;    // key-frames searched
  bool exact = false;  // the answer is exact (a scan, not the index)
  bool index_rebuilt = false;
  double match_radius = 0;  // the radius used
  double far_beyond = 0;    // the form's kNothingClose* distance
  // Things the user should know (performances with old descriptors left
  // out, re-index advice).
  std::vector<std::string> notes;
  // With a filter: what it is (MetadataFilter::Describe) and how many
  // searchable performances pass it.
  std::string filter;
  int filter_performances = 0;
  std::vector<PoseMatch> results;  // best first, one per performance
};

// Runs the query. Bad input (unknown key-frame, frame out of range, a file
// that does not read, JSON with missing joints or an unknown unit, no
// descriptors in the catalog, -n out of range) is a non-OK Status saying so.
Result<PoseAnswer> FindPose(const PoseQueryOptions& options);

// "Other performances of this dance".
struct SimilarOptions {
  std::string db_path = "kinesphere.db";
  // Exactly one source: a performance of the catalog (id, path or unique
  // suffix), or a motion file (read, its key-frames found as the indexer
  // would).
  std::string performance;
  std::string file;
  std::optional<Unit> unit;  // overrides for `file`
  std::optional<UpAxis> up;
  int n = 10;          // 1 to kMaxResults
  bool exact = false;  // brute-force scans instead of the index
  // The key poses compared as they are, not centred (PoseQueryOptions).
  bool uncentred = false;
  // Leave the first stage's order (the key poses alone) as it is: no
  // re-ranking of its best kRerankTakes by their movement.
  bool no_rerank = false;
  std::size_t exact_scan_below = kExactScanBelow;  // as in PoseQueryOptions
  MetadataFilter filter;                           // as in PoseQueryOptions
  // At most this many of the query's selected key-frames are compared (0:
  // all of them): a query with more is represented by this many, spread
  // evenly over its time, and a note says so. A long take (an hour of
  // dance has thousands of key poses) otherwise costs seconds to minutes;
  // kinesphere-serve bounds its work per request with it.
  int max_query_keyframes = 0;
  std::ostream* notes = nullptr;
  Catalog* catalog = nullptr;             // as in PoseQueryOptions
  PoseIndexCache* index_cache = nullptr;  // as in PoseQueryOptions
};

struct MatchedKeyframe {
  int query_frame = 0;           // a selected key-frame of the query (0-based)
  std::int64_t keyframe_id = 0;  // its best match in the result
  int frame = 0;
  double distance = 0;
  std::uint32_t bones = kAllBones;  // compared, as PoseMatch::bones
};

struct SimilarMatch {
  std::int64_t performance_id = 0;
  std::string path;
  // The symmetric mean best distance: the mean, over the query's selected
  // key-frames, of the distance to the nearest key-frame of this
  // performance, plus the same from this performance to the query, halved.
  // Lower is more similar; the unit is the descriptor's (context form,
  // centred unless SimilarAnswer::centred is false).
  double score = 0;
  // The movement score of the second stage, for the first stage's best
  // kRerankTakes: CSD = (sub(Q in A) + sub(A in Q)) / 2 over the two takes'
  // 10 fps rows (centred like `score`), sub being subsequence DTW in which
  // every row of one take is matched once inside the other at 1/3 to 2
  // times its tempo (src/search/sub_dtw.h); the mean distance of matched
  // rows, in the descriptor's unit. Those takes come first, ordered by it;
  // the others follow by `score`. Unset for the others, and when a take is
  // too short to be matched inside the other at those tempi (infinite).
  std::optional<double> movement_score;
  // How many of the query's key-frames have their nearest neighbor in the
  // archive (outside the query's own recording) in this performance.
  int votes = 0;
  // How many of `matched` were compared over fewer than all bones.
  int partial = 0;
  bool far = false;                         // score beyond kNothingCloseContext
  std::vector<MatchedKeyframe> matched;     // one per query key-frame
  std::vector<std::string> same_recording;  // as in PoseMatch
  Metadata metadata;                        // as in PoseMatch
};

struct SimilarAnswer {
  std::string query;  // for people
  // A performance of the catalog as the query: its id and path (0 and ""
  // for --file).
  std::int64_t query_id = 0;
  std::string query_path;
  Metadata query_metadata;         // the query performance's (none for --file)
  std::vector<std::int64_t> self;  // the query's recording, excluded
  int query_keyframes = 0;
  double far_beyond = 0;  // scores beyond this are `far`
  PoseForm form = PoseForm::kContext;
  bool centred = false;  // key poses and rows minus their take means
  int reranked = 0;      // results with a movement_score
  int descriptor_version = 0;
  bool index_rebuilt = false;
  std::vector<std::string> notes;
  std::string filter;  // as in PoseAnswer
  int filter_performances = 0;
  std::vector<SimilarMatch> results;  // most similar first
};

// Ranks the performances by how alike their key poses are to the query's
// (see SimilarMatch::score). Errors as for FindPose; a query without
// selected key-frames with descriptors is InvalidArgument saying why.
Result<SimilarAnswer> FindSimilar(const SimilarOptions& options);

}  // namespace kinesphere

#endif  // KINESPHERE_POSE_SEARCH_H_
