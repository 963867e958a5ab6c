// The archive page's rows (serve/archive.h).
#include "serve/archive.h"

#include <algorithm>
#include <iterator>
#include <string_view>

#include "util/text_search.h"

namespace kinesphere::internal {
namespace {

constexpr const char* kSorts[] = {"id",  "path",     "format",   "frames",
                                  "fps", "duration", "keyframes"};

bool HasText(const PerformanceRecord& p, const std::string& text) {
  if (text.empty()) return true;
  if (ContainsIgnoreCase(p.path, text) || ContainsIgnoreCase(p.format, text))
    return true;
  for (const auto& [key, value] : p.metadata)
    if (ContainsIgnoreCase(value, text)) return true;
  return false;
}

}  // namespace

Status CheckArchiveSort(const std::string& sort) {
  const bool by_metadata =
      sort.rfind("meta.", 0) == 0 && sort.size() > 5 && sort.size() <= 64;
  if (by_metadata ||
      std::find(std::begin(kSorts), std::end(kSorts), sort) != std::end(kSorts))
    return Status::Ok();
  return Status::InvalidArgument(
      "sort must be one of id, path, format, frames, fps, duration, "
      "keyframes, or meta.KEY for a metadata column");
}

std::string CommonFolder(const std::vector<PerformanceRecord>& all) {
  if (all.empty()) return "";
  std::string_view prefix = all.front().path;
  for (const PerformanceRecord& p : all) {
    std::size_t n = 0;
    while (n < prefix.size() && n < p.path.size() && prefix[n] == p.path[n])
      ++n;
    prefix = prefix.substr(0, n);
  }
  const std::size_t slash = prefix.rfind('/');
  return slash == std::string_view::npos
             ? std::string()
             : std::string(prefix.substr(0, slash + 1));
}

ArchiveRows ArchiveOf(std::vector<PerformanceRecord> all,
                      const ArchiveView& v) {
  ArchiveRows out;
  out.total = all.size();
  out.common_root = CommonFolder(all);
  std::vector<std::string> keys;
  for (const PerformanceRecord& p : all)
    for (const auto& [key, value] : p.metadata)
      if (key != "notes" &&
          std::find(keys.begin(), keys.end(), key) == keys.end())
        keys.push_back(key);
  out.columns = OrderMetadataKeys(std::move(keys));
  for (PerformanceRecord& p : all)
    if (v.filter.Matches(p.metadata, p.path, p.format) && HasText(p, v.text))
      out.rows.push_back(std::move(p));
  const std::string meta_key =
      v.sort.rfind("meta.", 0) == 0 ? v.sort.substr(5) : "";
  const auto key_less = [&](const PerformanceRecord& a,
                            const PerformanceRecord& b) {
    if (v.sort == "path") return a.path < b.path;
    if (v.sort == "format") return a.format < b.format;
    if (v.sort == "frames") return a.frames < b.frames;
    if (v.sort == "fps") return a.fps < b.fps;
    if (v.sort == "duration") return a.duration_s() < b.duration_s();
    if (v.sort == "keyframes")
      return a.selected_keyframes < b.selected_keyframes;
    if (!meta_key.empty())
      return a.metadata.at(meta_key) < b.metadata.at(meta_key);
    return a.id < b.id;
  };
  std::stable_sort(out.rows.begin(), out.rows.end(),
                   [&](const PerformanceRecord& a, const PerformanceRecord& b) {
                     if (!meta_key.empty()) {
                       // Takes without the value last, either way.
                       const bool x = a.metadata.count(meta_key) > 0;
                       const bool y = b.metadata.count(meta_key) > 0;
                       if (x != y) return x;
                       if (!x) return false;
                     }
                     return v.descending ? key_less(b, a) : key_less(a, b);
                   });
  out.matching = out.rows.size();
  out.pages = static_cast<int>(std::max<std::size_t>(
      1, (out.matching + kArchivePageRows - 1) / kArchivePageRows));
  out.page = std::clamp(v.page, 1, out.pages);
  out.first = static_cast<std::size_t>(out.page - 1) * kArchivePageRows;
  const std::size_t last = std::min(out.matching, out.first + kArchivePageRows);
  out.rows.erase(out.rows.begin() + static_cast<std::ptrdiff_t>(last),
                 out.rows.end());
  out.rows.erase(out.rows.begin(),
                 out.rows.begin() + static_cast<std::ptrdiff_t>(out.first));
  return out;
}

}  // namespace kinesphere::internal
