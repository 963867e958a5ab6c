// Line:column of a byte offset in a text, for error messages (internal).
#ifndef KINESPHERE_FORMATS_TEXT_POSITION_H_
#define KINESPHERE_FORMATS_TEXT_POSITION_H_

#include <cstddef>
#include <string>
#include <string_view>

namespace kinesphere::internal {

struct TextPosition {
  std::size_t line = 1;    // 1-based
  std::size_t column = 1;  // 1-based, in bytes
};

// O(offset): meant for the error path only.
inline TextPosition PositionOf(std::string_view text, std::size_t offset) {
  TextPosition pos;
  if (offset > text.size()) offset = text.size();
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++pos.line;
      pos.column = 1;
    } else {
      ++pos.column;
    }
  }
  return pos;
}

// "path:line:col"
inline std::string Where(const std::string& path, std::string_view text,
                         std::size_t offset) {
  TextPosition p = PositionOf(text, offset);
  return path + ":" + std::to_string(p.line) + ":" + std::to_string(p.column);
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_FORMATS_TEXT_POSITION_H_
