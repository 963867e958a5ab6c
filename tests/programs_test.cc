// Programs: kinesphere-index and kinesphere-query end to end (indexer/main.cc,
// query/main.cc), run as processes from this build's bin directory.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using ::kinesphere::synth::SynthesizeBvh;
using ::kinesphere::synth::SynthMaxima;
using ::kinesphere::synth::SynthMinima;
using ::kinesphere::synth::SynthOptions;
using ::kinesphere::testing::CommandResult;
using ::kinesphere::testing::FixturePath;
using ::kinesphere::testing::Quote;
using ::kinesphere::testing::RunProgram;
using ::kinesphere::testing::TempDir;
using ::kinesphere::testing::WriteFile;
using nlohmann::json;

SynthOptions Synth(int period = 60) {
  SynthOptions o;
  o.frames = 240;
  o.fps = 60;
  o.period_frames = period;
  return o;
}

std::string Canonical(const fs::path& p) {
  return fs::weakly_canonical(p).lexically_normal().string();
}

std::string Describe(const CommandResult& r) {
  return "exit " + std::to_string(r.exit_code) + "\n--- stdout:\n" + r.out +
         "--- stderr:\n" + r.err;
}

CommandResult Index(const std::string& db, const std::string& args) {
  return RunProgram("kinesphere-index", "--db " + Quote(db) + " " + args);
}

CommandResult Query(const std::string& db, const std::string& args) {
  return RunProgram("kinesphere-query", "--db " + Quote(db) + " " + args);
}

json ParseJson(const CommandResult& r) {
  json j = json::parse(r.out, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(j.is_discarded()) << Describe(r);
  return j;
}

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// A folder of three synthetic takes and a copy of a fixture, indexed.
class Archive {
 public:
  Archive() : db_(dir_.file("k.db")) {
    const fs::path takes = dir_.path() / "takes";
    fs::create_directories(takes / "noh");
    fs::create_directories(takes / "kabuki");
    Write("noh/hagoromo.bvh", Synth(60));
    Write("kabuki/shakkyo.bvh", Synth(40));
    Write("solo.bvh", Synth(80));
    fs::copy_file(FixturePath("bvh/minimal.bvh"), takes / "minimal.bvh");
  }
  void Write(const std::string& name, const SynthOptions& o) {
    WriteFile((dir_.path() / "takes" / name).string(), SynthesizeBvh(o));
  }
  std::string folder() const { return (dir_.path() / "takes").string(); }
  std::string path(const std::string& name) const {
    return Canonical(dir_.path() / "takes" / name);
  }
  const std::string& db() const { return db_; }
  const TempDir& dir() const { return dir_; }
  // Indexes the folder, expecting success.
  void IndexAll() {
    CommandResult r = Index(db_, Quote(folder()));
    ASSERT_EQ(r.exit_code, 0) << Describe(r);
  }
  // The id of `name` from `list --format json`.
  std::int64_t IdOf(const std::string& name) {
    CommandResult r = Query(db_, "list --format json");
    EXPECT_EQ(r.exit_code, 0) << Describe(r);
    json j = ParseJson(r);
    for (const auto& p : j["performances"])
      if (p["path"] == path(name)) return p["id"].get<std::int64_t>();
    ADD_FAILURE() << name << " is not listed:\n" << r.out;
    return -1;
  }

 private:
  TempDir dir_;
  std::string db_;
};

TEST(Programs, IndexerIndexesAFolderThenSaysNothingChanged) {
  Archive a;
  CommandResult r = Index(a.db(), Quote(a.folder()));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("indexed 4, unchanged 0, failed 0"), std::string::npos)
      << Describe(r);
  EXPECT_EQ(r.out.find("nothing changed"), std::string::npos) << Describe(r);
  EXPECT_EQ(Lines(r.out).size(), 1u) << Describe(r);
  EXPECT_TRUE(fs::exists(a.db()));

  CommandResult again = Index(a.db(), Quote(a.folder()));
  ASSERT_EQ(again.exit_code, 0) << Describe(again);
  EXPECT_NE(again.out.find("indexed 0, unchanged 4, failed 0"),
            std::string::npos)
      << Describe(again);
  EXPECT_NE(again.out.find("nothing changed"), std::string::npos)
      << Describe(again);

  CommandResult forced = Index(a.db(), "--force -j 2 " + Quote(a.folder()));
  ASSERT_EQ(forced.exit_code, 0) << Describe(forced);
  EXPECT_NE(forced.out.find("indexed 4, unchanged 0, failed 0"),
            std::string::npos)
      << Describe(forced);
}

