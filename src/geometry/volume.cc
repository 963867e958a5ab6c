#include "kinesphere/volume.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kinesphere {
namespace {

double Cross(const std::array<double, 2>& o, const std::array<double, 2>& a,
             const std::array<double, 2>& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

}  // namespace

std::string_view HullKindName(HullKind h) {
  return h == HullKind::kPrism ? "prism" : "3d";
}

std::optional<HullKind> ParseHullKind(std::string_view name) {
  if (name == "prism") return HullKind::kPrism;
  if (name == "3d" || name == "3D") return HullKind::k3d;
  return std::nullopt;
}

std::vector<int> ConvexHull2D(const std::vector<std::array<double, 2>>& pts) {
  const int n = static_cast<int>(pts.size());
  std::vector<int> idx(n);
  for (int i = 0; i < n; ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    return pts[a][0] < pts[b][0] ||
           (pts[a][0] == pts[b][0] && pts[a][1] < pts[b][1]);
  });
  idx.erase(std::unique(idx.begin(), idx.end(),
                        [&](int a, int b) { return pts[a] == pts[b]; }),
            idx.end());
  const int m = static_cast<int>(idx.size());
  if (m < 3) return idx;
  std::vector<int> hull(2 * m);
  int k = 0;
  for (int i = 0; i < m; ++i) {  // lower chain
    while (k >= 2 &&
           Cross(pts[hull[k - 2]], pts[hull[k - 1]], pts[idx[i]]) <= 0)
      --k;
    hull[k++] = idx[i];
  }
  for (int i = m - 2, t = k + 1; i >= 0; --i) {  // upper chain
    while (k >= t &&
           Cross(pts[hull[k - 2]], pts[hull[k - 1]], pts[idx[i]]) <= 0)
      --k;
    hull[k++] = idx[i];
  }
  hull.resize(k - 1);
  return hull;
}

double ConvexHullArea(std::vector<std::array<double, 2>> points) {
  std::vector<int> h = ConvexHull2D(points);
  if (h.size() < 3) return 0.0;
  // Shoelace formula, S = sum_i (x_{i+1} - x_{i-1}) z_i / 2 (Hachimura).
  double s = 0;
  const std::size_t n = h.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& prev = points[h[(i + n - 1) % n]];
    const auto& next = points[h[(i + 1) % n]];
    s += (next[0] - prev[0]) * points[h[i]][1];
  }
  return std::abs(s) / 2.0;
}

VolumeCurve ComputeVolumeCurve(const Motion& motion, HullKind hull) {
  const std::size_t P = motion.point_count();
  const int F = motion.frame_count;
  const double m = MetresPer(motion.unit);
  // Floor plane axes (a, b) and the up axis u, in the file's coordinates.
  const int u = motion.up == UpAxis::kY ? 1 : 2;
  const int a = 0, b = motion.up == UpAxis::kY ? 2 : 1;
  VolumeCurve c;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  c.volume_l.assign(F, nan);
  c.area_m2.assign(F, nan);
  c.height_m.assign(F, nan);
  std::vector<std::array<double, 2>> floor;
  std::vector<std::array<double, 3>> body;
  floor.reserve(P);
  for (int f = 0; f < F; ++f) {
    const double* x = motion.frame(f);
    floor.clear();
    body.clear();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    bool gap = false;
    for (std::size_t p = 0; p < P; ++p) {
      if (!motion.is_present(f, p)) {
        gap = true;
        continue;
      }
      const double* q = x + 3 * p;
      floor.push_back({q[a] * m, q[b] * m});
      if (hull == HullKind::k3d) body.push_back({q[0] * m, q[1] * m, q[2] * m});
      lo = std::min(lo, q[u] * m);
      hi = std::max(hi, q[u] * m);
    }
    if (gap) ++c.frames_with_gaps;
    if (floor.size() < 3) continue;
    const double height = hi - lo;
    const double area = ConvexHullArea(floor);
    c.area_m2[f] = area;
    c.height_m[f] = height;
    c.volume_l[f] =
        1000.0 *
        (hull == HullKind::kPrism ? area * height : ConvexHullVolume(body));
  }
  return c;
}

}  // namespace kinesphere
