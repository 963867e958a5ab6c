// Distances of descriptor rows: the quick bounds and sums in vector lanes
// (SSE, and AVX2 where the processor has it), the exact distance, and the
// nearest rows both ways (src/search/distance.h).
#include "search/distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kinesphere/descriptor.h"

namespace kinesphere::internal {
namespace {

// SurelyFartherThan in 4 lanes (SSE2, which every x86-64 has); `reject`:
// the limit with its margin (Reject).
inline bool SurelyFartherSse(const float* a, const float* b, int dim,
                             float reject) {
  typedef float V4 __attribute__((vector_size(16)));
  V4 acc = {0, 0, 0, 0};
  for (int i = 0; i + 16 <= dim; i += 16) {
    V4 x0, x1, x2, x3, y0, y1, y2, y3;
    __builtin_memcpy(&x0, a + i, sizeof x0);
    __builtin_memcpy(&x1, a + i + 4, sizeof x1);
    __builtin_memcpy(&x2, a + i + 8, sizeof x2);
    __builtin_memcpy(&x3, a + i + 12, sizeof x3);
    __builtin_memcpy(&y0, b + i, sizeof y0);
    __builtin_memcpy(&y1, b + i + 4, sizeof y1);
    __builtin_memcpy(&y2, b + i + 8, sizeof y2);
    __builtin_memcpy(&y3, b + i + 12, sizeof y3);
    const V4 d0 = x0 - y0, d1 = x1 - y1, d2 = x2 - y2, d3 = x3 - y3;
    acc += (d0 * d0 + d1 * d1) + (d2 * d2 + d3 * d3);
    if ((acc[0] + acc[2]) + (acc[1] + acc[3]) > reject) return true;
  }
  return false;
}

// Rows given by pointers, or (rows == nullptr) consecutive from `block`.
void BatchSse(const float* q, int dim, float reject, const float* const* rows,
              const float* block, std::size_t n,
              std::vector<std::uint32_t>* maybe) {
  for (std::size_t i = 0; i < n; ++i)
    if (!SurelyFartherSse(rows ? rows[i] : block + i * dim, q, dim, reject))
      maybe->push_back(static_cast<std::uint32_t>(i));
}

#if defined(__x86_64__) && defined(__GNUC__)
#define KINESPHERE_AVX2 1
typedef float V8 __attribute__((vector_size(32)));
// a[0..8) - b[0..8).
__attribute__((target("avx2"))) inline V8 Diff8(const float* a,
                                                const float* b) {
  V8 x, y;
  __builtin_memcpy(&x, a, sizeof x);
  __builtin_memcpy(&y, b, sizeof y);
  return x - y;
}

// The sum of 8 lanes.
__attribute__((target("avx2"))) inline float LaneSum(V8 acc) {
  typedef float V4 __attribute__((vector_size(16)));
  V4 lo, hi;
  __builtin_memcpy(&lo, &acc, sizeof lo);
  __builtin_memcpy(&hi, reinterpret_cast<const char*>(&acc) + sizeof lo,
                   sizeof hi);
  const V4 h = lo + hi;
  return (h[0] + h[2]) + (h[1] + h[3]);
}
// The same with 8 lanes, for processors that have AVX2 (chosen at run
// time: the build itself targets plain x86-64).
__attribute__((target("avx2"))) inline bool SurelyFartherAvx2(const float* a,
                                                              const float* b,
                                                              int dim,
                                                              float reject) {
  V8 acc = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i + 16 <= dim; i += 16) {
    const V8 d0 = Diff8(a + i, b + i), d1 = Diff8(a + i + 8, b + i + 8);
    acc += d0 * d0 + d1 * d1;
    if (LaneSum(acc) > reject) return true;
  }
  return false;
}

__attribute__((target("avx2"))) void BatchAvx2(
    const float* q, int dim, float reject, const float* const* rows,
    const float* block, std::size_t n, std::vector<std::uint32_t>* maybe) {
  // Rows by pointer are scattered: each is fetched a few rows ahead, its
  // first two cache lines (most rows are ruled out within them).
  constexpr std::size_t kAhead = 6;
  for (std::size_t i = 0; i < n; ++i) {
    if (rows && i + kAhead < n) {
      __builtin_prefetch(rows[i + kAhead]);
      __builtin_prefetch(reinterpret_cast<const char*>(rows[i + kAhead]) + 64);
    }
    if (!SurelyFartherAvx2(rows ? rows[i] : block + i * dim, q, dim, reject))
      maybe->push_back(static_cast<std::uint32_t>(i));
  }
}

bool HasAvx2() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
}
#endif

float Reject(double limit_squared) {
  return static_cast<float>(limit_squared * (1 + 1e-4));
}

