// Phrase search (issue 21 §3): where else in the archive a stretch of
// movement, from_s to to_s of a take, is danced, whoever dances it, at
// whatever tempo (1/3 to 2 times the query's duration).
//
// The query is the window's own 10 fps rows (pose_track.h: those whose
// frame lies in [from_s, to_s), each with its 0.7 s context as the take
// has it). Each row finds the
// takes whose nearest row is nearest to it (a k-NN index over every take's
// rows, `<db>.phrase-rows.idx` beside the catalog, tagged with the
// catalog's state like the pose index: never stale; an exact scan below
// kPhraseExactScanBelow rows); the takes with the most such seeds are
// verified where their seeds agree the window would start, by subsequence
// DTW of the window's rows inside that part of the take, raw and each side
// minus its own mean (src/search/phrase_match.h). A take may hold several
// matches (a phrase repeated): they are distinct when their matched ranges
// do not overlap. The query's own window is never a match of itself;
// other repetitions inside its own take are (exclude_self leaves out its
// whole recording).
//
// Returns plain values; kinesphere::RunPhrase (query.h) prints them.
#ifndef KINESPHERE_PHRASE_SEARCH_H_
#define KINESPHERE_PHRASE_SEARCH_H_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "kinesphere/metadata.h"
#include "kinesphere/motion.h"
#include "kinesphere/pose_index_cache.h"
#include "kinesphere/status.h"

namespace kinesphere {

class Catalog;

// The window's bounds, in seconds of the query take.
inline constexpr double kPhraseMinSeconds = 1.0;
inline constexpr double kPhraseMaxSeconds = 30.0;
// Archives with fewer 10 fps rows than this are searched by an exact scan
// (as pose's kExactScanBelow key-frames).
inline constexpr std::size_t kPhraseExactScanBelow = 8000;

struct PhraseOptions {
  std::string db_path = "kinesphere.db";
  // Exactly one source: a performance of the catalog (an id, a path or a
  // unique suffix), or a motion file (read, its rows made as the indexer
  // would).
  std::string performance;
  std::string file;
  std::optional<Unit> unit;  // overrides for `file`
  std::optional<UpAxis> up;
  // The window, seconds from the take's start: from_s < to_s, inside the
  // take, kPhraseMinSeconds to kPhraseMaxSeconds long.
  std::optional<double> from_s, to_s;
  int n = 10;  // matches to return, 1 to kMaxResults (pose_search.h)
  // Leave out the query's own recording (every performance with its
  // content), not only its window.
  bool exclude_self = false;
  bool exact = false;  // seeds by an exact scan instead of the index
  // Rows below which the seeds are found by an exact scan (tests lower it).
  std::size_t exact_scan_below = kPhraseExactScanBelow;
  MetadataFilter filter;                  // only performances that pass
  std::ostream* notes = nullptr;          // "phrase index built ..."
  Catalog* catalog = nullptr;             // as PoseQueryOptions::catalog
  PoseIndexCache* index_cache = nullptr;  // keeps the rows in memory
};

struct PhraseMatch {
  std::int64_t performance_id = 0;
  std::string path;
  int frames = 0;
  double fps = 0;
  // The matched part of the take: from the first matched row's frame to
  // the last's plus one row (seconds).
  double from_s = 0, to_s = 0;
  // raw_score + centred_score: the mean L2 distance of the window's rows to
  // the rows they are matched with, as they are and each side minus its
  // own mean (the descriptor's unit, descriptor.h). Lower is closer.
  double score = 0, raw_score = 0, centred_score = 0;
  // Seconds of the match per second of the query (as compare's): 1.3
  // means danced 1.3 times slower; from 1/3 to 2.
  double tempo_ratio = 1;
  int seeds = 0;  // the query rows whose seeds put the match there
  // Other performances of the same recording (byte-identical content)
  // matched at the same place: answered once, here, by their paths.
  std::vector<std::string> same_recording;
  // The take's manifest columns (metadata.h), as pose's and similar's
  // results carry them.
  Metadata metadata;
};

struct PhraseAnswer {
  std::string query;          // for people
  std::int64_t query_id = 0;  // the performance (0 for a file)
  std::string query_path;
  double from_s = 0, to_s = 0;  // as asked
  // The window's rows: how many, and the time they span.
  int rows = 0;
  double rows_from_s = 0, rows_to_s = 0;
  std::vector<std::int64_t> self;  // the query's recording
  bool exact = false;              // seeds by an exact scan
  bool index_rebuilt = false;
  int searched_rows = 0;  // rows of the archive searched
  int searched_takes = 0;
  std::vector<std::string> notes;
  std::string filter;  // as in PoseAnswer
  int filter_performances = 0;
  std::vector<PhraseMatch> results;  // best first
};

// Errors (InvalidArgument, saying what): no or two sources, no window,
// from_s >= to_s, a window outside the take or out of the length bounds, a
// window without rows (no frame with every canonical joint), -n out of
// range; a catalog take without rows stored (indexed before they were:
// re-index) is NotFound saying so.
Result<PhraseAnswer> FindPhrase(const PhraseOptions& options);

}  // namespace kinesphere

#endif  // KINESPHERE_PHRASE_SEARCH_H_
