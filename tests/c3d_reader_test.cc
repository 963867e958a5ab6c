// Tests of the C3D reader (ReadC3d): synthetic files from a small writer in
// this file (every processor type, int and float, analog on/off, padded
// strings, LABELS2, missing markers, the real-world quirks), corrupt and
// truncated input, and every real C3D file of ../shared/mocap.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "formats/readers.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

using ::kinesphere::testing::AllWarnings;
using ::kinesphere::testing::HasWarning;

using ::kinesphere::testing::FixturePath;
using ::kinesphere::testing::ReadFile;

enum Proc { kIntel = 84, kDec = 85, kMips = 86 };

// ---- A minimal C3D writer -------------------------------------------------

class Encoder {
 public:
  explicit Encoder(Proc p) : p_(p) {}
  void U8(std::string& s, int v) const { s.push_back(static_cast<char>(v)); }
  void U16(std::string& s, int v) const {
    const auto u = static_cast<std::uint16_t>(v);
    if (p_ == kMips) {
      U8(s, u >> 8);
      U8(s, u & 0xff);
    } else {
      U8(s, u & 0xff);
      U8(s, u >> 8);
    }
  }
  void F32(std::string& s, double v) const {
    float f = static_cast<float>(v);
    if (p_ == kDec) f *= 4;  // VAX F = IEEE / 4 with swapped 16-bit halves
    std::uint32_t bits;
    std::memcpy(&bits, &f, 4);
    if (p_ == kDec && v == 0) bits = 0;
    if (p_ == kIntel) {
      for (int i = 0; i < 4; ++i) U8(s, (bits >> (8 * i)) & 0xff);
    } else if (p_ == kMips) {
      for (int i = 3; i >= 0; --i) U8(s, (bits >> (8 * i)) & 0xff);
    } else {
      U8(s, (bits >> 16) & 0xff);
      U8(s, (bits >> 24) & 0xff);
      U8(s, bits & 0xff);
      U8(s, (bits >> 8) & 0xff);
    }
  }

 private:
  Proc p_;
};

struct Spec {
  Proc proc = kIntel;
  bool is_float = false;
  double scale = 0.5;  // magnitude; the sign is set from is_float
  int points = 3;
  int frames = 4;
  double rate = 100;
  // frames * points * 3 positions and frames * points residuals.
  std::vector<double> xyz;
  std::vector<double> residual;
  std::vector<std::string> labels;  // written raw (may contain NULs)
  int label_len = 4;
  int labels_in_first = -1;  // > 0: LABELS holds that many, LABELS2 the rest
  // > 0: LABELS is a 3-dimensional array (label_len x labels_grid x rest),
  // to hold more than 255 labels in one parameter.
  int labels_grid = 0;
  bool has_units = true;
  std::string units = "mm  ";
  std::string y_screen;  // "" = no X/Y_SCREEN
  int analog_channels = 0;
  int analog_spf = 1;
  bool point_group = true;
  bool analog_group = true;
  int header_frames = -1;     // -1 = frames
  int point_frames = -1;      // -1 = frames
  int point_data_start = -1;  // -1 = the real block
};

void Pad(std::string& s, std::size_t to) {
  while (s.size() % to != 0) s.push_back('\0');
}

class ParamWriter {
 public:
  explicit ParamWriter(const Encoder& e) : e_(e) {}
  void Group(int id, const std::string& name) {
    std::string r;
    e_.U8(r, static_cast<int>(name.size()));
    e_.U8(r, -id);
    r += name;
    e_.U16(r, 2 + 1 + 4);
    e_.U8(r, 4);
    r += "desc";
    out_ += r;
  }
  // `data` already encoded; dims as given.
  void Param(int group, const std::string& name, int type,
             const std::vector<int>& dims, const std::string& data) {
    std::string r;
    e_.U8(r, static_cast<int>(name.size()));
    e_.U8(r, group);
    r += name;
    e_.U16(r, static_cast<int>(2 + 2 + dims.size() + data.size() + 1));
    e_.U8(r, type);
    e_.U8(r, static_cast<int>(dims.size()));
    for (int d : dims) e_.U8(r, d);
    r += data;
    e_.U8(r, 0);  // no description
    out_ += r;
  }
  void Int(int group, const std::string& name, int v) {
    std::string d;
    e_.U16(d, v);
    Param(group, name, 2, {}, d);
  }
  void Float(int group, const std::string& name, double v) {
    std::string d;
    e_.F32(d, v);
    Param(group, name, 4, {}, d);
  }
  void Strings(int group, const std::string& name,
               const std::vector<std::string>& v, int len) {
    std::string d;
    for (const std::string& s : v) {
      std::string t = s.substr(0, len);
      t.resize(len, ' ');
      d += t;
    }
    Param(group, name, -1, {len, static_cast<int>(v.size())}, d);
  }
  void String(int group, const std::string& name, const std::string& v) {
    Param(group, name, -1, {static_cast<int>(v.size())}, v);
  }
  const std::string& bytes() const { return out_; }

