// Text in SVG pictures: making any string safe to put in a document, and
// measuring it so that a layout can keep texts from overlapping.
//
// Pure functions; thread-safe.
#ifndef KINESPHERE_RENDER_SVG_TEXT_H_
#define KINESPHERE_RENDER_SVG_TEXT_H_

#include <string>
#include <string_view>
#include <vector>

#include "util/xml_text.h"  // SanitizeText, EscapeXml

namespace kinesphere::internal {

// The font the pictures ask for (the SVG `font-family`); the metrics below
// are DejaVu Sans Bold's (Debian's default sans-serif, and the widest of the
// common sans-serif fonts), so they bound the regular and bold faces of
// DejaVu Sans, Liberation Sans, Arial and Helvetica from above.
inline constexpr const char* kSvgFontFamily =
    "DejaVu Sans, Verdana, Liberation Sans, Arial, sans-serif";
// Above and below the baseline, in units of the font size (DejaVu's
// hhea ascender 0.928 and descender 0.236, rounded up).
inline constexpr double kSvgAscent = 0.93;
inline constexpr double kSvgDescent = 0.24;

// Axis ticks: a 1-2-5 step giving about `target` intervals over `range`
// (1 for an empty range), and a tick value written with as many decimals
// as the step needs (-0 written as 0).
double NiceStep(double range, int target);
std::string TickLabel(double value, double step);

// An upper bound on the advance width in px of sanitized text `s` set at
// `font_px`: DejaVu Sans Bold's widths for printable ASCII, 1 em for any
// other character (the widest of the usual Latin, Greek, Cyrillic and CJK
// glyphs is about that).
double TextWidth(std::string_view s, double font_px);

// `s` (sanitized) cut to at most `max_px` wide at `font_px`: unchanged when
// it fits, else its end (`keep_end`) or its start with an ellipsis on the
// cut side, whole characters only. Never longer than `s`.
std::string FitText(std::string_view s, double font_px, double max_px,
                    bool keep_end);

// `s` (sanitized) broken at spaces into lines at most `max_px` wide; a word
// wider than a line is cut with FitText.
std::vector<std::string> WrapText(std::string_view s, double font_px,
                                  double max_px);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_RENDER_SVG_TEXT_H_
