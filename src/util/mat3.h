// 3x3 rotation matrices for the skeleton readers' forward kinematics
// (internal).
#ifndef KINESPHERE_UTIL_MAT3_H_
#define KINESPHERE_UTIL_MAT3_H_

#include <array>
#include <cmath>

namespace kinesphere::internal {

using Mat3 = std::array<double, 9>;  // row-major

inline Mat3 Mul(const Mat3& a, const Mat3& b) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r[i * 3 + j] =
          a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
  return r;
}

// Active rotation by `radians` about axis 0 (x), 1 (y) or 2 (z).
inline Mat3 AxisRotation(int axis, double radians) {
  const double c = std::cos(radians), s = std::sin(radians);
  switch (axis) {
    case 0:
      return {1, 0, 0, 0, c, -s, 0, s, c};
    case 1:
      return {c, 0, s, 0, 1, 0, -s, 0, c};
    default:
      return {c, -s, 0, s, c, 0, 0, 0, 1};
  }
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_MAT3_H_
