// Tests of ReadTrc: the hand-written fixtures in fixtures/trc, error
// messages (path:line:col), and the real pyomeca/markers.trc when
// ../shared/mocap is present.
#include <gtest/gtest.h>

#include <string>

#include "formats/readers.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

using ::kinesphere::testing::HasWarning;

using ::kinesphere::testing::FixturePath;
using ::kinesphere::testing::ReadFile;

// A header for `markers` markers named A, B, ... with `frames` stated.
std::string Header(char d, int markers, int frames,
                   const std::string& units = "mm") {
  std::string s =
      "PathFileType" + std::string(1, d) + "4" + d + "(X/Y/Z)" + d + "t.trc\n";
  s += std::string("DataRate") + d + "CameraRate" + d + "NumFrames" + d +
       "NumMarkers" + d + "Units\n";
  s += std::string("100") + d + "100" + d + std::to_string(frames) + d +
       std::to_string(markers) + d + units + "\n";
  s += std::string("Frame#") + d + "Time";
  for (int i = 0; i < markers; ++i) {
    s += std::string(1, d) + static_cast<char>('A' + i) + d + d;
  }
  s += "\n";
  s += std::string(1, d) + d;
  for (int i = 1; i <= markers; ++i) {
    const std::string n = std::to_string(i);
    if (i > 1) s += d;
    s += "X" + n + d + "Y" + n + d + "Z" + n;
  }
  s += "\n";
  return s;
}

TEST(TrcReader, TabSeparatedFixture) {
  const std::string path = FixturePath("trc/three_markers_tab.trc");
  Result<Motion> r = ReadTrc(path, ReadFile(path));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Motion& m = *r;
  EXPECT_EQ(m.format, "trc");
  EXPECT_DOUBLE_EQ(m.fps, 60.0);
  EXPECT_EQ(m.frame_count, 3);
  ASSERT_EQ(m.point_names,
            (std::vector<std::string>{"Head", "LHand", "RHand"}));
  EXPECT_TRUE(m.parents.empty());
  EXPECT_TRUE(m.edges.empty());
  EXPECT_TRUE(m.present.empty());
  EXPECT_EQ(m.unit, Unit::kMillimetre);
  EXPECT_EQ(m.unit_source, Provenance::kFile);
  EXPECT_EQ(m.up, UpAxis::kY);
  EXPECT_EQ(m.up_source, Provenance::kDefault);
  EXPECT_TRUE(m.warnings.empty());
  ASSERT_EQ(m.positions.size(), 3u * 3u * 3u);
  EXPECT_DOUBLE_EQ(m.frame(0)[1], 1700);
  EXPECT_DOUBLE_EQ(m.frame(1)[3], -801.5);
  EXPECT_DOUBLE_EQ(m.frame(2)[8], -12);  // written -1.2e1
}

TEST(TrcReader, CommaSeparatedCrlfWithGaps) {
  const std::string path = FixturePath("trc/comma_missing_crlf.trc");
  Result<Motion> r = ReadTrc(path, ReadFile(path));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Motion& m = *r;
  EXPECT_DOUBLE_EQ(m.fps, 100.0);
  EXPECT_EQ(m.frame_count, 3);  // the last row has no final newline
  ASSERT_EQ(m.point_names, (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(m.unit, Unit::kMetre);
  EXPECT_EQ(m.unit_source, Provenance::kFile);
  ASSERT_EQ(m.present.size(), 6u);
  EXPECT_TRUE(m.is_present(0, 0));
  EXPECT_TRUE(m.is_present(0, 1));
  EXPECT_TRUE(m.is_present(1, 0));
  EXPECT_FALSE(m.is_present(1, 1));  // empty cells
  EXPECT_TRUE(m.is_present(2, 0));
  EXPECT_FALSE(m.is_present(2, 1));  // a NaN cell
  EXPECT_DOUBLE_EQ(m.frame(2)[2], 0.22);
  EXPECT_DOUBLE_EQ(m.frame(0)[5], 0.4);
  EXPECT_TRUE(m.warnings.empty());
}

TEST(TrcReader, SpaceSeparatedHeaderAndDataAreRead) {
  std::string s =
      "PathFileType 4 (X/Y/Z) t.trc\n"
      "DataRate CameraRate NumFrames NumMarkers Units\n"
      "50 50 1 1 cm\n"
      "Frame# Time P\n"
      "X1 Y1 Z1\n"
      "1 0 1 2 3\n";
  Result<Motion> r = ReadTrc("s.trc", s);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->unit, Unit::kCentimetre);
  EXPECT_EQ(r->frame_count, 1);
  EXPECT_DOUBLE_EQ(r->frame(0)[2], 3);
}

TEST(TrcReader, NumFramesMismatchWarnsWithLineAndCounts) {
  std::string s = Header('\t', 1, 5) + "1\t0\t1\t2\t3\n2\t0.01\t4\t5\t6\n";
  Result<Motion> r = ReadTrc("t.trc", s);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 2);
  EXPECT_TRUE(HasWarning(*r, "t.trc:3:")) << r->warnings.size();
  EXPECT_TRUE(HasWarning(*r, "NumFrames says 5"));
  EXPECT_TRUE(HasWarning(*r, "2 complete data rows"));
}

