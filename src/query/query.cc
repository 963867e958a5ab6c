#include "kinesphere/query.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/movement.h"
#include "kinesphere/summary_svg.h"
#include "kinesphere/take.h"
#include "query/figures.h"
#include "query/metadata_json.h"
#include "util/file_io.h"
#include "util/text_output.h"
#include "util/text_util.h"

namespace kinesphere {
namespace {

using internal::Count;
using internal::CsvField;
using internal::DurationText;
using internal::Fixed;
using internal::FpsText;
using internal::JsonNumber;
using internal::PrintJson;
using internal::PrintTable;
using nlohmann::json;

// The performances of `all` that pass `filter`, in order.
std::vector<PerformanceRecord> Passing(
    const std::vector<PerformanceRecord>& all, const MetadataFilter& filter) {
  std::vector<PerformanceRecord> kept;
  for (const PerformanceRecord& p : all)
    if (filter.Matches(p.metadata, p.path, p.format)) kept.push_back(p);
  return kept;
}

using internal::MetadataJson;

// The metadata columns the takes of `list` have, in the usual order.
std::vector<std::string> MetadataColumns(
    const std::vector<PerformanceRecord>& list) {
  std::vector<std::string> keys;
  for (const auto& p : list)
    for (const auto& [key, value] : p.metadata) keys.push_back(key);
  return OrderMetadataKeys(std::move(keys));
}

std::string MetadataValue(const Metadata& m, const std::string& key) {
  auto it = m.find(key);
  return it == m.end() ? std::string() : it->second;
}

// How much of the take's movement its selected key-frames cover
// (movement.h). `brief`: for the picture's header.
std::string CoverageText(const PerformanceRecord& p, bool brief) {
  const std::string radius = Fixed(MovementOptions().coverage_radius_s, 2);
  if (!p.moving_s || !p.covered_s)
    return brief ? std::string()
                 : "coverage: not measured (indexed by an older "
                   "kinesphere-index; run it again)";
  if (!p.coverage())
    return brief
               ? "nothing moves"
               : "coverage: nothing moves (no frame with a body speed of " +
                     Fixed(MovementOptions().speed_threshold_m_s, 1) + " m/s)";
  const std::string share = Fixed(100 * *p.coverage(), 0) + "%";
  if (brief)
    return "coverage " + share + " of " + Fixed(*p.moving_s, 1) + " s moving";
  return "coverage: " + share + " (" + Fixed(*p.covered_s, 2) + " s of " +
         Fixed(*p.moving_s, 2) + " s moving lie within " + radius +
         " s of a key-frame)";
}

// Opens the catalog for reading only (never creating or changing it); says
// on `notes` when it is read as an immutable file.
Result<std::unique_ptr<Catalog>> OpenForReading(const std::string& db,
                                                std::ostream* notes) {
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, /*create=*/false);
  if (c.ok() && notes && !(*c)->read_only_note().empty())
    *notes << "note: " << (*c)->read_only_note() << '\n';
  return c;
}

// The picture of a performance: its stored points (metres, the file's axes)
// turned y-up and, where the skeleton maps, to face the viewer of the front
// view; a skeleton's bones, or for marker data the canonical body's bones
// over the markers, or (markers that do not map) a note saying the skeleton
// is unknown.
SummaryPicture SummaryPictureOf(const PerformanceRecord& p,
                                const VolumeCurve& curve,
                                const std::vector<SkeletonPoint>& skeleton,
                                const std::vector<KeyframeRecord>& stored,
                                int max_keyframes) {
  // The catalog keeps the points of selected key-frames only; the raw
  // extrema's are read from the take's file (once, and only when asked to
  // draw them).
  std::vector<KeyframeRecord> filled;
  const std::vector<KeyframeRecord>* use = &stored;
  Status reread;
  if (std::any_of(stored.begin(), stored.end(),
                  [](const KeyframeRecord& k) { return k.points.empty(); })) {
    filled = stored;
    reread = FillKeyframePoints(p, &filled);
    use = &filled;
  }
  const std::vector<KeyframeRecord>& kfs = *use;
  SummaryPicture pic;
  pic.title = p.path;
  pic.names = NamingText(p.metadata);
  pic.fps = p.fps;
  pic.volume_l = curve.volume_l;
  pic.max_keyframes = max_keyframes;
  pic.coverage_note = CoverageText(p, /*brief=*/true);
  const internal::FigureBody body = internal::FigureBodyOf(skeleton, p.up);
  pic.bones = body.bones;
  pic.markers = body.markers;
  if (pic.markers) pic.point_names = body.point_names;
  if (body.map && pic.markers) {
    for (const auto& [a, b] : CanonicalBones())
      pic.joint_bones.emplace_back(static_cast<int>(a), static_cast<int>(b));
  } else if (!body.map && pic.markers) {
    pic.body_note = "Skeleton unknown: " + body.unmapped_why +
                    ". The markers are joined to their nearest neighbours, "
                    "seen along the file's axes (the facing is unknown).";
  } else if (!body.map) {
    pic.body_note = "The joints do not map onto the canonical body (" +
                    body.unmapped_why +
                    "), so the figures are seen along the file's axes, not "
                    "turned to face the viewer.";
  }
  for (const KeyframeRecord& k : kfs) {
    SummaryKeyframe s;
    s.id = k.id;
    s.frame = k.frame;
    s.time_s = k.time_s;
    s.kind = k.kind;
    s.volume_l = k.volume_l;
    s.area_m2 = k.area_m2;
    s.height_m = k.height_m;
    s.prominence_l = k.prominence_l;
    internal::Figure figure = internal::FigureOf(body, k.points);
    s.points = std::move(figure.points);
    s.joints = std::move(figure.joints);
    pic.keyframes.push_back(std::move(s));
  }
  if (!reread.ok())
    pic.body_note +=
        std::string(pic.body_note.empty() ? "" : " ") +
        "The raw extrema are drawn without their figures: their body points "
        "are not stored in the catalog but read from the take's file, and " +
        reread.message();
  return pic;
}

}  // namespace

