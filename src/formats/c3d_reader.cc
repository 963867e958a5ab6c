// C3D reader (internal): ReadC3d, declared in readers.h.
//
// Layout (c3d.org user guide): the file is a sequence of 512-byte blocks.
// Block 1 is the header (byte 0: first parameter block, byte 1: 0x50, then
// 16-bit words: point count, analog values per frame, first/last frame, max
// gap, a 32-bit scale factor (negative = float data), data start block,
// analog samples per frame, a 32-bit frame rate). The parameter section
// starts with a 4-byte header whose 4th byte is the processor type (84 Intel
// = little-endian IEEE, 85 DEC = little-endian words with VAX F floats, 86
// MIPS = big-endian IEEE); all numbers in the file, the header's included,
// use that encoding. Then come group and parameter records until a record
// with a zero name length, a zero group id or a zero next-offset. The data
// section holds, per frame, POINT:USED quadruples (x, y, z, residual word)
// followed by the analog samples, all int16 (scaled by POINT:SCALE) or all
// float.
//
// Policy for the real-world deviations this reader tolerates (each one adds a
// warning to the Motion):
//  * No POINT group at all (PhaseSpace): everything comes from the header.
//  * The parameter walk ends at the header's data start (or the declared
//    block count); a next-record pointer leaving the section marks the last
//    record (SGI sgi_int.c3d, Phoenix files) instead of failing.
//  * POINT:DATA_START 0 or pointing into the header/parameter section
//    (Phoenix): the header's data start block is used.
//  * Frame counts: the candidates POINT:FRAMES, the header's last-first+1 and
//    TRIAL:ACTUAL_START/END_FIELD are checked against the bytes present; the
//    largest one whose frames are all complete wins. When none fits, the
//    complete frames are read (an error only when there is not one).
//  * Analog values per frame: ANALOG:USED x samples-per-frame (header word 10,
//    else ANALOG:RATE / POINT:RATE), or the header's word 3 when that is what
//    fits the file (MotionMonitor stores the channel count there).
//  * Missing markers: a negative residual word or x = y = z = 0 exactly, or a
//    non-finite coordinate. If EVERY point of EVERY frame has a negative
//    residual yet some coordinates are non-zero (SIMI giant.c3d), the flags
//    are taken to be meaningless: they are ignored and a warning says so.
//  * Labels: POINT:LABELS, LABELS2, LABELS3 ... trimmed of NULs and spaces;
//    empty labels become "Point<n>" (1-based), duplicates get "#2", "#3"...
//  * Units: POINT:UNITS (kFile); absent or unrecognised -> mm (kDefault).
//  * Coordinates of magnitude >= 1e8 (SIMI's -1e9 sentinel) are missing.
//  * Up axis: POINT:Y_SCREEN "+Z"/"-Z" -> z, "+Y"/"-Y" -> y (kFile), but only
//    when the markers are tallest along that axis (writers fill Y_SCREEN by
//    rote); otherwise z, the C3D convention (kDefault), with a warning.
//
// Every read is bounds-checked and every allocation is bounded by the file
// size; malformed input yields Status::Corrupt("<path>: byte <n>: <why>").
//
// The reader follows the file's sections (as ezc3d's Header, Parameters and
// Data): C3dReader::Read reads the header, walks the parameters
// (c3d_parameters.{h,cc}, with the encoding-aware byte access), chooses the
// data layout (points, rate, scale, data start, storage, analog size,
// frames), then reads the labels, units and points and chooses the up axis.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "formats/c3d_parameters.h"
#include "formats/point_extent.h"
#include "formats/readers.h"
#include "formats/unique_names.h"

