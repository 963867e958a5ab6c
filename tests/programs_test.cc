// Programs: kinesphere-index and kinesphere-query end to end (indexer/main.cc,
// query/main.cc), run as processes from this build's bin directory.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "kinesphere/version.h"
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
using ::kinesphere::testing::ReadFile;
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

// Runs the shell command `cmd` (which names the programs itself),
// capturing stdout and stderr.
CommandResult RunShell(const std::string& cmd) {
  TempDir tmp;
  const std::string out = tmp.file("out"), err = tmp.file("err");
  const std::string full =
      "(" + cmd + ") >" + Quote(out) + " 2>" + Quote(err) + " </dev/null";
  const int rc = std::system(full.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

const std::string kBin = KINESPHERE_BIN_DIR;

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

std::set<std::string> Keys(const json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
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

// Issue 19.1 and 19.2 through the program: a dry run of --remove says what
// it would remove and changes nothing; names after -- are performances.
TEST(Programs, IndexerRemoveDryRunAndDoubleDash) {
  Archive a;
  a.IndexAll();
  const std::int64_t id = a.IdOf("solo.bvh");
  const std::string before = ReadFile(a.db());
  CommandResult dry = Index(a.db(), "--dry-run --remove " + std::to_string(id));
  ASSERT_EQ(dry.exit_code, 0) << Describe(dry);
  EXPECT_NE(dry.out.find("would remove " + std::to_string(id) + " " +
                         a.path("solo.bvh")),
            std::string::npos)
      << Describe(dry);
  EXPECT_NE(dry.out.find("nothing was changed"), std::string::npos);
  EXPECT_EQ(ReadFile(a.db()), before);
  CommandResult part = Index(a.db(), "--remove olo.bvh");
  EXPECT_EQ(part.exit_code, 2) << Describe(part);
  EXPECT_NE(part.err.find("is only part of the name of"), std::string::npos)
      << Describe(part);
  CommandResult r = Index(a.db(), "--remove -- " + std::to_string(id));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("removed " + std::to_string(id)), std::string::npos)
      << Describe(r);
  EXPECT_NE(r.out.find(".kinesphereignore"), std::string::npos);
  EXPECT_EQ(
      ParseJson(Query(a.db(), "list --format json"))["performances"].size(),
      3u);
}

// Issue 19, polish: kinesphere-index says command-line errors in its own
// voice, in one line, exit status 2.
TEST(Programs, IndexerSaysCommandLineErrorsInItsVoice) {
  Archive a;
  for (const auto& [args, said] :
       std::vector<std::pair<std::string, std::string>>{
           {"-j abc x",
            "kinesphere-index: --jobs: 'abc' is not a whole number"},
           {"--unit parsec x",
            "kinesphere-index: --unit: 'parsec' is not one of mm, cm, m, in, "
            "cmu"},
           {"--metadata /no/such.csv x",
            "kinesphere-index: --metadata: /no/such.csv: no such file or "
            "directory"}}) {
    CommandResult r = Index(a.db(), args);
    EXPECT_EQ(r.exit_code, 2) << Describe(r);
    EXPECT_EQ(r.err, said + "\n") << Describe(r);
  }
}

// Issue 19.4 through the programs: list --unreadable and the status column.
TEST(Programs, ListShowsTakesWhoseFilesNoLongerRead) {
  Archive a;
  a.IndexAll();
  const std::int64_t id = a.IdOf("solo.bvh");
  WriteFile(a.path("solo.bvh"), ReadFile(a.path("solo.bvh")) + "junk\n");
  CommandResult r = Index(a.db(), Quote(a.folder()));
  EXPECT_EQ(r.exit_code, 1) << Describe(r);
  EXPECT_NE(r.out.find("1 take that no longer reads is kept"),
            std::string::npos)
      << Describe(r);
  CommandResult only = Query(a.db(), "list --unreadable");
  ASSERT_EQ(only.exit_code, 0) << Describe(only);
  EXPECT_NE(only.out.find("unreadable since"), std::string::npos)
      << Describe(only);
  EXPECT_NE(only.out.find("1 performance of 4"), std::string::npos)
      << Describe(only);
  json j = ParseJson(Query(a.db(), "list --format json --unreadable"));
  ASSERT_EQ(j["performances"].size(), 1u);
  EXPECT_EQ(j["performances"][0]["id"], id);
  EXPECT_NE(
      j["performances"][0]["unreadable"]["reason"].get<std::string>().find(
          "junk"),
      std::string::npos);
  CommandResult summary = Query(a.db(), "summary " + std::to_string(id));
  EXPECT_NE(summary.out.find("UNREADABLE since"), std::string::npos)
      << Describe(summary);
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
  // No take has a copy: no copies column.
  EXPECT_EQ(lines[0].find("copies"), std::string::npos) << lines[0];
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
    ASSERT_TRUE(p.contains("keyframe_count") &&
                p["keyframe_count"].is_number_integer())
        << p;
    paths.insert(p["path"].get<std::string>());
    if (p["path"] == a.path("solo.bvh")) {
      EXPECT_EQ(p["frames"], 240);
      EXPECT_NEAR(p["fps"].get<double>(), 60, 1e-3);
      EXPECT_NEAR(p["duration_s"].get<double>(), 4, 1e-3);
      EXPECT_GE(p["keyframe_count"].get<int>(), 5);  // 3 maxima, 2 minima
    }
    if (p["path"] == a.path("minimal.bvh")) EXPECT_EQ(p["frames"], 3);
  }
  EXPECT_EQ(paths.size(), 4u);
  EXPECT_EQ(paths.count(a.path("solo.bvh")), 1u);
  EXPECT_EQ(paths.count(a.path("minimal.bvh")), 1u);

  CommandResult csv = Query(a.db(), "list --format csv");
  ASSERT_EQ(csv.exit_code, 0) << Describe(csv);
  std::vector<std::string> rows = Lines(csv.out);
  ASSERT_EQ(rows.size(), 5u) << csv.out;
  EXPECT_EQ(rows[0].rfind("id,path,frames,fps,duration_s,keyframe_count", 0),
            0u)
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
  EXPECT_EQ(csv.out.rfind("performance_id,id,frame,time_s,kind,volume_l", 0),
            0u)
      << csv.out;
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
                        "point_count", "unit", "up", "warnings"})
    EXPECT_TRUE(p.contains(k)) << k << " missing in " << p;
  EXPECT_TRUE(p["id"].is_number_integer());
  EXPECT_EQ(p["format"], "bvh");
  EXPECT_EQ(p["frames"], 240);
  EXPECT_NEAR(p["fps"].get<double>(), 60, 1e-3);
  EXPECT_NEAR(p["duration_s"].get<double>(), 4, 1e-3);
  ASSERT_TRUE(p["point_count"].is_number_integer());
  EXPECT_GE(p["point_count"].get<int>(), 16);  // 16 joints and their end sites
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
              ja["performance"]["raw_extrema_count"].get<std::size_t>());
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