TEST(Programs, IndexerPrunes) {
  Archive a;
  a.IndexAll();
  fs::remove(a.path("solo.bvh"));
  CommandResult r = Index(a.db(), "--prune " + Quote(a.folder()));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("pruned 1"), std::string::npos) << Describe(r);
  json j = ParseJson(Query(a.db(), "list --format json"));
  EXPECT_EQ(j["performances"].size(), 3u);
}

TEST(Programs, ListAsTableJsonAndCsv) {
  Archive a;
  a.IndexAll();

  CommandResult table = Query(a.db(), "list");
  ASSERT_EQ(table.exit_code, 0) << Describe(table);
  std::vector<std::string> lines = Lines(table.out);
  ASSERT_GE(lines.size(), 2u + 4u);
  for (const char* col :
       {"id", "path", "frames", "fps", "duration_s", "keyframes"})
    EXPECT_NE(lines[0].find(col), std::string::npos) << lines[0];
  EXPECT_NE(table.out.find("4 performances"), std::string::npos) << table.out;
  for (const char* n :
       {"noh/hagoromo.bvh", "kabuki/shakkyo.bvh", "solo.bvh", "minimal.bvh"})
    EXPECT_NE(table.out.find(a.path(n)), std::string::npos) << n;

  CommandResult js = Query(a.db(), "list --format json");
  ASSERT_EQ(js.exit_code, 0) << Describe(js);
  json j = ParseJson(js);
  ASSERT_TRUE(j.is_object());
  ASSERT_TRUE(j["performances"].is_array());
  ASSERT_EQ(j["performances"].size(), 4u);
  std::set<std::string> paths;
  for (const auto& p : j["performances"]) {
    ASSERT_TRUE(p.contains("id") && p["id"].is_number_integer()) << p;
    ASSERT_TRUE(p.contains("path") && p["path"].is_string()) << p;
    ASSERT_TRUE(p.contains("frames") && p["frames"].is_number_integer()) << p;
    ASSERT_TRUE(p.contains("fps") && p["fps"].is_number()) << p;
    ASSERT_TRUE(p.contains("duration_s") && p["duration_s"].is_number()) << p;
    ASSERT_TRUE(p.contains("keyframes") && p["keyframes"].is_number_integer())
        << p;
    paths.insert(p["path"].get<std::string>());
    if (p["path"] == a.path("solo.bvh")) {
      EXPECT_EQ(p["frames"], 240);
      EXPECT_NEAR(p["fps"].get<double>(), 60, 1e-3);
      EXPECT_NEAR(p["duration_s"].get<double>(), 4, 1e-3);
      EXPECT_GE(p["keyframes"].get<int>(), 5);  // 3 maxima, 2 minima
    }
    if (p["path"] == a.path("minimal.bvh")) EXPECT_EQ(p["frames"], 3);
  }
  EXPECT_EQ(paths.size(), 4u);

  CommandResult csv = Query(a.db(), "list --format csv");
  ASSERT_EQ(csv.exit_code, 0) << Describe(csv);
  std::vector<std::string> rows = Lines(csv.out);
  ASSERT_EQ(rows.size(), 5u) << csv.out;
  EXPECT_EQ(rows[0].rfind("id,path,frames,fps,duration_s,keyframes", 0), 0u)
      << rows[0];
  std::set<std::string> csv_paths;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    std::vector<std::string> f;
    std::istringstream in(rows[i]);
    for (std::string x; std::getline(in, x, ',');) f.push_back(x);
    ASSERT_GE(f.size(), 6u) << rows[i];
    csv_paths.insert(f[1]);
  }
  EXPECT_EQ(csv_paths, paths);
}

