// Searchers of query by pose (src/search/searcher.h).
#include "search/searcher.h"

#include <xxhash.h>

#include <algorithm>
#include <cmath>
#include <queue>
#include <utility>

#include "search/centring.h"
#include "kinesphere/descriptor.h"
#include "search/distance.h"

namespace kinesphere::internal {

Result<Catalog::DescriptorSet> SpaceDescriptors(
    Catalog& cat, const Space& s, std::optional<std::int64_t> performance,
    Catalog::DescriptorRows which) {
  Result<Catalog::DescriptorSet> set =
      cat.Descriptors(s.selected, s.version, performance, which);
  if (set.ok() && s.centred) KINESPHERE_RETURN_IF_ERROR(CentreRows(cat, &*set));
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

std::string IndexPath(const std::string& db, const Space& s) {
  return db + ".poses-" + (s.selected ? "selected-" : "all-") + s.Name() +
         ".idx";
}

Result<std::uint64_t> StateTag(Catalog& cat, const std::string& what) {
  Result<std::string> id = cat.Id();
  if (!id.ok()) return id.status();
  Result<std::string> token = cat.StateToken();
  if (!token.ok()) return token.status();
  if (id->empty() || token->empty()) return std::uint64_t{0};
  Result<std::int64_t> gen = cat.Generation();
  if (!gen.ok()) return gen.status();
  const std::string name =
      *id + "/" + *token + "/" + std::to_string(*gen) + "/" + what;
  const std::uint64_t tag = XXH3_64bits(name.data(), name.size());
  return tag == 0 ? std::uint64_t{1} : tag;
}

namespace {

// The tag naming one state of one catalog's descriptors of `s`.
Result<std::uint64_t> IndexTag(Catalog& cat, const Space& s) {
  return StateTag(cat, std::string(s.selected ? "selected" : "all") + "/v" +
                           std::to_string(s.version) + "/" + s.Name());
}

// A candidate neighbor: ordered by squared distance, then key-frame id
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

// The partial rows of `space` (all performances'), from the catalog.
Status ReadPartial(Catalog& cat, const Space& space, PartialRows* out) {
  Result<Catalog::DescriptorSet> set = SpaceDescriptors(
      cat, space, std::nullopt, Catalog::DescriptorRows::kPartial);
  if (!set.ok()) return set.status();
  out->dim = set->dim;
  out->keyframe_ids = std::move(set->keyframe_ids);
  out->performance_ids = std::move(set->performance_ids);
  out->values = std::move(set->values);
  out->MapRows();
  return Status::Ok();
}

// Offers the rows of `rows` (r, values, key-frame id, performance) not of a
// dead performance to `consider`.
template <typename F>
void ForLivePartial(
    const PartialRows& rows, const std::unordered_set<std::int64_t>& dead,
    const std::map<std::int64_t, std::shared_ptr<const ChangedRows>>& changed,
    F consider) {
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const std::int64_t perf = rows.performance_ids[r];
    if (dead.count(perf) || changed.count(perf)) continue;
    consider(rows.row(r), rows.keyframe_ids[r], perf);
  }
}

}  // namespace

Result<Searcher> OpenSearcher(const std::string& db_path, Catalog& cat,
                              const Space& space, bool exact,
                              std::size_t exact_scan_below, std::ostream* notes,
                              bool save, bool use_file, IndexedRows* rows) {
  Searcher s;
  s.path = IndexPath(db_path, space);
  Result<std::uint64_t> tag = IndexTag(cat, space);
  if (!tag.ok()) return tag.status();
  KINESPHERE_RETURN_IF_ERROR(ReadPartial(cat, space, &rows->partial));
  const auto whole = Catalog::DescriptorRows::kWhole;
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
      Result<Catalog::DescriptorSet> set =
          SpaceDescriptors(cat, space, std::nullopt, whole);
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
  Result<Catalog::DescriptorSet> set =
      SpaceDescriptors(cat, space, std::nullopt, whole);
  if (!set.ok()) return set.status();
  if (set->keyframe_ids.empty()) {
    s.exact = true;  // partial rows alone, if any: a scan
    return s;
  }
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

Result<std::vector<Hit>> Searcher::Neighbors(const std::vector<float>& query,
                                             std::size_t k) const {
  std::vector<Candidate> found;
  if (k == 0 || !base) return std::vector<Hit>();
  const PoseIndex& index = base->index;
  const std::size_t total = index.size();
  const int d = dim();
  const bool whole_query = WholeRow(query.data(), d);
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
        float squared = h.squared;
        if (!whole_query) {
          const double m = MaskedDistance(
              index.descriptors() + h.row * static_cast<std::size_t>(d),
              query.data(), static_cast<std::size_t>(d));
          squared = static_cast<float>(m * m);
        }
        found.push_back({squared, index.ids()[h.row], perf});
        if (found.size() == k) break;
      }
      if (found.size() >= k || kk >= total) break;
      kk = std::min(total, 2 * kk);
    }
  }
  if (changed_rows != 0 || base->partial.size() != 0 || !whole_query) {
    // The changed and partial rows, exactly; a whole row farther than the
    // k-th best so far is ruled out early.
    std::priority_queue<Candidate> best(found.begin(), found.end());
    const auto consider = [&](const float* v, std::int64_t keyframe,
                              std::int64_t perf) {
      const bool plain = whole_query && WholeRow(v, d);
      if (plain && best.size() >= k &&
          SurelyFartherThan(v, query.data(), d, best.top().squared))
        return;
      float squared;
      if (plain) {
        squared = PoseIndex::SquaredDistance(v, query.data(), d);
      } else {
        const double m =
            MaskedDistance(v, query.data(), static_cast<std::size_t>(d));
        if (!std::isfinite(m)) return;  // no bone in common
        squared = static_cast<float>(m * m);
      }
      const Candidate c{squared, keyframe, perf};
      if (best.size() < k) {
        best.push(c);
      } else if (c < best.top()) {
        best.pop();
        best.push(c);
      }
    };
    for (const auto& [perf, rows] : changed)
      for (std::size_t i = 0; i < rows->keyframe_ids.size(); ++i)
        consider(rows->values.data() + i * d, rows->keyframe_ids[i], perf);
    ForLivePartial(base->partial, dead, changed, consider);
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
  for (const auto& [p, rows] : base->partial.rows_of)
    if (!dead.count(p)) all.insert(p);
  for (const auto& [perf, rows] : changed)
    if (!rows->keyframe_ids.empty()) all.insert(perf);
  return all;
}

