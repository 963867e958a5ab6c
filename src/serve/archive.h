// The archive page's rows (kinesphere-serve's `/`): the performances a
// view keeps, in its order, the facets of the metadata with their counts,
// and each row's thumbnail, as plain values for the page to write; and the
// compare form's choice of takes (same piece first).
//
// Pure functions (thread-safe), but LoadArchive, which reads a catalog.
#ifndef KINESPHERE_SERVE_ARCHIVE_H_
#define KINESPHERE_SERVE_ARCHIVE_H_

#include <cstdint>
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

// One value of a facet: how many of the takes the view keeps have it, and
// whether the view's filter asks for it (its where KEY=VALUE, or a tag).
struct FacetValue {
  std::string value;
  int count = 0;
  bool active = false;
};
// A metadata column (or `format`, the takes' own) with its values among
// the takes the view keeps, most first.
struct Facet {
  std::string key;
  std::vector<FacetValue> values;  // at most kMaxFacetValues
  int more = 0;                    // values left out
};
inline constexpr std::size_t kMaxFacetValues = 60;

// A row's thumbnail: its volume curve as a sparkline and one key pose.
struct ArchiveThumb {
  // The curve in at most kSparkBuckets spans of equal time, each span's
  // least and greatest volume (litres; NaN for a span without one). Empty:
  // no curve stored (an unreadable take).
  std::vector<float> lo, hi;
  double peak_l = 0;  // the greatest volume of the take
  // The key pose: an inline <svg class="pose-figure ..."> of one selected
  // key-frame (KeyframeThumbSvg), at `pose_time_s` of the take (0-based
  // `pose_frame`); empty when the take has no selected key-frame.
  std::string pose_svg;
  double pose_time_s = 0;
  int pose_frame = 0;
};
inline constexpr std::size_t kSparkBuckets = 64;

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
  // Every take the view keeps (all pages), in its order.
  std::vector<std::int64_t> matching_ids;
  // Filled by LoadArchive: the facets of the takes the view keeps, and
  // the thumbnail of each row (parallel to `rows`).
  std::vector<Facet> facets;
  std::vector<ArchiveThumb> thumbs;
};

// The longest folder prefix (ending in '/') of every path in `all`.
std::string CommonFolder(const std::vector<PerformanceRecord>& all);

// `all` (the whole catalog, List's order) as `view` shows it. Sorting is
// stable; takes without the metadata value sorted on come last.
ArchiveRows ArchiveOf(std::vector<PerformanceRecord> all,
                      const ArchiveView& view);

// Whether where=KEY=VALUE can name the column `key` (one with '=' or '~'
// in its name cannot be told from its value): only those get facets and
// links that filter.
bool Filterable(const std::string& key);

// The facets of `counts` (Catalog::ValueCounts of the takes a view keeps):
// the metadata columns in `columns`' order, then `format`; notes (long
// text) and columns that are not Filterable left out; each value that
// `filter` asks for marked active.
std::vector<Facet> FacetsOf(const std::vector<Catalog::ValueCount>& counts,
                            const std::vector<std::string>& columns,
                            const MetadataFilter& filter);

// `volume_l` (one value a frame, NaN where none) as a thumbnail's lo, hi
// and peak_l.
void SketchCurve(const std::vector<double>& volume_l, ArchiveThumb* thumb);

// The selected key-frame that stands for a take in its thumbnail: the
// selected maximum of the greatest volume (its most open pose), else the
// selected key-frame of the greatest volume; nullptr when none is selected.
const KeyframeRecord* KeyPoseOf(const std::vector<KeyframeRecord>& keyframes);

// ArchiveOf the catalog's takes `all` (List), with the facet counts of the
// takes it keeps and the thumbnails of the page's rows read from `catalog`
// (in the caller's read scope, so that all of it is one snapshot).
Result<ArchiveRows> LoadArchive(Catalog& catalog,
                                std::vector<PerformanceRecord> all,
                                const ArchiveView& view);

// The compare form's choice of takes for B (and A): those related to the
// take `a` first, in groups, each take in the first group it belongs to.
struct PickGroup {
  std::string label;  // "Same piece: Hagoromo", ..., "Other takes"
  std::vector<const PerformanceRecord*> takes;
};
struct ComparePick {
  std::vector<PickGroup> groups;  // none empty
  // The take B is preset to: the first of the same piece (0: none, so the
  // form asks; never an unrelated take).
  std::int64_t preset_b = 0;
};
// `comparable` grouped for A = `a` (0: none given, one group "Takes"):
// same piece, then same performer, then same style (ASCII case ignored),
// then the others; `a` itself left out of B's choice. The pointers are into
// `comparable`.
ComparePick PickFor(const std::vector<PerformanceRecord>& comparable,
                    std::int64_t a);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_ARCHIVE_H_
