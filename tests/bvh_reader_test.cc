// Tests of the BVH reader (src/formats/bvh_reader.cc) through ReadMotion.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "formats/readers.h"
#include "kinesphere/read.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using testing::FixturePath;

Motion MustRead(const std::string& fixture) {
  Result<Motion> r = ReadMotion(FixturePath("bvh/" + fixture));
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : Motion{};
}

int PointIndex(const Motion& m, const std::string& name) {
  for (std::size_t i = 0; i < m.point_names.size(); ++i)
    if (m.point_names[i] == name) return static_cast<int>(i);
  ADD_FAILURE() << "no point " << name;
  return 0;
}

void ExpectPoint(const Motion& m, int frame, const std::string& name, double x,
                 double y, double z) {
  const double* p = m.frame(frame) + 3 * PointIndex(m, name);
  EXPECT_NEAR(p[0], x, 1e-9) << name << " frame " << frame;
  EXPECT_NEAR(p[1], y, 1e-9) << name << " frame " << frame;
  EXPECT_NEAR(p[2], z, 1e-9) << name << " frame " << frame;
}

std::string ErrorOf(const std::string& fixture) {
  Result<Motion> r = ReadMotion(FixturePath("bvh/errors/" + fixture));
  EXPECT_FALSE(r.ok()) << fixture << " should not read";
  return r.ok() ? "" : r.status().message();
}

TEST(BvhReader, MinimalHierarchyAndForwardKinematics) {
  Motion m = MustRead("minimal.bvh");
  EXPECT_EQ(m.format, "bvh");
  EXPECT_EQ(m.frame_count, 3);
  EXPECT_DOUBLE_EQ(m.fps, 30.0);  // 1/0.0333333 snapped to 30
  ASSERT_EQ(m.point_count(), 3u);
  EXPECT_EQ(m.point_names[2], "Chest/End");
  EXPECT_EQ(m.parents, (std::vector<int>{-1, 0, 1}));
  ExpectPoint(m, 0, "Chest/End", 0, 105, 0);
  ExpectPoint(m, 1, "Chest", 0, 90, 0);  // root turned 90 deg about z
  ExpectPoint(m, 1, "Chest/End", -5, 90, 0);
  ExpectPoint(m, 2, "Chest/End", 20, 105, 0);  // a yaw leaves the end above
  EXPECT_TRUE(m.warnings.empty());
}

TEST(BvhReader, RotationsComposeInListedOrder) {
  // Zrotation Xrotation = Rz * Rx: the child at (0,10,0) goes to (0,0,10);
  // Rx * Rz would put it at (-10,0,0).
  const std::string text =
      "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 2 Zrotation Xrotation\n"
      "End Site\n{\nOFFSET 0 10 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 1\n"
      "90 90\n";
  Result<Motion> r = internal::ReadBvh("inline.bvh", text);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectPoint(*r, 0, "r/End", 0, 0, 10);
  const std::string swapped =
      "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Zrotation\n"
      "End Site\n{\nOFFSET 0 10 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 1\n"
      "90 90\n";
  r = internal::ReadBvh("inline.bvh", swapped);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectPoint(*r, 0, "r/End", -10, 0, 0);
}

TEST(BvhReader, MixedOrdersSixChannelJointsAndPositionChannels) {
  Motion m = MustRead("mixed_orders.bvh");
  ASSERT_EQ(m.frame_count, 2);
  EXPECT_DOUBLE_EQ(m.fps, 100.0);
  // Position channels replace the root's OFFSET (1 2 3).
  ExpectPoint(m, 0, "root", 0, 0, 0);
  ExpectPoint(m, 0, "c_6ch", 0, 30, 0);
  ExpectPoint(m, 0, "d_fixed", 0, 30, 10);
  ExpectPoint(m, 1, "a_xyz", -5, 0, 0);
  ExpectPoint(m, 1, "b_yxz", -5, 0, 10);
  ExpectPoint(m, 1, "c_6ch", 5, 0, 10);
  ExpectPoint(m, 1, "d_fixed", 5, 0, 0);
  ExpectPoint(m, 1, "d_fixed/End", 5, 0, 0);  // zero-length End Site
}

