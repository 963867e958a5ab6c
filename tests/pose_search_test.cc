// Tests of query by pose (FindPose, FindSimilar: src/search/find_*.cc and
// what they use): sources, errors, the persisted index, the in-memory
// cache, invariance, and retrieval quality on the Bandai takes.
#include "kinesphere/pose_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/ingest.h"
#include "kinesphere/pose_index.h"
#include "kinesphere/query.h"
#include "kinesphere/read.h"
#include "raw_db.h"
#include "search/centring.h"
#include "store/blob_codec.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// An archive of synthetic takes with different arm-wave periods.
struct SynthArchive {
  TempDir dir;
  std::string db;
  SynthArchive() {
    fs::create_directory(dir.path() / "takes");
    for (int i = 0; i < 4; ++i) {
      synth::SynthOptions o;
      o.frames = 240;
      o.period_frames = 40 + 20 * i;
      testing::WriteFile(dir.file("takes/take" + std::to_string(i) + ".bvh"),
                         synth::SynthesizeBvh(o));
    }
    db = dir.file("a.db");
    IngestOptions io;
    io.db_path = db;
    io.paths = {dir.file("takes")};
    Result<IngestReport> r = Ingest(io);
    EXPECT_TRUE(r.ok()) << r.status().message();
  }
};

// Marker takes (TRC) of four synthetic dances, and the second again
// without its left wrist marker (the label gone from the file): partial
// descriptors, searched beside the index (issue 22).
struct MarkerArchive {
  TempDir dir;
  std::string db;
  MarkerArchive() {
    fs::create_directory(dir.path() / "takes");
    for (int i = 0; i < 4; ++i) {
      synth::SynthOptions o;
      o.dance = true;
      o.fps = 60;
      o.frames = 600;
      o.seed = 11 + i;
      testing::WriteFile(dir.file("d.bvh"), synth::SynthesizeBvh(o));
      Result<Motion> bvh = ReadMotion(dir.file("d.bvh"));
      EXPECT_TRUE(bvh.ok());
      Motion m = testing::MarkerTakeOf(*bvh);
      testing::WriteFile(dir.file("takes/dance" + std::to_string(i) + ".trc"),
                         testing::TrcText(m));
      if (i != 1) continue;
      const std::size_t P = m.point_count(), wrist = 6;  // LWRI
      EXPECT_EQ(m.point_names[wrist], "LWRI");
      Motion cut = m;
      cut.point_names.erase(cut.point_names.begin() + wrist);
      cut.positions.clear();
      for (int f = 0; f < m.frame_count; ++f)
        for (std::size_t p = 0; p < P; ++p)
          if (p != wrist)
            cut.positions.insert(cut.positions.end(), m.frame(f) + 3 * p,
                                 m.frame(f) + 3 * p + 3);
      testing::WriteFile(dir.file("takes/nowrist.trc"), testing::TrcText(cut));
    }
    db = dir.file("a.db");
    IngestOptions io;
    io.db_path = db;
    io.paths = {dir.file("takes")};
    Result<IngestReport> r = Ingest(io);
    EXPECT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->indexed, 5) << SummaryLine(*r);
    for (const std::string& f : r->failures) ADD_FAILURE() << f;
  }
  std::int64_t Id(const std::string& name) {
    auto cat = Catalog::Open(db, false);
    auto list = (*cat)->List();
    for (const PerformanceRecord& p : *list)
      if (fs::path(p.path).filename() == name) return p.id;
    return 0;
  }
};

TEST(PoseSearch, TheTakeWithoutAWristMarkerFindsTheOriginalFirst) {
  MarkerArchive a;
  const std::int64_t cut = a.Id("nowrist.trc"), original = a.Id("dance1.trc");
  ASSERT_NE(cut, 0);
  ASSERT_NE(original, 0);
  for (bool exact : {true, false}) {
    SimilarOptions so;
    so.db_path = a.db;
    so.performance = std::to_string(cut);
    so.exact = exact;
    so.exact_scan_below = 0;  // the index, beside the partial rows' scan
    Result<SimilarAnswer> r = FindSimilar(so);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->results.size(), 4u);
    EXPECT_EQ(r->results[0].performance_id, original) << "exact " << exact;
    EXPECT_EQ(r->results[0].partial, r->query_keyframes);
    // Its key-frames are not all the original's (the volume of 17 markers
    // is another curve), so not 0; far nearer than any other dance.
    EXPECT_LT(r->results[0].score, 0.5);
    EXPECT_GT(r->results[1].score, 3 * r->results[0].score);
    // And the other way round.
    so.performance = std::to_string(original);
    r = FindSimilar(so);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->results[0].performance_id, cut);
  }
}

// Regression (issue 22): a take missing a marker throughout had no 10 fps
// rows, so similar's second stage gave it no movement score and ranked it
// after every take with one: the original's query found another dance
// first. Its rows are partial now, compared over their shared bones.
TEST(PoseSearch, ATakeMissingAMarkerThroughoutIsComparedByMovement) {
  MarkerArchive a;
  const std::int64_t cut = a.Id("nowrist.trc"), original = a.Id("dance1.trc");
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  Result<PoseTrack> track = (*cat)->Track(cut);
  ASSERT_TRUE(track.ok()) << track.status().message();
  EXPECT_GT(track->size(), 50u);
  SimilarOptions so;
  so.db_path = a.db;
  so.performance = std::to_string(original);
  Result<SimilarAnswer> r = FindSimilar(so);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_FALSE(r->results.empty());
  EXPECT_EQ(r->results[0].performance_id, cut);
  for (const SimilarMatch& m : r->results)
    EXPECT_TRUE(m.movement_score.has_value()) << m.path;
  // Centred as its key-frames are: far nearer than any other dance.
  ASSERT_GT(r->results.size(), 1u);
  EXPECT_LT(*r->results[0].movement_score, 0.5 * *r->results[1].movement_score);
}

// The index over the whole rows with the partial rows scanned beside it
// answers as a brute-force scan of everything, for whole and partial
// queries (fixed seeds: the takes', FLANN's).
TEST(PoseSearch, PartialRowsAnswerAsTheExactScan) {
  MarkerArchive a;
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  auto set = (*cat)->Descriptors(true, kDescriptorVersion);
  ASSERT_TRUE(set.ok());
  int partial_queries = 0;
  for (std::size_t i = 0; i < set->keyframe_ids.size(); i += 7) {
    PoseQueryOptions o;
    o.db_path = a.db;
    o.keyframe = set->keyframe_ids[i];
    o.n = 5;
    o.mirror = i % 2 == 0;
    o.exact_scan_below = 0;
    Result<PoseAnswer> fast = FindPose(o);
    o.exact = true;
    Result<PoseAnswer> slow = FindPose(o);
    ASSERT_TRUE(fast.ok() && slow.ok());
    partial_queries += fast->query_bones != kAllBones;
    ASSERT_EQ(fast->results.size(), slow->results.size());
    for (std::size_t r = 0; r < fast->results.size(); ++r) {
      EXPECT_EQ(fast->results[r].keyframe_id, slow->results[r].keyframe_id);
      EXPECT_NEAR(fast->results[r].distance, slow->results[r].distance, 1e-5);
      EXPECT_EQ(fast->results[r].matches, slow->results[r].matches);
      EXPECT_EQ(fast->results[r].bones, slow->results[r].bones);
    }
  }
  EXPECT_GT(partial_queries, 0);
}

TEST(PoseSearch, KeyframeQueryFindsItselfFirstAndExcludeSelfDropsIt) {
  SynthArchive a;
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  auto perfs = (*cat)->List();
  ASSERT_TRUE(perfs.ok());
  ASSERT_EQ(perfs->size(), 4u);
  auto kfs = (*cat)->Keyframes(perfs->front().id, true);
  ASSERT_TRUE(kfs.ok());
  ASSERT_FALSE(kfs->empty());
  ASSERT_FALSE(kfs->front().descriptor.empty());
  PoseQueryOptions o;
  o.db_path = a.db;
  o.exact_scan_below = 0;  // exercise the index on a small catalog
  o.keyframe = kfs->front().id;
  Result<PoseAnswer> r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->results.size(), 4u);  // one per performance
  EXPECT_EQ(r->results[0].performance_id, perfs->front().id);
  EXPECT_NEAR(r->results[0].distance, 0.0, 1e-6);
  EXPECT_GE(r->results[0].matches, 1);
  std::set<std::int64_t> seen;
  for (const auto& m : r->results)
    EXPECT_TRUE(seen.insert(m.performance_id).second);
  EXPECT_TRUE(r->index_rebuilt);
  o.exclude_self = true;
  r = FindPose(o);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->results.size(), 3u);
  for (const auto& m : r->results)
    EXPECT_NE(m.performance_id, perfs->front().id);
  EXPECT_FALSE(r->index_rebuilt) << "rebuilt although nothing changed";
}

TEST(PoseSearch, IndexIsRebuiltWhenTheArchiveChanges) {
  SynthArchive a;
  PoseQueryOptions o;
  o.db_path = a.db;
  o.exact_scan_below = 0;  // exercise the index on a small catalog
  o.keyframe = 1;
  ASSERT_TRUE(FindPose(o).ok());
  ASSERT_FALSE(FindPose(o)->index_rebuilt);
  synth::SynthOptions s;
  s.frames = 200;
  s.period_frames = 52;
  testing::WriteFile(a.dir.file("takes/new.bvh"), synth::SynthesizeBvh(s));
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes")};
  ASSERT_TRUE(Ingest(io).ok());
  Result<PoseAnswer> r = FindPose(o);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->index_rebuilt);
  EXPECT_EQ(r->results.size(), 5u);
}

