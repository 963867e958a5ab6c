// The rows phrase search seeds and verifies on (src/search/phrase_rows.h).
#include "search/phrase_rows.h"

#include <algorithm>
#include <cmath>

#include "kinesphere/descriptor.h"
#include "kinesphere/pose_track.h"
#include "search/searcher.h"

namespace kinesphere::internal {
namespace {

// Of the file format: a change of the rows' meaning gets a new name.
constexpr const char* kRowsName = "phrase-rows/v1";

// The tag of the catalog's state (as the pose index's, searcher.h).
Result<std::uint64_t> RowsTag(Catalog& cat) { return StateTag(cat, kRowsName); }

// Every take's rows from the catalog, in id order, and (when `means`) the
// take means.
Status ReadRows(Catalog& cat, std::vector<float>* values,
                std::vector<std::int64_t>* ids, PhraseRows* out,
                bool keep_means) {
  Result<std::vector<std::pair<std::int64_t, PoseTrack>>> tracks = cat.Tracks();
  if (!tracks.ok()) return tracks.status();
  std::vector<float> row(kDescriptorDim);
  for (const auto& [perf, track] : *tracks) {
    bool any = false;
    for (std::size_t r = 0; r < track.size(); ++r) {
      const std::int64_t frame = track.RowFrame(r);
      if (frame > kPhraseFrameMask) {
        ++out->rows_left_out;
        continue;
      }
      TrackRow(track, r, row.data());
      values->insert(values->end(), row.begin(), row.end());
      ids->push_back((perf << kPhraseFrameBits) | frame);
      any = true;
    }
    if (!any) continue;
    ++out->takes;
    if (keep_means) out->means[perf] = track.mean;
  }
  return Status::Ok();
}

void SayBuilt(const PhraseRows& r, Catalog& cat, bool save, std::uint64_t tag,
              const Status& saved, std::ostream* notes) {
  if (!notes) return;
  if (r.rows_left_out > 0)
    *notes << "phrase rows: " << r.rows_left_out
           << " rows past frame 2^24 of very long takes are not searched\n";
  if (r.exact) return;
  *notes << "phrase index built: " << r.index.size() << " rows of " << r.takes
         << " takes";
  if (!save)
    *notes << " (in memory)\n";
  else if (tag == 0)
    *notes << " (" << cat.path()
           << " has no state token to name a saved index by)\n";
  else if (saved.ok())
    *notes << " -> " << r.path << '\n';
  else
    *notes << "; it could not be saved (" << saved.message()
           << "), so the next query builds it too\n";
}

}  // namespace

std::string PhraseIndexPath(const std::string& db_path) {
  return db_path + ".phrase-rows.idx";
}

Result<std::shared_ptr<const PhraseRows>> OpenPhraseRows(
    const std::string& db_path, Catalog& cat, bool exact,
    std::size_t exact_scan_below, std::ostream* notes, bool save,
    bool use_file) {
  auto out = std::make_shared<PhraseRows>();
  out->path = PhraseIndexPath(db_path);
  Result<std::uint64_t> tag = RowsTag(cat);
  if (!tag.ok()) return tag.status();
  if (!exact && *tag != 0 && use_file) {
    Result<PoseIndex> loaded = PoseIndex::LoadStandalone(out->path, *tag);
    if (loaded.ok() && (save || loaded->Verify().ok())) {
      out->index = std::move(loaded).value();
      out->lazily_checked = save;
      Result<int> takes = cat.TakesWithRows();
      if (!takes.ok()) return takes.status();
      out->takes = static_cast<std::size_t>(*takes);
      if (!save) {
        Result<std::map<std::int64_t, std::vector<float>>> means =
            cat.TakeMeans();
        if (!means.ok()) return means.status();
        out->means = std::move(means).value();
      }
      return std::shared_ptr<const PhraseRows>(std::move(out));
    }
  }
  std::vector<float> values;
  std::vector<std::int64_t> ids;
  KINESPHERE_RETURN_IF_ERROR(ReadRows(cat, &values, &ids, out.get(), !save));
  PoseIndexOptions options;
  if (exact || ids.size() < exact_scan_below) {
    options.kind = PoseIndexOptions::Kind::kExact;
    out->exact = true;
  }
  Result<PoseIndex> built = PoseIndex::Build(std::move(values), std::move(ids),
                                             kDescriptorDim, options);
  if (!built.ok()) return built.status();
  out->index = std::move(built).value();
  out->rebuilt = !out->exact;
  Status saved = Status::Ok();
  if (save && !out->exact && *tag != 0)
    saved = out->index.Save(out->path, *tag);
  SayBuilt(*out, cat, save, *tag, saved, notes);
  return std::shared_ptr<const PhraseRows>(std::move(out));
}

Result<std::pair<std::size_t, std::size_t>> IndexedPhraseSource::Range(
    std::int64_t perf) const {
  if (auto it = ranges_.find(perf); it != ranges_.end()) return it->second;
  Result<std::pair<std::size_t, std::size_t>> r = rows_.index.RowsWithIds(
      perf << kPhraseFrameBits, (perf << kPhraseFrameBits) | kPhraseFrameMask);
  if (!r.ok()) return r.status().WithContext(rows_.path);
  ranges_.emplace(perf, *r);
  return *r;
}

Status IndexedPhraseSource::NearestTakes(const float* x, std::size_t k,
                                         const PhraseScope& scope,
                                         std::vector<NearRow>* out) const {
  out->clear();
  const std::size_t total = rows_.index.size();
  if (total == 0) return Status::Ok();
  query_.assign(x, x + dim());
  std::size_t ask = std::min(total, std::max(kPhraseFirstRows, 32 * k));
  for (;;) {
    Result<std::vector<PoseIndex::RowHit>> hits =
        rows_.index.SearchRows(query_, static_cast<int>(ask), kPhraseChecks);
    if (!hits.ok()) return hits.status().WithContext(rows_.path);
    // Per take met: its rows given, the first being its nearest.
    std::vector<std::pair<std::size_t, std::vector<NearRow>>> met;
    std::size_t primaries = 0;
    for (const PoseIndex::RowHit& h : *hits) {
      const std::int64_t perf = rows_.index.ids()[h.row] >> kPhraseFrameBits;
      const std::size_t take = static_cast<std::size_t>(perf);
      auto m = std::find_if(met.begin(), met.end(),
                            [&](const auto& x) { return x.first == take; });
      if (m == met.end() && primaries >= k) continue;
      if (m != met.end() && m->second.size() > scope.secondaries) continue;
      if (scope.accept && !scope.accept(take)) continue;
      Result<std::pair<std::size_t, std::size_t>> range = Range(perf);
      if (!range.ok()) return range.status();
      const std::size_t row = h.row - range->first;
      if (scope.Excluded(take, row)) continue;
      if (m == met.end()) {
        met.push_back({take, {{take, row, h.squared, true}}});
        ++primaries;
        continue;
      }
      const std::vector<NearRow>& given = m->second;
      const bool apart =
          std::all_of(given.begin(), given.end(), [&](const NearRow& g) {
            return (row > g.row ? row - g.row : g.row - row) >=
                   scope.separation;
          });
      if (apart && SecondaryClose(h.squared, given.front().squared))
        m->second.push_back({take, row, h.squared, false});
    }
    // Fewer than k takes among the rows asked for: ask for more (an
    // approximate search may return fewer than asked, so stop at all).
    if (primaries >= k || ask >= total) {
      for (const auto& [take, given] : met)
        out->insert(out->end(), given.begin(), given.end());
      return Status::Ok();
    }
    ask = std::min(total, ask * 4);
  }
}

Status IndexedPhraseSource::Rows(std::size_t take, const float** rows,
                                 std::size_t* n) const {
  Result<std::pair<std::size_t, std::size_t>> r =
      Range(static_cast<std::int64_t>(take));
  if (!r.ok()) return r.status();
  *rows = rows_.index.descriptors() +
          r->first * static_cast<std::size_t>(rows_.index.dim());
  *n = r->second - r->first;
  return Status::Ok();
}

Result<int> IndexedPhraseSource::RowFrame(std::size_t take,
                                          std::size_t row) const {
  Result<std::pair<std::size_t, std::size_t>> r =
      Range(static_cast<std::int64_t>(take));
  if (!r.ok()) return r.status();
  if (row >= r->second - r->first)
    return Status::InvalidArgument("row " + std::to_string(row) +
                                   " is past the take's rows");
  return static_cast<int>(rows_.index.ids()[r->first + row] & kPhraseFrameMask);
}

Status IndexedPhraseSource::Mean(std::size_t take, const float** mean) const {
  const std::int64_t perf = static_cast<std::int64_t>(take);
  const std::vector<float>* m = nullptr;
  if (auto it = rows_.means.find(perf); it != rows_.means.end()) {
    m = &it->second;
  } else if (auto own = means_.find(perf); own != means_.end()) {
    m = &own->second;
  } else {
    Result<std::vector<float>> got = cat_.TakeMean(perf);
    if (!got.ok()) return got.status();
    m = &means_.emplace(perf, std::move(got).value()).first->second;
  }
  if (m->size() != static_cast<std::size_t>(dim()))
    return Status::NotFound(
        cat_.path() + ": performance " + std::to_string(perf) +
        " has no take mean stored (re-run kinesphere-index)");
  *mean = m->data();
  return Status::Ok();
}

}  // namespace kinesphere::internal