 private:
  const Encoder& e_;
  std::string out_;
};

std::string WriteC3d(const Spec& s) {
  const Encoder e(s.proc);
  const double signed_scale = s.is_float ? -std::fabs(s.scale) : s.scale;
  const int analog_per_frame = s.analog_channels * s.analog_spf;

  // Parameter records (data start block patched in afterwards).
  auto params = [&](int data_block) {
    ParamWriter w(e);
    if (s.point_group) {
      w.Group(1, "POINT");
      w.Int(1, "USED", s.points);
      w.Float(1, "SCALE", signed_scale);
      w.Float(1, "RATE", s.rate);
      w.Int(1, "FRAMES", s.point_frames >= 0 ? s.point_frames : s.frames);
      w.Int(1, "DATA_START",
            s.point_data_start >= 0 ? s.point_data_start : data_block);
      std::vector<std::string> labels = s.labels;
      if (s.labels_in_first > 0) {
        std::vector<std::string> a(labels.begin(),
                                   labels.begin() + s.labels_in_first);
        std::vector<std::string> b(labels.begin() + s.labels_in_first,
                                   labels.end());
        w.Strings(1, "LABELS", a, s.label_len);
        w.Strings(1, "LABELS2", b, s.label_len);
      } else if (s.labels_grid > 0) {
        std::string d;
        for (const std::string& l : labels) {
          std::string t = l.substr(0, s.label_len);
          t.resize(s.label_len, ' ');
          d += t;
        }
        w.Param(1, "LABELS", -1,
                {s.label_len, s.labels_grid,
                 static_cast<int>(labels.size()) / s.labels_grid},
                d);
      } else if (!labels.empty()) {
        w.Strings(1, "LABELS", labels, s.label_len);
      }
      if (s.has_units) w.String(1, "UNITS", s.units);
      if (!s.y_screen.empty()) {
        w.String(1, "X_SCREEN", "+X");
        w.String(1, "Y_SCREEN", s.y_screen);
      }
    }
    if (s.analog_group) {
      w.Group(2, "ANALOG");
      w.Int(2, "USED", s.analog_channels);
      w.Float(2, "RATE", s.rate * s.analog_spf);
    }
    return w.bytes();
  };
  const std::size_t param_bytes = 4 + params(0).size() + 2;
  const int param_blocks = static_cast<int>((param_bytes + 511) / 512);
  const int data_block = 2 + param_blocks;

  std::string out;
  // Header.
  e.U8(out, 2);
  e.U8(out, 0x50);
  e.U16(out, s.points);
  e.U16(out, analog_per_frame);
  e.U16(out, 1);
  e.U16(out, s.header_frames >= 0 ? s.header_frames : s.frames);
  e.U16(out, 10);
  e.F32(out, signed_scale);
  e.U16(out, data_block);
  e.U16(out, s.analog_spf);
  e.F32(out, s.rate);
  Pad(out, 512);
  // Parameter section.
  e.U8(out, 1);
  e.U8(out, 0x50);
  e.U8(out, param_blocks);
  e.U8(out, s.proc);
  out += params(data_block);
  out += std::string(2, '\0');
  Pad(out, 512);
  // Data.
  for (int f = 0; f < s.frames; ++f) {
    for (int p = 0; p < s.points; ++p) {
      const std::size_t i = static_cast<std::size_t>(f) * s.points + p;
      for (int a = 0; a < 3; ++a) {
        const double v = s.xyz[i * 3 + a];
        if (s.is_float) {
          e.F32(out, v);
        } else {
          e.U16(out, static_cast<int>(std::lround(v / s.scale)));
        }
      }
      if (s.is_float) {
        e.F32(out, s.residual[i]);
      } else {
        e.U16(out, static_cast<int>(s.residual[i]));
      }
    }
    for (int a = 0; a < analog_per_frame; ++a) {
      if (s.is_float) {
        e.F32(out, 1000 + a);
      } else {
        e.U16(out, 1000 + a);
      }
    }
  }
  Pad(out, 512);
  return out;
}

// A 3-point, 4-frame take with point 1 missing in frame 1 (residual -1) and
// point 2 missing in frame 2 (all zero). Values are multiples of 0.5 so
// every encoding reproduces them exactly.
Spec BasicSpec() {
  Spec s;
  s.labels = {"HEAD", "LHND", "RFT "};
  for (int f = 0; f < s.frames; ++f) {
    for (int p = 0; p < s.points; ++p) {
      s.xyz.push_back(100.5 * (p + 1) + f);
      s.xyz.push_back(-20.0 * (p + 1) - f * 0.5);
      s.xyz.push_back(1500.0 - 300 * p + f * 2);
      s.residual.push_back(1);
    }
  }
  s.residual[1 * 3 + 1] = -1;
  for (int a = 0; a < 3; ++a) s.xyz[(2 * 3 + 2) * 3 + a] = 0;
  return s;
}