// The persisted index carries its own copy of the descriptors, so it must
// never be taken for another catalog's: one copied over from a catalog at
// the same generation is rebuilt, not used.
TEST(PoseSearch, AnIndexFileOfAnotherCatalogIsNotUsed) {
  SynthArchive a, b;
  // Different contents in b, same number of Puts.
  for (int i = 0; i < 4; ++i) {
    synth::SynthOptions s;
    s.frames = 240;
    s.period_frames = 30 + 7 * i;
    s.seed = 100 + i;
    testing::WriteFile(b.dir.file("takes/take" + std::to_string(i) + ".bvh"),
                       synth::SynthesizeBvh(s));
  }
  IngestOptions io;
  io.db_path = b.db;
  io.paths = {b.dir.file("takes")};
  ASSERT_TRUE(Ingest(io).ok());
  {
    // Bring a to b's generation with as many re-indexes.
    IngestOptions force;
    force.db_path = a.db;
    force.paths = {a.dir.file("takes")};
    force.force = true;
    ASSERT_TRUE(Ingest(force).ok());
  }
  auto ca = Catalog::Open(a.db, false);
  auto cb = Catalog::Open(b.db, false);
  ASSERT_TRUE(ca.ok() && cb.ok());
  ASSERT_EQ(*(*ca)->Generation(), *(*cb)->Generation());

  PoseQueryOptions o;
  o.db_path = b.db;
  o.exact_scan_below = 0;  // exercise the index on a small catalog
  o.keyframe = (*cb)->Descriptors(true, kDescriptorVersion)->keyframe_ids.at(0);
  ASSERT_TRUE(FindPose(o).ok());
  fs::copy_file(b.db + ".poses-selected-context-centred.idx",
                a.db + ".poses-selected-context-centred.idx",
                fs::copy_options::overwrite_existing);
  o.db_path = a.db;
  o.keyframe = (*ca)->Descriptors(true, kDescriptorVersion)->keyframe_ids.at(0);
  Result<PoseAnswer> approx = FindPose(o);
  ASSERT_TRUE(approx.ok()) << approx.status().message();
  EXPECT_TRUE(approx->index_rebuilt);
  o.exact = true;
  Result<PoseAnswer> exact = FindPose(o);
  ASSERT_TRUE(exact.ok());
  ASSERT_EQ(approx->results.size(), exact->results.size());
  for (std::size_t i = 0; i < exact->results.size(); ++i) {
    EXPECT_EQ(approx->results[i].keyframe_id, exact->results[i].keyframe_id);
    EXPECT_EQ(approx->results[i].matches, exact->results[i].matches);
  }
  o.exact = false;
  EXPECT_FALSE(FindPose(o)->index_rebuilt);
}

// Issue 13, item 4: the index file is mapped and checked as it is read; a
// damaged one (a flipped byte in the header or in the stored descriptors,
// a truncation) is found at load or by the search, and the query rebuilds
// it and answers as before, never crashes or answers from bad bytes.
TEST(PoseSearch, ACorruptedOrTruncatedIndexFileIsRebuilt) {
  SynthArchive a;
  PoseQueryOptions o;
  o.db_path = a.db;
  o.exact_scan_below = 0;  // the index file, not the scan
  o.keyframe = 1;
  Result<PoseAnswer> first = FindPose(o);
  ASSERT_TRUE(first.ok()) << first.status().message();
  SimilarOptions so;
  so.db_path = a.db;
  so.performance = "1";
  so.exact_scan_below = 0;
  Result<SimilarAnswer> sim_first = FindSimilar(so);
  ASSERT_TRUE(sim_first.ok()) << sim_first.status().message();
  const std::string path = a.db + ".poses-selected-context-centred.idx";
  const std::string good = testing::ReadFile(path);
  ASSERT_GT(good.size(), 4096u);
  std::uint64_t data_at;
  std::memcpy(&data_at, good.data() + 80, 8);
  std::map<std::string, std::string> damaged;
  damaged["header byte"] = good;
  damaged["header byte"][20] ^= 0x04;
  damaged["descriptor byte"] = good;
  damaged["descriptor byte"][data_at + 10] ^= 0x40;
  damaged["truncated end"] = good.substr(0, good.size() - 5);
  damaged["truncated header"] = good.substr(0, 100);
  for (const auto& [what, bytes] : damaged) {
    testing::WriteFile(path, bytes);
    std::ostringstream notes;
    o.notes = &notes;
    Result<PoseAnswer> r = FindPose(o);
    ASSERT_TRUE(r.ok()) << what << ": " << r.status().message();
    EXPECT_TRUE(r->index_rebuilt) << what;
    ASSERT_EQ(r->results.size(), first->results.size()) << what;
    for (std::size_t i = 0; i < r->results.size(); ++i) {
      EXPECT_EQ(r->results[i].keyframe_id, first->results[i].keyframe_id);
      EXPECT_EQ(r->results[i].distance, first->results[i].distance);
      EXPECT_EQ(r->results[i].matches, first->results[i].matches);
    }
    if (what == "descriptor byte")  // found by the search, not the load
      EXPECT_NE(notes.str().find(path + ": "), std::string::npos)
          << notes.str();
    o.notes = nullptr;
    EXPECT_FALSE(FindPose(o)->index_rebuilt) << what << ": not saved again";

    testing::WriteFile(path, bytes);
    Result<SimilarAnswer> sr = FindSimilar(so);
    ASSERT_TRUE(sr.ok()) << what << ": " << sr.status().message();
    EXPECT_TRUE(sr->index_rebuilt) << what;
    ASSERT_EQ(sr->results.size(), sim_first->results.size()) << what;
    for (std::size_t i = 0; i < sr->results.size(); ++i) {
      EXPECT_EQ(sr->results[i].performance_id,
                sim_first->results[i].performance_id);
      EXPECT_EQ(sr->results[i].score, sim_first->results[i].score);
    }
  }
}

// similar and pose read a candidate's rows from the mapped index file
// (by the take's key-frame id range) instead of the catalog: the scores
// and match counts are the same as from the exact scan's own rows.
TEST(PoseSearch, RowsReadFromTheIndexFileScoreAsTheCatalogsRows) {
  SynthArchive a;
  SimilarOptions file;
  file.db_path = a.db;
  file.performance = "1";
  file.n = 50;
  file.exact_scan_below = 0;  // the index file
  SimilarOptions scan = file;
  scan.exact = true;
  Result<SimilarAnswer> f = FindSimilar(file), e = FindSimilar(scan);
  ASSERT_TRUE(f.ok() && e.ok());
  ASSERT_FALSE(f->results.empty());
  std::map<std::int64_t, double> exact_score;
  for (const SimilarMatch& m : e->results)
    exact_score[m.performance_id] = m.score;
  int compared = 0;
  for (const SimilarMatch& m : f->results) {
    if (!exact_score.count(m.performance_id)) continue;
    EXPECT_EQ(m.score, exact_score[m.performance_id]) << m.performance_id;
    ++compared;
  }
  EXPECT_GT(compared, 0);
  PoseQueryOptions pf;
  pf.db_path = a.db;
  pf.keyframe = 1;
  pf.n = 50;
  pf.exact_scan_below = 0;
  PoseQueryOptions pe = pf;
  pe.exact = true;
  Result<PoseAnswer> pfa = FindPose(pf), pea = FindPose(pe);
  ASSERT_TRUE(pfa.ok() && pea.ok());
  std::map<std::int64_t, int> exact_matches;
  for (const PoseMatch& m : pea->results)
    exact_matches[m.performance_id] = m.matches;
  compared = 0;
  for (const PoseMatch& m : pfa->results) {
    if (!exact_matches.count(m.performance_id)) continue;
    EXPECT_EQ(m.matches, exact_matches[m.performance_id]) << m.performance_id;
    ++compared;
  }
  EXPECT_GT(compared, 0);
}

// Regression (issue 12, serve_bench): match counting of an index kept in
// memory rules rows out by their sketch (row_sketch.h) before reading
// them; the counts are those of the index file's rows, read in full, at
// every radius, also a radius equal to a result's own distance (a row on
// the boundary counts).
TEST(PoseSearch, MatchCountsFromTheSketchAreTheRowsOwn) {
  SynthArchive a;
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  auto kfs = (*cat)->Keyframes((*cat)->List()->front().id, true);
  ASSERT_TRUE(kfs.ok());
  ASSERT_GE(kfs->size(), 4u);
  PoseIndexCache cache;
  int compared = 0, counted = 0;
  for (const KeyframeRecord& k : *kfs) {
    PoseQueryOptions file;
    file.db_path = a.db;
    file.keyframe = k.id;
    file.n = 50;
    file.exact_scan_below = 0;
    Result<PoseAnswer> first = FindPose(file);
    ASSERT_TRUE(first.ok()) << first.status().message();
    std::vector<double> radii = {0.05, 0.3, 1.0, 3.0};
    for (const PoseMatch& m : first->results) radii.push_back(m.distance);
    for (double radius : radii) {
      file.match_radius = radius;
      PoseQueryOptions kept = file;
      kept.index_cache = &cache;
      Result<PoseAnswer> f = FindPose(file), c = FindPose(kept);
      ASSERT_TRUE(f.ok() && c.ok());
      std::map<std::int64_t, int> from_file;
      for (const PoseMatch& m : f->results)
        from_file[m.performance_id] = m.matches;
      for (const PoseMatch& m : c->results) {
        if (!from_file.count(m.performance_id)) continue;
        EXPECT_EQ(m.matches, from_file[m.performance_id])
            << "key-frame " << k.id << " radius " << radius << " performance "
            << m.performance_id;
        ++compared;
        counted += m.matches;
      }
    }
  }
  EXPECT_GT(compared, 100);
  EXPECT_GT(counted, 0);
}

TEST(PoseSearch, APrunedTakeIsNeverAnswered) {
  SynthArchive a;
  PoseQueryOptions o;
  o.db_path = a.db;
  o.exact_scan_below = 0;  // exercise the index on a small catalog
  o.keyframe = 1;
  ASSERT_EQ(FindPose(o)->results.size(), 4u);
  fs::remove(a.dir.file("takes/take3.bvh"));
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes")};
  io.prune = true;
  ASSERT_TRUE(Ingest(io).ok());
  Result<PoseAnswer> r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->index_rebuilt);
  ASSERT_EQ(r->results.size(), 3u);
  for (const PoseMatch& m : r->results)
    EXPECT_EQ(m.path.find("take3"), std::string::npos) << m.path;
}

// Regression (issue 9, fault 6): the index tag was (catalog id,
// generation). A restored backup has the original's id, and after one new
// Put its generation, with other content: the saved index of the
// original's later state was trusted and answered with another take at
// distance 0. The tag now holds the random token of the last commit.
TEST(PoseSearch, ARestoredBackupNeverMeetsAStaleIndex) {
  SynthArchive a;
  fs::copy_file(a.db, a.dir.file("backup.db"));
  auto add = [&](const std::string& name, int period, unsigned seed) {
    synth::SynthOptions s;
    s.frames = 240;
    s.period_frames = period;
    s.seed = seed;
    testing::WriteFile(a.dir.file("takes/" + name), synth::SynthesizeBvh(s));
    IngestOptions io;
    io.db_path = a.db;
    io.paths = {a.dir.file("takes/" + name)};
    ASSERT_TRUE(Ingest(io).ok());
  };
  add("later.bvh", 33, 51);
  PoseQueryOptions o;
  o.db_path = a.db;
  o.exact_scan_below = 0;
  o.keyframe = 1;
  Result<PoseAnswer> before = FindPose(o);
  ASSERT_TRUE(before.ok()) << before.status().message();
  EXPECT_TRUE(before->index_rebuilt);  // saved for the state with later.bvh
  const std::int64_t gen = *(*Catalog::Open(a.db, false))->Generation();
  // Restore the backup (WAL files go with the database they belong to),
  // then write something else to reach the same generation.
  for (const char* ext : {"", "-wal", "-shm"}) fs::remove(a.db + ext);
  fs::copy_file(a.dir.file("backup.db"), a.db);
  fs::remove(a.dir.file("takes/later.bvh"));
  add("other.bvh", 71, 52);
  ASSERT_EQ(*(*Catalog::Open(a.db, false))->Generation(), gen);
  Result<PoseAnswer> after = FindPose(o);
  ASSERT_TRUE(after.ok()) << after.status().message();
  EXPECT_TRUE(after->index_rebuilt) << "the index of another state was used";
  o.exact = true;
  Result<PoseAnswer> exact = FindPose(o);
  ASSERT_TRUE(exact.ok());
  ASSERT_EQ(after->results.size(), exact->results.size());
  for (std::size_t i = 0; i < exact->results.size(); ++i) {
    EXPECT_EQ(after->results[i].path, exact->results[i].path);
    EXPECT_NEAR(after->results[i].distance, exact->results[i].distance, 1e-5);
  }
}

