// Line:column of a byte offset in a text, for error messages (internal).
#ifndef KINESPHERE_FORMATS_TEXT_POSITION_H_
#define KINESPHERE_FORMATS_TEXT_POSITION_H_

#include <cstddef>
#include <string>
#include <string_view>

#include "kinesphere/status.h"
#include "util/text_util.h"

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

// "path:line:col: expected <what>, found '<found>'" (long garbage cut to 40
// bytes and "...", control characters escaped).
inline Status ExpectedAt(const std::string& path, std::string_view text,
                         std::size_t offset, const std::string& what,
                         std::string_view found) {
  std::string shown = EscapeControl(found.substr(0, 40));
  if (found.size() > 40) shown += "...";
  return Status::Corrupt(Where(path, text, offset) + ": expected " + what +
                         ", found '" + shown + "'");
}

// The same where a line ends at `offset` (its end, before any '\r\n').
inline Status ExpectedAtEndOfLine(const std::string& path,
                                  std::string_view text, std::size_t offset,
                                  const std::string& what) {
  return Status::Corrupt(Where(path, text, offset) + ": expected " + what +
                         ", found end of line");
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_FORMATS_TEXT_POSITION_H_
