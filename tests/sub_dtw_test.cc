// Subsequence DTW: known warps are found at cost 0 where they lie, tempo
// bounds 1/3 .. 2 hold, too short is infinite, and the recursion equals a
// brute-force minimum over every allowed path.
#include "search/sub_dtw.h"

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "kinesphere/descriptor.h"
#include "search/distance.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

constexpr int kDim = 4;
using Rows = std::vector<float>;

// n random rows of kDim values from `seed`.
Rows RandomRows(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  Rows r(n * kDim);
  for (float& v : r) v = u(rng);
  return r;
}
Rows Slice(const Rows& r, std::size_t from, std::size_t to) {
  return Rows(r.begin() + from * kDim, r.begin() + to * kDim);
}
std::size_t Len(const Rows& r) { return r.size() / kDim; }

SubMatch Sub(const Rows& q, const Rows& a) {
  std::vector<float> cost;
  CostMatrix(q.data(), Len(q), a.data(), Len(a), kDim, &cost);
  return SubsequenceDtw(cost, Len(q), Len(a));
}

TEST(SubsequenceDtw, FindsAnExactExcerptWhereItIs) {
  const Rows a = RandomRows(40, 1);
  const SubMatch m = Sub(Slice(a, 12, 25), a);
  EXPECT_NEAR(m.score, 0, 1e-6);
  EXPECT_EQ(m.first, 12u);
  EXPECT_EQ(m.last, 24u);
}

TEST(SubsequenceDtw, AHalfAsFastIsFoundBySkipping) {
  const Rows q = RandomRows(10, 2);
  // A plays Q at half speed (midpoints between Q's rows) after 5 others.
  Rows a = RandomRows(5, 3);
  for (std::size_t i = 0; i < Len(q); ++i) {
    a.insert(a.end(), q.begin() + i * kDim, q.begin() + (i + 1) * kDim);
    if (i + 1 < Len(q))
      for (int d = 0; d < kDim; ++d)
        a.push_back(0.5f * (q[i * kDim + d] + q[(i + 1) * kDim + d]));
  }
  const SubMatch m = Sub(q, a);
  EXPECT_NEAR(m.score, 0, 1e-6);
  EXPECT_EQ(m.first, 5u);
  EXPECT_EQ(m.last, 5u + 2 * (Len(q) - 1));
}

TEST(SubsequenceDtw, AThreeTimesFasterIsFoundByHoldingTwice) {
  const Rows a = RandomRows(8, 4);
  Rows three, four;  // each row of A held 3 (allowed) or 4 times
  for (std::size_t j = 0; j < Len(a); ++j)
    for (int k = 0; k < 4; ++k) {
      const Rows row = Slice(a, j, j + 1);
      if (k < 3) three.insert(three.end(), row.begin(), row.end());
      four.insert(four.end(), row.begin(), row.end());
    }
  EXPECT_NEAR(Sub(three, a).score, 0, 1e-6);
  EXPECT_GT(Sub(four, a).score, 0.05);
}

TEST(SubsequenceDtw, ATooSlowMatchIsNotFree) {
  // A plays Q at a third of its speed: two A rows between Q's, far away.
  const Rows q = RandomRows(8, 5);
  Rows a;
  for (std::size_t i = 0; i < Len(q); ++i) {
    a.insert(a.end(), q.begin() + i * kDim, q.begin() + (i + 1) * kDim);
    for (int k = 0; k < 2; ++k)
      for (int d = 0; d < kDim; ++d) a.push_back(9.f);
  }
  EXPECT_GT(Sub(q, a).score, 1.0);
}

TEST(SubsequenceDtw, TooShortIsInfinite) {
  const Rows q = RandomRows(7, 6);
  // 7 rows need at least 3 of A (hold, hold, step, hold, hold, step).
  EXPECT_TRUE(std::isinf(Sub(q, RandomRows(2, 7)).score));
  EXPECT_TRUE(std::isfinite(Sub(q, RandomRows(3, 7)).score));
  EXPECT_TRUE(std::isinf(Sub(q, Rows()).score));
  std::vector<float> scratch;
  const Rows a = RandomRows(2, 8);
  EXPECT_TRUE(
      std::isinf(SymmetricSubDtw(q.data(), 7, a.data(), 2, kDim, &scratch)));
}

