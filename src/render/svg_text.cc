// Text in SVG pictures (render/svg_text.h); making text safe for XML is in
// util/xml_text.cc.
#include "render/svg_text.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace kinesphere::internal {
namespace {

// DejaVu Sans Bold advance widths (hmtx / unitsPerEm) of ' ' .. '~'.
constexpr double kAsciiEm[95] = {
    0.348, 0.456, 0.521, 0.838, 0.696, 1.002, 0.872, 0.306, 0.457, 0.457, 0.523,
    0.838, 0.380, 0.415, 0.380, 0.365, 0.696, 0.696, 0.696, 0.696, 0.696, 0.696,
    0.696, 0.696, 0.696, 0.696, 0.400, 0.400, 0.838, 0.838, 0.838, 0.580, 1.000,
    0.774, 0.762, 0.734, 0.830, 0.683, 0.683, 0.821, 0.837, 0.372, 0.372, 0.775,
    0.637, 0.995, 0.837, 0.850, 0.733, 0.850, 0.770, 0.720, 0.682, 0.812, 0.774,
    1.103, 0.771, 0.724, 0.725, 0.457, 0.365, 0.457, 0.838, 0.500, 0.500, 0.675,
    0.716, 0.593, 0.716, 0.678, 0.435, 0.716, 0.712, 0.343, 0.343, 0.665, 0.343,
    1.042, 0.712, 0.687, 0.716, 0.716, 0.493, 0.595, 0.478, 0.712, 0.652, 0.924,
    0.645, 0.652, 0.582, 0.712, 0.365, 0.712, 0.838};

constexpr const char* kEllipsis = "\xE2\x80\xA6";  // U+2026

// The byte length of the (valid) UTF-8 character at s[i].
std::size_t CharLength(std::string_view s, std::size_t i) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  const std::size_t n = c < 0x80 ? 1 : c < 0xE0 ? 2 : c < 0xF0 ? 3 : 4;
  return i + n <= s.size() ? n : s.size() - i;
}

double CharEm(std::string_view s, std::size_t i) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  if (c >= 0x20 && c < 0x7F) return kAsciiEm[c - 0x20];
  return 1.0;
}

}  // namespace

double NiceStep(double range, int target) {
  if (!(range > 0)) return 1;
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

std::string TickLabel(double value, double step) {
  const int decimals =
      std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals,
                std::fabs(value) < step * 1e-6 ? 0.0 : value);
  return buf;
}

double TextWidth(std::string_view s, double font_px) {
  double em = 0;
  for (std::size_t i = 0; i < s.size(); i += CharLength(s, i)) {
    em += CharEm(s, i);
  }
  return em * font_px;
}

std::string FitText(std::string_view s, double font_px, double max_px,
                    bool keep_end) {
  if (TextWidth(s, font_px) <= max_px) return std::string(s);
  // Character starts, so that cuts fall between characters.
  std::vector<std::size_t> starts;
  for (std::size_t i = 0; i < s.size(); i += CharLength(s, i)) {
    starts.push_back(i);
  }
  const double budget = max_px - TextWidth(kEllipsis, font_px);
  double used = 0;
  std::size_t kept = 0;  // characters kept
  for (; kept < starts.size(); ++kept) {
    const std::size_t at =
        keep_end ? starts[starts.size() - 1 - kept] : starts[kept];
    const double w = CharEm(s, at) * font_px;
    if (used + w > budget) break;
    used += w;
  }
  if (kept == 0) return budget >= 0 ? kEllipsis : "";
  if (keep_end) {
    return kEllipsis + std::string(s.substr(starts[starts.size() - kept]));
  }
  const std::size_t end = kept < starts.size() ? starts[kept] : s.size();
  return std::string(s.substr(0, end)) + kEllipsis;
}

std::vector<std::string> WrapText(std::string_view s, double font_px,
                                  double max_px) {
  std::vector<std::string> lines;
  std::string line;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && s[i] == ' ') ++i;
    if (i >= s.size()) break;
    std::size_t j = s.find(' ', i);
    if (j == std::string_view::npos) j = s.size();
    const std::string_view word = s.substr(i, j - i);
    i = j;
    const std::string joined =
        line.empty() ? std::string(word) : line + " " + std::string(word);
    if (TextWidth(joined, font_px) <= max_px) {
      line = joined;
      continue;
    }
    if (!line.empty()) lines.push_back(line);
    line = FitText(word, font_px, max_px, /*keep_end=*/false);
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

}  // namespace kinesphere::internal
