// Ingest: motion files -> catalog rows (src/ingest/ingest.cc), on synthetic
// takes with analytically known volume extrema and on the real data.
#include "kinesphere/ingest.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_track.h"
#include "raw_db.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using ::kinesphere::synth::SynthesizeBvh;
using ::kinesphere::synth::SynthMaxima;
using ::kinesphere::synth::SynthMinima;
using ::kinesphere::synth::SynthOptions;
using ::kinesphere::testing::FixturePath;
using ::kinesphere::testing::ReadFile;
using ::kinesphere::testing::RowsFor;
using ::kinesphere::testing::TempDir;
using ::kinesphere::testing::TotalRows;
using ::kinesphere::testing::WriteFile;

SynthOptions Synth(int period = 60, std::uint32_t seed = 1) {
  SynthOptions o;
  o.frames = 240;
  o.fps = 60;
  o.period_frames = period;
  o.seed = seed;
  return o;
}

std::string Canonical(const std::string& p) {
  return fs::weakly_canonical(p).lexically_normal().string();
}

// Writes a synthetic take; returns its absolute path.
std::string WriteTake(const fs::path& dir, const std::string& name,
                      const SynthOptions& o) {
  fs::create_directories((dir / name).parent_path());
  const std::string path = (dir / name).string();
  WriteFile(path, SynthesizeBvh(o));
  return Canonical(path);
}

std::int64_t StatMtimeNs(const std::string& path) {
  struct stat st;
  EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
  return static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 +
         st.st_mtim.tv_nsec;
}

void ShiftMtime(const std::string& path, int seconds) {
  fs::last_write_time(
      path, fs::last_write_time(path) + std::chrono::seconds(seconds));
}

IngestReport MustIngest(const IngestOptions& o) {
  Result<IngestReport> r = Ingest(o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return {};
  IngestReport rep = *r;
  EXPECT_EQ(rep.indexed + rep.unchanged + rep.failed, rep.files)
      << SummaryLine(rep);
  return rep;
}

IngestOptions Options(const std::string& db, std::vector<std::string> paths,
                      int jobs = 2) {
  IngestOptions o;
  o.db_path = db;
  o.paths = std::move(paths);
  o.jobs = jobs;
  return o;
}

std::unique_ptr<Catalog> OpenDb(const std::string& db) {
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, false);
  EXPECT_TRUE(c.ok()) << c.status().message();
  return c.ok() ? std::move(c).value() : nullptr;
}

// The performance stored for `path`, or id 0.
PerformanceRecord ByPath(Catalog& c, const std::string& path) {
  Result<std::vector<PerformanceRecord>> list = c.List();
  EXPECT_TRUE(list.ok());
  if (list.ok())
    for (const auto& p : *list)
      if (p.path == path) return p;
  return {};
}

// The performance stored for `path` in the catalog `db`, or id 0.
PerformanceRecord Stored(const std::string& db, const std::string& path) {
  auto c = OpenDb(db);
  return c ? ByPath(*c, path) : PerformanceRecord{};
}

std::vector<int> FramesOfKind(const std::vector<KeyframeRecord>& ks,
                              ExtremumKind kind) {
  std::vector<int> out;
  for (const auto& k : ks)
    if (k.kind == kind) out.push_back(k.frame);
  return out;
}

bool Contains(const std::vector<int>& haystack,
              const std::vector<int>& needles) {
  for (int n : needles)
    if (std::find(haystack.begin(), haystack.end(), n) == haystack.end())
      return false;
  return true;
}

// Three synthetic takes with different periods.
struct Archive {
  TempDir dir;
  std::string db;
  std::vector<std::string> files;
  std::vector<SynthOptions> synth;
  Archive() {
    db = dir.file("k.db");
    fs::create_directories(dir.path() / "takes");
    const int periods[] = {60, 40, 80};
    const char* names[] = {"a.bvh", "noh/b.bvh", "noh/deep/c.bvh"};
    for (int i = 0; i < 3; ++i) {
      synth.push_back(Synth(periods[i]));
      files.push_back(WriteTake(dir.path() / "takes", names[i], synth.back()));
    }
  }
  std::string folder() const { return (dir.path() / "takes").string(); }
};

TEST(Ingest, IndexesAFolderWithTheAnalyticExtrema) {
  Archive a;
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.files, 3);
  EXPECT_EQ(r.indexed, 3);
  EXPECT_EQ(r.unchanged, 0);
  EXPECT_EQ(r.failed, 0);
  EXPECT_EQ(r.pruned, 0);
  EXPECT_TRUE(r.failures.empty());
  EXPECT_EQ(r.frames, 3 * 240);
  std::int64_t bytes = 0;
  for (const auto& f : a.files) bytes += fs::file_size(f);
  EXPECT_EQ(r.bytes, bytes);
  EXPECT_NE(SummaryLine(r).find("indexed 3, unchanged 0, failed 0"),
            std::string::npos)
      << SummaryLine(r);

  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 3u);
  for (std::size_t i = 0; i < a.files.size(); ++i) {
    SCOPED_TRACE(a.files[i]);
    PerformanceRecord p = ByPath(*c, a.files[i]);
    ASSERT_GT(p.id, 0);
    EXPECT_EQ(p.format, "bvh");
    EXPECT_EQ(p.frames, 240);
    EXPECT_NEAR(p.fps, 60, 1e-3);
    EXPECT_EQ(p.unit, "cm");
    EXPECT_EQ(p.up, "y");
    EXPECT_EQ(p.hull, "prism");
    EXPECT_EQ(p.selection, "default v3");
    EXPECT_EQ(p.size, static_cast<std::int64_t>(fs::file_size(a.files[i])));
    EXPECT_EQ(p.mtime_ns, StatMtimeNs(a.files[i]));
    EXPECT_EQ(p.content_hash.size(), 16u);
    Result<VolumeCurve> curve = c->Curve(p.id);
    ASSERT_TRUE(curve.ok());
    EXPECT_EQ(curve->volume_l.size(), 240u);
    Result<std::vector<SkeletonPoint>> sk = c->Skeleton(p.id);
    ASSERT_TRUE(sk.ok());
    EXPECT_EQ(static_cast<int>(sk->size()), p.points);

    const std::vector<int> maxima = SynthMaxima(a.synth[i]);
    const std::vector<int> minima = SynthMinima(a.synth[i]);
    ASSERT_FALSE(maxima.empty());
    ASSERT_FALSE(minima.empty());
    Result<std::vector<KeyframeRecord>> all = c->Keyframes(p.id, false);
    ASSERT_TRUE(all.ok());
    EXPECT_TRUE(Contains(FramesOfKind(*all, ExtremumKind::kMax), maxima))
        << ::testing::PrintToString(FramesOfKind(*all, ExtremumKind::kMax));
    EXPECT_TRUE(Contains(FramesOfKind(*all, ExtremumKind::kMin), minima))
        << ::testing::PrintToString(FramesOfKind(*all, ExtremumKind::kMin));
    EXPECT_EQ(p.keyframes, static_cast<int>(all->size()));
    Result<std::vector<KeyframeRecord>> sel = c->Keyframes(p.id, true);
    ASSERT_TRUE(sel.ok());
    EXPECT_TRUE(Contains(FramesOfKind(*sel, ExtremumKind::kMax), maxima))
        << ::testing::PrintToString(FramesOfKind(*sel, ExtremumKind::kMax));
    EXPECT_TRUE(Contains(FramesOfKind(*sel, ExtremumKind::kMin), minima))
        << ::testing::PrintToString(FramesOfKind(*sel, ExtremumKind::kMin));
    EXPECT_EQ(p.selected_keyframes, static_cast<int>(sel->size()));
    // The catalog keeps the points of selected key-frames; the others are
    // read from the file.
    std::vector<KeyframeRecord> filled = *all;
    ASSERT_TRUE(FillKeyframePoints(p, &filled).ok());
    for (const auto& k : filled) {
      EXPECT_DOUBLE_EQ(k.time_s, k.frame / p.fps);
      // The curve is stored as float32.
      EXPECT_NEAR(k.volume_l, curve->volume_l[k.frame],
                  1e-7 * std::abs(k.volume_l));
      EXPECT_EQ(k.points.size(), 3u * p.points);
      EXPECT_NEAR(k.height_m, 1.6, 0.01);  // head end at 160 cm
    }
  }
}

TEST(Ingest, ReRunningChangesNothingAndParsesNothing) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  std::int64_t gen0;
  {
    auto c = OpenDb(a.db);
    ASSERT_TRUE(c);
    gen0 = *c->Generation();
  }
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.files, 3);
  EXPECT_EQ(r.indexed, 0);
  EXPECT_EQ(r.unchanged, 3);
  EXPECT_EQ(r.failed, 0);
  EXPECT_EQ(r.frames, 0);
  EXPECT_NE(SummaryLine(r).find("nothing changed"), std::string::npos)
      << SummaryLine(r);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  EXPECT_EQ(*c->Generation(), gen0);
}

TEST(Ingest, TouchedButIdenticalFileIsUnchangedAndItsMtimeUpdated) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::int64_t id = Stored(a.db, a.files[1]).id;
  ShiftMtime(a.files[1], 10);
  const std::int64_t mtime = StatMtimeNs(a.files[1]);
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.indexed, 0);
  EXPECT_EQ(r.unchanged, 3);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  PerformanceRecord p = ByPath(*c, a.files[1]);
  EXPECT_EQ(p.id, id);
  EXPECT_EQ(p.mtime_ns, mtime);
  // The next run skips it by size and mtime again.
  IngestReport r2 = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r2.unchanged, 3);
}

