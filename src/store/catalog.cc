#include "kinesphere/catalog.h"

#include <sqlite3.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "store/blob_codec.h"
#include "store/checkpointer.h"
#include "store/schema_sql.h"
#include "store/sqlite_stmt.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere {

using internal::Stmt;

namespace {

static_assert(sizeof(float) == 4, "float32 blobs");

#define KINESPHERE_PERFORMANCE_ROW                                         \
  "p.id, p.path, p.size, p.mtime_ns, p.content_hash, p.format, p.frames, " \
  "p.fps, p.points, p.unit, p.unit_source, p.up, p.up_source, p.hull, "    \
  "p.selection, p.frames_with_gaps, p.warnings, p.descriptor_note, "
constexpr const char* kPerformanceColumns = KINESPHERE_PERFORMANCE_ROW
    "(SELECT count(*) FROM keyframes k WHERE k.performance_id = p.id), "
    "(SELECT count(*) FROM keyframes k WHERE k.performance_id = p.id AND "
    "k.selected), p.descriptor_version, p.unreadable_since, "
    "p.unreadable_reason, p.moving_s, p.covered_s, p.markers";
// The same without the two counts (each visits every key-frame entry of
// the performance in the index), which read 0.
constexpr const char* kPerformanceRowColumns = KINESPHERE_PERFORMANCE_ROW
    "0, 0, p.descriptor_version, p.unreadable_since, p.unreadable_reason, "
    "p.moving_s, p.covered_s, p.markers";
#undef KINESPHERE_PERFORMANCE_ROW

PerformanceRecord ReadPerformance(const Stmt& s) {
  PerformanceRecord p;
  p.id = s.Int(0);
  p.path = s.Text(1);
  p.size = s.Int(2);
  p.mtime_ns = s.Int(3);
  p.content_hash = s.Text(4);
  p.format = s.Text(5);
  p.frames = static_cast<int>(s.Int(6));
  p.fps = s.Double(7);
  p.points = static_cast<int>(s.Int(8));
  p.unit = s.Text(9);
  p.unit_source = s.Text(10);
  p.up = s.Text(11);
  p.up_source = s.Text(12);
  p.hull = s.Text(13);
  p.selection = s.Text(14);
  p.frames_with_gaps = static_cast<int>(s.Int(15));
  const std::string warnings = s.Text(16);
  if (warnings != "[]") {  // most takes have none: no parse
    nlohmann::json w = nlohmann::json::parse(warnings, nullptr, false);
    if (w.is_array())
      for (const auto& x : w)
        if (x.is_string()) p.warnings.push_back(x.get<std::string>());
  }
  if (!s.IsNull(17)) p.descriptor_note = s.Text(17);
  p.keyframes = static_cast<int>(s.Int(18));
  p.selected_keyframes = static_cast<int>(s.Int(19));
  p.descriptor_version = static_cast<int>(s.Int(20));
  if (!s.IsNull(21)) {
    p.unreadable_since = s.Text(21);
    p.unreadable_reason = s.Text(22);
  }
  if (!s.IsNull(23)) p.moving_s = s.Double(23);
  if (!s.IsNull(24)) p.covered_s = s.Double(24);
  p.markers = s.Text(25);
  return p;
}

constexpr const char* kKeyframeColumns =
    "id, performance_id, frame, time_s, kind, volume_l, area_m2, height_m, "
    "prominence_l, selected, points, descriptor, bone_mask";

KeyframeRecord ReadKeyframe(const Stmt& s) {
  KeyframeRecord k;
  k.id = s.Int(0);
  k.performance_id = s.Int(1);
  k.frame = static_cast<int>(s.Int(2));
  k.time_s = s.Double(3);
  k.kind = ParseExtremumKind(s.Text(4)).value_or(ExtremumKind::kMax);
  k.volume_l = s.Double(5);
  k.area_m2 = s.Double(6);
  k.height_m = s.Double(7);
  k.prominence_l = s.Double(8);
  k.selected = s.Int(9) != 0;
  {
    const void* b = s.Blob(10);  // before Bytes, as SQLite asks
    (void)internal::UnpackPoints(b, b ? s.Bytes(10) : 0, &k.points);
  }
  const void* d = s.Blob(11);
  const int dim = d ? internal::PackedDescriptorDim(s.Bytes(11)) : -1;
  if (dim > 0) {
    k.descriptor.resize(dim);
    internal::UnpackDescriptor(d, s.Bytes(11), k.descriptor.data());
  }
  if (!s.IsNull(12))
    k.bone_mask = static_cast<std::uint32_t>(s.Int(12)) & kAllBones;
  return k;
}

}  // namespace