TEST(BvhReader, MessyTextCrlfTabsScientificGluedNoFinalNewline) {
  Motion m = MustRead("messy_text.bvh");
  ASSERT_EQ(m.frame_count, 2);
  EXPECT_DOUBLE_EQ(m.fps, 120.0);  // ".0083333"
  ExpectPoint(m, 0, "Hips", 1.0, -7.5, 3);
  ExpectPoint(m, 0, "Spine", 1.0, 7.5, 3);
  ExpectPoint(m, 1, "Spine/End", 2, 12.5, 3);
  EXPECT_TRUE(m.warnings.empty());
}

TEST(BvhReader, MoreFramesThanDeclaredAreAllIndexedWithAWarning) {
  Motion m = MustRead("frames_more_than_declared.bvh");
  EXPECT_EQ(m.frame_count, 3);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find(":12: 'Frames:' declares 2 frames but the file "
                               "holds 3"),
            std::string::npos)
      << m.warnings[0];
}

TEST(BvhReader, TruncatedFileKeepsCompleteFramesAndHugeCountIsNotAllocated) {
  Motion m = MustRead("truncated.bvh");
  EXPECT_EQ(m.frame_count, 2);
  ASSERT_EQ(m.warnings.size(), 2u);
  EXPECT_NE(m.warnings[0].find(":16: last frame line is incomplete (2 of 3"),
            std::string::npos)
      << m.warnings[0];
  EXPECT_NE(m.warnings[1].find("declares 1000000000 frames"),
            std::string::npos);
  EXPECT_LT(m.positions.capacity(), 1000u);
}

// Issue 9, fault 3: 20,000 joints without channels under a one-channel
// root, 200,000 frames of one value each: a 1.4 MB file whose take would
// occupy about 100 GB. It used to be allocated (bad_alloc, the whole run
// aborted); now it fails alone, naming the path, the line and the reason.
TEST(BvhReader, RegressionChannellessJointsTimesFramesFailOnTheMemoryBudget) {
  std::string text =
      "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n";
  for (int j = 0; j < 20000; ++j)
    text += "JOINT j" + std::to_string(j) + "\n{\nOFFSET 0 1 0\nCHANNELS 0\n";
  text += "End Site\n{\nOFFSET 0 1 0\n}\n";
  for (int j = 0; j < 20000; ++j) text += "}\n";
  text += "}\nMOTION\nFrames: 200000\nFrame Time: 0.01\n";
  const std::size_t first_frame_line =
      static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  for (int f = 0; f < 200000; ++f) text += "0\n";
  Result<Motion> r = internal::ReadBvh("huge.bvh", text);
  ASSERT_FALSE(r.ok());
  const std::string& msg = r.status().message();
  EXPECT_EQ(msg.rfind("huge.bvh:", 0), 0u) << msg;
  EXPECT_NE(msg.find("too large for memory: 20002 points"), std::string::npos)
      << msg;
  // It stops at the first frame past the budget, not at the end.
  const std::size_t line = std::stoul(msg.substr(9));
  EXPECT_GT(line, first_frame_line);
  EXPECT_LT(line, first_frame_line + 200000);
}

TEST(BvhReader, AnExplicitMemoryBudgetIsKeptExactly) {
  const std::string text =
      "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n"
      "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 3\n"
      "Frame Time: 0.01\n1\n2\n3\n";
  // Two points: 2 * 25 + 64 = 114 bytes a frame.
  internal::ReadLimits limits;
  limits.max_take_bytes = 3 * 114;
  EXPECT_TRUE(internal::ReadBvh("b.bvh", text, limits).ok());
  limits.max_take_bytes = 3 * 114 - 1;
  Result<Motion> r = internal::ReadBvh("b.bvh", text, limits);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("b.bvh:16:1: too large for memory"),
            std::string::npos)
      << r.status().message();
}

