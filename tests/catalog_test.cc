// Catalog: the SQLite store of indexed performances (src/store/catalog.cc).
#include "kinesphere/catalog.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/ingest.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"
#include "raw_db.h"
#include "store/blob_codec.h"
#include "store/schema_sql.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using ::kinesphere::testing::CountFor;
using ::kinesphere::testing::kPerformanceTables;
using ::kinesphere::testing::RawDb;

namespace fs = std::filesystem;
using ::kinesphere::testing::FixturePath;
using ::kinesphere::testing::ReadFile;
using ::kinesphere::testing::TempDir;
using ::kinesphere::testing::WriteFile;

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const float kNaNf = std::numeric_limits<float>::quiet_NaN();

std::unique_ptr<Catalog> MustOpen(const std::string& path, bool create = true) {
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, create);
  EXPECT_TRUE(c.ok()) << c.status().message();
  if (!c.ok()) return nullptr;
  return std::move(c).value();
}

// A take of `frames` frames with `points` body points and one max and one
// min key-frame; frame 1's volume is NaN (a gap).
IndexedTake MakeTake(const std::string& path, int frames = 6, int points = 3) {
  IndexedTake t;
  PerformanceRecord& p = t.performance;
  p.path = path;
  p.size = 12345;
  p.mtime_ns = 1700000000123456789;
  p.content_hash = "0123456789abcdef";
  p.format = "bvh";
  p.frames = frames;
  p.fps = 60;
  p.points = points;
  p.unit = "cm";
  p.unit_source = "inferred";
  p.descriptor_version = kDescriptorVersion;
  p.up = "y";
  p.up_source = "default";
  p.hull = "prism";
  p.selection = "default";
  p.frames_with_gaps = 1;
  p.warnings = {"frame 1: point 'Head' missing", "say \"hi\", ünïcode"};
  p.descriptor_note = "no descriptors";
  for (int i = 0; i < points; ++i)
    t.skeleton.push_back({"P" + std::to_string(i), i - 1});
  for (int f = 0; f < frames; ++f) {
    const bool gap = f == 1;
    t.curve.volume_l.push_back(gap ? kNaN : 100.0 + f);
    t.curve.area_m2.push_back(gap ? kNaN : 0.5 + f / 100.0);
    t.curve.height_m.push_back(gap ? kNaN : 1.6);
  }
  t.curve.frames_with_gaps = 1;
  for (int i = 0; i < 2; ++i) {
    KeyframeRecord k;
    k.frame = 2 + i;
    k.time_s = k.frame / 60.0;
    k.kind = i == 0 ? ExtremumKind::kMax : ExtremumKind::kMin;
    k.volume_l = 102.5 - i;
    k.area_m2 = 0.52;
    k.height_m = 1.6;
    k.prominence_l = 3.25;
    k.selected = i == 0;
    for (int q = 0; q < points; ++q) {
      k.points.push_back(0.25f * q);
      k.points.push_back(q == 1 ? kNaNf : 1.5f);
      k.points.push_back(-0.125f * (k.frame + q));
    }
    if (i == 0) k.descriptor = {1.0f, -2.0f, 0.5f};
    t.keyframes.push_back(k);
  }
  return t;
}

// SQL literals for WriteOldCatalog.
std::string SqlReal(double v) {
  if (std::isnan(v)) return "NULL";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
std::string SqlText(const std::string& v) {
  std::string out = "'";
  for (char ch : v) out += ch == '\'' ? std::string("''") : std::string(1, ch);
  return out + "'";
}
// Little-endian float32, as schemas 1 to 4 stored points and descriptors;
// NULL when empty.
std::string SqlFloats(const std::vector<float>& v) {
  if (v.empty()) return "NULL";
  static const char kHex[] = "0123456789abcdef";
  std::string hex = "X'";
  const auto* b = reinterpret_cast<const unsigned char*>(v.data());
  for (std::size_t i = 0; i < v.size() * sizeof(float); ++i) {
    hex += kHex[b[i] >> 4];
    hex += kHex[b[i] & 15];
  }
  return hex + "'";
}

// A catalog as a build of schema `version` (1 to 4, before compact storage)
// wrote it: the schema files up to `version`, then per take (with its
// performance id, and the ids of its key-frames in order) one row per
// frame of the volume curve and every key-frame's points and descriptor as
// float32 blobs.
struct OldTake {
  IndexedTake take;
  std::int64_t id = 0;
  std::vector<std::int64_t> keyframe_ids;
};
void WriteOldCatalog(const std::string& db, int version,
                     const std::vector<OldTake>& takes) {
  RawDb raw(db);
  raw.Exec("PRAGMA journal_mode = WAL");
  raw.Exec("BEGIN");
  for (const auto& m : internal::SchemaMigrations())
    if (m.version <= version) raw.Exec(m.sql);
  raw.Exec("PRAGMA user_version = " + std::to_string(version));
  std::int64_t last_kf = 0, last_perf = 0;
  for (const OldTake& o : takes) {
    const PerformanceRecord& p = o.take.performance;
    std::string warnings = "[";
    for (const std::string& w : p.warnings)
      warnings += (warnings.size() > 1 ? "," : "") + nlohmann::json(w).dump();
    warnings += "]";
    raw.Exec(
        "INSERT INTO performances (id, path, size, mtime_ns, content_hash, "
        "format, frames, fps, points, unit, unit_source, up, up_source, hull, "
        "selection, frames_with_gaps, warnings, descriptor_note" +
        std::string(version >= 3 ? ", descriptor_version" : "") + ") VALUES (" +
        std::to_string(o.id) + "," + SqlText(p.path) + "," +
        std::to_string(p.size) + "," + std::to_string(p.mtime_ns) + "," +
        SqlText(p.content_hash) + "," + SqlText(p.format) + "," +
        std::to_string(p.frames) + "," + SqlReal(p.fps) + "," +
        std::to_string(p.points) + "," + SqlText(p.unit) + "," +
        SqlText(p.unit_source) + "," + SqlText(p.up) + "," +
        SqlText(p.up_source) + "," + SqlText(p.hull) + "," +
        SqlText(p.selection) + "," + std::to_string(p.frames_with_gaps) + "," +
        SqlText(warnings) + "," +
        (p.descriptor_note ? SqlText(*p.descriptor_note) : "NULL") +
        (version >= 3 ? "," + std::to_string(p.descriptor_version) : "") + ")");
    for (std::size_t i = 0; i < o.take.skeleton.size(); ++i)
      raw.Exec("INSERT INTO skeleton_points VALUES (" + std::to_string(o.id) +
               "," + std::to_string(i) + "," +
               SqlText(o.take.skeleton[i].name) + "," +
               (o.take.skeleton[i].parent >= 0
                    ? std::to_string(o.take.skeleton[i].parent)
                    : "NULL") +
               ")");
    const VolumeCurve& c = o.take.curve;
    for (std::size_t f = 0; f < c.volume_l.size(); ++f)
      raw.Exec("INSERT INTO volume_curve VALUES (" + std::to_string(o.id) +
               "," + std::to_string(f) + "," + SqlReal(c.volume_l[f]) + "," +
               SqlReal(c.area_m2[f]) + "," + SqlReal(c.height_m[f]) + ")");
    for (std::size_t i = 0; i < o.take.keyframes.size(); ++i) {
      const KeyframeRecord& k = o.take.keyframes[i];
      raw.Exec(
          "INSERT INTO keyframes (id, performance_id, frame, time_s, kind, "
          "volume_l, area_m2, height_m, prominence_l, selected, points, "
          "descriptor) VALUES (" +
          std::to_string(o.keyframe_ids[i]) + "," + std::to_string(o.id) + "," +
          std::to_string(k.frame) + "," + SqlReal(k.time_s) + "," +
          SqlText(std::string(ExtremumKindName(k.kind))) + "," +
          SqlReal(k.volume_l) + "," + SqlReal(k.area_m2) + "," +
          SqlReal(k.height_m) + "," + SqlReal(k.prominence_l) + "," +
          (k.selected ? "1" : "0") + "," + SqlFloats(k.points) + "," +
          SqlFloats(k.descriptor) + ")");
      last_kf = std::max(last_kf, o.keyframe_ids[i]);
    }
    last_perf = std::max(last_perf, o.id);
  }
  raw.Exec("INSERT INTO meta VALUES ('last_performances_id', '" +
           std::to_string(last_perf) + "'), ('last_keyframes_id', '" +
           std::to_string(last_kf) + "')");
  raw.Exec("COMMIT");
}

TEST(Catalog, CreatesWithSchemaVersionAndWal) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  {
    auto c = MustOpen(db);
    ASSERT_TRUE(c);
    EXPECT_EQ(c->path(), db);
  }
  EXPECT_GE(Catalog::SchemaVersion(), 1);
  RawDb raw(db);
  EXPECT_EQ(raw.Int("PRAGMA user_version"), Catalog::SchemaVersion());
  EXPECT_EQ(raw.Text("PRAGMA journal_mode"), "wal");
  for (const char* t :
       {"performances", "skeleton_points", "curves", "keyframes", "meta"})
    EXPECT_EQ(raw.Int(std::string("SELECT count(*) FROM sqlite_master WHERE "
                                  "type = 'table' AND name = '") +
                      t + "'"),
              1)
        << t;
}

TEST(Catalog, ReopensAnExistingCatalogWithoutCreate) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  std::int64_t id;
  {
    auto c = MustOpen(db);
    ASSERT_TRUE(c);
    Result<std::int64_t> r = c->Put(MakeTake("/archive/a.bvh"));
    ASSERT_TRUE(r.ok()) << r.status().message();
    id = *r;
  }
  auto c = MustOpen(db, /*create=*/false);
  ASSERT_TRUE(c);
  Result<PerformanceRecord> p = c->Get(id);
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_EQ(p->path, "/archive/a.bvh");
  RawDb raw(db);
  EXPECT_EQ(raw.Int("PRAGMA user_version"), Catalog::SchemaVersion());
}

// A catalog written by a build of schema version 1 (before the key-frame
// selection index) is brought up to date when opened, its rows intact.
TEST(Catalog, UpgradesAVersion1Catalog) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  const std::int64_t id = 7;
  WriteOldCatalog(db, 1, {{MakeTake("/archive/a.bvh"), id, {11, 12}}});
  ASSERT_GE(Catalog::SchemaVersion(), 2);
  // Reading never upgrades: it says how to.
  Result<std::unique_ptr<Catalog>> reader = Catalog::Open(db, false);
  ASSERT_FALSE(reader.ok());
  EXPECT_NE(reader.status().message().find("schema version 1 is older"),
            std::string::npos)
      << reader.status().message();
  EXPECT_EQ(RawDb(db).Int("PRAGMA user_version"), 1);
  auto c = MustOpen(db, /*create=*/true);
  ASSERT_TRUE(c);
  RawDb raw(db);
  EXPECT_EQ(raw.Int("PRAGMA user_version"), Catalog::SchemaVersion());
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE type = 'index' "
                    "AND name = 'keyframes_by_selection'"),
            1);
  // 006: the query's own recording is found through an index.
  EXPECT_NE(raw.Text("EXPLAIN QUERY PLAN SELECT id FROM performances WHERE "
                     "content_hash = 'x' ORDER BY id",
                     3)
                .find("performances_by_content_hash"),
            std::string::npos);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok()) << list.status().message();
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].id, id);
  EXPECT_EQ((*list)[0].keyframes, 2);
  EXPECT_EQ((*list)[0].selected_keyframes, 1);
  // Descriptors written before versions were recorded are version 1.
  EXPECT_EQ((*list)[0].descriptor_version, 1);
  // The counts come from the index, not from the key-frame rows.
  const std::string plan = raw.Text(
      "EXPLAIN QUERY PLAN SELECT count(*) FROM keyframes k WHERE "
      "k.performance_id = 1 AND k.selected",
      3);  // the plan's "detail" column
  EXPECT_NE(plan.find("COVERING INDEX keyframes_by_selection"),
            std::string::npos)
      << plan;
}

