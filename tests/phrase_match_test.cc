// Phrase search's seeded method: a window cut from one take, played at
// another tempo inside another, is found there, in the right range, ahead
// of unrelated takes; refused takes get no seeds.
#include "search/phrase_match.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "test_support.h"

namespace kinesphere::internal {
namespace {

constexpr int kDim = 6;

// A smooth random curve of n rows (a take's movement).
std::vector<float> Curve(std::size_t n, unsigned seed, double speed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0, 6.28), freq(0.05, 0.3);
  double p[kDim], f[kDim];
  for (int k = 0; k < kDim; ++k) p[k] = phase(rng), f[k] = freq(rng);
  std::vector<float> rows(n * kDim);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < kDim; ++k)
      rows[i * kDim + k] =
          static_cast<float>(std::sin(p[k] + f[k] * speed * i));
  return rows;
}

ArchiveRows Archive(const std::vector<std::vector<float>>& takes) {
  ArchiveRows a;
  a.dim_ = kDim;
  a.first.push_back(0);
  for (const std::vector<float>& t : takes) {
    a.values.insert(a.values.end(), t.begin(), t.end());
    a.first.push_back(a.values.size() / kDim);
    std::vector<float> mean(kDim, 0.f);
    for (std::size_t i = 0; i < t.size(); ++i) mean[i % kDim] += t[i];
    for (float& m : mean) m /= static_cast<float>(t.size() / kDim);
    a.means.insert(a.means.end(), mean.begin(), mean.end());
  }
  return a;
}

TEST(PhraseMatch, FindsTheWindowInsideASlowerCopyAtItsPlace) {
  // Take 3 plays take 0's movement at 0.7 times its speed.
  std::vector<std::vector<float>> takes = {Curve(200, 1), Curve(150, 2),
                                           Curve(180, 3), Curve(280, 1, 0.7)};
  const ArchiveRows a = Archive(takes);
  // The window: rows 70..109 of take 0 (4 s at 10 fps).
  const std::vector<float> q(takes[0].begin() + 70 * kDim,
                             takes[0].begin() + 110 * kDim);
  const auto not_self = [](std::size_t t) { return t != 0; };
  const std::vector<PhraseHit> hits = FindPhrase(q.data(), 40, a, not_self);
  ASSERT_FALSE(hits.empty());
  EXPECT_EQ(hits[0].take, 3u);
  // Row 70 of take 0 is row 100 of take 3, row 109 is row ~156.
  EXPECT_NEAR(static_cast<double>(hits[0].raw.first), 100, 3);
  EXPECT_NEAR(static_cast<double>(hits[0].raw.last), 156, 3);
  EXPECT_LT(hits[0].raw.score, 0.3);
  if (hits.size() > 1) EXPECT_GT(hits[1].score, 2 * hits[0].score);
  for (std::size_t i = 1; i < hits.size(); ++i) {
    EXPECT_NE(hits[i].take, 0u);
    EXPECT_LE(hits[i - 1].score, hits[i].score);
  }
  // Unfiltered, the window finds itself at distance 0.
  const std::vector<PhraseHit> all = FindPhrase(q.data(), 40, a);
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(all[0].take, 0u);
  EXPECT_EQ(all[0].raw.first, 70u);
  EXPECT_EQ(all[0].raw.last, 109u);
  // Raw, exactly itself; centred, Q minus its own mean against the take
  // minus the take's mean (the study's definition), not 0.
  EXPECT_NEAR(all[0].raw.score, 0, 1e-5);
}

TEST(PhraseMatch, NothingToSearchIsNoHit) {
  const ArchiveRows a = Archive({Curve(50, 4)});
  const std::vector<float> q = Curve(10, 4);
  EXPECT_TRUE(
      FindPhrase(q.data(), 10, a, [](std::size_t) { return false; }).empty());
  EXPECT_TRUE(FindPhrase(q.data(), 0, a).empty());
}

}  // namespace
}  // namespace kinesphere::internal

namespace kinesphere::internal {
namespace {

// A take that dances the phrase twice (a repetition) holds two distinct
// matches, each at its place; a range excluded from a take is neither
// seeded nor matched, while the take's other rows are.
TEST(PhraseMatch, ARepeatedPhraseIsTwoDistinctMatches) {
  const std::vector<float> source = Curve(200, 1);
  const std::vector<float> other = Curve(120, 5);
  // Take 1: 30 rows of other, source rows 70..109, 40 of other, the same
  // phrase again, 30 more.
  std::vector<float> twice;
  const auto append = [&](const std::vector<float>& v, std::size_t from,
                          std::size_t to) {
    twice.insert(twice.end(), v.begin() + from * kDim, v.begin() + to * kDim);
  };
  append(other, 0, 30);
  append(source, 70, 110);
  append(other, 30, 70);
  append(source, 70, 110);
  append(other, 70, 100);
  const ArchiveRows a = Archive({source, twice, Curve(150, 2)});
  const std::vector<float> q(source.begin() + 70 * kDim,
                             source.begin() + 110 * kDim);
  PhraseScope scope;
  scope.excluded = PhraseScope::Range{{0}, 70, 110};
  std::vector<PhraseHit> hits;
  ASSERT_TRUE(MatchPhrase(q.data(), 40, a, scope, &hits).ok());
  std::vector<std::size_t> starts;
  for (const PhraseHit& h : hits) {
    // Raw, exactly the phrase (centred, Q minus its own mean against the
    // take minus the take's: not 0).
    if (h.take == 1 && h.raw.score < 0.01) starts.push_back(h.raw.first);
    // The window inside its own take is excluded.
    if (h.take == 0) EXPECT_TRUE(h.raw.last < 70 || h.raw.first >= 110);
  }
  std::sort(starts.begin(), starts.end());
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_NEAR(static_cast<double>(starts[0]), 30, 1);
  EXPECT_NEAR(static_cast<double>(starts[1]), 110, 1);
  // Hits of one take never overlap.
  for (const PhraseHit& x : hits)
    for (const PhraseHit& y : hits)
      if (&x != &y && x.take == y.take)
        EXPECT_TRUE(x.raw.last < y.raw.first || y.raw.last < x.raw.first);
}

TEST(PhraseMatch, NearestTakesSkipsExcludedRowsAndRefusedTakes) {
  const ArchiveRows a = Archive({Curve(50, 1), Curve(50, 2), Curve(50, 3)});
  PhraseScope scope;
  scope.accept = [](std::size_t t) { return t != 2; };
  scope.excluded = PhraseScope::Range{{0}, 10, 11};
  scope.separation = 20;
  std::vector<NearRow> all;
  ASSERT_TRUE(a.NearestTakes(a.row(10), 10, scope, &all).ok());
  std::vector<NearRow> near;
  for (const NearRow& n : all) {
    if (n.primary) {
      near.push_back(n);
      continue;
    }
    // A secondary row is a window away from its take's nearest, and
    // follows it.
    ASSERT_FALSE(near.empty());
    EXPECT_EQ(n.take, near.back().take);
    EXPECT_GE(n.row > near.back().row ? n.row - near.back().row
                                      : near.back().row - n.row,
              20u);
    EXPECT_GE(n.squared, near.back().squared);
  }
  ASSERT_EQ(near.size(), 2u);
  for (const NearRow& n : near) {
    EXPECT_NE(n.take, 2u);
    if (n.take == 0) {
      EXPECT_NE(n.row, 10u);
      EXPECT_GT(n.squared, 0.f);
    }
  }
  EXPECT_LE(near[0].squared, near[1].squared);
}

}  // namespace
}  // namespace kinesphere::internal
