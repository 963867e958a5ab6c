// Key-frame selection: which of a take's raw volume extrema (FindExtrema in
// keyframes.h) are characteristic frames.
//
// The raw extrema of a real volume curve are far too many (5 to 20 per
// second: sensor noise, sway, small limb motions). SelectKeyframes keeps the
// ones that stand out at the scale of the whole take:
//
//  1. The curve is smoothed with a Gaussian of `smoothing_s` seconds
//     (standard deviation), within each run of non-NaN frames, so that noise
//     of a few frames neither creates candidates nor splits a broad peak.
//  2. The extrema of the smoothed curve whose prominence (scipy definition)
//     reaches max(min_relative_prominence * range, min_prominence_l) are the
//     candidates; `range` is max - min of the take's finite raw volumes.
//  3. Each candidate is carried back to the raw curve: the raw extremum of
//     the same kind with the most extreme value within
//     `snap_s` seconds of it (at least 2 frames). Candidates with none are
//     dropped.
//  4. Candidates are kept most prominent first, skipping one closer than
//     `min_separation_s` to a kept key-frame of the same kind or closer than
//     `min_gap_s` to one of the other kind, until the take has
//     max_keyframes_per_s per second of motion. When fewer than
//     min_keyframes_per_s per second pass step 2, weaker candidates (down to
//     min_fill_prominence_l litres) fill up to that rate.
//  5. Coverage (when the take's moving frames are given, movement.h): one
//     big gesture must not hide the rest of the take. While a moving frame
//     has no key-frame within `cover_radius_s`, the raw extremum within
//     that radius of it that stands out most locally is added (a candidate
//     of step 2 down to the fill-up floor, the most prominent on the
//     smoothed curve; else the raw extremum of largest prominence); where
//     the curve has no extremum near it (a volume rising for the whole of a
//     gesture), a slope key-frame (ExtremumKind::kSlope): the frame within
//     the radius after it where the smoothed volume changes fastest. Under
//     the spacing rules and the max_keyframes_per_s bound of step 4.
//
// Tuned on the takes of shared/mocap (30-120 fps, 0.7-60 s); the figures
// with the defaults are in README.md (Selection) and bench/README.md
// (selection_bench).
// Every parameter is in seconds or litres, or relative to the take, so the
// defaults behave the same at 30 and at 240 fps and for takes of any length.
// Frames are 0-based. Pure function of its inputs; thread-safe.
#ifndef KINESPHERE_SELECTION_H_
#define KINESPHERE_SELECTION_H_

#include <cstdint>
#include <vector>

#include "kinesphere/keyframes.h"
#include "kinesphere/movement.h"

namespace kinesphere {

struct SelectionOptions {
  // Select every raw extremum (no selection at all); the other fields are
  // then ignored.
  bool raw = false;
  // Standard deviation, in seconds, of the Gaussian smoothing applied before
  // candidates are found. 0 = no smoothing.
  double smoothing_s = 0.03;
  // Minimum prominence of a key-frame on the smoothed curve, as a fraction
  // of the take's volume range (max - min over finite frames).
  double min_relative_prominence = 0.15;
  // Minimum prominence in litres, whatever the range (keeps the noise of a
  // nearly motionless take out).
  double min_prominence_l = 2.0;
  // Minimum time, in seconds, between two selected key-frames of the same
  // kind (max or min); the more prominent one wins.
  double min_separation_s = 0.25;
  // Minimum time, in seconds, between two selected key-frames of opposite
  // kinds (a maximum and a minimum this close are one quick flick; the more
  // prominent stands for both).
  double min_gap_s = 0.15;
  // How far, in seconds, a smoothed-curve candidate may be from the raw
  // extremum that represents it (at least 2 frames are always searched).
  double snap_s = 0.1;
  // Bounds on the number of key-frames per second of motion (frames with a
  // volume). Above min_relative_prominence / min_prominence_l, candidates are
  // kept most prominent first until max_keyframes_per_s is reached (at least
  // one key-frame is always allowed). When fewer than min_keyframes_per_s
  // pass, less prominent candidates are added, most prominent first, down to
  // min_fill_prominence_l litres, or 5% of the take's volume range when
  // that is smaller and the range is at least 2% of the largest volume (a
  // quiet take keeps its few real events instead of almost nothing; a take
  // in a wrong unit, with litres off by 10^3, still gets its fill-up; sensor
  // noise on a still body gets none).
  double max_keyframes_per_s = 3.8;
  double min_keyframes_per_s = 0.3;
  double min_fill_prominence_l = 0.2;
  // Step 5: every moving frame should have a key-frame within this many
  // seconds (0 = no step 5).
  double cover_radius_s = MovementOptions().coverage_radius_s;

  // The selection before issue 22 (steps 1-4 only), for comparisons.
  static SelectionOptions Legacy();
};

// Sets `selected` on every element of `*extrema` (the raw extrema of
// `volume_l`, as FindExtrema returns them, in frame order) and changes
// nothing else, but for the slope key-frames step 5 inserts (selected, in
// frame order): a selected extremum keeps its raw frame, value and
// prominence. `volume_l` is the volume curve in litres, one entry per frame,
// NaN where a frame has no volume; `fps` > 0 is its frame rate. Extrema
// whose frame lies outside the curve are deselected. `moving` (MovingFrames,
// one flag per frame) is what step 5 covers; empty: no step 5. No key-frame
// is selected (or added) at a frame flagged in `excluded` (a glitch,
// glitches.h), whatever the options, `raw` included.
void SelectKeyframes(const std::vector<double>& volume_l, double fps,
                     const SelectionOptions& opt,
                     std::vector<Extremum>* extrema,
                     const FrameFlags& moving = {},
                     const FrameFlags& excluded = {});

// Gaussian smoothing used by SelectKeyframes: standard deviation
// `sigma_frames` (<= 0: a copy), kernel truncated at 3 sigma, renormalised
// over the finite frames of the same NaN-free run; NaN frames stay NaN.
std::vector<double> SmoothCurve(const std::vector<double>& v,
                                double sigma_frames);

}  // namespace kinesphere

#endif  // KINESPHERE_SELECTION_H_