Result<Motion> ReadBytes(const std::string& bytes,
                         const std::string& path = "synthetic.c3d") {
  return ReadC3d(path, bytes);
}

void ExpectBasic(const Spec& s, const Motion& m) {
  EXPECT_EQ(m.format, "c3d");
  EXPECT_DOUBLE_EQ(m.fps, s.rate);
  ASSERT_EQ(m.frame_count, s.frames);
  ASSERT_EQ(m.point_count(), static_cast<std::size_t>(s.points));
  EXPECT_EQ(m.point_names, (std::vector<std::string>{"HEAD", "LHND", "RFT"}));
  EXPECT_TRUE(m.parents.empty());
  EXPECT_TRUE(m.edges.empty());
  ASSERT_EQ(m.positions.size(), s.xyz.size());
  for (int f = 0; f < s.frames; ++f) {
    for (int p = 0; p < s.points; ++p) {
      const bool missing = (f == 1 && p == 1) || (f == 2 && p == 2);
      EXPECT_EQ(m.is_present(f, p), !missing) << "frame " << f << " pt " << p;
      if (missing) continue;
      for (int a = 0; a < 3; ++a) {
        const std::size_t i =
            (static_cast<std::size_t>(f) * s.points + p) * 3 + a;
        EXPECT_EQ(m.positions[i], s.xyz[i]) << "f" << f << " p" << p;
      }
    }
  }
  EXPECT_EQ(m.unit, Unit::kMillimetre);
  EXPECT_EQ(m.unit_source, Provenance::kFile);
}

// ---- Synthetic files ----------------------------------------------------

TEST(C3dReader, EveryProcessorAndStorageTypeReadsBack) {
  for (Proc proc : {kIntel, kDec, kMips}) {
    for (bool is_float : {false, true}) {
      for (int analog : {0, 2}) {
        Spec s = BasicSpec();
        s.proc = proc;
        s.is_float = is_float;
        s.analog_channels = analog;
        s.analog_spf = 3;
        SCOPED_TRACE("proc " + std::to_string(proc) + " float " +
                     std::to_string(is_float) + " analog " +
                     std::to_string(analog));
        Result<Motion> r = ReadBytes(WriteC3d(s));
        ASSERT_TRUE(r.ok()) << r.status().message();
        ExpectBasic(s, *r);
        EXPECT_EQ(r->up, UpAxis::kZ);
        EXPECT_EQ(r->up_source, Provenance::kDefault);
        EXPECT_TRUE(r->warnings.empty()) << AllWarnings(*r);
      }
    }
  }
}

TEST(C3dReader, PaddedStringsLabels2DuplicatesAndNumericLabels) {
  Spec s = BasicSpec();
  s.points = 3;
  s.labels = {std::string("\0A\0\0", 4), "1000", "1000"};
  s.labels_in_first = 2;  // the third label lives in LABELS2
  s.units = std::string("mm\0\0", 4);
  Result<Motion> r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->point_names, (std::vector<std::string>{"A", "1000", "1000#2"}));
  EXPECT_EQ(r->unit, Unit::kMillimetre);
  EXPECT_EQ(r->unit_source, Provenance::kFile);
  EXPECT_TRUE(HasWarning(*r, "duplicate")) << AllWarnings(*r);
}

// Issue 9, fault 4, end to end: POINT:LABELS all "A" for POINT:USED
// 65,025 (the 66 kB file took about 3 minutes; the look-ups are
// counted in UniqueNames.RegressionSixtyFiveThousandCopiesTakeLinearLookups).
TEST(C3dReader, SixtyFiveThousandDuplicateLabelsAreNumberedInOrder) {
  Spec s;
  s.points = 65025;
  s.frames = 1;
  s.label_len = 1;
  s.labels_grid = 255;
  s.labels.assign(s.points, "A");
  for (int p = 0; p < s.points; ++p) {
    s.xyz.insert(s.xyz.end(), {1.0 * (p % 100), 2.0 * (p / 100), 100.0});
    s.residual.push_back(1);
  }
  Result<Motion> r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->point_names.size(), 65025u);
  EXPECT_EQ(r->point_names[0], "A");
  EXPECT_EQ(r->point_names[1], "A#2");
  EXPECT_EQ(r->point_names[65024], "A#65025");
  EXPECT_TRUE(HasWarning(*r, "65024 duplicate point label(s)"))
      << AllWarnings(*r);
}

