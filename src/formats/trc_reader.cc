// ReadTrc: the TRC marker-trajectory text format (OpenSim, Cortex, Vicon
// exports).
//
// Layout (cells separated by tabs or by commas, detected per file from the
// key line; runs of spaces are accepted when neither occurs):
//   1  PathFileType 4 (X/Y/Z) <path>
//   2  DataRate CameraRate NumFrames NumMarkers Units OrigDataRate ...
//   3  <the values of line 2, cell by cell>
//   4  Frame# Time M1 <empty> <empty> M2 <empty> <empty> ...
//   5  <empty> <empty> X1 Y1 Z1 X2 Y2 Z2 ...
//   6+ frame time x1 y1 z1 x2 y2 z2 ...      (blank lines are skipped)
// An empty cell or "NaN" (what OpenSim writes for a gap) is a missing
// coordinate; a marker with any missing coordinate is missing in that frame.
// CRLF, trailing delimiters and a missing final newline are accepted.
//
// Contract: never throws for bad input; returns Status::Corrupt with
// "path:line:col: expected ..., found '...'" for anything it cannot read.
// Positions are left in the file's unit; Units (mm/cm/m/in) => kFile. The
// up axis is the OpenSim convention (y, kDefault).
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "formats/readers.h"
#include "formats/text_position.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace {

struct Cell {
  std::string_view text;  // trimmed of spaces and tabs (comma files)
  std::size_t offset;     // byte offset of the trimmed text in the file
};

struct Line {
  std::string_view text;  // without the line ending
  std::size_t offset;     // byte offset of the first character
  std::size_t number;     // 1-based
};

std::vector<Line> SplitLines(std::string_view text) {
  std::vector<Line> lines;
  std::size_t start = 0;
  std::size_t number = 1;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    const std::size_t next =
        end == std::string_view::npos ? text.size() : end + 1;
    if (end == std::string_view::npos) end = text.size();
    std::size_t stop = end;
    if (stop > start && text[stop - 1] == '\r') --stop;
    lines.push_back({text.substr(start, stop - start), start, number});
    start = next;
    ++number;
  }
  return lines;
}

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

Cell Trim(std::string_view s, std::size_t offset) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && IsBlank(s[b])) ++b;
  while (e > b && IsBlank(s[e - 1])) --e;
  return {s.substr(b, e - b), offset + b};
}

// Splits one line into cells. `delim` is '\t' or ','; 0 means runs of
// whitespace (no empty cells possible then).
std::vector<Cell> SplitCells(const Line& line, char delim) {
  std::vector<Cell> cells;
  const std::string_view s = line.text;
  if (delim == 0) {
    std::size_t i = 0;
    while (i < s.size()) {
      while (i < s.size() && IsBlank(s[i])) ++i;
      if (i >= s.size()) break;
      std::size_t j = i;
      while (j < s.size() && !IsBlank(s[j])) ++j;
      cells.push_back({s.substr(i, j - i), line.offset + i});
      i = j;
    }
    return cells;
  }
  std::size_t start = 0;
  while (true) {
    std::size_t end = s.find(delim, start);
    if (end == std::string_view::npos) end = s.size();
    cells.push_back(Trim(s.substr(start, end - start), line.offset + start));
    if (end == s.size()) break;
    start = end + 1;
  }
  return cells;
}

bool AllEmpty(const std::vector<Cell>& cells) {
  return std::all_of(cells.begin(), cells.end(),
                     [](const Cell& c) { return c.text.empty(); });
}

bool IsNanText(std::string_view s) {
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) s.remove_prefix(1);
  return EqualsIgnoreCase(s, "nan");
}

Status ExpectedAtEnd(const std::string& path, std::string_view text,
                     const Line& line, const std::string& what) {
  return ExpectedAtEndOfLine(path, text, line.offset + line.text.size(), what);
}

}  // namespace

