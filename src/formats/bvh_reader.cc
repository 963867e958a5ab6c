// BVH (Biovision Hierarchy) reader.
//
// The whole file is in memory; the hierarchy is parsed without recursion (an
// explicit stack of open joints), so any depth is fine. Numbers are parsed
// with std::from_chars (channel values of the usual "-12.3456" form by an
// exact fast path, FastNumber). A number may be glued to the next one by its
// sign ("0.0-7.5" is 0.0 and -7.5), as some exporters write. Frames are
// turned into positions as they are parsed (one pass, no copy of the
// channel values is kept).
//
// Points of the resulting Motion: every joint origin (in file order) and
// every End Site ("<parent>/End"), less a static reference root (see
// IsReferenceRoot). Positions by forward kinematics: a joint's rotation is
// the product of its rotation channels in the listed order (Zrotation
// Xrotation Yrotation = Rz*Rx*Ry, degrees); position channels replace the
// matching OFFSET component.
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "formats/readers.h"
#include "formats/text_position.h"
#include "util/huge_pages.h"
#include "util/mat3.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace {

enum ChannelType : std::uint8_t { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

struct Joint {
  std::string name;
  int parent = -1;
  bool end_site = false;
  std::array<double, 3> offset{0, 0, 0};
  std::vector<ChannelType> channels;
  int first_channel = 0;  // index of channels[0] within a frame's values
  int child_count = 0;
  bool has_position_channel = false;
};

// Rotation by `degrees` about a rotation channel's axis.
inline Mat3 ChannelRotation(ChannelType axis, double degrees) {
  return AxisRotation(axis - kXrot, degrees * (M_PI / 180.0));
}

inline bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' ||
         c == '\v';
}

class BvhParser {
 public:
  BvhParser(const std::string& path, std::string_view text,
            std::uint64_t max_take_bytes)
      : path_(path), text_(text), max_take_bytes_(max_take_bytes) {}

  Result<Motion> Parse() {
    KINESPHERE_RETURN_IF_ERROR(ParseAll());
    return BuildMotion();
  }

  // StreamBvh: the frames to `sink`, none kept.
  Result<int> Stream(BvhFrameSink* sink) {
    sink_ = sink;
    KINESPHERE_RETURN_IF_ERROR(ParseAll());
    if (data_frames_ == 0) return 0;
    for (std::size_t j = 0; j < joints_.size(); ++j)
      if (joints_[j].parent == -1 &&
          IsReferenceRoot(static_cast<int>(j)) != (point_of_[j] < 0))
        return Status::Unsupported(
            path_ + ": root '" + joints_[j].name +
            "' is still in the first frame and moves later");
    return static_cast<int>(data_frames_);
  }

 private:
  Status ParseAll() {
    // A UTF-8 byte order mark is tolerated.
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
    KINESPHERE_RETURN_IF_ERROR(ParseHierarchy());
    KINESPHERE_RETURN_IF_ERROR(ParseMotionHeader());
    return ParseFrames();
  }

  Status Error(std::size_t offset, const std::string& what) const {
    return Status::Corrupt(Where(path_, text_, offset) + ": " + what);
  }