Status Catalog::BeginRead() {
  if (read_depth_ > 0) {  // inside the caller's snapshot
    ++read_depth_;
    return Status::Ok();
  }
  KINESPHERE_RETURN_IF_ERROR(Run("BEGIN DEFERRED", "starting a read"));
  // The snapshot starts with the first read, not with BEGIN.
  Status st = Run("SELECT 1 FROM meta LIMIT 1", "starting a read");
  if (!st.ok()) {
    (void)Run("COMMIT", "ending a read");
    return st;
  }
  read_depth_ = 1;
  return st;
}

Status Catalog::EndRead() {
  if (read_depth_ > 1) {
    --read_depth_;
    return Status::Ok();
  }
  read_depth_ = 0;
  return Run("COMMIT", "ending a read");
}

Result<std::vector<std::int64_t>> Catalog::PerformancesOf(
    const std::vector<std::int64_t>& keyframe_ids) {
  Stmt s(db_, stmts_.get(),
         "SELECT performance_id FROM keyframes WHERE id = ?");
  if (!s.ok()) return Error("reading key-frames");
  std::vector<std::int64_t> out;
  out.reserve(keyframe_ids.size());
  for (std::int64_t id : keyframe_ids) {
    s.Bind(1, id);
    const int rc = s.Step();
    if (rc == SQLITE_DONE)
      return Status::NotFound("no key-frame with id " + std::to_string(id));
    if (rc != SQLITE_ROW) return Error("reading key-frames");
    out.push_back(s.Int(0));
    s.Reset();
  }
  return out;
}

Result<std::vector<FileState>> Catalog::FileStates() {
  Stmt s(db_, stmts_.get(),
         "SELECT id, path, size, mtime_ns, content_hash, unit, unit_source, "
         "up, up_source, hull, selection, descriptor_version, "
         "unreadable_since IS NOT NULL, EXISTS (SELECT 1 FROM take_motion m "
         "WHERE m.performance_id = id), markers FROM performances");
  if (!s.ok()) return Error("reading file states");
  std::vector<FileState> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW)
    out.push_back({s.Int(0), s.Text(1), s.Int(2), s.Int(3), s.Text(4),
                   s.Text(5), s.Text(6), s.Text(7), s.Text(8), s.Text(9),
                   s.Text(10), s.Text(14), static_cast<int>(s.Int(11)),
                   s.Int(12) != 0, s.Int(13) != 0});
  if (rc != SQLITE_DONE) return Error("reading file states");
  return out;
}

Result<std::map<std::string, std::vector<std::string>>>
Catalog::StoredWarnings() {
  Stmt s(db_, stmts_.get(),
         "SELECT path, warnings FROM performances WHERE warnings != '[]'");
  if (!s.ok()) return Error("reading warnings");
  std::map<std::string, std::vector<std::string>> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    nlohmann::json w = nlohmann::json::parse(s.Text(1), nullptr, false);
    std::vector<std::string>& v = out[s.Text(0)];
    if (w.is_array())
      for (const auto& x : w)
        if (x.is_string()) v.push_back(x.get<std::string>());
  }
  if (rc != SQLITE_DONE) return Error("reading warnings");
  return out;
}

Result<std::vector<PerformanceRecord>> Catalog::List() {
  std::string sql = std::string("SELECT ") + kPerformanceColumns +
                    " FROM performances p ORDER BY p.path";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("listing performances");
  std::vector<PerformanceRecord> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(ReadPerformance(s));
  if (rc != SQLITE_DONE) return Error("listing performances");
  Result<std::map<std::int64_t, Metadata>> meta = AllMetadata();
  if (!meta.ok()) return meta.status();
  for (PerformanceRecord& p : out)
    if (auto it = meta->find(p.id); it != meta->end())
      p.metadata = std::move(it->second);
  return out;
}

Result<PerformanceRecord> Catalog::Get(std::int64_t id) {
  return GetPerformance(id, true);
}

Result<PerformanceRecord> Catalog::GetWithoutCounts(std::int64_t id) {
  return GetPerformance(id, false);
}