// A catalog of schema version 3 (before metadata) is brought up to date
// when opened writable: its rows and ids intact, no metadata yet, and
// metadata can then be stored.
TEST(Catalog, UpgradesAVersion3CatalogForMetadata) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  const std::int64_t id = 5;
  WriteOldCatalog(db, 3, {{MakeTake("/archive/a.bvh"), id, {21, 22}}});
  auto c = MustOpen(db, /*create=*/true);
  ASSERT_TRUE(c);
  EXPECT_EQ(RawDb(db).Int("PRAGMA user_version"), Catalog::SchemaVersion());
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok()) << list.status().message();
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].id, id);
  EXPECT_TRUE((*list)[0].metadata.empty());
  MetadataEntries e;
  e[id]["style"] = {"Noh", "/archive/kinesphere.csv", 2, "/archive/a.bvh"};
  ASSERT_TRUE(c->ReplaceMetadata(e).ok());
  EXPECT_EQ(c->MetadataOf(id)->at("style"), "Noh");
}

// Metadata belongs to the performance id: a re-indexed take (Put of the
// same path) keeps it, Remove deletes it, and ids not in the catalog are
// ignored.
TEST(Catalog, MetadataSurvivesReindexingAndGoesWithRemove) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  const std::int64_t a = *c->Put(MakeTake("/archive/a.bvh"));
  const std::int64_t b = *c->Put(MakeTake("/archive/b.bvh"));
  MetadataEntries e;
  e[a]["performer"] = {"Kanze", "/archive/kinesphere.csv", 2, "/archive/a.bvh"};
  e[a]["tags"] = {"solo;mask", "/archive/kinesphere.csv", 2, "/archive/a.bvh"};
  e[b]["performer"] = {"Sato", "/archive/kinesphere.csv", 3, "/archive/b.bvh"};
  e[999]["performer"] = {"Nobody", "/archive/kinesphere.csv", 4, "/x.bvh"};
  ASSERT_TRUE(c->ReplaceMetadata(e).ok());
  const std::int64_t generation = *c->Generation();
  EXPECT_EQ(c->AllMetadata()->size(), 2u);  // not 999
  EXPECT_EQ(*c->Generation(), generation);  // no index depends on it
  ASSERT_EQ(*c->Put(MakeTake("/archive/a.bvh")), a);
  Result<Metadata> m = c->MetadataOf(a);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->at("performer"), "Kanze");
  EXPECT_EQ(m->at("tags"), "solo;mask");
  Result<MetadataEntries> all = c->AllMetadataEntries();
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->at(a).at("tags").source_line, 2);
  EXPECT_EQ(all->at(b).at("performer").applied_path, "/archive/b.bvh");
  ASSERT_TRUE(c->Remove(a).ok());
  EXPECT_TRUE(c->MetadataOf(a)->empty());
  EXPECT_EQ(c->MetadataOf(b)->at("performer"), "Sato");
  // A performance replaced under another id (a move onto a path that had
  // its own entry) takes its metadata away with it.
  IndexedTake onto = MakeTake("/archive/b.bvh");
  const std::int64_t c_id = *c->Put(MakeTake("/archive/c.bvh"));
  onto.moved_from_id = c_id;
  ASSERT_EQ(*c->Put(onto), c_id);
  EXPECT_TRUE(c->MetadataOf(b)->empty());
  // Clearing is replacing by nothing.
  MetadataEntries clear;
  clear[c_id];
  ASSERT_TRUE(c->ReplaceMetadata(clear).ok());
  EXPECT_TRUE(c->AllMetadata()->empty());
}

// Issue 23 §3: the archive page's facet counts. Each value's count is the
// number of takes a filter on it keeps (case merged as the filter compares,
// each tag on its own), of all takes or of a set; a metadata column named
// `format` gives way to the takes' own format.
TEST(Catalog, ValueCountsAreWhatAFilterOnEachValueKeeps) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  const char* styles[] = {"Noh", "noh", "folk", "Ballet"};
  const char* tags[] = {"solo;mask", "Solo", "group;MASK", "", "mask;solo"};
  MetadataEntries e;
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 13; ++i) {
    const std::string path = "/archive/t" + std::to_string(i) + ".bvh";
    const std::int64_t id = *c->Put(MakeTake(path));
    ids.push_back(id);
    e[id]["style"] = {styles[i % 4], "/archive/k.csv", i + 2, path};
    if (*tags[i % 5])
      e[id]["tags"] = {tags[i % 5], "/archive/k.csv", i + 2, path};
    if (i % 3 == 0) e[id]["format"] = {"mocap", "/archive/k.csv", i + 2, path};
  }
  ASSERT_TRUE(c->ReplaceMetadata(e).ok());
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok());
  const std::vector<std::int64_t> some(ids.begin() + 3, ids.begin() + 10);
  for (const std::vector<std::int64_t>* among :
       {static_cast<const std::vector<std::int64_t>*>(nullptr), &some}) {
    Result<std::vector<Catalog::ValueCount>> counts = c->ValueCounts(among);
    ASSERT_TRUE(counts.ok()) << counts.status().message();
    int total_style = 0;
    for (const Catalog::ValueCount& v : *counts) {
      // Brute force: the takes of the set a filter on the value keeps.
      Result<MetadataFilter> f = v.key == "tags"
                                     ? MakeFilter({}, {v.value})
                                     : MakeFilter({v.key + "=" + v.value}, {});
      ASSERT_TRUE(f.ok());
      int kept = 0;
      for (const PerformanceRecord& p : *list)
        if ((!among || std::count(among->begin(), among->end(), p.id)) &&
            f->Matches(p.metadata, p.path, p.format))
          ++kept;
      EXPECT_EQ(v.count, kept) << v.key << "=" << v.value;
      if (v.key == "style") total_style += v.count;
      EXPECT_NE(v.value, "mocap") << "the take's own format wins";
    }
    EXPECT_EQ(total_style, among ? 7 : 13);
    // Noh and noh are one value, shown as the smallest spelling, first.
    ASSERT_FALSE(counts->empty());
    const auto noh = std::find_if(
        counts->begin(), counts->end(),
        [](const Catalog::ValueCount& v) { return v.key == "style"; });
    ASSERT_NE(noh, counts->end());
    EXPECT_EQ(noh->value, "Noh");
    EXPECT_EQ(noh->count, among ? 4 : 7);
  }
  const std::vector<std::int64_t> empty;
  Result<std::vector<Catalog::ValueCount>> none = c->ValueCounts(&empty);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

// Issue 19.4: a take whose file no longer reads keeps its record, id and
// metadata, loses its key-frames, curve and skeleton (nothing is answered
// from content the file no longer has), and a Put of its path brings it
// back under the same id.
TEST(Catalog, MarkUnreadableKeepsTheRecordAndDropsTheContent) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  auto c = MustOpen(db);
  ASSERT_TRUE(c);
  const std::int64_t id = *c->Put(MakeTake("/archive/a.bvh"));
  const std::int64_t other = *c->Put(MakeTake("/archive/b.bvh"));
  MetadataEntries e;
  e[id]["performer"] = {"Kanze", "/archive/kinesphere.csv", 2,
                        "/archive/a.bvh"};
  ASSERT_TRUE(c->ReplaceMetadata(e).ok());
  const std::int64_t generation = *c->Generation();
  ASSERT_TRUE(c->MarkUnreadable(id, "/archive/a.bvh:9:1: junk").ok());
  Result<PerformanceRecord> p = c->Get(id);
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_TRUE(p->unreadable());
  EXPECT_EQ(p->unreadable_reason, "/archive/a.bvh:9:1: junk");
  EXPECT_EQ(p->keyframes, 0);
  EXPECT_EQ(p->path, "/archive/a.bvh");
  EXPECT_EQ(c->MetadataOf(id)->at("performer"), "Kanze");
  RawDb raw(db, /*read_only=*/true);
  for (const char* t : kPerformanceTables) EXPECT_EQ(CountFor(raw, t, id), 0);
  EXPECT_GT(CountFor(raw, "keyframes", other), 0);
  EXPECT_GT(*c->Generation(), generation);
  for (const Catalog::PerformanceBrief& b : *c->Briefs())
    if (b.id == id) EXPECT_FALSE(b.has_descriptors);
  Result<std::vector<FileState>> states = c->FileStates();
  for (const FileState& s : *states) EXPECT_EQ(s.unreadable, s.id == id);
  // Failing again for the same reason changes nothing (no new generation,
  // the first failure's time kept).
  const std::int64_t marked = *c->Generation();
  ASSERT_TRUE(c->MarkUnreadable(id, "/archive/a.bvh:9:1: junk").ok());
  EXPECT_EQ(*c->Generation(), marked);
  ASSERT_TRUE(c->MarkUnreadable(id, "/archive/a.bvh:10:1: more junk").ok());
  EXPECT_EQ(c->Get(id)->unreadable_since, p->unreadable_since);
  EXPECT_EQ(c->Get(id)->unreadable_reason, "/archive/a.bvh:10:1: more junk");
  // Readable again: the same id, its content back, its metadata kept.
  ASSERT_EQ(*c->Put(MakeTake("/archive/a.bvh")), id);
  EXPECT_FALSE(c->Get(id)->unreadable());
  EXPECT_GT(c->Get(id)->keyframes, 0);
  EXPECT_EQ(c->MetadataOf(id)->at("performer"), "Kanze");
}

