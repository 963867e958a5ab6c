// Tests of kinesphere-serve's HTML pages (src/serve/pages.cc) on their own:
// escaping in every context (text, attribute, URL), the links relative to
// the page, what a take without pose descriptors offers.
#include "serve/pages.h"

#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

namespace kinesphere::internal {
namespace {

PerformanceRecord Perf(std::int64_t id, const std::string& path, int frames,
                       int keyframes) {
  PerformanceRecord p;
  p.id = id;
  p.path = path;
  p.format = "bvh";
  p.frames = frames;
  p.fps = 30;
  p.selected_keyframes = keyframes;
  return p;
}

ArchiveRows Rows(std::vector<PerformanceRecord> all, const ArchiveView& v) {
  return ArchiveOf(std::move(all), v);
}

TEST(Pages, HtmlEscapesMarkupAndReplacesBrokenText) {
  EXPECT_EQ(Html("<a href=\"x\">'&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&apos;&amp;&apos;&lt;/a&gt;");
  const std::string broken = Html(
      "a\x01"
      "b\xff");
  EXPECT_EQ(broken.find('\x01'), std::string::npos);
  EXPECT_EQ(broken.find('\xff'), std::string::npos);
  EXPECT_EQ(UrlEncode("a b&c=d~e/\"<"), "a%20b%26c%3Dd~e%2F%22%3C");
}

TEST(Pages, RootLeadsBackFromEachPage) {
  EXPECT_EQ(RootOf("/"), "");
  EXPECT_EQ(RootOf("/compare"), "");
  EXPECT_EQ(RootOf("/performances/12"), "../");
  EXPECT_EQ(RootOf("/keyframes/5/similar"), "../../");
}

// Issue 23 §3: paths relative to the archive's folder, the whole path on
// hover (escaped there too).
TEST(Pages, ArchivePageShowsPathsAfterTheArchivesFolder) {
  const std::string page =
      ArchivePage({""}, "a.db",
                  Rows({Perf(1, "/data/mocap/noh/a&b.bvh", 10, 1),
                        Perf(2, "/data/mocap/ballet/c.bvh", 10, 1)},
                       ArchiveView{}),
                  ArchiveView{});
  EXPECT_NE(page.find("paths below are in <span class=\"root\">/data/mocap/"),
            std::string::npos);
  // The file's name, its folder under it.
  EXPECT_NE(
      page.find("<td class=\"path\" title=\"/data/mocap/noh/a&amp;b.bvh\">"
                "<a href=\"performances/1\">a&amp;b.bvh</a><span "
                "class=\"facts\">noh/ \xC2\xB7 bvh"),
      std::string::npos)
      << page;
}

TEST(Pages, ALongArchiveLinksItsOtherPagesKeepingTheView) {
  std::vector<PerformanceRecord> all;
  for (int i = 1; i <= 230; ++i)
    all.push_back(Perf(i, "/m/t" + std::to_string(i) + ".bvh", 10, 1));
  ArchiveView v;
  v.sort = "path";
  v.descending = true;
  v.page = 2;
  const std::string page = ArchivePage({""}, "a.db", Rows(all, v), v);
  EXPECT_NE(page.find("rows 101\xE2\x80\x93"
                      "200 (page 2 of 3)"),
            std::string::npos);
  EXPECT_NE(page.find("href=\"./?sort=path&amp;desc=1&amp;page=1\""),
            std::string::npos)
      << page.substr(page.find("class=\"pages\""), 400);
  EXPECT_NE(page.find("href=\"./?sort=path&amp;desc=1&amp;page=3\""),
            std::string::npos);
  int rows = 0;
  for (std::size_t at = page.find("class=\"performance\"");
       at != std::string::npos; at = page.find("class=\"performance\"", at + 1))
    ++rows;
  EXPECT_EQ(rows, 100);
}

TEST(Pages, ArchivePageEscapesPathsAndTheFilterAndLinksRelatively) {
  const std::vector<PerformanceRecord> all = {
      Perf(7, "/x/<script>alert(1)</script>.bvh", 10, 1)};
  ArchiveView v;
  v.text = "\"><script>";
  const std::string page = ArchivePage({}, "a<b>.db", Rows(all, v), v);
  EXPECT_EQ(page.find("<script"), std::string::npos);
  EXPECT_NE(page.find("value=\"&quot;&gt;&lt;script&gt;\""), std::string::npos);
  EXPECT_NE(page.find("a&lt;b&gt;.db"), std::string::npos);
  // The filter keeps nothing here, and the sort links carry it percent-
  // encoded.
  EXPECT_NE(page.find("q=%22%3E%3Cscript%3E"), std::string::npos);
  v.text.clear();
  const std::string listed = ArchivePage({}, "a.db", Rows(all, v), v);
  // The path after the archive's folder (its one take's own folder,
  // "/x/<script>alert(1)<"), the whole of it on hover.
  EXPECT_NE(
      listed.find("title=\"/x/&lt;script&gt;alert(1)&lt;/script&gt;.bvh\">"
                  "<a href=\"performances/7\">script&gt;.bvh</a>"),
      std::string::npos);
  EXPECT_EQ(listed.find("href=\"/"), std::string::npos)
      << "an absolute link breaks behind a proxy's prefix";
}

// Regression (issue 24, 5): a manifest's column name went raw into the sort
// link's href, so a name like `x"><meta http-equiv=refresh ...>` injected a
// redirect the CSP does not block. Every context is escaped now.
TEST(Pages, HostileColumnNamesValuesAndTagsStayText) {
  std::vector<PerformanceRecord> all = {Perf(1, "/a/x.bvh", 10, 1)};
  const std::string evil_key =
      "x\"><meta http-equiv=\"refresh\" content=\"0;url=//evil.example\">";
  all[0].metadata = {{evil_key, "<base href=\"//evil.example/\">"},
                     {"tags", "<b>;\"><img src=x>"}};
  ArchiveView v;
  Result<MetadataFilter> f = MakeFilter({}, {"<b>"});
  ASSERT_TRUE(f.ok());
  v.filter = *f;
  const std::string page = ArchivePage({}, "a.db", Rows(all, v), v);
  for (const char* bad : {"<meta http-equiv", "<base", "<img", "<b>"})
    EXPECT_EQ(page.find(bad), std::string::npos) << bad;
  // The column's sort link is percent-encoded; its label is text.
  EXPECT_NE(page.find("?sort=meta.x%22%3E%3Cmeta"), std::string::npos);
  EXPECT_NE(page.find("x&quot;&gt;&lt;meta http-equiv"), std::string::npos);
}

TEST(Pages, ATakeWithoutDescriptorsSaysWhyAndOffersNoSearch) {
  PerformanceSummary s;
  s.performance = Perf(3, "/a/Dance.c3d", 100, 2);
  KeyframeRecord k;
  k.id = 41;
  s.keyframes = {k};
  Searchability no;
  no.searchable = false;
  no.why = "Kinesphere did not recognise a human body among its points.";
  no.detail = "cannot map the points onto the canonical body: no joint for x";
  const std::string page =
      PerformancePage({"../"}, s, no, "<svg></svg>", {24, 1, 1000});
  EXPECT_NE(page.find("cannot be searched by pose."), std::string::npos);
  EXPECT_NE(page.find("compared with another take by their volume curves"),
            std::string::npos);
  EXPECT_NE(page.find("did not recognise a human body"), std::string::npos);
  EXPECT_NE(page.find("no joint for x"), std::string::npos);
  EXPECT_EQ(page.find(">similar poses</a>"), std::string::npos);
  EXPECT_EQ(page.find("/similar"), std::string::npos);
  // Comparing works, by the volume curves (issue 22, 2).
  EXPECT_NE(page.find("compare?a=3\">Compare with another take (by volume)"),
            std::string::npos);
  // Searchable: the links, relative to /performances/3.
  s.keyframes[0].descriptor = {1.0f};
  const std::string yes = PerformancePage({"../"}, s, Searchability{},
                                          "<svg></svg>", {24, 1, 1000});
  EXPECT_NE(yes.find("href=\"../keyframes/41/similar\">similar poses"),
            std::string::npos);
  EXPECT_NE(yes.find("href=\"3/similar\""), std::string::npos);
  EXPECT_NE(yes.find("href=\"../compare?a=3\""), std::string::npos);
}

TEST(Pages, CountsAreWrittenInTheSingularForOne) {
  PerformanceSummary s;
  s.performance = Perf(3, "/a/one.bvh", 1, 1);
  s.performance.points = 1;
  s.performance.keyframes = 1;
  const std::string page = PerformancePage({"../"}, s, Searchability{},
                                           "<svg></svg>", {24, 1, 1000});
  EXPECT_NE(page.find("1 frame at"), std::string::npos);
  EXPECT_NE(page.find("1 body point;"), std::string::npos);
  EXPECT_NE(page.find("1 key-frame selected of 1 raw volume extremum"),
            std::string::npos);
}

TEST(Pages, ErrorPageEscapesTheMessage) {
  const std::string page = ErrorPage({}, 404, "no such page: /<img src=x>");
  EXPECT_NE(page.find("<h1>404</h1>"), std::string::npos);
  EXPECT_NE(page.find("/&lt;img src=x&gt;"), std::string::npos);
  EXPECT_EQ(page.find("<img"), std::string::npos);
}

}  // namespace
}  // namespace kinesphere::internal
