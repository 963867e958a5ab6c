// The steps FindPose and FindSimilar share (src/search/query_flow.h).
#include "search/query_flow.h"

#include <algorithm>
#include <utility>

#include "kinesphere/descriptor.h"
#include "search/index_cache.h"
#include "util/text_output.h"

namespace kinesphere::internal {
namespace {

// The descriptor version a query searches: the newest in the catalog.
// Performances with older descriptors are left out, and `notes` says so.
Result<int> ChooseVersion(Catalog& cat, PoseIndexCache* cache,
                          std::vector<std::string>* notes) {
  Result<std::map<int, int>> versions = DescriptorVersions(cat, cache);
  if (!versions.ok()) return versions.status();
  if (versions->empty())
    return Status::NotFound(
        cat.path() +
        ": the catalog has no key-frames with pose descriptors yet (index "
        "some takes whose skeletons map onto the body; kinesphere-query "
        "summary says why a take has none)");
  const int version = versions->rbegin()->first;
  if (version > kDescriptorVersion)
    return Status::Unsupported(
        cat.path() + ": its pose descriptors are version " +
        std::to_string(version) + ", newer than this build's (" +
        std::to_string(kDescriptorVersion) + "): use a newer kinesphere");
  int older = 0;
  for (const auto& [v, count] : *versions)
    if (v < version) older += count;
  if (older > 0)
    notes->push_back(
        Count(older, "performance") +
        (older == 1 ? " still has pose descriptors of an older version and "
                      "was not searched: re-index it"
                    : " still have pose descriptors of an older version and "
                      "were not searched: re-index them") +
        " (kinesphere-index PATH...)");
  if (version < kDescriptorVersion)
    notes->push_back(
        "this catalog's pose descriptors are version " +
        std::to_string(version) +
        " (an older build made them); re-index the archive "
        "(kinesphere-index PATH...) for version " +
        std::to_string(kDescriptorVersion) +
        ", which finds the same movement across styles far more often");
  return version;
}

// The catalog a query reads: the caller's (a server's open connection), or
// `db_path` opened read-only into `*owned`.
Result<Catalog*> UseCatalog(Catalog* given, const std::string& db_path,
                            std::unique_ptr<Catalog>* owned) {
  if (given) return given;
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(db_path, false);
  if (!c.ok()) return c.status();
  *owned = std::move(c).value();
  return owned->get();
}

// Runs `rank` (a query's search and ranking, Status) over the searcher of
// `space`; when the searcher was mapped from its file and the search found
// the file corrupted, says so in `notes`, rebuilds the index from the
// catalog (saving it over the bad file) and runs `rank` again.
Status RetryOnFault(Catalog& cat, const Space& space, bool exact,
                    std::size_t exact_scan_below, std::ostream* notes,
                    PoseIndexCache* cache, const Rank& rank) {
  Result<std::shared_ptr<const Searcher>> searcher = GetSearcher(
      cat.path(), cat, space, exact, exact_scan_below, notes, cache);
  if (!searcher.ok()) return searcher.status();
  Status ranked = rank(**searcher);
  if (ranked.ok() || ranked.code() != Status::Code::kCorrupt ||
      !(*searcher)->lazily_checked)
    return ranked;
  if (notes) *notes << ranked.message() << "; rebuilding it\n";
  searcher =
      GetSearcher(cat.path(), cat, space, exact, exact_scan_below, notes, cache,
                  /*use_file=*/false);
  if (!searcher.ok()) return searcher.status();
  return rank(**searcher);
}

}  // namespace

Status CheckN(int n) {
  if (n < 1 || n > kMaxResults)
    return Status::InvalidArgument("-n must be between 1 and " +
                                   std::to_string(kMaxResults));
  return Status::Ok();
}

double NothingClose(PoseForm form) {
  switch (form) {
    case PoseForm::kContext:
      return kNothingCloseContext;
    case PoseForm::kSingle:
      return kNothingCloseSingle;
    case PoseForm::kV1:
      break;
  }
  return kNothingCloseV1;
}

Result<std::unique_ptr<QueryScope>> QueryScope::Open(
    Catalog* given, const std::string& db_path, PoseIndexCache* cache,
    std::vector<std::string>* notes) {
  std::unique_ptr<QueryScope> q(new QueryScope());
  Result<Catalog*> used = UseCatalog(given, db_path, &q->owned_);
  if (!used.ok()) return used.status();
  q->catalog_ = *used;
  q->snapshot_.emplace(*q->catalog_);
  KINESPHERE_RETURN_IF_ERROR(q->snapshot_->status());
  Result<int> version = ChooseVersion(*q->catalog_, cache, notes);
  if (!version.ok()) return version.status();
  q->version_ = *version;
  return q;
}

Result<std::optional<Allowed>> AllowedBy(Catalog& cat,
                                         const MetadataFilter& filter,
                                         int version, PoseIndexCache* cache) {
  if (filter.empty()) return std::optional<Allowed>();
  Result<std::shared_ptr<const Briefs>> briefs = BriefsOf(cat, cache);
  if (!briefs.ok()) return briefs.status();
  Result<std::map<std::int64_t, Metadata>> meta = cat.AllMetadata();
  if (!meta.ok()) return meta.status();
  static const Metadata kNone;
  Allowed a;
  a.filter = filter.Describe();
  for (const Catalog::PerformanceBrief& b : **briefs) {
    if (!b.has_descriptors || b.descriptor_version != version) continue;
    ++a.searchable;
    auto m = meta->find(b.id);
    if (filter.Matches(m == meta->end() ? kNone : m->second, b.path, b.format))
      a.ids.insert(b.id);
  }
  return std::optional<Allowed>(std::move(a));
}

const std::set<std::int64_t>* OnlyOf(const std::optional<Allowed>& allowed) {
  return allowed ? &allowed->ids : nullptr;
}

std::string NothingToSearchNote(const std::string& filter) {
  return "the performances that match " + filter +
         " have no key-frames with pose descriptors";
}

Status SearchFiltered(Catalog& cat, const Space& space,
                      const std::optional<Allowed>& allowed, bool exact,
                      std::size_t exact_scan_below, std::ostream* notes,
                      PoseIndexCache* cache, const Rank& rank) {
  if (allowed && allowed->prefilter()) {
    Result<std::shared_ptr<const Searcher>> s =
        PrefilteredSearcher(cat, space, allowed->ids);
    if (!s.ok()) return s.status();
    return rank(**s);
  }
  return RetryOnFault(cat, space, exact, exact_scan_below, notes, cache, rank);
}

Status PerformanceOf::Fill(std::vector<Hit>* hits) {
  std::vector<std::int64_t> unknown;
  for (const Hit& h : *hits)
    if (h.performance == 0 && !map_.count(h.keyframe))
      unknown.push_back(h.keyframe);
  if (!unknown.empty()) {
    Result<std::vector<std::int64_t>> perfs = cat_.PerformancesOf(unknown);
    if (!perfs.ok())
      return Status::Database(
          s_.path + ": the pose index names a key-frame the catalog does " +
          "not have (" + perfs.status().message() + "); delete the file");
    for (std::size_t i = 0; i < unknown.size(); ++i)
      map_[unknown[i]] = (*perfs)[i];
  }
  for (Hit& h : *hits)
    if (h.performance == 0) h.performance = map_.at(h.keyframe);
  return Status::Ok();
}

Status NearestAccepted(
    const Searcher& s, PerformanceOf& perf_of,
    const std::vector<const std::vector<float>*>& queries, std::size_t k,
    const std::function<bool(std::int64_t)>& accept,
    const std::function<bool(const std::vector<std::vector<Hit>>&)>& enough,
    std::vector<std::vector<Hit>>* hits) {
  const std::size_t total = s.size();
  hits->resize(queries.size());
  for (;;) {
    for (std::size_t qi = 0; qi < queries.size(); ++qi) {
      Result<std::vector<Hit>> nn = s.Neighbors(*queries[qi], k);
      if (!nn.ok()) return nn.status();
      KINESPHERE_RETURN_IF_ERROR(perf_of.Fill(&*nn));
      std::vector<Hit>& kept = (*hits)[qi];
      kept.clear();
      for (const Hit& h : *nn)
        if (accept(h.performance)) kept.push_back(h);
    }
    if (enough(*hits) || k >= total) return Status::Ok();
    k = std::min(total, k * 4);
  }
}

}  // namespace kinesphere::internal
