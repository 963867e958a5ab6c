// Presentation of a comparison of two performances: table, JSON, CSV and
// the picture (RunCompare, CompareAnswerJson in query.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "kinesphere/catalog.h"
#include "kinesphere/compare.h"
#include "kinesphere/compare_svg.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/query.h"
#include "query/figures.h"
#include "query/metadata_json.h"
#include "util/file_io.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

using internal::Count;
using internal::DurationText;
using internal::Fixed;
using internal::FpsText;
using internal::JsonNumber;
using internal::PrintJson;
using internal::PrintTable;
using nlohmann::json;

json PerformanceJson(const PerformanceRecord& p) {
  return {{"id", p.id},
          {"path", p.path},
          {"frames", p.frames},
          {"fps", p.fps},
          {"duration_s", p.duration_s()},
          {"keyframe_count", p.selected_keyframes},
          {"metadata", internal::MetadataJson(p.metadata)}};
}

json KeyframeJson(const CompareKeyframe& k) {
  return {{"id", k.id},
          {"frame", k.frame},
          {"time_s", k.time_s},
          {"kind", std::string(ExtremumKindName(k.kind))},
          {"volume_l", JsonNumber(k.volume_l)}};
}

// A stored key-frame with its body, for a picture that mixes the bodies of
// two takes (its own bones in `edges`): FigureOf's points, and for marker
// data that maps the canonical joints after them, joined by the canonical
// bones (those of the joints the frame forms: with none, the markers are
// drawn as dots).
SummaryKeyframe PairFigure(const KeyframeRecord& k,
                           const internal::FigureBody& body) {
  SummaryKeyframe s;
  s.frame = k.frame;
  s.time_s = k.time_s;
  s.kind = k.kind;
  s.volume_l = k.volume_l;
  internal::Figure figure = internal::FigureOf(body, k.points);
  s.points = std::move(figure.points);
  s.edges = body.bones;
  const auto formed = [&](CanonicalJoint j) {
    const auto& q = figure.joints[static_cast<int>(j)];
    return std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
  };
  const auto& bones = CanonicalBones();
  if (!figure.joints.empty() &&
      std::any_of(bones.begin(), bones.end(), [&](const auto& bone) {
        return formed(bone.first) && formed(bone.second);
      })) {
    const int base = static_cast<int>(s.points.size());
    s.points.insert(s.points.end(), figure.joints.begin(), figure.joints.end());
    for (const auto& [a, b] : bones)
      s.edges.emplace_back(base + static_cast<int>(a),
                           base + static_cast<int>(b));
  }
  return s;
}

const KeyframeRecord* FindRecord(const std::vector<KeyframeRecord>& kfs,
                                 std::int64_t id) {
  for (const KeyframeRecord& k : kfs)
    if (k.id == id) return &k;
  return nullptr;
}

// "same movement (cost 0.41 < 0.55)", "cannot tell (cost 0.62: between
// 0.55 and 0.80)", "different movements (cost 0.93 > 0.80)".
std::string VerdictText(const CompareVerdict& v) {
  std::string why;
  switch (v.kind) {
    case VerdictKind::kSame:
      why = " < " + Fixed(v.same_below, 2);
      break;
    case VerdictKind::kDifferent:
      why = " > " + Fixed(v.different_above, 2);
      break;
    case VerdictKind::kCannotTell:
      why = ": between " + Fixed(v.same_below, 2) + " and " +
            Fixed(v.different_above, 2);
      break;
  }
  return std::string(VerdictName(v.kind)) + " (cost " + Fixed(v.score, 3) +
         why + ")";
}

