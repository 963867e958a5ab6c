// The HTTP layer of kinesphere-serve, over libmicrohttpd: it knows nothing of
// catalogs. `threads` polling threads (libmicrohttpd's pool, epoll) hold
// the connections, so an idle or slow client costs a socket and its
// buffer, never a thread. A request whose head is complete is served on
// its connection's polling thread when it is cheap (no hand-off: the
// fewest wake-ups per request), or goes to the pool of heavy workers, its
// connection suspended until the answer is ready, so that heavy work never
// holds a polling thread.
//
// Bounds, each answered or enforced by the layer:
//   - the request head (request line and headers) fits in
//     max_head_bytes: beyond, 414 (a long URL) or 431 (long headers), and
//     the connection is closed; the count of headers is bounded by it too;
//   - it arrives within head_deadline_s of the connection's opening or of
//     the previous answer on it (however slowly it trickles in), and a
//     connection silent for idle_timeout_s is closed, in every state;
//   - a request body is never read: a request announcing one is answered
//     413 and its connection closed;
//   - at most per_client_connections connections per client address (more
//     are closed at once), and at most max_connections in all (beyond, new
//     connections wait in the kernel's backlog until one closes);
//   - a pool's queue is bounded (queue_per_worker per worker): beyond, 503
//     at once; a request that waited longer than max_queue_wait_s is
//     answered 503 without being served;
//   - ranges are not served (Accept-Ranges: none; a Range header is
//     ignored and the whole answer sent, as RFC 9110 allows);
//   - an exception thrown by a handler fails that request alone (500, or
//     503 for std::bad_alloc).
// Keep-alive and pipelined requests are served in order.
//
// Thread-safety: Classify runs on the polling thread, Serve on the
// workers (several at once), Log on either; the handler must allow that.
#ifndef KINESPHERE_SERVE_HTTP_SERVER_H_
#define KINESPHERE_SERVE_HTTP_SERVER_H_

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kinesphere/status.h"

namespace kinesphere::internal {

struct HttpRequest {
  std::string method;   // as sent: "GET", "HEAD", ...
  std::string version;  // "HTTP/1.1"
  std::string target;   // the request target as sent (path and query)
  std::string path;     // the target's path, percent-decoded
  std::string query;    // the target after '?', as sent ("" when none)
  bool has_host = false;
  std::string host;           // the Host header
  std::string authorization;  // the Authorization header ("" when none)
  std::string cookie;         // the Cookie header ("" when none)
  std::string client;         // the peer's address: "127.0.0.1", "::1"
};

struct HttpResponse {
  int status = 200;
  std::string content_type;
  std::string body;
  // Instead of `body` when set: an answer shared with a cache, sent without
  // a copy (held until it is sent).
  std::shared_ptr<const std::string> shared_body;
  std::vector<std::pair<std::string, std::string>> headers;
};

// Which pool serves a request, or none: Classify answered it itself.
enum class Work { kAnswered, kCheap, kHeavy };

class HttpHandler {
 public:
  virtual ~HttpHandler() = default;
  // On the polling thread, with the request's head: cheap refusals (a
  // method, a host, access) fill `*now` and return kAnswered; otherwise
  // the pool to serve it in. Must be quick and must not block.
  virtual Work Classify(const HttpRequest& request, HttpResponse* now) = 0;
  // On a worker: the answer.
  virtual HttpResponse Serve(const HttpRequest& request) = 0;
  // The answer the layer gives itself (503 busy, 413 a body, 500 an
  // exception): `status` and what to say.
  virtual HttpResponse Refusal(const HttpRequest& request, int status,
                               const std::string& message) = 0;
  // Once per request, when its answer has been sent or the connection
  // ended: `status` 0 when the layer closed the connection before any
  // answer (a head past its deadline or its size, a malformed request),
  // `request` then holding what was read of it; `bytes` of the body sent;
  // `seconds` from the head's arrival.
  virtual void Log(const HttpRequest& request, int status, std::size_t bytes,
                   double seconds) = 0;
};

struct HttpOptions {
  std::string host = "127.0.0.1";  // a numeric address or a name
  int port = 8080;                 // 0: any free port
  int threads = 4;                 // polling threads, which serve cheap work
  int heavy_threads = 1;           // heavy workers
  int queue_per_worker = 16;
  double max_queue_wait_s = 20;
  int per_client_connections = 16;
  // 0: as many as the file-descriptor limit leaves room for (see
  // HttpServer::max_connections).
  int max_connections = 0;
  // File descriptors the rest of the process may need at once (the
  // workers' database connections, index files): kept out of the
  // connections' share of the limit.
  int reserved_fds = 64;
  int idle_timeout_s = 5;
  int head_deadline_s = 10;
  std::size_t max_head_bytes = 16 * 1024;
};

class HttpServer {
 public:
  // Binds host:port and starts serving. `handler` must outlive the
  // server. Errors: InvalidArgument (an address that is not one),
  // IOError (it cannot be bound: in use, not this machine's, a privileged
  // port), saying which.
  static Result<std::unique_ptr<HttpServer>> Start(const HttpOptions& options,
                                                   HttpHandler* handler);
  ~HttpServer();  // Stop()
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const;
  // The connections served at once (from max_connections or the limit).
  int max_connections() const;
  // Stops accepting, answers what is queued, joins every thread.
  void Stop();
  // Blocks until Stop (from another thread).
  void Wait();

  struct Impl;

 private:
  explicit HttpServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// "%41" -> "A" ("+" stays "+" when !plus_is_space); malformed escapes are
// kept as they are.
std::string PercentDecode(std::string_view s, bool plus_is_space);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_HTTP_SERVER_H_
