#include "kinesphere/metadata.h"

#include <algorithm>
#include <filesystem>
#include <functional>
#include <set>
#include <unordered_set>

#include "util/file_io.h"
#include "util/nearest_name.h"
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

// One record of CSV: its cells (at most the number asked for), the line
// it starts on, and what there was beyond the cells kept.
struct Record {
  int line = 0;
  std::vector<std::string> cells;
  std::size_t fields = 0;   // fields in the record, kept or not
  bool extra_text = false;  // a field beyond the cells kept holds text
  // Cells whose value was longer than kMaxManifestCellBytes (left empty in
  // `cells`): (0-based index, bytes).
  std::vector<std::pair<std::size_t, std::size_t>> too_long;
};

// Reads the RFC 4180 records of `text` (LF or CRLF) one at a time, in time
// linear in the text and memory bounded by what is kept: no more cells
// than asked for, no cell over kMaxManifestCellBytes. A quoted field that
// is never closed is a warning: the line it opened on is dropped and
// reading starts again on the next.
class RecordReader {
 public:
  RecordReader(std::string_view text,
               std::function<void(int, std::string)> warn)
      : text_(text), warn_(std::move(warn)) {}

  // The next record, keeping at most `max_cells` cells; false at the end.
  bool Next(std::size_t max_cells, Record* r) {
    while (i_ < text_.size()) {
      if (ReadOne(max_cells, r)) return true;
    }
    return false;
  }

 private:
  // Reads one record from i_; false (after the warning) when a quoted
  // field opened in it is never closed.
  bool ReadOne(std::size_t max_cells, Record* r) {
    const std::string_view t = text_;
    const std::size_t record_start = i_;
    const int record_line = line_;
    *r = Record();
    r->line = line_;
    std::string cell;
    std::size_t cell_bytes = 0;  // the cell's length, kept or not
    bool cell_has_text = false;  // a byte that is not blank appended
    bool quoted = false, was_quoted = false, unclosed = false;
    auto add = [&](char c) {
      ++cell_bytes;
      if (!internal::IsBlank(c) && c != '\n') cell_has_text = true;
      if (r->cells.size() < max_cells && cell_bytes <= kMaxManifestCellBytes)
        cell += c;
    };
    auto end_cell = [&] {
      if (r->cells.size() < max_cells) {
        if (cell_bytes > kMaxManifestCellBytes) {
          r->too_long.emplace_back(r->cells.size(), cell_bytes);
          r->cells.emplace_back();
        } else {
          r->cells.push_back(was_quoted ? std::move(cell)
                                        : std::string(Trim(cell)));
        }
      } else if (cell_has_text) {
        r->extra_text = true;
      }
      ++r->fields;
      cell.clear();
      cell_bytes = 0;
      cell_has_text = was_quoted = false;
    };
    while (i_ < t.size()) {
      const char c = t[i_];
      if (quoted) {
        if (c == '"') {
          if (i_ + 1 < t.size() && t[i_ + 1] == '"') {
            add('"');
            i_ += 2;
            continue;
          }
          quoted = false;
          ++i_;
          continue;
        }
        ++i_;
        if (c == '\n') {
          ++line_;
          // Every line from eof_quoted_from_ on was entered inside a quoted
          // field by a scan that reached the end still inside it: so would
          // this one.
          if (i_ >= eof_quoted_from_) {
            unclosed = true;
            break;
          }
        }
        add(c);
        continue;
      }
      if (c == '"' && !cell_has_text && !was_quoted) {
        cell.clear();
        cell_bytes = 0;
        quoted = was_quoted = true;
        ++i_;
        continue;
      }
      if (c == ',') {
        end_cell();
        ++i_;
        continue;
      }
      if (c == '\n' || (c == '\r' && i_ + 1 < t.size() && t[i_ + 1] == '\n')) {
        i_ += c == '\r' ? 2 : 1;
        ++line_;
        break;
      }
      add(c);
      ++i_;
    }
    if (quoted || unclosed) {
      // Never closed: the line it opened on is ignored, and reading goes
      // on from the next. (From the next line's start on, a quoted field
      // would run to the end as well.)
      warn_(record_line,
            "a quoted field is never closed (a stray \"?); the line is "
            "ignored");
      const std::size_t eol = t.find('\n', record_start);
      i_ = eol == std::string_view::npos ? t.size() : eol + 1;
      if (!unclosed) eof_quoted_from_ = std::min(eof_quoted_from_, i_);
      line_ = record_line + 1;
      return false;
    }
    end_cell();
    return true;
  }

  std::string_view text_;
  std::function<void(int, std::string)> warn_;
  std::size_t i_ = 0;
  int line_ = 1;
  // The start of the first line after one whose quoted field ran to the
  // end of the text unclosed (npos: none yet).
  std::size_t eof_quoted_from_ = std::string_view::npos;
};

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

