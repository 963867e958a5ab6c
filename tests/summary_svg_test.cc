// Tests of RenderSummarySvg (src/render/summary_svg.cc). Set
// KINESPHERE_SVG_DUMP_DIR to keep the 2 s and 60 s examples for viewing.
#include "kinesphere/summary_svg.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "kinesphere/keyframes.h"

namespace kinesphere {
namespace {

// Minimal XML well-formedness check: tags balance and nest, attributes are
// quoted, '&' only starts a known entity, no '<' inside text or attributes.
bool WellFormed(const std::string& x, std::string* why) {
  std::vector<std::string> stack;
  size_t i = 0;
  auto fail = [&](const std::string& m) {
    *why = m + " at " + std::to_string(i);
    return false;
  };
  auto check_amp = [&](size_t from, size_t to) {
    for (size_t j = from; j < to; ++j) {
      if (x[j] == '<') return false;
      if (x[j] != '&') continue;
      bool ok = false;
      for (const char* e : {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;"}) {
        ok |= x.compare(j, std::string(e).size(), e) == 0;
      }
      if (!ok) return false;
    }
    return true;
  };
  bool root_seen = false;
  while (i < x.size()) {
    const size_t lt = x.find('<', i);
    if (lt == std::string::npos) {
      if (!check_amp(i, x.size())) return fail("bad text");
      break;
    }
    if (!check_amp(i, lt)) return fail("bad text");
    if (stack.empty() && root_seen && x.find_first_not_of(" \n\t", lt) != lt) {
      return fail("content after root");
    }
    i = lt;
    if (x.compare(i, 5, "<?xml") == 0) {
      const size_t e = x.find("?>", i);
      if (e == std::string::npos) return fail("unclosed declaration");
      i = e + 2;
      continue;
    }
    const size_t gt = x.find('>', i);
    if (gt == std::string::npos) return fail("unclosed tag");
    std::string tag = x.substr(i + 1, gt - i - 1);
    i = gt + 1;
    if (!tag.empty() && tag[0] == '/') {
      if (stack.empty() || stack.back() != tag.substr(1)) {
        return fail("mismatched </" + tag.substr(1) + ">");
      }
      stack.pop_back();
      continue;
    }
    const bool self_closing = !tag.empty() && tag.back() == '/';
    if (self_closing) tag.pop_back();
    const size_t sp = tag.find_first_of(" \n\t");
    const std::string name = tag.substr(0, sp);
    if (name.empty()) return fail("empty tag name");
    // Attributes: name="value" pairs.
    size_t j = sp == std::string::npos ? tag.size() : sp;
    while (j < tag.size()) {
      j = tag.find_first_not_of(" \n\t", j);
      if (j == std::string::npos) break;
      const size_t eq = tag.find('=', j);
      if (eq == std::string::npos || eq + 1 >= tag.size() ||
          tag[eq + 1] != '"') {
        return fail("unquoted attribute in <" + name + ">");
      }
      const size_t close = tag.find('"', eq + 2);
      if (close == std::string::npos) return fail("unclosed attribute");
      for (size_t k = eq + 2; k < close; ++k) {
        if (tag[k] == '<') return fail("'<' in attribute");
        if (tag[k] == '&' && tag.compare(k, 5, "&amp;") != 0 &&
            tag.compare(k, 4, "&lt;") != 0 && tag.compare(k, 4, "&gt;") != 0 &&
            tag.compare(k, 6, "&quot;") != 0) {
          return fail("bad '&' in attribute");
        }
      }
      j = close + 1;
    }
    if (stack.empty() && root_seen) return fail("second root");
    root_seen = true;
    if (!self_closing) stack.push_back(name);
  }
  if (!stack.empty()) {
    *why = "unclosed <" + stack.back() + ">";
    return false;
  }
  return root_seen;
}

int Count(const std::string& hay, const std::string& needle) {
  int n = 0;
  for (size_t p = hay.find(needle); p != std::string::npos;
       p = hay.find(needle, p + 1)) {
    ++n;
  }
  return n;
}

// A 15-point stick body (metres, y up) raising its arms by `lift` (0-1)
// and stepping sideways by `spread` metres.
void Body(double lift, double spread, double shift,
          std::vector<std::array<double, 3>>* pts,
          std::vector<std::pair<int, int>>* edges) {
  const double a = lift * M_PI * 0.9;  // arm angle from hanging down
  const double la = 0.55;              // arm length
  *pts = {
      {shift, 1.0, 0},         // 0 pelvis
      {shift, 1.45, 0},        // 1 chest
      {shift, 1.72, 0},        // 2 head
      {shift - 0.2, 1.45, 0},  // 3 l shoulder
      {shift + 0.2, 1.45, 0},  // 4 r shoulder
      {shift - 0.2 - la / 2 * std::sin(a), 1.45 - la / 2 * std::cos(a), 0},
      {shift + 0.2 + la / 2 * std::sin(a), 1.45 - la / 2 * std::cos(a), 0},
      {shift - 0.2 - la * std::sin(a), 1.45 - la * std::cos(a), 0.05},
      {shift + 0.2 + la * std::sin(a), 1.45 - la * std::cos(a), 0.05},
      {shift - 0.1, 0.95, 0},              // 9 l hip
      {shift + 0.1, 0.95, 0},              // 10 r hip
      {shift - 0.1 - spread / 2, 0.5, 0},  // 11 l knee
      {shift + 0.1 + spread / 2, 0.5, 0},  // 12 r knee
      {shift - 0.1 - spread, 0.0, 0},      // 13 l foot
      {shift + 0.1 + spread, 0.0, 0},      // 14 r foot
  };
  *edges = {{0, 1}, {1, 2}, {1, 3},  {1, 4},  {3, 5},   {5, 7},   {4, 6},
            {6, 8}, {0, 9}, {0, 10}, {9, 11}, {11, 13}, {10, 12}, {12, 14}};
}

SummaryPicture Example(double seconds, double fps, int keyframes) {
  SummaryPicture p;
  p.title = "takes/dance <solo> & \"duet\" 'x'.bvh";
  p.fps = fps;
  const int n = static_cast<int>(seconds * fps);
  for (int i = 0; i < n; ++i) {
    const double t = i / fps;
    p.volume_l.push_back(400 + 150 * std::sin(2 * M_PI * t / 2.0) +
                         40 * std::sin(2 * M_PI * t / 0.7));
  }
  // A gap without volume.
  for (int i = n / 3; i < n / 3 + std::max(2, n / 40); ++i) {
    p.volume_l[i] = std::numeric_limits<double>::quiet_NaN();
  }
  // Key-frames at the extrema of the curve, then arbitrary frames until
  // there are `keyframes` of them.
  std::vector<Extremum> ex = FindExtrema(p.volume_l);
  for (int k = 0; static_cast<int>(ex.size()) < keyframes; ++k) {
    Extremum e;
    e.frame = (k * 7919) % n;
    e.kind = k % 2 == 0 ? ExtremumKind::kMax : ExtremumKind::kMin;
    ex.push_back(e);
  }
  ex.resize(keyframes);
  for (const Extremum& e : ex) {
    SummaryKeyframe kf;
    kf.frame = e.frame;
    kf.time_s = kf.frame / fps;
    kf.kind = e.kind;
    kf.volume_l = p.volume_l[kf.frame];
    const bool is_max = e.kind == ExtremumKind::kMax;
    Body(is_max ? 0.9 : 0.1, is_max ? 0.25 : 0.02, 0.0, &kf.points, &kf.edges);
    p.keyframes.push_back(kf);
  }
  return p;
}

void Dump(const std::string& name, const std::string& svg) {
  const char* dir = std::getenv("KINESPHERE_SVG_DUMP_DIR");
  if (dir == nullptr) return;
  std::ofstream(std::string(dir) + "/" + name) << svg;
}

TEST(SummarySvg, TwoSecondTakeIsWellFormedWithOneMarkerAndFigurePerKeyframe) {
  const SummaryPicture p = Example(2, 120, 6);
  const std::string svg = RenderSummarySvg(p);
  Dump("summary_2s.svg", svg);
  std::string why;
  EXPECT_TRUE(WellFormed(svg, &why)) << why;
  EXPECT_EQ(Count(svg, "class=\"kf-marker max\"") +
                Count(svg, "class=\"kf-marker min\""),
            6);
  EXPECT_EQ(Count(svg, "class=\"figure "), 6);
  EXPECT_EQ(Count(svg, "class=\"legend\""), 1);
  // The title is escaped.
  EXPECT_NE(svg.find("takes/dance &lt;solo&gt; &amp; &quot;duet&quot; "
                     "&apos;x&apos;.bvh"),
            std::string::npos);
  EXPECT_EQ(svg.find("<solo>"), std::string::npos);
}

TEST(SummarySvg, SixtySecondTakeWrapsFiguresIntoRows) {
  const SummaryPicture p = Example(60, 30, 100);
  const std::string svg = RenderSummarySvg(p);
  Dump("summary_60s.svg", svg);
  std::string why;
  EXPECT_TRUE(WellFormed(svg, &why)) << why;
  EXPECT_EQ(Count(svg, "class=\"kf-marker "), 100);
  EXPECT_EQ(Count(svg, "class=\"figure "), 100);
  // Crowded numbers on the curve are thinned out.
  EXPECT_LT(Count(svg, "class=\"kf-label\""), 100);
  EXPECT_GT(Count(svg, "class=\"kf-label\""), 10);
}

TEST(SummarySvg, NaNBreaksTheCurve) {
  SummaryPicture p;
  p.fps = 10;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  p.volume_l = {nan, 1, 2, 3, nan, nan, 4, 5, nan, 6, 7, nan};
  const std::string svg = RenderSummarySvg(p);
  std::string why;
  EXPECT_TRUE(WellFormed(svg, &why)) << why;
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  const size_t d = svg.find("class=\"volume-curve\"");
  ASSERT_NE(d, std::string::npos);
  const std::string path = svg.substr(d, svg.find("/>", d) - d);
  EXPECT_EQ(Count(path, "M"), 3);  // three runs of finite values
  EXPECT_EQ(Count(path, "L"), 4);
  EXPECT_EQ(Count(svg, "class=\"figure "), 0);
  EXPECT_EQ(Count(svg, "class=\"kf-marker "), 0);
}

TEST(SummarySvg, EmptyAndDegenerateInputsStillGiveADocument) {
  std::string why;
  EXPECT_TRUE(WellFormed(RenderSummarySvg(SummaryPicture()), &why)) << why;

  SummaryPicture p;
  p.fps = 30;
  p.volume_l.assign(10, std::numeric_limits<double>::quiet_NaN());
  SummaryKeyframe kf;  // no points, bad edges
  kf.edges = {{0, 5}, {-1, 2}};
  p.keyframes.push_back(kf);
  SummaryKeyframe missing;
  missing.kind = ExtremumKind::kMin;
  missing.points = {{0, 0, 0}, {std::nan(""), 1, 0}, {0, 1.7, 0}};
  missing.edges = {{0, 1}, {1, 2}, {0, 2}};
  p.keyframes.push_back(missing);
  const std::string svg = RenderSummarySvg(p);
  EXPECT_TRUE(WellFormed(svg, &why)) << why;
  EXPECT_EQ(Count(svg, "class=\"figure "), 2);
  EXPECT_EQ(Count(svg, "class=\"kf-marker "), 2);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

TEST(SummarySvg, CheckerRejectsBrokenXml) {
  std::string why;
  EXPECT_FALSE(WellFormed("<svg><g></svg>", &why));
  EXPECT_FALSE(WellFormed("<svg a=b/>", &why));
  EXPECT_FALSE(WellFormed("<svg>a & b</svg>", &why));
  EXPECT_TRUE(WellFormed("<svg><g a=\"1\"/>x &amp; y</svg>", &why)) << why;
}

}  // namespace
}  // namespace kinesphere
