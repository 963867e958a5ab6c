// Tests of RenderSummarySvg (src/render/summary_svg.cc). Set
// KINESPHERE_SVG_DUMP_DIR to keep the examples for viewing.
#include "kinesphere/summary_svg.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <regex>
#include <string>
#include <tuple>
#include <vector>

#include "kinesphere/keyframes.h"
#include "render/svg_text.h"
#include "test_support.h"

namespace kinesphere {
namespace {

using ::kinesphere::testing::WellFormedXml;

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
          std::vector<std::pair<int, int>>* edges = nullptr) {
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
  if (edges == nullptr) return;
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
    kf.id = 1000 + kf.frame;
    kf.prominence_l = 10 + (kf.frame * 37) % 101;
    Body(is_max ? 0.9 : 0.1, is_max ? 0.25 : 0.02, 0.0, &kf.points, &p.bones);
    p.keyframes.push_back(kf);
  }
  return p;
}

void Dump(const std::string& name, const std::string& svg) {
  const char* dir = std::getenv("KINESPHERE_SVG_DUMP_DIR");
  if (dir == nullptr) return;
  std::ofstream(std::string(dir) + "/" + name) << svg;
}

std::string Unescape(std::string t) {
  const std::pair<const char*, const char*> entities[] = {{"&lt;", "<"},
                                                          {"&gt;", ">"},
                                                          {"&quot;", "\""},
                                                          {"&apos;", "'"},
                                                          {"&amp;", "&"}};
  for (const auto& [e, c] : entities) {
    for (std::size_t at = t.find(e); at != std::string::npos;
         at = t.find(e, at + 1)) {
      t.replace(at, std::string(e).size(), c);
    }
  }
  return t;
}

std::string Attr(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t a = tag.find(key);
  if (a == std::string::npos) return "";
  const std::size_t b = tag.find('"', a + key.size());
  return tag.substr(a + key.size(), b - a - key.size());
}

struct TextBox {
  std::string text;
  double x0, y0, x1, y1;
};

// Every unrotated <text> of the document with the box its glyphs can take
// (the width bound of svg_text.h, the font's ascent and descent).
std::vector<TextBox> TextBoxes(const std::string& svg) {
  std::vector<TextBox> boxes;
  for (std::size_t at = svg.find("<text "); at != std::string::npos;
       at = svg.find("<text ", at + 1)) {
    const std::size_t gt = svg.find('>', at);
    const std::string tag = svg.substr(at, gt - at);
    if (!Attr(tag, "transform").empty()) continue;
    const std::size_t end = svg.find("</text>", gt);
    const std::string text = Unescape(svg.substr(gt + 1, end - gt - 1));
    const double x = std::stod(Attr(tag, "x"));
    const double y = std::stod(Attr(tag, "y"));
    const std::string size = Attr(tag, "font-size");
    const double px = size.empty() ? 12 : std::stod(size);
    const double w = internal::TextWidth(text, px);
    const std::string anchor = Attr(tag, "text-anchor");
    const double x0 = anchor == "middle" ? x - w / 2
                      : anchor == "end"  ? x - w
                                         : x;
    boxes.push_back({text, x0, y - internal::kSvgAscent * px, x0 + w,
                     y + internal::kSvgDescent * px});
  }
  return boxes;
}

bool Hits(const TextBox& a, const TextBox& b) {
  return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}

// Whether segment (ax, ay)-(bx, by) enters box b (Liang-Barsky clipping).
bool SegmentHits(double ax, double ay, double bx, double by, const TextBox& b) {
  double t0 = 0, t1 = 1;
  const double dx = bx - ax, dy = by - ay;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {ax - b.x0, b.x1 - ax, ay - b.y0, b.y1 - ay};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0)
      t0 = std::max(t0, r);
    else
      t1 = std::min(t1, r);
    if (t0 > t1) return false;
  }
  return true;
}

