// kinesphere-serve's phrase search (src/serve/phrase_page.cc and its
// routes in src/serve/handlers.cc): the API is kinesphere-query phrase's
// JSON byte for byte, the page shows each match with its part of the
// curve, the performance page has the form, and bad requests say why.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/serve.h"
#include "loopback_http.h"
#include "serve/phrase_page.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using testing::Quote;
using testing::RunProgram;
using testing::TempDir;

// Generated dances, one of them danced again (slower, turned) in another.
struct Archive {
  TempDir dir;
  std::string db;
  std::int64_t source = 0, planted = 0;
  Archive() {
    fs::create_directories(dir.path() / "takes");
    synth::SynthOptions o;
    o.dance = true;
    o.frames = 12 * 60;
    const std::string source_bvh = synth::SynthesizeBvh(o);
    synth::RewriteOptions r;
    r.knots = {{0, 2}, {6, 6}, {10, 10}};  // 2..6 s 1.5x slower at 0..6 s
    r.yaw_deg = 40;
    std::string error;
    testing::WriteFile(dir.file("takes/source.bvh"), source_bvh);
    testing::WriteFile(dir.file("takes/planted.bvh"),
                       synth::RewriteBvh(source_bvh, r, &error));
    for (std::uint32_t seed = 2; seed < 5; ++seed) {
      o.seed = seed;
      testing::WriteFile(dir.file("takes/d" + std::to_string(seed) + ".bvh"),
                         synth::SynthesizeBvh(o));
    }
    // The planted copy is named by a manifest (its names on the page).
    testing::WriteFile(dir.file("takes/kinesphere.csv"),
                       "path,performer,piece,style\n"
                       "planted.bvh,Ana Ruiz,Bolero,flamenco\n");
    db = dir.file("a.db");
    IngestOptions io;
    io.db_path = db;
    io.paths = {dir.file("takes")};
    io.jobs = 1;
    Result<IngestReport> rep = Ingest(io);
    EXPECT_TRUE(rep.ok()) << rep.status().message();
    auto c = Catalog::Open(db, false);
    EXPECT_TRUE(c.ok());
    source = (*c)->FindOne("source.bvh")->id;
    planted = (*c)->FindOne("planted.bvh")->id;
  }
};

std::unique_ptr<Server> StartOn(const std::string& db) {
  ServeOptions o;
  o.db_path = db;
  o.port = 0;
  Result<std::unique_ptr<Server>> s = Server::Start(o);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? std::move(s).value() : nullptr;
}

testing::HttpReply Get(const Server& s, const std::string& target) {
  return testing::HttpGet(s.port(), target, {});
}

TEST(ServePhrase, ApiJsonIsTheCommandsJson) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const std::string id = std::to_string(a.source);
  const struct {
    std::string target, args;
  } pairs[] = {
      {"/api/performances/" + id + "/phrase?from=2&to=6",
       "phrase " + id + " --from 2 --to 6 --format json"},
      {"/api/performances/" + id + "/phrase?from=2.5&to=5.5&n=2&exclude_self=1",
       "phrase " + id +
           " --from 2.5 --to 5.5 -n 2 --exclude-self --format json"},
  };
  for (const auto& p : pairs) {
    const testing::CommandResult cli =
        RunProgram("kinesphere-query", "--db " + Quote(a.db) + " " + p.args);
    ASSERT_EQ(cli.exit_code, 0) << p.args << ": " << cli.err;
    // Twice: the second answer comes from the rows kept in memory.
    for (int i = 0; i < 2; ++i) {
      const testing::HttpReply g = Get(*s, p.target);
      ASSERT_EQ(g.status, 200) << p.target << ": " << g.body;
      EXPECT_EQ(g.body, cli.out) << p.target;
    }
  }
  // The planted phrase is the best match of the first.
  const testing::HttpReply g = Get(*s, pairs[0].target);
  EXPECT_NE(g.body.find("planted.bvh"), std::string::npos);
  EXPECT_LT(g.body.find("planted.bvh"), g.body.find("d2.bvh"));
}

