// Helpers shared by the tests: temporary directories, the fixtures and the
// real data in ../shared/mocap, running the programs.
#ifndef KINESPHERE_TESTS_TEST_SUPPORT_H_
#define KINESPHERE_TESTS_TEST_SUPPORT_H_

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "kinesphere/motion.h"

namespace kinesphere::testing {

// A fresh directory under the system temp dir, removed with its contents
// when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const {
    return (path_ / name).string();
  }

 private:
  std::filesystem::path path_;
};

std::string FixturePath(const std::string& relative);  // fixtures/<relative>
// The real data directory (../shared/mocap beside the project), or "" when
// it is absent.
std::string SharedMocapDir();
std::string ReadFile(const std::string& path);
void WriteFile(const std::string& path, const std::string& bytes);

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs build/bin/<program> with `args` (already shell-quoted by Quote where
// needed), capturing stdout and stderr.
CommandResult RunProgram(const std::string& program, const std::string& args);
std::string Quote(const std::string& s);

// Headless Chromium (Debian's `chromium`): its path, or "" when it is not
// installed. ChromiumDumpDom loads `url` (file:// or http://127.0.0.1)
// with scripts on, waits for it (at most `timeout_s`) and returns the DOM
// as serialised after the page's scripts ran ("" on failure, with `err`
// saying why). With `screenshot` set it also writes a 1400x900 PNG there.
std::string ChromiumPath();
std::string ChromiumDumpDom(const std::string& url, std::string* err,
                            int timeout_s = 60,
                            const std::string& screenshot = "");

// Whether the committed fixture fixtures/<relative> holds exactly `bytes`
// (what the project's generator makes of it), with a failure naming it as
// stale otherwise. With KINESPHERE_REGENERATE_FIXTURES set it first writes
// `bytes` there.
bool MatchesFixture(const std::string& relative, const std::string& bytes);

// Whether one of `m`'s warnings contains `part`; all of them, one a line
// (for failure messages).
bool HasWarning(const Motion& m, const std::string& part);
std::string AllWarnings(const Motion& m);

// A minimal XML well-formedness check (for the SVG pictures): tags balance
// and nest, attributes are quoted, '&' only starts a known entity, no '<'
// inside text or attributes; *why says what is wrong.
bool WellFormedXml(const std::string& xml, std::string* why);

// A marker take made from `skeleton` (a BVH take): one marker per canonical
// joint, at the joint MapSkeleton finds, labelled as the built-in marker
// rules know them (PELV, STRN, C7, HEAD, LSHO, LELB, LWRI, LHIP, LKNE,
// LANK, LTOE, ...): the same body, seen as markers. Metres, the skeleton's
// axes; format "trc".
Motion MarkerTakeOf(const Motion& skeleton);
// `m` as a TRC file (tab-separated, metres; a missing point is an empty
// cell).
std::string TrcText(const Motion& m);

}  // namespace kinesphere::testing

// Skips the current test, saying why, when ../shared/mocap is absent.
#define KINESPHERE_REQUIRE_SHARED_MOCAP(dir_var)                          \
  const std::string dir_var = ::kinesphere::testing::SharedMocapDir();    \
  if (dir_var.empty())                                                    \
  GTEST_SKIP() << "../shared/mocap is absent (a user's clone has none): " \
                  "real-data test skipped"

#endif  // KINESPHERE_TESTS_TEST_SUPPORT_H_
