#include "store/blob_codec.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace kinesphere::internal {
namespace {

static_assert(sizeof(float) == 4, "float32 blobs");
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the catalog's blobs are little-endian: this build assumes such a host"
#endif

constexpr std::int16_t kMissing = std::numeric_limits<std::int16_t>::min();
constexpr double kSteps = 32767;
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

void PutFloat(std::string* s, float f) {
  char b[4];
  std::memcpy(b, &f, 4);
  s->append(b, 4);
}

float GetFloat(const unsigned char* p) {
  float f;
  std::memcpy(&f, p, 4);
  return f;
}

// q for `x` about `centre` with `step` (0: every finite value is the centre).
std::int16_t Quantize(double x, double centre, double step) {
  if (!std::isfinite(x)) return kMissing;
  if (step <= 0) return 0;
  const double q = std::round((x - centre) / step);
  return static_cast<std::int16_t>(std::clamp(q, -kSteps, kSteps));
}

// The step for values whose largest distance from the centre is `extent`:
// a float32 a little above extent / 32767, so that round() never passes
// +-32767.
float StepFor(double extent) {
  if (!(extent > 0) || !std::isfinite(extent)) return 0;
  float s = static_cast<float>(extent / kSteps);
  while (extent / s > kSteps) s = std::nextafter(s, 1e30f);
  return s;
}

void PutInt16s(std::string* s, const std::vector<std::int16_t>& q) {
  const std::size_t at = s->size();
  s->resize(at + 2 * q.size());
  std::memcpy(&(*s)[at], q.data(), 2 * q.size());
}

}  // namespace

std::string PackCurve(const VolumeCurve& c) {
  const std::size_t n = c.volume_l.size();
  std::string s(12 * n, '\0');
  float* out = reinterpret_cast<float*>(s.data());
  for (std::size_t f = 0; f < n; ++f) {
    const auto at = [&](const std::vector<double>& v) {
      return f < v.size() ? static_cast<float>(v[f]) : kNaNf;
    };
    const float row[3] = {at(c.volume_l), at(c.area_m2), at(c.height_m)};
    std::memcpy(out + 3 * f, row, sizeof row);
  }
  return s;
}

Status UnpackCurve(const void* bytes, std::size_t n, VolumeCurve* c) {
  if (n % 12 != 0)
    return Status::Database("a volume curve of " + std::to_string(n) +
                            " bytes (12 a frame expected)");
  const std::size_t frames = n / 12;
  c->volume_l.resize(frames);
  c->area_m2.resize(frames);
  c->height_m.resize(frames);
  const auto* p = static_cast<const unsigned char*>(bytes);
  for (std::size_t f = 0; f < frames; ++f, p += 12) {
    c->volume_l[f] = GetFloat(p);
    c->area_m2[f] = GetFloat(p + 4);
    c->height_m[f] = GetFloat(p + 8);
  }
  return Status::Ok();
}

std::string PackPoints(const std::vector<float>& points) {
  std::string s;
  if (points.empty()) return s;
  double lo[3], hi[3];
  bool any[3] = {false, false, false};
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int a = static_cast<int>(i % 3);
    const double x = points[i];
    if (!std::isfinite(x)) continue;
    if (!any[a]) lo[a] = hi[a] = x;
    lo[a] = std::min(lo[a], x);
    hi[a] = std::max(hi[a], x);
    any[a] = true;
  }
  float centre[3], step[3];
  for (int a = 0; a < 3; ++a) {
    centre[a] = any[a] ? static_cast<float>((lo[a] + hi[a]) / 2) : 0.0f;
    const double extent =
        any[a] ? std::max(hi[a] - centre[a], centre[a] - lo[a]) : 0.0;
    step[a] = StepFor(extent);
  }
  s.reserve(24 + 2 * points.size());
  for (float c : centre) PutFloat(&s, c);
  for (float t : step) PutFloat(&s, t);
  std::vector<std::int16_t> q(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    q[i] = Quantize(points[i], centre[i % 3], step[i % 3]);
  PutInt16s(&s, q);
  return s;
}

Status UnpackPoints(const void* bytes, std::size_t n, std::vector<float>* out) {
  out->clear();
  if (n == 0) return Status::Ok();
  if (n < 24 || (n - 24) % 6 != 0)
    return Status::Database("key-frame body points of " + std::to_string(n) +
                            " bytes (24 + 6 a point expected)");
  const auto* p = static_cast<const unsigned char*>(bytes);
  const double c[3] = {GetFloat(p), GetFloat(p + 4), GetFloat(p + 8)};
  const double step[3] = {GetFloat(p + 12), GetFloat(p + 16), GetFloat(p + 20)};
  const std::size_t count = (n - 24) / 2;
  out->resize(count);
  p += 24;
  for (std::size_t i = 0; i < count; ++i, p += 2) {
    std::int16_t q;
    std::memcpy(&q, p, 2);
    const int a = static_cast<int>(i % 3);
    (*out)[i] = q == kMissing ? kNaNf : static_cast<float>(c[a] + q * step[a]);
  }
  return Status::Ok();
}

