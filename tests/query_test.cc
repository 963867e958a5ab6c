// Tests of the list and summary answers (src/query/query.cc) in-process:
// what they read from the catalog while an indexer writes it.
#include "kinesphere/query.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/phrase_search.h"
#include "kinesphere/read.h"
#include "synth/synth.h"
#include "take/content_hash.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using ::kinesphere::testing::TempDir;
using nlohmann::json;

// Issue 9, fault 5: while a take was re-indexed, `summary` printed a header
// saying N key-frames and then listed none, or failed with "no performance
// with id 44": its reads were separate snapshots. A writer replaces the
// take over and over; every summary must agree with itself.
TEST(Query, RegressionSummaryIsOneSnapshotWhileTheTakeIsReindexed) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  synth::SynthOptions so;
  so.frames = 240;
  so.fps = 60;
  so.period_frames = 30;
  Result<Motion> m =
      ReadMotionFromBuffer("/archive/take.bvh", synth::SynthesizeBvh(so));
  ASSERT_TRUE(m.ok()) << m.status().message();
  IndexedTake take = BuildTake(*m, TakeOptions{});
  take.performance.path = "/archive/take.bvh";
  take.performance.content_hash = "0123456789abcdef";
  ASSERT_GT(take.keyframes.size(), 2u);
  Result<std::unique_ptr<Catalog>> writer = Catalog::Open(db, true);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  ASSERT_TRUE((*writer)->Put(take).ok());

  std::atomic<bool> stop{false};
  std::atomic<int> puts{0};
  std::thread indexer([&] {
    while (!stop) {
      if (!(*writer)->Put(take).ok()) break;
      ++puts;
    }
  });
  int runs = 0, inconsistent = 0;
  std::string first_problem;
  for (; runs < 400 || puts < 50; ++runs) {
    if (runs > 20000) break;
    SummaryOptions o;
    o.db_path = db;
    o.performance = "take.bvh";
    o.format = OutputFormat::kJson;
    std::ostringstream out;
    Status st = RunSummary(o, out);
    std::string problem;
    if (!st.ok()) {
      problem = st.message();
    } else {
      json j = json::parse(out.str());
      const int said = j["performance"]["keyframe_count"].get<int>();
      const std::size_t listed = j["keyframes"].size();
      if (said != static_cast<int>(listed) || listed == 0)
        problem = "the header says " + std::to_string(said) +
                  " key-frames, the list has " + std::to_string(listed);
    }
    if (!problem.empty() && inconsistent++ == 0) first_problem = problem;
  }
  stop = true;
  indexer.join();
  EXPECT_GT(puts.load(), 0);
  EXPECT_EQ(inconsistent, 0)
      << inconsistent << " of " << runs
      << " summaries were not one snapshot, e.g.: " << first_problem;
}

