// Tests of the player (issue 23 §1): the performance page's player element
// and script (src/serve/pages.cc, src/serve/static/player.js), the motion
// API (src/serve/handlers.cc), and the player itself in headless Chromium
// (loopback only; skipped when Chromium is absent): it loads without a
// console error, plays under virtual time from #t=1&play with the curve's
// cursor, opens #t= at the API's frame, and steps a frame on a key press
// (through Chromium's DevTools protocol on a pipe, so that the page holds no
// test code). Set KINESPHERE_SCREENSHOT_DIR to keep a screenshot.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "devtools_pipe.h"
#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/serve.h"
#include "loopback_http.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::DevTools;
using testing::Quote;
using testing::TempDir;

// Two synthetic dances of 10 s at 60 fps, indexed.
struct PlayerArchive {
  TempDir dir;
  std::string db = dir.file("p.db");
  std::vector<PerformanceRecord> takes;
  PlayerArchive() {
    fs::create_directories(dir.path() / "takes");
    for (int i = 0; i < 2; ++i) {
      synth::SynthOptions o;
      o.frames = 600;
      o.fps = 60;
      o.dance = true;
      o.seed = 7 + i;
      testing::WriteFile(dir.file("takes/dance" + std::to_string(i) + ".bvh"),
                         synth::SynthesizeBvh(o));
    }
    IngestOptions io;
    io.db_path = db;
    io.paths = {dir.file("takes")};
    io.jobs = 1;
    Result<IngestReport> r = Ingest(io);
    EXPECT_TRUE(r.ok()) << r.status().message();
    auto c = Catalog::Open(db, false);
    EXPECT_TRUE(c.ok());
    takes = *(*c)->List();
  }
};

std::unique_ptr<Server> Start(const std::string& db) {
  ServeOptions o;
  o.db_path = db;
  o.port = 0;
  Result<std::unique_ptr<Server>> s = Server::Start(o);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? std::move(s).value() : nullptr;
}

std::string Attr(const std::string& html, const std::string& element_re,
                 const std::string& name) {
  const std::regex tag("<" + element_re + "[^>]*>");
  std::smatch m;
  if (!std::regex_search(html, m, tag)) return "";
  const std::string t = m.str();
  const std::regex a(" " + name + "=\"([^\"]*)\"");
  return std::regex_search(t, m, a) ? m[1].str() : "";
}

TEST(Player, ThePageCarriesThePlayerAndTheScriptIsTheServersOwn) {
  PlayerArchive a;
  auto s = Start(a.db);
  ASSERT_NE(s, nullptr);
  const std::string id = std::to_string(a.takes[0].id);
  const testing::HttpReply page =
      testing::HttpGet(s->port(), "/performances/" + id);
  ASSERT_EQ(page.status, 200) << page.body;
  const std::string player = "section id=\"player\"";
  EXPECT_EQ(Attr(page.body, player, "data-fps"), "60");
  EXPECT_EQ(Attr(page.body, player, "data-frames"), "600");
  EXPECT_EQ(Attr(page.body, player, "data-frame"), "0");
  EXPECT_EQ(Attr(page.body, player, "data-motion"),
            "../api/performances/" + id + "/motion");
  EXPECT_FALSE(Attr(page.body, player, "data-keyframes").empty());
  EXPECT_NE(page.body.find("<script src=\"../static/player.js\" defer>"),
            std::string::npos);
  // Without script the page still reads: the figures and the table.
  EXPECT_NE(page.body.find("class=\"figure "), std::string::npos);
  EXPECT_NE(page.body.find("<a href=\"#t="), std::string::npos);
  const std::string csp = page.Header("content-security-policy");
  EXPECT_NE(csp.find("script-src 'self';"), std::string::npos) << csp;
  const testing::HttpReply js =
      testing::HttpGet(s->port(), "/static/player.js");
  ASSERT_EQ(js.status, 200);
  EXPECT_EQ(js.Header("content-type").rfind("text/javascript", 0), 0u);
  EXPECT_NE(js.body.find("data-frame"), std::string::npos);
  EXPECT_EQ(testing::HttpGet(s->port(), "/static/nothing.js").status, 404);
  EXPECT_EQ(testing::HttpGet(s->port(), "/static/player.js?x=1").status, 400);
}

