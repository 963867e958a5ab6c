// Tests of RenderCompareSvg (src/render/compare_svg.cc).
#include "kinesphere/compare_svg.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "test_support.h"

namespace kinesphere {
namespace {

int Count(const std::string& hay, const std::string& needle) {
  int n = 0;
  for (std::size_t p = hay.find(needle); p != std::string::npos;
       p = hay.find(needle, p + 1))
    ++n;
  return n;
}

// A stick figure: a vertical body of 3 points with arms out by `arm` m.
SummaryKeyframe Body(double time_s, ExtremumKind kind, double volume,
                     double arm) {
  SummaryKeyframe k;
  k.time_s = time_s;
  k.frame = static_cast<int>(time_s * 30);
  k.kind = kind;
  k.volume_l = volume;
  k.points = {{0, 0, 0}, {0, 1, 0}, {0, 1.6, 0}, {-arm, 1.4, 0}, {arm, 1.4, 0}};
  k.edges = {{0, 1}, {1, 2}, {1, 3}, {1, 4}};
  return k;
}

ComparePicture Picture() {
  ComparePicture p;
  p.a.title = "A: 1 pro <&> take.bvh";
  p.b.title = "B: 2 student.bvh";
  p.a.fps = p.b.fps = 30;
  for (int f = 0; f < 300; ++f)
    p.a.volume_l.push_back(300 + 100 * std::sin(f / 20.0));
  for (int f = 0; f < 390; ++f)
    p.b.volume_l.push_back(f == 100 ? std::numeric_limits<double>::quiet_NaN()
                                    : 280 + 90 * std::sin(f / 26.0));
  for (int k = 0; k < 300; ++k) p.warp.emplace_back(k / 30.0, 1.3 * k / 30.0);
  p.tempo_ratio = 1.3;
  p.cost = 0.4;
  const double ta[3] = {1.0, 3.1, 5.2};
  for (int i = 0; i < 3; ++i) {
    const ExtremumKind kind = i % 2 ? ExtremumKind::kMin : ExtremumKind::kMax;
    p.a.keyframes.push_back(Body(ta[i], kind, 350, 0.4));
    p.b.keyframes.push_back(Body(1.3 * ta[i], kind, 330, 0.3));
    if (i < 2) {
      ComparePair pr;
      pr.label = std::string(1, static_cast<char>('a' + i));
      pr.a = Body(ta[i], kind, 350, 0.4);
      pr.b = Body(1.3 * ta[i], kind, 330, 0.3);
      pr.distance = 0.25;
      p.pairs.push_back(pr);
    }
  }
  return p;
}

TEST(CompareSvg, WellFormedWithBothCurvesPairsAndFigures) {
  const std::string svg = RenderCompareSvg(Picture());
  std::string why;
  EXPECT_TRUE(testing::WellFormedXml(svg, &why)) << why;
  EXPECT_EQ(Count(svg, "class=\"curve-a\""), 1);
  EXPECT_EQ(Count(svg, "class=\"curve-b-warped\""), 1);
  EXPECT_EQ(Count(svg, "class=\"curve-b\""), 1);
  EXPECT_EQ(Count(svg, "class=\"pair-line\""), 2);
  EXPECT_GE(Count(svg, "class=\"warp-line\""), 10);
  // Every key-frame of both takes is marked; the third of each is unpaired.
  EXPECT_EQ(Count(svg, "class=\"kf-marker a"), 3);
  EXPECT_EQ(Count(svg, "class=\"kf-marker b"), 3);
  EXPECT_EQ(Count(svg, "unpaired\""), 2);
  // Two labels per pair on the curves, one over its figures.
  EXPECT_EQ(Count(svg, "class=\"pair-label\""), 4);
  EXPECT_EQ(Count(svg, "<g class=\"figure a\">"), 2);
  EXPECT_EQ(Count(svg, "<g class=\"figure b\">"), 2);
  EXPECT_NE(svg.find("pro &lt;&amp;&gt; take.bvh"), std::string::npos);
  EXPECT_NE(svg.find("B takes 1.300 s per second of A"), std::string::npos);
  // The NaN frame of B breaks its curve: two "M" pen-downs in it.
  const std::size_t at = svg.find("class=\"curve-b\"");
  const std::string path = svg.substr(at, svg.find("/>", at) - at);
  EXPECT_EQ(Count(path, "M"), 2);
}

TEST(CompareSvg, FiguresOfAStandAboveThoseOfB) {
  const std::string svg = RenderCompareSvg(Picture());
  const std::size_t a = svg.find("<g class=\"figure a\">");
  const std::size_t b = svg.find("<g class=\"figure b\">");
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  // The ground line of each figure: its y.
  auto ground = [&](std::size_t from) {
    const std::size_t y = svg.find("y1=\"", from) + 4;
    return std::stod(svg.substr(y, svg.find('"', y) - y));
  };
  EXPECT_LT(ground(a), ground(b));
}

// The legend names every marker kind drawn: a slope key-frame (the
// coverage step's) gets its diamond there, and --sync says B is in sync.
TEST(CompareSvg, TheLegendNamesSlopesWhenThereAreAnyAndSync) {
  ComparePicture p = Picture();
  std::string svg = RenderCompareSvg(p);
  EXPECT_EQ(svg.find("slope (steepest change)"), std::string::npos);
  EXPECT_NE(svg.find("B on A's time (through the warp)"), std::string::npos);
  p.b.keyframes.push_back(Body(4.0, ExtremumKind::kSlope, 300, 0.3));
  p.sync_offset_s = 0.5;
  svg = RenderCompareSvg(p);
  const std::size_t legend = svg.find("<g class=\"legend\">");
  ASSERT_NE(legend, std::string::npos);
  const std::string g = svg.substr(legend, svg.find("</g>", legend) - legend);
  EXPECT_NE(g.find("slope (steepest change)"), std::string::npos) << g;
  EXPECT_NE(g.find("#2ca02c"), std::string::npos) << g;
  EXPECT_NE(g.find("B on A's time (in sync)"), std::string::npos) << g;
  std::string why;
  EXPECT_TRUE(testing::WellFormedXml(svg, &why)) << why;
}

TEST(CompareSvg, NoPairsAndEmptyCurvesStillGiveADocument) {
  ComparePicture p;
  const std::string svg = RenderCompareSvg(p);
  std::string why;
  EXPECT_TRUE(testing::WellFormedXml(svg, &why)) << why;
  EXPECT_EQ(Count(svg, "class=\"figure"), 0);
}

}  // namespace
}  // namespace kinesphere
