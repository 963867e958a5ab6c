// Answers from the catalog, formatted for people (table) or programs (JSON,
// CSV). Units: litres, square metres, metres, seconds; frames 0-based.
#ifndef KINESPHERE_QUERY_H_
#define KINESPHERE_QUERY_H_

#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/compare.h"
#include "kinesphere/metadata.h"
#include "kinesphere/phrase_search.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/read.h"
#include "kinesphere/status.h"
#include "kinesphere/summary_svg.h"

namespace kinesphere {

enum class OutputFormat { kTable, kJson, kCsv };
std::optional<OutputFormat> ParseOutputFormat(const std::string& name);

struct ListOptions {
  std::string db_path = "kinesphere.db";
  OutputFormat format = OutputFormat::kTable;
  // Only the performances that pass (--where, --tag; metadata.h).
  MetadataFilter filter;
  // When not empty (--copies-of PERF): only the performances whose content
  // is byte-identical to this one's (it included), i.e. its copy group.
  std::string copies_of;
  // Only the takes whose files no longer read (--unreadable): kept with
  // their ids and metadata, without key-frames (Catalog::MarkUnreadable).
  bool unreadable_only = false;
  // Where to say how the catalog was opened when it matters (read as an
  // immutable file on read-only media), or nullptr.
  std::ostream* notes = nullptr;
};

struct SummaryOptions {
  std::string db_path = "kinesphere.db";
  // An id, a path, or a unique file-name / path suffix.
  std::string performance;
  bool all = false;  // every raw extremum, not only the selected key-frames
  OutputFormat format = OutputFormat::kTable;
  // Also write the summary picture here; "-": write only the picture, to
  // `out` (no table, JSON or CSV). A failed write says why (errno).
  std::string svg_path;
  std::ostream* notes = nullptr;  // as ListOptions::notes
  // At most this many key-frames (the most prominent) get a figure in the
  // picture; <= 0: all. The table, JSON and CSV list every key-frame.
  int svg_max_keyframes = kDefaultSummaryMaxKeyframes;
};

// Both open the catalog for reading only (they never create or change it)
// and read it in one read transaction: one snapshot, whatever an indexer
// commits meanwhile.
//
// Writes the catalog's performances to `out`.
Status RunList(const ListOptions& options, std::ostream& out);
// Writes one performance's key-frame summary to `out`. An unknown or
// ambiguous performance is kNotFound / kInvalidArgument, listing candidates.
Status RunSummary(const SummaryOptions& options, std::ostream& out);

// Query by pose (FindPose), written to `out` in `format`.
Status RunPose(const PoseQueryOptions& options, OutputFormat format,
               std::ostream& out);
// Other performances of this dance (FindSimilar), written to `out`.
Status RunSimilar(const SimilarOptions& options, OutputFormat format,
                  std::ostream& out);

// The pieces of `list` and `summary`, for other front ends (kinesphere-serve)
// to give the same answers. Each JSON document is exactly what
// `--format json` prints (two-space indent, a final newline).
//
// Performances with byte-identical content (the same recording at several
// paths: a calibration take copied into every session folder) form a copy
// group, named by its smallest performance id. Answers name a performance's
// group and count its copies; they list the copies' paths only on request
// (`list --copies-of PERF`) or at most kMaxCopiesNamed of them (summary),
// so that N copies cost O(N), not O(N^2), in any answer.
struct CopyGroup {
  std::int64_t id = 0;  // the smallest performance id of the group
  int count = 0;        // performances in the group (>= 2)
};
// Performance id -> its copy group, for each performance of `all` (the
// whole catalog) that has copies; O(N) time and memory.
std::map<std::int64_t, CopyGroup> CopyGroupsOf(
    const std::vector<PerformanceRecord>& all);
// How many of a performance's copies `summary` names.
inline constexpr int kMaxCopiesNamed = 20;

// Everything the summary of one performance shows (Catalog::FindOne
// resolves what a person typed).
struct PerformanceSummary {
  PerformanceRecord performance;
  std::vector<KeyframeRecord> keyframes;  // selected ones, or all with `all`
  VolumeCurve curve;
  std::vector<SkeletonPoint> skeleton;
  int descriptor_count = 0;  // selected key-frames with a pose descriptor
  // Other performances of the same recording (byte-identical content at
  // other paths): (id, path), the kMaxCopiesNamed smallest ids.
  std::vector<std::pair<std::int64_t, std::string>> copies;
  int copy_count = 0;  // how many other performances there are in all
  // The copy group's id (the smallest of the performance's and its
  // copies' ids), when it has copies.
  std::optional<std::int64_t> copy_group;
  // When there are none: why (the take cannot be searched by pose).
  std::optional<std::string> no_descriptors;
};
Result<PerformanceSummary> LoadSummary(Catalog& catalog,
                                       const PerformanceRecord& performance,
                                       bool all);
//   list:    {"performances": [{"id", "path", "frames", "fps", "duration_s",
//             "keyframe_count", "raw_extrema_count", "copy_group": the
//             CopyGroup id or null, "copy_count": how many other
//             performances have the same content, "metadata": {column:
//             text, "tags": [tag, ..]}}, ..]}
std::string ListJson(const std::vector<PerformanceRecord>& performances);
// The same, with the copy groups given (CopyGroupsOf the whole catalog,
// when `performances` is a filtered part of it).
std::string ListJson(const std::vector<PerformanceRecord>& performances,
                     const std::map<std::int64_t, CopyGroup>& groups);
// `list --where/--tag --format json`: the performances of `all` (the whole
// catalog) that pass `filter`, their copies among all of it.
std::string ListJson(const std::vector<PerformanceRecord>& all,
                     const MetadataFilter& filter);
//   summary: {"performance": {..}, "keyframes": [..]} (README.md)
std::string SummaryJson(const PerformanceSummary& summary);
// The picture `summary --svg` writes (RenderSummarySvg), at most
// `max_keyframes` key-frames drawn (<= 0: all).
std::string SummarySvg(const PerformanceSummary& summary, int max_keyframes);
// The small picture of one key-frame (RenderFigureSvg); NotFound for an
// unknown id.
Result<std::string> KeyframeFigureSvg(Catalog& catalog,
                                      std::int64_t keyframe_id);
// The same key-frame as a list's thumbnail (RenderPoseThumbSvg).
Result<std::string> KeyframeThumbSvg(Catalog& catalog, std::int64_t keyframe_id,
                                     double height_px = 42);

// The JSON documents of the answers (what --format json prints):
//   pose:    {"query": {"pose", "form", "descriptor_version", "n",
//             "exclude_self", "mirror", "all_extrema", "exact",
//             "match_radius", "searched_keyframe_count", "self_performances",
//             "notes"}, "results": [{"performance": {"id", "path"},
//             "keyframe": {"id", "frame", "time_s"}, "distance",
//             "mirrored", "far", "match_count"}, ..]}
//   similar: {"query": {"performance" | "file", "keyframe_count", "form",
//             "descriptor_version", "n", "self_performances", "notes"},
//             "results": [{"performance": {"id", "path"}, "score",
//             "vote_count", "far", "matched_keyframes": [{"query_frame",
//             "keyframe_id", "frame", "distance"}, ..]}, ..]}
std::string PoseAnswerJson(const PoseAnswer& answer,
                           const PoseQueryOptions& options);
std::string SimilarAnswerJson(const SimilarAnswer& answer,
                              const SimilarOptions& options);

// Where else a phrase is danced (FindPhrase, phrase_search.h), written to
// `out`; its JSON document (what --format json prints):
//   {"query": {"performance": {"id", "path"} | "file", "from_s", "to_s",
//              "rows", "rows_from_s", "rows_to_s" (the window's rows),
//              "n", "exclude_self", "exact", "filter",
//              "searched_row_count", "searched_take_count",
//              "self_performances", "notes"},
//    "results": [{"performance": {"id", "path", "frames", "fps",
//                 "duration_s"}, "from_s", "to_s", "score", "raw_score",
//                 "centred_score", "tempo_ratio", "seed_count",
//                 "same_recording": [path, ..]}, ..]}
// Seconds and scores to 4 decimals.
Status RunPhrase(const PhraseOptions& options, OutputFormat format,
                 std::ostream& out);
std::string PhraseAnswerJson(const PhraseAnswer& answer,
                             const PhraseOptions& options);

// Comparing two performances of one dance (ComparePerformances in
// compare.h): the alignment, the tempo segments and the paired key-frames.
struct CompareQueryOptions {
  std::string db_path = "kinesphere.db";
  std::string a, b;  // PERF: an id, a path, or a unique file-name suffix
  CompareParams params;
  // Also write the comparison picture here; "-": only the picture, to
  // `out` (as SummaryOptions::svg_path).
  std::string svg_path;
};
Status RunCompare(const CompareQueryOptions& options, OutputFormat format,
                  std::ostream& out);
// The JSON document of a comparison (what --format json prints):
//   {"a": {performance}, "b": {performance},
//    "alignment": {"by": "pose" | "volume", "by_reason": why volume | null,
//                  "sync": bool, "cost", "dtw_cost", "tempo_ratio", "rate_hz",
//                  "path": [{"a_time_s", "b_time_s", "distance"}, ..],
//                  "segments": [{"a_from_s", "a_to_s", "b_from_s",
//                  "b_to_s", "tempo_ratio"}, ..]; in sync also
//                  "sync_offset_s" (B's time - A's) and "sync_offset":
//                  "found" | "given"},
//    "verdict": {"kind": "same movement" | "different movements" |
//                "cannot tell", "score", "same_below", "different_above"},
//    "pairs": [{"label", "a": {keyframe}, "b": {keyframe} | null,
//               "b_aligned_time_s", "distance", "volume_a_l",
//               "volume_b_l"}, ..],
//    "unmatched_b": [{keyframe}, ..]}
// performance: {"id", "path", "frames", "fps", "duration_s",
// "keyframe_count"};
// keyframe: {"id", "frame", "time_s", "kind", "volume_l"}. "cost" is the
// mean pose distance along the alignment (by volume: of the volume
// features, as "distance"); "dtw_cost" the mean cell cost (compare.h);
// "tempo_ratio" seconds of B per second of A; an unmatched pair has "label",
// "b", "distance" and "volume_b_l" null. "path" has one entry per sample of
// A at "rate_hz" (k / rate_hz seconds): B's aligned time (Comparison::warp)
// and the mean distance there (warp_distance; null where the alignment
// leaves the sample out), times and distances to 4 decimals.
std::string CompareAnswerJson(const PerformanceComparison& comparison);
// The picture `compare --svg` writes (RenderCompareSvg).
std::string CompareSvg(const PerformanceComparison& comparison);

// Describing one take, like ffprobe for motion.
struct InfoOptions {
  // A path naming an existing file is read as a motion file (with `read`),
  // and the catalog is not opened at all; anything else is a performance
  // of the catalog at `db_path` (an id, a path, or a unique suffix).
  std::string target;
  std::string db_path = "kinesphere.db";
  ReadOptions read;  // --unit, --up, --asf of a file
  // A marker map for a marker FILE (descriptor.h MarkerMap), as
  // kinesphere-index --markers.
  std::string markers;
  // Writes a template marker map of the file here: every label with the
  // joint (and weight) the built-in rules (or `markers`) chose, or blank.
  std::string write_markers;
  OutputFormat format = OutputFormat::kTable;
};
// Writes what is known of the take to `out`: format, frames, fps,
// duration; unit and up axis, each with where it came from and why; the
// performer's height; the points with their parents; the mapping onto the
// canonical body (SkeletonMap::Describe) or why there is none; the
// key-frames (for a file: as kinesphere-index would select them); why there
// are no pose descriptors, when there are none; warnings and notes.
//   json: {"source": "file" | "catalog", "id" (catalog only), "path",
//          "format", "frames", "fps", "duration_s", "unit", "unit_source",
//          "unit_why", "up", "up_source", "up_why", "performer_height_m",
//          "point_count", "points": [{"index", "name", "parent"}, ..],
//          "mapping": {"source": "skeleton" | "markers", "joints":
//          {canonical joint: description}} | null, "mapping_error",
//          "keyframe_count", "raw_extrema_count", "descriptor_count",
//          "descriptor_note", "warnings": [..], "notes": [..]}
//          ("parent": a name or null; absent facts are null.)
//   csv:   the points: index,name,parent,canonical
//   table: the facts, then the points.
// Errors: the file's read error (path:line:col), or the catalog's.
Status RunInfo(const InfoOptions& options, std::ostream& out);

// Exporting a take's volume curve, frame by frame (`kinesphere-query curve`).
struct CurveOptions {
  std::string db_path = "kinesphere.db";
  // A performance of the catalog (an id, a path, or a unique suffix): its
  // stored curve and raw extrema, no file read. Or, with `file` set
  // instead, a motion file computed as kinesphere-index would (default
  // settings; no catalog opened).
  std::string performance;
  std::string file;
  ReadOptions read;  // --unit, --up, --asf of `file`
  OutputFormat format = OutputFormat::kTable;
};
// One take's curve as exported: per frame (0-based) its time, V(t) =
// S_c * H_b (litres), S_c (m^2), H_b (m), and the raw extrema of V with
// whether each is a selected key-frame.
struct CurveExport {
  bool from_file = false;
  std::int64_t id = 0;  // the performance (0 for a file)
  std::string path;
  double fps = 0;
  VolumeCurve curve;
  std::vector<KeyframeRecord> extrema;  // every raw extremum, by frame
};
// The export of catalogued performance `p` (its stored curve and
// extrema). A take whose file no longer reads has none: NotFound, saying
// so.
Result<CurveExport> LoadCurveExport(Catalog& catalog,
                                    const PerformanceRecord& p);
// The JSON document (what `curve --format json` prints), columns of one
// value per frame so that pandas' DataFrame(j["curve"]) or R's
// as.data.frame(fromJSON(f)$curve) is the table:
//   {"source": "catalog" | "file",
//    "performance": {"id" (null for a file), "path", "frames", "fps",
//                    "duration_s"},
//    "curve": {"frame": [..], "time_s": [..], "volume_l": [..],
//              "area_m2": [..], "height_m": [..],
//              "extremum": ["max" | "min" | null, ..],
//              "keyframe": [true when a selected key-frame, ..],
//              "keyframe_id": [the extremum's id, or null, ..]}}
// Two-space indentation, each column's values on one line; time_s with 4
// decimals, volume_l 3, area_m2 and height_m 4; null where a frame has no
// volume (fewer than 3 points present).
std::string CurveJson(const CurveExport& curve);
// Writes the curve as `format`: JSON (above), CSV (frame,time_s,volume_l,
// area_m2,height_m,extremum,keyframe,keyframe_id; empty cells where there
// is no value) or a table. Errors: the catalog's, FindOne's, an unreadable
// take's (LoadCurveExport), the file's read error.
Status RunCurve(const CurveOptions& options, std::ostream& out);

// Exporting one key-frame's pose.
struct PoseOfOptions {
  std::string db_path = "kinesphere.db";
  std::int64_t keyframe = 0;
  OutputFormat format = OutputFormat::kJson;
};
// Writes key-frame `keyframe`'s body points: as JSON in exactly the
// --pose-json format (search/pose_json.h), {"unit": "m", "up": the file's
// up axis, "joints": {point name: [x, y, z], ..}} with the stored points
// (metres, the file's axes), so that `pose --pose-json` of it finds this
// key-frame at distance 0 (single-pose form); as CSV (name,x_m,y_m,z_m) or
// a table, one line per point. Points missing at that frame are left out.
// An unknown id is NotFound.
Status RunPoseOf(const PoseOfOptions& options, std::ostream& out);

}  // namespace kinesphere

#endif  // KINESPHERE_QUERY_H_
