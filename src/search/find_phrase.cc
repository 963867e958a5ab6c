// FindPhrase: where else a stretch of movement is danced
// (include/kinesphere/phrase_search.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <utility>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/phrase_search.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/pose_track.h"
#include "search/index_cache.h"
#include "search/phrase_match.h"
#include "search/phrase_rows.h"
#include "search/query_flow.h"
#include "search/query_pose.h"

namespace kinesphere {
namespace {

using internal::QueryTrack;

// Fewer rows than this in a window (frames without a pose) are refused.
constexpr int kMinWindowRows = 5;

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g s", s);
  return buf;
}

// The query's window: rows [first, first + n) of its track, each with its
// context as the take has it (0.7 s either side, reaching outside the
// window: clamped to the window, the planted phrase of
// FindPhrase.FindsThePlantedPhraseAtItsTimeAndTempo was found 0.4 s short
// at both ends and its tempo 1.3 for 1.5).
struct Window {
  std::size_t first = 0, n = 0;
  std::vector<float> rows;  // n x kDescriptorDim
};

Result<Window> WindowOf(const QueryTrack& q, double from, double to) {
  const double duration = q.frames / q.fps;
  if (!(from < to))
    return Status::InvalidArgument("--from (" + Seconds(from) +
                                   ") must be before --to (" + Seconds(to) +
                                   ")");
  if (from < 0 || to > duration + 1e-9)
    return Status::InvalidArgument("the window " + Seconds(from) + " to " +
                                   Seconds(to) + " is outside " + q.what +
                                   ", which lasts " + Seconds(duration) +
                                   " (0 to " + Seconds(duration) + ")");
  if (to - from < kPhraseMinSeconds - 1e-9 ||
      to - from > kPhraseMaxSeconds + 1e-9)
    return Status::InvalidArgument("the window lasts " + Seconds(to - from) +
                                   "; a phrase is " +
                                   Seconds(kPhraseMinSeconds) + " to " +
                                   Seconds(kPhraseMaxSeconds) + " long");
  const PoseTrack& t = q.track;
  Window w;
  w.first = t.size();
  for (std::size_t r = 0; r < t.size(); ++r) {
    const double at = t.RowFrame(r) / q.fps;
    if (at < from - 1e-9 || at >= to - 1e-9) continue;
    if (w.n == 0) w.first = r;
    ++w.n;
  }
  if (w.n < static_cast<std::size_t>(kMinWindowRows))
    return Status::InvalidArgument(
        q.what + " has " + std::to_string(w.n) + " rows of 10 fps poses from " +
        Seconds(from) + " to " + Seconds(to) +
        " (frames with every canonical "
        "joint), fewer than the " +
        std::to_string(kMinWindowRows) + " a phrase needs");
  w.rows.resize(w.n * kDescriptorDim);
  for (std::size_t i = 0; i < w.n; ++i)
    TrackRow(t, w.first + i, w.rows.data() + i * kDescriptorDim);
  return w;
}

// The seconds a take's rows first..last span: from the first's frame to
// the last's plus one row step.
std::pair<double, double> Span(int first_frame, int last_frame, double fps,
                               int frames) {
  const int end = std::min(frames, last_frame + RowStep(fps));
  return {first_frame / fps, std::max(first_frame + 1, end) / fps};
}

// The answer's matches from the method's hits, best first: a copy's hit
// at the same place as an earlier result's (byte-identical content) is
// named in its same_recording.
Status Report(Catalog& cat, const internal::IndexedPhraseSource& source,
              const std::vector<internal::PhraseHit>& hits, int n,
              double query_seconds, PhraseAnswer* answer) {
  std::map<std::int64_t, PerformanceRecord> records;
  std::vector<std::string> hashes;  // per result
  double last = 0;
  for (const internal::PhraseHit& h : hits) {
    if (static_cast<int>(answer->results.size()) >= n && h.score > last + 1e-6)
      break;
    const std::int64_t perf = static_cast<std::int64_t>(h.take);
    auto rec = records.find(perf);
    if (rec == records.end()) {
      Result<PerformanceRecord> p = cat.GetWithoutCounts(perf);
      if (!p.ok()) return p.status();
      rec = records.emplace(perf, std::move(p).value()).first;
    }
    const PerformanceRecord& p = rec->second;
    Result<int> f0 = source.RowFrame(h.take, h.raw.first);
    Result<int> f1 = source.RowFrame(h.take, h.raw.last);
    if (!f0.ok()) return f0.status();
    if (!f1.ok()) return f1.status();
    const auto [from, to] = Span(*f0, *f1, p.fps, p.frames);
    bool copy = false;
    for (std::size_t i = 0; i < answer->results.size() && !copy; ++i) {
      PhraseMatch& r = answer->results[i];
      if (r.performance_id != perf && !p.content_hash.empty() &&
          hashes[i] == p.content_hash && from < r.to_s && r.from_s < to) {
        r.same_recording.push_back(p.path);
        copy = true;
      }
    }
    if (copy || static_cast<int>(answer->results.size()) >= n) continue;
    PhraseMatch m;
    m.performance_id = perf;
    m.path = p.path;
    m.frames = p.frames;
    m.fps = p.fps;
    m.from_s = from;
    m.to_s = to;
    m.score = h.score;
    m.raw_score = h.raw.score;
    m.centred_score = h.centred.score;
    m.tempo_ratio = query_seconds > 0 ? (to - from) / query_seconds : 1;
    m.seeds = static_cast<int>(h.seeds);
    Result<Metadata> meta = cat.MetadataOf(perf);
    if (!meta.ok()) return meta.status();
    m.metadata = std::move(meta).value();
    answer->results.push_back(std::move(m));
    hashes.push_back(p.content_hash);
    last = h.score;
  }
  return Status::Ok();
}

// Which takes a query searches: those the filter passes, without the
// query's recording when asked.
std::function<bool(std::size_t)> AcceptOf(const std::set<std::int64_t>* only,
                                          const std::set<std::int64_t>& self,
                                          bool exclude_self) {
  if (!only && !exclude_self) return nullptr;
  return [only, &self, exclude_self](std::size_t take) {
    const std::int64_t perf = static_cast<std::int64_t>(take);
    if (only && !only->count(perf)) return false;
    return !(exclude_self && self.count(perf));
  };
}

// The search over `rows`; Corrupt when a lazily checked file is damaged.
Status Search(Catalog& cat, const internal::PhraseRows& rows,
              const PhraseOptions& o, const QueryTrack& q, const Window& w,
              const std::set<std::int64_t>* only, PhraseAnswer* answer) {
  answer->results.clear();
  answer->exact = rows.exact;
  answer->index_rebuilt = rows.rebuilt;
  answer->searched_rows = static_cast<int>(rows.index.size());
  answer->searched_takes = static_cast<int>(rows.takes);
  const std::set<std::int64_t> self(answer->self.begin(), answer->self.end());
  internal::PhraseScope scope;
  scope.accept = AcceptOf(only, self, o.exclude_self);
  const std::size_t wide = std::max<std::size_t>(internal::kVerifyTakes, o.n);
  scope.seed_takes = std::max(internal::kSeedTakes, wide);
  scope.verify_takes = wide;
  // The window in its own take and in copies of it (the same content has
  // the same rows) is the query itself.
  internal::PhraseScope::Range own;
  for (std::int64_t s : self) own.takes.insert(static_cast<std::size_t>(s));
  if (q.id != 0) own.takes.insert(static_cast<std::size_t>(q.id));
  own.begin = w.first;
  own.end = w.first + w.n;
  if (!own.takes.empty()) scope.excluded = own;
  internal::IndexedPhraseSource source(rows, cat);
  std::vector<internal::PhraseHit> hits;
  KINESPHERE_RETURN_IF_ERROR(
      internal::MatchPhrase(w.rows.data(), w.n, source, scope, &hits));
  return Report(cat, source, hits, o.n, answer->rows_to_s - answer->rows_from_s,
                answer);
}

// The archive's takes without rows are not searched: a note says so, and
// an archive with none at all is NotFound (an old catalog: re-index).
Status NoteTakesWithoutRows(Catalog& cat, int version,
                            const internal::PhraseRows& rows,
                            std::vector<std::string>* notes) {
  if (rows.index.size() == 0)
    return Status::NotFound(
        cat.path() +
        ": the catalog has no 10 fps rows to search phrases in (it was "
        "indexed by an older kinesphere-index): re-run kinesphere-index on "
        "the archive to add them");
  Result<int> without = cat.PerformancesWithoutMeans(version);
  if (!without.ok()) return without.status();
  if (*without > 0)
    notes->push_back(
        std::to_string(*without) +
        (*without == 1 ? " performance has" : " performances have") +
        " no 10 fps rows stored and " + (*without == 1 ? "was" : "were") +
        " not searched: re-index (kinesphere-index PATH...)");
  return Status::Ok();
}

}  // namespace

