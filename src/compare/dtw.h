// Dynamic time warping of two feature sequences (internal), coarse to fine,
// with open ends over the takes' still parts.
//
// Cost of aligning sample i of A with sample j of B:
//   c(i, j) = (|pose_a(i) - pose_b(j)| / pose_scale
//              + volume_weight * |volume_a(i) - volume_b(j)| / volume_scale)
//             / (1 + volume_weight)
// (L2 over the pose values). Steps (symmetric, weights as in Sakoe-Chiba's
// "symmetric2"): from (i-1, j-1) adding 2c, from (i-1, j) or (i, j-1) adding
// c + step_penalty; a path's first cell adds 2c. So a path's total weight
// is (its A samples + its B samples) whatever its shape, and (total -
// penalties) / weight is its mean cost per sample. The penalty keeps a path
// from collapsing a stretch of one take onto a single moment of the other
// when the two are merely unlike (it must then pay for every sample held),
// while a real hold or a real tempo change still pays off.
//
// Open ends: the path may start at (i, 0) for i <= a_lead or (0, j) for
// j <= b_lead, and end at (n-1, j) for j >= m-1-b_tail or (i, m-1) for
// i >= n-1-a_tail; the samples it leaves out cost nothing. Give the still
// samples at each end (FindStillEnds): a still lead-in or tail of one take
// is then not forced onto the other's first or last moment.
//
// Coarse to fine (after FastDTW, Salvador & Chan 2007): when n * m exceeds
// max_full_cells (and both have at least 2 * radius samples), both
// sequences are halved (neighbouring samples averaged), aligned
// recursively, and the path found there, mapped back and widened by
// `radius` samples on every side, is the window searched at this level.
// Within a window the search is exact. Memory: one byte per window cell
// (the step taken) plus O(n + m); a level's window is about
// (n + m) * (4 * radius + 4) cells, the coarsest level at most
// max_full_cells. Time: one cost evaluation per window cell.
//
// Pure function of its inputs; thread-safe.
#ifndef KINESPHERE_COMPARE_DTW_H_
#define KINESPHERE_COMPARE_DTW_H_

#include <cstdint>
#include <utility>
#include <vector>

namespace kinesphere::internal {

struct DtwSequence {
  int n = 0;
  int dim = 0;
  std::vector<float> pose;    // n * dim
  std::vector<float> volume;  // n
};

struct DtwCost {
  double pose_scale = 1;    // > 0
  double volume_scale = 1;  // > 0
  double volume_weight = 0.5;
  double step_penalty = 0;  // added per horizontal or vertical step, >= 0
};

struct DtwOptions {
  int a_lead = 0, b_lead = 0;  // samples the path may leave out at the start
  int a_tail = 0, b_tail = 0;  // ... and at the end
  int radius = 16;             // samples, >= 1
  std::int64_t max_full_cells = std::int64_t{1} << 22;
};

struct DtwPath {
  // (i, j) from the first aligned pair to the last, each step moving one
  // or both indices by one.
  std::vector<std::pair<int, int>> cells;
  double total = 0;                 // the path's accumulated weighted cost
  std::int64_t window_cells = 0;    // cells searched, all levels
  std::int64_t largest_window = 0;  // the largest level's window (bytes)
  int levels = 1;
};

// One cost evaluation, as defined above.
double DtwCellCost(const DtwSequence& a, int i, const DtwSequence& b, int j,
                   const DtwCost& cost);

// The cheapest path. Both sequences must have n >= 1 and the same dim.
DtwPath AlignSequences(const DtwSequence& a, const DtwSequence& b,
                       const DtwCost& cost, const DtwOptions& options);

// `s` with neighbouring samples averaged: ceil(n / 2) samples.
DtwSequence HalveSequence(const DtwSequence& s);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_COMPARE_DTW_H_
