// ReadAmc: Acclaim ASF (skeleton) + AMC (motion) pairs, as in the CMU
// motion-capture database.
//
// ASF sections read: `:units` (length multiplier, angle deg|rad), `:root`
// (order, axis, position, orientation), `:bonedata` (begin/end blocks with
// name, direction, length, axis <a1 a2 a3> <ORDER>, dof, limits) and
// `:hierarchy` (begin, lines `parent child...`, end). Other sections
// (`:version`, `:name`, `:documentation`, ...) are skipped.
// AMC: optional `:FULLY-SPECIFIED`, `:DEGREES` / `:RADIANS`, then frames: a
// line holding only the frame number, followed by `bone v1 v2 ...` lines
// with one value per dof, in the bone's dof order.
//
// Conventions (those of the CMU tools, amc2bvh and the common Python
// readers):
//  * An Euler triple with an order string such as XYZ pairs the i-th value
//    with the i-th letter and applies the rotations in that order to column
//    vectors: XYZ => R = Rz * Ry * Rx. Dof rotations (rx ry rz) likewise, in
//    the dof order.
//  * Per bone, C = axis rotation, M = motion rotation, and the global
//    rotation L = L_parent * C * M * C^-1; the bone's end is
//    parent_end + L * direction * length. The root: L_root = C_root * M_root
//    * C_root^-1 with C_root from `orientation` in the root `axis` order,
//    position = the AMC translation (ASF `position` for absent channels).
//  * Positions stay in ASF length units (not multiplied by `length`), as in
//    the cgspeed BVH conversions: `:units length 0.45` (CMU) => Unit::kCmu,
//    stated by the file (kFile); otherwise kCentimetre/kDefault and the
//    caller infers the unit from the body size.
//  * AMC files state no frame rate: 120 fps (CMU) is assumed, with a warning.
//  * Up axis y (kDefault).
//
// Points: "root" first, then every bone reachable from the root in
// depth-first pre-order of `:hierarchy` (parents before children); parents /
// edges follow the hierarchy. The traversal uses explicit stacks, so deep
// hierarchies cannot overflow the call stack.
//
// Contract: never throws for bad input; errors are Status::Corrupt naming
// "path:line:col: expected ..., found '...'" in the ASF or AMC file.
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "formats/readers.h"
#include "formats/text_position.h"
#include "util/mat3.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kCmuFps = 120.0;

using Vec3 = std::array<double, 3>;

constexpr Mat3 kIdentity = {1, 0, 0, 0, 1, 0, 0, 0, 1};

Vec3 Apply(const Mat3& a, const Vec3& v) {
  return {a[0] * v[0] + a[1] * v[1] + a[2] * v[2],
          a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
          a[6] * v[0] + a[7] * v[1] + a[8] * v[2]};
}

Mat3 Transpose(const Mat3& a) {
  return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]};
}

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
std::vector<Line> Tokenize(std::string_view text) {
  std::vector<Line> lines;
  std::size_t start = 0;
  std::size_t number = 1;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    Line line;
    line.offset = start;
    line.end = end;
    line.number = number;
    std::size_t i = start;
    while (i < end) {
      while (i < end && IsBlank(text[i])) ++i;
      if (i >= end) break;
      if (line.tokens.empty() && text[i] == '#') break;
      std::size_t j = i;
      while (j < end && !IsBlank(text[j])) ++j;
      line.tokens.push_back({text.substr(i, j - i), i});
      i = j;
    }
    if (!line.tokens.empty()) lines.push_back(std::move(line));
    if (end == text.size()) break;
    start = end + 1;
    ++number;
  }
  return lines;
}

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
                        const std::string& what) {
  if (i >= line.tokens.size()) return r.ExpectedAtEnd(line, what);
  std::optional<double> v = ParseNumber(line.tokens[i].text);
  if (!v) return r.Expected(line.tokens[i].offset, what, line.tokens[i].text);
  return *v;
}

