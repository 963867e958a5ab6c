// ReadAmc: Acclaim ASF (skeleton) + AMC (motion) pairs, as in the CMU
// motion-capture database.
//
// ASF: read by asf_skeleton.{h,cc}, which lists the sections it reads.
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
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "formats/asf_skeleton.h"
#include "formats/readers.h"
#include "util/mat3.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace {

using asf::Bone;
using asf::Channel;
using asf::kIdentity;
using asf::kPi;
using asf::Line;
using asf::NumberAt;
using asf::ParseAsf;
using asf::Reporter;
using asf::Skeleton;
using asf::Token;
using asf::Tokenize;
using asf::Vec3;

constexpr double kCmuFps = 120.0;

Vec3 Apply(const Mat3& a, const Vec3& v) {
  return {a[0] * v[0] + a[1] * v[1] + a[2] * v[2],
          a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
          a[6] * v[0] + a[7] * v[1] + a[8] * v[2]};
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

// --- The motion ---------------------------------------------------------

// The Motion before its frames: format, the assumed rate, unit and up axis.
Motion StartMotion(const Skeleton& sk) {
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
  return m;
}

// The body points: "root" (point 0), then the bones reachable from it.
struct PointOrder {
  std::vector<int> bones;     // bone index of points 1, 2, ...
  std::vector<int> point_of;  // point index of each bone; -1: unreachable
};

// Root, then bones in depth-first pre-order (explicit stack).
PointOrder OrderPoints(const Skeleton& sk) {
  PointOrder o;
  o.point_of.assign(sk.bones.size(), -1);
  std::vector<int> stack(sk.root_children.rbegin(), sk.root_children.rend());
  while (!stack.empty()) {
    const int b = stack.back();
    stack.pop_back();
    if (o.point_of[b] >= 0) continue;  // cannot happen: one parent each
    o.point_of[b] = static_cast<int>(o.bones.size()) + 1;
    o.bones.push_back(b);
    const std::vector<int>& ch = sk.bones[b].children;
    for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
  }
  return o;
}

// Point names, parents and edges; a warning for the bones left out.
void NamePoints(const Skeleton& sk, const PointOrder& o,
                const std::string& asf_path, Motion* m) {
  m->point_names.push_back("root");
  m->parents.push_back(-1);
  for (const int b : o.bones) {
    const Bone& bone = sk.bones[b];
    m->point_names.push_back(bone.name);
    const int parent_point = bone.parent < 0 ? 0 : o.point_of[bone.parent];
    m->parents.push_back(parent_point);
    m->edges.emplace_back(parent_point,
                          static_cast<int>(m->point_names.size()) - 1);
  }
  // Bones not reachable from the root (absent from :hierarchy, or hanging
  // under such a bone, or in a parent cycle) have no position.
  std::size_t unattached = 0;
  std::string first_unattached;
  for (std::size_t b = 0; b < sk.bones.size(); ++b) {
    if (o.point_of[b] < 0 && unattached++ == 0) {
      first_unattached = sk.bones[b].name;
    }
  }
  if (unattached > 0) {
    m->warnings.push_back(asf_path + ": " + std::to_string(unattached) +
                          " bone(s) are not connected to the root in "
                          ":hierarchy (first: '" +
                          first_unattached + "'); they were left out");
  }
}

// AMC channel layout: root values, then each bone's values by bone index.
struct ChannelLayout {
  std::vector<std::size_t> start;  // per bone (and one past the last)
  std::size_t root_values = 0;
  std::size_t total = 0;  // values per frame
};

ChannelLayout LayOutChannels(const Skeleton& sk) {
  ChannelLayout l;
  l.start.assign(sk.bones.size() + 1, 0);
  l.root_values = sk.root_order.size();
  l.total = l.root_values;
  for (std::size_t b = 0; b < sk.bones.size(); ++b) {
    l.start[b] = l.total;
    l.total += sk.bones[b].dofs.size();
  }
  return l;
}

// The AMC's frames as per-frame value vectors, as many frames as the
// memory budget allows (the values are kept until the kinematics). A bone
// line missing from a frame keeps the previous frame's values.
class AmcFrames {
 public:
  AmcFrames(const std::string& path, std::string_view text,
            const std::string& asf_path, std::size_t asf_bytes,
            const ReadLimits& limits, const Skeleton& sk,
            const PointOrder& points, const ChannelLayout& layout, Motion* m)
      : text_(text),
        asf_path_(asf_path),
        file_bytes_(text.size() + asf_bytes),
        r_(path, text),
        sk_(sk),
        points_(points),
        layout_(layout),
        m_(m),
        max_take_bytes_(limits.For(file_bytes_)),
        max_frames_(MaxTakeFrames(m->point_names.size(), max_take_bytes_,
                                  8.0 * static_cast<double>(layout.total))),
        degrees_(sk.degrees),
        values_(layout.total, 0.0),
        seen_(sk.bones.size() + 1, 0) {}

  // Reads every line; then the last frame, and the warnings about frames.
  Status Read();

  std::size_t frames() const { return frames_; }
  const std::vector<double>& values() const { return all_; }  // frames x total
  bool degrees() const { return degrees_; }  // the last :DEGREES / :RADIANS

 private:
  // Bones with dofs / the root with channels: expected in every frame.
  bool FrameComplete() const;
  Status FinishFrame();
  void StartFrame(long number, const Line& line);
  Status ReadBoneLine(const Line& line);
  Status Finish();

  std::string_view text_;
  const std::string& asf_path_;
  const std::size_t file_bytes_;  // both files'
  const Reporter r_;
  const Skeleton& sk_;
  const PointOrder& points_;
  const ChannelLayout& layout_;
  Motion* m_;
  const std::uint64_t max_take_bytes_;
  const std::size_t max_frames_;
  bool degrees_;
  std::vector<double> values_;  // carried over between frames
  std::vector<char> seen_;      // [0] root, [b+1] bone b
  std::vector<double> all_;     // frames * total
  std::size_t frames_ = 0;
  bool in_frame_ = false;
  long last_number_ = 0;
  std::size_t frame_line_ = 0;
  std::size_t incomplete_frames_ = 0;
  std::size_t first_incomplete_line_ = 0;
  std::size_t gap_warnings_ = 0;
};

Status AmcFrames::Read() {
  for (const Line& line : Tokenize(text_)) {
    const Token& key = line.tokens[0];
    if (key.text[0] == ':') {
      if (EqualsIgnoreCase(key.text, ":DEGREES")) {
        degrees_ = true;
      } else if (EqualsIgnoreCase(key.text, ":RADIANS")) {
        degrees_ = false;
      }  // :FULLY-SPECIFIED and others: nothing to do
      continue;
    }
    if (line.tokens.size() == 1) {
      if (std::optional<long> n = ParseInteger(key.text)) {
        if (in_frame_) KINESPHERE_RETURN_IF_ERROR(FinishFrame());
        StartFrame(*n, line);
        continue;
      }
    }
    if (!in_frame_) {
      return r_.Expected(key.offset, "a frame number", key.text);
    }
    KINESPHERE_RETURN_IF_ERROR(ReadBoneLine(line));
  }
  return Finish();
}

bool AmcFrames::FrameComplete() const {
  if (layout_.root_values > 0 && !seen_[0]) return false;
  for (std::size_t b = 0; b < sk_.bones.size(); ++b) {
    if (!sk_.bones[b].dofs.empty() && points_.point_of[b] >= 0 && !seen_[b + 1])
      return false;
  }
  return true;
}

Status AmcFrames::FinishFrame() {
  if (frames_ >= max_frames_)
    return TakeTooLarge(r_.At(frame_line_) + ":1", m_->point_names.size(),
                        max_frames_, max_take_bytes_, file_bytes_);
  if (!FrameComplete()) {
    if (incomplete_frames_++ == 0) first_incomplete_line_ = frame_line_;
  }
  all_.insert(all_.end(), values_.begin(), values_.end());
  ++frames_;
  return Status::Ok();
}

// A line holding only the frame number `number`.
void AmcFrames::StartFrame(long number, const Line& line) {
  if (in_frame_ && number != last_number_ + 1 && gap_warnings_++ == 0) {
    m_->warnings.push_back(r_.At(line.number) + ": frame " +
                           std::to_string(number) + " follows frame " +
                           std::to_string(last_number_) +
                           "; frames were read in file order");
  }
  in_frame_ = true;
  last_number_ = number;
  frame_line_ = line.number;
  std::fill(seen_.begin(), seen_.end(), 0);
}

// `bone v1 v2 ...`: one value per dof, in the bone's dof order.
Status AmcFrames::ReadBoneLine(const Line& line) {
  const Token& key = line.tokens[0];
  const std::vector<Channel>* dofs = nullptr;
  std::size_t start = 0;
  std::size_t seen_index = 0;
  if (EqualsIgnoreCase(key.text, "root")) {
    dofs = &sk_.root_order;
    start = 0;
    seen_index = 0;
  } else {
    auto it = sk_.index.find(std::string(key.text));
    if (it == sk_.index.end()) {
      return r_.Expected(key.offset, "a bone of " + asf_path_, key.text);
    }
    dofs = &sk_.bones[it->second].dofs;
    start = layout_.start[it->second];
    seen_index = static_cast<std::size_t>(it->second) + 1;
  }
  const std::size_t n = dofs->size();
  if (line.tokens.size() - 1 < n) {
    return r_.ExpectedAtEnd(line, std::to_string(n) + " values for '" +
                                      std::string(key.text) + "'");
  }
  if (line.tokens.size() - 1 > n) {
    return r_.Expected(line.tokens[1 + n].offset,
                       "the end of the line ('" + std::string(key.text) +
                           "' has " + std::to_string(n) + " dof)",
                       line.tokens[1 + n].text);
  }
  for (std::size_t i = 0; i < n; ++i) {
    Result<double> v = NumberAt(r_, line, 1 + i, "a number");
    if (!v.ok()) return v.status();
    values_[start + i] = *v;
  }
  seen_[seen_index] = 1;
  return Status::Ok();
}

Status AmcFrames::Finish() {
  if (in_frame_) {
    if (frames_ > 0 && !FrameComplete()) {
      m_->warnings.push_back(r_.At(frame_line_) + ": the last frame (" +
                             std::to_string(last_number_) +
                             ") is incomplete (truncated file?); it was "
                             "dropped");
    } else {
      KINESPHERE_RETURN_IF_ERROR(FinishFrame());
    }
  }
  if (frames_ == 0) return r_.ExpectedAtEof("a frame");
  if (incomplete_frames_ > 0) {
    m_->warnings.push_back(r_.At(first_incomplete_line_) + ": " +
                           std::to_string(incomplete_frames_) +
                           " frame(s) lack some bone lines (first here); the "
                           "previous values were kept");
  }
  return Status::Ok();
}

// The conventions the reader applies that a person should know of.
void WarnOfAssumptions(const Skeleton& sk, const std::string& path,
                       const std::string& asf_path, Motion* m) {
  std::size_t ignored_channels = 0;
  for (const Bone& b : sk.bones) {
    for (const Channel& c : b.dofs) {
      if (c.kind != Channel::kRotation) ++ignored_channels;
    }
  }
  if (ignored_channels > 0) {
    m->warnings.push_back(asf_path +
                          ": bone translation/length dofs (tx ty tz l) are "
                          "read but not applied");
  }
  m->warnings.push_back(path + ": AMC files state no frame rate; assumed " +
                        std::to_string(static_cast<int>(kCmuFps)) +
                        " fps (the CMU rate)");
}

// Forward kinematics, parents before children (pre-order): the positions
// of every frame of `frames`.
void ForwardKinematics(const Skeleton& sk, const PointOrder& o,
                       const ChannelLayout& layout, const AmcFrames& frames,
                       Motion* m) {
  const std::size_t points = m->point_names.size();
  const std::size_t total = layout.total;
  const std::vector<double>& all = frames.values();
  m->frame_count = static_cast<int>(frames.frames());
  m->positions.assign(frames.frames() * points * 3, 0.0);
  const double angle_factor = frames.degrees() ? kPi / 180.0 : 1.0;
  std::vector<Mat3> global(sk.bones.size(), kIdentity);
  std::vector<Vec3> end(sk.bones.size(), Vec3{0, 0, 0});
  for (std::size_t f = 0; f < frames.frames(); ++f) {
    const double* v = all.data() + f * total;
    Mat3 root_m;
    Vec3 root_pos = sk.root_position;
    ChannelMotion(sk.root_order, v, angle_factor, &root_m, &root_pos, nullptr);
    const Mat3 root_l = Mul(Mul(sk.root_c, root_m), sk.root_c_inv);
    double* out = m->positions.data() + f * points * 3;
    out[0] = root_pos[0];
    out[1] = root_pos[1];
    out[2] = root_pos[2];
    for (const int b : o.bones) {
      const Bone& bone = sk.bones[b];
      Mat3 mm;
      ChannelMotion(bone.dofs, v + layout.start[b], angle_factor, &mm, nullptr,
                    nullptr);
      const Mat3& parent_l = bone.parent < 0 ? root_l : global[bone.parent];
      const Vec3& parent_end = bone.parent < 0 ? root_pos : end[bone.parent];
      global[b] = Mul(Mul(Mul(parent_l, bone.c), mm), bone.c_inv);
      const Vec3 d = Apply(global[b], bone.direction);
      Vec3& e = end[b];
      for (int a = 0; a < 3; ++a) e[a] = parent_end[a] + d[a] * bone.length;
      double* p = out + static_cast<std::size_t>(o.point_of[b]) * 3;
      p[0] = e[0];
      p[1] = e[1];
      p[2] = e[2];
    }
  }
}

}  // namespace

Result<Motion> ReadAmc(const std::string& path, std::string_view text,
                       const std::string& asf_path, std::string_view asf_text,
                       const ReadLimits& limits) {
  Skeleton sk;
  KINESPHERE_RETURN_IF_ERROR(ParseAsf(asf_path, asf_text, &sk));
  Motion m = StartMotion(sk);
  const PointOrder points = OrderPoints(sk);
  NamePoints(sk, points, asf_path, &m);
  const ChannelLayout layout = LayOutChannels(sk);
  AmcFrames frames(path, text, asf_path, asf_text.size(), limits, sk, points,
                   layout, &m);
  KINESPHERE_RETURN_IF_ERROR(frames.Read());
  WarnOfAssumptions(sk, path, asf_path, &m);
  ForwardKinematics(sk, points, layout, frames, &m);
  return m;
}

}  // namespace kinesphere::internal
