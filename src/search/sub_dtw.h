// Subsequence DTW of 10 fps movement rows (internal; issue 21): where, and
// how closely, a short sequence Q is danced inside a longer one A.
//
// sub(Q in A) is open-begin, open-end DTW in which every row of Q is used
// once and A may be entered and left anywhere:
//   G(0, j, 0) = c(0, j) for every j (G(0, j, h > 0) = infinity);
//   for i >= 1:
//     G(i, j, 0) = c(i, j) + min over h' and d in {1, 2} of G(i-1, j-d, h')
//                  (a diagonal step, or a skip of one A row),
//     G(i, j, h) = c(i, j) + G(i-1, j, h-1) for h = 1, 2 (A holds, at most
//                  twice in a row);
//   sub = min over j, h of G(Lq-1, j, h) / Lq,
// with c(i, j) the L2 distance of rows i of Q and j of A (CostMatrix). So the
// part of A that Q is matched to lasts from 1/3 (A three times faster) to 2 (A
// half as fast) times Q's rows; infinity when no path exists (A too short).
// CSD(Q, A) = (sub(Q in A) + sub(A in Q)) / 2, the symmetric form.
//
// Pure functions; thread-safe. Rows are `dim` floats, row-major.
#ifndef KINESPHERE_SEARCH_SUB_DTW_H_
#define KINESPHERE_SEARCH_SUB_DTW_H_

#include <cstddef>
#include <limits>
#include <vector>

namespace kinesphere::internal {

// The largest number of A rows one Q row may advance, and how many times
// in a row A may hold.
inline constexpr int kSubDtwMaxSkip = 2;
inline constexpr int kSubDtwMaxHold = 2;

struct SubMatch {
  double score = std::numeric_limits<double>::infinity();  // sub(Q in A)
  // The rows of A the best path covers, [first, last] (0-based); unset
  // when score is infinite.
  std::size_t first = 0, last = 0;
};

// c(i, j) = |q_i - a_j| for every pair: lq x la floats, row-major, to
// `cost`; for a partial row (descriptor rows with a bone missing) the
// distance over the bones both have, normalised (RowDistance; +infinity
// with none in common).
void CostMatrix(const float* q, std::size_t lq, const float* a, std::size_t la,
                int dim, std::vector<float>* cost);

// sub(Q in A) over a cost matrix of lq x la (CostMatrix(q, a)); with
// `transposed`, over the matrix of la x lq (CostMatrix(a, q)) read as
// c(i, j) = cost[j * lq + i], so that both halves of CSD share one matrix.
SubMatch SubsequenceDtw(const std::vector<float>& cost, std::size_t lq,
                        std::size_t la, bool transposed = false);

// CSD(Q, A) from rows (infinite when either side is too short for the
// other); `scratch` holds the cost matrix.
double SymmetricSubDtw(const float* q, std::size_t lq, const float* a,
                       std::size_t la, int dim, std::vector<float>* scratch);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_SUB_DTW_H_