// Schema 9 (issue 21): a take's 10 fps rows and mean come back as Put
// (within the codec's bounds), every mean at once, and none for a take
// that has none or no longer reads.
TEST(Catalog, TracksAndTakeMeansRoundTrip) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  IndexedTake take = MakeTake("/archive/a.bvh");
  take.track.step = 3;
  take.track.frames = {0, 3};
  take.track.headings = {0.5f, -0.25f};
  take.track.poses.assign(2 * kPoseDim, 0.f);
  for (int b = 0; b < kBoneCount; ++b) {
    const float w = b < 3 ? 0.5f : 1.f;
    take.track.poses[3 * b + 1] = w;          // bone up
    take.track.poses[kPoseDim + 3 * b] = -w;  // bone along -x
  }
  take.track.rows = {{0, 0, 1}, {0, 1, 1}};
  const std::vector<float> rows = TrackRows(take.track);
  take.track.mean = RowsMean(rows.data(), 2);
  const std::int64_t id = *c->Put(take);
  const std::int64_t bare = *c->Put(MakeTake("/archive/b.bvh"));
  Result<PoseTrack> back = c->Track(id);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->frames, take.track.frames);
  const std::vector<float> again = TrackRows(*back);
  ASSERT_EQ(again.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i)
    EXPECT_NEAR(again[i], rows[i], 5e-3) << i;
  ASSERT_EQ(back->mean.size(), static_cast<std::size_t>(kDescriptorDim));
  for (int a = 0; a < kDescriptorDim; ++a)
    EXPECT_NEAR(back->mean[a], take.track.mean[a], 1e-4);
  // The take without rows has a record (it was indexed by this build) but
  // no mean.
  Result<PoseTrack> none = c->Track(bare);
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_EQ(none->size(), 0u);
  EXPECT_TRUE(c->TakeMean(bare)->empty());
  Result<std::map<std::int64_t, std::vector<float>>> means = c->TakeMeans();
  ASSERT_TRUE(means.ok());
  EXPECT_EQ(means->size(), 1u);
  EXPECT_EQ(means->count(id), 1u);
  // Every track at once: only the take with rows, as Track reads it.
  Result<std::vector<std::pair<std::int64_t, PoseTrack>>> all = c->Tracks();
  ASSERT_TRUE(all.ok()) << all.status().message();
  ASSERT_EQ(all->size(), 1u);
  EXPECT_EQ(all->front().first, id);
  EXPECT_EQ(TrackRows(all->front().second), again);
  EXPECT_EQ(*c->TakesWithRows(), 1);
  ASSERT_TRUE(c->MarkUnreadable(id, "gone").ok());
  EXPECT_EQ(c->Track(id).status().code(), Status::Code::kNotFound);
  EXPECT_TRUE(c->TakeMeans()->empty());
  EXPECT_TRUE(c->Tracks()->empty());
}

// Schema 7 (issue 19.3): the manifests that gave a catalog its values are
// remembered, a --metadata FILE (not named kinesphere.csv) keeping its rank
// over the folders' manifests.
TEST(Catalog, UpgradesAVersion4CatalogRememberingItsManifests) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  WriteOldCatalog(db, 4, {{MakeTake("/archive/a.bvh"), 5, {21, 22}}});
  {
    RawDb raw(db);
    raw.Exec(
        "INSERT INTO performance_metadata VALUES "
        "(5, 'style', 'Noh', '/archive/kinesphere.csv', 2, '/archive/a.bvh'),"
        "(5, 'performer', 'Kanze', '/notes/n1.csv', 3, '/archive/a.bvh')");
  }
  auto c = MustOpen(db, /*create=*/true);
  ASSERT_TRUE(c);
  Result<std::vector<ManifestRecord>> m = c->Manifests();
  ASSERT_TRUE(m.ok()) << m.status().message();
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[0].path, "/archive/kinesphere.csv");
  EXPECT_EQ((*m)[0].given, 0);
  EXPECT_EQ((*m)[1].path, "/notes/n1.csv");
  EXPECT_EQ((*m)[1].given, 1);
  EXPECT_FALSE(c->Get(5)->unreadable());
  // Remembering and forgetting, with the metadata, in one transaction.
  MetadataEntries clear;
  clear[5];
  ASSERT_TRUE(c->UpdateMetadata(clear, {{"/notes/n2.csv", "abc", 2, ""}},
                                {"/notes/n1.csv"})
                  .ok());
  m = c->Manifests();
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[1].path, "/notes/n2.csv");
  EXPECT_EQ((*m)[1].content_hash, "abc");
  EXPECT_FALSE((*m)[1].read_at.empty());
  EXPECT_TRUE(c->MetadataOf(5)->empty());
}

TEST(Catalog, PutGetListRoundTrip) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  const IndexedTake take = MakeTake("/archive/noh/hagoromo.bvh");
  Result<std::int64_t> id = c->Put(take);
  ASSERT_TRUE(id.ok()) << id.status().message();
  EXPECT_GT(*id, 0);

  Result<PerformanceRecord> got = c->Get(*id);
  ASSERT_TRUE(got.ok()) << got.status().message();
  const PerformanceRecord& p = *got;
  const PerformanceRecord& w = take.performance;
  EXPECT_EQ(p.id, *id);
  EXPECT_EQ(p.path, w.path);
  EXPECT_EQ(p.size, w.size);
  EXPECT_EQ(p.mtime_ns, w.mtime_ns);
  EXPECT_EQ(p.content_hash, w.content_hash);
  EXPECT_EQ(p.format, w.format);
  EXPECT_EQ(p.frames, w.frames);
  EXPECT_DOUBLE_EQ(p.fps, w.fps);
  EXPECT_DOUBLE_EQ(p.duration_s(), 6 / 60.0);
  EXPECT_EQ(p.points, w.points);
  EXPECT_EQ(p.unit, w.unit);
  EXPECT_EQ(p.unit_source, w.unit_source);
  EXPECT_EQ(p.up, w.up);
  EXPECT_EQ(p.up_source, w.up_source);
  EXPECT_EQ(p.hull, w.hull);
  EXPECT_EQ(p.selection, w.selection);
  EXPECT_EQ(p.frames_with_gaps, w.frames_with_gaps);
  EXPECT_EQ(p.warnings, w.warnings);
  EXPECT_EQ(p.descriptor_note, w.descriptor_note);
  EXPECT_EQ(p.keyframes, 2);
  EXPECT_EQ(p.selected_keyframes, 1);

  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok()) << list.status().message();
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].id, *id);
  EXPECT_EQ((*list)[0].keyframes, 2);
  EXPECT_EQ((*list)[0].selected_keyframes, 1);
  EXPECT_EQ((*list)[0].warnings, w.warnings);

  Result<std::vector<SkeletonPoint>> sk = c->Skeleton(*id);
  ASSERT_TRUE(sk.ok()) << sk.status().message();
  ASSERT_EQ(sk->size(), take.skeleton.size());
  for (std::size_t i = 0; i < sk->size(); ++i) {
    EXPECT_EQ((*sk)[i].name, take.skeleton[i].name);
    EXPECT_EQ((*sk)[i].parent, take.skeleton[i].parent) << i;
  }

  Result<std::vector<FileState>> states = c->FileStates();
  ASSERT_TRUE(states.ok()) << states.status().message();
  ASSERT_EQ(states->size(), 1u);
  const FileState& s = (*states)[0];
  EXPECT_EQ(s.id, *id);
  EXPECT_EQ(s.path, w.path);
  EXPECT_EQ(s.size, w.size);
  EXPECT_EQ(s.mtime_ns, w.mtime_ns);
  EXPECT_EQ(s.content_hash, w.content_hash);
  EXPECT_EQ(s.unit, "cm");
  EXPECT_EQ(s.unit_source, "inferred");
  EXPECT_EQ(s.up, "y");
  EXPECT_EQ(s.up_source, "default");
  EXPECT_EQ(s.hull, "prism");
  EXPECT_EQ(s.selection, "default");

  EXPECT_EQ(c->Get(*id + 1000).status().code(), Status::Code::kNotFound);
}

TEST(Catalog, NullDescriptorNoteAndEmptyWarnings) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  IndexedTake take = MakeTake("/a.bvh");
  take.performance.descriptor_note.reset();
  take.performance.warnings.clear();
  Result<std::int64_t> id = c->Put(take);
  ASSERT_TRUE(id.ok()) << id.status().message();
  Result<PerformanceRecord> p = c->Get(*id);
  ASSERT_TRUE(p.ok());
  EXPECT_FALSE(p->descriptor_note.has_value());
  EXPECT_TRUE(p->warnings.empty());
}

TEST(Catalog, WarningsThatAreNotUtf8AreStored) {
  // A warning quoting a Latin-1 file or joint name ("dan\xe7a.bvh").
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  IndexedTake take = MakeTake(
      "/arc/dan\xe7"
      "a.bvh");
  take.performance.warnings = {
      "/arc/dan\xe7"
      "a.bvh: 3 frames more than "
      "declared",
      "plain"};
  Result<std::int64_t> id = c->Put(take);
  ASSERT_TRUE(id.ok()) << id.status().message();
  Result<PerformanceRecord> p = c->Get(*id);
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_EQ(p->path,
            "/arc/dan\xe7"
            "a.bvh");
  ASSERT_EQ(p->warnings.size(), 2u);
  EXPECT_EQ(p->warnings[0].rfind("/arc/dan", 0), 0u) << p->warnings[0];
  EXPECT_NE(p->warnings[0].find("a.bvh: 3 frames more than declared"),
            std::string::npos)
      << p->warnings[0];
  EXPECT_EQ(p->warnings[1], "plain");
}

TEST(Catalog, NanVolumesAreStoredNanAndReadBackNan) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  auto c = MustOpen(db);
  ASSERT_TRUE(c);
  const IndexedTake take = MakeTake("/a.bvh");
  Result<std::int64_t> id = c->Put(take);
  ASSERT_TRUE(id.ok()) << id.status().message();

  // One row per take: float32 volume, area, height per frame, NaN in gaps.
  RawDb raw(db);
  EXPECT_EQ(CountFor(raw, "curves", *id), 1);
  std::string bytes;
  ASSERT_EQ(raw.Blob("SELECT curve FROM curves WHERE performance_id = " +
                         std::to_string(*id),
                     &bytes),
            SQLITE_BLOB);
  ASSERT_EQ(bytes.size(), 6u * 12);
  std::vector<float> f32(bytes.size() / 4);
  std::memcpy(f32.data(), bytes.data(), bytes.size());
  for (int a = 0; a < 3; ++a) EXPECT_TRUE(std::isnan(f32[3 + a])) << a;
  EXPECT_EQ(f32[0], 100.0f);
  EXPECT_EQ(f32[6 + 1], 0.52f);
  EXPECT_EQ(f32[15 + 2], 1.6f);

  Result<VolumeCurve> curve = c->Curve(*id);
  ASSERT_TRUE(curve.ok()) << curve.status().message();
  ASSERT_EQ(curve->volume_l.size(), 6u);
  ASSERT_EQ(curve->area_m2.size(), 6u);
  ASSERT_EQ(curve->height_m.size(), 6u);
  for (int f = 0; f < 6; ++f) {
    if (f == 1) {
      EXPECT_TRUE(std::isnan(curve->volume_l[f]));
      EXPECT_TRUE(std::isnan(curve->area_m2[f]));
      EXPECT_TRUE(std::isnan(curve->height_m[f]));
    } else {
      // float32: within a relative 6e-8.
      EXPECT_EQ(curve->volume_l[f], float(take.curve.volume_l[f])) << f;
      EXPECT_EQ(curve->area_m2[f], float(take.curve.area_m2[f])) << f;
      EXPECT_EQ(curve->height_m[f], float(take.curve.height_m[f])) << f;
    }
  }
}

