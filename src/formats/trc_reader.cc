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

// An optional whole-number header field: its value and where it stands.
struct HeaderCount {
  std::optional<long> value;
  std::size_t offset = 0;
};

// One read of one file, line by line in the order of the layout above:
// Read() runs the steps below, each filling the members the next ones use;
// the first failed Status ends the read.
class TrcReader {
 public:
  TrcReader(const std::string& path, std::string_view text,
            const ReadLimits& limits)
      : path_(path), text_(text), limits_(limits) {}

  Result<Motion> Read();

 private:
  // Line 1, after the lines are split (a byte order mark skipped), and
  // that the 5 header lines are there.
  Status ReadFileType();
  // Lines 2-3: the delimiter, DataRate (motion_.fps), NumFrames,
  // NumMarkers and Units.
  Status ReadHeader();
  int FindKey(std::string_view name) const;
  Result<double> HeaderNumber(int k, const std::string& what,
                              bool allow_zero) const;
  Result<HeaderCount> ReadHeaderCount(const char* key, bool allow_zero,
                                      double max) const;
  void ReadUnits();
  // Line 4: the marker names (motion_.point_names).
  Status ReadMarkerNames();
  // Lines 6+: the frames, as many as the memory budget allows.
  Status ReadDataRows();
  Status CheckFrameAndTime(const Line& line,
                           const std::vector<Cell>& cells) const;
  Status ReadCoordinates(const std::vector<Cell>& cells);
  // The warnings about the rows read, once all are.
  void WarnOfRows();

  const std::string& path_;
  std::string_view text_;
  const ReadLimits& limits_;
  std::vector<Line> lines_;
  char delim_ = 0;  // '\t', ',' or 0 (runs of spaces)
  std::vector<Cell> keys_, values_;
  HeaderCount stated_frames_, stated_markers_;
  Motion motion_;
  // The data rows.
  std::vector<std::uint8_t> present_;
  bool any_missing_ = false;
  std::size_t padded_rows_ = 0;
  std::size_t first_padded_line_ = 0;
  std::size_t extra_rows_ = 0;
  std::size_t first_extra_line_ = 0;
};

Result<Motion> TrcReader::Read() {
  KINESPHERE_RETURN_IF_ERROR(ReadFileType());
  KINESPHERE_RETURN_IF_ERROR(ReadHeader());
  KINESPHERE_RETURN_IF_ERROR(ReadMarkerNames());
  // Line 5 (X1 Y1 Z1 ...) only labels the columns; it is not checked.
  KINESPHERE_RETURN_IF_ERROR(ReadDataRows());
  WarnOfRows();
  if (motion_.frame_count == 0) {
    return Status::Corrupt(Where(path_, text_, text_.size()) +
                           ": expected a data row, found end of file");
  }
  return std::move(motion_);
}

Status TrcReader::ReadFileType() {
  // Skip a UTF-8 byte order mark (kept in offsets so columns stay true).
  lines_ = SplitLines(text_);
  if (!lines_.empty() && lines_[0].text.substr(0, 3) == "\xEF\xBB\xBF") {
    lines_[0].text.remove_prefix(3);
    lines_[0].offset += 3;
  }
  if (lines_.empty()) {
    return Status::Corrupt(path_ +
                           ":1:1: expected 'PathFileType', found "
                           "end of file");
  }
  {
    const Cell first = Trim(lines_[0].text, lines_[0].offset);
    std::string_view word = first.text.substr(
        0, std::min(first.text.size(), first.text.find_first_of(" \t,")));
    if (!EqualsIgnoreCase(word, "PathFileType")) {
      return ExpectedAt(path_, text_, first.offset, "'PathFileType'", word);
    }
  }
  if (lines_.size() < 5) {
    const Line& last = lines_.back();
    return Status::Corrupt(Where(path_, text_, text_.size()) +
                           ": expected the 5 TRC header lines, found end of "
                           "file after line " +
                           std::to_string(last.number));
  }
  return Status::Ok();
}

Status TrcReader::ReadHeader() {
  // The delimiter: tab if the key line has one, else comma, else spaces.
  const Line& key_line = lines_[1];
  if (key_line.text.find('\t') != std::string_view::npos) {
    delim_ = '\t';
  } else if (key_line.text.find(',') != std::string_view::npos) {
    delim_ = ',';
  }
  keys_ = SplitCells(key_line, delim_);
  values_ = SplitCells(lines_[2], delim_);
  const int data_rate_key = FindKey("DataRate");
  if (data_rate_key < 0) {
    const std::string_view found =
        keys_.empty() ? std::string_view() : keys_[0].text;
    return ExpectedAt(path_, text_,
                      keys_.empty() ? key_line.offset : keys_[0].offset,
                      "the header key 'DataRate'", found);
  }
  Result<double> data_rate =
      HeaderNumber(data_rate_key, "a DataRate > 0", false);
  if (!data_rate.ok()) return data_rate.status();

  KINESPHERE_RETURN_IF_ERROR(CheckFrameRate(
      Where(path_, text_, values_[data_rate_key].offset), *data_rate,
      "DataRate " + EscapeControl(values_[data_rate_key].text)));

  motion_.format = "trc";
  motion_.fps = *data_rate;
  motion_.up = UpAxis::kY;
  motion_.up_source = Provenance::kDefault;

  Result<HeaderCount> frames_field = ReadHeaderCount("NumFrames", true, 1e9);
  if (!frames_field.ok()) return frames_field.status();
  Result<HeaderCount> markers_field = ReadHeaderCount("NumMarkers", false, 1e6);
  if (!markers_field.ok()) return markers_field.status();
  stated_frames_ = *frames_field;
  stated_markers_ = *markers_field;
  ReadUnits();
  return Status::Ok();
}

