// Tests of ConvexHullVolume (src/geometry/hull3d.cc).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "kinesphere/volume.h"

namespace kinesphere {
namespace {

using Points = std::vector<std::array<double, 3>>;

Points Box(double x0, double y0, double z0, double dx, double dy, double dz) {
  Points p;
  for (int i = 0; i < 8; ++i) {
    p.push_back({x0 + ((i & 1) ? dx : 0), y0 + ((i & 2) ? dy : 0),
                 z0 + ((i & 4) ? dz : 0)});
  }
  return p;
}

TEST(Hull3d, UnitCubeIsOne) {
  EXPECT_NEAR(ConvexHullVolume(Box(0, 0, 0, 1, 1, 1)), 1.0, 1e-12);
}

TEST(Hull3d, CubeWithInteriorAndDuplicatePointsIsOne) {
  Points p = Box(-0.5, -0.5, -0.5, 1, 1, 1);
  Points copy = p;
  p.insert(p.end(), copy.begin(), copy.end());
  p.push_back({0, 0, 0});
  p.push_back({0.1, -0.2, 0.3});
  p.push_back({0.5, 0.5, 0});  // on an edge
  EXPECT_NEAR(ConvexHullVolume(p), 1.0, 1e-12);
}

TEST(Hull3d, TetrahedronIsOneSixth) {
  EXPECT_NEAR(ConvexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}),
              1.0 / 6.0, 1e-12);
}

TEST(Hull3d, StandingBoxEqualsItsPrism) {
  // A body-sized standing box (metres, y up): floor area x height.
  const Points p = Box(1.0, 0.0, -2.0, 0.6, 1.8, 0.4);
  EXPECT_NEAR(ConvexHullVolume(p), 0.6 * 0.4 * 1.8, 1e-12);
}

TEST(Hull3d, TriangularPrism) {
  // Right triangle legs 2 and 3 (area 3) extruded by 5 along y.
  const Points p = {{0, 0, 0}, {2, 0, 0}, {0, 0, 3},
                    {0, 5, 0}, {2, 5, 0}, {0, 5, 3}};
  EXPECT_NEAR(ConvexHullVolume(p), 15.0, 1e-12);
}

TEST(Hull3d, RandomPointsInCubeAreBelowTheCubeAndNearItWhenMany) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 2.0);
  Points p;
  for (int i = 0; i < 5000; ++i) p.push_back({u(rng), u(rng), u(rng)});
  const double v = ConvexHullVolume(p);
  EXPECT_LE(v, 8.0);
  EXPECT_GT(v, 7.5);  // 5000 uniform points fill most of the cube
  // Adding the corners gives the whole cube.
  Points q = Box(0, 0, 0, 2, 2, 2);
  p.insert(p.end(), q.begin(), q.end());
  EXPECT_NEAR(ConvexHullVolume(p), 8.0, 1e-9);
}

TEST(Hull3d, RandomPointsInBallAreBelowTheBall) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  Points p;
  for (int i = 0; i < 2000; ++i) {
    double x = g(rng), y = g(rng), z = g(rng);
    const double r = std::sqrt(x * x + y * y + z * z);
    p.push_back({x / r, y / r, z / r});  // on the unit sphere
  }
  const double v = ConvexHullVolume(p);
  const double ball = 4.0 / 3.0 * M_PI;
  EXPECT_LT(v, ball);
  EXPECT_GT(v, 0.98 * ball);
}

TEST(Hull3d, DegenerateSetsAreZero) {
  EXPECT_EQ(ConvexHullVolume({}), 0.0);
  EXPECT_EQ(ConvexHullVolume({{1, 2, 3}}), 0.0);
  EXPECT_EQ(ConvexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), 0.0);
  // Four or more duplicates of one point.
  EXPECT_EQ(ConvexHullVolume({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}}),
            0.0);
  // Collinear.
  EXPECT_EQ(ConvexHullVolume({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}}),
            0.0);
  // Coplanar (a square and its centre, on a tilted plane).
  EXPECT_EQ(ConvexHullVolume(
                {{0, 0, 0}, {1, 0, 1}, {0, 1, 1}, {1, 1, 2}, {0.5, 0.5, 1}}),
            0.0);
  // Coplanar with rounding noise far below the set's size.
  EXPECT_EQ(
      ConvexHullVolume(
          {{0, 0, 0}, {10, 0, 0}, {0, 10, 1e-13}, {10, 10, -1e-13}, {3, 4, 0}}),
      0.0);
  // Non-finite coordinates.
  EXPECT_EQ(
      ConvexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, std::nan("")}}),
      0.0);
}

TEST(Hull3d, DegenerateSetsPrintNothing) {
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  ConvexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 1e-300}});
  ConvexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 1e-10}});
  ConvexHullVolume({{0, 0, 0}, {1, 1, 1}, {2, 2, 2.0000001}, {3, 3, 3}});
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

TEST(Hull3d, ThinButRealSlabHasItsVolume) {
  // 1 x 1 x 1e-3: thin but clearly three-dimensional.
  EXPECT_NEAR(ConvexHullVolume(Box(0, 0, 0, 1, 1, 1e-3)), 1e-3, 1e-12);
}

}  // namespace
}  // namespace kinesphere