TEST(Ingest, ChangedContentIsReindexedAndTheOldRowsReplaced) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::int64_t old_id = Stored(a.db, a.files[0]).id;
  ASSERT_GT(RowsFor(a.db, old_id), 0);
  std::int64_t old_max_keyframe = 0;
  {
    auto c = OpenDb(a.db);
    ASSERT_TRUE(c);
    Result<std::vector<PerformanceRecord>> list = c->List();
    ASSERT_TRUE(list.ok());
    for (const PerformanceRecord& q : *list) {
      Result<std::vector<KeyframeRecord>> ks = c->Keyframes(q.id, false);
      ASSERT_TRUE(ks.ok());
      for (const KeyframeRecord& k : *ks)
        old_max_keyframe = std::max(old_max_keyframe, k.id);
    }
  }
  SynthOptions changed = Synth(120);
  WriteFile(a.files[0], SynthesizeBvh(changed));
  ShiftMtime(a.files[0], 10);  // whatever the file system's mtime granularity
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.indexed, 1);
  EXPECT_EQ(r.unchanged, 2);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  PerformanceRecord p = ByPath(*c, a.files[0]);
  // The performance keeps its id (issue 11); its rows are the new take's.
  EXPECT_EQ(p.id, old_id);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->size(), 3u);
  std::int64_t listed_rows = 0;
  for (const PerformanceRecord& q : *list) listed_rows += RowsFor(a.db, q.id);
  EXPECT_EQ(listed_rows, TotalRows(a.db));
  Result<VolumeCurve> curve = c->Curve(p.id);
  ASSERT_TRUE(curve.ok());
  EXPECT_EQ(curve->volume_l.size(), static_cast<std::size_t>(changed.frames));
  Result<std::vector<KeyframeRecord>> ks = c->Keyframes(p.id, false);
  ASSERT_TRUE(ks.ok());
  EXPECT_TRUE(
      Contains(FramesOfKind(*ks, ExtremumKind::kMax), SynthMaxima(changed)));
  EXPECT_TRUE(
      Contains(FramesOfKind(*ks, ExtremumKind::kMin), SynthMinima(changed)));
  EXPECT_FALSE(Contains(FramesOfKind(*ks, ExtremumKind::kMax), {75}));
  // Key-frame ids are new, never reused.
  for (const KeyframeRecord& k : *ks) EXPECT_GT(k.id, old_max_keyframe);
}

// Issue 11: a performance keeps its id for as long as its path is in the
// catalog: across --force, other options and a descriptor-version
// re-index (a --force run used to renumber every take).
TEST(Ingest, IdsAreStableAcrossReindexing) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  std::map<std::string, std::int64_t> ids;
  for (const std::string& f : a.files) ids[f] = Stored(a.db, f).id;
  auto same_ids = [&](const char* when) {
    for (const std::string& f : a.files)
      EXPECT_EQ(Stored(a.db, f).id, ids[f]) << f << " after " << when;
  };
  IngestOptions force = Options(a.db, {a.folder()});
  force.force = true;
  EXPECT_EQ(MustIngest(force).indexed, 3);
  same_ids("--force");
  IngestOptions unit = Options(a.db, {a.folder()});
  unit.read.unit = Unit::kMetre;
  EXPECT_EQ(MustIngest(unit).indexed, 3);
  same_ids("--unit m");
  EXPECT_EQ(MustIngest(Options(a.db, {a.folder()})).indexed, 3);
  same_ids("no unit again");
  {
    testing::RawDb raw(a.db);
    raw.Exec("UPDATE performances SET descriptor_version = 1");
  }
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.descriptors_upgraded, 3);
  same_ids("a descriptor-version re-index");
  // A new take gets an id never given before.
  const std::string d = WriteTake(a.dir.path() / "takes", "d.bvh", Synth(50));
  MustIngest(Options(a.db, {a.folder()}));
  for (const auto& [f, id] : ids) EXPECT_GT(Stored(a.db, d).id, id);
}

// Issue 21: a catalog indexed before the 10 fps rows were stored (schema 9)
// gets them on the next run, which re-indexes those takes and says so; the
// run after that has nothing to do.
TEST(Ingest, TakesWithoutMotionRowsAreReindexedAndTheRunSaysSo) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  {
    testing::RawDb raw(a.db);
    raw.Exec("DELETE FROM take_motion");
  }
  IngestOptions dry = Options(a.db, {a.folder()});
  dry.dry_run = true;
  IngestReport plan = MustIngest(dry);
  ASSERT_EQ(plan.plan.size(), 3u);
  EXPECT_NE(plan.plan[0].find("(no 10 fps movement rows yet)"),
            std::string::npos)
      << plan.plan[0];
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.indexed, 3);
  EXPECT_EQ(r.motion_rows_added, 3);
  EXPECT_NE(
      SummaryLine(r).find("3 re-indexed to add their 10 fps movement rows"),
      std::string::npos)
      << SummaryLine(r);
  auto c = Catalog::Open(a.db, false);
  ASSERT_TRUE(c.ok());
  const std::int64_t id = Stored(a.db, a.files[0]).id;
  Result<PoseTrack> t = (*c)->Track(id);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->step, RowStep(a.synth[0].fps));
  EXPECT_EQ(t->size(), static_cast<std::size_t>(
                           (a.synth[0].frames + t->step - 1) / t->step));
  EXPECT_EQ(t->mean.size(), static_cast<std::size_t>(kDescriptorDim));
  EXPECT_EQ(*(*c)->PerformancesWithoutMeans(kDescriptorVersion), 0);
  EXPECT_EQ(MustIngest(Options(a.db, {a.folder()})).unchanged, 3);
}

// Issue 11: a file that disappears while a file with its content appears at
// another path is a move: the new path takes over the id, the old entry is
// gone, and the summary line says so.
TEST(Ingest, AMovedFileKeepsItsId) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::int64_t id = Stored(a.db, a.files[1]).id;
  const std::string moved = (a.dir.path() / "takes" / "moved_b.bvh").string();
  fs::rename(a.files[1], moved);
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.indexed, 1);
  ASSERT_EQ(r.moved.size(), 1u);
  EXPECT_EQ(r.moved[0], a.files[1] + " -> " + moved);
  EXPECT_NE(SummaryLine(r).find("1 moved, keeping its id (" + a.files[1] +
                                " -> " + moved + ")"),
            std::string::npos)
      << SummaryLine(r);
  EXPECT_EQ(Stored(a.db, moved).id, id);
  EXPECT_EQ(Stored(a.db, a.files[1]).id, 0);  // no entry at the old path
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->List()->size(), 3u);
  // A copy whose original is still there is not a move.
  const std::string copy = (a.dir.path() / "takes" / "copy_a.bvh").string();
  fs::copy_file(a.files[0], copy);
  r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_TRUE(r.moved.empty());
  EXPECT_NE(Stored(a.db, copy).id, Stored(a.db, a.files[0]).id);
}

// The manifest of the archive (issue 11): a glob row, a file row that
// overrides it, a bad line and a row that matches nothing.
constexpr const char* kManifest =
    "path,performer,piece,style,tags\n"
    "noh/**/*.bvh,,,Noh,\n"
    "noh/b.bvh,Kanze,Hagoromo,,solo;mask\n"
    "\"broken,line\n"
    "missing.bvh,Nobody,,,\n";

std::string Joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

