// Synthetic BVH takes whose volume extrema are known analytically (internal;
// used by the tests, the fixtures generator and the benchmarks).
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

#include <cstdint>
#include <string>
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
};

std::string SynthesizeBvh(const SynthOptions& options);

// The frames (0-based) of V's maxima and minima, without noise, excluding
// the first and last frame.
std::vector<int> SynthMaxima(const SynthOptions& options);
std::vector<int> SynthMinima(const SynthOptions& options);

// theta(f) in degrees without noise.
double SynthTheta(const SynthOptions& options, int frame);

}  // namespace kinesphere::synth

#endif  // KINESPHERE_SYNTH_SYNTH_H_
