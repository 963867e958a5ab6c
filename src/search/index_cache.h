// The searcher a pose query uses for its catalog's snapshot, made once per
// catalog state by a PoseIndexCache (include/kinesphere/pose_index_cache.h)
// or for one query from the index file beside the catalog, and the catalog
// reads a query makes once per state through the same cache (internal).
//
// Through the cache, each state's searcher is the last base index with the
// changes since (searcher.h: the rows of changed or removed performances
// left out of the base's answers, the changed performances' current rows
// scanned exactly beside it); when the changes pass max(min_rebuild_rows,
// 1/8 of the base), a new base is built from the rows in memory (at once
// for a scan, in a background thread at lower priority for a k-d forest)
// and installed for the states made meanwhile.
#ifndef KINESPHERE_SEARCH_INDEX_CACHE_H_
#define KINESPHERE_SEARCH_INDEX_CACHE_H_

#include <cstddef>
#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_index_cache.h"
#include "kinesphere/status.h"
#include "search/searcher.h"

namespace kinesphere::internal {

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

// Phrase search's rows (phrase_rows.h) for the catalog's snapshot: made
// once per catalog state and kept (the last 3) when `cache` is given (one
// made at a time; never saved), else OpenPhraseRows' file or build (and
// save). `use_file` false: not from the file (it was found corrupted).
struct PhraseRows;
Result<std::shared_ptr<const PhraseRows>> PhraseRowsOf(
    const std::string& db_path, Catalog& cat, bool exact,
    std::size_t exact_scan_below, std::ostream* notes, PoseIndexCache* cache,
    bool use_file = true);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_INDEX_CACHE_H_
