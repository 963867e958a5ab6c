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
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "formats/point_extent.h"
#include "formats/readers.h"
#include "formats/unique_names.h"

namespace kinesphere::internal {
namespace {

constexpr std::size_t kBlock = 512;
constexpr double kAbsurdCoordinate = 1e8;

enum class Processor { kIntel, kDec, kMips };

// Bounds-checked, encoding-aware access to the file's bytes. Callers check
// Has() before reading; the accessors themselves never read past the end
// (they return 0 when asked to).
class Bytes {
 public:
  explicit Bytes(std::string_view b) : b_(b) {}
  std::size_t size() const { return b_.size(); }
  bool Has(std::size_t off, std::size_t n) const {
    return off <= b_.size() && n <= b_.size() - off;
  }
  void set_processor(Processor p) { proc_ = p; }
  Processor processor() const { return proc_; }

  std::uint8_t U8(std::size_t off) const {
    return Has(off, 1) ? static_cast<std::uint8_t>(b_[off]) : 0;
  }
  std::int8_t I8(std::size_t off) const {
    return static_cast<std::int8_t>(U8(off));
  }
  std::uint16_t U16(std::size_t off) const {
    if (!Has(off, 2)) return 0;
    std::uint16_t lo = U8(off), hi = U8(off + 1);
    if (proc_ == Processor::kMips) std::swap(lo, hi);
    return static_cast<std::uint16_t>(lo | (hi << 8));
  }
  std::int16_t I16(std::size_t off) const {
    return static_cast<std::int16_t>(U16(off));
  }
  // A 32-bit float in the file's encoding, widened to double.
  double F32(std::size_t off) const {
    if (!Has(off, 4)) return 0;
    std::uint8_t c[4] = {U8(off), U8(off + 1), U8(off + 2), U8(off + 3)};
    std::uint32_t bits = 0;
    switch (proc_) {
      case Processor::kIntel:
        bits = c[0] | (c[1] << 8) | (c[2] << 16) |
               (static_cast<std::uint32_t>(c[3]) << 24);
        break;
      case Processor::kMips:
        bits = c[3] | (c[2] << 8) | (c[1] << 16) |
               (static_cast<std::uint32_t>(c[0]) << 24);
        break;
      case Processor::kDec: {
        // VAX F: two little-endian 16-bit words, the first holding sign,
        // exponent (bias 128, mantissa 0.1f) and the high mantissa bits.
        bits = c[2] | (c[3] << 8) | (c[0] << 16) |
               (static_cast<std::uint32_t>(c[1]) << 24);
        const int exponent = static_cast<int>((bits >> 23) & 0xff);
        if (exponent == 0) return 0;  // zero (or a reserved operand)
        const double mantissa =
            1.0 + static_cast<double>(bits & 0x7fffff) / 8388608.0;
        const double v = std::ldexp(mantissa, exponent - 129);
        return (bits & 0x80000000u) ? -v : v;
      }
    }
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
  }

