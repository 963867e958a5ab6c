// FindPose: the performances with a pose like the query's, and where
// (include/kinesphere/pose_search.h).
#include <algorithm>
#include <cmath>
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
#include "search/query_flow.h"
#include "search/query_pose.h"
#include "search/row_sketch.h"
#include "search/searcher.h"

namespace kinesphere {
namespace {

using internal::Hit;
using internal::QueryPose;
using internal::RowDistance;
using internal::RowSketch;
using internal::Searcher;
using internal::Space;

double DefaultRadius(const Space& space) {
  if (space.centred) return kMatchRadiusCentred;
  switch (space.form) {
    case PoseForm::kContext:
      return kMatchRadiusContext;
    case PoseForm::kSingle:
      return kMatchRadiusSingle;
    case PoseForm::kV1:
      break;
  }
  return kMatchRadiusV1;
}

Status CheckOptions(const PoseQueryOptions& o) {
  const int sources =
      (!o.file.empty()) + o.keyframe.has_value() + (!o.pose_json.empty());
  if (sources != 1)
    return Status::InvalidArgument(
        "give exactly one pose: --file F with --frame N or --time S, "
        "--keyframe ID, or --pose-json FILE");
  if (o.file.empty() && (o.frame || o.time_s))
    return Status::InvalidArgument("--frame and --time go with --file");
  if (o.frame && o.time_s)
    return Status::InvalidArgument("give --frame or --time, not both");
  KINESPHERE_RETURN_IF_ERROR(internal::CheckN(o.n));
  if (o.match_radius &&
      (!(*o.match_radius >= 0) || !std::isfinite(*o.match_radius)))
    return Status::InvalidArgument("--radius must be a distance >= 0");
  return Status::Ok();
}

// How many of n rows (row(i): dim floats) lie within `radius` of any of
// the queries: exactly those whose RowDistance is <= radius. Most rows are
// far: between whole rows and queries their sketches rule them out first
// when `sketch` is given (row i is the sketch's row which[i]; every row is
// whole then), then a quick float sum; a pair with a partial side is
// computed exactly.
template <typename Row>
int CountWithin(std::size_t n, Row row, const RowSketch* sketch,
                const std::uint32_t* which,
                const std::vector<std::vector<float>>& queries, int dim,
                double radius) {
  std::vector<char> within(n, 0), whole(n, 1);
  if (!sketch)
    for (std::size_t i = 0; i < n; ++i)
      whole[i] = internal::WholeRow(row(i), dim);
  std::vector<std::uint32_t> near, maybe;
  std::vector<const float*> scanned;
  for (const std::vector<float>& q : queries) {
    const bool whole_query = internal::WholeRow(q.data(), dim);
    scanned.clear();
    near.clear();
    if (sketch && whole_query) {
      sketch->NotSurelyFarther(sketch->Prepare(q.data()), radius * radius,
                               which, n, &near);
      for (std::uint32_t i : near) scanned.push_back(row(i));
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        if (whole_query && whole[i]) {
          near.push_back(static_cast<std::uint32_t>(i));
          scanned.push_back(row(i));
        } else if (!within[i] && RowDistance(row(i), q.data(), dim) <= radius) {
          within[i] = 1;
        }
      }
    }
    if (!whole_query) continue;
    internal::RowsNotSurelyFarther(q.data(), dim, radius * radius,
                                   scanned.data(), scanned.size(), &maybe);
    for (std::uint32_t m : maybe) {
      const std::uint32_t i = near[m];
      if (!within[i] && RowDistance(scanned[m], q.data(), dim) <= radius)
        within[i] = 1;
    }
  }
  return static_cast<int>(std::count(within.begin(), within.end(), 1));
}

// A performance's best key-frame for the query.
struct Best {
  std::int64_t keyframe = 0;
  double distance = 0;
  bool mirrored = false;
};

// The best key-frame of each performance met, the search widened until n
// performances (outside the query's recording with --exclude-self, and
// passing the filter: `only`) are in, or every key-frame was seen; ranked
// by distance, then performance id.
Result<std::vector<std::pair<std::int64_t, Best>>> NearestPerformances(
    const Searcher& s, internal::PerformanceOf& perf_of,
    const std::vector<std::vector<float>>& queries, const PoseQueryOptions& o,
    const std::set<std::int64_t>& self, const std::set<std::int64_t>* only) {
  std::vector<const std::vector<float>*> of;
  for (const std::vector<float>& q : queries) of.push_back(&q);
  const auto accept = [&](std::int64_t perf) {
    return !(o.exclude_self && self.count(perf)) &&
           !(only && !only->count(perf));
  };
  std::map<std::int64_t, Best> best;  // per performance, of the last round
  const auto enough = [&](const std::vector<std::vector<Hit>>& hits) {
    best.clear();
    for (std::size_t qi = 0; qi < hits.size(); ++qi)
      for (const Hit& nb : hits[qi]) {
        auto it = best.find(nb.performance);
        if (it == best.end() || nb.distance < it->second.distance)
          best[nb.performance] = {nb.keyframe, nb.distance, qi == 1};
      }
    return static_cast<int>(best.size()) >= o.n;
  };
  const std::size_t k = std::min<std::size_t>(
      s.size(), std::max<std::size_t>(100, 20 * static_cast<std::size_t>(o.n)));
  std::vector<std::vector<Hit>> hits;
  KINESPHERE_RETURN_IF_ERROR(
      internal::NearestAccepted(s, perf_of, of, k, accept, enough, &hits));
  std::vector<std::pair<std::int64_t, Best>> ranked(best.begin(), best.end());
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.second.distance < b.second.distance ||
           (a.second.distance == b.second.distance && a.first < b.first);
  });
  return ranked;
}

