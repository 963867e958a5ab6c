// The HTTP layer over libmicrohttpd (serve/http_server.h).
//
// A request's life: libmicrohttpd reads its line (UriSeen: the raw target
// is kept) and its headers on a polling thread, then calls Access
// twice: once when the head is complete (the request is filled in), once
// more when no body follows (Classify). Cheap work is served there and
// then; heavy work goes to the heavy pool's queue, the connection
// suspended, and a worker serves it and resumes the connection; the third
// call queues the answer. Answering in the first call would make
// libmicrohttpd close the connection after it (an answer before the whole
// request), so that is done only for a request announcing a body.
//
// The head deadline: libmicrohttpd's own timeout is one of inactivity, so
// a head trickled in a byte at a time would never end. A watchdog thread
// shuts down the socket of any connection that has waited longer than
// head_deadline_s for a complete head. It touches only connections in its
// set, under the mutex that the closing notification takes before
// libmicrohttpd closes the socket, so it never shuts a descriptor that has
// been reused.
#include "serve/http_server.h"

#include <arpa/inet.h>
#include <microhttpd.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <functional>
#include <mutex>
#include <new>
#include <set>
#include <thread>

namespace kinesphere::internal {

using Clock = std::chrono::steady_clock;

namespace {

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// One connection (libmicrohttpd's socket context).
struct Conn {
  MHD_Connection* mhd = nullptr;
  int fd = -1;
  // Guarded by Impl::watch_mu: whether it waits for a request head, since
  // when; whether the watchdog has shut it.
  bool waiting = true;
  Clock::time_point waiting_since = Clock::now();
  bool shut = false;
  // The polling thread's, and the worker's while the request is queued.
  enum class Stage {
    kIdle,
    kHead,
    kQueued,
    kReady,
    kSent
  } stage = Stage::kIdle;
  bool uri_seen = false;
  bool body_announced = false;
  int host_headers = 0;
  HttpRequest request;
  HttpResponse response;
  Clock::time_point head_at = Clock::now();
  int status = 0;
  std::size_t bytes = 0;
  // Between suspending (polling thread) and resuming (a worker).
  std::mutex mu;
};

// Worker threads over a bounded queue of connections to serve.
class Pool {
 public:
  Pool(int threads, std::size_t max_queue, std::function<void(Conn*)> run)
      : max_queue_(max_queue), run_(std::move(run)) {
    for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Work(); });
  }
  ~Pool() { Stop(); }
  // False when the queue is full or the pool stopped.
  bool TryPush(Conn* c) {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ || queue_.size() >= max_queue_) return false;
    queue_.push_back(c);
    cv_.notify_one();
    return true;
  }
  // Refuses new work, serves what is queued, joins.
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stopping_ && threads_.empty()) return;
      stopping_ = true;
    }
    cv_.notify_all();
    for (std::thread& t : threads_) t.join();
    threads_.clear();
  }

 private:
  void Work() {
    for (;;) {
      Conn* c = nullptr;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping, and nothing left
        c = queue_.front();
        queue_.pop_front();
      }
      run_(c);
    }
  }

  const std::size_t max_queue_;
  const std::function<void(Conn*)> run_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Conn*> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

std::string AddressText(const sockaddr* a) {
  char buf[INET6_ADDRSTRLEN] = "";
  if (a == nullptr) return "-";
  if (a->sa_family == AF_INET) {
    inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a)->sin_addr, buf,
              sizeof buf);
  } else if (a->sa_family == AF_INET6) {
    const in6_addr& v6 = reinterpret_cast<const sockaddr_in6*>(a)->sin6_addr;
    if (IN6_IS_ADDR_V4MAPPED(&v6)) {
      inet_ntop(AF_INET, &v6.s6_addr[12], buf, sizeof buf);
    } else {
      inet_ntop(AF_INET6, &v6, buf, sizeof buf);
    }
  } else {
    return "-";
  }
  return buf;
}