Result<std::shared_ptr<const Searcher>> PrefilteredSearcher(
    Catalog& cat, const Space& space,
    const std::set<std::int64_t>& performances) {
  auto rows = std::make_shared<IndexedRows>();
  std::vector<float> values;
  std::vector<std::int64_t> ids;
  int dim = 0;
  for (std::int64_t perf : performances) {
    Result<Catalog::DescriptorSet> own = SpaceDescriptors(cat, space, perf);
    if (!own.ok()) return own.status();
    if (own->keyframe_ids.empty()) continue;
    dim = own->dim;
    PartialRows& part = rows->partial;
    part.dim = dim;
    for (std::size_t r = 0; r < own->keyframe_ids.size(); ++r) {
      const float* v = own->values.data() + r * dim;
      const bool whole = WholeRow(v, dim);
      (whole ? values : part.values)
          .insert((whole ? values : part.values).end(), v, v + dim);
      (whole ? ids : part.keyframe_ids).push_back(own->keyframe_ids[r]);
      (whole ? rows->performance_of_row : part.performance_ids)
          .push_back(own->performance_ids[r]);
    }
  }
  rows->partial.MapRows();
  if (!ids.empty()) {
    PoseIndexOptions options;
    options.kind = PoseIndexOptions::Kind::kExact;
    Result<PoseIndex> built =
        PoseIndex::Build(std::move(values), std::move(ids), dim, options);
    if (!built.ok()) return built.status();
    rows->index = std::move(built).value();
  }
  rows->MapRows(/*kept=*/false);
  Searcher s;
  s.exact = true;
  s.base = std::move(rows);
  return std::make_shared<const Searcher>(std::move(s));
}

Status RowsOf(Catalog& cat, const Space& space, const Searcher& s,
              std::int64_t perf, std::vector<const float*>* rows,
              std::vector<std::int64_t>* ids,
              std::optional<Catalog::DescriptorSet>* own) {
  rows->clear();
  ids->clear();
  own->reset();
  const auto add = [&](const float* v, std::int64_t id) {
    rows->push_back(v);
    ids->push_back(id);
  };
  if (s.ForEachRow(perf, add)) return Status::Ok();
  if (s.base && !s.exact && s.changed.empty() && s.dead.empty()) {
    Result<std::pair<std::int64_t, std::int64_t>> range =
        cat.KeyframeIdRange(perf);
    if (!range.ok()) return range.status();
    const PoseIndex& index = s.base->index;
    Result<std::pair<std::size_t, std::size_t>> found =
        range->first == 0 ? Status::Unsupported("no key-frames")
                          : index.RowsWithIds(range->first, range->second);
    if (found.ok()) {
      const std::size_t dim = static_cast<std::size_t>(index.dim());
      std::vector<std::pair<std::int64_t, const float*>> all;
      for (std::size_t r = found->first; r < found->second; ++r)
        all.emplace_back(index.ids()[r], index.descriptors() + r * dim);
      const PartialRows& part = s.base->partial;
      if (auto p = part.rows_of.find(perf); p != part.rows_of.end())
        for (std::uint32_t r : p->second)
          all.emplace_back(part.keyframe_ids[r], part.row(r));
      std::sort(all.begin(), all.end());
      for (const auto& [id, v] : all) add(v, id);
      return Status::Ok();
    }
    if (found.status().code() != Status::Code::kUnsupported)
      return found.status().WithContext(s.path);
  }
  Result<Catalog::DescriptorSet> read = SpaceDescriptors(cat, space, perf);
  if (!read.ok()) return read.status();
  *own = std::move(read).value();
  for (std::size_t r = 0; r < (*own)->keyframe_ids.size(); ++r)
    add((*own)->values.data() + r * (*own)->dim, (*own)->keyframe_ids[r]);
  return Status::Ok();
}

}  // namespace kinesphere::internal
