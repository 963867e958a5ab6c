#include "util/text_output.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

namespace kinesphere::internal {
namespace {

TEST(TextOutput, DisplayWidthCountsColumnsNotBytes) {
  EXPECT_EQ(DisplayWidth(""), 0u);
  EXPECT_EQ(DisplayWidth("hagoromo.bvh"), 12u);
  EXPECT_EQ(DisplayWidth("\xE7\xBE\xBD\xE8\xA1\xA3"), 4u);  // 羽衣: 6 bytes
  EXPECT_EQ(DisplayWidth("\xE3\x81\xAE"), 2u);              // の (kana)
  EXPECT_EQ(DisplayWidth("\xEC\x9D\xB4"), 2u);              // 이 (Hangul)
  EXPECT_EQ(DisplayWidth("\xEF\xBC\xA1"), 2u);              // Ａ (fullwidth)
  EXPECT_EQ(DisplayWidth("\xF0\x9F\x92\x83"), 2u);          // 💃
  EXPECT_EQ(DisplayWidth("e\xCC\x81"), 1u);                 // e + combining
  EXPECT_EQ(DisplayWidth("caf\xC3\xA9"), 4u);               // café
  EXPECT_EQ(DisplayWidth("\xFF\xFE"), 2u);                  // not UTF-8
  EXPECT_EQ(DisplayWidth("a\xE7\xBE"), 3u);                 // cut short
}

// Columns after a CJK path were shifted left by a third of its bytes.
TEST(TextOutput, RegressionPrintTableLinesUpWideCharacters) {
  std::ostringstream out;
  PrintTable(out, {"path", "frames"},
             {{"/a/\xE7\xBE\xBD\xE8\xA1\xA3.bvh", "240"},  // /a/羽衣.bvh
              {"/a/hagoromo.bvh", "12"}},
             {false, true});
  std::istringstream in(out.str());
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 4u);
  for (const std::string& l : lines)
    EXPECT_EQ(DisplayWidth(l), DisplayWidth(lines[0])) << out.str();
  EXPECT_EQ(lines[2], "/a/\xE7\xBE\xBD\xE8\xA1\xA3.bvh         240");
  EXPECT_EQ(lines[3], "/a/hagoromo.bvh      12");
}

}  // namespace
}  // namespace kinesphere::internal