// Tokens 1, 2, 3 of `line` as numbers into *v, or an error naming the first
// that is not one.
Status Vec3At(const Reporter& r, const Line& line, Vec3* v) {
  for (int i = 0; i < 3; ++i) {
    Result<double> n = NumberAt(r, line, 1 + i, "a number");
    if (!n.ok()) return n.status();
    (*v)[i] = *n;
  }
  return Status::Ok();
}

// An order string of three distinct letters X/Y/Z (any case) => axis
// indices, or nullopt.
std::optional<std::array<int, 3>> ParseOrder(std::string_view s) {
  if (s.size() != 3) return std::nullopt;
  std::array<int, 3> order{};
  bool seen[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) {
    const char c =
        static_cast<char>(std::tolower(static_cast<unsigned char>(s[i])));
    if (c < 'x' || c > 'z') return std::nullopt;
    const int a = c - 'x';
    if (seen[a]) return std::nullopt;
    seen[a] = true;
    order[i] = a;
  }
  return order;
}

// R = R(order[2], v[2]) * R(order[1], v[1]) * R(order[0], v[0]).
Mat3 EulerRotation(const std::array<int, 3>& order, const Vec3& radians) {
  Mat3 r = kIdentity;
  for (int i = 0; i < 3; ++i) r = Mul(AxisRotation(order[i], radians[i]), r);
  return r;
}

// --- The skeleton -------------------------------------------------------

// One motion channel: rotation or translation about/along an axis, or the
// bone-length channel `l` (read, not applied).
struct Channel {
  enum Kind { kRotation, kTranslation, kLength } kind;
  int axis;  // 0..2 for rotations / translations
};

std::optional<Channel> ParseChannel(std::string_view s) {
  if (EqualsIgnoreCase(s, "l")) return Channel{Channel::kLength, 0};
  if (s.size() != 2) return std::nullopt;
  const char k =
      static_cast<char>(std::tolower(static_cast<unsigned char>(s[0])));
  const char a =
      static_cast<char>(std::tolower(static_cast<unsigned char>(s[1])));
  if (a < 'x' || a > 'z') return std::nullopt;
  if (k == 'r') return Channel{Channel::kRotation, a - 'x'};
  if (k == 't') return Channel{Channel::kTranslation, a - 'x'};
  return std::nullopt;
}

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

