// Query by pose and whole-take similarity (include/kinesphere/pose_search.h).
#include "kinesphere/pose_search.h"

#include <xxhash.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <unordered_map>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/pose_index.h"
#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "search/pose_json.h"
#include "search/row_sketch.h"
#include "search/searcher.h"
#include "util/file_io.h"
#include "util/text_output.h"

namespace kinesphere {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using internal::Hit;
using internal::IndexedRows;
using internal::RowDistance;
using internal::RowSketch;
using internal::Searcher;
using internal::Space;
using internal::SpaceDescriptors;

PoseForm FormFor(int version, bool has_time) {
  if (version < 2) return PoseForm::kV1;
  return has_time ? PoseForm::kContext : PoseForm::kSingle;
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

double DefaultRadius(PoseForm form) {
  switch (form) {
    case PoseForm::kContext:
      return kMatchRadiusContext;
    case PoseForm::kSingle:
      return kMatchRadiusSingle;
    case PoseForm::kV1:
      break;
  }
  return kMatchRadiusV1;
}

std::vector<float> Mirror(const std::vector<float>& d, PoseForm form) {
  return form == PoseForm::kV1 ? MirrorDescriptorV1(d) : MirrorDescriptor(d);
}

// The performance of each hit the searcher does not know (an index file
// loaded for one query), from the catalog, each key-frame looked up once.
class PerformanceOf {
 public:
  PerformanceOf(Catalog& cat, const Searcher& s) : cat_(cat), s_(s) {}
  Status Fill(std::vector<Hit>* hits) {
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

 private:
  Catalog& cat_;
  const Searcher& s_;
  std::unordered_map<std::int64_t, std::int64_t> map_;
};

// The descriptor version a query searches: the newest in the catalog.
// Performances with older descriptors are left out, and `notes` says so.
Result<int> ChooseVersion(Catalog& cat, PoseIndexCache* cache,
                          std::vector<std::string>* notes) {
  Result<std::map<int, int>> versions =
      internal::DescriptorVersions(cat, cache);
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
        internal::Count(older, "performance") +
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

// A motion file read for a query, with its content hash and real path.
struct QueryTake {
  Motion motion;
  std::string hash;
  std::string real_path;
};

Result<QueryTake> ReadQueryTake(const std::string& path,
                                std::optional<Unit> unit,
                                std::optional<UpAxis> up) {
  ReadOptions ro;
  ro.unit = unit;
  ro.up = up;
  Result<TakeFiles> files = ReadTakeFiles(path, CompanionFiles(path, ro));
  if (!files.ok()) return files.status();
  QueryTake t;
  t.hash = files->content_hash;
  Result<Motion> m =
      ReadMotionFromBuffers(path, files->bytes, files->companions, ro);
  if (!m.ok()) return m.status();
  if (m->frame_count == 0)
    return Status::InvalidArgument(path + ": the take has no frames");
  t.motion = std::move(m).value();
  std::error_code ec;
  const fs::path real = fs::weakly_canonical(fs::absolute(path, ec), ec);
  t.real_path = ec ? std::string() : real.string();
  return t;
}

// The query's own recording: the performances with its content hash, and
// the one stored under its real path.
Result<std::vector<std::int64_t>> SelfOf(Catalog& cat, const std::string& hash,
                                         const std::string& real_path) {
  Result<std::vector<std::int64_t>> same = cat.PerformancesWithHash(hash);
  if (!same.ok()) return same.status();
  std::set<std::int64_t> self(same->begin(), same->end());
  if (!real_path.empty()) {
    Result<std::int64_t> at = cat.IdOfPath(real_path);
    if (!at.ok()) return at.status();
    if (*at != 0) self.insert(*at);
  }
  return std::vector<std::int64_t>(self.begin(), self.end());
}

// The descriptor of frame `f` of a take for a search of `version`: the
// context form when the take has time around the frame, else the single
// form (version 2); version 1's own.
Result<std::vector<float>> DescribeFrame(const Motion& m,
                                         const SkeletonMap& map, int f,
                                         int version, PoseForm* form) {
  *form = FormFor(version, m.frame_count > 1);
  if (*form == PoseForm::kV1) {
    Result<double> size = TakeBodySize(m, map);
    if (!size.ok()) return size.status();
    return FrameDescriptorV1(m, map, f, *size);
  }
  if (*form == PoseForm::kSingle)
    return PoseDescriptor(m.frame(f), m.point_count(), m.present_row(f), map,
                          m.unit, m.up);
  return FrameDescriptor(m, map, f);
}

struct QueryPose {
  std::vector<float> descriptor;
  PoseForm form = PoseForm::kContext;
  std::string what;
  std::vector<std::int64_t> self;
};

Result<QueryPose> FromKeyframe(Catalog& cat, std::int64_t id, int version) {
  Result<KeyframeRecord> k = cat.Keyframe(id);
  if (!k.ok()) return k.status();
  Result<PerformanceRecord> p = cat.GetWithoutCounts(k->performance_id);
  if (!p.ok()) return p.status();
  if (k->descriptor.empty())
    return Status::InvalidArgument(
        "key-frame " + std::to_string(id) + " (" + p->path +
        ") has no pose descriptor: " +
        p->descriptor_note.value_or("its pose could not be measured"));
  if (p->descriptor_version != version)
    return Status::InvalidArgument(
        "key-frame " + std::to_string(id) + " (" + p->path +
        ") has a version-" + std::to_string(p->descriptor_version) +
        " pose descriptor and the catalog is searched with version " +
        std::to_string(version) + ": re-index that take (kinesphere-index " +
        p->path + ")");
  QueryPose q;
  q.descriptor = k->descriptor;
  q.form = FormFor(version, true);
  q.what = "key-frame " + std::to_string(id) + " of " + p->path + " (frame " +
           std::to_string(k->frame) + ")";
  Result<std::vector<std::int64_t>> self =
      SelfOf(cat, p->content_hash, p->path);
  if (!self.ok()) return self.status();
  q.self = std::move(self).value();
  return q;
}

Result<QueryPose> FromFile(Catalog& cat, const PoseQueryOptions& o,
                           int version) {
  Result<QueryTake> t = ReadQueryTake(o.file, o.unit, o.up);
  if (!t.ok()) return t.status();
  const Motion& m = t->motion;
  const double duration = m.frame_count / m.fps;
  int frame = 0;
  if (o.frame) {
    frame = *o.frame;
  } else if (o.time_s) {
    const double last_s = (m.frame_count - 1) / m.fps;
    if (!std::isfinite(*o.time_s) || *o.time_s < 0 ||
        *o.time_s > last_s + 0.5 / m.fps) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    ": --time %g is out of range: the take lasts %.3f s "
                    "(frames 0 to %d at %.4g fps)",
                    *o.time_s, duration, m.frame_count - 1, m.fps);
      return Status::InvalidArgument(o.file + buf);
    }
    frame = std::min(m.frame_count - 1,
                     static_cast<int>(std::lround(*o.time_s * m.fps)));
  } else {
    return Status::InvalidArgument("--file needs --frame N or --time S");
  }
  if (frame < 0 || frame >= m.frame_count) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  ": frame %d is out of range: the take has frames 0 to %d "
                  "(%.3f s at %.4g fps)",
                  frame, m.frame_count - 1, duration, m.fps);
    return Status::InvalidArgument(o.file + buf);
  }
  Result<SkeletonMap> map = MapSkeleton(m.point_names);
  if (!map.ok()) return map.status().WithContext(o.file);
  QueryPose q;
  Result<std::vector<float>> d =
      DescribeFrame(m, *map, frame, version, &q.form);
  if (!d.ok()) return d.status().WithContext(o.file);
  q.descriptor = std::move(d).value();
  char when[64];
  std::snprintf(when, sizeof when, " frame %d (%.3f s)", frame, frame / m.fps);
  q.what = o.file + when;
  Result<std::vector<std::int64_t>> self = SelfOf(cat, t->hash, t->real_path);
  if (!self.ok()) return self.status();
  q.self = std::move(self).value();
  return q;
}

