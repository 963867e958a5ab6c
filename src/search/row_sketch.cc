#include "search/row_sketch.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define KINESPHERE_SKETCH_X86 1
#endif

namespace kinesphere::internal {

void RowSketch::Make(const float* values, std::size_t n, int dim) {
  dims_ = 0;
  rows_ = 0;
  low_.assign(kDims, 0.0f);
  step_.assign(kDims, 0.0f);
  slack_.assign(kDims, 0.0f);
  storage_.clear();
  codes_ = nullptr;
  const int used = std::min(kDims, dim);
  if (n == 0 || used <= 0) return;
  std::vector<float> high(kDims, 0.0f);
  for (int j = 0; j < used; ++j) low_[j] = high[j] = values[j];
  for (std::size_t r = 0; r < n; ++r) {
    const float* v = values + r * dim;
    for (int j = 0; j < used; ++j) {
      if (!std::isfinite(v[j])) {
        low_.assign(kDims, 0.0f);
        return;
      }
      low_[j] = std::min(low_[j], v[j]);
      high[j] = std::max(high[j], v[j]);
    }
  }
  for (int j = 0; j < used; ++j) {
    const float s = (high[j] - low_[j]) / 255.0f;
    step_[j] = s > 0 && std::isfinite(s) ? s : 0.0f;
  }
  storage_.assign(n * kDims + 63, 0);
  std::uint8_t* codes = storage_.data();
  codes += (64 - reinterpret_cast<std::uintptr_t>(codes) % 64) % 64;
  std::vector<double> error(kDims, 0.0);
  for (std::size_t r = 0; r < n; ++r) {
    const float* v = values + r * dim;
    std::uint8_t* c = codes + r * kDims;
    for (int j = 0; j < used; ++j) {
      double code =
          step_[j] > 0 ? std::round((double{v[j]} - low_[j]) / step_[j]) : 0.0;
      code = std::clamp(code, 0.0, 255.0);
      c[j] = static_cast<std::uint8_t>(code);
      const double back = code * step_[j] + low_[j];
      error[j] = std::max(error[j], std::abs(double{v[j]} - back));
    }
  }
  // The measured error, plus what the float reconstruction may differ by
  // from `back` (two roundings of 2^-24, of |code * step| and of the sum,
  // so 2^-21 of the range's size is ample), rounded up.
  for (int j = 0; j < used; ++j) {
    const double size = std::abs(double{low_[j]}) + std::abs(double{high[j]});
    slack_[j] =
        static_cast<float>((error[j] + size * 0x1p-21) * (1 + 1e-6) + 1e-30);
  }
  codes_ = codes;
  rows_ = n;
  dims_ = used;
}

RowSketch::Query RowSketch::Prepare(const float* q) const {
  Query out;
  std::fill(std::begin(out.v), std::end(out.v), 0.0f);
  std::copy(q, q + dims_, out.v);
  return out;
}

namespace {

// Portable: 4 lanes of GCC's vector extension (its byte widening is
// scalarised, hence the x86 versions below).
inline float BoundGeneric(const std::uint8_t* c, const float* q,
                          const float* low, const float* step,
                          const float* slack) {
  typedef float V4 __attribute__((vector_size(16)));
  V4 acc = {0, 0, 0, 0};
  for (int j = 0; j < RowSketch::kDims; j += 4) {
    V4 lo, st, sl, x;
    std::memcpy(&lo, low + j, sizeof lo);
    std::memcpy(&st, step + j, sizeof st);
    std::memcpy(&sl, slack + j, sizeof sl);
    std::memcpy(&x, q + j, sizeof x);
    const V4 code = {float(c[j]), float(c[j + 1]), float(c[j + 2]),
                     float(c[j + 3])};
    V4 d = x - (code * st + lo);
    d = d < 0 ? -d : d;
    d -= sl;
    d = d > 0 ? d : V4{0, 0, 0, 0};
    acc += d * d;
  }
  return (acc[0] + acc[2]) + (acc[1] + acc[3]);
}

#ifdef KINESPHERE_SKETCH_X86
// SSE2 (every x86-64).
inline float BoundSse2(const std::uint8_t* c, const float* q, const float* low,
                       const float* step, const float* slack) {
  const __m128 sign = _mm_set1_ps(-0.0f);
  const __m128i zero = _mm_setzero_si128();
  __m128 acc = _mm_setzero_ps();
  for (int j = 0; j < RowSketch::kDims; j += 16) {
    const __m128i b = _mm_load_si128(reinterpret_cast<const __m128i*>(c + j));
    const __m128i lo16 = _mm_unpacklo_epi8(b, zero);
    const __m128i hi16 = _mm_unpackhi_epi8(b, zero);
    const __m128i w[4] = {
        _mm_unpacklo_epi16(lo16, zero), _mm_unpackhi_epi16(lo16, zero),
        _mm_unpacklo_epi16(hi16, zero), _mm_unpackhi_epi16(hi16, zero)};
    for (int g = 0; g < 4; ++g) {
      const int at = j + 4 * g;
      const __m128 back =
          _mm_add_ps(_mm_mul_ps(_mm_cvtepi32_ps(w[g]), _mm_loadu_ps(step + at)),
                     _mm_loadu_ps(low + at));
      __m128 d = _mm_andnot_ps(sign, _mm_sub_ps(_mm_loadu_ps(q + at), back));
      d = _mm_max_ps(_mm_sub_ps(d, _mm_loadu_ps(slack + at)), _mm_setzero_ps());
      acc = _mm_add_ps(acc, _mm_mul_ps(d, d));
    }
  }
  const __m128 h = _mm_add_ps(acc, _mm_movehl_ps(acc, acc));
  return _mm_cvtss_f32(_mm_add_ss(h, _mm_shuffle_ps(h, h, 1)));
}

// The squared terms of dimensions [j, j + 8) of the bound, added to acc.
__attribute__((target("avx2"))) inline __m256 TermsAvx2(
    __m256 acc, const std::uint8_t* c, const float* q, const float* low,
    const float* step, const float* slack, int j) {
  const __m256 sign = _mm256_set1_ps(-0.0f);
  const __m128i u = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(c + j));
  const __m256 code = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(u));
  const __m256 back = _mm256_add_ps(
      _mm256_mul_ps(code, _mm256_loadu_ps(step + j)), _mm256_loadu_ps(low + j));
  __m256 d =
      _mm256_andnot_ps(sign, _mm256_sub_ps(_mm256_loadu_ps(q + j), back));
  d = _mm256_max_ps(_mm256_sub_ps(d, _mm256_loadu_ps(slack + j)),
                    _mm256_setzero_ps());
  return _mm256_add_ps(acc, _mm256_mul_ps(d, d));
}