TEST(Player, TheMotionApiAnswersAtARateAndSaysWhenTheFileIsGone) {
  PlayerArchive a;
  auto s = Start(a.db);
  ASSERT_NE(s, nullptr);
  const std::string id = std::to_string(a.takes[0].id);
  const std::string api = "/api/performances/" + id + "/motion";
  const testing::HttpReply full = testing::HttpGet(s->port(), api);
  ASSERT_EQ(full.status, 200) << full.body;
  EXPECT_EQ(full.Header("content-type"), "application/octet-stream");
  ASSERT_GT(full.body.size(), 64u);
  EXPECT_EQ(full.body.substr(0, 4), "KSMO");
  std::uint32_t n = 0;
  std::memcpy(&n, full.body.data() + 8, 4);
  EXPECT_EQ(n, 600u);
  const testing::HttpReply slow = testing::HttpGet(s->port(), api + "?fps=20");
  ASSERT_EQ(slow.status, 200);
  std::memcpy(&n, slow.body.data() + 8, 4);
  EXPECT_EQ(n, 200u);
  // Cached: the same bytes again.
  EXPECT_EQ(testing::HttpGet(s->port(), api).body, full.body);
  EXPECT_EQ(testing::HttpGet(s->port(), api + "?points=file").status, 200);
  EXPECT_EQ(testing::HttpGet(s->port(), api + "?points=joints").status, 400);
  EXPECT_EQ(testing::HttpGet(s->port(), api + "?fps=0").status, 400);
  EXPECT_EQ(testing::HttpGet(s->port(), "/api/performances/999/motion").status,
            404);
  // The other take's file gone (after its motion was cached): said
  // plainly; its page still shows its key-frame figures.
  const std::string other = std::to_string(a.takes[1].id);
  ASSERT_EQ(
      testing::HttpGet(s->port(), "/api/performances/" + other + "/motion")
          .status,
      200);
  fs::remove(a.takes[1].path);
  const testing::HttpReply gone =
      testing::HttpGet(s->port(), "/api/performances/" + other + "/motion");
  EXPECT_EQ(gone.status, 404);
  EXPECT_NE(gone.body.find("gone since it was indexed"), std::string::npos)
      << gone.body;
  EXPECT_NE(gone.body.find("key-frame figures"), std::string::npos);
  const testing::HttpReply page =
      testing::HttpGet(s->port(), "/performances/" + other);
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("class=\"figure "), std::string::npos);
}

// ----- In the browser.

struct Browser {
  std::string dom, log;
};
// Loads `url` in headless Chromium for `virtual_ms` of virtual time (timers
// and performance.now run on it) and returns the DOM and Chromium's log
// (console messages are logged as "INFO:CONSOLE").
Browser LoadWithVirtualTime(const std::string& url, int virtual_ms,
                            std::string* err, const std::string& shot = "") {
  TempDir tmp;
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --no-first-run "
      "--disable-extensions --disable-dev-shm-usage --enable-logging=stderr "
      "--v=0 --user-data-dir=" +
      Quote(tmp.file("profile")) + " --window-size=1400,1000 " +
      "--virtual-time-budget=" + std::to_string(virtual_ms) + " ";
  const std::string out = tmp.file("dom"), log = tmp.file("log");
  const std::string cmd = "timeout 60 " + Quote(testing::ChromiumPath()) +
                          flags + "--dump-dom " + Quote(url) + " >" +
                          Quote(out) + " 2>" + Quote(log) + " </dev/null";
  Browser b;
  const int rc = std::system(cmd.c_str());
  b.log = testing::ReadFile(log);
  if (!WIFEXITED(rc) || WEXITSTATUS(rc) != 0) {
    *err = "chromium failed (" + std::to_string(rc) + "): " + b.log;
    return b;
  }
  b.dom = testing::ReadFile(out);
  if (!shot.empty()) {
    const std::string s = "timeout 60 " + Quote(testing::ChromiumPath()) +
                          flags + "--screenshot=" + Quote(shot) + " " +
                          Quote(url) + " >/dev/null 2>&1 </dev/null";
    (void)std::system(s.c_str());
  }
  return b;
}