TEST(TrcReader, TruncatedLastRowIsDroppedWithWarning) {
  std::string s = Header(',', 2, 2) + "1,0,1,2,3,4,5,6\n2,0.01,1,2,3,4,5";
  Result<Motion> r = ReadTrc("t.trc", s);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 1);
  EXPECT_TRUE(HasWarning(*r, "t.trc:7: the last data row is incomplete"));
  EXPECT_TRUE(HasWarning(*r, "NumFrames says 2"));
}

TEST(TrcReader, ShortMiddleRowReadsAbsentMarkersAsMissing) {
  std::string s = Header('\t', 2, 3) +
                  "1\t0\t1\t2\t3\n2\t0.01\t1\t2\t3\t4\t5\t6\n" +
                  "3\t0.02\t1\t2\t3\t4\t5\t6\n";
  Result<Motion> r = ReadTrc("t.trc", s);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 3);
  EXPECT_FALSE(r->is_present(0, 1));
  EXPECT_TRUE(r->is_present(1, 1));
  EXPECT_TRUE(HasWarning(*r, "t.trc:6: 1 data row(s) have fewer"));
}

TEST(TrcReader, UnknownUnitsWarnAndStayDefault) {
  std::string s = Header('\t', 1, 1, "furlong") + "1\t0\t1\t2\t3\n";
  Result<Motion> r = ReadTrc("t.trc", s);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->unit_source, Provenance::kDefault);
  EXPECT_TRUE(HasWarning(*r, "unknown Units 'furlong'"));
}

void ExpectError(const std::string& text, const std::string& message) {
  Result<Motion> r = ReadTrc("bad.trc", text);
  ASSERT_FALSE(r.ok()) << "expected failure: " << message;
  EXPECT_EQ(r.status().code(), Status::Code::kCorrupt);
  EXPECT_EQ(r.status().message(), message);
}

TEST(TrcReader, ErrorBadCoordinate) {
  ExpectError(Header('\t', 1, 1) + "1\t0\t1\tabc\t3\n",
              "bad.trc:6:7: expected a number or an empty cell, found 'abc'");
}

TEST(TrcReader, ErrorInfinityIsNotANumber) {
  ExpectError(Header(',', 1, 1) + "1,0,1,2,inf\n",
              "bad.trc:6:9: expected a number or an empty cell, found 'inf'");
}

TEST(TrcReader, ErrorBadFrameNumberAndTime) {
  ExpectError(Header('\t', 1, 1) + "x\t0\t1\t2\t3\n",
              "bad.trc:6:1: expected a frame number, found 'x'");
  ExpectError(Header('\t', 1, 1) + "1\tt0\t1\t2\t3\n",
              "bad.trc:6:3: expected a time, found 't0'");
}

TEST(TrcReader, ErrorNotATrcFile) {
  ExpectError("HIERARCHY\nROOT Hips\n",
              "bad.trc:1:1: expected 'PathFileType', found 'HIERARCHY'");
  ExpectError("", "bad.trc:1:1: expected 'PathFileType', found end of file");
}

TEST(TrcReader, ErrorShortHeader) {
  ExpectError("PathFileType\t4\nDataRate\n100\n",
              "bad.trc:4:1: expected the 5 TRC header lines, found end of "
              "file after line 3");
}

TEST(TrcReader, ErrorBadDataRate) {
  std::string s = Header('\t', 1, 1);
  s.replace(s.find("100"), 3, "0");
  ExpectError(s + "1\t0\t1\t2\t3\n",
              "bad.trc:3:1: expected a DataRate > 0, found '0'");
  ExpectError("PathFileType\t4\nRate\tX\n1\t2\nFrame#\tTime\tA\n\n",
              "bad.trc:2:1: expected the header key 'DataRate', found 'Rate'");
}

