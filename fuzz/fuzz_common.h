// Shared by the reader fuzz targets: reads one input as a motion file and,
// when it reads, indexes it as the indexer would (volume curve, key-frame
// selection, descriptors), so that values a reader lets through are
// exercised downstream too.
#ifndef KINESPHERE_FUZZ_FUZZ_COMMON_H_
#define KINESPHERE_FUZZ_FUZZ_COMMON_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "kinesphere/ingest.h"
#include "kinesphere/read.h"

namespace kinesphere::fuzz {

// Takes small enough for BuildTake to stay fast under the sanitizers
// (points x frames, a frame counted at least once): a 1 kB C3D file may
// declare 60,000 points, which BuildTake maps in 0.1 s in a release build
// but not within libFuzzer's timeout here.
constexpr std::size_t kMaxBuiltValues = 20000;

inline void ReadAndBuild(const std::string& path, std::string_view bytes,
                         const std::vector<CompanionFile>& companions = {}) {
  Result<Motion> m = ReadMotionFromBuffers(path, bytes, companions, {});
  if (!m.ok()) return;
  const std::size_t frames =
      m->frame_count > 0 ? static_cast<std::size_t>(m->frame_count) : 1;
  if (m->point_count() * frames > kMaxBuiltValues) return;
  IndexedTake t = BuildTake(*m, TakeOptions{});
  (void)t;
}

}  // namespace kinesphere::fuzz

#endif  // KINESPHERE_FUZZ_FUZZ_COMMON_H_
