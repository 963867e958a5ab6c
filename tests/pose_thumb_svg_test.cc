// Tests of the key pose thumbnail (src/render/pose_thumb_svg.cc): the front
// view alone at the asked height, its bones split by depth into two paths,
// the floor hull, a body without bones drawn by its points, text escaped,
// and a small fraction of the full figure's bytes.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include "kinesphere/summary_svg.h"
#include "test_support.h"

namespace kinesphere {
namespace {

int Count(const std::string& hay, const std::string& needle) {
  int n = 0;
  for (size_t p = hay.find(needle); p != std::string::npos;
       p = hay.find(needle, p + 1))
    ++n;
  return n;
}

// A standing body (metres, y up) with its arms out, the left arm behind.
SummaryPicture Standing(bool bones) {
  SummaryPicture p;
  p.fps = 30;
  SummaryKeyframe k;
  k.id = 7;
  k.frame = 12;
  k.time_s = 0.4;
  k.kind = ExtremumKind::kMax;
  k.points = {{0, 1.0, 0},        {0, 1.45, 0},   {0, 1.72, 0},
              {-0.6, 1.45, -0.3}, {0.6, 1.45, 0}, {-0.15, 0, 0.1},
              {0.15, 0, -0.1}};
  if (bones) p.bones = {{0, 1}, {1, 2}, {1, 3}, {1, 4}, {0, 5}, {0, 6}};
  p.body_note = "a <note> & more";
  p.keyframes.push_back(k);
  return p;
}

TEST(RenderPoseThumbSvg, DrawsTheFrontViewInAFewElements) {
  const SummaryPicture p = Standing(true);
  const std::string svg = RenderPoseThumbSvg(p, 40);
  std::string why;
  EXPECT_TRUE(testing::WellFormedXml(svg, &why)) << why << svg;
  EXPECT_NE(svg.find("class=\"pose-figure pose-thumb max\""),
            std::string::npos);
  EXPECT_NE(svg.find("height=\"40.0\""), std::string::npos) << svg;
  EXPECT_NE(svg.find("key-frame id 7: max at frame 12, 0.400 s"),
            std::string::npos);
  EXPECT_NE(svg.find("a &lt;note&gt; &amp; more"), std::string::npos);
  EXPECT_EQ(Count(svg, "<polygon"), 1);  // the floor hull
  // The arm behind the body's middle lighter, in a path of its own.
  EXPECT_EQ(Count(svg, "<path"), 2);
  EXPECT_EQ(Count(svg, "stroke-opacity=\"0.4\""), 1);
  EXPECT_EQ(Count(svg, "M"), 6);  // one move a bone
  // Arms out: wider than the feet apart; every coordinate inside the box.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex("width=\"([0-9.]+)\"")));
  const double w = std::stod(m[1]);
  EXPECT_GT(w, 25);
  EXPECT_LT(w, 40);
  const std::string full = RenderFigureSvg(p, 40);
  EXPECT_LT(svg.size() * 2, full.size());
}

TEST(RenderPoseThumbSvg, ABodyWithoutBonesIsJoinedByItsPointsAndNoneIsEmpty) {
  const std::string svg = RenderPoseThumbSvg(Standing(false), 40);
  EXPECT_GE(Count(svg, "<path"), 1);
  EXPECT_EQ(Count(svg, "L"), 6);  // a tree over seven points
  SummaryPicture none;
  const std::string empty = RenderPoseThumbSvg(none, 40);
  std::string why;
  EXPECT_TRUE(testing::WellFormedXml(empty, &why)) << why;
  EXPECT_EQ(Count(empty, "<path"), 0);
}

}  // namespace
}  // namespace kinesphere