void FreeString(void* cls) {
  delete static_cast<std::shared_ptr<const std::string>*>(cls);
}

// libmicrohttpd's own messages (a refused connection, a closed socket) are
// not the operator's business: the request log says what happened.
void QuietLogger(void*, const char*, va_list) {}

}  // namespace

std::string PercentDecode(std::string_view s, bool plus_is_space) {
  const auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && hex(s[i + 1]) >= 0 &&
        hex(s[i + 2]) >= 0) {
      out += static_cast<char>(hex(s[i + 1]) * 16 + hex(s[i + 2]));
      i += 2;
    } else if (s[i] == '+' && plus_is_space) {
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

struct HttpServer::Impl {
  HttpOptions o;
  HttpHandler* handler = nullptr;
  MHD_Daemon* daemon = nullptr;
  int listen_fd = -1;
  int port = 0;
  int max_connections = 0;
  std::unique_ptr<Pool> heavy;

  std::mutex watch_mu;
  std::set<Conn*> conns;  // guarded by watch_mu
  std::condition_variable watch_cv;
  bool watch_stop = false;  // guarded by watch_mu
  std::thread watchdog;

  std::mutex stop_mu;
  std::condition_variable stopped_cv;
  bool stopped = false;  // guarded by stop_mu

  // ----- Callbacks (each catches everything: they are called from C).
  static void Notify(void* cls, MHD_Connection* mc, void** socket_context,
                     MHD_ConnectionNotificationCode toe) {
    Impl* s = static_cast<Impl*>(cls);
    try {
      if (toe == MHD_CONNECTION_NOTIFY_STARTED) {
        auto c = std::make_unique<Conn>();
        c->mhd = mc;
        const MHD_ConnectionInfo* fd =
            MHD_get_connection_info(mc, MHD_CONNECTION_INFO_CONNECTION_FD);
        c->fd = fd ? fd->connect_fd : -1;
        // An answer is not held back waiting for the client's delayed ACK.
        int yes = 1;
        setsockopt(c->fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
        std::lock_guard<std::mutex> lock(s->watch_mu);
        s->conns.insert(c.get());
        *socket_context = c.release();
      } else {
        Conn* c = static_cast<Conn*>(*socket_context);
        if (c == nullptr) return;
        {
          std::lock_guard<std::mutex> lock(s->watch_mu);
          s->conns.erase(c);
        }
        // A request begun whose head never completed (too large, past its
        // deadline, malformed): logged as closed without an answer.
        if (c->uri_seen && c->stage == Conn::Stage::kIdle)
          s->handler->Log(c->request, 0, 0, SecondsSince(c->head_at));
        delete c;
        *socket_context = nullptr;
      }
    } catch (...) {
    }
  }

  static Conn* SocketConn(MHD_Connection* mc) {
    const MHD_ConnectionInfo* i =
        MHD_get_connection_info(mc, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
    return i ? static_cast<Conn*>(i->socket_context) : nullptr;
  }

  static void* UriSeen(void*, const char* uri, MHD_Connection* mc) {
    Conn* c = SocketConn(mc);
    if (c == nullptr) return nullptr;
    try {
      c->request = HttpRequest{};
      c->request.target = uri ? uri : "";
      const MHD_ConnectionInfo* a =
          MHD_get_connection_info(mc, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
      c->request.client = AddressText(a ? a->client_addr : nullptr);
      c->uri_seen = true;
      c->head_at = Clock::now();
    } catch (...) {
    }
    return c;
  }

  static MHD_Result Header(void* cls, MHD_ValueKind, const char* key,
                           const char* value) {
    Conn* c = static_cast<Conn*>(cls);
    if (key == nullptr) return MHD_YES;
    const std::string_view k(key);
    const auto is = [&](const char* name) {
      return k.size() == std::strlen(name) &&
             strncasecmp(key, name, k.size()) == 0;
    };
    const char* v = value ? value : "";
    if (is("Host")) {
      ++c->host_headers;
      c->request.has_host = true;
      c->request.host = v;
    } else if (is("Authorization")) {
      c->request.authorization = v;
    } else if (is("Cookie")) {
      if (!c->request.cookie.empty()) c->request.cookie += "; ";
      c->request.cookie += v;
    } else if (is("Transfer-Encoding")) {
      c->body_announced = true;
    } else if (is("Content-Length")) {
      if (std::strcmp(v, "0") != 0) c->body_announced = true;
    }
    return MHD_YES;
  }

  static MHD_Result Access(void* cls, MHD_Connection* mc, const char* url,
                           const char* method, const char* version, const char*,
                           std::size_t* upload_size, void** con_cls) {
    Impl* s = static_cast<Impl*>(cls);
    try {
      Conn* c = static_cast<Conn*>(*con_cls);
      if (c == nullptr) c = SocketConn(mc);
      if (c == nullptr) return MHD_NO;
      *con_cls = c;
      return s->Step(c, mc, url, method, version, upload_size);
    } catch (...) {
      return MHD_NO;  // closes the connection
    }
  }

  MHD_Result Step(Conn* c, MHD_Connection* mc, const char* url,
                  const char* method, const char* version,
                  std::size_t* upload_size) {
    switch (c->stage) {
      case Conn::Stage::kIdle: {
        HttpRequest& r = c->request;
        if (!c->uri_seen) r.target = url ? url : "";
        c->uri_seen = true;
        r.method = method ? method : "";
        r.version = version ? version : "";
        const std::size_t q = r.target.find('?');
        r.path = PercentDecode(r.target.substr(0, q), false);
        r.query = q == std::string::npos ? "" : r.target.substr(q + 1);
        c->host_headers = 0;
        c->body_announced = false;
        MHD_get_connection_values(mc, MHD_HEADER_KIND, &Header, c);
        c->stage = Conn::Stage::kHead;
        {
          std::lock_guard<std::mutex> lock(watch_mu);
          c->waiting = false;
        }
        if (c->body_announced)
          return Queue(c, mc,
                       handler->Refusal(r, 413,
                                        "a request body is not accepted: "
                                        "only GET and HEAD are served"));
        if (c->host_headers > 1)
          return Queue(c, mc,
                       handler->Refusal(r, 400, "more than one Host header"));
        return MHD_YES;
      }
      case Conn::Stage::kHead: {
        if (*upload_size != 0) {  // a body after all: not read
          *upload_size = 0;
          return Queue(c, mc,
                       handler->Refusal(c->request, 413,
                                        "a request body is not accepted"));
        }
        HttpResponse now;
        const Work w = handler->Classify(c->request, &now);
        if (w == Work::kAnswered) return Queue(c, mc, std::move(now));
        // Cheap work on this polling thread; heavy work in its pool.
        if (w != Work::kHeavy) return Queue(c, mc, SafeServe(c->request));
        std::lock_guard<std::mutex> lock(c->mu);
        c->stage = Conn::Stage::kQueued;
        if (!heavy->TryPush(c)) {
          c->stage = Conn::Stage::kHead;
          return Queue(
              c, mc,
              handler->Refusal(c->request, 503,
                               "the server is busy with other long requests "
                               "(comparisons, similar performances); try again "
                               "in a moment"));
        }
        MHD_suspend_connection(mc);
        return MHD_YES;
      }
      case Conn::Stage::kQueued:
        return MHD_YES;  // not called while suspended
      case Conn::Stage::kReady:
        return Queue(c, mc, std::move(c->response));
      case Conn::Stage::kSent:
        *upload_size = 0;
        return MHD_YES;
    }
    return MHD_NO;
  }

  MHD_Result Queue(Conn* c, MHD_Connection* mc, HttpResponse r) {
    // The response owns the bytes (a string, or a share of a cached one).
    auto body = std::make_unique<std::shared_ptr<const std::string>>(
        r.shared_body ? std::move(r.shared_body)
                      : std::make_shared<const std::string>(std::move(r.body)));
    const std::string& bytes = **body;
    MHD_Response* res = MHD_create_response_from_buffer_with_free_callback_cls(
        bytes.size(), const_cast<char*>(bytes.data()), &FreeString, body.get());
    if (res == nullptr) return MHD_NO;
    const std::size_t size = bytes.size();
    body.release();  // the response owns it now
    if (!r.content_type.empty())
      MHD_add_response_header(res, "Content-Type", r.content_type.c_str());
    MHD_add_response_header(res, "Accept-Ranges", "none");
    for (const auto& [name, value] : r.headers)
      MHD_add_response_header(res, name.c_str(), value.c_str());
    c->status = r.status;
    c->bytes = c->request.method == "HEAD" ? 0 : size;
    c->stage = Conn::Stage::kSent;
    const MHD_Result ret =
        MHD_queue_response(mc, static_cast<unsigned>(r.status), res);
    MHD_destroy_response(res);
    return ret;
  }

  static void Completed(void* cls, MHD_Connection*, void** con_cls,
                        MHD_RequestTerminationCode) {
    Impl* s = static_cast<Impl*>(cls);
    Conn* c = static_cast<Conn*>(*con_cls);
    if (c == nullptr) return;
    try {
      s->handler->Log(c->request,
                      c->stage == Conn::Stage::kSent ? c->status : 0, c->bytes,
                      SecondsSince(c->head_at));
    } catch (...) {
    }
    c->stage = Conn::Stage::kIdle;
    c->uri_seen = false;
    c->request = HttpRequest{};
    c->response = HttpResponse{};
    std::lock_guard<std::mutex> lock(s->watch_mu);
    c->waiting = true;
    c->waiting_since = Clock::now();
  }

  // ----- Workers.
  HttpResponse SafeServe(const HttpRequest& r) {
    try {
      return handler->Serve(r);
    } catch (const std::bad_alloc&) {
      return SafeRefusal(r, 503,
                         "the server ran out of memory for this request; "
                         "try again later or ask for less");
    } catch (...) {
      return SafeRefusal(r, 500, "internal error");
    }
  }
  HttpResponse SafeRefusal(const HttpRequest& r, int status,
                           const std::string& message) {
    try {
      return handler->Refusal(r, status, message);
    } catch (...) {
      HttpResponse plain;  // small enough to be made when little is left
      plain.status = status;
      plain.content_type = "text/plain; charset=utf-8";
      return plain;
    }
  }
  void Run(Conn* c) {
    HttpResponse r;
    const double waited = SecondsSince(c->head_at);
    if (waited > o.max_queue_wait_s) {
      r = SafeRefusal(c->request, 503,
                      "the server is busy: this request waited " +
                          std::to_string(static_cast<int>(waited)) +
                          " s for a worker; try again in a moment");
    } else {
      r = SafeServe(c->request);
    }
    std::lock_guard<std::mutex> lock(c->mu);
    c->response = std::move(r);
    c->stage = Conn::Stage::kReady;
    MHD_resume_connection(c->mhd);
  }

  // Every 100 ms: shuts the connections past their head deadline; and
  // when the connections come within kSpare of the limit (new ones then
  // wait in the kernel's backlog), the ones that have waited longest for a
  // request (and all that have waited a second), so that a client
  // arriving is let in within a moment however many idle connections
  // others hold, from however many addresses.
  static constexpr std::size_t kSpare = 4;
  void Watch() {
    std::unique_lock<std::mutex> lock(watch_mu);
    std::vector<Conn*> idle;
    while (!watch_stop) {
      watch_cv.wait_for(lock, std::chrono::milliseconds(100));
      const Clock::time_point now = Clock::now();
      const auto limit = std::chrono::seconds(o.head_deadline_s);
      idle.clear();
      std::size_t open = 0;
      for (Conn* c : conns) {
        if (c->shut) continue;
        ++open;
        if (!c->waiting) continue;
        if (now - c->waiting_since > limit) {
          Shut(c);
          --open;
        } else {
          idle.push_back(c);
        }
      }
      const std::size_t max = static_cast<std::size_t>(max_connections);
      const std::size_t spare = std::min(kSpare, max / 4);
      if (open + spare <= max || idle.empty()) continue;
      const std::size_t excess = std::min(idle.size(), open + spare - max);
      std::partial_sort(idle.begin(), idle.begin() + excess, idle.end(),
                        [](const Conn* a, const Conn* b) {
                          return a->waiting_since < b->waiting_since;
                        });
      // And, while full, every one idle for a second: a client with a
      // request sends it at once.
      for (std::size_t i = 0; i < idle.size(); ++i)
        if (i < excess ||
            now - idle[i]->waiting_since > std::chrono::seconds(1)) {
          Shut(idle[i]);
          ++shed;
        }
    }
  }
  void Shut(Conn* c) {  // under watch_mu
    ::shutdown(c->fd, SHUT_RDWR);
    c->shut = true;
  }
  std::size_t shed = 0;  // guarded by watch_mu
};

namespace {

// The listening socket for host:port, with errors that say why not.
Result<int> Listen(const std::string& host, int port, int* family) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  const int rc = getaddrinfo(host.c_str(), service.c_str(), &hints, &found);
  if (rc != 0 || found == nullptr)
    return Status::InvalidArgument("--host " + host +
                                   ": not an address, nor a name this machine "
                                   "resolves (" +
                                   gai_strerror(rc) + ")");
  const std::string where =
      (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" +
      service;
  int err = 0;
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd =
        ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      err = errno;
      continue;
    }
    int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, 128) == 0) {
      *family = a->ai_family;
      freeaddrinfo(found);
      return fd;
    }
    err = errno;
    ::close(fd);
  }
  freeaddrinfo(found);
  switch (err) {
    case EADDRINUSE:
      return Status::IOError(where +
                             ": cannot listen: the port is in use (another "
                             "server?); choose another with --port");
    case EADDRNOTAVAIL:
      return Status::IOError(where +
                             ": cannot listen: not an address of this "
                             "machine; give one of its own with --host");
    case EACCES:
      return Status::IOError(where +
                             ": cannot listen: ports below 1024 need root; "
                             "choose one from 1024 with --port");
    default:
      return Status::IOError(where + ": cannot listen: " + std::strerror(err));
  }
}

}  // namespace