// Issue 9, Messages: a missing PATH exited 2 and indexed nothing else.
TEST(Programs, RegressionIndexerMissingPathExitsOneAndIndexesTheRest) {
  TempDir dir;
  const std::string missing = dir.file("nowhere");
  fs::create_directories(dir.file("t"));
  WriteFile(dir.file("t/take.bvh"), SynthesizeBvh(SynthOptions{}));
  CommandResult r =
      Index(dir.file("k.db"), Quote(missing) + " " + Quote(dir.file("t")));
  EXPECT_EQ(r.exit_code, 1) << Describe(r);
  EXPECT_NE(r.err.find(missing + ": no such file or directory"),
            std::string::npos)
      << Describe(r);
  EXPECT_NE(r.out.find("indexed 1,"), std::string::npos) << Describe(r);
}

// Issue 9, faults 1 and 2, through the program: a FIFO and /dev/zero named
// as PATHs (the program used to hang, or abort after 1 GB), a FIFO in a
// walked folder (skipped without a word). `timeout` turns a hang into a
// failure.
TEST(Programs, RegressionIndexerRefusesFifosAndDevicesWithAMessage) {
  TempDir dir;
  fs::create_directories(dir.file("t"));
  WriteFile(dir.file("t/take.bvh"), SynthesizeBvh(SynthOptions{}));
  ASSERT_EQ(::mkfifo(dir.file("t/pipe.bvh").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo(dir.file("p.bvh").c_str(), 0600), 0);
  CommandResult r =
      RunShell("timeout 60 " + kBin + "/kinesphere-index --db " +
               Quote(dir.file("k.db")) + " " + Quote(dir.file("p.bvh")) +
               " /dev/zero " + Quote(dir.file("t")));
  EXPECT_EQ(r.exit_code, 1) << Describe(r);
  EXPECT_NE(r.err.find(dir.file("p.bvh") +
                       ": is a FIFO (named pipe), not a regular file"),
            std::string::npos)
      << Describe(r);
  EXPECT_NE(r.err.find("/dev/zero: is a character device, not a regular file"),
            std::string::npos)
      << Describe(r);
  EXPECT_NE(r.err.find("skipped: " + dir.file("t/pipe.bvh") +
                       ": is a FIFO (named pipe)"),
            std::string::npos)
      << Describe(r);
  EXPECT_NE(r.out.find("indexed 1,"), std::string::npos) << Describe(r);
}

// Issue 9, fault 1, for the query: `pose --file FIFO` and `pose --pose-json
// FIFO` never returned; both read through the regular-file-only reader.
TEST(Programs, RegressionPoseRefusesFifosForFileAndPoseJson) {
  TempDir dir;
  fs::create_directories(dir.file("t"));
  WriteFile(dir.file("t/take.bvh"), SynthesizeBvh(SynthOptions{}));
  ASSERT_EQ(Index(dir.file("k.db"), Quote(dir.file("t"))).exit_code, 0);
  ASSERT_EQ(::mkfifo(dir.file("p.bvh").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo(dir.file("p.json").c_str(), 0600), 0);
  for (const std::string& args :
       {"pose --file " + Quote(dir.file("p.bvh")) + " --frame 0",
        "pose --pose-json " + Quote(dir.file("p.json"))}) {
    CommandResult r =
        RunShell("timeout 60 " + kBin + "/kinesphere-query --db " +
                 Quote(dir.file("k.db")) + " " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << Describe(r);
    EXPECT_NE(r.err.find("is a FIFO (named pipe), not a regular file"),
              std::string::npos)
        << args << "\n"
        << Describe(r);
  }
}

// Issue 9, Messages: kinesphere-query on a 0-byte file wrote the schema
// into it; --db naming a directory said nothing useful.
TEST(Programs, RegressionQueryNeverWritesAnEmptyFileOrADirectory) {
  TempDir dir;
  const std::string empty = dir.file("empty.db");
  WriteFile(empty, "");
  for (const char* cmd : {"list", "summary x"}) {
    CommandResult r = Query(empty, cmd);
    EXPECT_EQ(r.exit_code, 2) << Describe(r);
    EXPECT_NE(r.err.find("an empty file, not a Kinesphere catalog"),
              std::string::npos)
        << Describe(r);
    EXPECT_EQ(fs::file_size(empty), 0u);
  }
  CommandResult r = Query(dir.path().string(), "list");
  EXPECT_EQ(r.exit_code, 2) << Describe(r);
  EXPECT_NE(r.err.find("is a directory, not a catalog file"), std::string::npos)
      << Describe(r);
}

// Issue 9, fault 11: `list` of a valid catalog on a read-only mount failed
// ("unable to open database file"). The test bind-mounts its folder
// read-only in a private mount namespace (unshare -m; root only).
TEST(Programs, RegressionListOfACatalogOnAReadOnlyMount) {
  TempDir dir;
  fs::create_directories(dir.file("t"));
  WriteFile(dir.file("t/take.bvh"), SynthesizeBvh(SynthOptions{}));
  fs::create_directories(dir.file("data"));
  ASSERT_EQ(Index(dir.file("data/k.db"), Quote(dir.file("t"))).exit_code, 0);
  fs::create_directories(dir.file("ro"));
  // The temporary paths need no quoting inside the sh -c '...'.
  const std::string mount = "unshare -m sh -c 'mount --bind -o ro " +
                            dir.file("data") + " " + dir.file("ro") + " && ";
  const std::string probe =
      mount + "! touch " + dir.file("ro/x") + "' >/dev/null 2>&1";
  if (std::system(probe.c_str()) != 0)
    GTEST_SKIP() << "cannot make a read-only mount here (needs root and "
                    "unshare -m); fault 11 is covered by Catalog tests";
  CommandResult r = RunShell(mount + kBin + "/kinesphere-query --db " +
                             dir.file("ro/k.db") + " list --format csv'");
  EXPECT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("take.bvh"), std::string::npos) << Describe(r);
  EXPECT_NE(r.err.find("note: " + dir.file("ro/k.db") +
                       ": read as an immutable file"),
            std::string::npos)
      << Describe(r);
}

TEST(Programs, BadOptionsExitTwo) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  for (const std::string args :
       {std::string("--bogus ") + Quote(dir.path().string()),
        std::string(""),  // no PATH
        "--unit furlong " + Quote(dir.path().string()),
        "--up w " + Quote(dir.path().string()),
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
  for (const char* opt : {"--db", "list", "summary", "info", "pose-of",
                          "--version", "KINESPHERE_DB"})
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

// Issue 11: byte-identical content at two paths is flagged: list shows the
// copy group, summary names the copies (issue 19: by group and count, the
// paths with --copies-of).
TEST(Programs, ListAndSummaryFlagCopies) {
  Archive a;
  a.Write("kabuki/hagoromo_again.bvh", Synth(60));  // = noh/hagoromo.bvh
  a.IndexAll();
  const std::int64_t orig = a.IdOf("noh/hagoromo.bvh");
  const std::int64_t copy = a.IdOf("kabuki/hagoromo_again.bvh");
  const std::int64_t group = std::min(orig, copy);
  CommandResult r = Query(a.db(), "list --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  for (const auto& p : ParseJson(r)["performances"]) {
    const std::int64_t id = p["id"].get<std::int64_t>();
    if (id == orig || id == copy) {
      EXPECT_EQ(p["copy_group"], group) << p.dump();
      EXPECT_EQ(p["copy_count"], 1) << p.dump();
    } else {
      EXPECT_TRUE(p["copy_group"].is_null()) << p.dump();
      EXPECT_EQ(p["copy_count"], 0) << p.dump();
    }
  }
  r = Query(a.db(), "list");
  EXPECT_NE(r.out.find("2 of them in 1 copy group"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("1 (group " + std::to_string(group) + ")"),
            std::string::npos)
      << r.out;
  r = Query(a.db(), "list --copies-of noh/hagoromo.bvh --format csv");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_EQ(Lines(r.out).size(), 3u) << r.out;
  EXPECT_NE(r.out.find(a.path("kabuki/hagoromo_again.bvh")), std::string::npos)
      << r.out;
  r = Query(a.db(), "summary " + std::to_string(orig) + " --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  json c = ParseJson(r)["performance"]["copies"];
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0]["id"].get<std::int64_t>(), copy);
  EXPECT_EQ(c[0]["path"], a.path("kabuki/hagoromo_again.bvh"));
  r = Query(a.db(), "summary " + std::to_string(orig));
  EXPECT_NE(r.out.find("the same recording (byte-identical) as performance " +
                       std::to_string(copy)),
            std::string::npos)
      << r.out;
}

// Issue 19, polish: `info PATH` of a missing file said "no performance
// matches" (it looked the path up in the catalog), where pose --file says
// "no such file or directory".
TEST(Programs, RegressionInfoOfAMissingFileSaysSo) {
  Archive a;
  a.IndexAll();
  const std::string missing = a.dir().file("nowhere/take.bvh");
  CommandResult r = Query(a.db(), "info " + Quote(missing));
  EXPECT_EQ(r.exit_code, 2) << Describe(r);
  EXPECT_EQ(r.err, "kinesphere-query: " + missing +
                       ": no such file or directory, and no performance of "
                       "the catalog " +
                       a.db() + " matches it\n")
      << Describe(r);
  // Without a catalog: what pose --file says.
  r = Query(a.dir().file("none.db"), "info " + Quote(missing));
  EXPECT_EQ(r.exit_code, 2) << Describe(r);
  EXPECT_EQ(r.err,
            "kinesphere-query: " + missing + ": no such file or directory\n")
      << Describe(r);
  CommandResult pose =
      Query(a.db(), "pose --file " + Quote(missing) + " --frame 0");
  EXPECT_EQ(pose.err,
            "kinesphere-query: " + missing + ": no such file or directory\n")
      << Describe(pose);
  // A name of the catalog is still found there; an id that is none says so.
  r = Query(a.db(), "info solo.bvh");
  EXPECT_EQ(r.exit_code, 0) << Describe(r);
  r = Query(a.db(), "info 98765");
  EXPECT_EQ(r.exit_code, 2) << Describe(r);
  EXPECT_NE(r.err.find("no performance matches '98765'"), std::string::npos)
      << Describe(r);
}

// Issue 19, polish: an ambiguous name listed every candidate (".bvh" of
// an archive: hundreds of lines).
TEST(Programs, RegressionAnAmbiguousNameListsAScreenful) {
  Archive a;
  for (int i = 0; i < 25; ++i) {
    const std::string folder = "s" + std::to_string(10 + i);
    fs::create_directories(fs::path(a.folder()) / folder);
    a.Write(folder + "/same.bvh", Synth(40 + i));
  }
  a.IndexAll();
  CommandResult r = Query(a.db(), "summary same.bvh");
  EXPECT_EQ(r.exit_code, 2) << Describe(r);
  const std::vector<std::string> lines = Lines(r.err);
  ASSERT_EQ(lines.size(), 22u) << Describe(r);
  EXPECT_EQ(lines[0],
            "kinesphere-query: 'same.bvh' is ambiguous; it matches 25 "
            "performances:");
  EXPECT_NE(lines[1].find(a.path("s10/same.bvh")), std::string::npos)
      << Describe(r);
  EXPECT_EQ(lines.back().rfind("  ... and 5 more (give more of the path", 0),
            0u)
      << Describe(r);
  r = Query(a.db(), "summary s12/same.bvh");
  EXPECT_EQ(r.exit_code, 0) << Describe(r);
}

// Issue 19, polish: `--svg -` wrote a file named "-"; a failed write said
// "cannot write the SVG" and not why.
TEST(Programs, RegressionSvgDashIsStandardOutputAndAFailedWriteSaysWhy) {
  Archive a;
  a.IndexAll();
  const std::string file = a.dir().file("solo.svg");
  for (const std::string& cmd :
       {std::string("summary solo.bvh"),
        std::string("compare noh/hagoromo.bvh solo.bvh")}) {
    CommandResult to_file =
        RunShell("cd " + Quote(a.dir().path().string()) + " && " +
                 Quote(kBin + "/kinesphere-query") + " --db " + Quote(a.db()) +
                 " " + cmd + " --svg " + Quote(file));
    ASSERT_EQ(to_file.exit_code, 0) << Describe(to_file);
    CommandResult dash =
        RunShell("cd " + Quote(a.dir().path().string()) + " && " +
                 Quote(kBin + "/kinesphere-query") + " --db " + Quote(a.db()) +
                 " " + cmd + " --svg -");
    ASSERT_EQ(dash.exit_code, 0) << Describe(dash);
    EXPECT_FALSE(fs::exists(a.dir().path() / "-")) << cmd;
    EXPECT_EQ(dash.out, ReadFile(file)) << cmd;  // only the picture
    std::string why;
    EXPECT_TRUE(testing::WellFormedXml(dash.out, &why)) << cmd << ": " << why;
    CommandResult both =
        RunShell("cd " + Quote(a.dir().path().string()) + " && " +
                 Quote(kBin + "/kinesphere-query") + " --db " + Quote(a.db()) +
                 " " + cmd + " --svg - --format json");
    EXPECT_EQ(both.exit_code, 2) << Describe(both);
    EXPECT_NE(both.err.find("--svg - writes the picture to standard output"),
              std::string::npos)
        << Describe(both);
    const std::string nowhere = a.dir().file("no/such/folder/x.svg");
    CommandResult failed = Query(a.db(), cmd + " --svg " + Quote(nowhere));
    EXPECT_EQ(failed.exit_code, 2) << Describe(failed);
    EXPECT_EQ(failed.err, "kinesphere-query: " + nowhere +
                              ": cannot write the SVG: No such file or "
                              "directory (there is no folder " +
                              a.dir().file("no/such/folder") + ")\n")
        << Describe(failed);
  }
}

// Issue 19, polish: `--where performr=Kanze` (a KEY no take has) listed
// nothing and said nothing of the typo, in list, pose and similar alike.
TEST(Programs, RegressionAWhereKeyNoTakeHasIsSaidWithTheColumns) {
  Archive a;
  WriteFile(a.dir().file("takes/kinesphere.csv"),
            "path,performer,style,tags\n"
            "noh/,Kanze,Noh,solo\n");
  CommandResult r = Index(a.db(), Quote(a.folder()));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  const std::string columns =
      "; the columns are performer, style, tags, and path and format\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"list --where performr=Kanze",
       "kinesphere-query: --where performr=Kanze: no take has a column "
       "'performr' (did you mean 'performer'?)" +
           columns},
      {"list --where piece~x --format json",
       "kinesphere-query: --where piece~x: no take has a column 'piece'" +
           columns},
      {"pose --keyframe 1 --where stlye=Noh",
       "kinesphere-query: --where stlye=Noh: no take has a column 'stlye' "
       "(did you mean 'style'?)" +
           columns},
      {"similar solo.bvh --where pth~noh",
       "kinesphere-query: --where pth~noh: no take has a column 'pth' (did "
       "you mean 'path'?)" +
           columns}};
  for (const auto& [args, message] : cases) {
    r = Query(a.db(), args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << Describe(r);
    EXPECT_EQ(r.err, message) << args << "\n" << Describe(r);
    EXPECT_TRUE(r.out.empty()) << args << "\n" << Describe(r);
  }
  // A column that is there but holds no such value is no error.
  r = Query(a.db(), "list --where style=Kabuki");
  EXPECT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("No performance matches style=Kabuki"),
            std::string::npos)
      << r.out;
  r = Query(a.db(), "list --where path~nowhere --format json");
  EXPECT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_TRUE(ParseJson(r)["performances"].empty());
}

// Issue 19, polish: compare said 3.98 s of a take list and summary gave as
// 4.00 s ((frames - 1) / fps against frames / fps), rates were "60.00" in
// the tables and "60" in the picture, and one take was "1 performances",
// "1 frames".
TEST(Programs, RegressionOneDurationOneRateAndSingulars) {
  Archive a;
  a.IndexAll();
  const std::string take = "240 frames at 60 fps (4.00 s)";
  CommandResult r = Query(a.db(), "summary solo.bvh");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find(take), std::string::npos) << r.out;
  r = Query(a.db(), "compare noh/hagoromo.bvh solo.bvh");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find(take + ", "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("3.98"), std::string::npos) << r.out;
  for (const std::string& target :
       {a.path("solo.bvh"), std::string("solo.bvh")}) {
    r = Query(a.db(), "info " + Quote(target));
    ASSERT_EQ(r.exit_code, 0) << Describe(r);
    EXPECT_NE(r.out.find("240 at 60 fps (4.00 s)"), std::string::npos) << r.out;
  }
  r = Query(a.db(), "list");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  for (const std::string& line : Lines(r.out))
    if (line.find(a.path("solo.bvh")) != std::string::npos)
      EXPECT_TRUE(std::regex_search(line, std::regex(" 240 +60 +4\\.00 ")))
          << line;
  const std::string svg = a.dir().file("solo.svg");
  r = Query(a.db(), "summary solo.bvh --svg " + Quote(svg));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(ReadFile(svg).find(take), std::string::npos);

  // One take of one frame.
  TempDir one;
  std::string bvh = ReadFile(FixturePath("bvh/minimal.bvh"));
  bvh = bvh.substr(0, bvh.find("Frames: 3")) +
        "Frames: 1\nFrame Time: 0.0333333\n0 90 0 0 0 0 0 0 0\n";
  WriteFile(one.file("one.bvh"), bvh);
  const std::string db = one.file("k.db");
  r = Index(db, Quote(one.file("one.bvh")));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  r = Query(db, "list");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_EQ(Lines(r.out).back(), "1 performance") << r.out;
  r = Query(db, "summary one.bvh");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("bvh, 1 frame at 30 fps (0.03 s), 3 body points"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("0 key-frames selected of 0 raw volume extrema"),
            std::string::npos)
      << r.out;
  r = Query(db, "info one.bvh");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("1 at 30 fps (0.03 s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("3 skeleton joints"), std::string::npos) << r.out;
}

// Metadata from a manifest, end to end (issue 11): warnings naming the
// manifest's lines on stderr, list and summary in every format, and the
// --where / --tag filters on list, pose and similar.
TEST(Programs, ManifestMetadataIsListedAndFilters) {
  Archive a;
  WriteFile(a.dir().file("takes/kinesphere.csv"),
            "path,performer,piece,style,tags,notes\n"
            "noh/*.bvh,,,Noh,\n"
            "noh/hagoromo.bvh,\u89b3\u4e16 \u5bff\u592b,Hagoromo,,solo;mask,"
            "\"long, quoted\"\n"
            "kabuki/,Ichikawa,Shakkyo,Kabuki,solo\n"
            "nothing_here.bvh,X,,,\n");
  CommandResult r = Index(a.db(), Quote(a.folder()));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);  // a manifest never fails it
  EXPECT_NE(r.err.find("kinesphere.csv:5: 'nothing_here.bvh' matches no take"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("metadata from 1 manifest: 2 takes described"),
            std::string::npos)
      << r.out;
  const std::int64_t noh = a.IdOf("noh/hagoromo.bvh");
  const std::int64_t kabuki = a.IdOf("kabuki/shakkyo.bvh");

  r = Query(a.db(), "list --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  for (const auto& p : ParseJson(r)["performances"]) {
    if (p["id"] == noh) {
      EXPECT_EQ(p["metadata"]["performer"], "\u89b3\u4e16 \u5bff\u592b");
      EXPECT_EQ(p["metadata"]["tags"], json::array({"solo", "mask"}));
      EXPECT_EQ(p["metadata"]["notes"], "long, quoted");
    } else if (p["id"] != kabuki) {
      EXPECT_TRUE(p["metadata"].empty()) << p.dump();
    }
  }
  r = Query(a.db(), "list --tag solo --where style=noh");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find(a.path("noh/hagoromo.bvh")), std::string::npos);
  EXPECT_EQ(r.out.find(a.path("kabuki/shakkyo.bvh")), std::string::npos);
  EXPECT_NE(r.out.find("Hagoromo"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(style=noh, tag solo)"), std::string::npos) << r.out;
  r = Query(a.db(), "list --where performer~ichi --format csv");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_EQ(r.out,
            "id,path,frames,fps,duration_s,keyframe_count,raw_extrema_count,"
            "unreadable_since,"
            "performer,piece,style,tags\n" +
                std::to_string(kabuki) + "," + a.path("kabuki/shakkyo.bvh") +
                ",240,60.000,4.000,12,12,,Ichikawa,Shakkyo,Kabuki,solo\n");
  r = Query(a.db(), "list --where style=ballet");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("No performance matches style=ballet"),
            std::string::npos);
  r = Query(a.db(), "list --where style");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("KEY=VALUE"), std::string::npos) << r.err;

  r = Query(a.db(), "summary " + std::to_string(noh));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("  piece: Hagoromo\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  tags: solo, mask\n"), std::string::npos) << r.out;
  r = Query(a.db(), "summary " + std::to_string(noh) + " --format json");
  EXPECT_EQ(ParseJson(r)["performance"]["metadata"]["style"], "Noh");
  r = Query(a.db(), "summary " + std::to_string(kabuki) + " --format csv");
  EXPECT_EQ(
      r.out.substr(0, r.out.find('\n')),
      "performance_id,id,frame,time_s,kind,volume_l,area_m2,height_m,"
      "prominence_l,selected,moving_s,coverage,performer,piece,style,tags");
  EXPECT_NE(r.out.find(",Ichikawa,Shakkyo,Kabuki,solo\n"), std::string::npos);

  r = Query(a.db(), "pose --keyframe " +
                        std::to_string(ParseJson(Query(
                            a.db(), "summary " + std::to_string(noh) +
                                        " --format json"))["keyframes"][0]["id"]
                                           .get<std::int64_t>()) +
                        " --tag solo --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  json j = ParseJson(r);
  EXPECT_EQ(j["query"]["filter"], "tag solo");
  EXPECT_EQ(j["query"]["filter_performance_count"], 2);
  ASSERT_EQ(j["results"].size(), 2u);
  for (const auto& m : j["results"])
    EXPECT_TRUE(m["performance"]["id"] == noh ||
                m["performance"]["id"] == kabuki);
  r = Query(a.db(), "similar " + std::to_string(noh) + " --where style=kabuki");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find(a.path("kabuki/shakkyo.bvh")), std::string::npos);
  EXPECT_EQ(r.out.find(a.path("solo.bvh")), std::string::npos) << r.out;
}

