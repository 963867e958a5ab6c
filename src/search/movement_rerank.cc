// similar's second stage (src/search/movement_rerank.h).
#include "search/movement_rerank.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "search/centring.h"
#include "search/sub_dtw.h"

namespace kinesphere::internal {

MovementRows MovementRows::Of(const PoseTrack& track, bool centred) {
  MovementRows r;
  r.values = TrackRows(track);
  r.rows = track.size();
  // As the key-frames are centred: a missing bone stays 0 (centring.h).
  if (centred && track.mean.size() == static_cast<std::size_t>(kDescriptorDim))
    for (std::size_t i = 0; i < r.rows; ++i) {
      float* row = r.values.data() + i * kDescriptorDim;
      CentrePresent(track.mean.data(), row, row);
    }
  return r;
}

Result<std::vector<Ranked>> RerankByMovement(Catalog& cat,
                                             const MovementRows& query,
                                             bool centred, std::size_t k,
                                             std::vector<SimilarMatch>* scored,
                                             int* too_long) {
  *too_long = 0;
  const std::size_t top = std::min(k, scored->size());
  std::vector<float> scratch;
  for (std::size_t i = 0; i < top; ++i) {
    SimilarMatch& m = (*scored)[i];
    Result<PoseTrack> track = cat.Track(m.performance_id);
    if (!track.ok()) {
      if (track.status().code() == Status::Code::kNotFound) continue;
      return track.status();
    }
    if (query.rows * track->size() > kRerankMaxPairs) {
      ++*too_long;
      continue;
    }
    const MovementRows rows = MovementRows::Of(*track, centred);
    const double csd =
        SymmetricSubDtw(query.values.data(), query.rows, rows.values.data(),
                        rows.rows, kDescriptorDim, &scratch);
    if (std::isfinite(csd)) m.movement_score = csd;
  }
  const auto key = [](const SimilarMatch& m) {
    return std::make_tuple(!m.movement_score, m.movement_score.value_or(0),
                           m.score, m.performance_id);
  };
  std::sort(scored->begin(), scored->begin() + top,
            [&](const SimilarMatch& a, const SimilarMatch& b) {
              return key(a) < key(b);
            });
  // Keys: a movement score (at most 7.7, descriptor.h) first, then the
  // unmatched of the top by score, then the rest by score.
  std::vector<Ranked> ranked;
  ranked.reserve(scored->size());
  for (std::size_t i = 0; i < scored->size(); ++i) {
    const SimilarMatch& m = (*scored)[i];
    const double base = i < top ? 100 : 200;
    ranked.push_back({m.performance_id,
                      m.movement_score ? *m.movement_score : base + m.score});
  }
  return ranked;
}

}  // namespace kinesphere::internal