__attribute__((target("avx2"))) inline float SumAvx2(__m256 acc) {
  const __m128 h =
      _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps(acc, 1));
  const __m128 h2 = _mm_add_ps(h, _mm_movehl_ps(h, h));
  return _mm_cvtss_f32(_mm_add_ss(h2, _mm_shuffle_ps(h2, h2, 1)));
}

__attribute__((target("avx2"))) inline float BoundAvx2(const std::uint8_t* c,
                                                       const float* q,
                                                       const float* low,
                                                       const float* step,
                                                       const float* slack) {
  __m256 acc = _mm256_setzero_ps();
  for (int j = 0; j < RowSketch::kDims; j += 8)
    acc = TermsAvx2(acc, c, q, low, step, slack, j);
  return SumAvx2(acc);
}

// Whether BoundAvx2 > reject, looking at the first half first: its terms
// alone rule most far rows out (all terms are >= 0).
__attribute__((target("avx2"))) inline bool AboveAvx2(
    const std::uint8_t* c, const float* q, const float* low, const float* step,
    const float* slack, float reject) {
  __m256 acc = _mm256_setzero_ps();
  for (int j = 0; j < RowSketch::kDims / 2; j += 8)
    acc = TermsAvx2(acc, c, q, low, step, slack, j);
  if (SumAvx2(acc) > reject) return true;
  for (int j = RowSketch::kDims / 2; j < RowSketch::kDims; j += 8)
    acc = TermsAvx2(acc, c, q, low, step, slack, j);
  return SumAvx2(acc) > reject;
}

