// ConvexHullArea and ComputeVolumeCurve against brute force on random point
// sets (fixed seeds), and against the index-based ConvexHull2D + shoelace
// computation they must reproduce bit for bit.
#include "kinesphere/volume.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "kinesphere/motion.h"

namespace kinesphere {
namespace {

using Pts = std::vector<std::array<double, 2>>;

double Cross(const std::array<double, 2>& o, const std::array<double, 2>& a,
             const std::array<double, 2>& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// O(n^4) brute force: a distinct point is a hull vertex iff it lies in no
// closed non-degenerate triangle of three other distinct points (with all
// points collinear, every point is kept: the area is 0 either way); the
// vertices, sorted by
// angle about their centroid, give the area by the shoelace formula.
double BruteForceArea(Pts pts) {
  std::sort(pts.begin(), pts.end());
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  const std::size_t n = pts.size();
  auto in_triangle = [](const std::array<double, 2>& q,
                        const std::array<double, 2>& a,
                        const std::array<double, 2>& b,
                        const std::array<double, 2>& c) {
    const double d1 = Cross(a, b, q), d2 = Cross(b, c, q), d3 = Cross(c, a, q);
    const bool has_neg = d1 < 0 || d2 < 0 || d3 < 0;
    const bool has_pos = d1 > 0 || d2 > 0 || d3 > 0;
    return !(has_neg && has_pos);
  };
  Pts hull;
  for (std::size_t q = 0; q < n; ++q) {
    bool inside = false;
    for (std::size_t i = 0; i < n && !inside; ++i)
      for (std::size_t j = i + 1; j < n && !inside; ++j)
        for (std::size_t k = j + 1; k < n && !inside; ++k)
          if (q != i && q != j && q != k &&
              Cross(pts[i], pts[j], pts[k]) != 0 &&
              in_triangle(pts[q], pts[i], pts[j], pts[k]))
            inside = true;
    if (!inside) hull.push_back(pts[q]);
  }
  if (hull.size() < 3) return 0.0;
  double cx = 0, cy = 0;
  for (const auto& p : hull) cx += p[0], cy += p[1];
  cx /= hull.size();
  cy /= hull.size();
  std::sort(hull.begin(), hull.end(), [&](const auto& a, const auto& b) {
    return std::atan2(a[1] - cy, a[0] - cx) < std::atan2(b[1] - cy, b[0] - cx);
  });
  double s = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const auto& p = hull[i];
    const auto& q = hull[(i + 1) % hull.size()];
    s += p[0] * q[1] - q[0] * p[1];
  }
  return std::abs(s) / 2;
}

// The area from ConvexHull2D's vertices by the shoelace formula in the form
// ConvexHullArea uses: the exact value ConvexHullArea must give.
double IndexedArea(const Pts& pts) {
  std::vector<int> h = ConvexHull2D(pts);
  if (h.size() < 3) return 0.0;
  double s = 0;
  const std::size_t n = h.size();
  for (std::size_t i = 0; i < n; ++i)
    s += (pts[h[(i + 1) % n]][0] - pts[h[(i + n - 1) % n]][0]) * pts[h[i]][1];
  return std::abs(s) / 2.0;
}

Pts RandomPoints(std::mt19937& rng, int n, bool grid) {
  std::uniform_real_distribution<double> real(-2.0, 2.0);
  std::uniform_int_distribution<int> cell(-3, 3);
  Pts pts(n);
  for (auto& p : pts)
    p = grid ? std::array<double, 2>{cell(rng) * 0.5, cell(rng) * 0.25}
             : std::array<double, 2>{real(rng), real(rng)};
  return pts;
}

TEST(Volume, ConvexHullAreaMatchesBruteForceOnRandomPoints) {
  std::mt19937 rng(20240611);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 3 + trial % 28;
    const Pts pts = RandomPoints(rng, n, false);
    const double brute = BruteForceArea(pts);
    EXPECT_NEAR(ConvexHullArea(pts), brute, 1e-12 * (1 + brute))
        << "trial " << trial << ", " << n << " points";
    EXPECT_EQ(ConvexHullArea(pts), IndexedArea(pts)) << "trial " << trial;
  }
}

TEST(Volume, ConvexHullAreaWithDuplicatesAndCollinearPoints) {
  // Grid points: many duplicates and collinear hull edges.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 30;
    const Pts pts = RandomPoints(rng, n, true);
    const double brute = BruteForceArea(pts);
    EXPECT_NEAR(ConvexHullArea(pts), brute, 1e-12 * (1 + brute))
        << "trial " << trial << ", " << n << " points";
    EXPECT_EQ(ConvexHullArea(pts), IndexedArea(pts)) << "trial " << trial;
  }
}

