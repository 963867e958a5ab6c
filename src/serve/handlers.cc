// kinesphere-serve's routes (serve/handlers.h).
//
//   route                          page / API twin    shared answer
//   /                              ServeArchivePage   AllPerformances,
//                                                     LoadArchive
//   /api/performances              ServeListApi       AllPerformances
//   /performances/#                ServeSummaryPage   SummaryOf
//   /api/performances/#            ServeSummaryApi    SummaryOf
//   /api/performances/#/svg        ServeSummarySvg    SummaryOf
//   /api/performances/#/curve      ServeCurveApi      LoadCurveExport
//   /api/performances/#/motion     ServeMotionApi     EncodeMotion
//   /keyframes/#/similar           ServePosePage      PosesLike
//   /api/keyframes/#/similar       ServePoseApi       PosesLike
//   /performances/#/similar        ServeSimilarPage   PerformancesLike
//   /api/performances/#/similar    ServeSimilarApi    PerformancesLike
//   /performances/#/phrase         ServePhrasePage    PhrasesLike
//   /api/performances/#/phrase     ServePhraseApi     PhrasesLike
//   /compare                       ServeComparePage   ComparisonOf
//   /api/compare                   ServeCompareApi    ComparisonOf
#include "serve/handlers.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "kinesphere/compare.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/query.h"
#include "kinesphere/summary_svg.h"
#include "kinesphere/take.h"
#include "serve/archive.h"
#include "serve/phrase_page.h"
#include "util/json_writer.h"
#include "util/text_output.h"

namespace kinesphere::internal {
namespace {

constexpr const char* kHtml = "text/html; charset=utf-8";
constexpr const char* kJson = "application/json";
constexpr const char* kSvg = "image/svg+xml; charset=utf-8";

// A shared answer, or how it failed (an HTTP status and a message).
template <typename T>
struct Outcome {
  std::optional<T> value;
  int status = 200;
  std::string message;

