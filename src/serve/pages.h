// The HTML pages of kinesphere-serve (include/kinesphere/serve.h): plain
// HTML5 with inline SVG figures and a little CSS, no script. These
// functions only write HTML from plain values (the rows, answers and
// pictures are made by serve/handlers.cc); every string from the catalog
// or the request is sanitized and escaped for where it goes: element text
// and attribute values through Html, URL query values through UrlEncode
// first (column names included).
//
// Links are relative to the page (`PageContext::root` leads from the page
// back to the site's root), so that the pages work unchanged behind a
// reverse proxy that serves them under a path prefix.
//
// Pure functions; thread-safe.
#ifndef KINESPHERE_SERVE_PAGES_H_
#define KINESPHERE_SERVE_PAGES_H_

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"
#include "serve/archive.h"

namespace kinesphere::internal {

// `s` safe as HTML text and as a double-quoted attribute value.
std::string Html(std::string_view s);
// A query parameter's value: RFC 3986's unreserved characters as they are,
// every other byte %XX.
std::string UrlEncode(std::string_view v);

struct PageContext {
  // From the page to the site's root: "" for /, "../" for
  // /performances/1, "../../" for /keyframes/5/similar (RootOf).
  std::string root;
};
// The root of the page at `path` (its '/'s after the first, as "../").
std::string RootOf(std::string_view path);

// Parts of every page, for the pages written in their own files
// (phrase_page.cc, archive_page.cc): the head (title, the common style
// with `style` added, the archive link) and tail, a
// performance's link, a checkbox's attribute, and a search's metadata
// filter as hidden form fields, as the note of what it kept, and as a
// link's query ("&amp;where=..").
std::string Head(const PageContext& c, const std::string& title,
                 std::string_view style = "");
inline constexpr const char* kTail = "</body>\n</html>\n";
std::string PerfLink(const PageContext& c, std::int64_t id,
                     const std::string& path);
// A result's performer, piece and style (NamingText, metadata.h) as a
// line of its own, or "" when the manifest gives none.
std::string NamesLine(const Metadata& m);
std::string Checked(bool b);
std::vector<std::pair<std::string, std::string>> FilterTerms(
    const MetadataFilter& f);
std::string FilterFields(const MetadataFilter& f);
std::string FilterNote(const std::string& described, int performances);
std::string FilterQuery(const MetadataFilter& f);

// Whether a take's poses can be searched and compared, and when not, why,
// in words a person reads (PoseSearchability in handlers.h).
struct Searchability {
  bool searchable = true;
  std::string why;     // a sentence for people
  std::string detail;  // the catalog's own reason, when there is one
};

// The archive's address from the page (pages.cc).
std::string HomeOf(const PageContext& c);

// The archive page (archive_page.cc): the facets with their counts, the
// active filter as chips that remove it, the rows with their thumbnails
// (rows.facets and rows.thumbs as LoadArchive fills them; without them, no
// facets and no thumbnails), the pages.
std::string ArchivePage(const PageContext& c, const std::string& db_name,
                        const ArchiveRows& rows, const ArchiveView& view);

// The summary page; `svg` is SummarySvg's picture with `drawn` figures
// (`asked` is what ?max= asked, 0 for all; the server draws at most
// `cap`).
struct Figures {
  int asked = 24, drawn = 24, cap = 1000;
};
// The player (src/serve/static/player.js) over the picture: shown for a
// take that reads, playing /api/performances/ID/motion at ?fps=`fps` (0:
// the take's own rate).
struct PlayerView {
  bool shown = false;
  int fps = 0;
};
std::string PerformancePage(const PageContext& c,
                            const PerformanceSummary& summary,
                            const Searchability& search, const std::string& svg,
                            const Figures& figures,
                            const PlayerView& player = {});

// One result of a pose query with its figure (RenderFigureSvg).
struct PoseResultView {
  PoseMatch match;
  std::string figure_svg;
};
std::string KeyframeSimilarPage(const PageContext& c,
                                const KeyframeRecord& query,
                                const PerformanceRecord& query_performance,
                                const std::string& query_svg,
                                const PoseAnswer& answer,
                                const std::vector<PoseResultView>& results,
                                const PoseQueryOptions& options, int max_n);

std::string PerformanceSimilarPage(const PageContext& c,
                                   const SimilarAnswer& answer,
                                   const SimilarOptions& options, int max_n);

// The comparison of two performances; `svg` is CompareSvg's picture. With
// `player.shown`, both takes play side by side (B through the alignment),
// at ?fps= `fps_a` and `fps_b` (0: their own rates).
struct ComparePlayerView {
  bool shown = false;
  int fps_a = 0, fps_b = 0;
};
std::string ComparePage(const PageContext& c,
                        const PerformanceComparison& comparison,
                        const std::string& svg,
                        const ComparePlayerView& player = {});
// The form that asks which two performances to compare (`a` preselected
// as A when not 0), and how (by, sync): the takes that can be compared
// (those without pose descriptors marked: compared by volume), B's choice
// grouped by PickFor (same piece first; preset only to a take of the same
// piece), each choice with a field that filters it as one types
// (static/picker.js; without script the lists work as they are).
// archive_page.cc.
std::string CompareFormPage(const PageContext& c,
                            const std::vector<PerformanceRecord>& comparable,
                            std::int64_t a);

// An error page: the HTTP status and what was wrong.
std::string ErrorPage(const PageContext& c, int http_status,
                      const std::string& message);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_PAGES_H_
