// When a take's body moves, and how much of that movement its key-frames
// cover.
//
// "Moving" (MovingFrames): the mean speed of the body points, in metres per
// second, reaches `speed_threshold_m_s`. A point's speed at frame f is its
// displacement from frame f - h to f + h over that time, h = max(1,
// round(speed_step_s * fps)) frames (one-sided at the take's ends), in
// metres (the take's unit); points missing at either frame, or at a frame
// marked excluded (a glitch), are left out of the mean. The mean is smoothed
// with a Gaussian of `smoothing_s` (SmoothCurve, selection.h) so that a
// moment of stillness inside a gesture (the turn of a wave) stays moving.
// A frame where no point has a speed is not moving.
//
// Coverage (KeyframeCoverage): the share of the moving frames that lie
// within `coverage_radius_s` of a selected key-frame.
//
// Frames are 0-based. Pure functions of their inputs; thread-safe.
#ifndef KINESPHERE_MOVEMENT_H_
#define KINESPHERE_MOVEMENT_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "kinesphere/motion.h"

namespace kinesphere {

struct MovementOptions {
  // Half the span, in seconds, over which a point's speed is measured.
  double speed_step_s = 0.05;
  // Standard deviation, in seconds, of the smoothing of the mean speed.
  double smoothing_s = 0.15;
  // A frame is moving when the smoothed mean point speed reaches this.
  double speed_threshold_m_s = 0.1;
  // A moving frame is covered when a selected key-frame lies within this.
  double coverage_radius_s = 0.75;
};

// The smoothed mean speed of the body points at every frame, m/s (NaN
// where no point has a speed). `excluded`, when not empty, has one flag per
// frame: 1 = the frame is not used (its points are taken as missing).
std::vector<double> MeanPointSpeed(const Motion& motion,
                                   const MovementOptions& opt = {},
                                   const std::vector<std::uint8_t>& excluded = {});

// One flag per frame: 1 = moving (see the top of this file).
std::vector<std::uint8_t> MovingFrames(const Motion& motion,
                                       const MovementOptions& opt = {},
                                       const std::vector<std::uint8_t>& excluded = {});

struct Coverage {
  double moving_s = 0;   // moving frames / fps
  double covered_s = 0;  // of those, within the radius of a key-frame
  // covered_s / moving_s; nullopt when nothing moves.
  std::optional<double> share;
};

// The coverage of `keyframes` (0-based frames, any order) over `moving`
// (one flag per frame) at `fps` > 0.
Coverage KeyframeCoverage(const std::vector<std::uint8_t>& moving, double fps,
                          const std::vector<int>& keyframes,
                          double radius_s = MovementOptions().coverage_radius_s);

}  // namespace kinesphere

#endif  // KINESPHERE_MOVEMENT_H_
