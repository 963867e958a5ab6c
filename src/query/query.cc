#include "kinesphere/query.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/summary_svg.h"
#include "util/file_io.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

using internal::CsvField;
using internal::Fixed;
using internal::PrintJson;
using internal::PrintTable;
using nlohmann::json;

// A JSON number, or null for NaN (no volume).
json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// Opens the catalog for reading only (never creating or changing it); says
// on `notes` when it is read as an immutable file.
Result<std::unique_ptr<Catalog>> OpenForReading(const std::string& db,
                                                std::ostream* notes) {
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, /*create=*/false);
  if (c.ok() && notes && !(*c)->read_only_note().empty())
    *notes << "note: " << (*c)->read_only_note() << '\n';
  return c;
}

// The stored points (metres, the file's axes) as the picture wants them:
// metres, y up.
Status WriteSummarySvg(const std::string& path, const PerformanceRecord& p,
                       const VolumeCurve& curve,
                       const std::vector<SkeletonPoint>& skeleton,
                       const std::vector<KeyframeRecord>& kfs) {
  SummaryPicture pic;
  pic.title = p.path;
  pic.fps = p.fps;
  pic.volume_l = curve.volume_l;
  std::vector<std::pair<int, int>> edges;
  for (std::size_t i = 0; i < skeleton.size(); ++i)
    if (skeleton[i].parent >= 0)
      edges.emplace_back(skeleton[i].parent, static_cast<int>(i));
  const UpAxis up = ParseUpAxis(p.up).value_or(UpAxis::kY);
  // Each figure is turned to face the viewer when the skeleton maps onto
  // the canonical body (else it is drawn in the file's own x-y view).
  std::vector<std::string> names;
  for (const SkeletonPoint& sp : skeleton) names.push_back(sp.name);
  Result<SkeletonMap> map = MapSkeleton(names);
  for (const KeyframeRecord& k : kfs) {
    SummaryKeyframe s;
    s.frame = k.frame;
    s.time_s = k.time_s;
    s.kind = k.kind;
    s.volume_l = k.volume_l;
    std::vector<double> yup;
    std::vector<std::uint8_t> present;
    for (std::size_t i = 0; i + 2 < k.points.size(); i += 3) {
      const double x = k.points[i], y = k.points[i + 1], z = k.points[i + 2];
      const std::array<double, 3> q = ToYUp({x, y, z}, up);
      yup.insert(yup.end(), q.begin(), q.end());
      present.push_back(std::isfinite(x) && std::isfinite(y) &&
                        std::isfinite(z));
    }
    std::array<double, 2> turn = {1, 0};
    if (map.ok()) {
      Result<std::array<double, 2>> r =
          FrontViewRotation(yup.data(), present.size(), present.data(), *map);
      if (r.ok()) turn = *r;
    }
    s.edges = edges;
    // Marker data has no bones: draw the canonical body's virtual joints
    // and bones over the markers.
    if (edges.empty() && map.ok()) {
      auto joints = CanonicalJointPositions(yup.data(), present.size(),
                                            present.data(), *map, Unit::kMetre);
      if (joints.ok()) {
        const int base = static_cast<int>(present.size());
        for (const auto& j : *joints) yup.insert(yup.end(), j.begin(), j.end());
        for (const auto& [a, b] : CanonicalBones())
          s.edges.emplace_back(base + static_cast<int>(a),
                               base + static_cast<int>(b));
      }
    }
    for (std::size_t i = 0; i + 2 < yup.size(); i += 3) {
      const double x = yup[i], y = yup[i + 1], z = yup[i + 2];
      s.points.push_back(
          {x * turn[0] + z * turn[1], y, -x * turn[1] + z * turn[0]});
    }
    pic.keyframes.push_back(std::move(s));
  }
  // A FIFO there would block the write until someone reads it.
  KINESPHERE_RETURN_IF_ERROR(internal::CheckRegularOrAbsent(path));
  std::ofstream f(path, std::ios::binary);
  f << RenderSummarySvg(pic);
  f.close();
  if (!f) return Status::IOError(path + ": cannot write the SVG");
  return Status::Ok();
}

}  // namespace

