#include "store/track_codec.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace kinesphere::internal {
namespace {

constexpr int kFormat = 1;
constexpr double kSteps = 32767;  // headings and means: int16
constexpr double kPi = 3.14159265358979323846;
// A bone direction: two octahedral coordinates of kDirectionBits each,
// q + kDirectionSteps + 1 in 1 .. 2 kDirectionSteps + 1; 0 for the zero
// vector.
constexpr int kDirectionBits = 9;
constexpr int kDirectionSteps = (1 << (kDirectionBits - 1)) - 1;  // 511
constexpr std::size_t kPoseBytes = (kBoneCount * 2 * kDirectionBits + 7) / 8;
// A row whose centre follows the last row's and whose context frames are
// `regular` poses before and after it: one byte.
constexpr unsigned char kRegularRow = 0, kOtherRow = 1;

double BoneWeight(int b) { return b < 3 ? kTrunkBoneWeight : 1.0; }

void PutVarint(std::string* s, std::uint64_t v) {
  while (v >= 0x80) {
    s->push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  s->push_back(static_cast<char>(v));
}
std::uint64_t ZigZag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^
         static_cast<std::uint64_t>(v >> 63);
}
std::int64_t UnZigZag(std::uint64_t v) {
  return static_cast<std::int64_t>(v >> 1) ^ -static_cast<std::int64_t>(v & 1);
}
void PutInt16(std::string* s, std::int16_t q) {
  char b[2];
  std::memcpy(b, &q, 2);
  s->append(b, 2);
}
std::int16_t Q(double x) {
  return static_cast<std::int16_t>(
      std::clamp(std::round(x * kSteps), -kSteps, kSteps));
}

// Appends bits to a byte string, least significant first.
class BitWriter {
 public:
  explicit BitWriter(std::string* s) : s_(s) {}
  void Put(std::uint32_t v, int bits) {
    for (int b = 0; b < bits; ++b) {
      if (used_ == 0) s_->push_back(0);
      if (v >> b & 1) s_->back() = static_cast<char>(s_->back() | 1 << used_);
      used_ = (used_ + 1) % 8;
    }
  }
  void Flush() { used_ = 0; }

 private:
  std::string* s_;
  int used_ = 0;
};

std::uint32_t QDirection(double x) {
  return static_cast<std::uint32_t>(std::clamp(std::lround(x * kDirectionSteps),
                                               -long{kDirectionSteps},
                                               long{kDirectionSteps}) +
                                    kDirectionSteps + 1);
}

// Octahedral map of a unit vector onto [-1, 1]^2 (x and z kept, the lower
// half folded), kDirectionBits per coordinate.
void PutDirection(BitWriter* w, double x, double y, double z) {
  const double l1 = std::fabs(x) + std::fabs(y) + std::fabs(z);
  if (!(l1 > 1e-12)) {
    w->Put(0, 2 * kDirectionBits);
    return;
  }
  double u = x / l1, v = z / l1;
  if (y < 0) {
    const double fu = (1 - std::fabs(v)) * (u >= 0 ? 1 : -1);
    const double fv = (1 - std::fabs(u)) * (v >= 0 ? 1 : -1);
    u = fu;
    v = fv;
  }
  w->Put(QDirection(u), kDirectionBits);
  w->Put(QDirection(v), kDirectionBits);
}

void GetDirection(std::uint32_t qu, std::uint32_t qv, double w, float* out) {
  if (qu == 0 || qv == 0) {
    out[0] = out[1] = out[2] = 0;
    return;
  }
  double u = (static_cast<double>(qu) - kDirectionSteps - 1) / kDirectionSteps;
  double v = (static_cast<double>(qv) - kDirectionSteps - 1) / kDirectionSteps;
  const double y = 1 - std::fabs(u) - std::fabs(v);
  if (y < 0) {
    const double fu = (1 - std::fabs(v)) * (u >= 0 ? 1 : -1);
    const double fv = (1 - std::fabs(u)) * (v >= 0 ? 1 : -1);
    u = fu;
    v = fv;
  }
  const double len = std::sqrt(u * u + y * y + v * v);
  out[0] = static_cast<float>(w * u / len);
  out[1] = static_cast<float>(w * y / len);
  out[2] = static_cast<float>(w * v / len);
}

// The poses of one frame from kPoseBytes at `p`.
void GetPose(const unsigned char* p, float* out) {
  std::size_t bit = 0;
  const auto take = [&](int bits) {
    std::uint32_t v = 0;
    for (int b = 0; b < bits; ++b, ++bit)
      v |= static_cast<std::uint32_t>(p[bit / 8] >> (bit % 8) & 1) << b;
    return v;
  };
  for (int b = 0; b < kBoneCount; ++b) {
    const std::uint32_t qu = take(kDirectionBits), qv = take(kDirectionBits);
    GetDirection(qu, qv, BoneWeight(b), out + 3 * b);
  }
}

// The most common distance from a row's centre to its context frames.
std::int64_t RegularReach(const PoseTrack& t) {
  std::vector<std::int64_t> reach;
  for (const PoseTrack::Row& r : t.rows)
    if (r.centre - r.before == r.after - r.centre)
      reach.push_back(r.centre - r.before);
  if (reach.empty()) return 0;
  std::nth_element(reach.begin(), reach.begin() + reach.size() / 2,
                   reach.end());
  return reach[reach.size() / 2];
}

// Reads the blob front to back; the first fault is kept.
class Reader {
 public:
  Reader(const void* bytes, std::size_t n)
      : p_(static_cast<const unsigned char*>(bytes)), n_(n) {}
  std::uint64_t Varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (!Need(1)) return 0;
      const unsigned char b = p_[at_++];
      v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    Fail("a varint longer than 10 bytes");
    return 0;
  }
  std::int16_t Int16() {
    if (!Need(2)) return 0;
    std::int16_t q;
    std::memcpy(&q, p_ + at_, 2);
    at_ += 2;
    return q;
  }
  // k bytes at the reading point, skipped; nullptr when the blob ends.
  const unsigned char* Bytes(std::size_t k) {
    if (!Need(k)) return nullptr;
    at_ += k;
    return p_ + at_ - k;
  }
  bool Need(std::size_t k) {
    if (!error_.empty()) return false;
    if (n_ - at_ < k) {
      Fail("the blob ends early");
      return false;
    }
    return true;
  }
  void Fail(const std::string& what) {
    if (error_.empty())
      error_ = "motion rows: " + what + " at byte " + std::to_string(at_);
  }
  const std::string& error() const { return error_; }
  std::size_t at() const { return at_; }

