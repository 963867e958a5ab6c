// kinesphere-query info: one take described, from its file or the catalog.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/metadata.h"
#include "kinesphere/query.h"
#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "kinesphere/units.h"
#include "query/metadata_json.h"
#include "util/file_io.h"
#include "util/text_output.h"
#include "util/text_util.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using internal::Count;
using internal::CsvField;
using internal::DurationText;
using internal::Fixed;
using internal::FpsText;
using internal::PrintJson;
using internal::PrintTable;
using nlohmann::json;

// A unit or an up axis, with where it came from and why.
struct Fact {
  std::string name, source, why;
};

// Everything info says of one take.
struct Info {
  bool from_file = true;
  std::int64_t id = 0;  // catalog only
  std::string path, format;
  int frames = 0;
  double fps = 0;
  Fact unit, up;
  std::optional<double> height_m;
  std::vector<std::string> names;
  std::vector<int> parents;
  std::optional<SkeletonMap> map;
  std::string mapping_error;
  int keyframes = 0, raw_extrema = 0, descriptors = 0;
  int frames_with_gaps = 0;
  std::optional<std::string> descriptor_note;
  std::vector<std::string> warnings, notes;
  Metadata metadata;  // catalog only: the manifests'
  double duration_s() const { return fps > 0 ? frames / fps : 0; }
};

std::string Format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// Why the unit is what it is. `height_units`: the performer's height in
// file units when known (a file), `height_m` in metres.
std::string WhyUnit(const std::string& source, const std::string& format,
                    const std::string& unit, std::optional<double> height_units,
                    std::optional<double> height_m) {
  const std::string tall =
      height_m
          ? "the performer is " +
                (height_units
                     ? Format("%.4g", *height_units) + " file units tall, " +
                           Format("%.2f", *height_m) + " m in " + unit
                     : "about " + Format("%.2f", *height_m) + " m tall in " +
                           unit)
          : std::string("the performer's height is unknown");
  if (source == "file") {
    const char* where = format == "c3d"   ? " (POINT:UNITS)"
                        : format == "trc" ? " (the Units header)"
                        : format == "amc"
                            ? " (the ASF's length 0.45: CMU units)"
                            : "";
    return std::string("stated in the file") + where + "; " + tall;
  }
  if (source == "inferred")
    return tall +
           ": the only unit (mm, cm, m, in, cmu) giving a person's "
           "height";
  if (source == "user") return "given with --unit; " + tall;
  return "the format's convention: nothing stated, and the performer's "
         "height fits no unit (see the warnings); " +
         tall;
}

std::string WhyUp(const std::string& source) {
  if (source == "file")
    return "stated in the file (POINT:Y_SCREEN), and the "
           "body is tallest along it";
  if (source == "inferred")
    return "the body is clearly taller along it than along the format's "
           "usual up axis";
  if (source == "user") return "given with --up";
  return "the format's usual up axis; the body is not clearly taller along "
         "another";
}

// The 90th percentile of the finite values, or nullopt.
std::optional<double> Percentile90(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(),
                         [](double x) { return !std::isfinite(x); }),
          v.end());
  if (v.empty()) return std::nullopt;
  const std::size_t k = (v.size() - 1) * 9 / 10;
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

void MapPoints(Info* info) {
  Result<SkeletonMap> map = MapSkeleton(info->names);
  if (map.ok())
    info->map = std::move(map).value();
  else
    info->mapping_error = map.status().message();
}

