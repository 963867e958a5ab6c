// The ASF skeleton (internal): see asf_skeleton.h.
#include "formats/asf_skeleton.h"

#include <cctype>
#include <optional>
#include <utility>

#include "util/text_util.h"

namespace kinesphere::internal::asf {
namespace {

Mat3 Transpose(const Mat3& a) {
  return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]};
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

// One read of an ASF file, line by line: each line goes to the section it
// is in; Finish() checks what must have been there and sets the root's
// axis rotation.
class AsfParser {
 public:
  AsfParser(const std::string& path, std::string_view text, Skeleton* sk)
      : path_(path), text_(text), r_(path, text), sk_(sk) {}

  Status Parse();

 private:
  enum class Section { kNone, kUnits, kRoot, kBoneData, kHierarchy, kOther };

  Status StartSection(const Token& key);
  Status ReadUnitsLine(const Line& line);
  Status ReadRootLine(const Line& line);
  Status ReadBoneDataLine(const Line& line);
  Status EndBone(const Token& key);
  Status ReadBoneAttribute(const Line& line, Bone* bone);
  Status ReadHierarchyLine(const Line& line);
  Status Finish();

  const std::string& path_;
  std::string_view text_;
  const Reporter r_;
  Skeleton* sk_;
  Section section_ = Section::kNone;
  bool in_bone_ = false;
  bool in_tree_ = false;
  bool saw_root_ = false;
  bool saw_bonedata_ = false;
  bool saw_hierarchy_ = false;
  std::optional<std::array<int, 3>> root_axis_;
  Vec3 root_orientation_ = {0, 0, 0};
  // Per bone block being read.
  Vec3 axis_values_ = {0, 0, 0};
  std::array<int, 3> axis_order_ = {0, 1, 2};
  bool in_limits_ = false;
  std::size_t bone_begin_offset_ = 0;
};

Status AsfParser::Parse() {
  for (const Line& line : Tokenize(text_)) {
    const Token& key = line.tokens[0];
    if (key.text[0] == ':') {
      KINESPHERE_RETURN_IF_ERROR(StartSection(key));
      continue;
    }
    switch (section_) {
      case Section::kNone:
        return r_.Expected(key.offset, "an ASF section such as ':units'",
                           key.text);
      case Section::kOther:
        break;
      case Section::kUnits:
        KINESPHERE_RETURN_IF_ERROR(ReadUnitsLine(line));
        break;
      case Section::kRoot:
        KINESPHERE_RETURN_IF_ERROR(ReadRootLine(line));
        break;
      case Section::kBoneData:
        KINESPHERE_RETURN_IF_ERROR(ReadBoneDataLine(line));
        break;
      case Section::kHierarchy:
        KINESPHERE_RETURN_IF_ERROR(ReadHierarchyLine(line));
        break;
    }
  }
  return Finish();
}

Status AsfParser::StartSection(const Token& key) {
  if (in_bone_) {
    return r_.Expected(key.offset,
                       "'end' closing the bone begun at " +
                           Where(path_, text_, bone_begin_offset_),
                       key.text);
  }
  if (in_tree_) {
    return r_.Expected(key.offset, "'end' closing :hierarchy", key.text);
  }
  in_limits_ = false;
  const std::string_view s = key.text;
  if (EqualsIgnoreCase(s, ":units")) {
    section_ = Section::kUnits;
  } else if (EqualsIgnoreCase(s, ":root")) {
    section_ = Section::kRoot;
    saw_root_ = true;
  } else if (EqualsIgnoreCase(s, ":bonedata")) {
    section_ = Section::kBoneData;
    saw_bonedata_ = true;
  } else if (EqualsIgnoreCase(s, ":hierarchy")) {
    section_ = Section::kHierarchy;
    saw_hierarchy_ = true;
  } else {
    section_ = Section::kOther;  // :version, :name, :documentation, ...
  }
  return Status::Ok();
}

Status AsfParser::ReadUnitsLine(const Line& line) {
  const Token& key = line.tokens[0];
  if (EqualsIgnoreCase(key.text, "length")) {
    Result<double> v = NumberAt(r_, line, 1, "a length multiplier > 0");
    if (!v.ok()) return v.status();
    if (*v <= 0) {
      return r_.Expected(line.tokens[1].offset, "a length multiplier > 0",
                         line.tokens[1].text);
    }
    sk_->length_multiplier = *v;
    sk_->length_stated = true;
  } else if (EqualsIgnoreCase(key.text, "angle")) {
    if (line.tokens.size() < 2) {
      return r_.ExpectedAtEnd(line, "'deg' or 'rad'");
    }
    const std::string_view a = line.tokens[1].text;
    if (EqualsIgnoreCase(a, "deg") || EqualsIgnoreCase(a, "degree") ||
        EqualsIgnoreCase(a, "degrees")) {
      sk_->degrees = true;
    } else if (EqualsIgnoreCase(a, "rad") || EqualsIgnoreCase(a, "radian") ||
               EqualsIgnoreCase(a, "radians")) {
      sk_->degrees = false;
    } else {
      return r_.Expected(line.tokens[1].offset, "'deg' or 'rad'", a);
    }
  }  // mass and anything else: not needed
  return Status::Ok();
}

Status AsfParser::ReadRootLine(const Line& line) {
  const Token& key = line.tokens[0];
  if (EqualsIgnoreCase(key.text, "order")) {
    sk_->root_order.clear();
    for (std::size_t i = 1; i < line.tokens.size(); ++i) {
      std::optional<Channel> ch = ParseChannel(line.tokens[i].text);
      if (!ch || ch->kind == Channel::kLength) {
        return r_.Expected(line.tokens[i].offset,
                           "a root channel (TX TY TZ RX RY RZ)",
                           line.tokens[i].text);
      }
      sk_->root_order.push_back(*ch);
    }
  } else if (EqualsIgnoreCase(key.text, "axis")) {
    if (line.tokens.size() < 2) {
      return r_.ExpectedAtEnd(line, "an axis order such as XYZ");
    }
    root_axis_ = ParseOrder(line.tokens[1].text);
    if (!root_axis_) {
      return r_.Expected(line.tokens[1].offset, "an axis order such as XYZ",
                         line.tokens[1].text);
    }
  } else if (EqualsIgnoreCase(key.text, "position") ||
             EqualsIgnoreCase(key.text, "orientation")) {
    const bool pos = EqualsIgnoreCase(key.text, "position");
    Vec3 v{};
    KINESPHERE_RETURN_IF_ERROR(Vec3At(r_, line, &v));
    (pos ? sk_->root_position : root_orientation_) = v;
  }
  return Status::Ok();
}

// `begin`, a bone's attribute lines, `end`.
Status AsfParser::ReadBoneDataLine(const Line& line) {
  const Token& key = line.tokens[0];
  if (!in_bone_) {
    if (!EqualsIgnoreCase(key.text, "begin")) {
      return r_.Expected(key.offset, "'begin'", key.text);
    }
    in_bone_ = true;
    in_limits_ = false;
    bone_begin_offset_ = key.offset;
    sk_->bones.emplace_back();
    axis_values_ = {0, 0, 0};
    axis_order_ = {0, 1, 2};
    return Status::Ok();
  }
  if (EqualsIgnoreCase(key.text, "end")) return EndBone(key);
  in_limits_ = in_limits_ && key.text[0] == '(';
  if (in_limits_) return Status::Ok();  // continuation of a limits list
  return ReadBoneAttribute(line, &sk_->bones.back());
}

// The bone's axis rotation, and its name in the index.
Status AsfParser::EndBone(const Token& key) {
  Bone& bone = sk_->bones.back();
  in_bone_ = false;
  in_limits_ = false;
  if (bone.name.empty()) {
    return r_.Expected(key.offset,
                       "a 'name' line in the bone begun at " +
                           Where(path_, text_, bone_begin_offset_),
                       key.text);
  }
  const double f = sk_->degrees ? kPi / 180.0 : 1.0;
  bone.c = EulerRotation(axis_order_, {axis_values_[0] * f, axis_values_[1] * f,
                                       axis_values_[2] * f});
  bone.c_inv = Transpose(bone.c);
  const int idx = static_cast<int>(sk_->bones.size()) - 1;
  if (EqualsIgnoreCase(bone.name, "root") ||
      !sk_->index.emplace(bone.name, idx).second) {
    return r_.Expected(bone.name_offset, "a bone name not used before",
                       bone.name);
  }
  return Status::Ok();
}

Status AsfParser::ReadBoneAttribute(const Line& line, Bone* bone) {
  const Token& key = line.tokens[0];
  if (EqualsIgnoreCase(key.text, "name")) {
    if (line.tokens.size() < 2) return r_.ExpectedAtEnd(line, "a name");
    bone->name = std::string(line.tokens[1].text);
    bone->name_offset = line.tokens[1].offset;
  } else if (EqualsIgnoreCase(key.text, "direction")) {
    KINESPHERE_RETURN_IF_ERROR(Vec3At(r_, line, &bone->direction));
  } else if (EqualsIgnoreCase(key.text, "length")) {
    Result<double> n = NumberAt(r_, line, 1, "a length >= 0");
    if (!n.ok()) return n.status();
    if (*n < 0) {
      return r_.Expected(line.tokens[1].offset, "a length >= 0",
                         line.tokens[1].text);
    }
    bone->length = *n;
  } else if (EqualsIgnoreCase(key.text, "axis")) {
    KINESPHERE_RETURN_IF_ERROR(Vec3At(r_, line, &axis_values_));
    if (line.tokens.size() < 5) {
      return r_.ExpectedAtEnd(line, "an axis order such as XYZ");
    }
    std::optional<std::array<int, 3>> o = ParseOrder(line.tokens[4].text);
    if (!o) {
      return r_.Expected(line.tokens[4].offset, "an axis order such as XYZ",
                         line.tokens[4].text);
    }
    axis_order_ = *o;
  } else if (EqualsIgnoreCase(key.text, "dof")) {
    bone->dofs.clear();
    for (std::size_t i = 1; i < line.tokens.size(); ++i) {
      std::optional<Channel> ch = ParseChannel(line.tokens[i].text);
      if (!ch) {
        return r_.Expected(line.tokens[i].offset, "a dof (rx ry rz tx ty tz l)",
                           line.tokens[i].text);
      }
      bone->dofs.push_back(*ch);
    }
  } else if (EqualsIgnoreCase(key.text, "limits")) {
    in_limits_ = true;
  }  // id, bodymass, cofmass, ...: not needed
  return Status::Ok();
}

// `begin`, lines `parent child...`, `end`.
Status AsfParser::ReadHierarchyLine(const Line& line) {
  const Token& key = line.tokens[0];
  if (!in_tree_) {
    if (!EqualsIgnoreCase(key.text, "begin")) {
      return r_.Expected(key.offset, "'begin'", key.text);
    }
    in_tree_ = true;
    return Status::Ok();
  }
  if (EqualsIgnoreCase(key.text, "end")) {
    in_tree_ = false;
    return Status::Ok();
  }
  int parent = -1;
  if (!EqualsIgnoreCase(key.text, "root")) {
    auto it = sk_->index.find(std::string(key.text));
    if (it == sk_->index.end()) {
      return r_.Expected(key.offset, "a bone named in :bonedata", key.text);
    }
    parent = it->second;
  }
  if (line.tokens.size() < 2) return r_.ExpectedAtEnd(line, "a child bone");
  for (std::size_t i = 1; i < line.tokens.size(); ++i) {
    const Token& t = line.tokens[i];
    auto it = sk_->index.find(std::string(t.text));
    if (it == sk_->index.end()) {
      return r_.Expected(t.offset, "a bone named in :bonedata", t.text);
    }
    Bone& child = sk_->bones[it->second];
    if (child.attached) {
      return r_.Expected(t.offset, "a bone without a parent yet", t.text);
    }
    if (it->second == parent) {
      return r_.Expected(t.offset, "a bone other than its parent", t.text);
    }
    child.attached = true;
    child.parent = parent;
    if (parent < 0) {
      sk_->root_children.push_back(it->second);
    } else {
      sk_->bones[parent].children.push_back(it->second);
    }
  }
  return Status::Ok();
}

Status AsfParser::Finish() {
  if (in_bone_) return r_.ExpectedAtEof("'end' closing the last bone");
  if (in_tree_) return r_.ExpectedAtEof("'end' closing :hierarchy");
  if (!saw_root_) return r_.ExpectedAtEof("a ':root' section");
  if (!saw_bonedata_) return r_.ExpectedAtEof("a ':bonedata' section");
  if (!saw_hierarchy_) return r_.ExpectedAtEof("a ':hierarchy' section");
  if (sk_->root_order.empty()) {
    // The common default; CMU files always state it.
    sk_->root_order = {{Channel::kTranslation, 0}, {Channel::kTranslation, 1},
                       {Channel::kTranslation, 2}, {Channel::kRotation, 0},
                       {Channel::kRotation, 1},    {Channel::kRotation, 2}};
  }
  const double f = sk_->degrees ? kPi / 180.0 : 1.0;
  const std::array<int, 3> order =
      root_axis_.value_or(std::array<int, 3>{0, 1, 2});
  sk_->root_c =
      EulerRotation(order, {root_orientation_[0] * f, root_orientation_[1] * f,
                            root_orientation_[2] * f});
  sk_->root_c_inv = Transpose(sk_->root_c);
  return Status::Ok();
}

}  // namespace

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

Result<double> NumberAt(const Reporter& r, const Line& line, std::size_t i,
                        const std::string& what) {
  if (i >= line.tokens.size()) return r.ExpectedAtEnd(line, what);
  std::optional<double> v = ParseNumber(line.tokens[i].text);
  if (!v) return r.Expected(line.tokens[i].offset, what, line.tokens[i].text);
  return *v;
}

Status ParseAsf(const std::string& path, std::string_view text, Skeleton* sk) {
  AsfParser parser(path, text, sk);
  return parser.Parse();
}

}  // namespace kinesphere::internal::asf
