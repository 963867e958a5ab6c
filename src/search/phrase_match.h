// Phrase search's seeded method (internal; issue 21 §3): where in the
// archive a short window of movement Q (its own 10 fps rows) is danced.
// Pure functions over rows in memory; the command that reads them from the
// catalog, filters and reports (kinesphere-query phrase) is still to come.
//
//  1. Seed: each row of Q finds the kSeedTakes takes whose nearest row to
//     it is nearest (an exact scan here; a k-NN index over every take's
//     rows at scale), and each such take gets a seed, the start
//     j* - i its best row j* implies for Q.
//  2. Keep the kVerifyTakes takes with the most seeds (ties: the smaller
//     sum of the seeds' distances).
//  3. Verify each kept take: the most voted start bin (width max(1,
//     floor(Lq / 4))), s* the mean start in it, the segment [s* - Lq / 2,
//     s* + 3 Lq / 2) clipped to the take, scored by sub(Q in segment) +
//     sub(Q' in segment - m_take) (raw plus centred; Q' = Q - mean(Q),
//     search/sub_dtw.h); ranked by that score, best first.
#ifndef KINESPHERE_SEARCH_PHRASE_MATCH_H_
#define KINESPHERE_SEARCH_PHRASE_MATCH_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "search/sub_dtw.h"

namespace kinesphere::internal {

inline constexpr std::size_t kSeedTakes = 10;    // K
inline constexpr std::size_t kVerifyTakes = 10;  // T

// Every take's 10 fps rows, one after another.
struct ArchiveRows {
  int dim = 0;
  std::vector<std::size_t> first;  // take t's rows: [first[t], first[t + 1])
  std::vector<float> values;       // dim per row
  std::vector<float> means;        // dim per take: its take mean
  std::size_t takes() const { return first.empty() ? 0 : first.size() - 1; }
  std::size_t rows(std::size_t t) const { return first[t + 1] - first[t]; }
  const float* row(std::size_t r) const { return values.data() + r * dim; }
};

struct PhraseHit {
  std::size_t take = 0;
  // The segment verified, [begin, end) rows of the take, and where Q's
  // best raw match lies in the take (rows, first..last).
  std::size_t begin = 0, end = 0;
  SubMatch raw, centred;
  double score = 0;  // raw.score + centred.score
  std::size_t seeds = 0;
};

// The verified takes for the window `q` (lq rows), best first; takes that
// `accept` refuses (null: all pass) get no seeds. Infinite scores (a
// segment too short) are left out.
std::vector<PhraseHit> FindPhrase(
    const float* q, std::size_t lq, const ArchiveRows& archive,
    const std::function<bool(std::size_t take)>& accept = nullptr);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_PHRASE_MATCH_H_
