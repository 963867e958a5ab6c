// Phrase search's seeded method (src/search/phrase_match.h).
#include "search/phrase_match.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <tuple>
#include <utility>

#include "search/distance.h"

namespace kinesphere::internal {
namespace {

struct Seeds {
  std::vector<std::ptrdiff_t> starts;  // the seeds' and the secondaries'
  std::size_t count = 0;               // seeds
  double distance = 0;                 // the sum of the seeds' distances
};

// Steps 1 and 2: the seeds of the scope.verify_takes takes with the most.
Status Seed(const float* q, std::size_t lq, const PhraseSource& source,
            const PhraseScope& scope,
            std::vector<std::pair<std::size_t, Seeds>>* kept) {
  std::map<std::size_t, Seeds> seeds;
  std::vector<NearRow> near;
  const std::size_t d = static_cast<std::size_t>(source.dim());
  for (std::size_t i = 0; i < lq; ++i) {
    near.clear();
    KINESPHERE_RETURN_IF_ERROR(
        source.NearestTakes(q + i * d, scope.seed_takes, scope, &near));
    for (const NearRow& n : near) {
      Seeds& s = seeds[n.take];
      s.starts.push_back(static_cast<std::ptrdiff_t>(n.row) -
                         static_cast<std::ptrdiff_t>(i));
      if (!n.primary) continue;
      ++s.count;
      s.distance += std::sqrt(n.squared);
    }
  }
  kept->assign(seeds.begin(), seeds.end());
  std::sort(kept->begin(), kept->end(), [](const auto& x, const auto& y) {
    if (x.second.count != y.second.count)
      return x.second.count > y.second.count;
    if (x.second.distance != y.second.distance)
      return x.second.distance < y.second.distance;
    return x.first < y.first;
  });
  if (kept->size() > scope.verify_takes) kept->resize(scope.verify_takes);
  return Status::Ok();
}

// A start bin: its votes and mean start.
struct Bin {
  std::ptrdiff_t index = 0;
  std::size_t votes = 0;
  double start = 0;
};

// The bins of width w, most voted first (ties: the earlier bin).
std::vector<Bin> VotedBins(const std::vector<std::ptrdiff_t>& starts,
                           std::ptrdiff_t w) {
  std::map<std::ptrdiff_t, Bin> bins;
  for (std::ptrdiff_t s : starts) {
    const std::ptrdiff_t b = s >= 0 ? s / w : -((-s + w - 1) / w);
    Bin& bin = bins[b];
    bin.index = b;
    ++bin.votes;
    bin.start += static_cast<double>(s);
  }
  std::vector<Bin> out;
  for (auto& [b, bin] : bins) {
    bin.start /= static_cast<double>(bin.votes);
    out.push_back(bin);
  }
  std::stable_sort(out.begin(), out.end(), [](const Bin& x, const Bin& y) {
    return x.votes > y.votes;
  });
  return out;
}

// The verifying of one take's bins against the window.
struct Verifier {
  const float* q;
  const float* centred;  // Q'
  std::size_t lq, dim;
  std::vector<float> cost, segment;

  // The segment of bin start `s` in a take of n rows, clipped to the side of
  // s of the excluded range [xb, xe) (none: xb == xe).
  static std::pair<std::ptrdiff_t, std::ptrdiff_t> Segment(double s,
                                                           std::ptrdiff_t L,
                                                           std::ptrdiff_t n,
                                                           std::ptrdiff_t xb,
                                                           std::ptrdiff_t xe) {
    std::ptrdiff_t begin =
        std::clamp<std::ptrdiff_t>(std::lround(s - L / 2.0), 0, n);
    std::ptrdiff_t end =
        std::clamp<std::ptrdiff_t>(std::lround(s + 3 * L / 2.0), 0, n);
    if (xb < xe && begin < xe && end > xb) {
      if (s >= static_cast<double>(xe) - L / 2.0)
        begin = std::max(begin, xe);
      else
        end = std::min(end, xb);
    }
    return {begin, end};
  }

