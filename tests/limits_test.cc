// Tests of the take memory budget and the frame-rate range
// (src/formats/limits.cc) that every reader applies.
#include "formats/limits.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace kinesphere::internal {
namespace {

TEST(Limits, TheTakeBudgetIsSixteenMebibytesPlusSixtyFourPerByteAtMostFourGib) {
  EXPECT_EQ(TakeMemoryLimit(0), std::uint64_t{16} << 20);
  EXPECT_EQ(TakeMemoryLimit(1000), (std::uint64_t{16} << 20) + 64000);
  EXPECT_EQ(TakeMemoryLimit(std::uint64_t{1} << 40), std::uint64_t{4} << 30);
  const std::uint64_t edge = ((std::uint64_t{4} << 30) - (16 << 20)) / 64;
  EXPECT_LE(TakeMemoryLimit(edge - 1), std::uint64_t{4} << 30);
  EXPECT_EQ(TakeMemoryLimit(edge), std::uint64_t{4} << 30);
  ReadLimits limits;
  EXPECT_EQ(limits.For(1000), TakeMemoryLimit(1000));
  limits.max_take_bytes = 5;
  EXPECT_EQ(limits.For(1000), 5u);
}

TEST(Limits, FramesThatFitCountPointsPresenceAndPerFrameValues) {
  EXPECT_DOUBLE_EQ(TakeBytesPerFrame(2), 2 * 25.0 + 64);
  EXPECT_DOUBLE_EQ(TakeBytesPerFrame(2, 16), 2 * 25.0 + 64 + 16);
  EXPECT_EQ(MaxTakeFrames(2, 114 * 3), 3u);
  EXPECT_EQ(MaxTakeFrames(2, 114 * 3 - 1), 2u);
  // 20,000 points in the default budget of a 1 MB file: ~160 frames.
  EXPECT_LT(MaxTakeFrames(20000, TakeMemoryLimit(1000000)), 200u);
}

TEST(Limits, TakeTooLargeNamesWhereWhatAndTheRule) {
  const Status st =
      TakeTooLarge("f.trc:9:1", 100000, 32, TakeMemoryLimit(1000), 1000);
  EXPECT_EQ(st.code(), Status::Code::kCorrupt);
  EXPECT_EQ(st.message(),
            "f.trc:9:1: too large for memory: 100000 points x more than 32 "
            "frames need more than the 16.8 MB a take of this 1.0 kB file may "
            "use (16 MiB + 64 bytes per byte of file, at most 4 GiB)");
  // An explicit budget does not quote the default rule.
  EXPECT_EQ(TakeTooLarge("f", 1, 1, 500, 1000).message().find("16 MiB"),
            std::string::npos);
}

TEST(Limits, FrameRatesFromATenthOfAHertzToAHundredKilohertz) {
  EXPECT_TRUE(CheckFrameRate("f", kMinFps, "rate").ok());
  EXPECT_TRUE(CheckFrameRate("f", kMaxFps, "rate").ok());
  EXPECT_TRUE(CheckFrameRate("f", 120, "rate").ok());
  for (double bad : {0.0, 0.0999, 100000.5, 1e300, -30.0, 2.4e-41}) {
    const Status st = CheckFrameRate("f.bvh:13:13", bad, "Frame Time '1'");
    EXPECT_FALSE(st.ok()) << bad;
    EXPECT_EQ(st.message().rfind("f.bvh:13:13: Frame Time '1' gives ", 0), 0u)
        << st.message();
  }
  EXPECT_FALSE(CheckFrameRate("f", std::nan(""), "rate").ok());
  EXPECT_FALSE(
      CheckFrameRate("f", std::numeric_limits<double>::infinity(), "r").ok());
}

}  // namespace
}  // namespace kinesphere::internal