TEST(Catalog, KeyframesAndPointBlobsRoundTrip) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  auto c = MustOpen(db);
  ASSERT_TRUE(c);
  const IndexedTake take = MakeTake("/a.bvh", 6, 4);
  Result<std::int64_t> id = c->Put(take);
  ASSERT_TRUE(id.ok()) << id.status().message();

  Result<std::vector<KeyframeRecord>> all = c->Keyframes(*id, false);
  ASSERT_TRUE(all.ok()) << all.status().message();
  ASSERT_EQ(all->size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const KeyframeRecord& k = (*all)[i];
    const KeyframeRecord& w = take.keyframes[i];
    EXPECT_GT(k.id, 0);
    EXPECT_EQ(k.performance_id, *id);
    EXPECT_EQ(k.frame, w.frame);
    EXPECT_DOUBLE_EQ(k.time_s, w.time_s);
    EXPECT_EQ(k.kind, w.kind);
    EXPECT_DOUBLE_EQ(k.volume_l, w.volume_l);
    EXPECT_DOUBLE_EQ(k.area_m2, w.area_m2);
    EXPECT_DOUBLE_EQ(k.height_m, w.height_m);
    EXPECT_DOUBLE_EQ(k.prominence_l, w.prominence_l);
    EXPECT_EQ(k.selected, w.selected);
    // Only selected key-frames keep their points (int16 about their centre,
    // within 1/65534 of half their range along each axis).
    if (!w.selected) {
      EXPECT_TRUE(k.points.empty());
    } else {
      ASSERT_EQ(k.points.size(), w.points.size());
      for (std::size_t j = 0; j < k.points.size(); ++j) {
        if (std::isnan(w.points[j]))
          EXPECT_TRUE(std::isnan(k.points[j])) << j;
        else
          EXPECT_NEAR(k.points[j], w.points[j], 1e-5) << j;
      }
    }
    ASSERT_EQ(k.descriptor.size(), w.descriptor.size());
    for (std::size_t j = 0; j < k.descriptor.size(); ++j)
      EXPECT_NEAR(k.descriptor[j], w.descriptor[j], 2.0 / 65534) << j;

    Result<KeyframeRecord> one = c->Keyframe(k.id);
    ASSERT_TRUE(one.ok()) << one.status().message();
    EXPECT_EQ(one->frame, k.frame);
    EXPECT_EQ(one->kind, k.kind);
    EXPECT_EQ(one->points.size(), k.points.size());
    Result<KeyframeRecord> light = c->KeyframeWithoutBlobs(k.id);
    ASSERT_TRUE(light.ok()) << light.status().message();
    EXPECT_EQ(light->performance_id, *id);
    EXPECT_EQ(light->frame, k.frame);
    EXPECT_DOUBLE_EQ(light->time_s, k.time_s);
    EXPECT_EQ(light->kind, k.kind);
    EXPECT_EQ(light->selected, k.selected);
    EXPECT_DOUBLE_EQ(light->volume_l, k.volume_l);
    EXPECT_TRUE(light->points.empty());
    EXPECT_TRUE(light->descriptor.empty());
  }
  Result<std::vector<KeyframeRecord>> sel = c->Keyframes(*id, true);
  ASSERT_TRUE(sel.ok());
  ASSERT_EQ(sel->size(), 1u);
  EXPECT_EQ((*sel)[0].frame, 2);
  EXPECT_EQ((*sel)[0].kind, ExtremumKind::kMax);

  // The blob (blob_codec.h): float32 centre and step per axis, then int16
  // per coordinate, -32768 for a missing one. An unselected raw extremum's
  // blob is empty; no descriptor is NULL.
  RawDb raw(db);
  std::string bytes;
  EXPECT_EQ(raw.Blob("SELECT points FROM keyframes WHERE frame = 2 AND "
                     "performance_id = " +
                         std::to_string(*id),
                     &bytes),
            SQLITE_BLOB);
  ASSERT_EQ(bytes.size(), 24u + 4 * 3 * 2);
  float head[6];
  std::memcpy(head, bytes.data(), sizeof head);
  EXPECT_EQ(head[0], 0.375f);  // x from 0 to 0.75
  std::int16_t q[12];
  std::memcpy(q, bytes.data() + 24, sizeof q);
  EXPECT_EQ(q[0], -32767);  // point 0, x: the lowest
  EXPECT_EQ(q[4], -32768);  // point 1, y (missing)
  EXPECT_EQ(q[9], 32767);   // point 3, x: the highest
  EXPECT_EQ(raw.Int("SELECT length(points) FROM keyframes WHERE frame = 3"), 0);
  EXPECT_EQ(raw.Text("SELECT kind FROM keyframes WHERE frame = 3"), "min");
  EXPECT_EQ(raw.Int("SELECT descriptor IS NULL FROM keyframes WHERE frame = 3"),
            1);

  EXPECT_EQ(c->Keyframe(999999).status().code(), Status::Code::kNotFound);
  EXPECT_EQ(c->KeyframeWithoutBlobs(999999).status().code(),
            Status::Code::kNotFound);
  // The id range covers the selected and the unselected key-frames.
  Result<std::pair<std::int64_t, std::int64_t>> range = c->KeyframeIdRange(*id);
  ASSERT_TRUE(range.ok()) << range.status().message();
  EXPECT_EQ(range->first, std::min((*all)[0].id, (*all)[1].id));
  EXPECT_EQ(range->second, std::max((*all)[0].id, (*all)[1].id));
  EXPECT_EQ(*c->KeyframeIdRange(*id + 77),
            std::make_pair(std::int64_t{0}, std::int64_t{0}));
  Result<std::vector<KeyframeRecord>> none = c->Keyframes(*id + 77, false);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

TEST(Catalog, PutOfTheSamePathReplacesEveryRow) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  auto c = MustOpen(db);
  ASSERT_TRUE(c);
  Result<std::int64_t> first = c->Put(MakeTake("/a.bvh", 6, 3));
  ASSERT_TRUE(first.ok()) << first.status().message();
  Result<std::int64_t> other = c->Put(MakeTake("/b.bvh", 6, 3));
  ASSERT_TRUE(other.ok());

  IndexedTake second = MakeTake("/a.bvh", 10, 5);
  second.keyframes.pop_back();
  second.performance.content_hash = "fedcba9876543210";
  Result<std::int64_t> again = c->Put(second);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(*again, *first);  // the path keeps its id

  RawDb raw(db);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM performances"), 2);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM performances WHERE path = '/a.bvh'"),
            1);
  EXPECT_EQ(CountFor(raw, "keyframes", *again), 1);
  EXPECT_EQ(CountFor(raw, "curves", *again), 1);
  EXPECT_EQ(c->Curve(*again)->volume_l.size(), 10u);
  EXPECT_EQ(CountFor(raw, "skeleton_points", *again), 5);
  // The other performance is untouched.
  EXPECT_EQ(CountFor(raw, "keyframes", *other), 2);
  EXPECT_EQ(CountFor(raw, "curves", *other), 1);
  EXPECT_EQ(c->Curve(*other)->volume_l.size(), 6u);
  EXPECT_EQ(CountFor(raw, "skeleton_points", *other), 3);
  // No orphans anywhere.
  for (const char* t : kPerformanceTables)
    EXPECT_EQ(raw.Int(std::string("SELECT count(*) FROM ") + t +
                      " WHERE performance_id NOT IN (SELECT id FROM "
                      "performances)"),
              0)
        << t;

  Result<PerformanceRecord> p = c->Get(*again);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->frames, 10);
  EXPECT_EQ(p->content_hash, "fedcba9876543210");
  EXPECT_EQ(p->keyframes, 1);
}

TEST(Catalog, RemoveCascades) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  auto c = MustOpen(db);
  ASSERT_TRUE(c);
  Result<std::int64_t> a = c->Put(MakeTake("/a.bvh"));
  Result<std::int64_t> b = c->Put(MakeTake("/b.bvh"));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE(c->Remove(*a).ok());

  RawDb raw(db);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM performances"), 1);
  for (const char* t : kPerformanceTables) {
    EXPECT_EQ(CountFor(raw, t, *a), 0) << t;
    EXPECT_GT(CountFor(raw, t, *b), 0) << t;
  }
  EXPECT_EQ(c->Get(*a).status().code(), Status::Code::kNotFound);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].path, "/b.bvh");
}

TEST(Catalog, GenerationGrowsOnPutAndRemove) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  Result<std::int64_t> g0 = c->Generation();
  ASSERT_TRUE(g0.ok()) << g0.status().message();
  Result<std::int64_t> id = c->Put(MakeTake("/a.bvh"));
  ASSERT_TRUE(id.ok());
  Result<std::int64_t> g1 = c->Generation();
  ASSERT_TRUE(g1.ok());
  EXPECT_GT(*g1, *g0);
  Result<std::int64_t> id2 = c->Put(MakeTake("/a.bvh"));  // a replacement
  ASSERT_TRUE(id2.ok());
  Result<std::int64_t> g2 = c->Generation();
  ASSERT_TRUE(g2.ok());
  EXPECT_GT(*g2, *g1);
  ASSERT_TRUE(c->Remove(*id2).ok());
  Result<std::int64_t> g3 = c->Generation();
  ASSERT_TRUE(g3.ok());
  EXPECT_GT(*g3, *g2);
}

TEST(Catalog, IdIsRandomStableAndGivenToOldCatalogs) {
  TempDir dir;
  std::string a_id;
  {
    auto a = MustOpen(dir.file("a.db"));
    ASSERT_TRUE(a);
    Result<std::string> id = a->Id();
    ASSERT_TRUE(id.ok()) << id.status().message();
    EXPECT_EQ(id->size(), 32u);
    EXPECT_EQ(id->find_first_not_of("0123456789abcdef"), std::string::npos)
        << *id;
    a_id = *id;
  }
  auto again = MustOpen(dir.file("a.db"), false);
  ASSERT_TRUE(again);
  EXPECT_EQ(*again->Id(), a_id);
  auto b = MustOpen(dir.file("b.db"));
  ASSERT_TRUE(b);
  EXPECT_NE(*b->Id(), a_id);
  // A catalog written before ids existed gets one when next opened.
  {
    RawDb raw(dir.file("b.db"));
    raw.Exec("DELETE FROM meta WHERE key = 'catalog_id'");
  }
  b.reset();
  auto old = MustOpen(dir.file("b.db"), true);
  ASSERT_TRUE(old);
  Result<std::string> given = old->Id();
  ASSERT_TRUE(given.ok());
  EXPECT_EQ(given->size(), 32u);
}