Result<Info> FromFile(const InfoOptions& o) {
  Result<Motion> m = ReadMotion(o.target, o.read);
  if (!m.ok()) return m.status();
  Info info;
  info.from_file = true;
  std::error_code ec;
  const fs::path abs = fs::absolute(o.target, ec);
  info.path = (ec ? fs::path(o.target) : abs).lexically_normal().string();
  info.format = m->format;
  info.frames = m->frame_count;
  info.fps = m->fps;
  info.names = m->point_names;
  info.parents = m->parents;
  info.warnings = m->warnings;
  info.notes = m->notes;
  const std::optional<double> h = PerformerHeight(*m);
  if (h) info.height_m = *h * MetresPer(m->unit);
  const std::string unit(UnitName(m->unit));
  info.unit = {unit, std::string(ProvenanceName(m->unit_source)), ""};
  info.unit.why =
      WhyUnit(info.unit.source, info.format, unit, h, info.height_m);
  info.up = {std::string(UpAxisName(m->up)),
             std::string(ProvenanceName(m->up_source)), ""};
  info.up.why = WhyUp(info.up.source);
  // What kinesphere-index would store, with its default options.
  TakeOptions take_options;
  if (!o.markers.empty()) {
    KINESPHERE_RETURN_IF_ERROR(LoadMarkerMap(o.markers, &take_options));
    Result<SkeletonMap> map =
        ApplyMarkerMap(*take_options.markers, info.names, nullptr);
    if (map.ok())
      info.map = std::move(map).value();
    else
      info.mapping_error = map.status().message();
  } else {
    MapPoints(&info);
  }
  const IndexedTake take = BuildTake(*m, take_options);
  for (const std::string& w : take.performance.warnings)
    if (std::find(info.warnings.begin(), info.warnings.end(), w) ==
        info.warnings.end())
      info.warnings.push_back(w);
  for (const KeyframeRecord& k : take.keyframes) {
    ++info.raw_extrema;
    if (!k.selected) continue;
    ++info.keyframes;
    if (!k.descriptor.empty()) ++info.descriptors;
  }
  info.frames_with_gaps = take.performance.frames_with_gaps;
  info.descriptor_note = take.performance.descriptor_note;
  return info;
}

// `*opened` says whether the catalog could be opened.
Result<Info> FromCatalog(const InfoOptions& o, bool* opened) {
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(o.db_path, false);
  *opened = c.ok();
  if (!c.ok())
    return c.status().WithMessage("'" + o.target +
                                  "' is no file, so it was looked up as a "
                                  "performance of the catalog: " +
                                  c.status().message());
  Catalog& cat = **c;
  Catalog::ReadScope snapshot(cat);
  KINESPHERE_RETURN_IF_ERROR(snapshot.status());
  Result<PerformanceRecord> p = cat.FindOne(o.target);
  if (!p.ok()) return p.status();
  Result<std::vector<SkeletonPoint>> skel = cat.Skeleton(p->id);
  if (!skel.ok()) return skel.status();
  Result<std::vector<KeyframeRecord>> kfs = cat.Keyframes(p->id, false);
  if (!kfs.ok()) return kfs.status();
  Result<VolumeCurve> curve = cat.Curve(p->id);
  if (!curve.ok()) return curve.status();
  Result<Metadata> meta = cat.MetadataOf(p->id);
  if (!meta.ok()) return meta.status();
  Info info;
  info.metadata = std::move(meta).value();
  info.from_file = false;
  info.id = p->id;
  info.path = p->path;
  info.format = p->format;
  info.frames = p->frames;
  info.fps = p->fps;
  for (const SkeletonPoint& s : *skel) {
    info.names.push_back(s.name);
    info.parents.push_back(s.parent);
  }
  if (std::none_of(info.parents.begin(), info.parents.end(),
                   [](int q) { return q >= 0; }))
    info.parents.clear();  // marker data
  info.warnings = p->warnings;
  info.height_m = Percentile90(curve->height_m);
  info.unit = {p->unit, p->unit_source, ""};
  info.unit.why =
      WhyUnit(p->unit_source, p->format, p->unit, std::nullopt, info.height_m);
  info.up = {p->up, p->up_source, WhyUp(p->up_source)};
  MapPoints(&info);
  for (const KeyframeRecord& k : *kfs) {
    ++info.raw_extrema;
    if (!k.selected) continue;
    ++info.keyframes;
    if (!k.descriptor.empty()) ++info.descriptors;
  }
  info.frames_with_gaps = p->frames_with_gaps;
  info.descriptor_note = p->descriptor_note;
  return info;
}

