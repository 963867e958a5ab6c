// Presentation of a comparison of two performances: table, JSON, CSV and
// the picture (RunCompare, CompareAnswerJson in query.h).
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "kinesphere/catalog.h"
#include "kinesphere/compare.h"
#include "kinesphere/compare_svg.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/query.h"
#include "util/file_io.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

using internal::Count;
using internal::CsvField;
using internal::DurationText;
using internal::Fixed;
using internal::FpsText;
using internal::PrintJson;
using internal::PrintTable;
using nlohmann::json;

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json PerformanceJson(const PerformanceRecord& p) {
  return {{"id", p.id},
          {"path", p.path},
          {"frames", p.frames},
          {"fps", p.fps},
          {"duration_s", p.duration_s()},
          {"keyframe_count", p.selected_keyframes}};
}

json KeyframeJson(const CompareKeyframe& k) {
  return {{"id", k.id},
          {"frame", k.frame},
          {"time_s", k.time_s},
          {"kind", std::string(ExtremumKindName(k.kind))},
          {"volume_l", Num(k.volume_l)}};
}

// The body of a stored key-frame as the pictures draw it: metres, y up,
// turned to face the viewer when the skeleton maps onto the canonical body;
// marker data gets the canonical body's bones over its markers.
SummaryKeyframe Figure(const KeyframeRecord& k, const std::string& up_name,
                       const std::vector<SkeletonPoint>& skeleton) {
  SummaryKeyframe s;
  s.frame = k.frame;
  s.time_s = k.time_s;
  s.kind = k.kind;
  s.volume_l = k.volume_l;
  for (std::size_t i = 0; i < skeleton.size(); ++i)
    if (skeleton[i].parent >= 0)
      s.edges.emplace_back(skeleton[i].parent, static_cast<int>(i));
  const UpAxis up = ParseUpAxis(up_name).value_or(UpAxis::kY);
  std::vector<std::string> names;
  for (const SkeletonPoint& sp : skeleton) names.push_back(sp.name);
  Result<SkeletonMap> map = MapSkeleton(names);
  std::vector<double> yup;
  std::vector<std::uint8_t> present;
  for (std::size_t i = 0; i + 2 < k.points.size(); i += 3) {
    const double x = k.points[i], y = k.points[i + 1], z = k.points[i + 2];
    const std::array<double, 3> q = ToYUp({x, y, z}, up);
    yup.insert(yup.end(), q.begin(), q.end());
    present.push_back(std::isfinite(x) && std::isfinite(y) && std::isfinite(z));
  }
  std::array<double, 2> turn = {1, 0};
  if (map.ok()) {
    Result<std::array<double, 2>> r =
        FrontViewRotation(yup.data(), present.size(), present.data(), *map);
    if (r.ok()) turn = *r;
    if (s.edges.empty()) {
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
  }
  for (std::size_t i = 0; i + 2 < yup.size(); i += 3) {
    const double x = yup[i], y = yup[i + 1], z = yup[i + 2];
    s.points.push_back(
        {x * turn[0] + z * turn[1], y, -x * turn[1] + z * turn[0]});
  }
  return s;
}

const KeyframeRecord* FindRecord(const std::vector<KeyframeRecord>& kfs,
                                 std::int64_t id) {
  for (const KeyframeRecord& k : kfs)
    if (k.id == id) return &k;
  return nullptr;
}

ComparePicture ComparePictureOf(const PerformanceComparison& pc) {
  const Comparison& c = pc.comparison;
  ComparePicture pic;
  auto take = [](const PerformanceRecord& p, const VolumeCurve& curve,
                 const std::vector<KeyframeRecord>& kfs, const char* which) {
    ComparePictureTake t;
    t.title = std::string(which) + ": " + std::to_string(p.id) + "  " + p.path;
    t.fps = p.fps;
    t.volume_l = curve.volume_l;
    for (const KeyframeRecord& k : kfs) {
      SummaryKeyframe s;
      s.frame = k.frame;
      s.time_s = k.time_s;
      s.kind = k.kind;
      s.volume_l = k.volume_l;
      t.keyframes.push_back(std::move(s));
    }
    return t;
  };
  pic.a = take(pc.a, pc.curve_a, pc.keyframes_a, "A");
  pic.b = take(pc.b, pc.curve_b, pc.keyframes_b, "B");
  pic.warp = c.path;
  pic.tempo_ratio = c.tempo_ratio;
  pic.cost = c.cost;
  for (const KeyframePair& pr : c.pairs) {
    if (!pr.b) continue;
    const KeyframeRecord* ka = FindRecord(pc.keyframes_a, pr.a.id);
    const KeyframeRecord* kb = FindRecord(pc.keyframes_b, pr.b->id);
    if (!ka || !kb) continue;
    ComparePair cp;
    cp.label = pr.label;
    cp.a = Figure(*ka, pc.a.up, pc.skeleton_a);
    cp.b = Figure(*kb, pc.b.up, pc.skeleton_b);
    cp.distance = pr.distance;
    pic.pairs.push_back(std::move(cp));
  }
  return pic;
}

std::string Or(const std::optional<CompareKeyframe>& k,
               std::string (*field)(const CompareKeyframe&)) {
  return k ? field(*k) : std::string();
}

}  // namespace

