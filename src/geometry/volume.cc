#include "kinesphere/volume.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kinesphere {
namespace {

using Point2 = std::array<double, 2>;

double Cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// ConvexHull2D's order: by x, then y.
inline bool Before(const Point2& a, const Point2& b) {
  return a[0] < b[0] || (a[0] == b[0] && a[1] < b[1]);
}

// Andrew's monotone chain over u[0..m) (distinct, in Before order, m >= 3;
// pos(element) is its point) into h (room for 2m): the hull's vertices,
// counter-clockwise, without collinear ones. Returns how many.
template <typename T, typename Pos>
int MonotoneChain(const T* u, int m, T* h, Pos pos) {
  int k = 0;
  for (int i = 0; i < m; ++i) {  // lower chain
    while (k >= 2 && Cross(pos(h[k - 2]), pos(h[k - 1]), pos(u[i])) <= 0) --k;
    h[k++] = u[i];
  }
  for (int i = m - 2, t = k + 1; i >= 0; --i) {  // upper chain
    while (k >= t && Cross(pos(h[k - 2]), pos(h[k - 1]), pos(u[i])) <= 0) --k;
    h[k++] = u[i];
  }
  return k - 1;
}

// Shoelace formula over the polygon h[0..n), S = sum_i (x_{i+1} - x_{i-1})
// z_i / 2 (Hachimura); 0 for fewer than 3 vertices.
template <typename T, typename Pos>
double ShoelaceArea(const T* h, std::size_t n, Pos pos) {
  if (n < 3) return 0.0;
  double s = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& prev = pos(h[(i + n - 1) % n]);
    const Point2& next = pos(h[(i + 1) % n]);
    s += (next[0] - prev[0]) * pos(h[i])[1];
  }
  return std::abs(s) / 2.0;
}

bool AnyNan(const std::vector<Point2>& pts) {
  for (const Point2& p : pts)
    if (std::isnan(p[0]) || std::isnan(p[1])) return true;
  return false;
}

// The area of the convex hull of `*sorted` (in Before order, no NaN,
// duplicates allowed; they are removed from it), computed exactly as
// ConvexHullArea of ConvexHull2D's vertices always was: the same monotone
// chain over the same distinct points in the same order, then the same
// shoelace sum, so the result is bit for bit the same. `chain` is scratch.
double SortedHullArea(std::vector<Point2>* sorted, std::vector<Point2>* chain) {
  // Distinct points (ConvexHull2D's std::unique; == as there).
  sorted->erase(std::unique(sorted->begin(), sorted->end()), sorted->end());
  const Point2* u = sorted->data();
  const int m = static_cast<int>(sorted->size());
  if (m < 3) return 0.0;
  chain->resize(2 * static_cast<std::size_t>(m));
  auto self = [](const Point2& q) -> const Point2& { return q; };
  const int n = MonotoneChain(u, m, chain->data(), self);
  return ShoelaceArea(chain->data(), static_cast<std::size_t>(n), self);
}

// The original index-based computation (ConvexHull2D + shoelace); kept for
// point sets with NaN coordinates, whose order is not a strict weak
// ordering, so that they give what they always gave.
double IndexedHullArea(const std::vector<Point2>& points) {
  const std::vector<int> h = ConvexHull2D(points);
  return ShoelaceArea(h.data(), h.size(),
                      [&](int i) -> const Point2& { return points[i]; });
}

// A frame's floor point and the body point it came from.
struct FloorPoint {
  Point2 xy;
  std::size_t p;
};