std::optional<OutputFormat> ParseOutputFormat(const std::string& name) {
  if (name == "table") return OutputFormat::kTable;
  if (name == "json") return OutputFormat::kJson;
  if (name == "csv") return OutputFormat::kCsv;
  return std::nullopt;
}

namespace {

// The performances `list` shows of `all` (the whole catalog): those that
// pass the filter, then --copies-of's group, then --unreadable's.
struct Listed {
  std::vector<PerformanceRecord> kept;
  // What --copies-of and --unreadable kept, for the table ("performance
  // 12 and its copies, those whose files no longer read"); empty: all.
  std::string which;
};
Result<Listed> SelectListed(Catalog& cat, const ListOptions& o,
                            const std::vector<PerformanceRecord>& all) {
  Listed l;
  l.kept = Passing(all, o.filter);
  // Nothing passes: a KEY no take has (a typo) is said, with the columns.
  if (l.kept.empty() && !o.filter.empty() && !all.empty())
    KINESPHERE_RETURN_IF_ERROR(
        CheckFilterColumns(o.filter, MetadataColumns(all)));
  std::vector<PerformanceRecord>& kept = l.kept;
  if (!o.copies_of.empty()) {
    Result<PerformanceRecord> of = cat.FindOne(o.copies_of);
    if (!of.ok())
      return of.status().WithMessage("--copies-of: " + of.status().message());
    kept.erase(std::remove_if(kept.begin(), kept.end(),
                              [&](const PerformanceRecord& p) {
                                return p.id != of->id &&
                                       (of->content_hash.empty() ||
                                        p.content_hash != of->content_hash);
                              }),
               kept.end());
    l.which = "performance " + std::to_string(of->id) + " and its copies";
  }
  if (o.unreadable_only) {
    kept.erase(std::remove_if(
                   kept.begin(), kept.end(),
                   [](const PerformanceRecord& p) { return !p.unreadable(); }),
               kept.end());
    l.which += std::string(l.which.empty() ? "" : ", ") +
               "those whose files no longer read";
  }
  return l;
}

void WriteListCsv(const std::vector<PerformanceRecord>& list,
                  std::ostream& out) {
  const std::vector<std::string> columns = MetadataColumns(list);
  out << "id,path,frames,fps,duration_s,keyframe_count,"
         "raw_extrema_count,unreadable_since";
  for (const std::string& k : columns) out << ',' << CsvField(k);
  out << '\n';
  for (const auto& p : list) {
    out << p.id << ',' << CsvField(p.path) << ',' << p.frames << ','
        << Fixed(p.fps, 3) << ',' << Fixed(p.duration_s(), 3) << ','
        << p.selected_keyframes << ',' << p.keyframes << ','
        << p.unreadable_since;
    for (const std::string& k : columns)
      out << ',' << CsvField(MetadataValue(p.metadata, k));
    out << '\n';
  }
}

// The list as a table, then a line of how many it lists of `total`, and of
// their copies and unreadable files. `listed.kept` is not empty.
void WriteListTable(const ListOptions& o, const Listed& listed,
                    std::size_t total,
                    const std::map<std::int64_t, CopyGroup>& groups,
                    std::ostream& out) {
  const std::vector<PerformanceRecord>* list = &listed.kept;
  const int unreadable = static_cast<int>(
      std::count_if(list->begin(), list->end(),
                    [](const PerformanceRecord& p) { return p.unreadable(); }));
  std::vector<std::vector<std::string>> rows;
  int with_copies = 0;
  std::set<std::int64_t> shown_groups;
  // The copies column only when a listed take has copies.
  const bool any_copies =
      std::any_of(list->begin(), list->end(),
                  [&](const auto& p) { return groups.count(p.id) > 0; });
  // Notes are long: the table leaves them to summary and the formats.
  std::vector<std::string> shown;
  for (const std::string& k : MetadataColumns(*list))
    if (k != "notes") shown.push_back(k);
  for (const auto& p : *list) {
    std::string copies;
    if (auto it = groups.find(p.id); it != groups.end()) {
      copies = std::to_string(it->second.count - 1) + " (group " +
               std::to_string(it->second.id) + ")";
      ++with_copies;
      shown_groups.insert(it->second.id);
    }
    std::vector<std::string> row = {
        std::to_string(p.id),          p.path,
        std::to_string(p.frames),      FpsText(p.fps),
        DurationText(p.frames, p.fps), std::to_string(p.selected_keyframes)};
    if (any_copies) row.push_back(copies);
    if (unreadable > 0)
      row.push_back(p.unreadable()
                        ? "unreadable since " + p.unreadable_since.substr(0, 10)
                        : "ok");
    for (const std::string& k : shown)
      row.push_back(internal::FitWidth(MetadataValue(p.metadata, k), 24));
    rows.push_back(std::move(row));
  }
  std::vector<std::string> header = {"id",  "path",       "frames",
                                     "fps", "duration_s", "keyframes"};
  std::vector<bool> numeric = {true, false, true, true, true, true};
  if (any_copies) {
    header.push_back("copies");
    numeric.push_back(false);
  }
  if (unreadable > 0) {
    header.push_back("status");
    numeric.push_back(false);
  }
  for (const std::string& k : shown) {
    header.push_back(k);
    numeric.push_back(false);
  }
  PrintTable(out, header, rows, numeric);
  out << Count(static_cast<long long>(list->size()), "performance");
  if (!o.filter.empty() || !listed.which.empty()) {
    std::string which = listed.which;
    if (!o.filter.empty())
      which += (which.empty() ? "" : ", ") + o.filter.Describe();
    out << " of " << total << " (" << which << ")";
  }
  if (with_copies > 0)
    out << "; " << with_copies << " of them in "
        << Count(static_cast<long long>(shown_groups.size()), "copy group")
        << " (the same recording at several paths; list --copies-of ID "
           "lists one group)";
  if (unreadable > 0)
    out << "; " << unreadable
        << (unreadable == 1 ? " whose file no longer reads"
                            : " whose files no longer read")
        << " (kept with id and metadata, no key-frames until it reads "
           "again; summary ID says why)";
  out << '\n';
}

}  // namespace