// Issue 9, fault 3: 100,000 markers and 100,000 rows of "N<TAB>0" (a 1.7 MB
// file, every marker missing) would occupy 250 GB; it used to abort the
// whole run with bad_alloc. Now it fails alone on the memory budget.
TEST(TrcReader, RegressionManyMarkersTimesRowsFailOnTheMemoryBudget) {
  const int markers = 100000, rows = 100000;
  std::string s =
      "PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\t"
      "NumMarkers\tUnits\n100\t100\t" +
      std::to_string(rows) + "\t" + std::to_string(markers) +
      "\tmm\nFrame#\tTime";
  for (int i = 0; i < markers; ++i) s += "\tM" + std::to_string(i) + "\t\t";
  s += "\n\t\tX1\tY1\tZ1\n";
  for (int f = 1; f <= rows; ++f) s += std::to_string(f) + "\t0\n";
  Result<Motion> r = ReadTrc("huge.trc", s);
  ASSERT_FALSE(r.ok());
  const std::string& msg = r.status().message();
  EXPECT_EQ(msg.rfind("huge.trc:", 0), 0u) << msg;
  EXPECT_NE(msg.find("too large for memory: 100000 points"), std::string::npos)
      << msg;
}

// Issue 9, fault 7: a DataRate outside 0.1 Hz..100 kHz fails the file.
TEST(TrcReader, RegressionDataRateOutsideThePlausibleRangeFails) {
  for (const char* rate : {"1e300", "0.05", "200000"}) {
    std::string s = Header('\t', 1, 1);
    s.replace(s.find("100"), 3, rate);
    Result<Motion> r = ReadTrc("rate.trc", s + "1\t0\t1\t2\t3\n");
    ASSERT_FALSE(r.ok()) << rate;
    EXPECT_NE(r.status().message().find("rate.trc:3:1: DataRate " +
                                        std::string(rate)),
              std::string::npos)
        << r.status().message();
    EXPECT_NE(r.status().message().find("outside the plausible"),
              std::string::npos)
        << r.status().message();
  }
}

TEST(TrcReader, ErrorBadNumFrames) {
  std::string s = Header(',', 1, 1);
  s.replace(s.find("100,100,1"), 9, "100,100,1.5");
  ExpectError(s + "1,0,1,2,3\n",
              "bad.trc:3:9: expected an integer NumFrames, found '1.5'");
}

TEST(TrcReader, ErrorBadNumMarkers) {
  const std::string rows = "1,0,1,2,3\n";
  std::string zero = Header(',', 1, 1);
  zero.replace(zero.find("100,100,1,1"), 11, "100,100,1,0");
  ExpectError(zero + rows,
              "bad.trc:3:11: expected a NumMarkers > 0, found '0'");
  std::string half = Header(',', 1, 1);
  half.replace(half.find("100,100,1,1"), 11, "100,100,1,2.5");
  ExpectError(half + rows,
              "bad.trc:3:11: expected an integer NumMarkers, found '2.5'");
}

TEST(TrcReader, ErrorNameLine) {
  std::string s = Header('\t', 1, 1);
  s.replace(s.find("Frame#"), 6, "Frame");
  ExpectError(s + "1\t0\t1\t2\t3\n",
              "bad.trc:4:1: expected 'Frame#', found 'Frame'");
  ExpectError("PathFileType\t4\nDataRate\n100\nFrame#\tTime\t\t\n\t\tX1\n",
              "bad.trc:4:14: expected a marker name, found end of line");
}

TEST(TrcReader, ErrorNoDataRows) {
  ExpectError(Header('\t', 1, 0),
              "bad.trc:6:1: expected a data row, found end of file");
}

TEST(TrcReader, RealPyomecaMarkers) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  const std::string path = dir + "/pyomeca/markers.trc";
  Result<Motion> r = ReadTrc(path, ReadFile(path));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Motion& m = *r;
  EXPECT_EQ(m.point_count(), 51u);
  EXPECT_EQ(m.point_names.front(), "ASISl");
  EXPECT_EQ(m.point_names.back(), "boite_arriere_gauche");
  EXPECT_DOUBLE_EQ(m.fps, 100.0);
  EXPECT_EQ(m.unit, Unit::kMillimetre);
  EXPECT_EQ(m.unit_source, Provenance::kFile);
  // The header says NumFrames 652, but the stored file holds the first 93
  // rows only (frames 1..93): read them all and say so.
  EXPECT_EQ(m.frame_count, 93);
  EXPECT_TRUE(HasWarning(m, "markers.trc:3:"));
  EXPECT_TRUE(HasWarning(m, "NumFrames says 652 but the file has 93"));
  EXPECT_EQ(m.warnings.size(), 1u);
  EXPECT_TRUE(m.present.empty());
  EXPECT_DOUBLE_EQ(m.frame(0)[0], 733.7041);
  EXPECT_DOUBLE_EQ(m.frame(0)[2], 191.8668);
  EXPECT_DOUBLE_EQ(m.frame(1)[0], 733.4084);
}

}  // namespace
}  // namespace kinesphere::internal
