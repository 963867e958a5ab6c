// A one-page SVG summary of a take: its volume curve with the selected
// key-frames marked, and a stick figure of the body at each key-frame.
//
// Pure function of its input; thread-safe.
#ifndef KINESPHERE_SUMMARY_SVG_H_
#define KINESPHERE_SUMMARY_SVG_H_

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/keyframes.h"

namespace kinesphere {

struct SummaryKeyframe {
  int frame = 0;      // 0-based frame of the take
  double time_s = 0;  // its time, seconds from the first frame
  ExtremumKind kind = ExtremumKind::kMax;
  double volume_l = 0;  // the volume there, litres
  // The body at that frame, metres: x to the right of the picture, y up,
  // z toward the viewer (the figure is drawn from the front: x across, y up).
  // Points with a non-finite coordinate are missing and not drawn.
  std::vector<std::array<double, 3>> points;
  // Bones: pairs of indices into `points`. Out-of-range pairs are ignored.
  std::vector<std::pair<int, int>> edges;
};

struct SummaryPicture {
  std::string title;  // shown at the top, e.g. the performance's path
  double fps = 0;     // frame rate of `volume_l`, > 0
  // The volume curve, litres, one entry per frame; NaN = no volume at that
  // frame (the line is broken there).
  std::vector<double> volume_l;
  // The selected key-frames, in any order (drawn in time order).
  std::vector<SummaryKeyframe> keyframes;
};

// A standalone SVG document (UTF-8, no external resources):
//  * top: the volume curve, seconds on x and litres on y, with axes, ticks
//    at 1-2-5 steps and labels; each key-frame marked on the curve by a
//    triangle (up, red: maximum; down, blue: minimum; class
//    "kf-marker max" / "kf-marker min"), numbered 1.. in time order (numbers
//    thinned out where they would overlap), and a legend;
//  * below: one stick figure per key-frame (class "figure max" /
//    "figure min"), seen from the front (x across, y up), all at the same
//    scale, in rows that wrap to the page width, each labelled with its
//    number, time and kind.
// Text (the title) is XML-escaped. The width is fixed (1200 px); the height
// grows with the number of figure rows.
std::string RenderSummarySvg(const SummaryPicture& p);

}  // namespace kinesphere

#endif  // KINESPHERE_SUMMARY_SVG_H_