TEST(Volume, ConvexHullAreaDegenerateSets) {
  EXPECT_EQ(ConvexHullArea({}), 0.0);
  EXPECT_EQ(ConvexHullArea({{1, 2}}), 0.0);
  EXPECT_EQ(ConvexHullArea({{1, 2}, {3, 4}}), 0.0);
  EXPECT_EQ(ConvexHullArea({{1, 1}, {1, 1}, {1, 1}, {1, 1}}), 0.0);
  EXPECT_EQ(ConvexHullArea({{0, 0}, {1, 1}, {2, 2}, {3, 3}, {1.5, 1.5}}), 0.0);
  EXPECT_EQ(ConvexHullArea({{0, 0}, {2, 0}, {2, 2}, {0, 2}, {1, 1}, {0, 0}}),
            4.0);
  EXPECT_EQ(ConvexHullArea({{0.0, 0}, {-0.0, 1}, {1, 0}, {0.0, -0.0}}), 0.5);
  // A NaN coordinate gives what the index-based computation gives.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Pts with_nan = {{0, 0}, {2, 0}, {nan, 1}, {2, 2}, {0, 2}};
  const double a = ConvexHullArea(with_nan), b = IndexedArea(with_nan);
  EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << a << " " << b;
}

// A motion of P points moving smoothly (or jumping at random) over F frames.
Motion RandomMotion(std::mt19937& rng, int P, int F, bool jumpy, bool gaps,
                    UpAxis up) {
  Motion m;
  m.format = "test";
  m.fps = 60;
  m.frame_count = F;
  m.unit = Unit::kCentimetre;
  m.up = up;
  for (int p = 0; p < P; ++p) {
    m.point_names.push_back("p" + std::to_string(p));
    m.parents.push_back(-1);
  }
  std::uniform_real_distribution<double> real(-100, 100), step(-3, 3);
  std::uniform_int_distribution<int> coin(0, 9);
  std::vector<double> x(3 * P);
  for (double& v : x) v = real(rng);
  m.positions.resize(static_cast<std::size_t>(F) * P * 3);
  if (gaps) m.present.assign(static_cast<std::size_t>(F) * P, 1);
  for (int f = 0; f < F; ++f) {
    for (int i = 0; i < 3 * P; ++i) {
      x[i] = jumpy ? real(rng) : x[i] + step(rng);
      m.positions[static_cast<std::size_t>(f) * P * 3 + i] = x[i];
    }
    if (gaps)
      for (int p = 0; p < P; ++p)
        if (coin(rng) == 0) m.present[static_cast<std::size_t>(f) * P + p] = 0;
  }
  return m;
}

