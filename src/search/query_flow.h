// The steps FindPose and FindSimilar share (internal), in the order a query
// takes them: opening it (its catalog, one read snapshot for all it reads,
// the descriptor version it searches), its metadata filter, running its
// ranking over the searcher that fits (an exact scan of the few
// performances a filter keeps, else the index, rebuilt once when its file
// is found corrupted), the widening search for neighbors that pass, and one
// result per recording.
#ifndef KINESPHERE_SEARCH_QUERY_FLOW_H_
#define KINESPHERE_SEARCH_QUERY_FLOW_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/metadata.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/status.h"
#include "search/searcher.h"

namespace kinesphere::internal {

// -n from 1 to kMaxResults.
Status CheckN(int n);

// "Nothing close" for the form searched (kNothingClose* in pose_search.h).
double NothingClose(PoseForm form);

// An open query: the catalog it reads (the caller's, a server's open
// connection, or `db_path` opened read-only), one read snapshot of it held
// as long as this lives (the query pose, the index, the key-frames and the
// performances agree even while an indexer writes), and the descriptor
// version it searches: the newest in the catalog (performances with older
// descriptors are left out, and `notes` says so).
class QueryScope {
 public:
  static Result<std::unique_ptr<QueryScope>> Open(
      Catalog* given, const std::string& db_path, PoseIndexCache* cache,
      std::vector<std::string>* notes);
  QueryScope(const QueryScope&) = delete;
  QueryScope& operator=(const QueryScope&) = delete;

  Catalog& catalog() const { return *catalog_; }
  int version() const { return version_; }

 private:
  QueryScope() = default;
  std::unique_ptr<Catalog> owned_;
  Catalog* catalog_ = nullptr;
  std::optional<Catalog::ReadScope> snapshot_;  // ends before owned_ closes
  int version_ = 0;
};

// The searchable performances (with descriptors of `version`) and those
// of them that pass a metadata filter.
struct Allowed {
  std::set<std::int64_t> ids;
  std::size_t searchable = 0;
  std::string filter;  // MetadataFilter::Describe
  // Whether an exact scan of the allowed performances' key-frames beats
  // the index (see kPrefilterBelow).
  bool prefilter() const { return ids.size() * kPrefilterBelow < searchable; }
};
// nullopt without a filter.
Result<std::optional<Allowed>> AllowedBy(Catalog& cat,
                                         const MetadataFilter& filter,
                                         int version, PoseIndexCache* cache);

// A query's metadata filter (nullopt without one): which performances pass,
// said in the answer's `filter`, `filter_performances` and, when none
// passes, `notes` (PoseAnswer or SimilarAnswer).
template <typename Answer>
Result<std::optional<Allowed>> FilterFor(Catalog& cat,
                                         const MetadataFilter& filter,
                                         int version, PoseIndexCache* cache,
                                         Answer* answer) {
  Result<std::optional<Allowed>> allowed =
      AllowedBy(cat, filter, version, cache);
  if (!allowed.ok() || !*allowed) return allowed;
  answer->filter = (*allowed)->filter;
  answer->filter_performances = static_cast<int>((*allowed)->ids.size());
  if ((*allowed)->ids.empty())
    answer->notes.push_back("no searchable performance matches " +
                            answer->filter + " (of " +
                            std::to_string((*allowed)->searchable) + ")");
  return allowed;
}

// The passing performances of a filter, or nullptr without one.
const std::set<std::int64_t>* OnlyOf(const std::optional<Allowed>& allowed);

// The note of a filter whose passing performances have no rows to search.
std::string NothingToSearchNote(const std::string& filter);

// A query's search and ranking over one searcher.
using Rank = std::function<Status(const Searcher&)>;
// Runs `rank` over what a query searches: an exact scan of the passing
// performances when a filter keeps few of them, else the searcher of
// `space` (GetSearcher); when that was mapped from its file and the search
// found the file corrupted, says so in `notes`, rebuilds the index from the
// catalog (saving it over the bad file) and runs `rank` again.
Status SearchFiltered(Catalog& cat, const Space& space,
                      const std::optional<Allowed>& allowed, bool exact,
                      std::size_t exact_scan_below, std::ostream* notes,
                      PoseIndexCache* cache, const Rank& rank);

// The performance of each hit the searcher does not know (an index file
// loaded for one query), from the catalog, each key-frame looked up once.
class PerformanceOf {
 public:
  PerformanceOf(Catalog& cat, const Searcher& s) : cat_(cat), s_(s) {}
  Status Fill(std::vector<Hit>* hits);

 private:
  Catalog& cat_;
  const Searcher& s_;
  std::unordered_map<std::int64_t, std::int64_t> map_;
};

// The neighbors of each of `queries` whose performance `accept` lets
// through, nearest first (hits[i] for queries[i]): of each query's k
// nearest rows (Searcher::Neighbors), k growing fourfold from `k` until
// `enough(hits)` or k reaches every row (each round's hits replace the
// last's; `enough` sees every round's, the last included, so it may keep
// what it makes of them).
Status NearestAccepted(
    const Searcher& s, PerformanceOf& perf_of,
    const std::vector<const std::vector<float>*>& queries, std::size_t k,
    const std::function<bool(std::int64_t)>& accept,
    const std::function<bool(const std::vector<std::vector<Hit>>&)>& enough,
    std::vector<std::vector<Hit>>* hits);

// A performance in a ranking, best (lowest score) first.
struct Ranked {
  std::int64_t performance = 0;
  double score = 0;
};
// Appends to `results` the first n of `ranked`, one per recording: a
// performance whose content an earlier result has (a byte-identical copy
// at another path) is named in that result's same_recording instead. Copies
// score alike, so once n results are in only ties (within 1e-6) can still
// be copies. make(i, record) makes the result of ranked[i] (Result<Match>).
template <typename Match, typename Make>
Status OnePerRecording(Catalog& cat, const std::vector<Ranked>& ranked, int n,
                       Make make, std::vector<Match>* results) {
  std::map<std::string, std::size_t> result_of_hash;
  double last = 0;  // the score of the last result
  for (std::size_t i = 0; i < ranked.size(); ++i) {
    const Ranked& r = ranked[i];
    if (static_cast<int>(results->size()) >= n && r.score > last + 1e-6) break;
    Result<PerformanceRecord> p = cat.GetWithoutCounts(r.performance);
    if (!p.ok()) return p.status();
    if (auto seen = result_of_hash.find(p->content_hash);
        seen != result_of_hash.end()) {
      (*results)[seen->second].same_recording.push_back(p->path);
      continue;
    }
    if (static_cast<int>(results->size()) >= n) continue;
    result_of_hash[p->content_hash] = results->size();
    Result<Match> m = make(i, *p);
    if (!m.ok()) return m.status();
    results->push_back(std::move(m).value());
    last = r.score;
  }
  return Status::Ok();
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_QUERY_FLOW_H_