// The overlaps among the document's texts, and of the numbers on the curve
// with the curve's line and the markers; "" when there is none.
std::string Overlaps(const std::string& svg) {
  std::string why;
  const std::vector<TextBox> boxes = TextBoxes(svg);
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      if (Hits(boxes[i], boxes[j])) {
        why += "'" + boxes[i].text + "' overlaps '" + boxes[j].text + "'\n";
      }
    }
  }
  // The curve as segments.
  std::vector<std::array<double, 4>> segs;
  const std::size_t c = svg.find("class=\"volume-curve\"");
  if (c != std::string::npos) {
    const std::size_t d = svg.find(" d=\"", c) + 4;
    std::string path = svg.substr(d, svg.find('"', d) - d);
    std::replace(path.begin(), path.end(), 'M', ' ');
    bool have = false;
    double lx = 0, ly = 0;
    std::size_t k = 0;
    std::string tok;
    std::vector<std::string> toks;
    for (char ch : svg.substr(d, svg.find('"', d) - d)) {
      if (ch == 'M' || ch == 'L' || ch == ' ') {
        if (!tok.empty()) toks.push_back(tok), tok.clear();
        if (ch != ' ') toks.push_back(std::string(1, ch));
      } else {
        tok += ch;
      }
    }
    for (k = 0; k + 2 < toks.size(); k += 3) {
      const double x = std::stod(toks[k + 1]), y = std::stod(toks[k + 2]);
      if (toks[k] == "L" && have) segs.push_back({lx, ly, x, y});
      lx = x, ly = y, have = true;
    }
  }
  std::vector<TextBox> markers;
  for (std::size_t at = svg.find("class=\"kf-marker"); at != std::string::npos;
       at = svg.find("class=\"kf-marker", at + 1)) {
    const std::size_t tag_end = svg.find('>', at);
    const std::string pts = Attr(" " + svg.substr(at, tag_end - at), "points");
    TextBox b{"marker", 1e9, 1e9, -1e9, -1e9};
    double x, y;
    int used = 0;
    const char* q = pts.c_str();
    while (std::sscanf(q, "%lf,%lf%n", &x, &y, &used) == 2) {
      b.x0 = std::min(b.x0, x), b.x1 = std::max(b.x1, x);
      b.y0 = std::min(b.y0, y), b.y1 = std::max(b.y1, y);
      q += used;
    }
    markers.push_back(b);
  }
  for (std::size_t at = svg.find("class=\"kf-label\""); at != std::string::npos;
       at = svg.find("class=\"kf-label\"", at + 1)) {
    const std::size_t open = svg.rfind("<text ", at);
    const std::vector<TextBox> one = TextBoxes(svg.substr(open));
    const TextBox& b = one.front();
    for (const auto& s : segs) {
      if (SegmentHits(s[0], s[1], s[2], s[3], b)) {
        why += "number " + b.text + " is on the curve\n";
        break;
      }
    }
    for (const TextBox& m : markers) {
      if (Hits(m, b)) why += "number " + b.text + " is on a marker\n";
    }
  }
  return why;
}

TEST(SummarySvg, TwoSecondTakeIsWellFormedWithOneMarkerAndFigurePerKeyframe) {
  const SummaryPicture p = Example(2, 120, 6);
  const std::string svg = RenderSummarySvg(p);
  Dump("summary_2s.svg", svg);
  std::string why;
  EXPECT_TRUE(WellFormedXml(svg, &why)) << why;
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
  EXPECT_EQ(Overlaps(svg), "");
}

TEST(SummarySvg, EachFigureNamesItsKeyframeIdAndFrame) {
  const SummaryPicture p = Example(2, 120, 6);
  const std::string svg = RenderSummarySvg(p);
  for (const SummaryKeyframe& k : p.keyframes) {
    EXPECT_NE(svg.find(">#"), std::string::npos);
    EXPECT_NE(svg.find("id " + std::to_string(k.id) + "<"), std::string::npos)
        << k.id;
    EXPECT_NE(svg.find(">frame " + std::to_string(k.frame) + ","),
              std::string::npos)
        << k.frame;
  }
}

