// The HTML pages of kinesphere-serve (include/kinesphere/serve.h): plain
// HTML5 with inline SVG figures and a little CSS, no script. Every string
// from the catalog or the request (paths, formats, warnings, notes, the
// filter text) is sanitized and escaped here; URLs carry only numbers.
//
// Pure functions; thread-safe.
#ifndef KINESPHERE_SERVE_PAGES_H_
#define KINESPHERE_SERVE_PAGES_H_

#include <string>
#include <string_view>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"

namespace kinesphere::internal {

// `s` safe as HTML text and as a double-quoted attribute value.
std::string Html(std::string_view s);

// How the archive page is sorted and filtered.
struct ArchiveView {
  std::string filter;       // case-insensitive, on path and format
  std::string sort = "id";  // id, path, format, frames, fps, duration,
                            // keyframes
  bool descending = false;
};
// The performances matching the view, sorted (used by the page).
std::vector<PerformanceRecord> ArchiveRows(
    std::vector<PerformanceRecord> performances, const ArchiveView& view);
std::string ArchivePage(const std::string& db_name,
                        const std::vector<PerformanceRecord>& all,
                        const ArchiveView& view);

// The summary page; `svg` is SummarySvg's picture drawn with `max`.
std::string PerformancePage(const PerformanceSummary& summary,
                            const std::string& svg, int max);

// One result of a pose query with its figure (RenderFigureSvg).
struct PoseResultView {
  PoseMatch match;
  std::string figure_svg;
};
std::string KeyframeSimilarPage(const KeyframeRecord& query,
                                const PerformanceRecord& query_performance,
                                const std::string& query_svg,
                                const PoseAnswer& answer,
                                const std::vector<PoseResultView>& results,
                                const PoseQueryOptions& options, int max_n);

std::string PerformanceSimilarPage(const PerformanceRecord& query,
                                   const SimilarAnswer& answer,
                                   const SimilarOptions& options, int max_n);

// The comparison of two performances; `svg` is CompareSvg's picture.
std::string ComparePage(const PerformanceComparison& comparison,
                        const std::string& svg);
// The form that asks which two performances to compare (`a` preselected
// as A when not 0).
std::string CompareFormPage(const std::vector<PerformanceRecord>& all,
                            std::int64_t a);

// An error page: the HTTP status and what was wrong.
std::string ErrorPage(int http_status, const std::string& message);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_PAGES_H_