TEST(Programs, SummaryByFileNameIdAndPathSuffix) {
  Archive a;
  a.IndexAll();
  const std::int64_t id = a.IdOf("noh/hagoromo.bvh");
  for (const std::string spec :
       {std::string("hagoromo.bvh"), std::to_string(id),
        std::string("noh/hagoromo.bvh"), std::string("takes/noh/hagoromo.bvh"),
        a.path("noh/hagoromo.bvh")}) {
    SCOPED_TRACE(spec);
    CommandResult r =
        Query(a.db(), "summary " + Quote(spec) + " --format json");
    ASSERT_EQ(r.exit_code, 0) << Describe(r);
    json j = ParseJson(r);
    EXPECT_EQ(j["performance"]["id"], id);
    EXPECT_EQ(j["performance"]["path"], a.path("noh/hagoromo.bvh"));
  }
  CommandResult table = Query(a.db(), "summary hagoromo.bvh");
  ASSERT_EQ(table.exit_code, 0) << Describe(table);
  EXPECT_NE(table.out.find(a.path("noh/hagoromo.bvh")), std::string::npos)
      << table.out;
  EXPECT_NE(table.out.find("240 frames"), std::string::npos) << table.out;
  CommandResult csv = Query(a.db(), "summary hagoromo.bvh --format csv");
  ASSERT_EQ(csv.exit_code, 0) << Describe(csv);
  EXPECT_EQ(csv.out.rfind("id,frame,time_s,kind,volume_l", 0), 0u) << csv.out;
}

TEST(Programs, CsvQuotesPathsWithCommas) {
  Archive a;
  a.Write("pas de deux, act 2.bvh", Synth(60));
  a.IndexAll();
  CommandResult csv = Query(a.db(), "list --format csv");
  ASSERT_EQ(csv.exit_code, 0) << Describe(csv);
  EXPECT_NE(csv.out.find("\"" + a.path("pas de deux, act 2.bvh") + "\""),
            std::string::npos)
      << csv.out;
  CommandResult s =
      Query(a.db(), Quote("summary") + " " + Quote("pas de deux, act 2.bvh") +
                        " --format json");
  ASSERT_EQ(s.exit_code, 0) << Describe(s);
  EXPECT_EQ(ParseJson(s)["performance"]["path"],
            a.path("pas de deux, act 2.bvh"));
}

