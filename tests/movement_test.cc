// Tests of BodySpeed, MovingFrames and KeyframeCoverage
// (src/keyframes/movement.cc), on takes built point by point with known
// speeds, and the coverage of the default selection on the real takes.
#include "kinesphere/movement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "kinesphere/keyframes.h"
#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "test_support.h"

namespace kinesphere {
namespace {

// `points` points at 100 fps in `unit`; the first `movers` move along x at
// `speed_m_s` during [move_from_s, move_to_s), every other point stands.
Motion Walker(int points, double speed_m_s, double move_from_s,
              double move_to_s, Unit unit = Unit::kMetre, int movers = 1) {
  const int frames = 400;
  Motion m;
  m.format = "bvh";
  m.fps = 100;
  m.frame_count = frames;
  m.unit = unit;
  for (int p = 0; p < points; ++p)
    m.point_names.push_back("p" + std::to_string(p));
  const double per_metre = 1 / MetresPer(unit);
  double x = 0;
  for (int f = 0; f < frames; ++f) {
    const double t = f / m.fps;
    for (int p = 0; p < points; ++p) {
      m.positions.push_back(p < movers ? x * per_metre : p * 0.1 * per_metre);
      m.positions.push_back(p * 0.05 * per_metre);
      m.positions.push_back(0);
    }
    if (t >= move_from_s && t < move_to_s) x += speed_m_s / m.fps;
  }
  return m;
}

TEST(Movement, BodySpeedIsTheSpeedOfAMovingPointInMetresPerSecond) {
  for (Unit unit : {Unit::kMetre, Unit::kCentimetre, Unit::kMillimetre}) {
    const Motion m = Walker(1, 0.8, 0, 10, unit);
    const std::vector<double> v = BodySpeed(m);
    ASSERT_EQ(v.size(), 400u);
    for (int f = 50; f < 350; ++f) EXPECT_NEAR(v[f], 0.8, 1e-9) << f;
  }
}

TEST(Movement, AQuantileSeesOneLimbMovingWhereAMeanWouldNot) {
  // A hand: 3 points of 20 move at 1 m/s; their mean is 0.15 m/s.
  const Motion m = Walker(20, 1.0, 0, 10, Unit::kMetre, 3);
  MovementOptions opt;
  opt.point_quantile = 0.9;
  EXPECT_NEAR(BodySpeed(m, opt)[200], 1.0, 1e-9);
  opt.point_quantile = 0.5;
  EXPECT_NEAR(BodySpeed(m, opt)[200], 0.0, 1e-9);
  EXPECT_TRUE(MovingFrames(m)[200]);
}

TEST(Movement, MovingFramesFollowTheThresholdAndTheSmoothing) {
  // Moves at 0.5 m/s during [1, 2) s only.
  const Motion m = Walker(1, 0.5, 1, 2);
  const FrameFlags moving = MovingFrames(m);
  EXPECT_FALSE(moving[50]);
  EXPECT_TRUE(moving[150]);
  EXPECT_FALSE(moving[300]);
  // The edges are within the smoothing's reach (0.15 s) of 1 s and 2 s.
  int first = -1, last = -1;
  for (int f = 0; f < 400; ++f)
    if (moving[f]) {
      if (first < 0) first = f;
      last = f;
    }
  EXPECT_NEAR(first, 100, 15);
  EXPECT_NEAR(last, 200, 15);
  // Too slow to be moving.
  EXPECT_FALSE(MovingFrames(Walker(1, 0.1, 0, 10))[200]);
}

TEST(Movement, MissingPointsAndExcludedFramesGiveNoSpeed) {
  Motion m = Walker(2, 1.0, 0, 10);
  m.present.assign(400 * 2, 1);
  for (int f = 0; f < 400; ++f) m.present[f * 2 + 0] = 0;  // the mover
  EXPECT_NEAR(BodySpeed(m)[200], 0.0, 1e-12);
  for (int f = 0; f < 400; ++f) m.present[f * 2 + 1] = 0;  // and the other
  EXPECT_TRUE(std::isnan(BodySpeed(m)[200]));
  EXPECT_FALSE(MovingFrames(m)[200]);

  const Motion w = Walker(1, 1.0, 0, 10);
  FrameFlags excluded(400, 0);
  for (int f = 190; f <= 210; ++f) excluded[f] = 1;
  const std::vector<double> v = BodySpeed(w, {}, excluded);
  EXPECT_TRUE(std::isnan(v[200]));  // both ends of its span are excluded
  EXPECT_NEAR(v[100], 1.0, 1e-9);
}

TEST(Movement, CoverageCountsMovingFramesWithinTheRadius) {
  FrameFlags moving(1000, 0);
  for (int f = 100; f < 600; ++f) moving[f] = 1;  // 5 s at 100 fps
  Coverage c = KeyframeCoverage(moving, 100, {});
  EXPECT_DOUBLE_EQ(c.moving_s, 5.0);
  EXPECT_DOUBLE_EQ(c.covered_s, 0.0);
  ASSERT_TRUE(c.share);
  EXPECT_DOUBLE_EQ(*c.share, 0.0);
  // A key-frame at 2 s covers 1.25 s to 2.75 s: 151 frames.
  c = KeyframeCoverage(moving, 100, {200}, 0.75);
  EXPECT_NEAR(c.covered_s, 1.51, 1e-9);
  // Order does not matter; overlaps count once.
  c = KeyframeCoverage(moving, 100, {500, 200, 210}, 0.75);
  EXPECT_NEAR(c.covered_s, (285 - 125 + 1 + 575 - 425 + 1) / 100.0, 1e-9);
  c = KeyframeCoverage(FrameFlags(50, 0), 100, {10});
  EXPECT_FALSE(c.share);
}

// Issue 22.4: on every Bandai take of ../shared/mocap, at least 90% of the
// moving time lies within 0.75 s of a key-frame as kinesphere-index selects
// them (BuildTake), and the figure BuildTake stores is the one measured.
TEST(Movement, EveryBandaiTakeHasItsMovementCovered) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  int takes = 0;
  double worst = 1;
  std::string worst_take;
  for (const char* folder : {"bandai1", "bandai2"}) {
    const std::filesystem::path d = std::filesystem::path(dir) / folder;
    if (!std::filesystem::is_directory(d)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(d)) {
      const std::string path = entry.path().string();
      if (!IsMotionFile(path)) continue;
      Result<Motion> m = ReadMotion(path);
      ASSERT_TRUE(m.ok()) << m.status().message();
      const IndexedTake t = BuildTake(*m, TakeOptions());
      std::vector<int> frames;
      for (const KeyframeRecord& k : t.keyframes)
        if (k.selected) frames.push_back(k.frame);
      const Coverage c = KeyframeCoverage(MovingFrames(*m), m->fps, frames);
      ASSERT_TRUE(t.performance.moving_s && t.performance.covered_s);
      EXPECT_NEAR(*t.performance.moving_s, c.moving_s, 1e-9) << path;
      EXPECT_NEAR(*t.performance.covered_s, c.covered_s, 1e-9) << path;
      ++takes;
      if (!c.share) continue;
      EXPECT_GE(*c.share, 0.9) << path;
      if (*c.share < worst) worst = *c.share, worst_take = path;
    }
  }
  ASSERT_GT(takes, 100) << "the Bandai takes are missing from " << dir;
  std::printf("[ info ] %d Bandai takes: coverage at least %.3f (%s)\n", takes,
              worst, worst_take.c_str());
}

}  // namespace
}  // namespace kinesphere
