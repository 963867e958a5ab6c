// Query parameters of kinesphere-serve (serve/params.h).
#include "serve/params.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "serve/http_server.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace {

// The names of a space-separated list.
std::vector<std::string_view> Words(std::string_view list) {
  std::vector<std::string_view> out;
  std::size_t at = 0;
  while (at < list.size()) {
    std::size_t end = list.find(' ', at);
    if (end == std::string_view::npos) end = list.size();
    if (end > at) out.push_back(list.substr(at, end - at));
    at = end + 1;
  }
  return out;
}

bool Repeatable(std::string_view name) {
  return name == "where" || name == "tag";
}

// A name for a message: escaped, and cut when long.
std::string Shown(const std::string& name) {
  std::string s = EscapeControl(name);
  if (s.size() > 40) s = s.substr(0, 40) + "...";
  return s;
}

}  // namespace

QueryParams QueryParams::Parse(std::string_view query) {
  QueryParams q;
  std::size_t at = 0;
  while (at < query.size()) {
    std::size_t end = query.find('&', at);
    if (end == std::string_view::npos) end = query.size();
    const std::string_view piece = query.substr(at, end - at);
    at = end + 1;
    if (piece.empty()) continue;  // "a=1&&b=2"
    const std::size_t eq = piece.find('=');
    q.items_.emplace_back(PercentDecode(piece.substr(0, eq), true),
                          eq == std::string_view::npos
                              ? std::string()
                              : PercentDecode(piece.substr(eq + 1), true));
  }
  return q;
}

Status QueryParams::Check(std::string_view allowed,
                          const std::string& page) const {
  const std::vector<std::string_view> names = Words(allowed);
  std::vector<std::string_view> seen;
  for (const auto& [name, value] : items_) {
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      std::string takes;
      for (std::string_view n : names)
        takes += (takes.empty() ? "" : ", ") + std::string(n);
      return Status::InvalidArgument(
          "unknown parameter '" + Shown(name) + "': " + page +
          (takes.empty() ? " takes none" : " takes " + takes));
    }
    if (!Repeatable(name)) {
      if (std::find(seen.begin(), seen.end(), name) != seen.end())
        return Status::InvalidArgument(name + " is given more than once");
      seen.push_back(name);
    }
  }
  return Status::Ok();
}

bool QueryParams::Has(std::string_view name) const {
  return std::any_of(items_.begin(), items_.end(),
                     [&](const auto& p) { return p.first == name; });
}

std::string QueryParams::Value(std::string_view name) const {
  for (const auto& [n, v] : items_)
    if (n == name) return v;
  return "";
}

std::vector<std::string> QueryParams::All(std::string_view name) const {
  std::vector<std::string> out;
  for (const auto& [n, v] : items_)
    if (n == name) out.push_back(v);
  return out;
}

Result<int> IntParam(const QueryParams& q, const char* name, int def, int lo,
                     int hi) {
  const std::string v = q.Value(name);
  if (v.empty()) return def;
  int n = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
  if (ec != std::errc() || end != v.data() + v.size() || n < lo || n > hi)
    return Status::InvalidArgument(
        std::string(name) + " must be a whole number from " +
        std::to_string(lo) + " to " + std::to_string(hi));
  return n;
}

Result<std::optional<double>> SecondsParam(const QueryParams& q,
                                           const char* name) {
  const std::string v = q.Value(name);
  if (v.empty()) return std::optional<double>();
  double s = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), s,
                                         std::chars_format::fixed);
  if (ec != std::errc() || end != v.data() + v.size() || !(s >= 0) || s > 1e6)
    return Status::InvalidArgument(std::string(name) +
                                   " must be a time in seconds from 0 to "
                                   "1000000, e.g. 12.5");
  return std::optional<double>(s);
}

Result<double> SecondsParam(const QueryParams& q, const char* name,
                            double def) {
  Result<std::optional<double>> s = SecondsParam(q, name);
  if (!s.ok()) return s.status();
  return s->value_or(def);
}

Result<bool> BoolParam(const QueryParams& q, const char* name) {
  if (!q.Has(name)) return false;
  const std::string v = q.Value(name);
  if (v == "1" || v == "true" || v == "on" || v == "yes") return true;
  if (v.empty() || v == "0" || v == "false" || v == "off" || v == "no")
    return false;
  return Status::InvalidArgument(std::string(name) +
                                 " must be 1 or 0 (true or false)");
}

Result<std::int64_t> PerformanceIdParam(const QueryParams& q,
                                        const char* name) {
  const std::string v = q.Value(name);
  if (v.empty()) return 0;
  std::int64_t id = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), id);
  if (ec != std::errc() || end != v.data() + v.size() || id < 1)
    return Status::InvalidArgument(std::string(name) +
                                   " must be a performance id (a whole "
                                   "number from 1)");
  return id;
}

Result<CompareParams> CompareParamsOf(const QueryParams& q) {
  CompareParams p;
  const std::string by = q.Value("by");
  if (by == "pose")
    p.by = CompareBy::kPose;
  else if (by == "volume")
    p.by = CompareBy::kVolume;
  else if (!by.empty() && by != "auto")
    return Status::InvalidArgument("by must be auto, pose or volume");
  Result<bool> sync = BoolParam(q, "sync");
  if (!sync.ok()) return sync.status();
  p.sync = *sync;
  const std::string offset = q.Value("offset");
  if (!offset.empty()) {
    char* end = nullptr;
    const double v = std::strtod(offset.c_str(), &end);
    if (end != offset.c_str() + offset.size() || !(std::abs(v) <= 3600))
      return Status::InvalidArgument(
          "offset must be a number of seconds within -3600..3600");
    if (!p.sync) return Status::InvalidArgument("offset is for sync=1 only");
    p.sync_offset_s = v;
  }
  return p;
}

Result<MetadataFilter> FilterParam(const QueryParams& q) {
  const std::vector<std::string> where = q.All("where");
  const std::vector<std::string> tags = q.All("tag");
  if (where.size() + tags.size() > kMaxFilterTerms)
    return Status::InvalidArgument(
        "at most " + std::to_string(kMaxFilterTerms) + " where and tag terms");
  return MakeFilter(where, tags);
}

Result<std::int64_t> PathId(std::string_view m, const char* what) {
  std::int64_t id = 0;
  const auto [end, ec] = std::from_chars(m.data(), m.data() + m.size(), id);
  if (m.empty() || ec != std::errc() || end != m.data() + m.size())
    return Status::NotFound(std::string("no ") + what + " with id " +
                            std::string(m.substr(0, 24)));
  return id;
}

}  // namespace kinesphere::internal
