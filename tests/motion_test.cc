// Unit and up-axis names, parsing and the y-up conversion of motion.h.
#include "kinesphere/motion.h"

#include <gtest/gtest.h>

#include <array>
#include <string>

namespace kinesphere {
namespace {

TEST(Motion, UnitNamesRoundTripAndMetres) {
  for (Unit u : {Unit::kMillimetre, Unit::kCentimetre, Unit::kMetre,
                 Unit::kInch, Unit::kCmu}) {
    EXPECT_EQ(ParseUnit(UnitName(u)), u) << UnitName(u);
  }
  EXPECT_EQ(ParseUnit("Millimeters"), Unit::kMillimetre);
  EXPECT_EQ(ParseUnit("INCHES"), Unit::kInch);
  EXPECT_FALSE(ParseUnit("furlong").has_value());
  EXPECT_FALSE(ParseUnit("").has_value());
  EXPECT_DOUBLE_EQ(MetresPer(Unit::kMillimetre), 0.001);
  EXPECT_DOUBLE_EQ(MetresPer(Unit::kInch), 0.0254);
  EXPECT_NEAR(MetresPer(Unit::kCmu), 0.056444, 1e-6);
}

TEST(Motion, UpAxisNamesRoundTrip) {
  for (UpAxis a : {UpAxis::kY, UpAxis::kZ, UpAxis::kX}) {
    EXPECT_EQ(ParseUpAxis(UpAxisName(a)), a) << UpAxisName(a);
    EXPECT_EQ(ParseUpAxis("+" + std::string(UpAxisName(a))), a);
  }
  EXPECT_EQ(ParseUpAxis("Z"), UpAxis::kZ);
  EXPECT_FALSE(ParseUpAxis("w").has_value());
  EXPECT_FALSE(ParseUpAxis("-y").has_value());
  EXPECT_EQ(UpIndex(UpAxis::kX), 0);
  EXPECT_EQ(UpIndex(UpAxis::kY), 1);
  EXPECT_EQ(UpIndex(UpAxis::kZ), 2);
}

double Det(const std::array<std::array<double, 3>, 3>& m) {
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// ToYUp is a proper rotation (no mirror: a left hand stays a left hand) that
// takes the up axis to +y.
TEST(Motion, ToYUpIsAProperRotationTakingUpToY) {
  for (UpAxis a : {UpAxis::kY, UpAxis::kZ, UpAxis::kX}) {
    std::array<std::array<double, 3>, 3> cols;
    for (int i = 0; i < 3; ++i) {
      std::array<double, 3> e{0, 0, 0};
      e[i] = 1;
      cols[i] = ToYUp(e, a);
    }
    EXPECT_DOUBLE_EQ(Det(cols), 1.0) << UpAxisName(a);
    const std::array<double, 3> up = cols[UpIndex(a)];
    EXPECT_EQ(up, (std::array<double, 3>{0, 1, 0})) << UpAxisName(a);
  }
  EXPECT_EQ(ToYUp({1, 2, 3}, UpAxis::kY), (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(ToYUp({1, 2, 3}, UpAxis::kZ), (std::array<double, 3>{1, 3, -2}));
  EXPECT_EQ(ToYUp({1, 2, 3}, UpAxis::kX), (std::array<double, 3>{-2, 1, 3}));
}

}  // namespace
}  // namespace kinesphere