// The key-frames of `perf` within `radius` of the queries, exactly: from
// the searcher's rows by their sketch when it knows them, else from its
// rows or the catalog's (RowsOf).
Result<int> MatchCount(Catalog& cat, const Space& space, const Searcher& s,
                       std::int64_t perf,
                       const std::vector<std::vector<float>>& queries,
                       double radius) {
  if (const std::vector<std::uint32_t>* which = s.BaseRows(perf);
      which && s.base->sketch.dims() > 0) {
    const float* data = s.base->index.descriptors();
    const std::size_t d = static_cast<std::size_t>(s.dim());
    return CountWithin(
        which->size(), [&](std::size_t i) { return data + (*which)[i] * d; },
        &s.base->sketch, which->data(), queries, s.dim(), radius);
  }
  std::vector<const float*> rows;
  std::vector<std::int64_t> row_ids;
  std::optional<Catalog::DescriptorSet> own;
  KINESPHERE_RETURN_IF_ERROR(
      internal::RowsOf(cat, space, s, perf, &rows, &row_ids, &own));
  return CountWithin(
      rows.size(), [&](std::size_t i) { return rows[i]; }, nullptr, nullptr,
      queries, own ? own->dim : s.dim(), radius);
}

// The query's answer from searcher `s` (run again with a rebuilt one when
// the first found its index file corrupted).
Status Rank(Catalog& cat, const Space& space, const PoseQueryOptions& o,
            const QueryPose& q, const std::set<std::int64_t>* only,
            const Searcher& s, PoseAnswer* answer) {
  answer->results.clear();
  answer->exact = s.exact;
  answer->index_rebuilt = s.rebuilt;
  answer->searched = static_cast<int>(s.size());
  if (s.size() == 0 && only) {
    answer->notes.push_back(internal::NothingToSearchNote(answer->filter));
    return Status::Ok();
  }
  if (s.size() == 0)
    return Status::NotFound(
        cat.path() + ": the catalog has no " +
        (o.all_extrema ? "raw extrema" : "selected key-frames") +
        " with pose descriptors to search");
  if (static_cast<int>(q.descriptor.size()) != s.dim())
    return Status::InvalidArgument(
        "the query descriptor has " + std::to_string(q.descriptor.size()) +
        " values, the catalog's " + std::to_string(s.dim()));
  internal::PerformanceOf perf_of(cat, s);
  const std::set<std::int64_t> self(q.self.begin(), q.self.end());
  std::vector<std::vector<float>> queries = {q.descriptor};
  if (o.mirror) queries.push_back(internal::Mirror(q.descriptor, q.form));
  Result<std::vector<std::pair<std::int64_t, Best>>> nearest =
      NearestPerformances(s, perf_of, queries, o, self, only);
  if (!nearest.ok()) return nearest.status();
  const double far =
      space.centred ? kNothingCloseCentred : internal::NothingClose(q.form);
  const double radius = o.match_radius.value_or(DefaultRadius(space));
  answer->match_radius = radius;
  answer->far_beyond = far;
  std::vector<internal::Ranked> ranked;
  ranked.reserve(nearest->size());
  for (const auto& [perf, b] : *nearest) ranked.push_back({perf, b.distance});
  const auto make = [&](std::size_t i,
                        const PerformanceRecord& p) -> Result<PoseMatch> {
    const auto& [perf, b] = (*nearest)[i];
    PoseMatch m;
    m.performance_id = perf;
    m.path = p.path;
    Result<KeyframeRecord> kf = cat.KeyframeWithoutBlobs(b.keyframe);
    if (!kf.ok()) return kf.status();
    m.keyframe_id = b.keyframe;
    m.frame = kf->frame;
    m.time_s = kf->time_s;
    m.distance = b.distance;
    m.mirrored = b.mirrored;
    m.bones = kf->bone_mask &
              BoneMaskOf(queries[b.mirrored ? 1 : 0].data(), queries[0].size());
    m.far = b.distance > far;
    // Matches: this performance's key-frames within the radius.
    Result<int> matches = MatchCount(cat, space, s, perf, queries, radius);
    if (!matches.ok()) return matches.status();
    m.matches = *matches;
    Result<Metadata> meta = cat.MetadataOf(perf);
    if (!meta.ok()) return meta.status();
    m.metadata = std::move(meta).value();
    return m;
  };
  return internal::OnePerRecording(cat, ranked, o.n, make, &answer->results);
}

