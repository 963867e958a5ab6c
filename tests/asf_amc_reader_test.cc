// Tests of ReadAmc: forward kinematics of the hand-written chain in
// fixtures/asf_amc against positions computed by hand, the unit / fps
// conventions, and error messages (path:line:col).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "formats/readers.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

using ::kinesphere::testing::HasWarning;

using ::kinesphere::testing::FixturePath;
using ::kinesphere::testing::ReadFile;

Result<Motion> ReadChain() {
  const std::string asf = FixturePath("asf_amc/chain.asf");
  const std::string amc = FixturePath("asf_amc/chain.amc");
  return ReadAmc(amc, ReadFile(amc), asf, ReadFile(asf));
}

void ExpectPoint(const Motion& m, int frame, int point, double x, double y,
                 double z) {
  const double* p = m.frame(frame) + point * 3;
  EXPECT_NEAR(p[0], x, 1e-9) << "frame " << frame << " point " << point;
  EXPECT_NEAR(p[1], y, 1e-9) << "frame " << frame << " point " << point;
  EXPECT_NEAR(p[2], z, 1e-9) << "frame " << frame << " point " << point;
}

TEST(AsfAmcReader, ChainSkeletonAndConventions) {
  Result<Motion> r = ReadChain();
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Motion& m = *r;
  EXPECT_EQ(m.format, "amc");
  EXPECT_DOUBLE_EQ(m.fps, 120.0);
  EXPECT_TRUE(HasWarning(m, "assumed 120 fps"));
  EXPECT_EQ(m.frame_count, 3);
  EXPECT_EQ(m.point_names, (std::vector<std::string>{"root", "spine", "neck",
                                                     "head", "lleg", "rleg"}));
  EXPECT_EQ(m.parents, (std::vector<int>{-1, 0, 1, 2, 0, 0}));
  EXPECT_EQ(m.edges, (std::vector<std::pair<int, int>>{
                         {0, 1}, {1, 2}, {2, 3}, {0, 4}, {0, 5}}));
  EXPECT_EQ(m.unit, Unit::kCmu);  // :units length 0.45
  EXPECT_EQ(m.unit_source, Provenance::kFile);
  EXPECT_EQ(m.up, UpAxis::kY);
  EXPECT_EQ(m.up_source, Provenance::kDefault);
  EXPECT_TRUE(m.present.empty());
  EXPECT_EQ(m.warnings.size(), 1u);
}

// Positions worked out by hand (R = Rz*Ry*Rx for XYZ; L = Lp*C*M*C^-1).
TEST(AsfAmcReader, ChainForwardKinematicsMatchesHandComputation) {
  Result<Motion> r = ReadChain();
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Motion& m = *r;
  // Frame 1: rest pose translated by (1, 2, 3).
  ExpectPoint(m, 0, 0, 1, 2, 3);
  ExpectPoint(m, 0, 1, 1, 4, 3);
  ExpectPoint(m, 0, 2, 1, 5, 3);
  ExpectPoint(m, 0, 3, 1.5, 5, 3);
  ExpectPoint(m, 0, 4, 1, -1, 3);
  ExpectPoint(m, 0, 5, 1, -1, 3);
  // Frame 2: spine rz 90 turns +y into -x. The neck's axis is rotated 90
  // degrees about z, so its rx 90 is a rotation about the parent's y:
  // L_neck = Rz90 * Ry90, which leaves the neck along -x but turns the
  // head's +x into -z. lleg rx 90 turns -y into -z.
  ExpectPoint(m, 1, 0, 10, 20, 30);
  ExpectPoint(m, 1, 1, 8, 20, 30);
  ExpectPoint(m, 1, 2, 7, 20, 30);
  ExpectPoint(m, 1, 3, 7, 20, 29.5);
  ExpectPoint(m, 1, 4, 10, 20, 27);
  ExpectPoint(m, 1, 5, 10, 17, 30);
  // Frame 3: root ry 90 (x' = z, z' = -x). Spine rx 90 then rz 90:
  // Rz90*Rx90 maps +y to +z, and the root turns +z into +x. The head's +x
  // goes to +y (Rx90 keeps it, Rz90 makes it +y, Ry90 keeps it). lleg
  // rx -90: -y -> +z -> +x. rleg rz 45: -y -> (s, -s, 0) -> (0, -s, -s).
  const double s = std::sqrt(0.5);
  ExpectPoint(m, 2, 0, 0, 10, 0);
  ExpectPoint(m, 2, 1, 2, 10, 0);
  ExpectPoint(m, 2, 2, 3, 10, 0);
  ExpectPoint(m, 2, 3, 3, 10.5, 0);
  ExpectPoint(m, 2, 4, 3, 10, 0);
  ExpectPoint(m, 2, 5, 0, 10 - 3 * s, -3 * s);
}