ComparePicture ComparePictureOf(const PerformanceComparison& pc) {
  const Comparison& c = pc.comparison;
  ComparePicture pic;
  auto take = [](const PerformanceRecord& p, const VolumeCurve& curve,
                 const std::vector<KeyframeRecord>& kfs, const char* which) {
    ComparePictureTake t;
    t.title = std::string(which) + ": " + std::to_string(p.id) + "  " + p.path;
    t.names = NamingText(p.metadata);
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
  pic.by = CompareByName(c.by);
  if (c.synced) pic.sync_offset_s = c.sync_offset_s;
  pic.verdict = VerdictText(c.verdict);
  const internal::FigureBody body_a =
      internal::FigureBodyOf(pc.skeleton_a, pc.a.up);
  const internal::FigureBody body_b =
      internal::FigureBodyOf(pc.skeleton_b, pc.b.up);
  for (const KeyframePair& pr : c.pairs) {
    if (!pr.b) continue;
    const KeyframeRecord* ka = FindRecord(pc.keyframes_a, pr.a.id);
    const KeyframeRecord* kb = FindRecord(pc.keyframes_b, pr.b->id);
    if (!ka || !kb) continue;
    ComparePair cp;
    cp.label = pr.label;
    cp.a = PairFigure(*ka, body_a);
    cp.b = PairFigure(*kb, body_b);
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
    pairs.push_back(
        {{"label", p.b ? json(p.label) : json(nullptr)},
         {"a", KeyframeJson(p.a)},
         {"b", p.b ? KeyframeJson(*p.b) : json(nullptr)},
         {"b_aligned_time_s", p.b_aligned_time_s},
         {"distance", JsonNumber(p.distance)},
         {"volume_a_l", JsonNumber(p.a.volume_l)},
         {"volume_b_l", p.b ? JsonNumber(p.b->volume_l) : json(nullptr)}});
  json unmatched = json::array();
  for (const CompareKeyframe& k : c.unmatched_b)
    unmatched.push_back(KeyframeJson(k));
  // The alignment path: B's time and the pose distance for each of A's
  // samples at rate_hz (distance null where the path leaves A's sample out).
  const auto rounded = [](double v) {
    return std::isfinite(v) ? json(std::round(v * 1e4) / 1e4) : json(nullptr);
  };
  json path = json::array();
  for (std::size_t k = 0; k < c.warp.size(); ++k)
    path.push_back({{"a_time_s", rounded(k / c.rate_hz)},
                    {"b_time_s", rounded(c.warp[k])},
                    {"distance",
                     rounded(k < c.warp_distance.size()
                                 ? c.warp_distance[k]
                                 : std::numeric_limits<double>::quiet_NaN())}});
  json alignment = {
      {"by", CompareByName(c.by)},
      {"by_reason", c.by_reason.empty() ? json(nullptr) : json(c.by_reason)},
      {"sync", c.synced},
      {"cost", c.cost},
      {"dtw_cost", c.dtw_cost},
      {"tempo_ratio", c.tempo_ratio},
      {"rate_hz", c.rate_hz},
      {"path", path},
      {"segments", segments}};
  if (c.synced) {
    alignment["sync_offset_s"] = c.sync_offset_s;
    alignment["sync_offset"] = c.sync_offset_found ? "found" : "given";
  }
  json doc = {{"a", PerformanceJson(pc.a)},
              {"b", PerformanceJson(pc.b)},
              {"alignment", alignment},
              {"verdict",
               {{"kind", VerdictName(c.verdict.kind)},
                {"score", c.verdict.score},
                {"same_below", c.verdict.same_below},
                {"different_above", c.verdict.different_above}}},
              {"pairs", pairs},
              {"unmatched_b", unmatched}};
  std::ostringstream out;
  PrintJson(out, doc);
  return out.str();
}

namespace {

std::string FrameText(const CompareKeyframe& k) {
  return std::to_string(k.frame);
}
std::string IdText(const CompareKeyframe& k) { return std::to_string(k.id); }
std::string TimeText(const CompareKeyframe& k) { return Fixed(k.time_s, 3); }
std::string VolumeText(const CompareKeyframe& k) {
  return Fixed(k.volume_l, 1);
}

// One row per key-frame of A (its partner or empty B fields), then one per
// unmatched key-frame of B (empty A fields).
void WriteCompareCsv(const Comparison& c, std::ostream& out) {
  out << "label,kind,a_id,a_frame,a_time_s,a_volume_l,b_aligned_time_s,"
         "b_id,b_frame,b_time_s,b_volume_l,distance\n";
  for (const KeyframePair& p : c.pairs)
    out << p.label << ',' << ExtremumKindName(p.a.kind) << ',' << p.a.id << ','
        << p.a.frame << ',' << Fixed(p.a.time_s, 4) << ','
        << Fixed(p.a.volume_l, 3) << ',' << Fixed(p.b_aligned_time_s, 4) << ','
        << Or(p.b, IdText) << ',' << Or(p.b, FrameText) << ','
        << (p.b ? Fixed(p.b->time_s, 4) : "") << ','
        << (p.b ? Fixed(p.b->volume_l, 3) : "") << ','
        << (p.b ? Fixed(p.distance, 4) : "") << '\n';
  for (const CompareKeyframe& k : c.unmatched_b)
    out << ',' << ExtremumKindName(k.kind) << ",,,,,," << k.id << ',' << k.frame
        << ',' << Fixed(k.time_s, 4) << ',' << Fixed(k.volume_l, 3) << ",\n";
}

// The takes, the alignment and its tempo segments, then the pairs and B's
// unpaired key-frames; `window_s` is the pairing window (--window).
void WriteCompareTable(const PerformanceComparison& pc, double window_s,
                       std::ostream& out) {
  const Comparison& c = pc.comparison;
  // The take's duration as list and summary give it (frames / fps).
  auto take = [&](const char* which, const PerformanceRecord& p, double lead,
                  double tail) {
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
  out << "\ncompared by " << CompareByName(c.by);
  if (!c.by_reason.empty()) out << ": " << c.by_reason;
  out << "\nverdict: " << VerdictText(c.verdict) << '\n';
  const char* measure = c.by == CompareBy::kVolume ? "volume-feature" : "pose";
  if (c.synced)
    out << "alignment in sync (no warp): B's time is A's "
        << (c.sync_offset_s >= 0 ? "+" : "") << Fixed(c.sync_offset_s, 3)
        << " s (" << (c.sync_offset_found ? "found" : "given") << "); mean "
        << measure << " distance " << Fixed(c.cost, 3) << '\n';
  else
    out << "alignment: mean " << measure << " distance " << Fixed(c.cost, 3)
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
      out, {"a_from_s", "a_to_s", "b_from_s", "b_to_s", "tempo_ratio", "B is"},
      seg_rows, {true, true, true, true, true, false});
  out << "\nkey-frames: " << c.matched << " of " << c.pairs.size()
      << " of A paired with B's (" << c.unmatched_b.size()
      << " of B unpaired); matched share " << Fixed(c.matched_share, 3)
      << " (window " << Fixed(window_s, 2) << " s)\n";
  std::vector<std::vector<std::string>> rows;
  for (const KeyframePair& p : c.pairs)
    rows.push_back(
        {p.b ? p.label : "-", std::string(ExtremumKindName(p.a.kind)),
         FrameText(p.a), TimeText(p.a), VolumeText(p.a),
         Fixed(p.b_aligned_time_s, 3), Or(p.b, FrameText), Or(p.b, TimeText),
         Or(p.b, VolumeText), p.b ? Fixed(p.distance, 3) : "no partner"});
  PrintTable(out,
             {"pair", "kind", "a_frame", "a_time_s", "a_volume_l",
              "b_aligned_s", "b_frame", "b_time_s", "b_volume_l", "distance"},
             rows,
             {false, false, true, true, true, true, true, true, true, true});
  if (!c.unmatched_b.empty()) {
    out << "\nkey-frames of B with no partner in A:\n";
    std::vector<std::vector<std::string>> ub;
    for (const CompareKeyframe& k : c.unmatched_b)
      ub.push_back({std::string(ExtremumKindName(k.kind)), FrameText(k),
                    TimeText(k), VolumeText(k)});
    PrintTable(out, {"kind", "b_frame", "b_time_s", "b_volume_l"}, ub,
               {false, true, true, true});
  }
}

}  // namespace

Status RunCompare(const CompareQueryOptions& o, OutputFormat format,
                  std::ostream& out) {
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(o.db_path, false);
  if (!cat.ok()) return cat.status();
  Result<PerformanceComparison> r =
      ComparePerformances(**cat, o.a, o.b, o.params);
  if (!r.ok()) return r.status();
  const PerformanceComparison& pc = *r;
  if (!o.svg_path.empty()) {
    const std::string svg = CompareSvg(pc);
    // "-": the picture is the answer, on `out`.
    if (o.svg_path == "-") {
      out << svg;
      return Status::Ok();
    }
    KINESPHERE_RETURN_IF_ERROR(
        internal::WriteFileBytes(o.svg_path, svg, "SVG"));
  }
  switch (format) {
    case OutputFormat::kJson:
      out << CompareAnswerJson(pc);
      break;
    case OutputFormat::kCsv:
      WriteCompareCsv(pc.comparison, out);
      break;
    case OutputFormat::kTable:
      WriteCompareTable(pc, o.params.match_window_s, out);
      break;
  }
  return Status::Ok();
}

}  // namespace kinesphere