// Regressions (issue 9, faults 8 and 9, and messages): --time was converted
// with lround before any check (1e300 answered for frame 0, 143165580.53
// for frame 120, nan was "needs --frame N or --time S"); -n >= 107374183
// overflowed 20 * n; --keyframe -5 said "give exactly one pose"; a 1e308
// coordinate said "body size is zero"; duplicate JSON keys were accepted.
TEST(PoseSearch, OutOfRangeTimesCountsAndValuesAreRefused) {
  SynthArchive a;
  auto err = [&](PoseQueryOptions o) {
    o.db_path = a.db;
    Result<PoseAnswer> r = FindPose(o);
    EXPECT_FALSE(r.ok()) << "answered for frame "
                         << (r.ok() && !r->results.empty() ? r->results[0].frame
                                                           : -1);
    return r.ok() ? std::string() : r.status().message();
  };
  for (double t : {1e300, 143165580.53, -0.5, 4.0 + 1.0 / 60,
                   std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    PoseQueryOptions o;
    o.file = a.dir.file("takes/take0.bvh");
    o.time_s = t;
    EXPECT_NE(err(o).find("is out of range: the take lasts 4.000 s"),
              std::string::npos)
        << t;
  }
  {
    PoseQueryOptions o;  // the last frame's time is in range
    o.db_path = a.db;
    o.file = a.dir.file("takes/take0.bvh");
    o.time_s = 239 / 60.0;
    EXPECT_TRUE(FindPose(o).ok());
  }
  for (int n :
       {0, -1, kMaxResults + 1, 107374183, std::numeric_limits<int>::max()}) {
    PoseQueryOptions o;
    o.keyframe = 1;
    o.n = n;
    EXPECT_EQ(err(o), "-n must be between 1 and 1000") << n;
  }
  {
    PoseQueryOptions o;
    o.keyframe = -5;
    EXPECT_EQ(err(o), "no key-frame with id -5");
  }
  Result<Motion> m = ReadMotion(a.dir.file("takes/take0.bvh"));
  ASSERT_TRUE(m.ok());
  nlohmann::json joints = nlohmann::json::object();
  for (std::size_t p = 0; p < m->point_count(); ++p)
    joints[m->point_names[p]] = {m->frame(0)[3 * p], m->frame(0)[3 * p + 1],
                                 m->frame(0)[3 * p + 2]};
  joints[m->point_names[0]] = {1e308, 0, 0};
  testing::WriteFile(
      a.dir.file("huge.json"),
      nlohmann::json{{"unit", "cm"}, {"up", "y"}, {"joints", joints}}.dump());
  PoseQueryOptions o;
  o.pose_json = a.dir.file("huge.json");
  EXPECT_NE(err(o).find("beyond any body"), std::string::npos) << err(o);
  testing::WriteFile(a.dir.file("twice.json"),
                     R"({"unit": "cm", "unit": "m", "up": "y", "joints": {}})");
  o.pose_json = a.dir.file("twice.json");
  EXPECT_NE(err(o).find("twice.json: the key \"unit\" appears twice"),
            std::string::npos)
      << err(o);
}

// Issue 11: copies of one recording (the same content at two paths) answer
// once, naming the other paths, and do not take the place of another
// recording in the n results.
TEST(PoseSearch, CopiesOfOneRecordingAnswerOnce) {
  SynthArchive a;
  fs::create_directories(a.dir.path() / "copies");
  fs::copy_file(a.dir.file("takes/take1.bvh"), a.dir.file("copies/t1.bvh"));
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes"), a.dir.file("copies")};
  ASSERT_TRUE(Ingest(io).ok());
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  Result<PerformanceRecord> take0 =
      (*cat)->FindOne(a.dir.file("takes/take0.bvh"));
  ASSERT_TRUE(take0.ok());
  Result<std::vector<KeyframeRecord>> kfs = (*cat)->Keyframes(take0->id, true);
  ASSERT_TRUE(kfs.ok() && !kfs->empty());
  PoseQueryOptions o;
  o.db_path = a.db;
  o.keyframe = kfs->front().id;
  o.n = 4;
  Result<PoseAnswer> r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->results.size(), 4u);  // take0..3, one each
  int with_copy = 0;
  for (const PoseMatch& m : r->results) {
    EXPECT_NE(m.path, a.dir.file("copies/t1.bvh"));
    if (m.path == a.dir.file("takes/take1.bvh")) {
      EXPECT_EQ(m.same_recording,
                std::vector<std::string>{a.dir.file("copies/t1.bvh")});
      ++with_copy;
    }
  }
  EXPECT_EQ(with_copy, 1);
  SimilarOptions so;
  so.db_path = a.db;
  so.performance = std::to_string(take0->id);
  so.n = 3;
  Result<SimilarAnswer> sim = FindSimilar(so);
  ASSERT_TRUE(sim.ok()) << sim.status().message();
  ASSERT_EQ(sim->results.size(), 3u);
  std::set<std::string> paths;
  for (const SimilarMatch& m : sim->results) paths.insert(m.path);
  EXPECT_EQ(paths, (std::set<std::string>{a.dir.file("takes/take1.bvh"),
                                          a.dir.file("takes/take2.bvh"),
                                          a.dir.file("takes/take3.bvh")}));
}

TEST(PoseSearch, ApproximateAnswersMatchExact) {
  SynthArchive a;
  auto cat = Catalog::Open(a.db, false);
  auto set = (*cat)->Descriptors(true, kDescriptorVersion);
  ASSERT_TRUE(set.ok());
  for (std::int64_t id : set->keyframe_ids) {
    PoseQueryOptions o;
    o.db_path = a.db;
    o.exact_scan_below = 0;  // exercise the index on a small catalog
    o.keyframe = id;
    Result<PoseAnswer> approx = FindPose(o);
    o.exact = true;
    Result<PoseAnswer> exact = FindPose(o);
    ASSERT_TRUE(approx.ok() && exact.ok());
    ASSERT_EQ(approx->results.size(), exact->results.size());
    for (std::size_t i = 0; i < exact->results.size(); ++i) {
      EXPECT_EQ(approx->results[i].performance_id,
                exact->results[i].performance_id);
      EXPECT_NEAR(approx->results[i].distance, exact->results[i].distance,
                  1e-6);
    }
  }
}

// Issue 21 §1: a key-frame query is centred by default: its distance to
// every key-frame is that of the two descriptors, each minus its own take's
// mean; --uncentred gives the plain distance; the index answers as the
// exact scan (fixed seeds: the synthetic takes) in both forms.
TEST(PoseSearch, CentredDistancesAreThoseOfTheCentredDescriptors) {
  SynthArchive a;
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  auto set = (*cat)->Descriptors(true, kDescriptorVersion);
  auto means = (*cat)->TakeMeans();
  ASSERT_TRUE(set.ok() && means.ok());
  ASSERT_EQ(means->size(), 4u);
  const std::size_t d = kDescriptorDim;
  const auto row = [&](std::size_t r, bool centred) {
    std::vector<float> v(set->values.begin() + r * d,
                         set->values.begin() + (r + 1) * d);
    // Centred as the search centres (a missing bone stays 0, a present one
    // never becomes 0: search/centring.h).
    if (centred)
      EXPECT_TRUE(
          internal::Centre(means->at(set->performance_ids[r]), &v).ok());
    return v;
  };
  for (std::size_t q = 0; q < set->keyframe_ids.size(); q += 7) {
    for (bool centred : {true, false}) {
      // The nearest distance per other performance, by hand.
      std::map<std::int64_t, double> best;
      for (std::size_t r = 0; r < set->keyframe_ids.size(); ++r) {
        if (set->performance_ids[r] == set->performance_ids[q]) continue;
        const double dist =
            DescriptorDistance(row(q, centred), row(r, centred));
        auto it = best.find(set->performance_ids[r]);
        if (it == best.end() || dist < it->second)
          best[set->performance_ids[r]] = dist;
      }
      for (bool exact : {true, false}) {
        PoseQueryOptions o;
        o.db_path = a.db;
        o.keyframe = set->keyframe_ids[q];
        o.exclude_self = true;
        o.uncentred = !centred;
        o.exact = exact;
        o.exact_scan_below = 0;
        Result<PoseAnswer> ans = FindPose(o);
        ASSERT_TRUE(ans.ok()) << ans.status().message();
        EXPECT_EQ(ans->centred, centred);
        ASSERT_EQ(ans->results.size(), best.size());
        for (const PoseMatch& m : ans->results)
          EXPECT_NEAR(m.distance, best.at(m.performance_id), 1e-4)
              << "query " << q << (centred ? " centred" : " uncentred")
              << (exact ? " exact" : " index");
        EXPECT_DOUBLE_EQ(ans->far_beyond,
                         centred ? kNothingCloseCentred : kNothingCloseContext);
      }
    }
  }
}

// Issue 21 §2: similar's best (at most kRerankTakes) come first ordered by
// their movement score, the CSD of the two takes' centred 10 fps rows;
// --no-rerank leaves the key-pose order.
TEST(PoseSearch, SimilarReranksItsBestByMovement) {
  SynthArchive a;
  SimilarOptions o;
  o.db_path = a.db;
  o.file = a.dir.file("takes/take2.bvh");
  Result<SimilarAnswer> re = FindSimilar(o);
  ASSERT_TRUE(re.ok()) << re.status().message();
  EXPECT_TRUE(re->centred);
  ASSERT_EQ(re->results.size(), 3u);  // the query's recording left out
  EXPECT_EQ(re->reranked, 3);
  for (std::size_t i = 0; i < re->results.size(); ++i) {
    ASSERT_TRUE(re->results[i].movement_score.has_value()) << i;
    if (i > 0)
      EXPECT_LE(*re->results[i - 1].movement_score,
                *re->results[i].movement_score);
  }
  o.no_rerank = true;
  Result<SimilarAnswer> plain = FindSimilar(o);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->reranked, 0);
  for (std::size_t i = 1; i < plain->results.size(); ++i)
    EXPECT_LE(plain->results[i - 1].score, plain->results[i].score);
  for (const SimilarMatch& m : plain->results)
    EXPECT_FALSE(m.movement_score.has_value());
}

