// kinesphere-serve's HTTP server (include/kinesphere/serve.h).
#include <httplib.h>
#include <netinet/tcp.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/compare.h"
#include "kinesphere/metadata.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"
#include "kinesphere/serve.h"
#include "kinesphere/summary_svg.h"
#include "serve/pages.h"

namespace kinesphere {

struct Server::Impl {
  ServeOptions o;
  httplib::Server http;
  std::thread thread;
  int port = 0;
  PoseIndexCache cache;
  std::mutex pool_mu;
  std::vector<std::unique_ptr<Catalog>> pool;  // idle connections
  std::mutex stop_mu;
  bool stopped = false;
  std::atomic<bool> finished{false};  // the accept loop has returned

  void Routes();
};

namespace {

// A read-only connection borrowed from the pool for one request.
class Lease {
 public:
  explicit Lease(Server::Impl* s) : s_(s) {}
  ~Lease() {
    if (!c_) return;
    std::lock_guard<std::mutex> lock(s_->pool_mu);
    s_->pool.push_back(std::move(c_));
  }
  Status Open() {
    {
      std::lock_guard<std::mutex> lock(s_->pool_mu);
      if (!s_->pool.empty()) {
        c_ = std::move(s_->pool.back());
        s_->pool.pop_back();
        return Status::Ok();
      }
    }
    Result<std::unique_ptr<Catalog>> c =
        Catalog::Open(s_->o.db_path, /*create=*/false);
    if (!c.ok()) return c.status();
    c_ = std::move(c).value();
    return Status::Ok();
  }
  Catalog& operator*() { return *c_; }
  Catalog* get() { return c_.get(); }

 private:
  Server::Impl* s_;
  std::unique_ptr<Catalog> c_;
};

int HttpStatus(const Status& st) {
  switch (st.code()) {
    case Status::Code::kNotFound:
      return 404;
    case Status::Code::kInvalidArgument:
      return 400;
    default:
      return 500;
  }
}

bool IsApi(const httplib::Request& r) { return r.path.rfind("/api/", 0) == 0; }

void SetCommonHeaders(httplib::Response& res) {
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Cache-Control", "no-store");
  // No script runs on these pages, whatever a string in them says.
  res.set_header("Content-Security-Policy",
                 "default-src 'none'; style-src 'unsafe-inline'; img-src "
                 "'self'; form-action 'self'; frame-ancestors 'none'");
}

void Fail(const httplib::Request& req, httplib::Response& res, int status,
          const std::string& message) {
  res.status = status;
  SetCommonHeaders(res);
  if (IsApi(req)) {
    std::string j = "{\"error\": \"";
    for (unsigned char c : message) {
      if (c == '"' || c == '\\') {
        j += '\\';
        j += static_cast<char>(c);
      } else if (c < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", c);
        j += buf;
      } else {
        j += static_cast<char>(c);
      }
    }
    j += "\", \"status\": " + std::to_string(status) + "}\n";
    res.set_content(j, "application/json");
  } else {
    res.set_content(internal::ErrorPage(status, message),
                    "text/html; charset=utf-8");
  }
}

void Fail(const httplib::Request& req, httplib::Response& res,
          const Status& st) {
  Fail(req, res, HttpStatus(st), st.message());
}

void Send(httplib::Response& res, const std::string& body, const char* type) {
  SetCommonHeaders(res);
  res.set_content(body, type);
}

constexpr const char* kHtml = "text/html; charset=utf-8";
constexpr const char* kJson = "application/json";
// The request's size and URL length are capped already; this bounds the
// work of one filter too.
constexpr std::size_t kMaxFilterTerms = 32;

// The id in the URL (the route admits digits only); an id too large for
// the catalog names nothing.
Result<std::int64_t> IdOf(const httplib::Request& req, const char* what) {
  const std::string& m = req.matches[1];
  std::int64_t id = 0;
  const auto [end, ec] = std::from_chars(m.data(), m.data() + m.size(), id);
  if (ec != std::errc() || end != m.data() + m.size())
    return Status::NotFound(std::string("no ") + what + " with id " + m);
  return id;
}

// ?name=N, whole, in [lo, hi]; absent or empty: `def`.
Result<int> IntParam(const httplib::Request& req, const char* name, int def,
                     int lo, int hi) {
  if (!req.has_param(name)) return def;
  const std::string v = req.get_param_value(name);
  if (v.empty()) return def;
  int n = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), n);
  if (ec != std::errc() || end != v.data() + v.size() || n < lo || n > hi)
    return Status::InvalidArgument(
        std::string(name) + " must be a whole number from " +
        std::to_string(lo) + " to " + std::to_string(hi));
  return n;
}

