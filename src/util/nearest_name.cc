#include "util/nearest_name.h"

#include <algorithm>
#include <cctype>
#include <vector>

namespace kinesphere::internal {
namespace {

bool Same(char a, char b) {
  return std::tolower(static_cast<unsigned char>(a)) ==
         std::tolower(static_cast<unsigned char>(b));
}

}  // namespace

std::size_t EditDistance(std::string_view a, std::string_view b,
                         std::size_t limit) {
  const std::size_t n = a.size(), m = b.size();
  if ((n > m ? n - m : m - n) > limit) return limit + 1;
  // Three rows of the table: i - 2, i - 1, i.
  std::vector<std::size_t> before(m + 1), last(m + 1), row(m + 1);
  for (std::size_t j = 0; j <= m; ++j) last[j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    row[0] = i;
    std::size_t smallest = row[0];
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = Same(a[i - 1], b[j - 1]) ? 0 : 1;
      std::size_t d =
          std::min({last[j] + 1, row[j - 1] + 1, last[j - 1] + cost});
      if (i > 1 && j > 1 && Same(a[i - 1], b[j - 2]) &&
          Same(a[i - 2], b[j - 1]))
        d = std::min(d, before[j - 2] + 1);
      row[j] = d;
      smallest = std::min(smallest, d);
    }
    if (smallest > limit) return limit + 1;
    std::swap(before, last);
    std::swap(last, row);
  }
  return std::min(last[m], limit + 1);
}

std::string NearestName(std::string_view word,
                        const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = 3;
  for (const std::string& c : candidates) {
    if (c == word) continue;
    const std::size_t d = EditDistance(word, c, 2);  // 0: only the case
    if (d >= word.size() || d >= best_d) continue;
    best = c;
    best_d = d;
  }
  return best;
}

}  // namespace kinesphere::internal