namespace kinesphere::internal {
namespace {

using c3d::Bytes;
using c3d::Params;
using c3d::Processor;
using c3d::Upper;

constexpr std::size_t kBlock = 512;
constexpr double kAbsurdCoordinate = 1e8;

// "%g" of a rate, for messages ("2.4e-41", "120").
std::string FormatRate(double r) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", r);
  return buf;
}

// The axis (0 x, 1 y, 2 z) along which the present points spread furthest,
// as the median over (up to 256 sampled) frames of max - min within a frame;
// nullopt when fewer than 3 points are present in the sampled frames.
std::optional<int> TallestAxis(const Motion& m) {
  const std::size_t P = m.point_count();
  if (P < 3 || m.frame_count <= 0) return std::nullopt;
  std::vector<double> extent[3];
  const int step = std::max(1, m.frame_count / 256);
  for (int f = 0; f < m.frame_count; f += step) {
    std::array<double, 3> e;
    if (PresentExtent(m, f, &e) < 3) continue;
    for (int a = 0; a < 3; ++a) extent[a].push_back(e[a]);
  }
  if (extent[0].empty()) return std::nullopt;
  double median[3];
  for (int a = 0; a < 3; ++a) {
    auto mid = extent[a].begin() + extent[a].size() / 2;
    std::nth_element(extent[a].begin(), mid, extent[a].end());
    median[a] = *mid;
  }
  int best = 0;
  for (int a = 1; a < 3; ++a)
    if (median[a] > median[best]) best = a;
  return best;
}

// Block 1's values (the header), in the file's encoding.
struct Header {
  int param_block = 0;          // byte 0: the first parameter block, 1-based
  std::size_t param_start = 0;  // its byte offset
  int points = 0;               // word 2
  int analog = 0;               // word 3: analog values per frame
  int first = 0;                // word 4: the first frame number
  int last = 0;                 // word 5: the last frame number
  double scale = 0;             // words 7-8: the point scale, < 0: float data
  int data_start = 0;           // word 9: the first data block
  int analog_spf = 0;           // word 10: analog samples per frame
  double rate = 0;              // words 11-12: the frame rate
};

// The shape of the data section, as ChooseLayout decides it.
struct Layout {
  int points = 0;
  double scale = 0;  // POINT:SCALE, else the header's; finite
  bool is_float = false;
  std::size_t data_start = 0;  // byte offset of the first frame
  std::size_t analog = 0;      // analog values per frame
  std::size_t frames = 0;
  std::size_t frame_bytes = 0;
};

// How one storage type and analog size fit the data section: the largest
// declared frame count whose frames are all present.
struct Fit {
  bool ok = false;
  bool exact = false;  // less than a block or a frame of padding is left
  std::size_t frames = 0;
  std::string from;  // where that count is declared
};

// What the file declares about the data section's size, each list in order
// of preference; ChooseLayout weighs them against the bytes present.
struct LayoutCandidates {
  std::size_t points = 0;
  std::size_t data_bytes = 0;
  // Frame counts, each with where it is declared (the first: POINT:FRAMES
  // when present).
  std::vector<std::pair<std::size_t, std::string>> frames;
  std::vector<std::size_t> analog;  // analog values per frame
  std::vector<bool> is_float;       // storage types

  // Bytes of one frame: 4 words per point (x, y, z, residual) and `an`
  // analog words, of 4 bytes (float) or 2 (int).
  std::size_t FrameBytes(bool fl, std::size_t an) const {
    return (points * 4 + an) * (fl ? 4 : 2);
  }

  Fit TryFit(bool fl, std::size_t an) const {
    bool any_declared = false;
    for (const auto& c : frames) any_declared |= c.first > 0;
    Fit fit;
    const std::size_t fb = FrameBytes(fl, an);
    for (const auto& [n, from] : frames) {
      if (any_declared && n == 0) continue;
      if (fb != 0 && n > data_bytes / fb) continue;
      if (!fit.ok || n > fit.frames) {
        fit.ok = true;
        fit.frames = n;
        fit.from = from;
        const std::size_t left = data_bytes - (fb == 0 ? 0 : n * fb);
        fit.exact = left < std::max<std::size_t>(fb, kBlock);
      }
    }
    return fit;
  }
};

// One read of one file, in the order of its sections (ezc3d's Header,
// Parameters and Data): Read() runs the steps below, each filling the
// members the next ones use; the first failed Status ends the read.
class C3dReader {
 public:
  C3dReader(const std::string& path, std::string_view bytes,
            std::uint64_t max_take_bytes)
      : path_(path), raw_(bytes), b_(bytes), max_take_bytes_(max_take_bytes) {}

  Result<Motion> Read();

 private:
  Status Corrupt(std::size_t offset, const std::string& why) const {
    return c3d::Corrupt(path_, offset, why);
  }
  void Warn(const std::string& what) {
    motion_.warnings.push_back(path_ + ": " + what);
  }