const char kAsf[] =
    ":units\n"
    "  length 1.0\n"
    "  angle rad\n"
    ":root\n"
    "  order TX TY TZ RX RY RZ\n"
    "  axis XYZ\n"
    "  position 0 0 0\n"
    "  orientation 0 0 0\n"
    ":bonedata\n"
    "  begin\n"
    "    name a\n"
    "    direction 1 0 0\n"
    "    length 2\n"
    "    axis 0 0 0 XYZ\n"
    "    dof rz\n"
    "  end\n"
    ":hierarchy\n"
    "  begin\n"
    "    root a\n"
    "  end\n";

TEST(AsfAmcReader, RadiansAndNonCmuUnit) {
  const std::string amc = "1\r\nroot 0 0 0 0 0 0\r\na 1.5707963267948966\r\n";
  Result<Motion> r = ReadAmc("t.amc", amc, "t.asf", kAsf);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->unit, Unit::kCentimetre);
  EXPECT_EQ(r->unit_source, Provenance::kDefault);
  ExpectPoint(*r, 0, 1, 0, 2, 0);
}

TEST(AsfAmcReader, DegreesHeaderOverridesAsfRadians) {
  const std::string amc = ":DEGREES\n1\nroot 0 0 0 0 0 0\na 90\n";
  Result<Motion> r = ReadAmc("t.amc", amc, "t.asf", kAsf);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectPoint(*r, 0, 1, 0, 2, 0);
}

TEST(AsfAmcReader, IncompleteLastFrameIsDropped) {
  const std::string amc =
      "1\nroot 0 0 0 0 0 0\na 0\n2\nroot 1 0 0 0 0 0\na 0\n3\nroot 2 0 0";
  Result<Motion> r = ReadAmc("t.amc", amc, "t.asf", kAsf);
  // "root 2 0 0" has too few values: that is an error, not a truncation.
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            "t.amc:8:11: expected 6 values for 'root', found end of line");
  const std::string amc2 =
      "1\nroot 0 0 0 0 0 0\na 0\n2\nroot 1 0 0 0 0 0\na 0\n3\nroot 2 0 0 0 0 "
      "0\n";
  r = ReadAmc("t.amc", amc2, "t.asf", kAsf);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 2);
  EXPECT_TRUE(HasWarning(*r, "t.amc:7: the last frame (3) is incomplete"));
}

// Issue 9, fault 3 for ASF/AMC: the frames kept are bounded by the take's
// memory budget (ReadLimits; by default proportional to both files' bytes).
TEST(AsfAmcReader, RegressionFramesBeyondTheMemoryBudgetFail) {
  std::string amc;
  for (int f = 1; f <= 10; ++f)
    amc += std::to_string(f) + "\nroot 0 0 0 0 0 0\na 0\n";
  ReadLimits limits;
  limits.max_take_bytes = 1;
  Result<Motion> r = ReadAmc("t.amc", amc, "t.asf", kAsf, limits);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("t.amc:1:1: too large for memory", 0),
            0u)
      << r.status().message();
  limits.max_take_bytes = 1 << 20;
  r = ReadAmc("t.amc", amc, "t.asf", kAsf, limits);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 10);
}

TEST(AsfAmcReader, MissingBoneLinesKeepPreviousValues) {
  const std::string amc =
      "1\nroot 0 0 0 0 0 0\na 1.5707963267948966\n2\nroot 1 0 0 0 0 0\n"
      "3\nroot 2 0 0 0 0 0\na 0\n";
  Result<Motion> r = ReadAmc("t.amc", amc, "t.asf", kAsf);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 3);
  ExpectPoint(*r, 1, 1, 1, 2, 0);
  ExpectPoint(*r, 2, 1, 4, 0, 0);
  EXPECT_TRUE(HasWarning(*r, "t.amc:4: 1 frame(s) lack some bone lines"));
}

TEST(AsfAmcReader, DeepHierarchyDoesNotOverflow) {
  // 20000 bones in one chain, each 1 unit along +x.
  const int kBones = 20000;
  std::string asf =
      ":units\n  length 1\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n"
      "  axis XYZ\n:bonedata\n";
  for (int i = 0; i < kBones; ++i) {
    asf += "begin\nname b" + std::to_string(i) +
           "\ndirection 1 0 0\nlength 1\naxis 0 0 0 XYZ\nend\n";
  }
  asf += ":hierarchy\nbegin\nroot b0\n";
  for (int i = 0; i + 1 < kBones; ++i) {
    asf += "b" + std::to_string(i) + " b" + std::to_string(i + 1) + "\n";
  }
  asf += "end\n";
  Result<Motion> r = ReadAmc("d.amc", "1\nroot 0 0 0 0 0 0\n", "d.asf", asf);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->point_count(), static_cast<std::size_t>(kBones) + 1);
  ExpectPoint(*r, 0, kBones, kBones, 0, 0);
  EXPECT_EQ(r->parents.back(), kBones - 1);
}