// Two takes whose 10 fps rows make more than kRerankMaxPairs pairs are not
// compared by movement (an hour-long query would cost minutes): the answer
// says so and keeps their first-stage order.
TEST(PoseSearch, SimilarDoesNotRerankTakesTooLongToCompare) {
  TempDir dir;
  fs::create_directory(dir.path() / "takes");
  for (int i = 0; i < 2; ++i) {
    synth::SynthOptions o;
    o.fps = 30;
    o.frames = 30 * 110;  // 1,100 rows: 1.21M pairs with the other
    o.period_frames = 40 + 8 * i;
    testing::WriteFile(dir.file("takes/long" + std::to_string(i) + ".bvh"),
                       synth::SynthesizeBvh(o));
  }
  IngestOptions io;
  io.db_path = dir.file("a.db");
  io.paths = {dir.file("takes")};
  ASSERT_TRUE(Ingest(io).ok());
  SimilarOptions o;
  o.db_path = io.db_path;
  o.performance = "long0.bvh";
  Result<SimilarAnswer> ans = FindSimilar(o);
  ASSERT_TRUE(ans.ok()) << ans.status().message();
  ASSERT_EQ(ans->results.size(), 1u);
  EXPECT_FALSE(ans->results[0].movement_score.has_value());
  EXPECT_EQ(ans->reranked, 0);
  ASSERT_EQ(ans->notes.size(), 1u);
  EXPECT_NE(ans->notes[0].find("1 of the 10 best takes were not compared by "
                               "movement"),
            std::string::npos)
      << ans->notes[0];
}

// A single pose has no take: never centred, and the answer says so.
TEST(PoseSearch, APoseInJsonIsSearchedUncentred) {
  SynthArchive a;
  Result<Motion> m = ReadMotion(a.dir.file("takes/take1.bvh"));
  ASSERT_TRUE(m.ok());
  std::string json = "{\"unit\": \"cm\", \"up\": \"y\", \"joints\": {";
  for (std::size_t p = 0; p < m->point_count(); ++p) {
    const double* x = m->frame(15) + 3 * p;
    json += (p ? ", \"" : "\"") + m->point_names[p] + "\": [" +
            std::to_string(x[0]) + ", " + std::to_string(x[1]) + ", " +
            std::to_string(x[2]) + "]";
  }
  json += "}}";
  testing::WriteFile(a.dir.file("pose.json"), json);
  PoseQueryOptions o;
  o.db_path = a.db;
  o.pose_json = a.dir.file("pose.json");
  Result<PoseAnswer> ans = FindPose(o);
  ASSERT_TRUE(ans.ok()) << ans.status().message();
  EXPECT_FALSE(ans->centred);
  EXPECT_EQ(ans->form, PoseForm::kSingle);
  o.pose_json.clear();
  o.file = a.dir.file("takes/take1.bvh");
  o.frame = 15;
  ans = FindPose(o);
  ASSERT_TRUE(ans.ok()) << ans.status().message();
  EXPECT_TRUE(ans->centred);
}

TEST(PoseSearch, FileFrameTimeAndJsonSources) {
  SynthArchive a;
  PoseQueryOptions o;
  o.db_path = a.db;
  o.file = a.dir.file("takes/take1.bvh");
  o.frame = 15;
  Result<PoseAnswer> byframe = FindPose(o);
  ASSERT_TRUE(byframe.ok()) << byframe.status().message();
  ASSERT_FALSE(byframe->self.empty());
  o.frame.reset();
  o.time_s = 15 / 60.0;
  Result<PoseAnswer> bytime = FindPose(o);
  ASSERT_TRUE(bytime.ok());
  EXPECT_EQ(bytime->results[0].keyframe_id, byframe->results[0].keyframe_id);

  // The same pose as joint positions in JSON (metres, z-up, moved).
  Result<Motion> m = ReadMotion(a.dir.file("takes/take1.bvh"));
  ASSERT_TRUE(m.ok());
  nlohmann::json joints = nlohmann::json::object();
  const double* x = m->frame(15);
  for (std::size_t p = 0; p < m->point_count(); ++p)
    joints[m->point_names[p]] = {x[3 * p] / 100 + 3, -x[3 * p + 2] / 100,
                                 x[3 * p + 1] / 100};
  testing::WriteFile(
      a.dir.file("pose.json"),
      nlohmann::json{{"unit", "m"}, {"up", "z"}, {"joints", joints}}.dump());
  PoseQueryOptions j;
  j.db_path = a.db;
  j.pose_json = a.dir.file("pose.json");
  Result<PoseAnswer> byjson = FindPose(j);
  ASSERT_TRUE(byjson.ok()) << byjson.status().message();
  // Every synthetic take reaches the same extreme poses, so the best
  // distances tie near 0; single-frame JSON has its own body size.
  EXPECT_NEAR(byframe->results[0].distance, 0.0, 1e-4);
  EXPECT_NEAR(byjson->results[0].distance, 0.0, 1e-3);
}

// --pose-json with some joints (the arms) searches over the bones they
// form and says so; a name that forms nothing is named, with a guess;
// broken JSON says where.
TEST(PoseSearch, APartialPoseSearchesItsBones) {
  SynthArchive a;
  Result<Motion> m = ReadMotion(a.dir.file("takes/take1.bvh"));
  ASSERT_TRUE(m.ok());
  const double* x = m->frame(15);
  const std::set<std::string> arms = {"Neck",     "LeftArm",  "LeftForeArm",
                                      "LeftHand", "RightArm", "RightForeArm",
                                      "RightHand"};
  const auto write = [&](const std::string& extra) {
    nlohmann::json joints = nlohmann::json::object();
    for (std::size_t p = 0; p < m->point_count(); ++p)
      if (arms.count(m->point_names[p]))
        joints[m->point_names[p]] = {x[3 * p], x[3 * p + 1], x[3 * p + 2]};
    if (!extra.empty()) joints[extra] = {0, 170, 0};
    testing::WriteFile(
        a.dir.file("arms.json"),
        nlohmann::json{{"unit", "cm"}, {"joints", joints}}.dump(1));
  };
  write("");
  PoseQueryOptions o;
  o.db_path = a.db;
  o.pose_json = a.dir.file("arms.json");
  Result<PoseAnswer> r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->form, PoseForm::kSingle);
  EXPECT_EQ(MissingBonesText(r->query_bones),
            "pelvis-chest, chest-neck, neck-head, pelvis-l_hip, l_hip-l_knee, "
            "l_knee-l_ankle, l_ankle-l_toe, pelvis-r_hip, r_hip-r_knee, "
            "r_knee-r_ankle, r_ankle-r_toe");
  ASSERT_FALSE(r->results.empty());
  EXPECT_NEAR(r->results[0].distance, 0.0, 1e-3);
  EXPECT_EQ(r->results[0].bones, r->query_bones);
  std::ostringstream table, json;
  ASSERT_TRUE(RunPose(o, OutputFormat::kTable, table).ok());
  EXPECT_NE(table.str().find("over the query's 6 of 17 bones"),
            std::string::npos)
      << table.str();
  ASSERT_TRUE(RunPose(o, OutputFormat::kJson, json).ok());
  EXPECT_NE(json.str().find("\"missing_bones\""), std::string::npos);

  write("Haed");
  r = FindPose(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(
                "'Haed' is not a joint name; did you mean 'Head'?"),
            std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("LeftForeArm"), std::string::npos);
  write("Noggin");
  r = FindPose(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("'Noggin' is not a joint name"),
            std::string::npos);

  testing::WriteFile(a.dir.file("broken.json"),
                     "{\n  \"unit\": \"cm\",\n  \"joints\": {,}\n}");
  o.pose_json = a.dir.file("broken.json");
  r = FindPose(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("broken.json:3:14: not valid JSON"),
            std::string::npos)
      << r.status().message();
}

TEST(PoseSearch, BadInputIsAClearError) {
  SynthArchive a;
  auto err = [&](PoseQueryOptions o) {
    if (o.db_path == PoseQueryOptions().db_path) o.db_path = a.db;
    Result<PoseAnswer> r = FindPose(o);
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.status().message();
  };
  PoseQueryOptions o;
  o.keyframe = 99999;
  EXPECT_EQ(err(o), "no key-frame with id 99999");
  o = {};
  o.file = a.dir.file("takes/take0.bvh");
  o.frame = 240;
  EXPECT_NE(
      err(o).find("frame 240 is out of range: the take has frames 0 to 239"),
      std::string::npos);
  o = {};
  o.file = testing::FixturePath("bvh/errors/error_nan.bvh");
  o.frame = 0;
  EXPECT_NE(err(o).find("error_nan.bvh:14:3: expected a finite number"),
            std::string::npos);
  o = {};
  testing::WriteFile(a.dir.file("bad_unit.json"),
                     R"({"unit": "furlong", "joints": {"Hips": [0, 0, 0]}})");
  o.pose_json = a.dir.file("bad_unit.json");
  EXPECT_NE(err(o).find("unknown unit 'furlong'"), std::string::npos);
  testing::WriteFile(
      a.dir.file("few.json"),
      R"({"unit": "cm", "joints": {"Hips": [0, 90, 0], "Head": [0, 160, 0]}})");
  o.pose_json = a.dir.file("few.json");
  EXPECT_NE(err(o).find(
                "cannot map the points onto the canonical body: no joint for"),
            std::string::npos)
      << err(o);
  testing::WriteFile(a.dir.file("broken.json"), "{\"unit\": ");
  o.pose_json = a.dir.file("broken.json");
  EXPECT_NE(err(o).find("not valid JSON"), std::string::npos);
  o = {};
  EXPECT_NE(err(o).find("give exactly one pose"), std::string::npos);
  // An empty archive: a message, not a crash.
  TempDir empty;
  ASSERT_TRUE(Catalog::Open(empty.file("e.db"), true).ok());
  o = {};
  o.db_path = empty.file("e.db");
  o.pose_json = a.dir.file("few.json");
  testing::WriteFile(a.dir.file("ok.json"), [&] {
    Result<Motion> m = ReadMotion(a.dir.file("takes/take0.bvh"));
    nlohmann::json joints;
    for (std::size_t p = 0; p < m->point_count(); ++p)
      joints[m->point_names[p]] = {m->frame(0)[3 * p], m->frame(0)[3 * p + 1],
                                   m->frame(0)[3 * p + 2]};
    return nlohmann::json{{"unit", "cm"}, {"joints", joints}}.dump();
  }());
  o.pose_json = a.dir.file("ok.json");
  EXPECT_NE(err(o).find("no key-frames with pose descriptors"),
            std::string::npos)
      << err(o);
}

