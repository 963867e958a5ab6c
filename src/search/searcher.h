// What a pose query searches for one state of the catalog (pose_search.cc):
// the rows of one searched set (selected key-frames or all extrema, one
// descriptor version and form) and an index over them.
//
// A one-shot query makes its searcher from the index file beside the
// catalog, or builds it. A long-running process (PoseIndexCache, for
// kinesphere-serve) makes one per catalog state it meets: the first from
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
#include "kinesphere/pose_search.h"
#include "search/row_sketch.h"

namespace kinesphere::internal {

// One set of descriptors a query can search.
struct Space {
  bool selected = true;  // selected key-frames, or every raw extremum
  int version = kDescriptorVersion;
  PoseForm form = PoseForm::kContext;
};

// The catalog's descriptors of `s`, in the form of `s` (one performance's
// when given).
Result<Catalog::DescriptorSet> SpaceDescriptors(
    Catalog& cat, const Space& s,
    std::optional<std::int64_t> performance = std::nullopt);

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

// A neighbour of a query.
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
  // Neighbours), and the query then rebuilds the index (pose_search.cc,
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
  std::shared_ptr<const StampMap> stamps;  // this state's

  std::size_t size() const {
    return base ? base->index.size() - dead_rows + changed_rows : 0;
  }
  int dim() const { return base ? base->index.dim() : 0; }

  // The k nearest rows to `query`, nearest first: from the base index
  // without its dead rows (widened until k remain), merged with an exact
  // scan of the changed rows. A corrupted index file is kCorrupt naming it
  // (only for a lazily checked searcher).
  Result<std::vector<Hit>> Neighbours(const std::vector<float>& query,
                                      std::size_t k) const;

  // Calls fn(row values, key-frame id) for each row of `performance`;
  // false when this searcher does not know them (read the catalog).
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
    auto rows = base->rows_of.find(performance);
    if (rows == base->rows_of.end()) return false;
    for (std::size_t r : rows->second)
      fn(base->index.descriptors() + r * d, base->index.ids()[r]);
    return true;
  }

  // The base rows of `performance` when they are all its rows in this
  // state (it is neither changed nor dead, and the base knows it), else
  // nullptr.
  const std::vector<std::uint32_t>* BaseRows(std::int64_t performance) const {
    if (!base || changed.count(performance) || dead.count(performance))
      return nullptr;
    auto rows = base->rows_of.find(performance);
    return rows == base->rows_of.end() ? nullptr : &rows->second;
  }

  // Every performance with rows (when the rows' performances are known).
  std::set<std::int64_t> Performances() const;
};

// The searcher of `space` for the catalog's snapshot: from `cache` when
// given (made once per catalog state, never saved; see above), else from
// the index file beside the catalog, or built (and saved). `use_file`
// false: not from the index file (it was found corrupted), built again.
// An index file kept in memory is verified completely first (Verify).
Result<std::shared_ptr<const Searcher>> GetSearcher(
    const std::string& db_path, Catalog& cat, const Space& space, bool exact,
    std::size_t exact_scan_below, std::ostream* notes, PoseIndexCache* cache,
    bool use_file = true);

// The catalog's descriptor versions (Catalog::DescriptorVersions), read
// once per catalog state when `cache` is given.
Result<std::map<int, int>> DescriptorVersions(Catalog& cat,
                                              PoseIndexCache* cache);

// The catalog's performance briefs (Catalog::Briefs), read once per
// catalog state when `cache` is given: they change only with a Put, Remove
// or Touch, each of which gives the catalog a new state token.
using Briefs = std::vector<Catalog::PerformanceBrief>;
Result<std::shared_ptr<const Briefs>> BriefsOf(Catalog& cat,
                                               PoseIndexCache* cache);

// Whether the squared distance of `a` and `b` (dim floats) is surely above
// `limit_squared`, quickly: a float sum over vector lanes (8 with AVX2,
// else 4), checked every 16 values, that passes the limit by a margin of
// 1e-4: far beyond its relative error (at most ~50 x 2^-24 for 153 values)
// and that of the exact computations it stands in for (a float sum in
// order, ~160 x 2^-24; a double sum), so that a row it rules out they rule
// out too. False when unsure.
bool SurelyFartherThan(const float* a, const float* b, int dim,
                       double limit_squared);
// The same for n rows at once: `maybe` gets the indices (into rows) of
// those not surely farther from `q`, in order.
void RowsNotSurelyFarther(const float* q, int dim, double limit_squared,
                          const float* const* rows, std::size_t n,
                          std::vector<std::uint32_t>* maybe);
// The squared distance of `a` and `b` (dim floats) as a float sum in
// vector lanes (8 with AVX2, else 4), in no particular order: within a
// relative 1e-5 of the exact value (n non-negative terms summed in any
// order err by at most (n - 1) x 2^-24 relatively; 153 values: 9e-6).
// For ranking candidates quickly before an exact computation.
float FastSquaredDistance(const float* a, const float* b, int dim);
// The relative margin by which FastSquaredDistance values are compared so
// that the exact order is kept: ten times its error.
inline constexpr double kFastDistanceMargin = 1e-4;

// The plain distance of two rows of dim floats, summed in double in
// order: what match counts and similar's scores are made of.
double RowDistance(const float* a, const float* b, int dim);

// For each query key-frame (query[i].second, dim floats) its nearest of
// `rows` (the first of equals, in row order; ids[r] is row r's key-frame)
// and for each row its nearest query key-frame, by RowDistance: exactly
// what comparing every pair by RowDistance gives. Every pair is compared
// by FastSquaredDistance first (several times quicker), and RowDistance
// computed only for the pairs within its margin of a minimum, which the
// exact minima always are. rows and query not empty; `fast` is scratch.
void NearestBothWays(
    const std::vector<const float*>& rows, const std::vector<std::int64_t>& ids,
    const std::vector<std::pair<int, std::vector<float>>>& query, int dim,
    std::vector<float>* fast, std::vector<MatchedKeyframe>* best,
    std::vector<double>* back);

// The same for n consecutive rows from `block`.
void BlockRowsNotSurelyFarther(const float* q, int dim, double limit_squared,
                               const float* block, std::size_t n,
                               std::vector<std::uint32_t>* maybe);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_SEARCHER_H_