// The same for compare: both takes are replaced over and over while they
// are compared; each comparison must see both whole.
// Issue 22.4: summary says how much of the take's movement its key-frames
// cover, in the table, the JSON, the CSV and the picture's header, and that
// a take indexed before it was measured has no figure.
TEST(Query, SummaryReportsTheCoverageOfTheMovement) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  synth::SynthOptions so;
  so.frames = 480;
  so.fps = 60;
  so.dance = true;
  Result<Motion> m =
      ReadMotionFromBuffer("/archive/dance.bvh", synth::SynthesizeBvh(so));
  ASSERT_TRUE(m.ok()) << m.status().message();
  IndexedTake take = BuildTake(*m, TakeOptions{});
  take.performance.path = "/archive/dance.bvh";
  take.performance.content_hash = "0123456789abcdef";
  ASSERT_TRUE(take.performance.coverage());
  const double moving = *take.performance.moving_s;
  const double share = *take.performance.coverage();
  EXPECT_GT(moving, 1.0);
  EXPECT_GE(share, 0.9);
  {
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, true);
    ASSERT_TRUE(c.ok()) << c.status().message();
    ASSERT_TRUE((*c)->Put(take).ok());
  }
  auto summary = [&](OutputFormat f) {
    SummaryOptions o;
    o.db_path = db;
    o.performance = "dance.bvh";
    o.format = f;
    std::ostringstream out;
    EXPECT_TRUE(RunSummary(o, out).ok());
    return out.str();
  };
  const json perf = json::parse(summary(OutputFormat::kJson))["performance"];
  EXPECT_NEAR(perf["moving_s"].get<double>(), moving, 1e-9);
  EXPECT_NEAR(perf["coverage"].get<double>(), share, 1e-9);
  const std::string table = summary(OutputFormat::kTable);
  char want[64];
  std::snprintf(want, sizeof want, "coverage: %.0f%% (", 100 * share);
  EXPECT_NE(table.find(want), std::string::npos) << table;
  const std::string csv = summary(OutputFormat::kCsv);
  EXPECT_NE(csv.find(",moving_s,coverage"), std::string::npos) << csv;
  std::snprintf(want, sizeof want, ",%.3f,%.4f", moving, share);
  EXPECT_NE(csv.find(want), std::string::npos) << csv;
  SummaryOptions svg;
  svg.db_path = db;
  svg.performance = "dance.bvh";
  svg.svg_path = dir.file("s.svg");
  std::ostringstream ignored;
  ASSERT_TRUE(RunSummary(svg, ignored).ok());
  std::snprintf(want, sizeof want, "coverage %.0f%% of %.1f s moving",
                100 * share, moving);
  EXPECT_NE(testing::ReadFile(svg.svg_path).find(want), std::string::npos);

  take.performance.moving_s.reset();
  take.performance.covered_s.reset();
  {
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, true);
    ASSERT_TRUE(c.ok());
    ASSERT_TRUE((*c)->Put(take).ok());
  }
  EXPECT_TRUE(
      json::parse(summary(OutputFormat::kJson))["performance"]["coverage"]
          .is_null());
  EXPECT_NE(summary(OutputFormat::kTable).find("coverage: not measured"),
            std::string::npos);
}

TEST(Query, CompareIsOneSnapshotWhileTheTakesAreReindexed) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  std::vector<IndexedTake> takes;
  for (int i = 0; i < 2; ++i) {
    synth::SynthOptions so;
    so.frames = 240;
    so.fps = 60;
    so.period_frames = 30 + 10 * i;
    // compare reads the files themselves too.
    const std::string path = dir.file("take" + std::to_string(i) + ".bvh");
    const std::string bvh = synth::SynthesizeBvh(so);
    testing::WriteFile(path, bvh);
    Result<Motion> m = ReadMotionFromBuffer(path, bvh);
    ASSERT_TRUE(m.ok()) << m.status().message();
    takes.push_back(BuildTake(*m, TakeOptions{}));
    takes.back().performance.path = path;
    takes.back().performance.content_hash = internal::ContentHash(bvh, {});
  }
  Result<std::unique_ptr<Catalog>> writer = Catalog::Open(db, true);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  for (const IndexedTake& t : takes) ASSERT_TRUE((*writer)->Put(t).ok());
  std::atomic<bool> stop{false};
  std::atomic<int> puts{0};
  std::thread indexer([&] {
    for (int i = 0; !stop; ++i) {
      if (!(*writer)->Put(takes[i % 2]).ok()) break;
      ++puts;
    }
  });
  int runs = 0, failed = 0;
  std::string first_problem;
  for (; runs < 200 || puts < 50; ++runs) {
    if (runs > 5000) break;
    CompareQueryOptions o;
    o.db_path = db;
    o.a = "take0.bvh";
    o.b = "take1.bvh";
    std::ostringstream out;
    Status st = RunCompare(o, OutputFormat::kJson, out);
    if (!st.ok() && failed++ == 0) first_problem = st.message();
  }
  stop = true;
  indexer.join();
  EXPECT_GT(puts.load(), 0);
  EXPECT_EQ(failed, 0) << failed << " of " << runs
                       << " comparisons failed, e.g.: " << first_problem;
}

