#include "ingest/walk.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "test_support.h"

namespace kinesphere::internal {
namespace {

namespace fs = std::filesystem;
using ::kinesphere::testing::TempDir;
using ::kinesphere::testing::WriteFile;
using V = IgnoreRules::Verdict;

V Decide(const IgnoreRules& r, const std::string& rel, bool folder = false) {
  return r.Decide(rel, folder, nullptr);
}

TEST(IgnoreRules, NamesMatchAtAnyDepthAndPathsFromTheFilesFolder) {
  const IgnoreRules r(
      "# a comment\n\ncalibration.bvh\n*.tmp.bvh\nsessions/*/warmup.c3d\n",
      "x");
  EXPECT_EQ(Decide(r, "calibration.bvh"), V::kIgnore);
  EXPECT_EQ(Decide(r, "a/b/calibration.bvh"), V::kIgnore);
  EXPECT_EQ(Decide(r, "a/take.tmp.bvh"), V::kIgnore);
  EXPECT_EQ(Decide(r, "sessions/s1/warmup.c3d"), V::kIgnore);
  EXPECT_EQ(Decide(r, "old/sessions/s1/warmup.c3d"), V::kNone);
  EXPECT_EQ(Decide(r, "xcalibration.bvh"), V::kNone);  // whole names only
  EXPECT_EQ(Decide(r, "calibration.bvh.bak"), V::kNone);
}

TEST(IgnoreRules, FoldersOnlyAnchorsNegationAndTheLastLineDecides) {
  const IgnoreRules r(
      "raw/\n/top.bvh\n*.bvh\n!keep.bvh\n**/deep/*.c3d\n\\#hash.bvh\r\n", "x");
  EXPECT_EQ(Decide(r, "raw", /*folder=*/true), V::kIgnore);
  EXPECT_EQ(Decide(r, "a/raw", true), V::kIgnore);
  EXPECT_EQ(Decide(r, "raw.c3d"), V::kNone);  // a file named raw: kept
  int line = 0;
  EXPECT_EQ(r.Decide("keep.bvh", false, &line), V::kKeep);
  EXPECT_EQ(line, 4);
  EXPECT_EQ(r.Decide("other.bvh", false, &line), V::kIgnore);
  EXPECT_EQ(line, 3);
  EXPECT_EQ(Decide(r, "x/deep/a.c3d"), V::kIgnore);
  EXPECT_EQ(Decide(r, "deep/a.c3d"), V::kIgnore);  // ** is also no folder
  EXPECT_EQ(Decide(r, "top.c3d"), V::kNone);
  EXPECT_TRUE(IgnoreRules("# only a comment\n\n", "x").empty());
}

// Everything a walk leaves out is named: ignored entries with the line
// that decided, and ignore files above a PATH apply to it too.
TEST(Walk, IgnoreFilesAboveAndInsideTheFoldersApply) {
  TempDir dir;
  const fs::path root = dir.path() / "arch";
  for (const char* f :
       {"a.bvh", "sub/b.bvh", "sub/c.bvh", "sub/raw/d.bvh", "sub/keep.bvh"}) {
    fs::create_directories((root / f).parent_path());
    WriteFile((root / f).string(), "x");
  }
  WriteFile((root / ".kinesphereignore").string(), "c.bvh\n");
  WriteFile((root / "sub" / ".kinesphereignore").string(), "raw/\n");
  WalkResult w;
  ASSERT_TRUE(Walk({(root / "sub").string()}, &w).ok());
  const std::string s = StoredPath((root / "sub").string());
  EXPECT_EQ(w.files, (std::vector<std::string>{s + "/b.bvh", s + "/keep.bvh"}));
  EXPECT_EQ(w.ignored,
            (std::vector<std::string>{
                (root / "sub/c.bvh").string() + " (" +
                    (root / ".kinesphereignore").string() + ":1)",
                (root / "sub/raw").string() + "/ (" +
                    (root / "sub/.kinesphereignore").string() + ":1)"}));
  EXPECT_EQ(w.ignored_paths,
            (std::vector<std::string>{s + "/c.bvh", s + "/raw/"}));
}

}  // namespace
}  // namespace kinesphere::internal
