// The packed pose track: rows rebuilt from the blob within 5e-3 of the
// descriptors (distances within 0.01), and damaged blobs refused, never
// read past.
#include "store/track_codec.h"

#include <cmath>
#include <string>
#include <vector>

#include "kinesphere/read.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

PoseTrack DanceTrack(double fps) {
  synth::SynthOptions o;
  o.dance = true;
  o.fps = fps;
  o.frames = static_cast<int>(3 * fps);
  Motion m = ReadMotionFromBuffer("d.bvh", synth::SynthesizeBvh(o)).value();
  return MakePoseTrack(m, MapSkeleton(m.point_names).value());
}

TEST(TrackCodec, RebuiltRowsAreWithinTheBound) {
  for (double fps : {30.0, 24.0, 120.0}) {
    const PoseTrack t = DanceTrack(fps);
    const std::string blob = PackTrack(t);
    PoseTrack back;
    ASSERT_TRUE(UnpackTrack(blob.data(), blob.size(), &back).ok());
    EXPECT_EQ(back.step, t.step);
    EXPECT_EQ(back.frames, t.frames);
    ASSERT_EQ(back.size(), t.size());
    const std::vector<float> a = TrackRows(t), b = TrackRows(back);
    float worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      worst = std::max(worst, std::fabs(a[i] - b[i]));
    EXPECT_LT(worst, 5e-3) << fps;
    EXPECT_GT(worst, 0) << "quantised, so not bit-identical";
    // Distances between rows move by less than 0.01.
    double worst_distance = 0;
    for (std::size_t i = 0; i + 5 < t.size(); i += 3) {
      const auto d = [&](const std::vector<float>& v) {
        double s = 0;
        for (int k = 0; k < kDescriptorDim; ++k) {
          const double e =
              v[i * kDescriptorDim + k] - v[(i + 5) * kDescriptorDim + k];
          s += e * e;
        }
        return std::sqrt(s);
      };
      worst_distance = std::max(worst_distance, std::fabs(d(a) - d(b)));
    }
    EXPECT_LT(worst_distance, 0.01) << fps;
    // About 42 bytes a row at 30 fps, plus the rows of the first and last
    // 0.7 s, whose context is clamped (9 bytes more each).
    if (fps == 30) EXPECT_LT(blob.size(), 42 * t.size() + 14 * 9 + 16);
  }
}

TEST(TrackCodec, ZeroBonesAndAnEmptyTrackRoundTrip) {
  PoseTrack t;
  t.step = 3;
  t.frames = {0};
  t.headings = {-3.0f};
  t.poses.assign(kPoseDim, 0.f);
  t.poses[3] = 1;  // bone 1 along +x (weight 0.5 gives 0.5)
  t.poses[3] = 0.5f;
  t.poses[10] = -1;  // bone 3 along -y
  t.rows = {{0, 0, 0}};
  const std::string blob = PackTrack(t);
  PoseTrack back;
  ASSERT_TRUE(UnpackTrack(blob.data(), blob.size(), &back).ok());
  for (int a = 0; a < kPoseDim; ++a)
    EXPECT_NEAR(back.poses[a], t.poses[a], 5e-3);
  EXPECT_NEAR(back.headings[0], -3.0, 1e-4);
  const std::string empty = PackTrack(PoseTrack{7, {}, {}, {}, {}, {}});
  ASSERT_TRUE(UnpackTrack(empty.data(), empty.size(), &back).ok());
  EXPECT_EQ(back.step, 7);
  EXPECT_EQ(back.size(), 0u);
}

TEST(TrackCodec, DamagedBlobsAreRefused) {
  const PoseTrack t = DanceTrack(30);
  const std::string blob = PackTrack(t);
  PoseTrack back;
  // Every truncation fails (no read past the end).
  for (std::size_t n = 0; n < blob.size(); n += 1 + n / 7)
    EXPECT_FALSE(UnpackTrack(blob.data(), n, &back).ok()) << n;
  std::string longer = blob + "x";
  EXPECT_FALSE(UnpackTrack(longer.data(), longer.size(), &back).ok());
  std::string format = blob;
  format[0] = 2;
  const Status st = UnpackTrack(format.data(), format.size(), &back);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("unknown format 2"), std::string::npos);
  // Counts the blob cannot hold are refused before allocating.
  std::string huge = std::string(1, 1) + "\x03\xff\xff\xff\xff\x0f\x01";
  EXPECT_FALSE(UnpackTrack(huge.data(), huge.size(), &back).ok());
  // A row naming a pose past the end, and a row of an unknown kind.
  const std::string past = PackTrack(
      PoseTrack{3, {0}, std::vector<float>(kPoseDim), {0.f}, {{0, 0, 1}}, {}});
  EXPECT_NE(UnpackTrack(past.data(), past.size(), &back)
                .message()
                .find("out of range"),
            std::string::npos);
  std::string kind = PackTrack(
      PoseTrack{3, {0}, std::vector<float>(kPoseDim), {0.f}, {{0, 0, 0}}, {}});
  kind.back() = 4;
  EXPECT_NE(UnpackTrack(kind.data(), kind.size(), &back)
                .message()
                .find("unknown kind 4"),
            std::string::npos);
}

TEST(TrackCodec, MeansRoundTripWithinHalfAStep) {
  std::vector<float> mean(kDescriptorDim);
  for (int a = 0; a < kDescriptorDim; ++a) mean[a] = 0.001f * a - 0.07f;
  const std::string blob = PackMean(mean);
  EXPECT_EQ(blob.size(), 4u + 2 * kDescriptorDim);
  std::vector<float> back;
  ASSERT_TRUE(UnpackMean(blob.data(), blob.size(), &back).ok());
  ASSERT_EQ(back.size(), mean.size());
  for (int a = 0; a < kDescriptorDim; ++a)
    EXPECT_NEAR(back[a], mean[a], 0.083 / 65534 * 1.01);
  ASSERT_TRUE(UnpackMean("", 0, &back).ok());
  EXPECT_TRUE(back.empty());
  EXPECT_FALSE(UnpackMean(blob.data(), 11, &back).ok());
}

}  // namespace
}  // namespace kinesphere::internal