  Outcome(T v) : value(std::move(v)) {}  // NOLINT: implicit by design
  Outcome(const Status& st) : status(HttpStatusOf(st)), message(st.message()) {}
  Outcome(int s, std::string m) : status(s), message(std::move(m)) {}
  Outcome(Result<T> r) {  // NOLINT
    if (r.ok()) {
      value = std::move(r).value();
    } else {
      status = HttpStatusOf(r.status());
      message = r.status().message();
    }
  }
  bool ok() const { return value.has_value(); }
};

HttpResponse Reply(std::string body, const char* type) {
  HttpResponse r;
  r.content_type = type;
  r.body = std::move(body);
  AddCommonHeaders(&r);
  return r;
}

HttpResponse Fail(const RouteContext& c, const Status& st) {
  return ErrorResponse(c.request, HttpStatusOf(st), st.message());
}
template <typename T>
HttpResponse Fail(const RouteContext& c, const Outcome<T>& o) {
  return ErrorResponse(c.request, o.status, o.message);
}

// ----- The shared answers.

Result<std::vector<PerformanceRecord>> AllPerformances(RouteContext& c) {
  return c.catalog.List();
}

// When a filter keeps nothing of a non-empty archive: a where= KEY or a
// tag= no take has (a typo) is a 400 naming the nearest column and the
// columns there are, as `list --where` says it.
Status FilterColumnsExist(const std::vector<PerformanceRecord>& all,
                          const MetadataFilter& filter) {
  if (filter.empty() || all.empty()) return Status::Ok();
  std::vector<std::string> keys;
  for (const PerformanceRecord& p : all) {
    if (filter.Matches(p.metadata, p.path, p.format)) return Status::Ok();
    for (const auto& [key, value] : p.metadata) keys.push_back(key);
  }
  return CheckFilterColumns(filter, OrderMetadataKeys(std::move(keys)),
                            "where=", "tag=");
}

struct SummaryView {
  PerformanceSummary summary;
  Searchability search;
};

Outcome<SummaryView> SummaryOf(RouteContext& c, bool all) {
  Result<PerformanceRecord> p = c.catalog.Get(c.id);
  if (!p.ok()) return p.status();
  Result<PerformanceSummary> sum = LoadSummary(c.catalog, *p, all);
  if (!sum.ok()) return sum.status();
  Result<std::map<int, int>> versions = c.catalog.DescriptorVersions();
  if (!versions.ok()) return versions.status();
  const int searched = versions->empty() ? 0 : versions->rbegin()->first;
  SummaryView v{std::move(sum).value(), {}};
  v.search = PoseSearchability(v.summary, searched);
  return v;
}

Outcome<PoseQueryOptions> PoseOptionsOf(RouteContext& c) {
  PoseQueryOptions o;
  Result<int> n = IntParam(c.params, "n", 10, 1, c.settings.max_n);
  if (!n.ok()) return n.status();
  Result<MetadataFilter> filter = FilterParam(c.params);
  if (!filter.ok()) return filter.status();
  Result<bool> mirror = BoolParam(c.params, "mirror");
  if (!mirror.ok()) return mirror.status();
  Result<bool> exclude = BoolParam(c.params, "exclude_self");
  if (!exclude.ok()) return exclude.status();
  o.filter = *std::move(filter);
  o.keyframe = c.id;
  o.n = *n;
  o.mirror = *mirror;
  o.exclude_self = *exclude;
  o.catalog = &c.catalog;
  o.index_cache = c.cache;
  return o;
}

// A filter that kept no performance of a search: a 400 when that is
// because no take has its KEY (or tags), as `pose` and `similar` say it.
Status SearchFilterColumnsExist(Catalog& cat, const MetadataFilter& filter,
                                int kept) {
  if (filter.empty() || kept > 0) return Status::Ok();
  Result<std::map<std::int64_t, Metadata>> all = cat.AllMetadata();
  if (!all.ok()) return Status::Ok();  // the answer stands as it is
  std::vector<std::string> keys;
  for (const auto& [id, m] : *all)
    for (const auto& [key, value] : m) keys.push_back(key);
  return CheckFilterColumns(filter, OrderMetadataKeys(std::move(keys)),
                            "where=", "tag=");
}

// A search's answer, or its error; a filter that kept no performance is
// SearchFilterColumnsExist's 400 when no take has the filter's columns.
template <typename Answer, typename Options>
Outcome<Answer> Searched(Result<Answer> a, const Options& o) {
  if (!a.ok()) return a.status();
  if (Status st = SearchFilterColumnsExist(*o.catalog, o.filter,
                                           a->filter_performances);
      !st.ok())
    return st;
  return std::move(a).value();
}

Outcome<PoseAnswer> PosesLike(const PoseQueryOptions& o) {
  return Searched(FindPose(o), o);
}

Outcome<SimilarOptions> SimilarOptionsOf(RouteContext& c) {
  SimilarOptions o;
  Result<int> n = IntParam(c.params, "n", 10, 1, c.settings.max_n);
  if (!n.ok()) return n.status();
  Result<MetadataFilter> filter = FilterParam(c.params);
  if (!filter.ok()) return filter.status();
  // The id as the performance: checked first, so that an unknown one is a
  // 404 (an id FindOne could otherwise read as a path suffix).
  Result<PerformanceRecord> p = c.catalog.GetWithoutCounts(c.id);
  if (!p.ok()) return p.status();
  o.filter = *std::move(filter);
  o.performance = std::to_string(c.id);
  o.n = *n;
  o.max_query_keyframes = c.settings.max_query_keyframes;
  o.catalog = &c.catalog;
  o.index_cache = c.cache;
  return o;
}

Outcome<SimilarAnswer> PerformancesLike(const SimilarOptions& o) {
  return Searched(FindSimilar(o), o);
}

// ?a=ID&b=ID: both, or (the page only) none or one for the form.
struct CompareIds {
  std::int64_t a = 0, b = 0;
  CompareParams params;  // by, sync, offset
};
Outcome<CompareIds> CompareIdsOf(RouteContext& c) {
  CompareIds ids;
  Result<CompareParams> params = CompareParamsOf(c.params);
  if (!params.ok()) return params.status();
  ids.params = *params;
  Result<std::int64_t> a = PerformanceIdParam(c.params, "a");
  if (!a.ok()) return a.status();
  Result<std::int64_t> b = PerformanceIdParam(c.params, "b");
  if (!b.ok()) return b.status();
  ids.a = *a;
  ids.b = *b;
  return ids;
}

Outcome<PerformanceComparison> ComparisonOf(RouteContext& c,
                                            const CompareIds& ids) {
  for (std::int64_t id : {ids.a, ids.b}) {
    Result<PerformanceRecord> p = c.catalog.GetWithoutCounts(id);
    if (!p.ok()) return p.status();
    if (p->frames > c.settings.max_compare_frames)
      return {413, p->path + " has " + std::to_string(p->frames) +
                       " frames; the server compares takes of at most " +
                       std::to_string(c.settings.max_compare_frames) +
                       " frames (reading a take again costs memory in "
                       "proportion): use kinesphere-query compare " +
                       std::to_string(ids.a) + " " + std::to_string(ids.b)};
  }
  return ComparePerformances(c.catalog, std::to_string(ids.a),
                             std::to_string(ids.b), ids.params);
}

// ----- The routes.

HttpResponse ServeArchivePage(RouteContext& c) {
  ArchiveView view;
  view.text = c.params.Value("q");
  if (view.text.size() > kMaxArchiveText)
    return Fail(
        c, Status::InvalidArgument("q must be at most " +
                                   std::to_string(kMaxArchiveText) + " bytes"));
  if (c.params.Has("sort")) view.sort = c.params.Value("sort");
  if (Status st = CheckArchiveSort(view.sort); !st.ok()) return Fail(c, st);
  Result<bool> desc = BoolParam(c.params, "desc");
  if (!desc.ok()) return Fail(c, desc.status());
  view.descending = *desc;
  Result<int> page = IntParam(c.params, "page", 1, 1, 100000000);
  if (!page.ok()) return Fail(c, page.status());
  view.page = *page;
  Result<MetadataFilter> filter = FilterParam(c.params);
  if (!filter.ok()) return Fail(c, filter.status());
  view.filter = *std::move(filter);
  Result<std::vector<PerformanceRecord>> all = AllPerformances(c);
  if (!all.ok()) return Fail(c, all.status());
  if (Status st = FilterColumnsExist(*all, view.filter); !st.ok())
    return Fail(c, st);
  Result<ArchiveRows> rows =
      LoadArchive(c.catalog, std::move(all).value(), view);
  if (!rows.ok()) return Fail(c, rows.status());
  return Reply(ArchivePage(c.page, c.settings.db_name, *rows, view), kHtml);
}

HttpResponse ServeListApi(RouteContext& c) {
  Result<MetadataFilter> filter = FilterParam(c.params);
  if (!filter.ok()) return Fail(c, filter.status());
  Result<std::vector<PerformanceRecord>> all = AllPerformances(c);
  if (!all.ok()) return Fail(c, all.status());
  if (Status st = FilterColumnsExist(*all, *filter); !st.ok())
    return Fail(c, st);
  return Reply(ListJson(*all, *filter), kJson);
}

// ?max=N figures: 0 all, at most the server's cap either way (a picture
// of every key-frame of a long take is hundreds of megabytes).
Result<Figures> FiguresParam(const RouteContext& c) {
  Result<int> max =
      IntParam(c.params, "max", kDefaultSummaryMaxKeyframes, 0,
               std::max(c.settings.max_figures, kDefaultSummaryMaxKeyframes));
  if (!max.ok()) return max.status();
  Figures f;
  f.cap = c.settings.max_figures;
  f.asked = *max;
  f.drawn = *max == 0 ? f.cap : std::min(*max, f.cap);
  return f;
}

// Whether the player is offered for `p`: its file read when last indexed,
// and it is short enough to be read whole.
bool Playable(const RouteContext& c, const PerformanceRecord& p) {
  return !p.unreadable() && p.frames > 0 &&
         p.frames <= c.settings.max_compare_frames;
}
// The ?fps= the player asks for `p`: 0 (the take's own rate) when its
// motion fits the budget, else a lower rate that does (hulls of up to 16
// vertices counted).
int PlayerFps(const RouteContext& c, const PerformanceRecord& p) {
  const int points = std::max(p.points, kCanonicalJointCount);
  const std::size_t full = MotionBytesAtLeast(p.frames, points, 0) +
                           4 * 16 * static_cast<std::size_t>(p.frames);
  if (full <= c.settings.max_motion_bytes) return 0;
  return std::max(1,
                  static_cast<int>(p.fps * c.settings.max_motion_bytes / full));
}

HttpResponse ServeSummaryPage(RouteContext& c) {
  Result<Figures> f = FiguresParam(c);
  if (!f.ok()) return Fail(c, f.status());
  Outcome<SummaryView> v = SummaryOf(c, false);
  if (!v.ok()) return Fail(c, v);
  // An unreadable take has no curve to draw (its key-frames were dropped).
  const std::string svg = v.value->summary.performance.unreadable()
                              ? std::string()
                              : SummarySvg(v.value->summary, f->drawn);
  f->drawn =
      std::min(f->drawn, v.value->summary.performance.selected_keyframes);
  const PerformanceRecord& p = v.value->summary.performance;
  PlayerView player;
  player.shown = Playable(c, p);
  player.fps = PlayerFps(c, p);
  return Reply(PerformancePage(c.page, v.value->summary, v.value->search, svg,
                               *f, player),
               kHtml);
}

HttpResponse ServeSummaryApi(RouteContext& c) {
  Result<bool> all = BoolParam(c.params, "all");
  if (!all.ok()) return Fail(c, all.status());
  Outcome<SummaryView> v = SummaryOf(c, *all);
  if (!v.ok()) return Fail(c, v);
  return Reply(SummaryJson(v.value->summary), kJson);
}

HttpResponse ServeSummarySvg(RouteContext& c) {
  Result<Figures> f = FiguresParam(c);
  if (!f.ok()) return Fail(c, f.status());
  Result<bool> all = BoolParam(c.params, "all");
  if (!all.ok()) return Fail(c, all.status());
  Outcome<SummaryView> v = SummaryOf(c, *all);
  if (!v.ok()) return Fail(c, v);
  const PerformanceRecord& p = v.value->summary.performance;
  if (p.unreadable())  // as `summary --svg` says it
    return Fail(c, Status::NotFound(
                       "performance " + std::to_string(p.id) +
                       " has no picture: its file no longer reads (since " +
                       p.unreadable_since + ": " + p.unreadable_reason +
                       "), so its curve and key-frames were dropped; "
                       "restore or fix the file and re-run kinesphere-index"));
  return Reply(SummarySvg(v.value->summary, f->drawn), kSvg);
}

// The take's curve, frame by frame: `kinesphere-query curve ID --format
// json` byte for byte. Its size grows with the take (about 60 bytes a
// frame): at most max_curve_frames frames.
HttpResponse ServeCurveApi(RouteContext& c) {
  Result<PerformanceRecord> p = c.catalog.GetWithoutCounts(c.id);
  if (!p.ok()) return Fail(c, p.status());
  if (p->frames > c.settings.max_curve_frames)
    return ErrorResponse(c.request, 413,
                         p->path + " has " + std::to_string(p->frames) +
                             " frames; the server exports curves of at most " +
                             std::to_string(c.settings.max_curve_frames) +
                             " frames: use kinesphere-query curve " +
                             std::to_string(c.id) + " --format json");
  Result<CurveExport> curve = LoadCurveExport(c.catalog, *p);
  if (!curve.ok()) return Fail(c, curve.status());
  return Reply(CurveJson(*curve), kJson);
}

// The take's body for the player (serve/motion_data.h): read from its
// file (a gone or changed file is said; the page's key-frame figures come
// from the catalog and still show), at ?fps= (default the take's), the
// canonical body or ?points=file the file's own points; cached.
HttpResponse ServeMotionApi(RouteContext& c) {
  Result<int> fps = IntParam(c.params, "fps", 0, 1, 100000);
  if (!fps.ok()) return Fail(c, fps.status());
  Result<double> from = SecondsParam(c.params, "from", 0);
  if (!from.ok()) return Fail(c, from.status());
  Result<double> to = SecondsParam(c.params, "to", -1);
  if (!to.ok()) return Fail(c, to.status());
  const std::string points = c.params.Value("points");
  if (!points.empty() && points != "body" && points != "file")
    return Fail(c, Status::InvalidArgument(
                       "points must be body (the canonical body, the "
                       "default) or file (the file's own points)"));
  Result<PerformanceRecord> p = c.catalog.GetWithoutCounts(c.id);
  if (!p.ok()) return Fail(c, p.status());
  if (p->unreadable())
    return ErrorResponse(c.request, 404,
                         p->path + ": the file no longer reads (since " +
                             p->unreadable_since + ": " + p->unreadable_reason +
                             "), so its motion cannot be played");
  MotionRequest r;
  r.fps = *fps;
  r.file_points = points == "file";
  r.from_s = *from;
  r.to_s = *to;
  const MotionSampling at = SamplingOf(p->frames, p->fps, r);
  if (at.samples <= 0)
    return Fail(
        c, Status::InvalidArgument("from and to leave no frame of the take (" +
                                   std::to_string(p->frames) + " frames at " +
                                   FpsText(p->fps) + " fps)"));
  const int sent = std::max(p->points, kCanonicalJointCount);
  const std::size_t least = MotionBytesAtLeast(at.samples, sent, 0);
  if (p->frames > c.settings.max_compare_frames ||
      least > c.settings.max_motion_bytes)
    return ErrorResponse(
        c.request, 413,
        p->path + " has " + std::to_string(p->frames) +
            " frames; the server plays takes of at most " +
            std::to_string(c.settings.max_compare_frames) +
            " frames (it reads the whole file) and sends at most " +
            std::to_string(c.settings.max_motion_bytes) +
            " bytes of motion (ask a lower ?fps=)");
  const std::string key =
      p->path + '\n' + p->content_hash + '\n' + p->unit + p->unit_source +
      p->up + p->up_source + '\n' + std::to_string(at.rate) + points + '\n' +
      std::to_string(at.first) + '+' + std::to_string(at.samples);
  std::shared_ptr<const std::string> bytes = c.motion_cache->Get(key);
  // A cached answer is the file's only while the file is there (one stat);
  // a changed file is a new key (its content hash, at the next index).
  std::error_code ec;
  if (bytes != nullptr && !std::filesystem::exists(p->path, ec))
    bytes = nullptr;
  if (bytes == nullptr) {
    Result<VolumeCurve> curve = c.catalog.Curve(p->id);
    if (!curve.ok()) return Fail(c, curve.status());
    Result<TakeFiles> files = RereadTakeFiles(*p);
    Result<std::string> enc =
        files.ok() ? EncodeTakeMotion(*p, *files, curve->volume_l, r,
                                      c.settings.max_motion_bytes)
                   : Result<std::string>(files.status());
    if (!files.ok() ||
        (!enc.ok() && enc.status().code() != Status::Code::kInvalidArgument))
      return ErrorResponse(
          c.request, enc.status().code() == Status::Code::kNotFound ? 404 : 409,
          enc.status().message() +
              "; the key-frame figures on the performance's page are kept "
              "in the catalog and still show");
    if (!enc.ok())
      return ErrorResponse(
          c.request, 413,
          p->path + ": " + enc.status().message() + " (ask a lower ?fps=)");
    bytes = std::make_shared<const std::string>(std::move(enc).value());
    c.motion_cache->Put(key, bytes);
  }
  HttpResponse res = Reply(std::string(), "application/octet-stream");
  res.shared_body = std::move(bytes);
  return res;
}

HttpResponse ServePosePage(RouteContext& c) {
  Outcome<PoseQueryOptions> o = PoseOptionsOf(c);
  if (!o.ok()) return Fail(c, o);
  Outcome<PoseAnswer> a = PosesLike(*o.value);
  if (!a.ok()) return Fail(c, a);
  if (c.settings.after_pose_search) c.settings.after_pose_search();
  // In the same snapshot as the search: every id it returned is there.
  Result<KeyframeRecord> q = c.catalog.KeyframeWithoutBlobs(c.id);
  if (!q.ok()) return Fail(c, q.status());
  Result<PerformanceRecord> qp = c.catalog.GetWithoutCounts(q->performance_id);
  if (!qp.ok()) return Fail(c, qp.status());
  Result<std::string> qsvg = KeyframeFigureSvg(c.catalog, c.id);
  if (!qsvg.ok()) return Fail(c, qsvg.status());
  std::vector<PoseResultView> results;
  for (const PoseMatch& m : a.value->results) {
    Result<std::string> fig = KeyframeFigureSvg(c.catalog, m.keyframe_id);
    if (!fig.ok()) return Fail(c, fig.status());
    results.push_back({m, *fig});
  }
  return Reply(KeyframeSimilarPage(c.page, *q, *qp, *qsvg, *a.value, results,
                                   *o.value, c.settings.max_n),
               kHtml);
}

HttpResponse ServePoseApi(RouteContext& c) {
  Outcome<PoseQueryOptions> o = PoseOptionsOf(c);
  if (!o.ok()) return Fail(c, o);
  Outcome<PoseAnswer> a = PosesLike(*o.value);
  if (!a.ok()) return Fail(c, a);
  return Reply(PoseAnswerJson(*a.value, *o.value), kJson);
}

HttpResponse ServeSimilarPage(RouteContext& c) {
  Outcome<SimilarOptions> o = SimilarOptionsOf(c);
  if (!o.ok()) return Fail(c, o);
  Outcome<SimilarAnswer> a = PerformancesLike(*o.value);
  if (!a.ok()) return Fail(c, a);
  return Reply(
      PerformanceSimilarPage(c.page, *a.value, *o.value, c.settings.max_n),
      kHtml);
}

HttpResponse ServeSimilarApi(RouteContext& c) {
  Outcome<SimilarOptions> o = SimilarOptionsOf(c);
  if (!o.ok()) return Fail(c, o);
  Outcome<SimilarAnswer> a = PerformancesLike(*o.value);
  if (!a.ok()) return Fail(c, a);
  return Reply(SimilarAnswerJson(*a.value, *o.value), kJson);
}

Outcome<PhraseOptions> PhraseOptionsOf(RouteContext& c) {
  PhraseOptions o;
  Result<int> n = IntParam(c.params, "n", 10, 1, c.settings.max_n);
  if (!n.ok()) return n.status();
  Result<MetadataFilter> filter = FilterParam(c.params);
  if (!filter.ok()) return filter.status();
  Result<bool> exclude = BoolParam(c.params, "exclude_self");
  if (!exclude.ok()) return exclude.status();
  Result<std::optional<double>> from = SecondsParam(c.params, "from");
  if (!from.ok()) return from.status();
  Result<std::optional<double>> to = SecondsParam(c.params, "to");
  if (!to.ok()) return to.status();
  // Checked first, so that an unknown id is a 404 (as similar's).
  Result<PerformanceRecord> p = c.catalog.GetWithoutCounts(c.id);
  if (!p.ok()) return p.status();
  o.filter = *std::move(filter);
  o.performance = std::to_string(c.id);
  o.from_s = *from;
  o.to_s = *to;
  o.n = *n;
  o.exclude_self = *exclude;
  o.catalog = &c.catalog;
  o.index_cache = c.cache;
  return o;
}

Outcome<PhraseAnswer> PhrasesLike(const PhraseOptions& o) {
  return Searched(FindPhrase(o), o);
}

HttpResponse ServePhrasePage(RouteContext& c) {
  Outcome<PhraseOptions> o = PhraseOptionsOf(c);
  if (!o.ok()) return Fail(c, o);
  Result<PerformanceRecord> q = c.catalog.GetWithoutCounts(c.id);
  if (!q.ok()) return Fail(c, q.status());
  const double duration = q->fps > 0 ? q->frames / q->fps : 0;
  if (!o.value->from_s && !o.value->to_s)  // the form alone
    return Reply(PhrasePage(c.page, q->id, q->path, duration, nullptr, *o.value,
                            PhraseResultView{}, {}, c.settings.max_n),
                 kHtml);
  Outcome<PhraseAnswer> a = PhrasesLike(*o.value);
  if (!a.ok()) return Fail(c, a);
  // Each take's curve about its match (and the query's about its window),
  // in the search's snapshot.
  constexpr double kPadS = 1.0;
  const auto slice = [&](std::int64_t id, double fps, double from,
                         double to) -> Result<CurveSlice> {
    Result<VolumeCurve> curve = c.catalog.Curve(id);
    if (!curve.ok()) return curve.status();
    return SliceOf(curve->volume_l, fps, from, to, kPadS);
  };
  // ... and the figure of its selected key-frame nearest the middle.
  const auto view = [&](std::int64_t id, double fps, double from,
                        double to) -> Result<PhraseResultView> {
    PhraseResultView v;
    Result<CurveSlice> curve = slice(id, fps, from, to);
    if (!curve.ok()) return curve.status();
    v.curve = std::move(curve).value();
    Result<std::vector<KeyframeRecord>> kfs = c.catalog.Keyframes(id, true);
    if (!kfs.ok()) return kfs.status();
    const double mid = (from + to) / 2;
    const KeyframeRecord* best = nullptr;
    for (const KeyframeRecord& k : *kfs)
      if (k.time_s >= from && k.time_s < to &&
          (!best || std::abs(k.time_s - mid) < std::abs(best->time_s - mid)))
        best = &k;
    if (best) {
      Result<std::string> fig = KeyframeFigureSvg(c.catalog, best->id);
      if (!fig.ok()) return fig.status();
      v.figure_svg = std::move(fig).value();
      v.figure_time_s = best->time_s;
    }
    return v;
  };
  const PhraseAnswer& ans = *a.value;
  Result<PhraseResultView> qv =
      view(q->id, q->fps, ans.rows_from_s, ans.rows_to_s);
  if (!qv.ok()) return Fail(c, qv.status());
  std::vector<PhraseResultView> results;
  for (const PhraseMatch& m : ans.results) {
    Result<PhraseResultView> mv =
        view(m.performance_id, m.fps, m.from_s, m.to_s);
    if (!mv.ok()) return Fail(c, mv.status());
    mv->match = m;
    results.push_back(std::move(mv).value());
  }
  return Reply(PhrasePage(c.page, q->id, q->path, duration, &ans, *o.value, *qv,
                          results, c.settings.max_n),
               kHtml);
}

HttpResponse ServePhraseApi(RouteContext& c) {
  Outcome<PhraseOptions> o = PhraseOptionsOf(c);
  if (!o.ok()) return Fail(c, o);
  Outcome<PhraseAnswer> a = PhrasesLike(*o.value);
  if (!a.ok()) return Fail(c, a);
  return Reply(PhraseAnswerJson(*a.value, *o.value), kJson);
}

HttpResponse ServeComparePage(RouteContext& c) {
  Outcome<CompareIds> ids = CompareIdsOf(c);
  if (!ids.ok()) return Fail(c, ids);
  if (ids.value->a == 0 || ids.value->b == 0) {
    // The form: every take that reads (those without pose descriptors
    // are compared by their volume curves).
    Result<std::vector<PerformanceRecord>> all = AllPerformances(c);
    if (!all.ok()) return Fail(c, all.status());
    std::vector<PerformanceRecord> comparable;
    for (PerformanceRecord& p : *all)
      if (!p.unreadable()) comparable.push_back(std::move(p));
    return Reply(CompareFormPage(c.page, comparable, ids.value->a), kHtml);
  }
  Outcome<PerformanceComparison> pc = ComparisonOf(c, *ids.value);
  if (!pc.ok()) return Fail(c, pc);
  ComparePlayerView player;
  player.shown = Playable(c, pc.value->a) && Playable(c, pc.value->b);
  player.fps_a = PlayerFps(c, pc.value->a);
  player.fps_b = PlayerFps(c, pc.value->b);
  return Reply(ComparePage(c.page, *pc.value, CompareSvg(*pc.value), player),
               kHtml);
}

HttpResponse ServeCompareApi(RouteContext& c) {
  Outcome<CompareIds> ids = CompareIdsOf(c);
  if (!ids.ok()) return Fail(c, ids);
  if (ids.value->a == 0 || ids.value->b == 0)
    return Fail(c, Status::InvalidArgument("give a=ID and b=ID"));
  Outcome<PerformanceComparison> pc = ComparisonOf(c, *ids.value);
  if (!pc.ok()) return Fail(c, pc);
  return Reply(CompareAnswerJson(*pc.value), kJson);
}

constexpr Route kRoutes[] = {
    {"/", nullptr, "q sort desc where tag page", Work::kCheap,
     &ServeArchivePage},
    {"/api/performances", nullptr, "where tag", Work::kCheap, &ServeListApi},
    {"/performances/#", "performance", "max", Work::kCheap, &ServeSummaryPage},
    {"/api/performances/#", "performance", "all", Work::kCheap,
     &ServeSummaryApi},
    {"/api/performances/#/svg", "performance", "max all", Work::kCheap,
     &ServeSummarySvg},
    {"/api/performances/#/curve", "performance", "", Work::kCheap,
     &ServeCurveApi},
    {"/api/performances/#/motion", "performance", "fps points from to",
     Work::kHeavy, &ServeMotionApi},
    {"/keyframes/#/similar", "key-frame", "n mirror exclude_self where tag",
     Work::kCheap, &ServePosePage},
    {"/api/keyframes/#/similar", "key-frame", "n mirror exclude_self where tag",
     Work::kCheap, &ServePoseApi},
    {"/performances/#/similar", "performance", "n where tag", Work::kHeavy,
     &ServeSimilarPage},
    {"/api/performances/#/similar", "performance", "n where tag", Work::kHeavy,
     &ServeSimilarApi},
    {"/performances/#/phrase", "performance",
     "from to n exclude_self where tag", Work::kHeavy, &ServePhrasePage},
    {"/api/performances/#/phrase", "performance",
     "from to n exclude_self where tag", Work::kHeavy, &ServePhraseApi},
    {"/compare", nullptr, "a b by sync offset", Work::kHeavy,
     &ServeComparePage},
    {"/api/compare", nullptr, "a b by sync offset", Work::kHeavy,
     &ServeCompareApi},
};

// Whether `path` has the segments of `pattern` ('#': 1 to 20 digits).
bool Matches(std::string_view pattern, std::string_view path,
             std::string_view* id) {
  std::size_t i = 0, j = 0;
  while (i < pattern.size() && j < path.size()) {
    if (pattern[i] == '#') {
      const std::size_t start = j;
      while (j < path.size() && path[j] >= '0' && path[j] <= '9') ++j;
      if (j == start || j - start > 20) return false;
      *id = path.substr(start, j - start);
      ++i;
      continue;
    }
    if (pattern[i] != path[j]) return false;
    ++i;
    ++j;
  }
  return i == pattern.size() && j == path.size();
}

}  // namespace

const Route* FindRoute(std::string_view path, std::string_view* id) {
  for (const Route& r : kRoutes) {
    std::string_view digits;
    if (Matches(r.pattern, path, &digits)) {
      *id = digits;
      return &r;
    }
  }
  return nullptr;
}

bool IsApiPath(std::string_view path) { return path.rfind("/api/", 0) == 0; }

int HttpStatusOf(const Status& st) {
  switch (st.code()) {
    case Status::Code::kNotFound:
      return 404;
    case Status::Code::kInvalidArgument:
      return 400;
    default:
      return 500;
  }
}

void AddCommonHeaders(HttpResponse* r) {
  r->headers.emplace_back("X-Content-Type-Options", "nosniff");
  r->headers.emplace_back("Cache-Control", "no-store");
  r->headers.emplace_back("Referrer-Policy", "no-referrer");
  // No script runs on these pages but the server's own files (no inline
  // script, whatever a string in them says; src/serve/static/), which may
  // fetch from the server only; no injected <base> or form can send them
  // elsewhere.
  r->headers.emplace_back(
      "Content-Security-Policy",
      "default-src 'none'; script-src 'self'; connect-src 'self'; "
      "style-src 'unsafe-inline'; img-src 'self'; form-action 'self'; "
      "frame-ancestors 'none'; base-uri 'none'");
}

HttpResponse ErrorResponse(const HttpRequest& req, int status,
                           const std::string& message) {
  HttpResponse r;
  r.status = status;
  if (IsApiPath(req.path)) {
    JsonWriter j;
    j.BeginObject().Key("error").String(message).Key("status").Int(status);
    j.EndObject();
    r.content_type = kJson;
    r.body = j.Take();
  } else {
    r.content_type = kHtml;
    r.body = ErrorPage(PageContext{RootOf(req.path)}, status, message);
  }
  AddCommonHeaders(&r);
  return r;
}

Searchability PoseSearchability(const PerformanceSummary& s,
                                int searched_version) {
  Searchability out;
  const PerformanceRecord& p = s.performance;
  if (p.unreadable()) {
    out.searchable = false;
    out.why = "Its file no longer reads (since " + p.unreadable_since +
              "), so what was indexed from it is set aside until it reads "
              "again: restore or fix the file and run kinesphere-index.";
    out.detail = p.unreadable_reason;
    return out;
  }
  if (s.no_descriptors) {
    out.searchable = false;
    const std::string& note = *s.no_descriptors;
    out.detail = note;
    if (note.rfind("cannot map the points onto the canonical body", 0) == 0) {
      out.why =
          "Kinesphere did not recognise a human body among its points: "
          "searching and comparing poses needs the joints of a body "
          "(pelvis, chest, neck, head, shoulders, elbows, wrists, hips, "
          "knees, ankles and toes), named as a skeleton's joints or as "
          "markers of a known set (Plug-in Gait, Motion Analysis, ISB, Xsens "
          "MVN, ART).";
    } else if (note.find("markers missing") != std::string::npos) {
      out.why =
          "At every key-frame some of the body's markers are missing, so no "
          "key pose could be measured.";
    } else if (note == "the take has no key-frames") {
      out.why =
          "The take has no key-frames: its volume never rises and falls "
          "enough (too short, or too still).";
      out.detail.clear();
    } else {
      out.why = "None of its key poses could be measured.";
    }
    return out;
  }
  if (searched_version != 0 && p.descriptor_version != searched_version) {
    out.searchable = false;
    out.why = "It was indexed with an older pose description (version " +
              std::to_string(p.descriptor_version) +
              ") than the archive is searched with (version " +
              std::to_string(searched_version) +
              "): index it again (kinesphere-index " + p.path +
              ") to search its poses.";
  }
  return out;
}

}  // namespace kinesphere::internal
