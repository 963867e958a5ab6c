// Finding text in text in linear time (internal).
#ifndef KINESPHERE_UTIL_TEXT_SEARCH_H_
#define KINESPHERE_UTIL_TEXT_SEARCH_H_

#include <cctype>
#include <cstddef>
#include <string_view>
#include <vector>

namespace kinesphere::internal {

// Whether `needle` occurs in `hay`, ASCII letters compared ignoring case
// (other bytes as they are). Knuth-Morris-Pratt: at most 2 * (|hay| +
// |needle|) character comparisons whatever the texts (a naive scan costs
// |hay| * |needle| on "aaaa..." and "aa...ab"); `*steps`, when given, gets
// the count.
inline bool ContainsIgnoreCase(std::string_view hay, std::string_view needle,
                               std::size_t* steps = nullptr) {
  std::size_t count = 0;
  const auto low = [](char c) {
    return static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  };
  bool found = needle.empty();
  if (!found && needle.size() <= hay.size()) {
    // fail[i]: the longest proper border of needle[0..i].
    std::vector<std::size_t> fail(needle.size(), 0);
    for (std::size_t i = 1, k = 0; i < needle.size(); ++i) {
      while (k > 0 && low(needle[i]) != low(needle[k])) {
        k = fail[k - 1];
        ++count;
      }
      ++count;
      if (low(needle[i]) == low(needle[k])) ++k;
      fail[i] = k;
    }
    for (std::size_t i = 0, k = 0; i < hay.size(); ++i) {
      while (k > 0 && low(hay[i]) != low(needle[k])) {
        k = fail[k - 1];
        ++count;
      }
      ++count;
      if (low(hay[i]) == low(needle[k])) ++k;
      if (k == needle.size()) {
        found = true;
        break;
      }
    }
  }
  if (steps != nullptr) *steps = count;
  return found;
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_TEXT_SEARCH_H_
