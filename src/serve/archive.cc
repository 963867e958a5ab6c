// The archive page's rows (serve/archive.h).
#include "serve/archive.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <string_view>

#include "kinesphere/query.h"
#include "util/text_search.h"
#include "util/text_util.h"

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
  out.matching_ids.reserve(out.matching);
  for (const PerformanceRecord& p : out.rows) out.matching_ids.push_back(p.id);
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

namespace {

// Whether `filter` asks for `value` of `key` (a where KEY=VALUE, or for
// tags also a tag), ASCII case ignored.
bool Asks(const MetadataFilter& filter, const std::string& key,
          const std::string& value) {
  for (const MetadataFilter::Condition& c : filter.where)
    if (!c.substring && c.key == key && EqualsIgnoreCase(c.value, value))
      return true;
  if (key == "tags")
    for (const std::string& t : filter.tags)
      if (EqualsIgnoreCase(t, value)) return true;
  return false;
}

}  // namespace

bool Filterable(const std::string& key) {
  return !key.empty() && key.find_first_of("=~") == std::string::npos;
}

std::vector<Facet> FacetsOf(const std::vector<Catalog::ValueCount>& counts,
                            const std::vector<std::string>& columns,
                            const MetadataFilter& filter) {
  std::vector<std::string> keys;
  for (const std::string& k : columns)
    if (k != "notes" && k != "format" && Filterable(k)) keys.push_back(k);
  keys.push_back("format");
  std::vector<Facet> out;
  for (const std::string& key : keys) {
    Facet f;
    f.key = key;
    for (const Catalog::ValueCount& c : counts) {  // sorted: most first
      if (c.key != key) continue;
      if (f.values.size() == kMaxFacetValues) {
        ++f.more;
        continue;
      }
      f.values.push_back({c.value, c.count, Asks(filter, key, c.value)});
    }
    if (!f.values.empty()) out.push_back(std::move(f));
  }
  return out;
}

void SketchCurve(const std::vector<double>& v, ArchiveThumb* t) {
  t->lo.clear();
  t->hi.clear();
  t->peak_l = 0;
  if (v.empty()) return;
  const std::size_t spans = std::min(kSparkBuckets, v.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  t->lo.assign(spans, nan);
  t->hi.assign(spans, nan);
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) continue;
    const std::size_t b = i * spans / v.size();
    const float x = static_cast<float>(v[i]);
    if (!(t->lo[b] <= x)) t->lo[b] = x;
    if (!(t->hi[b] >= x)) t->hi[b] = x;
    t->peak_l = std::max(t->peak_l, v[i]);
  }
}

const KeyframeRecord* KeyPoseOf(const std::vector<KeyframeRecord>& kfs) {
  const KeyframeRecord* best = nullptr;
  const auto better = [](const KeyframeRecord& k, const KeyframeRecord* b) {
    if (b == nullptr) return true;
    const bool kmax = k.kind == ExtremumKind::kMax;
    const bool bmax = b->kind == ExtremumKind::kMax;
    if (kmax != bmax) return kmax;
    return k.volume_l > b->volume_l;
  };
  for (const KeyframeRecord& k : kfs)
    if (k.selected && better(k, best)) best = &k;
  return best;
}

namespace {

// A row's thumbnail from the catalog: the curve sketched, the key pose
// drawn (a take with nothing stored, e.g. unreadable, gets an empty one).
Result<ArchiveThumb> ThumbOf(Catalog& catalog, const PerformanceRecord& p) {
  ArchiveThumb t;
  if (p.unreadable()) return t;
  Result<VolumeCurve> curve = catalog.Curve(p.id);
  if (!curve.ok()) return curve.status();
  SketchCurve(curve->volume_l, &t);
  Result<std::vector<KeyframeRecord>> kfs =
      catalog.Keyframes(p.id, /*selected_only=*/true);
  if (!kfs.ok()) return kfs.status();
  if (const KeyframeRecord* k = KeyPoseOf(*kfs)) {
    Result<std::string> svg = KeyframeThumbSvg(catalog, k->id);
    if (!svg.ok()) return svg.status();
    t.pose_svg = *std::move(svg);
    t.pose_time_s = k->time_s;
    t.pose_frame = k->frame;
  }
  return t;
}

}  // namespace

Result<ArchiveRows> LoadArchive(Catalog& catalog,
                                std::vector<PerformanceRecord> all,
                                const ArchiveView& view) {
  const bool narrowed = !view.text.empty() || !view.filter.empty();
  ArchiveRows out = ArchiveOf(std::move(all), view);
  Result<std::vector<Catalog::ValueCount>> counts =
      catalog.ValueCounts(narrowed ? &out.matching_ids : nullptr);
  if (!counts.ok()) return counts.status();
  out.facets = FacetsOf(*counts, out.columns, view.filter);
  out.thumbs.reserve(out.rows.size());
  for (const PerformanceRecord& p : out.rows) {
    Result<ArchiveThumb> t = ThumbOf(catalog, p);
    if (!t.ok()) return t.status();
    out.thumbs.push_back(*std::move(t));
  }
  return out;
}

namespace {

std::string Value(const PerformanceRecord& p, const char* key) {
  auto it = p.metadata.find(key);
  return it == p.metadata.end() ? std::string() : it->second;
}

}  // namespace

ComparePick PickFor(const std::vector<PerformanceRecord>& comparable,
                    std::int64_t a) {
  ComparePick out;
  const PerformanceRecord* pa = nullptr;
  for (const PerformanceRecord& p : comparable)
    if (p.id == a) pa = &p;
  if (pa == nullptr) {
    PickGroup all{"Takes", {}};
    for (const PerformanceRecord& p : comparable) all.takes.push_back(&p);
    if (!all.takes.empty()) out.groups.push_back(std::move(all));
    return out;
  }
  struct Relation {
    const char* key;
    const char* label;
  };
  static constexpr Relation kRelations[] = {{"piece", "Same piece: "},
                                            {"performer", "Same performer: "},
                                            {"style", "Same style: "}};
  std::vector<PickGroup> groups;
  for (const Relation& r : kRelations)
    groups.push_back({Value(*pa, r.key).empty() ? std::string()
                                                : r.label + Value(*pa, r.key),
                      {}});
  groups.push_back({"Other takes", {}});
  for (const PerformanceRecord& p : comparable) {
    if (p.id == a) continue;
    std::size_t g = 0;
    for (; g < std::size(kRelations); ++g) {
      const std::string mine = Value(*pa, kRelations[g].key);
      if (!mine.empty() && EqualsIgnoreCase(mine, Value(p, kRelations[g].key)))
        break;
    }
    groups[g].takes.push_back(&p);
  }
  // Within the same piece, those that also share the performer or the
  // style first.
  const auto shared = [&](const PerformanceRecord* p) {
    int n = 0;
    for (const char* key : {"performer", "style"}) {
      const std::string mine = Value(*pa, key);
      n += !mine.empty() && EqualsIgnoreCase(mine, Value(*p, key));
    }
    return n;
  };
  std::stable_sort(groups[0].takes.begin(), groups[0].takes.end(),
                   [&](const PerformanceRecord* x, const PerformanceRecord* y) {
                     return shared(x) > shared(y);
                   });
  if (!groups[0].takes.empty()) out.preset_b = groups[0].takes.front()->id;
  for (PickGroup& g : groups)
    if (!g.takes.empty()) out.groups.push_back(std::move(g));
  return out;
}

}  // namespace kinesphere::internal
