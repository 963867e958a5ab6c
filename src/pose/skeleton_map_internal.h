// What the marker map (marker_map.cc) shares with the built-in rules
// (skeleton_map.cc). Internal.
#ifndef KINESPHERE_POSE_SKELETON_MAP_INTERNAL_H_
#define KINESPHERE_POSE_SKELETON_MAP_INTERNAL_H_

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/descriptor.h"

namespace kinesphere::internal {

// A joint as (point, weight) pairs; the weights sum to 1.
using JointWeights = std::vector<std::pair<int, double>>;

// The lookup keys of a marker label (upper case, no "Subject:" prefix or
// "#2" suffix, side suffixes also as prefixes).
std::vector<std::string> MarkerLabelKeys(const std::string& label);

// Derives what a marker set lacks (neck, chest, an estimated head) and
// writes the joints into `map` as multiplicities; returns the names of the
// joints still missing.
std::vector<std::string> FinishMarkerMap(
    std::array<JointWeights, kCanonicalJointCount>* joints, SkeletonMap* map);

// Whether a map missing some joints still describes a body (MapSkeleton).
bool UsablePartialMap(const SkeletonMap& map);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_POSE_SKELETON_MAP_INTERNAL_H_
