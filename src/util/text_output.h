// Formatting helpers shared by the query outputs (internal).
#ifndef KINESPHERE_UTIL_TEXT_OUTPUT_H_
#define KINESPHERE_UTIL_TEXT_OUTPUT_H_

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace kinesphere::internal {

// `v` with `decimals` digits after the point; "-" for NaN or infinity.
std::string Fixed(double v, int decimals);

// "1 frame", "0 frames", "2 frames": `n` and the word, singular for 1 only;
// `plural` for a word that does not take an "s" ("copy", "copies").
std::string Count(long long n, std::string_view singular,
                  std::string_view plural = {});

// The frame rate people read, the same in every table and picture: at
// most 3 decimals, trailing zeros dropped ("30", "29.97", "107.527"; "-"
// for NaN or infinity).
std::string FpsText(double fps);
// A take's duration, the same in every table and picture: frames / fps
// seconds (each frame lasts 1/fps) with 2 decimals, "32.50" ("-" without
// a rate). Units are the caller's: a table column says duration_s, text
// adds " s".
std::string DurationText(long long frames, double fps);

// A CSV field, quoted (RFC 4180) when it holds a comma, quote or newline.
// Control characters other than line breaks and tabs are written as \xNN
// (a raw ESC would reach the terminal or spreadsheet that shows the CSV).
std::string CsvField(const std::string& s);

// The columns `s` takes in a terminal: 2 for each East Asian wide or
// fullwidth character (CJK, Hangul, kana, fullwidth forms, most emoji), 0 for
// combining marks and zero-width characters, 1 for any other character and
// for each byte that is not valid UTF-8.
std::size_t DisplayWidth(const std::string& s);

// `s` cut to at most `width` display columns, ending in "…" when cut;
// control characters (a newline in a note) shown as one space each.
std::string FitWidth(const std::string& s, std::size_t width);
// Writes a header, a rule of dashes and the rows, columns two spaces apart
// and lined up by DisplayWidth (not bytes); `numeric` columns are
// right-aligned, the others left-aligned.
void PrintTable(std::ostream& out, const std::vector<std::string>& header,
                const std::vector<std::vector<std::string>>& rows,
                const std::vector<bool>& numeric);

// Writes `j` indented by 2 with a final newline; text that is not UTF-8
// (file or joint names) is written with U+FFFD instead of failing.
void PrintJson(std::ostream& out, const nlohmann::json& j);
// `v` as a JSON number, or null for NaN or infinity (no volume there).
nlohmann::json JsonNumber(double v);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_TEXT_OUTPUT_H_