TEST(ServePhrase, ThePageShowsEachMatchWithItsCurve) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const std::string id = std::to_string(a.source);
  // The performance page asks for a phrase.
  const testing::HttpReply perf = Get(*s, "/performances/" + id);
  ASSERT_EQ(perf.status, 200);
  EXPECT_NE(perf.body.find("action=\"../performances/" + id + "/phrase\""),
            std::string::npos);
  // The form alone, without a window.
  const testing::HttpReply form = Get(*s, "/performances/" + id + "/phrase");
  ASSERT_EQ(form.status, 200) << form.body;
  EXPECT_NE(form.body.find("name=\"from\""), std::string::npos);
  EXPECT_EQ(form.body.find("phrase-match"), std::string::npos);
  const testing::HttpReply page =
      Get(*s, "/performances/" + id + "/phrase?from=2&to=6&n=3");
  ASSERT_EQ(page.status, 200) << page.body;
  // Each curve is well-formed SVG.
  for (std::size_t at = page.body.find("<svg"); at != std::string::npos;
       at = page.body.find("<svg", at + 1)) {
    const std::size_t end = page.body.find("</svg>", at);
    ASSERT_NE(end, std::string::npos);
    std::string why;
    EXPECT_TRUE(
        testing::WellFormedXml(page.body.substr(at, end + 6 - at), &why))
        << why;
  }
  // The planted copy is a match, named by its manifest's columns.
  EXPECT_NE(page.body.find("performer Ana Ruiz \xC2\xB7 piece Bolero \xC2\xB7 "
                           "style flamenco"),
            std::string::npos)
      << page.body;
  std::size_t matches = 0;
  for (std::size_t at = page.body.find("class=\"result phrase-match\"");
       at != std::string::npos;
       at = page.body.find("class=\"result phrase-match\"", at + 1))
    ++matches;
  EXPECT_EQ(matches, 3u);
  // The query's curve and each match's: a line and the shaded match.
  std::size_t curves = 0;
  for (std::size_t at = page.body.find("<svg class=\"phrase-curve\"");
       at != std::string::npos;
       at = page.body.find("<svg class=\"phrase-curve\"", at + 1))
    ++curves;
  EXPECT_EQ(curves, 4u);
  EXPECT_NE(page.body.find("<polyline"), std::string::npos);
  // Key poses of the matches drawn (the query's too).
  EXPECT_NE(page.body.find("<div class=\"figure\">"), std::string::npos);
  EXPECT_NE(page.body.find("the key pose at "), std::string::npos);
  EXPECT_NE(page.body.find("../../performances/" + std::to_string(a.planted)),
            std::string::npos);
  EXPECT_NE(page.body.find("api/performances/" + id +
                           "/phrase?from=2.000&amp;to=6.000&amp;n=3"),
            std::string::npos);
}

TEST(ServePhrase, BadRequestsSayWhy) {
  Archive a;
  auto s = StartOn(a.db);
  ASSERT_NE(s, nullptr);
  const std::string base = "/api/performances/" + std::to_string(a.source);
  const struct {
    std::string target;
    int status;
    std::string says;
  } cases[] = {
      {base + "/phrase?from=6&to=2", 400, "must be before --to"},
      {base + "/phrase?from=2&to=2.5", 400, "1 s to 30 s long"},
      {base + "/phrase?from=2&to=60", 400, "is outside"},
      {base + "/phrase?from=abc&to=3", 400, "from must be a time in seconds"},
      {base + "/phrase?to=3", 400, "--from S --to E"},
      {base + "/phrase?from=1&to=3&bogus=1", 400, "bogus"},
      {"/api/performances/999999/phrase?from=1&to=3", 404, "999999"},
      {"/performances/999999/phrase?from=1&to=3", 404, "999999"},
  };
  for (const auto& c : cases) {
    const testing::HttpReply g = Get(*s, c.target);
    EXPECT_EQ(g.status, c.status) << c.target << ": " << g.body;
    EXPECT_NE(g.body.find(c.says), std::string::npos)
        << c.target << ": " << g.body;
  }
}

TEST(ServePhrase, SliceOfClipsToTheTake) {
  const std::vector<double> v = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  internal::CurveSlice s = internal::SliceOf(v, 10, 0.3, 0.5, 0.1);
  EXPECT_EQ(s.first, 2);
  EXPECT_EQ(s.volume_l, std::vector<double>({3, 4, 5, 6, 7}));
  s = internal::SliceOf(v, 10, 0.5, 2.0, 1.0);
  EXPECT_EQ(s.first, 0);
  EXPECT_EQ(s.volume_l.size(), 10u);
}

}  // namespace
}  // namespace kinesphere
