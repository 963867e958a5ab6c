// A small HTTP/1.1 client for the server's tests and benchmarks, loopback
// only: keep-alive connections, any method and headers, a chosen source
// address (all of 127.0.0.0/8 is loopback on Linux, so 127.0.0.2 is
// "another client" to a per-client limit), and the raw socket calls the
// attack tests need. Header-only; every call is bounded by its timeout.
#ifndef KINESPHERE_TESTS_LOOPBACK_HTTP_H_
#define KINESPHERE_TESTS_LOOPBACK_HTTP_H_

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace kinesphere::testing {

using Headers = std::vector<std::pair<std::string, std::string>>;

struct HttpReply {
  int status = -1;                             // -1: no answer (error says why)
  std::map<std::string, std::string> headers;  // names lower-cased
  std::string body;
  std::string error;
  std::string Header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? "" : it->second;
  }
};

// A TCP connection to 127.0.0.1:port from `source`; -1 on failure.
inline int ConnectFrom(const std::string& source, int port,
                       double timeout_s = 5) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  timeval tv{static_cast<time_t>(timeout_s),
             static_cast<suseconds_t>(
                 (timeout_s - static_cast<long>(timeout_s)) * 1e6)};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  int yes = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
  sockaddr_in from{};
  from.sin_family = AF_INET;
  inet_pton(AF_INET, source.c_str(), &from.sin_addr);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&from), sizeof from) != 0 ||
      ::connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof to) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

inline bool SendAll(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n <= 0) return false;
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

// Whether the peer closed (or reset) `fd` within `wait_s`, reading and
// dropping anything it sent before.
inline bool PeerClosed(int fd, double wait_s) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(static_cast<int>(wait_s * 1000));
  char buf[4096];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          end - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0) return true;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return true;
  }
}

// One keep-alive connection; requests are sent and answered in turn.
class HttpConnection {
 public:
  explicit HttpConnection(int port, const std::string& source = "127.0.0.1",
                          double timeout_s = 20)
      : port_(port), fd_(ConnectFrom(source, port, timeout_s)) {}
  ~HttpConnection() { Close(); }
  HttpConnection(const HttpConnection&) = delete;
  HttpConnection& operator=(const HttpConnection&) = delete;
  bool ok() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  // Sends a request (Host: 127.0.0.1:port unless `headers` has one) and
  // reads its answer.
  HttpReply Request(const std::string& method, const std::string& target,
                    const Headers& headers = {}) {
    std::string req = method + " " + target + " HTTP/1.1\r\n";
    bool host = false;
    for (const auto& [k, v] : headers) {
      if (k.size() == 4 && strncasecmp(k.c_str(), "host", 4) == 0) host = true;
      req += k + ": " + v + "\r\n";
    }
    if (!host) req += "Host: 127.0.0.1:" + std::to_string(port_) + "\r\n";
    req += "\r\n";
    HttpReply r;
    if (fd_ < 0) {
      r.error = "not connected";
      return r;
    }
    if (!SendAll(fd_, req)) {
      r.error = std::string("send: ") + std::strerror(errno);
      return r;
    }
    return ReadReply(method == "HEAD");
  }
  HttpReply Get(const std::string& target, const Headers& headers = {}) {
    return Request("GET", target, headers);
  }

  // Reads one answer (after a request sent by hand).
  HttpReply ReadReply(bool head = false) {
    HttpReply r;
    std::size_t end;
    while ((end = buf_.find("\r\n\r\n")) == std::string::npos)
      if (!Fill(&r)) return r;
    const std::string head_text = buf_.substr(0, end);
    buf_.erase(0, end + 4);
    std::size_t line_end = head_text.find("\r\n");
    const std::string status_line = head_text.substr(0, line_end);
    if (status_line.size() < 12 || status_line.compare(0, 5, "HTTP/") != 0) {
      r.error = "bad status line: " + status_line;
      return r;
    }
    r.status = std::atoi(status_line.c_str() + 9);
    while (line_end != std::string::npos) {
      const std::size_t start = line_end + 2;
      line_end = head_text.find("\r\n", start);
      const std::string line = head_text.substr(
          start,
          line_end == std::string::npos ? std::string::npos : line_end - start);
      const std::size_t colon = line.find(':');
      if (colon == std::string::npos) continue;
      std::string name = line.substr(0, colon);
      for (char& c : name)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      std::size_t v = colon + 1;
      while (v < line.size() && line[v] == ' ') ++v;
      std::string& slot = r.headers[name];
      slot += (slot.empty() ? "" : ", ") + line.substr(v);
    }
    const std::size_t length = head ? 0
                                    : static_cast<std::size_t>(std::atoll(
                                          r.Header("content-length").c_str()));
    while (buf_.size() < length)
      if (!Fill(&r)) {
        r.status = -1;
        return r;
      }
    r.body = buf_.substr(0, length);
    buf_.erase(0, length);
    return r;
  }

 private:
  bool Fill(HttpReply* r) {
    char chunk[65536];
    const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
    if (n > 0) {
      buf_.append(chunk, static_cast<std::size_t>(n));
      return true;
    }
    r->error = n == 0 ? "connection closed" : std::strerror(errno);
    return false;
  }

  int port_;
  int fd_;
  std::string buf_;
};

// One request on a connection of its own.
inline HttpReply HttpGet(int port, const std::string& target,
                         const Headers& headers = {},
                         const std::string& source = "127.0.0.1",
                         double timeout_s = 20) {
  HttpConnection c(port, source, timeout_s);
  if (!c.ok()) {
    HttpReply r;
    r.error = "cannot connect";
    return r;
  }
  return c.Get(target, headers);
}

}  // namespace kinesphere::testing

#endif  // KINESPHERE_TESTS_LOOPBACK_HTTP_H_
