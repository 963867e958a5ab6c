#include "kinesphere/pose_search.h"

#include <xxhash.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unordered_map>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/pose_index.h"
#include "kinesphere/read.h"
#include "util/file_io.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

using internal::CsvField;
using internal::Fixed;
using internal::PrintJson;
using internal::PrintTable;
using nlohmann::json;

struct QueryPose {
  std::vector<float> descriptor;
  std::string what;
  std::optional<std::int64_t> performance;
};

Result<QueryPose> FromKeyframe(Catalog& cat, std::int64_t id) {
  Result<KeyframeRecord> k = cat.Keyframe(id);
  if (!k.ok()) return k.status();
  Result<PerformanceRecord> p = cat.Get(k->performance_id);
  if (!p.ok()) return p.status();
  if (k->descriptor.empty())
    return Status::InvalidArgument(
        "key-frame " + std::to_string(id) + " (" + p->path +
        ") has no pose descriptor: " +
        p->descriptor_note.value_or("its pose could not be measured"));
  QueryPose q;
  q.descriptor = k->descriptor;
  q.what = "key-frame " + std::to_string(id) + " of " + p->path + " (frame " +
           std::to_string(k->frame) + ")";
  q.performance = p->id;
  return q;
}

Result<QueryPose> FromFile(Catalog& cat, const PoseQueryOptions& o) {
  ReadOptions ro;
  ro.unit = o.unit;
  ro.up = o.up;
  Result<Motion> m = ReadMotion(o.file, ro);
  if (!m.ok()) return m.status();
  if (m->frame_count == 0)
    return Status::InvalidArgument(o.file + ": the take has no frames");
  int frame = 0;
  if (o.frame) {
    frame = *o.frame;
  } else if (o.time_s) {
    if (!std::isfinite(*o.time_s) || *o.time_s < 0)
      return Status::InvalidArgument(
          "--time must be a non-negative number of "
          "seconds");
    frame = static_cast<int>(std::lround(*o.time_s * m->fps));
    if (frame >= m->frame_count &&
        *o.time_s <= (m->frame_count - 1) / m->fps + 0.5 / m->fps)
      frame = m->frame_count - 1;
  } else {
    return Status::InvalidArgument("--file needs --frame N or --time S");
  }
  if (frame < 0 || frame >= m->frame_count) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  ": frame %d is out of range: the take has frames 0 to %d "
                  "(%.3f s at %.4g fps)",
                  frame, m->frame_count - 1, m->frame_count / m->fps, m->fps);
    return Status::InvalidArgument(o.file + buf);
  }
  Result<SkeletonMap> map = MapSkeleton(m->point_names);
  if (!map.ok()) return map.status().WithContext(o.file);
  Result<double> size = TakeBodySize(*m, *map);
  if (!size.ok()) return size.status().WithContext(o.file);
  Result<std::vector<float>> d = FrameDescriptor(*m, *map, frame, *size);
  if (!d.ok()) return d.status().WithContext(o.file);
  QueryPose q;
  q.descriptor = std::move(d).value();
  char t[64];
  std::snprintf(t, sizeof t, " frame %d (%.3f s)", frame, frame / m->fps);
  q.what = o.file + t;
  // The query's own performance, when the file is in the archive.
  if (Result<std::vector<PerformanceRecord>> f = cat.Find(o.file);
      f.ok() && f->size() == 1 &&
      std::filesystem::path(f->front().path).filename() ==
          std::filesystem::path(o.file).filename())
    q.performance = f->front().id;
  return q;
}

