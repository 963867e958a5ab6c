// Who may ask kinesphere-serve anything (issue 24):
//
//  - Host names. A request whose Host header names another server is
//    refused (421), pages and APIs alike, so that a web page elsewhere
//    cannot read the archive through DNS rebinding (a name of its own made
//    to resolve to this machine). Accepted: any IP address literal
//    (127.0.0.1, [::1], 10.0.0.5: a rebinding needs a name), `localhost`
//    and names under `.localhost`, the --host given when it is a name, this
//    machine's host name when the server listens on every address, and
//    the names added with --allow-host. Compared without the port and
//    ignoring case. A request without Host is accepted from HTTP/1.0 only.
//
//  - A token. With a token (--token-file), every request must carry it:
//    `Authorization: Bearer TOKEN`, or the session cookie a one-time link
//    sets (the server prints the link; each link works once and the next is
//    printed when it is used; the cookie lasts until the server stops).
//    Secrets are compared in constant time.
//
// Thread-safe (the one-time link under a mutex).
#ifndef KINESPHERE_SERVE_ACCESS_H_
#define KINESPHERE_SERVE_ACCESS_H_

#include <ctime>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "kinesphere/status.h"
#include "serve/http_server.h"

namespace kinesphere::internal {

// Whether a and b are equal, in time that depends on their lengths only.
bool ConstantTimeEquals(std::string_view a, std::string_view b);
// `bytes` random bytes from the system (getrandom), as hex.
std::string RandomHex(int bytes);

// The host part of a Host header ("Name:8080" -> "name", "[::1]:80" ->
// "::1"), lower-cased; "" when malformed.
std::string HostOfHeader(std::string_view host);
bool IsIpLiteral(std::string_view host);
// Whether `host` is a wildcard address (0.0.0.0, ::): every address of
// the machine.
bool IsWildcard(std::string_view host);
// Whether `host` is a loopback address or `localhost`.
bool IsLoopback(std::string_view host);

// Who may see the archive must be chosen beyond loopback: a `host` that is
// not a loopback address needs a token or an explicit public (--public);
// InvalidArgument saying so otherwise.
Status CheckExposure(const std::string& host, bool has_token, bool is_public);

// Reads the token file: its first line, trimmed. InvalidArgument when it
// is shorter than 16 bytes or readable by every user of the machine
// (saying how to make a good one); NotFound / IOError naming it.
Result<std::string> ReadTokenFile(const std::string& path);

inline constexpr const char* kSessionCookie = "kinesphere_session";

class Access {
 public:
  // `listen_host` as given to --host; `token` "" for none.
  Access(const std::string& listen_host,
         const std::vector<std::string>& allowed_hosts, std::string token);

  // The Host check (see the top of this file).
  bool HostAllowed(const HttpRequest& r) const;
  // The names accepted besides IP addresses, for the 421 message.
  std::string AcceptedNames() const;

  bool needs_token() const { return !token_.empty(); }
  // Whether the request carries the token or the session cookie (always
  // true without a token).
  bool Authorized(const HttpRequest& r) const;
  // The current one-time key (for the link /login?once=KEY).
  std::string OneTimeKey() const;
  // Uses up `key` when it is the current one: true, and a new key is made
  // (OneTimeKey); false otherwise.
  bool UseOneTimeKey(std::string_view key);
  // The session cookie's value.
  const std::string& session() const { return session_; }

 private:
  std::vector<std::string> names_;  // lower-cased
  std::string token_;
  std::string session_;
  mutable std::mutex mu_;
  std::string once_;  // guarded by mu_
};

// One line of the request log, in the common log format with the
// duration added:
//   CLIENT - - [21/Dec/2025:10:00:00 +0000] "GET /target HTTP/1.1" 200 1234
//   0.0012
// Every byte of the request outside printable ASCII is written as \xHH (and
// " and \ as \" and \\), so that no client can put control sequences into
// an operator's terminal or split a line. `status` 0 is written as "-"
// (closed without an answer).
std::string AccessLogLine(const HttpRequest& r, int status, std::size_t bytes,
                          double seconds, std::time_t now);
std::string EscapeLogText(std::string_view s);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_ACCESS_H_
