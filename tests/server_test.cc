// Tests of kinesphere::Server (src/serve/server.cc, src/serve/pages.cc):
// every page and API on an ephemeral loopback port, the JSON against
// kinesphere-query's, escaping, errors, the index following the catalog,
// read-only-ness, and (when Chromium is installed) the rendered pages.
// Set KINESPHERE_SCREENSHOT_DIR to keep the browser's screenshots.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <thread>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/serve.h"
#include "loopback_http.h"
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
      {"/api/performances/" + id + "?all=1", "application/json",
       "\"selected\": false"},
      {"/compare", "text/html", "<select name=\"b\">"},
      {"/compare?a=" + id, "text/html", "selected"},
      {"/compare?a=" + id + "&b=" + std::to_string(perfs[1].id), "text/html",
       "class=\"pair\""},
      {"/api/compare?a=" + id + "&b=" + std::to_string(perfs[1].id),
       "application/json", "\"alignment\""},
      {"/api/performances/" + id + "/svg", "image/svg+xml", "<svg"},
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
    EXPECT_EQ(g.body.find("<script"), std::string::npos) << target;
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

}  // namespace
}  // namespace kinesphere