std::string PackDescriptor(const float* v, std::size_t dim) {
  std::string s;
  if (dim == 0) return s;
  double extent = 0;
  for (std::size_t i = 0; i < dim; ++i)
    if (std::isfinite(v[i])) extent = std::max(extent, std::abs(double(v[i])));
  const float step = StepFor(extent);
  s.reserve(4 + 2 * dim);
  PutFloat(&s, step);
  std::vector<std::int16_t> q(dim);
  for (std::size_t i = 0; i < dim; ++i) q[i] = Quantize(v[i], 0, step);
  PutInt16s(&s, q);
  return s;
}

int PackedDescriptorDim(std::size_t n) {
  if (n < 6 || (n - 4) % 2 != 0) return -1;
  return static_cast<int>((n - 4) / 2);
}

void UnpackDescriptor(const void* bytes, std::size_t n, float* out) {
  const int dim = PackedDescriptorDim(n);
  if (dim <= 0) return;
  const auto* p = static_cast<const unsigned char*>(bytes);
  const double step = GetFloat(p);
  p += 4;
  for (int i = 0; i < dim; ++i, p += 2) {
    std::int16_t q;
    std::memcpy(&q, p, 2);
    out[i] = q == kMissing ? kNaNf : static_cast<float>(q * step);
  }
}

namespace {

// The SQL functions of schema/005_compact_storage.sql, converting rows of
// older schemas to blob_codec.h's encodings.

void ResultBytes(sqlite3_context* ctx, const std::string& b) {
  sqlite3_result_blob(ctx, b.data(), static_cast<int>(b.size()),
                      SQLITE_TRANSIENT);
}

std::vector<float> FloatsOf(sqlite3_value* v) {
  const void* b = sqlite3_value_blob(v);
  const int n = sqlite3_value_bytes(v);
  std::vector<float> out(n / sizeof(float));
  if (b && !out.empty()) std::memcpy(out.data(), b, out.size() * sizeof(float));
  return out;
}

// kinesphere_pack_points(float32 blob) -> packed points.
void PackPointsSql(sqlite3_context* ctx, int, sqlite3_value** argv) {
  ResultBytes(ctx, PackPoints(FloatsOf(argv[0])));
}

// kinesphere_pack_descriptor(float32 blob or NULL) -> packed or NULL.
void PackDescriptorSql(sqlite3_context* ctx, int, sqlite3_value** argv) {
  if (sqlite3_value_type(argv[0]) == SQLITE_NULL) {
    sqlite3_result_null(ctx);
    return;
  }
  const std::vector<float> v = FloatsOf(argv[0]);
  if (v.empty())
    sqlite3_result_null(ctx);
  else
    ResultBytes(ctx, PackDescriptor(v.data(), v.size()));
}

// kinesphere_pack_curve(frame, volume_l, area_m2, height_m), an aggregate
// over a take's rows in any order -> the packed curve (NULL -> NaN).
void PackCurveStep(sqlite3_context* ctx, int, sqlite3_value** argv) {
  auto** curve = static_cast<VolumeCurve**>(
      sqlite3_aggregate_context(ctx, sizeof(VolumeCurve*)));
  if (!curve) {
    sqlite3_result_error_nomem(ctx);
    return;
  }
  if (!*curve) *curve = new VolumeCurve;
  const std::int64_t f = sqlite3_value_int64(argv[0]);
  if (f < 0 || f > (1 << 30)) return;
  const auto value = [&](int i) {
    return sqlite3_value_type(argv[i]) == SQLITE_NULL
               ? std::nan("")
               : sqlite3_value_double(argv[i]);
  };
  VolumeCurve& c = **curve;
  if (static_cast<std::size_t>(f) >= c.volume_l.size()) {
    c.volume_l.resize(f + 1, std::nan(""));
    c.area_m2.resize(f + 1, std::nan(""));
    c.height_m.resize(f + 1, std::nan(""));
  }
  c.volume_l[f] = value(1);
  c.area_m2[f] = value(2);
  c.height_m[f] = value(3);
}

void PackCurveFinal(sqlite3_context* ctx) {
  auto** curve = static_cast<VolumeCurve**>(sqlite3_aggregate_context(ctx, 0));
  if (!curve || !*curve) {
    ResultBytes(ctx, std::string());
    return;
  }
  ResultBytes(ctx, PackCurve(**curve));
  delete *curve;
}

}  // namespace

Status RegisterCodecFunctions(sqlite3* db) {
  const int flags = SQLITE_UTF8 | SQLITE_DETERMINISTIC;
  if (sqlite3_create_function_v2(db, "kinesphere_pack_points", 1, flags,
                                 nullptr, PackPointsSql, nullptr, nullptr,
                                 nullptr) != SQLITE_OK ||
      sqlite3_create_function_v2(db, "kinesphere_pack_descriptor", 1, flags,
                                 nullptr, PackDescriptorSql, nullptr, nullptr,
                                 nullptr) != SQLITE_OK ||
      sqlite3_create_function_v2(db, "kinesphere_pack_curve", 4, flags, nullptr,
                                 nullptr, PackCurveStep, PackCurveFinal,
                                 nullptr) != SQLITE_OK)
    return Status::Database(std::string("registering SQL functions: ") +
                            sqlite3_errmsg(db));
  return Status::Ok();
}

}  // namespace kinesphere::internal
