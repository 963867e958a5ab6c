#include "search/fast_l2.h"

namespace kinesphere::internal {
namespace {

typedef float V4 __attribute__((vector_size(16)));

float SquaredL2Sse(const float* a, const float* b, std::size_t n) {
  V4 acc0 = {0, 0, 0, 0}, acc1 = {0, 0, 0, 0};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    V4 x0, x1, y0, y1;
    __builtin_memcpy(&x0, a + i, sizeof x0);
    __builtin_memcpy(&x1, a + i + 4, sizeof x1);
    __builtin_memcpy(&y0, b + i, sizeof y0);
    __builtin_memcpy(&y1, b + i + 4, sizeof y1);
    const V4 d0 = x0 - y0, d1 = x1 - y1;
    acc0 += d0 * d0;
    acc1 += d1 * d1;
  }
  const V4 acc = acc0 + acc1;
  float s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
  for (; i < n; ++i) {
    const float d = a[i] - b[i];
    s += d * d;
  }
  return s;
}

#if defined(__x86_64__) && defined(__GNUC__)
#define KINESPHERE_AVX2 1
__attribute__((target("avx2"))) float SquaredL2Avx2(const float* a,
                                                    const float* b,
                                                    std::size_t n) {
  typedef float V8 __attribute__((vector_size(32)));
  V8 acc0 = {0, 0, 0, 0, 0, 0, 0, 0}, acc1 = acc0;
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    V8 x0, x1, y0, y1;
    __builtin_memcpy(&x0, a + i, sizeof x0);
    __builtin_memcpy(&x1, a + i + 8, sizeof x1);
    __builtin_memcpy(&y0, b + i, sizeof y0);
    __builtin_memcpy(&y1, b + i + 8, sizeof y1);
    const V8 d0 = x0 - y0, d1 = x1 - y1;
    acc0 += d0 * d0;
    acc1 += d1 * d1;
  }
  for (; i + 8 <= n; i += 8) {
    V8 x, y;
    __builtin_memcpy(&x, a + i, sizeof x);
    __builtin_memcpy(&y, b + i, sizeof y);
    const V8 d = x - y;
    acc0 += d * d;
  }
  const V8 acc = acc0 + acc1;
  V4 lo, hi;
  __builtin_memcpy(&lo, &acc, sizeof lo);
  __builtin_memcpy(&hi, reinterpret_cast<const char*>(&acc) + sizeof lo,
                   sizeof hi);
  const V4 h = lo + hi;
  float s = (h[0] + h[2]) + (h[1] + h[3]);
  for (; i < n; ++i) {
    const float d = a[i] - b[i];
    s += d * d;
  }
  return s;
}

using Fn = float (*)(const float*, const float*, std::size_t);
Fn Choose() {
  return __builtin_cpu_supports("avx2") ? SquaredL2Avx2 : SquaredL2Sse;
}
#endif

}  // namespace

float SquaredL2(const float* a, const float* b, std::size_t n) {
#ifdef KINESPHERE_AVX2
  static const Fn fn = Choose();
  return fn(a, b, n);
#else
  return SquaredL2Sse(a, b, n);
#endif
}

}  // namespace kinesphere::internal