TEST(Catalog, PerformancesOfAndOnePerformancesDescriptors) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  Result<std::int64_t> a = c->Put(MakeTake("/a.bvh"));
  Result<std::int64_t> b = c->Put(MakeTake("/b.bvh"));
  ASSERT_TRUE(a.ok() && b.ok());
  Result<Catalog::DescriptorSet> all =
      c->Descriptors(false, kDescriptorVersion);
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->keyframe_ids.size(), 2u);  // one descriptor per take
  EXPECT_EQ(all->dim, 3);
  Result<std::vector<std::int64_t>> perfs =
      c->PerformancesOf({all->keyframe_ids[1], all->keyframe_ids[0]});
  ASSERT_TRUE(perfs.ok()) << perfs.status().message();
  EXPECT_EQ(*perfs, (std::vector<std::int64_t>{*b, *a}));
  EXPECT_EQ(c->PerformancesOf({999999}).status().code(),
            Status::Code::kNotFound);
  Result<Catalog::DescriptorSet> only_b =
      c->Descriptors(false, kDescriptorVersion, *b);
  ASSERT_TRUE(only_b.ok());
  ASSERT_EQ(only_b->keyframe_ids.size(), 1u);
  EXPECT_EQ(only_b->keyframe_ids[0], all->keyframe_ids[1]);
  EXPECT_EQ(only_b->performance_ids[0], *b);
  // int16 with a float32 scale: within max |v| / 65534.
  ASSERT_EQ(only_b->values.size(), 3u);
  EXPECT_FLOAT_EQ(only_b->values[1], -2.0f);
  EXPECT_NEAR(only_b->values[0], 1.0f, 2.0 / 65534);
  EXPECT_NEAR(only_b->values[2], 0.5f, 2.0 / 65534);
  EXPECT_TRUE(
      c->Descriptors(false, kDescriptorVersion, 424242)->keyframe_ids.empty());
}

TEST(Catalog, AReadTransactionSeesOneSnapshot) {
  TempDir dir;
  auto writer = MustOpen(dir.file("k.db"));
  auto reader = MustOpen(dir.file("k.db"), false);
  ASSERT_TRUE(reader && writer);
  ASSERT_TRUE(writer->Put(MakeTake("/a.bvh")).ok());
  ASSERT_TRUE(reader->BeginRead().ok());
  const std::int64_t g = *reader->Generation();
  ASSERT_TRUE(writer->Put(MakeTake("/b.bvh")).ok());  // WAL: not blocked
  EXPECT_EQ(*reader->Generation(), g);
  EXPECT_EQ(reader->List()->size(), 1u);
  ASSERT_TRUE(reader->EndRead().ok());
  EXPECT_GT(*reader->Generation(), g);
  EXPECT_EQ(reader->List()->size(), 2u);
}

// Regression (issue 19, 8): a web request holds one snapshot around calls
// that open their own (FindPose); BEGIN inside a transaction failed, so the
// server read the catalog twice and a commit in between could 404 an id
// the search had just returned.
TEST(Catalog, ReadScopesNestInOneSnapshot) {
  TempDir dir;
  auto writer = MustOpen(dir.file("k.db"));
  auto reader = MustOpen(dir.file("k.db"), false);
  ASSERT_TRUE(reader && writer);
  ASSERT_TRUE(writer->Put(MakeTake("/a.bvh")).ok());
  {
    Catalog::ReadScope outer(*reader);
    ASSERT_TRUE(outer.status().ok()) << outer.status().message();
    const std::int64_t g = *reader->Generation();
    {
      Catalog::ReadScope inner(*reader);
      ASSERT_TRUE(inner.status().ok()) << inner.status().message();
      ASSERT_TRUE(writer->Put(MakeTake("/b.bvh")).ok());
      EXPECT_EQ(*reader->Generation(), g);
    }
    // The inner scope's end does not end the snapshot.
    EXPECT_EQ(*reader->Generation(), g);
    EXPECT_EQ(reader->List()->size(), 1u);
  }
  EXPECT_EQ(reader->List()->size(), 2u);
  // And a scope after them begins a new transaction.
  Catalog::ReadScope again(*reader);
  EXPECT_TRUE(again.status().ok()) << again.status().message();
}

// Regression: SQLite reuses max(id) + 1 once the largest row is gone, so a
// re-indexed or pruned take's ids came back naming other key-frames.
TEST(Catalog, IdsAreNeverReused) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  Result<std::int64_t> a = c->Put(MakeTake("/a.bvh"));
  Result<std::int64_t> b = c->Put(MakeTake("/b.bvh"));
  ASSERT_TRUE(a.ok() && b.ok());
  auto max_keyframe = [&]() {
    std::int64_t m = 0;
    const std::vector<PerformanceRecord> list = c->List().value();
    for (const PerformanceRecord& p : list) {
      const std::vector<KeyframeRecord> ks = c->Keyframes(p.id, false).value();
      for (const KeyframeRecord& k : ks) m = std::max(m, k.id);
    }
    return m;
  };
  const std::int64_t b_last_keyframe = max_keyframe();
  ASSERT_TRUE(c->Remove(*b).ok());
  Result<std::int64_t> d = c->Put(MakeTake("/d.bvh"));
  ASSERT_TRUE(d.ok());
  EXPECT_GT(*d, *b);
  const std::vector<KeyframeRecord> d_keyframes =
      c->Keyframes(*d, false).value();
  ASSERT_FALSE(d_keyframes.empty());
  for (const KeyframeRecord& k : d_keyframes) EXPECT_GT(k.id, b_last_keyframe);
  // Replacing a take keeps its performance id and gives its key-frames new
  // ones.
  const std::int64_t d_last_keyframe = max_keyframe();
  Result<std::int64_t> d2 = c->Put(MakeTake("/d.bvh"));
  ASSERT_TRUE(d2.ok());
  EXPECT_EQ(*d2, *d);
  for (const KeyframeRecord& k : c->Keyframes(*d2, false).value())
    EXPECT_GT(k.id, d_last_keyframe);
  // And across reopening.
  c.reset();
  c = MustOpen(dir.file("k.db"), true);
  ASSERT_TRUE(c);
  ASSERT_TRUE(c->Remove(*d2).ok());
  Result<std::int64_t> e = c->Put(MakeTake("/e.bvh"));
  ASSERT_TRUE(e.ok());
  EXPECT_GT(*e, *d2);
}

TEST(Catalog, TouchUpdatesSizeAndMtimeOnly) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  Result<std::int64_t> id = c->Put(MakeTake("/a.bvh"));
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(c->Touch(*id, 777, 42).ok());
  Result<PerformanceRecord> p = c->Get(*id);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->size, 777);
  EXPECT_EQ(p->mtime_ns, 42);
  EXPECT_EQ(p->content_hash, "0123456789abcdef");
  EXPECT_EQ(p->keyframes, 2);
}

// A catalog holding paths that share file names and suffixes.
class FindCatalog {
 public:
  FindCatalog() {
    c_ = MustOpen(dir_.file("k.db"));
    if (!c_) return;
    for (const char* p :
         {"/arc/noh/hagoromo_pro.bvh", "/arc/kabuki/hagoromo_pro.bvh",
          "/arc/noh/take.bvh", "/arc/xnoh/take.bvh", "/arc/solo.bvh",
          "/arc/b/arc/solo.bvh"}) {
      Result<std::int64_t> id = c_->Put(MakeTake(p));
      EXPECT_TRUE(id.ok()) << id.status().message();
      ids_.push_back(id.ok() ? *id : -1);
    }
  }
  bool ok() const { return c_ && ids_.size() == 6; }
  std::int64_t id(int i) const { return ids_[i]; }
  std::vector<std::string> Paths(const std::string& spec) {
    Result<std::vector<PerformanceRecord>> r = c_->Find(spec);
    EXPECT_TRUE(r.ok()) << r.status().message();
    std::vector<std::string> out;
    if (r.ok())
      for (const auto& p : *r) out.push_back(p.path);
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  TempDir dir_;
  std::unique_ptr<Catalog> c_;
  std::vector<std::int64_t> ids_;
};

TEST(Catalog, FindById) {
  FindCatalog f;
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f.Paths(std::to_string(f.id(4))),
            std::vector<std::string>{"/arc/solo.bvh"});
  EXPECT_EQ(f.Paths(std::to_string(f.id(0))),
            std::vector<std::string>{"/arc/noh/hagoromo_pro.bvh"});
}

TEST(Catalog, FindByExactPathEvenWhenItIsAlsoASuffixOfAnother) {
  FindCatalog f;
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f.Paths("/arc/solo.bvh"),
            std::vector<std::string>{"/arc/solo.bvh"});
  EXPECT_EQ(f.Paths("/arc/noh/take.bvh"),
            std::vector<std::string>{"/arc/noh/take.bvh"});
}

TEST(Catalog, FindByUniqueFileNameOrPathSuffix) {
  FindCatalog f;
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f.Paths("noh/take.bvh"),
            std::vector<std::string>{"/arc/noh/take.bvh"});
  EXPECT_EQ(f.Paths("kabuki/hagoromo_pro.bvh"),
            std::vector<std::string>{"/arc/kabuki/hagoromo_pro.bvh"});
  EXPECT_EQ(f.Paths("b/arc/solo.bvh"),
            std::vector<std::string>{"/arc/b/arc/solo.bvh"});
  // A suffix that does not start at a component boundary, as a last resort.
  EXPECT_EQ(f.Paths("uki/hagoromo_pro.bvh"),
            std::vector<std::string>{"/arc/kabuki/hagoromo_pro.bvh"});
}

TEST(Catalog, FindAmbiguousGivesEveryCandidate) {
  FindCatalog f;
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f.Paths("hagoromo_pro.bvh"),
            (std::vector<std::string>{"/arc/kabuki/hagoromo_pro.bvh",
                                      "/arc/noh/hagoromo_pro.bvh"}));
  EXPECT_EQ(
      f.Paths("take.bvh"),
      (std::vector<std::string>{"/arc/noh/take.bvh", "/arc/xnoh/take.bvh"}));
  EXPECT_EQ(f.Paths("_pro.bvh"),
            (std::vector<std::string>{"/arc/kabuki/hagoromo_pro.bvh",
                                      "/arc/noh/hagoromo_pro.bvh"}));
}

TEST(Catalog, FindNoneGivesEmpty) {
  FindCatalog f;
  ASSERT_TRUE(f.ok());
  EXPECT_TRUE(f.Paths("nothing.bvh").empty());
  EXPECT_TRUE(f.Paths("/elsewhere/solo.bvh").empty());
  EXPECT_TRUE(f.Paths("").empty());
  EXPECT_TRUE(f.Paths("999999").empty());
}

TEST(Catalog, OpeningGarbageNamesThePathAndLeavesTheFileAlone) {
  TempDir dir;
  const std::string path = dir.file("garbage.db");
  std::string garbage;
  for (int i = 0; i < 4096; ++i)
    garbage += static_cast<char>((i * 131 + 7) & 0xff);
  WriteFile(path, garbage);
  for (bool create : {false, true}) {
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, create);
    ASSERT_FALSE(c.ok()) << "create=" << create;
    EXPECT_NE(c.status().message().find(path), std::string::npos)
        << c.status().message();
  }
  EXPECT_EQ(ReadFile(path), garbage);
}

TEST(Catalog, OpeningAShortTextFileFails) {
  TempDir dir;
  const std::string path = dir.file("notes.txt");
  WriteFile(path, "these are my notes, not a database\n");
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, true);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(path), std::string::npos)
      << c.status().message();
  EXPECT_EQ(ReadFile(path), "these are my notes, not a database\n");
}