__attribute__((target("avx2"))) void BatchAvx2(
    const RowSketch& s, const float* q, float reject,
    const std::uint32_t* which, std::size_t n,
    std::vector<std::uint32_t>* maybe) {
  constexpr std::size_t kAhead = 8;
  for (std::size_t i = 0; i < n; ++i) {
    if (i + kAhead < n) __builtin_prefetch(s.row(which[i + kAhead]));
    if (!AboveAvx2(s.row(which[i]), q, s.low().data(), s.step().data(),
                   s.slack().data(), reject))
      maybe->push_back(static_cast<std::uint32_t>(i));
  }
}

bool HasAvx2() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
}
#endif

inline float Bound(const RowSketch& s, const float* q, std::size_t r) {
#ifdef KINESPHERE_SKETCH_X86
  if (HasAvx2())
    return BoundAvx2(s.row(r), q, s.low().data(), s.step().data(),
                     s.slack().data());
  return BoundSse2(s.row(r), q, s.low().data(), s.step().data(),
                   s.slack().data());
#else
  return BoundGeneric(s.row(r), q, s.low().data(), s.step().data(),
                      s.slack().data());
#endif
}

}  // namespace

float RowSketch::LowerBound(const Query& q, std::size_t r,
                            Kernel kernel) const {
  const float *lo = low_.data(), *st = step_.data(), *sl = slack_.data();
  switch (kernel) {
    case Kernel::kBest:
      return Bound(*this, q.v, r);
#ifdef KINESPHERE_SKETCH_X86
    case Kernel::kAvx2:
      if (HasAvx2()) return BoundAvx2(row(r), q.v, lo, st, sl);
      break;
    case Kernel::kSse2:
      return BoundSse2(row(r), q.v, lo, st, sl);
#else
    case Kernel::kAvx2:
    case Kernel::kSse2:
      break;
#endif
    case Kernel::kPortable:
      return BoundGeneric(row(r), q.v, lo, st, sl);
  }
  throw std::logic_error("RowSketch: a kernel this processor cannot run");
}

bool RowSketch::CanRun(Kernel kernel) {
#ifdef KINESPHERE_SKETCH_X86
  return kernel != Kernel::kAvx2 || HasAvx2();
#else
  return kernel == Kernel::kBest || kernel == Kernel::kPortable;
#endif
}

void RowSketch::NotSurelyFarther(const Query& q, double limit_squared,
                                 const std::uint32_t* which, std::size_t n,
                                 std::vector<std::uint32_t>* maybe) const {
  maybe->clear();
  if (dims_ == 0) {
    for (std::size_t i = 0; i < n; ++i)
      maybe->push_back(static_cast<std::uint32_t>(i));
    return;
  }
  const float reject = static_cast<float>(limit_squared * (1 + kMargin));
#ifdef KINESPHERE_SKETCH_X86
  if (HasAvx2()) return BatchAvx2(*this, q.v, reject, which, n, maybe);
#endif
  constexpr std::size_t kAhead = 8;
  for (std::size_t i = 0; i < n; ++i) {
    if (i + kAhead < n) __builtin_prefetch(row(which[i + kAhead]));
    if (!(Bound(*this, q.v, which[i]) > reject))
      maybe->push_back(static_cast<std::uint32_t>(i));
  }
}

}  // namespace kinesphere::internal