// Issue 9, fault 7: Frame Time 1e300 (0 fps after the division, which
// overflowed a float-to-int conversion downstream) and 1e-300 (1e300 fps)
// were accepted; the plausible range is kMinFps..kMaxFps.
TEST(BvhReader, RegressionFrameTimeOutsideThePlausibleRateRangeFails) {
  auto with_frame_time = [](const std::string& t) {
    return "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n"
           "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\n"
           "Frame Time: " +
           t + "\n1\n";
  };
  for (const char* t : {"1e300", "1e-300", "11", "0.000009"}) {
    Result<Motion> r = internal::ReadBvh("rate.bvh", with_frame_time(t));
    ASSERT_FALSE(r.ok()) << t;
    EXPECT_NE(r.status().message().find("rate.bvh:13:13: Frame Time '" +
                                        std::string(t) + "'"),
              std::string::npos)
        << r.status().message();
    EXPECT_NE(r.status().message().find("outside the plausible 0.1 to 100000"),
              std::string::npos)
        << r.status().message();
  }
  for (const char* t : {"10", "0.00001", "0.0083333"}) {
    Result<Motion> r = internal::ReadBvh("rate.bvh", with_frame_time(t));
    EXPECT_TRUE(r.ok()) << t << ": " << r.status().message();
  }
}

TEST(BvhReader, StaticReferenceRootIsNoBodyPoint) {
  Motion m = MustRead("reference_root.bvh");
  ASSERT_EQ(m.point_count(), 2u);
  EXPECT_EQ(m.point_names[0], "Hips");
  EXPECT_EQ(m.parents[0], -1);
  ExpectPoint(m, 1, "Hips", 310, 90, -400);
  ASSERT_FALSE(m.warnings.empty());
  EXPECT_NE(m.warnings[0].find("'joint_Root' is a static reference root"),
            std::string::npos);
}

TEST(BvhReader, MovingRootIsKept) {
  synth::SynthOptions o;
  o.frames = 8;
  Result<Motion> r = internal::ReadBvh("s.bvh", synth::SynthesizeBvh(o));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->point_names[0], "Hips");  // zero OFFSET but it moves
}

TEST(BvhReader, ErrorsNamePathLineColumnAndWhatWasExpected) {
  const struct {
    const char* file;
    const char* part;  // of the message
  } cases[] = {
      {"error_nan.bvh",
       "error_nan.bvh:14:3: expected a finite number (channel value), found "
       "'nan'"},
      {"error_inf.bvh", "error_inf.bvh:14:5: expected a finite number"},
      {"error_out_of_range.bvh", ":14:3: number out of range"},
      {"error_bad_number.bvh",
       ":14:3: expected a number (channel value), found '1.5x'"},
      {"error_short_line.bvh",
       ":14:1: expected 3 channel values on frame 0's line, found 2"},
      {"error_bad_channel.bvh", ":5:34: expected a channel name"},
      {"error_missing_brace.bvh",
       ":10:1: expected '}' closing joint 'Hips', found 'MOTION'"},
      {"error_no_frame_time.bvh", ":13:1: expected 'Frame', found '0'"},
      {"error_zero_frame_time.bvh", ":13:13: Frame Time must be positive"},
  };
  for (const auto& c : cases) {
    const std::string message = ErrorOf(c.file);
    EXPECT_NE(message.find(c.part), std::string::npos)
        << c.file << ": " << message;
  }
}

TEST(BvhReader, EmptyAndGarbageFilesAreErrors) {
  Result<Motion> r = internal::ReadBvh("e.bvh", "");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            "e.bvh:1:1: expected 'HIERARCHY', found the end of the file");
  r = internal::ReadBvh("g.bvh", "\x89PNG\r\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("g.bvh:1:1: expected 'HIERARCHY'"),
            std::string::npos);
}

TEST(BvhReader, MotionHeaderLabelsGluedOrMisspelled) {
  const std::string good = testing::ReadFile(FixturePath("bvh/minimal.bvh"));
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  Result<Motion> glued = internal::ReadBvh(
      "g.bvh", with("Frames: 3\nFrame Time: ", "Frames:3\nFrame Time:"));
  ASSERT_TRUE(glued.ok()) << glued.status().message();
  EXPECT_EQ(glued->frame_count, 3);
  EXPECT_NEAR(glued->fps, 30, 1e-3);
  Result<Motion> frames = internal::ReadBvh("f.bvh", with("Frames:", "Frame:"));
  ASSERT_FALSE(frames.ok());
  EXPECT_NE(frames.status().message().find(
                "f.bvh:17:1: expected 'Frames:', found 'Frame:'"),
            std::string::npos)
      << frames.status().message();
  Result<Motion> time = internal::ReadBvh("t.bvh", with("Time:", "Tme:"));
  ASSERT_FALSE(time.ok());
  EXPECT_NE(time.status().message().find(
                "t.bvh:18:7: expected 'Time:', found 'Tme:'"),
            std::string::npos)
      << time.status().message();
}