std::vector<std::string> ConsoleLines(const std::string& log) {
  std::vector<std::string> out;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);)
    if (line.find(":CONSOLE") != std::string::npos) out.push_back(line);
  return out;
}

#define SKIP_WITHOUT_CHROMIUM()                                         \
  if (testing::ChromiumPath().empty())                                  \
  GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh " \
                  "installs it): browser test skipped"

TEST(Player, InChromiumItPlaysFromTheUrlsMomentUnderVirtualTime) {
  SKIP_WITHOUT_CHROMIUM();
  PlayerArchive a;
  auto s = Start(a.db);
  ASSERT_NE(s, nullptr);
  const std::string page = "http://127.0.0.1:" + std::to_string(s->port()) +
                           "/performances/" + std::to_string(a.takes[0].id);
  const char* keep = std::getenv("KINESPHERE_SCREENSHOT_DIR");
  std::string err;
  const Browser still = LoadWithVirtualTime(page + "#t=1", 3000, &err);
  ASSERT_FALSE(still.dom.empty()) << err;
  const std::string player = "section id=\"player\"";
  EXPECT_EQ(Attr(still.dom, player, "data-ready"), "1")
      << still.dom.substr(0, 4000);
  EXPECT_EQ(Attr(still.dom, player, "data-frame"), "60");  // 1 s at 60 fps
  const Browser played = LoadWithVirtualTime(
      page + "#t=1&play", 3000, &err,
      keep ? std::string(keep) + "/player.png" : std::string());
  ASSERT_FALSE(played.dom.empty()) << err;
  EXPECT_TRUE(ConsoleLines(played.log).empty())
      << "console: " << ConsoleLines(played.log).front();
  const int frame = std::stoi("0" + Attr(played.dom, player, "data-frame"));
  // Three seconds of virtual time from 1 s: well past 1 s, about 4 s
  // (Chromium may run on a little after the budget, before the dump).
  EXPECT_GE(frame, 150) << "data-frame " << frame;
  EXPECT_LT(frame, 600);
  // The curve's cursor follows.
  EXPECT_EQ(Attr(played.dom, "div class=\"cursor\"", "data-frame"),
            std::to_string(frame));
  const auto left = [&](const std::string& dom) {
    std::smatch m;
    const std::regex l("class=\"cursor\"[^>]*left: ([0-9.]+)px");
    return std::regex_search(dom, m, l) ? std::stod(m[1].str()) : -1.0;
  };
  EXPECT_GT(left(played.dom), left(still.dom) + 50);
}

TEST(Player, InChromiumTheFrameShownAtATimeIsTheApis) {
  SKIP_WITHOUT_CHROMIUM();
  PlayerArchive a;
  auto s = Start(a.db);
  ASSERT_NE(s, nullptr);
  const std::string id = std::to_string(a.takes[0].id);
  const json curve = json::parse(
      testing::HttpGet(s->port(), "/api/performances/" + id + "/curve").body);
  for (double t : {2.5, 7.013}) {
    // The API's frame at t: the one whose time is nearest.
    const json& times = curve["curve"]["time_s"];
    int want = 0;
    for (std::size_t f = 0; f < times.size(); ++f)
      if (std::abs(times[f].get<double>() - t) <
          std::abs(times[want].get<double>() - t))
        want = static_cast<int>(f);
    std::string err;
    char frag[32];
    std::snprintf(frag, sizeof frag, "#t=%g", t);
    const Browser b =
        LoadWithVirtualTime("http://127.0.0.1:" + std::to_string(s->port()) +
                                "/performances/" + id + frag,
                            1500, &err);
    ASSERT_FALSE(b.dom.empty()) << err;
    EXPECT_EQ(Attr(b.dom, "section id=\"player\"", "data-frame"),
              std::to_string(want))
        << frag;
  }
}

