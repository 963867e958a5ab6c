#include "compare/dtw.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace kinesphere::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Steps stored per window cell.
enum Step : std::uint8_t { kNone = 0, kDiag, kUp, kLeft, kStart };

// The cells searched: row i (a sample of A) holds columns lo[i]..hi[i] (B
// samples); hi < lo is an empty row. lo and hi are non-decreasing over the
// non-empty rows.
struct Window {
  std::vector<int> lo, hi;
  std::int64_t Cells() const {
    std::int64_t c = 0;
    for (std::size_t i = 0; i < lo.size(); ++i)
      if (hi[i] >= lo[i]) c += hi[i] - lo[i] + 1;
    return c;
  }
};

Window FullWindow(int n, int m) {
  Window w;
  w.lo.assign(n, 0);
  w.hi.assign(n, m - 1);
  return w;
}

// The window at a level from the path found one level coarser: each coarse
// cell covers 2 x 2 fine cells; the result is widened by `radius` on every
// side and made monotone.
Window WindowFromCoarse(const std::vector<std::pair<int, int>>& coarse, int n,
                        int m, int radius) {
  std::vector<int> lo(n, std::numeric_limits<int>::max()), hi(n, -1);
  for (const auto& [ci, cj] : coarse)
    for (int di = 0; di < 2; ++di) {
      const int i = 2 * ci + di;
      if (i >= n) continue;
      lo[i] = std::min(lo[i], std::min(2 * cj, m - 1));
      hi[i] = std::max(hi[i], std::min(2 * cj + 1, m - 1));
    }
  Window w;
  w.lo.assign(n, std::numeric_limits<int>::max());
  w.hi.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    if (hi[i] < lo[i]) continue;
    for (int k = std::max(0, i - radius); k <= std::min(n - 1, i + radius);
         ++k) {
      w.lo[k] = std::min(w.lo[k], lo[i] - radius);
      w.hi[k] = std::max(w.hi[k], hi[i] + radius);
    }
  }
  for (int i = 0; i < n; ++i) {
    if (w.hi[i] < w.lo[i]) continue;
    w.lo[i] = std::max(w.lo[i], 0);
    w.hi[i] = std::min(w.hi[i], m - 1);
  }
  // Monotone over the non-empty rows (which are contiguous, the coarse path
  // being connected): lo as a suffix minimum, hi as a prefix maximum.
  auto used = [&](int i) { return w.hi[i] >= w.lo[i]; };
  for (int i = n - 2; i >= 0; --i)
    if (used(i) && used(i + 1)) w.lo[i] = std::min(w.lo[i], w.lo[i + 1]);
  for (int i = 1; i < n; ++i)
    if (used(i) && used(i - 1)) w.hi[i] = std::max(w.hi[i], w.hi[i - 1]);
  return w;
}

// Exact DTW within `w`. Returns a path with no cells when no allowed start
// reaches an allowed end inside the window.
DtwPath AlignInWindow(const DtwSequence& a, const DtwSequence& b,
                      const DtwCost& cost, const DtwOptions& o,
                      const Window& w) {
  const int n = a.n, m = b.n;
  std::vector<std::int64_t> offset(n + 1, 0);
  for (int i = 0; i < n; ++i)
    offset[i + 1] =
        offset[i] + (w.hi[i] >= w.lo[i] ? w.hi[i] - w.lo[i] + 1 : 0);
  std::vector<std::uint8_t> step(static_cast<std::size_t>(offset[n]), kNone);
  std::vector<double> prev(m, kInf), cur(m, kInf);
  int prev_lo = 0, prev_hi = -1;
  double best = kInf;
  int best_i = -1, best_j = -1;
  auto consider_end = [&](int i, int j, double total) {
    const bool end_a = i == n - 1 && j >= m - 1 - o.b_tail;
    const bool end_b = j == m - 1 && i >= n - 1 - o.a_tail;
    if ((end_a || end_b) && total < best) {
      best = total;
      best_i = i;
      best_j = j;
    }
  };
  for (int i = 0; i < n; ++i) {
    const int lo = w.lo[i], hi = w.hi[i];
    std::uint8_t* srow = step.data() + offset[i];
    for (int j = lo; j <= hi; ++j) {
      const double c = DtwCellCost(a, i, b, j, cost);
      double d = kInf;
      std::uint8_t s = kNone;
      auto from_prev = [&](int pj) {
        return pj >= prev_lo && pj <= prev_hi ? prev[pj] : kInf;
      };
      if (i > 0 && j > 0) {
        const double v = from_prev(j - 1) + 2 * c;
        if (v < d) d = v, s = kDiag;
      }
      if (i > 0) {
        const double v = from_prev(j) + c + cost.step_penalty;
        if (v < d) d = v, s = kUp;
      }
      if (j > lo) {
        const double v = cur[j - 1] + c + cost.step_penalty;
        if (v < d) d = v, s = kLeft;
      }
      if ((j == 0 && i <= o.a_lead) || (i == 0 && j <= o.b_lead)) {
        const double v = 2 * c;
        if (v < d) d = v, s = kStart;
      }
      cur[j] = d;
      srow[j - lo] = s;
      if (d < kInf) consider_end(i, j, d);
    }
    std::swap(prev, cur);
    prev_lo = lo;
    prev_hi = hi;
  }
  DtwPath path;
  path.window_cells = offset[n];
  path.largest_window = offset[n];
  if (best_i < 0) return path;
  path.total = best;
  int i = best_i, j = best_j;
  for (;;) {
    path.cells.emplace_back(i, j);
    const std::uint8_t s = step[offset[i] + (j - w.lo[i])];
    if (s == kStart) break;
    if (s == kDiag) {
      --i;
      --j;
    } else if (s == kUp) {
      --i;
    } else if (s == kLeft) {
      --j;
    } else {
      throw std::logic_error("DTW backtrack reached an unreached cell");
    }
  }
  std::reverse(path.cells.begin(), path.cells.end());
  return path;
}

}  // namespace