TEST(C3dReader, UnitsInMetresAndMissingUnits) {
  Spec s = BasicSpec();
  s.is_float = true;
  s.units = "m";
  Result<Motion> r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->unit, Unit::kMetre);
  EXPECT_EQ(r->unit_source, Provenance::kFile);

  s.has_units = false;
  r = ReadBytes(WriteC3d(s), "nounits.c3d");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->unit, Unit::kMillimetre);
  EXPECT_EQ(r->unit_source, Provenance::kDefault);
  EXPECT_TRUE(HasWarning(*r, "nounits.c3d: POINT:UNITS absent; assuming mm"))
      << AllWarnings(*r);
}

TEST(C3dReader, YScreenGivesTheUpAxisWhenTheMarkersAgree) {
  // BasicSpec's markers are tallest along z.
  Spec s = BasicSpec();
  s.y_screen = "+Z";
  Result<Motion> r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->up, UpAxis::kZ);
  EXPECT_EQ(r->up_source, Provenance::kFile);

  // "+Y" on z-tall markers (ART writes that): default z, with a warning.
  s.y_screen = "+Y";
  r = ReadBytes(WriteC3d(s), "art.c3d");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->up, UpAxis::kZ);
  EXPECT_EQ(r->up_source, Provenance::kDefault);
  EXPECT_TRUE(HasWarning(*r,
                         "art.c3d: POINT:Y_SCREEN says '+Y' but the "
                         "markers extend furthest along z"))
      << AllWarnings(*r);

  // "+Y" on y-tall markers: y from the file.
  for (std::size_t i = 0; i < s.xyz.size(); i += 3)
    std::swap(s.xyz[i + 1], s.xyz[i + 2]);
  r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->up, UpAxis::kY);
  EXPECT_EQ(r->up_source, Provenance::kFile);

  // "+Z" on x-tall markers (Phoenix writes that): x-up, inferred, warned.
  for (std::size_t i = 0; i < s.xyz.size(); i += 3)
    std::swap(s.xyz[i], s.xyz[i + 1]);
  s.y_screen = "+Z";
  r = ReadBytes(WriteC3d(s), "phoenix.c3d");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->up, UpAxis::kX);
  EXPECT_EQ(r->up_source, Provenance::kInferred);
  EXPECT_TRUE(HasWarning(*r,
                         "phoenix.c3d: POINT:Y_SCREEN says '+Z' but the "
                         "markers extend furthest along x; read as x-up"))
      << AllWarnings(*r);
}

TEST(C3dReader, HeaderOnlyFileWithoutPointParameters) {
  Spec s = BasicSpec();
  s.is_float = true;
  s.point_group = false;
  s.analog_group = false;
  Result<Motion> r = ReadBytes(WriteC3d(s), "bare.c3d");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 4);
  EXPECT_DOUBLE_EQ(r->fps, 100);
  EXPECT_EQ(r->point_names,
            (std::vector<std::string>{"Point1", "Point2", "Point3"}));
  EXPECT_EQ(r->positions[3], s.xyz[3]);
  EXPECT_EQ(r->unit_source, Provenance::kDefault);
  EXPECT_TRUE(HasWarning(*r, "no POINT parameters")) << AllWarnings(*r);
}

TEST(C3dReader, AllResidualsNegativeWithRealCoordinatesKeepsThePoints) {
  Spec s = BasicSpec();
  s.is_float = true;
  for (double& res : s.residual) res = -1;
  // SIMI's sentinel for an invalid point.
  for (int a = 0; a < 3; ++a) s.xyz[(3 * 3 + 0) * 3 + a] = -1e9;
  Result<Motion> r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  // Only the all-zero point of frame 2 and the sentinel of frame 3 are
  // missing.
  ASSERT_FALSE(r->present.empty());
  for (int f = 0; f < s.frames; ++f)
    for (int p = 0; p < s.points; ++p)
      EXPECT_EQ(r->is_present(f, p),
                !(f == 2 && p == 2) && !(f == 3 && p == 0));
  EXPECT_EQ(r->positions[(3 * 3 + 0) * 3], 0);
  EXPECT_TRUE(HasWarning(*r, "negative residual")) << AllWarnings(*r);
}

TEST(C3dReader, NothingMissingLeavesPresentEmpty) {
  Spec s = BasicSpec();
  for (double& res : s.residual) res = 0;
  for (double& v : s.xyz) v = v == 0 ? 7 : v;
  Result<Motion> r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->present.empty());
}