TEST(Programs, SummaryJsonShape) {
  Archive a;
  a.IndexAll();
  CommandResult r = Query(a.db(), "summary hagoromo.bvh --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  json j = ParseJson(r);
  ASSERT_TRUE(j.is_object());
  ASSERT_TRUE(j.contains("performance")) << j;
  ASSERT_TRUE(j.contains("keyframes")) << j;
  const json& p = j["performance"];
  for (const char* k : {"id", "path", "format", "frames", "fps", "duration_s",
                        "points", "unit", "up", "warnings"})
    EXPECT_TRUE(p.contains(k)) << k << " missing in " << p;
  EXPECT_TRUE(p["id"].is_number_integer());
  EXPECT_EQ(p["format"], "bvh");
  EXPECT_EQ(p["frames"], 240);
  EXPECT_NEAR(p["fps"].get<double>(), 60, 1e-3);
  EXPECT_NEAR(p["duration_s"].get<double>(), 4, 1e-3);
  ASSERT_TRUE(p["points"].is_number_integer());
  EXPECT_GE(p["points"].get<int>(), 16);  // 16 joints and their end sites
  EXPECT_EQ(p["unit"], "cm");
  EXPECT_EQ(p["up"], "y");
  EXPECT_TRUE(p["warnings"].is_array());

  const json& ks = j["keyframes"];
  ASSERT_TRUE(ks.is_array());
  ASSERT_FALSE(ks.empty());
  std::vector<int> maxima, minima;
  for (const auto& k : ks) {
    for (const char* f : {"frame", "time_s", "kind", "volume_l", "area_m2",
                          "height_m", "prominence_l", "selected"})
      ASSERT_TRUE(k.contains(f)) << f << " missing in " << k;
    ASSERT_TRUE(k["frame"].is_number_integer()) << k;
    for (const char* f :
         {"time_s", "volume_l", "area_m2", "height_m", "prominence_l"})
      EXPECT_TRUE(k[f].is_number()) << f << " in " << k;
    ASSERT_TRUE(k["kind"] == "max" || k["kind"] == "min") << k;
    EXPECT_TRUE(k["selected"].is_boolean()) << k;
    EXPECT_EQ(k["selected"], true) << k;  // without --all
    EXPECT_NEAR(k["time_s"].get<double>(), k["frame"].get<int>() / 60.0, 1e-6);
    EXPECT_GT(k["volume_l"].get<double>(), 0);
    (k["kind"] == "max" ? maxima : minima).push_back(k["frame"].get<int>());
  }
  EXPECT_EQ(maxima, SynthMaxima(Synth(60)));
  EXPECT_EQ(minima, SynthMinima(Synth(60)));
}

TEST(Programs, SummaryAllListsAtLeastAsMany) {
  Archive a;
  // A noisy take, so that the selection has something to drop.
  SynthOptions noisy = Synth(60);
  noisy.noise_deg = 2;
  noisy.seed = 7;
  a.Write("noisy.bvh", noisy);
  a.IndexAll();
  for (const char* name : {"noisy.bvh", "solo.bvh"}) {
    SCOPED_TRACE(name);
    CommandResult sel =
        Query(a.db(), std::string("summary ") + name + " --format json");
    CommandResult all =
        Query(a.db(), std::string("summary ") + name + " --all --format json");
    ASSERT_EQ(sel.exit_code, 0) << Describe(sel);
    ASSERT_EQ(all.exit_code, 0) << Describe(all);
    json js = ParseJson(sel), ja = ParseJson(all);
    EXPECT_GE(ja["keyframes"].size(), js["keyframes"].size());
    EXPECT_EQ(ja["keyframes"].size(),
              ja["performance"]["raw_extrema"].get<std::size_t>());
    std::set<int> all_frames;
    for (const auto& k : ja["keyframes"])
      all_frames.insert(k["frame"].get<int>());
    for (const auto& k : js["keyframes"])
      EXPECT_EQ(all_frames.count(k["frame"].get<int>()), 1u) << k;
  }
  CommandResult table = Query(a.db(), "summary noisy.bvh --all");
  ASSERT_EQ(table.exit_code, 0) << Describe(table);
  EXPECT_NE(table.out.find("selected"), std::string::npos) << table.out;
}

TEST(Programs, AmbiguousAndUnknownPerformancesExitTwo) {
  Archive a;
  a.Write("noh/same.bvh", Synth(60));
  a.Write("kabuki/same.bvh", Synth(40));
  a.IndexAll();
  CommandResult amb = Query(a.db(), "summary same.bvh");
  EXPECT_EQ(amb.exit_code, 2) << Describe(amb);
  EXPECT_NE(amb.err.find(a.path("noh/same.bvh")), std::string::npos)
      << Describe(amb);
  EXPECT_NE(amb.err.find(a.path("kabuki/same.bvh")), std::string::npos)
      << Describe(amb);
  EXPECT_NE(amb.err.find("ambiguous"), std::string::npos) << Describe(amb);
  EXPECT_TRUE(amb.out.empty()) << Describe(amb);

  CommandResult one = Query(a.db(), "summary kabuki/same.bvh --format json");
  ASSERT_EQ(one.exit_code, 0) << Describe(one);
  EXPECT_EQ(ParseJson(one)["performance"]["path"], a.path("kabuki/same.bvh"));

  CommandResult unknown = Query(a.db(), "summary nosuchtake.bvh");
  EXPECT_EQ(unknown.exit_code, 2) << Describe(unknown);
  EXPECT_NE(unknown.err.find("nosuchtake.bvh"), std::string::npos)
      << Describe(unknown);
  CommandResult unknown_id = Query(a.db(), "summary 987654");
  EXPECT_EQ(unknown_id.exit_code, 2) << Describe(unknown_id);
}

TEST(Programs, ACorruptFileMakesTheIndexerExitOne) {
  Archive a;
  const fs::path bad = fs::path(a.folder()) / "kabuki" / "broken.bvh";
  fs::copy_file(FixturePath("bvh/errors/error_short_line.bvh"), bad);
  CommandResult r = Index(a.db(), Quote(a.folder()));
  EXPECT_EQ(r.exit_code, 1) << Describe(r);
  EXPECT_NE(r.out.find("indexed 4, unchanged 0, failed 1"), std::string::npos)
      << Describe(r);
  const std::string prefix = Canonical(bad) + ":";
  bool found = false;
  for (const std::string& line : Lines(r.err))
    if (line.rfind(prefix, 0) == 0) {
      found = true;
      EXPECT_TRUE(std::regex_match(line.substr(prefix.size()),
                                   std::regex(R"(\d+:\d+: .+)")))
          << line;
    }
  EXPECT_TRUE(found) << Describe(r);
  json j = ParseJson(Query(a.db(), "list --format json"));
  EXPECT_EQ(j["performances"].size(), 4u);
  CommandResult q = Query(a.db(), "summary broken.bvh");
  EXPECT_EQ(q.exit_code, 2) << Describe(q);
}

TEST(Programs, QueryWithoutACatalogExitsTwo) {
  TempDir dir;
  const std::string db = dir.file("missing.db");
  for (const char* args : {"list", "summary take.bvh"}) {
    CommandResult r = Query(db, args);
    EXPECT_EQ(r.exit_code, 2) << Describe(r);
    EXPECT_NE(r.err.find(db), std::string::npos) << Describe(r);
  }
  EXPECT_FALSE(fs::exists(db));

  const std::string garbage = dir.file("garbage.db");
  WriteFile(garbage, std::string(3000, '\x7f'));
  CommandResult g = Query(garbage, "list");
  EXPECT_EQ(g.exit_code, 2) << Describe(g);
  EXPECT_NE(g.err.find(garbage), std::string::npos) << Describe(g);
  CommandResult gi = Index(garbage, Quote(dir.path().string()));
  EXPECT_EQ(gi.exit_code, 2) << Describe(gi);
  EXPECT_NE(gi.err.find(garbage), std::string::npos) << Describe(gi);
}

TEST(Programs, AnEmptyCatalogListsNothing) {
  TempDir dir;
  fs::create_directories(dir.path() / "empty");
  CommandResult r = Index(dir.file("k.db"), Quote(dir.file("empty")));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("indexed 0, unchanged 0, failed 0"), std::string::npos)
      << Describe(r);
  CommandResult list = Query(dir.file("k.db"), "list --format json");
  ASSERT_EQ(list.exit_code, 0) << Describe(list);
  EXPECT_TRUE(ParseJson(list)["performances"].empty());
  CommandResult table = Query(dir.file("k.db"), "list");
  ASSERT_EQ(table.exit_code, 0) << Describe(table);
}

