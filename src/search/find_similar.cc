// FindSimilar: other performances of the query's dance, judged by all
// their key poses at once (include/kinesphere/pose_search.h).
#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_search.h"
#include "search/centring.h"
#include "search/distance.h"
#include "search/movement_rerank.h"
#include "search/query_flow.h"
#include "search/query_pose.h"
#include "search/searcher.h"

namespace kinesphere {
namespace {

using internal::Hit;
using internal::QueryKeyPoses;
using internal::Searcher;
using internal::Space;

// (frame, descriptor) of the query's key poses.
using KeyPoses = std::vector<std::pair<int, std::vector<float>>>;

// At most `max` of the query's key poses (0: all), spread evenly over its
// time; a note says so when some were left out.
void Bound(int max, KeyPoses* query, std::vector<std::string>* notes) {
  if (max <= 0 || query->size() <= static_cast<std::size_t>(max)) return;
  const std::size_t m = static_cast<std::size_t>(max);
  KeyPoses sample;
  sample.reserve(m);
  for (std::size_t i = 0; i < m; ++i)
    sample.push_back(std::move((*query)[i * query->size() / m]));
  notes->push_back(
      "the query's " + std::to_string(query->size()) +
      " key poses were sampled to " + std::to_string(m) +
      ", evenly over its time (a bound on the work of one request; "
      "kinesphere-query similar compares them all)");
  *query = std::move(sample);
}

// Each query key pose's vote (its nearest key-frame outside the query's
// recording, and passing the filter: `only`, goes to that key-frame's
// performance) and the nearest distance met per performance: the
// candidates.
struct Votes {
  std::map<std::int64_t, int> votes;
  std::map<std::int64_t, double> nearest;  // candidate -> best distance met
};
Result<Votes> Vote(const Searcher& s, internal::PerformanceOf& perf_of,
                   const KeyPoses& query, int n,
                   const std::set<std::int64_t>& self,
                   const std::set<std::int64_t>* only) {
  Votes v;
  const auto accept = [&](std::int64_t perf) {
    return !self.count(perf) && !(only && !only->count(perf));
  };
  const auto enough = [](const std::vector<std::vector<Hit>>& hits) {
    return !hits[0].empty();
  };
  const std::size_t k = std::min<std::size_t>(
      s.size(), std::max<std::size_t>(64, 4 * static_cast<std::size_t>(n)));
  std::vector<std::vector<Hit>> hits;
  for (const auto& [frame, d] : query) {
    KINESPHERE_RETURN_IF_ERROR(
        internal::NearestAccepted(s, perf_of, {&d}, k, accept, enough, &hits));
    if (!hits[0].empty()) ++v.votes[hits[0].front().performance];
    for (const Hit& nb : hits[0]) {
      auto it = v.nearest.find(nb.performance);
      if (it == v.nearest.end() || nb.distance < it->second)
        v.nearest[nb.performance] = nb.distance;
    }
  }
  return v;
}

// The performances scored: every one for an exact scan; for the index the
// candidates it met, at most the most-voted and nearest max(50, 4n).
std::vector<std::int64_t> Candidates(const Searcher& s, const Votes& v, int n,
                                     const std::set<std::int64_t>& self,
                                     const std::set<std::int64_t>* only) {
  std::vector<std::int64_t> candidates;
  if (s.exact) {
    const std::set<std::int64_t> all = s.Performances();
    for (std::int64_t p : all)
      if (!self.count(p) && (!only || only->count(p))) candidates.push_back(p);
    return candidates;
  }
  for (const auto& [p, d] : v.nearest) candidates.push_back(p);
  const auto votes = [&](std::int64_t p) {
    auto it = v.votes.find(p);
    return it == v.votes.end() ? 0 : it->second;
  };
  std::sort(candidates.begin(), candidates.end(),
            [&](std::int64_t a, std::int64_t b) {
              const int va = votes(a), vb = votes(b);
              if (va != vb) return va > vb;
              return v.nearest.at(a) < v.nearest.at(b);
            });
  const std::size_t keep = std::max<std::size_t>(50, 4 * n);
  if (candidates.size() > keep) candidates.resize(keep);
  return candidates;
}

// Each candidate's symmetric mean best distance to the query
// (SimilarMatch::score), from its rows where they lie (RowsOf, not
// copied), most similar first (ties: the smaller id).
Result<std::vector<SimilarMatch>> Score(Catalog& cat, const Space& space,
                                        const Searcher& s, const Votes& v,
                                        const std::vector<std::int64_t>& of,
                                        const KeyPoses& query) {
  const int dim = s.dim();
  std::vector<const float*> poses;
  for (const auto& [frame, d] : query) poses.push_back(d.data());
  std::vector<SimilarMatch> scored;
  std::vector<const float*> rows;
  std::vector<std::int64_t> ids;
  std::vector<float> fast;
  std::optional<Catalog::DescriptorSet> own;
  std::vector<internal::NearestRow> best;
  std::vector<double> back;
  for (std::int64_t perf : of) {
    KINESPHERE_RETURN_IF_ERROR(
        internal::RowsOf(cat, space, s, perf, &rows, &ids, &own));
    if (ids.empty()) continue;
    SimilarMatch m;
    m.performance_id = perf;
    auto votes = v.votes.find(perf);
    m.votes = votes == v.votes.end() ? 0 : votes->second;
    // Query -> candidate: each query key-frame's nearest (the first of
    // equals); candidate -> query: each row's nearest query key-frame.
    // Row by row, so that each row is read once for all the queries.
    internal::NearestBothWays(rows, ids, poses, dim, &fast, &best, &back);
    double forward = 0;
    for (std::size_t qi = 0; qi < best.size(); ++qi) {
      forward += best[qi].distance;
      MatchedKeyframe mk;
      mk.query_frame = query[qi].first;
      mk.keyframe_id = best[qi].id;
      mk.distance = best[qi].distance;
      m.matched.push_back(mk);
    }
    double backward = 0;
    for (double b : back) backward += b;
    m.score = 0.5 * (forward / query.size() + backward / ids.size());
    scored.push_back(std::move(m));
  }
  std::sort(scored.begin(), scored.end(),
            [](const SimilarMatch& a, const SimilarMatch& b) {
              if (a.score != b.score) return a.score < b.score;
              return a.performance_id < b.performance_id;
            });
  return scored;
}

// The query's answer from searcher `s` (run again with a rebuilt one when
// the first found its index file corrupted); `rows`: the query's 10 fps
// rows for the second stage (nullptr: none).
Status Rank(Catalog& cat, const Space& space, const SimilarOptions& o,
            const KeyPoses& query, const internal::MovementRows* rows,
            const std::set<std::int64_t>* only, const Searcher& s,
            SimilarAnswer* answer) {
  answer->results.clear();
  answer->index_rebuilt = s.rebuilt;
  if (s.size() == 0 && only) {
    answer->notes.push_back(internal::NothingToSearchNote(answer->filter));
    return Status::Ok();
  }
  if (s.size() == 0)
    return Status::NotFound(cat.path() +
                            ": the catalog has no selected key-frames with "
                            "pose descriptors to search");
  if (static_cast<int>(query.front().second.size()) != s.dim())
    return Status::InvalidArgument("the query descriptors have " +
                                   std::to_string(query.front().second.size()) +
                                   " values, the catalog's " +
                                   std::to_string(s.dim()));
  const std::set<std::int64_t> self(answer->self.begin(), answer->self.end());
  internal::PerformanceOf perf_of(cat, s);
  Result<Votes> votes = Vote(s, perf_of, query, o.n, self, only);
  if (!votes.ok()) return votes.status();
  Result<std::vector<SimilarMatch>> scored = Score(
      cat, space, s, *votes, Candidates(s, *votes, o.n, self, only), query);
  if (!scored.ok()) return scored.status();
  const double far =
      space.centred ? kNothingCloseCentred : internal::NothingClose(space.form);
  answer->far_beyond = far;
  std::vector<internal::Ranked> ranked;
  if (rows) {
    int too_long = 0;
    Result<std::vector<internal::Ranked>> re = internal::RerankByMovement(
        cat, *rows, space.centred, kRerankTakes, &*scored, &too_long);
    if (!re.ok()) return re.status();
    const std::string note =
        std::to_string(too_long) + " of the " + std::to_string(kRerankTakes) +
        " best takes were not compared by movement: with the query they make "
        "more than " +
        std::to_string(internal::kRerankMaxPairs) +
        " pairs of 10 fps rows (two takes of 100 s); they follow the "
        "re-ranked ones by score";
    // Once: a retry on a rebuilt index ranks again.
    if (too_long > 0 && std::find(answer->notes.begin(), answer->notes.end(),
                                  note) == answer->notes.end())
      answer->notes.push_back(note);
    ranked = std::move(re).value();
  } else {
    ranked.reserve(scored->size());
    for (const SimilarMatch& m : *scored)
      ranked.push_back({m.performance_id, m.score});
  }
  const auto make = [&](std::size_t i,
                        const PerformanceRecord& p) -> Result<SimilarMatch> {
    SimilarMatch m = std::move((*scored)[i]);
    m.path = p.path;
    answer->reranked += m.movement_score.has_value();
    m.far = m.score > far;
    for (std::size_t qi = 0; qi < m.matched.size(); ++qi) {
      MatchedKeyframe& mk = m.matched[qi];
      Result<KeyframeRecord> kf = cat.KeyframeWithoutBlobs(mk.keyframe_id);
      if (!kf.ok()) return kf.status();
      mk.frame = kf->frame;
      const std::vector<float>& pose = query[qi].second;
      mk.bones = kf->bone_mask & BoneMaskOf(pose.data(), pose.size());
      if (mk.bones != kAllBones) ++m.partial;
    }
    Result<Metadata> meta = cat.MetadataOf(m.performance_id);
    if (!meta.ok()) return meta.status();
    m.metadata = std::move(meta).value();
    return m;
  };
  return internal::OnePerRecording(cat, ranked, o.n, make, &answer->results);
}

// Centres the query's key poses with its take's mean unless they are not to
// be (--uncentred) or cannot be (a note says why); whether they were.
Result<bool> CentreKeyPoses(Catalog& cat, const SimilarOptions& o, int version,
                            const std::vector<float>& mean, KeyPoses* query,
                            std::vector<std::string>* notes) {
  Result<bool> centre =
      internal::ShouldCentre(cat, o.uncentred, version, mean, notes);
  if (!centre.ok() || !*centre) return centre;
  for (auto& [frame, d] : *query)
    KINESPHERE_RETURN_IF_ERROR(internal::Centre(mean, &d));
  return true;
}

}  // namespace

Result<SimilarAnswer> FindSimilar(const SimilarOptions& o) {
  if (o.performance.empty() == o.file.empty())
    return Status::InvalidArgument(
        "give exactly one query: a performance of the catalog (PERF) or "
        "--file F");
  KINESPHERE_RETURN_IF_ERROR(internal::CheckN(o.n));
  SimilarAnswer answer;
  Result<std::unique_ptr<internal::QueryScope>> scope =
      internal::QueryScope::Open(o.catalog, o.db_path, o.index_cache,
                                 &answer.notes);
  if (!scope.ok()) return scope.status();
  Catalog& cat = (*scope)->catalog();
  const int version = (*scope)->version();
  answer.descriptor_version = version;
  Space space;
  space.version = version;
  space.form = internal::FormFor(version, true);
  answer.form = space.form;

  Result<QueryKeyPoses> q =
      !o.performance.empty()
          ? internal::KeyPosesOfPerformance(cat, o.performance, version)
          : internal::KeyPosesOfFile(cat, o.file, o.unit, o.up, version,
                                     space.form);
  if (!q.ok()) return q.status();
  answer.query = q->what;
  answer.query_id = q->id;
  answer.query_path = q->path;
  if (q->id != 0) {
    Result<Metadata> meta = cat.MetadataOf(q->id);
    if (!meta.ok()) return meta.status();
    answer.query_metadata = std::move(meta).value();
  }
  answer.self = q->self;
  KeyPoses& query = q->poses;
  if (query.empty())
    return Status::InvalidArgument(
        answer.query +
        " has no selected key-frames with pose descriptors to compare (too "
        "short or too still a take, or its key poses lack canonical joints)");
  Result<bool> centred =
      CentreKeyPoses(cat, o, version, q->track.mean, &query, &answer.notes);
  if (!centred.ok()) return centred.status();
  answer.centred = space.centred = *centred;
  std::optional<internal::MovementRows> rows;
  if (!o.no_rerank && q->track.size() > 0)
    rows = internal::MovementRows::Of(q->track, *centred);
  Bound(o.max_query_keyframes, &query, &answer.notes);
  answer.query_keyframes = static_cast<int>(query.size());

  Result<std::optional<internal::Allowed>> allowed =
      internal::FilterFor(cat, o.filter, version, o.index_cache, &answer);
  if (!allowed.ok()) return allowed.status();
  if (*allowed && (*allowed)->ids.empty()) return answer;
  const std::set<std::int64_t>* only = internal::OnlyOf(*allowed);
  KINESPHERE_RETURN_IF_ERROR(internal::SearchFiltered(
      cat, space, *allowed, o.exact, o.exact_scan_below, o.notes, o.index_cache,
      [&](const Searcher& s) {
        return Rank(cat, space, o, query, rows ? &*rows : nullptr, only, s,
                    &answer);
      }));
  return answer;
}

}  // namespace kinesphere
