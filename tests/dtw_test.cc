// Tests of the comparison's dynamic time warping (src/compare/dtw.cc).
#include "compare/dtw.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace kinesphere::internal {
namespace {

// A 2-D sequence tracing f(t) = (sin t, cos 0.7 t) at the given times.
DtwSequence Trace(const std::vector<double>& t) {
  DtwSequence s;
  s.n = static_cast<int>(t.size());
  s.dim = 2;
  for (double x : t) {
    s.pose.push_back(static_cast<float>(std::sin(x)));
    s.pose.push_back(static_cast<float>(std::cos(0.7 * x)));
    s.volume.push_back(static_cast<float>(std::sin(1.3 * x)));
  }
  return s;
}

DtwSequence Random(int n, std::mt19937* rng) {
  std::normal_distribution<float> g;
  DtwSequence s;
  s.n = n;
  s.dim = 3;
  for (int i = 0; i < n * 3; ++i) s.pose.push_back(g(*rng));
  for (int i = 0; i < n; ++i) s.volume.push_back(g(*rng));
  return s;
}

// The textbook recursion over the whole matrix, fixed ends, no penalty.
double BruteForce(const DtwSequence& a, const DtwSequence& b,
                  const DtwCost& cost) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> d(a.n, std::vector<double>(b.n, inf));
  for (int i = 0; i < a.n; ++i)
    for (int j = 0; j < b.n; ++j) {
      const double c = DtwCellCost(a, i, b, j, cost);
      if (i == 0 && j == 0) {
        d[i][j] = 2 * c;
        continue;
      }
      double v = inf;
      if (i > 0 && j > 0) v = std::min(v, d[i - 1][j - 1] + 2 * c);
      if (i > 0) v = std::min(v, d[i - 1][j] + c);
      if (j > 0) v = std::min(v, d[i][j - 1] + c);
      d[i][j] = v;
    }
  return d[a.n - 1][b.n - 1];
}

// The total of `path` recomputed from its cells.
double PathTotal(const DtwPath& path, const DtwSequence& a,
                 const DtwSequence& b, const DtwCost& cost) {
  double t = 0;
  for (std::size_t k = 0; k < path.cells.size(); ++k) {
    const auto [i, j] = path.cells[k];
    const double c = DtwCellCost(a, i, b, j, cost);
    if (k == 0) {
      t += 2 * c;
      continue;
    }
    const auto [pi, pj] = path.cells[k - 1];
    EXPECT_TRUE((i - pi == 1 || i == pi) && (j - pj == 1 || j == pj) &&
                (i != pi || j != pj))
        << "bad step";
    t += (i != pi && j != pj) ? 2 * c : c + cost.step_penalty;
  }
  return t;
}

TEST(Dtw, FullSearchEqualsTheTextbookRecursion) {
  std::mt19937 rng(3);
  DtwCost cost;
  for (int trial = 0; trial < 20; ++trial) {
    const DtwSequence a = Random(5 + trial % 7, &rng);
    const DtwSequence b = Random(3 + trial % 11, &rng);
    const DtwPath p = AlignSequences(a, b, cost, DtwOptions{});
    ASSERT_FALSE(p.cells.empty());
    EXPECT_EQ(p.cells.front(), std::make_pair(0, 0));
    EXPECT_EQ(p.cells.back(), std::make_pair(a.n - 1, b.n - 1));
    EXPECT_NEAR(p.total, BruteForce(a, b, cost), 1e-9 * (1 + p.total));
    EXPECT_NEAR(p.total, PathTotal(p, a, b, cost), 1e-9 * (1 + p.total));
    EXPECT_EQ(p.levels, 1);
  }
}

TEST(Dtw, CoarseToFineFindsTheFullSearchPathInABoundedWindow) {
  // B plays A's curve at a tempo that drifts between 0.7x and 1.4x.
  std::vector<double> ta, tb;
  for (int i = 0; i < 3000; ++i) ta.push_back(i * 0.05);
  for (double u = 0; u < ta.back();) {
    tb.push_back(u);
    u += 0.05 * (1.05 + 0.35 * std::sin(u / 9));
  }
  const DtwSequence a = Trace(ta), b = Trace(tb);
  DtwCost cost;
  DtwOptions full;
  full.max_full_cells = std::int64_t{1} << 40;
  DtwOptions coarse;
  coarse.max_full_cells = 1 << 16;
  coarse.radius = 8;
  const DtwPath pf = AlignSequences(a, b, cost, full);
  const DtwPath pc = AlignSequences(a, b, cost, coarse);
  EXPECT_EQ(pf.levels, 1);
  EXPECT_GE(pc.levels, 4);
  // The bound: about (n + m) * (4 radius + 4) cells per level.
  EXPECT_LE(pc.largest_window,
            static_cast<std::int64_t>(a.n + b.n) * (4 * coarse.radius + 4));
  EXPECT_LT(pc.window_cells, static_cast<std::int64_t>(a.n) * b.n / 10);
  EXPECT_NEAR(pc.total, pf.total, 1e-6 * pf.total);
}