// The minimum over every path the definition allows, by enumeration.
double BruteForce(const std::vector<float>& cost, std::size_t lq,
                  std::size_t la) {
  double best = std::numeric_limits<double>::infinity();
  std::function<void(std::size_t, std::size_t, int, double)> walk =
      [&](std::size_t i, std::size_t j, int held, double sum) {
        sum += cost[i * la + j];
        if (i + 1 == lq) {
          best = std::min(best, sum);
          return;
        }
        if (held < kSubDtwMaxHold) walk(i + 1, j, held + 1, sum);
        for (std::size_t d = 1; d <= kSubDtwMaxSkip; ++d)
          if (j + d < la) walk(i + 1, j + d, 0, sum);
      };
  for (std::size_t j = 0; j < la; ++j) walk(0, j, 0, 0);
  return best / static_cast<double>(lq);
}

TEST(SubsequenceDtw, EqualsTheBruteForceMinimumWithFixedSeeds) {
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const std::size_t lq = 1 + seed % 6, la = 1 + (seed * 7) % 8;
    const Rows q = RandomRows(lq, seed), a = RandomRows(la, 100 + seed);
    std::vector<float> cost;
    CostMatrix(q.data(), lq, a.data(), la, kDim, &cost);
    const double want = BruteForce(cost, lq, la);
    const double got = SubsequenceDtw(cost, lq, la).score;
    if (std::isinf(want))
      EXPECT_TRUE(std::isinf(got)) << seed;
    else
      EXPECT_NEAR(got, want, 1e-9) << seed;
  }
}

TEST(SubsequenceDtw, TheTransposedMatrixGivesTheOtherWay) {
  const Rows q = RandomRows(6, 9), a = RandomRows(11, 10);
  std::vector<float> qa, aq;
  CostMatrix(q.data(), 6, a.data(), 11, kDim, &qa);
  CostMatrix(a.data(), 11, q.data(), 6, kDim, &aq);
  EXPECT_DOUBLE_EQ(SubsequenceDtw(qa, 11, 6, true).score,
                   SubsequenceDtw(aq, 11, 6).score);
  std::vector<float> scratch;
  EXPECT_DOUBLE_EQ(SymmetricSubDtw(q.data(), 6, a.data(), 11, kDim, &scratch),
                   0.5 * (SubsequenceDtw(qa, 6, 11).score +
                          SubsequenceDtw(aq, 11, 6).score));
}

// Descriptor rows with a bone missing (a marker lost throughout) cost
// their distance over the shared bones, normalised (RowDistance), not the
// plain distance that counts the missing bone as far: a take against
// itself without one bone scores 0.
TEST(SubsequenceDtw, PartialDescriptorRowsCostTheirSharedBonesDistance) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  const std::size_t n = 8, d = kDescriptorDim;
  std::vector<float> a(n * d);
  for (float& v : a) v = u(rng);
  std::vector<float> b = a;
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t base = 0; base < d; base += kPoseDim)
      for (int c = 0; c < 3; ++c) b[r * d + base + 3 * 6 + c] = 0;  // bone 6
  std::vector<float> cost;
  CostMatrix(a.data(), n, b.data(), n, kDescriptorDim, &cost);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      EXPECT_FLOAT_EQ(cost[i * n + j],
                      static_cast<float>(RowDistance(
                          a.data() + i * d, b.data() + j * d, kDescriptorDim)));
  std::vector<float> scratch;
  EXPECT_NEAR(
      SymmetricSubDtw(a.data(), n, b.data(), n, kDescriptorDim, &scratch), 0,
      1e-6);
}

}  // namespace
}  // namespace kinesphere::internal
