// The --pose-json format: one pose as named joint positions.
//
//   {"unit": "cm", "up": "y", "joints": {"Hips": [x, y, z], ...}}
//
// "unit" (mm, cm, m, in, cmu) is required; "up" (y, z, x) defaults to y;
// joint names are any that MapSkeleton maps. Keys may not repeat in one
// object, and no coordinate may exceed kMaxPoseJsonCoordinate in magnitude.
#ifndef KINESPHERE_SEARCH_POSE_JSON_H_
#define KINESPHERE_SEARCH_POSE_JSON_H_

#include <string>

#include "kinesphere/motion.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// The largest coordinate a pose file may give, in its unit (a kilometre in
// millimetres is 1e6): anything larger is a typo or an attack, and would
// overflow the geometry.
inline constexpr double kMaxPoseJsonCoordinate = 1e7;

// `text` as a take of one frame (fps 1; point names in the file's order).
// Errors (InvalidArgument) start with `path` and say what is wrong.
Result<Motion> ParsePoseJson(const std::string& text, const std::string& path);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_POSE_JSON_H_