TEST(Dtw, OpenStartSkipsTheStillLeadOfEitherTake) {
  std::vector<double> t;
  for (int i = 0; i < 200; ++i) t.push_back(i * 0.05);
  std::vector<double> still = t;
  still.insert(still.begin(), 40, 0.0);  // 40 samples holding the first pose
  const DtwSequence a = Trace(t), b = Trace(still);
  DtwCost cost;
  cost.step_penalty = 0.1;
  DtwOptions o;
  o.b_lead = 45;
  const DtwPath p = AlignSequences(a, b, cost, o);
  ASSERT_FALSE(p.cells.empty());
  EXPECT_EQ(p.cells.front().first, 0);
  EXPECT_GE(p.cells.front().second, 39);  // B's still part left out
  // Fixed ends: B's still lead is forced onto A's first sample.
  const DtwPath fixed = AlignSequences(a, b, cost, DtwOptions{});
  EXPECT_EQ(fixed.cells.front(), std::make_pair(0, 0));
  // And with the roles swapped, A's lead is skipped.
  DtwOptions swapped;
  swapped.a_lead = 45;
  const DtwPath q = AlignSequences(b, a, cost, swapped);
  EXPECT_GE(q.cells.front().first, 39);
  EXPECT_EQ(q.cells.front().second, 0);
}

TEST(Dtw, OpenEndSkipsTheStillTail) {
  std::vector<double> t;
  for (int i = 0; i < 200; ++i) t.push_back(i * 0.05);
  std::vector<double> still = t;
  still.insert(still.end(), 30, t.back());
  const DtwSequence a = Trace(t), b = Trace(still);
  DtwCost cost;
  cost.step_penalty = 0.1;
  DtwOptions o;
  o.b_tail = 35;
  const DtwPath p = AlignSequences(a, b, cost, o);
  EXPECT_EQ(p.cells.back().first, a.n - 1);
  EXPECT_LE(p.cells.back().second, a.n);
}

TEST(Dtw, StepPenaltyKeepsUnlikeStretchesFromCollapsing) {
  // Two unlike random sequences of equal length: without a penalty the path
  // wanders; with a large one it is the diagonal.
  std::mt19937 rng(5);
  const DtwSequence a = Random(60, &rng), b = Random(60, &rng);
  DtwCost cost;
  auto off_diagonal = [](const DtwPath& p) {
    int n = 0;
    for (std::size_t k = 1; k < p.cells.size(); ++k)
      n += p.cells[k].first == p.cells[k - 1].first ||
           p.cells[k].second == p.cells[k - 1].second;
    return n;
  };
  const DtwPath free_path = AlignSequences(a, b, cost, DtwOptions{});
  cost.step_penalty = 100;
  const DtwPath stiff = AlignSequences(a, b, cost, DtwOptions{});
  EXPECT_GT(off_diagonal(free_path), 10);
  EXPECT_EQ(off_diagonal(stiff), 0);
}

TEST(Dtw, HalveAveragesNeighbours) {
  DtwSequence s;
  s.n = 3;
  s.dim = 1;
  s.pose = {1, 3, 10};
  s.volume = {0, 2, 4};
  const DtwSequence h = HalveSequence(s);
  ASSERT_EQ(h.n, 2);
  EXPECT_EQ(h.pose, (std::vector<float>{2, 10}));
  EXPECT_EQ(h.volume, (std::vector<float>{1, 4}));
}

TEST(Dtw, MisuseThrows) {
  DtwSequence empty;
  std::mt19937 rng(1);
  const DtwSequence a = Random(4, &rng);
  EXPECT_THROW(AlignSequences(empty, a, DtwCost{}, DtwOptions{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace kinesphere::internal