std::optional<OutputFormat> ParseOutputFormat(const std::string& name) {
  if (name == "table") return OutputFormat::kTable;
  if (name == "json") return OutputFormat::kJson;
  if (name == "csv") return OutputFormat::kCsv;
  return std::nullopt;
}

Status RunList(const ListOptions& o, std::ostream& out) {
  Result<std::unique_ptr<Catalog>> c = OpenForReading(o.db_path, o.notes);
  if (!c.ok()) return c.status();
  Catalog::ReadScope snapshot(**c);
  KINESPHERE_RETURN_IF_ERROR(snapshot.status());
  Result<std::vector<PerformanceRecord>> list = (*c)->List();
  if (!list.ok()) return list.status();
  switch (o.format) {
    case OutputFormat::kJson: {
      json arr = json::array();
      for (const auto& p : *list)
        arr.push_back({{"id", p.id},
                       {"path", p.path},
                       {"frames", p.frames},
                       {"fps", p.fps},
                       {"duration_s", p.duration_s()},
                       {"keyframe_count", p.selected_keyframes},
                       {"raw_extrema_count", p.keyframes}});
      PrintJson(out, json{{"performances", arr}});
      break;
    }
    case OutputFormat::kCsv:
      out << "id,path,frames,fps,duration_s,keyframe_count,"
             "raw_extrema_count\n";
      for (const auto& p : *list)
        out << p.id << ',' << CsvField(p.path) << ',' << p.frames << ','
            << Fixed(p.fps, 3) << ',' << Fixed(p.duration_s(), 3) << ','
            << p.selected_keyframes << ',' << p.keyframes << '\n';
      break;
    case OutputFormat::kTable: {
      if (list->empty()) {
        out << "The catalog " << o.db_path
            << " holds no performances yet: index some with "
               "kinesphere-index.\n";
        break;
      }
      std::vector<std::vector<std::string>> rows;
      for (const auto& p : *list)
        rows.push_back({std::to_string(p.id), p.path, std::to_string(p.frames),
                        Fixed(p.fps, 2), Fixed(p.duration_s(), 2),
                        std::to_string(p.selected_keyframes)});
      PrintTable(out,
                 {"id", "path", "frames", "fps", "duration_s", "keyframes"},
                 rows, {true, false, true, true, true, true});
      out << list->size() << " performances\n";
      break;
    }
  }
  return Status::Ok();
}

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
  const PerformanceRecord& p = *found;
  Result<std::vector<KeyframeRecord>> kfs = cat.Keyframes(p.id, !o.all);
  if (!kfs.ok()) return kfs.status();
  Result<VolumeCurve> curve = cat.Curve(p.id);
  if (!curve.ok()) return curve.status();
  // Why the take cannot be searched by pose, when it cannot.
  Result<std::vector<KeyframeRecord>> selected =
      o.all ? cat.Keyframes(p.id, true) : kfs;
  if (!selected.ok()) return selected.status();
  int with_descriptor = 0;
  for (const auto& k : *selected)
    if (!k.descriptor.empty()) ++with_descriptor;
  std::optional<std::string> no_descriptors;
  if (with_descriptor == 0)
    no_descriptors = p.descriptor_note.value_or(
        selected->empty() ? "the take has no key-frames"
                          : "no key-frame's pose could be measured");
  int no_volume = 0;
  for (double v : curve->volume_l)
    if (!std::isfinite(v)) ++no_volume;
  if (!o.svg_path.empty()) {
    Result<std::vector<SkeletonPoint>> skel = cat.Skeleton(p.id);
    if (!skel.ok()) return skel.status();
    KINESPHERE_RETURN_IF_ERROR(
        WriteSummarySvg(o.svg_path, p, *curve, *skel, *kfs));
  }

  switch (o.format) {
    case OutputFormat::kJson: {
      json perf = {{"id", p.id},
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
                   {"descriptor_count", with_descriptor},
                   {"descriptor_note",
                    no_descriptors ? json(*no_descriptors) : json(nullptr)},
                   {"warnings", p.warnings}};
      json arr = json::array();
      for (const auto& k : *kfs)
        arr.push_back({{"id", k.id},
                       {"frame", k.frame},
                       {"time_s", k.time_s},
                       {"kind", std::string(ExtremumKindName(k.kind))},
                       {"volume_l", Num(k.volume_l)},
                       {"area_m2", Num(k.area_m2)},
                       {"height_m", Num(k.height_m)},
                       {"prominence_l", Num(k.prominence_l)},
                       {"selected", k.selected}});
      PrintJson(out, json{{"performance", perf}, {"keyframes", arr}});
      break;
    }
    case OutputFormat::kCsv:
      out << "performance_id,id,frame,time_s,kind,volume_l,area_m2,height_m,"
             "prominence_l,selected\n";
      for (const auto& k : *kfs)
        out << p.id << ',' << k.id << ',' << k.frame << ','
            << Fixed(k.time_s, 4) << ',' << ExtremumKindName(k.kind) << ','
            << Fixed(k.volume_l, 3) << ',' << Fixed(k.area_m2, 4) << ','
            << Fixed(k.height_m, 4) << ',' << Fixed(k.prominence_l, 3) << ','
            << (k.selected ? 1 : 0) << '\n';
      break;
    case OutputFormat::kTable: {
      out << "performance " << p.id << ": " << p.path << '\n'
          << "  " << p.format << ", " << p.frames << " frames at "
          << Fixed(p.fps, 2) << " fps (" << Fixed(p.duration_s(), 2) << " s), "
          << p.points << " body points\n"
          << "  unit " << p.unit << " (" << p.unit_source << "), up " << p.up
          << " (" << p.up_source << "), volume: "
          << (p.hull == "3d" ? "3-D convex hull" : "floor hull prism") << '\n';
      if (no_volume > 0)
        out << "  " << no_volume
            << " frames have no volume (fewer than 3 points present)\n";
      if (p.frames_with_gaps > 0)
        out << "  " << p.frames_with_gaps
            << " frames had missing points (gaps)\n";
      if (no_descriptors)
        out << "  no pose descriptors (pose and similar cannot use this "
               "take): "
            << *no_descriptors << '\n';
      for (const auto& w : p.warnings) out << "  warning: " << w << '\n';
      out << "  " << p.selected_keyframes << " key-frames selected of "
          << p.keyframes << " raw volume extrema"
          << (o.all ? "; showing every raw extremum" : "") << "\n\n";
      std::vector<std::vector<std::string>> rows;
      for (const auto& k : *kfs) {
        std::vector<std::string> r = {
            std::to_string(k.id), std::to_string(k.frame),
            Fixed(k.time_s, 3),   std::string(ExtremumKindName(k.kind)),
            Fixed(k.volume_l, 1), Fixed(k.area_m2, 3),
            Fixed(k.height_m, 3), Fixed(k.prominence_l, 1)};
        if (o.all) r.push_back(k.selected ? "yes" : "no");
        rows.push_back(std::move(r));
      }
      std::vector<std::string> header = {"id",       "frame",       "time_s",
                                         "kind",     "volume_l",    "area_m2",
                                         "height_m", "prominence_l"};
      std::vector<bool> numeric = {true, true, true, false,
                                   true, true, true, true};
      if (o.all) {
        header.push_back("selected");
        numeric.push_back(false);
      }
      PrintTable(out, header, rows, numeric);
      break;
    }
  }
  return Status::Ok();
}

}  // namespace kinesphere