Result<QueryPose> FromJson(const std::string& path, int version) {
  std::string text;
  KINESPHERE_RETURN_IF_ERROR(internal::ReadFileBytes(path, &text));
  Result<Motion> m = internal::ParsePoseJson(text, path);
  if (!m.ok()) return m.status();
  Result<SkeletonMap> map = MapSkeleton(m->point_names);
  if (!map.ok()) return map.status().WithContext(path);
  QueryPose q;
  Result<std::vector<float>> d = DescribeFrame(*m, *map, 0, version, &q.form);
  if (!d.ok()) return d.status().WithContext(path);
  q.descriptor = std::move(d).value();
  q.what = "the pose in " + path;
  return q;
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

Status CheckN(int n) {
  if (n < 1 || n > kMaxResults)
    return Status::InvalidArgument("-n must be between 1 and " +
                                   std::to_string(kMaxResults));
  return Status::Ok();
}

// How many of n rows (row(i): dim floats) lie within `radius` of any of
// the queries: exactly those whose RowDistance is <= radius. Most rows are
// far: their sketches rule them out first when `sketch` is given (row i is
// the sketch's row which[i]), then a quick float sum.
template <typename Row>
int CountWithin(std::size_t n, Row row, const RowSketch* sketch,
                const std::uint32_t* which,
                const std::vector<std::vector<float>>& queries, int dim,
                double radius) {
  std::vector<char> within(n, 0);
  std::vector<std::uint32_t> near, maybe;
  std::vector<const float*> scanned;
  for (const std::vector<float>& q : queries) {
    scanned.clear();
    if (sketch) {
      sketch->NotSurelyFarther(sketch->Prepare(q.data()), radius * radius,
                               which, n, &near);
      for (std::uint32_t i : near) scanned.push_back(row(i));
    } else {
      near.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        near[i] = static_cast<std::uint32_t>(i);
        scanned.push_back(row(i));
      }
    }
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
                                         int version, PoseIndexCache* cache) {
  if (filter.empty()) return std::optional<Allowed>();
  Result<std::shared_ptr<const internal::Briefs>> briefs =
      internal::BriefsOf(cat, cache);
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

// An exact scan over the key-frames of `performances` only, read from the
// catalog (no index file is opened).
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
    values.insert(values.end(), own->values.begin(), own->values.end());
    ids.insert(ids.end(), own->keyframe_ids.begin(), own->keyframe_ids.end());
    rows->performance_of_row.insert(rows->performance_of_row.end(),
                                    own->performance_ids.begin(),
                                    own->performance_ids.end());
  }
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

// The rows of `perf` (pointers, ascending key-frame ids) and their ids:
// the searcher's own when it maps rows to performances, else (an index
// file loaded for one query, of this very state) the file's rows in the
// take's key-frame id range, checked as they are read (Corrupt names the
// file: RetryOnFault rebuilds it), else read from the catalog into `*own`,
// which the pointers then point into.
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
      for (std::size_t r = found->first; r < found->second; ++r)
        add(index.descriptors() + r * dim, index.ids()[r]);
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

// Runs `rank` (a query's search and ranking, Status) over the searcher of
// `space`; when the searcher was mapped from its file and the search found
// the file corrupted, says so in `notes`, rebuilds the index from the
// catalog (saving it over the bad file) and runs `rank` again.
template <typename Rank>
Status RetryOnFault(Catalog& cat, const Space& space, bool exact,
                    std::size_t exact_scan_below, std::ostream* notes,
                    PoseIndexCache* cache, Rank rank) {
  Result<std::shared_ptr<const Searcher>> searcher = internal::GetSearcher(
      cat.path(), cat, space, exact, exact_scan_below, notes, cache);
  if (!searcher.ok()) return searcher.status();
  Status ranked = rank(**searcher);
  if (ranked.ok() || ranked.code() != Status::Code::kCorrupt ||
      !(*searcher)->lazily_checked)
    return ranked;
  if (notes) *notes << ranked.message() << "; rebuilding it\n";
  searcher = internal::GetSearcher(cat.path(), cat, space, exact,
                                   exact_scan_below, notes, cache,
                                   /*use_file=*/false);
  if (!searcher.ok()) return searcher.status();
  return rank(**searcher);
}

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
const std::set<std::int64_t>* OnlyOf(const std::optional<Allowed>& allowed) {
  return allowed ? &allowed->ids : nullptr;
}

// The note of a filter whose passing performances have no rows to search.
std::string NothingToSearchNote(const std::string& filter) {
  return "the performances that match " + filter +
         " have no key-frames with pose descriptors";
}

// Runs `rank` over what a query searches: an exact scan of the passing
// performances when a filter keeps few of them, else RetryOnFault's
// searcher.
template <typename Rank>
Status SearchFiltered(Catalog& cat, const Space& space,
                      const std::optional<Allowed>& allowed, bool exact,
                      std::size_t exact_scan_below, std::ostream* notes,
                      PoseIndexCache* cache, Rank rank) {
  if (allowed && allowed->prefilter()) {
    Result<std::shared_ptr<const Searcher>> s =
        PrefilteredSearcher(cat, space, allowed->ids);
    if (!s.ok()) return s.status();
    return rank(**s);
  }
  return RetryOnFault(cat, space, exact, exact_scan_below, notes, cache, rank);
}

}  // namespace