// Regression: --metadata, --where and --tag took every following word as
// one more value, so `--metadata m.csv FOLDER` read the folder as a
// manifest and `similar --where k=v PERF` lost its PERF.
TEST(Programs, RegressionMetadataAndFilterOptionsTakeOneValueEach) {
  Archive a;
  const std::string manifest = a.dir().file("extra.csv");
  // (A tags column, so that --tag x names a column some take has.)
  WriteFile(manifest,
            "path,style,tags\n" + a.path("solo.bvh") + ",Solo dance,solo\n");
  CommandResult r =
      Index(a.db(), "--metadata " + Quote(manifest) + " " + Quote(a.folder()));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("indexed 4"), std::string::npos) << r.out;
  r = Query(a.db(), "similar --where style~solo --tag x noh/hagoromo.bvh");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("no searchable performance matches style~solo, tag x"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("score:"), std::string::npos) << r.out;  // no table
  r = Query(a.db(), "pose --file " + Quote(a.path("solo.bvh")) +
                        " --time 1 --where style=ballet");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("no searchable performance matches style=ballet"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("far: beyond"), std::string::npos) << r.out;
  r = Query(a.db(), "similar --where style~solo noh/hagoromo.bvh");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find(a.path("solo.bvh")), std::string::npos) << r.out;
}