int TrcReader::FindKey(std::string_view name) const {
  for (std::size_t i = 0; i < keys_.size(); ++i) {
    if (EqualsIgnoreCase(keys_[i].text, name)) return static_cast<int>(i);
  }
  return -1;
}

// The value under key `k`, as a number > 0 (or >= 0 when `allow_zero`).
Result<double> TrcReader::HeaderNumber(int k, const std::string& what,
                                       bool allow_zero) const {
  if (static_cast<std::size_t>(k) >= values_.size() ||
      values_[k].text.empty()) {
    const std::size_t off = static_cast<std::size_t>(k) < values_.size()
                                ? values_[k].offset
                                : lines_[2].offset + lines_[2].text.size();
    return ExpectedAt(path_, text_, off, what, "");
  }
  std::optional<double> v = ParseNumber(values_[k].text);
  if (!v || *v < 0 || (!allow_zero && *v == 0)) {
    return ExpectedAt(path_, text_, values_[k].offset, what, values_[k].text);
  }
  return *v;
}

// The whole number under `key`, at most `max`; no value when the key is
// absent.
Result<HeaderCount> TrcReader::ReadHeaderCount(const char* key, bool allow_zero,
                                               double max) const {
  HeaderCount c;
  const int k = FindKey(key);
  if (k < 0) return c;
  Result<double> n = HeaderNumber(
      k, std::string("a ") + key + (allow_zero ? " >= 0" : " > 0"), allow_zero);
  if (!n.ok()) return n.status();
  if (*n != std::floor(*n) || *n > max) {
    return ExpectedAt(path_, text_, values_[k].offset,
                      std::string("an integer ") + key, values_[k].text);
  }
  c.value = static_cast<long>(*n);
  c.offset = values_[k].offset;
  return c;
}

void TrcReader::ReadUnits() {
  motion_.unit = Unit::kMillimetre;
  motion_.unit_source = Provenance::kDefault;
  const int k = FindKey("Units");
  if (k < 0) {
    motion_.warnings.push_back(path_ +
                               ":2: no Units in the header; the unit will "
                               "be inferred from the body size");
    return;
  }
  const std::string_view u = static_cast<std::size_t>(k) < values_.size()
                                 ? values_[k].text
                                 : std::string_view();
  if (std::optional<Unit> unit = ParseUnit(u)) {
    motion_.unit = *unit;
    motion_.unit_source = Provenance::kFile;
  } else {
    motion_.warnings.push_back(
        Where(path_, text_,
              static_cast<std::size_t>(k) < values_.size() ? values_[k].offset
                                                           : lines_[2].offset) +
        ": unknown Units '" + std::string(u) +
        "'; the unit will be inferred from the body size");
  }
}

// Frame# Time M1 _ _ M2 _ _ ... Names sit at columns 2, 5, 8...
Status TrcReader::ReadMarkerNames() {
  const Line& name_line = lines_[3];
  const std::vector<Cell> name_cells = SplitCells(name_line, delim_);
  if (name_cells.empty() || !EqualsIgnoreCase(name_cells[0].text, "Frame#")) {
    return ExpectedAt(
        path_, text_,
        name_cells.empty() ? name_line.offset : name_cells[0].offset,
        "'Frame#'",
        name_cells.empty() ? std::string_view() : name_cells[0].text);
  }
  if (name_cells.size() < 2 || !EqualsIgnoreCase(name_cells[1].text, "Time")) {
    if (name_cells.size() < 2) {
      return ExpectedAtEnd(path_, text_, name_line, "'Time'");
    }
    return ExpectedAt(path_, text_, name_cells[1].offset, "'Time'",
                      name_cells[1].text);
  }
  for (std::size_t i = 2; i < name_cells.size(); ++i) {
    if (name_cells[i].text.empty()) continue;
    if (delim_ != 0 && (i - 2) % 3 != 0) {
      return ExpectedAt(path_, text_, name_cells[i].offset,
                        "an empty cell (a marker name spans 3 columns)",
                        name_cells[i].text);
    }
    motion_.point_names.emplace_back(name_cells[i].text);
  }
  if (motion_.point_names.empty()) {
    return ExpectedAtEnd(path_, text_, name_line, "a marker name");
  }
  const std::size_t markers = motion_.point_names.size();
  if (stated_markers_.value &&
      static_cast<std::size_t>(*stated_markers_.value) != markers) {
    motion_.warnings.push_back(
        Where(path_, text_, stated_markers_.offset) + ": NumMarkers says " +
        std::to_string(*stated_markers_.value) + " but line 4 names " +
        std::to_string(markers) + " markers; using " + std::to_string(markers));
  }
  return Status::Ok();
}

