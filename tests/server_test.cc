// Tests of kinesphere::Server (src/serve/server.cc, src/serve/pages.cc):
// every page and API on an ephemeral loopback port, the JSON against
// kinesphere-query's, escaping, errors, the index following the catalog,
// read-only-ness, and (when Chromium is installed) the rendered pages.
// Set KINESPHERE_SCREENSHOT_DIR to keep the browser's screenshots.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/serve.h"
#include "loopback_http.h"
#include "serve_process.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using testing::Quote;
using testing::RunProgram;
using testing::TempDir;

constexpr const char* kHostile = "<script>alert(1)</script>.bvh";

// Synthetic takes, one of them under a file name that is HTML (its '/'
// makes a folder "<script>alert(1)<" holding "script>.bvh").
struct Archive {
  TempDir dir;
  std::string db;
  std::string hostile_path;
  Archive() {
    fs::create_directories(dir.path() / "takes" / "<script>alert(1)<");
    for (int i = 0; i < 4; ++i) {
      synth::SynthOptions o;
      o.frames = 240;
      o.period_frames = 40 + 20 * i;
      const std::string name =
          i == 3 ? std::string(kHostile) : "take" + std::to_string(i) + ".bvh";
      testing::WriteFile(dir.file("takes/" + name), synth::SynthesizeBvh(o));
      if (i == 3) hostile_path = dir.file("takes/" + name);
    }
    db = dir.file("a.db");
    Index(dir.file("takes"));
  }
  void Index(const std::string& path) {
    IngestOptions io;
    io.db_path = db;
    io.paths = {path};
    io.jobs = 1;
    Result<IngestReport> r = Ingest(io);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->failed, 0);
  }
  std::vector<PerformanceRecord> List() {
    auto c = Catalog::Open(db, false);
    EXPECT_TRUE(c.ok()) << c.status().message();
    auto l = (*c)->List();
    EXPECT_TRUE(l.ok());
    return *l;
  }
  std::int64_t SomeKeyframe(std::int64_t perf) {
    auto c = Catalog::Open(db, false);
    auto k = (*c)->Keyframes(perf, true);
    EXPECT_TRUE(k.ok() && !k->empty());
    return k->empty() ? 0 : (*k)[k->size() / 2].id;
  }
};

std::unique_ptr<Server> StartWith(ServeOptions o) {
  o.port = 0;  // ephemeral
  Result<std::unique_ptr<Server>> s = Server::Start(o);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? std::move(s).value() : nullptr;
}

std::unique_ptr<Server> StartOn(const std::string& db, int threads = 4) {
  ServeOptions o;
  o.db_path = db;
  o.port = 0;  // ephemeral
  o.threads = threads;
  Result<std::unique_ptr<Server>> s = Server::Start(o);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? std::move(s).value() : nullptr;
}

struct Got {
  int status = -1;
  std::string body, type;
};

Got Get(const Server& s, const std::string& target,
        const testing::Headers& headers = {}) {
  const testing::HttpReply r = testing::HttpGet(s.port(), target, headers);
  Got g;
  g.status = r.status;
  g.body = r.body;
  g.type = r.Header("content-type");
  return g;
}

// A page without the one script it may hold, the server's own player
// (issue 23: `<script src="../static/player.js" defer></script>`).
std::string WithoutOwnScript(const std::string& html) {
  static const std::regex own(
      "<script src=\"(\\.\\./)*static/(player|picker|pose_loop)\\.js\" "
      "defer></script>");
  return std::regex_replace(html, own, "");
}

// An API target and the kinesphere-query arguments (after --db) whose
// output it must equal, byte for byte.
struct ApiAndCommand {
  std::string target, args;
};
void ExpectTheCommandsJson(const Server& s, const std::string& db,
                           const std::vector<ApiAndCommand>& pairs) {
  for (const ApiAndCommand& p : pairs) {
    const testing::CommandResult cli =
        RunProgram("kinesphere-query", db + p.args);
    ASSERT_EQ(cli.exit_code, 0) << p.args << ": " << cli.err;
    const Got g = Get(s, p.target);
    ASSERT_EQ(g.status, 200) << p.target << ": " << g.body;
    EXPECT_EQ(g.body, cli.out) << p.target << " vs " << p.args;
  }
}

TEST(Server, EveryPageAndApiAnswers) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const auto perfs = a.List();
  ASSERT_EQ(perfs.size(), 4u);
  const std::string id = std::to_string(perfs[0].id);
  const std::string kf = std::to_string(a.SomeKeyframe(perfs[0].id));
  struct Page {
    std::string target, type, must_contain;
  };
  const std::vector<Page> pages = {
      {"/", "text/html", "class=\"performance\""},
      {"/?sort=duration&desc=1&q=take", "text/html", "take1.bvh"},
      {"/performances/" + id, "text/html", "class=\"figure "},
      {"/performances/" + id + "?max=2", "text/html", "class=\"keyframe\""},
      {"/keyframes/" + kf + "/similar", "text/html", "class=\"pose-figure"},
      {"/keyframes/" + kf + "/similar?n=2&mirror=1&exclude_self=on",
       "text/html", "class=\"result"},
      {"/performances/" + id + "/similar", "text/html",
       "class=\"similar-performance"},
      {"/api/performances", "application/json", "\"performances\""},
      {"/api/performances/" + id, "application/json", "\"keyframes\""},
      // Every raw extremum with its flag (of these noiseless waves every
      // extremum is a key-frame: the selection covers every movement).
      {"/api/performances/" + id + "?all=1", "application/json",
       "\"selected\": true"},
      {"/compare", "text/html", "<select name=\"b\""},
      {"/compare?a=" + id, "text/html", "selected"},
      {"/compare?a=" + id + "&b=" + std::to_string(perfs[1].id), "text/html",
       "class=\"pair\""},
      {"/api/compare?a=" + id + "&b=" + std::to_string(perfs[1].id),
       "application/json", "\"alignment\""},
      {"/api/performances/" + id + "/svg", "image/svg+xml", "<svg"},
      {"/api/performances/" + id + "/curve", "application/json",
       "\"volume_l\""},
      {"/api/keyframes/" + kf + "/similar", "application/json", "\"results\""},
      {"/api/performances/" + id + "/similar", "application/json", "\"score\""},
  };
  for (const Page& p : pages) {
    const Got g = Get(*s, p.target);
    EXPECT_EQ(g.status, 200) << p.target << ": " << g.body;
    EXPECT_EQ(g.type.rfind(p.type, 0), 0u) << p.target << ": " << g.type;
    EXPECT_NE(g.body.find(p.must_contain), std::string::npos) << p.target;
  }
  // The filter keeps only what matches.
  const Got filtered = Get(*s, "/?q=take2");
  EXPECT_NE(filtered.body.find("take2.bvh"), std::string::npos);
  EXPECT_EQ(filtered.body.find("take1.bvh"), std::string::npos);
}