TEST(Ingest, AManifestDescribesTheTakesAndWarnsNamingItsLines) {
  Archive a;
  const std::string manifest =
      (a.dir.path() / "takes" / "kinesphere.csv").string();
  WriteFile(manifest, kManifest);
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.failed, 0);  // a manifest never fails the run
  EXPECT_EQ(r.manifests, 1);
  EXPECT_EQ(r.takes_with_metadata, 2);
  const std::string w = Joined(r.manifest_warnings);
  ASSERT_EQ(r.manifest_warnings.size(), 2u) << w;
  EXPECT_NE(w.find(Canonical(manifest) + ":4: a quoted field is never closed"),
            std::string::npos)
      << w;
  EXPECT_NE(w.find(Canonical(manifest) + ":5: 'missing.bvh' matches no take"),
            std::string::npos)
      << w;
  EXPECT_NE(SummaryLine(r).find("metadata from 1 manifest: 2 takes described"),
            std::string::npos)
      << SummaryLine(r);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  const std::int64_t b = Stored(a.db, a.files[1]).id;
  EXPECT_EQ(*c->MetadataOf(b), (Metadata{{"performer", "Kanze"},
                                         {"piece", "Hagoromo"},
                                         {"style", "Noh"},
                                         {"tags", "solo;mask"}}));
  EXPECT_EQ(*c->MetadataOf(Stored(a.db, a.files[2]).id),
            (Metadata{{"style", "Noh"}}));
  EXPECT_TRUE(c->MetadataOf(Stored(a.db, a.files[0]).id)->empty());

  // Re-indexing with --force keeps ids and metadata.
  IngestOptions force = Options(a.db, {a.folder()});
  force.force = true;
  r = MustIngest(force);
  EXPECT_EQ(r.indexed, 3);
  EXPECT_EQ(r.metadata_changed, 0);
  EXPECT_EQ(Stored(a.db, a.files[1]).id, b);
  EXPECT_EQ(c->MetadataOf(b)->at("performer"), "Kanze");

  // An edited manifest is read again, though no take changed.
  WriteFile(manifest,
            "path,performer,style\nnoh/**/*.bvh,,Noh\nnoh/b.bvh,Umewaka,\n");
  r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.indexed, 0);
  EXPECT_EQ(r.metadata_changed, 1);
  EXPECT_TRUE(r.manifest_warnings.empty()) << Joined(r.manifest_warnings);
  EXPECT_EQ(*c->MetadataOf(b),
            (Metadata{{"performer", "Umewaka"}, {"style", "Noh"}}));

  // A moved take keeps its id and its metadata.
  const std::string moved = (a.dir.path() / "takes" / "b_moved.bvh").string();
  fs::rename(a.files[1], moved);
  r = MustIngest(Options(a.db, {a.folder()}));
  ASSERT_EQ(r.moved.size(), 1u);
  EXPECT_EQ(Stored(a.db, moved).id, b);
  EXPECT_EQ(c->MetadataOf(b)->at("performer"), "Umewaka");
  ASSERT_EQ(r.manifest_warnings.size(), 1u);  // the old row is stale
  EXPECT_NE(r.manifest_warnings[0].find(":3: 'noh/b.bvh' matches no take"),
            std::string::npos);

  // A dry run reports and changes nothing.
  WriteFile(manifest, "path,style\n*.bvh,Folk\n");
  IngestOptions dry = Options(a.db, {a.folder()});
  dry.dry_run = true;
  r = MustIngest(dry);
  EXPECT_EQ(r.metadata_changed, 3);
  EXPECT_NE(Joined(r.plan).find("metadata " + Canonical(moved)),
            std::string::npos)
      << Joined(r.plan);
  EXPECT_EQ(c->MetadataOf(b)->at("performer"), "Umewaka");
}

TEST(Ingest, AGivenManifestWithAbsolutePathsWinsOverTheFolders) {
  Archive a;
  WriteFile((a.dir.path() / "takes" / "kinesphere.csv").string(),
            "path,style\n*.bvh,Noh\n");
  const std::string extra = a.dir.file("extra.csv");
  WriteFile(extra, "path,style,date\n" + a.files[0] + ",Folk,1998-05-01\n");
  IngestOptions o = Options(a.db, {a.folder()});
  o.metadata = {extra};
  IngestReport r = MustIngest(o);
  EXPECT_EQ(r.manifests, 2);
  EXPECT_TRUE(r.manifest_warnings.empty()) << Joined(r.manifest_warnings);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  EXPECT_EQ(*c->MetadataOf(Stored(a.db, a.files[0]).id),
            (Metadata{{"date", "1998-05-01"}, {"style", "Folk"}}));
  // A run without --metadata keeps what extra.csv gave.
  r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.metadata_changed, 0);
  EXPECT_EQ(c->MetadataOf(Stored(a.db, a.files[0]).id)->at("style"), "Folk");
}

TEST(Ingest, ForceReindexesEverything) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  IngestOptions o = Options(a.db, {a.folder()});
  o.force = true;
  IngestReport r = MustIngest(o);
  EXPECT_EQ(r.indexed, 3);
  EXPECT_EQ(r.unchanged, 0);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->List()->size(), 3u);
}

TEST(Ingest, ChangedSettingsReindex) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  IngestOptions raw = Options(a.db, {a.folder()});
  raw.take.raw = true;
  IngestReport r = MustIngest(raw);
  EXPECT_EQ(r.indexed, 3);
  {
    auto c = OpenDb(a.db);
    ASSERT_TRUE(c);
    PerformanceRecord p = ByPath(*c, a.files[0]);
    EXPECT_EQ(p.selection, "raw v3");
    EXPECT_EQ(p.selected_keyframes, p.keyframes);
  }
  EXPECT_EQ(MustIngest(raw).unchanged, 3);
  IngestOptions hull = Options(a.db, {a.folder()});
  hull.take.hull = HullKind::k3d;
  EXPECT_EQ(MustIngest(hull).indexed, 3);
  IngestOptions unit = Options(a.db, {a.folder()});
  unit.take.hull = HullKind::k3d;
  unit.read.unit = Unit::kCentimetre;
  EXPECT_EQ(MustIngest(unit).indexed, 3);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  PerformanceRecord p = ByPath(*c, a.files[0]);
  EXPECT_EQ(p.hull, "3d");
  EXPECT_EQ(p.unit_source, "user");
}

// Issue 22.4: takes whose key-frames were selected before the coverage step
// (stored selection "default", no coverage) are re-indexed by the next run,
// which says why (and the dry run before it); then they are unchanged.
TEST(Ingest, AnOlderSelectionIsReindexedAndSaysWhy) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  {
    testing::RawDb raw(a.db);
    raw.Exec(
        "UPDATE performances SET selection = 'default', moving_s = NULL, "
        "covered_s = NULL");
    // v2: before volume spikes were left out.
    raw.Exec(
        "UPDATE performances SET selection = 'default v2' WHERE id = "
        "(SELECT MAX(id) FROM performances)");
  }
  EXPECT_FALSE(Stored(a.db, a.files[0]).coverage());
  IngestOptions dry = Options(a.db, {a.folder()});
  dry.dry_run = true;
  IngestReport plan = MustIngest(dry);
  ASSERT_EQ(plan.plan.size(), 3u);
  for (const std::string& line : plan.plan)
    EXPECT_NE(line.find("(older key-frame selection)"), std::string::npos)
        << line;
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.indexed, 3);
  EXPECT_EQ(r.selections_upgraded, 3);
  EXPECT_NE(SummaryLine(r).find("3 re-indexed for the key-frame selection "
                                "that covers every movement"),
            std::string::npos)
      << SummaryLine(r);
  const PerformanceRecord p = Stored(a.db, a.files[0]);
  EXPECT_EQ(p.selection, "default v3");
  ASSERT_TRUE(p.coverage());
  EXPECT_GT(*p.moving_s, 0);
  EXPECT_EQ(MustIngest(Options(a.db, {a.folder()})).unchanged, 3);
  // Switching to --raw is another option, not an older selection.
  IngestOptions raw = Options(a.db, {a.folder()});
  raw.take.raw = true;
  EXPECT_EQ(MustIngest(raw).selections_upgraded, 0);
}

// Issue 11: --prune touches only the performances under the PATHs given
// (it dropped the takes of another, unmounted drive).
TEST(Ingest, PruneOnlyTouchesThePathsGiven) {
  Archive a;
  TempDir other;
  const std::string far = WriteTake(other.path(), "drive2/x.bvh", Synth(50));
  MustIngest(Options(a.db, {a.folder(), far}));
  fs::remove_all(other.path() / "drive2");  // the other drive is unmounted
  fs::remove(a.files[2]);
  IngestOptions o = Options(a.db, {a.folder()});
  o.prune = true;
  IngestReport r = MustIngest(o);
  EXPECT_EQ(r.pruned, 1);
  EXPECT_EQ(Stored(a.db, a.files[2]).id, 0);
  EXPECT_NE(Stored(a.db, far).id, 0) << "pruned outside the PATHs given";
  // Named as a file PATH, it is in scope.
  o = Options(a.db, {a.folder(), far});
  o.prune = true;
  EXPECT_EQ(MustIngest(o).pruned, 1);
  EXPECT_EQ(Stored(a.db, far).id, 0);
}

// Issue 11: --dry-run says what would happen and changes nothing.
TEST(Ingest, DryRunChangesNothing) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::string moved = (a.dir.path() / "takes" / "b_moved.bvh").string();
  fs::rename(a.files[1], moved);
  fs::remove(a.files[2]);
  WriteFile(a.files[0], SynthesizeBvh(Synth(120)));
  ShiftMtime(a.files[0], 10);
  const std::string added =
      WriteTake(a.dir.path() / "takes", "new.bvh", Synth(70));
  const std::string before = ReadFile(a.db);
  IngestOptions o = Options(a.db, {a.folder()});
  o.prune = true;
  o.dry_run = true;
  IngestReport r = MustIngest(o);
  EXPECT_TRUE(r.dry_run);
  EXPECT_EQ(r.plan, (std::vector<std::string>{
                        "index " + added + " (new)",
                        "move " + a.files[1] + " -> " + moved,
                        "prune " + a.files[2] + " (file gone)",
                        "re-index " + a.files[0] + " (content changed)"}));
  EXPECT_NE(SummaryLine(r).find("nothing was changed"), std::string::npos);
  EXPECT_EQ(ReadFile(a.db), before);
  EXPECT_NE(Stored(a.db, a.files[2]).id, 0);
  // A dry run on a catalog that does not exist creates none.
  IngestOptions fresh = Options(a.dir.file("none.db"), {a.folder()});
  fresh.dry_run = true;
  EXPECT_EQ(MustIngest(fresh).indexed, 3);
  EXPECT_FALSE(fs::exists(a.dir.file("none.db")));
}

