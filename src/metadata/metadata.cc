#include "kinesphere/metadata.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include "util/file_io.h"
#include "util/text_search.h"
#include "util/text_util.h"

namespace kinesphere {
namespace fs = std::filesystem;

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (internal::IsBlank(s.front()) || s.front() == '\n'))
    s.remove_prefix(1);
  while (!s.empty() && (internal::IsBlank(s.back()) || s.back() == '\n'))
    s.remove_suffix(1);
  return s;
}

// The byte offset of the first byte of `s` that is not part of valid UTF-8,
// or npos.
std::size_t FirstInvalidUtf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    unsigned min = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xe0) == 0xc0) {
      extra = 1, min = 0x80;
    } else if ((c & 0xf0) == 0xe0) {
      extra = 2, min = 0x800;
    } else if ((c & 0xf8) == 0xf0) {
      extra = 3, min = 0x10000;
    } else {
      return i;
    }
    if (i + extra >= s.size()) return i;
    unsigned cp = c & (0x3f >> extra);
    for (int k = 1; k <= extra; ++k) {
      const unsigned char d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xc0) != 0x80) return i;
      cp = (cp << 6) | (d & 0x3f);
    }
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return i;
    i += extra + 1;
  }
  return std::string_view::npos;
}

// One record of CSV: its cells and the line it starts on.
struct Record {
  int line = 0;
  std::vector<std::string> cells;
};

// RFC 4180 records of `text` (LF or CRLF). A quoted field that is never
// closed is a warning: the line it opened on is dropped and parsing starts
// again on the next.
std::vector<Record> SplitRecords(std::string_view text,
                                 const std::string& shown,
                                 std::vector<std::string>* warnings) {
  std::vector<Record> out;
  std::size_t i = 0;
  int line = 1;
  while (i < text.size()) {
    Record r;
    r.line = line;
    const std::size_t record_start = i;
    const int record_line = line;
    std::string cell;
    bool quoted = false, was_quoted = false, ended = false, broken = false;
    while (i < text.size()) {
      const char c = text[i];
      if (quoted) {
        if (c == '"') {
          if (i + 1 < text.size() && text[i + 1] == '"') {
            cell += '"';
            i += 2;
            continue;
          }
          quoted = false;
          ++i;
          continue;
        }
        if (c == '\n') ++line;
        cell += c;
        ++i;
        continue;
      }
      if (c == '"' && Trim(cell).empty() && !was_quoted) {
        cell.clear();
        quoted = was_quoted = true;
        ++i;
        continue;
      }
      if (c == ',') {
        r.cells.push_back(was_quoted ? cell : std::string(Trim(cell)));
        cell.clear();
        was_quoted = false;
        ++i;
        continue;
      }
      if (c == '\n' ||
          (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n')) {
        i += c == '\r' ? 2 : 1;
        ++line;
        ended = true;
        break;
      }
      cell += c;
      ++i;
    }
    if (quoted) {
      // Never closed: the line it opened on is ignored, and reading goes
      // on from the next.
      warnings->push_back(shown + ":" + std::to_string(record_line) +
                          ": a quoted field is never closed (a stray \"?); "
                          "the line is ignored");
      const std::size_t eol = text.find('\n', record_start);
      i = eol == std::string_view::npos ? text.size() : eol + 1;
      line = record_line + 1;
      broken = true;
    }
    if (broken) continue;
    r.cells.push_back(was_quoted ? cell : std::string(Trim(cell)));
    (void)ended;
    out.push_back(std::move(r));
  }
  return out;
}

bool BlankRecord(const Record& r) {
  for (const std::string& c : r.cells)
    if (!Trim(c).empty()) return false;
  return true;
}

std::string NormalPattern(std::string_view cell) {
  std::string p(Trim(cell));
  std::replace(p.begin(), p.end(), '\\', '/');
  while (p.rfind("./", 0) == 0) p.erase(0, 2);
  std::string out;
  for (char c : p)
    if (!(c == '/' && !out.empty() && out.back() == '/')) out += c;
  return out;
}

// Glob match of one '/'-free pattern segment against one name segment.
bool MatchSegment(std::string_view p, std::string_view s) {
  std::size_t pi = 0, si = 0, star_p = std::string_view::npos, star_s = 0;
  while (si < s.size()) {
    if (pi < p.size() && p[pi] == '[') {
      const std::size_t close = p.find(']', pi + 2);
      if (close != std::string_view::npos) {
        std::string_view cls = p.substr(pi + 1, close - pi - 1);
        bool negate = !cls.empty() && (cls[0] == '!' || cls[0] == '^');
        if (negate) cls.remove_prefix(1);
        bool in = false;
        for (std::size_t k = 0; k < cls.size(); ++k) {
          if (k + 2 < cls.size() && cls[k + 1] == '-') {
            if (s[si] >= cls[k] && s[si] <= cls[k + 2]) in = true;
            k += 2;
          } else if (cls[k] == s[si]) {
            in = true;
          }
        }
        if (in != negate) {
          pi = close + 1;
          ++si;
          continue;
        }
      } else if (s[si] == '[') {
        ++pi;
        ++si;
        continue;
      }
    } else if (pi < p.size() && (p[pi] == '?' || p[pi] == s[si])) {
      ++pi;
      ++si;
      continue;
    } else if (pi < p.size() && p[pi] == '*') {
      star_p = pi++;
      star_s = si;
      continue;
    }
    if (star_p == std::string_view::npos) return false;
    pi = star_p + 1;
    si = ++star_s;
  }
  while (pi < p.size() && p[pi] == '*') ++pi;
  return pi == p.size();
}

std::vector<std::string_view> Segments(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t slash = s.find('/', start);
    const std::size_t end = slash == std::string_view::npos ? s.size() : slash;
    if (end > start) out.push_back(s.substr(start, end - start));
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return out;
}

bool MatchSegments(const std::vector<std::string_view>& p, std::size_t pi,
                   const std::vector<std::string_view>& s, std::size_t si) {
  while (pi < p.size()) {
    if (p[pi] == "**") {
      if (pi + 1 == p.size()) return true;
      for (std::size_t k = si; k < s.size(); ++k)
        if (MatchSegments(p, pi + 1, s, k)) return true;
      return false;
    }
    if (si >= s.size() || !MatchSegment(p[pi], s[si])) return false;
    ++pi;
    ++si;
  }
  return si == s.size();
}

}  // namespace

