// Tests of kinesphere-serve's HTTP layer (src/serve/http_server.cc) with a
// small handler of the test's own: the attacks of issue 19 (10, 11, 13)
// and issue 24 (8) on loopback, each bounded to a few seconds. Attackers
// connect from 127.0.0.2 and up, the victim from 127.0.0.1: two clients to
// the per-client limit, as two machines would be.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "loopback_http.h"
#include "serve/http_server.h"

namespace kinesphere::internal {
namespace {

using Clock = std::chrono::steady_clock;
using testing::ConnectFrom;
using testing::HttpConnection;
using testing::HttpGet;
using testing::PeerClosed;
using testing::SendAll;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// /big: 200 KB; /throw: an exception; /oom: std::bad_alloc; /heavy: the
// heavy pool, waiting until released; anything else: "ok PATH".
class TestHandler : public HttpHandler {
 public:
  Work Classify(const HttpRequest& r, HttpResponse* now) override {
    if (r.path == "/early") {
      now->status = 418;
      now->body = "early";
      return Work::kAnswered;
    }
    return r.path == "/heavy" ? Work::kHeavy : Work::kCheap;
  }
  HttpResponse Serve(const HttpRequest& r) override {
    HttpResponse res;
    res.content_type = "text/plain";
    if (r.path == "/throw") throw std::runtime_error("boom");
    if (r.path == "/oom") throw std::bad_alloc();
    if (r.path == "/heavy") {
      std::unique_lock<std::mutex> lock(mu);
      ++heavy_running;
      cv.notify_all();
      cv.wait_for(lock, std::chrono::seconds(10), [&] { return released; });
      --heavy_running;
    }
    res.body = r.path == "/big" ? std::string(200000, 'x') : "ok " + r.path;
    return res;
  }
  HttpResponse Refusal(const HttpRequest&, int status,
                       const std::string& message) override {
    HttpResponse res;
    res.status = status;
    res.content_type = "text/plain";
    res.body = message;
    return res;
  }
  void Log(const HttpRequest& r, int status, std::size_t, double) override {
    std::lock_guard<std::mutex> lock(mu);
    logged.push_back(std::to_string(status) + " " + r.target);
  }
  void Release() {
    std::lock_guard<std::mutex> lock(mu);
    released = true;
    cv.notify_all();
  }
  bool WaitHeavy(int n) {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, std::chrono::seconds(5),
                       [&] { return heavy_running >= n; });
  }