// ?name=1|0|true|false|on|off|yes|no; absent: false.
Result<bool> BoolParam(const httplib::Request& req, const char* name) {
  if (!req.has_param(name)) return false;
  const std::string v = req.get_param_value(name);
  if (v == "1" || v == "true" || v == "on" || v == "yes") return true;
  if (v.empty() || v == "0" || v == "false" || v == "off" || v == "no")
    return false;
  return Status::InvalidArgument(std::string(name) +
                                 " must be 1 or 0 (true or false)");
}

// Every value of query parameter `name`, in order, as typed: the value is
// all after the first '=' (cpp-httplib's own parsing keeps only the last
// '='-separated piece, so "where=style=Noh" would lose "style").
std::vector<std::string> RawParams(const httplib::Request& req,
                                   const std::string& name) {
  std::vector<std::string> values;
  const std::size_t q = req.target.find('?');
  if (q == std::string::npos) return values;
  const std::string query = req.target.substr(q + 1);
  std::size_t at = 0;
  while (at <= query.size()) {
    std::size_t end = query.find('&', at);
    if (end == std::string::npos) end = query.size();
    const std::string piece = query.substr(at, end - at);
    const std::size_t eq = piece.find('=');
    if (httplib::detail::decode_url(piece.substr(0, eq), true) == name)
      values.push_back(
          eq == std::string::npos
              ? std::string()
              : httplib::detail::decode_url(piece.substr(eq + 1), true));
    at = end + 1;
  }
  return values;
}

// ?where=KEY=VALUE|KEY~TEXT and ?tag=TAG, each repeatable, all must hold:
// the CLI's --where and --tag.
Result<MetadataFilter> FilterParam(const httplib::Request& req) {
  const std::vector<std::string> where = RawParams(req, "where");
  const std::vector<std::string> tags = RawParams(req, "tag");
  if (where.size() + tags.size() > kMaxFilterTerms)
    return Status::InvalidArgument(
        "at most " + std::to_string(kMaxFilterTerms) + " where and tag terms");
  return MakeFilter(where, tags);
}

// Runs `body` with a connection; turns a non-OK Status into the error
// response.
template <typename F>
void WithCatalog(Server::Impl* s, const httplib::Request& req,
                 httplib::Response& res, F body) {
  Lease cat(s);
  Status st = cat.Open();
  if (st.ok()) st = body(*cat);
  if (!st.ok()) Fail(req, res, st);
}

std::string BaseName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

