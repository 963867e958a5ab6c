// RowSketch (src/search/row_sketch.h): its bound never exceeds a row's
// squared distance as the exact computations find it, and it rules out
// most far rows.
#include "search/row_sketch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "kinesphere/pose_index.h"

namespace kinesphere::internal {
namespace {

constexpr int kDim = 153;

std::vector<float> Rows(std::size_t n, unsigned seed, float spread) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> v(0, spread);
  std::vector<float> out(n * kDim);
  for (float& x : out) x = v(rng);
  return out;
}

double Exact(const float* a, const float* b, int dim) {
  double s = 0;
  for (int i = 0; i < dim; ++i) {
    const double d = double{a[i]} - b[i];
    s += d * d;
  }
  return s;
}

// Random rows and queries, near copies (distance ~1e-6 of the values'
// size), exact copies and rows at the range's ends: the bound is at most
// the exact squared distance (double) and the float one (SquaredDistance)
// within the margin callers allow.
TEST(RowSketch, BoundIsBelowEveryExactDistance) {
  const std::size_t n = 2000;
  std::vector<float> rows = Rows(n, 1, 0.3f);
  rows[5 * kDim] = 40.0f;  // one wide dimension
  rows[6 * kDim + 3] = -1e-3f;
  RowSketch sketch;
  sketch.Make(rows.data(), n, kDim);
  ASSERT_EQ(sketch.dims(), RowSketch::kDims);
  ASSERT_EQ(sketch.rows(), n);
  std::mt19937 rng(7);
  std::normal_distribution<float> tiny(0, 1e-6f);
  std::vector<float> queries = Rows(50, 2, 0.3f);
  for (std::size_t r = 0; r < 50; ++r) {  // near and exact copies
    std::vector<float> q(rows.begin() + r * kDim,
                         rows.begin() + (r + 1) * kDim);
    if (r % 2)
      for (float& x : q) x += tiny(rng);
    queries.insert(queries.end(), q.begin(), q.end());
  }
  std::size_t compared = 0;
  for (std::size_t qi = 0; qi < queries.size() / kDim; ++qi) {
    const float* q = queries.data() + qi * kDim;
    const RowSketch::Query prepared = sketch.Prepare(q);
    for (std::size_t r = 0; r < n; ++r) {
      const float bound = sketch.LowerBound(prepared, r);
      for (RowSketch::Kernel kernel :
           {RowSketch::Kernel::kAvx2, RowSketch::Kernel::kSse2,
            RowSketch::Kernel::kPortable}) {
        if (!RowSketch::CanRun(kernel)) continue;
        // The kernels sum in other orders: equal within float rounding.
        ASSERT_NEAR(sketch.LowerBound(prepared, r, kernel), bound,
                    1e-5 * bound + 1e-30)
            << "kernel " << static_cast<int>(kernel);
      }
      const double exact = Exact(rows.data() + r * kDim, q, kDim);
      const float single =
          PoseIndex::SquaredDistance(rows.data() + r * kDim, q, kDim);
      ASSERT_GE(bound, 0.0f);
      ASSERT_LE(bound, exact * (1 + RowSketch::kMargin))
          << "query " << qi << " row " << r;
      ASSERT_LE(bound, single * (1 + RowSketch::kMargin))
          << "query " << qi << " row " << r;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 100 * n);
}

// NotSurelyFarther keeps every row within the limit, in order, and leaves
// out the rows of a far cluster.
TEST(RowSketch, NotSurelyFartherKeepsEveryNearRow) {
  const std::size_t n = 3000;
  std::vector<float> rows = Rows(n, 3, 0.1f);
  for (std::size_t r = 1; r < n; r += 2)  // odd rows: a cluster 1 away
    for (int j = 0; j < kDim; ++j) rows[r * kDim + j] += 1.0f;
  RowSketch sketch;
  sketch.Make(rows.data(), n, kDim);
  std::vector<std::uint32_t> which;
  for (std::uint32_t r = 0; r < n; r += 3) which.push_back(r);  // scattered
  std::vector<float> queries = Rows(20, 4, 0.1f);
  for (std::size_t qi = 0; qi < 20; ++qi) {
    const float* q = queries.data() + qi * kDim;
    std::vector<double> d;
    double limit = 0;  // the farthest row of the query's cluster
    for (std::uint32_t r : which) {
      d.push_back(Exact(rows.data() + r * kDim, q, kDim));
      if (r % 2 == 0) limit = std::max(limit, d.back());
    }
    std::vector<std::uint32_t> maybe;
    sketch.NotSurelyFarther(sketch.Prepare(q), limit, which.data(),
                            which.size(), &maybe);
    for (std::size_t i = 1; i < maybe.size(); ++i)
      ASSERT_LT(maybe[i - 1], maybe[i]);
    std::vector<char> kept(which.size(), 0);
    for (std::uint32_t i : maybe) kept[i] = 1;
    std::size_t near = 0;
    for (std::size_t i = 0; i < which.size(); ++i) {
      if (d[i] <= limit) {
        ++near;
        ASSERT_TRUE(kept[i]) << "query " << qi << " row " << i;
      }
    }
    EXPECT_EQ(maybe.size(), near) << "query " << qi;
  }
}

TEST(RowSketch, NonFiniteOrNoRowsMakeNoSketch) {
  std::vector<float> rows = Rows(10, 5, 1.0f);
  RowSketch sketch;
  sketch.Make(rows.data(), 0, kDim);
  EXPECT_EQ(sketch.dims(), 0);
  rows[3 * kDim + 10] = std::numeric_limits<float>::quiet_NaN();
  sketch.Make(rows.data(), 10, kDim);
  EXPECT_EQ(sketch.dims(), 0);
  std::vector<std::uint32_t> which = {0, 1, 2}, maybe;
  sketch.NotSurelyFarther(sketch.Prepare(rows.data()), 0.0, which.data(), 3,
                          &maybe);
  EXPECT_EQ(maybe, (std::vector<std::uint32_t>{0, 1, 2}));
  // A constant dimension and a short row.
  std::vector<float> flat(10 * 5, 2.5f);
  sketch.Make(flat.data(), 10, 5);
  ASSERT_EQ(sketch.dims(), 5);
  EXPECT_EQ(sketch.LowerBound(sketch.Prepare(flat.data()), 4), 0.0f);
}

}  // namespace
}  // namespace kinesphere::internal
