// PoseIndexCache: the pose indexes of FindPose and FindSimilar
// (pose_search.h) kept in memory by a long-running process.
#ifndef KINESPHERE_POSE_INDEX_CACHE_H_
#define KINESPHERE_POSE_INDEX_CACHE_H_

#include <cstddef>
#include <memory>

namespace kinesphere {

namespace internal {
class PoseIndexCacheAccess;
}  // namespace internal

// The pose indexes a long-running process (kinesphere-serve) keeps in
// memory between queries, one per searched set (selected key-frames or all
// extrema, descriptor version, form, exact or not). A query through the
// cache uses the searcher made for the catalog's current identity and
// state, as read in the query's own snapshot; otherwise it makes it from
// that snapshot and keeps it (the last 3 states). The first is loaded from
// the index file beside the catalog when its tag names exactly that state,
// else built; each later state's is the last base index with the changes
// since (the rows of changed performances left out of the index and
// scanned exactly beside it, src/search/index_cache.h), which costs a commit
// milliseconds instead of a rebuild; once the changes pass a share of the
// base, a new base is built from the rows in memory, in the background.
// Nothing is ever written, and results are never stale. Thread-safe: any
// number of queries at once; one searcher is made at a time, and queries
// that need it wait for it.
class PoseIndexCache {
 public:
  // A new base is built once the changes since the last (rows left out of
  // it plus rows scanned beside it) pass max(min_rebuild_rows, 1/8 of its
  // rows).
  static constexpr std::size_t kMinRebuildRows = 2000;
  explicit PoseIndexCache(std::size_t min_rebuild_rows = kMinRebuildRows);
  ~PoseIndexCache();
  PoseIndexCache(const PoseIndexCache&) = delete;
  PoseIndexCache& operator=(const PoseIndexCache&) = delete;
  // How many searchers were made (built, loaded, or from a base and the
  // changes since) so far: one per catalog state queried.
  int made() const;
  // How many new bases were built from the changes (in the background for
  // an index, at once for a scan).
  int bases_built() const;
  // Returns once no background rebuild runs (tests).
  void WaitForRebuild();

 private:
  friend class internal::PoseIndexCacheAccess;
  struct Impl;  // src/search/index_cache.cc
  std::unique_ptr<Impl> impl_;
};

}  // namespace kinesphere

#endif  // KINESPHERE_POSE_INDEX_CACHE_H_
