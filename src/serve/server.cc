// kinesphere-serve's server (include/kinesphere/serve.h): the HTTP layer
// (serve/http_server.h), who may ask (serve/access.h), the catalog
// connections (serve/catalog_pool.h) and the routes (serve/handlers.h).
//
// A request: Classify, on the polling thread, refuses what needs no
// catalog (method, URL length, Host, access, unknown page, unknown or
// repeated parameter) and answers the one-time login link; Serve, on a
// worker, borrows a connection, holds one read snapshot and calls the
// route's handler.
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <mutex>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/serve.h"
#include "serve/access.h"
#include "serve/catalog_pool.h"
#include "serve/handlers.h"
#include "serve/http_server.h"
#include "serve/params.h"
#include "serve/static_files.h"

namespace kinesphere {

using internal::HttpRequest;
using internal::HttpResponse;
using internal::Work;

struct Server::Impl : public internal::HttpHandler {
  Impl(const ServeOptions& options, std::string token)
      : o(options),
        access(options.host, options.allowed_hosts, std::move(token)),
        pool(options.db_path) {}

  ServeOptions o;
  internal::ServeSettings settings;
  internal::Access access;
  internal::CatalogPool pool;
  PoseIndexCache cache;
  // The motion API's answers: a take read again costs tens of ms.
  internal::MotionCache motion_cache{128u << 20};
  std::string url;
  std::mutex log_mu;
  std::unique_ptr<internal::HttpServer> http;

  Work Classify(const HttpRequest& r, HttpResponse* now) override;
  HttpResponse Serve(const HttpRequest& r) override;
  HttpResponse Refusal(const HttpRequest& r, int status,
                       const std::string& message) override {
    return internal::ErrorResponse(r, status, message);
  }
  void Log(const HttpRequest& r, int status, std::size_t bytes,
           double seconds) override {
    if (o.log == nullptr) return;
    const std::string line =
        internal::AccessLogLine(r, status, bytes, seconds, std::time(nullptr));
    std::lock_guard<std::mutex> lock(log_mu);
    *o.log << line << '\n' << std::flush;
  }

