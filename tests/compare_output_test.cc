// Tests of the compare command's presentation (src/query/compare_output.cc)
// through kinesphere-query: table, JSON shape, CSV, --svg, and bad input
// exiting 2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "kinesphere/compare.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/query.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::CommandResult;
using testing::Quote;
using testing::RunProgram;
using testing::TempDir;

std::string Describe(const CommandResult& r) {
  return "exit " + std::to_string(r.exit_code) + "\n--- stdout:\n" + r.out +
         "--- stderr:\n" + r.err;
}

std::set<std::string> Keys(const json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
}

// Two dances, the second a 1.2x slower copy of the first, and the inputs
// every error needs, indexed.
struct CompareArchive {
  TempDir dir;
  std::string db = dir.file("a.db");
  CompareArchive() {
    synth::SynthOptions o;
    o.dance = true;
    o.fps = 30;
    o.frames = 601;
    const std::string dance = synth::SynthesizeBvh(o);
    synth::RewriteOptions r;
    r.knots = {{0, 0}, {24, 20}};
    std::string error;
    const std::string slow = synth::RewriteBvh(dance, r, &error);
    EXPECT_FALSE(slow.empty()) << error;
    synth::SynthOptions one;
    one.frames = 1;
    // Joints renamed J0, J1, ...: no canonical body, no descriptors.
    std::string unmapped;
    std::istringstream in(dance);
    int n = 0;
    for (std::string line; std::getline(in, line);) {
      for (const char* w : {"ROOT ", "JOINT "}) {
        const std::size_t at = line.find(w);
        if (at != std::string::npos)
          line =
              line.substr(0, at + std::strlen(w)) + "J" + std::to_string(n++);
      }
      unmapped += line + '\n';
    }
    fs::create_directories(dir.path() / "takes" / "x");
    testing::WriteFile(path("master.bvh"), dance);
    testing::WriteFile(path("student.bvh"), slow);
    testing::WriteFile(path("x/student.bvh"), slow);
    testing::WriteFile(path("one.bvh"), synth::SynthesizeBvh(one));
    testing::WriteFile(path("odd.bvh"), unmapped);
    testing::WriteFile(path("gone.bvh"), dance);
    CommandResult ix =
        RunProgram("kinesphere-index",
                   "--db " + Quote(db) + " " + Quote(dir.file("takes")));
    EXPECT_EQ(ix.exit_code, 0) << Describe(ix);
    fs::remove(path("gone.bvh"));
  }
  std::string path(const std::string& name) const {
    return dir.file("takes/" + name);
  }
  CommandResult Compare(const std::string& args) const {
    return RunProgram("kinesphere-query",
                      "--db " + Quote(db) + " compare " + args);
  }
};