TEST(C3dReader, FrameCountDisagreementsTrustTheData) {
  // Header one less than POINT:FRAMES, data for POINT:FRAMES: 4 frames.
  Spec s = BasicSpec();
  s.header_frames = 3;
  Result<Motion> r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 4);
  EXPECT_TRUE(HasWarning(*r, "frames")) << AllWarnings(*r);

  // POINT:FRAMES one more than the data (Phoenix): the header's 4 fits.
  // Use a frame big enough that a fifth frame cannot hide in the padding.
  s = BasicSpec();
  s.analog_channels = 40;
  s.analog_spf = 4;
  s.point_frames = 5;
  r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 4);
  EXPECT_TRUE(HasWarning(*r, "POINT:FRAMES says 5")) << AllWarnings(*r);
  ExpectBasic(s, *r);
}

TEST(C3dReader, ZeroPointDataStartFallsBackToTheHeader) {
  Spec s = BasicSpec();
  s.point_data_start = 0;
  Result<Motion> r = ReadBytes(WriteC3d(s));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectBasic(s, *r);
  EXPECT_TRUE(HasWarning(*r, "POINT:DATA_START")) << AllWarnings(*r);
}

// Issue 9, fault 7: a header rate of 2.4e-41 Hz (a denormal float) passed
// the old "> 0" check; rates outside 0.1 Hz..100 kHz fail the file, with or
// without POINT:RATE.
TEST(C3dReader, RegressionImplausibleFrameRatesFail) {
  for (double rate : {2.4e-41, 0.05, 2e5}) {
    Spec s = BasicSpec();
    s.rate = rate;
    Result<Motion> r = ReadBytes(WriteC3d(s), "rate.c3d");
    ASSERT_FALSE(r.ok()) << rate;
    EXPECT_NE(r.status().message().find("rate.c3d: byte 20: no plausible "
                                        "frame rate"),
              std::string::npos)
        << r.status().message();
    s.point_group = false;  // the header's rate alone
    r = ReadBytes(WriteC3d(s), "rate.c3d");
    ASSERT_FALSE(r.ok()) << rate;
  }
  Spec s = BasicSpec();
  s.rate = 0.1;
  EXPECT_TRUE(ReadBytes(WriteC3d(s)).ok());
}

// Issue 9, fault 3 for C3D: a header that declares 65,535 frames of 65,535
// points in a file that holds none of them.
TEST(C3dReader, RegressionDeclaredPointsTimesFramesBeyondTheBudgetFail) {
  Spec s = BasicSpec();
  s.points = 0;
  s.frames = 0;
  s.xyz.clear();
  s.residual.clear();
  s.labels.clear();
  s.header_frames = 65535;
  s.point_frames = 65535;
  std::string bytes = WriteC3d(s);
  internal::ReadLimits limits;
  limits.max_take_bytes = 1000;  // 15 frames of no point
  Result<Motion> r = ReadC3d("budget.c3d", bytes, limits);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("budget.c3d: byte "), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("too large for memory"),
            std::string::npos)
      << r.status().message();
}

TEST(C3dReader, TruncatedFiles) {
  Spec s = BasicSpec();
  s.analog_channels = 40;
  s.analog_spf = 4;  // 332 bytes a frame
  const std::string full = WriteC3d(s);
  const std::size_t data_start = 1024;  // header + one parameter block
  ASSERT_EQ(static_cast<unsigned char>(full[16]), 3);

  // Two and a half frames: two are read, with a warning.
  const std::size_t frame = (3 * 4 + 160) * 2;
  Result<Motion> r =
      ReadBytes(full.substr(0, data_start + 2 * frame + 100), "cut.c3d");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frame_count, 2);
  EXPECT_TRUE(HasWarning(*r, "cut.c3d: data section is shorter than declared"))
      << AllWarnings(*r);

  // Not one complete frame: an error naming the file and a byte offset.
  r = ReadBytes(full.substr(0, data_start + 10), "cut.c3d");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kCorrupt);
  EXPECT_NE(r.status().message().find("cut.c3d: byte "), std::string::npos)
      << r.status().message();

  // Shorter than the header; empty.
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{100},
                        std::size_t{511}, std::size_t{600}}) {
    r = ReadBytes(full.substr(0, n), "cut.c3d");
    ASSERT_FALSE(r.ok()) << n;
    EXPECT_EQ(r.status().message().rfind("cut.c3d: byte ", 0), 0u)
        << r.status().message();
  }
  // Every other length: no crash, and an error names the file.
  for (std::size_t n = 0; n < full.size(); n += 7) {
    r = ReadBytes(full.substr(0, n), "cut.c3d");
    if (!r.ok())
      EXPECT_EQ(r.status().message().rfind("cut.c3d: byte ", 0), 0u)
          << r.status().message();
  }
}

