// Subsequence DTW (src/search/sub_dtw.h).
#include "search/sub_dtw.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "kinesphere/descriptor.h"
#include "search/distance.h"

namespace kinesphere::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kStates = kSubDtwMaxHold + 1;  // h = 0, 1, 2

// One cell: the cost of the best path ending in (i, j, h), and the A row
// where it began.
struct Cell {
  double g = kInf;
  std::size_t first = 0;
};
using States = std::array<Cell, kStates>;

}  // namespace

void CostMatrix(const float* q, std::size_t lq, const float* a, std::size_t la,
                int dim, std::vector<float>* cost) {
  cost->resize(lq * la);
  const auto whole = [dim](const float* rows, std::size_t n) {
    std::vector<char> w(n);
    for (std::size_t r = 0; r < n; ++r)
      w[r] = BoneMaskOf(rows + r * dim, static_cast<std::size_t>(dim)) ==
             kAllBones;
    return w;
  };
  const std::vector<char> wq = whole(q, lq), wa = whole(a, la);
  for (std::size_t i = 0; i < lq; ++i)
    for (std::size_t j = 0; j < la; ++j) {
      const float* x = q + i * dim;
      const float* y = a + j * dim;
      (*cost)[i * la + j] = wq[i] && wa[j]
                                ? std::sqrt(FastSquaredDistance(x, y, dim))
                                : static_cast<float>(RowDistance(x, y, dim));
    }
}

SubMatch SubsequenceDtw(const std::vector<float>& cost, std::size_t lq,
                        std::size_t la, bool transposed) {
  SubMatch best;
  if (lq == 0 || la == 0) return best;
  const auto c = [&](std::size_t i, std::size_t j) -> double {
    return transposed ? cost[j * lq + i] : cost[i * la + j];
  };
  std::vector<States> prev(la), cur(la);
  for (std::size_t j = 0; j < la; ++j) {
    cur[j] = States();
    cur[j][0] = {c(0, j), j};
  }
  for (std::size_t i = 1; i < lq; ++i) {
    std::swap(prev, cur);
    for (std::size_t j = 0; j < la; ++j) {
      States& s = cur[j];
      s = States();
      const double cij = c(i, j);
      // A advances by one or two rows.
      Cell from;
      for (std::size_t d = 1; d <= kSubDtwMaxSkip && d <= j; ++d)
        for (const Cell& p : prev[j - d])
          if (p.g < from.g) from = p;
      if (from.g < kInf) s[0] = {cij + from.g, from.first};
      // A holds.
      for (int h = 1; h < kStates; ++h)
        if (prev[j][h - 1].g < kInf)
          s[h] = {cij + prev[j][h - 1].g, prev[j][h - 1].first};
    }
  }
  double g = kInf;
  for (std::size_t j = 0; j < la; ++j)
    for (const Cell& e : cur[j])
      if (e.g < g) {
        g = e.g;
        best.first = e.first;
        best.last = j;
      }
  best.score = g / static_cast<double>(lq);
  return best;
}

double SymmetricSubDtw(const float* q, std::size_t lq, const float* a,
                       std::size_t la, int dim, std::vector<float>* scratch) {
  CostMatrix(q, lq, a, la, dim, scratch);
  const SubMatch qa = SubsequenceDtw(*scratch, lq, la);
  const SubMatch aq = SubsequenceDtw(*scratch, la, lq, /*transposed=*/true);
  return 0.5 * (qa.score + aq.score);
}

}  // namespace kinesphere::internal