TEST(CompareOutput, JsonHasTheIssuesShape) {
  CompareArchive a;
  CommandResult r = a.Compare(Quote(a.path("master.bvh")) + " " +
                              Quote(a.path("student.bvh")) + " --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  const json j = json::parse(r.out);
  EXPECT_EQ(Keys(j), (std::set<std::string>{"a", "b", "alignment", "pairs",
                                            "unmatched_b", "verdict"}));
  EXPECT_EQ(Keys(j["verdict"]),
            (std::set<std::string>{"kind", "score", "same_below",
                                   "different_above"}));
  const std::set<std::string> perf = {"id",      "path",       "frames",
                                      "fps",     "duration_s", "keyframe_count",
                                      "metadata"};
  EXPECT_EQ(Keys(j["a"]), perf);
  EXPECT_EQ(Keys(j["b"]), perf);
  EXPECT_EQ(j["a"]["path"], a.path("master.bvh"));
  EXPECT_EQ(
      Keys(j["alignment"]),
      (std::set<std::string>{"by", "by_reason", "sync", "cost", "dtw_cost",
                             "tempo_ratio", "rate_hz", "path", "segments"}));
  EXPECT_NEAR(j["alignment"]["tempo_ratio"].get<double>(), 1.2, 0.03);
  ASSERT_FALSE(j["alignment"]["segments"].empty());
  for (const json& s : j["alignment"]["segments"]) {
    EXPECT_EQ(Keys(s), (std::set<std::string>{"a_from_s", "a_to_s", "b_from_s",
                                              "b_to_s", "tempo_ratio"}));
    EXPECT_NEAR(s["tempo_ratio"].get<double>(), 1.2, 0.05);
  }
  ASSERT_GE(j["pairs"].size(), 5u);
  const std::set<std::string> kf = {"id", "frame", "time_s", "kind",
                                    "volume_l"};
  int matched = 0;
  for (const json& p : j["pairs"]) {
    EXPECT_EQ(Keys(p),
              (std::set<std::string>{"label", "a", "b", "b_aligned_time_s",
                                     "distance", "volume_a_l", "volume_b_l"}));
    EXPECT_EQ(Keys(p["a"]), kf);
    if (p["b"].is_null()) {
      EXPECT_TRUE(p["label"].is_null());
      EXPECT_TRUE(p["distance"].is_null());
      continue;
    }
    EXPECT_EQ(Keys(p["b"]), kf);
    EXPECT_EQ(p["b"]["kind"], p["a"]["kind"]);
    EXPECT_EQ(p["label"], std::string(1, static_cast<char>('a' + matched)));
    EXPECT_EQ(p["volume_b_l"], p["b"]["volume_l"]);
    ++matched;
  }
  EXPECT_GE(matched, 5);
  for (const json& k : j["unmatched_b"]) EXPECT_EQ(Keys(k), kf);
}

// Issue 23: the alignment path, one entry per sample of A at rate_hz, for
// plotting: B's time follows A's at the 1.2x tempo, and the pose distance
// is there (null only where the alignment leaves a still end out).
TEST(CompareOutput, JsonHasTheAlignmentPathPerSampleOfA) {
  CompareArchive a;
  CommandResult r = a.Compare(Quote(a.path("master.bvh")) + " " +
                              Quote(a.path("student.bvh")) + " --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  const json j = json::parse(r.out);
  const json& al = j["alignment"];
  const double rate = al["rate_hz"].get<double>();
  EXPECT_EQ(rate, 30);
  const json& path = al["path"];
  // A: 601 frames at 30 fps, (601 - 1) / 30 s: 601 samples at 30 Hz.
  ASSERT_EQ(path.size(), 601u);
  int compared = 0;
  double sum = 0, last_b = -1;
  for (std::size_t k = 0; k < path.size(); ++k) {
    const json& e = path[k];
    ASSERT_EQ(Keys(e),
              (std::set<std::string>{"a_time_s", "b_time_s", "distance"}));
    EXPECT_NEAR(e["a_time_s"].get<double>(), k / rate, 1e-4);
    const double b = e["b_time_s"].get<double>();
    EXPECT_GE(b, last_b - 1e-9) << "B's time goes back at sample " << k;
    last_b = b;
    if (e["distance"].is_null()) continue;
    ++compared;
    sum += e["distance"].get<double>();
    EXPECT_GE(e["distance"].get<double>(), 0);
  }
  EXPECT_GT(compared, 400);
  // In the middle of the dance B is 1.2x slower: B's time ~ 1.2 A's.
  EXPECT_NEAR(path[300]["b_time_s"].get<double>(), 1.2 * 10.0, 0.5);
  // The cost is the mean distance over the path's cells; the per-sample
  // means average to about the same.
  EXPECT_NEAR(sum / compared, al["cost"].get<double>(),
              0.25 * al["cost"].get<double>() + 1e-3);
}

TEST(CompareOutput, TableCsvAndSvg) {
  CompareArchive a;
  const std::string svg = a.dir.file("cmp.svg");
  CommandResult t = a.Compare("master.bvh x/student.bvh --svg " + Quote(svg));
  ASSERT_EQ(t.exit_code, 0) << Describe(t);
  EXPECT_NE(t.out.find("B takes 1.2"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("pair  kind"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("\na "), std::string::npos) << t.out;
  const std::string picture = testing::ReadFile(svg);
  std::string why;
  EXPECT_TRUE(testing::WellFormedXml(picture, &why)) << why;
  EXPECT_NE(picture.find("class=\"curve-b-warped\""), std::string::npos);

  CommandResult c = a.Compare("master.bvh x/student.bvh --format csv");
  ASSERT_EQ(c.exit_code, 0) << Describe(c);
  std::istringstream lines(c.out);
  std::string header;
  std::getline(lines, header);
  EXPECT_EQ(header,
            "label,kind,a_id,a_frame,a_time_s,a_volume_l,b_aligned_time_s,"
            "b_id,b_frame,b_time_s,b_volume_l,distance");
  int rows = 0;
  for (std::string l; std::getline(lines, l); ++rows)
    EXPECT_EQ(std::count(l.begin(), l.end(), ','), 11) << l;
  EXPECT_GE(rows, 5);
}

// What was compared, the sync and the verdict, in every format: a take
// without pose descriptors is compared by volume by default, saying why.
TEST(CompareOutput, SaysWhatWasComparedAndTheVerdict) {
  CompareArchive a;
  CommandResult t = a.Compare("odd.bvh master.bvh");
  ASSERT_EQ(t.exit_code, 0) << Describe(t);
  EXPECT_NE(t.out.find("compared by volume: "), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("has no pose descriptors"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("\nverdict: "), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("mean volume-feature distance"), std::string::npos)
      << t.out;

  CommandResult j = a.Compare("master.bvh x/student.bvh --format json");
  ASSERT_EQ(j.exit_code, 0) << Describe(j);
  const nlohmann::json doc = nlohmann::json::parse(j.out);
  EXPECT_EQ(doc["alignment"]["by"], "pose");
  EXPECT_TRUE(doc["alignment"]["by_reason"].is_null());
  EXPECT_EQ(doc["alignment"]["sync"], false);
  EXPECT_EQ(doc["verdict"]["kind"], "same movement") << doc["verdict"];
  EXPECT_LT(doc["verdict"]["score"].get<double>(),
            doc["verdict"]["same_below"].get<double>());

  CommandResult s = a.Compare(
      "master.bvh x/student.bvh --by volume --sync --offset 0.5 --format "
      "json");
  ASSERT_EQ(s.exit_code, 0) << Describe(s);
  const nlohmann::json synced = nlohmann::json::parse(s.out);
  EXPECT_EQ(synced["alignment"]["by"], "volume");
  EXPECT_EQ(synced["alignment"]["sync"], true);
  EXPECT_EQ(synced["alignment"]["sync_offset"], "given");
  EXPECT_DOUBLE_EQ(synced["alignment"]["sync_offset_s"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(synced["alignment"]["tempo_ratio"].get<double>(), 1.0);

  CommandResult table = a.Compare("master.bvh x/student.bvh --sync");
  ASSERT_EQ(table.exit_code, 0) << Describe(table);
  EXPECT_NE(table.out.find("alignment in sync (no warp): B's time is A's "),
            std::string::npos)
      << table.out;
  EXPECT_NE(table.out.find("(found)"), std::string::npos) << table.out;

  CommandResult picture = a.Compare("odd.bvh master.bvh --svg -");
  ASSERT_EQ(picture.exit_code, 0) << Describe(picture);
  EXPECT_NE(picture.out.find("compared by volume"), std::string::npos);

  CommandResult lone = a.Compare("master.bvh x/student.bvh --offset 1");
  EXPECT_EQ(lone.exit_code, 2) << Describe(lone);
  EXPECT_NE(lone.err.find("--sync"), std::string::npos) << Describe(lone);
  CommandResult bad = a.Compare("master.bvh x/student.bvh --by shape");
  EXPECT_EQ(bad.exit_code, 2) << Describe(bad);
  EXPECT_NE(bad.err.find("--by: 'shape' is not one of auto, pose, volume"),
            std::string::npos)
      << Describe(bad);
}

TEST(CompareOutput, BadInputIsOneClearLineAndExitTwo) {
  CompareArchive a;
  auto expect_error = [&](const std::string& args, const std::string& part) {
    CommandResult r = a.Compare(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << Describe(r);
    EXPECT_NE(r.err.find(part), std::string::npos) << args << "\n"
                                                   << Describe(r);
    EXPECT_TRUE(r.out.empty()) << Describe(r);
  };
  expect_error("master.bvh nosuch.bvh", "no performance matches 'nosuch.bvh'");
  expect_error("master.bvh student.bvh", "'student.bvh' is ambiguous");
  expect_error("odd.bvh master.bvh --by pose", "has no pose descriptors");
  expect_error("master.bvh one.bvh", "1 frame(s)");
  expect_error("master.bvh gone.bvh",
               a.path("gone.bvh") + ": the file is gone");
  expect_error("master.bvh", "B is required");
  expect_error("master.bvh x/student.bvh --window -1", "--window");
}

// The figure of one take of a pair, its <g class="figure a|b"> element.
std::string FigureElement(const std::string& svg, char which) {
  const std::string open = std::string("<g class=\"figure ") + which + "\">";
  const std::size_t from = svg.find(open);
  if (from == std::string::npos) return "";
  // The figure's group holds one inner group (its bones): it ends at the
  // second "</g>" after it.
  std::size_t end = svg.find("</g>", from);
  end = svg.find("</g>", end + 4);
  return svg.substr(from, end + 4 - from);
}

int Occurrences(const std::string& text, const std::string& part) {
  int n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos;
       at = text.find(part, at + 1))
    ++n;
  return n;
}

// A key-frame of marker data missing one marker (LTOE, the left toe's only
// marker) still shows the rest of the body in the comparison: its 16 other
// canonical bones, as the summary draws them. (The comparison drew no
// joints at all when any marker was missing, only the markers as dots.)
TEST(CompareOutput, RegressionAFigureMissingAMarkerStillHasItsOtherJoints) {
  // Plug-in Gait, metres, y up, the performer facing +z.
  const std::vector<std::pair<std::string, std::array<float, 3>>> markers = {
      {"LFHD", {0.05f, 1.70f, 0.08f}},   {"RFHD", {-0.05f, 1.70f, 0.08f}},
      {"LBHD", {0.05f, 1.70f, -0.06f}},  {"RBHD", {-0.05f, 1.70f, -0.06f}},
      {"C7", {0, 1.50f, -0.06f}},        {"T10", {0, 1.30f, -0.10f}},
      {"CLAV", {0, 1.45f, 0.06f}},       {"STRN", {0, 1.30f, 0.10f}},
      {"RBAK", {-0.08f, 1.35f, -0.10f}}, {"LSHO", {0.18f, 1.45f, 0}},
      {"LELB", {0.22f, 1.15f, 0}},       {"LWRA", {0.24f, 0.90f, 0.02f}},
      {"LWRB", {0.22f, 0.90f, -0.02f}},  {"LFIN", {0.25f, 0.82f, 0}},
      {"RSHO", {-0.18f, 1.45f, 0}},      {"RELB", {-0.22f, 1.15f, 0}},
      {"RWRA", {-0.24f, 0.90f, 0.02f}},  {"RWRB", {-0.22f, 0.90f, -0.02f}},
      {"RFIN", {-0.25f, 0.82f, 0}},      {"LASI", {0.12f, 1.00f, 0.08f}},
      {"RASI", {-0.12f, 1.00f, 0.08f}},  {"LPSI", {0.05f, 1.02f, -0.10f}},
      {"RPSI", {-0.05f, 1.02f, -0.10f}}, {"LTHI", {0.14f, 0.75f, 0.02f}},
      {"LKNE", {0.12f, 0.50f, 0}},       {"LTIB", {0.12f, 0.30f, 0.02f}},
      {"LANK", {0.12f, 0.08f, 0}},       {"LHEE", {0.12f, 0.05f, -0.06f}},
      {"LTOE", {0.12f, 0.04f, 0.12f}},   {"RTHI", {-0.14f, 0.75f, 0.02f}},
      {"RKNE", {-0.12f, 0.50f, 0}},      {"RTIB", {-0.12f, 0.30f, 0.02f}},
      {"RANK", {-0.12f, 0.08f, 0}},      {"RHEE", {-0.12f, 0.05f, -0.06f}},
      {"RTOE", {-0.12f, 0.04f, 0.12f}}};
  PerformanceComparison pc;
  pc.a.id = 1;
  pc.b.id = 2;
  for (PerformanceRecord* p : {&pc.a, &pc.b}) {
    p->path = "/takes/" + std::to_string(p->id) + ".c3d";
    p->up = "y";
    p->fps = 30;
    p->frames = 30;
  }
  pc.curve_a.volume_l.assign(30, 500);
  pc.curve_b.volume_l.assign(30, 500);
  KeyframeRecord ka, kb;
  ka.id = 10;
  kb.id = 20;
  for (KeyframeRecord* k : {&ka, &kb}) {
    k->frame = 15;
    k->time_s = 0.5;
    k->kind = ExtremumKind::kMax;
    k->volume_l = 500;
  }
  const float nan = std::nanf("");
  for (const auto& [name, q] : markers) {
    pc.skeleton_a.push_back({name, -1});
    kb.points.insert(kb.points.end(), q.begin(), q.end());
    if (name == "LTOE")
      ka.points.insert(ka.points.end(), {nan, nan, nan});
    else
      ka.points.insert(ka.points.end(), q.begin(), q.end());
  }
  pc.skeleton_b = pc.skeleton_a;
  pc.keyframes_a = {ka};
  pc.keyframes_b = {kb};
  KeyframePair pair;
  pair.label = "a";
  pair.a = {ka.id, ka.frame, ka.time_s, ka.kind, ka.volume_l};
  pair.b = CompareKeyframe{kb.id, kb.frame, kb.time_s, kb.kind, kb.volume_l};
  pair.b_aligned_time_s = 0.5;
  pair.distance = 0.1;
  pc.comparison.pairs = {pair};
  pc.comparison.matched = 1;
  pc.comparison.path = {{0, 0}, {1, 1}};
  pc.comparison.duration_a_s = pc.comparison.duration_b_s = 29.0 / 30;

  const std::string svg = CompareSvg(pc);
  std::string why;
  ASSERT_TRUE(testing::WellFormedXml(svg, &why)) << why;
  const std::string a = FigureElement(svg, 'a'), b = FigureElement(svg, 'b');
  ASSERT_FALSE(a.empty()) << svg;
  ASSERT_FALSE(b.empty()) << svg;
  const int bones = static_cast<int>(CanonicalBones().size());  // 17
  // One <line> is the figure's ground; the others are bones.
  EXPECT_EQ(Occurrences(b, "<line"), 1 + bones) << b;
  EXPECT_EQ(Occurrences(a, "<line"), 1 + bones - 1) << a;  // not ankle-toe
  EXPECT_EQ(Occurrences(a, "<circle"), 0) << a;
}

}  // namespace
}  // namespace kinesphere