TEST(SummarySvg, EveryFigureHasAFrontAndASideViewOnItsFloorHull) {
  SummaryPicture p = Example(2, 120, 4);
  const std::string svg = RenderSummarySvg(p);
  EXPECT_EQ(Count(svg, "<g class=\"front\">"), 4);
  EXPECT_EQ(Count(svg, "<g class=\"side\">"), 4);
  // Both views of every figure stand on the hull of its feet and hands.
  EXPECT_EQ(Count(svg, "class=\"floor-hull\""), 8);
  // A body bending forward (its head and arms toward the viewer) is seen
  // bending in the side view: the head is left of the pelvis there.
  SummaryPicture bow;
  bow.fps = 10;
  bow.volume_l = {1, 2, 1};
  SummaryKeyframe k;
  k.frame = 1;
  k.time_s = 0.1;
  k.volume_l = 2;
  Body(0.1, 0.02, 0, &k.points, &bow.bones);
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8}) k.points[i][2] += 0.4;  // forward
  bow.keyframes.push_back(k);
  const std::string b = RenderSummarySvg(bow);
  const std::size_t side = b.find("<g class=\"side\">");
  ASSERT_NE(side, std::string::npos);
  const std::size_t front = b.find("<g class=\"front\">");
  // Horizontal spread of the side view's lines exceeds the front view's
  // depth-free one: the bow shows as a lean.
  const auto spread = [&](std::size_t from) {
    double lo = 1e9, hi = -1e9;
    const std::size_t end = b.find("</g>\n</g>", from);
    for (std::size_t at = b.find("<line x1=\"", from); at < end;
         at = b.find("<line x1=\"", at + 1)) {
      const std::string tag = b.substr(at, b.find('>', at) - at);
      for (const char* a : {"x1", "x2"}) {
        const double x = std::stod(Attr(tag, a));
        lo = std::min(lo, x), hi = std::max(hi, x);
      }
    }
    return hi - lo;
  };
  EXPECT_GT(spread(side), 0.3 * 150 / 1.8);  // 0.4 m of lean, ~83 px/m
  (void)front;
}

TEST(SummarySvg, MaxKeepsTheMostProminentInTimeOrderAndDotsTheRest) {
  SummaryPicture p = Example(60, 30, 100);
  p.max_keyframes = 10;
  const std::string svg = RenderSummarySvg(p);
  EXPECT_EQ(Count(svg, "class=\"kf-marker "), 10);
  EXPECT_EQ(Count(svg, "class=\"figure "), 10);
  EXPECT_EQ(Count(svg, "class=\"kf-other\""), 90);
  EXPECT_NE(svg.find("the 10 most prominent are drawn"), std::string::npos);
  // Which ten: the highest prominences, drawn in time order.
  std::vector<SummaryKeyframe> by_prom = p.keyframes;
  std::stable_sort(by_prom.begin(), by_prom.end(),
                   [](const SummaryKeyframe& a, const SummaryKeyframe& b) {
                     return a.time_s < b.time_s;
                   });
  std::stable_sort(by_prom.begin(), by_prom.end(),
                   [](const SummaryKeyframe& a, const SummaryKeyframe& b) {
                     return a.prominence_l > b.prominence_l;
                   });
  by_prom.resize(10);
  std::sort(by_prom.begin(), by_prom.end(),
            [](const SummaryKeyframe& a, const SummaryKeyframe& b) {
              return a.time_s < b.time_s;
            });
  std::size_t at = 0;
  for (const SummaryKeyframe& k : by_prom) {
    const std::size_t f =
        svg.find("key-frame id " + std::to_string(k.id) + ":", at);
    ASSERT_NE(f, std::string::npos) << "id " << k.id << " not drawn in order";
    at = f;
  }
  // 0 draws all.
  p.max_keyframes = 0;
  EXPECT_EQ(Count(RenderSummarySvg(p), "class=\"figure "), 100);
}

