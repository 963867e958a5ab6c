// Text made safe for XML and HTML documents: the SVG pictures
// (render/) and the server's pages (serve/) both write any string through
// these (internal).
//
// Pure functions; thread-safe.
#ifndef KINESPHERE_UTIL_XML_TEXT_H_
#define KINESPHERE_UTIL_XML_TEXT_H_

#include <string>
#include <string_view>

namespace kinesphere::internal {

// `s` as valid UTF-8 that XML 1.0 accepts: every byte that is not part of a
// well-formed UTF-8 sequence (and every surrogate, U+FFFE, U+FFFF) becomes
// U+FFFD, every control character (tab and newline included) a space. Not
// yet escaped.
std::string SanitizeText(std::string_view s);

// `s` (sanitized) with & < > " ' written as entities: safe as element text
// and as a double-quoted attribute value.
std::string EscapeXml(std::string_view s);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_XML_TEXT_H_