Result<PerformanceRecord> Catalog::GetPerformance(std::int64_t id,
                                                  bool counts) {
  static const std::string kCounted = std::string("SELECT ") +
                                      kPerformanceColumns +
                                      " FROM performances p WHERE p.id = ?";
  static const std::string kUncounted = std::string("SELECT ") +
                                        kPerformanceRowColumns +
                                        " FROM performances p WHERE p.id = ?";
  Stmt s(db_, stmts_.get(), (counts ? kCounted : kUncounted).c_str());
  if (!s.ok()) return Error("reading a performance");
  s.Bind(1, id);
  int rc = s.Step();
  if (rc == SQLITE_ROW) return ReadPerformance(s);
  if (rc == SQLITE_DONE)
    return Status::NotFound("no performance with id " + std::to_string(id));
  return Error("reading a performance");
}

Result<std::int64_t> Catalog::IdOfPath(const std::string& path) {
  Stmt s(db_, stmts_.get(), "SELECT id FROM performances WHERE path = ?");
  if (!s.ok()) return Error("looking up a path");
  s.Bind(1, path);
  const int rc = s.Step();
  if (rc == SQLITE_ROW) return s.Int(0);
  if (rc == SQLITE_DONE) return std::int64_t{0};
  return Error("looking up a path");
}

Result<PerformanceRecord> Catalog::FindOne(const std::string& spec,
                                           NameMatch match) {
  Result<std::vector<PerformanceRecord>> found = Find(spec, match);
  if (!found.ok()) return found.status();
  if (found->empty())
    return Status::NotFound("no performance matches '" + spec +
                            "' (kinesphere-query list shows them)");
  if (found->size() > 1) {
    // At most a screenful of candidates, and how many more there are.
    constexpr std::size_t kShown = 20;
    std::string msg = "'" + spec + "' is ambiguous; it matches " +
                      std::to_string(found->size()) + " performances:";
    for (std::size_t i = 0; i < found->size() && i < kShown; ++i)
      msg += "\n  " + std::to_string((*found)[i].id) + "  " + (*found)[i].path;
    if (found->size() > kShown)
      msg += "\n  ... and " + std::to_string(found->size() - kShown) +
             " more (give more of the path, e.g. its folder, or the id; "
             "kinesphere-query list --where path~TEXT lists them)";
    return Status::InvalidArgument(msg);
  }
  return std::move(found->front());
}

Result<std::vector<PerformanceRecord>> Catalog::Find(const std::string& spec,
                                                     NameMatch match) {
  // An id, then a path exactly (absolute or relative to the current
  // directory): one indexed lookup each (the rowid; path is UNIQUE), so
  // that they cost the same at any archive size.
  if (!spec.empty() &&
      spec.find_first_not_of("0123456789") == std::string::npos &&
      spec.size() < 19) {
    Result<PerformanceRecord> p = Get(std::stoll(spec));
    if (p.ok()) return std::vector<PerformanceRecord>{std::move(p).value()};
    if (p.status().code() != Status::Code::kNotFound) return p.status();
  }
  std::error_code ec;
  const std::string abs =
      std::filesystem::absolute(spec, ec).lexically_normal().string();
  {
    Stmt s(db_,
           "SELECT id FROM performances WHERE path = ? OR path = ? ORDER BY "
           "path LIMIT 1");
    if (!s.ok()) return Error("finding a performance");
    s.Bind(1, spec).Bind(2, abs);
    const int rc = s.Step();
    if (rc == SQLITE_ROW) {
      Result<PerformanceRecord> p = Get(s.Int(0));
      if (!p.ok()) return p.status();
      return std::vector<PerformanceRecord>{std::move(p).value()};
    }
    if (rc != SQLITE_DONE) return Error("finding a performance");
  }
  // Else matched on ids and paths alone; only the candidates are read in
  // full (List would count every performance's key-frames).
  struct Entry {
    std::int64_t id;
    std::string path;
  };
  std::vector<Entry> all;
  {
    Stmt s(db_, stmts_.get(),
           "SELECT id, path FROM performances ORDER BY path");
    if (!s.ok()) return Error("listing performances");
    int rc;
    while ((rc = s.Step()) == SQLITE_ROW) all.push_back({s.Int(0), s.Text(1)});
    if (rc != SQLITE_DONE) return Error("listing performances");
  }
  auto records = [&](const std::vector<const Entry*>& entries)
      -> Result<std::vector<PerformanceRecord>> {
    std::vector<PerformanceRecord> out;
    for (const Entry* e : entries) {
      Result<PerformanceRecord> p = Get(e->id);
      if (!p.ok()) return p.status();
      out.push_back(std::move(p).value());
    }
    return out;
  };
  // A suffix that starts at a path component boundary ("take.bvh",
  // "noh/take.bvh"); failing that, any suffix of the path ("_pro.bvh").
  std::vector<const Entry*> out, loose;
  for (const Entry& e : all) {
    const std::string& path = e.path;
    if (spec.empty() || path.size() < spec.size() ||
        path.compare(path.size() - spec.size(), spec.size(), spec) != 0)
      continue;
    std::size_t before = path.size() - spec.size();
    if (before == 0 || path[before - 1] == '/' || spec.front() == '/')
      out.push_back(&e);
    else
      loose.push_back(&e);
  }
  if (out.empty() && match == NameMatch::kAnySuffix) return records(loose);
  return records(out);
}

