// When a take's body moves, and how much of that movement its key-frames
// cover.
//
// "Moving" (MovingFrames): the body's speed (BodySpeed) reaches
// `speed_threshold_m_s` (0.2 m/s). The body's speed at frame f is a high
// quantile (`point_quantile`, 0.9) of the speeds of its points present,
// not their mean: a hand waving while the rest of the body stands is
// movement, and a mean over 25-40 points would not see it, while a quantile
// below the maximum is not moved by one noisy marker. A point's speed at
// frame f is its displacement from frame f - h to f + h over that time,
// h = max(1, round(speed_step_s * fps)) frames (one-sided at the take's
// ends), in metres per second (the take's unit, MetresPer); a point missing
// at either frame, or either frame marked excluded (a glitch), gives no
// speed. The body's speed is smoothed with a Gaussian of `smoothing_s`
// (SmoothCurve, selection.h), so that the turn of a wave, where the hand
// stops for an instant, stays moving. A frame where no point has a speed is
// not moving. The threshold is far above the sway of a standing body and
// of marker noise (Bandai takes standing still: under 0.05 m/s) and below
// any deliberate gesture (a slow bow's head: about 0.3 m/s).
//
// Coverage (KeyframeCoverage): the share of the moving frames that lie
// within `coverage_radius_s` (0.75 s) of a selected key-frame.
//
// Frames are 0-based. Pure functions of their inputs; thread-safe.
#ifndef KINESPHERE_MOVEMENT_H_
#define KINESPHERE_MOVEMENT_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "kinesphere/motion.h"

namespace kinesphere {

// One flag per frame (0 or 1), as MovingFrames returns and the glitch
// exclusion is given.
using FrameFlags = std::vector<std::uint8_t>;

struct MovementOptions {
  // Half the span, in seconds, over which a point's speed is measured.
  double speed_step_s = 0.05;
  // Which quantile of the point speeds of a frame is the body's speed
  // (0 = the slowest point, 1 = the fastest).
  double point_quantile = 0.9;
  // Standard deviation, in seconds, of the smoothing of the body's speed.
  double smoothing_s = 0.15;
  // A frame is moving when the smoothed body speed reaches this (m/s).
  double speed_threshold_m_s = 0.2;
  // A moving frame is covered when a selected key-frame lies within this
  // many seconds of it.
  double coverage_radius_s = 0.75;
};

// The smoothed body speed at every frame, m/s (NaN where no point has a
// speed). `excluded`, when not empty, has one flag per frame: 1 = the frame
// is not used (as if every point were missing there).
std::vector<double> BodySpeed(const Motion& motion,
                              const MovementOptions& opt = {},
                              const FrameFlags& excluded = {});

// One flag per frame: 1 = moving (see the top of this file).
FrameFlags MovingFrames(const Motion& motion, const MovementOptions& opt = {},
                        const FrameFlags& excluded = {});

struct Coverage {
  double moving_s = 0;   // moving frames / fps
  double covered_s = 0;  // of those, within the radius of a key-frame
  // covered_s / moving_s; nullopt when nothing moves.
  std::optional<double> share;
};

// The coverage of `keyframes` (0-based frames, any order) over `moving`
// (one flag per frame) at `fps` > 0, with a radius of `radius_s` seconds.
Coverage KeyframeCoverage(
    const FrameFlags& moving, double fps, const std::vector<int>& keyframes,
    double radius_s = MovementOptions().coverage_radius_s);

}  // namespace kinesphere

#endif  // KINESPHERE_MOVEMENT_H_
