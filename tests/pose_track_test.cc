// The 10 fps rows of a take: each row is the context descriptor of its
// frame, at any frame rate and across gaps; the mean is the rows' mean.
#include "kinesphere/pose_track.h"

#include <cmath>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/read.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

Motion Dance(double fps, double seconds) {
  synth::SynthOptions o;
  o.dance = true;
  o.fps = fps;
  o.frames = static_cast<int>(seconds * fps);
  o.seed = 7;
  Result<Motion> m = ReadMotionFromBuffer("dance.bvh", synth::SynthesizeBvh(o));
  EXPECT_TRUE(m.ok()) << m.status().message();
  return std::move(m).value();
}

// Every row equals FrameDescriptor of its frame, and the rows are the frames
// k s that have a descriptor.
void ExpectRowsAreDescriptors(const Motion& m, const PoseTrack& t) {
  const SkeletonMap map = MapSkeleton(m.point_names).value();
  std::vector<int> want;
  for (int f = 0; f < m.frame_count; f += t.step) {
    // Rows are of whole bodies (a partial descriptor has no row).
    Result<std::vector<float>> d = FrameDescriptor(m, map, f);
    if (d.ok() && BoneMaskOf(d->data(), d->size()) == kAllBones)
      want.push_back(f);
  }
  ASSERT_EQ(t.size(), want.size());
  std::vector<float> row(kDescriptorDim);
  for (std::size_t r = 0; r < t.size(); ++r) {
    ASSERT_EQ(t.RowFrame(r), want[r]);
    TrackRow(t, r, row.data());
    const std::vector<float> d = FrameDescriptor(m, map, want[r]).value();
    for (int a = 0; a < kDescriptorDim; ++a)
      ASSERT_NEAR(row[a], d[a], 2e-6) << "row " << r << " component " << a;
  }
}

TEST(PoseTrack, RowStepIsATenthOfASecond) {
  EXPECT_EQ(RowStep(120), 12);
  EXPECT_EQ(RowStep(30), 3);
  EXPECT_EQ(RowStep(24), 2);
  EXPECT_EQ(RowStep(25), 3);
  EXPECT_EQ(RowStep(5), 1);
  EXPECT_EQ(RowStep(0.5), 1);
}

TEST(PoseTrack, RowsAreTheContextDescriptorsAtTenFps) {
  for (double fps : {30.0, 120.0}) {
    const Motion m = Dance(fps, 4.0);
    const SkeletonMap map = MapSkeleton(m.point_names).value();
    const PoseTrack t = MakePoseTrack(m, map);
    EXPECT_EQ(t.step, RowStep(fps));
    ExpectRowsAreDescriptors(m, t);
    // round(0.7 fps) is a multiple of s: the context frames are row frames
    // (and the last frame, where the context is clamped).
    EXPECT_LE(t.frames.size(), t.size() + 1) << fps;
  }
}

TEST(PoseTrack, ARateWhoseContextIsNotARowFrameKeepsMorePoses) {
  const Motion m = Dance(24, 3.0);  // s = 2, d = 17
  const PoseTrack t = MakePoseTrack(m, MapSkeleton(m.point_names).value());
  ExpectRowsAreDescriptors(m, t);
  EXPECT_GT(t.frames.size(), t.size() + 1);
}

TEST(PoseTrack, FramesWithoutADescriptorAreSkippedAndContextWalksBack) {
  Motion m = Dance(30, 3.0);
  const std::size_t P = m.point_count();
  m.present.assign(static_cast<std::size_t>(m.frame_count) * P, 1);
  // The head is missing in frames 20..40: rows at 21 .. 39 have no
  // descriptor, and the context of rows near them walks back.
  const SkeletonMap map = MapSkeleton(m.point_names).value();
  const int head = map.points[static_cast<int>(CanonicalJoint::kHead)][0];
  for (int f = 20; f <= 40; ++f) m.present[f * P + head] = 0;
  const PoseTrack t = MakePoseTrack(m, map);
  ExpectRowsAreDescriptors(m, t);
  for (std::size_t r = 0; r < t.size(); ++r) {
    EXPECT_FALSE(t.RowFrame(r) >= 20 && t.RowFrame(r) <= 40);
  }
}

TEST(PoseTrack, TheMeanIsTheMeanOfTheRows) {
  const Motion m = Dance(30, 2.0);
  const PoseTrack t = MakePoseTrack(m, MapSkeleton(m.point_names).value());
  const std::vector<float> rows = TrackRows(t);
  ASSERT_EQ(t.mean.size(), static_cast<std::size_t>(kDescriptorDim));
  for (int a = 0; a < kDescriptorDim; a += 17) {
    double s = 0;
    for (std::size_t r = 0; r < t.size(); ++r)
      s += rows[r * kDescriptorDim + a];
    EXPECT_NEAR(t.mean[a], s / t.size(), 1e-6);
  }
  EXPECT_TRUE(RowsMean(rows.data(), 0).empty());
}

TEST(PoseTrack, ATakeWithoutFramesHasNoRows) {
  Motion m = Dance(30, 1.0);
  const SkeletonMap map = MapSkeleton(m.point_names).value();
  m.frame_count = 0;
  m.positions.clear();
  const PoseTrack t = MakePoseTrack(m, map);
  EXPECT_EQ(t.size(), 0u);
  EXPECT_TRUE(t.mean.empty());
}

}  // namespace
}  // namespace kinesphere
