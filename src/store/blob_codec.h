// The compact blob encodings of the catalog (schema/005_compact_storage.sql).
// All little-endian; every function is pure and thread-safe.
//
//  - Volume curve, one blob per take (curves.curve): per frame, float32
//    volume_l, area_m2, height_m (12 bytes a frame); NaN where the frame has
//    no volume. Exact to float32 (relative 6e-8).
//  - Body points of a key-frame (keyframes.points): empty when not stored
//    (an unselected raw extremum: its points are read from the take's file
//    on demand, see ingest.h FillKeyframePoints); otherwise, per axis, a
//    float32 centre c (the middle of the points' range), then per axis a
//    float32 step s, then int16 q per coordinate (3 per point, in skeleton
//    order): value = c + q * s; q = -32768 is NaN (a missing point).
//    s = (half the range) / 32767, so the error is at most 1/65534 of half
//    the points' range along that axis (14 um across a body 1.8 m tall).
//  - Pose descriptor (keyframes.descriptor): float32 scale s, then int16 q
//    per component, value = q * s; q = -32768 is NaN. s = max |v| / 32767:
//    the error is at most max |v| / 65534 (9e-6 for the version-2
//    descriptor, whose components are at most 1/sqrt(3)).
#ifndef KINESPHERE_STORE_BLOB_CODEC_H_
#define KINESPHERE_STORE_BLOB_CODEC_H_

#include <cstddef>
#include <string>
#include <vector>

#include "kinesphere/status.h"
#include "kinesphere/volume.h"

struct sqlite3;

namespace kinesphere::internal {

std::string PackCurve(const VolumeCurve& c);
// `c`'s three vectors get bytes / 12 entries (frames_with_gaps untouched).
Status UnpackCurve(const void* bytes, std::size_t n, VolumeCurve* c);

// Empty `points` gives an empty blob.
std::string PackPoints(const std::vector<float>& points);
// An empty blob gives no points.
Status UnpackPoints(const void* bytes, std::size_t n, std::vector<float>* out);

// Empty gives an empty blob.
std::string PackDescriptor(const float* v, std::size_t dim);
// The number of components of a packed descriptor of `n` bytes, or -1 if
// `n` is not a descriptor's size.
int PackedDescriptorDim(std::size_t n);
// Writes PackedDescriptorDim(n) floats to `out`.
void UnpackDescriptor(const void* bytes, std::size_t n, float* out);

// The SQL functions schema/005_compact_storage.sql converts older rows
// with, registered on `db` (Catalog::Open does so on every writable
// connection): kinesphere_pack_points(float32 blob),
// kinesphere_pack_descriptor(float32 blob or NULL) and the aggregate
// kinesphere_pack_curve(frame, volume_l, area_m2, height_m) (NULL -> NaN).
Status RegisterCodecFunctions(sqlite3* db);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_STORE_BLOB_CODEC_H_