// FastSquaredDistance in 4 lanes.
float FastSquaredSse(const float* a, const float* b, int dim) {
  typedef float V4 __attribute__((vector_size(16)));
  V4 acc = {0, 0, 0, 0};
  int i = 0;
  for (; i + 4 <= dim; i += 4) {
    V4 x, y;
    __builtin_memcpy(&x, a + i, sizeof x);
    __builtin_memcpy(&y, b + i, sizeof y);
    const V4 d = x - y;
    acc += d * d;
  }
  float sum = (acc[0] + acc[2]) + (acc[1] + acc[3]);
  for (; i < dim; ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return sum;
}

#ifdef KINESPHERE_AVX2
__attribute__((target("avx2"))) float FastSquaredAvx2(const float* a,
                                                      const float* b, int dim) {
  V8 acc0 = {}, acc1 = {};
  int i = 0;
  for (; i + 16 <= dim; i += 16) {
    const V8 d0 = Diff8(a + i, b + i), d1 = Diff8(a + i + 8, b + i + 8);
    acc0 += d0 * d0;
    acc1 += d1 * d1;
  }
  if (i + 8 <= dim) {
    const V8 d = Diff8(a + i, b + i);
    acc0 += d * d;
    i += 8;
  }
  float sum = LaneSum(acc0 + acc1);
  for (; i < dim; ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return sum;
}
#endif

// Rows by pointer, or (rows == nullptr) n consecutive ones from `block`.
void NotSurelyFarther(const float* q, int dim, double limit_squared,
                      const float* const* rows, const float* block,
                      std::size_t n, std::vector<std::uint32_t>* maybe) {
  maybe->clear();
#ifdef KINESPHERE_AVX2
  if (HasAvx2())
    return BatchAvx2(q, dim, Reject(limit_squared), rows, block, n, maybe);
#endif
  BatchSse(q, dim, Reject(limit_squared), rows, block, n, maybe);
}

}  // namespace

float FastSquaredDistance(const float* a, const float* b, int dim) {
#ifdef KINESPHERE_AVX2
  if (HasAvx2()) return FastSquaredAvx2(a, b, dim);
#endif
  return FastSquaredSse(a, b, dim);
}

double RowDistance(const float* a, const float* b, int dim) {
  return MaskedDistance(a, b, static_cast<std::size_t>(dim));
}

void NearestBothWays(const std::vector<const float*>& rows,
                     const std::vector<std::int64_t>& ids,
                     const std::vector<const float*>& query, int dim,
                     std::vector<float>* fast, std::vector<NearestRow>* best,
                     std::vector<double>* back) {
  const std::size_t nr = rows.size(), nq = query.size();
  fast->resize(nr * nq);
  // A pair with a partial side has no fast sum: its exact square stands in.
  std::vector<char> whole_query(nq);
  for (std::size_t qi = 0; qi < nq; ++qi)
    whole_query[qi] = BoneMaskOf(query[qi], dim) == kAllBones;
  for (std::size_t r = 0; r < nr; ++r) {
    const bool whole_row = BoneMaskOf(rows[r], dim) == kAllBones;
    for (std::size_t qi = 0; qi < nq; ++qi) {
      float& f = (*fast)[r * nq + qi];
      if (whole_row && whole_query[qi]) {
        f = FastSquaredDistance(rows[r], query[qi], dim);
      } else {
        const double m = RowDistance(rows[r], query[qi], dim);
        f = std::isfinite(m) ? static_cast<float>(m * m)
                             : std::numeric_limits<float>::max();
      }
    }
  }
  const auto within = [](float f, float least) {
    return f <= least * (1 + kFastDistanceMargin) + 1e-30;
  };
  best->assign(nq, NearestRow());
  for (std::size_t qi = 0; qi < nq; ++qi) {
    NearestRow& b = (*best)[qi];
    b.distance = HUGE_VAL;
    float least = std::numeric_limits<float>::infinity();
    for (std::size_t r = 0; r < nr; ++r)
      least = std::min(least, (*fast)[r * nq + qi]);
    for (std::size_t r = 0; r < nr; ++r) {
      if (!within((*fast)[r * nq + qi], least)) continue;
      const double dist = RowDistance(rows[r], query[qi], dim);
      if (dist < b.distance) {
        b.distance = dist;
        b.id = ids[r];
      }
    }
  }
  back->assign(nr, HUGE_VAL);
  for (std::size_t r = 0; r < nr; ++r) {
    const float* f = fast->data() + r * nq;
    const float least = *std::min_element(f, f + nq);
    for (std::size_t qi = 0; qi < nq; ++qi)
      if (within(f[qi], least))
        (*back)[r] = std::min((*back)[r], RowDistance(rows[r], query[qi], dim));
  }
}

bool SurelyFartherThan(const float* a, const float* b, int dim,
                       double limit_squared) {
#ifdef KINESPHERE_AVX2
  if (HasAvx2()) return SurelyFartherAvx2(a, b, dim, Reject(limit_squared));
#endif
  return SurelyFartherSse(a, b, dim, Reject(limit_squared));
}

void RowsNotSurelyFarther(const float* q, int dim, double limit_squared,
                          const float* const* rows, std::size_t n,
                          std::vector<std::uint32_t>* maybe) {
  NotSurelyFarther(q, dim, limit_squared, rows, nullptr, n, maybe);
}

void BlockRowsNotSurelyFarther(const float* q, int dim, double limit_squared,
                               const float* block, std::size_t n,
                               std::vector<std::uint32_t>* maybe) {
  NotSurelyFarther(q, dim, limit_squared, nullptr, block, n, maybe);
}

}  // namespace kinesphere::internal
