// Stick figures of stored key-frames, for every picture that draws a body
// (the summary, the server's key-frame figure, the comparison): the one
// place where a key-frame's stored points (metres, the file's axes) become
// the y-up, front-facing bodies that src/render draws (internal).
#ifndef KINESPHERE_QUERY_FIGURES_H_
#define KINESPHERE_QUERY_FIGURES_H_

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/motion.h"

namespace kinesphere::internal {

// How one take's bodies are drawn: the same at every key-frame of it.
struct FigureBody {
  std::vector<std::string> point_names;  // the skeleton's, in order
  // The skeleton's bones (parent, child), indices into the points; empty
  // for marker data.
  std::vector<std::pair<int, int>> bones;
  bool markers = false;    // no bones: the points are markers, drawn as dots
  UpAxis up = UpAxis::kY;  // the file's (unknown names: y)
  // The mapping onto the canonical body, or why there is none.
  std::optional<SkeletonMap> map;
  std::string unmapped_why;
};
// `up` is the catalog's name of the file's up axis (PerformanceRecord::up).
FigureBody FigureBodyOf(const std::vector<SkeletonPoint>& skeleton,
                        const std::string& up);

// One key-frame's body as the pictures draw it: metres, y up, turned about
// the up axis so that the performer faces the viewer of the front view
// (x to the viewer's right, z toward the viewer) when the skeleton maps and
// the frame has the hips and shoulders; seen along the file's axes
// otherwise. Non-finite coordinates are missing points.
struct Figure {
  std::vector<std::array<double, 3>> points;  // one per stored point
  // Marker data that maps: the canonical joints (kCanonicalJointCount,
  // joined by CanonicalBones()), each formed on its own from the points
  // present, so that a frame missing some markers still shows the rest of
  // the body; the joints that cannot be formed are NaN. Empty otherwise.
  std::vector<std::array<double, 3>> joints;
};
// `points`: KeyframeRecord::points (x, y, z per point, NaN = missing).
Figure FigureOf(const FigureBody& body, const std::vector<float>& points);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_QUERY_FIGURES_H_