// Issue 11: a file reached through a symbolic link is stored by its real
// path, so a linked copy is indexed once.
TEST(Ingest, ASymlinkedFileIsIndexedOnce) {
  Archive a;
  fs::create_directories(a.dir.path() / "links");
  fs::create_symlink(a.files[0], a.dir.path() / "links" / "alias.bvh");
  fs::create_directory_symlink(a.dir.path() / "takes" / "noh",
                               a.dir.path() / "links" / "noh_link");
  IngestReport r = MustIngest(
      Options(a.db, {a.folder(), (a.dir.path() / "links").string()}));
  EXPECT_EQ(r.indexed, 3);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->List()->size(), 3u);
}

// Issue 11: --remove takes entries out without touching files; every name
// is resolved first, so one unknown name removes nothing.
TEST(Ingest, RemovePerformancesResolvesAllFirst) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::int64_t id = Stored(a.db, a.files[0]).id;
  Result<std::vector<std::string>> bad =
      RemovePerformances(a.db, {std::to_string(id), "no_such.bvh"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("no performance is named"),
            std::string::npos);
  EXPECT_EQ(Stored(a.db, a.files[0]).id, id);
  Result<std::vector<std::string>> ok =
      RemovePerformances(a.db, {std::to_string(id), "c.bvh"});
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_EQ(ok->size(), 2u);
  EXPECT_EQ(Stored(a.db, a.files[0]).id, 0);
  EXPECT_EQ(Stored(a.db, a.files[2]).id, 0);
  EXPECT_TRUE(fs::exists(a.files[0]));  // files untouched
  // Indexing again brings them back with new ids.
  MustIngest(Options(a.db, {a.folder()}));
  EXPECT_GT(Stored(a.db, a.files[0]).id, id);
}

TEST(Ingest, PruneDropsDeletedFiles) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  fs::remove(a.files[2]);
  IngestReport keep = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(keep.files, 2);
  EXPECT_EQ(keep.pruned, 0);
  std::int64_t gone_id;
  {
    auto c = OpenDb(a.db);
    ASSERT_TRUE(c);
    EXPECT_EQ(c->List()->size(), 3u);  // without --prune it stays
    gone_id = ByPath(*c, a.files[2]).id;
  }
  IngestOptions o = Options(a.db, {a.folder()});
  o.prune = true;
  IngestReport r = MustIngest(o);
  EXPECT_EQ(r.pruned, 1);
  EXPECT_EQ(r.unchanged, 2);
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ(ByPath(*c, a.files[2]).id, 0);
  EXPECT_EQ(RowsFor(a.db, gone_id), 0);
}

TEST(Ingest, ACorruptFileFailsAloneWithItsPosition) {
  Archive a;
  const std::string bad = (fs::path(a.folder()) / "noh" / "bad.bvh").string();
  fs::copy_file(FixturePath("bvh/errors/error_bad_number.bvh"), bad);
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.files, 4);
  EXPECT_EQ(r.indexed, 3);
  EXPECT_EQ(r.failed, 1);
  ASSERT_EQ(r.failures.size(), 1u);
  const std::regex line("^" +
                        std::regex_replace(Canonical(bad),
                                           std::regex(R"([.^$|()\[\]{}*+?\\])"),
                                           R"(\$&)") +
                        R"(:\d+:\d+: .+)");
  EXPECT_TRUE(std::regex_match(r.failures[0], line)) << r.failures[0];
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->List()->size(), 3u);
  EXPECT_EQ(ByPath(*c, Canonical(bad)).id, 0);
  for (const auto& f : a.files) EXPECT_GT(ByPath(*c, f).id, 0) << f;
  // It is retried (and fails again) on the next run; the others are skipped.
  IngestReport r2 = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r2.failed, 1);
  EXPECT_EQ(r2.unchanged, 3);
}

// Issue 9, Messages: a missing PATH aborted the whole run and indexed none
// of the other PATHs. It fails alone.
TEST(Ingest, RegressionAMissingPathFailsAloneAndTheOthersAreIndexed) {
  TempDir dir;
  const std::string missing = dir.file("no-such-folder");
  const std::string take = WriteTake(dir.path(), "t/take.bvh", Synth());
  IngestReport r =
      MustIngest(Options(dir.file("k.db"), {missing, dir.file("t")}));
  EXPECT_EQ(r.indexed, 1);
  EXPECT_EQ(r.failed, 1);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(r.failures[0], missing + ": no such file or directory");
  EXPECT_EQ(Stored(dir.file("k.db"), take).path, take);
  Result<IngestReport> none = Ingest(Options(dir.file("k.db"), {}));
  EXPECT_FALSE(none.ok());
}

// Issue 9, faults 1 and 2: a FIFO named as a PATH blocked forever, and so
// did /dev/zero (read until memory ran out); inside a walked folder FIFOs,
// dangling links and link loops were skipped without a word. The named
// ones fail with a message, the walked ones are named as skipped, and the
// other files are indexed. Should the ingest block, the test releases the
// FIFO and fails instead of hanging.
TEST(Ingest, RegressionFifosDevicesAndBrokenLinksAreNamedNotRead) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  const std::string take = WriteTake(takes, "take.bvh", Synth());
  const std::string walked_fifo = (takes / "pipe.bvh").string();
  const std::string named_fifo = dir.file("named.bvh");
  ASSERT_EQ(::mkfifo(walked_fifo.c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo(named_fifo.c_str(), 0600), 0);
  fs::create_symlink(takes / "gone.bvh", takes / "dangling.bvh");
  fs::create_symlink(takes / "loop.bvh", takes / "loop.bvh");
  fs::create_symlink("/dev/zero", takes / "zero.bvh");
  fs::create_symlink(takes / "notes.txt", takes / "unrelated");  // not named
  // A self-looping link named on the command line said "no such file".
  const std::string named_loop = dir.file("self.bvh");
  fs::create_symlink(named_loop, named_loop);
  std::future<Result<IngestReport>> run = std::async(std::launch::async, [&] {
    return Ingest(Options(dir.file("k.db"), {takes.string(), named_fifo,
                                             "/dev/zero", named_loop}));
  });
  if (run.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
    for (const std::string& f : {walked_fifo, named_fifo}) {
      const int fd = ::open(f.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd >= 0) ::close(fd);
    }
    ADD_FAILURE() << "the ingest blocked on a FIFO";
  }
  Result<IngestReport> r = run.get();
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->indexed, 1);
  EXPECT_EQ(r->failed, 3);
  EXPECT_EQ(r->failures,
            (std::vector<std::string>{
                named_fifo + ": is a FIFO (named pipe), not a regular file",
                "/dev/zero: is a character device, not a regular file",
                named_loop + ": a symbolic link loop (too many levels of "
                             "symbolic links)"}));
  std::vector<std::string> skipped = r->skipped;
  std::sort(skipped.begin(), skipped.end());
  const std::string t = takes.string() + "/";
  EXPECT_EQ(skipped,
            (std::vector<std::string>{
                t + "dangling.bvh: a symbolic link to a missing file "
                    "(dangling link)",
                t + "loop.bvh: a symbolic link loop (too many levels of "
                    "symbolic links)",
                t + "pipe.bvh: is a FIFO (named pipe), not a regular file",
                t + "zero.bvh: is a character device, not a regular file"}));
  EXPECT_NE(SummaryLine(*r).find("skipped 4 (named above)"), std::string::npos)
      << SummaryLine(*r);
  EXPECT_EQ(Stored(dir.file("k.db"), take).path, take);
}

// Issue 9, fault 3: a 1.4 MB BVH that expands to ~100 GB aborted the whole
// run (bad_alloc, exit 134, the queued takes lost). It fails alone on its
// memory budget, naming the file and the reason.
TEST(Ingest, RegressionAnExpandingFileFailsAloneOnItsBudget) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  const std::string a = WriteTake(takes, "a.bvh", Synth());
  const std::string z = WriteTake(takes, "z.bvh", Synth(40));
  std::string bomb =
      "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n";
  for (int j = 0; j < 20000; ++j)
    bomb += "JOINT j" + std::to_string(j) + "\n{\nOFFSET 0 1 0\nCHANNELS 0\n";
  bomb += "End Site\n{\nOFFSET 0 1 0\n}\n";
  for (int j = 0; j < 20000; ++j) bomb += "}\n";
  bomb += "}\nMOTION\nFrames: 200000\nFrame Time: 0.01\n";
  for (int f = 0; f < 200000; ++f) bomb += "0\n";
  WriteFile((takes / "m_bomb.bvh").string(), bomb);
  IngestReport r = MustIngest(Options(dir.file("k.db"), {takes.string()}));
  EXPECT_EQ(r.indexed, 2);
  EXPECT_EQ(r.failed, 1);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(
      r.failures[0].rfind(Canonical((takes / "m_bomb.bvh").string()) + ":", 0),
      0u)
      << r.failures[0];
  EXPECT_NE(r.failures[0].find("too large for memory"), std::string::npos)
      << r.failures[0];
}

