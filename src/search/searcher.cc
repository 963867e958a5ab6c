// Searchers of query by pose, and the in-memory PoseIndexCache
// (src/search/searcher.h).
#include "search/searcher.h"

#include <xxhash.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <queue>
#include <thread>
#include <tuple>
#include <utility>

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace kinesphere {
namespace internal {

Result<Catalog::DescriptorSet> SpaceDescriptors(
    Catalog& cat, const Space& s, std::optional<std::int64_t> performance) {
  Result<Catalog::DescriptorSet> set =
      cat.Descriptors(s.selected, s.version, performance);
  if (!set.ok() || s.form != PoseForm::kSingle) return set;
  if (set->dim != kDescriptorDim && !set->keyframe_ids.empty())
    return Status::Database(cat.path() + ": version-2 pose descriptors of " +
                            std::to_string(set->dim) + " values (expected " +
                            std::to_string(kDescriptorDim) + ")");
  Catalog::DescriptorSet single;
  single.dim = kPoseDim;
  single.keyframe_ids = std::move(set->keyframe_ids);
  single.performance_ids = std::move(set->performance_ids);
  single.values.reserve(single.keyframe_ids.size() * kPoseDim);
  const float scale = std::sqrt(static_cast<float>(kContextSamples));
  for (std::size_t r = 0; r < single.keyframe_ids.size(); ++r) {
    const float* mid = set->values.data() + r * kDescriptorDim + kPoseDim;
    for (int a = 0; a < kPoseDim; ++a) single.values.push_back(mid[a] * scale);
  }
  return single;
}

namespace {

// `<db>.poses-selected-context.idx` and the like.
std::string IndexPath(const std::string& db, const Space& s) {
  return db + ".poses-" + (s.selected ? "selected-" : "all-") +
         std::string(PoseFormName(s.form)) + ".idx";
}

// The tag naming one state of one catalog's descriptors of `s`: its id and
// the random token of its last commit (a restored backup written again
// gets a new token, so it never meets an index of the original's later
// state), with the generation for good measure. 0 when the catalog has no
// identity or token (an old one on a read-only file): no index file is
// then used or saved.
Result<std::uint64_t> IndexTag(Catalog& cat, const Space& s) {
  Result<std::string> id = cat.Id();
  if (!id.ok()) return id.status();
  Result<std::string> token = cat.StateToken();
  if (!token.ok()) return token.status();
  if (id->empty() || token->empty()) return std::uint64_t{0};
  Result<std::int64_t> gen = cat.Generation();
  if (!gen.ok()) return gen.status();
  const std::string name = *id + "/" + *token + "/" + std::to_string(*gen) +
                           "/" + (s.selected ? "selected" : "all") + "/v" +
                           std::to_string(s.version) + "/" +
                           std::string(PoseFormName(s.form));
  const std::uint64_t tag = XXH3_64bits(name.data(), name.size());
  return tag == 0 ? std::uint64_t{1} : tag;
}

// The persisted index when it was saved for this state of the catalog
// (unless `use_file` is false: it was found corrupted); else, for a small
// set or `exact`, a scan of the catalog's rows; else an index built from
// the catalog and (with `save`) saved for next time. Without `save` (kept
// in memory) the rows' performances are always known.
Result<Searcher> OpenSearcher(const std::string& db_path, Catalog& cat,
                              const Space& space, bool exact,
                              std::size_t exact_scan_below, std::ostream* notes,
                              bool save, bool use_file, IndexedRows* rows) {
  Searcher s;
  s.path = IndexPath(db_path, space);
  Result<std::uint64_t> tag = IndexTag(cat, space);
  if (!tag.ok()) return tag.status();
  if (!exact && *tag != 0 && use_file) {
    Result<PoseIndex> loaded = PoseIndex::LoadStandalone(s.path, *tag);
    if (loaded.ok()) {
      rows->index = std::move(loaded).value();
      if (save) {
        // One query: only what its search reads is read (and checked).
        s.lazily_checked = true;
        return s;
      }
      // Kept in memory: checked completely once, then each row's
      // performance learnt (the rows are the catalog's, in key-frame id
      // order, as the tag guarantees).
      Status verified = rows->index.Verify();
      Result<Catalog::DescriptorSet> set = SpaceDescriptors(cat, space);
      if (!set.ok()) return set.status();
      if (verified.ok() && set->keyframe_ids.size() == rows->index.size() &&
          std::equal(set->keyframe_ids.begin(), set->keyframe_ids.end(),
                     rows->index.ids())) {
        rows->performance_of_row = std::move(set->performance_ids);
        rows->MapRows(/*kept=*/true);
        return s;
      }
      // Corrupted, or not this state after all: build it.
      if (notes && !verified.ok())
        *notes << s.path << ": " << verified.message() << "; rebuilding\n";
      rows->index = PoseIndex();
    }
  }
  Result<Catalog::DescriptorSet> set = SpaceDescriptors(cat, space);
  if (!set.ok()) return set.status();
  if (set->keyframe_ids.empty()) return s;
  PoseIndexOptions options;
  if (exact || set->keyframe_ids.size() < exact_scan_below) {
    options.kind = PoseIndexOptions::Kind::kExact;
    s.exact = true;
  }
  if (s.exact || !save) rows->performance_of_row = set->performance_ids;
  Result<PoseIndex> built = PoseIndex::Build(
      std::move(set->values), std::move(set->keyframe_ids), set->dim, options);
  if (!built.ok()) return built.status();
  rows->index = std::move(built).value();
  rows->MapRows(/*kept=*/!save);
  if (s.exact) return s;
  s.rebuilt = true;
  if (!save) {
    if (notes)
      *notes << "pose index built in memory: " << rows->index.size()
             << " key-frames\n";
    return s;
  }
  if (*tag == 0) {
    if (notes)
      *notes << "pose index built in memory: " << rows->index.size()
             << " key-frames (" << cat.path()
             << " has no state token to name a saved index by; any "
                "kinesphere-index run on it gives one)\n";
    return s;
  }
  Status saved = rows->index.Save(s.path, *tag);
  if (notes) {
    *notes << "pose index rebuilt: " << rows->index.size() << " key-frames";
    if (saved.ok())
      *notes << " -> " << s.path << '\n';
    else
      *notes << "; it could not be saved (" << saved.message()
             << "), so the next query rebuilds it too\n";
  }
  return s;
}

// A candidate neighbour: ordered by squared distance, then key-frame id
// (the order of an exact scan of rows in key-frame id order).
struct Candidate {
  float squared;
  std::int64_t keyframe;
  std::int64_t performance;
  bool operator<(const Candidate& o) const {
    return squared < o.squared ||
           (squared == o.squared && keyframe < o.keyframe);
  }
};

}  // namespace

namespace {

inline bool SurelyFartherSse(const float* a, const float* b, int dim,
                             float reject) {
  typedef float V4 __attribute__((vector_size(16)));
  V4 acc = {0, 0, 0, 0};
  for (int i = 0; i + 16 <= dim; i += 16) {
    V4 x0, x1, x2, x3, y0, y1, y2, y3;
    __builtin_memcpy(&x0, a + i, sizeof x0);
    __builtin_memcpy(&x1, a + i + 4, sizeof x1);
    __builtin_memcpy(&x2, a + i + 8, sizeof x2);
    __builtin_memcpy(&x3, a + i + 12, sizeof x3);
    __builtin_memcpy(&y0, b + i, sizeof y0);
    __builtin_memcpy(&y1, b + i + 4, sizeof y1);
    __builtin_memcpy(&y2, b + i + 8, sizeof y2);
    __builtin_memcpy(&y3, b + i + 12, sizeof y3);
    const V4 d0 = x0 - y0, d1 = x1 - y1, d2 = x2 - y2, d3 = x3 - y3;
    acc += (d0 * d0 + d1 * d1) + (d2 * d2 + d3 * d3);
    if ((acc[0] + acc[2]) + (acc[1] + acc[3]) > reject) return true;
  }
  return false;
}

// Rows given by pointers, or (rows == nullptr) consecutive from `block`.
void BatchSse(const float* q, int dim, float reject, const float* const* rows,
              const float* block, std::size_t n,
              std::vector<std::uint32_t>* maybe) {
  for (std::size_t i = 0; i < n; ++i)
    if (!SurelyFartherSse(rows ? rows[i] : block + i * dim, q, dim, reject))
      maybe->push_back(static_cast<std::uint32_t>(i));
}

#if defined(__x86_64__) && defined(__GNUC__)
#define KINESPHERE_AVX2 1
typedef float V8 __attribute__((vector_size(32)));
// a[0..8) - b[0..8).
__attribute__((target("avx2"))) inline V8 Diff8(const float* a,
                                                const float* b) {
  V8 x, y;
  __builtin_memcpy(&x, a, sizeof x);
  __builtin_memcpy(&y, b, sizeof y);
  return x - y;
}

// The sum of 8 lanes.
__attribute__((target("avx2"))) inline float LaneSum(V8 acc) {
  typedef float V4 __attribute__((vector_size(16)));
  V4 lo, hi;
  __builtin_memcpy(&lo, &acc, sizeof lo);
  __builtin_memcpy(&hi, reinterpret_cast<const char*>(&acc) + sizeof lo,
                   sizeof hi);
  const V4 h = lo + hi;
  return (h[0] + h[2]) + (h[1] + h[3]);
}
// The same with 8 lanes, for processors that have AVX2 (chosen at run
// time: the build itself targets plain x86-64).
__attribute__((target("avx2"))) inline bool SurelyFartherAvx2(const float* a,
                                                              const float* b,
                                                              int dim,
                                                              float reject) {
  V8 acc = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i + 16 <= dim; i += 16) {
    const V8 d0 = Diff8(a + i, b + i), d1 = Diff8(a + i + 8, b + i + 8);
    acc += d0 * d0 + d1 * d1;
    if (LaneSum(acc) > reject) return true;
  }
  return false;
}

__attribute__((target("avx2"))) void BatchAvx2(
    const float* q, int dim, float reject, const float* const* rows,
    const float* block, std::size_t n, std::vector<std::uint32_t>* maybe) {
  // Rows by pointer are scattered: each is fetched a few rows ahead, its
  // first two cache lines (most rows are ruled out within them).
  constexpr std::size_t kAhead = 6;
  for (std::size_t i = 0; i < n; ++i) {
    if (rows && i + kAhead < n) {
      __builtin_prefetch(rows[i + kAhead]);
      __builtin_prefetch(reinterpret_cast<const char*>(rows[i + kAhead]) + 64);
    }
    if (!SurelyFartherAvx2(rows ? rows[i] : block + i * dim, q, dim, reject))
      maybe->push_back(static_cast<std::uint32_t>(i));
  }
}

bool HasAvx2() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
}
#endif

float Reject(double limit_squared) {
  return static_cast<float>(limit_squared * (1 + 1e-4));
}

}  // namespace