Result<QueryPose> FromJson(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  json j = json::parse(ss.str(), nullptr, false);
  if (j.is_discarded())
    return Status::InvalidArgument(path + ": not valid JSON");
  if (!j.is_object() || !j.contains("joints") || !j["joints"].is_object())
    return Status::InvalidArgument(
        path +
        ": expected {\"unit\": \"cm\", \"up\": \"y\", \"joints\": "
        "{\"Hips\": [x, y, z], ...}}");
  Motion m;
  m.format = "json";
  m.fps = 1;
  m.frame_count = 1;
  std::string unit = j.value("unit", "");
  if (unit.empty())
    return Status::InvalidArgument(path +
                                   ": \"unit\" is missing (mm, cm, m, "
                                   "in or cmu)");
  std::optional<Unit> u = ParseUnit(unit);
  if (!u)
    return Status::InvalidArgument(path + ": unknown unit '" + unit +
                                   "' (expected mm, cm, m, in or cmu)");
  m.unit = *u;
  std::string up = j.value("up", "y");
  std::optional<UpAxis> a = ParseUpAxis(up);
  if (!a)
    return Status::InvalidArgument(path + ": unknown up axis '" + up +
                                   "' (y, z or x)");
  m.up = *a;
  for (const auto& [name, v] : j["joints"].items()) {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() ||
        !v[1].is_number() || !v[2].is_number())
      return Status::InvalidArgument(path + ": joint '" + name +
                                     "' must be [x, y, z] numbers");
    m.point_names.push_back(name);
    for (int i = 0; i < 3; ++i) m.positions.push_back(v[i].get<double>());
  }
  Result<SkeletonMap> map = MapSkeleton(m.point_names);
  if (!map.ok()) return map.status().WithContext(path);
  Result<std::vector<float>> d = FrameDescriptor(m, *map, 0, 0);
  if (!d.ok()) return d.status().WithContext(path);
  QueryPose q;
  q.descriptor = std::move(d).value();
  q.what = "the pose in " + path;
  return q;
}

// The tag naming one state of one catalog's selected (or all) key-frames;
// 0 when the catalog has no identity (an old one on a read-only file).
Result<std::uint64_t> IndexTag(Catalog& cat, bool selected_only) {
  Result<std::string> id = cat.Id();
  if (!id.ok()) return id.status();
  if (id->empty()) return std::uint64_t{0};
  Result<std::int64_t> gen = cat.Generation();
  if (!gen.ok()) return gen.status();
  const std::string name =
      *id + "/" + std::to_string(*gen) + (selected_only ? "/selected" : "/all");
  const std::uint64_t tag = XXH3_64bits(name.data(), name.size());
  return tag == 0 ? std::uint64_t{1} : tag;
}

// An index of `options`' kind over `set` (taken over); an empty index when
// the set is empty.
Result<PoseIndex> BuildIndex(Catalog::DescriptorSet set,
                             const PoseIndexOptions& options = {}) {
  if (set.keyframe_ids.empty()) return PoseIndex();
  return PoseIndex::Build(std::move(set.values), std::move(set.keyframe_ids),
                          set.dim, options);
}

// The persisted index when it was saved for this state of the catalog (it
// holds its own copy of the descriptors, so nothing is read from SQLite);
// else one built from the catalog's descriptors and saved for next time.
// Without a tag the file is checked against the catalog's descriptors.
Result<PoseIndex> OpenIndex(const std::string& path, Catalog& cat,
                            bool selected_only, std::uint64_t tag,
                            bool* rebuilt) {
  *rebuilt = false;
  if (tag != 0) {
    Result<PoseIndex> loaded = PoseIndex::LoadStandalone(path, tag);
    if (loaded.ok()) return loaded;
  }
  Result<Catalog::DescriptorSet> set = cat.Descriptors(selected_only);
  if (!set.ok()) return set.status();
  if (set->keyframe_ids.empty()) return PoseIndex();
  if (tag == 0) {
    Result<PoseIndex> loaded =
        PoseIndex::Load(path, set->values, set->keyframe_ids, set->dim);
    if (loaded.ok()) return loaded;
  }
  Result<PoseIndex> built = BuildIndex(std::move(*set));
  if (!built.ok()) return built.status();
  *rebuilt = true;
  // A read-only folder only costs the rebuild next time.
  (void)built->Save(path, tag);
  return built;
}

// Ends the catalog's read transaction however FindPose returns.
class ReadScope {
 public:
  explicit ReadScope(Catalog& c) : c_(c) {}
  ~ReadScope() {
    if (open_) (void)c_.EndRead();
  }
  Status Begin() {
    Status st = c_.BeginRead();
    open_ = st.ok();
    return st;
  }

 private:
  Catalog& c_;
  bool open_ = false;
};

}  // namespace