Status RunList(const ListOptions& o, std::ostream& out) {
  Result<std::unique_ptr<Catalog>> c = OpenForReading(o.db_path, o.notes);
  if (!c.ok()) return c.status();
  Catalog::ReadScope snapshot(**c);
  KINESPHERE_RETURN_IF_ERROR(snapshot.status());
  Result<std::vector<PerformanceRecord>> all = (*c)->List();
  if (!all.ok()) return all.status();
  // Copies are counted among all performances, whatever the filter keeps.
  const std::map<std::int64_t, CopyGroup> groups = CopyGroupsOf(*all);
  Result<Listed> listed = SelectListed(**c, o, *all);
  if (!listed.ok()) return listed.status();
  const std::vector<PerformanceRecord>& list = listed->kept;
  const std::size_t total = all->size();
  switch (o.format) {
    case OutputFormat::kJson:
      out << ListJson(list, groups);
      break;
    case OutputFormat::kCsv:
      WriteListCsv(list, out);
      break;
    case OutputFormat::kTable:
      if (total == 0)
        out << "The catalog " << o.db_path
            << " holds no performances yet: index some with "
               "kinesphere-index.\n";
      else if (list.empty() && o.unreadable_only && o.filter.empty())
        out << "No take of the catalog is unreadable (of " << total
            << ": every file read when last indexed).\n";
      else if (list.empty())
        out << "No performance matches " << o.filter.Describe() << " (of "
            << total
            << " in the catalog; list without --where/--tag shows them "
               "all, with their metadata).\n";
      else
        WriteListTable(o, *listed, total, groups, out);
      break;
  }
  return Status::Ok();
}

