// The 10 fps rows of a take: each row is the context descriptor of its
// frame, at any frame rate and across gaps; the mean is the rows' mean.
#include "kinesphere/pose_track.h"

#include <bitset>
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

// Every row equals FrameDescriptor of its frame (a partial one too, with
// its bone mask), and the rows are the frames k s that have a descriptor.
void ExpectRowsAreDescriptors(const Motion& m, const PoseTrack& t) {
  const SkeletonMap map = MapSkeleton(m.point_names).value();
  std::vector<int> want;
  for (int f = 0; f < m.frame_count; f += t.step)
    if (FrameDescriptor(m, map, f).ok()) want.push_back(f);
  ASSERT_EQ(t.size(), want.size());
  std::vector<float> row(kDescriptorDim);
  for (std::size_t r = 0; r < t.size(); ++r) {
    ASSERT_EQ(t.RowFrame(r), want[r]);
    TrackRow(t, r, row.data());
    const std::vector<float> d = FrameDescriptor(m, map, want[r]).value();
    for (int a = 0; a < kDescriptorDim; ++a)
      ASSERT_NEAR(row[a], d[a], 2e-6) << "row " << r << " component " << a;
    ASSERT_EQ(BoneMaskOf(row.data(), row.size()),
              BoneMaskOf(d.data(), d.size()))
        << "row " << r;
  }
}

// `m` with canonical joint `j`'s point missing in frames [from, to].
void Drop(Motion* m, const SkeletonMap& map, CanonicalJoint j, int from,
          int to) {
  const std::size_t P = m->point_count();
  if (m->present.empty())
    m->present.assign(static_cast<std::size_t>(m->frame_count) * P, 1);
  for (int p : map.points[static_cast<int>(j)])
    for (int f = from; f <= to; ++f) m->present[f * P + p] = 0;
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
  // The head, both wrists and both toes (5 bones, more than
  // kMaxMissingBones) are missing in frames 20..40: rows at 21 .. 39 have
  // no descriptor, and the context of rows near them walks back.
  const SkeletonMap map = MapSkeleton(m.point_names).value();
  using J = CanonicalJoint;
  for (J j :
       {J::kHead, J::kLeftWrist, J::kRightWrist, J::kLeftToe, J::kRightToe})
    Drop(&m, map, j, 20, 40);
  const PoseTrack t = MakePoseTrack(m, map);
  ExpectRowsAreDescriptors(m, t);
  for (std::size_t r = 0; r < t.size(); ++r) {
    EXPECT_FALSE(t.RowFrame(r) >= 20 && t.RowFrame(r) <= 40);
  }
}

// Regression (issue 22): rows were of whole bodies only, so a take with a
// marker missing throughout had no rows, and similar's re-rank by movement
// put it after every take with rows, its original too.
TEST(PoseTrack, FramesMissingABoneArePartialRows) {
  Motion m = Dance(30, 3.0);
  const SkeletonMap map = MapSkeleton(m.point_names).value();
  // The left wrist throughout, the right one in frames 20..40: every row
  // partial, those at 21..39 two bones short, and their neighbours' context
  // walks back past the frames without the right wrist.
  Drop(&m, map, CanonicalJoint::kLeftWrist, 0, m.frame_count - 1);
  Drop(&m, map, CanonicalJoint::kRightWrist, 20, 40);
  const PoseTrack t = MakePoseTrack(m, map);
  ASSERT_EQ(t.size(), static_cast<std::size_t>((m.frame_count + 2) / 3));
  ExpectRowsAreDescriptors(m, t);
  std::vector<float> row(kDescriptorDim);
  for (std::size_t r = 0; r < t.size(); ++r) {
    TrackRow(t, r, row.data());
    const int f = t.RowFrame(r);
    EXPECT_EQ(kBoneCount -
                  std::bitset<32>(BoneMaskOf(row.data(), row.size())).count(),
              f >= 20 && f <= 40 ? 2u : 1u)
        << f;
  }
}

// A missing bone does not pull the mean toward 0: each bone's mean is over
// the rows that have it.
TEST(PoseTrack, TheMeanOfABoneIsOverTheRowsThatHaveIt) {
  Motion m = Dance(30, 3.0);
  const SkeletonMap map = MapSkeleton(m.point_names).value();
  const PoseTrack whole = MakePoseTrack(m, map);
  Drop(&m, map, CanonicalJoint::kRightWrist, 20, 40);
  const PoseTrack t = MakePoseTrack(m, map);
  const std::vector<float> rows = TrackRows(t);
  ASSERT_EQ(t.mean.size(), static_cast<std::size_t>(kDescriptorDim));
  int checked = 0;
  for (int a = 0; a < kDescriptorDim; ++a) {
    double s = 0;
    int n = 0;
    for (std::size_t r = 0; r < t.size(); ++r) {
      const float* x = rows.data() + r * kDescriptorDim;
      if ((BoneMaskOf(x, kDescriptorDim) >> (a % kPoseDim / 3) & 1u) == 0)
        continue;
      s += x[a];
      ++n;
    }
    ASSERT_GT(n, 0);
    EXPECT_NEAR(t.mean[a], s / n, 1e-6) << a;
    checked += n < static_cast<int>(t.size());
  }
  EXPECT_EQ(checked, 9);  // one bone, three samples, three values
  // A bone present throughout has the whole take's mean in the rows'
  // centres (their context poses walk back near the gap).
  EXPECT_NEAR(t.mean[kPoseDim], whole.mean[kPoseDim], 1e-6);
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
