// Tests of the archive page's rows (src/serve/archive.cc): sorting by each
// column and by metadata, the free-text filter, where/tag as the API
// applies them, the facets, the thumbnails' parts, the compare form's
// choice.
#include <gtest/gtest.h>

#include <cmath>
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

// Issue 23 §3: the facets come in the columns' order (notes left out, the
// format last), their values as counted, those the filter asks for marked.
TEST(FacetsOf, OrdersTheColumnsAndMarksWhatTheFilterAsks) {
  const std::vector<Catalog::ValueCount> counts = {
      {"format", "bvh", 3}, {"notes", "long text", 1}, {"piece", "Giselle", 2},
      {"style", "Noh", 2},  {"style", "folk", 1},      {"tags", "solo", 2},
      {"tags", "mask", 1}};
  Result<MetadataFilter> f = MakeFilter({"style=noh", "piece~gis"}, {"MASK"});
  ASSERT_TRUE(f.ok());
  const std::vector<Facet> facets =
      FacetsOf(counts, {"piece", "style", "tags", "notes"}, *f);
  std::vector<std::string> keys;
  for (const Facet& x : facets) keys.push_back(x.key);
  EXPECT_EQ(keys,
            (std::vector<std::string>{"piece", "style", "tags", "format"}));
  ASSERT_EQ(facets[1].values.size(), 2u);
  EXPECT_EQ(facets[1].values[0].value, "Noh");
  EXPECT_EQ(facets[1].values[0].count, 2);
  EXPECT_TRUE(facets[1].values[0].active);  // style=noh, case ignored
  EXPECT_FALSE(facets[1].values[1].active);
  EXPECT_FALSE(facets[0].values[0].active);  // piece~gis is not a value
  EXPECT_FALSE(facets[2].values[0].active);
  EXPECT_TRUE(facets[2].values[1].active);  // tag MASK
  // A column of many values keeps the most counted.
  std::vector<Catalog::ValueCount> many;
  for (std::size_t i = 0; i < kMaxFacetValues + 5; ++i)
    many.push_back({"date", "d" + std::to_string(i), 1});
  const std::vector<Facet> dates = FacetsOf(many, {"date"}, {});
  ASSERT_EQ(dates.size(), 1u);
  EXPECT_EQ(dates[0].values.size(), kMaxFacetValues);
  EXPECT_EQ(dates[0].more, 5);
}

// The sparkline's spans hold each part's least and greatest volume; a part
// without volume is NaN (the band breaks there).
TEST(SketchCurve, KeepsEachSpansExtremesAndItsGaps) {
  std::vector<double> v(640);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = 100 + (i % 10);
  v[5] = 500;  // one frame's peak is kept, not averaged away
  for (std::size_t i = 20; i < 30; ++i) v[i] = std::nan("");
  ArchiveThumb t;
  SketchCurve(v, &t);
  ASSERT_EQ(t.lo.size(), kSparkBuckets);
  EXPECT_EQ(t.hi[0], 500);
  EXPECT_EQ(t.lo[1], 100);
  EXPECT_EQ(t.hi[1], 109);
  EXPECT_TRUE(std::isnan(t.lo[2]));
  EXPECT_EQ(t.peak_l, 500);
  SketchCurve({1, 2, 3}, &t);  // fewer frames than spans
  EXPECT_EQ(t.lo.size(), 3u);
  SketchCurve({}, &t);
  EXPECT_TRUE(t.lo.empty());
}

// The key pose is the selected maximum of the greatest volume.
TEST(KeyPoseOf, IsTheMostOpenSelectedMaximum) {
  std::vector<KeyframeRecord> k(4);
  k[0].kind = ExtremumKind::kMin, k[0].volume_l = 900;
  k[1].kind = ExtremumKind::kMax, k[1].volume_l = 300;
  k[2].kind = ExtremumKind::kMax, k[2].volume_l = 800, k[2].selected = false;
  k[3].kind = ExtremumKind::kMax, k[3].volume_l = 400;
  EXPECT_EQ(KeyPoseOf(k), &k[3]);
  k[1].kind = k[3].kind = ExtremumKind::kMin;
  EXPECT_EQ(KeyPoseOf(k), &k[0]);  // no selected maximum: the greatest
  for (KeyframeRecord& x : k) x.selected = false;
  EXPECT_EQ(KeyPoseOf(k), nullptr);
}

std::vector<std::int64_t> GroupIds(const PickGroup& g) {
  std::vector<std::int64_t> ids;
  for (const PerformanceRecord* p : g.takes) ids.push_back(p->id);
  return ids;
}

// Issue 23 §3: the compare form offers takes of the same piece first, then
// of the same performer, then style; B is preset only to one of the same
// piece.
TEST(PickFor, OffersTheSamePieceFirstAndPresetsNothingUnrelated) {
  std::vector<PerformanceRecord> all;
  for (int i = 1; i <= 6; ++i)
    all.push_back(Perf(i, "/m/t" + std::to_string(i) + ".bvh", 10, 1));
  all[0].metadata = {{"piece", "Hagoromo"}, {"performer", "Kanze"}};
  all[1].metadata = {{"performer", "kanze"}};
  all[2].metadata = {{"piece", "hagoromo"}, {"style", "Noh"}};
  all[3].metadata = {{"style", "Noh"}};
  all[5].metadata = {{"piece", "Hagoromo"}, {"performer", "Kanze"}};
  ComparePick p = PickFor(all, 1);
  ASSERT_EQ(p.groups.size(), 3u);
  EXPECT_EQ(p.groups[0].label, "Same piece: Hagoromo");
  // The same piece and performer before the same piece alone.
  EXPECT_EQ(GroupIds(p.groups[0]), (std::vector<std::int64_t>{6, 3}));
  EXPECT_EQ(GroupIds(p.groups[1]), (std::vector<std::int64_t>{2}));
  EXPECT_EQ(p.groups[2].label, "Other takes");
  EXPECT_EQ(GroupIds(p.groups[2]), (std::vector<std::int64_t>{4, 5}));
  EXPECT_EQ(p.preset_b, 6);
  // A take of no piece: nothing preset; its style's takes come first.
  p = PickFor(all, 4);
  EXPECT_EQ(p.preset_b, 0);
  EXPECT_EQ(p.groups[0].label, "Same style: Noh");
  EXPECT_EQ(GroupIds(p.groups[0]), (std::vector<std::int64_t>{3}));
  // No A: one group of every take.
  p = PickFor(all, 0);
  ASSERT_EQ(p.groups.size(), 1u);
  EXPECT_EQ(p.groups[0].takes.size(), 6u);
  EXPECT_EQ(p.preset_b, 0);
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