// Issue 9, fault 3, more generally: no exception may leave a worker. Here a
// file really exhausts the memory: its budget is lifted
// (ReadOptions::max_take_bytes) and the process's address space is capped,
// in a child process, so that reading it throws std::bad_alloc. The child
// exits 0 only when that file failed alone and the others were indexed;
// an escaping exception aborts it.
TEST(Ingest, RegressionAFileThatRunsOutOfMemoryFailsAlone) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  WriteTake(takes, "a.bvh", Synth());
  WriteTake(takes, "z.bvh", Synth(40));
  // 100,000 markers x 2,000 rows: 4.8 GB of positions from 1 MB of text.
  std::string trc =
      "PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\t"
      "NumMarkers\tUnits\n100\t100\t2000\t100000\tmm\nFrame#\tTime";
  for (int i = 0; i < 100000; ++i) trc += "\tM" + std::to_string(i) + "\t\t";
  trc += "\n\t\tX1\tY1\tZ1\n";
  for (int f = 1; f <= 2000; ++f) trc += std::to_string(f) + "\t0\n";
  WriteFile((takes / "m_huge.trc").string(), trc);
  IngestOptions o = Options(dir.file("k.db"), {takes.string()});
  o.read.max_take_bytes = std::uint64_t{1} << 40;
  ::fflush(nullptr);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child: 512 MB more address space than it has now.
    std::uint64_t vm_kb = 0;
    std::string status = ReadFile("/proc/self/status");
    const std::size_t at = status.find("VmSize:");
    if (at != std::string::npos) vm_kb = std::stoull(status.substr(at + 7));
    rlimit lim;
    lim.rlim_cur = lim.rlim_max = (vm_kb << 10) + (std::uint64_t{512} << 20);
    if (vm_kb == 0 || ::setrlimit(RLIMIT_AS, &lim) != 0) ::_exit(4);
    Result<IngestReport> r = Ingest(o);
    if (!r.ok()) ::_exit(5);
    const bool alone =
        r->indexed == 2 && r->failed == 1 && r->failures.size() == 1 &&
        r->failures[0].find("m_huge.trc: out of memory") != std::string::npos;
    if (!alone) {
      std::fprintf(stderr, "%s\n", SummaryLine(*r).c_str());
      for (const std::string& f : r->failures)
        std::fprintf(stderr, "%s\n", f.c_str());
    }
    ::_exit(alone ? 0 : 6);
  }
  int wstatus = 0;
  ASSERT_EQ(::waitpid(child, &wstatus, 0), child);
  ASSERT_TRUE(WIFEXITED(wstatus))
      << "the child died of signal " << WTERMSIG(wstatus)
      << " (an exception escaped?)";
  EXPECT_EQ(WEXITSTATUS(wstatus), 0);
}

// Issue 9, Messages: a path with a newline and junk with control
// characters kept a failure from being one line.
TEST(Ingest, RegressionFailuresAreOneLineWhateverThePathAndBytes) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  fs::create_directories(takes);
  WriteFile((takes / "a\nb.bvh").string(), std::string("\x1b[2J\njunk\n"));
  IngestReport r = MustIngest(Options(dir.file("k.db"), {takes.string()}));
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(r.failures[0].find('\n'), std::string::npos) << r.failures[0];
  EXPECT_EQ(r.failures[0].find('\x1b'), std::string::npos) << r.failures[0];
  EXPECT_NE(r.failures[0].find("a\\nb.bvh:1:1:"), std::string::npos)
      << r.failures[0];
}

TEST(Ingest, AnUnusableDatabaseIsAnError) {
  Archive a;
  WriteFile(a.db, std::string(2048, 'x'));
  Result<IngestReport> r = Ingest(Options(a.db, {a.folder()}));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(a.db), std::string::npos)
      << r.status().message();
  EXPECT_EQ(ReadFile(a.db), std::string(2048, 'x'));
}

TEST(Ingest, FindsExtensionsCaseInsensitivelyAndIgnoresOtherFiles) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  std::vector<std::string> motion = {
      WriteTake(takes, "UPPER.BVH", Synth()),
      WriteTake(takes, "Mixed.Bvh", Synth(40)),
      WriteTake(takes, "folder.bvh/inner.bvh", Synth(80)),
  };
  WriteFile((takes / "notes.txt").string(), "not motion\n");
  WriteFile((takes / "take.bvh.bak").string(), SynthesizeBvh(Synth()));
  WriteFile((takes / "bvh").string(), SynthesizeBvh(Synth()));
  WriteFile((takes / "meta.json").string(), "{}");
  IngestReport r = MustIngest(Options(dir.file("k.db"), {takes.string()}));
  EXPECT_EQ(r.files, 3);
  EXPECT_EQ(r.indexed, 3);
  EXPECT_EQ(r.failed, 0);
  auto c = OpenDb(dir.file("k.db"));
  ASSERT_TRUE(c);
  for (const auto& f : motion) EXPECT_GT(ByPath(*c, f).id, 0) << f;
}

TEST(Ingest, ANamedFileIsTakenWhateverItsExtensionAndCountedOnce) {
  TempDir dir;
  const std::string take = WriteTake(dir.path(), "t/take.bvh", Synth());
  const std::string notes = dir.file("t/notes.txt");
  WriteFile(notes, "not motion\n");
  IngestReport r = MustIngest(
      Options(dir.file("k.db"),
              {dir.file("t"), take, dir.file("t/../t/take.bvh"), notes}));
  EXPECT_EQ(r.files, 2);
  EXPECT_EQ(r.indexed, 1);
  EXPECT_EQ(r.failed, 1);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_NE(r.failures[0].find("notes.txt"), std::string::npos)
      << r.failures[0];
}

// A file name that is not UTF-8 (Latin-1 "dan\xe7a.bvh") in a take with a
// warning that quotes its path: indexed like any other.
TEST(Ingest, AFileNameThatIsNotUtf8IsIndexed) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  fs::create_directories(takes);
  const std::string latin1 = (takes /
                              "dan\xe7"
                              "a.bvh")
                                 .string();
  fs::copy_file(FixturePath("bvh/frames_more_than_declared.bvh"), latin1);
  WriteTake(takes, "ok.bvh", Synth());
  IngestReport r = MustIngest(Options(dir.file("k.db"), {takes.string()}));
  EXPECT_EQ(r.indexed, 2);
  EXPECT_EQ(r.failed, 0);
  auto c = OpenDb(dir.file("k.db"));
  ASSERT_TRUE(c);
  PerformanceRecord p = ByPath(*c, Canonical(latin1));
  EXPECT_GT(p.id, 0);
  EXPECT_FALSE(p.warnings.empty());
}

std::map<std::string, std::vector<KeyframeRecord>> AllKeyframes(
    const std::string& db, std::map<std::string, PerformanceRecord>* perfs) {
  std::map<std::string, std::vector<KeyframeRecord>> out;
  auto c = OpenDb(db);
  if (!c) return out;
  Result<std::vector<PerformanceRecord>> list = c->List();
  EXPECT_TRUE(list.ok());
  if (!list.ok()) return out;
  for (const auto& p : *list) {
    out[p.path] = *c->Keyframes(p.id, false);
    (*perfs)[p.path] = p;
  }
  return out;
}

TEST(Ingest, OneJobAndFourJobsGiveIdenticalCatalogs) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  for (int i = 0; i < 8; ++i) {
    SynthOptions o = Synth(i % 2 ? 40 : 60, 100 + i);
    o.noise_deg = i < 4 ? 0 : 1.5;
    WriteTake(takes, "take" + std::to_string(i) + ".bvh", o);
  }
  const std::string db1 = dir.file("one.db"), db4 = dir.file("four.db");
  EXPECT_EQ(MustIngest(Options(db1, {takes.string()}, 1)).indexed, 8);
  EXPECT_EQ(MustIngest(Options(db4, {takes.string()}, 4)).indexed, 8);
  std::map<std::string, PerformanceRecord> p1, p4;
  auto k1 = AllKeyframes(db1, &p1);
  auto k4 = AllKeyframes(db4, &p4);
  ASSERT_EQ(k1.size(), 8u);
  ASSERT_EQ(k4.size(), 8u);
  for (const auto& [path, ks] : k1) {
    SCOPED_TRACE(path);
    ASSERT_EQ(k4.count(path), 1u);
    const auto& other = k4[path];
    EXPECT_EQ(p1[path].content_hash, p4[path].content_hash);
    EXPECT_EQ(p1[path].selected_keyframes, p4[path].selected_keyframes);
    ASSERT_EQ(ks.size(), other.size());
    for (std::size_t i = 0; i < ks.size(); ++i) {
      EXPECT_EQ(ks[i].frame, other[i].frame);
      EXPECT_EQ(ks[i].kind, other[i].kind);
      EXPECT_EQ(ks[i].volume_l, other[i].volume_l);
      EXPECT_EQ(ks[i].prominence_l, other[i].prominence_l);
      EXPECT_EQ(ks[i].selected, other[i].selected);
      EXPECT_EQ(ks[i].points.size(), other[i].points.size());
      EXPECT_TRUE(std::equal(ks[i].points.begin(), ks[i].points.end(),
                             other[i].points.begin(), other[i].points.end()));
    }
  }
}

