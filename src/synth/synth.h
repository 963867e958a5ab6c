// Synthetic BVH takes whose volume extrema are known analytically (internal;
// used by the tests, the fixtures generator and the benchmarks), a
// non-periodic "dance" take, and time-warped, resampled, moved / turned /
// scaled copies of any BVH take (RewriteBvh, for the comparison tests).
//
// The body is a 16-joint stick figure (hips at 90 cm, head end at 160 cm,
// feet on the floor) whose arms are abducted by
//   theta(f) = 45 deg + 35 deg * sin(2 pi f / period_frames)
// (plus optional Gaussian noise). The floor hull's area grows strictly with
// theta and the height stays 160 cm, so V(f) has its maxima exactly at the
// frames where sin() = 1 and its minima where sin() = -1 (for a period that
// is a multiple of 4 frames). The dancer travels and turns about the up axis
// meanwhile, which changes nothing in V.
#ifndef KINESPHERE_SYNTH_SYNTH_H_
#define KINESPHERE_SYNTH_SYNTH_H_

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace kinesphere::synth {

struct SynthOptions {
  int frames = 240;
  double fps = 60;
  int period_frames = 60;  // a multiple of 4 puts the extrema on frames
  double scale = 1.0;      // file units per cm: 1 cm, 10 mm, 0.01 m, 1/2.54 in
  bool z_up = false;       // wrap the body in a static "Reference" root
                           // rotated so that the data is z-up
  bool reference_root = false;  // a static zero "Reference" root (y-up)
  int extra_joints = 0;         // a chain of still joints inside the torso
  double noise_deg = 0;         // Gaussian noise on theta, degrees
  std::uint32_t seed = 1;
  bool travel = true;  // translate and turn the root over the take
  // Instead of the arm wave: a non-periodic "dance" in which every limb
  // moves (arm abduction, flexion and elbow, spine lean and twist, hips,
  // knees, pelvis height), each angle a sum of three sines of
  // incommensurate frequencies (0.13 to 1.2 Hz) with phases drawn from
  // `seed`. It is defined in seconds, so two takes that differ only in
  // `fps` show the same motion. Its volume extrema are not known
  // analytically (SynthMaxima / SynthMinima do not apply); `period_frames`
  // and `noise_deg` are ignored. With `travel`, the root moves 10 cm/s
  // along x and turns 6 degrees/s.
  bool dance = false;
  // Frames (0-based) at which the left arm's joint flips: its abduction
  // turned by 180 degrees for that frame alone, so that the arm points up
  // through the body and the hand jumps more than a metre away and back (a
  // solver's flip; glitches.h must find it). Consecutive frames make a
  // longer flip. Out-of-range frames are ignored.
  std::vector<int> flip_frames;
};

std::string SynthesizeBvh(const SynthOptions& options);

// The frames (0-based) of V's maxima and minima, without noise, excluding
// the first and last frame.
std::vector<int> SynthMaxima(const SynthOptions& options);
std::vector<int> SynthMinima(const SynthOptions& options);

// theta(f) in degrees without noise.
double SynthTheta(const SynthOptions& options, int frame);

// A time warp as a piecewise-linear map from the copy's time to the
// source's time, both in seconds: knots (copy_s, source_s), copy_s strictly
// increasing, source_s non-decreasing (equal source times hold a frame
// still). Before the first knot and after the last the map is extended at
// the first / last knots' value: a copy never plays outside the source.
using WarpKnots = std::vector<std::pair<double, double>>;

// The source time shown at `copy_s` of the copy.
double SourceTime(const WarpKnots& knots, double copy_s);
// The first copy time at which `source_s` is shown (the inverse of
// SourceTime where it is strictly increasing).
double CopyTime(const WarpKnots& knots, double source_s);

// How RewriteBvh makes a copy of a take.
struct RewriteOptions {
  WarpKnots knots;  // empty: the identity (the whole source, same timing)
  double fps = 0;   // the copy's frame rate; 0 = the source's
  // Applied in this order to every frame: every OFFSET and position
  // channel is multiplied by `scale`; each ROOT joint is turned by `yaw_deg`
  // about the file's +y axis (its position channels and its rotation, the
  // rotation channels rewritten in the joint's own order) and moved by
  // `offset` (file units, after scaling).
  double scale = 1;
  double yaw_deg = 0;
  std::array<double, 3> offset = {0, 0, 0};
};

// A copy of the BVH text `source` played through `options.knots` and
// resampled at `options.fps`: channel values are interpolated linearly
// between the two nearest source frames, rotations by their difference
// wrapped into [-180, 180) degrees. The copy lasts up to the copy time of
// the source's last frame (CopyTime), its frame k is at k / fps seconds.
// Returns "" and sets *error when `source` is not a BVH this can rewrite
// (no MOTION section, a value count that does not match the channels, a
// ROOT to move or turn without 3 position and 3 rotation channels).
std::string RewriteBvh(const std::string& source, const RewriteOptions& options,
                       std::string* error);

}  // namespace kinesphere::synth

#endif  // KINESPHERE_SYNTH_SYNTH_H_