Status ParseAsf(const std::string& path, std::string_view text, Skeleton* sk) {
  const Reporter r(path, text);
  const std::vector<Line> lines = Tokenize(text);
  enum class Section { kNone, kUnits, kRoot, kBoneData, kHierarchy, kOther };
  Section section = Section::kNone;
  bool in_bone = false;
  bool in_tree = false;
  bool saw_root = false;
  bool saw_bonedata = false;
  bool saw_hierarchy = false;
  std::optional<std::array<int, 3>> root_axis;
  Vec3 root_orientation = {0, 0, 0};
  std::size_t root_axis_offset = 0;
  // Per bone block being read.
  Vec3 axis_values = {0, 0, 0};
  std::array<int, 3> axis_order = {0, 1, 2};
  bool in_limits = false;
  std::size_t bone_begin_offset = 0;

  for (const Line& line : lines) {
    const Token& key = line.tokens[0];
    if (key.text[0] == ':') {
      if (in_bone) {
        return r.Expected(key.offset,
                          "'end' closing the bone begun at " +
                              Where(path, text, bone_begin_offset),
                          key.text);
      }
      if (in_tree) {
        return r.Expected(key.offset, "'end' closing :hierarchy", key.text);
      }
      in_limits = false;
      const std::string_view s = key.text;
      if (EqualsIgnoreCase(s, ":units")) {
        section = Section::kUnits;
      } else if (EqualsIgnoreCase(s, ":root")) {
        section = Section::kRoot;
        saw_root = true;
      } else if (EqualsIgnoreCase(s, ":bonedata")) {
        section = Section::kBoneData;
        saw_bonedata = true;
      } else if (EqualsIgnoreCase(s, ":hierarchy")) {
        section = Section::kHierarchy;
        saw_hierarchy = true;
      } else {
        section = Section::kOther;  // :version, :name, :documentation, ...
      }
      continue;
    }
    switch (section) {
      case Section::kNone:
        return r.Expected(key.offset, "an ASF section such as ':units'",
                          key.text);
      case Section::kOther:
        break;
      case Section::kUnits: {
        if (EqualsIgnoreCase(key.text, "length")) {
          Result<double> v = NumberAt(r, line, 1, "a length multiplier > 0");
          if (!v.ok()) return v.status();
          if (*v <= 0) {
            return r.Expected(line.tokens[1].offset, "a length multiplier > 0",
                              line.tokens[1].text);
          }
          sk->length_multiplier = *v;
          sk->length_stated = true;
        } else if (EqualsIgnoreCase(key.text, "angle")) {
          if (line.tokens.size() < 2) {
            return r.ExpectedAtEnd(line, "'deg' or 'rad'");
          }
          const std::string_view a = line.tokens[1].text;
          if (EqualsIgnoreCase(a, "deg") || EqualsIgnoreCase(a, "degree") ||
              EqualsIgnoreCase(a, "degrees")) {
            sk->degrees = true;
          } else if (EqualsIgnoreCase(a, "rad") ||
                     EqualsIgnoreCase(a, "radian") ||
                     EqualsIgnoreCase(a, "radians")) {
            sk->degrees = false;
          } else {
            return r.Expected(line.tokens[1].offset, "'deg' or 'rad'", a);
          }
        }  // mass and anything else: not needed
        break;
      }
      case Section::kRoot: {
        if (EqualsIgnoreCase(key.text, "order")) {
          sk->root_order.clear();
          for (std::size_t i = 1; i < line.tokens.size(); ++i) {
            std::optional<Channel> ch = ParseChannel(line.tokens[i].text);
            if (!ch || ch->kind == Channel::kLength) {
              return r.Expected(line.tokens[i].offset,
                                "a root channel (TX TY TZ RX RY RZ)",
                                line.tokens[i].text);
            }
            sk->root_order.push_back(*ch);
          }
        } else if (EqualsIgnoreCase(key.text, "axis")) {
          if (line.tokens.size() < 2) {
            return r.ExpectedAtEnd(line, "an axis order such as XYZ");
          }
          root_axis = ParseOrder(line.tokens[1].text);
          root_axis_offset = line.tokens[1].offset;
          if (!root_axis) {
            return r.Expected(root_axis_offset, "an axis order such as XYZ",
                              line.tokens[1].text);
          }
        } else if (EqualsIgnoreCase(key.text, "position") ||
                   EqualsIgnoreCase(key.text, "orientation")) {
          const bool pos = EqualsIgnoreCase(key.text, "position");
          Vec3 v{};
          KINESPHERE_RETURN_IF_ERROR(Vec3At(r, line, &v));
          (pos ? sk->root_position : root_orientation) = v;
        }
        break;
      }
      case Section::kBoneData: {
        if (!in_bone) {
          if (!EqualsIgnoreCase(key.text, "begin")) {
            return r.Expected(key.offset, "'begin'", key.text);
          }
          in_bone = true;
          in_limits = false;
          bone_begin_offset = key.offset;
          sk->bones.emplace_back();
          axis_values = {0, 0, 0};
          axis_order = {0, 1, 2};
          break;
        }
        Bone& bone = sk->bones.back();
        if (EqualsIgnoreCase(key.text, "end")) {
          in_bone = false;
          in_limits = false;
          if (bone.name.empty()) {
            return r.Expected(key.offset,
                              "a 'name' line in the bone begun at " +
                                  Where(path, text, bone_begin_offset),
                              key.text);
          }
          const double f = sk->degrees ? kPi / 180.0 : 1.0;
          bone.c = EulerRotation(
              axis_order,
              {axis_values[0] * f, axis_values[1] * f, axis_values[2] * f});
          bone.c_inv = Transpose(bone.c);
          const int idx = static_cast<int>(sk->bones.size()) - 1;
          if (EqualsIgnoreCase(bone.name, "root") ||
              !sk->index.emplace(bone.name, idx).second) {
            return r.Expected(bone.name_offset, "a bone name not used before",
                              bone.name);
          }
          break;
        }
        in_limits = in_limits && key.text[0] == '(';
        if (in_limits) break;  // continuation of a limits list
        if (EqualsIgnoreCase(key.text, "name")) {
          if (line.tokens.size() < 2) return r.ExpectedAtEnd(line, "a name");
          bone.name = std::string(line.tokens[1].text);
          bone.name_offset = line.tokens[1].offset;
        } else if (EqualsIgnoreCase(key.text, "direction")) {
          KINESPHERE_RETURN_IF_ERROR(Vec3At(r, line, &bone.direction));
        } else if (EqualsIgnoreCase(key.text, "length")) {
          Result<double> n = NumberAt(r, line, 1, "a length >= 0");
          if (!n.ok()) return n.status();
          if (*n < 0) {
            return r.Expected(line.tokens[1].offset, "a length >= 0",
                              line.tokens[1].text);
          }
          bone.length = *n;
        } else if (EqualsIgnoreCase(key.text, "axis")) {
          KINESPHERE_RETURN_IF_ERROR(Vec3At(r, line, &axis_values));
          if (line.tokens.size() < 5) {
            return r.ExpectedAtEnd(line, "an axis order such as XYZ");
          }
          std::optional<std::array<int, 3>> o = ParseOrder(line.tokens[4].text);
          if (!o) {
            return r.Expected(line.tokens[4].offset,
                              "an axis order such as XYZ", line.tokens[4].text);
          }
          axis_order = *o;
        } else if (EqualsIgnoreCase(key.text, "dof")) {
          bone.dofs.clear();
          for (std::size_t i = 1; i < line.tokens.size(); ++i) {
            std::optional<Channel> ch = ParseChannel(line.tokens[i].text);
            if (!ch) {
              return r.Expected(line.tokens[i].offset,
                                "a dof (rx ry rz tx ty tz l)",
                                line.tokens[i].text);
            }
            bone.dofs.push_back(*ch);
          }
        } else if (EqualsIgnoreCase(key.text, "limits")) {
          in_limits = true;
        }  // id, bodymass, cofmass, ...: not needed
        break;
      }
      case Section::kHierarchy: {
        if (!in_tree) {
          if (!EqualsIgnoreCase(key.text, "begin")) {
            return r.Expected(key.offset, "'begin'", key.text);
          }
          in_tree = true;
          break;
        }
        if (EqualsIgnoreCase(key.text, "end")) {
          in_tree = false;
          break;
        }
        int parent = -1;
        if (!EqualsIgnoreCase(key.text, "root")) {
          auto it = sk->index.find(std::string(key.text));
          if (it == sk->index.end()) {
            return r.Expected(key.offset, "a bone named in :bonedata",
                              key.text);
          }
          parent = it->second;
        }
        if (line.tokens.size() < 2)
          return r.ExpectedAtEnd(line, "a child bone");
        for (std::size_t i = 1; i < line.tokens.size(); ++i) {
          const Token& t = line.tokens[i];
          auto it = sk->index.find(std::string(t.text));
          if (it == sk->index.end()) {
            return r.Expected(t.offset, "a bone named in :bonedata", t.text);
          }
          Bone& child = sk->bones[it->second];
          if (child.attached) {
            return r.Expected(t.offset, "a bone without a parent yet", t.text);
          }
          if (it->second == parent) {
            return r.Expected(t.offset, "a bone other than its parent", t.text);
          }
          child.attached = true;
          child.parent = parent;
          if (parent < 0) {
            sk->root_children.push_back(it->second);
          } else {
            sk->bones[parent].children.push_back(it->second);
          }
        }
        break;
      }
    }
  }
  if (in_bone) return r.ExpectedAtEof("'end' closing the last bone");
  if (in_tree) return r.ExpectedAtEof("'end' closing :hierarchy");
  if (!saw_root) return r.ExpectedAtEof("a ':root' section");
  if (!saw_bonedata) return r.ExpectedAtEof("a ':bonedata' section");
  if (!saw_hierarchy) return r.ExpectedAtEof("a ':hierarchy' section");
  if (sk->root_order.empty()) {
    // The common default; CMU files always state it.
    sk->root_order = {{Channel::kTranslation, 0}, {Channel::kTranslation, 1},
                      {Channel::kTranslation, 2}, {Channel::kRotation, 0},
                      {Channel::kRotation, 1},    {Channel::kRotation, 2}};
  }
  const double f = sk->degrees ? kPi / 180.0 : 1.0;
  const std::array<int, 3> order =
      root_axis.value_or(std::array<int, 3>{0, 1, 2});
  sk->root_c =
      EulerRotation(order, {root_orientation[0] * f, root_orientation[1] * f,
                            root_orientation[2] * f});
  sk->root_c_inv = Transpose(sk->root_c);
  return Status::Ok();
}