Result<PoseAnswer> FindPose(const PoseQueryOptions& o) {
  const int sources =
      (!o.file.empty()) + o.keyframe.has_value() + (!o.pose_json.empty());
  if (sources != 1)
    return Status::InvalidArgument(
        "give exactly one pose: --file F with --frame N or --time S, "
        "--keyframe ID, or --pose-json FILE");
  if (o.file.empty() && (o.frame || o.time_s))
    return Status::InvalidArgument("--frame and --time go with --file");
  if (o.frame && o.time_s)
    return Status::InvalidArgument("give --frame or --time, not both");
  if (o.n <= 0) return Status::InvalidArgument("-n must be at least 1");
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(o.db_path, false);
  if (!c.ok()) return c.status();
  Catalog& cat = **c;
  // One snapshot of the catalog for the query pose, the index, the
  // key-frames and the performances, even while an indexer writes.
  ReadScope snapshot(cat);
  KINESPHERE_RETURN_IF_ERROR(snapshot.Begin());

  Result<QueryPose> q = o.keyframe        ? FromKeyframe(cat, *o.keyframe)
                        : !o.file.empty() ? FromFile(cat, o)
                                          : FromJson(o.pose_json);
  if (!q.ok()) return q.status();
  PoseAnswer answer;
  answer.query = q->what;
  answer.query_performance = q->performance;
  const std::string index_path =
      o.db_path + (o.all_extrema ? ".poses-all.idx" : ".poses-selected.idx");
  PoseIndex index;
  if (o.exact) {
    Result<Catalog::DescriptorSet> set = cat.Descriptors(!o.all_extrema);
    if (!set.ok()) return set.status();
    PoseIndexOptions linear;
    linear.kind = PoseIndexOptions::Kind::kExact;
    Result<PoseIndex> idx = BuildIndex(std::move(*set), linear);
    if (!idx.ok()) return idx.status();
    index = std::move(idx).value();
  } else {
    Result<std::uint64_t> tag = IndexTag(cat, !o.all_extrema);
    if (!tag.ok()) return tag.status();
    Result<PoseIndex> idx =
        OpenIndex(index_path, cat, !o.all_extrema, *tag, &answer.index_rebuilt);
    if (!idx.ok()) return idx.status();
    index = std::move(idx).value();
    if (answer.index_rebuilt && o.notes)
      *o.notes << "pose index rebuilt: " << index.size() << " key-frames -> "
               << index_path << '\n';
  }
  if (index.size() == 0)
    return Status::NotFound(
        o.db_path + ": the catalog has no key-frames with pose descriptors " +
        "yet (index some takes whose skeletons map onto the body; "
        "kinesphere-query summary says why a take has none)");
  if (static_cast<int>(q->descriptor.size()) != index.dim())
    return Status::InvalidArgument(
        "the query descriptor has " + std::to_string(q->descriptor.size()) +
        " values, the catalog's " + std::to_string(index.dim()));
  // Performance of each key-frame met, looked up once.
  std::unordered_map<std::int64_t, std::int64_t> perf_of;
  auto performances_of = [&](const std::vector<PoseNeighbor>& nn) -> Status {
    std::vector<std::int64_t> unknown;
    for (const PoseNeighbor& nb : nn)
      if (!perf_of.count(nb.id)) unknown.push_back(nb.id);
    if (unknown.empty()) return Status::Ok();
    Result<std::vector<std::int64_t>> perfs = cat.PerformancesOf(unknown);
    if (!perfs.ok())
      return Status::Database(
          index_path + ": the pose index names a key-frame the catalog does " +
          "not have (" + perfs.status().message() + "); delete the file");
    for (std::size_t i = 0; i < unknown.size(); ++i)
      perf_of[unknown[i]] = (*perfs)[i];
    return Status::Ok();
  };
  std::vector<std::vector<float>> queries = {q->descriptor};
  if (o.mirror) queries.push_back(MirrorDescriptor(q->descriptor));

  // Widen the search until n distinct performances are found (or all
  // key-frames were seen).
  const std::size_t total = index.size();
  std::size_t k = std::min<std::size_t>(total, std::max(100, 20 * o.n));
  struct Best {
    std::int64_t keyframe = 0;
    double distance = 0;
    bool mirrored = false;
  };
  std::map<std::int64_t, Best> best;  // per performance
  for (;;) {
    best.clear();
    for (std::size_t qi = 0; qi < queries.size(); ++qi) {
      Result<std::vector<PoseNeighbor>> nn =
          o.exact ? index.SearchExact(queries[qi], static_cast<int>(k))
                  : index.Search(queries[qi], static_cast<int>(k),
                                 std::max<int>(256, 4 * static_cast<int>(k)));
      if (!nn.ok()) return nn.status();
      KINESPHERE_RETURN_IF_ERROR(performances_of(*nn));
      for (const PoseNeighbor& nb : *nn) {
        const std::int64_t perf = perf_of[nb.id];
        if (o.exclude_self && q->performance && perf == *q->performance)
          continue;
        auto it = best.find(perf);
        if (it == best.end() || nb.distance < it->second.distance)
          best[perf] = {nb.id, nb.distance, qi == 1};
      }
    }
    if (static_cast<int>(best.size()) >= o.n || k >= total) break;
    k = std::min(total, k * 4);
  }
  std::vector<std::pair<std::int64_t, Best>> ranked(best.begin(), best.end());
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.second.distance < b.second.distance ||
           (a.second.distance == b.second.distance && a.first < b.first);
  });
  if (static_cast<int>(ranked.size()) > o.n) ranked.resize(o.n);
  for (const auto& [perf, b] : ranked) {
    PoseMatch m;
    m.performance_id = perf;
    Result<PerformanceRecord> p = cat.Get(perf);
    if (!p.ok()) return p.status();
    m.path = p->path;
    Result<KeyframeRecord> kf = cat.Keyframe(b.keyframe);
    if (!kf.ok()) return kf.status();
    m.keyframe_id = b.keyframe;
    m.frame = kf->frame;
    m.time_s = kf->time_s;
    m.distance = b.distance;
    m.mirrored = b.mirrored;
    // Matches: this performance's key-frames within the radius, exactly.
    Result<Catalog::DescriptorSet> own = cat.Descriptors(!o.all_extrema, perf);
    if (!own.ok()) return own.status();
    const std::size_t dim = static_cast<std::size_t>(index.dim());
    for (std::size_t row = 0; row < own->keyframe_ids.size(); ++row) {
      std::vector<float> v(own->values.begin() + row * dim,
                           own->values.begin() + (row + 1) * dim);
      double dist = DescriptorDistance(v, queries[0]);
      if (o.mirror)
        dist = std::min<double>(dist, DescriptorDistance(v, queries[1]));
      if (dist <= o.match_radius) ++m.matches;
    }
    answer.results.push_back(std::move(m));
  }
  return answer;
}

