// The distances of descriptor rows (src/search/distance.h): the quick float
// distance stays within its stated error, and NearestBothWays gives what
// comparing every pair by RowDistance gives, ties included.
#include "search/distance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace kinesphere::internal {
namespace {

constexpr int kDim = 153;

std::vector<float> Random(std::mt19937& rng, float spread) {
  std::normal_distribution<float> v(0, spread);
  std::vector<float> out(kDim);
  for (float& x : out) x = v(rng);
  return out;
}

TEST(Distance, FastSquaredDistanceIsWithinItsError) {
  std::mt19937 rng(3);
  for (int i = 0; i < 2000; ++i) {
    const float spread = i % 3 == 0 ? 1e-3f : i % 3 == 1 ? 1.0f : 300.0f;
    const std::vector<float> a = Random(rng, spread), b = Random(rng, spread);
    for (int dim : {kDim, 64, 7, 1}) {
      const double exact = RowDistance(a.data(), b.data(), dim);
      const double fast = FastSquaredDistance(a.data(), b.data(), dim);
      EXPECT_NEAR(fast, exact * exact, 1e-5 * exact * exact + 1e-30)
          << "pair " << i << " dim " << dim;
    }
  }
  const std::vector<float> a = Random(rng, 1.0f);
  EXPECT_EQ(FastSquaredDistance(a.data(), a.data(), kDim), 0.0f);
}

// The all-pairs answer, as FindSimilar computed it before NearestBothWays.
void AllPairs(const std::vector<const float*>& rows,
              const std::vector<std::int64_t>& ids,
              const std::vector<const float*>& query,
              std::vector<NearestRow>* best, std::vector<double>* back) {
  back->assign(rows.size(), HUGE_VAL);
  best->assign(query.size(), NearestRow());
  for (std::size_t qi = 0; qi < query.size(); ++qi)
    (*best)[qi].distance = HUGE_VAL;
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t qi = 0; qi < query.size(); ++qi) {
      const double d = RowDistance(rows[r], query[qi], kDim);
      (*back)[r] = std::min((*back)[r], d);
      if (d < (*best)[qi].distance) {
        (*best)[qi].distance = d;
        (*best)[qi].id = ids[r];
      }
    }
}

// Random rows, exact copies (ties: the first row wins), copies one float
// step apart (near ties the quick distance cannot tell apart), queries that
// are rows: the same nearest rows, ids and distances, bit for bit.
TEST(Distance, NearestBothWaysIsTheAllPairsAnswer) {
  std::mt19937 rng(11);
  for (int round = 0; round < 20; ++round) {
    const std::size_t nr = 5 + round * 7, nq = 3 + round * 3;
    std::vector<std::vector<float>> data;
    // From round 10: rows one float step apart from one another in a few
    // values, whose float and double orders disagree.
    const bool crowd = round >= 10;
    const std::vector<float> centre = Random(rng, 0.3f);
    std::uniform_int_distribution<int> at(0, kDim - 1);
    for (std::size_t r = 0; r < nr; ++r) {
      if (crowd) {
        std::vector<float> v = centre;
        for (int k = 0; k < 4; ++k) {
          float& x = v[at(rng)];
          x = std::nextafter(x, r % 2 ? 10.0f : -10.0f);
        }
        data.push_back(v);
      } else if (r >= 2 && r % 5 == 0) {
        data.push_back(data[r - 2]);  // an exact copy
      } else if (r >= 1 && r % 7 == 0) {
        std::vector<float> v = data[r - 1];
        v[r % kDim] = std::nextafter(v[r % kDim], 10.0f);  // a near tie
        data.push_back(v);
      } else {
        data.push_back(Random(rng, 0.3f));
      }
    }
    std::vector<const float*> rows;
    std::vector<std::int64_t> ids;
    for (std::size_t r = 0; r < nr; ++r) {
      rows.push_back(data[r].data());
      ids.push_back(static_cast<std::int64_t>(100 + r));
    }
    std::vector<std::vector<float>> poses;
    for (std::size_t qi = 0; qi < nq; ++qi)
      poses.push_back(qi % 2 ? data[(qi * 3) % nr] : Random(rng, 0.3f));
    std::vector<const float*> query;
    for (const std::vector<float>& p : poses) query.push_back(p.data());
    std::vector<NearestRow> want_best, got_best;
    std::vector<double> want_back, got_back;
    std::vector<float> scratch;
    AllPairs(rows, ids, query, &want_best, &want_back);
    NearestBothWays(rows, ids, query, kDim, &scratch, &got_best, &got_back);
    ASSERT_EQ(got_best.size(), want_best.size());
    for (std::size_t qi = 0; qi < nq; ++qi) {
      EXPECT_EQ(got_best[qi].id, want_best[qi].id)
          << "round " << round << " query " << qi;
      EXPECT_EQ(got_best[qi].distance, want_best[qi].distance);
    }
    EXPECT_EQ(got_back, want_back) << "round " << round;
  }
}

}  // namespace
}  // namespace kinesphere::internal