// Issue 23 §2: on the compare page both takes play, B's frame following
// A's through the alignment (the compare API's path).
TEST(Player, InChromiumTheComparedTakeFollowsTheAlignment) {
  SKIP_WITHOUT_CHROMIUM();
  PlayerArchive a;
  auto s = Start(a.db);
  ASSERT_NE(s, nullptr);
  const std::string ids = "a=" + std::to_string(a.takes[0].id) +
                          "&b=" + std::to_string(a.takes[1].id);
  const testing::HttpReply api =
      testing::HttpGet(s->port(), "/api/compare?" + ids);
  ASSERT_EQ(api.status, 200) << api.body;
  const json path = json::parse(api.body)["alignment"]["path"];
  std::string err;
  const Browser b =
      LoadWithVirtualTime("http://127.0.0.1:" + std::to_string(s->port()) +
                              "/compare?" + ids + "#t=5",
                          1500, &err);
  ASSERT_FALSE(b.dom.empty()) << err;
  EXPECT_TRUE(ConsoleLines(b.log).empty()) << ConsoleLines(b.log).front();
  const std::string player = "section id=\"player\"";
  EXPECT_EQ(Attr(b.dom, player, "data-frame"), "300");
  // A's sample 150 (5 s at 30 Hz): B's aligned time, at B's 60 fps.
  const double tb = path[150]["b_time_s"].get<double>();
  const int want = static_cast<int>(std::lround(tb * 60));
  const int got = std::stoi("0" + Attr(b.dom, player, "data-frame-b"));
  EXPECT_NEAR(got, want, 1) << "B at " << tb << " s";
}

