// Tests of FindExtrema (src/keyframes/extrema.cc): the semantics of
// scipy.signal.find_peaks and peak_prominences, on cases whose answers are
// known from scipy.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "kinesphere/keyframes.h"

namespace kinesphere {
namespace {

std::vector<int> Frames(const std::vector<Extremum>& e, ExtremumKind kind) {
  std::vector<int> f;
  for (const auto& x : e)
    if (x.kind == kind) f.push_back(x.frame);
  return f;
}

TEST(Extrema, StrictNeighboursAndEndsNeverCount) {
  // find_peaks([3, 1, 2, 1, 3]) -> [2]; minima of it -> [1, 3].
  auto e = FindExtrema({3, 1, 2, 1, 3});
  EXPECT_EQ(Frames(e, ExtremumKind::kMax), (std::vector<int>{2}));
  EXPECT_EQ(Frames(e, ExtremumKind::kMin), (std::vector<int>{1, 3}));
  // Monotone: nothing.
  EXPECT_TRUE(FindExtrema({1, 2, 3, 4}).empty());
  EXPECT_TRUE(FindExtrema({}).empty());
  EXPECT_TRUE(FindExtrema({1}).empty());
  EXPECT_TRUE(FindExtrema({1, 2}).empty());
}

TEST(Extrema, PlateauGivesItsMiddleRoundedDown) {
  // find_peaks([0, 1, 1, 0]) -> [1]; [0, 2, 2, 2, 0] -> [2];
  // [0, 5, 5, 5, 5, 0] -> [2].
  EXPECT_EQ(Frames(FindExtrema({0, 1, 1, 0}), ExtremumKind::kMax),
            (std::vector<int>{1}));
  EXPECT_EQ(Frames(FindExtrema({0, 2, 2, 2, 0}), ExtremumKind::kMax),
            (std::vector<int>{2}));
  EXPECT_EQ(Frames(FindExtrema({0, 5, 5, 5, 5, 0}), ExtremumKind::kMax),
            (std::vector<int>{2}));
  // A plateau running into the end is no peak: [0, 1, 1, 1].
  EXPECT_TRUE(Frames(FindExtrema({0, 1, 1, 1}), ExtremumKind::kMax).empty());
  // A shoulder (rise, flat, rise) is no peak.
  EXPECT_TRUE(FindExtrema({0, 1, 1, 2}).empty());
}

TEST(Extrema, ProminencesAsScipy) {
  // x = [0, 3, 1, 4, 0, 2, 0]: peaks [1, 3, 5], peak_prominences -> [2, 4, 2].
  auto e = FindExtrema({0, 3, 1, 4, 0, 2, 0});
  std::vector<double> prom;
  for (const auto& x : e)
    if (x.kind == ExtremumKind::kMax) prom.push_back(x.prominence);
  EXPECT_EQ(prom, (std::vector<double>{2, 4, 2}));
  // Minima of it (peaks of -x at [2, 4]): prominences [2, 2].
  std::vector<double> pmin;
  for (const auto& x : e)
    if (x.kind == ExtremumKind::kMin) pmin.push_back(x.prominence);
  EXPECT_EQ(pmin, (std::vector<double>{2, 2}));
}

TEST(Extrema, NoiseGivesAlternatingExtremaInFrameOrder) {
  std::vector<double> v;
  for (int i = 0; i < 200; ++i)
    v.push_back(std::sin(i * 0.7) + 0.3 * std::sin(i * 2.9));
  auto e = FindExtrema(v);
  ASSERT_GT(e.size(), 10u);
  for (std::size_t i = 1; i < e.size(); ++i) {
    EXPECT_LT(e[i - 1].frame, e[i].frame);
    EXPECT_NE(e[i - 1].kind, e[i].kind) << "two maxima or minima in a row";
  }
  for (const auto& x : e) {
    EXPECT_GT(x.frame, 0);
    EXPECT_LT(x.frame, 199);
    EXPECT_GE(x.prominence, 0);
    EXPECT_EQ(x.value, v[x.frame]);
  }
}

TEST(Extrema, NanFramesSplitTheCurve) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // No extremum on or next to a NaN.
  auto e = FindExtrema({0, 2, nan, 2, 0, 1, 0});
  EXPECT_EQ(Frames(e, ExtremumKind::kMax), (std::vector<int>{5}));
  EXPECT_EQ(Frames(e, ExtremumKind::kMin), (std::vector<int>{4}));
  // The prominence base stops at the NaN: peak 5 (value 1) sees bases 0
  // and 0.
  for (const auto& x : e) EXPECT_EQ(x.prominence, 1.0);
}

}  // namespace
}  // namespace kinesphere
