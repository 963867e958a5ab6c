// The ASF skeleton of an ASF/AMC pair (internal to asf_amc_reader.cc, which
// describes the conventions the reader follows), and the tokens both files
// are read as.
//
// ASF sections read: `:units` (length multiplier, angle deg|rad), `:root`
// (order, axis, position, orientation), `:bonedata` (begin/end blocks with
// name, direction, length, axis <a1 a2 a3> <ORDER>, dof, limits) and
// `:hierarchy` (begin, lines `parent child...`, end). Other sections
// (`:version`, `:name`, `:documentation`, ...) are skipped.
#ifndef KINESPHERE_FORMATS_ASF_SKELETON_H_
#define KINESPHERE_FORMATS_ASF_SKELETON_H_

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "formats/text_position.h"
#include "kinesphere/status.h"
#include "util/mat3.h"

namespace kinesphere::internal::asf {

inline constexpr double kPi = 3.14159265358979323846;

using Vec3 = std::array<double, 3>;

inline constexpr Mat3 kIdentity = {1, 0, 0, 0, 1, 0, 0, 0, 1};

// --- Tokens -----------------------------------------------------------

struct Token {
  std::string_view text;
  std::size_t offset;  // byte offset in the file
};

struct Line {
  std::vector<Token> tokens;
  std::size_t offset;  // of the first character of the line
  std::size_t end;     // offset just past the line's last character
  std::size_t number;  // 1-based
};

// Non-blank, non-comment lines split on whitespace. A comment is a line
// whose first non-blank character is '#'.
std::vector<Line> Tokenize(std::string_view text);

// Reports against one file.
class Reporter {
 public:
  Reporter(const std::string& path, std::string_view text)
      : path_(path), text_(text) {}
  Status Expected(std::size_t offset, const std::string& what,
                  std::string_view found) const {
    return ExpectedAt(path_, text_, offset, what, found);
  }
  Status ExpectedAtEnd(const Line& line, const std::string& what) const {
    return ExpectedAtEndOfLine(path_, text_, line.end, what);
  }
  Status ExpectedAtEof(const std::string& what) const {
    return Status::Corrupt(Where(path_, text_, text_.size()) + ": expected " +
                           what + ", found end of file");
  }
  std::string At(std::size_t line) const {
    return path_ + ":" + std::to_string(line);
  }

 private:
  const std::string& path_;
  std::string_view text_;
};

// Token `i` of `line` as a number, or an error naming it.
Result<double> NumberAt(const Reporter& r, const Line& line, std::size_t i,
                        const std::string& what);

// --- The skeleton -------------------------------------------------------

// One motion channel: rotation or translation about/along an axis, or the
// bone-length channel `l` (read, not applied).
struct Channel {
  enum Kind { kRotation, kTranslation, kLength } kind;
  int axis;  // 0..2 for rotations / translations
};

struct Bone {
  std::string name;
  std::size_t name_offset = 0;  // in the ASF, for messages
  Vec3 direction = {0, 0, 0};
  double length = 0;
  Mat3 c = kIdentity;  // axis rotation
  Mat3 c_inv = kIdentity;
  std::vector<Channel> dofs;
  int parent = -1;  // bone index; -1 = root
  std::vector<int> children;
  bool attached = false;
};

struct Skeleton {
  double length_multiplier = 1.0;
  bool length_stated = false;
  bool degrees = true;              // ASF :units angle
  std::vector<Channel> root_order;  // AMC value order of the root
  Vec3 root_position = {0, 0, 0};
  Mat3 root_c = kIdentity;
  Mat3 root_c_inv = kIdentity;
  std::vector<Bone> bones;
  std::vector<int> root_children;
  std::unordered_map<std::string, int> index;  // bone name => index
};

// Reads the ASF `text` (`path` for messages) into *sk; errors are
// Status::Corrupt "path:line:col: expected ..., found '...'".
Status ParseAsf(const std::string& path, std::string_view text, Skeleton* sk);

}  // namespace kinesphere::internal::asf

#endif  // KINESPHERE_FORMATS_ASF_SKELETON_H_