  PhraseHit Verify(std::size_t take, const float* rows, const float* mean,
                   std::size_t begin, std::size_t end) {
    PhraseHit h;
    h.take = take;
    h.begin = begin;
    h.end = end;
    const std::size_t ls = end - begin;
    const float* seg = rows + begin * dim;
    CostMatrix(q, lq, seg, ls, static_cast<int>(dim), &cost);
    h.raw = SubsequenceDtw(cost, lq, ls);
    segment.assign(seg, seg + ls * dim);
    for (std::size_t r = 0; r < ls; ++r)
      for (std::size_t k = 0; k < dim; ++k) segment[r * dim + k] -= mean[k];
    CostMatrix(centred, lq, segment.data(), ls, static_cast<int>(dim), &cost);
    h.centred = SubsequenceDtw(cost, lq, ls);
    h.score = h.raw.score + h.centred.score;
    h.raw.first += begin, h.raw.last += begin;
    h.centred.first += begin, h.centred.last += begin;
    return h;
  }
};

// Step 3 for one kept take: its hits, distinct (step 4 within the take).
Status VerifyTake(std::size_t t, const Seeds& seeds, const PhraseSource& source,
                  const PhraseScope& scope, Verifier* v,
                  std::vector<PhraseHit>* hits) {
  const float* rows = nullptr;
  const float* mean = nullptr;
  std::size_t n = 0;
  KINESPHERE_RETURN_IF_ERROR(source.Rows(t, &rows, &n));
  KINESPHERE_RETURN_IF_ERROR(source.Mean(t, &mean));
  const std::ptrdiff_t L = static_cast<std::ptrdiff_t>(v->lq);
  std::ptrdiff_t xb = 0, xe = 0;
  if (scope.excluded && scope.excluded->takes.count(t)) {
    xb = static_cast<std::ptrdiff_t>(scope.excluded->begin);
    xe = static_cast<std::ptrdiff_t>(scope.excluded->end);
  }
  const std::vector<Bin> bins =
      VotedBins(seeds.starts, std::max<std::ptrdiff_t>(1, L / 4));
  std::vector<std::pair<std::size_t, std::size_t>> verified;  // segments
  std::vector<PhraseHit> mine;
  for (const Bin& b : bins) {
    if (verified.size() >= kMatchesPerTake) break;
    if (!verified.empty() && 2 * b.votes < bins.front().votes) break;
    const bool inside =
        std::any_of(verified.begin(), verified.end(), [&](const auto& seg) {
          return b.start >= static_cast<double>(seg.first) &&
                 b.start < static_cast<double>(seg.second);
        });
    if (inside) continue;
    const auto [begin, end] =
        Verifier::Segment(b.start, L, static_cast<std::ptrdiff_t>(n), xb, xe);
    if (end <= begin) continue;
    verified.emplace_back(begin, end);
    PhraseHit h = v->Verify(t, rows, mean, static_cast<std::size_t>(begin),
                            static_cast<std::size_t>(end));
    h.seeds = b.votes;
    if (std::isfinite(h.score)) mine.push_back(h);
  }
  std::sort(mine.begin(), mine.end(),
            [](const PhraseHit& x, const PhraseHit& y) {
              return x.score < y.score ||
                     (x.score == y.score && x.raw.first < y.raw.first);
            });
  std::vector<PhraseHit> distinct;
  for (const PhraseHit& h : mine) {
    const bool overlaps =
        std::any_of(distinct.begin(), distinct.end(), [&](const PhraseHit& o) {
          return h.raw.first <= o.raw.last && o.raw.first <= h.raw.last;
        });
    if (!overlaps) distinct.push_back(h);
  }
  hits->insert(hits->end(), distinct.begin(), distinct.end());
  return Status::Ok();
}

}  // namespace

Status ArchiveRows::NearestTakes(const float* x, std::size_t k,
                                 const PhraseScope& scope,
                                 std::vector<NearRow>* out) const {
  out->clear();
  for (std::size_t t = 0; t < takes(); ++t) {
    if (scope.accept && !scope.accept(t)) continue;
    NearRow best;
    best.take = t;
    best.squared = std::numeric_limits<float>::infinity();
    for (std::size_t r = first[t]; r < first[t + 1]; ++r) {
      if (scope.Excluded(t, r - first[t])) continue;
      const float d = FastSquaredDistance(x, row(r), dim_);
      if (d < best.squared) best.squared = d, best.row = r - first[t];
    }
    if (std::isfinite(best.squared)) out->push_back(best);
  }
  const std::size_t keep = std::min(k, out->size());
  std::partial_sort(out->begin(), out->begin() + keep, out->end(),
                    [](const NearRow& a, const NearRow& b) {
                      return std::tie(a.squared, a.take) <
                             std::tie(b.squared, b.take);
                    });
  out->resize(keep);
  // Each kept take's secondary rows, after it.
  std::vector<NearRow> with;
  for (const NearRow& p : *out) {
    with.push_back(p);
    std::vector<std::size_t> taken = {p.row};
    for (std::size_t s = 0; s < scope.secondaries; ++s) {
      NearRow best;
      best.take = p.take;
      best.primary = false;
      best.squared = std::numeric_limits<float>::infinity();
      for (std::size_t r = first[p.take]; r < first[p.take + 1]; ++r) {
        const std::size_t j = r - first[p.take];
        if (scope.Excluded(p.take, j) ||
            std::any_of(taken.begin(), taken.end(), [&](std::size_t t) {
              return (j > t ? j - t : t - j) < scope.separation;
            }))
          continue;
        const float d = FastSquaredDistance(x, row(r), dim_);
        if (d < best.squared) best.squared = d, best.row = j;
      }
      if (!SecondaryClose(best.squared, p.squared)) break;
      with.push_back(best);
      taken.push_back(best.row);
    }
  }
  *out = std::move(with);
  return Status::Ok();
}

Status ArchiveRows::Rows(std::size_t t, const float** r, std::size_t* n) const {
  if (t >= takes()) return Status::NotFound("no take " + std::to_string(t));
  *r = row(first[t]);
  *n = rows(t);
  return Status::Ok();
}

Status ArchiveRows::Mean(std::size_t t, const float** mean) const {
  if (t >= takes()) return Status::NotFound("no take " + std::to_string(t));
  *mean = means.data() + t * dim_;
  return Status::Ok();
}

Status MatchPhrase(const float* q, std::size_t lq, const PhraseSource& source,
                   const PhraseScope& scope, std::vector<PhraseHit>* hits) {
  hits->clear();
  if (lq == 0 || source.dim() <= 0) return Status::Ok();
  const std::size_t d = static_cast<std::size_t>(source.dim());
  // Q' = Q - mean(Q).
  std::vector<float> centred(q, q + lq * d), mean(d, 0.f);
  for (std::size_t i = 0; i < lq; ++i)
    for (std::size_t k = 0; k < d; ++k) mean[k] += q[i * d + k] / lq;
  for (std::size_t i = 0; i < lq; ++i)
    for (std::size_t k = 0; k < d; ++k) centred[i * d + k] -= mean[k];
  PhraseScope wide = scope;
  wide.separation = lq;
  std::vector<std::pair<std::size_t, Seeds>> kept;
  KINESPHERE_RETURN_IF_ERROR(Seed(q, lq, source, wide, &kept));
  Verifier v{q, centred.data(), lq, d, {}, {}};
  for (const auto& [t, seeds] : kept)
    KINESPHERE_RETURN_IF_ERROR(VerifyTake(t, seeds, source, scope, &v, hits));
  std::sort(hits->begin(), hits->end(),
            [](const PhraseHit& x, const PhraseHit& y) {
              return std::tie(x.score, x.take, x.raw.first) <
                     std::tie(y.score, y.take, y.raw.first);
            });
  return Status::Ok();
}

std::vector<PhraseHit> FindPhrase(const float* q, std::size_t lq,
                                  const ArchiveRows& a,
                                  const std::function<bool(std::size_t)>& ok) {
  PhraseScope scope;
  scope.accept = ok;
  std::vector<PhraseHit> hits;
  (void)MatchPhrase(q, lq, a, scope, &hits);  // rows in memory never fail
  return hits;
}

}  // namespace kinesphere::internal
