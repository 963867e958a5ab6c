// Tests of the archive page's rows (src/serve/archive.cc): sorting by each
// column and by metadata, the free-text filter, and where/tag as the API
// applies them.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "serve/archive.h"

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

std::vector<std::int64_t> Ids(const ArchiveRows& a) {
  std::vector<std::int64_t> ids;
  for (const auto& p : a.rows) ids.push_back(p.id);
  return ids;
}

// Issue 23 §3: the archive page shows paths after the folder every take
// lies in (a whole folder: "/data/mocap-2019/" and "/data/mocap-2020/"
// share "/data/", not "/data/mocap-20").
TEST(ArchiveOf, TheCommonFolderIsAWholeFolder) {
  EXPECT_EQ(CommonFolder({Perf(1, "/data/mocap-2019/a.bvh", 1, 0),
                          Perf(2, "/data/mocap-2020/b/c.bvh", 1, 0)}),
            "/data/");
  EXPECT_EQ(CommonFolder({Perf(1, "/data/mocap/a.bvh", 1, 0),
                          Perf(2, "/data/mocap/b/c.bvh", 1, 0)}),
            "/data/mocap/");
  EXPECT_EQ(CommonFolder({Perf(1, "/data/mocap/a.bvh", 1, 0)}), "/data/mocap/");
  EXPECT_EQ(
      CommonFolder({Perf(1, "/a/x.bvh", 1, 0), Perf(2, "/b/y.bvh", 1, 0)}),
      "/");
  EXPECT_EQ(CommonFolder({}), "");
  ArchiveView v;
  EXPECT_EQ(
      ArchiveOf({Perf(1, "/m/a/x.bvh", 1, 0), Perf(2, "/m/b/y.bvh", 1, 0)}, v)
          .common_root,
      "/m/");
}

// Issue 23 §3: a long archive is read page by page, in the view's order.
TEST(ArchiveOf, ALongArchiveComesInPages) {
  std::vector<PerformanceRecord> all;
  for (int i = 1; i <= 250; ++i)
    all.push_back(Perf(i, "/m/t" + std::to_string(i) + ".bvh", 1000 - i, 1));
  ArchiveView v;
  v.sort = "frames";  // ascending frames: ids 250, 249, ...
  ArchiveRows a = ArchiveOf(all, v);
  EXPECT_EQ(a.matching, 250u);
  EXPECT_EQ(a.pages, 3);
  ASSERT_EQ(a.rows.size(), kArchivePageRows);
  EXPECT_EQ(a.rows.front().id, 250);
  v.page = 3;
  a = ArchiveOf(all, v);
  ASSERT_EQ(a.rows.size(), 50u);
  EXPECT_EQ(a.first, 200u);
  EXPECT_EQ(a.rows.front().id, 50);
  EXPECT_EQ(a.rows.back().id, 1);
  v.page = 99;  // past the last: the last
  EXPECT_EQ(ArchiveOf(all, v).page, 3);
  v.text = "t2";  // t2, t20..t29, t200..t250: 62
  v.page = 1;
  a = ArchiveOf(all, v);
  EXPECT_EQ(a.matching, 62u);
  EXPECT_EQ(a.pages, 1);
  EXPECT_EQ(a.rows.size(), 62u);
}

TEST(ArchiveOf, SortsByEachColumnAndFiltersOnPath) {
  const std::vector<PerformanceRecord> all = {
      Perf(1, "/a/Walk.bvh", 300, 5), Perf(2, "/b/dance.bvh", 100, 9),
      Perf(3, "/c/DANCE_2.bvh", 200, 1)};
  ArchiveView v;
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{1, 2, 3}));
  v.sort = "frames";
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{2, 3, 1}));
  v.descending = true;
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{1, 3, 2}));
  v.sort = "keyframes";
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{2, 1, 3}));
  v.text = "dance";  // case-insensitive
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(ArchiveOf(all, v).total, 3u);
  v.text = "nothing";
  EXPECT_TRUE(ArchiveOf(all, v).rows.empty());
}

TEST(ArchiveOf, SortsByMetadataWithTakesWithoutItLastEitherWay) {
  std::vector<PerformanceRecord> all = {Perf(1, "/a/x.bvh", 10, 1),
                                        Perf(2, "/a/y.bvh", 10, 1),
                                        Perf(3, "/a/z.bvh", 10, 1)};
  all[0].metadata = {{"performer", "Sato"}, {"notes", "long"}};
  all[1].metadata = {{"performer", "<Abe>"}, {"style", "Noh"}};
  ArchiveView v;
  v.sort = "meta.performer";
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{2, 1, 3}));
  v.descending = true;
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{1, 2, 3}));
  // The columns: notes left out (the summary page shows them).
  EXPECT_EQ(ArchiveOf(all, v).columns,
            (std::vector<std::string>{"performer", "style"}));
  v = ArchiveView{};
  v.text = "noh";  // metadata values too
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{2}));
}

// Regression (issue 19, 6): the page ignored ?where= and ?tag=.
TEST(ArchiveOf, AppliesWhereAndTagAsTheApiDoes) {
  std::vector<PerformanceRecord> all = {Perf(1, "/a/x.bvh", 10, 1),
                                        Perf(2, "/a/y.bvh", 10, 1),
                                        Perf(3, "/a/z.bvh", 10, 1)};
  all[0].metadata = {{"style", "Noh"}, {"tags", "solo;mask"}};
  all[1].metadata = {{"style", "noh"}, {"tags", "group"}};
  all[2].metadata = {{"style", "folk"}, {"tags", "solo"}};
  ArchiveView v;
  Result<MetadataFilter> f = MakeFilter({"style=noh"}, {"solo"});
  ASSERT_TRUE(f.ok());
  v.filter = *f;
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{1}));
  f = MakeFilter({"path~y"}, {});
  v.filter = *f;
  EXPECT_EQ(Ids(ArchiveOf(all, v)), (std::vector<std::int64_t>{2}));
}

TEST(CheckArchiveSort, NamesWhatMayBeGiven) {
  EXPECT_TRUE(CheckArchiveSort("duration").ok());
  EXPECT_TRUE(CheckArchiveSort("meta.performer").ok());
  const Status bad = CheckArchiveSort("bogus");
  EXPECT_EQ(bad.code(), Status::Code::kInvalidArgument);
  EXPECT_NE(bad.message().find("meta.KEY"), std::string::npos);
  EXPECT_FALSE(CheckArchiveSort("meta.").ok());
}

}  // namespace
}  // namespace kinesphere::internal
