// A synthetic catalog for the benchmarks: `n / per_take` performances of
// `per_take` selected key-frames each, 22 body points, whose 153-D pose
// descriptors are the "manifold" distribution of synthetic_descriptors.h
// (seeded, so the same for the same arguments), each take its own content
// hash (its own recording). `first_take` numbers the
// paths (/synthetic/take_<t>.bvh): writing a take again with the same
// number replaces it, as re-indexing a changed file does.
#ifndef KINESPHERE_BENCH_SYNTHETIC_CATALOG_H_
#define KINESPHERE_BENCH_SYNTHETIC_CATALOG_H_

#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/pose_track.h"
#include "synthetic_descriptors.h"

namespace kinesphere::bench {

inline Status WriteSyntheticTakes(Catalog& c, int takes, int per_take,
                                  unsigned seed, int first_take = 0) {
  std::mt19937 rng(seed);
  std::vector<float> descriptors(static_cast<std::size_t>(per_take) * kDim);
  for (int t = first_take; t < first_take + takes; ++t) {
    IndexedTake take;
    PerformanceRecord& p = take.performance;
    p.path = "/synthetic/take_" + std::to_string(t) + ".bvh";
    // Each take its own recording (as distinct files are): one content
    // hash shared by all would make every take a copy of every other, and
    // pose/similar would fold them all into one result.
    char hash[17];
    std::snprintf(hash, sizeof hash, "%08x%08x", seed,
                  static_cast<unsigned>(t));
    p.content_hash = hash;
    p.format = "bvh";
    p.frames = per_take * 2;
    p.fps = 60;
    p.points = 22;
    p.unit = "cm";
    p.unit_source = p.up_source = "default";
    p.up = "y";
    p.hull = "prism";
    p.selection = "bench";
    p.descriptor_version = kDescriptorVersion;
    take.skeleton.resize(22);
    for (int i = 0; i < 22; ++i)
      take.skeleton[i].name = "p" + std::to_string(i);
    take.curve.volume_l.assign(p.frames, 100);
    take.curve.area_m2.assign(p.frames, 0.1);
    take.curve.height_m.assign(p.frames, 1.0);
    take.keyframes.resize(per_take);
    for (int i = 0; i < per_take; ++i) {
      KeyframeRecord& k = take.keyframes[i];
      k.frame = 2 * i + 1;
      k.time_s = k.frame / p.fps;
      k.kind = i % 2 ? ExtremumKind::kMin : ExtremumKind::kMax;
      k.points.assign(66, 0.5f);
    }
    GenerateDescriptors(rng, /*manifold*/ 1, per_take, descriptors.data());
    for (int i = 0; i < per_take; ++i)
      take.keyframes[i].descriptor.assign(
          descriptors.begin() + static_cast<std::ptrdiff_t>(i) * kDim,
          descriptors.begin() + static_cast<std::ptrdiff_t>(i + 1) * kDim);
    // The take mean that centred searches subtract (the mean of its 10 fps
    // rows for a real take; of its key-frames here).
    take.track.step = 6;
    if (kDim == kDescriptorDim)
      take.track.mean = RowsMean(descriptors.data(), per_take);
    Result<std::int64_t> put = c.Put(take);
    if (!put.ok()) return put.status();
  }
  return Status::Ok();
}

}  // namespace kinesphere::bench

#endif  // KINESPHERE_BENCH_SYNTHETIC_CATALOG_H_
