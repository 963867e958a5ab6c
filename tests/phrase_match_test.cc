// Phrase search's seeded method: a window cut from one take, played at
// another tempo inside another, is found there, in the right range, ahead
// of unrelated takes; refused takes get no seeds.
#include "search/phrase_match.h"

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
  a.dim = kDim;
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
