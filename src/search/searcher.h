// What a pose query searches for one state of the catalog (find_pose.cc,
// find_similar.cc): the rows of one searched set (selected key-frames or
// all extrema, one descriptor version and form) and an index over them.
//
// A one-shot query makes its searcher from the index file beside the
// catalog, or builds it (OpenSearcher). A long-running process
// (PoseIndexCache, index_cache.h, for kinesphere-serve) makes one per
// catalog state it meets: the first from
// the catalog; every later one from the last base index and the changes
// since, found by comparing per-performance stamps (Catalog::KeyframeStamps):
// the base rows of a changed or removed performance are left out of its
// answers and the changed performances' current rows are scanned exactly
// beside the index. Answers therefore follow every commit at once (never
// stale); when the changes grow past a share of the base, a new base is
// built from the rows in memory, in the background, and used from then on.
#ifndef KINESPHERE_SEARCH_SEARCHER_H_
#define KINESPHERE_SEARCH_SEARCHER_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/pose_index.h"
#include "search/row_sketch.h"

namespace kinesphere::internal {

// One set of descriptors a query can search.
struct Space {
  bool selected = true;  // selected key-frames, or every raw extremum
  int version = kDescriptorVersion;
  PoseForm form = PoseForm::kContext;
  // Each row minus its take's mean (search/centring.h; context form only).
  bool centred = false;
  // "context", "context-centred", "single", "v1": in file and cache names.
  std::string Name() const {
    return std::string(PoseFormName(form)) + (centred ? "-centred" : "");
  }
};

// The catalog's descriptors of `s`, in the form of `s` (one performance's
// when given; whole, partial or all rows).
Result<Catalog::DescriptorSet> SpaceDescriptors(
    Catalog& cat, const Space& s,
    std::optional<std::int64_t> performance = std::nullopt,
    Catalog::DescriptorRows which = Catalog::DescriptorRows::kAll);

// Partial descriptors (descriptor.h: some bones missing) are kept out of
// the pose index, whose L2 distance is not theirs: they are few, and every
// search scans them exactly by MaskedDistance beside the index (the seam:
// the index and its fast bounds only ever compare two whole rows).
struct PartialRows {
  std::vector<std::int64_t> keyframe_ids;  // ascending
  std::vector<std::int64_t> performance_ids;
  std::vector<float> values;  // dim per row
  int dim = 0;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> rows_of;
  std::size_t size() const { return keyframe_ids.size(); }
  const float* row(std::size_t r) const {
    return values.data() + r * static_cast<std::size_t>(dim);
  }
  void MapRows() {
    rows_of.clear();
    for (std::size_t r = 0; r < performance_ids.size(); ++r)
      rows_of[performance_ids[r]].push_back(static_cast<std::uint32_t>(r));
  }
};

// Whether a row of `dim` floats has every bone (and may be compared by
// plain L2 with another such row).
inline bool WholeRow(const float* v, int dim) {
  return BoneMaskOf(v, static_cast<std::size_t>(dim)) == kAllBones;
}

using StampMap = std::unordered_map<std::int64_t, Catalog::KeyframeStamp>;

// The rows an index was made over, and what is known of them. Immutable
// once made; shared by the searchers of several states.
struct IndexedRows {
  PoseIndex index;
  // The performance of each row, when known: for the exact scan and for
  // indexes kept in memory; empty for an index file loaded for one query.
  std::vector<std::int64_t> performance_of_row;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> rows_of;
  // Kept in memory only: the catalog and the stamps of the state the rows
  // are of.
  std::string catalog_id;
  StampMap stamps;
  // Of the index's rows, for rows kept in memory (made once, 64 bytes a
  // row, 0.05 s per 100k rows): match counting reads it instead of the
  // rows. Empty for rows of one query.
  RowSketch sketch;
  // The partial rows of the same state (not in `index`; always with their
  // performances).
  PartialRows partial;

  int dim() const { return index.size() > 0 ? index.dim() : partial.dim; }
  std::size_t size() const { return index.size() + partial.size(); }

  // Fills rows_of from performance_of_row, and the sketch when `kept`.
  void MapRows(bool kept) {
    for (std::size_t r = 0; r < performance_of_row.size(); ++r)
      rows_of[performance_of_row[r]].push_back(static_cast<std::uint32_t>(r));
    if (kept && !performance_of_row.empty())
      sketch.Make(index.descriptors(), index.size(), index.dim());
  }
};

// One performance's rows in a later state than the base's.
struct ChangedRows {
  Catalog::KeyframeStamp stamp;
  std::vector<std::int64_t> keyframe_ids;  // ascending
  std::vector<float> values;               // dim per key-frame
};

// A neighbor of a query.
struct Hit {
  std::int64_t keyframe = 0;
  std::int64_t performance = 0;  // 0: not known here (ask the catalog)
  float distance = 0;
};

struct Searcher {
  std::shared_ptr<const IndexedRows> base;
  bool exact = false;    // the answers are exact (a scan)
  bool rebuilt = false;  // the index was built (not loaded) for this query
  // Mapped from its file for one query and not verified as a whole: a
  // search may still find a corrupted block or node (Status kCorrupt, from
  // Neighbors), and the query then rebuilds the index (query_flow.cc,
  // RetryOnFault).
  bool lazily_checked = false;
  std::string path;  // the index file's
  // Since the base (indexes kept in memory only): the performances whose
  // base rows are no longer the catalog's, and the current rows of every
  // performance whose stamp differs from the base's.
  std::unordered_set<std::int64_t> dead;
  std::size_t dead_rows = 0;
  std::map<std::int64_t, std::shared_ptr<const ChangedRows>> changed;
  std::size_t changed_rows = 0;
  std::size_t dead_partial = 0;  // base partial rows of dead performances
  std::shared_ptr<const StampMap> stamps;  // this state's

