// kinesphere-query curve: a take's volume curve, frame by frame (query.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/keyframes.h"
#include "kinesphere/query.h"
#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

using internal::CsvField;
using internal::Fixed;
using internal::PrintTable;

// `v` with at most `decimals` decimals, trailing zeros dropped; `none` for
// NaN or infinity.
std::string Trimmed(double v, int decimals, const char* none) {
  if (!std::isfinite(v)) return none;
  std::string s = Fixed(v, decimals);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  return s == "-0" ? "0" : s;
}

// The extremum at each frame (nullptr for none).
std::vector<const KeyframeRecord*> ExtremumAt(const CurveExport& c) {
  std::vector<const KeyframeRecord*> at(c.curve.volume_l.size(), nullptr);
  for (const KeyframeRecord& k : c.extrema)
    if (k.frame >= 0 && k.frame < static_cast<int>(at.size())) at[k.frame] = &k;
  return at;
}

std::size_t FrameCount(const CurveExport& c) { return c.curve.volume_l.size(); }

double TimeOf(const CurveExport& c, std::size_t f) {
  return c.fps > 0 ? static_cast<double>(f) / c.fps : 0;
}

// One column of the JSON curve: `"name": [v, v, ..]` on one line.
template <typename F>
void Column(std::string& out, const char* name, std::size_t n, F value,
            bool last) {
  out += "    \"";
  out += name;
  out += "\": [";
  for (std::size_t f = 0; f < n; ++f) {
    if (f > 0) out += ", ";
    out += value(f);
  }
  out += last ? "]\n" : "],\n";
}

void WriteCsv(const CurveExport& c, std::ostream& out) {
  const auto at = ExtremumAt(c);
  out << "frame,time_s,volume_l,area_m2,height_m,extremum,keyframe,"
         "keyframe_id\n";
  for (std::size_t f = 0; f < FrameCount(c); ++f) {
    const KeyframeRecord* k = at[f];
    out << f << ',' << Trimmed(TimeOf(c, f), 4, "") << ','
        << Trimmed(c.curve.volume_l[f], 3, "") << ','
        << Trimmed(c.curve.area_m2[f], 4, "") << ','
        << Trimmed(c.curve.height_m[f], 4, "") << ','
        << (k ? ExtremumKindName(k->kind) : "") << ','
        << (k && k->selected ? 1 : 0) << ',';
    if (k && k->id != 0) out << k->id;
    out << '\n';
  }
}

void WriteTable(const CurveExport& c, std::ostream& out) {
  const auto at = ExtremumAt(c);
  out << (c.from_file ? "file " : "performance " + std::to_string(c.id) + ": ")
      << c.path << '\n'
      << "  " << internal::Count(static_cast<long long>(FrameCount(c)), "frame")
      << " at " << internal::FpsText(c.fps) << " fps; V = S_c x H_b\n\n";
  std::vector<std::vector<std::string>> rows;
  rows.reserve(FrameCount(c));
  for (std::size_t f = 0; f < FrameCount(c); ++f) {
    const KeyframeRecord* k = at[f];
    rows.push_back({std::to_string(f), Fixed(TimeOf(c, f), 4),
                    Fixed(c.curve.volume_l[f], 3), Fixed(c.curve.area_m2[f], 4),
                    Fixed(c.curve.height_m[f], 4),
                    k ? std::string(ExtremumKindName(k->kind)) : "",
                    k && k->selected ? "key-frame" : ""});
  }
  PrintTable(out,
             {"frame", "time_s", "volume_l", "area_m2", "height_m", "extremum",
              "selected"},
             rows, {true, true, true, true, true, false, false});
}

Result<CurveExport> FromFile(const CurveOptions& o) {
  std::error_code ec;
  if (!std::filesystem::exists(o.file, ec))
    return Status::NotFound(o.file +
                            ": no such file (gone, or a typo), so there is "
                            "no curve to compute");
  Result<Motion> m = ReadMotion(o.file, o.read);
  if (!m.ok()) return m.status();
  IndexedTake take = BuildTake(*m, TakeOptions());
  CurveExport c;
  c.from_file = true;
  const std::filesystem::path abs = std::filesystem::absolute(o.file, ec);
  c.path = (ec ? std::filesystem::path(o.file) : abs).lexically_normal();
  c.fps = m->fps;
  c.curve = std::move(take.curve);
  c.extrema = std::move(take.keyframes);
  for (KeyframeRecord& k : c.extrema) k.id = 0;
  return c;
}

}  // namespace