TEST(Catalog, OpeningAMissingFileWithoutCreateIsNotFound) {
  TempDir dir;
  const std::string path = dir.file("missing.db");
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, false);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), Status::Code::kNotFound);
  EXPECT_NE(c.status().message().find(path), std::string::npos)
      << c.status().message();
  EXPECT_FALSE(fs::exists(path));
}

TEST(Catalog, CreatingInAMissingDirectoryFailsNamingThePath) {
  TempDir dir;
  const std::string path = dir.file("no/such/dir/k.db");
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, true);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(path), std::string::npos)
      << c.status().message();
}

TEST(Catalog, OpeningADirectoryFailsNamingThePath) {
  TempDir dir;
  const std::string path = dir.path().string();
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, true);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(path), std::string::npos)
      << c.status().message();
}

// Two processes opening a new catalog at once (two indexers, or a query
// while the indexer is creating it): one applies the schema while the other
// has already read user_version 0. The second must notice, not apply the
// migration again ("table performances already exists").
TEST(Catalog, ConcurrentCreationAppliesTheSchemaOnce) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  RawDb other(db);
  // The first opener switches to WAL, then migrates in a transaction.
  other.Exec("PRAGMA journal_mode = WAL");
  other.Exec("BEGIN IMMEDIATE");
  ASSERT_TRUE(internal::RegisterCodecFunctions(other.handle()).ok());
  for (const auto& m : internal::SchemaMigrations()) other.Exec(m.sql);
  other.Exec("PRAGMA user_version = " +
             std::to_string(Catalog::SchemaVersion()));
  // Not committed yet: a new connection still sees an empty version-0 file.
  Result<std::unique_ptr<Catalog>> opened = Status::Database("not run");
  std::thread opener([&] { opened = Catalog::Open(db, true); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  other.Exec("COMMIT");
  opener.join();
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  Result<std::int64_t> id = (*opened)->Put(MakeTake("/a.bvh"));
  ASSERT_TRUE(id.ok()) << id.status().message();
  EXPECT_EQ(other.Int("PRAGMA user_version"), Catalog::SchemaVersion());
}

TEST(Catalog, RefusesANewerSchemaVersion) {
  TempDir dir;
  const std::string path = dir.file("future.db");
  {
    RawDb raw(path);
    raw.Exec("CREATE TABLE performances (id INTEGER PRIMARY KEY)");
    raw.Exec("PRAGMA user_version = " +
             std::to_string(Catalog::SchemaVersion() + 1));
  }
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, true);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(path), std::string::npos)
      << c.status().message();
  EXPECT_NE(c.status().message().find("newer"), std::string::npos)
      << c.status().message();
  RawDb raw(path);
  EXPECT_EQ(raw.Int("PRAGMA user_version"), Catalog::SchemaVersion() + 1);
}

TEST(Catalog, RefusesAForeignSqliteDatabase) {
  TempDir dir;
  const std::string path = dir.file("foreign.db");
  {
    RawDb raw(path);
    raw.Exec("CREATE TABLE recipes (name TEXT)");
    raw.Exec("INSERT INTO recipes VALUES ('soup')");
  }
  for (bool create : {false, true}) {
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, create);
    ASSERT_FALSE(c.ok()) << "create=" << create;
    EXPECT_NE(c.status().message().find(path), std::string::npos)
        << c.status().message();
  }
  // Nothing of ours was added to it.
  RawDb raw(path);
  EXPECT_EQ(raw.Int("PRAGMA user_version"), 0);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE name = "
                    "'performances'"),
            0);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM recipes"), 1);
  EXPECT_EQ(raw.Text("PRAGMA journal_mode"), "delete");
}

// Issue 9, Messages: kinesphere-query on a 0-byte file wrote the schema
// into it. Reading never creates or changes a catalog; the indexer makes
// an empty file a catalog.
TEST(Catalog, RegressionReadingAnEmptyFileLeavesItEmpty) {
  TempDir dir;
  const std::string path = dir.file("empty.db");
  WriteFile(path, "");
  Result<std::unique_ptr<Catalog>> r = Catalog::Open(path, false);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(path + ": an empty file, not a "
                                             "Kinesphere catalog"),
            std::string::npos)
      << r.status().message();
  EXPECT_EQ(fs::file_size(path), 0u);
  EXPECT_FALSE(fs::exists(path + "-wal"));
  auto c = MustOpen(path, /*create=*/true);
  ASSERT_TRUE(c);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok()) << list.status().message();
  EXPECT_TRUE(list->empty());
}

// Opening for reading leaves every byte of a catalog as it was, and the
// catalog refuses writes.
TEST(Catalog, ReadingNeverWrites) {
  TempDir dir;
  const std::string path = dir.file("k.db");
  {
    auto c = MustOpen(path);
    ASSERT_TRUE(c);
    ASSERT_TRUE(c->Put(MakeTake("/a.bvh")).ok());
  }
  const std::string before = ReadFile(path);
  auto c = MustOpen(path, false);
  ASSERT_TRUE(c);
  EXPECT_FALSE(c->writable());
  EXPECT_TRUE(c->read_only_note().empty());
  EXPECT_EQ(c->List()->size(), 1u);
  EXPECT_FALSE(c->Put(MakeTake("/b.bvh")).ok());
  c.reset();
  EXPECT_EQ(ReadFile(path), before);
}

// Issue 9, fault 11: on a read-only filesystem SQLite cannot make the -shm
// file of a WAL catalog, and opening read-write failed ("unable to open
// database file"). Simulated here by a directory where the -shm file
// would go; the catalog is then read as an immutable file, and says so.
TEST(Catalog, RegressionACatalogWhoseFolderCannotBeWrittenIsRead) {
  TempDir dir;
  const std::string path = dir.file("k.db");
  {
    auto c = MustOpen(path);
    ASSERT_TRUE(c);
    ASSERT_TRUE(c->Put(MakeTake("/a.bvh")).ok());
  }
  ASSERT_FALSE(fs::exists(path + "-shm"));
  fs::create_directory(path + "-shm");
  fs::create_directory(path + "-wal");
  auto c = MustOpen(path, false);
  ASSERT_TRUE(c);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok()) << list.status().message();
  EXPECT_EQ(list->size(), 1u);
  EXPECT_FALSE(c->writable());
}

// Issue 9, Messages: --db naming a directory, a FIFO; a damaged catalog
// says so and how to recover.
TEST(Catalog, RegressionNonFilesAndDamageAreNamed) {
  TempDir dir;
  for (bool create : {false, true}) {
    Result<std::unique_ptr<Catalog>> r =
        Catalog::Open(dir.path().string(), create);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().message(),
              dir.path().string() +
                  ": is a directory, not a catalog file (give --db the path "
                  "of the catalog's file)");
  }
  const std::string fifo = dir.file("p.db");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (bool create : {false, true}) {
    Result<std::unique_ptr<Catalog>> r = Catalog::Open(fifo, create);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("is a FIFO (named pipe)"),
              std::string::npos)
        << r.status().message();
  }
  // Damage: the catalog's pages overwritten past the header.
  const std::string path = dir.file("k.db");
  {
    auto c = MustOpen(path);
    ASSERT_TRUE(c);
    for (int i = 0; i < 20; ++i)
      ASSERT_TRUE(
          c->Put(MakeTake("/t" + std::to_string(i) + ".bvh", 200)).ok());
  }
  std::string bytes = ReadFile(path);
  ASSERT_GT(bytes.size(), 8192u);
  for (std::size_t i = 4096; i < bytes.size(); i += 7) bytes[i] = '\x5a';
  WriteFile(path, bytes);
  std::string message;
  Result<std::unique_ptr<Catalog>> r = Catalog::Open(path, false);
  if (!r.ok()) {
    message = r.status().message();
  } else {
    Result<std::vector<PerformanceRecord>> list = (*r)->List();
    ASSERT_FALSE(list.ok());
    message = list.status().message();
  }
  EXPECT_NE(message.find("the catalog is damaged"), std::string::npos)
      << message;
  EXPECT_NE(message.find("integrity_check"), std::string::npos) << message;
  EXPECT_EQ(message.find("not a Kinesphere catalog"), std::string::npos)
      << message;
}

// Issue 9, fault 6: the pose index was tagged (catalog id, generation); a
// restored backup written once more had the same tag with other content.
// The state token changes with every commit and a restored copy does not
// repeat it; ids used after the backup are not handed out again.
TEST(Catalog, RegressionARestoredBackupRepeatsNeitherStateTokenNorIds) {
  TempDir dir;
  const std::string path = dir.file("k.db");
  const std::string backup = dir.file("backup.db");
  std::string token_after_backup;
  std::int64_t last_id_after_backup = 0, last_keyframe_after_backup = 0;
  {
    auto c = MustOpen(path);
    ASSERT_TRUE(c);
    const std::string t0 = *c->StateToken();
    EXPECT_EQ(t0.size(), 32u);
    ASSERT_TRUE(c->Put(MakeTake("/a.bvh")).ok());
    const std::string t1 = *c->StateToken();
    EXPECT_NE(t1, t0);
    ASSERT_TRUE(c->Touch(1, 1, 1).ok());
    EXPECT_NE(*c->StateToken(), t1);
  }
  fs::copy_file(path, backup);  // closed: the WAL is checkpointed
  {
    auto c = MustOpen(path);
    ASSERT_TRUE(c);
    Result<std::int64_t> id = c->Put(MakeTake("/b.bvh"));
    ASSERT_TRUE(id.ok());
    last_id_after_backup = *id;
    last_keyframe_after_backup = c->Keyframes(*id, false)->back().id;
    token_after_backup = *c->StateToken();
  }
  fs::copy_file(backup, path, fs::copy_options::overwrite_existing);
  auto c = MustOpen(path);
  ASSERT_TRUE(c);
  const std::int64_t generation = *c->Generation();
  Result<std::int64_t> id = c->Put(MakeTake("/c.bvh"));
  ASSERT_TRUE(id.ok());
  EXPECT_EQ(*c->Generation(), generation + 1);
  EXPECT_NE(*c->StateToken(), token_after_backup);
  EXPECT_GT(*id, last_id_after_backup);
  EXPECT_GT(c->Keyframes(*id, false)->front().id, last_keyframe_after_backup);
}