// Why there are no pose descriptors, or nullopt when some key-frame has
// one.
std::optional<std::string> NoDescriptorReason(const Info& info) {
  if (info.descriptors > 0) return std::nullopt;
  if (info.descriptor_note) return info.descriptor_note;
  if (info.keyframes == 0) return std::string("the take has no key-frames");
  return std::string("no key-frame's pose could be measured");
}

// The canonical joints point `p` takes part in ("l_knee", "pelvis+l_hip").
std::string CanonicalOf(const Info& info, int p) {
  if (!info.map) return "";
  std::string out;
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    const std::vector<int>& list = info.map->points[j];
    if (std::any_of(list.begin(), list.end(),
                    [&](int q) { return q == p || -1 - q == p; })) {
      if (!out.empty()) out += '+';
      out += CanonicalJointName(static_cast<CanonicalJoint>(j));
    }
  }
  return out;
}

std::string ParentName(const Info& info, std::size_t i) {
  if (i >= info.parents.size()) return "";
  const int q = info.parents[i];
  return q >= 0 && static_cast<std::size_t>(q) < info.names.size()
             ? info.names[q]
             : "";
}

void WriteJson(const Info& info, std::ostream& out) {
  json points = json::array();
  for (std::size_t i = 0; i < info.names.size(); ++i) {
    const std::string parent = ParentName(info, i);
    points.push_back({{"index", i},
                      {"name", info.names[i]},
                      {"parent", parent.empty() ? json(nullptr) : json(parent)},
                      {"canonical", CanonicalOf(info, static_cast<int>(i))}});
  }
  json mapping = nullptr;
  if (info.map) {
    json joints = json::object();
    for (int j = 0; j < kCanonicalJointCount; ++j) {
      const auto joint = static_cast<CanonicalJoint>(j);
      joints[std::string(CanonicalJointName(joint))] =
          info.map->DescribeJoint(joint, info.names);
    }
    mapping = {{"source", info.map->source == SkeletonMap::Source::kSkeleton
                              ? "skeleton"
                              : "markers"},
               {"joints", joints}};
  }
  const std::optional<std::string> no_descriptors = NoDescriptorReason(info);
  json j = {
      {"source", info.from_file ? "file" : "catalog"},
      {"id", info.from_file ? json(nullptr) : json(info.id)},
      {"path", info.path},
      {"metadata",
       info.from_file ? json(nullptr) : internal::MetadataJson(info.metadata)},
      {"format", info.format},
      {"frames", info.frames},
      {"fps", info.fps},
      {"duration_s", info.duration_s()},
      {"unit", info.unit.name},
      {"unit_source", info.unit.source},
      {"unit_why", info.unit.why},
      {"up", info.up.name},
      {"up_source", info.up.source},
      {"up_why", info.up.why},
      {"performer_height_m",
       info.height_m ? json(*info.height_m) : json(nullptr)},
      {"point_count", info.names.size()},
      {"points", points},
      {"mapping", mapping},
      {"mapping_error", info.map ? json(nullptr) : json(info.mapping_error)},
      {"keyframe_count", info.keyframes},
      {"raw_extrema_count", info.raw_extrema},
      {"descriptor_count", info.descriptors},
      {"descriptor_note",
       no_descriptors ? json(*no_descriptors) : json(nullptr)},
      {"frames_with_gaps", info.frames_with_gaps},
      {"warnings", info.warnings},
      {"notes", info.notes}};
  PrintJson(out, j);
}

void WriteCsv(const Info& info, std::ostream& out) {
  out << "index,name,parent,canonical\n";
  for (std::size_t i = 0; i < info.names.size(); ++i)
    out << i << ',' << CsvField(info.names[i]) << ','
        << CsvField(ParentName(info, i)) << ','
        << CanonicalOf(info, static_cast<int>(i)) << '\n';
}