  void SkipSpace() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) ++pos_;
  }

  // The next white-space separated word; empty at the end of the text.
  std::string_view Word() {
    SkipSpace();
    std::size_t start = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  // The rest of the current line, trimmed.
  std::string_view RestOfLine() {
    while (pos_ < text_.size() && IsBlank(text_[pos_])) ++pos_;
    std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    std::size_t end = pos_;
    while (end > start && IsSpace(text_[end - 1])) --end;
    return text_.substr(start, end - start);
  }

  static std::string Shown(std::string_view w) {
    if (w.empty()) return "the end of the file";
    const bool cut = w.size() > 40;
    if (cut) w = w.substr(0, 40);
    return "'" + EscapeControl(w) + (cut ? "...'" : "'");
  }

  // Parses one number starting at pos_ (no leading white space), for use in
  // both the hierarchy and the frames. On success pos_ is past the number.
  Status Number(double* out, const char* what) {
    const char* first = text_.data() + pos_;
    const char* last = text_.data() + text_.size();
    const char* p = first;
    if (p < last && *p == '+') ++p;
    auto [ptr, ec] = std::from_chars(p, last, *out);
    if (ec == std::errc::result_out_of_range) {
      return Error(pos_, std::string("number out of range for ") + what + ": " +
                             Shown(TokenAt(pos_)));
    }
    if (ec != std::errc() ||
        (ptr < last && !IsSpace(*ptr) && *ptr != '-' && *ptr != '+')) {
      return Error(pos_, std::string("expected a number (") + what +
                             "), found " + Shown(TokenAt(pos_)));
    }
    if (!std::isfinite(*out)) {
      return Error(pos_, std::string("expected a finite number (") + what +
                             "), found " + Shown(TokenAt(pos_)));
    }
    pos_ = ptr - text_.data();
    return Status::Ok();
  }

  std::string_view TokenAt(std::size_t offset) const {
    std::size_t e = offset;
    while (e < text_.size() && !IsSpace(text_[e])) ++e;
    return text_.substr(offset, e - offset);
  }

  Status Expect(std::string_view keyword) {
    std::size_t at = (SkipSpace(), pos_);
    std::string_view w = Word();
    if (!EqualsIgnoreCase(w, keyword))
      return Error(
          at, "expected '" + std::string(keyword) + "', found " + Shown(w));
    return Status::Ok();
  }

  Status ParseOffset(Joint* j) {
    KINESPHERE_RETURN_IF_ERROR(Expect("OFFSET"));
    for (int i = 0; i < 3; ++i) {
      SkipSpace();
      KINESPHERE_RETURN_IF_ERROR(Number(&j->offset[i], "OFFSET"));
    }
    return Status::Ok();
  }

  Status ParseChannels(Joint* j) {
    SkipSpace();
    std::size_t at = pos_;
    double n = 0;
    KINESPHERE_RETURN_IF_ERROR(Number(&n, "channel count"));
    if (n < 0 || n > 6 || n != std::floor(n))
      return Error(at, "expected a channel count from 0 to 6, found " +
                           Shown(TokenAt(at)));
    for (int i = 0; i < static_cast<int>(n); ++i) {
      at = (SkipSpace(), pos_);
      std::string_view w = Word();
      ChannelType t;
      if (EqualsIgnoreCase(w, "Xposition"))
        t = kXpos;
      else if (EqualsIgnoreCase(w, "Yposition"))
        t = kYpos;
      else if (EqualsIgnoreCase(w, "Zposition"))
        t = kZpos;
      else if (EqualsIgnoreCase(w, "Xrotation"))
        t = kXrot;
      else if (EqualsIgnoreCase(w, "Yrotation"))
        t = kYrot;
      else if (EqualsIgnoreCase(w, "Zrotation"))
        t = kZrot;
      else
        return Error(at,
                     "expected a channel name (Xposition ... Zrotation), "
                     "found " +
                         Shown(w));
      if (t <= kZpos) j->has_position_channel = true;
      j->channels.push_back(t);
    }
    j->first_channel = channel_count_;
    channel_count_ += static_cast<int>(n);
    return Status::Ok();
  }

  Status ParseHierarchy() {
    KINESPHERE_RETURN_IF_ERROR(Expect("HIERARCHY"));
    std::vector<int> open;  // joints whose '}' is still to come
    for (;;) {
      std::size_t at = (SkipSpace(), pos_);
      std::string_view w = Word();
      bool is_root = EqualsIgnoreCase(w, "ROOT");
      bool is_joint = EqualsIgnoreCase(w, "JOINT");
      bool is_end = EqualsIgnoreCase(w, "End");
      if (w.empty()) return Error(at, "unexpected end of file in HIERARCHY");
      if (EqualsIgnoreCase(w, "MOTION")) {
        if (!open.empty())
          return Error(at, "expected '}' closing joint '" +
                               joints_[open.back()].name + "', found 'MOTION'");
        if (joints_.empty()) return Error(at, "HIERARCHY has no ROOT");
        return Status::Ok();
      }
      if (w == "}") {
        if (open.empty()) return Error(at, "unmatched '}'");
        open.pop_back();
        continue;
      }
      if (!is_root && !is_joint && !is_end)
        return Error(at,
                     "expected ROOT, JOINT, End Site, '}' or MOTION, "
                     "found " +
                         Shown(w));
      if (is_root && !open.empty())
        return Error(at,
                     "ROOT inside joint '" + joints_[open.back()].name + "'");
      if (!is_root && open.empty())
        return Error(at, "expected ROOT, found " + Shown(w));
      if (!open.empty() && joints_[open.back()].end_site)
        return Error(at, "End Site '" + joints_[open.back()].name +
                             "' cannot have children");
      Joint j;
      j.parent = open.empty() ? -1 : open.back();
      std::size_t name_at = pos_;
      std::string_view name = RestOfLine();
      // "JOINT Hips {" : the brace may end the name's line.
      bool brace = false;
      if (!name.empty() && name.back() == '{') {
        brace = true;
        name.remove_suffix(1);
        while (!name.empty() && IsSpace(name.back())) name.remove_suffix(1);
      }
      if (is_end) {
        j.end_site = true;  // "End Site", possibly followed by a name
        j.name = joints_[j.parent].name + "/End";
      } else {
        if (name.empty())
          return Error(name_at, "expected a joint name after " + Shown(w));
        j.name = std::string(name);
      }
      if (!brace) KINESPHERE_RETURN_IF_ERROR(Expect("{"));
      KINESPHERE_RETURN_IF_ERROR(ParseOffset(&j));
      if (!j.end_site) {
        at = (SkipSpace(), pos_);
        if (EqualsIgnoreCase(TokenAt(at), "CHANNELS")) {
          Word();
          KINESPHERE_RETURN_IF_ERROR(ParseChannels(&j));
        }
      }
      if (j.parent >= 0) ++joints_[j.parent].child_count;
      joints_.push_back(std::move(j));
      open.push_back(static_cast<int>(joints_.size()) - 1);
    }
  }

  // A label such as "Frames:", which the number after it may be glued to
  // ("Frames:120"); leaves pos_ after the label.
  Status ExpectLabel(std::string_view label) {
    const std::size_t at = (SkipSpace(), pos_);
    std::string_view w = Word();
    if (w.size() > label.size() &&
        EqualsIgnoreCase(w.substr(0, label.size()), label)) {
      pos_ = at + label.size();
    } else if (!EqualsIgnoreCase(w, label)) {
      return Error(at,
                   "expected '" + std::string(label) + "', found " + Shown(w));
    }
    return Status::Ok();
  }

  Status ParseMotionHeader() {
    // "Frames:" N, tolerating "Frames:N" and tabs.
    KINESPHERE_RETURN_IF_ERROR(ExpectLabel("Frames:"));
    SkipSpace();
    frames_at_ = pos_;
    double frames = 0;
    KINESPHERE_RETURN_IF_ERROR(Number(&frames, "frame count"));
    if (frames < 0 || frames != std::floor(frames))
      return Error(frames_at_, "expected a whole frame count, found " +
                                   Shown(TokenAt(frames_at_)));
    declared_frames_ = frames;
    KINESPHERE_RETURN_IF_ERROR(Expect("Frame"));
    KINESPHERE_RETURN_IF_ERROR(ExpectLabel("Time:"));
    SkipSpace();
    const std::size_t at = pos_;
    KINESPHERE_RETURN_IF_ERROR(Number(&frame_time_, "Frame Time"));
    if (frame_time_ <= 0)
      return Error(at,
                   "Frame Time must be positive, found " + Shown(TokenAt(at)));
    KINESPHERE_RETURN_IF_ERROR(CheckFrameRate(
        Where(path_, text_, at), 1.0 / frame_time_,
        "Frame Time " + Shown(TokenAt(at)) + " (seconds per frame)"));
    // The rest of the Frame Time line must be empty.
    while (pos_ < text_.size() && IsBlank(text_[pos_])) ++pos_;
    if (pos_ < text_.size() && text_[pos_] != '\n')
      return Error(pos_,
                   "unexpected " + Shown(TokenAt(pos_)) + " after Frame Time");
    return Status::Ok();
  }

  // The common case of a channel value, "-12.3456": an optional '+', an
  // optional '-', 1 to 19 digits in all with an optional '.' and at least
  // one digit after it, whose digits make an integer of at most 2^53 and at
  // most 22 of them after the point, followed by white space, a sign or the
  // end. Then mantissa / 10^k is exact in both operands and the division is
  // correctly rounded, so *out is bit for bit what std::from_chars (also
  // correctly rounded) gives, and the number needs no further checks: it is
  // finite and in range. Returns false, leaving pos_ alone, for anything
  // else; Number() then parses it (or reports it).
  bool FastNumber(double* out) {
    static constexpr double kPow10[] = {
        1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
        1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    const char* p = text_.data() + pos_;
    const char* const last = text_.data() + text_.size();
    if (p < last && *p == '+') ++p;
    bool negative = false;
    if (p < last && *p == '-') {
      negative = true;
      ++p;
    }
    std::uint64_t mantissa = 0;  // wraps harmlessly past 19 digits: rejected
    const char* const digits = p;
    while (p < last && static_cast<unsigned char>(*p - '0') < 10)
      mantissa = mantissa * 10 + static_cast<unsigned>(*p++ - '0');
    if (p == digits) return false;
    std::ptrdiff_t count = p - digits, after_point = 0;
    if (p < last && *p == '.') {
      const char* const fraction = ++p;
      while (p < last && static_cast<unsigned char>(*p - '0') < 10)
        mantissa = mantissa * 10 + static_cast<unsigned>(*p++ - '0');
      after_point = p - fraction;
      if (after_point == 0) return false;
      count += after_point;
    }
    if (count > 19 || after_point > 22 || mantissa > (std::uint64_t{1} << 53))
      return false;
    if (p < last && !IsSpace(*p) && *p != '-' && *p != '+') return false;
    double v = static_cast<double>(mantissa);
    if (after_point) v /= kPow10[after_point];
    *out = negative ? -v : v;
    pos_ = p - text_.data();
    return true;
  }

  // Forward kinematics of one frame's channel values `v`: the positions of
  // all joints_, in order, into `out` (3 per joint). `rot` holds a rotation
  // per joint (scratch).
  void Kinematics(const double* v, double* out, Mat3* rot) const {
    static const Mat3 kIdentity = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const std::size_t J = joints_.size();
    for (std::size_t j = 0; j < J; ++j) {
      const Joint& jt = joints_[j];
      std::array<double, 3> t = jt.offset;
      Mat3 r = kIdentity;
      bool rotated = false;
      for (std::size_t c = 0; c < jt.channels.size(); ++c) {
        const double x = v[jt.first_channel + c];
        const ChannelType ct = jt.channels[c];
        if (ct <= kZpos) {
          t[ct] = x;
        } else if (x != 0) {
          r = rotated ? Mul(r, ChannelRotation(ct, x)) : ChannelRotation(ct, x);
          rotated = true;
        }
      }
      double* o = out + 3 * j;
      if (jt.parent < 0) {
        o[0] = t[0];
        o[1] = t[1];
        o[2] = t[2];
        rot[j] = r;
      } else {
        const Mat3& pr = rot[jt.parent];
        const double* pt = out + 3 * jt.parent;
        for (int i = 0; i < 3; ++i)
          o[i] = pt[i] + pr[i * 3] * t[0] + pr[i * 3 + 1] * t[1] +
                 pr[i * 3 + 2] * t[2];
        rot[j] = rotated ? Mul(pr, r) : pr;
      }
    }
  }

  // Parses the frame lines and, frame by frame, computes the positions of
  // every joint (forward kinematics) into positions_, so that the channel
  // values of the whole take are never held. What BuildMotion needs of them
  // besides (IsReferenceRoot) is gathered on the way: the first frame's
  // values and which root channels ever differ from them.
  Status ParseFrames() {
    const std::size_t C = static_cast<std::size_t>(channel_count_);
    if (C == 0)
      return Status::Corrupt(path_ +
                             ": the HIERARCHY declares no CHANNELS, so the "
                             "file holds no motion");
    const std::size_t J = joints_.size();
    const std::size_t J3 = 3 * J;
    // Never trust the declared count for allocation: each value takes at
    // least two bytes of text, and the take must fit its memory budget.
    const std::size_t remaining = text_.size() - pos_;
    const std::size_t max_frames = MaxTakeFrames(J, max_take_bytes_);
    const double cap =
        static_cast<double>(std::min(remaining / (2 * C) + 1, max_frames));
    if (sink_ == nullptr) {
      positions_.reserve(
          static_cast<std::size_t>(std::min(declared_frames_, cap)) * J3);
      AdviseHugePages(positions_.data(),
                      positions_.capacity() * sizeof(double));
    }
    std::vector<double> frame(C);  // the current line's values
    first_frame_.assign(C, 0);
    root_channel_changed_.assign(C, false);
    std::vector<std::size_t> root_channels;
    for (const Joint& j : joints_)
      if (j.parent == -1)
        for (std::size_t c = 0; c < j.channels.size(); ++c)
          root_channels.push_back(j.first_channel + c);
    std::vector<Mat3> rot(J);
    // Line numbers in the data section, counted incrementally.
    std::size_t line = PositionOf(text_, pos_).line;
    if (pos_ < text_.size()) {
      ++pos_;  // the newline ending the Frame Time line
      ++line;
    }
    std::size_t last_line_start = 0, last_line_values = 0;
    bool truncated = false;
    while (pos_ < text_.size()) {
      const char* nl = static_cast<const char*>(
          std::memchr(text_.data() + pos_, '\n', text_.size() - pos_));
      const std::size_t eol = nl ? nl - text_.data() : text_.size();
      std::size_t n = 0;
      for (;;) {
        while (pos_ < eol && IsBlank(text_[pos_])) ++pos_;
        if (pos_ >= eol) break;
        double v;
        if (!FastNumber(&v)) {
          Status s = Number(&v, "channel value");
          if (!s.ok()) return s;
        }
        if (n < C) frame[n] = v;
        ++n;
      }
      if (n == C) {
        if (data_frames_ >= max_frames)
          return TakeTooLarge(path_ + ":" + std::to_string(line) + ":1", J,
                              max_frames, max_take_bytes_, text_.size());
        if (data_frames_ == 0) {
          first_frame_ = frame;
          if (sink_ != nullptr) KINESPHERE_RETURN_IF_ERROR(BeginStream());
        } else {
          for (std::size_t k : root_channels)
            if (frame[k] != first_frame_[k]) root_channel_changed_[k] = true;
        }
        if (sink_ == nullptr) {
          const std::size_t base = positions_.size();
          positions_.resize(base + J3);
          Kinematics(frame.data(), positions_.data() + base, rot.data());
        } else {
          StreamFrame(frame.data(), rot.data());
        }
        ++data_frames_;
      } else if (n != 0) {
        KINESPHERE_RETURN_IF_ERROR(CheckShortLine(eol, line, n));
        truncated = true;
        last_line_start = line;
        last_line_values = n;
      }
      pos_ = eol + 1;
      ++line;
    }
    if (truncated) {
      warnings_.push_back(path_ + ":" + std::to_string(last_line_start) +
                          ": last frame line is incomplete (" +
                          std::to_string(last_line_values) + " of " +
                          std::to_string(C) +
                          " values, file truncated?): it was dropped");
    }
    WarnOfFrameCount();
    return Status::Ok();
  }

  // A frame line of `n` values, not channel_count_, ending at `eol` (line
  // number `line`): OK when it is the last line and short, a truncated
  // file whose complete frames are kept; else Corrupt.
  Status CheckShortLine(std::size_t eol, std::size_t line,
                        std::size_t n) const {
    const std::size_t C = static_cast<std::size_t>(channel_count_);
    bool last = true;
    for (std::size_t k = eol; k < text_.size(); ++k)
      if (!IsSpace(text_[k])) {
        last = false;
        break;
      }
    if (!last || n > C) {
      // The frame number counts the line's first C values as a frame
      // when it has more than C (as this message always has).
      const std::size_t frame_no = data_frames_ + (n > C ? 1 : 0);
      return Status::Corrupt(
          path_ + ":" + std::to_string(line) + ":1: expected " +
          std::to_string(C) + " channel values on frame " +
          std::to_string(frame_no) + "'s line, found " + std::to_string(n));
    }
    return Status::Ok();
  }

  // A warning when the frames read are not the 'Frames:' count.
  void WarnOfFrameCount() {
    if (static_cast<double>(data_frames_) == declared_frames_) return;
    TextPosition p = PositionOf(text_, frames_at_);
    char declared[32];
    std::snprintf(declared, sizeof declared, "%.0f", declared_frames_);
    warnings_.push_back(path_ + ":" + std::to_string(p.line) +
                        ": 'Frames:' declares " + declared +
                        " frames but the file holds " +
                        std::to_string(data_frames_) +
                        " complete ones; all complete frames were indexed");
  }

  // A static reference root: a ROOT with zero OFFSET whose channels never
  // change and whose only child has position channels of its own (Bandai's
  // joint_Root, MotionBuilder's Reference). It stays put while the dancer
  // travels, so it is no body point.
  bool IsReferenceRoot(int r) const {
    const Joint& j = joints_[r];
    if (j.parent != -1 || j.end_site || j.child_count != 1) return false;
    if (j.offset[0] != 0 || j.offset[1] != 0 || j.offset[2] != 0) return false;
    int child = -1;
    for (std::size_t k = r + 1; k < joints_.size(); ++k)
      if (joints_[k].parent == r) {
        child = static_cast<int>(k);
        break;
      }
    if (child < 0 || joints_[child].end_site ||
        !joints_[child].has_position_channel)
      return false;
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      const std::size_t k = j.first_channel + c;
      if (root_channel_changed_[k]) return false;
      // A constant translation away from the origin is still "at rest",
      // but only a root at the origin is the convention we recognise.
      if (j.channels[c] <= kZpos && data_frames_ > 0 && first_frame_[k] != 0)
        return false;
    }
    return true;
  }

  // The take without its positions: rate, defaults, warnings, and its
  // points (point_of_: each joint's point, -1 for a reference root).
  Motion Header() {
    Motion m;
    m.format = "bvh";
    double fps = 1.0 / frame_time_;
    const double rounded = std::round(fps);
    if (rounded > 0 && std::abs(fps - rounded) <= 5e-4 * rounded) fps = rounded;
    m.fps = fps;
    m.unit = Unit::kCentimetre;
    m.unit_source = Provenance::kDefault;
    m.up = UpAxis::kY;
    m.up_source = Provenance::kDefault;
    m.warnings = warnings_;
    const std::size_t J = joints_.size();
    point_of_.assign(J, -1);
    for (std::size_t j = 0; j < J; ++j) {
      if (joints_[j].parent == -1 && IsReferenceRoot(static_cast<int>(j))) {
        m.notes.push_back(
            "'" + joints_[j].name +
            "' is a static reference root (zero OFFSET, constant channels): "
            "not counted as a body point");
        continue;
      }
      point_of_[j] = static_cast<int>(m.point_names.size());
      m.point_names.push_back(joints_[j].name);
      int parent = joints_[j].parent;
      int pp = parent >= 0 ? point_of_[parent] : -1;
      m.parents.push_back(pp);
      if (pp >= 0) m.edges.emplace_back(pp, point_of_[j]);
    }
    return m;
  }

  Status BeginStream() {
    frame_joints_.resize(3 * joints_.size());
    return sink_->Begin(Header());
  }

  // Frame data_frames_'s body points to sink_, when it wants them.
  void StreamFrame(const double* values, Mat3* rot) {
    const int f = static_cast<int>(data_frames_);
    if (!sink_->Wants(f)) return;
    double* x = frame_joints_.data();
    Kinematics(values, x, rot);
    std::size_t o = 0;
    for (std::size_t j = 0; j < joints_.size(); ++j)
      if (point_of_[j] >= 0) {
        x[o] = x[3 * j];
        x[o + 1] = x[3 * j + 1];
        x[o + 2] = x[3 * j + 2];
        o += 3;
      }
    sink_->Frame(f, x);
  }

  Result<Motion> BuildMotion() {
    if (data_frames_ >
        static_cast<std::size_t>(std::numeric_limits<int>::max()))
      return Status::Corrupt(path_ + ": too many frames");
    Motion m = Header();
    m.frame_count = static_cast<int>(data_frames_);
    const std::size_t J = joints_.size();
    const std::vector<int>& point_of = point_of_;
    // positions_ holds every joint; drop the reference roots' columns.
    const std::size_t P = m.point_names.size();
    if (P != J) {
      const std::size_t F = data_frames_;
      double* x = positions_.data();
      std::size_t o = 0;
      for (std::size_t f = 0; f < F; ++f)
        for (std::size_t j = 0; j < J; ++j)
          if (point_of[j] >= 0) {
            const double* q = x + 3 * (f * J + j);
            x[o] = q[0];
            x[o + 1] = q[1];
            x[o + 2] = q[2];
            o += 3;
          }
      positions_.resize(o);
    }
    // The reservation trusted a declared frame count that may have been
    // too high: give back a large excess.
    if (positions_.capacity() >
        positions_.size() + positions_.size() / 4 + 4096)
      positions_.shrink_to_fit();
    m.positions = std::move(positions_);
    return m;
  }

  const std::string& path_;
  std::string_view text_;
  const std::uint64_t max_take_bytes_;
  std::size_t pos_ = 0;
  std::vector<Joint> joints_;
  int channel_count_ = 0;
  double declared_frames_ = 0;
  std::size_t frames_at_ = 0;
  double frame_time_ = 0;
  std::size_t data_frames_ = 0;  // complete frame lines
  // Frame-major positions of every joint (3 per joint), reference roots
  // included.
  std::vector<double> positions_;
  std::vector<double> first_frame_;  // the first frame's channel values
  // Per channel: whether some frame differs from the first (root channels
  // only; false for the others).
  std::vector<bool> root_channel_changed_;
  std::vector<std::string> warnings_;
  BvhFrameSink* sink_ = nullptr;      // StreamBvh's, else nullptr
  std::vector<int> point_of_;         // Header()'s
  std::vector<double> frame_joints_;  // StreamFrame's scratch
};

}  // namespace

Result<Motion> ReadBvh(const std::string& path, std::string_view text,
                       const ReadLimits& limits) {
  BvhParser parser(path, text, limits.For(text.size()));
  return parser.Parse();
}

Result<int> StreamBvh(const std::string& path, std::string_view text,
                      BvhFrameSink* sink, const ReadLimits& limits) {
  BvhParser parser(path, text, limits.For(text.size()));
  return parser.Stream(sink);
}

}  // namespace kinesphere::internal
