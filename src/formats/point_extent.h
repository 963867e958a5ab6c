// The spread of a frame's body points along each axis, for the unit and
// up-axis inference (internal).
#ifndef KINESPHERE_FORMATS_POINT_EXTENT_H_
#define KINESPHERE_FORMATS_POINT_EXTENT_H_

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>

#include "kinesphere/motion.h"

namespace kinesphere::internal {

// max - min of frame f's present points along x, y and z (in the file's
// unit) into *extent; returns how many points were present (with none,
// *extent is meaningless).
inline std::size_t PresentExtent(const Motion& m, int f,
                                 std::array<double, 3>* extent) {
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<double>::infinity();
    hi[a] = -lo[a];
  }
  std::size_t n = 0;
  const double* x = m.frame(f);
  for (std::size_t p = 0; p < m.point_count(); ++p) {
    if (!m.is_present(f, p)) continue;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], x[3 * p + a]);
      hi[a] = std::max(hi[a], x[3 * p + a]);
    }
    ++n;
  }
  for (int a = 0; a < 3; ++a) (*extent)[a] = hi[a] - lo[a];
  return n;
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_FORMATS_POINT_EXTENT_H_