Status TrcReader::ReadDataRows() {
  const std::size_t markers = motion_.point_names.size();
  const std::size_t want_cells = 2 + 3 * markers;
  const std::uint64_t max_take_bytes = limits_.For(text_.size());
  const std::size_t max_frames = MaxTakeFrames(markers, max_take_bytes);
  std::size_t last_data = lines_.size();  // index of the last non-blank line
  for (std::size_t li = lines_.size(); li > 5; --li) {
    if (!AllEmpty(SplitCells(lines_[li - 1], delim_))) {
      last_data = li - 1;
      break;
    }
  }
  for (std::size_t li = 5; li < lines_.size(); ++li) {
    const Line& line = lines_[li];
    std::vector<Cell> cells = SplitCells(line, delim_);
    if (AllEmpty(cells)) continue;
    // Cells beyond the last marker: empty ones are trailing delimiters.
    while (cells.size() > want_cells && cells.back().text.empty()) {
      cells.pop_back();
    }
    if (cells.size() > want_cells) {
      if (extra_rows_++ == 0) first_extra_line_ = line.number;
      cells.resize(want_cells);
    }
    if (cells.size() < want_cells && li == last_data) {
      motion_.warnings.push_back(
          path_ + ":" + std::to_string(line.number) +
          ": the last data row is incomplete (" +
          std::to_string(cells.size() < 2 ? 0 : (cells.size() - 2)) + " of " +
          std::to_string(3 * markers) +
          " coordinates, truncated file?); it was dropped");
      break;
    }
    KINESPHERE_RETURN_IF_ERROR(CheckFrameAndTime(line, cells));
    if (cells.size() < want_cells) {
      if (padded_rows_++ == 0) first_padded_line_ = line.number;
    }
    if (static_cast<std::size_t>(motion_.frame_count) >= max_frames)
      return TakeTooLarge(path_ + ":" + std::to_string(line.number) + ":1",
                          markers, max_frames, max_take_bytes, text_.size());
    KINESPHERE_RETURN_IF_ERROR(ReadCoordinates(cells));
    ++motion_.frame_count;
  }
  if (any_missing_) motion_.present = std::move(present_);
  return Status::Ok();
}

// Frame# and Time must be numbers (Time may be empty in some exports).
Status TrcReader::CheckFrameAndTime(const Line& line,
                                    const std::vector<Cell>& cells) const {
  if (cells[0].text.empty() || !ParseNumber(cells[0].text)) {
    return ExpectedAt(path_, text_, cells[0].offset, "a frame number",
                      cells[0].text);
  }
  if (cells.size() < 2) {
    return ExpectedAtEnd(path_, text_, line, "a time");
  }
  if (!cells[1].text.empty() && !ParseNumber(cells[1].text)) {
    return ExpectedAt(path_, text_, cells[1].offset, "a time", cells[1].text);
  }
  return Status::Ok();
}

// One row's markers: a marker with an empty, NaN or absent coordinate is
// missing in that frame.
Status TrcReader::ReadCoordinates(const std::vector<Cell>& cells) {
  const std::size_t markers = motion_.point_names.size();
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
        return ExpectedAt(path_, text_, cells[c].offset,
                          "a number or an empty cell", cells[c].text);
      }
      xyz[a] = *v;
    }
    if (!ok) {
      any_missing_ = true;
      xyz[0] = xyz[1] = xyz[2] = 0;
    }
    motion_.positions.insert(motion_.positions.end(), xyz, xyz + 3);
    present_.push_back(ok ? 1 : 0);
  }
  return Status::Ok();
}

void TrcReader::WarnOfRows() {
  const std::size_t want_cells = 2 + 3 * motion_.point_names.size();
  if (padded_rows_ > 0) {
    motion_.warnings.push_back(
        path_ + ":" + std::to_string(first_padded_line_) + ": " +
        std::to_string(padded_rows_) + " data row(s) have fewer than " +
        std::to_string(want_cells) +
        " cells (first here); the absent markers were read as missing");
  }
  if (extra_rows_ > 0) {
    motion_.warnings.push_back(
        path_ + ":" + std::to_string(first_extra_line_) + ": " +
        std::to_string(extra_rows_) +
        " data row(s) have values beyond the last marker "
        "(first here); they were ignored");
  }
  const std::optional<long>& stated = stated_frames_.value;
  if (stated && *stated != motion_.frame_count) {
    motion_.warnings.push_back(
        Where(path_, text_, stated_frames_.offset) + ": NumFrames says " +
        std::to_string(*stated) + " but the file has " +
        std::to_string(motion_.frame_count) + " complete data rows; read " +
        std::to_string(motion_.frame_count));
  }
}

}  // namespace

Result<Motion> ReadTrc(const std::string& path, std::string_view text,
                       const ReadLimits& limits) {
  TrcReader reader(path, text, limits);
  return reader.Read();
}

}  // namespace kinesphere::internal