  // Block 1 and the processor type: fills header_ and b_'s encoding.
  Status ReadHeader();
  // Where the parameter section ends (see there); c3d::ReadParameters
  // walks it into params_.
  std::size_t ParameterSectionEnd() const;
  // Points, rate (motion_.fps), scale, data start, storage, analog size and
  // frames: fills layout_.
  Status ChooseLayout();
  int ChoosePointCount();
  Status ChooseRate();
  double ChooseScale() const;
  Status ChooseDataStart();
  LayoutCandidates DeclaredLayouts() const;
  Status FitDataSection(const LayoutCandidates& candidates);
  Status CheckTakeSize() const;
  // The sections of the Motion, from params_ and layout_.
  void ReadLabels();
  void ReadUnits();
  void ReadPoints();
  void ChooseUpAxis();

  const std::string& path_;
  std::string_view raw_;
  Bytes b_;
  const std::uint64_t max_take_bytes_;
  Header header_;
  Params params_;
  bool has_point_group_ = false;
  Layout layout_;
  Motion motion_;
};

Result<Motion> C3dReader::Read() {
  KINESPHERE_RETURN_IF_ERROR(ReadHeader());
  KINESPHERE_RETURN_IF_ERROR(
      c3d::ReadParameters(path_, raw_, b_, header_.param_start,
                          ParameterSectionEnd(), &params_, &motion_.warnings));
  motion_.format = "c3d";
  KINESPHERE_RETURN_IF_ERROR(ChooseLayout());
  ReadLabels();
  ReadUnits();
  ReadPoints();
  ChooseUpAxis();
  return std::move(motion_);
}

Status C3dReader::ReadHeader() {
  if (b_.size() < kBlock)
    return Corrupt(b_.size(), "file is " + std::to_string(b_.size()) +
                                  " bytes, shorter than the 512-byte C3D "
                                  "header (truncated?)");
  if (b_.U8(1) != 0x50) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", b_.U8(1));
    return Corrupt(1, std::string("expected the C3D key 0x50, found ") + hex +
                          " (not a C3D file)");
  }
  const int param_block = b_.U8(0);
  if (param_block < 2)
    return Corrupt(0, "parameter block number " + std::to_string(param_block) +
                          " is invalid (must be 2 or more)");
  const std::size_t param_start = (param_block - 1) * kBlock;
  if (!b_.Has(param_start, 4))
    return Corrupt(0, "parameter pointer out of range: block " +
                          std::to_string(param_block) + " starts at byte " +
                          std::to_string(param_start) + " of a " +
                          std::to_string(b_.size()) + "-byte file");
  const int proc = b_.U8(param_start + 3);
  switch (proc) {
    case 84:
      b_.set_processor(Processor::kIntel);
      break;
    case 85:
      b_.set_processor(Processor::kDec);
      break;
    case 86:
      b_.set_processor(Processor::kMips);
      break;
    default:
      return Corrupt(param_start + 3,
                     "unknown processor type " + std::to_string(proc) +
                         " (expected 84 Intel, 85 DEC or 86 MIPS)");
  }
  // The header's numbers use the encoding the parameter section names.
  header_.param_block = param_block;
  header_.param_start = param_start;
  header_.points = b_.U16(2);
  header_.analog = b_.U16(4);
  header_.first = b_.U16(6);
  header_.last = b_.U16(8);
  header_.scale = b_.F32(12);
  header_.data_start = b_.U16(16);
  header_.analog_spf = b_.U16(18);
  header_.rate = b_.F32(20);
  return Status::Ok();
}

// The parameter section ends at the header's data start when that lies
// after it (Phoenix files declare too few parameter blocks but go on
// writing records up to the data), else after its declared block count,
// else at the end of the file.
std::size_t C3dReader::ParameterSectionEnd() const {
  const std::size_t param_start = header_.param_start;
  std::size_t param_end = 0;
  if (const int nblocks = b_.U8(param_start + 2); nblocks > 0)
    param_end = param_start + nblocks * kBlock;
  if (const std::size_t ds = static_cast<std::size_t>(header_.data_start);
      ds > 0 && (ds - 1) * kBlock > param_start)
    param_end = std::max(param_end, (ds - 1) * kBlock);
  if (param_end == 0) param_end = b_.size();
  return std::min(param_end, b_.size());
}

