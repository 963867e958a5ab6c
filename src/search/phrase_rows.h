// The rows phrase search seeds and verifies on (internal; issue 21 §3):
// every take's 10 fps rows (Catalog::Tracks, rebuilt as context
// descriptors) in one PoseIndex, a FLANN k-d forest (kExact below
// `exact_scan_below` rows), whose row ids are (performance id <<
// kPhraseFrameBits) | the row's frame, in ascending order, so that one
// take's rows are one contiguous range (PoseIndex::RowsWithIds) and each
// row says its frame.
//
// Kept beside the catalog as `<db>.phrase-rows.idx` (the pose index's file
// format, tagged with the catalog's identity and state like it: never
// stale, never another catalog's), mapped by a one-shot query; kept in
// memory by a PoseIndexCache (index_cache.h), with the take means.
#ifndef KINESPHERE_SEARCH_PHRASE_ROWS_H_
#define KINESPHERE_SEARCH_PHRASE_ROWS_H_

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_index.h"
#include "kinesphere/status.h"
#include "search/phrase_match.h"

namespace kinesphere::internal {

// Frames of a row id (a take's rows past frame 2^24, 38.8 h at 120 fps,
// are left out, and a note says so).
inline constexpr int kPhraseFrameBits = 24;
inline constexpr std::int64_t kPhraseFrameMask =
    (std::int64_t{1} << kPhraseFrameBits) - 1;
// The leaves one seed search visits (FLANN checks), and the rows it asks
// for first (widened fourfold until kSeedTakes takes are met).
inline constexpr int kPhraseChecks = 512;
inline constexpr std::size_t kPhraseFirstRows = 256;

struct PhraseRows {
  PoseIndex index;
  bool exact = false;    // a scan (no file)
  bool rebuilt = false;  // built for this query (not loaded)
  // Mapped from its file for one query: a block is checked when first
  // read (Corrupt from a search: rebuild).
  bool lazily_checked = false;
  std::string path;  // the file's
  std::size_t takes = 0;
  int rows_left_out = 0;  // rows past kPhraseFrameBits
  // Kept in memory (a cache's): the take means by performance id; else
  // empty (read from the catalog per take).
  std::map<std::int64_t, std::vector<float>> means;
};

// `<db>.phrase-rows.idx`.
std::string PhraseIndexPath(const std::string& db_path);

// The rows of the catalog's snapshot: its file when it was saved for this
// state (unless `use_file` is false: found corrupted), else built from the
// catalog and, with `save` and not exact, saved (`notes` says so). Kept in
// memory (`save` false): the file is verified completely and the means
// are read.
Result<std::shared_ptr<const PhraseRows>> OpenPhraseRows(
    const std::string& db_path, Catalog& cat, bool exact,
    std::size_t exact_scan_below, std::ostream* notes, bool save,
    bool use_file);

// PhraseSource over PhraseRows for one query (one thread): takes are
// performance ids; means from the rows' own or the catalog.
class IndexedPhraseSource : public PhraseSource {
 public:
  IndexedPhraseSource(const PhraseRows& rows, Catalog& cat)
      : rows_(rows), cat_(cat) {}
  int dim() const override { return rows_.index.dim(); }
  Status NearestTakes(const float* x, std::size_t k, const PhraseScope& scope,
                      std::vector<NearRow>* out) const override;
  Status Rows(std::size_t take, const float** rows,
              std::size_t* n) const override;
  Status Mean(std::size_t take, const float** mean) const override;
  // The frame of row `row` of take `take` (after Rows of it).
  Result<int> RowFrame(std::size_t take, std::size_t row) const;

 private:
  // The index rows of a take, [begin, end).
  Result<std::pair<std::size_t, std::size_t>> Range(std::int64_t perf) const;
  const PhraseRows& rows_;
  Catalog& cat_;
  mutable std::unordered_map<std::int64_t, std::pair<std::size_t, std::size_t>>
      ranges_;
  mutable std::unordered_map<std::int64_t, std::vector<float>> means_;
  mutable std::vector<float> query_;
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_PHRASE_ROWS_H_
