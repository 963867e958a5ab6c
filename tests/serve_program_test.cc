// Tests of the kinesphere-serve program (serve/main.cc): its options and
// messages, $KINESPHERE_DB and --version like the other programs, and what
// it says when it starts.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "kinesphere/ingest.h"
#include "loopback_http.h"
#include "serve_process.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using testing::Quote;
using testing::RunProgram;

std::string Bin() {
  return std::string(KINESPHERE_BIN_DIR) + "/kinesphere-serve";
}

std::string MakeCatalog(const testing::TempDir& dir) {
  testing::WriteFile(dir.file("t.bvh"), synth::SynthesizeBvh({}));
  IngestOptions io;
  io.db_path = dir.file("k.db");
  io.paths = {dir.file("t.bvh")};
  io.jobs = 1;
  EXPECT_TRUE(Ingest(io).ok());
  return io.db_path;
}

TEST(KinesphereServe, HasVersionAndSpeaksInItsOwnVoice) {
  const testing::CommandResult v = RunProgram("kinesphere-serve", "--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.out.rfind("kinesphere-serve ", 0), 0u) << v.out;
  // The programs' shared voice (cli/cli_errors.h).
  for (const auto& [args, says] :
       std::vector<std::pair<std::string, std::string>>{
           {"--port abc",
            "kinesphere-serve: --port: 'abc' is not a whole number"},
           {"--port 70000",
            "kinesphere-serve: --port: must be between 0 and 65535"},
           {"--threads 0", "kinesphere-serve: --threads: must be between 1"},
           {"--port", "kinesphere-serve: --port needs a value"},
           {"--bogus", "kinesphere-serve: unknown option '--bogus'"},
           {"archive.db",
            "kinesphere-serve: unexpected argument 'archive.db'"}}) {
    const testing::CommandResult r = RunProgram("kinesphere-serve", args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.err.rfind(says, 0), 0u) << args << ": " << r.err;
  }
}

TEST(KinesphereServe, ANetworkAddressNeedsAChoiceAndABadTokenFileIsNamed) {
  testing::TempDir dir;
  const std::string db = MakeCatalog(dir);
  const testing::CommandResult wide = RunProgram(
      "kinesphere-serve", "--db " + Quote(db) + " --host 0.0.0.0 --port 0");
  EXPECT_EQ(wide.exit_code, 2);
  EXPECT_NE(wide.err.find("--token-file FILE"), std::string::npos) << wide.err;
  EXPECT_NE(wide.err.find("--public"), std::string::npos);
  const testing::CommandResult token =
      RunProgram("kinesphere-serve", "--db " + Quote(db) + " --token-file " +
                                         Quote(dir.file("none")));
  EXPECT_EQ(token.exit_code, 2);
  EXPECT_NE(token.err.find(dir.file("none")), std::string::npos) << token.err;
}

// Regression (issue 19, polish): kinesphere-serve ignored $KINESPHERE_DB,
// which kinesphere-index and kinesphere-query honour.
TEST(KinesphereServe, HonoursKinesphereDbAndSaysWhoMaySee) {
  testing::TempDir dir;
  const std::string db = MakeCatalog(dir);
  testing::ServeProcess p;
  ASSERT_TRUE(p.Start(Bin(), {"--port", "0", "-q"}, 0, {"KINESPHERE_DB=" + db}))
      << p.output();
  EXPECT_NE(p.output().find("serving " + db + " on http://127.0.0.1:"),
            std::string::npos)
      << p.output();
  EXPECT_NE(p.output().find("access: this machine only"), std::string::npos);
  EXPECT_EQ(testing::HttpGet(p.port(), "/api/performances").status, 200);
  p.Stop();
  // With a token: the first one-time link, and it works.
  const std::string token = dir.file("token");
  testing::WriteFile(token, "s3cret-token-0123456789\n");
  ::chmod(token.c_str(), 0600);
  testing::ServeProcess t;
  ASSERT_TRUE(
      t.Start(Bin(), {"--db", db, "--port", "0", "--token-file", token, "-q"}))
      << t.output();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const std::string out = t.output();
  const std::size_t at = out.find("/login?once=");
  ASSERT_NE(at, std::string::npos) << out;
  const std::string target = out.substr(at, out.find('\n', at) - at);
  EXPECT_EQ(testing::HttpGet(t.port(), "/").status, 401);
  EXPECT_EQ(testing::HttpGet(t.port(), target).status, 303);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_NE(t.output().find("the next one:"), std::string::npos) << t.output();
}

TEST(KinesphereServe, LogsOneLinePerRequestUnlessQuiet) {
  testing::TempDir dir;
  const std::string db = MakeCatalog(dir);
  testing::ServeProcess p;
  ASSERT_TRUE(p.Start(Bin(), {"--db", db, "--port", "0"})) << p.output();
  EXPECT_EQ(testing::HttpGet(p.port(), "/nothing%1b").status, 404);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string err = p.err();
  EXPECT_NE(err.find("\"GET /nothing%1b HTTP/1.1\" 404 "), std::string::npos)
      << err;
}

}  // namespace
}  // namespace kinesphere