  HttpResponse Login(const HttpRequest& r);
};

namespace {

std::string Shown(const std::string& s) {
  std::string out = internal::EscapeLogText(s);
  return out.size() > 80 ? out.substr(0, 80) + "..." : out;
}

}  // namespace

Work Server::Impl::Classify(const HttpRequest& r, HttpResponse* now) {
  const auto refuse = [&](int status, const std::string& message) {
    *now = internal::ErrorResponse(r, status, message);
    return Work::kAnswered;
  };
  if (r.method != "GET" && r.method != "HEAD") {
    refuse(405, "only GET and HEAD are served");
    now->headers.emplace_back("Allow", "GET, HEAD");
    return Work::kAnswered;
  }
  if (r.target.size() > o.max_url_bytes)
    return refuse(414, "the URL is longer than " +
                           std::to_string(o.max_url_bytes) + " bytes");
  if (!r.has_host && r.version != "HTTP/1.0")
    return refuse(400, "an HTTP/1.1 request needs a Host header");
  if (!access.HostAllowed(r))
    return refuse(
        421, "this server does not answer for the host '" + Shown(r.host) +
                 "' (a web page elsewhere may be trying to read the archive "
                 "through a browser, by DNS rebinding). It answers for IP "
                 "addresses and for " +
                 access.AcceptedNames() +
                 "; its operator can add a name with --allow-host NAME.");
  if (r.path == "/login") {
    *now = Login(r);
    return Work::kAnswered;
  }
  if (!access.Authorized(r)) {
    refuse(401,
           "this archive is open only to those with its key: open the "
           "one-time link that whoever runs the server gives you, or send "
           "the token as 'Authorization: Bearer TOKEN'");
    now->headers.emplace_back("WWW-Authenticate",
                              "Bearer realm=\"kinesphere\"");
    return Work::kAnswered;
  }
  if (const internal::StaticFile* f = internal::FindStaticFile(r.path)) {
    if (!r.query.empty())
      return refuse(400, Shown(r.path) + " takes no parameters");
    now->content_type = "text/javascript; charset=utf-8";
    now->body = std::string(f->text);
    internal::AddCommonHeaders(now);
    return Work::kAnswered;
  }
  std::string_view id;
  const internal::Route* route = internal::FindRoute(r.path, &id);
  if (route == nullptr) return refuse(404, "no such page: " + Shown(r.path));
  const internal::QueryParams params = internal::QueryParams::Parse(r.query);
  if (Status st = params.Check(route->params, route->pattern); !st.ok())
    return refuse(400, st.message());
  return route->work;
}

HttpResponse Server::Impl::Login(const HttpRequest& r) {
  if (!access.needs_token())
    return internal::ErrorResponse(
        r, 404, "no such page: /login (this server asks for no key)");
  const internal::QueryParams params = internal::QueryParams::Parse(r.query);
  if (Status st = params.Check("once", "/login"); !st.ok())
    return internal::ErrorResponse(r, 400, st.message());
  if (!access.UseOneTimeKey(params.Value("once")))
    return internal::ErrorResponse(
        r, 403,
        "this one-time link has been used already, or is not this "
        "server's: ask whoever runs the server for a new one (it prints the "
        "next link each time one is used)");
  if (o.notices != nullptr) {
    std::lock_guard<std::mutex> lock(log_mu);
    *o.notices << "kinesphere-serve: the one-time link was used (from "
               << internal::EscapeLogText(r.client)
               << "); the next one: " << url
               << "login?once=" << access.OneTimeKey() << std::endl;
  }
  HttpResponse res;
  res.status = 303;
  res.content_type = "text/plain; charset=utf-8";
  res.body = "signed in; on to the archive\n";
  // Relative: the archive at "/" of wherever /login was (a proxy's
  // prefix). The cookie's path is then that folder's.
  res.headers.emplace_back("Location", "./");
  res.headers.emplace_back("Set-Cookie", std::string(internal::kSessionCookie) +
                                             "=" + access.session() +
                                             "; HttpOnly; SameSite=Strict");
  internal::AddCommonHeaders(&res);
  return res;
}

HttpResponse Server::Impl::Serve(const HttpRequest& r) {
  std::string_view digits;
  const internal::Route* route = internal::FindRoute(r.path, &digits);
  if (route == nullptr)
    return internal::ErrorResponse(r, 404, "no such page: " + Shown(r.path));
  const internal::QueryParams params = internal::QueryParams::Parse(r.query);
  std::int64_t id = 0;
  if (route->what != nullptr) {
    Result<std::int64_t> got = internal::PathId(digits, route->what);
    if (!got.ok())
      return internal::ErrorResponse(r, 404, got.status().message());
    id = *got;
  }
  Result<internal::CatalogPool::Lease> lease = pool.Borrow();
  if (!lease.ok())
    return internal::ErrorResponse(
        r, 503,
        lease.status().code() == Status::Code::kNotFound
            ? lease.status().message()
            : "the server cannot read the catalog now: " +
                  lease.status().message());
  Catalog& cat = **lease;
  // One snapshot for the whole request: the functions the handler calls
  // (FindPose, ComparePerformances) nest theirs in it.
  Catalog::ReadScope snapshot(cat);
  if (!snapshot.status().ok())
    return internal::ErrorResponse(r, 503,
                                   "the server cannot read the catalog now: " +
                                       snapshot.status().message());
  internal::RouteContext c{r,        params, id,  {internal::RootOf(r.path)},
                           settings, &cache, cat, &motion_cache};
  return route->serve(c);
}

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Server::~Server() { Stop(); }

Result<std::unique_ptr<Server>> Server::Start(const ServeOptions& o) {
  if (o.threads < 1 || o.threads > 256)
    return Status::InvalidArgument("--threads must be from 1 to 256");
  if (o.heavy_threads < 0 || o.heavy_threads > 64)
    return Status::InvalidArgument("--heavy-threads must be from 0 to 64");
  if (o.port < 0 || o.port > 65535)
    return Status::InvalidArgument("--port must be from 0 to 65535");
  if (o.max_n < 1 || o.max_n > kMaxResults)
    return Status::InvalidArgument("--max-n must be from 1 to " +
                                   std::to_string(kMaxResults));
  if (o.host.empty()) return Status::InvalidArgument("--host is empty");
  if (o.per_client_connections < 1 || o.idle_timeout_s < 1 ||
      o.head_deadline_s < 1 || o.max_head_bytes < 1024 ||
      o.max_query_keyframes < 1 || o.max_compare_frames < 2 ||
      o.max_figures < 1 || o.max_figures > 1000)
    return Status::InvalidArgument(
        "a connection or work bound is out of range");
  KINESPHERE_RETURN_IF_ERROR(internal::CheckExposure(
      o.host, !o.token_file.empty(), o.open_to_network));
  std::string token;
  if (!o.token_file.empty()) {
    Result<std::string> t = internal::ReadTokenFile(o.token_file);
    if (!t.ok()) return t.status();
    token = *std::move(t);
  }
  {
    // The catalog must open now (its errors name it), read-only.
    Result<std::unique_ptr<Catalog>> c =
        Catalog::Open(o.db_path, /*create=*/false);
    if (!c.ok()) return c.status();
  }
  auto impl = std::make_unique<Impl>(o, std::move(token));
  const std::size_t slash = o.db_path.find_last_of('/');
  impl->settings.db_name =
      slash == std::string::npos ? o.db_path : o.db_path.substr(slash + 1);
  impl->settings.max_n = o.max_n;
  impl->settings.max_query_keyframes = o.max_query_keyframes;
  impl->settings.max_compare_frames = o.max_compare_frames;
  impl->settings.max_figures = o.max_figures;
  impl->settings.after_pose_search = o.after_pose_search;

  internal::HttpOptions h;
  h.host = o.host;
  h.port = o.port;
  h.threads = o.threads;
  h.heavy_threads =
      o.heavy_threads > 0 ? o.heavy_threads : std::max(1, o.threads / 4);
  h.per_client_connections = o.per_client_connections;
  h.idle_timeout_s = o.idle_timeout_s;
  h.head_deadline_s = o.head_deadline_s;
  h.max_head_bytes = o.max_head_bytes;
  // Each worker's SQLite connection holds the catalog, its WAL and its
  // shared memory; a search may open an index file.
  h.reserved_fds = 16 + 4 * (h.threads + h.heavy_threads);
  Result<std::unique_ptr<internal::HttpServer>> http =
      internal::HttpServer::Start(h, impl.get());
  if (!http.ok()) return http.status();
  impl->http = std::move(http).value();

  std::string shown = o.host;
  if (internal::IsWildcard(o.host)) {
    char name[256] = "";
    shown = gethostname(name, sizeof name - 1) == 0 && name[0] != '\0'
                ? name
                : "localhost";
  }
  if (shown.find(':') != std::string::npos) shown = "[" + shown + "]";
  impl->url =
      "http://" + shown + ":" + std::to_string(impl->http->port()) + "/";
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

int Server::port() const { return impl_->http->port(); }
std::string Server::url() const { return impl_->url; }
std::string Server::login_link() const {
  if (!impl_->access.needs_token()) return "";
  return impl_->url + "login?once=" + impl_->access.OneTimeKey();
}

void Server::Wait() { impl_->http->Wait(); }
void Server::Stop() { impl_->http->Stop(); }

int Server::indexes_made() const { return impl_->cache.made(); }
int Server::index_bases_built() const { return impl_->cache.bases_built(); }
int Server::catalog_files_changed() const {
  return impl_->pool.files_changed();
}
int Server::max_connections() const { return impl_->http->max_connections(); }

Status Serve(const ServeOptions& options, std::ostream& out) {
  ServeOptions o = options;
  if (o.notices == nullptr) o.notices = &out;
  Result<std::unique_ptr<Server>> s = Server::Start(o);
  if (!s.ok()) return s.status();
  out << "serving " << o.db_path << " on " << (*s)->url()
      << " (read-only; stop with Ctrl-C)\n";
  if (!o.token_file.empty()) {
    out << "access: with the token in " << o.token_file
        << " (send 'Authorization: Bearer TOKEN'), or in a browser through "
           "a one-time link (each works once; the next is printed here "
           "when it is used):\n  "
        << (*s)->login_link() << "\n";
  } else if (o.open_to_network) {
    out << "access: public: anyone who can reach port " << (*s)->port()
        << " can browse the archive\n";
  } else {
    out << "access: this machine only (" << o.host << ")\n";
  }
  out << std::flush;
  (*s)->Wait();
  return Status::Ok();
}

}  // namespace kinesphere