TEST(Player, InChromiumAKeyStepsAFrameAndBracketsGoToKeyFrames) {
  SKIP_WITHOUT_CHROMIUM();
  PlayerArchive a;
  auto s = Start(a.db);
  ASSERT_NE(s, nullptr);
  TempDir tmp;
  DevTools dt;
  std::string err;
  ASSERT_TRUE(dt.Start(tmp.file("profile"), &err)) << err;
  const json target = dt.Call("Target.createTarget", {{"url", "about:blank"}});
  ASSERT_TRUE(target.is_object() && target.contains("targetId"))
      << "no DevTools answer from chromium";
  const json attached =
      dt.Call("Target.attachToTarget",
              {{"targetId", target["targetId"]}, {"flatten", true}});
  ASSERT_TRUE(attached.is_object() && attached.contains("sessionId"));
  dt.session = attached["sessionId"].get<std::string>();
  dt.Call("Runtime.enable", json::object());
  const std::string id = std::to_string(a.takes[0].id);
  dt.Call("Page.navigate",
          {{"url", "http://127.0.0.1:" + std::to_string(s->port()) +
                       "/performances/" + id + "#t=2"}});
  json ready;
  for (int i = 0; i < 100 && ready != "1"; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ready = dt.Eval(
        "(document.getElementById('player') || {getAttribute: () => null})"
        ".getAttribute('data-ready')");
  }
  ASSERT_EQ(ready, "1") << "the player did not load";
  const auto frame = [&] {
    const json v =
        dt.Eval("document.getElementById('player').getAttribute('data-frame')");
    return v.is_string() ? std::stoi(v.get<std::string>()) : -1;
  };
  ASSERT_EQ(frame(), 120);
  dt.Key("ArrowRight", "ArrowRight", 39);
  EXPECT_EQ(frame(), 121);
  dt.Key("ArrowLeft", "ArrowLeft", 37);
  dt.Key("ArrowLeft", "ArrowLeft", 37);
  EXPECT_EQ(frame(), 119);
  // ] goes to the next selected key-frame after the frame shown.
  const json keys = dt.Eval(
      "document.getElementById('player').getAttribute('data-keyframes')");
  ASSERT_TRUE(keys.is_string());
  int next = -1;
  std::istringstream in(keys.get<std::string>());
  for (std::string k; in >> k;) {
    const int f = std::stoi(k.substr(0, k.find(':')));
    if (f > 119) {
      next = f;
      break;
    }
  }
  ASSERT_GT(next, 0);
  dt.Key("]", "BracketRight", 221);
  EXPECT_EQ(frame(), next);
  // A click on the curve goes there; one on a key-frame's figure in the
  // picture below goes to that key-frame.
  const auto click_at = [&](const std::string& element) {
    const json r = dt.Eval("(function () { var e = " + element +
                           "; e.scrollIntoView({block: 'center'}); var r = "
                           "e.getBoundingClientRect(); return [r.left + "
                           "r.width / 2, r.top + r.height / 2]; })()");
    if (!r.is_array()) return false;
    for (const char* type : {"mousePressed", "mouseReleased"})
      dt.Call("Input.dispatchMouseEvent", {{"type", type},
                                           {"x", r[0]},
                                           {"y", r[1]},
                                           {"button", "left"},
                                           {"clickCount", 1}});
    return true;
  };
  ASSERT_TRUE(click_at("document.querySelector('canvas.curve-view')"));
  // The middle of the curve, less its 8 px of padding each side: the
  // take's middle frame (or a key-frame whose marker is within 6 px).
  EXPECT_NEAR(frame(), 300, 5);
  const json figure = dt.Eval(
      "document.querySelector('.picture g.figure[data-frame]')"
      ".getAttribute('data-frame')");
  ASSERT_TRUE(figure.is_string());
  ASSERT_TRUE(
      click_at("document.querySelector('.picture g.figure[data-frame]')"));
  EXPECT_EQ(frame(), std::stoi(figure.get<std::string>()));
  // A range dragged on the curve (from a quarter to 60% of its width) is a
  // phrase query: the phrase form gets its times, a link under the curve
  // searches it, and following it opens the phrase page for that range.
  const json box = dt.Eval(
      "(function () { var e = document.querySelector('canvas.curve-view'); "
      "e.scrollIntoView({block: 'center'}); var r = "
      "e.getBoundingClientRect(); return [r.left, r.width, r.top + r.height "
      "/ 2, e.width]; })()");
  ASSERT_TRUE(box.is_array());
  const double left = box[0], width = box[1], y = box[2];
  const double x0 = left + 0.25 * width, x1 = left + 0.6 * width;
  dt.Call("Input.dispatchMouseEvent", {{"type", "mousePressed"},
                                       {"x", x0},
                                       {"y", y},
                                       {"button", "left"},
                                       {"clickCount", 1}});
  for (int i = 1; i <= 5; ++i)
    dt.Call("Input.dispatchMouseEvent", {{"type", "mouseMoved"},
                                         {"x", x0 + (x1 - x0) * i / 5},
                                         {"y", y},
                                         {"button", "left"},
                                         {"buttons", 1}});
  dt.Call("Input.dispatchMouseEvent", {{"type", "mouseReleased"},
                                       {"x", x1},
                                       {"y", y},
                                       {"button", "left"},
                                       {"clickCount", 1}});
  const int after_drag = frame();
  const json range =
      dt.Eval("document.getElementById('player').getAttribute('data-range')");
  ASSERT_TRUE(range.is_string()) << "no range after a drag";
  const std::string r = range.get<std::string>();
  const double from = std::stod(r.substr(0, r.find('-')));
  const double to = std::stod(r.substr(r.find('-') + 1));
  // The curve spans frames 0..frames-1 less 8 canvas px of padding a side.
  const double span_s = (a.takes[0].frames - 1) / a.takes[0].fps;
  const double pad = 8.0 / box[3].get<double>();
  const double want_from = (0.25 - pad) / (1 - 2 * pad) * span_s;
  const double want_to = (0.6 - pad) / (1 - 2 * pad) * span_s;
  EXPECT_NEAR(from, want_from, 0.15) << r;
  EXPECT_NEAR(to, want_to, 0.15) << r;
  EXPECT_EQ(dt.Eval("document.querySelector('form.phrase').elements.from"
                    ".value"),
            r.substr(0, r.find('-')));
  EXPECT_EQ(after_drag, std::stoi(figure.get<std::string>()))
      << "the end of a drag is not a click that moves the player";
  const json href =
      dt.Eval("document.querySelector('.phrase-link a').getAttribute('href')");
  ASSERT_TRUE(href.is_string());
  EXPECT_NE(
      href.get<std::string>().find("/phrase?from=" + r.substr(0, r.find('-')) +
                                   "&to=" + r.substr(r.find('-') + 1)),
      std::string::npos)
      << href;
  ASSERT_TRUE(click_at("document.querySelector('.phrase-link a')"));
  json heading;
  for (int i = 0;
       i < 100 && !(heading.is_string() && heading.get<std::string>().find(
                                               "phrase") != std::string::npos);
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    heading = dt.Eval("(document.querySelector('h1') || {}).textContent");
  }
  EXPECT_EQ(heading, "Where else is this phrase danced?");
  EXPECT_NE(dt.Eval("location.search").get<std::string>().find("from="),
            std::string::npos);
  // No uncaught exception, no console error.
  for (const json& e : dt.events) {
    EXPECT_NE(e["method"], "Runtime.exceptionThrown") << e.dump();
    if (e["method"] == "Runtime.consoleAPICalled")
      EXPECT_NE(e["params"]["type"], "error") << e.dump();
  }
  dt.session.clear();
  dt.Call("Browser.close", json::object(), 2);
}

