// The C3D reader's byte access and parameter section (internal to
// c3d_reader.cc, which describes the file layout and every deviation the
// reader tolerates).
//
// Bytes reads the file's numbers in the encoding the parameter section's
// processor type names; Params holds the parameter records that
// ReadParameters finds by walking the section, keyed "GROUP:NAME".
#ifndef KINESPHERE_FORMATS_C3D_PARAMETERS_H_
#define KINESPHERE_FORMATS_C3D_PARAMETERS_H_

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kinesphere/status.h"

namespace kinesphere::internal::c3d {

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

// Corrupt "<path>: byte <offset>: <why>", the message of every malformed C3D.
Status Corrupt(const std::string& path, std::size_t offset,
               const std::string& why);

std::string Upper(std::string s);

// Trims NULs and whitespace at both ends.
std::string Trim(std::string_view s);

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
                               std::size_t index = 0) const;

  // A char parameter as strings: dims [len, n...] -> n strings of len bytes
  // (a 1-dimensional one is one string), each trimmed.
  std::optional<std::vector<std::string>> Strings(std::string_view bytes,
                                                  const std::string& key) const;
};

// Walks the records of `bytes` (`b`, its encoding set) from `start` + 4 up
// to `end` (the end of the parameter section) into `params`: a record
// starting at or after `end`, or a next-record pointer leaving
// [record, end), ends the walk (the latter with a warning "<path>: ..."
// appended to `warnings`). A malformed record is Corrupt.
Status ReadParameters(const std::string& path, std::string_view bytes,
                      const Bytes& b, std::size_t start, std::size_t end,
                      Params* params, std::vector<std::string>* warnings);

}  // namespace kinesphere::internal::c3d

#endif  // KINESPHERE_FORMATS_C3D_PARAMETERS_H_