Status C3dReader::ChooseLayout() {
  has_point_group_ = params_.HasGroup("POINT");
  if (!has_point_group_)
    Warn(
        "no POINT parameters; points, frames, rate and scale taken from the "
        "header");
  layout_.points = ChoosePointCount();
  KINESPHERE_RETURN_IF_ERROR(ChooseRate());
  layout_.scale = ChooseScale();
  KINESPHERE_RETURN_IF_ERROR(ChooseDataStart());
  KINESPHERE_RETURN_IF_ERROR(FitDataSection(DeclaredLayouts()));
  return CheckTakeSize();
}

// POINT:USED, else the header's point count.
int C3dReader::ChoosePointCount() {
  int points = header_.points;
  if (auto used = params_.Number(b_, "POINT:USED", true)) {
    const int u = static_cast<int>(*used);
    if (u != header_.points)
      Warn("POINT:USED = " + std::to_string(u) + " but the header says " +
           std::to_string(header_.points) + " points; using POINT:USED");
    points = u;
  }
  return points;
}

// POINT:RATE, else the header's; either must be plausible.
Status C3dReader::ChooseRate() {
  auto plausible = [](double r) { return r >= kMinFps && r <= kMaxFps; };
  double rate = 0;
  if (auto r = params_.Number(b_, "POINT:RATE")) rate = *r;
  if (!plausible(rate)) {
    if (has_point_group_)
      Warn("POINT:RATE absent or implausible; using the header rate " +
           FormatRate(header_.rate) + " Hz");
    rate = header_.rate;
  }
  if (!plausible(rate))
    return Corrupt(20, "no plausible frame rate: the header says " +
                           FormatRate(header_.rate) +
                           " Hz, POINT:RATE is absent or implausible (the "
                           "plausible range is 0.1 to 100000 Hz)");
  motion_.fps = rate;
  return Status::Ok();
}

// The scale of integer data, whose sign also says the storage type: a
// non-zero finite POINT:SCALE, else the header's (0 when not finite).
double C3dReader::ChooseScale() const {
  double scale = header_.scale;
  if (auto s = params_.Number(b_, "POINT:SCALE")) {
    if (*s != 0 && std::isfinite(*s)) scale = *s;
  }
  if (!std::isfinite(scale)) scale = 0;
  return scale;
}

// POINT:DATA_START when it lies after the parameters, else the header's.
Status C3dReader::ChooseDataStart() {
  const int h_data_start = header_.data_start;
  const std::size_t min_data_block =
      static_cast<std::size_t>(header_.param_block) + 1;
  std::size_t data_block = 0;
  if (auto ds = params_.Number(b_, "POINT:DATA_START", true)) {
    const std::size_t d = static_cast<std::size_t>(*ds);
    if (d >= min_data_block) {
      data_block = d;
      if (static_cast<int>(d) != h_data_start)
        Warn("POINT:DATA_START = " + std::to_string(d) +
             " but the header says block " + std::to_string(h_data_start) +
             "; using POINT:DATA_START");
    } else {
      Warn("POINT:DATA_START = " + std::to_string(d) +
           " points into the header/parameter section; using the header's "
           "data start block " +
           std::to_string(h_data_start));
    }
  }
  if (data_block == 0) data_block = h_data_start;
  if (data_block < min_data_block)
    return Corrupt(16, "data start block " + std::to_string(data_block) +
                           " is invalid (the parameters start at block " +
                           std::to_string(header_.param_block) + ")");
  const std::size_t data_start = (data_block - 1) * kBlock;
  if (data_start > b_.size())
    return Corrupt(16, "data start block " + std::to_string(data_block) +
                           " (byte " + std::to_string(data_start) +
                           ") is beyond the end of the " +
                           std::to_string(b_.size()) + "-byte file");
  layout_.data_start = data_start;
  return Status::Ok();
}