void WriteTable(const Info& info, std::ostream& out) {
  if (info.from_file)
    out << "file " << info.path << '\n';
  else
    out << "performance " << info.id << ": " << info.path << '\n';
  std::vector<std::vector<std::string>> facts;
  // The manifests' columns, the usual ones first (tags as a list).
  std::vector<std::string> keys;
  for (const auto& [key, value] : info.metadata) keys.push_back(key);
  for (const std::string& key : OrderMetadataKeys(std::move(keys))) {
    std::string value = info.metadata.at(key);
    if (key == "tags") {
      value.clear();
      for (const std::string& t : SplitTags(info.metadata.at(key)))
        value += (value.empty() ? "" : ", ") + t;
    }
    facts.push_back(
        {internal::EscapeControl(key), internal::EscapeControl(value)});
  }
  facts.push_back({"format", info.format});
  facts.push_back({"frames", std::to_string(info.frames) + " at " +
                                 FpsText(info.fps) + " fps (" +
                                 DurationText(info.frames, info.fps) + " s)"});
  facts.push_back({"unit", info.unit.name + " (" + info.unit.source +
                               "): " + info.unit.why});
  facts.push_back(
      {"up", info.up.name + " (" + info.up.source + "): " + info.up.why});
  facts.push_back(
      {"height", info.height_m ? Fixed(*info.height_m, 2) + " m" : "-"});
  facts.push_back(
      {"points", Count(static_cast<long long>(info.names.size()),
                       info.parents.empty() ? "marker" : "skeleton joint")});
  if (info.frames_with_gaps > 0)
    facts.push_back(
        {"gaps", Count(info.frames_with_gaps, "frame") +
                     (info.frames_with_gaps == 1 ? " has" : " have") +
                     " missing points"});
  facts.push_back(
      {"key-frames",
       std::to_string(info.keyframes) + " selected of " +
           Count(info.raw_extrema, "raw volume extremum",
                 "raw volume extrema") +
           (info.from_file ? " (as kinesphere-index would select them)" : "")});
  const std::optional<std::string> no_descriptors = NoDescriptorReason(info);
  // The mapping's error is said once, below.
  std::string descriptors;
  if (!no_descriptors)
    descriptors = std::to_string(info.descriptors) + " of " +
                  Count(info.keyframes, "key-frame") +
                  (info.descriptors == 1 ? " has" : " have") +
                  " a pose descriptor";
  else if (!info.map && *no_descriptors == info.mapping_error)
    descriptors = "none: the points do not map onto the canonical body (below)";
  else
    descriptors = "none: " + *no_descriptors;
  facts.push_back({"descriptors", descriptors});
  for (const auto& f : facts) {
    std::string label = f[0] + ":";
    if (label.size() < 13)
      label.resize(13, ' ');
    else
      label += ' ';
    out << "  " << label << f[1] << '\n';
  }
  for (const std::string& n : info.notes) out << "  note: " << n << '\n';
  for (const std::string& w : info.warnings) out << "  warning: " << w << '\n';
  out << '\n';
  if (info.map) {
    out << "canonical body (from the "
        << (info.map->source == SkeletonMap::Source::kSkeleton
                ? "skeleton's joint names"
                : "marker labels")
        << "):\n";
    std::vector<std::vector<std::string>> rows;
    for (int j = 0; j < kCanonicalJointCount; ++j) {
      const auto joint = static_cast<CanonicalJoint>(j);
      rows.push_back({std::string(CanonicalJointName(joint)),
                      info.map->DescribeJoint(joint, info.names)});
    }
    PrintTable(out, {"joint", "from"}, rows, {false, false});
  } else {
    out << "canonical body: none, so no pose descriptors: "
        << info.mapping_error << '\n';
  }
  out << '\n';
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < info.names.size(); ++i)
    rows.push_back({std::to_string(i), info.names[i], ParentName(info, i),
                    CanonicalOf(info, static_cast<int>(i))});
  PrintTable(out, {"index", "point", "parent", "canonical"}, rows,
             {true, false, false, false});
}