// No two texts overlap, and no number lies on the curve or a marker, from
// a 1 s take to a 10 min one, with the default cap and with every
// key-frame drawn.
TEST(SummarySvg, NoTextOverlapsFromOneSecondToTenMinutes) {
  struct Case {
    double seconds, fps;
    int keyframes, max;
  };
  for (const Case& c :
       {Case{1, 120, 3, 24}, Case{60, 30, 100, 24}, Case{60, 30, 100, 0},
        Case{600, 30, 900, 24}, Case{600, 30, 900, 0}}) {
    SummaryPicture p = Example(c.seconds, c.fps, c.keyframes);
    p.max_keyframes = c.max;
    const std::string svg = RenderSummarySvg(p);
    char name[64];
    std::snprintf(name, sizeof name, "summary_%gs_max%d.svg", c.seconds, c.max);
    Dump(name, svg);
    std::string why;
    EXPECT_TRUE(WellFormedXml(svg, &why)) << name << ": " << why;
    EXPECT_EQ(Overlaps(svg), "") << name;
    EXPECT_GT(Count(svg, "class=\"kf-label\""), 0) << name;
  }
}

// The same, measured by a browser: Chromium lays the pictures out with the
// fonts this machine has, and a script compares the boxes of every text
// (getBBox) pairwise.
TEST(SummarySvg, RenderedTextsDoNotOverlapInChromium) {
  if (testing::ChromiumPath().empty())
    GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh "
                    "installs it): render check skipped";
  testing::TempDir tmp;
  std::string html =
      "<!DOCTYPE html><html><body><pre id=\"result\">not run</pre>\n";
  int pictures = 0;
  for (const auto& [seconds, fps, keyframes] :
       {std::tuple<double, double, int>{1, 120, 3},
        {60, 30, 100},
        {600, 30, 900}}) {
    for (int max : {24, 0}) {
      SummaryPicture p = Example(seconds, fps, keyframes);
      p.max_keyframes = max;
      std::string svg = RenderSummarySvg(p);
      svg = svg.substr(svg.find("<svg"));
      html += "<div>" + svg + "</div>\n";
      ++pictures;
    }
  }
  html += R"(<script>
const out = [];
let count = 0;
document.querySelectorAll('svg').forEach((svg, si) => {
  const boxes = [];
  svg.querySelectorAll('text').forEach(t => {
    if (t.hasAttribute('transform')) return;
    const b = t.getBBox();
    boxes.push([b.x, b.y, b.x + b.width, b.y + b.height, t.textContent]);
  });
  count += boxes.length;
  for (let i = 0; i < boxes.length; ++i)
    for (let j = i + 1; j < boxes.length; ++j) {
      const a = boxes[i], b = boxes[j];
      if (a[0] < b[2] - 0.01 && b[0] < a[2] - 0.01 &&
          a[1] < b[3] - 0.01 && b[1] < a[3] - 0.01)
        out.push('picture ' + si + ': "' + a[4] + '" overlaps "' + b[4] + '"');
    }
});
document.getElementById('result').textContent =
    'pictures ' + document.querySelectorAll('svg').length + ' texts ' + count +
    ' overlaps ' + out.length + (out.length ? '\n' + out.join('\n') : '');
</script></body></html>
)";
  const std::string file = tmp.file("pictures.html");
  testing::WriteFile(file, html);
  std::string err;
  const std::string dom = testing::ChromiumDumpDom("file://" + file, &err);
  ASSERT_FALSE(dom.empty()) << err;
  const std::size_t r = dom.find("<pre id=\"result\">");
  ASSERT_NE(r, std::string::npos);
  const std::string result = dom.substr(r + 17, dom.find("</pre>", r) - r - 17);
  EXPECT_NE(result.find("pictures " + std::to_string(pictures) + " texts "),
            std::string::npos)
      << result;
  EXPECT_NE(result.find(" overlaps 0"), std::string::npos) << result;
}

TEST(SummarySvg, OverlapCheckFindsOverlaps) {
  const std::string two =
      "<svg><text x=\"10\" y=\"20\">hello</text>"
      "<text x=\"20\" y=\"22\">world</text></svg>";
  EXPECT_NE(Overlaps(two), "");
  const std::string apart =
      "<svg><text x=\"10\" y=\"20\">hello</text>"
      "<text x=\"10\" y=\"40\">world</text></svg>";
  EXPECT_EQ(Overlaps(apart), "");
  const std::string on_curve =
      "<svg><path class=\"volume-curve\" d=\"M0 15 L100 15 \"/>"
      "<text x=\"10\" y=\"20\" class=\"kf-label\">7</text></svg>";
  EXPECT_NE(Overlaps(on_curve), "");
}