Result<std::vector<KeyframeRecord>> Catalog::Keyframes(
    std::int64_t performance_id, bool selected_only) {
  std::string sql = std::string("SELECT ") + kKeyframeColumns +
                    " FROM keyframes WHERE performance_id = ?" +
                    (selected_only ? " AND selected" : "") + " ORDER BY frame";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading key-frames");
  s.Bind(1, performance_id);
  std::vector<KeyframeRecord> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(ReadKeyframe(s));
  if (rc != SQLITE_DONE) return Error("reading key-frames");
  return out;
}

Result<KeyframeRecord> Catalog::Keyframe(std::int64_t keyframe_id) {
  std::string sql = std::string("SELECT ") + kKeyframeColumns +
                    " FROM keyframes WHERE id = ?";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading a key-frame");
  s.Bind(1, keyframe_id);
  int rc = s.Step();
  if (rc == SQLITE_ROW) return ReadKeyframe(s);
  if (rc == SQLITE_DONE)
    return Status::NotFound("no key-frame with id " +
                            std::to_string(keyframe_id));
  return Error("reading a key-frame");
}

Result<KeyframeRecord> Catalog::KeyframeWithoutBlobs(std::int64_t keyframe_id) {
  Stmt s(
      db_, stmts_.get(),
      "SELECT id, performance_id, frame, time_s, kind, volume_l, area_m2, "
      "height_m, prominence_l, selected, NULL, NULL, bone_mask FROM keyframes "
      "WHERE id "
      "= ?");
  if (!s.ok()) return Error("reading a key-frame");
  s.Bind(1, keyframe_id);
  const int rc = s.Step();
  if (rc == SQLITE_ROW) return ReadKeyframe(s);
  if (rc == SQLITE_DONE)
    return Status::NotFound("no key-frame with id " +
                            std::to_string(keyframe_id));
  return Error("reading a key-frame");
}

Result<std::vector<SkeletonPoint>> Catalog::Skeleton(
    std::int64_t performance_id) {
  Stmt s(db_, stmts_.get(),
         "SELECT name, parent FROM skeleton_points WHERE performance_id = ? "
         "ORDER BY idx");
  if (!s.ok()) return Error("reading a skeleton");
  s.Bind(1, performance_id);
  std::vector<SkeletonPoint> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW)
    out.push_back({s.Text(0), s.IsNull(1) ? -1 : static_cast<int>(s.Int(1))});
  if (rc != SQLITE_DONE) return Error("reading a skeleton");
  return out;
}

Result<VolumeCurve> Catalog::Curve(std::int64_t performance_id) {
  Stmt s(db_, stmts_.get(),
         "SELECT curve FROM curves WHERE performance_id = ?");
  if (!s.ok()) return Error("reading a volume curve");
  s.Bind(1, performance_id);
  VolumeCurve c;
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return c;  // no such performance: no frames
  if (rc != SQLITE_ROW) return Error("reading a volume curve");
  const void* b = s.Blob(0);
  Status st = internal::UnpackCurve(b, b ? s.Bytes(0) : 0, &c);
  if (!st.ok())
    return Status::Database(shown_ + ": performance " +
                            std::to_string(performance_id) + ": " +
                            st.message());
  return c;
}