TEST(Server, ApiJsonIsTheQueryCommandsJson) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const auto perfs = a.List();
  const std::string id = std::to_string(perfs[1].id);
  const std::string kf = std::to_string(a.SomeKeyframe(perfs[1].id));
  const std::string db = "--db " + Quote(a.db) + " ";
  const std::string svg = a.dir.file("cli.svg");
  const std::vector<ApiAndCommand> pairs = {
      {"/api/performances", "list --format json"},
      {"/api/performances/" + id, "summary " + id + " --format json"},
      {"/api/performances/" + id + "?all=1",
       "summary " + id + " --all --format json"},
      {"/api/keyframes/" + kf + "/similar",
       "pose --keyframe " + kf + " --format json"},
      {"/api/keyframes/" + kf + "/similar?n=3&mirror=1&exclude_self=1",
       "pose --keyframe " + kf + " -n 3 --mirror --exclude-self --format json"},
      {"/api/performances/" + id + "/similar?n=2",
       "similar " + id + " -n 2 --format json"},
      {"/api/compare?a=" + id + "&b=" + std::to_string(perfs[2].id),
       "compare " + id + " " + std::to_string(perfs[2].id) + " --format json"},
      {"/api/performances/" + id + "/curve", "curve " + id + " --format json"},
  };
  ExpectTheCommandsJson(*s, db, pairs);
  const testing::CommandResult cli =
      RunProgram("kinesphere-query",
                 db + "summary " + id + " --svg " + Quote(svg) + " --max 3");
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  EXPECT_EQ(Get(*s, "/api/performances/" + id + "/svg?max=3").body,
            testing::ReadFile(svg));
}

// ?where= and ?tag= are the CLI's --where and --tag: the same documents,
// and a malformed term is a 400 saying what is expected.
TEST(Server, FilteredApiIsTheFilteredQueryCommands) {
  Archive a;
  testing::WriteFile(a.dir.file("takes/kinesphere.csv"),
                     "path,style,tags\n"
                     "take0.bvh,Noh,solo;mask\n"
                     "take1.bvh,Noh,solo\n"
                     "take2.bvh,folk,group\n");
  a.Index(a.dir.file("takes"));  // reads the manifest
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const auto perfs = a.List();
  const std::string id = std::to_string(perfs[0].id);
  const std::string kf = std::to_string(a.SomeKeyframe(perfs[0].id));
  const std::string db = "--db " + Quote(a.db) + " ";
  const std::vector<ApiAndCommand> pairs = {
      {"/api/performances?where=style=Noh",
       "list --where style=Noh --format json"},
      {"/api/performances?tag=solo&tag=mask",
       "list --tag solo --tag mask --format json"},
      {"/api/performances?where=style~o&where=path~take2",
       "list --where style~o --where path~take2 --format json"},
      {"/api/keyframes/" + kf + "/similar?tag=solo&n=3",
       "pose --keyframe " + kf + " --tag solo -n 3 --format json"},
      {"/api/performances/" + id + "/similar?where=style=Noh&n=2",
       "similar " + id + " --where style=Noh -n 2 --format json"},
  };
  ExpectTheCommandsJson(*s, db, pairs);
  EXPECT_NE(Get(*s, "/api/performances?where=style=Noh").body,
            Get(*s, "/api/performances").body);
  // As a browser's form sends them ('=' encoded).
  EXPECT_EQ(Get(*s, "/api/performances?where=style%3DNoh").body,
            Get(*s, "/api/performances?where=style=Noh").body);
  // The pages take them too, say so, and keep them in their form and links.
  for (const std::string page :
       {"/keyframes/" + kf + "/similar?tag=solo&where=style~n",
        "/performances/" + id + "/similar?tag=solo&where=style~n"}) {
    const Got g = Get(*s, page);
    ASSERT_EQ(g.status, 200) << page;
    EXPECT_NE(g.body.find("only the performances that match"),
              std::string::npos)
        << page;
    EXPECT_NE(
        g.body.find("<input type=\"hidden\" name=\"tag\" value=\"solo\">"),
        std::string::npos)
        << page;
    EXPECT_NE(g.body.find("&amp;where=style~n&amp;tag=solo"), std::string::npos)
        << page;
  }
  // A KEY no take has: the commands' error, as a 400.
  for (const std::string& t : std::vector<std::string>{
           "/api/keyframes/" + kf + "/similar?where=stlye=Noh",
           "/api/performances/" + id + "/similar?where=stlye=Noh"}) {
    const Got typo = Get(*s, t);
    EXPECT_EQ(typo.status, 400) << t << ": " << typo.body;
    EXPECT_NE(typo.body.find("where=stlye=Noh: no take has a column 'stlye'"),
              std::string::npos)
        << typo.body;
  }
  const Got bad = Get(*s, "/api/performances?where=style");
  EXPECT_EQ(bad.status, 400);
  EXPECT_NE(bad.body.find("KEY=VALUE"), std::string::npos) << bad.body;
  std::string many = "/api/performances?tag=a";
  for (int i = 0; i < 40; ++i) many += "&tag=a";
  EXPECT_EQ(Get(*s, many).status, 400);
}

TEST(Server, AFileNamedLikeAScriptShowsAsText) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  std::int64_t hostile = 0;
  for (const auto& p : a.List())
    if (p.path == a.hostile_path) hostile = p.id;
  ASSERT_NE(hostile, 0) << "the hostile take was not indexed";
  const std::string id = std::to_string(hostile);
  const std::string kf = std::to_string(a.SomeKeyframe(hostile));
  for (const std::string& target : std::vector<std::string>{
           "/", "/?q=%3Cscript", "/performances/" + id,
           "/keyframes/" + kf + "/similar", "/performances/" + id + "/similar",
           "/api/performances/" + id + "/svg", "/compare",
           "/compare?a=" + id + "&b=" + id}) {
    const Got g = Get(*s, target);
    ASSERT_EQ(g.status, 200) << target << ": " << g.body;
    EXPECT_EQ(WithoutOwnScript(g.body).find("<script"), std::string::npos)
        << target;
    EXPECT_NE(g.body.find("&lt;script&gt;alert(1)&lt;/script&gt;.bvh"),
              std::string::npos)
        << target;
  }
  // An error message quoting the request is escaped too.
  const Got e = Get(*s, "/%3Cscript%3Ealert(1)%3C/script%3E");
  EXPECT_EQ(e.status, 404);
  EXPECT_EQ(e.body.find("<script"), std::string::npos);
}

