// Headless Chromium driven through its DevTools protocol on a pipe, for
// the browser tests that press keys or type (player_test,
// serve_library_test): loopback pages only, every call bounded by its
// timeout, the browser it started ended by its pid.
#ifndef KINESPHERE_TESTS_DEVTOOLS_PIPE_H_
#define KINESPHERE_TESTS_DEVTOOLS_PIPE_H_

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "test_support.h"

namespace kinesphere::testing {

// Chromium driven through its DevTools protocol on a pipe
// (--remote-debugging-pipe: it reads commands on fd 3 and writes on fd 4,
// each message JSON ended by a NUL byte).
class DevTools {
 public:
  using json = nlohmann::json;
  ~DevTools() {
    if (pid_ <= 0) return;
    ::close(to_);
    ::close(from_);
    for (int i = 0; i < 50; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ::kill(pid_, SIGKILL);  // the browser this test started
    ::waitpid(pid_, nullptr, 0);
  }
  bool Start(const std::string& profile, std::string* err) {
    int in[2], out[2];
    if (::pipe(in) != 0 || ::pipe(out) != 0) {
      *err = "pipe failed";
      return false;
    }
    const std::string chromium = testing::ChromiumPath();
    const std::string user = "--user-data-dir=" + profile;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(in[0], 3);
      ::dup2(out[1], 4);
      const int null = ::open("/dev/null", O_RDWR);
      ::dup2(null, 0);
      ::dup2(null, 1);
      ::dup2(null, 2);
      ::execl(chromium.c_str(), chromium.c_str(), "--headless", "--no-sandbox",
              "--disable-gpu", "--no-first-run", "--disable-extensions",
              "--disable-dev-shm-usage", "--window-size=1400,1000",
              user.c_str(), "--remote-debugging-pipe", "about:blank",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(in[0]);
    ::close(out[1]);
    to_ = in[1];
    from_ = out[0];
    return pid_ > 0;
  }
  // A command's result (in the attached page when `session` is set), or
  // null after `timeout_s`; the events meanwhile go to `events`.
  json Call(const std::string& method, const json& params,
            double timeout_s = 15) {
    const int id = next_id_++;
    json msg = {{"id", id}, {"method", method}, {"params", params}};
    if (!session.empty()) msg["sessionId"] = session;
    const std::string text = msg.dump() + '\0';
    if (::write(to_, text.data(), text.size()) !=
        static_cast<ssize_t>(text.size()))
      return nullptr;
    const auto end = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(int(timeout_s * 1000));
    while (std::chrono::steady_clock::now() < end) {
      const std::size_t nul = buf_.find('\0');
      if (nul != std::string::npos) {
        json m = json::parse(buf_.substr(0, nul), nullptr, false);
        buf_.erase(0, nul + 1);
        if (m.contains("id") && m["id"] == id)
          return m.contains("result") ? m["result"] : json(nullptr);
        if (m.contains("method")) events.push_back(m);
        continue;
      }
      pollfd p{from_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char chunk[65536];
      const ssize_t n = ::read(from_, chunk, sizeof chunk);
      if (n <= 0) return nullptr;
      buf_.append(chunk, static_cast<std::size_t>(n));
    }
    return nullptr;
  }
  // `expression` evaluated in the page, by value.
  json Eval(const std::string& expression) {
    const json r = Call("Runtime.evaluate",
                        {{"expression", expression}, {"returnByValue", true}});
    return r.is_object() && r.contains("result") &&
                   r["result"].contains("value")
               ? r["result"]["value"]
               : json(nullptr);
  }
  void Key(const std::string& key, const std::string& code, int vk) {
    for (const char* type : {"keyDown", "keyUp"})
      Call("Input.dispatchKeyEvent", {{"type", type},
                                      {"key", key},
                                      {"code", code},
                                      {"windowsVirtualKeyCode", vk},
                                      {"nativeVirtualKeyCode", vk}});
  }
  std::string session;
  std::vector<json> events;

 private:
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1, next_id_ = 1;
  std::string buf_;
};

}  // namespace kinesphere::testing

#endif  // KINESPHERE_TESTS_DEVTOOLS_PIPE_H_