TEST(BvhReader, HundredThousandDeepHierarchyDoesNotOverflowTheStack) {
  const int depth = 100000;
  std::string t =
      "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition "
      "Yposition Zposition\n";
  for (int i = 1; i < depth; ++i)
    t += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  t += "End Site\n{\nOFFSET 0 1 0\n}\n";
  for (int i = 0; i < depth; ++i) t += "}\n";
  t += "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3\n";
  Result<Motion> r = internal::ReadBvh("deep.bvh", t);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->point_count(), static_cast<std::size_t>(depth + 1));
  const double* last = r->frame(0) + 3 * depth;
  EXPECT_DOUBLE_EQ(last[1], 2.0 + depth);
}

TEST(BvhReader, UnitIsInferredFromThePerformersHeight) {
  for (auto [scale, unit] : {std::pair{1.0, Unit::kCentimetre},
                             {10.0, Unit::kMillimetre},
                             {0.01, Unit::kMetre},
                             {1 / 2.54, Unit::kInch},
                             {0.45 / 2.54, Unit::kCmu}}) {
    synth::SynthOptions o;
    o.frames = 30;
    o.scale = scale;
    Result<Motion> r = ReadMotionFromBuffer("s.bvh", synth::SynthesizeBvh(o));
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->unit, unit) << "scale " << scale;
    EXPECT_EQ(r->unit_source, Provenance::kInferred);
  }
}

TEST(BvhReader, OverridesWin) {
  ReadOptions opt;
  opt.unit = Unit::kMetre;
  opt.up = UpAxis::kZ;
  Result<Motion> r = ReadMotion(FixturePath("bvh/minimal.bvh"), opt);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->unit, Unit::kMetre);
  EXPECT_EQ(r->unit_source, Provenance::kUser);
  EXPECT_EQ(r->up, UpAxis::kZ);
  EXPECT_EQ(r->up_source, Provenance::kUser);
}

// Every BVH file of ../shared/mocap reads, with the unit SOURCES.md gives.
TEST(BvhReader, EveryRealFileReads) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  namespace fs = std::filesystem;
  int files = 0, bandai = 0, bandai_dropped = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().extension() != ".bvh") continue;
    ++files;
    const std::string path = e.path().string();
    Result<Motion> r = ReadMotion(path);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_GT(r->frame_count, 0) << path;
    EXPECT_EQ(r->unit_source, Provenance::kInferred) << path;
    const std::string folder = e.path().parent_path().filename().string();
    const std::string name = e.path().filename().string();
    Unit expected = Unit::kCentimetre;
    if (folder == "deepmotionediting_xia" || name == "walk.bvh" ||
        name.rfind("01_0", 0) == 0)
      expected = Unit::kCmu;
    else if (folder == "beemsoft")
      expected = Unit::kMetre;
    else if (folder == "pymo")
      expected = Unit::kInch;
    EXPECT_EQ(UnitName(r->unit), UnitName(expected)) << path;
    if (name == "Boxing_Toes.bvh") {
      EXPECT_EQ(r->frame_count, 3070);
      ASSERT_FALSE(r->warnings.empty());
    }
    if (name == "01_03.bvh") {
      EXPECT_EQ(r->frame_count, 4511);
      EXPECT_DOUBLE_EQ(r->fps, 120.0);
    }
    if (folder.rfind("bandai", 0) == 0) {
      ++bandai;
      // joint_Root is static in most takes; in a few it carries the travel.
      if (r->point_names[0] == "Hips") ++bandai_dropped;
    }
  }
  EXPECT_EQ(files, 193);
  EXPECT_EQ(bandai, 169);
  EXPECT_GE(bandai_dropped, 150) << "static joint_Root kept as a body point";
}

}  // namespace
}  // namespace kinesphere
