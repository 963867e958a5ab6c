// similar's second stage (internal; issue 21 §2): the best takes of the
// key-pose ranking re-ranked by their movement, CSD over the two takes' 10
// fps rows (search/sub_dtw.h), centred like the first stage.
#ifndef KINESPHERE_SEARCH_MOVEMENT_RERANK_H_
#define KINESPHERE_SEARCH_MOVEMENT_RERANK_H_

#include <cstddef>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/pose_track.h"
#include "kinesphere/status.h"
#include "search/query_flow.h"

namespace kinesphere::internal {

// A take's 10 fps rows as a search compares them: kDescriptorDim floats a
// row, minus the take mean when centred (CentrePresent: a partial row keeps
// its bone mask).
struct MovementRows {
  std::vector<float> values;
  std::size_t rows = 0;
  static MovementRows Of(const PoseTrack& track, bool centred);
};

// The most row pairs one CSD compares (the cost matrix of 153-float rows
// and both DP passes are linear in it; the 10 candidates of the longest
// take of ../shared/mocap, 634 rows, cost about 30 ms in all): two takes of
// 100 s at 10 fps. Longer pairs are not re-ranked (a note says so), so that
// a query of an hour-long take costs what its first stage costs.
inline constexpr std::size_t kRerankMaxPairs = 1000 * 1000;

// `scored` is the first stage's ranking, best first. Its first `k` get
// their movement_score (CSD of `query` and their rows from the catalog,
// centred when `query` is; unset when a take has no rows stored, one take
// cannot be matched inside the other, or the two have more than
// kRerankMaxPairs row pairs: `*too_long` counts those) and are put first,
// ordered by it (unset last, then by score, then performance id); the
// others stay in order after them. Returns the keys OnePerRecording ranks
// by: increasing, and equal for equal scores (copies of one recording).
Result<std::vector<Ranked>> RerankByMovement(Catalog& cat,
                                             const MovementRows& query,
                                             bool centred, std::size_t k,
                                             std::vector<SimilarMatch>* scored,
                                             int* too_long);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_MOVEMENT_RERANK_H_
