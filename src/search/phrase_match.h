// Phrase search's seeded method (internal; issue 21 §3): where in the
// archive a short window of movement Q (its own 10 fps rows) is danced.
// Pure functions over a PhraseSource (the archive's rows and a way to find
// each take's nearest row to a query row: an exact scan of rows in memory,
// ArchiveRows, or the k-NN index over every take's rows, phrase_rows.h).
//
//  1. Seed: each row i of Q finds the kSeedTakes takes whose nearest row to
//     it is nearest, and each such take gets a seed, the start j* - i its
//     nearest row j* implies for Q; a few other rows of the take, far from
//     j* and nearly as near (NearRow), add starts but no seeds.
//  2. Keep the kVerifyTakes takes with the most seeds (ties: the smaller
//     sum of the seeds' distances, then the smaller take).
//  3. Verify each kept take: its start bins (width max(1, floor(Lq / 4)))
//     by votes, most first (ties: the earlier bin); the first always, then
//     up to kMatchesPerTake - 1 more that have at least half its votes and
//     whose mean start lies outside every segment already verified in the
//     take. For a bin with mean start s*, the segment [s* - Lq / 2, s* + 3
//     Lq / 2) clipped to the take (and to the side of s* of an excluded
//     range), scored by sub(Q in segment) + sub(Q' in segment - m_take)
//     (raw plus centred; Q' = Q - mean(Q), search/sub_dtw.h).
//  4. Within a take, a hit whose raw path's rows overlap a better hit's is
//     dropped: the hits of one take are distinct, non-overlapping ranges.
//     All hits are ranked by score, best first.
#ifndef KINESPHERE_SEARCH_PHRASE_MATCH_H_
#define KINESPHERE_SEARCH_PHRASE_MATCH_H_

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <vector>

#include "kinesphere/status.h"
#include "search/sub_dtw.h"

namespace kinesphere::internal {

inline constexpr std::size_t kSeedTakes = 10;      // K
inline constexpr std::size_t kVerifyTakes = 10;    // T
inline constexpr std::size_t kMatchesPerTake = 3;  // start bins verified

// A take's nearest row to a query row, or (not `primary`) another row of
// it, at least PhraseScope::separation rows from the take's rows already
// given, within kSecondaryFactor of the nearest's distance (plus
// kSecondarySlack): where a repetition of the phrase would be.
struct NearRow {
  std::size_t take = 0;
  std::size_t row = 0;  // of the take, 0-based
  float squared = 0;    // squared L2 distance
  bool primary = true;
};
inline constexpr double kSecondaryFactor = 1.5;
inline constexpr double kSecondarySlack = 0.05;
// Whether a row at squared distance `squared` may be a secondary row of a
// take whose nearest is at `nearest` (squared).
inline bool SecondaryClose(float squared, float nearest) {
  const double limit = kSecondaryFactor * std::sqrt(nearest) + kSecondarySlack;
  return squared <= limit * limit;
}

// Which takes are searched (null: all), and one range of rows that is not
// in some takes (the query window inside its own take and its copies):
// those rows are never seeds and no segment reaches into them.
struct PhraseScope {
  std::function<bool(std::size_t take)> accept;
  struct Range {
    std::set<std::size_t> takes;
    std::size_t begin = 0, end = 0;  // rows [begin, end)
  };
  std::optional<Range> excluded;
  // How widely: the takes each row seeds (K) and the takes verified (T).
  std::size_t seed_takes = kSeedTakes;
  std::size_t verify_takes = kVerifyTakes;
  // Secondary rows (NearRow) per take and query row, and how far apart
  // (rows; MatchPhrase sets it to the window's length).
  std::size_t secondaries = kMatchesPerTake - 1;
  std::size_t separation = 1;
  bool Excluded(std::size_t take, std::size_t row) const {
    return excluded && row >= excluded->begin && row < excluded->end &&
           excluded->takes.count(take);
  }
};

// What the method reads of the archive. Implementations are used from one
// thread at a time unless they say otherwise.
class PhraseSource {
 public:
  virtual ~PhraseSource() = default;
  virtual int dim() const = 0;
  // The nearest row of each of the (at most) k takes nearest to `x` (dim()
  // floats) that `scope` lets through, nearest first, to `out`, and after
  // each up to scope.secondaries secondary rows of its take.
  virtual Status NearestTakes(const float* x, std::size_t k,
                              const PhraseScope& scope,
                              std::vector<NearRow>* out) const = 0;
  // Take `take`'s rows (dim() floats each, contiguous; `*n` of them), and
  // its take mean (dim() floats). Errors name what failed.
  virtual Status Rows(std::size_t take, const float** rows,
                      std::size_t* n) const = 0;
  virtual Status Mean(std::size_t take, const float** mean) const = 0;
};

// Every take's 10 fps rows, one after another, searched by an exact scan
// (tests, benchmarks; the command's small catalogs use the exact kind of
// the index instead).
struct ArchiveRows : PhraseSource {
  int dim_ = 0;
  std::vector<std::size_t> first;  // take t's rows: [first[t], first[t + 1])
  std::vector<float> values;       // dim per row
  std::vector<float> means;        // dim per take: its take mean
  std::size_t takes() const { return first.empty() ? 0 : first.size() - 1; }
  std::size_t rows(std::size_t t) const { return first[t + 1] - first[t]; }
  const float* row(std::size_t r) const { return values.data() + r * dim_; }

  int dim() const override { return dim_; }
  Status NearestTakes(const float* x, std::size_t k, const PhraseScope& scope,
                      std::vector<NearRow>* out) const override;
  Status Rows(std::size_t take, const float** rows,
              std::size_t* n) const override;
  Status Mean(std::size_t take, const float** mean) const override;
};

struct PhraseHit {
  std::size_t take = 0;
  // The segment verified, [begin, end) rows of the take, and where Q's
  // best raw and centred matches lie in the take (rows, first..last).
  std::size_t begin = 0, end = 0;
  SubMatch raw, centred;
  double score = 0;       // raw.score + centred.score
  std::size_t seeds = 0;  // the votes of the hit's start bin
};

// The hits for the window `q` (lq rows of source.dim() floats), best
// first (ties: the smaller take, then the earlier row). Infinite scores (a
// segment too short) are left out. Errors: the source's.
Status MatchPhrase(const float* q, std::size_t lq, const PhraseSource& source,
                   const PhraseScope& scope, std::vector<PhraseHit>* hits);

// The same over rows in memory, searched by take (tests, benchmarks).
std::vector<PhraseHit> FindPhrase(
    const float* q, std::size_t lq, const ArchiveRows& archive,
    const std::function<bool(std::size_t take)>& accept = nullptr);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_PHRASE_MATCH_H_