TEST(Server, MalformedParametersAre400MissingIds404) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const auto perfs = a.List();
  const std::string id = std::to_string(perfs[0].id);
  const std::string kf = std::to_string(a.SomeKeyframe(perfs[0].id));
  const std::vector<std::pair<std::string, int>> cases = {
      {"/api/keyframes/" + kf + "/similar?n=abc", 400},
      {"/api/keyframes/" + kf + "/similar?n=0", 400},
      {"/api/keyframes/" + kf + "/similar?n=101", 400},
      {"/api/keyframes/" + kf + "/similar?n=1e3", 400},
      {"/api/keyframes/" + kf + "/similar?mirror=maybe", 400},
      {"/keyframes/" + kf + "/similar?exclude_self=2", 400},
      {"/api/performances/" + id + "/similar?n=-1", 400},
      {"/api/performances/" + id + "/svg?max=-1", 400},
      {"/performances/" + id + "?max=x", 400},
      {"/?sort=bogus", 400},
      {"/api/performances/" + id + "?all=perhaps", 400},
      {"/performances/987654321", 404},
      {"/api/performances/987654321", 404},
      {"/performances/99999999999999999999", 404},
      {"/api/keyframes/987654321/similar", 404},
      {"/keyframes/987654321/similar", 404},
      {"/performances/abc", 404},
      {"/nothing", 404},
      {"/../../../../etc/passwd", 404},
      {"/api/performances/1/../../../a.db", 404},
      {"/compare?a=x&b=1", 400},
      {"/compare?a=" + id + "&b=0", 400},
      {"/api/compare?a=" + id, 400},
      {"/api/compare?a=" + id + "&b=987654321", 404},
      {"/compare?a=../a.db&b=" + id, 400},
      {"/" + std::string(3000, 'a'), 414},
  };
  for (const auto& [target, want] : cases) {
    const Got g = Get(*s, target);
    EXPECT_EQ(g.status, want) << target.substr(0, 80);
    EXPECT_FALSE(g.body.empty()) << target.substr(0, 80);
    if (target.rfind("/api/", 0) == 0 && want != 414)
      EXPECT_NE(g.body.find("\"error\""), std::string::npos) << target;
  }
  // The 400 says what was wrong.
  EXPECT_NE(Get(*s, "/api/keyframes/" + kf + "/similar?n=abc")
                .body.find("n must be a whole number from 1 to 100"),
            std::string::npos);
  testing::HttpConnection c(s->port());
  EXPECT_EQ(c.Request("DELETE", "/").status, 405);
  // Still serving after all that.
  EXPECT_EQ(Get(*s, "/").status, 200);
}

TEST(Server, ThePoseIndexFollowsTheCatalog) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const auto perfs = a.List();
  const std::string kf = std::to_string(a.SomeKeyframe(perfs[0].id));
  const std::string target = "/api/keyframes/" + kf + "/similar?n=100";
  const Got before = Get(*s, target);
  ASSERT_EQ(before.status, 200);
  EXPECT_EQ(Get(*s, target).body, before.body);  // same state: same answer
  const int made = s->indexes_made();
  EXPECT_EQ(made, 1);
  // An indexer adds a take while the server runs.
  synth::SynthOptions o;
  o.frames = 300;
  o.period_frames = 50;
  const std::string added = a.dir.file("added_take.bvh");
  testing::WriteFile(added, synth::SynthesizeBvh(o));
  a.Index(added);
  const Got after = Get(*s, target);
  ASSERT_EQ(after.status, 200);
  EXPECT_EQ(before.body.find("added_take.bvh"), std::string::npos);
  EXPECT_NE(after.body.find("added_take.bvh"), std::string::npos) << after.body;
  EXPECT_EQ(s->indexes_made(), made + 1);
  EXPECT_NE(Get(*s, "/api/performances").body.find("added_take.bvh"),
            std::string::npos);
}

TEST(Server, NeverWritesTheCatalogOrAnyFile) {
  Archive a;
  const std::string bytes = testing::ReadFile(a.db);
  const auto mtime = fs::last_write_time(a.db);
  const auto files = [&] {
    std::set<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(a.dir.path())) {
      const std::string n = e.path().string();
      // SQLite's own WAL-index files, which every reader of a WAL database
      // shares, are not the server's.
      if (n.size() > 4 && (n.compare(n.size() - 4, 4, "-shm") == 0 ||
                           n.compare(n.size() - 4, 4, "-wal") == 0))
        continue;
      names.insert(n);
    }
    return names;
  };
  const auto before = files();
  {
    auto s = StartOn(a.db);
    ASSERT_NE(s, nullptr);
    const auto perfs = a.List();
    const std::string kf = std::to_string(a.SomeKeyframe(perfs[0].id));
    for (const std::string& t : std::vector<std::string>{
             "/", "/performances/" + std::to_string(perfs[0].id),
             "/keyframes/" + kf + "/similar",
             "/performances/" + std::to_string(perfs[0].id) + "/similar"})
      EXPECT_EQ(Get(*s, t).status, 200) << t;
  }
  EXPECT_EQ(files(), before);
  EXPECT_EQ(fs::last_write_time(a.db), mtime);
  EXPECT_TRUE(testing::ReadFile(a.db) == bytes);
}

