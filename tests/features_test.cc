// Tests of the comparison's per-frame features (src/compare/features.cc).
#include "compare/features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/read.h"
#include "synth/synth.h"

namespace kinesphere::internal {
namespace {

Motion Read(const std::string& bvh) {
  Result<Motion> m = ReadMotionFromBuffer("x.bvh", bvh);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return m.ok() ? std::move(m).value() : Motion{};
}

std::string Dance(int frames, double fps) {
  synth::SynthOptions o;
  o.dance = true;
  o.fps = fps;
  o.frames = frames;
  return synth::SynthesizeBvh(o);
}

TEST(Features, PoseFeatureIsTheSinglePoseDescriptorAndIgnoresPlacement) {
  const std::string src = Dance(61, 30);
  synth::RewriteOptions o;
  o.scale = 0.8;
  o.yaw_deg = 120;
  o.offset = {300, 0, 40};
  std::string error;
  const Motion a = Read(src), b = Read(synth::RewriteBvh(src, o, &error));
  Result<std::vector<std::vector<float>>> fa = FramePoseFeatures(a);
  Result<std::vector<std::vector<float>>> fb = FramePoseFeatures(b);
  ASSERT_TRUE(fa.ok()) << fa.status().message();
  ASSERT_TRUE(fb.ok()) << fb.status().message();
  ASSERT_EQ(fa->size(), 61u);
  Result<SkeletonMap> map = MapSkeleton(a.point_names);
  ASSERT_TRUE(map.ok());
  Result<std::vector<float>> d30 = FrameDescriptor(a, *map, 30);
  ASSERT_TRUE(d30.ok());
  EXPECT_EQ((*fa)[30].size(), static_cast<std::size_t>(kPoseDim));
  EXPECT_LT(DescriptorDistance((*fa)[30], SinglePoseOf(*d30)), 1e-5);
  for (int f = 0; f < 61; ++f)
    EXPECT_LT(DescriptorDistance((*fa)[f], (*fb)[f]), 1e-3) << f;
}

TEST(Features, UnmappedSkeletonFails) {
  Motion m;
  m.fps = 30;
  m.frame_count = 2;
  m.point_names = {"a", "b", "c"};
  m.positions.assign(2 * 3 * 3, 0.0);
  EXPECT_FALSE(FramePoseFeatures(m).ok());
}

TEST(Features, ResampleInterpolatesPoseAndNormalisesVolume) {
  // 5 frames at 10 fps (0.4 s) -> 30 Hz: 13 samples.
  std::vector<std::vector<float>> pose = {{0}, {1}, {}, {3}, {4}};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> vol = {10, 20, nan, 40, 50};
  const FeatureTrack t = ResampleTake(pose, vol, 10, 30);
  ASSERT_EQ(t.n, 13);
  ASSERT_EQ(t.dim, 1);
  EXPECT_NEAR(t.pose[3], 1, 1e-6);  // 0.1 s = frame 1
  EXPECT_NEAR(t.pose[1], 1 / 3.0, 1e-6);
  // Frame 2 had no pose: its nearer measured neighbour (the earlier one on
  // a tie) stands in.
  EXPECT_NEAR(t.pose[6], 1, 1e-6);
  // Volume: the gap filled linearly (30), then (V - median) / IQR of the
  // measured frames {10, 20, 40, 50}: median 30, IQR 42.5 - 17.5 = 25.
  EXPECT_TRUE(t.has_volume);
  EXPECT_NEAR(t.volume[0], -0.8, 1e-6);
  EXPECT_NEAR(t.volume[6], 0, 1e-6);
  EXPECT_NEAR(t.volume[12], 0.8, 1e-6);
}

TEST(Features, StillEndsAreFoundAndCapped) {
  FeatureTrack t;
  t.rate_hz = 30;
  t.dim = 1;
  // 60 still samples, 120 moving, 30 still.
  for (int k = 0; k < 210; ++k) {
    const double x = k < 60    ? 0
                     : k < 180 ? std::sin((k - 60) / 5.0)
                               : std::sin(120 / 5.0);
    t.pose.push_back(static_cast<float>(x));
  }
  t.n = 210;
  t.volume.assign(t.n, 0);
  const StillEnds e = FindStillEnds(t, 0.1, 0.4, 0.2);
  EXPECT_NEAR(e.lead, 60, 4);
  EXPECT_NEAR(e.tail, 30, 4);
  const StillEnds capped = FindStillEnds(t, 0.1, 0.1, 0.2);
  EXPECT_EQ(capped.lead, 21);
  EXPECT_EQ(capped.tail, 21);
}

}  // namespace
}  // namespace kinesphere::internal