Result<Catalog::DescriptorSet> Catalog::Descriptors(
    bool selected_only, int version, std::optional<std::int64_t> performance_id,
    DescriptorRows which) {
  // Bound values, not written into the SQL: the statements are the
  // connection's, prepared once.
  const std::string where =
      std::string(
          " FROM keyframes k JOIN performances p ON p.id = k.performance_id "
          "WHERE k.descriptor IS NOT NULL AND p.descriptor_version = ?1") +
      (selected_only ? " AND k.selected" : "") +
      (performance_id ? " AND k.performance_id = ?2" : "") +
      (which == DescriptorRows::kWhole     ? " AND k.bone_mask IS NULL"
       : which == DescriptorRows::kPartial ? " AND k.bone_mask IS NOT NULL"
                                           : "");
  const auto bind = [&](Stmt& st) {
    st.Bind(1, version);
    if (performance_id) st.Bind(2, *performance_id);
  };
  DescriptorSet d;
  // Sized up front: at a million key-frames, growing the vectors row by row
  // cost as much as reading them (one performance's are few: not counted).
  std::size_t rows = 0;
  if (!performance_id) {
    const std::string sql =
        "SELECT count(*), max(length(k.descriptor))" + where;
    Stmt count(db_, stmts_.get(), sql.c_str());
    if (!count.ok()) return Error("counting pose descriptors");
    bind(count);
    if (count.Step() != SQLITE_ROW) return Error("counting pose descriptors");
    rows = static_cast<std::size_t>(count.Int(0));
    d.keyframe_ids.reserve(rows);
    d.performance_ids.reserve(rows);
    const int dim = internal::PackedDescriptorDim(count.Int(1));
    d.values.reserve(rows * static_cast<std::size_t>(std::max(dim, 0)));
  }
  const std::string sql =
      "SELECT k.id, k.performance_id, k.descriptor" + where + " ORDER BY k.id";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading pose descriptors");
  bind(s);
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    const void* blob = s.Blob(2);  // before Bytes, as SQLite asks
    const int bytes = s.Bytes(2);
    const int n = internal::PackedDescriptorDim(bytes);
    if (d.dim == 0) d.dim = n;
    if (n != d.dim || n <= 0)
      return Status::Database(
          path_ + ": key-frame " + std::to_string(s.Int(0)) +
          " has a pose descriptor of " + std::to_string(bytes) +
          " bytes, others " + std::to_string(4 + 2 * d.dim));
    d.keyframe_ids.push_back(s.Int(0));
    d.performance_ids.push_back(s.Int(1));
    const std::size_t at = d.values.size();
    d.values.resize(at + static_cast<std::size_t>(n));
    internal::UnpackDescriptor(blob, bytes, d.values.data() + at);
  }
  if (rc != SQLITE_DONE) return Error("reading pose descriptors");
  return d;
}

Result<std::map<int, int>> Catalog::DescriptorVersions() {
  Stmt s(db_, stmts_.get(),
         "SELECT descriptor_version, count(*) FROM performances WHERE "
         "descriptor_note IS NULL GROUP BY descriptor_version");
  if (!s.ok()) return Error("reading descriptor versions");
  std::map<int, int> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW)
    out[static_cast<int>(s.Int(0))] = static_cast<int>(s.Int(1));
  if (rc != SQLITE_DONE) return Error("reading descriptor versions");
  return out;
}

Result<std::vector<std::int64_t>> Catalog::PerformancesWithHash(
    const std::string& content_hash) {
  Stmt s(db_, stmts_.get(),
         "SELECT id FROM performances WHERE content_hash = ? ORDER BY id");
  if (!s.ok()) return Error("reading content hashes");
  s.Bind(1, content_hash);
  std::vector<std::int64_t> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(s.Int(0));
  if (rc != SQLITE_DONE) return Error("reading content hashes");
  return out;
}

namespace {

// The smallest and largest key-frame id of performance p, found in the
// index on (performance_id, selected), which holds the ids in order within
// each (performance, selected) pair: four lookups a performance (0.2 ms for
// 100 performances of 1000 key-frames, where counting their key-frames
// through the same index took 43 ms). Four columns; read by IdRange.
constexpr const char* kKeyframeIdRange =
    "(SELECT min(id) FROM keyframes WHERE performance_id = p.id AND "
    "selected = 0), (SELECT min(id) FROM keyframes WHERE performance_id = "
    "p.id AND selected = 1), (SELECT max(id) FROM keyframes WHERE "
    "performance_id = p.id AND selected = 0), (SELECT max(id) FROM "
    "keyframes WHERE performance_id = p.id AND selected = 1)";

// {first, last} from the four columns of kKeyframeIdRange at
// `c`; {0, 0} for a performance without key-frames.
std::pair<std::int64_t, std::int64_t> IdRange(const Stmt& s, int c) {
  const std::int64_t first = s.IsNull(c) ? s.Int(c + 1)  // NULL reads 0
                             : s.IsNull(c + 1)
                                 ? s.Int(c)
                                 : std::min(s.Int(c), s.Int(c + 1));
  return {first, std::max(s.Int(c + 2), s.Int(c + 3))};
}

}  // namespace