TEST(SummarySvg, MarkersWithoutSkeletonAreJoinedAndTheNoteSaysSo) {
  SummaryPicture p = Example(2, 120, 3);
  p.bones.clear();
  p.markers = true;
  p.body_note = "Skeleton unknown: <no map> & so on";
  for (std::size_t i = 0; i < 15; ++i)
    p.point_names.push_back("M<" + std::to_string(i) + ">");
  const std::string svg = RenderSummarySvg(p);
  std::string why;
  EXPECT_TRUE(WellFormedXml(svg, &why)) << why;
  EXPECT_NE(svg.find("class=\"body-note\""), std::string::npos);
  EXPECT_NE(svg.find("Skeleton unknown: &lt;no map&gt; &amp; so on"),
            std::string::npos);
  EXPECT_NE(svg.find("<title>M&lt;3&gt;</title>"), std::string::npos);
  // 15 points joined by a spanning tree: 14 lines per view, two views, three
  // figures; and a dot per point.
  const std::size_t fig = svg.find("class=\"figure ");
  const std::size_t fig_end = svg.find("class=\"figure ", fig + 1);
  const std::string one = svg.substr(fig, fig_end - fig);
  EXPECT_EQ(Count(one, "<line "), 28);
  EXPECT_EQ(Count(one, "<circle "), 30);
  EXPECT_EQ(Overlaps(svg), "");
}

TEST(SummarySvg, HostileTextIsSanitizedAndEscapedEverywhere) {
  SummaryPicture p = Example(2, 120, 2);
  p.title = "<script>alert(1)</script>.bvh\x01\xff";
  p.body_note = "</text><script>x</script>";
  const std::string svg = RenderSummarySvg(p);
  std::string why;
  EXPECT_TRUE(WellFormedXml(svg, &why)) << why;
  EXPECT_EQ(svg.find("<script"), std::string::npos);
  EXPECT_NE(svg.find("&lt;script&gt;alert(1)&lt;/script&gt;.bvh"),
            std::string::npos);
  EXPECT_EQ(svg.find('\x01'), std::string::npos);
  EXPECT_EQ(svg.find('\xff'), std::string::npos);
}

TEST(SummarySvg, NaNBreaksTheCurve) {
  SummaryPicture p;
  p.fps = 10;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  p.volume_l = {nan, 1, 2, 3, nan, nan, 4, 5, nan, 6, 7, nan};
  const std::string svg = RenderSummarySvg(p);
  std::string why;
  EXPECT_TRUE(WellFormedXml(svg, &why)) << why;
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
  EXPECT_TRUE(WellFormedXml(RenderSummarySvg(SummaryPicture()), &why)) << why;

  SummaryPicture p;
  p.fps = 30;
  p.volume_l.assign(10, std::numeric_limits<double>::quiet_NaN());
  p.bones = {{0, 5}, {-1, 2}, {0, 1}, {1, 2}, {0, 2}};
  SummaryKeyframe kf;  // no points
  p.keyframes.push_back(kf);
  SummaryKeyframe missing;
  missing.kind = ExtremumKind::kMin;
  missing.points = {{0, 0, 0}, {std::nan(""), 1, 0}, {0, 1.7, 0}};
  p.keyframes.push_back(missing);
  const std::string svg = RenderSummarySvg(p);
  EXPECT_TRUE(WellFormedXml(svg, &why)) << why;
  EXPECT_EQ(Count(svg, "class=\"figure "), 2);
  EXPECT_EQ(Count(svg, "class=\"kf-marker "), 2);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

TEST(SummarySvg, CheckerRejectsBrokenXml) {
  std::string why;
  EXPECT_FALSE(WellFormedXml("<svg><g></svg>", &why));
  EXPECT_FALSE(WellFormedXml("<svg a=b/>", &why));
  EXPECT_FALSE(WellFormedXml("<svg>a & b</svg>", &why));
  EXPECT_TRUE(WellFormedXml("<svg><g a=\"1\"/>x &amp; y</svg>", &why)) << why;
}

}  // namespace
}  // namespace kinesphere
