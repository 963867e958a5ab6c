// Tests of the time-warped, resampled, moved / turned / scaled BVH copies
// (src/synth/rewrite.cc) and of the synthetic dance they are made from.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "kinesphere/read.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using synth::CopyTime;
using synth::RewriteBvh;
using synth::RewriteOptions;
using synth::SourceTime;
using synth::WarpKnots;

std::string Dance(double seconds, double fps) {
  synth::SynthOptions o;
  o.dance = true;
  o.fps = fps;
  o.frames = static_cast<int>(seconds * fps) + 1;
  return synth::SynthesizeBvh(o);
}

Motion Read(const std::string& bvh) {
  Result<Motion> m = ReadMotionFromBuffer("x.bvh", bvh);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return m.ok() ? std::move(m).value() : Motion{};
}

// The largest distance between the two motions' points over their frames
// (same point order), in their unit.
double MaxGap(const Motion& a, const Motion& b, int frames_a_per_b = 1,
              double scale = 1) {
  double worst = 0;
  for (int f = 0; f < b.frame_count && f * frames_a_per_b < a.frame_count; ++f)
    for (std::size_t p = 0; p < a.point_count(); ++p)
      for (int k = 0; k < 3; ++k)
        worst = std::max(
            worst, std::abs(a.frame(f * frames_a_per_b)[p * 3 + k] * scale -
                            b.frame(f)[p * 3 + k]));
  return worst;
}

TEST(Rewrite, WarpKnotsMapBothWays) {
  const WarpKnots k = {{0, 0}, {13, 10}, {21, 20}};
  EXPECT_DOUBLE_EQ(SourceTime(k, 6.5), 5);
  EXPECT_DOUBLE_EQ(SourceTime(k, 17), 15);
  EXPECT_DOUBLE_EQ(SourceTime(k, 30), 20);  // held after the last knot
  for (double s : {0.0, 3.0, 10.0, 14.5, 20.0})
    EXPECT_NEAR(SourceTime(k, CopyTime(k, s)), s, 1e-12);
  // A hold: the copy shows source time 4 from 4 s to 6 s.
  const WarpKnots hold = {{0, 0}, {4, 4}, {6, 4}, {10, 8}};
  EXPECT_DOUBLE_EQ(SourceTime(hold, 5), 4);
  EXPECT_DOUBLE_EQ(CopyTime(hold, 4), 4);
  EXPECT_DOUBLE_EQ(CopyTime(hold, 6), 8);
}

TEST(Rewrite, IdentityCopyReadsAsTheSource) {
  const std::string src = Dance(5, 30);
  std::string error;
  const std::string copy = RewriteBvh(src, RewriteOptions{}, &error);
  ASSERT_FALSE(copy.empty()) << error;
  const Motion a = Read(src), b = Read(copy);
  ASSERT_EQ(a.frame_count, b.frame_count);
  EXPECT_LT(MaxGap(a, b), 1e-3);
}

TEST(Rewrite, ResampledCopyAtTwiceTheRateHoldsTheSourceFrames) {
  const std::string src = Dance(5, 30);
  RewriteOptions o;
  o.fps = 60;
  std::string error;
  const Motion a = Read(src), b = Read(RewriteBvh(src, o, &error));
  EXPECT_EQ(b.frame_count, 2 * (a.frame_count - 1) + 1);
  EXPECT_DOUBLE_EQ(b.fps, 60);
  // Every second frame of the copy is a source frame.
  Motion even = b;
  even.frame_count = a.frame_count;
  for (int f = 0; f < a.frame_count; ++f)
    std::copy(b.frame(2 * f), b.frame(2 * f) + b.point_count() * 3,
              even.positions.begin() + f * b.point_count() * 3);
  EXPECT_LT(MaxGap(a, even), 1e-3);
}

TEST(Rewrite, SlowedCopyShowsTheSourceLater) {
  const std::string src = Dance(10, 30);
  RewriteOptions o;
  o.knots = {{0, 0}, {13, 10}};  // 1.3x slower throughout
  std::string error;
  const Motion a = Read(src), b = Read(RewriteBvh(src, o, &error));
  EXPECT_EQ(b.frame_count, 13 * 30 + 1);
  // Copy frame 39 (1.3 s) shows source frame 30 (1.0 s).
  double worst = 0;
  for (std::size_t k = 0; k < a.point_count() * 3; ++k)
    worst = std::max(worst, std::abs(a.frame(30)[k] - b.frame(39)[k]));
  EXPECT_LT(worst, 1e-3);
}

TEST(Rewrite, MovedTurnedScaledCopyKeepsTheBodyShape) {
  const std::string src = Dance(4, 30);
  RewriteOptions o;
  o.scale = 2;
  o.yaw_deg = 90;
  o.offset = {100, 0, -50};
  std::string error;
  const Motion a = Read(src), b = Read(RewriteBvh(src, o, &error));
  ASSERT_EQ(a.frame_count, b.frame_count);
  // Every point: 2x, turned 90 degrees about +y, then moved.
  double worst = 0;
  for (int f = 0; f < a.frame_count; ++f)
    for (std::size_t p = 0; p < a.point_count(); ++p) {
      const double* q = a.frame(f) + p * 3;
      const double* r = b.frame(f) + p * 3;
      // R_y(90): (x, y, z) -> (z, y, -x).
      const double want[3] = {2 * q[2] + 100, 2 * q[1], -2 * q[0] - 50};
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst, std::abs(want[k] - r[k]));
    }
  EXPECT_LT(worst, 1e-2);
}

TEST(Rewrite, BadSourceSaysWhy) {
  std::string error;
  EXPECT_EQ(
      RewriteBvh("HIERARCHY\nROOT Hips\n{\n}\n", RewriteOptions{}, &error), "");
  EXPECT_NE(error.find("MOTION"), std::string::npos) << error;
  std::string src = Dance(1, 30);
  src += "1 2 3\n";
  EXPECT_EQ(RewriteBvh(src, RewriteOptions{}, &error), "");
  EXPECT_NE(error.find("values for"), std::string::npos) << error;
}

TEST(Rewrite, DanceIsDefinedInSeconds) {
  // The same dance at 30 and 60 fps shows the same body at the same time.
  const Motion a = Read(Dance(3, 30)), b = Read(Dance(3, 60));
  EXPECT_LT(MaxGap(b, a, 2), 1e-3);
}

}  // namespace
}  // namespace kinesphere
