// Tests of the archive browsed like a library (issue 23 §3), end to end
// through kinesphere-serve on loopback: every facet's count is the number
// of takes its link lists and the API lists for the same filter; a chip's
// link removes its filter; each row has its thumbnail; the compare form
// offers the same piece first with its filtering script. In headless
// Chromium (skipped when it is absent): a filtered page lists exactly the
// API's takes, a chip followed there removes its filter, and typing filters
// the compare picker. Set
// KINESPHERE_SCREENSHOT_DIR to keep screenshots.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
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
using testing::TempDir;

// Twelve short synthetic takes in two folders, described by a manifest:
// three pieces, two performers, styles and tags that overlap.
struct Library {
  TempDir dir;
  std::string db = dir.file("lib.db");
  std::vector<PerformanceRecord> takes;
  Library() {
    std::string csv = "path,performer,piece,style,tags\n";
    const char* pieces[] = {"Hagoromo", "Kagura", "Bolero"};
    const char* performers[] = {"Kanze", "Sato"};
    const char* styles[] = {"Noh", "noh", "folk", "ballet"};
    const char* tags[] = {"solo;mask", "solo", "group;mask", "duet"};
    for (int i = 0; i < 12; ++i) {
      const std::string name = std::string(i < 6 ? "noh/" : "folk/") + "take" +
                               std::to_string(i) + ".bvh";
      fs::create_directories(dir.path() / "takes" /
                             fs::path(name).parent_path());
      synth::SynthOptions o;
      o.frames = 180;
      o.fps = 30;
      o.dance = true;
      o.seed = 11 + i;
      testing::WriteFile(dir.file("takes/" + name), synth::SynthesizeBvh(o));
      csv += name + "," + performers[i % 2] + "," + pieces[i % 3] + "," +
             styles[i % 4] + "," + tags[i % 4] + "\n";
    }
    testing::WriteFile(dir.file("takes/kinesphere.csv"), csv);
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

std::string Unescape(std::string v) {
  for (std::size_t at; (at = v.find("&amp;")) != std::string::npos;)
    v.replace(at, 5, "&");
  return v;
}

// The ids of a page's rows, in order.
std::vector<std::int64_t> RowIds(const std::string& html) {
  std::vector<std::int64_t> ids;
  static const std::regex row("<tr class=\"performance\" data-id=\"([0-9]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), row);
       it != std::sregex_iterator(); ++it)
    ids.push_back(std::stoll((*it)[1]));
  return ids;
}

// The ids the list API gives for the where/tag terms of `query` ("a=b&..."),
// sorted.
std::vector<std::int64_t> ApiIds(int port, const std::string& query) {
  std::string terms;
  std::size_t at = 0;
  while (at < query.size()) {
    std::size_t end = query.find('&', at);
    if (end == std::string::npos) end = query.size();
    const std::string term = query.substr(at, end - at);
    if (term.rfind("where=", 0) == 0 || term.rfind("tag=", 0) == 0)
      terms += (terms.empty() ? "?" : "&") + term;
    at = end + 1;
  }
  const testing::HttpReply r =
      testing::HttpGet(port, "/api/performances" + terms);
  EXPECT_EQ(r.status, 200) << terms << ": " << r.body;
  std::vector<std::int64_t> ids;
  if (r.status != 200) return ids;
  const json list = json::parse(r.body);
  for (const json& p : list["performances"])
    ids.push_back(p["id"].get<std::int64_t>());
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::vector<std::int64_t> Sorted(std::vector<std::int64_t> v) {
  std::sort(v.begin(), v.end());
  return v;
}

struct FacetLink {
  std::string key, href, value;
  int count = 0;
};
// Every facet value of a page: its link (unescaped, from the root), the
// value and its count.
std::vector<FacetLink> FacetLinks(const std::string& html) {
  std::vector<FacetLink> out;
  static const std::regex section(
      "<section class=\"facet\" data-key=\"([^\"]*)\">(.*?)</section>");
  static const std::regex value(
      "<li[^>]*><a href=\"\\./\\?([^\"]*)\"[^>]*>([^<]*)</a><span "
      "class=\"count\">([0-9]+)</span>");
  for (auto s = std::sregex_iterator(html.begin(), html.end(), section);
       s != std::sregex_iterator(); ++s) {
    const std::string body = (*s)[2];
    for (auto v = std::sregex_iterator(body.begin(), body.end(), value);
         v != std::sregex_iterator(); ++v)
      out.push_back({(*s)[1], Unescape((*v)[1]), (*v)[2], std::stoi((*v)[3])});
  }
  return out;
}

// Issue 23 §3: each facet value's count is what its link lists, and the
// page lists exactly the API's takes for the same filter; combined facets
// narrow further.
TEST(Library, EveryFacetCountIsWhatItsLinkAndTheApiList) {
  Library lib;
  auto s = Start(lib.db);
  ASSERT_NE(s, nullptr);
  const testing::HttpReply home = testing::HttpGet(s->port(), "/");
  ASSERT_EQ(home.status, 200) << home.body;
  const std::vector<FacetLink> facets = FacetLinks(home.body);
  std::set<std::string> keys;
  for (const FacetLink& f : facets) keys.insert(f.key);
  EXPECT_EQ(keys, (std::set<std::string>{"performer", "piece", "style", "tags",
                                         "format"}));
  // Noh and noh are one value: 6 takes.
  const auto noh = std::find_if(
      facets.begin(), facets.end(),
      [](const FacetLink& f) { return f.key == "style" && f.count == 6; });
  EXPECT_NE(noh, facets.end());
  int checked = 0;
  for (const FacetLink& f : facets) {
    const testing::HttpReply page = testing::HttpGet(s->port(), "/?" + f.href);
    ASSERT_EQ(page.status, 200) << f.href;
    const std::vector<std::int64_t> rows = RowIds(page.body);
    EXPECT_EQ(static_cast<int>(rows.size()), f.count) << f.href;
    EXPECT_EQ(Sorted(rows), ApiIds(s->port(), f.href)) << f.href;
    // One level down: each facet of the narrowed page, combined.
    if (f.key != "piece") continue;
    for (const FacetLink& g : FacetLinks(page.body)) {
      if (g.key != "tags") continue;
      const testing::HttpReply both =
          testing::HttpGet(s->port(), "/?" + g.href);
      ASSERT_EQ(both.status, 200);
      const std::vector<std::int64_t> r2 = RowIds(both.body);
      EXPECT_EQ(static_cast<int>(r2.size()), g.count) << g.href;
      EXPECT_EQ(Sorted(r2), ApiIds(s->port(), g.href)) << g.href;
      EXPECT_NE(g.href.find("where=piece"), std::string::npos) << g.href;
      EXPECT_NE(g.href.find("tag="), std::string::npos) << g.href;
      ++checked;
    }
  }
  EXPECT_GE(checked, 6);
}

// A chip's link is the view without its filter; an active facet value's
// link removes it too; the search text is a chip of its own.
TEST(Library, AChipRemovesItsFilterAndKeepsTheRest) {
  Library lib;
  auto s = Start(lib.db);
  ASSERT_NE(s, nullptr);
  const testing::HttpReply page = testing::HttpGet(
      s->port(), "/?sort=path&where=piece%3DKagura&tag=mask&q=take");
  ASSERT_EQ(page.status, 200) << page.body;
  static const std::regex chip("<a class=\"chip\" href=\"\\./\\?([^\"]*)\"");
  std::vector<std::string> chips;
  for (auto it = std::sregex_iterator(page.body.begin(), page.body.end(), chip);
       it != std::sregex_iterator(); ++it)
    chips.push_back(Unescape((*it)[1]));
  ASSERT_EQ(chips.size(), 3u) << page.body;
  EXPECT_EQ(chips[0], "sort=path&q=take&tag=mask");
  EXPECT_EQ(chips[1], "sort=path&q=take&where=piece%3DKagura");
  EXPECT_EQ(chips[2], "sort=path&where=piece%3DKagura&tag=mask");
  EXPECT_NE(page.body.find("<li class=\"active\"><a href=\"./?sort=path&amp;"
                           "q=take&amp;tag=mask\""),
            std::string::npos);
  for (const std::string& c : chips) {
    const testing::HttpReply after = testing::HttpGet(s->port(), "/?" + c);
    ASSERT_EQ(after.status, 200);
    EXPECT_EQ(Sorted(RowIds(after.body)), ApiIds(s->port(), c)) << c;
  }
}

// Each row has its sparkline and key pose, linked to the player at the
// pose's moment; the page works without script.
TEST(Library, EachRowHasItsCurveAndKeyPose) {
  Library lib;
  auto s = Start(lib.db);
  ASSERT_NE(s, nullptr);
  const testing::HttpReply page = testing::HttpGet(s->port(), "/");
  ASSERT_EQ(page.status, 200);
  const auto count = [&](const std::string& what) {
    int n = 0;
    for (std::size_t at = page.body.find(what); at != std::string::npos;
         at = page.body.find(what, at + 1))
      ++n;
    return n;
  };
  EXPECT_EQ(count("<svg class=\"spark\""), 12);
  EXPECT_EQ(count("class=\"pose-figure"), 12);
  EXPECT_EQ(count("<path class=\"band\""), 12);
  EXPECT_EQ(page.body.find("<script"), std::string::npos);
  static const std::regex play("href=\"performances/([0-9]+)#t=([0-9.]+)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(page.body, m, play));
  EXPECT_GT(std::stod(m[2]), 0.0);
}

// Issue 23 §3: the compare form offers the takes of A's piece first, B
// preset to one of them; with a take of no piece, B is not preset; the
// filtering script is the server's own.
TEST(Library, TheComparePickerOffersTheSamePieceFirst) {
  Library lib;
  auto s = Start(lib.db);
  ASSERT_NE(s, nullptr);
  const PerformanceRecord& a = lib.takes[0];
  const std::string piece = a.metadata.at("piece");
  const testing::HttpReply form =
      testing::HttpGet(s->port(), "/compare?a=" + std::to_string(a.id));
  ASSERT_EQ(form.status, 200) << form.body;
  const std::size_t b = form.body.find("<select name=\"b\"");
  ASSERT_NE(b, std::string::npos);
  const std::string pick_b =
      form.body.substr(b, form.body.find("</select>", b) - b);
  EXPECT_EQ(pick_b.find("<optgroup label=\""),
            pick_b.find("<optgroup label=\"Same piece: " + piece));
  static const std::regex preset("<option value=\"([0-9]+)\" selected>");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(pick_b, m, preset)) << pick_b;
  const std::int64_t preset_id = std::stoll(m[1]);
  for (const PerformanceRecord& p : lib.takes)
    if (p.id == preset_id) EXPECT_EQ(p.metadata.at("piece"), piece);
  EXPECT_NE(preset_id, a.id);
  EXPECT_NE(form.body.find("class=\"pick-filter\" data-for=\"pick-b\""),
            std::string::npos);
  EXPECT_NE(form.body.find("<script src=\"static/picker.js\" defer>"),
            std::string::npos);
  const testing::HttpReply js =
      testing::HttpGet(s->port(), "/static/picker.js");
  EXPECT_EQ(js.status, 200);
  EXPECT_NE(js.body.find("pick-filter"), std::string::npos);
  // A comparison's page leads back to the form with A kept.
  const testing::HttpReply compared = testing::HttpGet(
      s->port(), "/compare?a=" + std::to_string(a.id) +
                     "&b=" + std::to_string(preset_id) + "&by=volume");
  ASSERT_EQ(compared.status, 200) << compared.body;
  EXPECT_NE(compared.body.find("<a class=\"other-b\" href=\"compare?a=" +
                               std::to_string(a.id) + "\">"),
            std::string::npos);
  // Without A: neither is preset (both lists ask).
  const testing::HttpReply bare = testing::HttpGet(s->port(), "/compare");
  ASSERT_EQ(bare.status, 200);
  static const std::regex selected("<option value=\"([0-9]*)\" selected>");
  std::vector<std::string> chosen;
  for (auto it =
           std::sregex_iterator(bare.body.begin(), bare.body.end(), selected);
       it != std::sregex_iterator(); ++it)
    chosen.push_back((*it)[1]);
  EXPECT_EQ(chosen, (std::vector<std::string>{"", ""}));
}

// ----- In the browser.

bool NoChromium() { return testing::ChromiumPath().empty(); }

std::string Shot(const std::string& name) {
  const char* keep = std::getenv("KINESPHERE_SCREENSHOT_DIR");
  return keep ? std::string(keep) + "/" + name + ".png" : std::string();
}

// Issue 23's check: a filtered archive page, as Chromium renders it, lists
// exactly the API's takes; the first chip's link, followed in Chromium,
// lists the API's takes of the filter that is left.
TEST(Library, InChromiumAFilteredPageListsTheApisTakesAndAChipRemovesAFilter) {
  if (NoChromium())
    GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh "
                    "installs it): browser test skipped";
  Library lib;
  auto s = Start(lib.db);
  ASSERT_NE(s, nullptr);
  const std::string base = "http://127.0.0.1:" + std::to_string(s->port());
  const std::string query = "sort=id&where=style%3Dnoh&tag=mask";
  std::string err;
  const std::string dom = testing::ChromiumDumpDom(
      base + "/?" + query, &err, 60, Shot("library-filtered"));
  ASSERT_FALSE(dom.empty()) << err;
  const std::vector<std::int64_t> api = ApiIds(s->port(), query);
  ASSERT_FALSE(api.empty());
  EXPECT_EQ(Sorted(RowIds(dom)), api);
  static const std::regex chip("<a class=\"chip\" href=\"\\./\\?([^\"]*)\"");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, chip)) << dom;
  const std::string left = Unescape(m[1]);
  EXPECT_EQ(left, "sort=id&tag=mask");
  const std::string after =
      testing::ChromiumDumpDom(base + "/?" + left, &err, 60);
  ASSERT_FALSE(after.empty()) << err;
  const std::vector<std::int64_t> api_left = ApiIds(s->port(), left);
  EXPECT_EQ(Sorted(RowIds(after)), api_left);
  EXPECT_GT(api_left.size(), api.size());
}

// The compare picker in Chromium: its field shows (the script ran), and
// typing a piece's name keeps only the takes whose label has it, B's
// choice among them.
TEST(Library, InChromiumTypingFiltersTheComparePicker) {
  if (NoChromium())
    GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh "
                    "installs it): browser test skipped";
  Library lib;
  auto s = Start(lib.db);
  ASSERT_NE(s, nullptr);
  TempDir tmp;
  testing::DevTools dt;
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
  // A take of Kagura as A; B's list filtered to "bolero".
  const PerformanceRecord* a = nullptr;
  int bolero = 0;
  for (const PerformanceRecord& p : lib.takes) {
    if (a == nullptr && p.metadata.at("piece") == "Kagura") a = &p;
    bolero += p.metadata.at("piece") == "Bolero";
  }
  ASSERT_NE(a, nullptr);
  dt.Call("Page.navigate",
          {{"url", "http://127.0.0.1:" + std::to_string(s->port()) +
                       "/compare?a=" + std::to_string(a->id)}});
  const std::string field = "document.querySelector('[data-for=pick-b]')";
  const std::string list = "document.getElementById('pick-b')";
  json shown;
  for (int i = 0; i < 100 && !shown.is_string(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    shown = dt.Eval(list + " && " + list + ".getAttribute('data-shown')");
  }
  ASSERT_TRUE(shown.is_string()) << "the picker's script did not run";
  EXPECT_EQ(shown.get<std::string>(), std::to_string(lib.takes.size() - 1));
  EXPECT_EQ(dt.Eval(field + ".hidden"), false);
  const std::string preset =
      dt.Eval(list + ".value").get<std::string>();  // same piece
  EXPECT_FALSE(preset.empty());
  dt.Eval(field + ".focus()");
  dt.Call("Input.insertText", {{"text", "BOLERO"}});
  EXPECT_EQ(dt.Eval(list + ".getAttribute('data-shown')"),
            std::to_string(bolero));
  // The choice gave way to a take of Bolero.
  const json chosen =
      dt.Eval(list + ".options[" + list + ".selectedIndex].textContent");
  ASSERT_TRUE(chosen.is_string());
  EXPECT_NE(chosen.get<std::string>().find("Bolero"), std::string::npos)
      << chosen;
  const json visible = dt.Eval(
      "Array.from(" + list +
      ".options).filter(o => !o.hidden && o.value).map(o => o.textContent)");
  ASSERT_TRUE(visible.is_array());
  EXPECT_EQ(static_cast<int>(visible.size()), bolero);
  for (const json& v : visible)
    EXPECT_NE(v.get<std::string>().find("Bolero"), std::string::npos) << v;
}

}  // namespace
}  // namespace kinesphere