// Regression (issue 19.13): a backup moved over the catalog while the old
// file's write-ahead log was still beside it got that log's pages applied
// by SQLite (the restored 1-take catalog read back as the old one, and the
// next write folded them in). The ids file names the file it was written
// for; a log beside another file is refused, saying what to do, and the
// restored file reads as itself once the old log is gone.
TEST(Catalog, RegressionARestoredBackupBesideTheOldFilesWalIsRefused) {
  TempDir dir;
  const std::string path = dir.file("k.db");
  const std::string backup = dir.file("backup.db");
  {
    auto c = MustOpen(path);
    ASSERT_TRUE(c);
    ASSERT_TRUE(c->Put(MakeTake("/a.bvh")).ok());
  }
  fs::copy_file(path, backup);  // closed: the WAL is checkpointed
  auto live = MustOpen(path);   // an indexer still writing
  ASSERT_TRUE(live);
  ASSERT_TRUE(live->Put(MakeTake("/b.bvh")).ok());
  ASSERT_TRUE(live->Put(MakeTake("/c.bvh")).ok());
  ASSERT_GT(fs::file_size(path + "-wal"), 0u);
  // Its own log beside it (a crash, another reader) is no reason to refuse.
  EXPECT_EQ(MustOpen(path, /*create=*/false)->List()->size(), 3u);
  fs::rename(backup, path);  // the backup restored over it
  for (bool create : {true, false}) {
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(path, create);
    ASSERT_FALSE(c.ok()) << create;
    EXPECT_NE(c.status().message().find("the catalog file was replaced"),
              std::string::npos)
        << c.status().message();
    EXPECT_NE(c.status().message().find(path + "-wal"), std::string::npos);
  }
  // Still there once the old file's last connection closed; moved aside
  // as the message says, the restored file reads as itself.
  live.reset();
  ASSERT_GT(fs::file_size(path + "-wal"), 0u);
  fs::rename(path + "-wal", dir.file("old-wal"));
  fs::rename(path + "-shm", dir.file("old-shm"));
  auto restored = MustOpen(path);
  ASSERT_TRUE(restored);
  EXPECT_EQ(restored->List()->size(), 1u);
}

// Issue 9, fault 12: two indexers creating one new catalog raced; the one
// that read user_version 0 before the other committed then saw tables and
// called the file "not a Kinesphere catalog" (3 of 23 runs). Check and
// creation are one write transaction. Many processes (forked, started
// together) create one catalog, over many rounds; every one must succeed.
TEST(Catalog, RegressionManyProcessesCreatingOneCatalogAllSucceed) {
  constexpr int kRounds = 30, kProcesses = 6;
  int failures = 0;
  std::string first;
  for (int round = 0; round < kRounds; ++round) {
    TempDir dir;
    const std::string db = dir.file("k.db");
    const std::string go = dir.file("go");
    std::vector<pid_t> children;
    for (int i = 0; i < kProcesses; ++i) {
      const pid_t pid = ::fork();
      ASSERT_GE(pid, 0);
      if (pid == 0) {
        while (!fs::exists(go)) std::this_thread::yield();
        Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, true);
        if (!c.ok()) {
          WriteFile(dir.file("error" + std::to_string(i)),
                    c.status().message());
          ::_exit(1);
        }
        ::_exit(0);
      }
      children.push_back(pid);
    }
    WriteFile(go, "");
    for (pid_t pid : children) {
      int status = 0;
      ASSERT_EQ(::waitpid(pid, &status, 0), pid);
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failures;
    }
    for (int i = 0; i < kProcesses && first.empty(); ++i)
      if (fs::exists(dir.file("error" + std::to_string(i))))
        first = ReadFile(dir.file("error" + std::to_string(i)));
  }
  EXPECT_EQ(failures, 0) << failures << " of " << kRounds * kProcesses
                         << " openings failed, e.g.: " << first;
}

// A Put that fails midway (here: a key-frame without body points violates
// keyframes.points NOT NULL after the performance, skeleton and curve rows
// are written) must leave no half performance behind, and must leave a
// performance it was replacing intact.
TEST(Catalog, APutThatFailsMidwayLeavesNothingHalfDone) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  auto c = MustOpen(db);
  ASSERT_TRUE(c);
  Result<std::int64_t> old = c->Put(MakeTake("/keep.bvh"));
  ASSERT_TRUE(old.ok());
  Result<std::int64_t> gen = c->Generation();
  ASSERT_TRUE(gen.ok());

  for (const char* path : {"/new.bvh", "/keep.bvh"}) {
    IndexedTake bad = MakeTake(path, 8, 4);
    bad.keyframes.back().points.clear();
    Result<std::int64_t> r = c->Put(bad);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_NE(r.status().message().find(path), std::string::npos)
        << r.status().message();
  }

  RawDb raw(db);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM performances"), 1);
  EXPECT_EQ(raw.Int("SELECT id FROM performances WHERE path = '/keep.bvh'"),
            *old);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM keyframes"), 2);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM curves"), 1);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM skeleton_points"), 3);
  Result<std::int64_t> gen2 = c->Generation();
  ASSERT_TRUE(gen2.ok());
  EXPECT_EQ(*gen2, *gen);

  // The connection is still usable: no transaction was left open.
  Result<std::int64_t> next = c->Put(MakeTake("/new.bvh"));
  ASSERT_TRUE(next.ok()) << next.status().message();
  EXPECT_TRUE(c->Remove(*old).ok());
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].path, "/new.bvh");
}

// Another connection holding the write lock: Put waits out the busy timeout
// (5 s), then fails without writing anything, and works once the lock is
// released. Also checks that a reader sees the catalog meanwhile (WAL).
TEST(Catalog, APutBlockedByAnotherWriterFailsCleanly) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  auto c = MustOpen(db);
  ASSERT_TRUE(c);
  ASSERT_TRUE(c->Put(MakeTake("/a.bvh")).ok());
  {
    RawDb locker(db);
    locker.Exec("BEGIN IMMEDIATE");
    locker.Exec("INSERT INTO meta (key, value) VALUES ('x', 'y')");
    auto reader = MustOpen(db, false);
    ASSERT_TRUE(reader);
    Result<std::vector<PerformanceRecord>> list = reader->List();
    ASSERT_TRUE(list.ok()) << list.status().message();
    EXPECT_EQ(list->size(), 1u);
    Result<std::int64_t> r = c->Put(MakeTake("/b.bvh"));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), Status::Code::kDatabase);
    EXPECT_NE(r.status().message().find(db), std::string::npos)
        << r.status().message();
    locker.Exec("ROLLBACK");
  }
  Result<std::int64_t> r = c->Put(MakeTake("/b.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->size(), 2u);
}

// Issue 13: a catalog written by schema 3 (one row per frame of the volume
// curve, float32 points of every raw extremum and float32 descriptors) is
// migrated in place by the first writable opening (schema 5: one curve blob
// per take, points of the selected key-frames only, int16 descriptors), is
// vacuumed, and then answers every query exactly as a catalog indexed by
// this build: summary (all extrema, JSON and SVG), list, info, pose over all
// extrema, pose-of of a selected key-frame and of a raw extremum (its
// points read from the file), compare.
TEST(Catalog, RegressionASchema3CatalogMigratesInPlaceAndAnswersTheSame) {
  TempDir dir;
  fs::create_directories(dir.path() / "takes");
  for (const char* f :
       {"generated/arms_wave_noisy_120fps.bvh", "generated/arms_wave_60fps.bvh",
        "generated/arms_wave_zup_mm.bvh", "asf_amc/synth_arms.asf",
        "asf_amc/synth_arms.amc"})
    fs::copy_file(FixturePath(f),
                  dir.path() / "takes" / fs::path(f).filename());
  IngestOptions io;
  io.db_path = dir.file("new.db");
  io.paths = {dir.file("takes")};
  io.jobs = 1;
  Result<IngestReport> r = Ingest(io);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->indexed, 4);

  // The same takes as schema 3 stored them, with the same ids.
  const std::string old_db = dir.file("old.db");
  std::vector<OldTake> old;
  std::int64_t unselected = 0, selected = 0, frames = 0;
  {
    auto fresh = MustOpen(io.db_path, false);
    ASSERT_TRUE(fresh);
    Result<std::vector<PerformanceRecord>> list = fresh->List();
    ASSERT_TRUE(list.ok());
    for (const PerformanceRecord& p : *list) {
      Result<Motion> m = RereadTake(p);
      ASSERT_TRUE(m.ok()) << m.status().message();
      OldTake o;
      o.take = BuildTake(*m, io.take);
      o.take.performance = p;
      o.id = p.id;
      Result<std::vector<KeyframeRecord>> kfs = fresh->Keyframes(p.id, false);
      ASSERT_TRUE(kfs.ok());
      ASSERT_EQ(kfs->size(), o.take.keyframes.size());
      for (const KeyframeRecord& k : *kfs) {
        o.keyframe_ids.push_back(k.id);
        std::int64_t& pick = k.selected ? selected : unselected;
        if (pick == 0 && !p.descriptor_note) pick = k.id;
      }
      frames += p.frames;
      old.push_back(std::move(o));
    }
  }
  ASSERT_GT(unselected, 0);
  WriteOldCatalog(old_db, 3, old);
  {
    RawDb raw(old_db);
    raw.Exec("PRAGMA wal_checkpoint(TRUNCATE)");
    EXPECT_EQ(raw.Int("SELECT count(*) FROM volume_curve"), frames);
  }
  const auto size_of = [](const std::string& f) {
    return static_cast<std::int64_t>(fs::file_size(f));
  };
  const std::int64_t before = size_of(old_db);
  // Reading never migrates.
  EXPECT_FALSE(Catalog::Open(old_db, false).ok());
  {
    auto migrated = MustOpen(old_db, true);
    ASSERT_TRUE(migrated);
  }
  {
    RawDb raw(old_db);
    EXPECT_EQ(raw.Int("PRAGMA user_version"), Catalog::SchemaVersion());
    EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE name = "
                      "'volume_curve'"),
              0);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM curves"), 4);
    // Vacuumed: no free pages left, and the file shrank.
    EXPECT_EQ(raw.Int("PRAGMA freelist_count"), 0);
    raw.Exec("PRAGMA wal_checkpoint(TRUNCATE)");
  }
  EXPECT_LT(size_of(old_db), before);
  // The coverage is measured when a take is indexed (schema 10): a migrated
  // catalog has none until the next kinesphere-index re-indexes the take
  // (tests/ingest_test.cc). It is copied here, so that everything else is
  // compared.
  {
    RawDb raw(old_db);
    for (const OldTake& o : old) {
      const PerformanceRecord& p = o.take.performance;
      ASSERT_TRUE(p.moving_s && p.covered_s);
      char sql[200];
      std::snprintf(sql, sizeof sql,
                    "UPDATE performances SET moving_s = %.17g, covered_s = "
                    "%.17g WHERE id = %lld",
                    *p.moving_s, *p.covered_s, static_cast<long long>(o.id));
      raw.Exec(sql);
    }
  }

  // Every answer, from both catalogs.
  const auto answers = [&](const std::string& db) {
    std::ostringstream out;
    ListOptions lo;
    lo.db_path = db;
    lo.format = OutputFormat::kJson;
    EXPECT_TRUE(RunList(lo, out).ok());
    for (const OldTake& o : old) {
      SummaryOptions so;
      so.db_path = db;
      so.performance = std::to_string(o.id);
      so.all = true;
      so.format = OutputFormat::kJson;
      so.svg_path = db + ".svg";
      so.svg_max_keyframes = 0;
      Status st = RunSummary(so, out);
      EXPECT_TRUE(st.ok()) << st.message();
      out << ReadFile(so.svg_path);
      InfoOptions in;
      in.db_path = db;
      in.target = std::to_string(o.id);
      in.format = OutputFormat::kJson;
      st = RunInfo(in, out);
      EXPECT_TRUE(st.ok()) << st.message();
    }
    for (std::int64_t kf : {selected, unselected}) {
      PoseOfOptions po;
      po.db_path = db;
      po.keyframe = kf;
      Status st = RunPoseOf(po, out);
      EXPECT_TRUE(st.ok()) << st.message();
      PoseQueryOptions q;
      q.db_path = db;
      q.keyframe = kf;
      q.all_extrema = true;
      q.n = 10;
      // A migrated catalog has no take means until kinesphere-index
      // re-indexes its takes (Ingest.TakesWithoutMotionRowsAreReindexed...):
      // both compared uncentred.
      q.uncentred = true;
      st = RunPose(q, OutputFormat::kJson, out);
      EXPECT_TRUE(st.ok()) << st.message();
    }
    CompareQueryOptions co;
    co.db_path = db;
    co.a = std::to_string(old[0].id);
    co.b = std::to_string(old[1].id);
    Status st = RunCompare(co, OutputFormat::kJson, out);
    EXPECT_TRUE(st.ok()) << st.message();
    return out.str();
  };
  const std::string want = answers(io.db_path);
  const std::string got = answers(old_db);
  EXPECT_GT(want.size(), 10000u);
  EXPECT_EQ(got, want);
}