double DtwCellCost(const DtwSequence& a, int i, const DtwSequence& b, int j,
                   const DtwCost& cost) {
  const float* p = a.pose.data() + static_cast<std::size_t>(i) * a.dim;
  const float* q = b.pose.data() + static_cast<std::size_t>(j) * b.dim;
  float s = 0;
  for (int d = 0; d < a.dim; ++d) {
    const float e = p[d] - q[d];
    s += e * e;
  }
  const double pose = std::sqrt(static_cast<double>(s)) / cost.pose_scale;
  const double vol = std::abs(static_cast<double>(a.volume[i]) - b.volume[j]) /
                     cost.volume_scale;
  return (pose + cost.volume_weight * vol) / (1 + cost.volume_weight);
}

DtwSequence HalveSequence(const DtwSequence& s) {
  DtwSequence h;
  h.n = (s.n + 1) / 2;
  h.dim = s.dim;
  h.pose.resize(static_cast<std::size_t>(h.n) * h.dim);
  h.volume.resize(h.n);
  for (int k = 0; k < h.n; ++k) {
    const int i0 = 2 * k, i1 = std::min(2 * k + 1, s.n - 1);
    const float* p0 = s.pose.data() + static_cast<std::size_t>(i0) * s.dim;
    const float* p1 = s.pose.data() + static_cast<std::size_t>(i1) * s.dim;
    float* out = h.pose.data() + static_cast<std::size_t>(k) * h.dim;
    for (int d = 0; d < s.dim; ++d) out[d] = 0.5f * (p0[d] + p1[d]);
    h.volume[k] = 0.5f * (s.volume[i0] + s.volume[i1]);
  }
  return h;
}

DtwPath AlignSequences(const DtwSequence& a, const DtwSequence& b,
                       const DtwCost& cost, const DtwOptions& o) {
  if (a.n < 1 || b.n < 1 || a.dim != b.dim || o.radius < 1)
    throw std::invalid_argument(
        "AlignSequences: empty sequence, mismatched dims or radius < 1");
  const bool coarse = static_cast<std::int64_t>(a.n) * b.n > o.max_full_cells &&
                      a.n >= 2 * o.radius && b.n >= 2 * o.radius;
  if (!coarse) {
    DtwPath p = AlignInWindow(a, b, cost, o, FullWindow(a.n, b.n));
    if (p.cells.empty())
      throw std::logic_error("DTW over the full window found no path");
    return p;
  }
  DtwOptions half = o;
  half.a_lead = o.a_lead / 2;
  half.b_lead = o.b_lead / 2;
  half.a_tail = (o.a_tail + 1) / 2;
  half.b_tail = (o.b_tail + 1) / 2;
  const DtwPath low =
      AlignSequences(HalveSequence(a), HalveSequence(b), cost, half);
  // The window round the projected path; widened again in the rare case it
  // holds no path from an allowed start to an allowed end.
  for (int radius = o.radius;; radius *= 2) {
    const Window w = WindowFromCoarse(low.cells, a.n, b.n, radius);
    DtwPath p = AlignInWindow(a, b, cost, o, w);
    if (!p.cells.empty() || radius > std::max(a.n, b.n)) {
      if (p.cells.empty())
        throw std::logic_error("DTW found no path in the widest window");
      p.window_cells += low.window_cells;
      p.largest_window = std::max(p.largest_window, low.largest_window);
      p.levels = low.levels + 1;
      return p;
    }
  }
}

}  // namespace kinesphere::internal