Result<Motion> ReadTrc(const std::string& path, std::string_view text,
                       const ReadLimits& limits) {
  // Skip a UTF-8 byte order mark (kept in offsets so columns stay true).
  std::vector<Line> lines = SplitLines(text);
  if (!lines.empty() && lines[0].text.substr(0, 3) == "\xEF\xBB\xBF") {
    lines[0].text.remove_prefix(3);
    lines[0].offset += 3;
  }
  if (lines.empty()) {
    return Status::Corrupt(path +
                           ":1:1: expected 'PathFileType', found "
                           "end of file");
  }

  // Line 1: PathFileType.
  {
    const Cell first = Trim(lines[0].text, lines[0].offset);
    std::string_view word = first.text.substr(
        0, std::min(first.text.size(), first.text.find_first_of(" \t,")));
    if (!EqualsIgnoreCase(word, "PathFileType")) {
      return ExpectedAt(path, text, first.offset, "'PathFileType'", word);
    }
  }
  if (lines.size() < 5) {
    const Line& last = lines.back();
    return Status::Corrupt(Where(path, text, text.size()) +
                           ": expected the 5 TRC header lines, found end of "
                           "file after line " +
                           std::to_string(last.number));
  }

  // The delimiter: tab if the key line has one, else comma, else spaces.
  const Line& key_line = lines[1];
  char delim = 0;
  if (key_line.text.find('\t') != std::string_view::npos) {
    delim = '\t';
  } else if (key_line.text.find(',') != std::string_view::npos) {
    delim = ',';
  }

  // Lines 2-3: header keys and values.
  const std::vector<Cell> keys = SplitCells(key_line, delim);
  const std::vector<Cell> values = SplitCells(lines[2], delim);
  auto find_key = [&](std::string_view name) -> int {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (EqualsIgnoreCase(keys[i].text, name)) return static_cast<int>(i);
    }
    return -1;
  };
  const int data_rate_key = find_key("DataRate");
  if (data_rate_key < 0) {
    const std::string_view found =
        keys.empty() ? std::string_view() : keys[0].text;
    return ExpectedAt(path, text,
                      keys.empty() ? key_line.offset : keys[0].offset,
                      "the header key 'DataRate'", found);
  }
  // The value under key `k`, as a number > 0 (or >= 0 when `allow_zero`).
  auto header_number = [&](int k, const std::string& what,
                           bool allow_zero) -> Result<double> {
    if (static_cast<std::size_t>(k) >= values.size() ||
        values[k].text.empty()) {
      const std::size_t off = static_cast<std::size_t>(k) < values.size()
                                  ? values[k].offset
                                  : lines[2].offset + lines[2].text.size();
      return ExpectedAt(path, text, off, what, "");
    }
    std::optional<double> v = ParseNumber(values[k].text);
    if (!v || *v < 0 || (!allow_zero && *v == 0)) {
      return ExpectedAt(path, text, values[k].offset, what, values[k].text);
    }
    return *v;
  };
  Result<double> data_rate =
      header_number(data_rate_key, "a DataRate > 0", false);
  if (!data_rate.ok()) return data_rate.status();

  KINESPHERE_RETURN_IF_ERROR(CheckFrameRate(
      Where(path, text, values[data_rate_key].offset), *data_rate,
      "DataRate " + EscapeControl(values[data_rate_key].text)));

  Motion m;
  m.format = "trc";
  m.fps = *data_rate;
  m.up = UpAxis::kY;
  m.up_source = Provenance::kDefault;

  // An optional whole-number header field: its value and where it stands.
  struct Count {
    std::optional<long> value;
    std::size_t offset = 0;
  };
  auto header_count = [&](const char* key, bool allow_zero,
                          double max) -> Result<Count> {
    Count c;
    const int k = find_key(key);
    if (k < 0) return c;
    Result<double> n = header_number(
        k, std::string("a ") + key + (allow_zero ? " >= 0" : " > 0"),
        allow_zero);
    if (!n.ok()) return n.status();
    if (*n != std::floor(*n) || *n > max) {
      return ExpectedAt(path, text, values[k].offset,
                        std::string("an integer ") + key, values[k].text);
    }
    c.value = static_cast<long>(*n);
    c.offset = values[k].offset;
    return c;
  };
  Result<Count> frames_field = header_count("NumFrames", true, 1e9);
  if (!frames_field.ok()) return frames_field.status();
  Result<Count> markers_field = header_count("NumMarkers", false, 1e6);
  if (!markers_field.ok()) return markers_field.status();
  const std::optional<long> stated_frames = frames_field->value;
  const std::size_t stated_frames_offset = frames_field->offset;
  const std::optional<long> stated_markers = markers_field->value;
  const std::size_t stated_markers_offset = markers_field->offset;
  m.unit = Unit::kMillimetre;
  m.unit_source = Provenance::kDefault;
  if (int k = find_key("Units"); k >= 0) {
    const std::string_view u = static_cast<std::size_t>(k) < values.size()
                                   ? values[k].text
                                   : std::string_view();
    if (std::optional<Unit> unit = ParseUnit(u)) {
      m.unit = *unit;
      m.unit_source = Provenance::kFile;
    } else {
      m.warnings.push_back(Where(path, text,
                                 static_cast<std::size_t>(k) < values.size()
                                     ? values[k].offset
                                     : lines[2].offset) +
                           ": unknown Units '" + std::string(u) +
                           "'; the unit will be inferred from the body size");
    }
  } else {
    m.warnings.push_back(path +
                         ":2: no Units in the header; the unit will "
                         "be inferred from the body size");
  }

  // Line 4: Frame# Time M1 _ _ M2 _ _ ... Names sit at columns 2, 5, 8...
  const Line& name_line = lines[3];
  const std::vector<Cell> name_cells = SplitCells(name_line, delim);
  if (name_cells.empty() || !EqualsIgnoreCase(name_cells[0].text, "Frame#")) {
    return ExpectedAt(
        path, text,
        name_cells.empty() ? name_line.offset : name_cells[0].offset,
        "'Frame#'",
        name_cells.empty() ? std::string_view() : name_cells[0].text);
  }
  if (name_cells.size() < 2 || !EqualsIgnoreCase(name_cells[1].text, "Time")) {
    if (name_cells.size() < 2) {
      return ExpectedAtEnd(path, text, name_line, "'Time'");
    }
    return ExpectedAt(path, text, name_cells[1].offset, "'Time'",
                      name_cells[1].text);
  }
  for (std::size_t i = 2; i < name_cells.size(); ++i) {
    if (name_cells[i].text.empty()) continue;
    if (delim != 0 && (i - 2) % 3 != 0) {
      return ExpectedAt(path, text, name_cells[i].offset,
                        "an empty cell (a marker name spans 3 columns)",
                        name_cells[i].text);
    }
    m.point_names.emplace_back(name_cells[i].text);
  }
  if (m.point_names.empty()) {
    return ExpectedAtEnd(path, text, name_line, "a marker name");
  }
  const std::size_t markers = m.point_names.size();
  if (stated_markers && static_cast<std::size_t>(*stated_markers) != markers) {
    m.warnings.push_back(
        Where(path, text, stated_markers_offset) + ": NumMarkers says " +
        std::to_string(*stated_markers) + " but line 4 names " +
        std::to_string(markers) + " markers; using " + std::to_string(markers));
  }
  // Line 5 (X1 Y1 Z1 ...) only labels the columns; it is not checked.

  // Data rows, as many as the memory budget allows.
  const std::size_t want_cells = 2 + 3 * markers;
  const std::uint64_t max_take_bytes = limits.For(text.size());
  const std::size_t max_frames = MaxTakeFrames(markers, max_take_bytes);
  std::vector<std::uint8_t> present;
  bool any_missing = false;
  std::size_t padded_rows = 0;
  std::size_t first_padded_line = 0;
  std::size_t extra_rows = 0;
  std::size_t first_extra_line = 0;
  std::size_t last_data = lines.size();  // index of the last non-blank line
  for (std::size_t li = lines.size(); li > 5; --li) {
    if (!AllEmpty(SplitCells(lines[li - 1], delim))) {
      last_data = li - 1;
      break;
    }
  }
  for (std::size_t li = 5; li < lines.size(); ++li) {
    const Line& line = lines[li];
    std::vector<Cell> cells = SplitCells(line, delim);
    if (AllEmpty(cells)) continue;
    // Cells beyond the last marker: empty ones are trailing delimiters.
    while (cells.size() > want_cells && cells.back().text.empty()) {
      cells.pop_back();
    }
    if (cells.size() > want_cells) {
      if (extra_rows++ == 0) first_extra_line = line.number;
      cells.resize(want_cells);
    }
    if (cells.size() < want_cells && li == last_data) {
      m.warnings.push_back(
          path + ":" + std::to_string(line.number) +
          ": the last data row is incomplete (" +
          std::to_string(cells.size() < 2 ? 0 : (cells.size() - 2)) + " of " +
          std::to_string(3 * markers) +
          " coordinates, truncated file?); it was dropped");
      break;
    }
    // Frame# and Time must be numbers (Time may be empty in some exports).
    if (cells[0].text.empty() || !ParseNumber(cells[0].text)) {
      return ExpectedAt(path, text, cells[0].offset, "a frame number",
                        cells[0].text);
    }
    if (cells.size() < 2) {
      return ExpectedAtEnd(path, text, line, "a time");
    }
    if (!cells[1].text.empty() && !ParseNumber(cells[1].text)) {
      return ExpectedAt(path, text, cells[1].offset, "a time", cells[1].text);
    }
    if (cells.size() < want_cells) {
      if (padded_rows++ == 0) first_padded_line = line.number;
    }
    if (static_cast<std::size_t>(m.frame_count) >= max_frames)
      return TakeTooLarge(path + ":" + std::to_string(line.number) + ":1",
                          markers, max_frames, max_take_bytes, text.size());
    for (std::size_t p = 0; p < markers; ++p) {
      bool ok = true;
      double xyz[3] = {0, 0, 0};
      for (int a = 0; a < 3; ++a) {
        const std::size_t c = 2 + 3 * p + a;
        if (c >= cells.size() || cells[c].text.empty() ||
            IsNanText(cells[c].text)) {
          ok = false;
          continue;
        }
        std::optional<double> v = ParseNumber(cells[c].text);
        if (!v) {
          return ExpectedAt(path, text, cells[c].offset,
                            "a number or an empty cell", cells[c].text);
        }
        xyz[a] = *v;
      }
      if (!ok) {
        any_missing = true;
        xyz[0] = xyz[1] = xyz[2] = 0;
      }
      m.positions.insert(m.positions.end(), xyz, xyz + 3);
      present.push_back(ok ? 1 : 0);
    }
    ++m.frame_count;
  }
  if (any_missing) m.present = std::move(present);

  if (padded_rows > 0) {
    m.warnings.push_back(
        path + ":" + std::to_string(first_padded_line) + ": " +
        std::to_string(padded_rows) + " data row(s) have fewer than " +
        std::to_string(want_cells) +
        " cells (first here); the absent markers were read as missing");
  }
  if (extra_rows > 0) {
    m.warnings.push_back(path + ":" + std::to_string(first_extra_line) + ": " +
                         std::to_string(extra_rows) +
                         " data row(s) have values beyond the last marker "
                         "(first here); they were ignored");
  }
  if (stated_frames && *stated_frames != m.frame_count) {
    m.warnings.push_back(Where(path, text, stated_frames_offset) +
                         ": NumFrames says " + std::to_string(*stated_frames) +
                         " but the file has " + std::to_string(m.frame_count) +
                         " complete data rows; read " +
                         std::to_string(m.frame_count));
  }
  if (m.frame_count == 0) {
    return Status::Corrupt(Where(path, text, text.size()) +
                           ": expected a data row, found end of file");
  }
  return m;
}

}  // namespace kinesphere::internal