std::string CompareSvg(const PerformanceComparison& comparison) {
  return RenderCompareSvg(ComparePictureOf(comparison));
}

std::string CompareAnswerJson(const PerformanceComparison& pc) {
  const Comparison& c = pc.comparison;
  json segments = json::array();
  for (const TempoSegment& s : c.segments)
    segments.push_back({{"a_from_s", s.a_from_s},
                        {"a_to_s", s.a_to_s},
                        {"b_from_s", s.b_from_s},
                        {"b_to_s", s.b_to_s},
                        {"tempo_ratio", s.tempo_ratio}});
  json pairs = json::array();
  for (const KeyframePair& p : c.pairs)
    pairs.push_back({{"label", p.b ? json(p.label) : json(nullptr)},
                     {"a", KeyframeJson(p.a)},
                     {"b", p.b ? KeyframeJson(*p.b) : json(nullptr)},
                     {"b_aligned_time_s", p.b_aligned_time_s},
                     {"distance", Num(p.distance)},
                     {"volume_a_l", Num(p.a.volume_l)},
                     {"volume_b_l", p.b ? Num(p.b->volume_l) : json(nullptr)}});
  json unmatched = json::array();
  for (const CompareKeyframe& k : c.unmatched_b)
    unmatched.push_back(KeyframeJson(k));
  json doc = {{"a", PerformanceJson(pc.a)},
              {"b", PerformanceJson(pc.b)},
              {"alignment",
               {{"cost", c.cost},
                {"tempo_ratio", c.tempo_ratio},
                {"segments", segments}}},
              {"pairs", pairs},
              {"unmatched_b", unmatched}};
  std::ostringstream out;
  PrintJson(out, doc);
  return out.str();
}