// A catalog of `copies` takes with one content (a calibration take copied
// into every session folder) and one take of its own; returns the ids.
std::vector<std::int64_t> PutCopies(const std::string& db, int copies) {
  synth::SynthOptions so;
  so.frames = 120;
  so.fps = 60;
  so.period_frames = 30;
  Result<Motion> m =
      ReadMotionFromBuffer("/archive/cal.bvh", synth::SynthesizeBvh(so));
  EXPECT_TRUE(m.ok()) << m.status().message();
  IndexedTake take = BuildTake(*m, TakeOptions{});
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(db, true);
  EXPECT_TRUE(cat.ok()) << cat.status().message();
  std::vector<std::int64_t> ids;
  for (int i = 0; i <= copies; ++i) {
    take.performance.path =
        i == copies
            ? "/archive/own.bvh"
            : "/archive/session_" + std::to_string(1000 + i) + "/cal.bvh";
    take.performance.content_hash =
        i == copies ? "00000000000000ff" : "0123456789abcdef";
    Result<std::int64_t> id = (*cat)->Put(take);
    EXPECT_TRUE(id.ok()) << id.status().message();
    ids.push_back(id.ok() ? *id : 0);
  }
  return ids;
}

// Issue 19, point 12: N byte-identical takes each listed the N - 1 others
// as copies (at N = 2,000 `list --format json` was 54 MB and took 324 MB).
// Copies are named by their group and counted: each entry of list is the
// same size whatever N is, summary names at most kMaxCopiesNamed of them,
// and --copies-of lists one group.
TEST(Query, RegressionIdenticalCopiesAreNamedByGroupAndCounted) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  const int n = kMaxCopiesNamed + 10;
  const std::vector<std::int64_t> ids = PutCopies(db, n);
  const std::int64_t group = *std::min_element(ids.begin(), ids.end() - 1);
  ListOptions lo;
  lo.db_path = db;
  lo.format = OutputFormat::kJson;
  std::ostringstream out;
  ASSERT_TRUE(RunList(lo, out).ok());
  const json list = json::parse(out.str());
  ASSERT_EQ(list["performances"].size(), static_cast<std::size_t>(n + 1));
  for (const json& p : list["performances"]) {
    EXPECT_FALSE(p.contains("copies")) << "no list of the others: " << p;
    if (p["path"] == "/archive/own.bvh") {
      EXPECT_TRUE(p["copy_group"].is_null()) << p;
      EXPECT_EQ(p["copy_count"], 0) << p;
    } else {
      EXPECT_EQ(p["copy_group"], group) << p;
      EXPECT_EQ(p["copy_count"], n - 1) << p;
    }
  }
  // The same answer in the table: one short cell per take.
  lo.format = OutputFormat::kTable;
  std::ostringstream table;
  ASSERT_TRUE(RunList(lo, table).ok());
  EXPECT_NE(table.str().find(std::to_string(n - 1) + " (group " +
                             std::to_string(group) + ")"),
            std::string::npos)
      << table.str();
  EXPECT_NE(table.str().find(std::to_string(n) + " of them in 1 copy group"),
            std::string::npos)
      << table.str();

  // summary: a bounded list, the count and the group.
  SummaryOptions so;
  so.db_path = db;
  so.performance = std::to_string(ids[3]);
  so.format = OutputFormat::kJson;
  std::ostringstream sum;
  ASSERT_TRUE(RunSummary(so, sum).ok());
  const json perf = json::parse(sum.str())["performance"];
  EXPECT_EQ(perf["copies"].size(), static_cast<std::size_t>(kMaxCopiesNamed));
  EXPECT_EQ(perf["copy_count"], n - 1);
  EXPECT_EQ(perf["copy_group"], group);
  for (const json& c : perf["copies"]) EXPECT_NE(c["id"], ids[3]) << c;
  so.format = OutputFormat::kTable;
  std::ostringstream sum_table;
  ASSERT_TRUE(RunSummary(so, sum_table).ok());
  EXPECT_NE(sum_table.str().find(
                "... and " + std::to_string(n - 1 - kMaxCopiesNamed) +
                " more copies (copy group " + std::to_string(group) + ", " +
                std::to_string(n) + " performances; "),
            std::string::npos)
      << sum_table.str();

  // --copies-of: the group's paths, on request.
  lo.format = OutputFormat::kJson;
  lo.copies_of = "/archive/session_1007/cal.bvh";
  std::ostringstream of;
  ASSERT_TRUE(RunList(lo, of).ok());
  const json group_list = json::parse(of.str());
  EXPECT_EQ(group_list["performances"].size(), static_cast<std::size_t>(n));
  for (const json& p : group_list["performances"])
    EXPECT_NE(p["path"], "/archive/own.bvh");
  lo.copies_of = "own.bvh";
  std::ostringstream own;
  ASSERT_TRUE(RunList(lo, own).ok());
  EXPECT_EQ(json::parse(own.str())["performances"].size(), 1u);
  lo.copies_of = "nosuch.bvh";
  std::ostringstream none;
  Status st = RunList(lo, none);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("--copies-of: no performance matches"),
            std::string::npos)
      << st.message();
}

}  // namespace
}  // namespace kinesphere