// Builds the motion rotation from `values` for channels `dofs` (rotations
// composed in dof order: the first listed is applied first), and the
// translation.
void ChannelMotion(const std::vector<Channel>& dofs, const double* values,
                   double angle_factor, Mat3* rotation, Vec3* translation,
                   std::array<bool, 3>* translated) {
  *rotation = kIdentity;
  for (std::size_t i = 0; i < dofs.size(); ++i) {
    const Channel& ch = dofs[i];
    if (ch.kind == Channel::kRotation) {
      *rotation =
          Mul(AxisRotation(ch.axis, values[i] * angle_factor), *rotation);
    } else if (ch.kind == Channel::kTranslation && translation != nullptr) {
      (*translation)[ch.axis] = values[i];
      if (translated != nullptr) (*translated)[ch.axis] = true;
    }
  }
}

}  // namespace

Result<Motion> ReadAmc(const std::string& path, std::string_view text,
                       const std::string& asf_path, std::string_view asf_text,
                       const ReadLimits& limits) {
  Skeleton sk;
  KINESPHERE_RETURN_IF_ERROR(ParseAsf(asf_path, asf_text, &sk));
  const Reporter r(path, text);

  Motion m;
  m.format = "amc";
  m.fps = kCmuFps;
  m.up = UpAxis::kY;
  m.up_source = Provenance::kDefault;
  if (sk.length_stated && std::fabs(sk.length_multiplier - 0.45) < 1e-9) {
    m.unit = Unit::kCmu;
    m.unit_source = Provenance::kFile;
  } else {
    m.unit = Unit::kCentimetre;
    m.unit_source = Provenance::kDefault;
  }

  // Point order: root, then bones in depth-first pre-order (explicit stack).
  std::vector<int> order;  // bone indices
  std::vector<int> point_of(sk.bones.size(), -1);
  {
    std::vector<int> stack(sk.root_children.rbegin(), sk.root_children.rend());
    while (!stack.empty()) {
      const int b = stack.back();
      stack.pop_back();
      if (point_of[b] >= 0) continue;  // cannot happen: one parent each
      point_of[b] = static_cast<int>(order.size()) + 1;
      order.push_back(b);
      const std::vector<int>& ch = sk.bones[b].children;
      for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
    }
  }
  m.point_names.push_back("root");
  m.parents.push_back(-1);
  for (const int b : order) {
    const Bone& bone = sk.bones[b];
    m.point_names.push_back(bone.name);
    const int parent_point = bone.parent < 0 ? 0 : point_of[bone.parent];
    m.parents.push_back(parent_point);
    m.edges.emplace_back(parent_point,
                         static_cast<int>(m.point_names.size()) - 1);
  }
  // Bones not reachable from the root (absent from :hierarchy, or hanging
  // under such a bone, or in a parent cycle) have no position.
  std::size_t unattached = 0;
  std::string first_unattached;
  for (std::size_t b = 0; b < sk.bones.size(); ++b) {
    if (point_of[b] < 0 && unattached++ == 0) {
      first_unattached = sk.bones[b].name;
    }
  }
  if (unattached > 0) {
    m.warnings.push_back(asf_path + ": " + std::to_string(unattached) +
                         " bone(s) are not connected to the root in "
                         ":hierarchy (first: '" +
                         first_unattached + "'); they were left out");
  }

  // AMC channel layout: root values, then each bone's values by bone index.
  std::vector<std::size_t> value_start(sk.bones.size() + 1, 0);
  const std::size_t root_values = sk.root_order.size();
  std::size_t total = root_values;
  for (std::size_t b = 0; b < sk.bones.size(); ++b) {
    value_start[b] = total;
    total += sk.bones[b].dofs.size();
  }

  // Parse the AMC into per-frame value vectors, as many frames as the
  // memory budget allows (the values are kept until the kinematics).
  const std::uint64_t max_take_bytes =
      limits.For(text.size() + asf_text.size());
  const std::size_t max_frames = MaxTakeFrames(
      m.point_names.size(), max_take_bytes, 8.0 * static_cast<double>(total));
  const std::vector<Line> lines = Tokenize(text);
  bool degrees = sk.degrees;
  std::vector<double> values(total, 0.0);  // carried over between frames
  std::vector<char> seen(sk.bones.size() + 1, 0);  // [0] root, [b+1] bone b
  std::vector<double> all;                         // frames * total
  std::size_t frames = 0;
  bool in_frame = false;
  long last_number = 0;
  std::size_t frame_line = 0;
  std::size_t incomplete_frames = 0;
  std::size_t first_incomplete_line = 0;
  std::size_t gap_warnings = 0;
  std::size_t ignored_channels = 0;
  for (const Bone& b : sk.bones) {
    for (const Channel& c : b.dofs) {
      if (c.kind != Channel::kRotation) ++ignored_channels;
    }
  }
  // Bones with dofs / the root with channels: expected in every frame.
  auto frame_complete = [&]() {
    if (root_values > 0 && !seen[0]) return false;
    for (std::size_t b = 0; b < sk.bones.size(); ++b) {
      if (!sk.bones[b].dofs.empty() && point_of[b] >= 0 && !seen[b + 1])
        return false;
    }
    return true;
  };
  auto finish_frame = [&]() -> Status {
    if (frames >= max_frames)
      return TakeTooLarge(r.At(frame_line) + ":1", m.point_names.size(),
                          max_frames, max_take_bytes,
                          text.size() + asf_text.size());
    if (!frame_complete()) {
      if (incomplete_frames++ == 0) first_incomplete_line = frame_line;
    }
    all.insert(all.end(), values.begin(), values.end());
    ++frames;
    return Status::Ok();
  };
  for (std::size_t li = 0; li < lines.size(); ++li) {
    const Line& line = lines[li];
    const Token& key = line.tokens[0];
    if (key.text[0] == ':') {
      if (EqualsIgnoreCase(key.text, ":DEGREES")) {
        degrees = true;
      } else if (EqualsIgnoreCase(key.text, ":RADIANS")) {
        degrees = false;
      }  // :FULLY-SPECIFIED and others: nothing to do
      continue;
    }
    if (line.tokens.size() == 1) {
      if (std::optional<long> n = ParseInteger(key.text)) {
        if (in_frame) KINESPHERE_RETURN_IF_ERROR(finish_frame());
        if (in_frame && *n != last_number + 1 && gap_warnings++ == 0) {
          m.warnings.push_back(r.At(line.number) + ": frame " +
                               std::to_string(*n) + " follows frame " +
                               std::to_string(last_number) +
                               "; frames were read in file order");
        }
        in_frame = true;
        last_number = *n;
        frame_line = line.number;
        std::fill(seen.begin(), seen.end(), 0);
        continue;
      }
    }
    if (!in_frame) {
      return r.Expected(key.offset, "a frame number", key.text);
    }
    // A bone line.
    const std::vector<Channel>* dofs = nullptr;
    std::size_t start = 0;
    std::size_t seen_index = 0;
    if (EqualsIgnoreCase(key.text, "root")) {
      dofs = &sk.root_order;
      start = 0;
      seen_index = 0;
    } else {
      auto it = sk.index.find(std::string(key.text));
      if (it == sk.index.end()) {
        return r.Expected(key.offset, "a bone of " + asf_path, key.text);
      }
      dofs = &sk.bones[it->second].dofs;
      start = value_start[it->second];
      seen_index = static_cast<std::size_t>(it->second) + 1;
    }
    const std::size_t n = dofs->size();
    if (line.tokens.size() - 1 < n) {
      return r.ExpectedAtEnd(line, std::to_string(n) + " values for '" +
                                       std::string(key.text) + "'");
    }
    if (line.tokens.size() - 1 > n) {
      return r.Expected(line.tokens[1 + n].offset,
                        "the end of the line ('" + std::string(key.text) +
                            "' has " + std::to_string(n) + " dof)",
                        line.tokens[1 + n].text);
    }
    for (std::size_t i = 0; i < n; ++i) {
      Result<double> v = NumberAt(r, line, 1 + i, "a number");
      if (!v.ok()) return v.status();
      values[start + i] = *v;
    }
    seen[seen_index] = 1;
  }
  if (in_frame) {
    if (frames > 0 && !frame_complete()) {
      m.warnings.push_back(r.At(frame_line) + ": the last frame (" +
                           std::to_string(last_number) +
                           ") is incomplete (truncated file?); it was "
                           "dropped");
    } else {
      KINESPHERE_RETURN_IF_ERROR(finish_frame());
    }
  }
  if (frames == 0) return r.ExpectedAtEof("a frame");
  if (incomplete_frames > 0) {
    m.warnings.push_back(r.At(first_incomplete_line) + ": " +
                         std::to_string(incomplete_frames) +
                         " frame(s) lack some bone lines (first here); the "
                         "previous values were kept");
  }
  if (ignored_channels > 0) {
    m.warnings.push_back(asf_path +
                         ": bone translation/length dofs (tx ty tz l) are "
                         "read but not applied");
  }
  m.warnings.push_back(path + ": AMC files state no frame rate; assumed " +
                       std::to_string(static_cast<int>(kCmuFps)) +
                       " fps (the CMU rate)");

  // Forward kinematics, parents before children (pre-order).
  const std::size_t points = m.point_names.size();
  m.frame_count = static_cast<int>(frames);
  m.positions.assign(frames * points * 3, 0.0);
  const double angle_factor = degrees ? kPi / 180.0 : 1.0;
  std::vector<Mat3> global(sk.bones.size(), kIdentity);
  std::vector<Vec3> end(sk.bones.size(), Vec3{0, 0, 0});
  for (std::size_t f = 0; f < frames; ++f) {
    const double* v = all.data() + f * total;
    Mat3 root_m;
    Vec3 root_pos = sk.root_position;
    ChannelMotion(sk.root_order, v, angle_factor, &root_m, &root_pos, nullptr);
    const Mat3 root_l = Mul(Mul(sk.root_c, root_m), sk.root_c_inv);
    double* out = m.positions.data() + f * points * 3;
    out[0] = root_pos[0];
    out[1] = root_pos[1];
    out[2] = root_pos[2];
    for (const int b : order) {
      const Bone& bone = sk.bones[b];
      Mat3 mm;
      ChannelMotion(bone.dofs, v + value_start[b], angle_factor, &mm, nullptr,
                    nullptr);
      const Mat3& parent_l = bone.parent < 0 ? root_l : global[bone.parent];
      const Vec3& parent_end = bone.parent < 0 ? root_pos : end[bone.parent];
      global[b] = Mul(Mul(Mul(parent_l, bone.c), mm), bone.c_inv);
      const Vec3 d = Apply(global[b], bone.direction);
      Vec3& e = end[b];
      for (int a = 0; a < 3; ++a) e[a] = parent_end[a] + d[a] * bone.length;
      double* p = out + static_cast<std::size_t>(point_of[b]) * 3;
      p[0] = e[0];
      p[1] = e[1];
      p[2] = e[2];
    }
  }
  return m;
}

}  // namespace kinesphere::internal
