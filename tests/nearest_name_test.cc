// "Did you mean": EditDistance and NearestName (src/util/nearest_name.cc).
#include "util/nearest_name.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace kinesphere::internal {
namespace {

TEST(NearestName, EditDistanceCountsEditsAndSwapsIgnoringCase) {
  EXPECT_EQ(EditDistance("list", "list"), 0u);
  EXPECT_EQ(EditDistance("LIST", "list"), 0u);
  EXPECT_EQ(EditDistance("lst", "list"), 1u);
  EXPECT_EQ(EditDistance("lsit", "list"), 1u);  // a swap is one edit
  EXPECT_EQ(EditDistance("sumary", "summary"), 1u);
  EXPECT_EQ(EditDistance("performr", "performer"), 1u);
  EXPECT_EQ(EditDistance("prformr", "performer"), 2u);
  EXPECT_EQ(EditDistance("", "ab"), 2u);
  // Beyond the limit it says limit + 1, whatever the real distance.
  EXPECT_EQ(EditDistance("frobnicate", "list"), 3u);
  EXPECT_EQ(EditDistance("abcdef", "uvwxyz", 4), 5u);
  EXPECT_EQ(EditDistance("abcdef", "uvwxyz", 6), 6u);
  // Long words cost |a| x |b| at most, and less when the lengths differ.
  EXPECT_EQ(EditDistance(std::string(100000, 'a'), "b"), 3u);
}

TEST(NearestName, SuggestsOnlyLikelySlips) {
  const std::vector<std::string> subs = {
      "list", "summary", "pose", "similar", "compare", "info", "pose-of"};
  EXPECT_EQ(NearestName("lst", subs), "list");
  EXPECT_EQ(NearestName("sumary", subs), "summary");
  EXPECT_EQ(NearestName("compre", subs), "compare");
  EXPECT_EQ(NearestName("Info", subs), "info");
  EXPECT_EQ(NearestName("poseof", subs), "pose-of");
  EXPECT_EQ(NearestName("list", subs), "");  // itself: nothing to suggest
  EXPECT_EQ(NearestName("help", subs), "");
  EXPECT_EQ(NearestName("frobnicate", subs), "");
  EXPECT_EQ(NearestName("x", subs), "");  // one byte: any word is 1 away
  EXPECT_EQ(NearestName("ls", subs), "");
  EXPECT_EQ(NearestName("--formt", {"--format", "--db", "--where"}),
            "--format");
  EXPECT_EQ(NearestName("performr", {"piece", "performer", "style"}),
            "performer");
}

}  // namespace
}  // namespace kinesphere::internal
