// Tests of kinesphere-serve's HTML pages (src/serve/pages.cc) on their own:
// escaping, the archive's sorting and filtering, the links that carry ids.
#include "serve/pages.h"

#include <gtest/gtest.h>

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

std::vector<std::int64_t> Ids(const std::vector<PerformanceRecord>& rows) {
  std::vector<std::int64_t> ids;
  for (const auto& p : rows) ids.push_back(p.id);
  return ids;
}

TEST(Pages, HtmlEscapesMarkupAndReplacesBrokenText) {
  EXPECT_EQ(Html("<a href=\"x\">'&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&apos;&amp;&apos;&lt;/a&gt;");
  const std::string broken = Html(
      "a\x01"
      "b\xff");
  EXPECT_EQ(broken.find('\x01'), std::string::npos);
  EXPECT_EQ(broken.find('\xff'), std::string::npos);
}

TEST(Pages, ArchiveSortsByEachColumnAndFiltersOnPath) {
  const std::vector<PerformanceRecord> all = {
      Perf(1, "/a/Walk.bvh", 300, 5), Perf(2, "/b/dance.bvh", 100, 9),
      Perf(3, "/c/DANCE_2.bvh", 200, 1)};
  ArchiveView v;
  EXPECT_EQ(Ids(ArchiveRows(all, v)), (std::vector<std::int64_t>{1, 2, 3}));
  v.sort = "frames";
  EXPECT_EQ(Ids(ArchiveRows(all, v)), (std::vector<std::int64_t>{2, 3, 1}));
  v.descending = true;
  EXPECT_EQ(Ids(ArchiveRows(all, v)), (std::vector<std::int64_t>{1, 3, 2}));
  v.sort = "keyframes";
  EXPECT_EQ(Ids(ArchiveRows(all, v)), (std::vector<std::int64_t>{2, 1, 3}));
  v.filter = "dance";  // case-insensitive
  EXPECT_EQ(Ids(ArchiveRows(all, v)), (std::vector<std::int64_t>{2, 3}));
  v.filter = "nothing";
  EXPECT_TRUE(ArchiveRows(all, v).empty());
}

TEST(Pages, ArchivePageEscapesPathsAndTheFilterAndLinksById) {
  const std::vector<PerformanceRecord> all = {
      Perf(7, "/x/<script>alert(1)</script>.bvh", 10, 1)};
  ArchiveView v;
  v.filter = "\"><script>";
  const std::string page = ArchivePage("a<b>.db", all, v);
  EXPECT_EQ(page.find("<script"), std::string::npos);
  EXPECT_NE(page.find("value=\"&quot;&gt;&lt;script&gt;\""), std::string::npos);
  EXPECT_NE(page.find("a&lt;b&gt;.db"), std::string::npos);
  // The filter keeps nothing here, and the sort links carry it percent-
  // encoded.
  EXPECT_NE(page.find("q=%22%3E%3Cscript%3E"), std::string::npos);
  v.filter.clear();
  const std::string listed = ArchivePage("a.db", all, v);
  EXPECT_NE(listed.find("<a href=\"/performances/7\">/x/&lt;script&gt;"),
            std::string::npos);
}

TEST(Pages, ArchiveShowsFiltersAndSortsByMetadataEscaped) {
  std::vector<PerformanceRecord> all = {Perf(1, "/a/x.bvh", 10, 1),
                                        Perf(2, "/a/y.bvh", 10, 1),
                                        Perf(3, "/a/z.bvh", 10, 1)};
  all[0].metadata = {{"performer", "Sato"}, {"notes", "long"}};
  all[1].metadata = {{"performer", "<script>alert(1)</script>"},
                     {"style", "Noh"}};
  ArchiveView v;
  const std::string page = ArchivePage("a.db", all, v);
  EXPECT_EQ(page.find("<script"), std::string::npos);
  EXPECT_NE(page.find("&lt;script&gt;alert(1)&lt;/script&gt;"),
            std::string::npos);
  EXPECT_NE(page.find("href=\"/?sort=meta.performer\">performer</a>"),
            std::string::npos);
  EXPECT_NE(page.find(">style</a>"), std::string::npos);
  EXPECT_EQ(page.find(">notes</a>"), std::string::npos);  // summary page's
  v.filter = "noh";
  std::vector<PerformanceRecord> rows = ArchiveRows(all, v);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].id, 2);
  v.filter.clear();
  v.sort = "meta.performer";
  rows = ArchiveRows(all, v);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].id, 2);  // '<' sorts before 'S'
  EXPECT_EQ(rows[1].id, 1);
  EXPECT_EQ(rows[2].id, 3);  // without a performer: last
}

TEST(Pages, ErrorPageEscapesTheMessage) {
  const std::string page = ErrorPage(404, "no such page: /<img src=x>");
  EXPECT_NE(page.find("<h1>404</h1>"), std::string::npos);
  EXPECT_NE(page.find("/&lt;img src=x&gt;"), std::string::npos);
  EXPECT_EQ(page.find("<img"), std::string::npos);
}

}  // namespace
}  // namespace kinesphere::internal