TEST(Programs, SimilarEndToEnd) {
  Archive a;
  a.Write("noh/hagoromo_copy.bvh", Synth(60));  // the same recording
  a.IndexAll();
  const std::int64_t id = a.IdOf("noh/hagoromo.bvh");
  CommandResult r =
      Query(a.db(), "similar noh/hagoromo.bvh -n 3 --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  json j = ParseJson(r);
  EXPECT_EQ(j["query"]["performance"]["id"].get<std::int64_t>(), id);
  EXPECT_EQ(j["query"]["performance"]["path"], a.path("noh/hagoromo.bvh"));
  EXPECT_EQ(j["query"]["self_performances"].size(), 2u);  // and its copy
  ASSERT_FALSE(j["results"].empty());
  EXPECT_LE(j["results"].size(), 3u);
  double last = 0;
  for (const auto& res : j["results"]) {
    const std::string path = res["performance"]["path"];
    EXPECT_NE(path, a.path("noh/hagoromo.bvh"));
    EXPECT_NE(path, a.path("noh/hagoromo_copy.bvh"));
    EXPECT_TRUE(res["performance"].contains("id"));
    EXPECT_GE(res["score"].get<double>(), last);
    last = res["score"].get<double>();
    EXPECT_GE(res["vote_count"].get<int>(), 0);
    EXPECT_TRUE(res["far"].is_boolean());
    ASSERT_FALSE(res["matched_keyframes"].empty());
    for (const auto& m : res["matched_keyframes"]) {
      EXPECT_TRUE(m.contains("query_frame"));
      EXPECT_TRUE(m.contains("frame"));
      EXPECT_GE(m["distance"].get<double>(), 0.0);
    }
  }
  // A file gives the same ranking as its performance.
  CommandResult f =
      Query(a.db(), "similar --file " + Quote(a.path("noh/hagoromo.bvh")) +
                        " -n 3 --format json");
  ASSERT_EQ(f.exit_code, 0) << Describe(f);
  json jf = ParseJson(f);
  EXPECT_EQ(jf["query"]["file"], a.path("noh/hagoromo.bvh"));
  ASSERT_EQ(jf["results"].size(), j["results"].size());
  for (std::size_t i = 0; i < j["results"].size(); ++i)
    EXPECT_EQ(jf["results"][i]["performance"]["id"],
              j["results"][i]["performance"]["id"]);
  CommandResult csv =
      Query(a.db(), "similar " + std::to_string(id) + " --format csv");
  ASSERT_EQ(csv.exit_code, 0) << Describe(csv);
  EXPECT_EQ(Lines(csv.out)[0],
            "rank,performance_id,path,score,votes,far,matched_keyframes,"
            "movement_score");
  CommandResult table = Query(a.db(), "similar " + std::to_string(id));
  ASSERT_EQ(table.exit_code, 0) << Describe(table);
  EXPECT_NE(table.out.find("score"), std::string::npos) << table.out;
  // Bad input: exit 2 and one clear line.
  r = Query(a.db(), "similar no_such_take.bvh");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no performance matches"), std::string::npos)
      << Describe(r);
  r = Query(a.db(), "similar");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("give exactly one query"), std::string::npos)
      << Describe(r);
  r = Query(a.db(), "similar " + std::to_string(id) + " -n 0");
  EXPECT_EQ(r.exit_code, 2) << Describe(r);
}