  std::size_t size() const {
    return base ? base->size() - dead_rows - dead_partial + changed_rows : 0;
  }
  int dim() const { return base ? base->dim() : 0; }

  // The k nearest rows to `query` by MaskedDistance, nearest first: from
  // the base index without its dead rows (widened until k remain; a partial
  // query, zero where it has no bone, ranks the whole rows as the masked
  // distance does, which is then computed for them), merged with exact
  // scans of the base's partial rows and of the changed rows. A corrupted
  // index file is kCorrupt naming it (only for a lazily checked searcher).
  Result<std::vector<Hit>> Neighbors(const std::vector<float>& query,
                                     std::size_t k) const;

  // Calls fn(row values, key-frame id) for each row of `performance`, in
  // key-frame id order; false when this searcher does not know them (read
  // the catalog).
  template <typename F>
  bool ForEachRow(std::int64_t performance, F fn) const {
    const int d = dim();
    if (auto c = changed.find(performance); c != changed.end()) {
      const ChangedRows& r = *c->second;
      for (std::size_t i = 0; i < r.keyframe_ids.size(); ++i)
        fn(r.values.data() + i * d, r.keyframe_ids[i]);
      return true;
    }
    if (dead.count(performance)) return true;  // it has none now
    static const std::vector<std::uint32_t> kNone;
    auto rows = base->rows_of.find(performance);
    auto part = base->partial.rows_of.find(performance);
    const bool whole_known =
        base->index.size() == 0 || !base->performance_of_row.empty();
    if (rows == base->rows_of.end() &&
        (part == base->partial.rows_of.end() || !whole_known))
      return false;
    const std::vector<std::uint32_t>& w =
        rows == base->rows_of.end() ? kNone : rows->second;
    const std::vector<std::uint32_t>& p =
        part == base->partial.rows_of.end() ? kNone : part->second;
    std::size_t i = 0, j = 0;
    while (i < w.size() || j < p.size()) {
      if (j == p.size() ||
          (i < w.size() &&
           base->index.ids()[w[i]] < base->partial.keyframe_ids[p[j]])) {
        fn(base->index.descriptors() + w[i] * d, base->index.ids()[w[i]]);
        ++i;
      } else {
        fn(base->partial.row(p[j]), base->partial.keyframe_ids[p[j]]);
        ++j;
      }
    }
    return true;
  }

  // The base rows of `performance` when they are all its rows in this
  // state (it is neither changed nor dead, has no partial rows, and the
  // base knows it), else nullptr.
  const std::vector<std::uint32_t>* BaseRows(std::int64_t performance) const {
    if (!base || changed.count(performance) || dead.count(performance) ||
        base->partial.rows_of.count(performance))
      return nullptr;
    auto rows = base->rows_of.find(performance);
    return rows == base->rows_of.end() ? nullptr : &rows->second;
  }

  // Every performance with rows (when the rows' performances are known).
  std::set<std::int64_t> Performances() const;
};

// The tag naming one state of one catalog's index of `what` (a name of
// the indexed set): XXH3 of the catalog's id, the random token of its last
// commit (a restored backup written again gets a new token, so it never
// meets an index of the original's later state), its generation and
// `what`; 0 when the catalog has no identity or token (an old one on a
// read-only file): no index file is then used or saved.
Result<std::uint64_t> StateTag(Catalog& cat, const std::string& what);

// The index file of `space` beside the catalog at `db_path`:
// `<db>.poses-selected-context.idx` and the like.
std::string IndexPath(const std::string& db_path, const Space& space);

// A searcher's first rows, from the catalog's snapshot: the persisted
// index when it was saved for this state of the catalog (unless `use_file`
// is false: it was found corrupted); else, for a small set (fewer than
// `exact_scan_below` rows) or `exact`, a scan of the catalog's rows; else
// an index built from the catalog and (with `save`) saved for next time,
// saying so in `notes`. Without `save` (kept in memory) the file is
// verified completely and the rows' performances are always known. The
// rows go to `*rows`, the rest of the searcher is returned.
Result<Searcher> OpenSearcher(const std::string& db_path, Catalog& cat,
                              const Space& space, bool exact,
                              std::size_t exact_scan_below, std::ostream* notes,
                              bool save, bool use_file, IndexedRows* rows);

// An exact scan over the key-frames of `performances` only, read from the
// catalog (no index file is opened).
Result<std::shared_ptr<const Searcher>> PrefilteredSearcher(
    Catalog& cat, const Space& space,
    const std::set<std::int64_t>& performances);

// The rows of `perf` (pointers, ascending key-frame ids) and their ids:
// the searcher's own when it maps rows to performances, else (an index
// file loaded for one query, of this very state) the file's rows in the
// take's key-frame id range, checked as they are read (Corrupt names the
// file: the query rebuilds it), else read from the catalog into `*own`,
// which the pointers then point into.
Status RowsOf(Catalog& cat, const Space& space, const Searcher& s,
              std::int64_t perf, std::vector<const float*>* rows,
              std::vector<std::int64_t>* ids,
              std::optional<Catalog::DescriptorSet>* own);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_SEARCHER_H_