TEST(Server, ConcurrentClientsAllGetAnswers) {
  Archive a;
  auto s = StartOn(a.db, 4);
  ASSERT_NE(s, nullptr);
  const auto perfs = a.List();
  std::vector<std::string> targets;
  for (const auto& p : perfs)
    targets.push_back("/api/keyframes/" + std::to_string(a.SomeKeyframe(p.id)) +
                      "/similar?n=3");
  targets.push_back("/");
  std::atomic<int> ok{0}, bad{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < 8; ++c) {
    clients.emplace_back([&, c] {
      testing::HttpConnection cl(s->port());
      for (int i = 0; i < 10; ++i) {
        const testing::HttpReply r = cl.Get(targets[(c + i) % targets.size()]);
        (r.status == 200 ? ok : bad)++;
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(ok.load(), 80);
  EXPECT_EQ(bad.load(), 0);
}

TEST(Server, StartRefusesBadOptionsAndMissingCatalogs) {
  TempDir dir;
  ServeOptions o;
  o.db_path = dir.file("none.db");
  o.port = 0;
  Result<std::unique_ptr<Server>> s = Server::Start(o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), Status::Code::kNotFound);
  EXPECT_NE(s.status().message().find("none.db"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.file("none.db")));  // not created
  Archive a;
  o.db_path = a.db;
  o.threads = 0;
  EXPECT_EQ(Server::Start(o).status().code(), Status::Code::kInvalidArgument);
  o.threads = 2;
  o.max_n = 0;
  EXPECT_EQ(Server::Start(o).status().code(), Status::Code::kInvalidArgument);
  o.max_n = 10;
  auto first = StartOn(a.db);
  ASSERT_NE(first, nullptr);
  o.port = first->port();  // taken
  Result<std::unique_ptr<Server>> second = Server::Start(o);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), Status::Code::kIOError);
}

// Chromium loads the pages from the server and runs them; the rendered
// DOM has the list, the picture and the result figures.
TEST(Server, BrowserShowsTheListThePictureAndTheFigures) {
  if (testing::ChromiumPath().empty())
    GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh "
                    "installs it): browser test skipped";
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const auto perfs = a.List();
  const std::string base = "http://127.0.0.1:" + std::to_string(s->port());
  const char* keep = std::getenv("KINESPHERE_SCREENSHOT_DIR");
  // Screenshots only to look at (each costs a browser start).
  const auto shot = [&](const std::string& name) {
    return keep ? std::string(keep) + "/" + name + ".png" : std::string();
  };
  std::string err;
  const std::string list =
      testing::ChromiumDumpDom(base + "/", &err, 60, shot("archive"));
  ASSERT_FALSE(list.empty()) << err;
  int rows = 0;
  for (std::size_t at = list.find("class=\"performance\"");
       at != std::string::npos; at = list.find("class=\"performance\"", at + 1))
    ++rows;
  EXPECT_EQ(rows, 4);
  EXPECT_NE(list.find("&lt;script&gt;alert(1)&lt;/script&gt;.bvh"),
            std::string::npos);
  const std::string id = std::to_string(perfs[0].id);
  const std::string summary = testing::ChromiumDumpDom(
      base + "/performances/" + id, &err, 60, shot("summary"));
  ASSERT_FALSE(summary.empty()) << err;
  EXPECT_NE(summary.find("class=\"volume-curve\""), std::string::npos);
  EXPECT_NE(summary.find("class=\"figure "), std::string::npos);
  EXPECT_NE(summary.find("class=\"side\""), std::string::npos);
  EXPECT_NE(summary.find("/similar\">similar poses</a>"), std::string::npos);
  const std::string kf = std::to_string(a.SomeKeyframe(perfs[0].id));
  const std::string similar = testing::ChromiumDumpDom(
      base + "/keyframes/" + kf + "/similar?n=3", &err, 60, shot("similar"));
  ASSERT_FALSE(similar.empty()) << err;
  int figures = 0;
  for (std::size_t at = similar.find("class=\"pose-figure");
       at != std::string::npos;
       at = similar.find("class=\"pose-figure", at + 1))
    ++figures;
  EXPECT_EQ(figures, 4);  // the query and three results
  EXPECT_NE(similar.find("distance"), std::string::npos);
}

// ----- Issue 19 (a server no client can stop) and 24 (safe on a network).

// A synthetic take whose joints are named so that no body maps onto them:
// indexed, with key-frames, without pose descriptors.
std::string UnmappableBvh() {
  synth::SynthOptions o;
  o.frames = 240;
  o.period_frames = 48;
  std::string bvh = synth::SynthesizeBvh(o);
  std::string out;
  int n = 0;
  std::istringstream in(bvh);
  for (std::string line; std::getline(in, line);) {
    const std::size_t at = line.find_first_not_of('\t');
    if (at != std::string::npos && (line.compare(at, 6, "JOINT ") == 0 ||
                                    line.compare(at, 5, "ROOT ") == 0))
      line =
          line.substr(0, line.find(' ', at) + 1) + "seg" + std::to_string(++n);
    out += line + "\n";
  }
  return out;
}

// The href and form action values of a page (&amp; unescaped).
std::vector<std::string> Links(const std::string& html) {
  std::vector<std::string> out;
  static const std::regex link("(?:href|action)=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), link);
       it != std::sregex_iterator(); ++it) {
    std::string v = (*it)[1];
    for (std::size_t at; (at = v.find("&amp;")) != std::string::npos;)
      v.replace(at, 5, "&");
    out.push_back(v);
  }
  return out;
}

// `href` as the browser resolves it on the page at `target`.
std::string Resolve(const std::string& target, const std::string& raw) {
  // A fragment ("#t=1.5", a moment of the player) names the same page.
  const std::string href = raw.substr(0, raw.find('#'));
  if (href.empty()) return target;
  const std::string path = target.substr(0, target.find('?'));
  if (!href.empty() && href[0] == '?') return path + href;
  std::string joined = !href.empty() && href[0] == '/'
                           ? href
                           : path.substr(0, path.rfind('/') + 1) + href;
  const std::size_t q = joined.find('?');
  const std::string query = q == std::string::npos ? "" : joined.substr(q);
  std::vector<std::string> parts;
  std::stringstream ss(joined.substr(0, q));
  for (std::string seg; std::getline(ss, seg, '/');) {
    if (seg == "..") {
      if (!parts.empty()) parts.pop_back();
    } else if (!seg.empty() && seg != ".") {
      parts.push_back(seg);
    }
  }
  std::string out;
  for (const std::string& p : parts) out += "/" + p;
  const bool dir = joined.substr(0, q).back() == '/';
  if (out.empty() || dir) out += "/";
  return out + query;
}

// Follows every link of every page from `start` (at most `limit` pages),
// calling `check` on each answer; returns the targets visited.
std::set<std::string> Crawl(
    const Server& s, const std::string& start, std::size_t limit,
    const std::function<void(const std::string&, const Got&)>& check) {
  std::set<std::string> seen = {start};
  std::deque<std::string> todo = {start};
  while (!todo.empty() && seen.size() <= limit) {
    const std::string t = todo.front();
    todo.pop_front();
    const Got g = Get(s, t);
    check(t, g);
    if (g.type.rfind("text/html", 0) != 0) continue;
    for (const std::string& href : Links(g.body)) {
      EXPECT_NE(href.rfind("/", 0), 0u)
          << t << " links " << href
          << " from the root: it breaks behind a proxy's prefix";
      const std::string next = Resolve(t, href);
      if (seen.insert(next).second) todo.push_back(next);
    }
  }
  return seen;
}

// Regression (issue 19, 6): the archive page ignored ?where= and ?tag=
// (it listed every take) while the API applied them.
TEST(Server, TheArchivePageTakesWhereAndTagAsTheApiDoes) {
  Archive a;
  testing::WriteFile(a.dir.file("takes/kinesphere.csv"),
                     "path,style,tags\n"
                     "take0.bvh,Noh,solo;mask\n"
                     "take1.bvh,Noh,solo\n"
                     "take2.bvh,folk,group\n");
  a.Index(a.dir.file("takes"));
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const Got solo = Get(*s, "/?tag=solo");
  ASSERT_EQ(solo.status, 200) << solo.body;
  EXPECT_NE(solo.body.find("take0.bvh"), std::string::npos);
  EXPECT_NE(solo.body.find("take1.bvh"), std::string::npos);
  EXPECT_EQ(solo.body.find("take2.bvh"), std::string::npos);
  // The filter shown as a chip whose link removes it.
  EXPECT_NE(solo.body.find("<a class=\"chip\" href=\"./?sort=id\" "
                           "title=\"remove this filter\">tag solo"),
            std::string::npos);
  // The sort links and the form keep the filter.
  EXPECT_NE(solo.body.find("?sort=path&amp;tag=solo"), std::string::npos);
  EXPECT_NE(solo.body.find("<input type=\"hidden\" name=\"tag\" "
                           "value=\"solo\">"),
            std::string::npos);
  const Got folk = Get(*s, "/?where=style=folk&sort=path");
  ASSERT_EQ(folk.status, 200);
  EXPECT_NE(folk.body.find("take2.bvh"), std::string::npos);
  EXPECT_EQ(folk.body.find("take0.bvh"), std::string::npos);
  // The rows are the API's.
  int rows = 0;
  for (std::size_t at = solo.body.find("class=\"performance\"");
       at != std::string::npos;
       at = solo.body.find("class=\"performance\"", at + 1))
    ++rows;
  const Got api = Get(*s, "/api/performances?tag=solo");
  int listed = 0;
  for (std::size_t at = api.body.find("\"path\":"); at != std::string::npos;
       at = api.body.find("\"path\":", at + 1))
    ++listed;
  EXPECT_EQ(rows, listed);
  EXPECT_EQ(Get(*s, "/?where=style").status, 400);
  // A column no take has is said, as list --where says it.
  for (const char* t :
       {"/?where=stlye=Noh", "/api/performances?where=stlye=Noh"}) {
    const Got typo = Get(*s, t);
    EXPECT_EQ(typo.status, 400) << t;
    EXPECT_NE(typo.body.find("where=stlye=Noh: no take has a column"),
              std::string::npos)
        << typo.body;
    EXPECT_NE(typo.body.find("did you mean"), std::string::npos) << typo.body;
  }
}

// Regression (issue 19, 6): a parameter a page does not take was ignored
// (a typo like ?mirorr=1 gave an answer without the mirror); now a 400
// naming it, on every page and API.
TEST(Server, AParameterAPageDoesNotTakeIs400NamingIt) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const auto perfs = a.List();
  const std::string id = std::to_string(perfs[0].id);
  const std::string kf = std::to_string(a.SomeKeyframe(perfs[0].id));
  for (const std::string& t : std::vector<std::string>{
           "/", "/api/performances", "/performances/" + id,
           "/api/performances/" + id, "/api/performances/" + id + "/svg",
           "/keyframes/" + kf + "/similar", "/api/keyframes/" + kf + "/similar",
           "/performances/" + id + "/similar",
           "/api/performances/" + id + "/similar", "/compare",
           "/api/compare"}) {
    const Got g = Get(*s, t + "?mirorr=1");
    EXPECT_EQ(g.status, 400) << t;
    EXPECT_NE(g.body.find("unknown parameter"), std::string::npos) << t;
    EXPECT_NE(g.body.find("mirorr"), std::string::npos) << t;
  }
  EXPECT_EQ(Get(*s, "/api/keyframes/" + kf + "/similar?n=2&n=3").status, 400);
}