TEST(Programs, PoseQueryEndToEnd) {
  Archive a;
  a.IndexAll();
  CommandResult r =
      Query(a.db(), "pose --file " + Quote(a.path("noh/hagoromo.bvh")) +
                        " --frame 15 -n 2 --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  json j = ParseJson(r);
  ASSERT_EQ(j["results"].size(), 2u);
  for (const auto& res : j["results"]) {
    EXPECT_TRUE(res["performance"].contains("id"));
    EXPECT_TRUE(res["performance"].contains("path"));
    EXPECT_TRUE(res["keyframe"].contains("frame"));
    EXPECT_TRUE(res["keyframe"].contains("time_s"));
    EXPECT_GE(res["distance"].get<double>(), 0.0);
    EXPECT_GE(res["match_count"].get<int>(), 0);
  }
  // A catalog this small is scanned exactly: no index is built or saved.
  EXPECT_TRUE(j["query"]["exact"].get<bool>()) << r.out;
  EXPECT_EQ(j["query"]["form"], "context");
  EXPECT_EQ(r.err.find("pose index rebuilt"), std::string::npos) << Describe(r);
  r = Query(a.db(), "pose --file " + Quote(a.path("noh/hagoromo.bvh")) +
                        " --time 0.25 --exclude-self --mirror");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_EQ(r.err.find("rebuilt"), std::string::npos) << Describe(r);
  // The first line names the query; no result row may.
  EXPECT_EQ(r.out.find(a.path("noh/hagoromo.bvh"), r.out.find('\n')),
            std::string::npos)
      << "--exclude-self kept the query's performance:\n"
      << r.out;
  r = Query(a.db(), "pose --keyframe 1 --format csv");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_EQ(Lines(r.out)[0],
            "rank,performance_id,path,keyframe_id,frame,time_s,distance,"
            "mirrored,far,match_count");
  // Bad input: exit 2 and one clear line.
  r = Query(a.db(), "pose --keyframe 424242");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no key-frame with id 424242"), std::string::npos)
      << Describe(r);
  r = Query(a.db(),
            "pose --file " + Quote(a.path("solo.bvh")) + " --frame 100000");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("out of range"), std::string::npos) << Describe(r);
  r = Query(a.db(), "pose --file " +
                        Quote(FixturePath("bvh/errors/error_inf.bvh")) +
                        " --frame 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("error_inf.bvh:14:5:"), std::string::npos)
      << Describe(r);
  r = Query(a.db(), "pose --frame 3");
  EXPECT_EQ(r.exit_code, 2) << Describe(r);
}

TEST(Programs, SummarySvgHasOneMarkerAndFigurePerKeyframe) {
  Archive a;
  a.IndexAll();
  const std::string svg = a.dir().file("h.svg");
  CommandResult r =
      Query(a.db(), "summary hagoromo.bvh --format json --svg " + Quote(svg));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  const std::size_t keyframes = ParseJson(r)["keyframes"].size();
  ASSERT_GT(keyframes, 0u);
  const std::string text = testing::ReadFile(svg);
  auto count = [&](const std::string& needle) {
    std::size_t n = 0;
    for (std::size_t at = text.find(needle); at != std::string::npos;
         at = text.find(needle, at + 1))
      ++n;
    return n;
  };
  EXPECT_EQ(count("class=\"kf-marker "), keyframes);
  EXPECT_EQ(count("class=\"figure "), keyframes);
  EXPECT_EQ(text.rfind("</svg>"), text.size() - 7)
      << text.substr(text.size() - 40);
  r = Query(a.db(), "summary hagoromo.bvh --svg /nonexistent/dir/x.svg");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent/dir/x.svg: cannot write"),
            std::string::npos)
      << Describe(r);
}