// Sorts `v` (in Before order of xy). Consecutive frames move points little,
// so the previous frame's order is nearly sorted: insertion sort, with
// std::sort taking over when the order changed too much.
void SortFloor(std::vector<FloorPoint>* v) {
  FloorPoint* a = v->data();
  const std::size_t n = v->size();
  std::size_t budget = 8 * n + 16;  // element moves
  for (std::size_t i = 1; i < n; ++i) {
    if (!Before(a[i].xy, a[i - 1].xy)) continue;
    const FloorPoint x = a[i];
    std::size_t j = i;
    while (j > 0 && Before(x.xy, a[j - 1].xy)) {
      a[j] = a[j - 1];
      --j;
    }
    a[j] = x;
    const std::size_t moved = i - j;
    if (moved >= budget) {
      std::sort(a, a + n, [](const FloorPoint& l, const FloorPoint& r) {
        return Before(l.xy, r.xy);
      });
      return;
    }
    budget -= moved;
  }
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
  std::sort(idx.begin(), idx.end(),
            [&](int a, int b) { return Before(pts[a], pts[b]); });
  idx.erase(std::unique(idx.begin(), idx.end(),
                        [&](int a, int b) { return pts[a] == pts[b]; }),
            idx.end());
  const int m = static_cast<int>(idx.size());
  if (m < 3) return idx;
  std::vector<int> hull(2 * m);
  hull.resize(MonotoneChain(idx.data(), m, hull.data(),
                            [&](int i) -> const Point2& { return pts[i]; }));
  return hull;
}

double ConvexHullArea(std::vector<std::array<double, 2>> points) {
  if (AnyNan(points)) return IndexedHullArea(points);
  std::sort(points.begin(), points.end(), Before);
  std::vector<Point2> chain;
  return SortedHullArea(&points, &chain);
}

VolumeCurve ComputeVolumeCurve(const Motion& motion, HullKind hull) {
  const std::size_t P = motion.point_count();
  const int F = motion.frame_count;
  const double m = MetresPer(motion.unit);
  // Floor plane axes (a, b) and the up axis u, in the file's coordinates.
  const int u = UpIndex(motion.up);
  const int a = u == 0 ? 1 : 0, b = u == 2 ? 1 : 2;
  VolumeCurve c;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  c.volume_l.assign(F, nan);
  c.area_m2.assign(F, nan);
  c.height_m.assign(F, nan);
  std::vector<std::array<double, 2>> floor;
  std::vector<std::array<double, 3>> body;
  floor.reserve(P);
  // The floor points in Before order, kept from frame to frame (their
  // order changes little); `sorted_xy` the same points for SortedHullArea.
  std::vector<FloorPoint> order;
  std::vector<Point2> sorted_xy, chain;
  order.reserve(P);
  sorted_xy.reserve(P);
  bool order_valid = false;  // `order` holds every point of the last frame
  for (int f = 0; f < F; ++f) {
    const double* x = motion.frame(f);
    floor.clear();
    body.clear();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    bool gap = false, nan = false;
    for (std::size_t p = 0; p < P; ++p) {
      if (!motion.is_present(f, p)) {
        gap = true;
        continue;
      }
      const double* q = x + 3 * p;
      floor.push_back({q[a] * m, q[b] * m});
      if (std::isnan(floor.back()[0]) || std::isnan(floor.back()[1]))
        nan = true;
      if (hull == HullKind::k3d) body.push_back({q[0] * m, q[1] * m, q[2] * m});
      lo = std::min(lo, q[u] * m);
      hi = std::max(hi, q[u] * m);
    }
    if (gap) ++c.frames_with_gaps;
    if (floor.size() < 3) continue;
    const double height = hi - lo;
    double area;
    if (nan) {
      area = IndexedHullArea(floor);
      order_valid = false;
    } else {
      if (gap || !order_valid) {
        // Start from the points in file order.
        order.clear();
        std::size_t i = 0;
        for (std::size_t p = 0; p < P; ++p)
          if (motion.is_present(f, p)) order.push_back({floor[i++], p});
        order_valid = !gap;
      } else {
        // Every point again: new positions in the last frame's order.
        for (FloorPoint& o : order) o.xy = floor[o.p];
      }
      SortFloor(&order);
      sorted_xy.clear();
      for (const FloorPoint& o : order) sorted_xy.push_back(o.xy);
      area = SortedHullArea(&sorted_xy, &chain);
    }
    c.area_m2[f] = area;
    c.height_m[f] = height;
    c.volume_l[f] =
        1000.0 *
        (hull == HullKind::kPrism ? area * height : ConvexHullVolume(body));
  }
  return c;
}

}  // namespace kinesphere