Result<PerformanceSummary> LoadSummary(Catalog& cat, const PerformanceRecord& p,
                                       bool all) {
  PerformanceSummary s;
  s.performance = p;
  Result<Metadata> meta = cat.MetadataOf(p.id);
  if (!meta.ok()) return meta.status();
  s.performance.metadata = std::move(meta).value();
  Result<std::vector<KeyframeRecord>> kfs = cat.Keyframes(p.id, !all);
  if (!kfs.ok()) return kfs.status();
  s.keyframes = std::move(kfs).value();
  Result<VolumeCurve> curve = cat.Curve(p.id);
  if (!curve.ok()) return curve.status();
  s.curve = std::move(curve).value();
  Result<std::vector<SkeletonPoint>> skel = cat.Skeleton(p.id);
  if (!skel.ok()) return skel.status();
  s.skeleton = std::move(skel).value();
  Result<std::vector<std::int64_t>> same =
      p.content_hash.empty() ? std::vector<std::int64_t>{}
                             : cat.PerformancesWithHash(p.content_hash);
  if (!same.ok()) return same.status();
  std::vector<std::int64_t> others;
  for (std::int64_t id : *same)
    if (id != p.id) others.push_back(id);
  std::sort(others.begin(), others.end());
  s.copy_count = static_cast<int>(others.size());
  if (!others.empty()) s.copy_group = std::min(p.id, others.front());
  // A bounded answer: the first few by id (list --copies-of names all).
  for (std::size_t i = 0; i < others.size() && i < kMaxCopiesNamed; ++i) {
    Result<PerformanceRecord> other = cat.GetWithoutCounts(others[i]);
    if (!other.ok()) return other.status();
    s.copies.push_back({other->id, other->path});
  }
  // Why the take cannot be searched by pose, when it cannot.
  int selected = 0;
  for (const KeyframeRecord& k : s.keyframes) {
    if (!k.selected) continue;
    ++selected;
    if (!k.descriptor.empty()) ++s.descriptor_count;
  }
  if (s.descriptor_count == 0)
    s.no_descriptors = p.descriptor_note.value_or(
        selected == 0 ? "the take has no key-frames"
                      : "no key-frame's pose could be measured");
  return s;
}

std::map<std::int64_t, CopyGroup> CopyGroupsOf(
    const std::vector<PerformanceRecord>& all) {
  std::unordered_map<std::string_view, CopyGroup> by_hash;
  by_hash.reserve(all.size());
  for (const PerformanceRecord& p : all) {
    if (p.content_hash.empty()) continue;  // no content to compare
    CopyGroup& g = by_hash[p.content_hash];
    if (g.count == 0 || p.id < g.id) g.id = p.id;
    ++g.count;
  }
  std::map<std::int64_t, CopyGroup> groups;
  for (const PerformanceRecord& p : all) {
    if (p.content_hash.empty()) continue;
    const CopyGroup& g = by_hash.at(p.content_hash);
    if (g.count > 1) groups.emplace(p.id, g);
  }
  return groups;
}

std::string ListJson(const std::vector<PerformanceRecord>& list) {
  return ListJson(list, CopyGroupsOf(list));
}

std::string ListJson(const std::vector<PerformanceRecord>& all,
                     const MetadataFilter& filter) {
  return ListJson(Passing(all, filter), CopyGroupsOf(all));
}