// The C3D and TRC files of ../shared/mocap: frames, rate and markers as
// SOURCES.md lists them (where only fewer frames are in the file, as the
// reader's notes explain).
TEST(Programs, RealMarkerFilesSummaries) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  TempDir dir;
  const std::string db = dir.file("m.db");
  CommandResult r =
      Index(db, Quote(shared + "/c3dio") + " " + Quote(shared + "/ammr") + " " +
                    Quote(shared + "/pyomeca"));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  struct Want {
    const char* file;
    int frames;
    double fps;
    int points;
  };
  const Want want[] = {
      {"2014001_C1_01.c3d", 387, 100, 52},
      {"2014001_ST.c3d", 1, 100, 52},
      {"Eb015pi.c3d", 450, 50, 26},
      {"Eb015vi.c3d", 450, 50, 26},
      {"Eb015si.c3d", 450, 50, 26},
      {"dec_real.c3d", 89, 50, 36},
      {"sgi_int.c3d", 89, 50, 36},
      {"gait-raw.c3d", 142, 50, 27},
      {"MACsample.c3d", 180, 60, 33},
      {"evart.c3d", 243, 60, 22},
      {"Dance.c3d", 499, 65.053, 40},
      {"giant.c3d", 355, 50, 29},
      {"phasespace_sample.c3d", 701, 30, 40},
      {"BKINtechnologies.c3d", 5065, 1000, 2},
      {"MotionMonitorC3D.c3d", 840, 140, 8},
      {"Facial-Sing.c3d", 3000, 100, 38},
      {"sample_34/Basketball.c3d", 774, 120, 64},
      {"ART-Human_real.c3d", 966, 60, 63},
      {"markers_analogs.c3d", 580, 100, 51},
      {"markers.trc", 93, 100, 51},
  };
  for (const Want& w : want) {
    CommandResult s =
        Query(db, std::string("summary ") + Quote(w.file) + " --format json");
    ASSERT_EQ(s.exit_code, 0) << w.file << "\n" << Describe(s);
    json p = ParseJson(s)["performance"];
    EXPECT_EQ(p["frames"].get<int>(), w.frames) << w.file;
    EXPECT_NEAR(p["fps"].get<double>(), w.fps, 0.01) << w.file;
    EXPECT_EQ(p["point_count"].get<int>(), w.points) << w.file;
  }
}

TEST(Programs, VersionOnEveryProgram) {
  for (const char* program : {"kinesphere-index", "kinesphere-query"}) {
    CommandResult r = RunProgram(program, "--version");
    EXPECT_EQ(r.exit_code, 0) << program << "\n" << Describe(r);
    EXPECT_EQ(r.out + r.err,
              std::string(program) + " " + std::string(Version()) + "\n")
        << Describe(r);
  }
  EXPECT_FALSE(Version().empty());
}

// "kinesphere-query help" said "A subcommand is required".
TEST(Programs, RegressionAnUnknownSubcommandIsNamed) {
  TempDir dir;
  for (const std::string args :
       {"help", "--db x.db frobnicate --format json"}) {
    CommandResult r = RunProgram("kinesphere-query", args);
    EXPECT_EQ(r.exit_code, 2) << Describe(r);
    const std::string word = args == "help" ? "help" : "frobnicate";
    EXPECT_NE(r.err.find("unknown subcommand '" + word + "'"),
              std::string::npos)
        << Describe(r);
    EXPECT_NE(r.err.find("summary"), std::string::npos) << Describe(r);
  }
  // No word at all still says a subcommand is needed.
  CommandResult r = RunProgram("kinesphere-query", "--db x.db");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.find("unknown subcommand"), std::string::npos) << Describe(r);
}

// CLI11's own range text was 392 characters long.
TEST(Programs, RegressionCountAndRadiusGetShortMessages) {
  Archive a;
  a.IndexAll();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"pose --keyframe 1 -n 0",
       "kinesphere-query: -n: must be between 1 and 1000"},
      {"similar 1 -n 0", "kinesphere-query: -n: must be between 1 and 1000"},
      {"similar 1 -n 2x", "kinesphere-query: -n: '2x' is not a whole number"},
      {"pose --keyframe 1 --radius -1",
       "kinesphere-query: --radius: must be a distance from 0 to below 1e9"},
      // Regression (issue 24.8): a number too large for an id was read as
      // the largest one (9223372036854775807), and named as such.
      {"pose --keyframe 99999999999999999999",
       "kinesphere-query: --keyframe: '99999999999999999999' is not an id (a "
       "whole number, 1 or more)"}};
  for (const auto& [args, message] : cases) {
    CommandResult r = Query(a.db(), args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << Describe(r);
    EXPECT_EQ(Lines(r.err).at(0), message) << args << "\n" << Describe(r);
    EXPECT_LT(r.err.size(), 100u) << args << "\n" << Describe(r);
  }
}