namespace kinesphere {
namespace {

// info FILE --write-markers writes every label with the joint the rules
// chose; read back with --markers it gives the same body (issue 22).
TEST(Query, InfoWritesATemplateMarkerMapThatMapsTheSame) {
  testing::TempDir dir;
  synth::SynthOptions so;
  so.dance = true;
  so.frames = 240;
  testing::WriteFile(dir.file("d.bvh"), synth::SynthesizeBvh(so));
  Result<Motion> bvh = ReadMotion(dir.file("d.bvh"));
  ASSERT_TRUE(bvh.ok());
  Motion m = testing::MarkerTakeOf(*bvh);
  m.point_names.push_back("EXTRA");  // a label no rule uses
  const std::vector<double> pos = m.positions;
  m.positions.clear();
  for (int f = 0; f < m.frame_count; ++f) {
    m.positions.insert(m.positions.end(), pos.begin() + f * 54,
                       pos.begin() + (f + 1) * 54);
    m.positions.insert(m.positions.end(), {0.0, 0.0, 0.0});
  }
  testing::WriteFile(dir.file("m.trc"), testing::TrcText(m));
  InfoOptions o;
  o.target = dir.file("m.trc");
  o.write_markers = dir.file("map.csv");
  std::ostringstream plain;
  ASSERT_TRUE(RunInfo(o, plain).ok());
  const std::string map = testing::ReadFile(dir.file("map.csv"));
  EXPECT_EQ(map.rfind("label,joint,weight\nPELV,pelvis\n", 0), 0u) << map;
  EXPECT_NE(map.find("\nEXTRA,\n"), std::string::npos) << map;
  o.write_markers.clear();
  o.markers = dir.file("map.csv");
  o.format = OutputFormat::kJson;
  std::ostringstream mapped;
  ASSERT_TRUE(RunInfo(o, mapped).ok());
  o.markers.clear();
  std::ostringstream rules;
  ASSERT_TRUE(RunInfo(o, rules).ok());
  const auto a = nlohmann::json::parse(mapped.str());
  const auto b = nlohmann::json::parse(rules.str());
  EXPECT_EQ(a["mapping"]["joints"], b["mapping"]["joints"]);
  EXPECT_EQ(a["descriptor_count"], b["descriptor_count"]);
  EXPECT_GT(a["descriptor_count"].get<int>(), 0) << mapped.str();
}

// Metadata wherever a take is named (issue 23): the pose and similar
// tables get performer, piece and style columns only when some result has
// them, their JSON a "metadata" per performance, info PERF its columns.
TEST(Query, PoseSimilarAndInfoNameTheTakesByTheirManifest) {
  TempDir dir;
  for (int i = 0; i < 3; ++i) {
    synth::SynthOptions o;
    o.frames = 600;
    o.fps = 60;
    o.dance = true;
    o.seed = 3 + i;
    testing::WriteFile(dir.file("take" + std::to_string(i) + ".bvh"),
                       synth::SynthesizeBvh(o));
  }
  IngestOptions io;
  io.db_path = dir.file("k.db");
  io.paths = {dir.path().string()};
  io.jobs = 1;
  ASSERT_TRUE(Ingest(io).ok());
  std::ostringstream plain;
  SimilarOptions so;
  so.db_path = io.db_path;
  so.performance = "1";
  so.n = 2;
  ASSERT_TRUE(RunSimilar(so, OutputFormat::kTable, plain).ok());
  EXPECT_EQ(plain.str().find("performer"), std::string::npos)
      << "no column when no result has it";
  testing::WriteFile(dir.file("kinesphere.csv"),
                     "path,performer,piece,style\n"
                     "take0.bvh,Ana Ruiz,Bolero,flamenco\n"
                     "take1.bvh,Ben Ito,,noh\n"
                     "take2.bvh,Cy Doe,Hagoromo,\n");
  ASSERT_TRUE(Ingest(io).ok());
  std::ostringstream table, js;
  ASSERT_TRUE(RunSimilar(so, OutputFormat::kTable, table).ok());
  EXPECT_NE(table.str().find("performer"), std::string::npos) << table.str();
  EXPECT_NE(table.str().find("style"), std::string::npos) << table.str();
  ASSERT_TRUE(RunSimilar(so, OutputFormat::kJson, js).ok());
  const json j = json::parse(js.str());
  ASSERT_FALSE(j["results"].empty());
  for (const json& r : j["results"])
    EXPECT_TRUE(r["performance"]["metadata"].contains("performer")) << r;
  EXPECT_TRUE(j["query"]["performance"]["metadata"].is_object());
  PoseQueryOptions po;
  po.db_path = io.db_path;
  po.keyframe = 1;
  po.n = 3;
  std::ostringstream pose;
  ASSERT_TRUE(RunPose(po, OutputFormat::kCsv, pose).ok());
  EXPECT_EQ(pose.str().substr(0, pose.str().find('\n')),
            "rank,performance_id,path,performer,piece,style,keyframe_id,"
            "frame,time_s,distance,mirrored,far,match_count");
  // phrase: the same columns in its table and CSV, its results' metadata.
  PhraseOptions ph;
  ph.db_path = io.db_path;
  ph.performance = "1";
  ph.from_s = 2;
  ph.to_s = 6;
  ph.n = 3;
  std::ostringstream phrase_csv, phrase_js;
  ASSERT_TRUE(RunPhrase(ph, OutputFormat::kCsv, phrase_csv).ok());
  EXPECT_EQ(phrase_csv.str().substr(0, phrase_csv.str().find('\n')),
            "rank,performance_id,path,performer,piece,style,from_s,to_s,"
            "score,raw_score,centred_score,tempo_ratio,seed_count");
  ASSERT_TRUE(RunPhrase(ph, OutputFormat::kJson, phrase_js).ok());
  const json pj = json::parse(phrase_js.str());
  ASSERT_FALSE(pj["results"].empty()) << phrase_js.str();
  for (const json& r : pj["results"])
    EXPECT_TRUE(r["performance"]["metadata"].contains("performer")) << r;
  InfoOptions info;
  info.db_path = io.db_path;
  info.target = "1";
  std::ostringstream it;
  ASSERT_TRUE(RunInfo(info, it).ok());
  EXPECT_NE(it.str().find("performer:"), std::string::npos) << it.str();
}

}  // namespace
}  // namespace kinesphere