TEST(Programs, IndexerMissingPathExitsTwo) {
  TempDir dir;
  const std::string missing = dir.file("nowhere");
  CommandResult r = Index(dir.file("k.db"), Quote(missing));
  EXPECT_EQ(r.exit_code, 2) << Describe(r);
  EXPECT_NE(r.err.find(missing), std::string::npos) << Describe(r);
}

TEST(Programs, BadOptionsExitTwo) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  for (const std::string args :
       {std::string("--bogus ") + Quote(dir.path().string()),
        std::string(""),  // no PATH
        "--unit furlong " + Quote(dir.path().string()),
        "--up x " + Quote(dir.path().string()),
        "--hull sphere " + Quote(dir.path().string()),
        "--jobs -3 " + Quote(dir.path().string())}) {
    CommandResult r = Index(db, args);
    EXPECT_EQ(r.exit_code, 2) << "kinesphere-index " << args << "\n"
                              << Describe(r);
    EXPECT_FALSE(r.err.empty()) << args;
  }
  for (const std::string args :
       {"--bogus list", "", "list --format xml", "summary", "frobnicate",
        "summary a.bvh --colour"}) {
    CommandResult r = Query(db, args);
    EXPECT_EQ(r.exit_code, 2) << "kinesphere-query " << args << "\n"
                              << Describe(r);
    EXPECT_FALSE(r.err.empty()) << args;
  }
}