// The declared frame counts, analog sizes and storage types.
LayoutCandidates C3dReader::DeclaredLayouts() const {
  LayoutCandidates c;
  c.points = static_cast<std::size_t>(layout_.points);
  c.data_bytes = b_.size() - layout_.data_start;
  if (auto f = params_.Number(b_, "POINT:FRAMES", true);
      f && *f >= 0 && *f < 1e9)
    c.frames.push_back({static_cast<std::size_t>(*f), "POINT:FRAMES"});
  const std::size_t h_frames =
      header_.last >= header_.first
          ? static_cast<std::size_t>(header_.last - header_.first + 1)
          : 0;
  c.frames.push_back({h_frames, "the header (last - first + 1)"});
  {
    auto s_lo = params_.Number(b_, "TRIAL:ACTUAL_START_FIELD", true, 0);
    auto s_hi = params_.Number(b_, "TRIAL:ACTUAL_START_FIELD", true, 1);
    auto e_lo = params_.Number(b_, "TRIAL:ACTUAL_END_FIELD", true, 0);
    auto e_hi = params_.Number(b_, "TRIAL:ACTUAL_END_FIELD", true, 1);
    if (s_lo && s_hi && e_lo && e_hi) {
      const double s = *s_lo + 65536.0 * *s_hi;
      const double e = *e_lo + 65536.0 * *e_hi;
      if (e >= s && e - s < 1e9)
        c.frames.push_back({static_cast<std::size_t>(e - s + 1),
                            "TRIAL:ACTUAL_START/END_FIELD"});
    }
  }
  // Analog values per frame: ANALOG:USED x samples per frame first.
  if (auto au = params_.Number(b_, "ANALOG:USED", true)) {
    std::size_t spf = static_cast<std::size_t>(header_.analog_spf);
    if (spf == 0) {
      if (auto ar = params_.Number(b_, "ANALOG:RATE");
          ar && *ar > 0 && *ar < 1e9)
        spf = static_cast<std::size_t>(std::lround(*ar / motion_.fps));
    }
    c.analog.push_back(static_cast<std::size_t>(*au) * spf);
  }
  c.analog.push_back(static_cast<std::size_t>(header_.analog));
  // Storage: the sign of the scale decides; the other sign is tried only
  // when the first does not fit the file at all.
  c.is_float = {layout_.scale < 0};
  if ((layout_.scale < 0) != (header_.scale < 0))
    c.is_float.push_back(header_.scale < 0);
  return c;
}

// Chooses (float?, analog, frames). The primary combination (the scale's
// sign, ANALOG:USED-based size) wins when one of the declared non-zero
// frame counts fits in it; another combination only when a declared count
// fits it exactly (leaving less than a block or a frame of padding). Else
// the primary combination's complete frames are read.
Status C3dReader::FitDataSection(const LayoutCandidates& c) {
  bool is_float = c.is_float[0];
  std::size_t analog = c.analog[0];
  Fit chosen = c.TryFit(is_float, analog);
  if (!chosen.ok) {
    for (bool fl : c.is_float) {
      for (std::size_t an : c.analog) {
        Fit f = c.TryFit(fl, an);
        if (f.ok && f.exact && !chosen.ok) {
          chosen = f;
          is_float = fl;
          analog = an;
        }
      }
    }
  }
  const std::size_t frame_bytes = c.FrameBytes(is_float, analog);
  const std::size_t data_bytes = c.data_bytes;
  std::size_t frames = chosen.frames;
  const std::size_t declared = c.frames[0].first;
  if (!chosen.ok) {
    const std::size_t complete = data_bytes / frame_bytes;  // frame_bytes > 0
    if (complete == 0)
      return Corrupt(layout_.data_start + data_bytes,
                     "data section is " + std::to_string(data_bytes) +
                         " bytes, shorter than one frame (" +
                         std::to_string(frame_bytes) + " bytes; " +
                         std::to_string(declared) + " frames declared)");
    frames = complete;
    Warn("data section is shorter than declared: " + std::to_string(declared) +
         " frames declared by " + c.frames[0].second + ", only " +
         std::to_string(complete) +
         " complete frames present (file ends at "
         "byte " +
         std::to_string(b_.size()) + "); reading those");
  } else {
    for (const auto& [n, from] : c.frames) {
      if (n != frames) {
        const bool fits = frame_bytes == 0 || n <= data_bytes / frame_bytes;
        Warn(from + " says " + std::to_string(n) + " frames, " + chosen.from +
             " says " + std::to_string(frames) + "; using " +
             std::to_string(frames) +
             (fits ? " (the larger count that fits the data)"
                   : " (the data hold only that many complete frames)"));
      }
    }
    const double scale = layout_.scale;
    if (is_float != (scale < 0))
      Warn(std::string("the point scale's sign says ") +
           (scale < 0 ? "float" : "integer") + " data but only " +
           (is_float ? "float" : "integer") + " data fit the file; using " +
           (is_float ? "float" : "integer"));
    if (analog != c.analog[0])
      Warn("ANALOG:USED x samples-per-frame = " + std::to_string(c.analog[0]) +
           " analog values per frame does not fit the file; using the "
           "header's " +
           std::to_string(analog));
  }
  layout_.is_float = is_float;
  layout_.analog = analog;
  layout_.frames = frames;
  layout_.frame_bytes = frame_bytes;
  return Status::Ok();
}