Result<PhraseAnswer> FindPhrase(const PhraseOptions& o) {
  if (o.performance.empty() == o.file.empty())
    return Status::InvalidArgument(
        "give exactly one query: a performance of the catalog (PERF) or "
        "--file F");
  if (!o.from_s || !o.to_s)
    return Status::InvalidArgument(
        "give the phrase's window: --from S --to E (seconds)");
  KINESPHERE_RETURN_IF_ERROR(internal::CheckN(o.n));
  PhraseAnswer answer;
  answer.from_s = *o.from_s;
  answer.to_s = *o.to_s;
  Result<std::unique_ptr<internal::QueryScope>> scope =
      internal::QueryScope::Open(o.catalog, o.db_path, o.index_cache,
                                 &answer.notes);
  if (!scope.ok()) return scope.status();
  Catalog& cat = (*scope)->catalog();
  Result<QueryTrack> q = !o.performance.empty()
                             ? internal::TrackOfPerformance(cat, o.performance)
                             : internal::TrackOfFile(cat, o.file, o.unit, o.up);
  if (!q.ok()) return q.status();
  answer.query = q->what;
  answer.query_id = q->id;
  answer.query_path = q->path;
  answer.self = q->self;
  Result<Window> w = WindowOf(*q, *o.from_s, *o.to_s);
  if (!w.ok()) return w.status();
  answer.rows = static_cast<int>(w->n);
  std::tie(answer.rows_from_s, answer.rows_to_s) =
      Span(q->track.RowFrame(w->first), q->track.RowFrame(w->first + w->n - 1),
           q->fps, q->frames);
  Result<std::optional<internal::Allowed>> allowed = internal::FilterFor(
      cat, o.filter, (*scope)->version(), o.index_cache, &answer);
  if (!allowed.ok()) return allowed.status();
  if (*allowed && (*allowed)->ids.empty()) return answer;
  const std::set<std::int64_t>* only = internal::OnlyOf(*allowed);
  Result<std::shared_ptr<const internal::PhraseRows>> rows =
      internal::PhraseRowsOf(cat.path(), cat, o.exact, o.exact_scan_below,
                             o.notes, o.index_cache);
  if (!rows.ok()) return rows.status();
  KINESPHERE_RETURN_IF_ERROR(
      NoteTakesWithoutRows(cat, (*scope)->version(), **rows, &answer.notes));
  Status searched = Search(cat, **rows, o, *q, *w, only, &answer);
  if (searched.code() == Status::Code::kCorrupt && (*rows)->lazily_checked) {
    if (o.notes) *o.notes << searched.message() << "; rebuilding it\n";
    rows = internal::PhraseRowsOf(cat.path(), cat, o.exact, o.exact_scan_below,
                                  o.notes, o.index_cache, /*use_file=*/false);
    if (!rows.ok()) return rows.status();
    searched = Search(cat, **rows, o, *q, *w, only, &answer);
  }
  if (!searched.ok()) return searched;
  return answer;
}

}  // namespace kinesphere