  std::mutex mu;
  std::condition_variable cv;
  int heavy_running = 0;
  bool released = false;
  std::vector<std::string> logged;
};

struct Running {
  TestHandler handler;
  std::unique_ptr<HttpServer> server;
  explicit Running(HttpOptions o = {}) {
    o.host = "127.0.0.1";
    o.port = 0;
    Result<std::unique_ptr<HttpServer>> s = HttpServer::Start(o, &handler);
    EXPECT_TRUE(s.ok()) << s.status().message();
    if (s.ok()) server = std::move(s).value();
  }
  ~Running() {
    handler.Release();
    if (server) server->Stop();
  }
  int port() const { return server->port(); }
};

HttpOptions Small() {
  HttpOptions o;
  o.threads = 2;
  o.heavy_threads = 1;
  o.idle_timeout_s = 2;
  o.head_deadline_s = 1;
  return o;
}

TEST(HttpServer, AnswersKeepsConnectionsAliveAndServesPipelinedRequests) {
  Running r(Small());
  ASSERT_TRUE(r.server);
  HttpConnection c(r.port());
  ASSERT_TRUE(c.ok());
  for (int i = 0; i < 3; ++i) {
    const testing::HttpReply a = c.Get("/x" + std::to_string(i));
    EXPECT_EQ(a.status, 200) << a.error;
    EXPECT_EQ(a.body, "ok /x" + std::to_string(i));
    EXPECT_EQ(a.Header("connection").find("close"), std::string::npos);
  }
  // Regression (issue 24, 8): three requests in one write, three answers
  // in order (cpp-httplib answered the first and dropped the others).
  HttpConnection p(r.port());
  std::string three;
  for (const char* t : {"/a", "/b", "/c"})
    three += std::string("GET ") + t + " HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_TRUE(SendAll(p.fd(), three));
  for (const char* t : {"/a", "/b", "/c"}) {
    const testing::HttpReply a = p.ReadReply();
    EXPECT_EQ(a.status, 200) << t << ": " << a.error;
    EXPECT_EQ(a.body, std::string("ok ") + t);
  }
  // HEAD: the headers without the body.
  const testing::HttpReply h = c.Request("HEAD", "/big");
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(h.Header("content-length"), "200000");
  EXPECT_TRUE(h.body.empty());
  EXPECT_EQ(c.Get("/after-head").body, "ok /after-head");
}

// Regression (issue 19, 10): 64 sockets that connect and send nothing held
// cpp-httplib's 4 workers (nobody answered for over 60 s; 8 of them delayed
// a request by 8.8 s). Idle and trickling connections now cost a socket
// each, never a worker; a client's extra connections are closed at once,
// and the head deadline closes a trickle however slow.
TEST(HttpServer, IdleAndSlowClientsDoNotDelayOthers) {
  HttpOptions o = Small();
  o.per_client_connections = 8;
  Running r(o);
  ASSERT_TRUE(r.server);
  std::vector<int> idle, slow;
  for (int i = 0; i < 64; ++i)
    idle.push_back(ConnectFrom("127.0.0.2", r.port()));
  for (int i = 0; i < 8; ++i) {
    slow.push_back(ConnectFrom("127.0.0.3", r.port()));
    SendAll(slow.back(), "GET / HTTP/1.1\r\nHost: x\r\nX-Slow: ");
  }
  for (int i = 0; i < 5; ++i) {
    const auto t0 = Clock::now();
    const testing::HttpReply a = HttpGet(r.port(), "/victim");
    EXPECT_EQ(a.status, 200) << a.error;
    EXPECT_LT(Since(t0), 0.5) << "the victim waited behind idle clients";
  }
  // The trickle goes on, a byte at a time: the head deadline (1 s) closes
  // it anyway.
  const auto t0 = Clock::now();
  bool all_closed = true;
  for (int s : slow) {
    SendAll(s, "a");
    all_closed = PeerClosed(s, 3.0) && all_closed;
  }
  EXPECT_TRUE(all_closed);
  EXPECT_LT(Since(t0), 3.0);
  // Of the 64 idle ones, the ninth and later were closed at once, the rest
  // at the deadline.
  int closed = 0;
  for (int s : idle) closed += PeerClosed(s, 2.5);
  EXPECT_EQ(closed, 64);
  for (int s : idle) ::close(s);
  for (int s : slow) ::close(s);
  EXPECT_EQ(HttpGet(r.port(), "/still").status, 200);
}

// Regression (issue 19, 11): an endless header line grew cpp-httplib's
// line buffer until std::bad_alloc ended the process. The head is bounded:
// 431 (headers) or 414 (the request line), and the connection closed.
TEST(HttpServer, AnEndlessHeaderOrUrlIsRefusedNotRead) {
  HttpOptions o = Small();
  o.max_head_bytes = 8192;
  // The bound on size is under test, not the deadline: a loaded machine
  // (the suite runs Chromium beside it) must not shut the heads first.
  o.head_deadline_s = 10;
  Running r(o);
  ASSERT_TRUE(r.server);
  const int s = ConnectFrom("127.0.0.2", r.port());
  ASSERT_GE(s, 0);
  SendAll(s, "GET / HTTP/1.1\r\nHost: x\r\nX-Endless: ");
  const std::string chunk(4096, 'a');
  std::size_t sent = 0;
  while (sent < (64u << 20) && SendAll(s, chunk)) sent += chunk.size();
  EXPECT_LT(sent, 4u << 20) << "the server kept reading the header";
  ::close(s);
  // Many headers, each small, count towards the same bound.
  HttpConnection many(r.port(), "127.0.0.3");
  std::string req = "GET / HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 2000; ++i) req += "X-" + std::to_string(i) + ": 1\r\n";
  SendAll(many.fd(), req + "\r\n");
  EXPECT_EQ(many.ReadReply().status, 431);
  HttpConnection url(r.port(), "127.0.0.4");
  SendAll(url.fd(), "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n\r\n");
  EXPECT_EQ(url.ReadReply().status, 414);
  EXPECT_EQ(HttpGet(r.port(), "/still").status, 200);
}

// Regression (issue 19, 11): `Range: bytes=0-,0-,...` made cpp-httplib
// build every part of a generated answer in memory (2600 parts of a 60 KB
// list: 158 MB). Ranges are not served: the whole answer, once.
TEST(HttpServer, RangesAreIgnoredAndTheAnswerSentOnce) {
  Running r(Small());
  ASSERT_TRUE(r.server);
  std::string ranges = "bytes=0-";
  for (int i = 0; i < 2000; ++i) ranges += ",0-";
  const testing::HttpReply a = HttpGet(r.port(), "/big", {{"Range", ranges}});
  EXPECT_EQ(a.status, 200);
  EXPECT_EQ(a.body.size(), 200000u);
  EXPECT_EQ(a.Header("accept-ranges"), "none");
}

TEST(HttpServer, ABodyIs413AndAnExceptionFailsOneRequestAlone) {
  Running r(Small());
  ASSERT_TRUE(r.server);
  HttpConnection c(r.port());
  SendAll(c.fd(),
          "POST /x HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\nhello");
  EXPECT_EQ(c.ReadReply().status, 413);
  HttpConnection chunked(r.port());
  SendAll(chunked.fd(),
          "POST /x HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n");
  EXPECT_EQ(chunked.ReadReply().status, 413);
  EXPECT_EQ(HttpGet(r.port(), "/throw").status, 500);
  EXPECT_EQ(HttpGet(r.port(), "/oom").status, 503);
  EXPECT_EQ(HttpGet(r.port(), "/early").status, 418);
  EXPECT_EQ(HttpGet(r.port(), "/still").status, 200);
}

// Heavy requests run apart: while the heavy pool is busy, cheap requests
// are answered at once; a full heavy queue is a 503, not a wait.
TEST(HttpServer, HeavyWorkRunsApartAndAFullQueueIs503) {
  HttpOptions o = Small();
  o.heavy_threads = 1;
  o.queue_per_worker = 1;
  Running r(o);
  ASSERT_TRUE(r.server);
  std::vector<std::thread> heavy;
  std::atomic<int> ok{0};
  const auto ask = [&](int i) {
    heavy.emplace_back([&, i] {
      if (HttpGet(r.port(), "/heavy", {}, "127.0.0." + std::to_string(10 + i))
              .status == 200)
        ++ok;
    });
  };
  ask(0);  // running
  ASSERT_TRUE(r.handler.WaitHeavy(1));
  ask(1);  // queued
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = Clock::now();
  EXPECT_EQ(HttpGet(r.port(), "/cheap").status, 200);
  EXPECT_LT(Since(t0), 0.5);
  const testing::HttpReply busy = HttpGet(r.port(), "/heavy");
  EXPECT_EQ(busy.status, 503);
  EXPECT_NE(busy.body.find("busy"), std::string::npos) << busy.body;
  r.handler.Release();
  for (std::thread& t : heavy) t.join();
  EXPECT_EQ(ok.load(), 2);
}

// Issue 19, 13: connections from many addresses up to the server's limit
// (its share of the descriptors): a new client is still let in within a
// moment (the longest idle are closed), and all is well after.
TEST(HttpServer, AFloodOfConnectionsFromManyClientsLeavesRoomForANewOne) {
  HttpOptions o = Small();
  o.max_connections = 24;
  o.idle_timeout_s = 30;  // so that only the shedding frees room
  o.head_deadline_s = 30;
  Running r(o);
  ASSERT_TRUE(r.server);
  EXPECT_EQ(r.server->max_connections(), 24);
  std::vector<int> flood;
  // 140: the 24 served and the rest in the kernel's backlog (128).
  for (int i = 0; i < 140; ++i) {
    const int s =
        ConnectFrom("127.0.1." + std::to_string(2 + i % 100), r.port(), 0.5);
    if (s >= 0) flood.push_back(s);
  }
  const auto t0 = Clock::now();
  const testing::HttpReply a =
      HttpGet(r.port(), "/victim", {}, "127.0.0.1", 10);
  EXPECT_EQ(a.status, 200) << a.error;
  EXPECT_LT(Since(t0), 5.0);
  for (int s : flood) ::close(s);
  EXPECT_EQ(HttpGet(r.port(), "/after").status, 200);
}

TEST(HttpServer, EveryRequestIsLoggedOnceAndAHeadNeverFinishedToo) {
  Running r(Small());
  ASSERT_TRUE(r.server);
  EXPECT_EQ(HttpGet(r.port(), "/one?x=1").status, 200);
  const int s = ConnectFrom("127.0.0.2", r.port());
  SendAll(s, "GET /unfinished HTTP/1.1\r\nHost: x\r\n");
  EXPECT_TRUE(PeerClosed(s, 3.0));  // the head deadline
  ::close(s);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::lock_guard<std::mutex> lock(r.handler.mu);
  EXPECT_EQ(r.handler.logged,
            (std::vector<std::string>{"200 /one?x=1", "0 /unfinished"}));
}

TEST(HttpServer, StartSaysWhyAnAddressCannotBeUsed) {
  TestHandler h;
  HttpOptions o;
  o.host = "127.0.0.1";
  o.port = 0;
  Result<std::unique_ptr<HttpServer>> first = HttpServer::Start(o, &h);
  ASSERT_TRUE(first.ok());
  o.port = (*first)->port();
  Result<std::unique_ptr<HttpServer>> second = HttpServer::Start(o, &h);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.status().message().find("in use"), std::string::npos)
      << second.status().message();
  o.port = 0;
  o.host = "192.0.2.1";  // TEST-NET: not this machine's
  Result<std::unique_ptr<HttpServer>> foreign = HttpServer::Start(o, &h);
  ASSERT_FALSE(foreign.ok());
  EXPECT_NE(foreign.status().message().find("not an address of this machine"),
            std::string::npos)
      << foreign.status().message();
  o.host = "no such host name.invalid";
  EXPECT_EQ(HttpServer::Start(o, &h).status().code(),
            Status::Code::kInvalidArgument);
}

TEST(HttpServer, PercentDecodeKeepsMalformedEscapes) {
  EXPECT_EQ(PercentDecode("a%20b%2Fc", false), "a b/c");
  EXPECT_EQ(PercentDecode("a+b", true), "a b");
  EXPECT_EQ(PercentDecode("a+b", false), "a+b");
  EXPECT_EQ(PercentDecode("100%", false), "100%");
  EXPECT_EQ(PercentDecode("%zz%4", false), "%zz%4");
}

}  // namespace
}  // namespace kinesphere::internal