// Regression (issue 19, 7): a take without pose descriptors offered
// "similar poses" on every key-frame, "Other performances of this dance"
// and "Compare", all ending on a 400. Every link of every page answers.
TEST(Server, EveryLinkOnEveryPageAnswers) {
  Archive a;
  const std::string odd = a.dir.file("takes/no_body.bvh");
  testing::WriteFile(odd, UnmappableBvh());
  a.Index(a.dir.file("takes"));
  // And a take whose file no longer reads (kept, marked unreadable).
  testing::WriteFile(a.dir.file("takes/take2.bvh"), "not motion capture\n");
  {
    IngestOptions io;
    io.db_path = a.db;
    io.paths = {a.dir.file("takes")};
    io.jobs = 1;
    ASSERT_TRUE(Ingest(io).ok());
  }
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  int pages = 0;
  const std::set<std::string> seen =
      Crawl(*s, "/", 400, [&](const std::string& t, const Got& g) {
        ++pages;
        EXPECT_EQ(g.status, 200) << t << ": " << g.body.substr(0, 300);
      });
  EXPECT_GT(pages, 20);
  // The crawl met the take without descriptors, and its page says why.
  std::int64_t odd_id = 0;
  for (const auto& p : a.List())
    if (p.path == odd) odd_id = p.id;
  ASSERT_NE(odd_id, 0);
  const std::string page = "/performances/" + std::to_string(odd_id);
  EXPECT_EQ(seen.count(page), 1u);
  const Got g = Get(*s, page);
  EXPECT_NE(g.body.find("This take cannot be searched by pose."),
            std::string::npos);
  EXPECT_NE(g.body.find("did not recognise a human body"), std::string::npos);
  EXPECT_EQ(g.body.find(">similar poses</a>"), std::string::npos);
  EXPECT_EQ(g.body.find("class=\"similar-performances\""), std::string::npos);
  std::int64_t broken = 0;
  for (const auto& p : a.List())
    if (p.unreadable()) broken = p.id;
  ASSERT_NE(broken, 0) << "take2.bvh was not marked unreadable";
  const Got gone = Get(*s, "/performances/" + std::to_string(broken));
  EXPECT_NE(gone.body.find("file no longer reads"), std::string::npos);
  EXPECT_EQ(gone.body.find(">similar poses</a>"), std::string::npos);
  EXPECT_EQ(
      Get(*s, "/api/performances/" + std::to_string(broken) + "/svg").status,
      404);
  // The comparison form lists the takes that read, those without pose
  // descriptors marked; they are compared by volume (issue 22, 2).
  const Got form = Get(*s, "/compare");
  EXPECT_NE(form.body.find("no_body.bvh  (no pose descriptors: by volume)"),
            std::string::npos)
      << form.body;
  EXPECT_EQ(form.body.find("take2.bvh"), std::string::npos) << form.body;
  std::int64_t other = 0;
  for (const auto& p : a.List())
    if (p.id != odd_id && p.id != broken && !p.descriptor_note) other = p.id;
  ASSERT_NE(other, 0);
  const Got cmp = Get(*s, "/compare?a=" + std::to_string(odd_id) +
                              "&b=" + std::to_string(other));
  EXPECT_EQ(cmp.status, 200) << cmp.body.substr(0, 300);
  EXPECT_NE(cmp.body.find("Compared by volume: "), std::string::npos)
      << cmp.body.substr(0, 2000);
  EXPECT_NE(cmp.body.find("class=\"verdict\""), std::string::npos);
  const Got pose_only = Get(*s, "/api/compare?a=" + std::to_string(odd_id) +
                                    "&b=" + std::to_string(other) + "&by=pose");
  EXPECT_EQ(pose_only.status, 400) << pose_only.body;
  EXPECT_EQ(Get(*s, "/api/compare?a=1&b=2&by=shape").status, 400);
  EXPECT_EQ(Get(*s, "/api/compare?a=1&b=2&offset=1").status, 400);
}

// The same with a real take: c3dio's Dance.c3d has labels no marker set
// maps (issue 19, 7).
TEST(Server, ARealTakeWithoutDescriptorsSaysWhy) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(mocap);
  const std::string dance = mocap + "/c3dio/sample_13/Dance.c3d";
  if (!fs::exists(dance)) GTEST_SKIP() << dance << " is absent";
  TempDir dir;
  IngestOptions io;
  io.db_path = dir.file("d.db");
  io.paths = {dance};
  io.jobs = 1;
  ASSERT_TRUE(Ingest(io).ok());
  auto s = StartOn(io.db_path);
  ASSERT_NE(s, nullptr);
  const Got g = Get(*s, "/performances/1");
  ASSERT_EQ(g.status, 200) << g.body;
  EXPECT_NE(g.body.find("did not recognise a human body"), std::string::npos);
  EXPECT_EQ(g.body.find(">similar poses</a>"), std::string::npos);
  Crawl(*s, "/performances/1", 50, [](const std::string& t, const Got& got) {
    EXPECT_EQ(got.status, 200) << t;
  });
}