TEST(Volume, ComputeVolumeCurveMatchesPerFrameHullAndBruteForce) {
  std::mt19937 rng(99);
  struct Case {
    int points;
    bool jumpy, gaps;
    UpAxis up;
  };
  const Case cases[] = {
      {31, false, false, UpAxis::kY}, {37, true, false, UpAxis::kY},
      {12, false, true, UpAxis::kZ},  {3, false, true, UpAxis::kY},
      {60, true, true, UpAxis::kZ},   {25, true, true, UpAxis::kX}};
  for (const Case& k : cases) {
    const int F = 200;
    const Motion m = RandomMotion(rng, k.points, F, k.jumpy, k.gaps, k.up);
    const VolumeCurve c = ComputeVolumeCurve(m, HullKind::kPrism);
    ASSERT_EQ(c.area_m2.size(), static_cast<std::size_t>(F));
    // Floor axes (a, b) and up axis u: y-up x-z, z-up x-y, x-up y-z.
    const int u = k.up == UpAxis::kX ? 0 : k.up == UpAxis::kY ? 1 : 2;
    const int a = k.up == UpAxis::kX ? 1 : 0;
    const int b = k.up == UpAxis::kY ? 2 : k.up == UpAxis::kZ ? 1 : 2;
    int gaps = 0;
    for (int f = 0; f < F; ++f) {
      Pts floor;
      double lo = 1e300, hi = -1e300;
      bool gap = false;
      for (int p = 0; p < k.points; ++p) {
        if (!m.is_present(f, p)) {
          gap = true;
          continue;
        }
        const double* q = m.frame(f) + 3 * p;
        floor.push_back({q[a] * 0.01, q[b] * 0.01});
        lo = std::min(lo, q[u] * 0.01);
        hi = std::max(hi, q[u] * 0.01);
      }
      gaps += gap;
      if (floor.size() < 3) {
        EXPECT_TRUE(std::isnan(c.volume_l[f])) << "frame " << f;
        continue;
      }
      EXPECT_EQ(c.area_m2[f], ConvexHullArea(floor)) << "frame " << f;
      EXPECT_EQ(c.area_m2[f], IndexedArea(floor)) << "frame " << f;
      if (f % 10 == 0) {
        const double brute = BruteForceArea(floor);
        EXPECT_NEAR(c.area_m2[f], brute, 1e-12 * (1 + brute)) << "frame " << f;
      }
      EXPECT_EQ(c.height_m[f], hi - lo);
      EXPECT_EQ(c.volume_l[f], 1000.0 * (c.area_m2[f] * (hi - lo)));
    }
    EXPECT_EQ(c.frames_with_gaps, gaps);
  }
}

// The same body stored y-up, z-up and x-up (coordinates permuted so the
// floor and up axes carry the same values) has the same volume curve.
TEST(Volume, UpAxisOnlyChoosesWhichCoordinateIsUp) {
  std::mt19937 rng(7);
  const Motion y = RandomMotion(rng, 20, 50, true, true, UpAxis::kY);
  for (UpAxis up : {UpAxis::kZ, UpAxis::kX}) {
    Motion m = y;
    m.up = up;
    for (std::size_t i = 0; i + 2 < m.positions.size(); i += 3) {
      const double x = y.positions[i], h = y.positions[i + 1],
                   z = y.positions[i + 2];
      if (up == UpAxis::kZ) {
        m.positions[i + 1] = z;
        m.positions[i + 2] = h;
      } else {
        m.positions[i] = h;
        m.positions[i + 1] = x;
      }
    }
    for (HullKind hull : {HullKind::kPrism, HullKind::k3d}) {
      const VolumeCurve a = ComputeVolumeCurve(y, hull);
      const VolumeCurve b = ComputeVolumeCurve(m, hull);
      ASSERT_EQ(a.volume_l.size(), b.volume_l.size());
      for (std::size_t f = 0; f < a.volume_l.size(); ++f) {
        if (std::isnan(a.volume_l[f])) {
          EXPECT_TRUE(std::isnan(b.volume_l[f])) << f;
          continue;
        }
        EXPECT_NEAR(a.volume_l[f], b.volume_l[f], 1e-9 * (1 + a.volume_l[f]))
            << "frame " << f << " up " << UpAxisName(up);
        EXPECT_NEAR(a.height_m[f], b.height_m[f], 1e-12) << f;
      }
    }
  }
}

}  // namespace
}  // namespace kinesphere