 private:
  std::string_view b_;
  Processor proc_ = Processor::kIntel;
};

// "%g" of a rate, for messages ("2.4e-41", "120").
std::string FormatRate(double r) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", r);
  return buf;
}

std::string Upper(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// Trims NULs and whitespace at both ends.
std::string Trim(std::string_view s) {
  auto junk = [](char c) {
    return c == '\0' || std::isspace(static_cast<unsigned char>(c));
  };
  std::size_t b = 0, e = s.size();
  while (b < e && junk(s[b])) ++b;
  while (e > b && junk(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

// A parameter record: where its data lie in the file.
struct Param {
  int type = 0;  // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::size_t data = 0;   // offset of the first element
  std::size_t count = 0;  // number of elements (product of dims)
};

class Params {
 public:
  // key: "GROUP:NAME", upper case.
  std::map<std::string, Param> by_key;
  std::set<std::string> groups;

  const Param* Find(const std::string& key) const {
    auto it = by_key.find(key);
    return it == by_key.end() ? nullptr : &it->second;
  }
  bool HasGroup(const std::string& g) const { return groups.count(g) > 0; }

  // The first element as a number (int types: signed unless `as_unsigned`).
  std::optional<double> Number(const Bytes& b, const std::string& key,
                               bool as_unsigned = false,
                               std::size_t index = 0) const {
    const Param* p = Find(key);
    if (!p || index >= p->count) return std::nullopt;
    switch (p->type) {
      case 1:
        return static_cast<double>(b.U8(p->data + index));
      case 2:
        return as_unsigned ? static_cast<double>(b.U16(p->data + 2 * index))
                           : static_cast<double>(b.I16(p->data + 2 * index));
      case 4:
        return b.F32(p->data + 4 * index);
      default:
        return std::nullopt;
    }
  }

  // A char parameter as strings: dims [len, n...] -> n strings of len bytes
  // (a 1-dimensional one is one string), each trimmed.
  std::optional<std::vector<std::string>> Strings(
      std::string_view bytes, const std::string& key) const {
    const Param* p = Find(key);
    if (!p || p->type != -1) return std::nullopt;
    std::vector<std::string> out;
    if (p->dims.empty()) {
      out.push_back(Trim(bytes.substr(p->data, p->count)));
      return out;
    }
    const std::size_t len = static_cast<std::size_t>(p->dims[0]);
    if (len == 0) return out;
    const std::size_t n = p->count / len;
    out.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      out.push_back(Trim(bytes.substr(p->data + i * len, len)));
    return out;
  }
};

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

class C3dReader {
 public:
  C3dReader(const std::string& path, std::string_view bytes,
            std::uint64_t max_take_bytes)
      : path_(path), raw_(bytes), b_(bytes), max_take_bytes_(max_take_bytes) {}

  Result<Motion> Read();

 private:
  Status Corrupt(std::size_t offset, const std::string& why) const {
    return Status::Corrupt(path_ + ": byte " + std::to_string(offset) + ": " +
                           why);
  }
  void Warn(const std::string& what) {
    motion_.warnings.push_back(path_ + ": " + what);
  }
  Status ParseParameters(std::size_t start, std::size_t end);

  const std::string& path_;
  std::string_view raw_;
  Bytes b_;
  const std::uint64_t max_take_bytes_;
  Params params_;
  Motion motion_;
};

// Walks the records from `start` + 4 up to `end` (the end of the parameter
// section): a record starting at or after `end`, or a next-record pointer
// leaving [record, end), ends the walk (the latter with a warning).
Status C3dReader::ParseParameters(std::size_t start, std::size_t end) {
  // Records begin after the 4-byte parameter header. Group ids are resolved
  // after the walk because a parameter may precede its group.
  std::map<int, std::string> group_names;
  struct Pending {
    int group;
    std::string name;
    Param param;
  };
  std::vector<Pending> pending;
  std::size_t pos = start + 4;
  while (true) {
    if (pos >= end || !b_.Has(pos, 2)) break;  // past the section: the end
    const int name_len = std::abs(static_cast<int>(b_.I8(pos)));
    const int group = b_.I8(pos + 1);
    if (name_len == 0 || group == 0) break;
    const std::size_t name_at = pos + 2;
    const std::size_t next_at = name_at + name_len;
    if (!b_.Has(name_at, static_cast<std::size_t>(name_len) + 2))
      return Corrupt(pos, "parameter record runs past the end of the file");
    const std::string name = Upper(Trim(raw_.substr(name_at, name_len)));
    std::string printable = name;
    for (char& c : printable)
      if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
    const int next = b_.I16(next_at);
    const std::size_t next_pos =
        next_at + static_cast<std::size_t>(next < 0 ? 0 : next);
    // A pointer leaving the section ends the walk after this record (SGI
    // sgi_int.c3d's last record points past the end of the file).
    const bool last = next <= 0 || next_pos >= end;
    if (next < 0 || (next != 0 && next_pos >= end))
      Warn("parameter record '" + printable + "' (byte " + std::to_string(pos) +
           ") points to byte " +
           std::to_string(static_cast<long long>(next_at) + next) +
           ", outside the parameter section (bytes " + std::to_string(start) +
           "-" + std::to_string(end) + "); taken as the last record");
    if (group < 0) {
      group_names[-group] = name;
    } else {
      std::size_t at = next_at + 2;
      if (!b_.Has(at, 2))
        return Corrupt(at, "parameter '" + printable + "' is truncated");
      Param p;
      p.type = b_.I8(at);
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4)
        return Corrupt(at, "parameter '" + printable + "' has unknown type " +
                               std::to_string(p.type) +
                               " (expected -1, 1, 2 or 4)");
      const int ndims = b_.U8(at + 1);
      at += 2;
      if (!b_.Has(at, static_cast<std::size_t>(ndims)))
        return Corrupt(
            at, "parameter '" + printable + "' dimensions are truncated");
      std::size_t count = 1;
      for (int d = 0; d < ndims; ++d) {
        const int dim = b_.U8(at + d);
        p.dims.push_back(dim);
        count *= static_cast<std::size_t>(dim);
        // Saturate (255 dimensions of 255 would overflow); fails below.
        count = std::min<std::size_t>(count, std::size_t{1} << 40);
      }
      at += ndims;
      const std::size_t elem = static_cast<std::size_t>(std::abs(p.type));
      if (count > b_.size() || !b_.Has(at, count * elem))
        return Corrupt(at, "parameter '" + printable + "' data (" +
                               std::to_string(count) + " x " +
                               std::to_string(elem) +
                               " bytes) run past the end of the file");
      if (!last && next_pos < at + count * elem)
        return Corrupt(next_at, "parameter '" + printable +
                                    "' next-record offset points inside its "
                                    "own data");
      p.data = at;
      p.count = count;
      pending.push_back({group, name, std::move(p)});
    }
    if (last || next_pos <= pos) break;
    pos = next_pos;
  }
  for (auto& [id, name] : group_names) params_.groups.insert(name);
  for (Pending& p : pending) {
    auto it = group_names.find(p.group);
    const std::string group =
        it == group_names.end() ? "#" + std::to_string(p.group) : it->second;
    params_.by_key.emplace(group + ":" + p.name, std::move(p.param));
  }
  return Status::Ok();
}

Result<Motion> C3dReader::Read() {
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
  // The parameter section ends at the header's data start when that lies
  // after it (Phoenix files declare too few parameter blocks but go on
  // writing records up to the data), else after its declared block count,
  // else at the end of the file.
  std::size_t param_end = 0;
  if (const int nblocks = b_.U8(param_start + 2); nblocks > 0)
    param_end = param_start + nblocks * kBlock;
  if (const std::size_t ds = b_.U16(16);
      ds > 0 && (ds - 1) * kBlock > param_start)
    param_end = std::max(param_end, (ds - 1) * kBlock);
  if (param_end == 0) param_end = b_.size();
  param_end = std::min(param_end, b_.size());
  KINESPHERE_RETURN_IF_ERROR(ParseParameters(param_start, param_end));

  // ---- Header values.
  const int h_points = b_.U16(2);
  const int h_analog = b_.U16(4);
  const int h_first = b_.U16(6);
  const int h_last = b_.U16(8);
  const double h_scale = b_.F32(12);
  const int h_data_start = b_.U16(16);
  const int h_analog_spf = b_.U16(18);
  const double h_rate = b_.F32(20);

  motion_.format = "c3d";
  const bool has_point_group = params_.HasGroup("POINT");
  if (!has_point_group)
    Warn(
        "no POINT parameters; points, frames, rate and scale taken from the "
        "header");

  // Points.
  int points = h_points;
  if (auto used = params_.Number(b_, "POINT:USED", true)) {
    const int u = static_cast<int>(*used);
    if (u != h_points)
      Warn("POINT:USED = " + std::to_string(u) + " but the header says " +
           std::to_string(h_points) + " points; using POINT:USED");
    points = u;
  }

  // Rate: POINT:RATE, else the header's; either must be plausible.
  auto plausible = [](double r) { return r >= kMinFps && r <= kMaxFps; };
  double rate = 0;
  if (auto r = params_.Number(b_, "POINT:RATE")) rate = *r;
  if (!plausible(rate)) {
    if (has_point_group)
      Warn("POINT:RATE absent or implausible; using the header rate " +
           FormatRate(h_rate) + " Hz");
    rate = h_rate;
  }
  if (!plausible(rate))
    return Corrupt(20, "no plausible frame rate: the header says " +
                           FormatRate(h_rate) +
                           " Hz, POINT:RATE is absent or implausible (the "
                           "plausible range is 0.1 to 100000 Hz)");
  motion_.fps = rate;

  // Scale and storage type.
  double scale = h_scale;
  if (auto s = params_.Number(b_, "POINT:SCALE")) {
    if (*s != 0 && std::isfinite(*s)) scale = *s;
  }
  if (!std::isfinite(scale)) scale = 0;

  // Data start.
  const std::size_t min_data_block = static_cast<std::size_t>(param_block) + 1;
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
                           std::to_string(param_block) + ")");
  const std::size_t data_start = (data_block - 1) * kBlock;
  if (data_start > b_.size())
    return Corrupt(16, "data start block " + std::to_string(data_block) +
                           " (byte " + std::to_string(data_start) +
                           ") is beyond the end of the " +
                           std::to_string(b_.size()) + "-byte file");
  const std::size_t data_bytes = b_.size() - data_start;

  // Declared frame counts.
  std::vector<std::pair<std::size_t, std::string>> frame_candidates;
  if (auto f = params_.Number(b_, "POINT:FRAMES", true);
      f && *f >= 0 && *f < 1e9)
    frame_candidates.push_back({static_cast<std::size_t>(*f), "POINT:FRAMES"});
  const std::size_t h_frames =
      h_last >= h_first ? static_cast<std::size_t>(h_last - h_first + 1) : 0;
  frame_candidates.push_back({h_frames, "the header (last - first + 1)"});
  {
    auto s_lo = params_.Number(b_, "TRIAL:ACTUAL_START_FIELD", true, 0);
    auto s_hi = params_.Number(b_, "TRIAL:ACTUAL_START_FIELD", true, 1);
    auto e_lo = params_.Number(b_, "TRIAL:ACTUAL_END_FIELD", true, 0);
    auto e_hi = params_.Number(b_, "TRIAL:ACTUAL_END_FIELD", true, 1);
    if (s_lo && s_hi && e_lo && e_hi) {
      const double s = *s_lo + 65536.0 * *s_hi;
      const double e = *e_lo + 65536.0 * *e_hi;
      if (e >= s && e - s < 1e9)
        frame_candidates.push_back({static_cast<std::size_t>(e - s + 1),
                                    "TRIAL:ACTUAL_START/END_FIELD"});
    }
  }

  // Analog values per frame: candidates, the fitting one wins.
  std::vector<std::size_t> analog_candidates;
  if (auto au = params_.Number(b_, "ANALOG:USED", true)) {
    std::size_t spf = static_cast<std::size_t>(h_analog_spf);
    if (spf == 0) {
      if (auto ar = params_.Number(b_, "ANALOG:RATE");
          ar && *ar > 0 && *ar < 1e9)
        spf = static_cast<std::size_t>(std::lround(*ar / rate));
    }
    analog_candidates.push_back(static_cast<std::size_t>(*au) * spf);
  }
  analog_candidates.push_back(static_cast<std::size_t>(h_analog));

  // Storage candidates: the sign of the scale decides; the other sign is
  // tried only when the first does not fit the file at all.
  std::vector<bool> float_candidates = {scale < 0};
  if ((scale < 0) != (h_scale < 0)) float_candidates.push_back(h_scale < 0);

  // Choose (float?, analog, frames). The primary combination (the scale's
  // sign, ANALOG:USED-based size) wins when one of the declared non-zero
  // frame counts fits in it; another combination only when a declared count
  // fits it exactly (leaving less than a block or a frame of padding). Else
  // the primary combination's complete frames are read.
  bool any_declared = false;
  for (const auto& c : frame_candidates) any_declared |= c.first > 0;
  struct Fit {
    bool ok = false;
    bool exact = false;
    std::size_t frames = 0;
    std::string from;
  };
  // Bytes of one frame: 4 words per point (x, y, z, residual) and `an`
  // analog words, of 4 bytes (float) or 2 (int).
  auto frame_bytes_of = [&](bool fl, std::size_t an) {
    return (static_cast<std::size_t>(points) * 4 + an) * (fl ? 4 : 2);
  };
  auto try_fit = [&](bool fl, std::size_t an) {
    Fit fit;
    const std::size_t fb = frame_bytes_of(fl, an);
    for (const auto& [n, from] : frame_candidates) {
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
  };
  bool is_float = float_candidates[0];
  std::size_t analog = analog_candidates[0];
  Fit chosen = try_fit(is_float, analog);
  if (!chosen.ok) {
    for (bool fl : float_candidates) {
      for (std::size_t an : analog_candidates) {
        Fit f = try_fit(fl, an);
        if (f.ok && f.exact && !chosen.ok) {
          chosen = f;
          is_float = fl;
          analog = an;
        }
      }
    }
  }
  const bool fitted = chosen.ok;
  std::size_t frames = chosen.frames;
  const std::string frames_from = chosen.from;
  const std::size_t frame_bytes = frame_bytes_of(is_float, analog);
  std::size_t declared = frame_candidates[0].first;
  if (!fitted) {
    const std::size_t complete = data_bytes / frame_bytes;  // frame_bytes > 0
    if (complete == 0)
      return Corrupt(data_start + data_bytes,
                     "data section is " + std::to_string(data_bytes) +
                         " bytes, shorter than one frame (" +
                         std::to_string(frame_bytes) + " bytes; " +
                         std::to_string(declared) + " frames declared)");
    frames = complete;
    Warn("data section is shorter than declared: " + std::to_string(declared) +
         " frames declared by " + frame_candidates[0].second + ", only " +
         std::to_string(complete) +
         " complete frames present (file ends at "
         "byte " +
         std::to_string(b_.size()) + "); reading those");
  } else {
    for (const auto& [n, from] : frame_candidates) {
      if (n != frames) {
        const bool fits = frame_bytes == 0 || n <= data_bytes / frame_bytes;
        Warn(from + " says " + std::to_string(n) + " frames, " + frames_from +
             " says " + std::to_string(frames) + "; using " +
             std::to_string(frames) +
             (fits ? " (the larger count that fits the data)"
                   : " (the data hold only that many complete frames)"));
      }
    }
    if (is_float != (scale < 0))
      Warn(std::string("the point scale's sign says ") +
           (scale < 0 ? "float" : "integer") + " data but only " +
           (is_float ? "float" : "integer") + " data fit the file; using " +
           (is_float ? "float" : "integer"));
    if (analog != analog_candidates[0])
      Warn("ANALOG:USED x samples-per-frame = " +
           std::to_string(analog_candidates[0]) +
           " analog values per frame does not fit the file; using the "
           "header's " +
           std::to_string(analog));
  }
  if (frames > static_cast<std::size_t>(INT32_MAX / 2))
    return Corrupt(8, "absurd frame count " + std::to_string(frames));
  // With no bytes per frame nothing but the budget bounds `frames` (the
  // per-frame curve still costs memory); the flags of a missing point cost
  // one byte more per point and frame.
  {
    const std::size_t P = static_cast<std::size_t>(points);
    const std::size_t max_frames =
        MaxTakeFrames(P, max_take_bytes_, static_cast<double>(P));
    if (frames > max_frames)
      return TakeTooLarge(path_ + ": byte " + std::to_string(data_start), P,
                          max_frames, max_take_bytes_, b_.size());
  }

  // ---- Labels.
  std::vector<std::string> labels;
  for (int i = 1; labels.size() < static_cast<std::size_t>(points); ++i) {
    const std::string key =
        i == 1 ? "POINT:LABELS" : "POINT:LABELS" + std::to_string(i);
    auto strs = params_.Strings(raw_, key);
    if (!strs) break;
    for (auto& s : *strs) labels.push_back(std::move(s));
  }
  if (labels.size() < static_cast<std::size_t>(points) && has_point_group)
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

  // ---- Units.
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

  // ---- Point data.
  const std::size_t P = static_cast<std::size_t>(points);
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
  // ---- Up axis. POINT:Y_SCREEN names the axis drawn upwards on screen, but
  // writers fill it in by rote (ART writes "+Y" for z-up data, Phoenix "+Z"
  // for x-up data), so it counts only when the markers agree: along the
  // stated axis the body must be taller (median over frames of the per-frame
  // extent) than along both other axes.
  motion_.up = UpAxis::kZ;
  motion_.up_source = Provenance::kDefault;
  if (auto ys = params_.Strings(raw_, "POINT:Y_SCREEN"); ys && !ys->empty()) {
    const std::string v = Upper((*ys)[0]);
    int axis = -1;
    if (v == "+Z" || v == "-Z" || v == "Z") axis = 2;
    if (v == "+Y" || v == "-Y" || v == "Y") axis = 1;
    if (axis >= 0) {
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
  }
  return std::move(motion_);
}

}  // namespace

Result<Motion> ReadC3d(const std::string& path, std::string_view bytes,
                       const ReadLimits& limits) {
  C3dReader reader(path, bytes, limits.For(bytes.size()));
  return reader.Read();
}

}  // namespace kinesphere::internal
