// The squared Euclidean distance FLANN's pose indexes measure with
// (pose_index.cc, kd_forest_format.h): FLANN's own L2 functor is a scalar
// loop, and the k-d forest spends about a third of a search in it (153
// floats per row); this one sums 8 lanes with AVX2 where the processor has
// it (chosen at run time; the build targets plain x86-64), else 4. The
// order of the sum differs from FLANN's, so distances may differ from its
// in the last bit; the trees, the file format and the search are FLANN's.
#ifndef KINESPHERE_SEARCH_FAST_L2_H_
#define KINESPHERE_SEARCH_FAST_L2_H_

#include <cstddef>
#include <type_traits>

namespace kinesphere::internal {

// Sum over i < n of (a[i] - b[i])^2, in float.
float SquaredL2(const float* a, const float* b, std::size_t n);

// A FLANN distance functor (the interface of flann::L2<float>).
struct FastL2 {
  typedef bool is_kdtree_distance;
  typedef float ElementType;
  typedef float ResultType;
  template <typename It>
  static constexpr bool IsFloats() {
    return std::is_pointer_v<It> &&
           std::is_same_v<std::remove_cv_t<std::remove_pointer_t<It>>, float>;
  }
  template <typename Iterator1, typename Iterator2>
  ResultType operator()(Iterator1 a, Iterator2 b, std::size_t size,
                        ResultType /*worst_dist*/ = -1) const {
    if constexpr (IsFloats<Iterator1>() && IsFloats<Iterator2>()) {
      return SquaredL2(a, b, size);
    } else {  // FLANN's k-means centres are doubles: as flann::L2 does
      ResultType s = 0;
      for (std::size_t i = 0; i < size; ++i) {
        const ResultType d = static_cast<ResultType>(a[i] - b[i]);
        s += d * d;
      }
      return s;
    }
  }
  template <typename U, typename V>
  ResultType accum_dist(const U& a, const V& b, int) const {
    return (a - b) * (a - b);
  }
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_FAST_L2_H_
