// The searchers of pose queries per catalog state, and the in-memory
// PoseIndexCache (src/search/index_cache.h).
#include "search/index_cache.h"

#include <algorithm>
#include <atomic>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <utility>

#include "search/phrase_rows.h"
#include "util/thread_annotations.h"

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace kinesphere {

struct PoseIndexCache::Impl {
  using Searcher = internal::Searcher;
  using IndexedRows = internal::IndexedRows;
  // The searchers of the last few catalog states of one searched set, the
  // newest last (queries that started in an older snapshot while an
  // indexer commits still find theirs), and the base the next state is
  // made from.
  static constexpr std::size_t kStates = 3;
  struct Made {
    std::string state;  // what the searcher was made for
    std::shared_ptr<const Searcher> searcher;
  };
  struct Slot {
    std::vector<Made> made;
    std::shared_ptr<const IndexedRows> base;
    bool exact = false;  // the base is a scan
  };
  std::mutex make_mu;  // one searcher made at a time
  std::mutex mu ACQUIRED_AFTER(make_mu);
  std::map<std::string, Slot> slots GUARDED_BY(mu);
  // The last kStates states' descriptor versions and briefs.
  std::vector<std::pair<std::string, std::map<int, int>>> versions
      GUARDED_BY(mu);
  std::vector<std::pair<std::string, std::shared_ptr<const internal::Briefs>>>
      briefs GUARDED_BY(mu);
  // The phrase rows of the last kStates states (phrase_rows.h), by
  // state and kind.
  std::vector<
      std::pair<std::string, std::shared_ptr<const internal::PhraseRows>>>
      phrase GUARDED_BY(mu);
  std::atomic<int> made{0};
  std::atomic<int> bases{0};
  std::size_t min_rebuild_rows = PoseIndexCache::kMinRebuildRows;
  // The background rebuild, one at a time (started with make_mu held).
  std::thread builder GUARDED_BY(make_mu);
  // It runs (cleared by it, under mu, at its end).
  bool building GUARDED_BY(mu) = false;

  ~Impl() {
    if (builder.joinable()) builder.join();
  }
};

PoseIndexCache::PoseIndexCache(std::size_t min_rebuild_rows)
    : impl_(std::make_unique<Impl>()) {
  impl_->min_rebuild_rows = min_rebuild_rows;
}
PoseIndexCache::~PoseIndexCache() = default;
int PoseIndexCache::made() const { return impl_->made.load(); }
int PoseIndexCache::bases_built() const { return impl_->bases.load(); }
void PoseIndexCache::WaitForRebuild() {
  // The builder is started under make_mu only.
  std::lock_guard<std::mutex> making(impl_->make_mu);
  if (impl_->builder.joinable()) impl_->builder.join();
}

namespace internal {

// What of the cache this file's functions reach (the only friend of
// PoseIndexCache: its Impl is nobody else's business).
class PoseIndexCacheAccess {
 public:
  using Impl = PoseIndexCache::Impl;
  static Impl& Of(PoseIndexCache& cache) { return *cache.impl_; }
};

namespace {

using CacheImpl = PoseIndexCacheAccess::Impl;

// A new base is made from the changes once they are this large (rows left
// out plus rows scanned beside the index): at least the cache's
// min_rebuild_rows, and 1/kRebuildShare of the base (bench/README.md).
constexpr std::size_t kRebuildShare = 8;

// Reads the current rows of one performance; nullptr when it cannot (the
// rebuild in the background has no catalog).
using ReadRows = std::function<Result<std::shared_ptr<const ChangedRows>>(
    const Catalog::KeyframeStamp&)>;

// The searcher of the state with `stamps` made from `base`: rows of
// performances whose stamps differ from the base's are dead, and their
// current rows come from `known` (when it has them for the same stamp) or
// `read`.
Result<std::shared_ptr<const Searcher>> Derive(
    const std::shared_ptr<const IndexedRows>& base, bool exact,
    const std::string& path, std::shared_ptr<const StampMap> stamps,
    const std::map<std::int64_t, std::shared_ptr<const ChangedRows>>* known,
    const ReadRows& read) {
  auto s = std::make_shared<Searcher>();
  s->base = base;
  s->exact = exact;
  s->path = path;
  s->stamps = stamps;
  const auto gone = [&](std::int64_t perf) {
    auto now = stamps->find(perf);
    auto then = base->stamps.find(perf);
    return now == stamps->end() || then == base->stamps.end() ||
           now->second != then->second;
  };
  for (const auto& [perf, rows] : base->rows_of) {
    if (!gone(perf)) continue;
    s->dead.insert(perf);
    s->dead_rows += rows.size();
  }
  for (const auto& [perf, rows] : base->partial.rows_of) {
    if (!gone(perf)) continue;
    s->dead.insert(perf);
    s->dead_partial += rows.size();
  }
  for (const auto& [perf, stamp] : *stamps) {
    auto then = base->stamps.find(perf);
    if (then != base->stamps.end() && then->second == stamp) continue;
    std::shared_ptr<const ChangedRows> rows;
    if (known) {
      auto k = known->find(perf);
      if (k != known->end() && k->second->stamp == stamp) rows = k->second;
    }
    if (!rows) {
      if (!read) return Status::NotFound("rows not in memory");
      Result<std::shared_ptr<const ChangedRows>> got = read(stamp);
      if (!got.ok()) return got.status();
      rows = std::move(got).value();
    }
    s->changed_rows += rows->keyframe_ids.size();
    s->changed.emplace(perf, std::move(rows));
  }
  return std::shared_ptr<const Searcher>(std::move(s));
}

// A new base from the rows of `s` (all in memory), in key-frame id order
// as one built from the catalog.
Result<std::shared_ptr<const IndexedRows>> RebuildBase(const Searcher& s,
                                                       bool exact_kind) {
  struct Row {
    std::int64_t id, perf;
    const float* v;
  };
  std::vector<Row> rows;
  rows.reserve(s.size());
  const IndexedRows& b = *s.base;
  const int d = s.dim();
  for (std::size_t r = 0; r < b.index.size(); ++r) {
    const std::int64_t perf = b.performance_of_row[r];
    if (s.dead_rows != 0 && s.dead.count(perf)) continue;
    rows.push_back({b.index.ids()[r], perf, b.index.descriptors() + r * d});
  }
  for (std::size_t r = 0; r < b.partial.size(); ++r) {
    const std::int64_t perf = b.partial.performance_ids[r];
    if (s.dead.count(perf)) continue;
    rows.push_back({b.partial.keyframe_ids[r], perf, b.partial.row(r)});
  }
  for (const auto& [perf, c] : s.changed)
    for (std::size_t i = 0; i < c->keyframe_ids.size(); ++i)
      rows.push_back({c->keyframe_ids[i], perf, c->values.data() + i * d});
  std::sort(rows.begin(), rows.end(),
            [](const Row& x, const Row& y) { return x.id < y.id; });
  std::vector<float> values;
  values.reserve(rows.size() * d);
  std::vector<std::int64_t> ids;
  ids.reserve(rows.size());
  auto made = std::make_shared<IndexedRows>();
  made->performance_of_row.reserve(rows.size());
  PartialRows& part = made->partial;
  part.dim = d;
  for (const Row& r : rows) {
    if (!WholeRow(r.v, d)) {
      part.values.insert(part.values.end(), r.v, r.v + d);
      part.keyframe_ids.push_back(r.id);
      part.performance_ids.push_back(r.perf);
      continue;
    }
    values.insert(values.end(), r.v, r.v + d);
    ids.push_back(r.id);
    made->performance_of_row.push_back(r.perf);
  }
  part.MapRows();
  PoseIndexOptions options;
  if (exact_kind) options.kind = PoseIndexOptions::Kind::kExact;
  if (!ids.empty()) {
    Result<PoseIndex> built =
        PoseIndex::Build(std::move(values), std::move(ids), d, options);
    if (!built.ok()) return built.status();
    made->index = std::move(built).value();
  }
  made->MapRows(/*kept=*/true);
  made->catalog_id = b.catalog_id;
  made->stamps = *s.stamps;
  return std::shared_ptr<const IndexedRows>(std::move(made));
}

// Puts `base` in `slot` and makes the slot's searchers from it where their
// changed rows are in memory (they are, for states after the base's).
void Install(CacheImpl::Slot& slot, std::shared_ptr<const IndexedRows> base,
             bool exact) {
  slot.base = base;
  slot.exact = exact;
  for (CacheImpl::Made& m : slot.made) {
    const Searcher& old = *m.searcher;
    Result<std::shared_ptr<const Searcher>> again =
        Derive(base, exact, old.path, old.stamps, &old.changed, nullptr);
    if (again.ok()) m.searcher = std::move(again).value();
  }
}

// The catalog's identity and state, as a cache key.
Result<std::pair<std::string, std::string>> StateOf(Catalog& cat) {
  Result<std::string> id = cat.Id();
  if (!id.ok()) return id.status();
  Result<std::string> token = cat.StateToken();
  if (!token.ok()) return token.status();
  Result<std::int64_t> gen = cat.Generation();
  if (!gen.ok()) return gen.status();
  return std::make_pair(*id, *id + "/" + *token + "/" + std::to_string(*gen));
}

#ifdef __linux__
// The background rebuild gives way to the requests (Linux: per thread).
void Yielding() {
  (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
}
#else
void Yielding() {}
#endif

// What `read` gives for the catalog's state, read once per state when
// `cache` is given and kept for the last kStates states in (cache->*kept).
template <typename T, typename Read>
Result<T> OncePerState(Catalog& cat, PoseIndexCache* cache,
                       std::vector<std::pair<std::string, T>> CacheImpl::*kept,
                       Read read) {
  if (cache == nullptr) return read();
  Result<std::pair<std::string, std::string>> state = StateOf(cat);
  if (!state.ok()) return state.status();
  CacheImpl& c = PoseIndexCacheAccess::Of(*cache);
  std::vector<std::pair<std::string, T>>& states = c.*kept;
  {
    std::lock_guard<std::mutex> lock(c.mu);
    for (const auto& [s, v] : states)
      if (s == state->second) return v;
  }
  Result<T> v = read();
  if (!v.ok()) return v.status();
  std::lock_guard<std::mutex> lock(c.mu);
  states.emplace_back(state->second, *v);
  if (states.size() > CacheImpl::kStates) states.erase(states.begin());
  return v;
}

}  // namespace

Result<std::map<int, int>> DescriptorVersions(Catalog& cat,
                                              PoseIndexCache* cache) {
  return OncePerState<std::map<int, int>>(
      cat, cache, &CacheImpl::versions,
      [&] { return cat.DescriptorVersions(); });
}

Result<std::shared_ptr<const Briefs>> BriefsOf(Catalog& cat,
                                               PoseIndexCache* cache) {
  return OncePerState<std::shared_ptr<const Briefs>>(
      cat, cache, &CacheImpl::briefs,
      [&]() -> Result<std::shared_ptr<const Briefs>> {
        Result<Briefs> b = cat.Briefs();
        if (!b.ok()) return b.status();
        return std::make_shared<const Briefs>(std::move(b).value());
      });
}

Result<std::shared_ptr<const PhraseRows>> PhraseRowsOf(
    const std::string& db_path, Catalog& cat, bool exact,
    std::size_t exact_scan_below, std::ostream* notes, PoseIndexCache* cache,
    bool use_file) {
  if (cache == nullptr)
    return OpenPhraseRows(db_path, cat, exact, exact_scan_below, notes,
                          /*save=*/true, use_file);
  Result<std::pair<std::string, std::string>> state = StateOf(cat);
  if (!state.ok()) return state.status();
  const std::string key = state->second + "/" + (exact ? "exact" : "index") +
                          "/" + std::to_string(exact_scan_below);
  CacheImpl& c = PoseIndexCacheAccess::Of(*cache);
  const auto cached = [&]() -> std::shared_ptr<const PhraseRows> {
    std::lock_guard<std::mutex> lock(c.mu);
    for (const auto& [s, rows] : c.phrase)
      if (s == key) return rows;
    return nullptr;
  };
  if (auto rows = cached()) return rows;
  // One made at a time: the queries that need it meanwhile wait for it.
  std::lock_guard<std::mutex> making(c.make_mu);
  if (auto rows = cached()) return rows;
  Result<std::shared_ptr<const PhraseRows>> rows =
      OpenPhraseRows(db_path, cat, exact, exact_scan_below, notes,
                     /*save=*/false, use_file);
  if (!rows.ok()) return rows.status();
  ++c.made;
  std::lock_guard<std::mutex> lock(c.mu);
  c.phrase.emplace_back(key, *rows);
  if (c.phrase.size() > CacheImpl::kStates) c.phrase.erase(c.phrase.begin());
  return rows;
}

namespace {

// A one-shot query's searcher: the index file's, or built (and saved).
Result<std::shared_ptr<const Searcher>> OneShotSearcher(
    const std::string& db_path, Catalog& cat, const Space& space, bool exact,
    std::size_t exact_scan_below, std::ostream* notes, bool use_file) {
  auto rows = std::make_shared<IndexedRows>();
  Result<Searcher> s =
      OpenSearcher(db_path, cat, space, exact, exact_scan_below, notes, true,
                   use_file, rows.get());
  if (!s.ok()) return s.status();
  s->base = std::move(rows);
  return std::make_shared<const Searcher>(std::move(s).value());
}

// The cache's name of the searched set.
std::string SlotName(const Space& space, bool exact,
                     std::size_t exact_scan_below) {
  return std::string(space.selected ? "selected" : "all") + "/v" +
         std::to_string(space.version) + "/" + space.Name() +
         (exact ? "/exact" : "") + "/" + std::to_string(exact_scan_below);
}

// The searcher made for `state` in the slot, if any.
std::shared_ptr<const Searcher> Cached(CacheImpl& c,
                                       const std::string& slot_name,
                                       const std::string& state)
    LOCKS_EXCLUDED(c.mu) {
  std::lock_guard<std::mutex> lock(c.mu);
  for (const auto& m : c.slots[slot_name].made)
    if (m.state == state) return m.searcher;
  return nullptr;
}

// The per-performance stamps of the catalog's snapshot.
Result<std::shared_ptr<const StampMap>> StampsOf(Catalog& cat) {
  Result<std::vector<Catalog::KeyframeStamp>> stamp_list = cat.KeyframeStamps();
  if (!stamp_list.ok()) return stamp_list.status();
  auto stamps = std::make_shared<StampMap>();
  for (Catalog::KeyframeStamp& k : *stamp_list)
    stamps->emplace(k.performance_id, std::move(k));
  return std::shared_ptr<const StampMap>(std::move(stamps));
}

// Reads one performance's current rows of `space` from the catalog, of
// `dim` values each like the base's.
ReadRows CatalogRows(Catalog& cat, const Space& space, int dim) {
  return [&cat, space, dim](const Catalog::KeyframeStamp& k)
             -> Result<std::shared_ptr<const ChangedRows>> {
    Result<Catalog::DescriptorSet> set =
        SpaceDescriptors(cat, space, k.performance_id);
    if (!set.ok()) return set.status();
    if (!set->keyframe_ids.empty() && set->dim != dim)
      return Status::Database(
          cat.path() + ": performance " + std::to_string(k.performance_id) +
          " has pose descriptors of " + std::to_string(set->dim) +
          " values, others " + std::to_string(dim));
    auto rows = std::make_shared<ChangedRows>();
    rows->stamp = k;
    rows->keyframe_ids = std::move(set->keyframe_ids);
    rows->values = std::move(set->values);
    return std::shared_ptr<const ChangedRows>(std::move(rows));
  };
}

// A searcher just made for one state of a slot, and the base it was made
// from (or over).
struct Made {
  std::shared_ptr<const Searcher> searcher;
  bool derived = false;  // from the slot's base and the changes since
  std::shared_ptr<const IndexedRows> base;
  bool base_exact = false;
};

// Keeps `m` as the slot's searcher of `state` (for the last kStates
// states) and, when the changes have grown, makes a new base: a scan's at
// once (a copy of the rows), an index's in the background (it takes
// seconds at 100k rows; requests meanwhile are answered from the old one
// and the changes, which are exact). `exact_kind`: whether the new base is
// a scan. Returns the searcher to answer with.
std::shared_ptr<const Searcher> Keep(CacheImpl& c, const std::string& slot_name,
                                     const std::string& state, const Made& m,
                                     bool exact_kind)
    EXCLUSIVE_LOCKS_REQUIRED(c.make_mu) LOCKS_EXCLUDED(c.mu) {
  const std::shared_ptr<const Searcher>& made = m.searcher;
  const std::size_t changes = made->dead_rows + made->changed_rows;
  bool rebuild = m.derived && made->size() > 0 &&
                 (changes > std::max(c.min_rebuild_rows,
                                     m.base->index.size() / kRebuildShare) ||
                  (exact_kind != m.base_exact && changes > 0));
  std::lock_guard<std::mutex> lock(c.mu);
  CacheImpl::Slot& slot = c.slots[slot_name];
  if (!m.derived) {
    slot.base = m.base;
    slot.exact = m.base_exact;
  }
  slot.made.push_back({state, made});
  if (slot.made.size() > CacheImpl::kStates) slot.made.erase(slot.made.begin());
  if (rebuild && exact_kind) {
    Result<std::shared_ptr<const IndexedRows>> b = RebuildBase(*made, true);
    if (b.ok()) {
      ++c.bases;
      Install(slot, std::move(b).value(), true);
      return slot.made.back().searcher;
    }
  } else if (rebuild && !c.building) {
    c.building = true;
    // The last one is done (it cleared the flag and needs mu no more).
    if (c.builder.joinable()) c.builder.join();
    CacheImpl* impl = &c;
    c.builder = std::thread([impl, made, slot_name] {
      Yielding();
      Result<std::shared_ptr<const IndexedRows>> b = RebuildBase(*made, false);
      std::lock_guard<std::mutex> lock(impl->mu);
      impl->building = false;
      CacheImpl::Slot& s = impl->slots[slot_name];
      // Only over the base it was made from (a new catalog at the path may
      // have replaced it meanwhile).
      if (b.ok() && s.base == made->base) {
        ++impl->bases;
        Install(s, std::move(b).value(), false);
      }
    });
  }
  return made;
}

}  // namespace

Result<std::shared_ptr<const Searcher>> GetSearcher(
    const std::string& db_path, Catalog& cat, const Space& space, bool exact,
    std::size_t exact_scan_below, std::ostream* notes, PoseIndexCache* cache,
    bool use_file) {
  if (cache == nullptr)
    return OneShotSearcher(db_path, cat, space, exact, exact_scan_below, notes,
                           use_file);
  Result<std::pair<std::string, std::string>> st = StateOf(cat);
  if (!st.ok()) return st.status();
  const std::string& catalog_id = st->first;
  const std::string& state = st->second;
  const std::string slot_name = SlotName(space, exact, exact_scan_below);
  CacheImpl& c = PoseIndexCacheAccess::Of(*cache);
  if (auto s = Cached(c, slot_name, state)) return s;
  std::lock_guard<std::mutex> making(c.make_mu);
  if (auto s = Cached(c, slot_name, state)) return s;  // made while it waited

  Made m;
  std::shared_ptr<const Searcher> newest;
  {
    std::lock_guard<std::mutex> lock(c.mu);
    CacheImpl::Slot& slot = c.slots[slot_name];
    m.base = slot.base;
    m.base_exact = slot.exact;
    if (!slot.made.empty()) newest = slot.made.back().searcher;
  }
  Result<std::shared_ptr<const StampMap>> stamps = StampsOf(cat);
  if (!stamps.ok()) return stamps.status();
  if (m.base && m.base->catalog_id == catalog_id && m.base->size() > 0) {
    Result<std::shared_ptr<const Searcher>> d =
        Derive(m.base, m.base_exact, IndexPath(db_path, space), *stamps,
               newest ? &newest->changed : nullptr,
               CatalogRows(cat, space, m.base->dim()));
    if (!d.ok()) return d.status();
    m.searcher = std::move(d).value();
    m.derived = true;
  } else {
    auto rows = std::make_shared<IndexedRows>();
    Result<Searcher> s =
        OpenSearcher(db_path, cat, space, exact, exact_scan_below, notes, false,
                     use_file, rows.get());
    if (!s.ok()) return s.status();
    rows->catalog_id = catalog_id;
    rows->stamps = **stamps;
    s->stamps = *stamps;
    s->base = rows;
    m.base = rows;
    m.base_exact = s->exact;
    m.searcher = std::make_shared<const Searcher>(std::move(s).value());
  }
  ++c.made;
  return Keep(c, slot_name, state, m,
              exact || m.searcher->size() < exact_scan_below);
}

}  // namespace internal
}  // namespace kinesphere