// A Bandai take moved 3 m, turned 90 degrees about the up axis and scaled by
// 1.1 finds the original at the same frame with distance ~0.
TEST(PoseSearch, MovedTurnedScaledTakeFindsTheOriginal) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  const std::string src =
      shared + "/bandai2/dataset-2_raise-up-both-hands_active_001.bvh";
  std::string text = testing::ReadFile(src);
  // joint_Root (static, 6 channels first on every line) is given a constant
  // translation and yaw; every OFFSET and every position channel is scaled.
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  bool motion = false, after_time = false;
  std::vector<bool> is_position;  // per channel
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string w;
    ls >> w;
    if (!motion) {
      if (w == "OFFSET") {
        double x, y, z;
        ls >> x >> y >> z;
        out << "OFFSET " << x * 1.1 << ' ' << y * 1.1 << ' ' << z * 1.1 << '\n';
        continue;
      }
      if (w == "CHANNELS") {
        int n;
        ls >> n;
        for (int i = 0; i < n; ++i) {
          std::string c;
          ls >> c;
          is_position.push_back(c.find("position") != std::string::npos);
        }
      }
      if (w == "MOTION") motion = true;
      out << line << '\n';
      continue;
    }
    if (!after_time) {
      out << line << '\n';
      if (w == "Frame") after_time = true;
      continue;
    }
    std::istringstream vs(line);
    double v;
    std::size_t c = 0;
    while (vs >> v) {
      if (c == 0)
        v = 300;  // joint_Root Xposition: 3 m
      else if (c == 5)
        v = 90;  // joint_Root Yrotation
      else if (c >= 6 && is_position[c])
        v *= 1.1;
      out << v << ' ';
      ++c;
    }
    out << '\n';
  }
  TempDir dir;
  testing::WriteFile(dir.file("original.bvh"), text);
  testing::WriteFile(dir.file("moved.bvh"), out.str());
  IngestOptions io;
  io.db_path = dir.file("a.db");
  io.paths = {dir.path().string()};
  Result<IngestReport> rep = Ingest(io);
  ASSERT_TRUE(rep.ok() && rep->failed == 0) << rep.status().message();
  auto cat = Catalog::Open(io.db_path, false);
  auto found = (*cat)->Find("original.bvh");
  ASSERT_EQ(found->size(), 1u);
  auto kfs = (*cat)->Keyframes(found->front().id, true);
  ASSERT_FALSE(kfs->empty());
  for (const KeyframeRecord& k : *kfs) {
    PoseQueryOptions o;
    o.db_path = io.db_path;
    o.file = dir.file("moved.bvh");
    o.frame = k.frame;
    o.exclude_self = true;
    Result<PoseAnswer> r = FindPose(o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_FALSE(r->results.empty());
    EXPECT_EQ(r->results[0].path, dir.file("original.bvh"));
    EXPECT_EQ(r->results[0].frame, k.frame);
    EXPECT_LT(r->results[0].distance, 1e-3);
  }
}

// --exclude-self means the same recording: a byte-identical copy at another
// path and a symlinked path are "self"; a different take that shares the
// query's file name is not (regression: names were compared).
TEST(PoseSearch, ExcludeSelfMeansTheSameRecording) {
  SynthArchive a;
  fs::create_directories(a.dir.path() / "copies");
  fs::create_directories(a.dir.path() / "links");
  fs::create_directories(a.dir.path() / "other");
  fs::copy_file(a.dir.file("takes/take0.bvh"),
                a.dir.file("copies/renamed.bvh"));
  fs::create_symlink(a.dir.file("takes/take0.bvh"),
                     a.dir.file("links/take0_link.bvh"));
  synth::SynthOptions s;
  s.frames = 240;
  s.period_frames = 77;
  s.seed = 9;
  testing::WriteFile(a.dir.file("other/take0.bvh"), synth::SynthesizeBvh(s));
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes"), a.dir.file("copies"), a.dir.file("links"),
              a.dir.file("other")};
  Result<IngestReport> rep = Ingest(io);
  ASSERT_TRUE(rep.ok() && rep->failed == 0);
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  std::set<std::string> self_paths;
  for (const char* f :
       {"takes/take0.bvh", "copies/renamed.bvh", "links/take0_link.bvh"}) {
    Result<std::vector<PerformanceRecord>> p = (*cat)->Find(a.dir.file(f));
    if (p.ok() && p->size() == 1) self_paths.insert(p->front().path);
  }
  ASSERT_GE(self_paths.size(), 2u);  // the take and its renamed copy
  // An identical copy outside the catalog is the same recording too.
  fs::copy_file(a.dir.file("takes/take0.bvh"), a.dir.file("elsewhere.bvh"));
  Result<std::vector<PerformanceRecord>> take0 =
      (*cat)->Find(a.dir.file("takes/take0.bvh"));
  ASSERT_TRUE(take0.ok() && take0->size() == 1);
  Result<std::vector<KeyframeRecord>> kfs =
      (*cat)->Keyframes(take0->front().id, true);
  ASSERT_TRUE(kfs.ok() && !kfs->empty());
  for (const char* q : {"takes/take0.bvh", "links/take0_link.bvh",
                        "copies/renamed.bvh", "elsewhere.bvh"}) {
    PoseQueryOptions o;
    o.db_path = a.db;
    o.file = a.dir.file(q);
    o.frame = kfs->front().frame;
    o.n = 20;
    Result<PoseAnswer> all = FindPose(o);
    ASSERT_TRUE(all.ok()) << all.status().message();
    EXPECT_EQ(all->self.size(), self_paths.size()) << q;
    ASSERT_FALSE(all->results.empty());
    EXPECT_TRUE(self_paths.count(all->results[0].path)) << q;
    // The catalog stores descriptors as int16 (blob_codec.h): a fresh
    // descriptor of the same frame is within about 1e-4 of the stored one.
    EXPECT_LT(all->results[0].distance, 2e-4);
    o.exclude_self = true;
    Result<PoseAnswer> r = FindPose(o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    bool namesake = false;
    for (const PoseMatch& m : r->results) {
      EXPECT_FALSE(self_paths.count(m.path)) << q << " answered " << m.path;
      namesake |= m.path == a.dir.file("other/take0.bvh");
    }
    EXPECT_TRUE(namesake) << q << ": the other take0.bvh was excluded";
    // Without --exclude-self the recording answers once, naming its copies.
    EXPECT_EQ(all->results[0].same_recording.size(), self_paths.size() - 1);
    EXPECT_EQ(r->results.size(), all->results.size() - 1);
  }
}

// A pose unlike any in the archive (the body lying on the floor) is marked
// far; the archive's own poses are not.
TEST(PoseSearch, APoseUnlikeAnyIsMarkedFar) {
  SynthArchive a;
  Result<Motion> m = ReadMotion(a.dir.file("takes/take1.bvh"));
  ASSERT_TRUE(m.ok());
  const double* x = m->frame(15);
  for (bool lying : {false, true}) {
    nlohmann::json joints = nlohmann::json::object();
    for (std::size_t p = 0; p < m->point_count(); ++p)
      joints[m->point_names[p]] = {x[3 * p], x[3 * p + 1], x[3 * p + 2]};
    // The same coordinates read as z-up: the body lies along the floor.
    testing::WriteFile(
        a.dir.file("pose.json"),
        nlohmann::json{
            {"unit", "cm"}, {"up", lying ? "z" : "y"}, {"joints", joints}}
            .dump());
    PoseQueryOptions o;
    o.db_path = a.db;
    o.pose_json = a.dir.file("pose.json");
    Result<PoseAnswer> r = FindPose(o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_FALSE(r->results.empty());
    EXPECT_EQ(r->form, PoseForm::kSingle);
    EXPECT_DOUBLE_EQ(r->far_beyond, kNothingCloseSingle);
    EXPECT_EQ(r->results[0].far, lying) << r->results[0].distance;
    if (lying) EXPECT_GT(r->results[0].distance, kNothingCloseSingle);
  }
}

// Writes version-1 descriptors over a version-2 catalog, as a build before
// version 2 would have left it.
void DowngradeToVersion1(const std::string& db) {
  auto cat = Catalog::Open(db, false);
  ASSERT_TRUE(cat.ok());
  Result<std::vector<PerformanceRecord>> perfs = (*cat)->List();
  ASSERT_TRUE(perfs.ok());
  testing::RawDb raw(db);
  for (const PerformanceRecord& p : *perfs) {
    Result<Motion> m = ReadMotion(p.path);
    ASSERT_TRUE(m.ok());
    Result<SkeletonMap> map = MapSkeleton(m->point_names);
    ASSERT_TRUE(map.ok());
    Result<double> size = TakeBodySize(*m, *map);
    ASSERT_TRUE(size.ok());
    Result<std::vector<KeyframeRecord>> kfs = (*cat)->Keyframes(p.id, false);
    ASSERT_TRUE(kfs.ok());
    for (const KeyframeRecord& k : *kfs) {
      Result<std::vector<float>> d =
          FrameDescriptorV1(*m, *map, k.frame, *size);
      ASSERT_TRUE(d.ok());
      std::string hex;
      const std::string packed = internal::PackDescriptor(d->data(), d->size());
      const auto* bytes = reinterpret_cast<const unsigned char*>(packed.data());
      for (std::size_t i = 0; i < packed.size(); ++i) {
        static const char kHex[] = "0123456789abcdef";
        hex += kHex[bytes[i] >> 4];
        hex += kHex[bytes[i] & 15];
      }
      raw.Exec("UPDATE keyframes SET descriptor = X'" + hex +
               "' WHERE id = " + std::to_string(k.id));
    }
  }
  raw.Exec("UPDATE performances SET descriptor_version = 1");
}

// A catalog indexed before descriptor version 2 answers with its version-1
// descriptors and says to re-index; the next index run re-indexes exactly
// those takes and says so; then queries use version 2.
TEST(PoseSearch, OldDescriptorsAnswerUntilReindexed) {
  SynthArchive a;
  DowngradeToVersion1(a.db);
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  Result<std::vector<PerformanceRecord>> take2 =
      (*cat)->Find(a.dir.file("takes/take2.bvh"));
  ASSERT_TRUE(take2.ok() && take2->size() == 1);
  Result<std::vector<KeyframeRecord>> kfs =
      (*cat)->Keyframes(take2->front().id, true);
  ASSERT_TRUE(kfs.ok() && !kfs->empty());
  PoseQueryOptions o;
  o.db_path = a.db;
  o.file = a.dir.file("takes/take2.bvh");
  o.frame = kfs->front().frame;
  Result<PoseAnswer> old = FindPose(o);
  ASSERT_TRUE(old.ok()) << old.status().message();
  EXPECT_EQ(old->form, PoseForm::kV1);
  EXPECT_EQ(old->descriptor_version, 1);
  ASSERT_FALSE(old->results.empty());
  // The synthetic takes reach the same pose there: with int16 descriptors
  // (blob_codec.h) they tie, and take2 is among the best.
  bool found = false;
  for (const auto& m : old->results)
    found |= m.path == a.dir.file("takes/take2.bvh") &&
             m.distance <= old->results[0].distance + 1e-9;
  EXPECT_TRUE(found);
  EXPECT_LT(old->results[0].distance, 2e-4);  // int16 descriptors
  std::string notes;
  for (const std::string& n : old->notes) notes += n + "\n";
  EXPECT_NE(notes.find("re-index"), std::string::npos) << notes;

  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes")};
  Result<IngestReport> rep = Ingest(io);
  ASSERT_TRUE(rep.ok());
  EXPECT_EQ(rep->descriptors_upgraded, 4);
  EXPECT_EQ(rep->indexed, 4);
  EXPECT_NE(SummaryLine(*rep).find("4 re-indexed for pose descriptor version " +
                                   std::to_string(kDescriptorVersion)),
            std::string::npos)
      << SummaryLine(*rep);
  Result<PoseAnswer> now = FindPose(o);
  ASSERT_TRUE(now.ok());
  EXPECT_EQ(now->form, PoseForm::kContext);
  EXPECT_EQ(now->descriptor_version, kDescriptorVersion);
  EXPECT_TRUE(now->notes.empty());
  EXPECT_EQ(now->results[0].path, a.dir.file("takes/take2.bvh"));
  // Unchanged since: nothing more to re-index.
  rep = Ingest(io);
  ASSERT_TRUE(rep.ok());
  EXPECT_EQ(rep->descriptors_upgraded, 0);
  EXPECT_EQ(rep->unchanged, 4);
}

// Half re-indexed (a run interrupted, or part of an archive re-indexed):
// the query searches only the newest version, never both in one index, and
// names how many performances it left out.
TEST(PoseSearch, MixedVersionsSearchTheNewestAndSaySo) {
  SynthArchive a;
  DowngradeToVersion1(a.db);
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes/take0.bvh"), a.dir.file("takes/take1.bvh")};
  ASSERT_TRUE(Ingest(io).ok());
  PoseQueryOptions o;
  o.db_path = a.db;
  o.file = a.dir.file("takes/take3.bvh");
  o.frame = 30;
  o.n = 10;
  Result<PoseAnswer> r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->descriptor_version, kDescriptorVersion);
  EXPECT_EQ(r->results.size(), 2u);
  for (const PoseMatch& m : r->results)
    EXPECT_TRUE(m.path == a.dir.file("takes/take0.bvh") ||
                m.path == a.dir.file("takes/take1.bvh"))
        << m.path;
  std::string notes;
  for (const std::string& n : r->notes) notes += n + "\n";
  EXPECT_NE(notes.find("2 performances"), std::string::npos) << notes;
}