TEST(C3dReader, FlippedBytesGiveClearErrorsOrAtLeastNoCrash) {
  const Spec s = BasicSpec();
  const std::string good = WriteC3d(s);
  auto flipped = [&](std::size_t at, unsigned char to) {
    std::string b = good;
    b[at] = static_cast<char>(to);
    return b;
  };
  // The 0x50 key.
  Result<Motion> r = ReadBytes(flipped(1, 0x51), "flip.c3d");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            "flip.c3d: byte 1: expected the C3D key 0x50, found 0x51 (not a "
            "C3D file)");
  // The parameter block pointer.
  r = ReadBytes(flipped(0, 0xC8), "flip.c3d");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("flip.c3d: byte 0: parameter pointer "
                                      "out of range"),
            std::string::npos)
      << r.status().message();
  // The processor type.
  r = ReadBytes(flipped(512 + 3, 0x10), "flip.c3d");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("flip.c3d: byte 515: unknown processor"),
            std::string::npos)
      << r.status().message();
  // The type byte of the first parameter (POINT group record is 4 bytes of
  // parameter header + 2 + 5 + 2 + 1 + 4; then USED: 2 + 4 + 2 = type byte).
  const std::size_t used_type = 512 + 4 + 14 + 8;
  ASSERT_EQ(good[used_type], 2);
  r = ReadBytes(flipped(used_type, 7), "flip.c3d");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(
      r.status().message().find("flip.c3d: byte " + std::to_string(used_type) +
                                ": parameter 'USED' has unknown type 7"),
      std::string::npos)
      << r.status().message();
  // A next-record offset pointing far beyond the section (or backwards):
  // the walk ends there with a warning, like SGI sgi_int.c3d's last record.
  for (unsigned char high : {0x7f, 0x80}) {
    r = ReadBytes(flipped(512 + 4 + 2 + 5 + 1, high), "flip.c3d");
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_TRUE(HasWarning(*r,
                           "flip.c3d: parameter record 'POINT' (byte "
                           "516) points to byte"))
        << AllWarnings(*r);
    EXPECT_TRUE(HasWarning(*r, "outside the parameter section"));
  }
  // Parameter data running past the end of the file.
  {
    std::string b = good.substr(0, 1024);
    b[512 + 2] = 4;  // claims 4 parameter blocks
    const std::size_t labels_dims = b.find("LABELS") + 6 + 2 + 2;
    ASSERT_EQ(b[labels_dims], 4);
    b[labels_dims + 1] = static_cast<char>(200);  // 200 labels of 4 bytes
    b.resize(labels_dims + 10);
    r = ReadBytes(b, "flip.c3d");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("parameter 'LABELS' data (800 x 1 "
                                        "bytes) run past the end of the file"),
              std::string::npos)
        << r.status().message();
  }

  // Every byte of header and parameters, several values: never a crash or
  // an exception; any error names the file and a byte.
  for (std::size_t at = 0; at < 1024; ++at) {
    for (unsigned char v : {0x00, 0x01, 0x7f, 0x80, 0xff}) {
      r = ReadBytes(flipped(at, v), "flip.c3d");
      if (!r.ok()) {
        EXPECT_EQ(r.status().message().rfind("flip.c3d: byte ", 0), 0u)
            << r.status().message();
      } else {
        const Motion& m = *r;
        EXPECT_EQ(
            m.positions.size(),
            m.point_count() * 3 * static_cast<std::size_t>(m.frame_count));
        EXPECT_TRUE(m.present.empty() ||
                    m.present.size() ==
                        m.point_count() *
                            static_cast<std::size_t>(m.frame_count));
      }
    }
  }
}

// The committed fixture is exactly what the writer produces (regenerate with
// KINESPHERE_REGENERATE_FIXTURES=1) and reads back like the synthetic file.
TEST(C3dReader, CommittedFixtures) {
  struct Fixture {
    const char* name;
    Proc proc;
    bool is_float;
  };
  for (const Fixture& fx : {Fixture{"tiny_intel_int.c3d", kIntel, false},
                            Fixture{"tiny_dec_float.c3d", kDec, true},
                            Fixture{"tiny_mips_int.c3d", kMips, false}}) {
    Spec s = BasicSpec();
    s.proc = fx.proc;
    s.is_float = fx.is_float;
    s.analog_channels = 2;
    s.analog_spf = 2;
    const std::string bytes = WriteC3d(s);
    const std::string path = FixturePath(std::string("c3d/") + fx.name);
    ASSERT_TRUE(testing::MatchesFixture(std::string("c3d/") + fx.name, bytes));
    Result<Motion> r = ReadC3d(path, ReadFile(path));
    ASSERT_TRUE(r.ok()) << r.status().message();
    ExpectBasic(s, *r);
  }
}

// ---- The real files ------------------------------------------------------

struct RealFile {
  const char* path;
  int points;
  int frames;
  double rate;
  Unit unit;
  Provenance unit_source;
};