namespace {

float FastSquaredSse(const float* a, const float* b, int dim) {
  typedef float V4 __attribute__((vector_size(16)));
  V4 acc = {0, 0, 0, 0};
  int i = 0;
  for (; i + 4 <= dim; i += 4) {
    V4 x, y;
    __builtin_memcpy(&x, a + i, sizeof x);
    __builtin_memcpy(&y, b + i, sizeof y);
    const V4 d = x - y;
    acc += d * d;
  }
  float sum = (acc[0] + acc[2]) + (acc[1] + acc[3]);
  for (; i < dim; ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return sum;
}

#ifdef KINESPHERE_AVX2
__attribute__((target("avx2"))) float FastSquaredAvx2(const float* a,
                                                      const float* b, int dim) {
  V8 acc0 = {}, acc1 = {};
  int i = 0;
  for (; i + 16 <= dim; i += 16) {
    const V8 d0 = Diff8(a + i, b + i), d1 = Diff8(a + i + 8, b + i + 8);
    acc0 += d0 * d0;
    acc1 += d1 * d1;
  }
  if (i + 8 <= dim) {
    const V8 d = Diff8(a + i, b + i);
    acc0 += d * d;
    i += 8;
  }
  float sum = LaneSum(acc0 + acc1);
  for (; i < dim; ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return sum;
}
#endif

}  // namespace

float FastSquaredDistance(const float* a, const float* b, int dim) {
#ifdef KINESPHERE_AVX2
  if (HasAvx2()) return FastSquaredAvx2(a, b, dim);
#endif
  return FastSquaredSse(a, b, dim);
}

double RowDistance(const float* a, const float* b, int dim) {
  double s = 0;
  for (int i = 0; i < dim; ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    s += d * d;
  }
  return std::sqrt(s);
}

void NearestBothWays(
    const std::vector<const float*>& rows, const std::vector<std::int64_t>& ids,
    const std::vector<std::pair<int, std::vector<float>>>& query, int dim,
    std::vector<float>* fast, std::vector<MatchedKeyframe>* best,
    std::vector<double>* back) {
  const std::size_t nr = rows.size(), nq = query.size();
  fast->resize(nr * nq);
  for (std::size_t r = 0; r < nr; ++r)
    for (std::size_t qi = 0; qi < nq; ++qi)
      (*fast)[r * nq + qi] =
          FastSquaredDistance(rows[r], query[qi].second.data(), dim);
  const auto within = [](float f, float least) {
    return f <= least * (1 + kFastDistanceMargin) + 1e-30;
  };
  best->assign(nq, MatchedKeyframe());
  for (std::size_t qi = 0; qi < nq; ++qi) {
    MatchedKeyframe& b = (*best)[qi];
    b.query_frame = query[qi].first;
    b.distance = HUGE_VAL;
    float least = std::numeric_limits<float>::infinity();
    for (std::size_t r = 0; r < nr; ++r)
      least = std::min(least, (*fast)[r * nq + qi]);
    for (std::size_t r = 0; r < nr; ++r) {
      if (!within((*fast)[r * nq + qi], least)) continue;
      const double dist = RowDistance(rows[r], query[qi].second.data(), dim);
      if (dist < b.distance) {
        b.distance = dist;
        b.keyframe_id = ids[r];
      }
    }
  }
  back->assign(nr, HUGE_VAL);
  for (std::size_t r = 0; r < nr; ++r) {
    const float* f = fast->data() + r * nq;
    const float least = *std::min_element(f, f + nq);
    for (std::size_t qi = 0; qi < nq; ++qi)
      if (within(f[qi], least))
        (*back)[r] = std::min(
            (*back)[r], RowDistance(rows[r], query[qi].second.data(), dim));
  }
}

bool SurelyFartherThan(const float* a, const float* b, int dim,
                       double limit_squared) {
#ifdef KINESPHERE_AVX2
  if (HasAvx2()) return SurelyFartherAvx2(a, b, dim, Reject(limit_squared));
#endif
  return SurelyFartherSse(a, b, dim, Reject(limit_squared));
}

namespace {

// Rows by pointer, or (rows == nullptr) n consecutive ones from `block`.
void NotSurelyFarther(const float* q, int dim, double limit_squared,
                      const float* const* rows, const float* block,
                      std::size_t n, std::vector<std::uint32_t>* maybe) {
  maybe->clear();
#ifdef KINESPHERE_AVX2
  if (HasAvx2())
    return BatchAvx2(q, dim, Reject(limit_squared), rows, block, n, maybe);
#endif
  BatchSse(q, dim, Reject(limit_squared), rows, block, n, maybe);
}

}  // namespace

void RowsNotSurelyFarther(const float* q, int dim, double limit_squared,
                          const float* const* rows, std::size_t n,
                          std::vector<std::uint32_t>* maybe) {
  NotSurelyFarther(q, dim, limit_squared, rows, nullptr, n, maybe);
}

void BlockRowsNotSurelyFarther(const float* q, int dim, double limit_squared,
                               const float* block, std::size_t n,
                               std::vector<std::uint32_t>* maybe) {
  NotSurelyFarther(q, dim, limit_squared, nullptr, block, n, maybe);
}

Result<std::vector<Hit>> Searcher::Neighbours(const std::vector<float>& query,
                                              std::size_t k) const {
  std::vector<Candidate> found;
  if (k == 0 || !base) return std::vector<Hit>();
  const PoseIndex& index = base->index;
  const std::size_t total = index.size();
  if (total > dead_rows) {
    // Asked for more while some rows are dead, until k live ones are in.
    std::size_t kk = std::min(total, dead_rows == 0 ? k : 2 * k);
    for (;;) {
      const int ki = static_cast<int>(kk);
      Result<std::vector<PoseIndex::RowHit>> nn =
          exact ? index.SearchExactRows(query, ki)
                : index.SearchRows(query, ki, std::max<int>(512, 4 * ki));
      if (!nn.ok() && nn.status().code() == Status::Code::kCorrupt)
        return nn.status().WithContext(path);
      if (!nn.ok()) return nn.status();
      found.clear();
      for (const PoseIndex::RowHit& h : *nn) {
        const std::int64_t perf = base->performance_of_row.empty()
                                      ? 0
                                      : base->performance_of_row[h.row];
        if (dead_rows != 0 && dead.count(perf)) continue;
        found.push_back({h.squared, index.ids()[h.row], perf});
        if (found.size() == k) break;
      }
      if (found.size() >= k || kk >= total) break;
      kk = std::min(total, 2 * kk);
    }
  }
  if (changed_rows != 0) {
    // The changed rows, exactly; a row farther than the k-th best so far
    // is ruled out early.
    std::priority_queue<Candidate> best(found.begin(), found.end());
    const int d = dim();
    std::vector<std::uint32_t> maybe;
    const auto consider = [&](const float* v, std::int64_t keyframe,
                              std::int64_t perf) {
      const Candidate c{PoseIndex::SquaredDistance(v, query.data(), d),
                        keyframe, perf};
      if (best.size() < k) {
        best.push(c);
      } else if (c < best.top()) {
        best.pop();
        best.push(c);
      }
    };
    for (const auto& [perf, rows] : changed) {
      const std::size_t n = rows->keyframe_ids.size();
      if (best.size() < k) {
        for (std::size_t i = 0; i < n; ++i)
          consider(rows->values.data() + i * d, rows->keyframe_ids[i], perf);
        continue;
      }
      // The k-th best at the start of the block bounds it (it only gets
      // better meanwhile).
      BlockRowsNotSurelyFarther(query.data(), d, best.top().squared,
                                rows->values.data(), n, &maybe);
      for (std::uint32_t i : maybe)
        consider(rows->values.data() + i * d, rows->keyframe_ids[i], perf);
    }
    found.resize(best.size());
    for (std::size_t r = best.size(); r-- > 0;) {
      found[r] = best.top();
      best.pop();
    }
  }
  std::vector<Hit> out;
  out.reserve(found.size());
  for (const Candidate& c : found)
    out.push_back({c.keyframe, c.performance, std::sqrt(c.squared)});
  return out;
}

std::set<std::int64_t> Searcher::Performances() const {
  std::set<std::int64_t> all;
  if (!base) return all;
  for (std::int64_t p : base->performance_of_row)
    if (dead_rows == 0 || !dead.count(p)) all.insert(p);
  for (const auto& [perf, rows] : changed)
    if (!rows->keyframe_ids.empty()) all.insert(perf);
  return all;
}

}  // namespace internal

// ----- The cache.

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
  std::mutex mu;  // guards slots, versions, briefs, building
  std::map<std::string, Slot> slots;
  std::vector<std::pair<std::string, std::map<int, int>>> versions;
  std::vector<std::pair<std::string, std::shared_ptr<const internal::Briefs>>>
      briefs;          // the last kStates states
  std::mutex make_mu;  // one searcher made at a time
  std::atomic<int> made{0};
  std::atomic<int> bases{0};
  std::size_t min_rebuild_rows = PoseIndexCache::kMinRebuildRows;
  std::thread builder;    // the background rebuild, one at a time
  bool building = false;  // it runs (cleared by it, under mu, at its end)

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
namespace {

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
  for (const auto& [perf, rows] : base->rows_of) {
    auto now = stamps->find(perf);
    auto then = base->stamps.find(perf);
    if (now == stamps->end() || then == base->stamps.end() ||
        now->second != then->second) {
      s->dead.insert(perf);
      s->dead_rows += rows.size();
    }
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
  for (const Row& r : rows) {
    values.insert(values.end(), r.v, r.v + d);
    ids.push_back(r.id);
    made->performance_of_row.push_back(r.perf);
  }
  PoseIndexOptions options;
  if (exact_kind) options.kind = PoseIndexOptions::Kind::kExact;
  Result<PoseIndex> built =
      PoseIndex::Build(std::move(values), std::move(ids), d, options);
  if (!built.ok()) return built.status();
  made->index = std::move(built).value();
  made->MapRows(/*kept=*/true);
  made->catalog_id = b.catalog_id;
  made->stamps = *s.stamps;
  return std::shared_ptr<const IndexedRows>(std::move(made));
}

// Puts `base` in `slot` and makes the slot's searchers from it where their
// changed rows are in memory (they are, for states after the base's).
void Install(PoseIndexCache::Impl::Slot& slot,
             std::shared_ptr<const IndexedRows> base, bool exact) {
  slot.base = base;
  slot.exact = exact;
  for (PoseIndexCache::Impl::Made& m : slot.made) {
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

}  // namespace

namespace {

// What `read` gives for the catalog's state, read once per state when
// `cache` is given and kept for the last kStates states in (cache->*kept).
template <typename T, typename Read>
Result<T> OncePerState(
    Catalog& cat, PoseIndexCache* cache,
    std::vector<std::pair<std::string, T>> PoseIndexCache::Impl::*kept,
    Read read) {
  if (cache == nullptr) return read();
  Result<std::pair<std::string, std::string>> state = StateOf(cat);
  if (!state.ok()) return state.status();
  PoseIndexCache::Impl& c = cache->impl();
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
  if (states.size() > PoseIndexCache::Impl::kStates)
    states.erase(states.begin());
  return v;
}

}  // namespace

Result<std::map<int, int>> DescriptorVersions(Catalog& cat,
                                              PoseIndexCache* cache) {
  return OncePerState<std::map<int, int>>(
      cat, cache, &PoseIndexCache::Impl::versions,
      [&] { return cat.DescriptorVersions(); });
}

Result<std::shared_ptr<const Briefs>> BriefsOf(Catalog& cat,
                                               PoseIndexCache* cache) {
  return OncePerState<std::shared_ptr<const Briefs>>(
      cat, cache, &PoseIndexCache::Impl::briefs,
      [&]() -> Result<std::shared_ptr<const Briefs>> {
        Result<Briefs> b = cat.Briefs();
        if (!b.ok()) return b.status();
        return std::make_shared<const Briefs>(std::move(b).value());
      });
}

Result<std::shared_ptr<const Searcher>> GetSearcher(
    const std::string& db_path, Catalog& cat, const Space& space, bool exact,
    std::size_t exact_scan_below, std::ostream* notes, PoseIndexCache* cache,
    bool use_file) {
  if (cache == nullptr) {
    auto rows = std::make_shared<IndexedRows>();
    Result<Searcher> s =
        OpenSearcher(db_path, cat, space, exact, exact_scan_below, notes, true,
                     use_file, rows.get());
    if (!s.ok()) return s.status();
    s->base = std::move(rows);
    return std::make_shared<const Searcher>(std::move(s).value());
  }
  Result<std::pair<std::string, std::string>> st = StateOf(cat);
  if (!st.ok()) return st.status();
  const std::string& catalog_id = st->first;
  const std::string& state = st->second;
  const std::string slot_name =
      std::string(space.selected ? "selected" : "all") + "/v" +
      std::to_string(space.version) + "/" +
      std::string(PoseFormName(space.form)) + (exact ? "/exact" : "") + "/" +
      std::to_string(exact_scan_below);
  PoseIndexCache::Impl& c = cache->impl();
  const auto cached = [&]() -> std::shared_ptr<const Searcher> {
    std::lock_guard<std::mutex> lock(c.mu);
    for (const auto& m : c.slots[slot_name].made)
      if (m.state == state) return m.searcher;
    return nullptr;
  };
  if (auto s = cached()) return s;
  std::lock_guard<std::mutex> making(c.make_mu);
  if (auto s = cached()) return s;  // made while this query waited

  std::shared_ptr<const IndexedRows> base;
  bool base_exact = false;
  std::shared_ptr<const Searcher> newest;
  {
    std::lock_guard<std::mutex> lock(c.mu);
    PoseIndexCache::Impl::Slot& slot = c.slots[slot_name];
    base = slot.base;
    base_exact = slot.exact;
    if (!slot.made.empty()) newest = slot.made.back().searcher;
  }
  Result<std::vector<Catalog::KeyframeStamp>> stamp_list = cat.KeyframeStamps();
  if (!stamp_list.ok()) return stamp_list.status();
  auto stamps = std::make_shared<StampMap>();
  for (Catalog::KeyframeStamp& k : *stamp_list)
    stamps->emplace(k.performance_id, std::move(k));

  std::shared_ptr<const Searcher> made;
  bool derived = false;
  if (base && base->catalog_id == catalog_id && base->index.size() > 0) {
    const ReadRows read = [&](const Catalog::KeyframeStamp& k)
        -> Result<std::shared_ptr<const ChangedRows>> {
      Result<Catalog::DescriptorSet> set =
          SpaceDescriptors(cat, space, k.performance_id);
      if (!set.ok()) return set.status();
      if (!set->keyframe_ids.empty() && set->dim != base->index.dim())
        return Status::Database(
            cat.path() + ": performance " + std::to_string(k.performance_id) +
            " has pose descriptors of " + std::to_string(set->dim) +
            " values, others " + std::to_string(base->index.dim()));
      auto rows = std::make_shared<ChangedRows>();
      rows->stamp = k;
      rows->keyframe_ids = std::move(set->keyframe_ids);
      rows->values = std::move(set->values);
      return std::shared_ptr<const ChangedRows>(std::move(rows));
    };
    Result<std::shared_ptr<const Searcher>> d =
        Derive(base, base_exact, IndexPath(db_path, space), stamps,
               newest ? &newest->changed : nullptr, read);
    if (!d.ok()) return d.status();
    made = std::move(d).value();
    derived = true;
  } else {
    auto rows = std::make_shared<IndexedRows>();
    Result<Searcher> s =
        OpenSearcher(db_path, cat, space, exact, exact_scan_below, notes, false,
                     use_file, rows.get());
    if (!s.ok()) return s.status();
    rows->catalog_id = catalog_id;
    rows->stamps = *stamps;
    s->stamps = stamps;
    s->base = rows;
    base = rows;
    base_exact = s->exact;
    made = std::make_shared<const Searcher>(std::move(s).value());
  }
  ++c.made;

  // A new base when the changes have grown: a scan's at once (a copy of
  // the rows), an index's in the background (it takes seconds at 100k
  // rows; requests meanwhile are answered from the old one and the
  // changes, which are exact).
  const std::size_t changes = made->dead_rows + made->changed_rows;
  const bool exact_kind = exact || made->size() < exact_scan_below;
  bool rebuild = derived && made->size() > 0 &&
                 (changes > std::max(c.min_rebuild_rows,
                                     base->index.size() / kRebuildShare) ||
                  (exact_kind != base_exact && changes > 0));
  std::lock_guard<std::mutex> lock(c.mu);
  PoseIndexCache::Impl::Slot& slot = c.slots[slot_name];
  if (!derived) {
    slot.base = base;
    slot.exact = base_exact;
  }
  slot.made.push_back({state, made});
  if (slot.made.size() > PoseIndexCache::Impl::kStates)
    slot.made.erase(slot.made.begin());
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
    PoseIndexCache::Impl* impl = &c;
    c.builder = std::thread([impl, made, slot_name] {
      Yielding();
      Result<std::shared_ptr<const IndexedRows>> b = RebuildBase(*made, false);
      std::lock_guard<std::mutex> lock(impl->mu);
      impl->building = false;
      PoseIndexCache::Impl::Slot& s = impl->slots[slot_name];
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

}  // namespace internal
}  // namespace kinesphere