// Regression (issue 19, 8): the similar-poses page read one snapshot in
// FindPose and another for its figures, so an indexer commit in between
// turned ids the search had just returned into a 404. The hook commits
// there: every take re-indexed with new content (new key-frame ids).
TEST(Server, ASimilarPosesPageReadsOneSnapshot) {
  Archive a;
  const auto perfs = a.List();
  const std::int64_t kf = a.SomeKeyframe(perfs[0].id);
  std::atomic<int> commits{0};
  ServeOptions o;
  o.db_path = a.db;
  o.after_pose_search = [&] {
    if (commits.fetch_add(1) != 0) return;
    for (int i = 0; i < 4; ++i) {
      synth::SynthOptions so;
      so.frames = 300;
      so.period_frames = 44 + 12 * i;
      testing::WriteFile(
          i == 3 ? a.hostile_path
                 : a.dir.file("takes/take" + std::to_string(i) + ".bvh"),
          synth::SynthesizeBvh(so));
    }
    a.Index(a.dir.file("takes"));
  };
  auto s = StartWith(o);
  ASSERT_NE(s, nullptr);
  const std::string page = "/keyframes/" + std::to_string(kf) + "/similar?n=3";
  const Got g = Get(*s, page);
  ASSERT_EQ(commits.load(), 1);
  ASSERT_EQ(g.status, 200) << g.body;
  int figures = 0;
  for (std::size_t at = g.body.find("class=\"pose-figure");
       at != std::string::npos; at = g.body.find("class=\"pose-figure", at + 1))
    ++figures;
  EXPECT_EQ(figures, 4);  // the query and three results
  // The commit happened: that key-frame is gone in the new state.
  EXPECT_EQ(Get(*s, page).status, 404);
}

// Regression (issue 19, 13): a backup moved over the catalog, or the
// catalog deleted, while the server ran: it kept answering from the file
// it had opened (stale), or, through SQLite's write-ahead log of the old
// file, read the old file's changes into the new one.
TEST(Server, ACatalogMovedOverOrDeletedIsSeenAtOnce) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const auto count = [&](const Got& g) {
    int n = 0;
    for (std::size_t at = g.body.find("\"path\":"); at != std::string::npos;
         at = g.body.find("\"path\":", at + 1))
      ++n;
    return n;
  };
  EXPECT_EQ(count(Get(*s, "/api/performances")), 4);
  // An indexer adds a take while the server reads: the log has frames.
  synth::SynthOptions so;
  so.period_frames = 52;
  testing::WriteFile(a.dir.file("added.bvh"), synth::SynthesizeBvh(so));
  a.Index(a.dir.file("added.bvh"));
  EXPECT_EQ(count(Get(*s, "/api/performances")), 5);
  ASSERT_TRUE(fs::exists(a.db + "-wal"));
  // "A restored backup": another catalog of one take, moved over it.
  TempDir other;
  synth::SynthOptions one;
  one.period_frames = 36;
  testing::WriteFile(other.file("restored.bvh"), synth::SynthesizeBvh(one));
  IngestOptions io;
  io.db_path = other.file("b.db");
  io.paths = {other.file("restored.bvh")};
  io.jobs = 1;
  ASSERT_TRUE(Ingest(io).ok());
  fs::rename(other.file("b.db"), a.db);
  // The old file's log beside the new file: refused, saying what to do.
  const Got refused = Get(*s, "/api/performances");
  EXPECT_EQ(refused.status, 503) << refused.body;
  EXPECT_NE(refused.body.find("-wal"), std::string::npos) << refused.body;
  const Got page = Get(*s, "/");
  EXPECT_EQ(page.status, 503);
  EXPECT_NE(page.body.find("replaced"), std::string::npos);
  fs::remove(a.db + "-wal");
  fs::remove(a.db + "-shm");
  const Got restored = Get(*s, "/api/performances");
  ASSERT_EQ(restored.status, 200) << restored.body;
  EXPECT_EQ(count(restored), 1);
  EXPECT_NE(restored.body.find("restored.bvh"), std::string::npos);
  EXPECT_EQ(s->catalog_files_changed(), 1);
  // Deleted: the server says it lost its catalog, pages and APIs alike.
  const std::string kept = other.file("kept.db");
  fs::copy_file(a.db, kept);
  fs::remove(a.db);
  for (const char* t : {"/", "/api/performances"}) {
    const Got gone = Get(*s, t);
    EXPECT_EQ(gone.status, 503) << t;
    EXPECT_NE(gone.body.find("the catalog is gone"), std::string::npos) << t;
  }
  // And answers again once a catalog is there.
  fs::copy_file(kept, a.db);
  EXPECT_EQ(count(Get(*s, "/api/performances")), 1);
}

// Issue 19, 13: the server under a small descriptor limit, flooded with
// connections from many addresses: it keeps a reserve for its catalog
// connections, lets a new client in, and is well after.
TEST(Server, ItsFileDescriptorsExhaustedAndRecovered) {
  Archive a;
  testing::ServeProcess p;
  ASSERT_TRUE(p.Start(std::string(KINESPHERE_BIN_DIR) + "/kinesphere-serve",
                      {"--db", a.db, "--port", "0", "--threads", "2", "-q"},
                      /*max_fds=*/64))
      << p.output();
  EXPECT_EQ(testing::HttpGet(p.port(), "/api/performances").status, 200);
  std::vector<int> flood;
  for (int i = 0; i < 150; ++i) {
    const int fd = testing::ConnectFrom("127.0.2." + std::to_string(2 + i % 60),
                                        p.port(), 0.5);
    if (fd >= 0) flood.push_back(fd);
  }
  EXPECT_GT(flood.size(), 64u) << "the flood did not pass the limit";
  const testing::HttpReply during =
      testing::HttpGet(p.port(), "/api/performances", {}, "127.0.0.1", 10);
  EXPECT_EQ(during.status, 200) << during.error;
  const testing::HttpReply page =
      testing::HttpGet(p.port(), "/performances/1", {}, "127.0.0.1", 10);
  EXPECT_EQ(page.status, 200) << page.error;
  for (int fd : flood) ::close(fd);
  EXPECT_EQ(testing::HttpGet(p.port(), "/").status, 200);
  EXPECT_TRUE(p.alive()) << p.output();
}

// Regression (issue 24, 1): any Host header was answered (DNS rebinding).
TEST(Server, OnlyItsOwnHostNamesAreAnswered) {
  Archive a;
  ServeOptions o;
  o.db_path = a.db;
  o.allowed_hosts = {"archive.example.edu"};
  auto s = StartWith(o);
  ASSERT_NE(s, nullptr);
  for (const char* t : {"/", "/api/performances", "/performances/1"}) {
    const Got evil = Get(*s, t, {{"Host", "evil.example:8080"}});
    EXPECT_EQ(evil.status, 421) << t;
    EXPECT_EQ(evil.body.find("take0.bvh"), std::string::npos) << t;
    EXPECT_NE(evil.body.find("--allow-host"), std::string::npos) << t;
  }
  for (const char* host :
       {"localhost:1234", "127.0.0.1", "[::1]:8080", "archive.example.edu"})
    EXPECT_EQ(Get(*s, "/api/performances", {{"Host", host}}).status, 200)
        << host;
  // HTTP/1.1 needs a Host; HTTP/1.0 may go without.
  testing::HttpConnection c(s->port());
  testing::SendAll(c.fd(), "GET / HTTP/1.1\r\n\r\n");
  EXPECT_EQ(c.ReadReply().status, 400);
  testing::HttpConnection old(s->port());
  testing::SendAll(old.fd(), "GET /api/performances HTTP/1.0\r\n\r\n");
  EXPECT_EQ(old.ReadReply().status, 200);
}