// Whether `target` reads as a file's path rather than a performance id or
// name: it names a folder, or ends in a motion file's extension.
bool LooksLikeAPath(const std::string& target) {
  if (target.find('/') != std::string::npos) return true;
  const std::size_t dot = target.rfind('.');
  if (dot == std::string::npos) return false;
  const std::string ext = internal::ToLower(target.substr(dot));
  return ext == ".bvh" || ext == ".c3d" || ext == ".trc" || ext == ".amc" ||
         ext == ".asf";
}

}  // namespace

// A marker map of the take's labels: a line per label and joint it forms
// (with its weight when not 1), a blank joint for a label in none.
std::string TemplateMap(const Info& info) {
  std::string out = "label,joint,weight\n";
  std::vector<bool> used(info.names.size(), false);
  if (info.map) {
    for (int j = 0; j < kCanonicalJointCount; ++j) {
      std::vector<std::pair<int, int>> counts;  // (point, multiplicity)
      for (int e : info.map->points[j]) {
        const int p = e >= 0 ? e : -1 - e;
        auto it = std::find_if(counts.begin(), counts.end(),
                               [&](const auto& c) { return c.first == p; });
        if (it == counts.end())
          counts.emplace_back(p, e >= 0 ? 1 : -1);
        else
          it->second += e >= 0 ? 1 : -1;
      }
      for (const auto& [p, k] : counts) {
        if (k == 0 || p >= static_cast<int>(info.names.size())) continue;
        used[p] = true;
        out += internal::CsvField(info.names[p]) + "," +
               std::string(CanonicalJointName(static_cast<CanonicalJoint>(j))) +
               (k != 1 ? "," + std::to_string(k) : "") + "\n";
      }
    }
  }
  for (std::size_t p = 0; p < info.names.size(); ++p)
    if (!used[p]) out += internal::CsvField(info.names[p]) + ",\n";
  return out;
}

Status RunInfo(const InfoOptions& o, std::ostream& out) {
  // A file is read without the catalog; anything else names a performance.
  std::error_code ec;
  if (!o.target.empty() && fs::is_directory(o.target, ec))
    return Status::InvalidArgument(
        o.target +
        ": is a folder; info describes one motion file or one performance "
        "of the catalog");
  const bool is_file = !o.target.empty() && fs::exists(o.target, ec) &&
                       !fs::is_directory(o.target, ec);
  bool opened = false;
  Result<Info> info = is_file ? FromFile(o) : FromCatalog(o, &opened);
  // A path to a file that is not there (or a dangling link), which no
  // performance of the catalog matches either: say what pose --file says.
  if (!info.ok() && !is_file && LooksLikeAPath(o.target) &&
      (!opened || info.status().code() == Status::Code::kNotFound)) {
    const Status file = internal::CheckRegularFile(o.target);
    if (!file.ok())
      return Status::NotFound(file.message() +
                              (opened ? ", and no performance of the catalog " +
                                            o.db_path + " matches it"
                                      : std::string()));
  }
  if (!info.ok()) return info.status();
  if (!o.write_markers.empty()) {
    if (!is_file)
      return Status::InvalidArgument(
          "--write-markers needs a motion FILE (not a performance)");
    KINESPHERE_RETURN_IF_ERROR(internal::WriteFileBytes(
        o.write_markers, TemplateMap(*info), "the marker map"));
  }
  switch (o.format) {
    case OutputFormat::kJson:
      WriteJson(*info, out);
      break;
    case OutputFormat::kCsv:
      WriteCsv(*info, out);
      break;
    case OutputFormat::kTable:
      WriteTable(*info, out);
      break;
  }
  return Status::Ok();
}

}  // namespace kinesphere
