// ConvexHullVolume (declared in kinesphere/volume.h): the volume of the 3-D
// convex hull of a point set, computed with Qhull's C++ interface.
//
// Degenerate sets (fewer than 4 points, all on one plane, line or point,
// non-finite coordinates) give 0 without calling Qhull. Qhull's own messages
// go to a null stream, and any Qhull error gives 0: this function never
// throws and never prints.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <exception>
#include <ostream>
#include <streambuf>
#include <vector>

#include "kinesphere/volume.h"
#include "libqhullcpp/Qhull.h"
#include "util/vec3.h"

namespace kinesphere {
namespace {

// A stream buffer that discards everything written to it.
class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return traits_type::not_eof(c); }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

using internal::Cross;
using internal::Dot;
using internal::Norm;
using internal::Sub;
using internal::Vec3;

// True when the points span 3-D space, with a tolerance relative to the
// set's extent (so that rounding noise on a plane still counts as flat).
bool SpansThreeDimensions(const std::vector<Vec3>& p) {
  Vec3 lo = p[0], hi = p[0];
  for (const Vec3& q : p) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], q[k]);
      hi[k] = std::max(hi[k], q[k]);
    }
  }
  const double extent = Norm(Sub(hi, lo));
  if (!(extent > 0)) return false;
  const double eps = 1e-9 * extent;
  // Farthest point from p[0], then farthest from that line, then from that
  // plane: the last distance is a measure of the affine rank-3 thickness.
  std::size_t i1 = 0;
  double best = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = Norm(Sub(p[i], p[0]));
    if (d > best) best = d, i1 = i;
  }
  if (best <= eps) return false;
  const Vec3 dir = Sub(p[i1], p[0]);
  const double dir_len = Norm(dir);
  std::size_t i2 = 0;
  best = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = Norm(Cross(Sub(p[i], p[0]), dir)) / dir_len;
    if (d > best) best = d, i2 = i;
  }
  if (best <= eps) return false;
  Vec3 normal = Cross(dir, Sub(p[i2], p[0]));
  const double nn = Norm(normal);
  best = 0;
  for (const Vec3& q : p) {
    best = std::max(best, std::fabs(Dot(Sub(q, p[0]), normal)) / nn);
  }
  return best > eps;
}

}  // namespace

double ConvexHullVolume(const std::vector<std::array<double, 3>>& points) {
  if (points.size() < 4) return 0;
  for (const Vec3& q : points) {
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
      return 0;
    }
  }
  if (!SpansThreeDimensions(points)) return 0;

  std::vector<double> coords;
  coords.reserve(points.size() * 3);
  for (const Vec3& q : points) coords.insert(coords.end(), q.begin(), q.end());

  NullBuffer null_buffer;
  std::ostream null_stream(&null_buffer);
  try {
    orgQhull::Qhull qhull;
    qhull.setErrorStream(&null_stream);
    qhull.setOutputStream(&null_stream);
    qhull.runQhull("", 3, static_cast<int>(points.size()), coords.data(), "Qt");
    const double v = qhull.volume();
    return std::isfinite(v) && v > 0 ? v : 0;
  } catch (...) {
    // Qhull reports precision problems of nearly flat sets as errors: such a
    // set has (almost) no volume.
    return 0;
  }
}

}  // namespace kinesphere