// Each pose result plays the 1.4 s its descriptor compares (pose_loop.js):
// a canvas whose data-frame advances within the window round the result's
// key-frame under virtual time, with no console error; without script the
// result keeps its still figure (the SVG is in the page).
TEST(Player, InChromiumEachPoseResultLoopsItsWindow) {
  SKIP_WITHOUT_CHROMIUM();
  PlayerArchive a;
  auto s = Start(a.db);
  ASSERT_NE(s, nullptr);
  auto c = Catalog::Open(a.db, false);
  ASSERT_TRUE(c.ok());
  Result<std::vector<KeyframeRecord>> kfs =
      (*c)->Keyframes(a.takes[0].id, false);
  ASSERT_TRUE(kfs.ok() && !kfs->empty());
  const KeyframeRecord& q = (*kfs)[kfs->size() / 2];
  const std::string page = "http://127.0.0.1:" + std::to_string(s->port()) +
                           "/keyframes/" + std::to_string(q.id) +
                           "/similar?n=2";
  const testing::HttpReply plain =
      testing::HttpGet(s->port(), page.substr(page.find("/keyframes")));
  ASSERT_EQ(plain.status, 200);
  EXPECT_NE(plain.body.find("static/pose_loop.js"), std::string::npos);
  EXPECT_NE(plain.body.find("<svg"), std::string::npos) << "the still figure";
  const std::string key = Attr(
      plain.body, "div class=\"result( far)?\" data-motion", "data-key-frame");
  ASSERT_FALSE(key.empty()) << plain.body.substr(0, 3000);
  const char* keep = std::getenv("KINESPHERE_SCREENSHOT_DIR");
  std::string err;
  const Browser early = LoadWithVirtualTime(page, 300, &err);
  const Browser later = LoadWithVirtualTime(
      page, 900, &err,
      keep ? std::string(keep) + "/pose_loop.png" : std::string());
  ASSERT_FALSE(later.dom.empty()) << err;
  EXPECT_TRUE(ConsoleLines(later.log).empty())
      << "console: " << ConsoleLines(later.log).front();
  const std::string f0 =
      Attr(early.dom, "canvas class=\"pose-loop\"", "data-frame");
  const std::string f1 =
      Attr(later.dom, "canvas class=\"pose-loop\"", "data-frame");
  ASSERT_FALSE(f0.empty() || f1.empty()) << later.dom.substr(0, 3000);
  EXPECT_NE(f0, f1) << "the loop advances";
  // Within 0.7 s (42 frames at 60 fps) of the key-frame.
  EXPECT_LE(std::abs(std::stoi(f1) - std::stoi(key)), 42);
}

}  // namespace
}  // namespace kinesphere