TEST(C3dReader, EveryRealFileReads) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  const auto mm = Unit::kMillimetre;
  const auto m = Unit::kMetre;
  const auto file = Provenance::kFile;
  const auto def = Provenance::kDefault;
  // Frames are what the data hold: the Phoenix files (sample_13) declare one
  // frame more in POINT:FRAMES than they contain, and the header is right.
  const std::vector<RealFile> files = {
      {"ammr/2014001_C1_01.c3d", 52, 387, 100, mm, file},
      {"ammr/2014001_ST.c3d", 52, 1, 100, mm, file},
      {"c3dio/sample_01/Eb015pi.c3d", 26, 450, 50, mm, file},
      {"c3dio/sample_01/Eb015pr.c3d", 26, 450, 50, mm, file},
      {"c3dio/sample_01/Eb015si.c3d", 26, 450, 50, mm, file},
      {"c3dio/sample_01/Eb015sr.c3d", 26, 450, 50, mm, file},
      {"c3dio/sample_01/Eb015vi.c3d", 26, 450, 50, mm, file},
      {"c3dio/sample_02/dec_real.c3d", 36, 89, 50, mm, file},
      {"c3dio/sample_02/sgi_int.c3d", 36, 89, 50, mm, file},
      {"c3dio/sample_03/gait-raw.c3d", 27, 142, 50, mm, file},
      {"c3dio/sample_06/MACsample.c3d", 33, 180, 60, mm, file},
      {"c3dio/sample_11/evart.c3d", 22, 243, 60, mm, file},
      {"c3dio/sample_13/Dance.c3d", 40, 499, 65.0533447265625, mm, file},
      {"c3dio/sample_13/golfswing.c3d", 29, 514, 107.5268783569336, mm, file},
      {"c3dio/sample_13/golfswing1.c3d", 29, 513, 107.5268783569336, mm, file},
      {"c3dio/sample_16/basketball.c3d", 22, 34, 25.000001907348633, mm, def},
      {"c3dio/sample_16/giant.c3d", 29, 355, 50, mm, def},
      {"c3dio/sample_20/phasespace_sample.c3d", 40, 701, 30, mm, def},
      {"c3dio/sample_22/BKINtechnologies.c3d", 2, 5065, 1000, m, file},
      {"c3dio/sample_24/MotionMonitorC3D.c3d", 8, 840, 140, m, file},
      {"c3dio/sample_29/Facial-Sing.c3d", 38, 3000, 100, mm, file},
      {"c3dio/sample_34/Basketball.c3d", 64, 774, 120, mm, file},
      {"c3dio/sample_37/ART-Human_real.c3d", 63, 966, 60, mm, file},
      {"pyomeca/markers_analogs.c3d", 51, 580, 100, mm, file},
  };
  // Every .c3d under those folders is listed above. None of them is too
  // malformed to read, so there is no list of expected errors.
  std::size_t on_disk = 0;
  for (const char* sub : {"c3dio", "ammr", "pyomeca"})
    for (const auto& e :
         std::filesystem::recursive_directory_iterator(dir + "/" + sub))
      if (e.path().extension() == ".c3d") ++on_disk;
  EXPECT_EQ(on_disk, files.size());

  std::map<std::string, Motion> read;
  for (const RealFile& f : files) {
    const std::string path = dir + "/" + f.path;
    SCOPED_TRACE(path);
    Result<Motion> r = ReadC3d(path, ReadFile(path));
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->format, "c3d");
    EXPECT_EQ(static_cast<int>(r->point_count()), f.points);
    EXPECT_EQ(r->frame_count, f.frames);
    EXPECT_NEAR(r->fps, f.rate, 1e-6);
    EXPECT_EQ(r->unit, f.unit);
    EXPECT_EQ(r->unit_source, f.unit_source);
    EXPECT_EQ(r->positions.size(),
              static_cast<std::size_t>(f.points) * f.frames * 3);
    // Some point is present somewhere, with a plausible coordinate.
    bool any = false;
    for (int fr = 0; fr < r->frame_count && !any; ++fr)
      for (std::size_t p = 0; p < r->point_count() && !any; ++p)
        any = r->is_present(fr, p);
    EXPECT_TRUE(any);
    for (double v : r->positions) ASSERT_TRUE(std::isfinite(v));
    read.emplace(f.path, std::move(r).value());
  }

  // The five encodings of sample 01 hold the same take.
  const Motion& ref = read.at("c3dio/sample_01/Eb015pr.c3d");
  for (const char* other :
       {"c3dio/sample_01/Eb015pi.c3d", "c3dio/sample_01/Eb015si.c3d",
        "c3dio/sample_01/Eb015sr.c3d", "c3dio/sample_01/Eb015vi.c3d"}) {
    const Motion& o = read.at(other);
    ASSERT_EQ(o.positions.size(), ref.positions.size());
    EXPECT_EQ(o.point_names, ref.point_names);
    double worst = 0;
    for (std::size_t i = 0; i < ref.positions.size(); ++i)
      if (o.is_present(static_cast<int>(i / 3 / 26), (i / 3) % 26))
        worst = std::max(worst, std::fabs(o.positions[i] - ref.positions[i]));
    EXPECT_LT(worst, 0.1) << other;
    EXPECT_EQ(o.present, ref.present) << other;
  }

  // Quirks.
  const Motion& mac = read.at("c3dio/sample_06/MACsample.c3d");
  EXPECT_EQ(mac.point_names[3], "RTHI#2");
  const Motion& giant = read.at("c3dio/sample_16/giant.c3d");
  EXPECT_TRUE(HasWarning(giant, "negative residual")) << AllWarnings(giant);
  EXPECT_TRUE(HasWarning(giant, "POINT:UNITS absent")) << AllWarnings(giant);
  const Motion& phase = read.at("c3dio/sample_20/phasespace_sample.c3d");
  EXPECT_TRUE(HasWarning(phase, "no POINT parameters")) << AllWarnings(phase);
  EXPECT_EQ(phase.point_names.front(), "Point1");
  const Motion& dance = read.at("c3dio/sample_13/Dance.c3d");
  EXPECT_TRUE(HasWarning(dance, "POINT:FRAMES says 500")) << AllWarnings(dance);
  EXPECT_TRUE(HasWarning(dance, "POINT:DATA_START")) << AllWarnings(dance);
  EXPECT_EQ(dance.point_names.front(), "Channel101");
  EXPECT_EQ(dance.up, UpAxis::kX);  // Phoenix: Y_SCREEN "+Z", bodies along x
  EXPECT_EQ(read.at("c3dio/sample_13/golfswing.c3d").up, UpAxis::kX);
  const Motion& mm_monitor = read.at("c3dio/sample_24/MotionMonitorC3D.c3d");
  EXPECT_EQ(mm_monitor.point_names[1], "M1");
  const Motion& art = read.at("c3dio/sample_37/ART-Human_real.c3d");
  EXPECT_EQ(art.point_names.front(), "Human1:PELV");
  EXPECT_EQ(art.up, UpAxis::kZ);  // Y_SCREEN "+Y", but the data are z-up
  EXPECT_EQ(art.up_source, Provenance::kDefault);
  for (std::size_t i = 0; i < giant.positions.size(); ++i)
    ASSERT_LT(std::fabs(giant.positions[i]), 100) << i;  // metres, no -1e9
  EXPECT_FALSE(giant.present.empty());
  const Motion& xsens = read.at("c3dio/sample_34/Basketball.c3d");
  EXPECT_EQ(xsens.up, UpAxis::kZ);
  EXPECT_EQ(xsens.up_source, Provenance::kFile);
  EXPECT_TRUE(HasWarning(xsens, "POINT:RATE")) << AllWarnings(xsens);
}

