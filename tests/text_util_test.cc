// Tests of the text helpers of src/util/text_util.h.
#include "util/text_util.h"

#include <gtest/gtest.h>

#include <string>

namespace kinesphere::internal {
namespace {

TEST(TextUtil, EscapeControlKeepsAMessageOnOneLine) {
  EXPECT_EQ(EscapeControl("plain text, UTF-8 \xc3\xa7"),
            "plain text, UTF-8 \xc3\xa7");
  EXPECT_EQ(EscapeControl(std::string("a\nb\rc\td\x1b[2J\x7f\0e", 14)),
            "a\\nb\\rc\\td\\x1b[2J\\x7f\\x00e");
  // Applying it again escapes nothing more.
  const std::string once = EscapeControl("x\ny");
  EXPECT_EQ(EscapeControl(once), once);
}

}  // namespace
}  // namespace kinesphere::internal