std::vector<std::string> OrderMetadataKeys(std::vector<std::string> keys) {
  auto rank = [](const std::string& k) {
    for (std::size_t i = 0; i < std::size(kUsualMetadataKeys); ++i)
      if (kUsualMetadataKeys[i] == k) return static_cast<int>(i);
    return static_cast<int>(std::size(kUsualMetadataKeys));
  };
  std::sort(keys.begin(), keys.end(),
            [&](const std::string& a, const std::string& b) {
              const int ra = rank(a), rb = rank(b);
              return ra != rb ? ra < rb : a < b;
            });
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

std::string NormalKey(std::string_view column) {
  std::string out;
  bool space = false;
  for (char c : Trim(column)) {
    if (internal::IsBlank(c) || c == '\n') {
      space = true;
      continue;
    }
    if (space && !out.empty()) out += '_';
    space = false;
    out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

std::vector<std::string> SplitTags(std::string_view cell) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= cell.size()) {
    std::size_t end = cell.find(';', start);
    if (end == std::string_view::npos) end = cell.size();
    std::string_view t = Trim(cell.substr(start, end - start));
    if (!t.empty() &&
        std::none_of(out.begin(), out.end(), [&](const std::string& o) {
          return internal::EqualsIgnoreCase(o, t);
        }))
      out.emplace_back(t);
    start = end + 1;
  }
  return out;
}

std::string NormalTags(std::string_view cell) {
  std::string out;
  for (const std::string& t : SplitTags(cell))
    out += (out.empty() ? "" : ";") + t;
  return out;
}

Manifest ParseManifest(std::string_view text, const std::string& shown,
                       const std::string& folder) {
  Manifest m;
  m.path = shown;
  m.folder = folder;
  auto warn = [&](int line, const std::string& what) {
    m.warnings.push_back(shown + ":" + std::to_string(line) + ": " + what);
  };
  if (text.size() >= 2 && ((text[0] == '\xff' && text[1] == '\xfe') ||
                           (text[0] == '\xfe' && text[1] == '\xff'))) {
    m.warnings.push_back(shown +
                         ": UTF-16 text, not UTF-8: the manifest is ignored "
                         "(save it as \"CSV UTF-8\")");
    return m;
  }
  if (text.find('\0') != std::string_view::npos) {
    m.warnings.push_back(shown +
                         ": holds NUL bytes, so it is not UTF-8 text (UTF-16 "
                         "without a byte-order mark?): the manifest is "
                         "ignored (save it as \"CSV UTF-8\")");
    return m;
  }
  if (text.rfind("\xef\xbb\xbf", 0) == 0) text.remove_prefix(3);
  std::vector<Record> records = SplitRecords(text, shown, &m.warnings);
  std::size_t r = 0;
  while (r < records.size() && BlankRecord(records[r])) ++r;
  if (r == records.size()) {
    m.warnings.push_back(shown + ": empty: no header row, no rows");
    return m;
  }
  const Record& header = records[r++];
  int path_col = -1;
  std::set<std::string> seen_columns;
  std::vector<int> use;  // per header cell: index into columns, or -1
  for (std::size_t c = 0; c < header.cells.size(); ++c) {
    if (FirstInvalidUtf8(header.cells[c]) != std::string_view::npos) {
      warn(header.line, "column " + std::to_string(c + 1) +
                            "'s name is not UTF-8; the column is ignored");
      use.push_back(-1);
      continue;
    }
    const std::string key = NormalKey(header.cells[c]);
    if (key.empty()) {
      use.push_back(-1);
      continue;
    }
    if (!seen_columns.insert(key).second) {
      warn(header.line, "column '" + key + "' appears twice; column " +
                            std::to_string(c + 1) + " is ignored");
      use.push_back(-1);
      continue;
    }
    if (key == "path") path_col = static_cast<int>(c);
    use.push_back(static_cast<int>(m.columns.size()));
    m.columns.push_back(key);
  }
  if (path_col < 0) {
    warn(header.line,
         "the header has no 'path' column (the first row must name the "
         "columns, one of them path): the manifest is ignored");
    m.columns.clear();
    return m;
  }
  std::map<std::string, int> line_of_pattern;
  for (; r < records.size(); ++r) {
    const Record& rec = records[r];
    if (BlankRecord(rec)) continue;
    bool bad_text = false;
    for (std::size_t c = 0; c < rec.cells.size() && !bad_text; ++c) {
      const std::size_t bad = FirstInvalidUtf8(rec.cells[c]);
      if (bad == std::string_view::npos) continue;
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x",
                    static_cast<unsigned char>(rec.cells[c][bad]));
      warn(rec.line, std::string("not UTF-8 (byte ") + hex + " in column " +
                         std::to_string(c + 1) +
                         "; a spreadsheet's Latin-1 or Windows-1252 export?): "
                         "the row is ignored (save the manifest as \"CSV "
                         "UTF-8\")");
      bad_text = true;
    }
    if (bad_text) continue;
    if (rec.cells.size() > header.cells.size()) {
      bool extra_text = false;
      for (std::size_t c = header.cells.size(); c < rec.cells.size(); ++c)
        if (!Trim(rec.cells[c]).empty()) extra_text = true;
      if (extra_text)
        warn(rec.line, std::to_string(rec.cells.size()) +
                           " fields where the header has " +
                           std::to_string(header.cells.size()) +
                           " (an unquoted comma?); the extra fields are "
                           "ignored");
    }
    const std::string pattern =
        static_cast<std::size_t>(path_col) < rec.cells.size()
            ? NormalPattern(rec.cells[path_col])
            : std::string();
    if (pattern.empty()) {
      warn(rec.line, "no path; the row is ignored");
      continue;
    }
    ManifestRow row;
    row.line = rec.line;
    row.pattern = pattern;
    for (std::size_t c = 0; c < rec.cells.size() && c < use.size(); ++c) {
      if (use[c] < 0 || static_cast<int>(c) == path_col) continue;
      const std::string& key = m.columns[use[c]];
      std::string value(Trim(rec.cells[c]));
      if (key == "tags") value = NormalTags(value);
      if (!value.empty()) row.values[key] = std::move(value);
    }
    auto [it, fresh] = line_of_pattern.emplace(pattern, rec.line);
    if (!fresh) {
      warn(rec.line, "repeats the path '" + internal::EscapeControl(pattern) +
                         "' of line " + std::to_string(it->second) +
                         "; where both give a column, this line's value is "
                         "used");
      it->second = rec.line;
    }
    m.rows.push_back(std::move(row));
  }
  return m;
}