 private:
  const unsigned char* p_;
  std::size_t n_;
  std::size_t at_ = 0;
  std::string error_;
};

}  // namespace

std::string PackTrack(const PoseTrack& t) {
  std::string s;
  const std::size_t g = t.frames.size();
  s.reserve(16 + g * (3 + 2 + kPoseBytes) + t.rows.size());
  s.push_back(static_cast<char>(kFormat));
  const std::int64_t reach = RegularReach(t);
  PutVarint(&s, static_cast<std::uint64_t>(t.step));
  PutVarint(&s, g);
  PutVarint(&s, t.rows.size());
  PutVarint(&s, static_cast<std::uint64_t>(reach));
  int last = 0;
  for (int f : t.frames) {
    PutVarint(&s, static_cast<std::uint64_t>(f - last));
    last = f;
  }
  // Headings as the int16 steps from the last one (wrapping round the
  // circle): a take turns little between two rows, one byte mostly.
  std::int16_t last_heading = 0;
  for (float h : t.headings) {
    const std::int16_t q = Q(std::remainder(h, 2 * kPi) / kPi);
    PutVarint(&s, ZigZag(static_cast<std::int16_t>(
                      static_cast<std::uint16_t>(q) -
                      static_cast<std::uint16_t>(last_heading))));
    last_heading = q;
  }
  for (std::size_t i = 0; i < g; ++i) {
    BitWriter w(&s);
    for (int b = 0; b < kBoneCount; ++b) {
      const float* v = t.poses.data() + i * kPoseDim + 3 * b;
      const double wb = BoneWeight(b);
      PutDirection(&w, v[0] / wb, v[1] / wb, v[2] / wb);
    }
  }
  std::int64_t centre = -1;
  for (const PoseTrack::Row& r : t.rows) {
    const std::int64_t c = r.centre;
    if (c == centre + 1 && c - r.before == reach && r.after - c == reach) {
      s.push_back(static_cast<char>(kRegularRow));
    } else {
      s.push_back(static_cast<char>(kOtherRow));
      PutVarint(&s, ZigZag(c - centre));
      PutVarint(&s, ZigZag(c - r.before));
      PutVarint(&s, ZigZag(r.after - c));
    }
    centre = c;
  }
  return s;
}