std::string_view PoseFormName(PoseForm form) {
  switch (form) {
    case PoseForm::kContext:
      return "context";
    case PoseForm::kSingle:
      return "single";
    case PoseForm::kV1:
      break;
  }
  return "v1";
}

Result<PoseAnswer> FindPose(const PoseQueryOptions& o) {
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
  KINESPHERE_RETURN_IF_ERROR(CheckN(o.n));
  if (o.match_radius &&
      (!(*o.match_radius >= 0) || !std::isfinite(*o.match_radius)))
    return Status::InvalidArgument("--radius must be a distance >= 0");
  std::unique_ptr<Catalog> owned;
  Result<Catalog*> used = UseCatalog(o.catalog, o.db_path, &owned);
  if (!used.ok()) return used.status();
  Catalog& cat = **used;
  // One snapshot of the catalog for the query pose, the index, the
  // key-frames and the performances, even while an indexer writes.
  Catalog::ReadScope snapshot(cat);
  KINESPHERE_RETURN_IF_ERROR(snapshot.status());

  PoseAnswer answer;
  Result<int> version = ChooseVersion(cat, o.index_cache, &answer.notes);
  if (!version.ok()) return version.status();
  answer.descriptor_version = *version;
  Result<QueryPose> q = o.keyframe ? FromKeyframe(cat, *o.keyframe, *version)
                        : !o.file.empty() ? FromFile(cat, o, *version)
                                          : FromJson(o.pose_json, *version);
  if (!q.ok()) return q.status();
  answer.query = q->what;
  answer.self = q->self;
  answer.form = q->form;
  Space space;
  space.selected = !o.all_extrema;
  space.version = *version;
  space.form = q->form;
  Result<std::optional<Allowed>> allowed =
      FilterFor(cat, o.filter, *version, o.index_cache, &answer);
  if (!allowed.ok()) return allowed.status();
  if (*allowed && (*allowed)->ids.empty()) return answer;
  const std::set<std::int64_t>* only = OnlyOf(*allowed);
  const auto rank = [&](const Searcher& s) -> Status {
    answer.results.clear();
    answer.exact = s.exact;
    answer.index_rebuilt = s.rebuilt;
    answer.searched = static_cast<int>(s.size());
    if (s.size() == 0 && only) {
      answer.notes.push_back(NothingToSearchNote(answer.filter));
      return Status::Ok();
    }
    if (s.size() == 0)
      return Status::NotFound(
          cat.path() + ": the catalog has no " +
          (o.all_extrema ? "raw extrema" : "selected key-frames") +
          " with pose descriptors to search");
    if (static_cast<int>(q->descriptor.size()) != s.dim())
      return Status::InvalidArgument(
          "the query descriptor has " + std::to_string(q->descriptor.size()) +
          " values, the catalog's " + std::to_string(s.dim()));
    PerformanceOf perf_of(cat, s);
    const std::set<std::int64_t> self(q->self.begin(), q->self.end());
    std::vector<std::vector<float>> queries = {q->descriptor};
    if (o.mirror) queries.push_back(Mirror(q->descriptor, q->form));

    // Widen the search until n distinct performances are found (or all
    // key-frames were seen).
    const std::size_t total = s.size();
    std::size_t k = std::min<std::size_t>(
        total, std::max<std::size_t>(100, 20 * static_cast<std::size_t>(o.n)));
    struct Best {
      std::int64_t keyframe = 0;
      double distance = 0;
      bool mirrored = false;
    };
    std::map<std::int64_t, Best> best;  // per performance
    for (;;) {
      best.clear();
      for (std::size_t qi = 0; qi < queries.size(); ++qi) {
        Result<std::vector<Hit>> nn = s.Neighbours(queries[qi], k);
        if (!nn.ok()) return nn.status();
        KINESPHERE_RETURN_IF_ERROR(perf_of.Fill(&*nn));
        for (const Hit& nb : *nn) {
          const std::int64_t perf = nb.performance;
          if (o.exclude_self && self.count(perf)) continue;
          if (only && !only->count(perf)) continue;
          auto it = best.find(perf);
          if (it == best.end() || nb.distance < it->second.distance)
            best[perf] = {nb.keyframe, nb.distance, qi == 1};
        }
      }
      if (static_cast<int>(best.size()) >= o.n || k >= total) break;
      k = std::min(total, k * 4);
    }
    std::vector<std::pair<std::int64_t, Best>> ranked(best.begin(), best.end());
    std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
      return a.second.distance < b.second.distance ||
             (a.second.distance == b.second.distance && a.first < b.first);
    });
    const double far = NothingClose(q->form);
    const double radius = o.match_radius.value_or(DefaultRadius(q->form));
    answer.match_radius = radius;
    answer.far_beyond = far;
    // One result per recording: copies of one content answer once.
    // Copies have the same descriptors, so the same distance: once n results
    // are in, only ties can still be copies.
    std::map<std::string, std::size_t> result_of_hash;
    std::vector<const float*> rows;  // of one result
    std::vector<std::int64_t> row_ids;
    std::optional<Catalog::DescriptorSet> own;
    for (const auto& [perf, b] : ranked) {
      if (static_cast<int>(answer.results.size()) >= o.n &&
          b.distance > answer.results.back().distance + 1e-6)
        break;
      Result<PerformanceRecord> p = cat.GetWithoutCounts(perf);
      if (!p.ok()) return p.status();
      if (auto seen = result_of_hash.find(p->content_hash);
          seen != result_of_hash.end()) {
        answer.results[seen->second].same_recording.push_back(p->path);
        continue;
      }
      if (static_cast<int>(answer.results.size()) >= o.n) continue;
      result_of_hash[p->content_hash] = answer.results.size();
      PoseMatch m;
      m.performance_id = perf;
      m.path = p->path;
      Result<KeyframeRecord> kf = cat.KeyframeWithoutBlobs(b.keyframe);
      if (!kf.ok()) return kf.status();
      m.keyframe_id = b.keyframe;
      m.frame = kf->frame;
      m.time_s = kf->time_s;
      m.distance = b.distance;
      m.mirrored = b.mirrored;
      m.far = b.distance > far;
      // Matches: this performance's key-frames within the radius, exactly
      // (from the searcher's rows, by their sketch, when it knows them,
      // else the catalog's).
      if (const std::vector<std::uint32_t>* which = s.BaseRows(perf);
          which && s.base->sketch.dims() > 0) {
        const float* data = s.base->index.descriptors();
        const std::size_t d = static_cast<std::size_t>(s.dim());
        m.matches = CountWithin(
            which->size(),
            [&](std::size_t i) { return data + (*which)[i] * d; },
            &s.base->sketch, which->data(), queries, s.dim(), radius);
      } else {
        KINESPHERE_RETURN_IF_ERROR(
            RowsOf(cat, space, s, perf, &rows, &row_ids, &own));
        m.matches = CountWithin(
            rows.size(), [&](std::size_t i) { return rows[i]; }, nullptr,
            nullptr, queries, own ? own->dim : s.dim(), radius);
      }
      answer.results.push_back(std::move(m));
    }
    return Status::Ok();
  };
  KINESPHERE_RETURN_IF_ERROR(SearchFiltered(cat, space, *allowed, o.exact,
                                            o.exact_scan_below, o.notes,
                                            o.index_cache, rank));
  return answer;
}