EncodedTake MustEncode(IndexedTake t) {
  Result<EncodedTake> e = Catalog::Encode(std::move(t));
  EXPECT_TRUE(e.ok()) << e.status().message();
  return e.ok() ? std::move(e).value() : EncodedTake();
}

// The indexer's writer commits several takes at once: ids in order, the
// generation one step per take, and a batch that fails part way writes none.
TEST(Catalog, PutBatchWritesEveryTakeInOneTransactionOrNone) {
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  Result<std::int64_t> gen = c->Generation();
  ASSERT_TRUE(gen.ok());
  const EncodedTake a = MustEncode(MakeTake("/a.bvh")),
                    b = MustEncode(MakeTake("/b.bvh", 8, 4)),
                    d = MustEncode(MakeTake("/d.bvh"));
  Result<std::vector<std::int64_t>> ids = c->PutBatch({&a, &b, &d});
  ASSERT_TRUE(ids.ok()) << ids.status().message();
  ASSERT_EQ(ids->size(), 3u);
  EXPECT_LT((*ids)[0], (*ids)[1]);
  EXPECT_LT((*ids)[1], (*ids)[2]);
  EXPECT_EQ(c->Get((*ids)[1])->path, "/b.bvh");
  EXPECT_EQ(c->Curve((*ids)[1])->volume_l.size(), 8u);
  EXPECT_EQ(*c->Generation(), *gen + 3);
  // The database refuses the second take of a batch (a trigger stands in
  // for a full disk): the first is not there either.
  {
    RawDb raw(dir.file("k.db"));
    raw.Exec(
        "CREATE TRIGGER refuse BEFORE INSERT ON performances WHEN "
        "NEW.path = '/e.bvh' BEGIN SELECT RAISE(ABORT, 'refused'); END");
  }
  const EncodedTake f = MustEncode(MakeTake("/f.bvh")),
                    e = MustEncode(MakeTake("/e.bvh"));
  Result<std::vector<std::int64_t>> failed = c->PutBatch({&f, &e});
  ASSERT_FALSE(failed.ok());
  EXPECT_NE(failed.status().message().find("/e.bvh"), std::string::npos)
      << failed.status().message();
  EXPECT_EQ(c->List()->size(), 3u);  // /f.bvh is not there either
  EXPECT_EQ(*c->Generation(), *gen + 3);
}

// The indexer's catalog checkpoints on a thread of its own: every take is
// there after the close, and the close leaves no WAL behind.
TEST(Catalog, CheckpointInBackgroundKeepsEveryTakeAndClosesWithoutAWal) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  {
    auto c = MustOpen(db);
    ASSERT_TRUE(c);
    c->CheckpointInBackground();
    c->CheckpointInBackground();  // once is enough; twice is harmless
    for (int b = 0; b < 8; ++b) {
      std::vector<EncodedTake> takes;
      for (int t = 0; t < 16; ++t)
        takes.push_back(MustEncode(MakeTake(
            "/t" + std::to_string(b) + "_" + std::to_string(t) + ".bvh", 2000,
            20)));
      std::vector<const EncodedTake*> ptrs;
      for (const EncodedTake& t : takes) ptrs.push_back(&t);
      ASSERT_TRUE(c->PutBatch(ptrs).ok());
    }
  }
  EXPECT_FALSE(std::filesystem::exists(db + "-wal"));
  auto c = MustOpen(db, /*create=*/false);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->List()->size(), 128u);
}

// Encoding is where a take without points is refused, before any write.
TEST(Catalog, EncodeRefusesAKeyframeWithoutPointsNamingTheFrame) {
  IndexedTake bad = MakeTake("/e.bvh");
  bad.keyframes.front().points.clear();
  Result<EncodedTake> e = Catalog::Encode(bad);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("/e.bvh: key-frame at frame " +
                                      std::to_string(bad.keyframes[0].frame)),
            std::string::npos)
      << e.status().message();
  TempDir dir;
  auto c = MustOpen(dir.file("k.db"));
  ASSERT_TRUE(c);
  EXPECT_FALSE(c->Put(bad).ok());
  EXPECT_TRUE(c->List()->empty());
}

// The ids file recorded the id of the last Put, so re-indexing an old path
// wrote a smaller number than ids already handed out (a restored backup
// could then have handed those out again): it records the largest.
TEST(Catalog, RegressionTheIdsFileKeepsTheLargestPerformanceId) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  auto c = MustOpen(db);
  ASSERT_TRUE(c);
  Result<std::int64_t> a = c->Put(MakeTake("/a.bvh"));
  Result<std::int64_t> b = c->Put(MakeTake("/b.bvh"));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_LT(*a, *b);
  ASSERT_TRUE(c->Put(MakeTake("/a.bvh")).ok());  // keeps id *a
  const std::string ids = ReadFile(Catalog::IdsFilePath(db));
  EXPECT_NE(ids.find("performances " + std::to_string(*b) + "\n"),
            std::string::npos)
      << ids;
}

// Reads go through the connection's cached prepared statements: reads
// nested in another's loop work, again on the kept statements; a statement
// is reset when given back (no read transaction is kept open: a writer's
// commit is seen by the next read); and the light reads agree with the
// full ones.
TEST(Catalog, CachedStatementsNestReadAfreshAndAgree) {
  TempDir dir;
  const std::string db = dir.file("c.db");
  auto w = MustOpen(db);
  ASSERT_NE(w, nullptr);
  Result<std::int64_t> a = w->Put(MakeTake("/archive/a.bvh"));
  Result<std::int64_t> b = w->Put(MakeTake("/archive/b.bvh"));
  ASSERT_TRUE(a.ok() && b.ok());
  auto r = MustOpen(db, false);
  ASSERT_NE(r, nullptr);
  // Find reads each candidate with Get inside its own listing; twice, so
  // that the second runs on the kept statements.
  for (int round = 0; round < 2; ++round) {
    Result<std::vector<PerformanceRecord>> found = r->Find("a.bvh");
    ASSERT_TRUE(found.ok()) << found.status().message();
    ASSERT_EQ(found->size(), 1u);
    EXPECT_EQ(found->front().id, *a);
    EXPECT_EQ(found->front().keyframes, 2);
  }
  Result<PerformanceRecord> full = r->Get(*b);
  Result<PerformanceRecord> light = r->GetWithoutCounts(*b);
  ASSERT_TRUE(full.ok() && light.ok());
  EXPECT_EQ(light->path, full->path);
  EXPECT_EQ(light->content_hash, full->content_hash);
  EXPECT_EQ(light->warnings, full->warnings);
  EXPECT_EQ(light->descriptor_note, full->descriptor_note);
  EXPECT_EQ(light->descriptor_version, full->descriptor_version);
  EXPECT_EQ(full->keyframes, 2);
  EXPECT_EQ(light->keyframes, 0);
  EXPECT_EQ(r->GetWithoutCounts(*b + 100).status().code(),
            Status::Code::kNotFound);
  EXPECT_EQ(*r->IdOfPath("/archive/b.bvh"), *b);
  EXPECT_EQ(*r->IdOfPath("/archive/none.bvh"), 0);
  EXPECT_EQ(*r->IdOfPath("b.bvh"), 0);  // exactly the path, no suffixes
  // A commit after those reads is seen at once.
  const std::int64_t before = *r->Generation();
  ASSERT_TRUE(w->Put(MakeTake("/archive/c.bvh")).ok());
  EXPECT_EQ(*r->Generation(), before + 1);
  EXPECT_EQ(r->List()->size(), 3u);
  {
    Catalog::ReadScope snap(*r);
    ASSERT_TRUE(snap.status().ok());
    ASSERT_TRUE(w->Put(MakeTake("/archive/d.bvh")).ok());
    EXPECT_EQ(r->List()->size(), 3u);  // the snapshot holds
  }
  EXPECT_EQ(r->List()->size(), 4u);
}

// KeyframeStamps changes for a performance exactly when its key-frames do.
TEST(Catalog, KeyframeStampsChangeWithTheKeyframes) {
  TempDir dir;
  auto c = MustOpen(dir.file("c.db"));
  ASSERT_NE(c, nullptr);
  Result<std::int64_t> a = c->Put(MakeTake("/archive/a.bvh"));
  Result<std::int64_t> b = c->Put(MakeTake("/archive/b.bvh"));
  ASSERT_TRUE(a.ok() && b.ok());
  const auto stamps = [&] {
    Result<std::vector<Catalog::KeyframeStamp>> s = c->KeyframeStamps();
    EXPECT_TRUE(s.ok()) << s.status().message();
    return s.ok() ? *s : std::vector<Catalog::KeyframeStamp>();
  };
  const std::vector<Catalog::KeyframeStamp> first = stamps();
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(first[0].performance_id, *a);
  EXPECT_LT(first[0].first_keyframe_id, first[0].last_keyframe_id);
  EXPECT_LT(first[0].last_keyframe_id, first[1].first_keyframe_id);
  ASSERT_TRUE(c->Touch(*a, 1, 2).ok());  // the file record only
  EXPECT_EQ(stamps(), first);
  ASSERT_TRUE(c->Put(MakeTake("/archive/a.bvh")).ok());  // re-indexed
  const std::vector<Catalog::KeyframeStamp> second = stamps();
  ASSERT_EQ(second.size(), 2u);
  EXPECT_EQ(second[0].performance_id, *a);  // the same id, new key-frames
  EXPECT_NE(second[0], first[0]);
  EXPECT_GT(second[0].first_keyframe_id, first[1].last_keyframe_id);
  EXPECT_EQ(second[1], first[1]);
  ASSERT_TRUE(c->Remove(*b).ok());
  ASSERT_EQ(stamps().size(), 1u);
}

}  // namespace
}  // namespace kinesphere