Status RunCompare(const CompareQueryOptions& o, OutputFormat format,
                  std::ostream& out) {
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(o.db_path, false);
  if (!cat.ok()) return cat.status();
  Result<PerformanceComparison> r =
      ComparePerformances(**cat, o.a, o.b, o.params);
  if (!r.ok()) return r.status();
  const PerformanceComparison& pc = *r;
  const Comparison& c = pc.comparison;
  if (!o.svg_path.empty()) {
    const std::string svg = RenderCompareSvg(ComparePictureOf(pc));
    // "-": the picture is the answer, on `out`.
    if (o.svg_path == "-") {
      out << svg;
      return Status::Ok();
    }
    KINESPHERE_RETURN_IF_ERROR(
        internal::WriteFileBytes(o.svg_path, svg, "SVG"));
  }

  auto frame = [](const CompareKeyframe& k) { return std::to_string(k.frame); };
  auto id = [](const CompareKeyframe& k) { return std::to_string(k.id); };
  auto time = [](const CompareKeyframe& k) { return Fixed(k.time_s, 3); };
  auto volume = [](const CompareKeyframe& k) { return Fixed(k.volume_l, 1); };
  switch (format) {
    case OutputFormat::kJson:
      out << CompareAnswerJson(pc);
      break;
    case OutputFormat::kCsv:
      // One row per key-frame of A (its partner or empty B fields), then one
      // per unmatched key-frame of B (empty A fields).
      out << "label,kind,a_id,a_frame,a_time_s,a_volume_l,b_aligned_time_s,"
             "b_id,b_frame,b_time_s,b_volume_l,distance\n";
      for (const KeyframePair& p : c.pairs)
        out << p.label << ',' << ExtremumKindName(p.a.kind) << ',' << p.a.id
            << ',' << p.a.frame << ',' << Fixed(p.a.time_s, 4) << ','
            << Fixed(p.a.volume_l, 3) << ',' << Fixed(p.b_aligned_time_s, 4)
            << ',' << Or(p.b, id) << ',' << Or(p.b, frame) << ','
            << (p.b ? Fixed(p.b->time_s, 4) : "") << ','
            << (p.b ? Fixed(p.b->volume_l, 3) : "") << ','
            << (p.b ? Fixed(p.distance, 4) : "") << '\n';
      for (const CompareKeyframe& k : c.unmatched_b)
        out << ',' << ExtremumKindName(k.kind) << ",,,,,," << k.id << ','
            << k.frame << ',' << Fixed(k.time_s, 4) << ','
            << Fixed(k.volume_l, 3) << ",\n";
      break;
    case OutputFormat::kTable: {
      // The take's duration as list and summary give it (frames / fps).
      auto take = [&](const char* which, const PerformanceRecord& p,
                      double lead, double tail) {
        out << which << ": " << p.id << "  " << p.path << "\n   "
            << Count(p.frames, "frame") << " at " << FpsText(p.fps) << " fps ("
            << DurationText(p.frames, p.fps) << " s), "
            << Count(p.selected_keyframes, "key-frame");
        if (lead > 0 || tail > 0)
          out << "; still " << Fixed(lead, 2) << " s at the start, "
              << Fixed(tail, 2) << " s at the end (left out when unmatched)";
        out << '\n';
      };
      take("A", pc.a, c.a_still_lead_s, c.a_still_tail_s);
      take("B", pc.b, c.b_still_lead_s, c.b_still_tail_s);
      out << "\nalignment: mean pose distance " << Fixed(c.cost, 3)
          << "; B takes " << Fixed(c.tempo_ratio, 3)
          << " s per second of A over A's moving part ("
          << Fixed(c.moving_from_s, 2) << "-" << Fixed(c.moving_to_s, 2)
          << " s)\n";
      std::vector<std::vector<std::string>> seg_rows;
      for (const TempoSegment& s : c.segments)
        seg_rows.push_back({Fixed(s.a_from_s, 2), Fixed(s.a_to_s, 2),
                            Fixed(s.b_from_s, 2), Fixed(s.b_to_s, 2),
                            Fixed(s.tempo_ratio, 3),
                            s.tempo_ratio > 1.05   ? "slower"
                            : s.tempo_ratio < 0.95 ? "faster"
                                                   : "the same tempo"});
      PrintTable(
          out,
          {"a_from_s", "a_to_s", "b_from_s", "b_to_s", "tempo_ratio", "B is"},
          seg_rows, {true, true, true, true, true, false});
      out << "\nkey-frames: " << c.matched << " of " << c.pairs.size()
          << " of A paired with B's (" << c.unmatched_b.size()
          << " of B unpaired); matched share " << Fixed(c.matched_share, 3)
          << " (window " << Fixed(o.params.match_window_s, 2) << " s)\n";
      std::vector<std::vector<std::string>> rows;
      for (const KeyframePair& p : c.pairs)
        rows.push_back({p.b ? p.label : "-",
                        std::string(ExtremumKindName(p.a.kind)), frame(p.a),
                        time(p.a), volume(p.a), Fixed(p.b_aligned_time_s, 3),
                        Or(p.b, frame), Or(p.b, time), Or(p.b, volume),
                        p.b ? Fixed(p.distance, 3) : "no partner"});
      PrintTable(
          out,
          {"pair", "kind", "a_frame", "a_time_s", "a_volume_l", "b_aligned_s",
           "b_frame", "b_time_s", "b_volume_l", "distance"},
          rows, {false, false, true, true, true, true, true, true, true, true});
      if (!c.unmatched_b.empty()) {
        out << "\nkey-frames of B with no partner in A:\n";
        std::vector<std::vector<std::string>> ub;
        for (const CompareKeyframe& k : c.unmatched_b)
          ub.push_back({std::string(ExtremumKindName(k.kind)), frame(k),
                        time(k), volume(k)});
        PrintTable(out, {"kind", "b_frame", "b_time_s", "b_volume_l"}, ub,
                   {false, true, true, true});
      }
      break;
    }
  }
  return Status::Ok();
}

}  // namespace kinesphere
