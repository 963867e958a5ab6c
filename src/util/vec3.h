// 3-vectors of doubles for the geometry and the pose descriptor (internal).
#ifndef KINESPHERE_UTIL_VEC3_H_
#define KINESPHERE_UTIL_VEC3_H_

#include <array>
#include <cmath>

namespace kinesphere::internal {

using Vec3 = std::array<double, 3>;

inline Vec3 Sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
          a[0] * b[1] - a[1] * b[0]};
}
inline double Dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline double Norm(const Vec3& a) { return std::sqrt(Dot(a, a)); }

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_VEC3_H_
