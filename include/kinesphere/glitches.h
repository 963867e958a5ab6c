// Glitches: body points that jump away for one or two frames and come
// straight back (a joint's rotation flipping in a solver's output, two
// markers swapping labels, a ghost marker), which no body can do. Left in,
// such a frame makes a spike in the volume curve (the area doubling and
// back in 1/120 s) that the selection would take for the most
// characteristic frame of the take.
//
// A glitch of point p over frames f .. f+k-1 (k = 1 or 2): with a = f - 1
// and b = f + k the good frames around it (p present at a .. b),
//   |x(f) - x(a)| * fps     > speed_limit_m_s   (it leaves too fast),
//   |x(b) - x(f+k-1)| * fps > speed_limit_m_s   (it comes back too fast),
//   |x(b) - x(a)| <= return_share * the shorter of those two jumps
// (it comes back to where it was: a real fast movement goes on instead).
// Distances are in metres (the take's unit, MetresPer). The limit is 10
// m/s both ways: a dancer's hands and feet reach 2-8 m/s, a punch or a kick
// 10-15 m/s at its peak, but none leaves at 10 m/s and is back within two
// frames (that is an acceleration of 60 g at 30 fps, 240 g at 120 fps). It
// is 0.33 m in one frame at 30 fps, 8.3 cm at 120 fps: far above the noise
// of optical markers (millimetres), and below a flipped forearm (0.4-1 m).
//
// The volume curve is kept as it is (the paper's curve of the points as
// recorded); BuildTake (take.h) leaves the glitched frames out of the
// key-frames (none there, the selection's curve bridged over them) and out
// of the pose descriptors (the glitched points interpolated between the
// good frames around them for the descriptors' context), and warns with
// the frame numbers (GlitchWarning).
//
// Frames are 0-based. Pure functions of their inputs; thread-safe.
#ifndef KINESPHERE_GLITCHES_H_
#define KINESPHERE_GLITCHES_H_

#include <string>
#include <vector>

#include "kinesphere/motion.h"
#include "kinesphere/movement.h"

namespace kinesphere {

struct GlitchOptions {
  double speed_limit_m_s = 10;
  double return_share = 0.25;
  // Volume spikes (FindVolumeSpikes): the least jump away and back, as a
  // share of the volume left (0.25: 25%), and the least rate of |ln V| per
  // second of both jumps (6.9/s, a doubling in 0.1 s: the larger bound
  // below 31 fps, e.g. 100% in a frame at 7 fps).
  double spike_share = 0.25;
  double spike_rate_per_s = 6.9;
  // ... and both jumps more than this many times the curve's own change
  // over the frame before and the frame after the spike.
  double spike_contrast = 3;
};

struct Glitch {
  int point = 0;        // index into Motion::point_names
  int first_frame = 0;  // the first frame away
  int frames = 1;       // 1 or 2
  double jump_m = 0;    // the shorter of the jump away and the jump back
};

// Every glitch of every point, ordered by first frame, then point.
std::vector<Glitch> FindGlitches(const Motion& motion,
                                 const GlitchOptions& opt = {});

// A spike of the volume curve that no point's jump explains: a point that
// appears for one or two frames only (a ghost marker, a reflection), which
// FindGlitches cannot see (it is absent before and after). Frames f ..
// f+k-1 (k = 1 or 2) with a = f - 1 and b = f + k finite:
//   |ln V(f) / V(a)| and |ln V(f+k-1) / V(b)| both > ln(1 + spike_share)
//   and both > spike_rate_per_s / fps, in the same direction (up and
//   down, or down and up), and within the spike every frame on that side,
//   |ln V(b) / V(a)| <= return_share * the smaller of the two
// (it comes back to where it was), and the smaller of the two more than
// spike_contrast times |ln V(a) / V(a-1)| and |ln V(b+1) / V(b)| (the
// curve around it is calm: a real dip is as steep on its way down).
struct VolumeSpike {
  int first_frame = 0;  // 0-based
  int frames = 1;       // 1 or 2
  double ratio = 1;     // V at the spike's extreme frame / V(a)
};

// The spikes of `volume_l` (litres, one per frame, NaN = none) at `fps`,
// ordered by frame; frames flagged in `skip` (glitches already found) are
// not looked at again.
std::vector<VolumeSpike> FindVolumeSpikes(const std::vector<double>& volume_l,
                                          double fps, const FrameFlags& skip,
                                          const GlitchOptions& opt = {});

// The warning for volume spikes (as GlitchWarning). "" without any.
std::string VolumeSpikeWarning(const std::vector<VolumeSpike>& spikes,
                               const GlitchOptions& opt = {});

// One flag per frame of `motion`: 1 = some point is glitched there.
FrameFlags GlitchFrames(const Motion& motion,
                        const std::vector<Glitch>& glitches);

// A copy of `motion` with each glitched point at its glitched frames
// replaced by the straight line between its positions at the good frames
// around (for the pose descriptors). Without glitches: a plain copy.
Motion WithoutGlitches(const Motion& motion,
                       const std::vector<Glitch>& glitches);

// `v` (one value per frame, NaN = none) with every run of flagged frames
// replaced by the straight line between the finite values around it (the
// nearest one where the run touches an end; NaN where there is none): the
// curve the selection reads, without the glitches' spikes.
std::vector<double> BridgeFrames(const std::vector<double>& v,
                                 const FrameFlags& flagged);

// The warning a take with glitches gets (Motion::warnings: stored and shown
// by kinesphere-index -v): the frames (spans such as "120" or "455-456",
// 0-based like every frame number of Kinesphere), the points of the first
// ones, the limit, and what is done. "" without glitches.
std::string GlitchWarning(const Motion& motion,
                          const std::vector<Glitch>& glitches,
                          const GlitchOptions& opt = {});

}  // namespace kinesphere

#endif  // KINESPHERE_GLITCHES_H_