// Regression (issue 24, 2): beyond loopback anyone could browse. With a
// token every request needs it; browsers get a cookie through one-time
// links.
TEST(Server, WithATokenEveryRequestNeedsItAndALinkWorksOnce) {
  Archive a;
  const std::string token_file = a.dir.file("token");
  testing::WriteFile(token_file, "s3cret-token-0123456789\n");
  ::chmod(token_file.c_str(), 0600);
  std::ostringstream notices;
  ServeOptions o;
  o.db_path = a.db;
  o.token_file = token_file;
  o.notices = &notices;
  auto s = StartWith(o);
  ASSERT_NE(s, nullptr);
  const Got none = Get(*s, "/api/performances");
  EXPECT_EQ(none.status, 401);
  EXPECT_EQ(none.body.find("take0"), std::string::npos);
  EXPECT_EQ(
      Get(*s, "/", {{"Authorization", "Bearer wrong-wrong-wrong"}}).status,
      401);
  EXPECT_EQ(Get(*s, "/api/performances",
                {{"Authorization", "Bearer s3cret-token-0123456789"}})
                .status,
            200);
  // The one-time link: a cookie and a redirect to the archive.
  const std::string link = s->login_link();
  ASSERT_EQ(link.rfind(s->url() + "login?once=", 0), 0u) << link;
  const std::string target = "/" + link.substr(s->url().size());
  const testing::HttpReply in = testing::HttpGet(s->port(), target);
  EXPECT_EQ(in.status, 303);
  EXPECT_EQ(in.Header("location"), "./");
  const std::string cookie = in.Header("set-cookie");
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos);
  const std::string pair = cookie.substr(0, cookie.find(';'));
  EXPECT_EQ(Get(*s, "/", {{"Cookie", pair}}).status, 200);
  EXPECT_EQ(Get(*s, "/api/performances", {{"Cookie", pair + "x"}}).status, 401);
  // Used up; the next link is printed for the operator.
  EXPECT_EQ(testing::HttpGet(s->port(), target).status, 403);
  EXPECT_NE(s->login_link(), link);
  EXPECT_NE(notices.str().find(s->login_link()), std::string::npos)
      << notices.str();
  // A network address without a choice does not start.
  ServeOptions wide;
  wide.db_path = a.db;
  wide.host = "0.0.0.0";
  wide.port = 0;
  const Result<std::unique_ptr<Server>> refused = Server::Start(wide);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("--public"), std::string::npos);
}

// Regression (issue 24, 3): the raw request target went to the log.
TEST(Server, TheLogIsOneEscapedCommonFormatLinePerRequest) {
  Archive a;
  std::ostringstream log;
  ServeOptions o;
  o.db_path = a.db;
  o.log = &log;
  auto s = StartWith(o);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(Get(*s, "/api/performances").status, 200);
  testing::HttpConnection c(s->port());
  testing::SendAll(c.fd(),
                   "GET /\x1b[2J\x1b]0;owned\x07?q=\b HTTP/1.1\r\nHost: "
                   "127.0.0.1\r\n\r\n");
  c.ReadReply();
  c.Close();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string text = log.str();
  for (char ch : text)
    if (ch != '\n') {
      EXPECT_GE(static_cast<unsigned char>(ch), 0x20) << text;
      EXPECT_LT(static_cast<unsigned char>(ch), 0x7f) << text;
    }
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 2u) << text;
  // Lines are written as requests complete, and libmicrohttpd may finish the
  // first connection on one polling thread after the second on another: the
  // order of the two lines is not part of the contract.
  if (lines[0].find("/api/performances") == std::string::npos)
    std::swap(lines[0], lines[1]);
  EXPECT_TRUE(std::regex_match(
      lines[0], std::regex("127\\.0\\.0\\.1 - - \\[[0-9]{2}/[A-Z][a-z]{2}/"
                           "[0-9]{4}:[0-9:]{8} \\+0000\\] \"GET "
                           "/api/performances HTTP/1\\.1\" 200 [0-9]+ "
                           "[0-9]+\\.[0-9]{4}")))
      << lines[0];
  EXPECT_NE(lines[1].find("/\\x1b[2J\\x1b]0;owned\\x07?q=\\x08"),
            std::string::npos)
      << lines[1];
}

// Regression (issue 24, 5): a manifest's column name went raw into a link;
// a scan of every page with hostile names, values and tags.
TEST(Server, HostileManifestTextStaysTextOnEveryPage) {
  Archive a;
  testing::WriteFile(
      a.dir.file("takes/kinesphere.csv"),
      "path,\"x\"\"><meta http-equiv=refresh content=0;url=//evil.example>\","
      "performer,tags\n"
      "take0.bvh,\"<base href=//evil.example/>\",\"<img src=x onerror=1>\","
      "\"<b>;\"\"><script>alert(1)</script>\"\n");
  a.Index(a.dir.file("takes"));
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  int pages = 0;
  Crawl(*s, "/", 200, [&](const std::string& t, const Got& g) {
    ++pages;
    EXPECT_EQ(g.status, 200) << t;
    if (g.type.rfind("text/html", 0) != 0) return;
    for (const char* bad : {"<meta http-equiv", "<base", "<img"})
      EXPECT_EQ(g.body.find(bad), std::string::npos) << t << ": " << bad;
    EXPECT_EQ(WithoutOwnScript(g.body).find("<script"), std::string::npos)
        << t << ": <script";
  });
  EXPECT_GT(pages, 10);
  const testing::HttpReply r = testing::HttpGet(s->port(), "/");
  EXPECT_NE(r.Header("content-security-policy").find("base-uri 'none'"),
            std::string::npos);
  const Got tagged = Get(*s, "/?tag=%3Cb%3E");
  EXPECT_EQ(tagged.status, 200);
  EXPECT_EQ(tagged.body.find("<b>"), std::string::npos);
}