// With no bytes per frame nothing but the budget bounds the frames (the
// per-frame curve still costs memory); the flags of a missing point cost
// one byte more per point and frame.
Status C3dReader::CheckTakeSize() const {
  const std::size_t frames = layout_.frames;
  if (frames > static_cast<std::size_t>(INT32_MAX / 2))
    return Corrupt(8, "absurd frame count " + std::to_string(frames));
  const std::size_t P = static_cast<std::size_t>(layout_.points);
  const std::size_t max_frames =
      MaxTakeFrames(P, max_take_bytes_, static_cast<double>(P));
  if (frames > max_frames)
    return TakeTooLarge(path_ + ": byte " + std::to_string(layout_.data_start),
                        P, max_frames, max_take_bytes_, b_.size());
  return Status::Ok();
}

void C3dReader::ReadLabels() {
  const int points = layout_.points;
  std::vector<std::string> labels;
  for (int i = 1; labels.size() < static_cast<std::size_t>(points); ++i) {
    const std::string key =
        i == 1 ? "POINT:LABELS" : "POINT:LABELS" + std::to_string(i);
    auto strs = params_.Strings(raw_, key);
    if (!strs) break;
    for (auto& s : *strs) labels.push_back(std::move(s));
  }
  if (labels.size() < static_cast<std::size_t>(points) && has_point_group_)
    Warn("only " + std::to_string(labels.size()) + " POINT:LABELS for " +
         std::to_string(points) + " points; the rest are named Point<n>");
  labels.resize(points);
  for (int p = 0; p < points; ++p)
    if (labels[p].empty()) labels[p] = "Point" + std::to_string(p + 1);
  const std::size_t renamed = MakeNamesUnique(&labels);
  motion_.point_names = std::move(labels);
  if (renamed > 0)
    Warn(std::to_string(renamed) +
         " duplicate point label(s) made unique with a \"#<n>\" suffix");
}

void C3dReader::ReadUnits() {
  motion_.unit = Unit::kMillimetre;
  motion_.unit_source = Provenance::kDefault;
  if (auto u = params_.Strings(raw_, "POINT:UNITS"); u && !u->empty()) {
    if (auto unit = ParseUnit((*u)[0])) {
      motion_.unit = *unit;
      motion_.unit_source = Provenance::kFile;
    } else {
      Warn("POINT:UNITS '" + (*u)[0] +
           "' is not a length unit this reader knows; assuming mm (the C3D "
           "default)");
    }
  } else {
    Warn("POINT:UNITS absent; assuming mm (the C3D default)");
  }
}