TEST(AsfAmcReader, UnattachedBoneIsLeftOutWithWarning) {
  std::string asf = kAsf;
  asf.insert(asf.find(":hierarchy"),
             "  begin\n    name loose\n    direction 0 1 0\n    length 1\n"
             "  end\n");
  Result<Motion> r =
      ReadAmc("t.amc", "1\nroot 0 0 0 0 0 0\na 0\n", "t.asf", asf);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->point_count(), 2u);
  EXPECT_TRUE(HasWarning(*r, "first: 'loose'"));
}

void ExpectError(const std::string& amc, const std::string& asf,
                 const std::string& message) {
  Result<Motion> r = ReadAmc("bad.amc", amc, "bad.asf", asf);
  ASSERT_FALSE(r.ok()) << "expected failure: " << message;
  EXPECT_EQ(r.status().code(), Status::Code::kCorrupt);
  EXPECT_EQ(r.status().message(), message);
}

const char kGoodAmc[] = "1\nroot 0 0 0 0 0 0\na 0\n";

TEST(AsfAmcReader, ErrorsInAmc) {
  ExpectError("root 0 0 0 0 0 0\n", kAsf,
              "bad.amc:1:1: expected a frame number, found 'root'");
  ExpectError("1\nroot 0 0 0 0 0 0\nb 0\n", kAsf,
              "bad.amc:3:1: expected a bone of bad.asf, found 'b'");
  ExpectError("1\nroot 0 0 0 0 0 0\na x1\n", kAsf,
              "bad.amc:3:3: expected a number, found 'x1'");
  ExpectError("1\nroot 0 0 0 0 0 0\na 0 7\n", kAsf,
              "bad.amc:3:5: expected the end of the line ('a' has 1 dof), "
              "found '7'");
  ExpectError(":FULLY-SPECIFIED\n:DEGREES\n", kAsf,
              "bad.amc:3:1: expected a frame, found end of file");
}

std::string Replace(std::string s, const std::string& from,
                    const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

TEST(AsfAmcReader, ErrorsInAsf) {
  ExpectError(kGoodAmc, Replace(kAsf, "  angle rad", "  angle grad"),
              "bad.asf:3:9: expected 'deg' or 'rad', found 'grad'");
  ExpectError(kGoodAmc, Replace(kAsf, "length 2", "length -2"),
              "bad.asf:13:12: expected a length >= 0, found '-2'");
  ExpectError(kGoodAmc, Replace(kAsf, "0 0 0 XYZ", "0 0 0 XXZ"),
              "bad.asf:14:16: expected an axis order such as XYZ, found "
              "'XXZ'");
  ExpectError(kGoodAmc, Replace(kAsf, "dof rz", "dof rw"),
              "bad.asf:15:9: expected a dof (rx ry rz tx ty tz l), found "
              "'rw'");
  ExpectError(kGoodAmc, Replace(kAsf, "direction 1 0 0", "direction 1 0"),
              "bad.asf:12:18: expected a number, found end of line");
  ExpectError(kGoodAmc, Replace(kAsf, "    root a\n", "    root a z\n"),
              "bad.asf:19:12: expected a bone named in :bonedata, found 'z'");
  ExpectError(kGoodAmc, Replace(kAsf, "  end\n:hierarchy", ":hierarchy"),
              "bad.asf:16:1: expected 'end' closing the bone begun at "
              "bad.asf:10:3, found ':hierarchy'");
  ExpectError(kGoodAmc, Replace(kAsf, "  end\n", "  end\n  begin\n  end\n"),
              "bad.asf:18:3: expected a 'name' line in the bone begun at "
              "bad.asf:17:3, found 'end'");
  ExpectError(kGoodAmc, Replace(kAsf, "    root a\n", "    root a\n    a a\n"),
              "bad.asf:20:7: expected a bone without a parent yet, found 'a'");
  ExpectError(kGoodAmc, "hello\n",
              "bad.asf:1:1: expected an ASF section such as ':units', found "
              "'hello'");
  ExpectError(kGoodAmc, Replace(kAsf, ":hierarchy", ":other"),
              "bad.asf:21:1: expected a ':hierarchy' section, found end of "
              "file");
}

}  // namespace
}  // namespace kinesphere::internal
