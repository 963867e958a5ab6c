// Who may ask kinesphere-serve anything (serve/access.h).
#include "serve/access.h"

#include <arpa/inet.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "util/text_util.h"

namespace kinesphere::internal {

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  // Every byte of the longer is read whatever they hold.
  const std::size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? a[i] : 0;
    const unsigned char y = i < b.size() ? b[i] : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0;
}

std::string RandomHex(int bytes) {
  std::vector<unsigned char> buf(static_cast<std::size_t>(bytes));
  std::size_t got = 0;
  while (got < buf.size()) {
    const ssize_t n = getrandom(buf.data() + got, buf.size() - got, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  if (got < buf.size()) {  // no getrandom: the kernel's device
    std::ifstream f("/dev/urandom", std::ios::binary);
    f.read(reinterpret_cast<char*>(buf.data()),
           static_cast<std::streamsize>(buf.size()));
    if (!f) throw std::runtime_error("no random bytes for a secret");
  }
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : buf) {
    out += kHex[c >> 4];
    out += kHex[c & 15];
  }
  return out;
}

std::string HostOfHeader(std::string_view h) {
  std::string host;
  if (!h.empty() && h[0] == '[') {
    const std::size_t close = h.find(']');
    if (close == std::string_view::npos) return "";
    host = std::string(h.substr(1, close - 1));
    const std::string_view rest = h.substr(close + 1);
    if (!rest.empty() && rest[0] != ':') return "";
  } else {
    const std::size_t colon = h.find(':');
    host = std::string(h.substr(0, colon));
    if (colon != std::string_view::npos &&
        h.find(':', colon + 1) != std::string_view::npos)
      return "";  // an IPv6 address without brackets
  }
  for (char c : host)
    if (static_cast<unsigned char>(c) <= 0x20 ||
        static_cast<unsigned char>(c) >= 0x7f || c == '/' || c == '@')
      return "";
  return ToLower(host);
}

bool IsIpLiteral(std::string_view host) {
  const std::string h(host);
  in_addr a4;
  in6_addr a6;
  return inet_pton(AF_INET, h.c_str(), &a4) == 1 ||
         inet_pton(AF_INET6, h.c_str(), &a6) == 1;
}

bool IsWildcard(std::string_view host) {
  return host == "0.0.0.0" || host == "::" || host == "[::]";
}

bool IsLoopback(std::string_view host) {
  const std::string h = ToLower(host);
  if (h == "localhost" || h == "::1" || h == "[::1]") return true;
  in_addr a4;
  if (inet_pton(AF_INET, h.c_str(), &a4) == 1)
    return (ntohl(a4.s_addr) >> 24) == 127;
  return false;
}

Status CheckExposure(const std::string& host, bool has_token, bool is_public) {
  if (IsLoopback(host) || has_token || is_public) return Status::Ok();
  return Status::InvalidArgument(
      "--host " + host +
      " serves the archive beyond this machine: say who may see it, with "
      "--token-file FILE (every visitor needs the secret in FILE: a "
      "one-time link or an Authorization header) or --public (anyone who "
      "can reach the port)");
}

Result<std::string> ReadTokenFile(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
    return errno == ENOENT
               ? Status::NotFound("--token-file " + path +
                                  ": no such file (make one: head -c 24 "
                                  "/dev/urandom | base64 > FILE; chmod 600 "
                                  "FILE)")
               : Status::IOError("--token-file " + path + ": " +
                                 std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    return Status::InvalidArgument("--token-file " + path +
                                   ": not a regular file");
  if (st.st_mode & S_IROTH)
    return Status::InvalidArgument(
        "--token-file " + path +
        ": every user of this machine can read it; make it yours alone "
        "(chmod 600 " +
        path + ")");
  std::ifstream f(path, std::ios::binary);
  std::string line;
  if (!f || !std::getline(f, line))
    return Status::IOError("--token-file " + path + ": cannot read it");
  while (!line.empty() && IsBlank(line.back())) line.pop_back();
  std::size_t start = 0;
  while (start < line.size() && IsBlank(line[start])) ++start;
  line = line.substr(start);
  if (line.size() < 16)
    return Status::InvalidArgument(
        "--token-file " + path + ": the token is " +
        std::to_string(line.size()) +
        " bytes; use at least 16 random ones (head -c 24 /dev/urandom | "
        "base64 > FILE)");
  for (char c : line)
    if (static_cast<unsigned char>(c) < 0x21 ||
        static_cast<unsigned char>(c) > 0x7e)
      return Status::InvalidArgument(
          "--token-file " + path +
          ": the token must be printable ASCII without spaces (it is sent "
          "in a header)");
  return line;
}

Access::Access(const std::string& listen_host,
               const std::vector<std::string>& allowed_hosts, std::string token)
    : token_(std::move(token)) {
  for (const std::string& n : allowed_hosts) names_.push_back(ToLower(n));
  if (!listen_host.empty() && !IsIpLiteral(listen_host) &&
      !IsWildcard(listen_host))
    names_.push_back(ToLower(listen_host));
  if (IsWildcard(listen_host)) {
    char name[256] = "";
    if (gethostname(name, sizeof name - 1) == 0 && name[0] != '\0')
      names_.push_back(ToLower(name));
  }
  if (!token_.empty()) {
    session_ = RandomHex(32);
    once_ = RandomHex(16);
  }
}

bool Access::HostAllowed(const HttpRequest& r) const {
  if (!r.has_host) return r.version == "HTTP/1.0";
  const std::string h = HostOfHeader(r.host);
  if (h.empty()) return false;
  if (IsIpLiteral(h)) return true;
  if (h == "localhost") return true;
  if (h.size() > 10 && h.compare(h.size() - 10, 10, ".localhost") == 0)
    return true;
  std::string bare = h;
  if (!bare.empty() && bare.back() == '.') bare.pop_back();  // "name."
  return std::find(names_.begin(), names_.end(), bare) != names_.end();
}

std::string Access::AcceptedNames() const {
  std::string out = "localhost";
  for (const std::string& n : names_) out += ", " + n;
  return out;
}

bool Access::Authorized(const HttpRequest& r) const {
  if (token_.empty()) return true;
  bool ok = false;
  // "Bearer TOKEN" (the scheme's case ignored).
  const std::string_view a = r.authorization;
  if (a.size() > 7 && EqualsIgnoreCase(a.substr(0, 7), "Bearer ")) {
    std::string_view t = a.substr(7);
    while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
    ok = ConstantTimeEquals(t, token_);
  }
  // kinesphere_session=VALUE among the cookies.
  std::string_view c = r.cookie;
  while (!c.empty()) {
    std::size_t end = c.find(';');
    std::string_view one = c.substr(0, end);
    c = end == std::string_view::npos ? std::string_view() : c.substr(end + 1);
    while (!one.empty() && one.front() == ' ') one.remove_prefix(1);
    const std::size_t eq = one.find('=');
    if (eq != std::string_view::npos && one.substr(0, eq) == kSessionCookie &&
        ConstantTimeEquals(one.substr(eq + 1), session_))
      ok = true;
  }
  return ok;
}

std::string Access::OneTimeKey() const {
  std::lock_guard<std::mutex> lock(mu_);
  return once_;
}

bool Access::UseOneTimeKey(std::string_view key) {
  if (token_.empty()) return false;
  std::lock_guard<std::mutex> lock(mu_);
  if (!ConstantTimeEquals(key, once_)) return false;
  once_ = RandomHex(16);
  return true;
}

std::string EscapeLogText(std::string_view s) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(s.size());
  for (char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c >= 0x20 && c < 0x7f) {
      out += ch;
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

std::string AccessLogLine(const HttpRequest& r, int status, std::size_t bytes,
                          double seconds, std::time_t now) {
  std::tm tm{};
  gmtime_r(&now, &tm);
  char when[40];
  std::strftime(when, sizeof when, "%d/%b/%Y:%H:%M:%S +0000", &tm);
  char took[32];
  std::snprintf(took, sizeof took, "%.4f", seconds);
  std::string line = EscapeLogText(r.client.empty() ? "-" : r.client);
  line += " - - [";
  line += when;
  line += "] \"";
  line += EscapeLogText(r.method.empty() ? "-" : r.method);
  line += ' ';
  line += EscapeLogText(r.target.substr(0, 4096));
  if (!r.version.empty()) {
    line += ' ';
    line += EscapeLogText(r.version);
  }
  line += "\" ";
  line += status == 0 ? "-" : std::to_string(status);
  line += ' ';
  line += std::to_string(bytes);
  line += ' ';
  line += took;
  return line;
}

}  // namespace kinesphere::internal