std::string ListJson(const std::vector<PerformanceRecord>& list,
                     const std::map<std::int64_t, CopyGroup>& groups) {
  json arr = json::array();
  for (const auto& p : list) {
    auto g = groups.find(p.id);
    const bool copied = g != groups.end();
    arr.push_back(
        {{"id", p.id},
         {"path", p.path},
         {"frames", p.frames},
         {"fps", p.fps},
         {"duration_s", p.duration_s()},
         {"keyframe_count", p.selected_keyframes},
         {"raw_extrema_count", p.keyframes},
         {"copy_group", copied ? json(g->second.id) : json(nullptr)},
         {"copy_count", copied ? g->second.count - 1 : 0},
         {"metadata", MetadataJson(p.metadata)},
         {"unreadable", p.unreadable() ? json{{"since", p.unreadable_since},
                                              {"reason", p.unreadable_reason}}
                                       : json(nullptr)}});
  }
  std::ostringstream out;
  PrintJson(out, json{{"performances", arr}});
  return out.str();
}

std::string SummaryJson(const PerformanceSummary& s) {
  const PerformanceRecord& p = s.performance;
  json perf = {
      {"id", p.id},
      {"path", p.path},
      {"format", p.format},
      {"frames", p.frames},
      {"fps", p.fps},
      {"duration_s", p.duration_s()},
      {"point_count", p.points},
      {"unit", p.unit},
      {"unit_source", p.unit_source},
      {"up", p.up},
      {"up_source", p.up_source},
      {"hull", p.hull},
      {"selection", p.selection},
      {"frames_with_gaps", p.frames_with_gaps},
      {"raw_extrema_count", p.keyframes},
      {"keyframe_count", p.selected_keyframes},
      {"moving_s", p.moving_s ? json(*p.moving_s) : json(nullptr)},
      {"covered_s", p.covered_s ? json(*p.covered_s) : json(nullptr)},
      {"coverage", p.coverage() ? json(*p.coverage()) : json(nullptr)},
      {"descriptor_count", s.descriptor_count},
      {"copies",
       [&] {
         json c = json::array();
         for (const auto& [id, path] : s.copies)
           c.push_back({{"id", id}, {"path", path}});
         return c;
       }()},
      {"copy_count", s.copy_count},
      {"copy_group", s.copy_group ? json(*s.copy_group) : json(nullptr)},
      {"descriptor_note",
       s.no_descriptors ? json(*s.no_descriptors) : json(nullptr)},
      {"warnings", p.warnings},
      {"metadata", MetadataJson(p.metadata)},
      {"unreadable", p.unreadable() ? json{{"since", p.unreadable_since},
                                           {"reason", p.unreadable_reason}}
                                    : json(nullptr)}};
  json arr = json::array();
  for (const auto& k : s.keyframes)
    arr.push_back({{"id", k.id},
                   {"frame", k.frame},
                   {"time_s", k.time_s},
                   {"kind", std::string(ExtremumKindName(k.kind))},
                   {"volume_l", JsonNumber(k.volume_l)},
                   {"area_m2", JsonNumber(k.area_m2)},
                   {"height_m", JsonNumber(k.height_m)},
                   {"prominence_l", JsonNumber(k.prominence_l)},
                   {"selected", k.selected}});
  std::ostringstream out;
  PrintJson(out, json{{"performance", perf}, {"keyframes", arr}});
  return out.str();
}

std::string SummarySvg(const PerformanceSummary& s, int max_keyframes) {
  return RenderSummarySvg(SummaryPictureOf(s.performance, s.curve, s.skeleton,
                                           s.keyframes, max_keyframes));
}

namespace {

// The picture of one key-frame alone (no curve).
Result<SummaryPicture> KeyframePicture(Catalog& cat, std::int64_t keyframe_id) {
  Result<KeyframeRecord> k = cat.Keyframe(keyframe_id);
  if (!k.ok()) return k.status();
  Result<PerformanceRecord> p = cat.GetWithoutCounts(k->performance_id);
  if (!p.ok()) return p.status();
  Result<std::vector<SkeletonPoint>> skel = cat.Skeleton(p->id);
  if (!skel.ok()) return skel.status();
  return SummaryPictureOf(*p, VolumeCurve{}, *skel, {*k}, /*max_keyframes=*/0);
}

}  // namespace

