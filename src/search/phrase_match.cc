// Phrase search's seeded method (src/search/phrase_match.h).
#include "search/phrase_match.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <utility>

#include "search/distance.h"

namespace kinesphere::internal {
namespace {

struct Seeds {
  std::vector<std::ptrdiff_t> starts;
  double distance = 0;  // the sum of the seeds' distances
};

// A take's row nearest to `x`: (squared distance, row of the take).
std::pair<float, std::size_t> Nearest(const float* x, const ArchiveRows& a,
                                      std::size_t t) {
  float best = std::numeric_limits<float>::infinity();
  std::size_t at = 0;
  for (std::size_t r = a.first[t]; r < a.first[t + 1]; ++r) {
    const float d = FastSquaredDistance(x, a.row(r), a.dim);
    if (d < best) best = d, at = r - a.first[t];
  }
  return {best, at};
}

// Steps 1 and 2: the seeds of the kVerifyTakes takes with the most.
std::vector<std::pair<std::size_t, Seeds>> Seed(
    const float* q, std::size_t lq, const ArchiveRows& a,
    const std::function<bool(std::size_t)>& ok) {
  std::map<std::size_t, Seeds> seeds;
  std::vector<std::tuple<float, std::size_t, std::size_t>> near;
  for (std::size_t i = 0; i < lq; ++i) {
    near.clear();
    for (std::size_t t = 0; t < a.takes(); ++t) {
      if ((ok && !ok(t)) || a.rows(t) == 0) continue;
      const auto [d, j] = Nearest(q + i * a.dim, a, t);
      near.emplace_back(d, t, j);
    }
    const std::size_t k = std::min(kSeedTakes, near.size());
    std::partial_sort(near.begin(), near.begin() + k, near.end());
    for (std::size_t n = 0; n < k; ++n) {
      const auto [d, t, j] = near[n];
      Seeds& s = seeds[t];
      s.starts.push_back(static_cast<std::ptrdiff_t>(j) -
                         static_cast<std::ptrdiff_t>(i));
      s.distance += std::sqrt(d);
    }
  }
  std::vector<std::pair<std::size_t, Seeds>> kept(seeds.begin(), seeds.end());
  std::sort(kept.begin(), kept.end(), [](const auto& x, const auto& y) {
    if (x.second.starts.size() != y.second.starts.size())
      return x.second.starts.size() > y.second.starts.size();
    if (x.second.distance != y.second.distance)
      return x.second.distance < y.second.distance;
    return x.first < y.first;
  });
  if (kept.size() > kVerifyTakes) kept.resize(kVerifyTakes);
  return kept;
}

// The mean start of the most voted bin of width w (ties: the earlier bin).
double VotedStart(const std::vector<std::ptrdiff_t>& starts, std::ptrdiff_t w) {
  std::map<std::ptrdiff_t, std::vector<std::ptrdiff_t>> bins;
  for (std::ptrdiff_t s : starts) {
    const std::ptrdiff_t b = s >= 0 ? s / w : -((-s + w - 1) / w);
    bins[b].push_back(s);
  }
  const std::vector<std::ptrdiff_t>* best = nullptr;
  for (const auto& [b, in] : bins)
    if (!best || in.size() > best->size()) best = &in;
  double sum = 0;
  for (std::ptrdiff_t s : *best) sum += static_cast<double>(s);
  return sum / static_cast<double>(best->size());
}

}  // namespace

std::vector<PhraseHit> FindPhrase(const float* q, std::size_t lq,
                                  const ArchiveRows& a,
                                  const std::function<bool(std::size_t)>& ok) {
  std::vector<PhraseHit> hits;
  if (lq == 0 || a.dim <= 0) return hits;
  const std::size_t d = static_cast<std::size_t>(a.dim);
  // Q' = Q - mean(Q).
  std::vector<float> centred(q, q + lq * d), mean(d, 0.f);
  for (std::size_t i = 0; i < lq; ++i)
    for (std::size_t k = 0; k < d; ++k) mean[k] += q[i * d + k] / lq;
  for (std::size_t i = 0; i < lq; ++i)
    for (std::size_t k = 0; k < d; ++k) centred[i * d + k] -= mean[k];
  const std::ptrdiff_t L = static_cast<std::ptrdiff_t>(lq);
  const std::ptrdiff_t w = std::max<std::ptrdiff_t>(1, L / 4);
  std::vector<float> cost, segment;
  for (const auto& [t, seeds] : Seed(q, lq, a, ok)) {
    const double s = VotedStart(seeds.starts, w);
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(a.rows(t));
    const std::ptrdiff_t begin =
        std::clamp<std::ptrdiff_t>(std::lround(s - L / 2.0), 0, n);
    const std::ptrdiff_t end =
        std::clamp<std::ptrdiff_t>(std::lround(s + 3 * L / 2.0), 0, n);
    if (end <= begin) continue;
    PhraseHit h;
    h.take = t;
    h.begin = static_cast<std::size_t>(begin);
    h.end = static_cast<std::size_t>(end);
    h.seeds = seeds.starts.size();
    const std::size_t ls = h.end - h.begin;
    const float* seg = a.row(a.first[t] + h.begin);
    CostMatrix(q, lq, seg, ls, a.dim, &cost);
    h.raw = SubsequenceDtw(cost, lq, ls);
    segment.assign(seg, seg + ls * d);
    for (std::size_t r = 0; r < ls; ++r)
      for (std::size_t k = 0; k < d; ++k)
        segment[r * d + k] -= a.means[t * d + k];
    CostMatrix(centred.data(), lq, segment.data(), ls, a.dim, &cost);
    h.centred = SubsequenceDtw(cost, lq, ls);
    h.score = h.raw.score + h.centred.score;
    if (!std::isfinite(h.score)) continue;
    h.raw.first += h.begin, h.raw.last += h.begin;
    h.centred.first += h.begin, h.centred.last += h.begin;
    hits.push_back(h);
  }
  std::sort(
      hits.begin(), hits.end(), [](const PhraseHit& x, const PhraseHit& y) {
        return x.score < y.score || (x.score == y.score && x.take < y.take);
      });
  return hits;
}

}  // namespace kinesphere::internal
