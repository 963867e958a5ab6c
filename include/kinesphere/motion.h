// Motion: the body points of a take over time, as every reader produces it.
//
// Positions are in the file's own length unit (see `unit`) and the file's own
// axes (see `up`); nothing is rescaled by the readers. Frames are 0-based.
// A Motion owns its data and is a plain value: safe to move between threads,
// not to mutate from two at once.
#ifndef KINESPHERE_MOTION_H_
#define KINESPHERE_MOTION_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace kinesphere {

// Length units of motion files. kCmu is the CMU mocap unit of the cgspeed BVH
// conversions: 1 unit = 1/0.45 inch = 5.6444 cm.
enum class Unit { kMillimetre, kCentimetre, kMetre, kInch, kCmu };

// Metres per one `unit`.
double MetresPer(Unit unit);
// "mm", "cm", "m", "in", "cmu".
std::string_view UnitName(Unit unit);
// Parses the names above (and "millimetre(s)", "meter(s)", "inch(es)", ...);
// nullopt when unknown.
std::optional<Unit> ParseUnit(std::string_view name);

// The axis normal to the floor plane. Y: the floor is x-z. Z: the floor is
// x-y. X: the floor is y-z (Phoenix Technologies' C3D exports).
enum class UpAxis { kY, kZ, kX };
std::string_view UpAxisName(UpAxis up);  // "y", "z", "x"
std::optional<UpAxis> ParseUpAxis(std::string_view name);
// 0, 1, 2 for x, y, z.
inline int UpIndex(UpAxis up) {
  return up == UpAxis::kX ? 0 : up == UpAxis::kY ? 1 : 2;
}
// `p` in y-up axes, by a proper rotation: z-up (x, y, z) -> (x, z, -y);
// x-up (x, y, z) -> (-y, x, z); y-up unchanged.
inline std::array<double, 3> ToYUp(const std::array<double, 3>& p, UpAxis up) {
  switch (up) {
    case UpAxis::kZ:
      return {p[0], p[2], -p[1]};
    case UpAxis::kX:
      return {-p[1], p[0], p[2]};
    default:
      return p;
  }
}

// Where a Motion's unit or up axis came from.
enum class Provenance {
  kFile,      // stated in the file (C3D POINT:UNITS, TRC Units)
  kInferred,  // guessed from the performer's size / shape
  kDefault,   // the format's convention, nothing stated or inferred
  kUser,      // given on the command line
};
std::string_view ProvenanceName(Provenance p);  // "file", "inferred", ...

struct Motion {
  std::string format;  // "bvh", "c3d", "trc", "amc"
  double fps = 0;      // frames per second, > 0
  int frame_count = 0;

  // One name per body point, in a fixed order used by `positions`.
  std::vector<std::string> point_names;
  // For skeletons: parent point index of each point, -1 for roots. Empty for
  // marker data with no skeleton.
  std::vector<int> parents;
  // Pairs of point indices to draw as bones (from `parents`, or none).
  std::vector<std::pair<int, int>> edges;

  // frame_count * point_count * 3 values: positions[(f * P + p) * 3 + axis].
  std::vector<double> positions;
  // Empty when every point is present in every frame. Otherwise
  // frame_count * point_count flags, 1 = present, 0 = missing (gap): a
  // missing point's position is meaningless and must not be used.
  std::vector<std::uint8_t> present;

  Unit unit = Unit::kCentimetre;
  Provenance unit_source = Provenance::kDefault;
  UpAxis up = UpAxis::kY;
  Provenance up_source = Provenance::kDefault;

  // Things a person should know about how the file was read (a frame count
  // that disagreed with the data, a dropped reference root, ...), each one
  // self-contained and naming where it applies.
  std::vector<std::string> warnings;
  // Facts about how the file was read that are no problem (a static
  // reference root left out of the body points, as every Bandai Namco take
  // has): shown by kinesphere-query info, neither stored nor counted as
  // warnings.
  std::vector<std::string> notes;

  std::size_t point_count() const { return point_names.size(); }
  const double* frame(int f) const {
    return positions.data() + static_cast<std::size_t>(f) * point_count() * 3;
  }
  bool is_present(int f, std::size_t p) const {
    return present.empty() || present[f * point_count() + p] != 0;
  }
  // Frame f's point_count() presence flags, or nullptr when every point is
  // present in every frame.
  const std::uint8_t* present_row(int f) const {
    return present.empty()
               ? nullptr
               : present.data() + static_cast<std::size_t>(f) * point_count();
  }
};

}  // namespace kinesphere

#endif  // KINESPHERE_MOTION_H_
