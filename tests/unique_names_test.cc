// Tests of MakeNamesUnique (src/formats/unique_names.cc), which the C3D
// reader uses for duplicate POINT:LABELS.
#include "formats/unique_names.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace kinesphere::internal {
namespace {

TEST(UniqueNames, DuplicatesGetTheFirstFreeSuffixInOrder) {
  std::vector<std::string> names = {"A", "A", "A#2", "A", "B", "", ""};
  std::size_t lookups = 0;
  EXPECT_EQ(MakeNamesUnique(&names, &lookups), 4u);
  EXPECT_EQ(names, (std::vector<std::string>{"A", "A#2", "A#2#2", "A#3", "B",
                                             "", "#2"}));
  EXPECT_LE(lookups, 2 * names.size());
}

TEST(UniqueNames, SuffixesAlreadyTakenAreSkipped) {
  std::vector<std::string> names = {"A#2", "A#3", "A", "A", "A#4"};
  EXPECT_EQ(MakeNamesUnique(&names), 2u);
  EXPECT_EQ(names,
            (std::vector<std::string>{"A#2", "A#3", "A", "A#4", "A#4#2"}));
}

// Issue 9, fault 4: 65,025 copies of one C3D label took about 3 minutes,
// every copy trying "#2", "#3", ... from the start (n^2 / 2 look-ups, about
// 2e9). The look-ups must stay linear.
TEST(UniqueNames, RegressionSixtyFiveThousandCopiesTakeLinearLookups) {
  const std::size_t n = 65025;
  std::vector<std::string> names(n, "A");
  std::size_t lookups = 0;
  EXPECT_EQ(MakeNamesUnique(&names, &lookups), n - 1);
  EXPECT_LE(lookups, 2 * n);
  EXPECT_EQ(names[0], "A");
  EXPECT_EQ(names[1], "A#2");
  EXPECT_EQ(names[n - 1], "A#" + std::to_string(n));
}

}  // namespace
}  // namespace kinesphere::internal