// Centres the query pose with its take's mean unless it is not to be (see
// PoseQueryOptions::uncentred) or cannot be (a note says why); whether it
// was.
Result<bool> CentreQuery(Catalog& cat, const PoseQueryOptions& o, int version,
                         QueryPose* q, std::vector<std::string>* notes) {
  if (q->form != PoseForm::kContext) return false;
  Result<bool> centre =
      internal::ShouldCentre(cat, o.uncentred, version, q->take_mean, notes);
  if (!centre.ok() || !*centre) return centre;
  KINESPHERE_RETURN_IF_ERROR(internal::Centre(q->take_mean, &q->descriptor));
  return true;
}

}  // namespace

Result<PoseAnswer> FindPose(const PoseQueryOptions& o) {
  KINESPHERE_RETURN_IF_ERROR(CheckOptions(o));
  PoseAnswer answer;
  Result<std::unique_ptr<internal::QueryScope>> scope =
      internal::QueryScope::Open(o.catalog, o.db_path, o.index_cache,
                                 &answer.notes);
  if (!scope.ok()) return scope.status();
  Catalog& cat = (*scope)->catalog();
  const int version = (*scope)->version();
  answer.descriptor_version = version;
  Result<QueryPose> q =
      o.keyframe        ? internal::FromKeyframe(cat, *o.keyframe, version)
      : !o.file.empty() ? internal::FromFile(cat, o, version)
                        : internal::FromJson(o.pose_json, version);
  if (!q.ok()) return q.status();
  answer.query = q->what;
  answer.self = q->self;
  answer.form = q->form;
  answer.query_bones = BoneMaskOf(q->descriptor.data(), q->descriptor.size());
  Result<bool> centred = CentreQuery(cat, o, version, &*q, &answer.notes);
  if (!centred.ok()) return centred.status();
  answer.centred = *centred;
  Space space;
  space.selected = !o.all_extrema;
  space.version = version;
  space.form = q->form;
  space.centred = *centred;
  Result<std::optional<internal::Allowed>> allowed =
      internal::FilterFor(cat, o.filter, version, o.index_cache, &answer);
  if (!allowed.ok()) return allowed.status();
  if (*allowed && (*allowed)->ids.empty()) return answer;
  const std::set<std::int64_t>* only = internal::OnlyOf(*allowed);
  KINESPHERE_RETURN_IF_ERROR(internal::SearchFiltered(
      cat, space, *allowed, o.exact, o.exact_scan_below, o.notes, o.index_cache,
      [&](const Searcher& s) {
        return Rank(cat, space, o, *q, only, s, &answer);
      }));
  return answer;
}

}  // namespace kinesphere