// The workers write in turn (no writer thread): with more takes than a
// batch and than may wait, and failures, touches and changes among them,
// every outcome reaches the catalog once, in one batch or another.
TEST(Ingest, WorkersWritingInTurnLoseNothing) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  std::vector<std::string> files;
  for (int i = 0; i < 300; ++i)
    files.push_back(WriteTake(takes, "t" + std::to_string(i) + ".bvh",
                              Synth(12 + i % 7, 7 + i)));
  for (int i = 0; i < 300; i += 50) {  // 6 that cannot be read
    std::ofstream(files[i], std::ios::trunc) << "HIERARCHY\nROOT x {\n";
  }
  const std::string db = dir.file("k.db");
  IngestOptions o = Options(db, {takes.string()}, 4);
  Result<IngestReport> first = Ingest(o);
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_EQ(first->indexed, 294);
  EXPECT_EQ(first->failed, 6);
  auto c = OpenDb(db);
  ASSERT_TRUE(c);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_EQ(list->size(), 294u);
  std::set<std::int64_t> ids;
  for (const PerformanceRecord& p : *list) ids.insert(p.id);
  EXPECT_EQ(ids.size(), 294u);
  const std::int64_t generation = *c->Generation();
  c.reset();
  // Again, with 20 touched and 20 changed (one of them now unreadable).
  for (int i = 1; i <= 20; ++i) ShiftMtime(files[i], 10);
  for (int i = 101; i <= 120; ++i) {
    SynthOptions changed = Synth(30, 900 + i);
    changed.frames = 120;
    WriteTake(takes, "t" + std::to_string(i) + ".bvh", changed);
  }
  std::ofstream(files[121], std::ios::trunc) << "not a BVH";
  Result<IngestReport> second = Ingest(o);
  ASSERT_TRUE(second.ok()) << second.status().message();
  EXPECT_EQ(second->indexed, 20);
  EXPECT_EQ(second->unchanged, 273);  // 253 skipped by size+mtime, 20 hashed
  EXPECT_EQ(second->failed, 7);       // the 6, and t121, kept as unreadable
  EXPECT_EQ(second->unreadable, 1);
  c = OpenDb(db);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->List()->size(), 294u);
  EXPECT_GE(*c->Generation(), generation + 20);
  const PerformanceRecord t121 = ByPath(*c, files[121]);
  EXPECT_TRUE(t121.unreadable());
  EXPECT_EQ(t121.keyframes, 0);
  EXPECT_EQ(ByPath(*c, files[110]).frames, 120);
}

// The volume curve of the only performance in `db`.
VolumeCurve OnlyCurve(const std::string& db, PerformanceRecord* perf) {
  auto c = OpenDb(db);
  if (!c) return {};
  Result<std::vector<PerformanceRecord>> list = c->List();
  EXPECT_EQ(list->size(), 1u);
  if (list->size() != 1) return {};
  *perf = list->front();
  return *c->Curve(perf->id);
}

void ExpectSameCurve(const VolumeCurve& a, const VolumeCurve& b,
                     double rel_tol) {
  ASSERT_EQ(a.volume_l.size(), b.volume_l.size());
  double worst = 0;
  int worst_frame = -1;
  for (std::size_t f = 0; f < a.volume_l.size(); ++f) {
    const double rel =
        std::abs(a.volume_l[f] - b.volume_l[f]) / std::abs(a.volume_l[f]);
    if (!(rel <= worst)) {
      worst = rel;
      worst_frame = static_cast<int>(f);
    }
  }
  EXPECT_LE(worst, rel_tol)
      << "at frame " << worst_frame << ": " << a.volume_l[worst_frame] << " vs "
      << b.volume_l[worst_frame];
}

TEST(Ingest, ZUpVariantGivesTheSameVolumes) {
  TempDir dir;
  const std::string y = WriteTake(dir.path(), "y/take.bvh", Synth());
  SynthOptions zo = Synth();
  zo.z_up = true;
  const std::string z = WriteTake(dir.path(), "z/take.bvh", zo);
  MustIngest(Options(dir.file("y.db"), {y}));
  IngestOptions o = Options(dir.file("z.db"), {z});
  o.read.up = UpAxis::kZ;
  MustIngest(o);
  PerformanceRecord py, pz;
  VolumeCurve cy = OnlyCurve(dir.file("y.db"), &py);
  VolumeCurve cz = OnlyCurve(dir.file("z.db"), &pz);
  EXPECT_EQ(py.up, "y");
  EXPECT_EQ(pz.up, "z");
  EXPECT_EQ(pz.up_source, "user");
  ExpectSameCurve(cy, cz, 1e-9);
  // Without --up the z-up data is recognised by the body's extent.
  MustIngest(Options(dir.file("zi.db"), {z}));
  PerformanceRecord pzi;
  VolumeCurve czi = OnlyCurve(dir.file("zi.db"), &pzi);
  EXPECT_EQ(pzi.up, "z");
  EXPECT_EQ(pzi.up_source, "inferred");
  ExpectSameCurve(cy, czi, 1e-9);
  std::map<std::string, PerformanceRecord> unused;
  auto ky = AllKeyframes(dir.file("y.db"), &unused)[y];
  auto kz = AllKeyframes(dir.file("z.db"), &unused)[z];
  ASSERT_EQ(ky.size(), kz.size());
  for (std::size_t i = 0; i < ky.size(); ++i) {
    EXPECT_EQ(ky[i].frame, kz[i].frame);
    EXPECT_EQ(ky[i].kind, kz[i].kind);
  }
}

TEST(Ingest, UnitVariantsGiveTheSameLitres) {
  TempDir dir;
  const std::string cm = WriteTake(dir.path(), "cm/take.bvh", Synth());
  MustIngest(Options(dir.file("cm.db"), {cm}));
  PerformanceRecord pcm;
  VolumeCurve ccm = OnlyCurve(dir.file("cm.db"), &pcm);
  EXPECT_EQ(pcm.unit, "cm");
  // The file holds 4 decimals: in mm and m every length of the body is exact;
  // in inches each one is rounded by about -2e-6 relative (20 cm = 7.8740
  // in), which is 6e-6 in a volume, so that variant gets a matching bound.
  struct Variant {
    const char* unit;
    double scale;
    double rel_tol;
  };
  for (const Variant v : {Variant{"mm", 10.0, 1e-6}, Variant{"m", 0.01, 1e-6},
                          Variant{"in", 1 / 2.54, 1e-5}}) {
    SCOPED_TRACE(v.unit);
    SynthOptions o = Synth();
    o.scale = v.scale;
    const std::string path =
        WriteTake(dir.path(), std::string(v.unit) + "/take.bvh", o);
    // Inferred from the performer's height...
    const std::string inferred = dir.file(std::string(v.unit) + "-inf.db");
    MustIngest(Options(inferred, {path}));
    PerformanceRecord p;
    VolumeCurve c = OnlyCurve(inferred, &p);
    EXPECT_EQ(p.unit, v.unit);
    EXPECT_EQ(p.unit_source, "inferred");
    ExpectSameCurve(ccm, c, v.rel_tol);
    // ... and stated by the user.
    const std::string stated = dir.file(std::string(v.unit) + "-user.db");
    IngestOptions opt = Options(stated, {path});
    opt.read.unit = ParseUnit(v.unit);
    MustIngest(opt);
    VolumeCurve cu = OnlyCurve(stated, &p);
    EXPECT_EQ(p.unit, v.unit);
    EXPECT_EQ(p.unit_source, "user");
    ExpectSameCurve(ccm, cu, v.rel_tol);
  }
}

TEST(Ingest, RealDataIndexesEveryBvhFile) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  TempDir dir;
  const std::string db = dir.file("k.db");
  IngestReport r = MustIngest(Options(db, {shared}, 0));
  for (const auto& f : r.failures) ADD_FAILURE() << f;
  EXPECT_EQ(r.failed, 0);
  std::set<std::string> bvh;
  for (const auto& e : fs::recursive_directory_iterator(shared)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && ext == ".bvh")
      bvh.insert(e.path().lexically_normal().string());
  }
  EXPECT_EQ(bvh.size(), 193u);
  auto c = OpenDb(db);
  ASSERT_TRUE(c);
  Result<std::vector<PerformanceRecord>> list = c->List();
  ASSERT_TRUE(list.ok());
  std::set<std::string> indexed_bvh;
  for (const auto& p : *list) {
    if (p.format == "bvh") indexed_bvh.insert(p.path);
    EXPECT_GT(p.frames, 0) << p.path;
  }
  EXPECT_EQ(indexed_bvh, bvh);
  EXPECT_EQ(r.indexed, static_cast<int>(list->size()));
  // A second run parses nothing.
  IngestReport again = MustIngest(Options(db, {shared}, 0));
  EXPECT_EQ(again.indexed, 0);
  EXPECT_EQ(again.unchanged, r.files);
}

// Regression: a file that was indexed and then became corrupt kept its old
// rows, so queries showed key-frames of content the file no longer had.
TEST(Ingest, AFileThatBecomesCorruptLosesItsStaleRows) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::int64_t old_id = Stored(a.db, a.files[0]).id;
  ASSERT_NE(old_id, 0);
  fs::copy_file(testing::FixturePath("bvh/errors/error_bad_number.bvh"),
                a.files[0], fs::copy_options::overwrite_existing);
  ShiftMtime(a.files[0], 10);
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.failed, 1);
  EXPECT_EQ(r.unreadable, 1);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_NE(r.failures[0].find("keeps its id and metadata, marked unreadable"),
            std::string::npos)
      << r.failures[0];
  auto c = OpenDb(a.db);
  ASSERT_TRUE(c);
  // The stale rows are gone (nothing answers from content the file no
  // longer has); the performance itself stays (UnreadableTakeKeeps...).
  const PerformanceRecord p = ByPath(*c, a.files[0]);
  EXPECT_EQ(p.id, old_id);
  EXPECT_TRUE(p.unreadable());
  EXPECT_EQ(RowsFor(a.db, old_id), 0);
}

