// Telling a slip of the keyboard from another word (internal): for "did you
// mean" in messages about subcommands, options and metadata columns.
#ifndef KINESPHERE_UTIL_NEAREST_NAME_H_
#define KINESPHERE_UTIL_NEAREST_NAME_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace kinesphere::internal {

// The optimal string alignment distance between `a` and `b`: how many
// insertions, deletions, substitutions and swaps of two neighbouring bytes
// make one the other, ASCII letters compared ignoring case. Stops counting
// at `limit` (returns limit + 1 when the distance is larger): O(|a| x |b|)
// time at most, O(|b|) memory.
std::size_t EditDistance(std::string_view a, std::string_view b,
                         std::size_t limit = 2);

// The candidate nearest to `word` when `word` is likely a slip for it: at
// most 2 edits (a difference of case alone is none), fewer edits than
// `word` has bytes, and not `word` itself; the first of the nearest on a
// tie. "" when none is that near.
std::string NearestName(std::string_view word,
                        const std::vector<std::string>& candidates);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_NEAREST_NAME_H_