void C3dReader::ReadPoints() {
  const std::size_t P = static_cast<std::size_t>(layout_.points);
  const std::size_t frames = layout_.frames;
  const std::size_t data_start = layout_.data_start;
  const std::size_t frame_bytes = layout_.frame_bytes;
  const bool is_float = layout_.is_float;
  const double scale = layout_.scale;
  motion_.frame_count = static_cast<int>(frames);
  motion_.positions.assign(P == 0 ? 0 : frames * P * 3, 0.0);
  std::vector<std::uint8_t> present(frames * P, 1);
  std::vector<std::uint8_t> flagged(frames * P, 0);
  const double int_scale = std::fabs(scale) > 0 ? std::fabs(scale) : 1.0;
  if (!is_float && !(std::fabs(scale) > 0))
    Warn("integer data with a zero POINT:SCALE; using scale 1");
  std::size_t flagged_count = 0;
  bool any_flagged_nonzero = false;
  const std::size_t vsize = is_float ? 4 : 2;
  for (std::size_t f = 0; f < frames && P > 0; ++f) {
    const std::size_t frame_at = data_start + f * frame_bytes;
    for (std::size_t p = 0; p < P; ++p) {
      const std::size_t at = frame_at + p * 4 * vsize;
      double xyz[3];
      double residual;
      if (is_float) {
        for (int a = 0; a < 3; ++a) xyz[a] = b_.F32(at + 4 * a);
        residual = b_.F32(at + 12);
      } else {
        for (int a = 0; a < 3; ++a) xyz[a] = b_.I16(at + 2 * a) * int_scale;
        residual = b_.I16(at + 6);
      }
      const std::size_t fp = f * P + p;
      double* out = &motion_.positions[fp * 3];
      bool finite = true;
      for (int a = 0; a < 3; ++a) {
        finite = finite && std::isfinite(xyz[a]);
        out[a] = xyz[a];
      }
      const bool zero = xyz[0] == 0 && xyz[1] == 0 && xyz[2] == 0;
      // SIMI writes invalid points as (-1e9, -1e9, -1e9): no capture volume
      // is 1e8 units wide in any unit, so such a coordinate is a sentinel.
      const bool absurd = std::fabs(xyz[0]) >= kAbsurdCoordinate ||
                          std::fabs(xyz[1]) >= kAbsurdCoordinate ||
                          std::fabs(xyz[2]) >= kAbsurdCoordinate;
      if (!finite || absurd) {
        for (int a = 0; a < 3; ++a) out[a] = 0;
      }
      if (residual < 0) {
        flagged[fp] = 1;
        ++flagged_count;
        if (!zero && finite && !absurd) any_flagged_nonzero = true;
      }
      if (zero || !finite || absurd) present[fp] = 0;
    }
  }
  const bool ignore_flags =
      P > 0 && frames > 0 && flagged_count == frames * P && any_flagged_nonzero;
  if (ignore_flags) {
    Warn(
        "every point of every frame has a negative residual (flagged "
        "invalid) yet holds non-zero coordinates; the flags are taken to be "
        "meaningless and ignored");
  } else {
    for (std::size_t i = 0; i < flagged.size(); ++i)
      if (flagged[i]) present[i] = 0;
  }
  if (std::find(present.begin(), present.end(), 0) != present.end())
    motion_.present = std::move(present);
}

// POINT:Y_SCREEN names the axis drawn upwards on screen, but writers fill it
// in by rote (ART writes "+Y" for z-up data, Phoenix "+Z" for x-up data), so
// it counts only when the markers agree: along the stated axis the body must
// be taller (median over frames of the per-frame extent) than along both
// other axes.
void C3dReader::ChooseUpAxis() {
  motion_.up = UpAxis::kZ;
  motion_.up_source = Provenance::kDefault;
  auto ys = params_.Strings(raw_, "POINT:Y_SCREEN");
  if (!ys || ys->empty()) return;
  const std::string v = Upper((*ys)[0]);
  int axis = -1;
  if (v == "+Z" || v == "-Z" || v == "Z") axis = 2;
  if (v == "+Y" || v == "-Y" || v == "Y") axis = 1;
  if (axis < 0) return;
  const std::optional<int> tallest = TallestAxis(motion_);
  if (tallest && *tallest == axis) {
    motion_.up = axis == 2 ? UpAxis::kZ : UpAxis::kY;
    motion_.up_source = Provenance::kFile;
  } else if (tallest && *tallest == 0) {
    // Phoenix writes "+Z" for data whose bodies stand along x.
    motion_.up = UpAxis::kX;
    motion_.up_source = Provenance::kInferred;
    Warn("POINT:Y_SCREEN says '" + (*ys)[0] +
         "' but the markers extend furthest along x; read as x-up "
         "(--up overrides)");
  } else {
    const char* names = "xyz";
    Warn("POINT:Y_SCREEN says '" + (*ys)[0] + "' but " +
         (tallest ? std::string("the markers extend furthest along ") +
                        names[*tallest]
                  : std::string("too few markers are present to check")) +
         "; up left at the C3D default z");
  }
}

}  // namespace

Result<Motion> ReadC3d(const std::string& path, std::string_view bytes,
                       const ReadLimits& limits) {
  C3dReader reader(path, bytes, limits.For(bytes.size()));
  return reader.Read();
}

}  // namespace kinesphere::internal