Result<std::pair<std::int64_t, std::int64_t>> Catalog::KeyframeIdRange(
    std::int64_t performance_id) {
  static const std::string sql = std::string("SELECT ") + kKeyframeIdRange +
                                 " FROM performances p WHERE p.id = ?";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading key-frame ids");
  s.Bind(1, performance_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE)
    return std::make_pair(std::int64_t{0}, std::int64_t{0});
  if (rc != SQLITE_ROW) return Error("reading key-frame ids");
  return IdRange(s, 0);
}

Result<std::vector<Catalog::KeyframeStamp>> Catalog::KeyframeStamps() {
  static const std::string sql =
      std::string(
          "SELECT p.id, p.descriptor_version, p.content_hash, p.indexed_at, ") +
      kKeyframeIdRange + " FROM performances p ORDER BY p.id";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading key-frame stamps");
  std::vector<KeyframeStamp> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    KeyframeStamp k;
    k.performance_id = s.Int(0);
    k.descriptor_version = static_cast<int>(s.Int(1));
    k.content_hash = s.Text(2);
    k.indexed_at = s.Text(3);
    std::tie(k.first_keyframe_id, k.last_keyframe_id) = IdRange(s, 4);
    out.push_back(std::move(k));
  }
  if (rc != SQLITE_DONE) return Error("reading key-frame stamps");
  return out;
}

Result<std::vector<Catalog::PerformanceBrief>> Catalog::Briefs() {
  Stmt s(db_,
         "SELECT id, path, format, content_hash, descriptor_version, "
         "descriptor_note IS NULL FROM performances ORDER BY id");
  if (!s.ok()) return Error("listing performances");
  std::vector<PerformanceBrief> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    PerformanceBrief b;
    b.id = s.Int(0);
    b.path = s.Text(1);
    b.format = s.Text(2);
    b.content_hash = s.Text(3);
    b.descriptor_version = static_cast<int>(s.Int(4));
    b.has_descriptors = s.Int(5) != 0;
    out.push_back(std::move(b));
  }
  if (rc != SQLITE_DONE) return Error("listing performances");
  return out;
}

Result<Metadata> Catalog::MetadataOf(std::int64_t performance_id) {
  // Cached: every pose, similar and phrase result reads its take's.
  Stmt s(db_, stmts_.get(),
         "SELECT key, value FROM performance_metadata WHERE performance_id "
         "= ?");
  if (!s.ok()) return Error("reading metadata");
  s.Bind(1, performance_id);
  Metadata out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out[s.Text(0)] = s.Text(1);
  if (rc != SQLITE_DONE) return Error("reading metadata");
  return out;
}

Result<std::map<std::int64_t, Metadata>> Catalog::AllMetadata() {
  Stmt s(db_, "SELECT performance_id, key, value FROM performance_metadata");
  if (!s.ok()) return Error("reading metadata");
  std::map<std::int64_t, Metadata> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out[s.Int(0)][s.Text(1)] = s.Text(2);
  if (rc != SQLITE_DONE) return Error("reading metadata");
  return out;
}

Result<MetadataEntries> Catalog::AllMetadataEntries() {
  Stmt s(db_,
         "SELECT performance_id, key, value, source, source_line, "
         "applied_path FROM performance_metadata");
  if (!s.ok()) return Error("reading metadata");
  MetadataEntries out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    MetadataEntry& e = out[s.Int(0)][s.Text(1)];
    e.value = s.Text(2);
    e.source = s.Text(3);
    e.source_line = static_cast<int>(s.Int(4));
    e.applied_path = s.Text(5);
  }
  if (rc != SQLITE_DONE) return Error("reading metadata");
  return out;
}

Result<std::vector<ManifestRecord>> Catalog::Manifests() {
  Stmt s(db_, stmts_.get(),
         "SELECT path, content_hash, given, read_at FROM manifests ORDER BY "
         "path");
  if (!s.ok()) return Error("reading the manifests remembered");
  std::vector<ManifestRecord> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW)
    out.push_back({s.Text(0), s.Text(1), s.Int(2), s.Text(3)});
  if (rc != SQLITE_DONE) return Error("reading the manifests remembered");
  return out;
}

}  // namespace kinesphere
