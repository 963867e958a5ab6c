// Synthetic pose descriptors of the real dimension (kDescriptorDim = 153,
// the context form) for the pose benchmarks, with fixed seeds. Two
// distributions:
//  - "iso" (dataset 0): clustered isotropic Gaussian: 256 centres uniform in
//    [-0.2, 0.2]^D, sigma 0.02 per axis. Hard for trees: every cluster is
//    full-dimensional.
//  - "manifold" (dataset 1): clustered, low intrinsic dimension, closer to
//    real poses (frames of a take lie on a few-dimensional curve/surface):
//    256 centres, each point = centre + A_c z, z ~ N(0, I_8), A_c a random
//    D x 8 matrix with entries N(0, 0.03^2), plus isotropic noise sigma
//    0.002. (Real context descriptors of ../shared/mocap have about 8
//    principal components holding 90% of their variance.)
// Centres and cluster shapes depend on nothing (seed 42); the points on the
// caller's generator, so queries come from the same clusters as the data.
#ifndef KINESPHERE_BENCH_SYNTHETIC_DESCRIPTORS_H_
#define KINESPHERE_BENCH_SYNTHETIC_DESCRIPTORS_H_

#include <cstddef>
#include <random>
#include <vector>

#include "kinesphere/descriptor.h"

namespace kinesphere::bench {

constexpr int kDim = kDescriptorDim;
constexpr int kClusters = 256;
constexpr int kLatent = 8;

// n rows of kDim floats of `dataset` into out[0 .. n * kDim).
inline void GenerateDescriptors(std::mt19937& rng, int dataset, std::size_t n,
                                float* out) {
  static const struct Clusters {
    std::vector<float> centres, basis;
    Clusters()
        : centres(static_cast<std::size_t>(kClusters) * kDim),
          basis(static_cast<std::size_t>(kClusters) * kDim * kLatent) {
      std::mt19937 crng(42);
      std::uniform_real_distribution<float> centre(-0.2f, 0.2f);
      std::normal_distribution<float> shape(0, 0.03f);
      for (float& c : centres) c = centre(crng);
      for (float& b : basis) b = shape(crng);
    }
  } clusters;
  const std::vector<float>& centres = clusters.centres;
  const std::vector<float>& basis = clusters.basis;
  std::uniform_int_distribution<int> pick(0, kClusters - 1);
  std::normal_distribution<float> unit(0, 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t c = static_cast<std::size_t>(pick(rng));
    float* row = out + i * kDim;
    if (dataset == 0) {
      for (int a = 0; a < kDim; ++a)
        row[a] = centres[c * kDim + a] + 0.02f * unit(rng);
    } else {
      float z[kLatent];
      for (float& v : z) v = unit(rng);
      for (int a = 0; a < kDim; ++a) {
        float s = centres[c * kDim + a] + 0.002f * unit(rng);
        for (int l = 0; l < kLatent; ++l)
          s += basis[(c * kDim + a) * kLatent + l] * z[l];
        row[a] = s;
      }
    }
  }
}

}  // namespace kinesphere::bench

#endif  // KINESPHERE_BENCH_SYNTHETIC_DESCRIPTORS_H_
