// The motion API's answer (/api/performances/ID/motion): a take's body,
// frame by frame, compact enough for a browser to play, and the cache of
// such answers.
//
// Layout (version 2; every number little-endian; sections in this order,
// each starting at a multiple of its element size):
//
//   header, 64 bytes:
//     0  char[4]  "KSMO"
//     4  uint32   version (2)
//     8  uint32   N, the samples (frames sent)
//    12  uint32   P, the points per sample
//    16  uint32   B, the bones
//    20  uint32   V, the floor hull vertices of all samples together
//    24  float32  the samples' rate (Hz)
//    28  float32  the take's own rate (fps)
//    32  16 bytes zero (version 1's one grid for all samples)
//    48  uint32   flags: bit 0 set when the points are the canonical body
//                 (CanonicalJoint order, descriptor.h), clear when they are
//                 the file's own points (a body that does not map, or
//                 ?points=file)
//    52  12 bytes zero
//   bones:    B x (uint16 parent, uint16 child), indices into the points
//   volume:   N x float32, V(t) of the catalog's curve (litres; NaN none)
//   frame:    N x uint32, the take's frame (0-based) of each sample
//   grid:     N x 4 float32 (origin x, y, z, step), metres: each sample's
//             own, so that a coordinate q of sample k is origin + step * q
//             (the grid covers the sample's points: a take is encoded as it
//             is read, never held whole)
//   points:   N x P x 3 int16 (x, y, z): metres, y up, the file's own
//             horizontal axes (ToYUp); -32768 in x: the point is missing
//   height:   N x 2 int16, the y of the lowest and the highest body point
//             (H_b is their difference); -32768: no points
//   hull:     V x 2 int16 (x, z): the floor hull's vertices (S_c, of every
//             body point present, as the volume curve takes them),
//             counter-clockwise, sample after sample
//   hull_n:   N x uint8, each sample's count of hull vertices
//
// Pure functions, and a cache safe to share between threads.
#ifndef KINESPHERE_SERVE_MOTION_DATA_H_
#define KINESPHERE_SERVE_MOTION_DATA_H_

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/motion.h"
#include "kinesphere/status.h"
#include "kinesphere/take.h"
#include "util/thread_annotations.h"

namespace kinesphere::internal {

inline constexpr std::size_t kMotionHeaderBytes = 64;
inline constexpr std::uint32_t kMotionVersion = 2;

struct MotionRequest {
  double fps = 0;            // the samples' rate; 0 or above the take's: its
  bool file_points = false;  // the file's own points, not the canonical body
  // A window of the take (seconds; the pose results' 0.7 s either side of
  // a key-frame): the frames from ceil(from_s * fps) to floor(to_s * fps),
  // clipped to the take. to_s < 0: to the end.
  double from_s = 0, to_s = -1;
};

// The samples' rate and count `request` gives for a take of `frames` at
// `fps`: sample k is the take's frame first + round(k * fps / rate).
struct MotionSampling {
  double rate = 0;
  int samples = 0;
  int first = 0;  // the window's first frame
};
MotionSampling SamplingOf(int frames, double fps, const MotionRequest& request);

// The bytes of the answer, at least (without the hull vertices), for
// `samples` of `points` points: to refuse a request before reading a file.
std::size_t MotionBytesAtLeast(int samples, int points, int bones);

// Encodes `motion` as above; `volume_l` is the catalog's curve (one value
// per frame of `motion`, or empty). InvalidArgument when the answer would
// pass `max_bytes` (saying how large it would be).
Result<std::string> EncodeMotion(const Motion& motion,
                                 const std::vector<double>& volume_l,
                                 const MotionRequest& request,
                                 std::size_t max_bytes);

// The same answer for a BVH take read from its text `text` as it is
// parsed (formats/readers.h, StreamBvh): no positions are held, so the
// memory is the answer's and one frame's. `frames` is the take's count as
// indexed, `unit` and `up` its own as indexed (the catalog's). Errors:
// EncodeMotion's; the file's (Corrupt, ...); InvalidArgument when it reads
// as another number of frames; Unsupported when a root still in the first
// frame moves later (read the take whole then: EncodeMotion).
Result<std::string> EncodeBvhMotion(const std::string& path,
                                    std::string_view text, int frames,
                                    Unit unit, UpAxis up,
                                    const std::vector<double>& volume_l,
                                    const MotionRequest& request,
                                    std::size_t max_bytes);

// The answer for performance `p` from its files as read again
// (RereadTakeFiles): a BVH take as it is parsed (EncodeBvhMotion), others
// (and a BVH take whose reference root moves) read whole first. Errors:
// InvalidArgument only for an answer past `max_bytes`; the file's reading
// (Corrupt, ...), and Corrupt when it reads as another number of frames
// than `p` was indexed with.
Result<std::string> EncodeTakeMotion(const PerformanceRecord& p,
                                     const TakeFiles& files,
                                     const std::vector<double>& volume_l,
                                     const MotionRequest& request,
                                     std::size_t max_bytes);

// Encoded answers by key (the take's path, content hash and the request),
// the least recently used dropped beyond `budget_bytes` in all.
class MotionCache {
 public:
  explicit MotionCache(std::size_t budget_bytes) : budget_(budget_bytes) {}
  std::shared_ptr<const std::string> Get(const std::string& key);
  void Put(const std::string& key, std::shared_ptr<const std::string> bytes);
  std::size_t bytes() const;

 private:
  using Entry = std::pair<std::string, std::shared_ptr<const std::string>>;
  mutable std::mutex mu_;
  const std::size_t budget_;
  std::size_t bytes_ GUARDED_BY(mu_) = 0;
  std::list<Entry> lru_ GUARDED_BY(mu_);  // most recent first
  std::unordered_map<std::string, std::list<Entry>::iterator> index_
      GUARDED_BY(mu_);
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_MOTION_DATA_H_
