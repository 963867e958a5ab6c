// The archive page's rows (kinesphere-serve's `/`): the performances a
// view keeps, in its order, as plain values for the page to write.
//
// Pure functions; thread-safe.
#ifndef KINESPHERE_SERVE_ARCHIVE_H_
#define KINESPHERE_SERVE_ARCHIVE_H_

#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/metadata.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// How the archive page is filtered and sorted.
struct ArchiveView {
  // ?q=: case-insensitive, anywhere in the path, the format or a metadata
  // value (at most kMaxArchiveText bytes).
  std::string text;
  // ?where= and ?tag=, as the API and the CLI take them.
  MetadataFilter filter;
  // id, path, format, frames, fps, duration, keyframes, or meta.KEY.
  std::string sort = "id";
  bool descending = false;
  // ?page=N (1-based): the rows (page - 1) * kArchivePageRows on; a page
  // past the last shows the last.
  int page = 1;
};

inline constexpr std::size_t kMaxArchiveText = 200;
// Rows on one page of the archive (a long archive is read page by page).
inline constexpr std::size_t kArchivePageRows = 100;

// InvalidArgument, listing what may be given, for a sort the page does not
// have.
Status CheckArchiveSort(const std::string& sort);

struct ArchiveRows {
  std::size_t total = 0;     // performances in the catalog
  std::size_t matching = 0;  // those the view keeps
  // Of those, sorted, the page's: at most kArchivePageRows from `first`.
  std::vector<PerformanceRecord> rows;
  std::size_t first = 0;
  int page = 1, pages = 1;
  // The metadata columns of the whole archive (notes left out: long),
  // in the usual order (OrderMetadataKeys).
  std::vector<std::string> columns;
  // The folder every take of the archive lies in ("/data/mocap/", with its
  // final '/'; "" when they share none): the page shows paths after it.
  std::string common_root;
};

// The longest folder prefix (ending in '/') of every path in `all`.
std::string CommonFolder(const std::vector<PerformanceRecord>& all);

// `all` (the whole catalog, List's order) as `view` shows it. Sorting is
// stable; takes without the metadata value sorted on come last.
ArchiveRows ArchiveOf(std::vector<PerformanceRecord> all,
                      const ArchiveView& view);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_ARCHIVE_H_