// Issue 19, polish: one take left out was "1 performances still have".
TEST(PoseSearch, RegressionOneTakeLeftOutIsSaidInTheSingular) {
  SynthArchive a;
  DowngradeToVersion1(a.db);
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes/take0.bvh"), a.dir.file("takes/take1.bvh"),
              a.dir.file("takes/take2.bvh")};
  ASSERT_TRUE(Ingest(io).ok());
  PoseQueryOptions o;
  o.db_path = a.db;
  o.file = a.dir.file("takes/take3.bvh");
  o.frame = 30;
  Result<PoseAnswer> r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::string notes;
  for (const std::string& n : r->notes) notes += n + "\n";
  EXPECT_NE(notes.find("1 performance still has pose descriptors of an older "
                       "version and was not searched: re-index it"),
            std::string::npos)
      << notes;
}

// The Bandai take re-proportioned as another performer (legs x1.15, arms
// x0.9) and renamed to CMU's joint names finds the original at the same
// moment (within 2 frames) for >= 95% of its key-frames, among other takes
// of the same performer.
TEST(PoseSearch, ReproportionedCmuNamedCopyFindsTheOriginal) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  const std::string dir1 = shared + "/bandai1/";
  // 63 s, 99 selected key-frames.
  const std::string src = dir1 + "dataset-1_dance-short_normal_001.bvh";
  const std::map<std::string, std::string> cmu = {
      {"Chest", "Spine1"},        {"Shoulder_L", "LeftShoulder"},
      {"UpperArm_L", "LeftArm"},  {"LowerArm_L", "LeftForeArm"},
      {"Hand_L", "LeftHand"},     {"Shoulder_R", "RightShoulder"},
      {"UpperArm_R", "RightArm"}, {"LowerArm_R", "RightForeArm"},
      {"Hand_R", "RightHand"},    {"UpperLeg_L", "LeftUpLeg"},
      {"LowerLeg_L", "LeftLeg"},  {"Foot_L", "LeftFoot"},
      {"Toes_L", "LeftToeBase"},  {"UpperLeg_R", "RightUpLeg"},
      {"LowerLeg_R", "RightLeg"}, {"Foot_R", "RightFoot"},
      {"Toes_R", "RightToeBase"}};
  // The scale of a bone is its parent joint's: the offset of a joint (or End
  // Site) is the bone from its parent.
  auto scale_of = [](const std::string& parent) {
    for (const char* leg : {"UpperLeg", "LowerLeg", "Foot", "Toes"})
      if (parent.rfind(leg, 0) == 0) return 1.15;
    for (const char* arm : {"UpperArm", "LowerArm", "Hand"})
      if (parent.rfind(arm, 0) == 0) return 0.9;
    return 1.0;
  };
  std::istringstream in(testing::ReadFile(src));
  std::ostringstream out;
  std::vector<std::string> stack;  // open joints; "" for an End Site
  std::string pending, line;
  bool motion = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string w;
    ls >> w;
    if (motion || w == "MOTION") {
      motion = true;
      out << line << '\n';
      continue;
    }
    if (w == "ROOT" || w == "JOINT") {
      std::string name;
      ls >> name;
      pending = name;
      auto it = cmu.find(name);
      out << w << ' ' << (it == cmu.end() ? name : it->second) << '\n';
    } else if (w == "End") {
      pending = "";
      out << line << '\n';
    } else if (w == "{") {
      stack.push_back(pending);
      out << line << '\n';
    } else if (w == "}") {
      stack.pop_back();
      out << line << '\n';
    } else if (w == "OFFSET") {
      double x, y, z;
      ls >> x >> y >> z;
      const double k =
          stack.size() >= 2 ? scale_of(stack[stack.size() - 2]) : 1.0;
      out << "OFFSET " << x * k << ' ' << y * k << ' ' << z * k << '\n';
    } else {
      out << line << '\n';
    }
  }
  TempDir dir;
  fs::create_directories(dir.path() / "archive");
  fs::copy_file(src, dir.file("archive/original.bvh"));
  for (const char* other : {"kick_normal_001", "punch_normal_001",
                            "slash_normal_001", "call_normal_001"})
    fs::copy_file(dir1 + "dataset-1_" + other + ".bvh",
                  dir.file("archive/" + std::string(other) + ".bvh"));
  testing::WriteFile(dir.file("performer_b.bvh"), out.str());
  Result<Motion> copy = ReadMotion(dir.file("performer_b.bvh"));
  ASSERT_TRUE(copy.ok()) << copy.status().message();
  ASSERT_TRUE(MapSkeleton(copy->point_names).ok());
  IngestOptions io;
  io.db_path = dir.file("a.db");
  io.paths = {dir.file("archive")};
  Result<IngestReport> rep = Ingest(io);
  ASSERT_TRUE(rep.ok() && rep->failed == 0);
  auto cat = Catalog::Open(io.db_path, false);
  auto found = (*cat)->Find("original.bvh");
  ASSERT_EQ(found->size(), 1u);
  auto kfs = (*cat)->Keyframes(found->front().id, true);
  ASSERT_FALSE(kfs->empty());
  int hits = 0;
  for (const KeyframeRecord& k : *kfs) {
    PoseQueryOptions o;
    o.db_path = io.db_path;
    o.file = dir.file("performer_b.bvh");
    o.frame = k.frame;
    Result<PoseAnswer> r = FindPose(o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_FALSE(r->results.empty());
    hits += r->results[0].path == dir.file("archive/original.bvh") &&
            std::abs(r->results[0].frame - k.frame) <= 2;
  }
  std::printf(
      "re-proportioned CMU-named copy: %d of %zu key-frames found "
      "the original within 2 frames\n",
      hits, kfs->size());
  EXPECT_GE(hits, 0.95 * kfs->size());
}