void Server::Impl::Routes() {
  Impl* s = this;
  const int max_n = o.max_n;

  http.set_pre_routing_handler(
      [s](const httplib::Request& req, httplib::Response& res) {
        if (req.method != "GET" && req.method != "HEAD") {
          Fail(req, res, 405, "only GET and HEAD are served");
          res.set_header("Allow", "GET, HEAD");
          return httplib::Server::HandlerResponse::Handled;
        }
        if (req.target.size() > s->o.max_url_bytes) {
          Fail(req, res, 414,
               "the URL is longer than " + std::to_string(s->o.max_url_bytes) +
                   " bytes");
          return httplib::Server::HandlerResponse::Handled;
        }
        if (req.body.size() > s->o.max_body_bytes) {
          Fail(req, res, 413, "a request body is not expected");
          return httplib::Server::HandlerResponse::Handled;
        }
        return httplib::Server::HandlerResponse::Unhandled;
      });

  // ----- Pages.
  http.Get("/", [s](const httplib::Request& req, httplib::Response& res) {
    internal::ArchiveView view;
    view.filter = req.get_param_value("q");
    if (view.filter.size() > 200) {
      Fail(req, res, 400, "q must be at most 200 bytes");
      return;
    }
    if (req.has_param("sort")) view.sort = req.get_param_value("sort");
    static const char* kSorts[] = {"id",  "path",     "format",   "frames",
                                   "fps", "duration", "keyframes"};
    // meta.KEY sorts by a metadata column.
    const bool by_metadata = view.sort.rfind("meta.", 0) == 0 &&
                             view.sort.size() > 5 && view.sort.size() <= 64;
    if (!by_metadata && std::find(std::begin(kSorts), std::end(kSorts),
                                  view.sort) == std::end(kSorts)) {
      Fail(req, res, 400,
           "sort must be one of id, path, format, frames, fps, duration, "
           "keyframes, or meta.KEY for a metadata column");
      return;
    }
    Result<bool> desc = BoolParam(req, "desc");
    if (!desc.ok()) return Fail(req, res, desc.status());
    view.descending = *desc;
    WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
      Result<std::vector<PerformanceRecord>> list = cat.List();
      if (!list.ok()) return list.status();
      Send(res, internal::ArchivePage(BaseName(s->o.db_path), *list, view),
           kHtml);
      return Status::Ok();
    });
  });

  const auto summary_of = [](Catalog& cat, std::int64_t id,
                             bool all) -> Result<PerformanceSummary> {
    Catalog::ReadScope snap(cat);
    KINESPHERE_RETURN_IF_ERROR(snap.status());
    Result<PerformanceRecord> p = cat.Get(id);
    if (!p.ok()) return p.status();
    return LoadSummary(cat, *p, all);
  };

  http.Get(R"(/performances/(\d{1,20}))", [s, summary_of](
                                              const httplib::Request& req,
                                              httplib::Response& res) {
    Result<std::int64_t> id = IdOf(req, "performance");
    if (!id.ok()) return Fail(req, res, id.status());
    Result<int> max =
        IntParam(req, "max", kDefaultSummaryMaxKeyframes, 0, 1000);
    if (!max.ok()) return Fail(req, res, max.status());
    WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
      Result<PerformanceSummary> sum = summary_of(cat, *id, false);
      if (!sum.ok()) return sum.status();
      Send(res, internal::PerformancePage(*sum, SummarySvg(*sum, *max), *max),
           kHtml);
      return Status::Ok();
    });
  });

  const auto pose_options = [s, max_n](const httplib::Request& req,
                                       std::int64_t id,
                                       PoseQueryOptions* o) -> Status {
    Result<int> n = IntParam(req, "n", 10, 1, max_n);
    if (!n.ok()) return n.status();
    Result<MetadataFilter> filter = FilterParam(req);
    if (!filter.ok()) return filter.status();
    o->filter = *std::move(filter);
    Result<bool> mirror = BoolParam(req, "mirror");
    if (!mirror.ok()) return mirror.status();
    Result<bool> exclude = BoolParam(req, "exclude_self");
    if (!exclude.ok()) return exclude.status();
    o->db_path = s->o.db_path;
    o->keyframe = id;
    o->n = *n;
    o->mirror = *mirror;
    o->exclude_self = *exclude;
    o->index_cache = &s->cache;
    return Status::Ok();
  };

  http.Get(R"(/keyframes/(\d{1,20})/similar)", [s, pose_options, max_n](
                                                   const httplib::Request& req,
                                                   httplib::Response& res) {
    Result<std::int64_t> id = IdOf(req, "key-frame");
    if (!id.ok()) return Fail(req, res, id.status());
    PoseQueryOptions o;
    Status st = pose_options(req, *id, &o);
    if (!st.ok()) return Fail(req, res, st);
    WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
      o.catalog = &cat;
      Result<PoseAnswer> a = FindPose(o);
      if (!a.ok()) return a.status();
      Catalog::ReadScope snap(cat);
      KINESPHERE_RETURN_IF_ERROR(snap.status());
      Result<KeyframeRecord> q = cat.Keyframe(*id);
      if (!q.ok()) return q.status();
      Result<PerformanceRecord> qp = cat.Get(q->performance_id);
      if (!qp.ok()) return qp.status();
      Result<std::string> qsvg = KeyframeFigureSvg(cat, *id);
      if (!qsvg.ok()) return qsvg.status();
      std::vector<internal::PoseResultView> results;
      for (const PoseMatch& m : a->results) {
        Result<std::string> fig = KeyframeFigureSvg(cat, m.keyframe_id);
        if (!fig.ok()) return fig.status();
        results.push_back({m, *fig});
      }
      Send(res,
           internal::KeyframeSimilarPage(*q, *qp, *qsvg, *a, results, o, max_n),
           kHtml);
      return Status::Ok();
    });
  });

  // The page's and the API's options of `similar` (the same parameters).
  const auto similar_options = [s, max_n](const httplib::Request& req,
                                          std::int64_t* id_out,
                                          SimilarOptions* o) -> Status {
    Result<std::int64_t> id = IdOf(req, "performance");
    if (!id.ok()) return id.status();
    *id_out = *id;
    Result<int> n = IntParam(req, "n", 10, 1, max_n);
    if (!n.ok()) return n.status();
    Result<MetadataFilter> filter = FilterParam(req);
    if (!filter.ok()) return filter.status();
    o->filter = *std::move(filter);
    o->db_path = s->o.db_path;
    o->performance = std::to_string(*id);
    o->n = *n;
    o->index_cache = &s->cache;
    return Status::Ok();
  };

  http.Get(R"(/performances/(\d{1,20})/similar)",
           [s, similar_options, max_n](const httplib::Request& req,
                                       httplib::Response& res) {
             std::int64_t id = 0;
             SimilarOptions o;
             Status st = similar_options(req, &id, &o);
             if (!st.ok()) return Fail(req, res, st);
             WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
               Result<PerformanceRecord> p = cat.Get(id);
               if (!p.ok()) return p.status();
               o.catalog = &cat;
               Result<SimilarAnswer> a = FindSimilar(o);
               if (!a.ok()) return a.status();
               Send(res, internal::PerformanceSimilarPage(*p, *a, o, max_n),
                    kHtml);
               return Status::Ok();
             });
           });

  // /compare?a=ID&b=ID (ids only): the comparison; without both, the form.
  const auto compare_ids = [](const httplib::Request& req, std::int64_t* a,
                              std::int64_t* b) -> Status {
    for (auto [name, out] :
         {std::pair<const char*, std::int64_t*>{"a", a}, {"b", b}}) {
      *out = 0;
      if (!req.has_param(name)) continue;
      const std::string v = req.get_param_value(name);
      const auto [end, ec] =
          std::from_chars(v.data(), v.data() + v.size(), *out);
      if (v.empty() || ec != std::errc() || end != v.data() + v.size() ||
          *out < 1)
        return Status::InvalidArgument(std::string(name) +
                                       " must be a performance id (a whole "
                                       "number from 1)");
    }
    return Status::Ok();
  };
  const auto comparison = [](Catalog& cat, std::int64_t a,
                             std::int64_t b) -> Result<PerformanceComparison> {
    for (std::int64_t id : {a, b}) {
      Result<PerformanceRecord> p = cat.Get(id);
      if (!p.ok()) return p.status();
    }
    return ComparePerformances(cat, std::to_string(a), std::to_string(b));
  };
  http.Get("/compare", [s, compare_ids, comparison](const httplib::Request& req,
                                                    httplib::Response& res) {
    std::int64_t a = 0, b = 0;
    Status st = compare_ids(req, &a, &b);
    if (!st.ok()) return Fail(req, res, st);
    WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
      if (a == 0 || b == 0) {
        Result<std::vector<PerformanceRecord>> list = cat.List();
        if (!list.ok()) return list.status();
        Send(res, internal::CompareFormPage(*list, a), kHtml);
        return Status::Ok();
      }
      Result<PerformanceComparison> pc = comparison(cat, a, b);
      if (!pc.ok()) return pc.status();
      Send(res, internal::ComparePage(*pc, CompareSvg(*pc)), kHtml);
      return Status::Ok();
    });
  });
  http.Get("/api/compare",
           [s, compare_ids, comparison](const httplib::Request& req,
                                        httplib::Response& res) {
             std::int64_t a = 0, b = 0;
             Status st = compare_ids(req, &a, &b);
             if (st.ok() && (a == 0 || b == 0))
               st = Status::InvalidArgument("give a=ID and b=ID");
             if (!st.ok()) return Fail(req, res, st);
             WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
               Result<PerformanceComparison> pc = comparison(cat, a, b);
               if (!pc.ok()) return pc.status();
               Send(res, CompareAnswerJson(*pc), kJson);
               return Status::Ok();
             });
           });

  // ----- JSON (and the picture).
  http.Get("/api/performances",
           [s](const httplib::Request& req, httplib::Response& res) {
             Result<MetadataFilter> filter = FilterParam(req);
             if (!filter.ok()) return Fail(req, res, filter.status());
             WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
               Result<std::vector<PerformanceRecord>> list = cat.List();
               if (!list.ok()) return list.status();
               Send(res, ListJson(*list, *filter), kJson);
               return Status::Ok();
             });
           });

  http.Get(
      R"(/api/performances/(\d{1,20}))",
      [s, summary_of](const httplib::Request& req, httplib::Response& res) {
        Result<std::int64_t> id = IdOf(req, "performance");
        if (!id.ok()) return Fail(req, res, id.status());
        Result<bool> all = BoolParam(req, "all");
        if (!all.ok()) return Fail(req, res, all.status());
        WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
          Result<PerformanceSummary> sum = summary_of(cat, *id, *all);
          if (!sum.ok()) return sum.status();
          Send(res, SummaryJson(*sum), kJson);
          return Status::Ok();
        });
      });

  http.Get(
      R"(/api/performances/(\d{1,20})/svg)",
      [s, summary_of](const httplib::Request& req, httplib::Response& res) {
        Result<std::int64_t> id = IdOf(req, "performance");
        if (!id.ok()) return Fail(req, res, id.status());
        Result<int> max =
            IntParam(req, "max", kDefaultSummaryMaxKeyframes, 0, 1000);
        if (!max.ok()) return Fail(req, res, max.status());
        Result<bool> all = BoolParam(req, "all");
        if (!all.ok()) return Fail(req, res, all.status());
        WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
          Result<PerformanceSummary> sum = summary_of(cat, *id, *all);
          if (!sum.ok()) return sum.status();
          Send(res, SummarySvg(*sum, *max), "image/svg+xml; charset=utf-8");
          return Status::Ok();
        });
      });

  http.Get(
      R"(/api/keyframes/(\d{1,20})/similar)",
      [s, pose_options](const httplib::Request& req, httplib::Response& res) {
        Result<std::int64_t> id = IdOf(req, "key-frame");
        if (!id.ok()) return Fail(req, res, id.status());
        PoseQueryOptions o;
        Status st = pose_options(req, *id, &o);
        if (!st.ok()) return Fail(req, res, st);
        WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
          o.catalog = &cat;
          Result<PoseAnswer> a = FindPose(o);
          if (!a.ok()) return a.status();
          Send(res, PoseAnswerJson(*a, o), kJson);
          return Status::Ok();
        });
      });

  http.Get(R"(/api/performances/(\d{1,20})/similar)",
           [s, similar_options](const httplib::Request& req,
                                httplib::Response& res) {
             std::int64_t id = 0;
             SimilarOptions o;
             Status st = similar_options(req, &id, &o);
             if (!st.ok()) return Fail(req, res, st);
             WithCatalog(s, req, res, [&](Catalog& cat) -> Status {
               o.catalog = &cat;
               Result<SimilarAnswer> a = FindSimilar(o);
               if (!a.ok()) return a.status();
               Send(res, SimilarAnswerJson(*a, o), kJson);
               return Status::Ok();
             });
           });

  // Anything else: 404 in the page's or the API's form.
  http.set_error_handler(
      [](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty()) return;  // a handler's own error
        const int status = res.status;
        Fail(req, res, status,
             status == 404 ? "no such page: " + req.path
                           : "the request could not be served");
      });
  http.set_exception_handler(
      [](const httplib::Request& req, httplib::Response& res,
         std::exception_ptr) { Fail(req, res, 500, "internal error"); });

  if (o.log != nullptr) {
    std::ostream* log = o.log;
    auto mu = std::make_shared<std::mutex>();
    http.set_logger(
        [log, mu](const httplib::Request& req, const httplib::Response& res) {
          std::lock_guard<std::mutex> lock(*mu);
          *log << req.method << ' ' << req.target << ' ' << res.status << '\n'
               << std::flush;
        });
  }
}

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Server::~Server() { Stop(); }