TEST(Programs, HelpExitsZeroAndNamesTheOptions) {
  CommandResult index = RunProgram("kinesphere-index", "--help");
  EXPECT_EQ(index.exit_code, 0) << Describe(index);
  const std::string ih = index.out + index.err;
  for (const char* opt : {"PATH", "--db", "--jobs", "--unit", "--up", "--hull",
                          "--raw", "--force", "--prune", "--verbose"})
    EXPECT_NE(ih.find(opt), std::string::npos) << opt << "\n" << ih;

  CommandResult query = RunProgram("kinesphere-query", "--help");
  EXPECT_EQ(query.exit_code, 0) << Describe(query);
  const std::string qh = query.out + query.err;
  for (const char* opt : {"--db", "list", "summary"})
    EXPECT_NE(qh.find(opt), std::string::npos) << opt << "\n" << qh;

  CommandResult sub = RunProgram("kinesphere-query", "summary --help");
  EXPECT_EQ(sub.exit_code, 0) << Describe(sub);
  const std::string sh = sub.out + sub.err;
  for (const char* opt : {"PERF", "--all", "--format"})
    EXPECT_NE(sh.find(opt), std::string::npos) << opt << "\n" << sh;
}

TEST(Programs, RealDataSummary) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  TempDir dir;
  const std::string db = dir.file("k.db");
  CommandResult r = Index(db, Quote(shared));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find(", failed 0"), std::string::npos) << Describe(r);
  CommandResult s =
      Query(db, "summary dataset-1_dance-short_normal_001.bvh --format json");
  ASSERT_EQ(s.exit_code, 0) << Describe(s);
  json j = ParseJson(s);
  const json& p = j["performance"];
  EXPECT_EQ(p["frames"], 1901);
  EXPECT_NEAR(p["fps"].get<double>(), 30, 1e-3);
  EXPECT_EQ(p["unit"], "cm");
  EXPECT_EQ(p["format"], "bvh");
  EXPECT_FALSE(j["keyframes"].empty());
  CommandResult list = Query(db, "list --format json");
  ASSERT_EQ(list.exit_code, 0) << Describe(list);
  EXPECT_GE(ParseJson(list)["performances"].size(), 193u);
}

// Regression: JSON output aborted (uncaught nlohmann type_error 316) when a
// stored path was not UTF-8.
TEST(Programs, JsonForANameThatIsNotUtf8) {
  TempDir dir;
  fs::create_directories(dir.path() / "takes");
  WriteFile(dir.file("takes/dan\xe7"
                     "a.bvh"),
            SynthesizeBvh(Synth()));
  const std::string db = dir.file("k.db");
  CommandResult r = Index(db, Quote(dir.file("takes")));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  CommandResult list = Query(db, "list --format json");
  EXPECT_EQ(list.exit_code, 0) << Describe(list);
  EXPECT_EQ(ParseJson(list)["performances"].size(), 1u);
  CommandResult s = Query(db, "summary " +
                                  Quote("dan\xe7"
                                        "a.bvh") +
                                  " --format json");
  EXPECT_EQ(s.exit_code, 0) << Describe(s);
}

}  // namespace
}  // namespace kinesphere