// Retrieval quality on the Bandai takes: the same contents performed in
// many styles. For each selected key-frame, the best results from another
// style should show the same content. Reported, and held above a floor.
TEST(PoseSearch, BandaiSameContentAcrossStyles) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  TempDir dir;
  IngestOptions io;
  io.db_path = dir.file("bandai.db");
  io.paths = {shared + "/bandai1", shared + "/bandai2"};
  Result<IngestReport> rep = Ingest(io);
  ASSERT_TRUE(rep.ok());
  auto cat = Catalog::Open(io.db_path, false);
  auto perfs = (*cat)->List();
  // dataset-N_<content>_<style>_<take>.bvh
  std::map<std::int64_t, std::pair<std::string, std::string>> label;
  for (const auto& p : *perfs) {
    std::string name = fs::path(p.path).stem().string();
    std::vector<std::string> parts;
    std::stringstream ss(name);
    std::string part;
    while (std::getline(ss, part, '_')) parts.push_back(part);
    ASSERT_GE(parts.size(), 4u) << name;
    // Both datasets share contents ("walk", "run"): the content is the name.
    label[p.id] = {parts[1], parts[2]};
  }
  auto set = (*cat)->Descriptors(true, kDescriptorVersion);
  ASSERT_TRUE(set.ok());
  auto index = PoseIndex::Build(set->values, set->keyframe_ids, set->dim);
  ASSERT_TRUE(index.ok());
  std::map<std::int64_t, std::int64_t> perf_of;
  for (std::size_t i = 0; i < set->keyframe_ids.size(); ++i)
    perf_of[set->keyframe_ids[i]] = set->performance_ids[i];

  // Queries whose content was performed in some other style.
  auto answerable = [&](std::int64_t self) {
    for (const auto& [p, l] : label)
      if (l.first == label[self].first && l.second != label[self].second)
        return true;
    return false;
  };
  // Key-frame level: each selected key-frame's nearest key-frames of other
  // styles, one per performance, through the FLANN index.
  int queries = 0, hit1 = 0, hit5 = 0;
  for (std::size_t i = 0; i < set->keyframe_ids.size(); ++i) {
    const std::int64_t self = set->performance_ids[i];
    if (!answerable(self)) continue;
    std::vector<float> q(set->values.begin() + i * set->dim,
                         set->values.begin() + (i + 1) * set->dim);
    auto nn = index->Search(q, 300, 2048);
    ASSERT_TRUE(nn.ok());
    std::vector<std::int64_t> ranked;
    std::set<std::int64_t> seen;
    for (const auto& nb : *nn) {
      std::int64_t p = perf_of[nb.id];
      if (label[p].second == label[self].second || !seen.insert(p).second)
        continue;
      ranked.push_back(p);
      if (ranked.size() == 5) break;
    }
    ASSERT_FALSE(ranked.empty());
    ++queries;
    hit1 += label[ranked[0]].first == label[self].first;
    for (std::int64_t p : ranked) hit5 += label[p].first == label[self].first;
  }
  // Take level: all of a take's key-frames at once; candidates ranked by the
  // symmetrised mean distance of each key-frame to the other take's nearest.
  std::map<std::int64_t, std::vector<std::size_t>> rows;
  for (std::size_t i = 0; i < set->performance_ids.size(); ++i)
    rows[set->performance_ids[i]].push_back(i);
  auto dist = [&](std::size_t a, std::size_t b) {
    double s2 = 0;
    for (int d = 0; d < set->dim; ++d) {
      double x = set->values[a * set->dim + d] - set->values[b * set->dim + d];
      s2 += x * x;
    }
    return std::sqrt(s2);
  };
  auto directed = [&](std::int64_t A, std::int64_t B) {
    double sum = 0;
    for (std::size_t a : rows[A]) {
      double best = 1e9;
      for (std::size_t b : rows[B]) best = std::min(best, dist(a, b));
      sum += best;
    }
    return sum / rows[A].size();
  };
  int takes = 0, take1 = 0, take5 = 0;
  for (const auto& [A, ra] : rows) {
    if (!answerable(A)) continue;
    std::vector<std::pair<double, std::int64_t>> order;
    for (const auto& [B, rb] : rows)
      if (label[B].second != label[A].second)
        order.push_back({directed(A, B) + directed(B, A), B});
    std::sort(order.begin(), order.end());
    ++takes;
    take1 += label[order[0].second].first == label[A].first;
    for (std::size_t r = 0; r < 5 && r < order.size(); ++r)
      take5 += label[order[r].second].first == label[A].first;
  }
  const double p1 = double(hit1) / queries, p5 = hit5 / (5.0 * queries);
  const double t1 = double(take1) / takes, t5 = take5 / (5.0 * takes);
  std::printf(
      "Bandai, best other-style result has the same content: %d key-frame "
      "queries P@1 %.3f P@5 %.3f; %d take queries P@1 %.3f P@5 %.3f\n",
      queries, p1, p5, takes, t1, t5);
  // Version 2 measures 0.618 and 0.681 exactly (retrieval_bench); version 1
  // measured 0.547 and 0.606.
  EXPECT_GT(p1, 0.59);
  EXPECT_GT(t1, 0.65);
}

// PoseIndexCache (kinesphere-serve): the index kept in memory answers as
// the index file does, writes nothing, and is made once per catalog state.
TEST(PoseSearch, InMemoryIndexAnswersAsTheIndexFileAndFollowsTheCatalog) {
  SynthArchive a;
  auto cat = Catalog::Open(a.db, false);
  ASSERT_TRUE(cat.ok());
  auto perfs = (*cat)->List();
  ASSERT_TRUE(perfs.ok());
  auto kfs = (*cat)->Keyframes(perfs->front().id, true);
  ASSERT_TRUE(kfs.ok() && !kfs->empty());
  PoseQueryOptions o;
  o.db_path = a.db;
  o.keyframe = kfs->front().id;
  o.n = 4;
  o.mirror = true;
  o.exact_scan_below = 0;  // the k-d forest, not the scan
  Result<PoseAnswer> from_file = FindPose(o);
  ASSERT_TRUE(from_file.ok()) << from_file.status().message();
  ASSERT_FALSE(from_file->exact);
  const auto files_before = [&] {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(a.dir.path()))
      names.insert(e.path().filename().string());
    return names;
  }();
  PoseIndexCache cache;
  o.index_cache = &cache;
  o.catalog = cat->get();
  Result<PoseAnswer> in_memory = FindPose(o);
  ASSERT_TRUE(in_memory.ok()) << in_memory.status().message();
  EXPECT_EQ(PoseAnswerJson(*in_memory, o), PoseAnswerJson(*from_file, o));
  EXPECT_EQ(cache.made(), 1);
  ASSERT_TRUE(FindPose(o).ok());
  EXPECT_EQ(cache.made(), 1);  // same state: the same index
  SimilarOptions so;
  so.db_path = a.db;
  so.performance = std::to_string(perfs->front().id);
  so.exact_scan_below = 0;
  Result<SimilarAnswer> sim_file = FindSimilar(so);
  ASSERT_TRUE(sim_file.ok()) << sim_file.status().message();
  so.index_cache = &cache;
  so.catalog = cat->get();
  Result<SimilarAnswer> sim_mem = FindSimilar(so);
  ASSERT_TRUE(sim_mem.ok()) << sim_mem.status().message();
  EXPECT_EQ(SimilarAnswerJson(*sim_mem, so), SimilarAnswerJson(*sim_file, so));
  EXPECT_EQ(cache.made(), 1);  // similar searches the same set
  std::set<std::string> files_after;
  for (const auto& e : fs::directory_iterator(a.dir.path()))
    files_after.insert(e.path().filename().string());
  EXPECT_EQ(files_after, files_before);  // the cache saved nothing
  // The catalog changes: the next query makes the index anew and sees it.
  cat->reset();
  synth::SynthOptions so2;
  so2.frames = 240;
  so2.period_frames = 45;
  testing::WriteFile(a.dir.file("takes/new.bvh"), synth::SynthesizeBvh(so2));
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes")};
  ASSERT_TRUE(Ingest(io).ok());
  auto reopened = Catalog::Open(a.db, false);
  ASSERT_TRUE(reopened.ok());
  o.catalog = reopened->get();
  o.n = 10;
  Result<PoseAnswer> after = FindPose(o);
  ASSERT_TRUE(after.ok()) << after.status().message();
  EXPECT_EQ(cache.made(), 2);  // made anew for the new state
  bool seen = false;
  for (const PoseMatch& m : after->results)
    seen = seen || m.path.find("new.bvh") != std::string::npos;
  EXPECT_TRUE(seen);
}

// The in-memory searchers of kinesphere-serve follow every commit from the
// last base index and the changed performances' rows (src/search/
// searcher.h): after each kind of change (a take added, a take changed and
// re-indexed, a take removed, a record touched) every answer through the
// cache is the one a fresh query of that state gives, byte for byte, with
// and without a new base made from the changes, and one searcher is made
// per state.
TEST(PoseSearch, InMemorySearchersAnswerEveryCommitAsAFreshQuery) {
  SynthArchive a;
  PoseIndexCache derived;     // never a new base: the changes beside it
  PoseIndexCache rebuilt(0);  // a new base past 1/8 of the rows changed
  const auto ingest = [&](const std::vector<std::string>& paths) {
    IngestOptions io;
    io.db_path = a.db;
    io.paths = paths;
    Result<IngestReport> r = Ingest(io);
    ASSERT_TRUE(r.ok()) << r.status().message();
  };
  int states = 0;
  const auto check = [&](const std::string& step) {
    SCOPED_TRACE(step);
    ++states;
    auto cat = Catalog::Open(a.db, false);
    ASSERT_TRUE(cat.ok());
    auto perfs = (*cat)->List();
    ASSERT_TRUE(perfs.ok());
    for (const PerformanceRecord& p : *perfs) {
      auto kfs = (*cat)->Keyframes(p.id, true);
      ASSERT_TRUE(kfs.ok() && !kfs->empty());
      for (bool mirror : {false, true}) {
        PoseQueryOptions o;
        o.db_path = a.db;
        o.keyframe = (*kfs)[kfs->size() / 2].id;
        o.n = 10;
        o.mirror = mirror;
        Result<PoseAnswer> fresh = FindPose(o);
        ASSERT_TRUE(fresh.ok()) << fresh.status().message();
        o.catalog = cat->get();
        for (PoseIndexCache* cache : {&derived, &rebuilt}) {
          o.index_cache = cache;
          Result<PoseAnswer> kept = FindPose(o);
          ASSERT_TRUE(kept.ok()) << kept.status().message();
          EXPECT_EQ(PoseAnswerJson(*kept, o), PoseAnswerJson(*fresh, o));
        }
      }
      SimilarOptions so;
      so.db_path = a.db;
      so.performance = std::to_string(p.id);
      Result<SimilarAnswer> fresh = FindSimilar(so);
      ASSERT_TRUE(fresh.ok()) << fresh.status().message();
      so.catalog = cat->get();
      for (PoseIndexCache* cache : {&derived, &rebuilt}) {
        so.index_cache = cache;
        Result<SimilarAnswer> kept = FindSimilar(so);
        ASSERT_TRUE(kept.ok()) << kept.status().message();
        EXPECT_EQ(SimilarAnswerJson(*kept, so), SimilarAnswerJson(*fresh, so));
      }
    }
    EXPECT_EQ(derived.made(), states);  // one searcher per state
    EXPECT_EQ(rebuilt.made(), states);
  };
  check("first state");
  EXPECT_EQ(derived.bases_built(), 0);
  synth::SynthOptions so;
  so.frames = 300;
  so.period_frames = 50;
  testing::WriteFile(a.dir.file("takes/added.bvh"), synth::SynthesizeBvh(so));
  ingest({a.dir.file("takes/added.bvh")});
  check("a take added");
  so.period_frames = 35;  // take1 changes: re-indexed, new key-frames
  testing::WriteFile(a.dir.file("takes/take1.bvh"), synth::SynthesizeBvh(so));
  ingest({a.dir.file("takes")});
  check("a take changed");
  Result<std::vector<std::string>> removed =
      RemovePerformances(a.db, {a.dir.file("takes/take2.bvh")});
  ASSERT_TRUE(removed.ok()) << removed.status().message();
  check("a take removed");
  {
    auto w = Catalog::Open(a.db, true);
    ASSERT_TRUE(w.ok());
    auto perfs = (*w)->List();
    ASSERT_TRUE(perfs.ok() && !perfs->empty());
    ASSERT_TRUE((*w)->Touch(perfs->front().id, 1, 2).ok());
  }
  check("a record touched (a new state token, the same rows)");
  EXPECT_EQ(derived.bases_built(), 0);
  EXPECT_GE(rebuilt.bases_built(), 2);  // at least: added, changed
}