Result<std::string> KeyframeFigureSvg(Catalog& cat, std::int64_t keyframe_id) {
  Result<SummaryPicture> pic = KeyframePicture(cat, keyframe_id);
  if (!pic.ok()) return pic.status();
  return RenderFigureSvg(*pic);
}

Result<std::string> KeyframeThumbSvg(Catalog& cat, std::int64_t keyframe_id,
                                     double height_px) {
  Result<SummaryPicture> pic = KeyframePicture(cat, keyframe_id);
  if (!pic.ok()) return pic.status();
  return RenderPoseThumbSvg(*pic, height_px);
}

namespace {

// The take's metadata repeats on every row (after the key-frame's
// columns), so that the rows of several summaries can be joined.
void WriteSummaryCsv(const PerformanceSummary& s, std::ostream& out) {
  const PerformanceRecord& p = s.performance;
  const std::vector<std::string> columns = MetadataColumns({p});
  out << "performance_id,id,frame,time_s,kind,volume_l,area_m2,height_m,"
         "prominence_l,selected,moving_s,coverage";
  for (const std::string& key : columns) out << ',' << CsvField(key);
  out << '\n';
  const std::string moving = p.moving_s ? Fixed(*p.moving_s, 3) : "";
  const std::string coverage = p.coverage() ? Fixed(*p.coverage(), 4) : "";
  for (const auto& k : s.keyframes) {
    out << p.id << ',' << k.id << ',' << k.frame << ',' << Fixed(k.time_s, 4)
        << ',' << ExtremumKindName(k.kind) << ',' << Fixed(k.volume_l, 3) << ','
        << Fixed(k.area_m2, 4) << ',' << Fixed(k.height_m, 4) << ','
        << Fixed(k.prominence_l, 3) << ',' << (k.selected ? 1 : 0) << ','
        << moving << ',' << coverage;
    for (const std::string& key : columns)
      out << ',' << CsvField(MetadataValue(p.metadata, key));
    out << '\n';
  }
}

// The table's facts above the key-frames: the take, its metadata, copies,
// why it cannot be searched or drawn, warnings, key-frame counts.
void WriteSummaryFacts(const PerformanceSummary& s, bool all,
                       std::ostream& out) {
  const PerformanceRecord& p = s.performance;
  int no_volume = 0;
  for (double v : s.curve.volume_l)
    if (!std::isfinite(v)) ++no_volume;
  out << "performance " << p.id << ": " << p.path << '\n'
      << "  " << p.format << ", " << Count(p.frames, "frame") << " at "
      << FpsText(p.fps) << " fps (" << DurationText(p.frames, p.fps) << " s), "
      << Count(p.points, "body point") << "\n"
      << "  unit " << p.unit << " (" << p.unit_source << "), up " << p.up
      << " (" << p.up_source << "), volume: "
      << (p.hull == "3d" ? "3-D convex hull" : "floor hull prism") << '\n';
  if (no_volume > 0)
    out << "  " << Count(no_volume, "frame")
        << (no_volume == 1 ? " has" : " have")
        << " no volume (fewer than 3 points present)\n";
  if (p.frames_with_gaps > 0)
    out << "  " << Count(p.frames_with_gaps, "frame")
        << " had missing points (gaps)\n";
  for (const std::string& key : MetadataColumns({p})) {
    std::string value = MetadataValue(p.metadata, key);
    if (key == "tags") {
      value.clear();
      for (const std::string& t : SplitTags(p.metadata.at(key)))
        value += (value.empty() ? "" : ", ") + t;
    }
    out << "  " << key << ": " << internal::EscapeControl(value) << '\n';
  }
  for (const auto& [id, path] : s.copies)
    out << "  the same recording (byte-identical) as performance " << id << ": "
        << path << '\n';
  if (s.copy_count > static_cast<int>(s.copies.size()))
    out << "  ... and "
        << Count(s.copy_count - static_cast<long long>(s.copies.size()),
                 "more copy", "more copies")
        << " (copy group " << *s.copy_group << ", " << s.copy_count + 1
        << " performances; kinesphere-query list --copies-of " << p.id
        << " lists them all)\n";
  if (p.unreadable()) {
    out << "  UNREADABLE since " << p.unreadable_since
        << ": the file no longer reads, so its key-frames and curve "
           "were dropped (its id and metadata are kept; the next "
           "kinesphere-index after the file is restored or fixed gives "
           "them back):\n    "
        << internal::EscapeControl(p.unreadable_reason) << '\n';
  } else if (s.no_descriptors) {
    out << "  no pose descriptors (pose and similar cannot use this "
           "take): "
        << *s.no_descriptors << '\n';
  }
  for (const auto& w : p.warnings) out << "  warning: " << w << '\n';
  if (!p.unreadable()) out << "  " << CoverageText(p, /*brief=*/false) << '\n';
  out << "  " << Count(p.selected_keyframes, "key-frame") << " selected of "
      << Count(p.keyframes, "raw volume extremum", "raw volume extrema")
      << (all ? "; showing every raw extremum" : "") << "\n\n";
}

// The facts, then one row per key-frame (with `all`, whether selected).
void WriteSummaryTable(const PerformanceSummary& s, bool all,
                       std::ostream& out) {
  WriteSummaryFacts(s, all, out);
  std::vector<std::vector<std::string>> rows;
  for (const auto& k : s.keyframes) {
    std::vector<std::string> r = {
        std::to_string(k.id), std::to_string(k.frame),
        Fixed(k.time_s, 3),   std::string(ExtremumKindName(k.kind)),
        Fixed(k.volume_l, 1), Fixed(k.area_m2, 3),
        Fixed(k.height_m, 3), Fixed(k.prominence_l, 1)};
    if (all) r.push_back(k.selected ? "yes" : "no");
    rows.push_back(std::move(r));
  }
  std::vector<std::string> header = {"id",       "frame",       "time_s",
                                     "kind",     "volume_l",    "area_m2",
                                     "height_m", "prominence_l"};
  std::vector<bool> numeric = {true, true, true, false, true, true, true, true};
  if (all) {
    header.push_back("selected");
    numeric.push_back(false);
  }
  PrintTable(out, header, rows, numeric);
}

// --svg: the picture, to its file, or with "-" to `out`; an unreadable
// take has none (NotFound, saying why).
Status WriteSummaryPicture(const SummaryOptions& o, const PerformanceSummary& s,
                           std::ostream& out) {
  const PerformanceRecord& p = s.performance;
  if (p.unreadable())
    return Status::NotFound(
        "performance " + std::to_string(p.id) + " (" +
        internal::EscapeControl(p.path) +
        ") has no picture: its file no "
        "longer reads (since " +
        p.unreadable_since + ": " +
        internal::EscapeControl(p.unreadable_reason) +
        "), so its curve and key-frames were dropped; restore or fix the "
        "file and re-run kinesphere-index");
  const std::string svg = SummarySvg(s, o.svg_max_keyframes);
  // "-": the picture is the answer, on `out`.
  if (o.svg_path == "-") {
    out << svg;
    return Status::Ok();
  }
  return internal::WriteFileBytes(o.svg_path, svg, "SVG");
}

}  // namespace

