// BlobCodec: the catalog's compact blob encodings (src/store/blob_codec.h).
#include "store/blob_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace kinesphere::internal {
namespace {

const float kNaNf = std::numeric_limits<float>::quiet_NaN();

TEST(BlobCodec, CurveIsFloat32PerFrameWithNan) {
  VolumeCurve c;
  c.volume_l = {100.25, std::nan(""), 3.0};
  c.area_m2 = {0.5, std::nan(""), 0.125};
  c.height_m = {1.6, std::nan(""), 1.75};
  const std::string b = PackCurve(c);
  ASSERT_EQ(b.size(), 36u);
  VolumeCurve d;
  ASSERT_TRUE(UnpackCurve(b.data(), b.size(), &d).ok());
  ASSERT_EQ(d.volume_l.size(), 3u);
  EXPECT_EQ(d.volume_l[0], 100.25);
  EXPECT_EQ(d.height_m[0], static_cast<double>(1.6f));
  EXPECT_TRUE(std::isnan(d.volume_l[1]) && std::isnan(d.area_m2[1]) &&
              std::isnan(d.height_m[1]));
  EXPECT_EQ(d.area_m2[2], 0.125);
  EXPECT_FALSE(UnpackCurve(b.data(), 35, &d).ok());
  VolumeCurve empty;
  EXPECT_TRUE(PackCurve(empty).empty());
}

TEST(BlobCodec, PointsRoundTripWithinTheStatedBound) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> pts;
  for (int p = 0; p < 40; ++p) {
    pts.push_back(12.0f + 0.4f * u(rng));  // far from the origin
    pts.push_back(0.9f + 0.9f * u(rng));
    pts.push_back(-3.0f + 0.3f * u(rng));
  }
  pts[3 * 7 + 1] = kNaNf;
  const std::string b = PackPoints(pts);
  EXPECT_EQ(b.size(), 24u + 6 * 40);
  std::vector<float> back;
  ASSERT_TRUE(UnpackPoints(b.data(), b.size(), &back).ok());
  ASSERT_EQ(back.size(), pts.size());
  const double half_range[3] = {0.4, 0.9, 0.3};
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (std::isnan(pts[i])) {
      EXPECT_TRUE(std::isnan(back[i])) << i;
      continue;
    }
    // 1/65534 of half the range, plus float32 rounding of the value.
    EXPECT_NEAR(back[i], pts[i],
                half_range[i % 3] / 65534 * 1.01 + 1e-6 * std::abs(pts[i]))
        << i;
  }
}

TEST(BlobCodec, PointsEdgeCases) {
  std::vector<float> out = {1, 2, 3};
  EXPECT_TRUE(PackPoints({}).empty());
  ASSERT_TRUE(UnpackPoints(nullptr, 0, &out).ok());
  EXPECT_TRUE(out.empty());  // not stored
  // One point: zero range, exact.
  const std::string one = PackPoints({0.5f, -1.25f, 7.0f});
  ASSERT_TRUE(UnpackPoints(one.data(), one.size(), &out).ok());
  EXPECT_EQ(out, (std::vector<float>{0.5f, -1.25f, 7.0f}));
  // Every point missing.
  const std::string none = PackPoints({kNaNf, kNaNf, kNaNf});
  ASSERT_TRUE(UnpackPoints(none.data(), none.size(), &out).ok());
  ASSERT_EQ(out.size(), 3u);
  for (float f : out) EXPECT_TRUE(std::isnan(f));
  EXPECT_FALSE(UnpackPoints(none.data(), none.size() - 1, &out).ok());
}

TEST(BlobCodec, DescriptorRoundTripWithinTheStatedBound) {
  std::vector<float> v;
  for (int i = 0; i < 153; ++i)
    v.push_back(0.577f * std::sin(0.37f * static_cast<float>(i)));
  const std::string b = PackDescriptor(v.data(), v.size());
  EXPECT_EQ(b.size(), 4u + 2 * 153);
  ASSERT_EQ(PackedDescriptorDim(b.size()), 153);
  std::vector<float> back(153);
  UnpackDescriptor(b.data(), b.size(), back.data());
  double sq = 0;
  for (int i = 0; i < 153; ++i) {
    EXPECT_NEAR(back[i], v[i], 0.577 / 65534 * 1.01) << i;
    sq += (back[i] - v[i]) * (back[i] - v[i]);
  }
  EXPECT_LT(std::sqrt(sq), 1e-4);  // the distance it adds
  EXPECT_TRUE(PackDescriptor(v.data(), 0).empty());
  EXPECT_EQ(PackedDescriptorDim(0), -1);
  EXPECT_EQ(PackedDescriptorDim(7), -1);
  // All zeros: exact.
  const std::vector<float> zeros(5, 0.0f);
  const std::string z = PackDescriptor(zeros.data(), zeros.size());
  std::vector<float> zb(5, 1.0f);
  UnpackDescriptor(z.data(), z.size(), zb.data());
  EXPECT_EQ(zb, zeros);
}

}  // namespace
}  // namespace kinesphere::internal