// Glob match of one '/'-free pattern segment against one name segment:
// O(|p| x |s|) steps at most (one backtracking point, the last `*`), each
// at most a class's length; patterns are at most kMaxManifestPathBytes.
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

// Whether the segments p[pi..] match s[si..]; `**` matches any number of
// segments (as the last segment, also none). Dynamic programming over
// (pi, si): at most |p| x |s| segment matches, however many `**` there
// are (trying every split for each `**` in turn was exponential in them).
bool MatchSegments(const std::vector<std::string_view>& p,
                   const std::vector<std::string_view>& s) {
  const std::size_t np = p.size(), ns = s.size();
  if (std::find(p.begin(), p.end(), "**") == p.end()) {
    // Without `**`: segment by segment.
    if (np != ns) return false;
    for (std::size_t i = 0; i < np; ++i)
      if (!MatchSegment(p[i], s[i])) return false;
    return true;
  }
  // next[si]: whether p[pi + 1..] matches s[si..]; here[si] for p[pi..].
  std::vector<char> next(ns + 1, 0), here(ns + 1, 0);
  next[ns] = 1;  // no pattern left matches no segments left
  for (std::size_t pi = np; pi-- > 0;) {
    if (p[pi] == "**") {
      if (pi + 1 == np) {
        std::fill(here.begin(), here.end(), 1);
      } else {
        // Some k >= si, k < ns, with p[pi + 1..] matching s[k..].
        here[ns] = 0;
        for (std::size_t si = ns; si-- > 0;)
          here[si] = next[si] || here[si + 1];
      }
    } else {
      here[ns] = 0;
      for (std::size_t si = 0; si < ns; ++si)
        here[si] = next[si + 1] && MatchSegment(p[pi], s[si]);
    }
    std::swap(here, next);
  }
  return next[0] != 0;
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

std::vector<std::string> NamingColumns(
    const std::vector<const Metadata*>& takes) {
  std::vector<std::string> out;
  for (std::string_view key : kNamingMetadataKeys)
    for (const Metadata* m : takes)
      if (m != nullptr && m->count(std::string(key)) > 0) {
        out.emplace_back(key);
        break;
      }
  return out;
}

std::string NamingText(const Metadata& m) {
  std::string out;
  for (std::string_view key : kNamingMetadataKeys) {
    auto it = m.find(std::string(key));
    if (it == m.end()) continue;
    if (!out.empty()) out += " \u00b7 ";
    out += std::string(key) + ' ' + it->second;
  }
  return out;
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
  // Seen tags in lower case: linear in the cell, however many tags it has
  // (comparing each with all before it was quadratic).
  std::unordered_set<std::string> seen;
  std::size_t start = 0;
  while (start <= cell.size()) {
    std::size_t end = cell.find(';', start);
    if (end == std::string_view::npos) end = cell.size();
    std::string_view t = Trim(cell.substr(start, end - start));
    if (!t.empty() && seen.insert(internal::ToLower(t)).second)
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

namespace {

// One manifest's parse: the rows kept, and the warnings (at most
// kMaxManifestWarnings kept, a file of a million bad lines would otherwise
// make a million messages; the rest counted).
class ManifestParser {
 public:
  ManifestParser(const std::string& shown, const std::string& folder) {
    m_.path = shown;
    m_.folder = folder;
  }

  Manifest Parse(std::string_view text);

 private:
  void Warn(int line, const std::string& what);
  // The manifest read so far, with the count of the warnings not shown.
  Manifest Finish();
  // False (with a warning) for a text that is not UTF-8 at all.
  bool ReadableText(std::string_view text);
  // Reads the header row into the columns; false when the manifest is
  // ignored for it (the warning says why).
  bool ReadHeader(RecordReader* reader, Record* header);
  void ReadRow(const Record& header, const Record& rec);
  // False (with a warning) for a row with a cell that is not UTF-8.
  bool Utf8Row(const Record& rec);

  Manifest m_;
  std::size_t unshown_ = 0;
  int last_unshown_ = 0;
  int path_col_ = -1;
  std::vector<int> use_;  // per header cell: index into columns, or -1
  std::map<std::string, int> line_of_pattern_;
};

void ManifestParser::Warn(int line, const std::string& what) {
  if (m_.warnings.size() >= kMaxManifestWarnings) {
    ++unshown_;
    last_unshown_ = std::max(last_unshown_, line);
    return;
  }
  m_.warnings.push_back(m_.path + ":" + std::to_string(line) + ": " + what);
}

// The count names the line of the last warning not shown, so that it sorts
// after the others where warnings are ordered by line.
Manifest ManifestParser::Finish() {
  m_.warnings_not_shown = unshown_;
  if (unshown_ > 0)
    m_.warnings.push_back(
        m_.path + ":" + std::to_string(last_unshown_) + ": " +
        std::to_string(unshown_) +
        " more warnings, up to this line, are not shown (the first " +
        std::to_string(kMaxManifestWarnings) + " are)");
  return std::move(m_);
}

bool ManifestParser::ReadableText(std::string_view text) {
  if (text.size() >= 2 && ((text[0] == '\xff' && text[1] == '\xfe') ||
                           (text[0] == '\xfe' && text[1] == '\xff'))) {
    m_.warnings.push_back(m_.path +
                          ": UTF-16 text, not UTF-8: the manifest is ignored "
                          "(save it as \"CSV UTF-8\")");
    return false;
  }
  if (text.find('\0') != std::string_view::npos) {
    m_.warnings.push_back(m_.path +
                          ": holds NUL bytes, so it is not UTF-8 text (UTF-16 "
                          "without a byte-order mark?): the manifest is "
                          "ignored (save it as \"CSV UTF-8\")");
    return false;
  }
  return true;
}

bool ManifestParser::ReadHeader(RecordReader* reader, Record* header) {
  bool any = false;
  while ((any = reader->Next(kMaxManifestColumns, header)) &&
         BlankRecord(*header)) {
  }
  if (!any) {
    m_.warnings.push_back(m_.path + ": empty: no header row, no rows");
    return false;
  }
  if (header->fields > kMaxManifestColumns)
    Warn(header->line, "the header has " + std::to_string(header->fields) +
                           " columns, more than " +
                           std::to_string(kMaxManifestColumns) +
                           "; only the first " +
                           std::to_string(kMaxManifestColumns) + " are read");
  for (const auto& [c, bytes] : header->too_long)
    Warn(header->line, "column " + std::to_string(c + 1) + "'s name is " +
                           std::to_string(bytes) + " bytes long, more than " +
                           std::to_string(kMaxManifestCellBytes) +
                           "; the column is ignored");
  std::set<std::string> seen_columns;
  for (std::size_t c = 0; c < header->cells.size(); ++c) {
    if (FirstInvalidUtf8(header->cells[c]) != std::string_view::npos) {
      Warn(header->line, "column " + std::to_string(c + 1) +
                             "'s name is not UTF-8; the column is ignored");
      use_.push_back(-1);
      continue;
    }
    const std::string key = NormalKey(header->cells[c]);
    if (key.empty()) {
      use_.push_back(-1);
      continue;
    }
    if (!seen_columns.insert(key).second) {
      Warn(header->line, "column '" + key + "' appears twice; column " +
                             std::to_string(c + 1) + " is ignored");
      use_.push_back(-1);
      continue;
    }
    if (key == "path") path_col_ = static_cast<int>(c);
    use_.push_back(static_cast<int>(m_.columns.size()));
    m_.columns.push_back(key);
  }
  if (path_col_ < 0) {
    Warn(header->line,
         "the header has no 'path' column (the first row must name the "
         "columns, one of them path): the manifest is ignored");
    m_.columns.clear();
    return false;
  }
  return true;
}

bool ManifestParser::Utf8Row(const Record& rec) {
  for (std::size_t c = 0; c < rec.cells.size(); ++c) {
    const std::size_t bad = FirstInvalidUtf8(rec.cells[c]);
    if (bad == std::string_view::npos) continue;
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x",
                  static_cast<unsigned char>(rec.cells[c][bad]));
    Warn(rec.line, std::string("not UTF-8 (byte ") + hex + " in column " +
                       std::to_string(c + 1) +
                       "; a spreadsheet's Latin-1 or Windows-1252 export?): "
                       "the row is ignored (save the manifest as \"CSV "
                       "UTF-8\")");
    return false;
  }
  return true;
}

void ManifestParser::ReadRow(const Record& header, const Record& rec) {
  if (BlankRecord(rec) && !rec.extra_text && rec.too_long.empty()) return;
  if (!Utf8Row(rec)) return;
  if (rec.fields > header.fields && rec.extra_text)
    Warn(rec.line, std::to_string(rec.fields) +
                       " fields where the header has " +
                       std::to_string(header.fields) +
                       " (an unquoted comma?); the extra fields are "
                       "ignored");
  bool long_path = false;
  for (const auto& [c, bytes] : rec.too_long) {
    if (static_cast<int>(c) == path_col_) long_path = true;
    Warn(rec.line,
         "column " + std::to_string(c + 1) +
             (use_[c] >= 0 ? " (" + m_.columns[use_[c]] + ")" : std::string()) +
             " holds " + std::to_string(bytes) + " bytes, more than the " +
             std::to_string(kMaxManifestCellBytes) + "-byte limit; " +
             (static_cast<int>(c) == path_col_ ? "the row is ignored"
                                               : "the value is ignored"));
  }
  if (long_path) return;
  const std::string pattern =
      static_cast<std::size_t>(path_col_) < rec.cells.size()
          ? NormalPattern(rec.cells[path_col_])
          : std::string();
  if (pattern.empty()) {
    Warn(rec.line, "no path; the row is ignored");
    return;
  }
  if (pattern.size() > kMaxManifestPathBytes) {
    Warn(rec.line, "a path of " + std::to_string(pattern.size()) +
                       " bytes, longer than any path can be (" +
                       std::to_string(kMaxManifestPathBytes) +
                       "); the row is ignored");
    return;
  }
  ManifestRow row;
  row.line = rec.line;
  row.pattern = pattern;
  for (std::size_t c = 0; c < rec.cells.size() && c < use_.size(); ++c) {
    if (use_[c] < 0 || static_cast<int>(c) == path_col_) continue;
    const std::string& key = m_.columns[use_[c]];
    std::string value(Trim(rec.cells[c]));
    if (key == "tags") value = NormalTags(value);
    if (!value.empty()) row.values[key] = std::move(value);
  }
  auto [it, fresh] = line_of_pattern_.emplace(pattern, rec.line);
  if (!fresh) {
    Warn(rec.line, "repeats the path '" + internal::EscapeControl(pattern) +
                       "' of line " + std::to_string(it->second) +
                       "; where both give a column, this line's value is "
                       "used");
    it->second = rec.line;
  }
  m_.rows.push_back(std::move(row));
}

Manifest ManifestParser::Parse(std::string_view text) {
  // Lines ended by CR alone (a spreadsheet's "CSV (Macintosh)" export) read
  // as lines: such a text has no LF at all.
  std::string lf_text;
  if (text.find('\r') != std::string_view::npos &&
      text.find('\n') == std::string_view::npos) {
    lf_text.assign(text);
    std::replace(lf_text.begin(), lf_text.end(), '\r', '\n');
    text = lf_text;
  }
  if (!ReadableText(text)) return std::move(m_);
  if (text.rfind("\xef\xbb\xbf", 0) == 0) text.remove_prefix(3);
  RecordReader reader(
      text, [&](int line, std::string what) { Warn(line, std::move(what)); });
  Record header;
  if (!ReadHeader(&reader, &header)) return Finish();
  // A row keeps no more cells than the header has (a line of a million
  // commas makes no million strings); the fields beyond are only counted.
  const std::size_t width = header.cells.size();
  for (Record rec; reader.Next(width, &rec);) ReadRow(header, rec);
  return Finish();
}

}  // namespace

Manifest ParseManifest(std::string_view text, const std::string& shown,
                       const std::string& folder) {
  return ManifestParser(shown, folder).Parse(text);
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
  return MatchSegments(Segments(pattern), Segments(path));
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

Status CheckFilterColumns(const MetadataFilter& filter,
                          const std::vector<std::string>& columns,
                          std::string_view where_name,
                          std::string_view tag_name) {
  const std::set<std::string> have(columns.begin(), columns.end());
  // "the columns are performer, piece, style, tags, and path and format",
  // at most 30 of them named.
  auto there_are = [&] {
    const std::vector<std::string> ordered = OrderMetadataKeys(columns);
    if (ordered.empty())
      return std::string(
          "no take has metadata yet (a manifest gives it: see "
          "kinesphere-index --help); the keys there are path and format");
    std::string out = "the columns are ";
    for (std::size_t i = 0; i < ordered.size() && i < 30; ++i)
      out += internal::EscapeControl(ordered[i]) + ", ";
    if (ordered.size() > 30)
      out += "and " + std::to_string(ordered.size() - 30) + " more, ";
    return out + "and path and format";
  };
  // "--where performr=x", or "where=performr=x" for a URL's parameter.
  auto named = [](std::string_view option, const std::string& value) {
    return std::string(option) +
           (!option.empty() && option.back() == '=' ? "" : " ") +
           internal::EscapeControl(value);
  };
  for (const MetadataFilter::Condition& c : filter.where) {
    if (c.key == "path" || c.key == "format" || have.count(c.key)) continue;
    std::vector<std::string> candidates(columns);
    candidates.push_back("path");
    candidates.push_back("format");
    const std::string near = internal::NearestName(c.key, candidates);
    return Status::InvalidArgument(
        named(where_name, c.Text()) + ": no take has a column '" +
        internal::EscapeControl(c.key) + "'" +
        (near.empty() ? "" : " (did you mean '" + near + "'?)") + "; " +
        there_are());
  }
  if (!filter.tags.empty() && !have.count("tags"))
    return Status::InvalidArgument(
        named(tag_name, filter.tags.front()) +
        ": no take has tags (no manifest gives a tags column); " + there_are());
  return Status::Ok();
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
