// Per-frame features of a take for the comparison (internal): the pose
// feature of every frame, the take resampled at the comparison's fixed rate,
// its volume curve normalised, and the still parts at its ends.
//
// Pure functions of their inputs; thread-safe.
#ifndef KINESPHERE_COMPARE_FEATURES_H_
#define KINESPHERE_COMPARE_FEATURES_H_

#include <vector>

#include "kinesphere/motion.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// THE pose feature of the comparison, one vector per frame of `motion`, all
// of one length; empty for a frame whose pose cannot be measured (a
// canonical joint with no present point). It must be a single-pose feature
// (no time context), so that tempo does not leak into the alignment cost.
// Everything downstream only takes L2 distances between these vectors and
// normalises them by their spread within each take, so the feature's
// absolute scale does not matter. Today: the single-pose form of the
// version-2 pose descriptor, P(f; f) (PoseDescriptor in descriptor.h: 17
// unit bone directions in the frame's own heading, trunk bones weighted
// 0.5; 51 floats), so distances are in that descriptor's units. Fails
// (InvalidArgument) when the skeleton does not map onto the canonical body
// or no frame can be measured.
Result<std::vector<std::vector<float>>> FramePoseFeatures(const Motion& motion);

// The volume of every frame as a robust z-score of the take's own curve,
// (V - median) / IQR (the full range when the IQR is 0, else 1), NaN frames
// filled linearly (held at the ends); empty when no frame has a volume.
std::vector<double> RobustVolumeZ(const std::vector<double>& volume_l);

// The volume feature of every frame (CompareBy::kVolume, compare.h): (z,
// slope_s * dz/dt), z = RobustVolumeZ, its derivative per second taken by
// central differences after a Gaussian smoothing of smooth_s seconds.
// InvalidArgument when no frame has a volume.
Result<std::vector<std::vector<float>>> VolumeFrameFeatures(
    const std::vector<double>& volume_l, double fps, double slope_s,
    double smooth_s);

// One take at the comparison's rate: sample k is at k / rate_hz seconds.
struct FeatureTrack {
  double rate_hz = 0;
  int n = 0;                // samples
  int dim = 0;              // pose values per sample
  std::vector<float> pose;  // n * dim
  // The volume as a robust z-score of the take's own curve: (V - median) /
  // (interquartile range), so that a small and a tall performer, or a
  // compact and an expansive one, compare. All 0 when the take has no
  // volume (has_volume false).
  std::vector<float> volume;
  bool has_volume = false;
};

// `pose`: FramePoseFeatures of a take of `fps` frames per second (frames
// whose pose is unknown take their nearest known frame's); `volume_l`: its
// volume curve (NaN = no volume; filled by linear interpolation). Sample
// k takes the linear interpolation of the two frames around k / rate_hz.
// Samples: floor((frames - 1) / fps * rate_hz * (1 + 2e-6) + 0.001) + 1 (a
// rounded frame time does not lose the last sample). `pose` must have at least
// one measured frame.
FeatureTrack ResampleTake(const std::vector<std::vector<float>>& pose,
                          const std::vector<double>& volume_l, double fps,
                          double rate_hz);

// `pose` with every empty frame replaced by its nearest measured frame
// (the earlier one on a tie); unchanged when none is measured.
std::vector<std::vector<float>> FillPoseGaps(
    std::vector<std::vector<float>> pose);

// The still parts at the ends of a take: how many leading and trailing
// samples of `t` are still. Still: the pose's speed (L2 per second),
// averaged over `smooth_s` seconds, is below `fraction` of its 90th
// percentile over the take. Each end is at most `max_share` of the samples.
struct StillEnds {
  int lead = 0;
  int tail = 0;
};
StillEnds FindStillEnds(const FeatureTrack& t, double fraction,
                        double max_share, double smooth_s);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_COMPARE_FEATURES_H_