// Regression: an AMC take's skeleton lives in its ASF; editing only the ASF
// (the AMC's size and mtime unchanged) left the old volumes in the catalog.
TEST(Ingest, AnEditedAsfReindexesItsAmcTake) {
  TempDir dir;
  const std::string asf = dir.file("synth_arms.asf");
  const std::string amc = dir.file("synth_arms.amc");
  WriteFile(asf, ReadFile(FixturePath("asf_amc/synth_arms.asf")));
  WriteFile(amc, ReadFile(FixturePath("asf_amc/synth_arms.amc")));
  const std::string db = dir.file("k.db");
  IngestReport r = MustIngest(Options(db, {dir.path().string()}));
  ASSERT_EQ(r.indexed, 1) << SummaryLine(r);
  double before;
  {
    auto c = OpenDb(db);
    ASSERT_TRUE(c);
    PerformanceRecord p = ByPath(*c, Canonical(amc));
    EXPECT_EQ(p.content_hash.size(), 32u);  // the AMC's hash + the ASF's
    Result<VolumeCurve> v = c->Curve(p.id);
    ASSERT_TRUE(v.ok()) << v.status().message();
    before = v->height_m.at(0);
  }
  EXPECT_EQ(MustIngest(Options(db, {dir.path().string()})).unchanged, 1);

  // A longer spine, same file size (one digit changed) and a newer mtime.
  std::string text = ReadFile(asf);
  const std::string from = "length 3.54330708661417";
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, from.size(), "length 5.54330708661417");
  WriteFile(asf, text);
  ShiftMtime(asf, 10);
  const std::int64_t amc_mtime = StatMtimeNs(amc);
  r = MustIngest(Options(db, {dir.path().string()}));
  EXPECT_EQ(r.indexed, 1) << SummaryLine(r);
  EXPECT_EQ(StatMtimeNs(amc), amc_mtime);
  auto c = OpenDb(db);
  ASSERT_TRUE(c);
  PerformanceRecord p = ByPath(*c, Canonical(amc));
  Result<VolumeCurve> v = c->Curve(p.id);
  ASSERT_TRUE(v.ok()) << v.status().message();
  // Two more ASF units of spine (2 / 0.45 in = 11.3 cm) make the body taller.
  EXPECT_NEAR(v->height_m.at(0) - before, 2 * 0.0254 / 0.45, 1e-6);
  EXPECT_EQ(MustIngest(Options(db, {dir.path().string()})).unchanged, 1);
}

TEST(Ingest, AFolderWithoutMotionFilesSaysSo) {
  TempDir dir;
  fs::create_directories(dir.path() / "empty");
  WriteFile(dir.file("empty/notes.txt"), "not motion");
  IngestReport r = MustIngest(Options(dir.file("k.db"), {dir.file("empty")}));
  EXPECT_EQ(r.files, 0);
  EXPECT_NE(SummaryLine(r).find("no motion files"), std::string::npos)
      << SummaryLine(r);
}

// ------------------------------------------------------------- Issue 19

// Regression (issue 19.1): `--dry-run --remove 101` removed 101. A dry run
// of a removal says what it would remove and changes nothing.
TEST(Ingest, RegressionDryRunOfRemoveChangesNothing) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::int64_t id = Stored(a.db, a.files[0]).id;
  const std::string before = ReadFile(a.db);
  Result<std::vector<std::string>> r =
      RemovePerformances(a.db, {std::to_string(id)}, /*dry_run=*/true);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(*r,
            (std::vector<std::string>{std::to_string(id) + " " + a.files[0]}));
  EXPECT_EQ(ReadFile(a.db), before);
  EXPECT_EQ(Stored(a.db, a.files[0]).id, id);
}

// Regression (issue 19.2): `--remove oxing_Toes.bvh` removed Boxing_Toes.bvh.
// A name matches whole path components only; part of one names nothing,
// and the error says what it is part of.
TEST(Ingest, RegressionRemoveMatchesWholeNamesOnly) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::int64_t c_id = Stored(a.db, a.files[2]).id;
  for (const std::string part : {"eep/c.bvh", ".bvh", "h/b.bvh"}) {
    Result<std::vector<std::string>> bad = RemovePerformances(a.db, {part});
    ASSERT_FALSE(bad.ok()) << part;
    EXPECT_EQ(bad.status().code(), Status::Code::kNotFound);
    EXPECT_NE(bad.status().message().find("is only part of the name of"),
              std::string::npos)
        << bad.status().message();
    EXPECT_NE(bad.status().message().find("Nothing was removed"),
              std::string::npos);
  }
  EXPECT_EQ(Stored(a.db, a.files[2]).id, c_id);
  Result<std::vector<std::string>> ok =
      RemovePerformances(a.db, {"deep/c.bvh", "noh/b.bvh"});
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_EQ(ok->size(), 2u);
  EXPECT_EQ(Stored(a.db, a.files[2]).id, 0);
  EXPECT_EQ(Stored(a.db, a.files[1]).id, 0);
  EXPECT_NE(Stored(a.db, a.files[0]).id, 0);
}

// Issue 19.2: a removed take came back on the next run. A .kinesphereignore
// keeps it out; the report (and a dry run) say what it kept out.
TEST(Ingest, KinesphereIgnoreKeepsARemovedTakeOut) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  ASSERT_TRUE(RemovePerformances(a.db, {"c.bvh"}).ok());
  WriteFile(a.folder() + "/.kinesphereignore", "# calibration\nc.bvh\n");
  IngestOptions dry = Options(a.db, {a.folder()});
  dry.dry_run = true;
  IngestReport plan = MustIngest(dry);
  EXPECT_EQ(plan.indexed, 0) << SummaryLine(plan);
  EXPECT_NE(std::find(plan.plan.begin(), plan.plan.end(),
                      "ignore " + a.files[2] + " (" + a.folder() +
                          "/.kinesphereignore:2)"),
            plan.plan.end())
      << ::testing::PrintToString(plan.plan);
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.indexed, 0);
  EXPECT_EQ(r.files, 2);
  ASSERT_EQ(r.ignored.size(), 1u);
  EXPECT_NE(SummaryLine(r).find("ignored 1 by .kinesphereignore"),
            std::string::npos)
      << SummaryLine(r);
  EXPECT_EQ(Stored(a.db, a.files[2]).id, 0);
  // A file named on the command line is indexed whatever the ignore files
  // say: the person asked for it.
  EXPECT_EQ(MustIngest(Options(a.db, {a.files[2]})).indexed, 1);
}

// Issue 19.2: takes still in the catalog that an ignore file now keeps out
// are counted, and --prune drops them (a dry run first says so).
TEST(Ingest, PruneDropsTakesAnIgnoreFileKeepsOut) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  WriteFile(a.folder() + "/noh/.kinesphereignore", "deep/\n");
  IngestReport kept = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(kept.ignored_in_catalog, 1);
  EXPECT_NE(Stored(a.db, a.files[2]).id, 0);
  IngestOptions o = Options(a.db, {a.folder()});
  o.prune = true;
  o.dry_run = true;
  IngestReport plan = MustIngest(o);
  EXPECT_NE(std::find(plan.plan.begin(), plan.plan.end(),
                      "prune " + a.files[2] + " (ignored)"),
            plan.plan.end())
      << ::testing::PrintToString(plan.plan);
  EXPECT_NE(Stored(a.db, a.files[2]).id, 0);
  o.dry_run = false;
  EXPECT_EQ(MustIngest(o).pruned, 1);
  EXPECT_EQ(Stored(a.db, a.files[2]).id, 0);
  EXPECT_NE(Stored(a.db, a.files[1]).id, 0);
}

// Regression (issue 19.4): one junk line appended to a take dropped it, and
// the restored file came back under a new id without its metadata. A take
// that stops reading keeps its id, metadata and place, marked unreadable,
// with no key-frames to search; restored, it gets its content back under
// the same id.
TEST(Ingest, RegressionAnUnreadableTakeKeepsItsIdAndMetadata) {
  Archive a;
  WriteFile(a.folder() + "/kinesphere.csv", "path,performer\na.bvh,Kanze\n");
  MustIngest(Options(a.db, {a.folder()}));
  const PerformanceRecord before = Stored(a.db, a.files[0]);
  ASSERT_NE(before.id, 0);
  const std::string good = ReadFile(a.files[0]);
  const auto mtime = fs::last_write_time(a.files[0]);
  WriteFile(a.files[0], good + "junk line\n");
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.failed, 1);
  EXPECT_EQ(r.unreadable, 1);
  EXPECT_NE(SummaryLine(r).find("kept, marked unreadable"), std::string::npos)
      << SummaryLine(r);
  {
    auto c = OpenDb(a.db);
    ASSERT_TRUE(c);
    const PerformanceRecord p = ByPath(*c, a.files[0]);
    EXPECT_EQ(p.id, before.id);
    EXPECT_TRUE(p.unreadable());
    EXPECT_NE(p.unreadable_reason.find("junk"), std::string::npos)
        << p.unreadable_reason;
    EXPECT_EQ(p.metadata.at("performer"), "Kanze");
    EXPECT_EQ(p.keyframes, 0);
    Result<Catalog::DescriptorSet> d =
        c->Descriptors(false, before.descriptor_version, before.id);
    ASSERT_TRUE(d.ok());
    EXPECT_TRUE(d->keyframe_ids.empty());
  }
  // Still failing: still one take, still the first failure's time.
  IngestReport again = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(again.unreadable, 1);
  const std::string since = Stored(a.db, a.files[0]).unreadable_since;
  // The identical file restored with its old size and mtime (cp -p).
  WriteFile(a.files[0], good);
  fs::last_write_time(a.files[0], mtime);
  IngestReport back = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(back.indexed, 1) << SummaryLine(back);
  const PerformanceRecord after = Stored(a.db, a.files[0]);
  EXPECT_EQ(after.id, before.id);
  EXPECT_FALSE(after.unreadable());
  EXPECT_EQ(after.keyframes, before.keyframes);
  EXPECT_EQ(after.metadata.at("performer"), "Kanze");
  EXPECT_FALSE(since.empty());
}