Result<Manifest> ReadManifest(const std::string& path) {
  const std::string shown = internal::EscapeControl(path);
  KINESPHERE_RETURN_IF_ERROR(internal::CheckRegularFile(path));
  std::string bytes;
  KINESPHERE_RETURN_IF_ERROR(internal::ReadFileBytes(path, &bytes));
  std::error_code ec;
  fs::path file = fs::canonical(path, ec);
  if (ec) file = fs::absolute(path, ec).lexically_normal();
  Manifest m = ParseManifest(bytes, shown,
                             file.parent_path().lexically_normal().string());
  m.path = file.string();
  return m;
}

bool HasGlob(std::string_view pattern) {
  return pattern.find_first_of("*?[") != std::string_view::npos;
}

bool GlobMatch(std::string_view pattern, std::string_view path) {
  if (!HasGlob(pattern)) {
    while (!pattern.empty() && pattern.back() == '/') pattern.remove_suffix(1);
    if (pattern.empty()) return true;  // "./" or "/": the whole folder
    if (path.size() < pattern.size() ||
        path.compare(0, pattern.size(), pattern) != 0)
      return false;
    return path.size() == pattern.size() || path[pattern.size()] == '/';
  }
  return MatchSegments(Segments(pattern), 0, Segments(path), 0);
}