// Regression (issue 24, 6): ?max=0 drew every key-frame past the cap of
// figures; a comparison of long takes and `similar` of a long take had no
// bound. Each request has its budget, said in the answer.
TEST(Server, EveryRequestHasABudget) {
  Archive a;
  const auto perfs = a.List();
  ServeOptions o;
  o.db_path = a.db;
  o.max_figures = 2;
  o.max_compare_frames = 100;  // the takes have 240
  o.max_query_keyframes = 2;
  auto s = StartWith(o);
  ASSERT_NE(s, nullptr);
  const std::string id = std::to_string(perfs[0].id);
  ASSERT_GT(perfs[0].selected_keyframes, 2);
  const auto figures = [](const std::string& svg) {
    int n = 0;
    for (std::size_t at = svg.find("class=\"figure "); at != std::string::npos;
         at = svg.find("class=\"figure ", at + 1))
      ++n;
    return n;
  };
  const Got all = Get(*s, "/api/performances/" + id + "/svg?max=0");
  ASSERT_EQ(all.status, 200);
  EXPECT_EQ(figures(all.body), 2);
  const Got page = Get(*s, "/performances/" + id + "?max=0");
  EXPECT_NE(page.body.find("the server draws at most 2"), std::string::npos);
  const std::string b = std::to_string(perfs[1].id);
  for (const std::string& t :
       std::vector<std::string>{"/api/compare?a=" + id + "&b=" + b,
                                "/compare?a=" + id + "&b=" + b}) {
    const Got c = Get(*s, t);
    EXPECT_EQ(c.status, 413) << t;
    EXPECT_NE(c.body.find("at most 100 frames"), std::string::npos) << c.body;
  }
  const Got similar = Get(*s, "/api/performances/" + id + "/similar");
  ASSERT_EQ(similar.status, 200) << similar.body;
  EXPECT_NE(similar.body.find("\"keyframe_count\": 2"), std::string::npos);
  EXPECT_NE(similar.body.find("were sampled to 2"), std::string::npos);
}

TEST(Server, AnIpv6AddressIsWrittenInBrackets) {
  Archive a;
  ServeOptions o;
  o.db_path = a.db;
  o.host = "::1";
  auto s = StartWith(o);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->url(), "http://[::1]:" + std::to_string(s->port()) + "/");
}

// The README's recipe (issue 24, 2): kinesphere-serve on loopback behind
// nginx with TLS and its own password, under the prefix /kinesphere/. The
// pages' relative links work there; without the password nginx answers
// 401. Skipped when nginx, openssl or curl is not installed.
TEST(Server, BehindTheReadmesNginxRecipeWithAPathPrefix) {
  for (const char* tool :
       {"/usr/sbin/nginx", "/usr/bin/openssl", "/usr/bin/curl"})
    if (::access(tool, X_OK) != 0)
      GTEST_SKIP() << tool
                   << " is not installed (apt-get install nginx-light "
                      "openssl curl): the proxy recipe's test is skipped";
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  TempDir dir;
  const auto sh = [](const std::string& cmd) {
    return std::system(("{ " + cmd + "; } >/dev/null 2>&1").c_str());
  };
  ASSERT_EQ(
      sh("openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj "
         "/CN=localhost -keyout " +
         Quote(dir.file("key.pem")) + " -out " + Quote(dir.file("cert.pem"))),
      0);
  ASSERT_EQ(sh("printf 'archivist:%s\\n' \"$(openssl passwd -apr1 "
               "s3cret)\" > " +
               Quote(dir.file("htpasswd"))),
            0);
  // A free port for nginx (bound and released: nginx takes it at once).
  int port = 0;
  {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    inet_pton(AF_INET, "127.0.0.1", &sa.sin_addr);
    socklen_t len = sizeof sa;
    ::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa);
    getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
    port = ntohs(sa.sin_port);
    ::close(fd);
  }
  // The recipe's server block (README: "Behind a reverse proxy"), with the
  // paths of this test's folder.
  const std::string d = dir.path().string();
  testing::WriteFile(dir.file("nginx.conf"),
                     "daemon off; master_process off; pid " + d +
                         "/nginx.pid;\n"
                         "error_log " +
                         d +
                         "/error.log;\nevents {}\nhttp {\n"
                         "  access_log " +
                         d +
                         "/access.log;\n"
                         "  client_body_temp_path " +
                         d + "/body; proxy_temp_path " + d +
                         "/proxy;\n"
                         "  fastcgi_temp_path " +
                         d + "/f; uwsgi_temp_path " + d +
                         "/u; scgi_temp_path " + d +
                         "/s;\n"
                         "  server {\n"
                         "    listen 127.0.0.1:" +
                         std::to_string(port) +
                         " ssl;\n"
                         "    ssl_certificate " +
                         d +
                         "/cert.pem;\n"
                         "    ssl_certificate_key " +
                         d +
                         "/key.pem;\n"
                         "    location /kinesphere/ {\n"
                         "      auth_basic \"Dance archive\";\n"
                         "      auth_basic_user_file " +
                         d +
                         "/htpasswd;\n"
                         "      proxy_pass http://127.0.0.1:" +
                         std::to_string(s->port()) +
                         "/;\n"
                         "      proxy_set_header Authorization \"\";\n"
                         "      client_max_body_size 1k;\n"
                         "    }\n"
                         "  }\n}\n");
  testing::ServeProcess nginx;
  ASSERT_TRUE(nginx.Spawn(
      "/usr/sbin/nginx",
      {"-c", dir.file("nginx.conf"), "-p", d, "-e", d + "/error.log"}));
  const auto curl = [&](const std::string& args, const std::string& path) {
    const std::string out = dir.file("curl.out");
    std::string cmd = "curl -sk -o " + Quote(out) + " -w '%{http_code}' " +
                      args + " " +
                      Quote("https://127.0.0.1:" + std::to_string(port) + path);
    std::string code;
    if (FILE* p = popen(cmd.c_str(), "r")) {
      char buf[16] = "";
      if (fgets(buf, sizeof buf, p)) code = buf;
      pclose(p);
    }
    std::string body;
    if (fs::exists(out)) {
      body = testing::ReadFile(out);
      fs::remove(out);
    }
    return std::make_pair(code, body);
  };
  std::pair<std::string, std::string> home;
  for (int i = 0; i < 50; ++i) {  // until nginx listens
    home = curl("-u archivist:s3cret", "/kinesphere/");
    if (home.first == "200") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(home.first, "200") << testing::ReadFile(dir.file("error.log"));
  EXPECT_NE(home.second.find("class=\"performance\""), std::string::npos);
  EXPECT_EQ(curl("", "/kinesphere/").first, "401");
  EXPECT_EQ(curl("-u archivist:wrong", "/kinesphere/").first, "401");
  // The page's links, followed as a browser would, stay under the prefix.
  int followed = 0;
  for (const std::string& href : Links(home.second)) {
    if (href.rfind("performances/", 0) != 0 || followed >= 2) continue;
    const auto got = curl("-u archivist:s3cret", "/kinesphere/" + href);
    EXPECT_EQ(got.first, "200") << href;
    for (const std::string& inner : Links(got.second))
      if (inner.rfind("../keyframes/", 0) == 0) {
        const std::string t = Resolve("/kinesphere/" + href, inner);
        EXPECT_EQ(t.rfind("/kinesphere/keyframes/", 0), 0u) << t;
        EXPECT_EQ(curl("-u archivist:s3cret", t).first, "200") << t;
        break;
      }
    ++followed;
  }
  EXPECT_EQ(followed, 2);
  nginx.Stop();
}

}  // namespace
}  // namespace kinesphere