Result<CurveExport> LoadCurveExport(Catalog& cat, const PerformanceRecord& p) {
  if (p.unreadable())
    return Status::NotFound(
        "performance " + std::to_string(p.id) + " (" + p.path +
        ") has no curve: its file no longer reads (since " +
        p.unreadable_since + ": " + p.unreadable_reason +
        "), so its curve and key-frames were dropped; restore or fix the "
        "file and re-run kinesphere-index");
  CurveExport c;
  c.id = p.id;
  c.path = p.path;
  c.fps = p.fps;
  Result<VolumeCurve> curve = cat.Curve(p.id);
  if (!curve.ok()) return curve.status();
  c.curve = std::move(curve).value();
  Result<std::vector<KeyframeRecord>> kfs = cat.Keyframes(p.id, false);
  if (!kfs.ok()) return kfs.status();
  c.extrema = std::move(kfs).value();
  for (KeyframeRecord& k : c.extrema) {
    k.points.clear();
    k.descriptor.clear();
  }
  return c;
}

std::string CurveJson(const CurveExport& c) {
  const std::size_t n = FrameCount(c);
  const auto at = ExtremumAt(c);
  std::string out;
  out.reserve(64 * n + 512);
  // The header as PrintJson writes it (a two-space indent).
  nlohmann::json perf = {
      {"id", c.from_file ? nlohmann::json(nullptr) : nlohmann::json(c.id)},
      {"path", c.path},
      {"frames", n},
      {"fps", c.fps},
      {"duration_s", c.fps > 0 ? n / c.fps : 0.0}};
  std::string head =
      perf.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string indented;
  for (char ch : head) {
    indented += ch;
    if (ch == '\n') indented += "  ";
  }
  out += "{\n  \"curve\": {\n";
  Column(
      out, "frame", n, [](std::size_t f) { return std::to_string(f); }, false);
  Column(
      out, "time_s", n,
      [&](std::size_t f) { return Trimmed(TimeOf(c, f), 4, "null"); }, false);
  Column(
      out, "volume_l", n,
      [&](std::size_t f) { return Trimmed(c.curve.volume_l[f], 3, "null"); },
      false);
  Column(
      out, "area_m2", n,
      [&](std::size_t f) { return Trimmed(c.curve.area_m2[f], 4, "null"); },
      false);
  Column(
      out, "height_m", n,
      [&](std::size_t f) { return Trimmed(c.curve.height_m[f], 4, "null"); },
      false);
  Column(
      out, "extremum", n,
      [&](std::size_t f) -> std::string {
        if (!at[f]) return "null";
        return "\"" + std::string(ExtremumKindName(at[f]->kind)) + "\"";
      },
      false);
  Column(
      out, "keyframe", n,
      [&](std::size_t f) {
        return at[f] && at[f]->selected ? "true" : "false";
      },
      false);
  Column(
      out, "keyframe_id", n,
      [&](std::size_t f) {
        return at[f] && at[f]->id != 0 ? std::to_string(at[f]->id)
                                       : std::string("null");
      },
      true);
  out += "  },\n  \"performance\": " + indented + ",\n  \"source\": \"" +
         (c.from_file ? "file" : "catalog") + "\"\n}\n";
  return out;
}

namespace {
// The catalog's export of PERF, in one read snapshot.
Result<CurveExport> FromCatalog(const CurveOptions& o) {
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(o.db_path, false);
  if (!cat.ok()) return cat.status();
  Catalog::ReadScope snapshot(**cat);
  KINESPHERE_RETURN_IF_ERROR(snapshot.status());
  Result<PerformanceRecord> p = (*cat)->FindOne(o.performance);
  if (!p.ok()) return p.status();
  return LoadCurveExport(**cat, *p);
}
}  // namespace

Status RunCurve(const CurveOptions& o, std::ostream& out) {
  Result<CurveExport> c = o.file.empty() ? FromCatalog(o) : FromFile(o);
  if (!c.ok()) return c.status();
  switch (o.format) {
    case OutputFormat::kJson:
      out << CurveJson(*c);
      break;
    case OutputFormat::kCsv:
      WriteCsv(*c, out);
      break;
    case OutputFormat::kTable:
      WriteTable(*c, out);
      break;
  }
  return Status::Ok();
}

}  // namespace kinesphere