bool MetadataFilter::Matches(const Metadata& metadata, const std::string& path,
                             const std::string& format) const {
  for (const Condition& c : where) {
    std::string_view have;
    if (c.key == "path") {
      have = path;
    } else if (c.key == "format") {
      have = format;
    } else {
      auto it = metadata.find(c.key);
      if (it == metadata.end()) return false;
      have = it->second;
    }
    // KEY~TEXT in linear time (a naive scan cost len(value) * len(TEXT)).
    if (c.substring ? !internal::ContainsIgnoreCase(have, c.value)
                    : !internal::EqualsIgnoreCase(have, c.value)) {
      // A tags value also matches KEY=VALUE by one of its tags.
      if (c.key != "tags" || c.substring) return false;
      const std::vector<std::string> t = SplitTags(have);
      if (std::none_of(t.begin(), t.end(), [&](const std::string& x) {
            return internal::EqualsIgnoreCase(x, c.value);
          }))
        return false;
    }
  }
  if (!tags.empty()) {
    auto it = metadata.find("tags");
    if (it == metadata.end()) return false;
    const std::vector<std::string> have = SplitTags(it->second);
    for (const std::string& want : tags)
      if (std::none_of(have.begin(), have.end(), [&](const std::string& x) {
            return internal::EqualsIgnoreCase(x, want);
          }))
        return false;
  }
  return true;
}

std::string MetadataFilter::Describe() const {
  std::string out;
  for (const Condition& c : where) out += (out.empty() ? "" : ", ") + c.Text();
  for (const std::string& t : tags)
    out += (out.empty() ? "tag " : ", tag ") + t;
  return out;
}

Result<MetadataFilter::Condition> ParseWhere(const std::string& text) {
  const std::size_t at = text.find_first_of("=~");
  MetadataFilter::Condition c;
  if (at != std::string::npos) {
    c.key = NormalKey(std::string_view(text).substr(0, at));
    c.value = std::string(Trim(std::string_view(text).substr(at + 1)));
    c.substring = text[at] == '~';
  }
  if (at == std::string::npos || c.key.empty() || c.value.empty())
    return Status::InvalidArgument(
        "--where '" + internal::EscapeControl(text) +
        "': give KEY=VALUE (the value, ignoring case) or KEY~TEXT (TEXT "
        "anywhere in the value), e.g. --where performer=Kanze or --where "
        "piece~hagoromo; KEY is a manifest column, or path or format");
  return c;
}

Result<MetadataFilter> MakeFilter(const std::vector<std::string>& where,
                                  const std::vector<std::string>& tags) {
  MetadataFilter f;
  for (const std::string& w : where) {
    Result<MetadataFilter::Condition> c = ParseWhere(w);
    if (!c.ok()) return c.status();
    f.where.push_back(std::move(c).value());
  }
  for (const std::string& t : tags) {
    std::string_view v = Trim(t);
    if (v.empty())
      return Status::InvalidArgument("--tag needs a tag, e.g. --tag solo");
    f.tags.emplace_back(v);
  }
  return f;
}

}  // namespace kinesphere