// Issue 19, polish: CLI11's own messages ("Could not convert: --keyframe =
// abc", then "Run with --help for more information.") had neither the
// program's name nor its voice; a misspelt subcommand named no other.
TEST(Programs, RegressionParseErrorsInTheProgramsVoice) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"pose --keyframe abc",
       "kinesphere-query: --keyframe: 'abc' is not an id (a whole number, 1 "
       "or more)\n"},
      {"list --format xml",
       "kinesphere-query: --format: 'xml' is not one of table, json, csv\n"},
      {"summary 3 --svg x.svg --max x",
       "kinesphere-query: --max: 'x' is not a whole number\n"},
      {"compare 1 2 --window -1",
       "kinesphere-query: --window: must be above 0\n"},
      {"summary",
       "kinesphere-query: summary: PERF is required "
       "(kinesphere-query summary --help)\n"},
      {"phrase 3 --to 4",
       "kinesphere-query: phrase: --from is required "
       "(kinesphere-query phrase --help)\n"},
      {"lst",
       "kinesphere-query: unknown subcommand 'lst' (did you mean "
       "'list'? one of: list, summary, pose, similar, phrase, compare, curve, "
       "info, pose-of; kinesphere-query --help describes them)\n"},
      {"list --formt json",
       "kinesphere-query: list: unknown option '--formt' (did you mean "
       "'--format'? kinesphere-query list --help lists the options)\n"}};
  for (const auto& [args, message] : cases) {
    CommandResult r = Query(db, args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << Describe(r);
    EXPECT_EQ(r.err, message) << args << "\n" << Describe(r);
    EXPECT_TRUE(r.out.empty()) << args << "\n" << Describe(r);
  }
  EXPECT_FALSE(fs::exists(db));
}

TEST(Programs, DbAfterTheSubcommandAndFromTheEnvironment) {
  Archive a;
  a.IndexAll();
  CommandResult before = Query(a.db(), "list --format csv");
  ASSERT_EQ(before.exit_code, 0) << Describe(before);
  CommandResult after = RunProgram(
      "kinesphere-query", "list --db " + Quote(a.db()) + " --format csv");
  ASSERT_EQ(after.exit_code, 0) << Describe(after);
  EXPECT_EQ(after.out, before.out);
  CommandResult env =
      RunShell("cd " + Quote(a.dir().path().string()) +
               " && KINESPHERE_DB=" + Quote(a.db()) + " " +
               Quote(kBin + "/kinesphere-query") + " list --format csv");
  ASSERT_EQ(env.exit_code, 0) << Describe(env);
  EXPECT_EQ(env.out, before.out);
  // --db wins over the environment.
  CommandResult both = RunShell("KINESPHERE_DB=/nonexistent/k.db " +
                                Quote(kBin + "/kinesphere-query") + " --db " +
                                Quote(a.db()) + " list --format csv");
  ASSERT_EQ(both.exit_code, 0) << Describe(both);
  EXPECT_EQ(both.out, before.out);
  // The indexer reads it too.
  const std::string other = a.dir().file("env.db");
  CommandResult index =
      RunShell("KINESPHERE_DB=" + Quote(other) + " " +
               Quote(kBin + "/kinesphere-index") + " " + Quote(a.folder()));
  ASSERT_EQ(index.exit_code, 0) << Describe(index);
  EXPECT_TRUE(fs::exists(other));
}

