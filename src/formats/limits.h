// What a reader may make of a file (internal): the memory budget of a take
// and the plausible frame rates, with the messages for either.
#ifndef KINESPHERE_FORMATS_LIMITS_H_
#define KINESPHERE_FORMATS_LIMITS_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "kinesphere/read.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

struct ReadLimits {
  // The bytes one take may occupy (TakeBytesPerFrame x frames); 0 means
  // TakeMemoryLimit of the bytes the reader is given.
  std::uint64_t max_take_bytes = 0;
  std::uint64_t For(std::size_t file_bytes) const {
    return max_take_bytes ? max_take_bytes : TakeMemoryLimit(file_bytes);
  }
};

// What one frame of a take with `points` body points costs in memory, in
// bytes: the positions (3 doubles) and a presence flag per point, the
// per-frame values of the volume curve, smoothing and extrema (64), and
// `extra` bytes a reader keeps besides (per frame).
inline double TakeBytesPerFrame(std::size_t points, double extra = 0) {
  return static_cast<double>(points) * 25.0 + 64.0 + extra;
}

// How many frames of that cost fit in `limit` bytes.
inline std::size_t MaxTakeFrames(std::size_t points, std::uint64_t limit,
                                 double extra = 0) {
  return static_cast<std::size_t>(static_cast<double>(limit) /
                                  TakeBytesPerFrame(points, extra));
}

// "<where>: too large for memory: <points> points x more than <frames>
// frames need more than the <limit> this <file_bytes>-byte file may use
// (...)". `where` names the path and the position.
Status TakeTooLarge(const std::string& where, std::size_t points,
                    std::size_t frames, std::uint64_t limit,
                    std::size_t file_bytes);

// OK when kMinFps <= fps <= kMaxFps; else Corrupt "<where>: <what> gives
// <fps> frames per second, outside the plausible 0.1 to 100000".
Status CheckFrameRate(const std::string& where, double fps,
                      const std::string& what);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_FORMATS_LIMITS_H_