Status RunSummary(const SummaryOptions& o, std::ostream& out) {
  Result<std::unique_ptr<Catalog>> c = OpenForReading(o.db_path, o.notes);
  if (!c.ok()) return c.status();
  Catalog& cat = **c;
  // One snapshot: a take re-indexed meanwhile is seen before or after,
  // never half (a header with 3 key-frames and none listed).
  Catalog::ReadScope snapshot(cat);
  KINESPHERE_RETURN_IF_ERROR(snapshot.status());
  Result<PerformanceRecord> found = cat.FindOne(o.performance);
  if (!found.ok()) return found.status();
  Result<PerformanceSummary> summary = LoadSummary(cat, *found, o.all);
  if (!summary.ok()) return summary.status();
  if (!o.svg_path.empty()) {
    KINESPHERE_RETURN_IF_ERROR(WriteSummaryPicture(o, *summary, out));
    if (o.svg_path == "-") return Status::Ok();  // the picture was the answer
  }
  switch (o.format) {
    case OutputFormat::kJson:
      out << SummaryJson(*summary);
      break;
    case OutputFormat::kCsv:
      WriteSummaryCsv(*summary, out);
      break;
    case OutputFormat::kTable:
      WriteSummaryTable(*summary, o.all, out);
      break;
  }
  return Status::Ok();
}

}  // namespace kinesphere
