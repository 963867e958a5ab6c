// A one-page SVG of a comparison of two performances (compare.h), after the
// figures of Hachimura's professional / amateur experiment.
//
// Pure function of its input; thread-safe.
#ifndef KINESPHERE_COMPARE_SVG_H_
#define KINESPHERE_COMPARE_SVG_H_

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/keyframes.h"
#include "kinesphere/summary_svg.h"

namespace kinesphere {

struct ComparePictureTake {
  std::string title;             // e.g. "A: 12 /archive/hagoromo_pro.bvh"
  std::string names;             // after the title, lighter (NamingText)
  double fps = 0;                // frame rate of `volume_l`, > 0
  std::vector<double> volume_l;  // litres per frame, NaN = no volume
  // Its selected key-frames (frame, time, kind, volume; `points` and
  // `edges` are only needed for the paired ones, see ComparePair).
  std::vector<SummaryKeyframe> keyframes;
};

struct ComparePair {
  std::string label;  // "a", "b", ...
  // The two key-frames with their bodies (SummaryKeyframe's points: metres,
  // x to the right of the picture, y up, seen from the front).
  SummaryKeyframe a, b;
  double distance = 0;  // pose distance, shown under the figures
};

struct ComparePicture {
  ComparePictureTake a, b;
  // The warp: (A time, B time) in seconds, in A's time order.
  std::vector<std::pair<double, double>> warp;
  double tempo_ratio = 1;  // shown in the subtitle
  double cost = 0;         // mean pose distance, shown in the subtitle
  // The subtitle's other words: what was compared ("" or "pose": the mean
  // distance is a pose distance; "volume": of the volume features), the
  // offset of a comparison in sync (nullopt: warped), and the verdict
  // ("" when none).
  std::string by;
  std::optional<double> sync_offset_s;
  std::string verdict;
  std::vector<ComparePair> pairs;  // the matched pairs, in A's time order
};

// A standalone SVG document (UTF-8, no external resources), 1200 px wide:
//  * top panel, on A's time axis (seconds) in litres: A's volume curve
//    (class "curve-a") and B's curve drawn through the warp (B's volume at
//    the B time aligned with each moment of A; class "curve-b-warped");
//    key-frames as triangles (up: maximum, down: minimum), paired ones
//    labelled with their pair's letter, unpaired ones hollow;
//  * middle panel: B's volume curve on its own time axis (class "curve-b")
//    with its key-frames likewise, and between the panels thin lines
//    joining aligned moments (every second of A; class "warp-line") and
//    bold ones joining each pair's two key-frames (class "pair-line");
//  * below: for each pair, a column with its letter, A's stick figure above
//    B's (class "figure a" / "figure b"), all at one scale, with both times
//    and the pose distance; the columns wrap to the page width.
// Titles are XML-escaped. The height grows with the number of figure rows.
std::string RenderCompareSvg(const ComparePicture& p);

}  // namespace kinesphere

#endif  // KINESPHERE_COMPARE_SVG_H_