// Regression (issue 19.5): a symbolic link to a folder inside a walked
// folder was skipped without a word. It is followed, once per real folder;
// a loop and a folder reached twice are named, not walked again; --prune
// sees the takes behind the link.
TEST(Ingest, RegressionSymlinkedFoldersAreWalkedOnce) {
  TempDir dir;
  const fs::path data = dir.path() / "data" / "noh";
  const std::string take = WriteTake(data, "hagoromo.bvh", Synth(60));
  const std::string gone = WriteTake(data, "gone.bvh", Synth(40));
  const fs::path arch = dir.path() / "arch";
  fs::create_directories(arch);
  fs::create_directory_symlink(data, arch / "noh");
  fs::create_directory_symlink(data, arch / "noh_again");
  fs::create_directory_symlink(arch, arch / "loop");
  const std::string db = dir.file("k.db");
  Result<IngestReport> r = Ingest(Options(db, {arch.string()}));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->indexed, 2) << SummaryLine(*r);
  std::vector<std::string> skipped = r->skipped;
  std::sort(skipped.begin(), skipped.end());
  const std::string a = arch.string() + "/";
  EXPECT_EQ(skipped,
            (std::vector<std::string>{
                a + "loop: a symbolic link to " + Canonical(arch.string()) +
                    ", a folder that holds it (a loop); not walked again",
                a + "noh_again: a symbolic link to the folder " +
                    Canonical(data.string()) +
                    ", already walked; its takes are indexed once"}));
  EXPECT_EQ(Stored(db, take).path, take);  // stored by its real path
  fs::remove(gone);
  IngestOptions prune = Options(db, {arch.string()});
  prune.prune = true;
  EXPECT_EQ(MustIngest(prune).pruned, 1);
  EXPECT_NE(Stored(db, take).id, 0);
}

// Regression (issue 19.3): `--metadata n1.csv`, then `--metadata n2.csv`
// giving another performer reported "0 changed" and kept n1's, even after
// n1.csv was deleted. The catalog remembers both and re-reads them; the
// one given last wins; an edit is seen without giving the file again; a
// deleted manifest's values are kept and reported until forgotten.
TEST(Ingest, RegressionANewerManifestOverridesAnOlderOne) {
  Archive a;
  MustIngest(Options(a.db, {a.folder()}));
  const std::string n1 = a.dir.file("n1.csv"), n2 = a.dir.file("n2.csv");
  WriteFile(n1, "path,performer\n" + a.files[0] + ",First Name\n");
  WriteFile(n2, "path,performer\n" + a.files[0] + ",Second Name\n");
  IngestOptions o = Options(a.db, {a.folder()});
  o.metadata = {n1};
  EXPECT_EQ(MustIngest(o).metadata_changed, 1);
  o.metadata = {n2};
  IngestReport r = MustIngest(o);
  EXPECT_EQ(r.metadata_changed, 1) << SummaryLine(r);
  EXPECT_EQ(Stored(a.db, a.files[0]).metadata.at("performer"), "Second Name");
  ASSERT_EQ(r.metadata_notes.size(), 1u);
  EXPECT_NE(r.metadata_notes[0].find("performer 'First Name' is not applied"),
            std::string::npos)
      << r.metadata_notes[0];
  // Given again, n1 is the more recent.
  o.metadata = {n1};
  EXPECT_EQ(MustIngest(o).metadata_changed, 1);
  EXPECT_EQ(Stored(a.db, a.files[0]).metadata.at("performer"), "First Name");
  // An edit of a remembered manifest applies on a plain run.
  WriteFile(n1, "path,performer\n" + a.files[0] + ",Edited Name\n");
  r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.metadata_changed, 1);
  EXPECT_EQ(r.manifests_edited, 1);
  EXPECT_EQ(Stored(a.db, a.files[0]).metadata.at("performer"), "Edited Name");
  // n1 deleted: its value is kept and reported, n2 does not take over.
  fs::remove(n1);
  r = MustIngest(Options(a.db, {a.folder()}));
  EXPECT_EQ(r.metadata_changed, 0);
  EXPECT_EQ(r.values_from_gone, 1);
  EXPECT_NE(SummaryLine(r).find("1 value from manifests no longer present"),
            std::string::npos)
      << SummaryLine(r);
  EXPECT_EQ(Stored(a.db, a.files[0]).metadata.at("performer"), "Edited Name");
  // Forgotten (with no PATH: only the manifests): n2's value applies.
  IngestOptions forget = Options(a.db, {});
  forget.metadata_forget = {n1};
  r = MustIngest(forget);
  EXPECT_TRUE(r.metadata_only);
  EXPECT_EQ(r.metadata_changed, 1);
  EXPECT_EQ(Stored(a.db, a.files[0]).metadata.at("performer"), "Second Name");
}

// Regression (issue 19.9): "30 warnings (-v prints them)", but -v on an
// unchanged archive printed nothing, as nothing was parsed. The warnings
// stored with unchanged takes are in the report.
TEST(Ingest, RegressionWarningsOfUnchangedTakesAreReported) {
  TempDir dir;
  WriteFile(dir.file("more.bvh"),
            ReadFile(FixturePath("bvh/frames_more_than_declared.bvh")));
  const std::string db = dir.file("k.db");
  IngestReport first = MustIngest(Options(db, {dir.path().string()}));
  ASSERT_FALSE(first.warnings.empty()) << SummaryLine(first);
  IngestReport again = MustIngest(Options(db, {dir.path().string()}));
  EXPECT_EQ(again.unchanged, 1);
  EXPECT_TRUE(again.warnings.empty());
  EXPECT_EQ(again.stored_warnings.size(), first.warnings.size());
  EXPECT_NE(SummaryLine(again).find("stored from earlier runs"),
            std::string::npos)
      << SummaryLine(again);
}

// Regression: a manifest of 5,004 bad lines shows 100 warnings and a line
// counting the rest; the summary line said "101 manifest warnings".
TEST(Ingest, RegressionTheSummaryCountsManifestWarningsNotListed) {
  Archive a;
  std::string manifest = "path,style\n";
  for (int i = 0; i < 250; ++i)
    manifest += "missing" + std::to_string(i) + ".bvh,X\n";
  for (int i = 0; i < 250; ++i) manifest += ",no path\n";
  WriteFile(a.folder() + "/kinesphere.csv", manifest);
  IngestReport r = MustIngest(Options(a.db, {a.folder()}));
  // 250 rows without a path (100 listed, a line for 150 more) and 250
  // rows matching no take.
  EXPECT_EQ(r.manifest_warnings.size(), 101u + 250u);
  EXPECT_NE(SummaryLine(r).find("(500 manifest warnings)"), std::string::npos)
      << SummaryLine(r);
}

// Regression (issue 24.8): when the disk filled up during a run, the
// indexer ended with the database error alone, no summary. The report
// says the run stopped, and counts what was written before.
TEST(Ingest, RegressionARunStoppedByAFullDiskStillReports) {
  TempDir dir;
  const fs::path takes = dir.path() / "takes";
  for (int i = 0; i < 200; ++i)
    WriteTake(takes, "t" + std::to_string(i) + ".bvh", Synth(12 + i % 7, i));
  const std::string db = dir.file("k.db");
  MustIngest(Options(db, {(takes / "t0.bvh").string()}));
  IngestOptions o = Options(db, {takes.string()}, 1);
  ::fflush(nullptr);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Files may grow to 1 MiB: the log of the batches soon passes it.
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit lim;
    lim.rlim_cur = lim.rlim_max = 1 << 20;
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(4);
    Result<IngestReport> r = Ingest(o);
    if (!r.ok()) {
      std::fprintf(stderr, "%s\n", r.status().message().c_str());
      ::_exit(5);
    }
    const std::string line = SummaryLine(*r);
    const bool said = !r->stopped.empty() &&
                      r->stopped.find(db) != std::string::npos &&
                      line.rfind("stopped early by a catalog error", 0) == 0 &&
                      r->indexed + r->unchanged < 200;
    if (!said)
      std::fprintf(stderr, "%s\n%s\n", r->stopped.c_str(), line.c_str());
    ::_exit(said ? 0 : 6);
  }
  int wstatus = 0;
  ASSERT_EQ(::waitpid(child, &wstatus, 0), child);
  ASSERT_TRUE(WIFEXITED(wstatus)) << "signal " << WTERMSIG(wstatus);
  EXPECT_EQ(WEXITSTATUS(wstatus), 0);
  // What was written stays, and the catalog still opens.
  auto c = OpenDb(db);
  ASSERT_TRUE(c);
  EXPECT_GE(c->List()->size(), 1u);
}

}  // namespace
}  // namespace kinesphere