Status UnpackTrack(const void* bytes, std::size_t n, PoseTrack* t) {
  Reader r(bytes, n);
  const std::uint64_t format = r.Varint();
  if (r.error().empty() && format != kFormat)
    return Status::Database("motion rows: unknown format " +
                            std::to_string(format) + " at byte 0");
  const std::uint64_t step = r.Varint(), g = r.Varint(), rows = r.Varint();
  const std::int64_t reach = static_cast<std::int64_t>(r.Varint() & 0xffffffff);
  // Each frame takes at least kPoseBytes + 2 bytes and each row 1: a count
  // the blob cannot hold is refused before anything is allocated.
  if (r.error().empty() &&
      ((step == 0 && (g != 0 || rows != 0)) || step > (1u << 30) ||
       g > n / (kPoseBytes + 2) || rows > n))
    r.Fail("implausible counts (step " + std::to_string(step) + ", " +
           std::to_string(g) + " poses, " + std::to_string(rows) + " rows)");
  if (!r.error().empty()) return Status::Database(r.error());
  t->step = static_cast<int>(step);
  t->frames.assign(g, 0);
  std::int64_t f = 0;
  for (std::uint64_t i = 0; i < g; ++i) {
    f += static_cast<std::int64_t>(r.Varint());
    if (f > std::numeric_limits<int>::max()) r.Fail("a frame past 2^31");
    t->frames[i] = static_cast<int>(f);
  }
  t->headings.assign(g, 0);
  std::uint16_t heading = 0;
  for (std::uint64_t i = 0; i < g; ++i) {
    heading = static_cast<std::uint16_t>(
        heading + static_cast<std::uint16_t>(UnZigZag(r.Varint())));
    t->headings[i] = static_cast<float>(
        std::max<double>(-kSteps, static_cast<std::int16_t>(heading)) / kSteps *
        kPi);
  }
  t->poses.assign(g * kPoseDim, 0);
  for (std::uint64_t i = 0; i < g; ++i) {
    const unsigned char* p = r.Bytes(kPoseBytes);
    if (p == nullptr) break;
    GetPose(p, t->poses.data() + i * kPoseDim);
  }
  t->rows.assign(rows, {});
  std::int64_t centre = -1;
  for (std::uint64_t i = 0; i < rows && r.error().empty(); ++i) {
    const unsigned char* kind = r.Bytes(1);
    if (kind == nullptr) break;
    std::int64_t before, after;
    if (*kind == kRegularRow) {
      centre += 1;
      before = centre - reach;
      after = centre + reach;
    } else if (*kind == kOtherRow) {
      centre += UnZigZag(r.Varint());
      before = centre - UnZigZag(r.Varint());
      after = centre + UnZigZag(r.Varint());
    } else {
      r.Fail("row " + std::to_string(i) + " of unknown kind " +
             std::to_string(*kind));
      break;
    }
    const auto in_range = [&](std::int64_t x) {
      return x >= 0 && static_cast<std::uint64_t>(x) < g;
    };
    if (!in_range(centre) || !in_range(before) || !in_range(after)) {
      r.Fail("row " + std::to_string(i) + " names a pose out of range");
      break;
    }
    t->rows[i] = {static_cast<std::uint32_t>(before),
                  static_cast<std::uint32_t>(centre),
                  static_cast<std::uint32_t>(after)};
  }
  if (r.error().empty() && r.at() != n) r.Fail("bytes after the last row");
  if (!r.error().empty()) {
    *t = PoseTrack();
    return Status::Database(r.error());
  }
  return Status::Ok();
}

std::string PackMean(const std::vector<float>& mean) {
  std::string s;
  if (mean.empty()) return s;
  float top = 0;
  for (float v : mean) top = std::max(top, std::fabs(v));
  const float scale = top > 0 ? top / static_cast<float>(kSteps) : 1.f;
  char b[4];
  std::memcpy(b, &scale, 4);
  s.append(b, 4);
  for (float v : mean) PutInt16(&s, Q(v / scale / kSteps));
  return s;
}

Status UnpackMean(const void* bytes, std::size_t n, std::vector<float>* mean) {
  const std::size_t want = 4 + 2 * static_cast<std::size_t>(kDescriptorDim);
  if (n != 0 && n != want)
    return Status::Database("take mean: " + std::to_string(n) +
                            " bytes (expected 0 or " + std::to_string(want) +
                            ")");
  mean->clear();
  if (n == 0) return Status::Ok();
  const unsigned char* p = static_cast<const unsigned char*>(bytes);
  float scale;
  std::memcpy(&scale, p, 4);
  mean->resize(kDescriptorDim);
  for (int a = 0; a < kDescriptorDim; ++a) {
    std::int16_t q;
    std::memcpy(&q, p + 4 + 2 * a, 2);
    (*mean)[a] = q * scale;
  }
  return Status::Ok();
}

}  // namespace kinesphere::internal