// The same through the k-d forest's slot (exact_scan_below = 0): the base
// index with the changes beside it, and the new base built in the
// background, answer the state's own rows: a removed take never, an added
// one at once, the best matches those of an exact scan.
TEST(PoseSearch, InMemoryIndexWithChangesFollowsCommits) {
  SynthArchive a;
  PoseIndexCache cache(0);  // new bases (in the background) past 1/8
  const auto answers = [&](const std::string& step) {
    SCOPED_TRACE(step);
    auto cat = Catalog::Open(a.db, false);
    ASSERT_TRUE(cat.ok());
    auto set = (*cat)->Descriptors(true, kDescriptorVersion);
    ASSERT_TRUE(set.ok());
    for (std::size_t i = 0; i < set->keyframe_ids.size(); i += 3) {
      PoseQueryOptions o;
      o.db_path = a.db;
      o.keyframe = set->keyframe_ids[i];
      o.n = 10;
      o.exact = true;
      Result<PoseAnswer> exact = FindPose(o);
      o.exact = false;
      o.exact_scan_below = 0;
      o.catalog = cat->get();
      o.index_cache = &cache;
      Result<PoseAnswer> kept = FindPose(o);
      ASSERT_TRUE(exact.ok() && kept.ok());
      EXPECT_FALSE(kept->exact);
      EXPECT_EQ(kept->searched, exact->searched);
      ASSERT_EQ(kept->results.size(), exact->results.size());
      for (std::size_t r = 0; r < exact->results.size(); ++r) {
        EXPECT_EQ(kept->results[r].performance_id,
                  exact->results[r].performance_id);
        EXPECT_NEAR(kept->results[r].distance, exact->results[r].distance,
                    1e-5);
        EXPECT_EQ(kept->results[r].matches, exact->results[r].matches);
      }
    }
  };
  answers("first state");
  synth::SynthOptions so;
  so.frames = 300;
  so.period_frames = 50;
  testing::WriteFile(a.dir.file("takes/added.bvh"), synth::SynthesizeBvh(so));
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes")};
  ASSERT_TRUE(Ingest(io).ok());
  answers("a take added, before its new base");
  cache.WaitForRebuild();
  EXPECT_EQ(cache.bases_built(), 1);
  answers("a take added, the new base");
  ASSERT_TRUE(RemovePerformances(a.db, {a.dir.file("takes/take0.bvh")}).ok());
  answers("a take removed");
  cache.WaitForRebuild();
  answers("a take removed, the new base");
  EXPECT_EQ(cache.bases_built(), 2);
}

}  // namespace
}  // namespace kinesphere

namespace kinesphere {
namespace {

// Twenty takes; a manifest tags ten "even" and two "rare" (issue 11).
struct TaggedArchive {
  TempDir dir;
  std::string db;
  std::map<std::int64_t, int> number_of;  // performance id -> take number
  TaggedArchive() {
    fs::create_directory(dir.path() / "takes");
    std::string manifest = "path,style,tags\n";
    for (int i = 0; i < 20; ++i) {
      synth::SynthOptions o;
      o.frames = 240;
      o.period_frames = 30 + 5 * i;
      o.seed = 100 + i;
      char name[16];
      std::snprintf(name, sizeof name, "t%02d.bvh", i);
      testing::WriteFile(dir.file(std::string("takes/") + name),
                         synth::SynthesizeBvh(o));
      manifest += std::string(name) + "," + (i % 2 ? "Folk" : "Noh") + "," +
                  (i % 2 == 0 ? "even" : "") +
                  (i == 3 || i == 16 ? ";rare" : "") + "\n";
    }
    testing::WriteFile(dir.file("takes/kinesphere.csv"), manifest);
    db = dir.file("a.db");
    IngestOptions io;
    io.db_path = db;
    io.paths = {dir.file("takes")};
    Result<IngestReport> r = Ingest(io);
    EXPECT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->takes_with_metadata, 20);
    auto cat = Catalog::Open(db, false);
    EXPECT_TRUE(cat.ok()) << cat.status().message();
    Result<std::vector<PerformanceRecord>> list = (*cat)->List();
    EXPECT_TRUE(list.ok()) << list.status().message();
    for (const PerformanceRecord& p : *list)
      number_of[p.id] = std::stoi(fs::path(p.path).stem().string().substr(1));
  }
};

MetadataFilter Filter(std::vector<std::string> where,
                      std::vector<std::string> tags) {
  Result<MetadataFilter> f = MakeFilter(where, tags);
  EXPECT_TRUE(f.ok());
  return *f;
}

// A filtered search returns the n best of the takes that pass, exactly n
// when more than n pass: the same as the unfiltered exact answer with the
// others removed, through the index (a wide filter), an exact scan and
// the pre-filtered scan (a selective one).
TEST(PoseSearch, AFilteredSearchReturnsTheNBestThatPass) {
  TaggedArchive a;
  auto cat = Catalog::Open(a.db, false);
  auto set = (*cat)->Descriptors(true, kDescriptorVersion);
  ASSERT_TRUE(set.ok());
  ASSERT_GT(set->keyframe_ids.size(), 100u);
  int checked = 0;
  for (std::size_t q = 0; q < set->keyframe_ids.size(); q += 17) {
    PoseQueryOptions all;
    all.db_path = a.db;
    all.keyframe = set->keyframe_ids[q];
    all.exact = true;
    all.n = 20;
    Result<PoseAnswer> truth = FindPose(all);
    ASSERT_TRUE(truth.ok()) << truth.status().message();
    ASSERT_EQ(truth->results.size(), 20u);
    struct Case {
      MetadataFilter filter;
      std::function<bool(int)> passes;
      int n;
      bool exact;
    };
    const std::vector<Case> cases = {
        {Filter({}, {"even"}), [](int i) { return i % 2 == 0; }, 5, false},
        {Filter({}, {"even"}), [](int i) { return i % 2 == 0; }, 5, true},
        {Filter({"style=folk"}, {}), [](int i) { return i % 2 == 1; }, 7,
         false},
        {Filter({}, {"rare"}), [](int i) { return i == 3 || i == 16; }, 1,
         false},
        {Filter({"style=Noh"}, {"rare"}), [](int i) { return i == 16; }, 3,
         false},
    };
    for (const Case& c : cases) {
      PoseQueryOptions o = all;
      o.exact = c.exact;
      o.exact_scan_below = 0;  // the index where the filter is wide
      o.n = c.n;
      o.filter = c.filter;
      Result<PoseAnswer> r = FindPose(o);
      ASSERT_TRUE(r.ok()) << r.status().message();
      std::vector<std::int64_t> want;
      for (const PoseMatch& m : truth->results)
        if (c.passes(a.number_of[m.performance_id]) &&
            static_cast<int>(want.size()) < c.n)
          want.push_back(m.performance_id);
      std::vector<std::int64_t> got;
      for (const PoseMatch& m : r->results) got.push_back(m.performance_id);
      EXPECT_EQ(got, want) << c.filter.Describe() << " query "
                           << all.keyframe.value();
      EXPECT_EQ(r->filter, c.filter.Describe());
      ++checked;
    }
  }
  EXPECT_GE(checked, 30);
}

TEST(PoseSearch, AFilteredSimilarKeepsOnlyThePassingTakes) {
  TaggedArchive a;
  SimilarOptions o;
  o.db_path = a.db;
  o.performance = "t04.bvh";
  o.n = 3;
  o.filter = Filter({}, {"even"});
  Result<SimilarAnswer> r = FindSimilar(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->results.size(), 3u);
  for (const SimilarMatch& m : r->results) {
    EXPECT_EQ(a.number_of[m.performance_id] % 2, 0);
    EXPECT_NE(a.number_of[m.performance_id], 4);  // not itself
  }
  EXPECT_EQ(r->filter_performances, 10);
  o.filter = Filter({"style=ballet"}, {});
  r = FindSimilar(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->results.empty());
  ASSERT_FALSE(r->notes.empty());
  EXPECT_NE(r->notes.back().find("no searchable performance matches "
                                 "style=ballet (of 20)"),
            std::string::npos);
}

// Regression (the server's filters): with an index cache, the takes'
// briefs are read once per catalog state, so a filtered query must still
// see a take added since, a take removed since, and a manifest edited
// since (metadata is read per query: editing it leaves the state alone).
TEST(PoseSearch, AFilteredQueryWithTheCacheFollowsTheCatalog) {
  TaggedArchive a;
  PoseIndexCache cache;
  PoseQueryOptions o;
  o.db_path = a.db;
  o.keyframe = 1;
  o.n = 50;
  o.index_cache = &cache;
  o.filter = Filter({"path~t"}, {});
  Result<PoseAnswer> r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->filter_performances, 20);
  o.filter = Filter({}, {"even"});
  EXPECT_EQ(FindPose(o)->filter_performances, 10);

  synth::SynthOptions so;
  so.frames = 240;
  so.period_frames = 77;
  so.seed = 999;
  testing::WriteFile(a.dir.file("takes/t20.bvh"), synth::SynthesizeBvh(so));
  std::string manifest = testing::ReadFile(a.dir.file("takes/kinesphere.csv"));
  manifest += "t20.bvh,Noh,even\n";
  testing::WriteFile(a.dir.file("takes/kinesphere.csv"), manifest);
  fs::remove(a.dir.file("takes/t02.bvh"));
  IngestOptions io;
  io.db_path = a.db;
  io.paths = {a.dir.file("takes")};
  io.prune = true;
  ASSERT_TRUE(Ingest(io).ok());
  o.keyframe.reset();
  o.file = a.dir.file("takes/t20.bvh");
  o.frame = 10;
  o.filter = Filter({"path~t"}, {});
  r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->filter_performances, 20);  // t20 in, t02 out
  o.filter = Filter({}, {"even"});
  r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->filter_performances, 10);  // t20 even, t02 gone
  for (const PoseMatch& m : r->results)
    EXPECT_EQ(m.path.find("t02.bvh"), std::string::npos);

  // Only the manifest changes: every take is "even" now.
  manifest = "path,tags\n*.bvh,even\n";
  testing::WriteFile(a.dir.file("takes/kinesphere.csv"), manifest);
  ASSERT_TRUE(Ingest(io).ok());
  r = FindPose(o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->filter_performances, 20);
}

}  // namespace
}  // namespace kinesphere