Status RunPose(const PoseQueryOptions& o, std::ostream& out) {
  Result<PoseAnswer> a = FindPose(o);
  if (!a.ok()) return a.status();
  switch (o.format) {
    case OutputFormat::kJson: {
      json results = json::array();
      for (const PoseMatch& m : a->results)
        results.push_back(
            {{"performance", {{"id", m.performance_id}, {"path", m.path}}},
             {"keyframe",
              {{"id", m.keyframe_id},
               {"frame", m.frame},
               {"time_s", m.time_s}}},
             {"distance", m.distance},
             {"mirrored", m.mirrored},
             {"matches", m.matches}});
      json query = {{"pose", a->query},
                    {"n", o.n},
                    {"exclude_self", o.exclude_self},
                    {"mirror", o.mirror},
                    {"all_extrema", o.all_extrema},
                    {"exact", o.exact},
                    {"match_radius", o.match_radius}};
      if (a->query_performance) query["performance_id"] = *a->query_performance;
      PrintJson(out, json{{"query", query}, {"results", results}});
      break;
    }
    case OutputFormat::kCsv:
      out << "rank,performance_id,path,keyframe_id,frame,time_s,distance,"
             "mirrored,matches\n";
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const PoseMatch& m = a->results[i];
        out << i + 1 << ',' << m.performance_id << ',' << CsvField(m.path)
            << ',' << m.keyframe_id << ',' << m.frame << ','
            << Fixed(m.time_s, 4) << ',' << Fixed(m.distance, 5) << ','
            << (m.mirrored ? 1 : 0) << ',' << m.matches << '\n';
      }
      break;
    case OutputFormat::kTable: {
      out << "poses like " << a->query
          << (o.mirror ? " (or its mirror image)" : "") << ":\n\n";
      std::vector<std::vector<std::string>> rows;
      for (std::size_t i = 0; i < a->results.size(); ++i) {
        const PoseMatch& m = a->results[i];
        rows.push_back({std::to_string(i + 1), std::to_string(m.performance_id),
                        m.path, std::to_string(m.keyframe_id),
                        std::to_string(m.frame), Fixed(m.time_s, 3),
                        Fixed(m.distance, 4) + (m.mirrored ? " (m)" : ""),
                        std::to_string(m.matches)});
      }
      const std::vector<std::string> header = {"rank",     "id",     "path",
                                               "keyframe", "frame",  "time_s",
                                               "distance", "matches"};
      PrintTable(out, header, rows,
                 {true, true, false, true, true, true, true, true});
      out << "\ndistance: pose descriptor L2 in body-size units (0 = the same "
             "pose; 0.01 is about 4.5 cm over all joints); matches: key-frames "
             "within "
          << Fixed(o.match_radius, 3) << "\n";
      break;
    }
  }
  return Status::Ok();
}

}  // namespace kinesphere