Result<std::unique_ptr<Server>> Server::Start(const ServeOptions& o) {
  if (o.threads < 1 || o.threads > 256)
    return Status::InvalidArgument("--threads must be from 1 to 256");
  if (o.port < 0 || o.port > 65535)
    return Status::InvalidArgument("--port must be from 0 to 65535");
  if (o.max_n < 1 || o.max_n > kMaxResults)
    return Status::InvalidArgument("the largest n must be from 1 to " +
                                   std::to_string(kMaxResults));
  if (o.host.empty()) return Status::InvalidArgument("--host is empty");
  auto impl = std::make_unique<Impl>();
  impl->o = o;
  {
    Result<std::unique_ptr<Catalog>> c =
        Catalog::Open(o.db_path, /*create=*/false);
    if (!c.ok()) return c.status();
    impl->pool.push_back(std::move(c).value());
  }
  const int threads = o.threads;
  impl->http.new_task_queue = [threads] {
    return new httplib::ThreadPool(static_cast<size_t>(threads));
  };
  impl->http.set_read_timeout(o.io_timeout_s, 0);
  impl->http.set_write_timeout(o.io_timeout_s, 0);
  impl->http.set_keep_alive_timeout(o.io_timeout_s);
  impl->http.set_keep_alive_max_count(1000);
  impl->http.set_payload_max_length(o.max_body_bytes);
  // SO_REUSEADDR only (a restart binds at once), not cpp-httplib's
  // SO_REUSEPORT, which would let a second server share a port in use.
  // TCP_NODELAY: an answer written in pieces is not held back waiting for
  // the client's delayed ACK (40 ms per request on a keep-alive connection).
  impl->http.set_tcp_nodelay(true);
  impl->http.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR,
               reinterpret_cast<const void*>(&yes), sizeof yes);
    setsockopt(sock, IPPROTO_TCP, TCP_NODELAY,
               reinterpret_cast<const void*>(&yes), sizeof yes);
  });
  impl->Routes();
  if (o.port == 0) {
    impl->port = impl->http.bind_to_any_port(o.host);
    if (impl->port < 0) return Status::IOError(o.host + ": cannot bind a port");
  } else {
    if (!impl->http.bind_to_port(o.host, o.port))
      return Status::IOError(o.host + ":" + std::to_string(o.port) +
                             ": cannot bind (in use, or not an address of "
                             "this machine)");
    impl->port = o.port;
  }
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] {
    raw->http.listen_after_bind();
    raw->finished = true;
  });
  // Until the accept loop runs, stop() could not end it.
  for (int i = 0; i < 5000 && !impl->http.is_running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  auto server = std::unique_ptr<Server>(new Server(std::move(impl)));
  if (!server->impl_->http.is_running())
    return Status::IOError("the server did not start listening");
  return server;
}

int Server::port() const { return impl_->port; }

void Server::Wait() {
  if (impl_->thread.joinable()) impl_->thread.join();
}

void Server::Stop() {
  std::lock_guard<std::mutex> lock(impl_->stop_mu);
  if (impl_->stopped) return;
  impl_->stopped = true;
  // stop() ends a running accept loop only: repeat it until the loop (which
  // may be just starting) has returned.
  while (impl_->thread.joinable() && !impl_->finished) {
    impl_->http.stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (impl_->thread.joinable()) impl_->thread.join();
}

int Server::indexes_made() const { return impl_->cache.made(); }
int Server::index_bases_built() const { return impl_->cache.bases_built(); }

Status Serve(const ServeOptions& options, std::ostream& out) {
  Result<std::unique_ptr<Server>> s = Server::Start(options);
  if (!s.ok()) return s.status();
  out << "serving " << options.db_path << " on http://" << options.host << ":"
      << (*s)->port() << "/ (read-only; stop with Ctrl-C)" << std::endl;
  (*s)->Wait();
  return Status::Ok();
}

}  // namespace kinesphere
