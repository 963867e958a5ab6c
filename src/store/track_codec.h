// The compact encoding of a take's pose track (pose_track.h: its 10 fps
// rows) and of its take mean, schema/009_motion_rows.sql. Little-endian;
// pure and thread-safe.
//
// Track blob (take_motion.track):
//   byte 0: format 1; then varints step, frame count G, row count R, and
//   the regular reach r (the most common distance from a row's centre to
//   its context poses);
//   G frames as varint deltas (the first from 0);
//   G headings quantised to int16 q, angle = q * pi / 32767 (error <= 4.8e-5
//   rad), each as the zigzag varint of its step from the last (int16
//   wrap-around; the first from 0);
//   G poses of 39 bytes: per bone the direction (the pose's bone vector
//   divided by its weight, a unit or zero vector) octahedrally mapped onto
//   [-1, 1]^2, each coordinate as 9 bits q + 256 (q = round(255 x); 0 for
//   the zero vector), packed least significant bit first;
//   R rows, each one byte 0 (regular: the centre is the last row's plus
//   one, the context poses r before and after it) or 1 followed by three
//   zigzag varints: centre - previous row's centre (the first from -1),
//   centre - before, after - centre.
// A take at a rate where round(0.7 fps) is a multiple of s holds about one
// pose per row: about 42 bytes a row (int16 context rows would be 306).
// The 9-bit directions are within about 0.3 degree: rebuilt rows
// (TrackRow) are within 5e-3 of each component of the context descriptor
// D(t), and distances between rows within about 0.01
// (tests/track_codec_test.cc). Chosen to keep the catalog of
// ../shared/mocap under 10% of its BVH bytes (bench/README.md).
//
// Mean blob (take_motion.mean): empty, or a float32 scale s then
// kDescriptorDim int16 q, value = q s, s = max |m| / 32767 (error <= s / 2,
// about 1e-5).
#ifndef KINESPHERE_STORE_TRACK_CODEC_H_
#define KINESPHERE_STORE_TRACK_CODEC_H_

#include <cstddef>
#include <string>
#include <vector>

#include "kinesphere/pose_track.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// The track without its mean.
std::string PackTrack(const PoseTrack& track);
// `track` from a blob of `n` bytes (its mean untouched). A damaged blob is
// Status::Database saying what is wrong and at which byte.
Status UnpackTrack(const void* bytes, std::size_t n, PoseTrack* track);

std::string PackMean(const std::vector<float>& mean);
Status UnpackMean(const void* bytes, std::size_t n, std::vector<float>* mean);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_STORE_TRACK_CODEC_H_