// Debug aid (not a test): prints every real file's summary and warnings.
TEST(C3dReader, DISABLED_PrintRealFiles) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  for (const char* sub : {"c3dio", "ammr", "pyomeca"})
    for (const auto& e :
         std::filesystem::recursive_directory_iterator(dir + "/" + sub)) {
      if (e.path().extension() != ".c3d") continue;
      Result<Motion> r = ReadC3d(e.path().string(), ReadFile(e.path()));
      if (!r.ok()) {
        printf("ERROR %s\n", r.status().message().c_str());
        continue;
      }
      const Motion& m = *r;
      std::size_t missing = 0;
      for (auto f : m.present) missing += f == 0;
      double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
      for (int f = 0; f < m.frame_count; ++f)
        for (std::size_t p = 0; p < m.point_count(); ++p)
          if (m.is_present(f, p))
            for (int a = 0; a < 3; ++a) {
              lo[a] = std::min(lo[a], m.frame(f)[p * 3 + a]);
              hi[a] = std::max(hi[a], m.frame(f)[p * 3 + a]);
            }
      printf(
          "%s: %zu pts %d frames %.3f Hz unit %s(%s) up %s(%s) missing %zu "
          "range x[%.0f,%.0f] y[%.0f,%.0f] z[%.0f,%.0f] first '%s'\n",
          e.path().string().c_str(), m.point_count(), m.frame_count, m.fps,
          std::string(UnitName(m.unit)).c_str(),
          std::string(ProvenanceName(m.unit_source)).c_str(),
          std::string(UpAxisName(m.up)).c_str(),
          std::string(ProvenanceName(m.up_source)).c_str(), missing, lo[0],
          hi[0], lo[1], hi[1], lo[2], hi[2],
          m.point_names.empty() ? "" : m.point_names[0].c_str());
      for (const auto& w : m.warnings) printf("    W %s\n", w.c_str());
    }
}

}  // namespace
}  // namespace kinesphere::internal
