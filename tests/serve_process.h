// kinesphere-serve run as a process of its own for the tests that need one
// (a descriptor limit of its own, the program's output and exit status):
// started with fork/exec, its first lines read until it says where it
// serves, stopped (SIGTERM, then SIGKILL) by its pid when the object dies.
// Header-only; bounded: Start waits at most `timeout_s`.
#ifndef KINESPHERE_TESTS_SERVE_PROCESS_H_
#define KINESPHERE_TESTS_SERVE_PROCESS_H_

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

namespace kinesphere::testing {

class ServeProcess {
 public:
  ServeProcess() = default;
  ~ServeProcess() { Stop(); }
  ServeProcess(const ServeProcess&) = delete;
  ServeProcess& operator=(const ServeProcess&) = delete;

  // Runs `program` with `args`, its stdout and stderr read through pipes;
  // with `max_fds` > 0 under that RLIMIT_NOFILE; `env` entries
  // ("NAME=VALUE") added to the environment. Reads stdout until a line
  // holds "http://" (port() then parses it) or the process ends or
  // `timeout_s` passes: false then, with output() and exit_code().
  bool Start(const std::string& program, const std::vector<std::string>& args,
             int max_fds = 0, const std::vector<std::string>& env = {},
             double timeout_s = 20) {
    if (!Spawn(program, args, max_fds, env)) return false;
    return WaitForUrl(timeout_s);
  }

  // Runs it and returns at once (a program that prints no URL).
  bool Spawn(const std::string& program, const std::vector<std::string>& args,
             int max_fds = 0, const std::vector<std::string>& env = {}) {
    int out[2], err[2];
    if (pipe2(out, O_CLOEXEC) != 0 || pipe2(err, O_CLOEXEC) != 0) return false;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], 1);
      dup2(err[1], 2);
      if (max_fds > 0) {
        rlimit r{static_cast<rlim_t>(max_fds), static_cast<rlim_t>(max_fds)};
        setrlimit(RLIMIT_NOFILE, &r);
      }
      for (const std::string& e : env) putenv(const_cast<char*>(e.c_str()));
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(program.c_str()));
      for (const std::string& a : args)
        argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(program.c_str(), argv.data());
      _exit(127);
    }
    ::close(out[1]);
    ::close(err[1]);
    out_fd_ = out[0];
    err_fd_ = err[0];
    return pid_ > 0;
  }

 private:
  bool WaitForUrl(double timeout_s) {
    const auto end =
        std::chrono::steady_clock::now() +
        std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
    while (std::chrono::steady_clock::now() < end) {
      pollfd p[2] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}};
      if (poll(p, 2, 100) < 0) break;
      bool closed = false;
      for (int i = 0; i < 2; ++i) {
        if (!(p[i].revents & (POLLIN | POLLHUP))) continue;
        char buf[4096];
        const ssize_t n = read(p[i].fd, buf, sizeof buf);
        if (n <= 0) {
          closed = true;
          continue;
        }
        (i == 0 ? out_ : err_).append(buf, static_cast<std::size_t>(n));
      }
      const std::size_t at = out_.find("http://");
      if (at != std::string::npos && out_.find('\n', at) != std::string::npos) {
        const std::size_t colon = out_.find(
            ':', out_.find(']', at) == std::string::npos ? at + 7
                                                         : out_.find(']', at));
        port_ = std::atoi(out_.c_str() + colon + 1);
        return port_ > 0;
      }
      if (closed) break;
    }
    Wait();
    return false;
  }

 public:
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  // What it wrote so far (stdout, then stderr), reading what is waiting.
  std::string output() {
    Drain();
    return out_ + err_;
  }
  std::string err() {
    Drain();
    return err_;
  }
  int exit_code() const { return exit_code_; }
  bool alive() const { return pid_ > 0 && ::kill(pid_, 0) == 0; }

  // Waits for it to end (at most 10 s, then SIGKILL); its exit status.
  int Wait() {
    if (pid_ <= 0) return exit_code_;
    int status = 0;
    for (int i = 0; i < 100; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        pid_ = -1;
        Drain();
        return exit_code_;
      }
      usleep(100000);
    }
    ::kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return exit_code_ = -1;
  }
  void Stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      Wait();
    }
    for (int* fd : {&out_fd_, &err_fd_})
      if (*fd >= 0) {
        ::close(*fd);
        *fd = -1;
      }
  }

 private:
  void Drain() {
    for (auto [fd, s] :
         {std::pair<int, std::string*>{out_fd_, &out_}, {err_fd_, &err_}}) {
      if (fd < 0) continue;
      char buf[4096];
      for (;;) {
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, 0) <= 0) break;
        const ssize_t n = read(fd, buf, sizeof buf);
        if (n <= 0) break;
        s->append(buf, static_cast<std::size_t>(n));
      }
    }
  }

  pid_t pid_ = -1;
  int out_fd_ = -1, err_fd_ = -1;
  int port_ = 0;
  int exit_code_ = -1;
  std::string out_, err_;
};

}  // namespace kinesphere::testing

#endif  // KINESPHERE_TESTS_SERVE_PROCESS_H_