Result<SimilarAnswer> FindSimilar(const SimilarOptions& o) {
  if (o.performance.empty() == o.file.empty())
    return Status::InvalidArgument(
        "give exactly one query: a performance of the catalog (PERF) or "
        "--file F");
  KINESPHERE_RETURN_IF_ERROR(CheckN(o.n));
  std::unique_ptr<Catalog> owned;
  Result<Catalog*> used = UseCatalog(o.catalog, o.db_path, &owned);
  if (!used.ok()) return used.status();
  Catalog& cat = **used;
  Catalog::ReadScope snapshot(cat);
  KINESPHERE_RETURN_IF_ERROR(snapshot.status());

  SimilarAnswer answer;
  Result<int> version = ChooseVersion(cat, o.index_cache, &answer.notes);
  if (!version.ok()) return version.status();
  answer.descriptor_version = *version;
  Space space;
  space.version = *version;
  space.form = FormFor(*version, true);
  answer.form = space.form;

  // The query's selected key-frames: (frame, descriptor).
  std::vector<std::pair<int, std::vector<float>>> query;
  if (!o.performance.empty()) {
    Result<PerformanceRecord> found = cat.FindOne(o.performance);
    if (!found.ok()) return found.status();
    const PerformanceRecord& p = *found;
    answer.query = "performance " + std::to_string(p.id) + " (" + p.path + ")";
    answer.query_id = p.id;
    answer.query_path = p.path;
    if (p.descriptor_note)
      return Status::InvalidArgument(
          answer.query + " has no pose descriptors: " + *p.descriptor_note);
    if (p.descriptor_version != *version)
      return Status::InvalidArgument(
          answer.query + " has version-" +
          std::to_string(p.descriptor_version) +
          " pose descriptors and the catalog is searched with version " +
          std::to_string(*version) + ": re-index it (kinesphere-index " +
          p.path + ")");
    Result<std::vector<KeyframeRecord>> kfs = cat.Keyframes(p.id, true);
    if (!kfs.ok()) return kfs.status();
    for (KeyframeRecord& k : *kfs)
      if (!k.descriptor.empty())
        query.emplace_back(k.frame, std::move(k.descriptor));
    Result<std::vector<std::int64_t>> self =
        SelfOf(cat, p.content_hash, p.path);
    if (!self.ok()) return self.status();
    answer.self = std::move(self).value();
  } else {
    Result<QueryTake> t = ReadQueryTake(o.file, o.unit, o.up);
    if (!t.ok()) return t.status();
    answer.query = o.file;
    Result<SkeletonMap> map = MapSkeleton(t->motion.point_names);
    if (!map.ok()) return map.status().WithContext(o.file);
    const IndexedTake take = BuildTake(t->motion, TakeOptions{});
    for (const KeyframeRecord& k : take.keyframes) {
      if (!k.selected) continue;
      PoseForm form;
      Result<std::vector<float>> d =
          DescribeFrame(t->motion, *map, k.frame, *version, &form);
      if (d.ok() && form == space.form)
        query.emplace_back(k.frame, std::move(d).value());
    }
    Result<std::vector<std::int64_t>> self = SelfOf(cat, t->hash, t->real_path);
    if (!self.ok()) return self.status();
    answer.self = std::move(self).value();
  }
  if (query.empty())
    return Status::InvalidArgument(
        answer.query +
        " has no selected key-frames with pose descriptors to compare (too "
        "short or too still a take, or its key poses lack canonical joints)");
  if (o.max_query_keyframes > 0 &&
      query.size() > static_cast<std::size_t>(o.max_query_keyframes)) {
    const std::size_t m = static_cast<std::size_t>(o.max_query_keyframes);
    std::vector<std::pair<int, std::vector<float>>> sample;
    sample.reserve(m);
    for (std::size_t i = 0; i < m; ++i)
      sample.push_back(std::move(query[i * query.size() / m]));
    answer.notes.push_back(
        "the query's " + std::to_string(query.size()) +
        " key poses were sampled to " + std::to_string(m) +
        ", evenly over its time (a bound on the work of one request; "
        "kinesphere-query similar compares them all)");
    query = std::move(sample);
  }
  answer.query_keyframes = static_cast<int>(query.size());

  Result<std::optional<Allowed>> allowed =
      FilterFor(cat, o.filter, *version, o.index_cache, &answer);
  if (!allowed.ok()) return allowed.status();
  if (*allowed && (*allowed)->ids.empty()) return answer;
  const std::set<std::int64_t>* only = OnlyOf(*allowed);
  const auto rank = [&](const Searcher& s) -> Status {
    answer.results.clear();
    answer.index_rebuilt = s.rebuilt;
    if (s.size() == 0 && only) {
      answer.notes.push_back(NothingToSearchNote(answer.filter));
      return Status::Ok();
    }
    if (s.size() == 0)
      return Status::NotFound(cat.path() +
                              ": the catalog has no selected key-frames with "
                              "pose descriptors to search");
    if (static_cast<int>(query.front().second.size()) != s.dim())
      return Status::InvalidArgument(
          "the query descriptors have " +
          std::to_string(query.front().second.size()) +
          " values, the catalog's " + std::to_string(s.dim()));
    const std::set<std::int64_t> self(answer.self.begin(), answer.self.end());
    PerformanceOf perf_of(cat, s);

    // Votes and candidates: each query key-frame's nearest key-frames outside
    // the query's recording.
    std::map<std::int64_t, int> votes;
    std::map<std::int64_t, double> nearest;  // candidate -> best distance met
    const std::size_t total = s.size();
    for (const auto& [frame, d] : query) {
      std::size_t k = std::min<std::size_t>(
          total, std::max<std::size_t>(64, 4 * static_cast<std::size_t>(o.n)));
      for (;;) {
        Result<std::vector<Hit>> nn = s.Neighbours(d, k);
        if (!nn.ok()) return nn.status();
        KINESPHERE_RETURN_IF_ERROR(perf_of.Fill(&*nn));
        bool voted = false;
        for (const Hit& nb : *nn) {
          const std::int64_t perf = nb.performance;
          if (self.count(perf)) continue;
          if (only && !only->count(perf)) continue;
          if (!voted) {
            ++votes[perf];
            voted = true;
          }
          auto it = nearest.find(perf);
          if (it == nearest.end() || nb.distance < it->second)
            nearest[perf] = nb.distance;
        }
        if (voted || k >= total) break;
        k = std::min(total, k * 4);
      }
    }
    // The exact scan scores every performance; the index the candidates it
    // met, at most the most-voted and nearest max(50, 4n).
    std::vector<std::int64_t> candidates;
    if (s.exact) {
      const std::set<std::int64_t> all = s.Performances();
      for (std::int64_t p : all)
        if (!self.count(p) && (!only || only->count(p)))
          candidates.push_back(p);
    } else {
      for (const auto& [p, d] : nearest) candidates.push_back(p);
      std::sort(candidates.begin(), candidates.end(),
                [&](std::int64_t a, std::int64_t b) {
                  const int va = votes.count(a) ? votes[a] : 0;
                  const int vb = votes.count(b) ? votes[b] : 0;
                  if (va != vb) return va > vb;
                  return nearest[a] < nearest[b];
                });
      const std::size_t keep = std::max<std::size_t>(50, 4 * o.n);
      if (candidates.size() > keep) candidates.resize(keep);
    }
    // Each candidate's rows where they lie (RowsOf), not copied.
    const int dim = s.dim();
    std::vector<SimilarMatch> scored;
    std::vector<const float*> rows;
    std::vector<std::int64_t> ids;
    std::vector<float> fast;
    std::optional<Catalog::DescriptorSet> own;
    for (std::int64_t perf : candidates) {
      KINESPHERE_RETURN_IF_ERROR(
          RowsOf(cat, space, s, perf, &rows, &ids, &own));
      if (ids.empty()) continue;
      SimilarMatch m;
      m.performance_id = perf;
      m.votes = votes.count(perf) ? votes[perf] : 0;
      // Query -> candidate: each query key-frame's nearest (the first of
      // equals); candidate -> query: each row's nearest query key-frame.
      // Row by row, so that each row is read once for all the queries.
      std::vector<double> back;
      std::vector<MatchedKeyframe> best;
      internal::NearestBothWays(rows, ids, query, dim, &fast, &best, &back);
      double forward = 0;
      for (MatchedKeyframe& b : best) {
        forward += b.distance;
        m.matched.push_back(b);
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
    const double far = NothingClose(space.form);
    answer.far_beyond = far;
    // One result per recording: copies of one content answer once.
    std::map<std::string, std::size_t> result_of_hash;
    for (SimilarMatch& m : scored) {
      if (static_cast<int>(answer.results.size()) >= o.n &&
          m.score > answer.results.back().score + 1e-6)
        break;
      Result<PerformanceRecord> p = cat.GetWithoutCounts(m.performance_id);
      if (!p.ok()) return p.status();
      if (auto seen = result_of_hash.find(p->content_hash);
          seen != result_of_hash.end()) {
        answer.results[seen->second].same_recording.push_back(p->path);
        continue;
      }
      if (static_cast<int>(answer.results.size()) >= o.n) continue;
      result_of_hash[p->content_hash] = answer.results.size();
      m.path = p->path;
      m.far = m.score > far;
      for (MatchedKeyframe& mk : m.matched) {
        Result<KeyframeRecord> kf = cat.KeyframeWithoutBlobs(mk.keyframe_id);
        if (!kf.ok()) return kf.status();
        mk.frame = kf->frame;
      }
      answer.results.push_back(std::move(m));
    }
    return Status::Ok();
  };
  KINESPHERE_RETURN_IF_ERROR(SearchFiltered(cat, space, *allowed, o.exact,
                                            o.exact_scan_below, o.notes,
                                            o.index_cache, rank));
  return answer;
}

}  // namespace kinesphere