HttpServer::HttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

HttpServer::~HttpServer() { Stop(); }

Result<std::unique_ptr<HttpServer>> HttpServer::Start(const HttpOptions& o,
                                                      HttpHandler* handler) {
  if (o.threads < 1 || o.heavy_threads < 1 || o.queue_per_worker < 1 ||
      o.per_client_connections < 1 || o.idle_timeout_s < 1 ||
      o.head_deadline_s < 1 || o.max_head_bytes < 1024)
    return Status::InvalidArgument("HTTP options out of range");
  auto impl = std::make_unique<Impl>();
  impl->o = o;
  impl->handler = handler;
  int family = AF_INET;
  Result<int> fd = Listen(o.host, o.port, &family);
  if (!fd.ok()) return fd.status();
  impl->listen_fd = *fd;
  sockaddr_storage bound{};
  socklen_t len = sizeof bound;
  getsockname(impl->listen_fd, reinterpret_cast<sockaddr*>(&bound), &len);
  impl->port = ntohs(bound.ss_family == AF_INET6
                         ? reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port
                         : reinterpret_cast<sockaddr_in*>(&bound)->sin_port);

  // Connections get what the descriptor limit leaves: libmicrohttpd's own
  // few (epoll, its wake-up pipe) and the reserve kept out.
  rlimit nofile{};
  getrlimit(RLIMIT_NOFILE, &nofile);
  const long limit = nofile.rlim_cur == RLIM_INFINITY
                         ? 65536
                         : static_cast<long>(nofile.rlim_cur);
  const long avail = std::max(2L, limit - 10);
  const long reserve = std::min<long>(o.reserved_fds, avail / 2);
  long max_conn = std::max(1L, avail - reserve);
  if (o.max_connections > 0)
    max_conn = std::min<long>(max_conn, o.max_connections);
  impl->max_connections = static_cast<int>(max_conn);

  Impl* raw = impl.get();
  impl->heavy = std::make_unique<Pool>(
      o.heavy_threads,
      static_cast<std::size_t>(o.heavy_threads) * o.queue_per_worker,
      [raw](Conn* c) { raw->Run(c); });

  unsigned flags = MHD_USE_EPOLL_INTERNAL_THREAD | MHD_ALLOW_SUSPEND_RESUME |
                   MHD_USE_ERROR_LOG | MHD_USE_TURBO | MHD_USE_ITC;
  if (family == AF_INET6) flags |= MHD_USE_IPv6;
  impl->daemon = MHD_start_daemon(
      flags, 0, nullptr, nullptr, &Impl::Access, raw,
      MHD_OPTION_EXTERNAL_LOGGER, &QuietLogger, nullptr,
      MHD_OPTION_LISTEN_SOCKET, impl->listen_fd, MHD_OPTION_NOTIFY_CONNECTION,
      &Impl::Notify, raw, MHD_OPTION_NOTIFY_COMPLETED, &Impl::Completed, raw,
      MHD_OPTION_URI_LOG_CALLBACK, &Impl::UriSeen, raw,
      MHD_OPTION_CONNECTION_MEMORY_LIMIT, o.max_head_bytes,
      MHD_OPTION_CONNECTION_LIMIT, static_cast<unsigned>(max_conn),
      MHD_OPTION_PER_IP_CONNECTION_LIMIT,
      static_cast<unsigned>(o.per_client_connections),
      MHD_OPTION_CONNECTION_TIMEOUT, static_cast<unsigned>(o.idle_timeout_s),
      MHD_OPTION_THREAD_POOL_SIZE, static_cast<unsigned>(o.threads),
      MHD_OPTION_END);
  if (impl->daemon == nullptr) {
    impl->heavy->Stop();
    ::close(impl->listen_fd);
    return Status::IOError("the HTTP server could not start (libmicrohttpd)");
  }
  impl->watchdog = std::thread([raw] { raw->Watch(); });
  return std::unique_ptr<HttpServer>(new HttpServer(std::move(impl)));
}

int HttpServer::port() const { return impl_->port; }
int HttpServer::max_connections() const { return impl_->max_connections; }

void HttpServer::Stop() {
  std::lock_guard<std::mutex> lock(impl_->stop_mu);
  if (impl_->stopped) return;
  // No new connections; what is queued is answered (a request classified
  // meanwhile finds the pools closed: 503), so that no connection is left
  // suspended when the daemon stops.
  MHD_quiesce_daemon(impl_->daemon);
  impl_->heavy->Stop();
  MHD_stop_daemon(impl_->daemon);
  ::close(impl_->listen_fd);
  {
    std::lock_guard<std::mutex> w(impl_->watch_mu);
    impl_->watch_stop = true;
  }
  impl_->watch_cv.notify_all();
  impl_->watchdog.join();
  impl_->stopped = true;
  impl_->stopped_cv.notify_all();
}

void HttpServer::Wait() {
  std::unique_lock<std::mutex> lock(impl_->stop_mu);
  impl_->stopped_cv.wait(lock, [&] { return impl_->stopped; });
}

}  // namespace kinesphere::internal