TEST(Programs, InfoOfAFileNeedsNoCatalog) {
  TempDir dir;
  const std::string take = dir.file("take.bvh");
  WriteFile(take, SynthesizeBvh(Synth(60)));
  const std::string db = dir.file("absent.db");
  CommandResult r = Query(db, "info " + Quote(take) + " --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_FALSE(fs::exists(db)) << "info of a file opened or made a catalog";
  json j = ParseJson(r);
  EXPECT_EQ(j["source"], "file");
  EXPECT_EQ(j["format"], "bvh");
  EXPECT_EQ(j["frames"].get<int>(), 240);
  EXPECT_NEAR(j["fps"].get<double>(), 60, 1e-9);
  EXPECT_EQ(j["unit_source"], "inferred");
  EXPECT_NE(j["unit_why"].get<std::string>().find("performer"),
            std::string::npos)
      << j["unit_why"];
  ASSERT_TRUE(j["up_why"].is_string());
  EXPECT_EQ(j["up"], "y");
  ASSERT_TRUE(j["performer_height_m"].is_number());
  EXPECT_GT(j["performer_height_m"].get<double>(), 1.0);
  EXPECT_LT(j["performer_height_m"].get<double>(), 2.2);
  ASSERT_GT(j["point_count"].get<int>(), 10);
  ASSERT_EQ(j["points"].size(), j["point_count"].get<std::size_t>());
  EXPECT_TRUE(j["points"][0]["parent"].is_null());  // the root
  EXPECT_TRUE(j["points"][1]["parent"].is_string());
  ASSERT_TRUE(j["mapping"].is_object()) << j;
  EXPECT_EQ(j["mapping"]["source"], "skeleton");
  EXPECT_EQ(j["mapping"]["joints"].size(), 18u);
  EXPECT_TRUE(j["descriptor_note"].is_null());
  EXPECT_GT(j["keyframe_count"].get<int>(), 0);
  EXPECT_EQ(j["descriptor_count"], j["keyframe_count"]);

  // A forced unit is kept, with why, and an implausible one warned about.
  r = Query(db, "info " + Quote(take) + " --unit mm --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  j = ParseJson(r);
  EXPECT_EQ(j["unit"], "mm");
  EXPECT_EQ(j["unit_source"], "user");
  ASSERT_EQ(j["warnings"].size(), 1u) << j["warnings"];
  EXPECT_NE(j["warnings"][0].get<std::string>().find("with --unit mm"),
            std::string::npos);

  r = Query(db, "info " + Quote(take));
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  for (const char* want :
       {"format:", "unit:", "up:", "canonical body", "pelvis", "parent"})
    EXPECT_NE(r.out.find(want), std::string::npos) << want << "\n" << r.out;
  r = Query(db, "info " + Quote(take) + " --format csv");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_EQ(Lines(r.out)[0], "index,name,parent,canonical");
  EXPECT_EQ(Lines(r.out).size(), 1 + j["point_count"].get<std::size_t>());

  // A file that cannot be read is its error, with the place.
  r = Query(db, "info " + Quote(FixturePath("bvh/errors/error_inf.bvh")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("error_inf.bvh:14:5:"), std::string::npos)
      << Describe(r);
  EXPECT_FALSE(fs::exists(db));
}

TEST(Programs, InfoSaysWhyThereAreNoDescriptors) {
  TempDir dir;
  const std::string trc = dir.file("three.trc");
  fs::copy_file(FixturePath("trc/three_markers_tab.trc"), trc);
  CommandResult r =
      RunProgram("kinesphere-query", "info " + Quote(trc) + " --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  json j = ParseJson(r);
  EXPECT_TRUE(j["mapping"].is_null());
  EXPECT_NE(j["mapping_error"].get<std::string>().find("canonical body"),
            std::string::npos);
  EXPECT_EQ(j["descriptor_count"].get<int>(), 0);
  EXPECT_NE(j["descriptor_note"].get<std::string>().find("canonical body"),
            std::string::npos)
      << j;
  EXPECT_EQ(j["unit_source"], "file");
  // The same from the catalog, and summary says it too.
  const std::string db = dir.file("k.db");
  ASSERT_EQ(Index(db, Quote(trc)).exit_code, 0);
  r = Query(db, "info three.trc --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  json c = ParseJson(r);
  EXPECT_EQ(c["source"], "catalog");
  EXPECT_EQ(c["descriptor_note"], j["descriptor_note"]);
  EXPECT_EQ(c["points"], j["points"]);
  EXPECT_EQ(c["unit"], j["unit"]);
  r = Query(db, "summary three.trc");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_NE(r.out.find("no pose descriptors"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("canonical body"), std::string::npos) << r.out;
  r = Query(db, "summary three.trc --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  EXPECT_EQ(ParseJson(r)["performance"]["descriptor_note"],
            j["descriptor_note"]);
  r = Query(db, "info " + Quote(dir.path().string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is a folder"), std::string::npos) << Describe(r);
  // An unknown PERF that is no file either: the catalog's answer.
  r = Query(db, "info nothing_like_this.bvh");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nothing_like_this.bvh"), std::string::npos)
      << Describe(r);
}

TEST(Programs, InfoOfAPerformanceMatchesInfoOfItsFile) {
  Archive a;
  a.IndexAll();
  CommandResult f = Query(
      a.db(), "info " + Quote(a.path("noh/hagoromo.bvh")) + " --format json");
  ASSERT_EQ(f.exit_code, 0) << Describe(f);
  const std::int64_t id = a.IdOf("noh/hagoromo.bvh");
  CommandResult c =
      Query(a.db(), "info " + std::to_string(id) + " --format json");
  ASSERT_EQ(c.exit_code, 0) << Describe(c);
  json jf = ParseJson(f), jc = ParseJson(c);
  EXPECT_EQ(jc["source"], "catalog");
  EXPECT_EQ(jc["id"].get<std::int64_t>(), id);
  for (const char* key :
       {"path", "format", "frames", "points", "mapping", "keyframe_count",
        "raw_extrema_count", "descriptor_count"})
    EXPECT_EQ(jc[key], jf[key]) << key;
  EXPECT_EQ(jc["unit"], jf["unit"]);
  EXPECT_EQ(jc["unit_source"], jf["unit_source"]);
  EXPECT_NEAR(jc["performer_height_m"].get<double>(),
              jf["performer_height_m"].get<double>(), 0.1);

  // A name means one thing in every command: `list` had "keyframes" as a
  // count where `summary` has an array.
  CommandResult sm =
      Query(a.db(), "summary " + std::to_string(id) + " --format json");
  CommandResult ls = Query(a.db(), "list --format json");
  ASSERT_EQ(sm.exit_code, 0) << Describe(sm);
  ASSERT_EQ(ls.exit_code, 0) << Describe(ls);
  const json summary = ParseJson(sm), list = ParseJson(ls);
  std::vector<const json*> docs = {&jc, &summary, &summary["performance"],
                                   &list["performances"][0]};
  for (const json* x : docs)
    for (const json* y : docs)
      for (auto it = x->begin(); it != x->end(); ++it)
        if (y->contains(it.key()) && !it.value().is_null() &&
            !(*y)[it.key()].is_null()) {
          const json& other = (*y)[it.key()];
          EXPECT_EQ(it.value().is_number(), other.is_number()) << it.key();
          EXPECT_EQ(it.value().is_array(), other.is_array()) << it.key();
          EXPECT_EQ(it.value().is_object(), other.is_object()) << it.key();
        }
  for (const json* x : docs)
    for (auto it = x->begin(); it != x->end(); ++it)
      if (it.value().is_number_integer() && it.key() != "id" &&
          it.key() != "frames" && it.key() != "frames_with_gaps")
        EXPECT_NE(it.key().find("_count"), std::string::npos)
            << it.key() << " is a count not named *_count";
}

// Export a key pose, search with it: the same key-frame at distance 0. The
// noisy take's key poses all differ (0.5 degree noise), so the key-frame
// found is the one exported, not one of its repeats.
TEST(Programs, PoseOfRoundTripsThroughPoseJsonAtDistanceZero) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  fs::create_directories(dir.path() / "takes");
  fs::copy_file(FixturePath("generated/arms_wave_noisy_120fps.bvh"),
                dir.path() / "takes" / "noisy.bvh");
  WriteFile(dir.file("takes/synth.bvh"), SynthesizeBvh(Synth(60)));
  ASSERT_EQ(Index(db, Quote(dir.file("takes"))).exit_code, 0);
  CommandResult s = Query(db, "summary noisy.bvh --format json");
  ASSERT_EQ(s.exit_code, 0) << Describe(s);
  const json kfs = ParseJson(s)["keyframes"];
  ASSERT_GE(kfs.size(), 4u);
  for (const auto& k : kfs) {
    const std::int64_t kf = k["id"].get<std::int64_t>();
    CommandResult e = Query(db, "pose-of " + std::to_string(kf));
    ASSERT_EQ(e.exit_code, 0) << Describe(e);
    json pose = ParseJson(e);
    EXPECT_EQ(Keys(pose), (std::set<std::string>{"unit", "up", "joints"}));
    EXPECT_EQ(pose["unit"], "m");
    EXPECT_EQ(pose["up"], "y");
    ASSERT_TRUE(pose["joints"].is_object());
    EXPECT_GT(pose["joints"].size(), 10u);
    const std::string file = dir.file("pose_" + std::to_string(kf) + ".json");
    WriteFile(file, e.out);
    CommandResult q =
        Query(db, "pose --pose-json " + Quote(file) + " -n 2 --format json");
    ASSERT_EQ(q.exit_code, 0) << Describe(q);
    json j = ParseJson(q);
    EXPECT_EQ(j["query"]["form"], "single");
    ASSERT_EQ(j["results"].size(), 2u);
    EXPECT_EQ(j["results"][0]["keyframe"]["id"].get<std::int64_t>(), kf)
        << q.out;
    // Distance 0 but for the catalog's quantization of the stored points
    // and descriptors (blob_codec.h): a few 1e-4.
    EXPECT_NEAR(j["results"][0]["distance"].get<double>(), 0.0, 1e-3) << q.out;
  }
  CommandResult csv = Query(db, "pose-of 1 --format csv");
  ASSERT_EQ(csv.exit_code, 0) << Describe(csv);
  EXPECT_EQ(Lines(csv.out)[0], "name,x_m,y_m,z_m");
  CommandResult bad = Query(db, "pose-of 424242");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("424242"), std::string::npos) << Describe(bad);
}

TEST(Programs, RealDataInfoOfABandaiTake) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  const std::string take = shared + "/bandai1/dataset-1_bow_active_001.bvh";
  if (!fs::exists(take)) GTEST_SKIP() << take << " is absent";
  CommandResult r =
      RunProgram("kinesphere-query", "info " + Quote(take) + " --format json");
  ASSERT_EQ(r.exit_code, 0) << Describe(r);
  json j = ParseJson(r);
  // Its static reference root is a note, not a warning.
  ASSERT_EQ(j["notes"].size(), 1u) << j["notes"];
  EXPECT_NE(j["notes"][0].get<std::string>().find("joint_Root"),
            std::string::npos);
  for (const auto& w : j["warnings"])
    EXPECT_EQ(w.get<std::string>().find("reference root"), std::string::npos);
  EXPECT_EQ(j["mapping"]["source"], "skeleton");
  EXPECT_GT(j["descriptor_count"].get<int>(), 0);
}

}  // namespace
}  // namespace kinesphere
