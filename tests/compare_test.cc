// Tests of the comparison of two performances (src/compare/compare.cc,
// load.cc): identity, recovered time warps of the project's own rewritten
// copies (other frame rate, moved / turned / scaled), the Bandai styles, and
// the errors.
#include "kinesphere/compare.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/read.h"
#include "kinesphere/volume.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// The synthetic dance: `seconds` long at `fps`.
std::string DanceBvh(double seconds, double fps, std::uint32_t seed = 7) {
  synth::SynthOptions o;
  o.dance = true;
  o.fps = fps;
  o.frames = static_cast<int>(seconds * fps) + 1;
  o.seed = seed;
  return synth::SynthesizeBvh(o);
}

std::string Rewrite(const std::string& bvh, const synth::RewriteOptions& o) {
  std::string error;
  std::string out = synth::RewriteBvh(bvh, o, &error);
  EXPECT_FALSE(out.empty()) << error;
  return out;
}

// Takes written into a temporary folder and indexed into one catalog.
struct Archive {
  TempDir dir;
  std::string db;
  explicit Archive(const std::map<std::string, std::string>& files) {
    fs::create_directory(dir.path() / "takes");
    for (const auto& [name, bytes] : files)
      testing::WriteFile(dir.file("takes/" + name), bytes);
    db = dir.file("a.db");
    IngestOptions io;
    io.db_path = db;
    io.paths = {dir.file("takes")};
    io.jobs = 1;
    Result<IngestReport> r = Ingest(io);
    EXPECT_TRUE(r.ok()) << r.status().message();
    if (r.ok()) EXPECT_EQ(r->failed, 0) << r->failures.front();
  }
  std::string path(const std::string& name) const {
    return dir.file("takes/" + name);
  }
  Result<PerformanceComparison> Compare(const std::string& a,
                                        const std::string& b,
                                        const CompareParams& p = {}) {
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, false);
    if (!c.ok()) return c.status();
    return ComparePerformances(**c, a, b, p);
  }
};

// The recovered warp at every key-frame of A is within 2 samples at 30 Hz
// of the true one, and every key-frame of A that has a counterpart in B (a
// selected key-frame of the same kind within 2 samples of its true time)
// is paired with it; at least `coverage` of them have one. (The selection
// works in seconds and key-frames per second, so a time-warped copy of a
// real take selects a partly different set: there fewer have one.)
void ExpectRecovers(const PerformanceComparison& pc,
                    const synth::WarpKnots& knots, double coverage = 0.9) {
  const Comparison& c = pc.comparison;
  const double tol = 2.0 / 30;
  ASSERT_FALSE(c.pairs.empty());
  int with_counterpart = 0;
  double worst = 0;
  for (const KeyframePair& p : c.pairs) {
    const double truth = synth::CopyTime(knots, p.a.time_s);
    worst = std::max(worst, std::abs(p.b_aligned_time_s - truth));
    EXPECT_NEAR(p.b_aligned_time_s, truth, tol)
        << "key-frame of A at " << p.a.time_s << " s";
    const KeyframeRecord* counterpart = nullptr;
    for (const KeyframeRecord& k : pc.keyframes_b)
      if (k.kind == p.a.kind && std::abs(k.time_s - truth) <= tol &&
          (!counterpart ||
           std::abs(k.time_s - truth) < std::abs(counterpart->time_s - truth)))
        counterpart = &k;
    if (!counterpart) continue;
    ++with_counterpart;
    ASSERT_TRUE(p.b.has_value()) << "key-frame of A at " << p.a.time_s
                                 << " s has no partner; its counterpart is at "
                                 << counterpart->time_s << " s";
    EXPECT_EQ(p.b->id, counterpart->id)
        << "key-frame of A at " << p.a.time_s << " s paired with B's at "
        << p.b->time_s << " s instead of " << counterpart->time_s << " s";
  }
  std::printf(
      "warp error at A's %zu key-frames: at most %.2f frames at 30 Hz; %d "
      "have a counterpart in B\n",
      c.pairs.size(), worst * 30, with_counterpart);
  EXPECT_GE(with_counterpart, coverage * c.pairs.size())
      << with_counterpart << " of " << c.pairs.size()
      << " key-frames of A have a counterpart in B";
}

// The first half played 1.3x slower, the second 0.8x (copy time per source
// time), for a source of `seconds`.
synth::WarpKnots SlowThenFast(double seconds) {
  const double h = seconds / 2;
  return {{0, 0}, {1.3 * h, h}, {1.3 * h + 0.8 * h, seconds}};
}

void ExpectTwoTempoSegments(const Comparison& c) {
  ASSERT_GE(c.segments.size(), 2u);
  EXPECT_LE(c.segments.size(), 3u);
  EXPECT_NEAR(c.segments.front().tempo_ratio, 1.3, 0.05);
  EXPECT_NEAR(c.segments.back().tempo_ratio, 0.8, 0.05);
}

TEST(Compare, TakeAgainstItselfIsTheIdentity) {
  Archive a({{"dance.bvh", DanceBvh(30, 60)}});
  Result<PerformanceComparison> r =
      a.Compare(a.path("dance.bvh"), a.path("dance.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Comparison& c = r->comparison;
  ASSERT_GE(c.pairs.size(), 10u);
  for (const KeyframePair& p : c.pairs) {
    ASSERT_TRUE(p.b.has_value()) << p.a.time_s;
    EXPECT_EQ(p.b->id, p.a.id);
    EXPECT_EQ(p.distance, 0.0);
    EXPECT_NEAR(p.b_aligned_time_s, p.a.time_s, 1e-9);
  }
  EXPECT_TRUE(c.unmatched_b.empty());
  EXPECT_EQ(c.matched_share, 1.0);
  EXPECT_EQ(c.cost, 0.0);
  EXPECT_NEAR(c.tempo_ratio, 1.0, 1e-12);
  ASSERT_EQ(c.segments.size(), 1u);
  EXPECT_NEAR(c.segments[0].tempo_ratio, 1.0, 1e-9);
  for (const auto& [ta, tb] : c.path) EXPECT_EQ(ta, tb);
  EXPECT_EQ(c.pairs.front().label, "a");
  EXPECT_EQ(c.pairs[1].label, "b");
}

// Regression: pairs were made closest first, each alone, so two of
// different kinds could cross (A's min before its max paired with B's min
// after B's max; seen comparing Bandai call_normal_002 with
// guide_childish_001). The alignment is monotone; so are its pairs now.
TEST(Compare, PairsKeepTheOrderOfTimeInBothTakes) {
  Result<Motion> m = ReadMotionFromBuffer("d.bvh", DanceBvh(4, 30));
  ASSERT_TRUE(m.ok()) << m.status().message();
  CompareInput a, b;
  a.motion = *m;
  a.volume_l = ComputeVolumeCurve(*m).volume_l;
  b = a;
  // Identity warp; A: min at 1.0 s, max at 1.3 s; B: max at 0.9 s, min at
  // 1.35 s. Closest first: A's min with B's min (0.35 s), then A's max with
  // B's max (0.4 s) would cross it.
  a.keyframes = {{1, 30, 1.0, ExtremumKind::kMin, 0},
                 {2, 39, 1.3, ExtremumKind::kMax, 0}};
  b.keyframes = {{3, 27, 0.9, ExtremumKind::kMax, 0},
                 {4, 41, 41 / 30.0, ExtremumKind::kMin, 0}};
  Result<Comparison> r = CompareTakes(a, b);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->pairs.size(), 2u);
  int made = 0;
  double last_b = -1;
  for (const KeyframePair& p : r->pairs) {
    if (!p.b) continue;
    ++made;
    EXPECT_GT(p.b->time_s, last_b) << "a pair crosses the one before";
    last_b = p.b->time_s;
  }
  EXPECT_EQ(made, 1);
  ASSERT_TRUE(r->pairs[0].b.has_value());
  EXPECT_EQ(r->pairs[0].b->id, 4);
  EXPECT_EQ(r->unmatched_b.size(), 1u);
}

TEST(Compare, RecoversTheWarpOfATimeWarpedCopy) {
  const std::string src = DanceBvh(40, 60);
  synth::RewriteOptions o;
  o.knots = SlowThenFast(40);
  Archive a({{"a.bvh", src}, {"b.bvh", Rewrite(src, o)}});
  Result<PerformanceComparison> r = a.Compare(a.path("a.bvh"), a.path("b.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectRecovers(*r, o.knots);
  ExpectTwoTempoSegments(r->comparison);
  EXPECT_NEAR(r->comparison.tempo_ratio, 1.05, 0.02);
}

TEST(Compare, RecoversTheWarpAcrossFrameRatesAndPlacement) {
  const std::string src = DanceBvh(40, 120, 11);
  synth::RewriteOptions o;
  o.knots = SlowThenFast(40);
  o.fps = 60;
  o.scale = 1.25;
  o.yaw_deg = 70;
  o.offset = {150, 0, -80};
  Archive a({{"a120.bvh", src}, {"b60.bvh", Rewrite(src, o)}});
  Result<PerformanceComparison> r =
      a.Compare(a.path("a120.bvh"), a.path("b60.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectRecovers(*r, o.knots);
  ExpectTwoTempoSegments(r->comparison);
  // And the other way round: a 60 fps source against a 120 fps copy.
  const std::string src60 = DanceBvh(40, 60, 11);
  o.fps = 120;
  Archive b({{"a60.bvh", src60}, {"b120.bvh", Rewrite(src60, o)}});
  r = b.Compare(b.path("a60.bvh"), b.path("b120.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectRecovers(*r, o.knots);
  ExpectTwoTempoSegments(r->comparison);
}

// The same on a real take: a Bandai dance, its copy warped, at 60 fps
// instead of 30, moved, turned and scaled.
TEST(Compare, RecoversTheWarpOfARealDanceCopy) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  const std::string src = testing::ReadFile(
      shared + "/bandai1/dataset-1_dance-short_normal_001.bvh");
  Result<Motion> m = ReadMotionFromBuffer("dance.bvh", src);
  ASSERT_TRUE(m.ok()) << m.status().message();
  synth::RewriteOptions o;
  o.knots = SlowThenFast((m->frame_count - 1) / m->fps);
  o.fps = 60;
  o.scale = 0.9;
  o.yaw_deg = -135;
  o.offset = {-200, 0, 350};
  Archive a({{"a.bvh", src}, {"b.bvh", Rewrite(src, o)}});
  Result<PerformanceComparison> r = a.Compare(a.path("a.bvh"), a.path("b.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  // Both start with a long still part (A 9 s, B 11.7 s): the tempo is
  // told over the moving part.
  const Comparison& c = r->comparison;
  EXPECT_GT(c.a_still_lead_s, 8);
  EXPECT_NEAR(c.moving_from_s, c.a_still_lead_s, 0.5);
  ExpectRecovers(*r, o.knots, 0.3);
  ExpectTwoTempoSegments(r->comparison);
}

// The paper's own comparison, of the volume curves only: the warp of a
// time-warped copy is recovered from V(t) alone.
TEST(Compare, ByVolumeRecoversTheWarpOfATimeWarpedCopy) {
  const std::string src = DanceBvh(40, 60);
  synth::RewriteOptions o;
  o.knots = SlowThenFast(40);
  Archive a({{"a.bvh", src}, {"b.bvh", Rewrite(src, o)}});
  CompareParams p;
  p.by = CompareBy::kVolume;
  Result<PerformanceComparison> r =
      a.Compare(a.path("a.bvh"), a.path("b.bvh"), p);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Comparison& c = r->comparison;
  EXPECT_EQ(c.by, CompareBy::kVolume);
  EXPECT_TRUE(c.by_reason.empty());
  // The warp at every second of A within 3 samples at 30 Hz.
  double worst = 0;
  for (double t = 1; t < 39; t += 1)
    worst = std::max(worst,
                     std::abs(AlignedTime(c, t) - synth::CopyTime(o.knots, t)));
  EXPECT_LT(worst, 3.0 / 30);
  ExpectTwoTempoSegments(c);
  EXPECT_EQ(c.verdict.kind, VerdictKind::kSame) << c.verdict.score;
}

// In sync: a copy whose time is shifted by 0.5 s (it starts half a second
// into the movement) has its offset found, pairs by time, tempo 1.
TEST(Compare, SyncFindsTheOffsetOfAShiftedCopy) {
  const std::string src = DanceBvh(20, 60, 5);
  synth::RewriteOptions o;
  o.knots = {{0, 0.5}, {19.5, 20}};  // copy time 0 is source time 0.5
  Archive a({{"a.bvh", src}, {"b.bvh", Rewrite(src, o)}});
  for (CompareBy by : {CompareBy::kPose, CompareBy::kVolume}) {
    CompareParams p;
    p.by = by;
    p.sync = true;
    Result<PerformanceComparison> r =
        a.Compare(a.path("a.bvh"), a.path("b.bvh"), p);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const Comparison& c = r->comparison;
    EXPECT_TRUE(c.synced);
    EXPECT_TRUE(c.sync_offset_found);
    // B's time = A's - 0.5 s.
    EXPECT_NEAR(c.sync_offset_s, -0.5, 1e-9) << CompareByName(by);
    EXPECT_EQ(c.tempo_ratio, 1.0);
    ASSERT_EQ(c.segments.size(), 1u);
    EXPECT_EQ(c.segments[0].tempo_ratio, 1.0);
    for (const auto& [ta, tb] : c.path) EXPECT_NEAR(tb, ta - 0.5, 1e-9);
    EXPECT_NEAR(AlignedTime(c, 10), 9.5, 1e-9);
    EXPECT_GT(c.matched, 5);
    EXPECT_EQ(c.verdict.kind, VerdictKind::kSame) << c.verdict.score;
  }
  // A given offset is used as given (to a sample at 30 Hz).
  CompareParams given;
  given.sync = true;
  given.sync_offset_s = 1.0;
  Result<PerformanceComparison> r =
      a.Compare(a.path("a.bvh"), a.path("b.bvh"), given);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->comparison.sync_offset_found);
  EXPECT_NEAR(r->comparison.sync_offset_s, 1.0, 1e-9);
  EXPECT_NEAR(AlignedTime(r->comparison, 5), 6.0, 1e-9);
  // An offset that leaves nothing overlapping is an error saying so.
  given.sync_offset_s = 100;
  Result<PerformanceComparison> none =
      a.Compare(a.path("a.bvh"), a.path("b.bvh"), given);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("do not overlap"), std::string::npos)
      << none.status().message();
}

// The verdict: a take against a warped copy of itself is the same
// movement; two unrelated synthetic movements (the dance against the arm
// wave) are not.
TEST(Compare, VerdictTellsACopyFromAnotherMovement) {
  const std::string src = DanceBvh(30, 60, 2);
  synth::RewriteOptions o;
  o.knots = SlowThenFast(30);
  synth::SynthOptions wave;
  wave.frames = 1800;
  wave.fps = 60;
  Archive a({{"a.bvh", src},
             {"b.bvh", Rewrite(src, o)},
             {"wave.bvh", synth::SynthesizeBvh(wave)}});
  for (CompareBy by : {CompareBy::kPose, CompareBy::kVolume}) {
    CompareParams p;
    p.by = by;
    Result<PerformanceComparison> copy =
        a.Compare(a.path("a.bvh"), a.path("b.bvh"), p);
    ASSERT_TRUE(copy.ok()) << copy.status().message();
    const CompareVerdict& same = copy->comparison.verdict;
    EXPECT_EQ(same.kind, VerdictKind::kSame)
        << CompareByName(by) << " " << same.score;
    Result<PerformanceComparison> other =
        a.Compare(a.path("a.bvh"), a.path("wave.bvh"), p);
    ASSERT_TRUE(other.ok()) << other.status().message();
    const CompareVerdict& v = other->comparison.verdict;
    EXPECT_NE(v.kind, VerdictKind::kSame)
        << CompareByName(by) << " " << v.score;
    EXPECT_GT(v.score, same.score) << CompareByName(by);
    EXPECT_LT(v.same_below, v.different_above);
    std::printf("verdict by %s: copy %.3f (%s), dance against wave %.3f (%s)\n",
                CompareByName(by), same.score, VerdictName(same.kind), v.score,
                VerdictName(v.kind));
  }
}

// A long still lead-in and tail on one take only: they are left out of the
// alignment instead of being forced onto the other's first and last moments.
TEST(Compare, StillEndsOfOneTakeAreNotForcedOntoTheOther) {
  const std::string src = DanceBvh(30, 60, 5);
  synth::RewriteOptions o;
  // 4 s holding the first frame, the take, then 5 s holding the last.
  o.knots = {{0, 0}, {4, 0}, {34, 30}, {39, 30}};
  Archive a({{"a.bvh", src}, {"b.bvh", Rewrite(src, o)}});
  Result<PerformanceComparison> r = a.Compare(a.path("a.bvh"), a.path("b.bvh"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Comparison& c = r->comparison;
  EXPECT_GT(c.b_still_lead_s, 3.0);
  EXPECT_GT(c.b_still_tail_s, 4.0);
  ExpectRecovers(*r, o.knots);
  ASSERT_FALSE(c.segments.empty());
  for (const TempoSegment& s : c.segments)
    EXPECT_NEAR(s.tempo_ratio, 1.0, 0.05) << s.a_from_s << ".." << s.a_to_s;
}

// Bandai dataset 2: 10 contents x 7 styles. For every take A, every other
// style and every other content: A against the same content in that style
// has a lower mean pose distance than against the other content in that
// style, for most such triples.
TEST(Compare, BandaiSameContentAlignsCloserThanOtherContent) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(shared);
  struct Take {
    std::string content, style;
    CompareInput input;
  };
  std::vector<Take> takes;
  for (const auto& e : fs::directory_iterator(shared + "/bandai2")) {
    const std::string name = e.path().filename().string();
    // dataset-2_<content>_<style>_001.bvh
    const std::size_t a = name.find('_'), c = name.rfind('_');
    const std::size_t b = name.rfind('_', c - 1);
    if (e.path().extension() != ".bvh" || a == b) continue;
    Result<Motion> m = ReadMotion(e.path().string());
    ASSERT_TRUE(m.ok()) << m.status().message();
    Take t{name.substr(a + 1, b - a - 1), name.substr(b + 1, c - b - 1), {}};
    t.input.volume_l = ComputeVolumeCurve(*m).volume_l;
    t.input.motion = std::move(m).value();
    takes.push_back(std::move(t));
  }
  ASSERT_EQ(takes.size(), 70u);
  std::map<std::pair<int, int>, double> cost;
  // The alignment is symmetric (symmetric steps, still ends on both
  // sides), so each unordered pair is compared once.
  auto cost_of = [&](int i, int j) {
    if (j < i) std::swap(i, j);
    auto it = cost.find({i, j});
    if (it != cost.end()) return it->second;
    Result<Comparison> r = CompareTakes(takes[i].input, takes[j].input);
    EXPECT_TRUE(r.ok()) << r.status().message();
    return cost[{i, j}] = r.ok() ? r->cost : 0;
  };
  int triples = 0, closer = 0, firsts = 0, rankings = 0;
  for (int i = 0; i < static_cast<int>(takes.size()); ++i) {
    std::map<std::string, std::map<std::string, int>> by_style;  // style ->
    for (int j = 0; j < static_cast<int>(takes.size()); ++j)     // content
      if (takes[j].style != takes[i].style)
        by_style[takes[j].style][takes[j].content] = j;
    for (const auto& [style, contents] : by_style) {
      const auto same = contents.find(takes[i].content);
      ASSERT_NE(same, contents.end());
      const double d_same = cost_of(i, same->second);
      bool first = true;
      for (const auto& [content, j] : contents) {
        if (content == takes[i].content) continue;
        ++triples;
        if (d_same < cost_of(i, j))
          ++closer;
        else
          first = false;
      }
      ++rankings;
      firsts += first;
    }
  }
  const double share = double(closer) / triples;
  std::printf(
      "Bandai dataset 2: same content closer than another content in %d of "
      "%d (A, other style, other content) triples (%.1f%%); the same "
      "content is the closest of the style in %d of %d (%.1f%%)\n",
      closer, triples, 100 * share, firsts, rankings,
      100.0 * firsts / rankings);
  EXPECT_GE(share, 0.8);
}

// The errors of ComparePerformances, each naming what and where.
TEST(Compare, ErrorsSayWhatAndWhere) {
  const std::string dance = DanceBvh(10, 30);
  std::string one_frame;
  {
    synth::SynthOptions o;
    o.frames = 1;
    one_frame = synth::SynthesizeBvh(o);
  }
  // A skeleton that does not map onto the canonical body: every joint
  // renamed J0, J1, ...
  std::string unmapped;
  {
    std::istringstream in(dance);
    int n = 0;
    for (std::string line; std::getline(in, line);) {
      for (const char* w : {"ROOT ", "JOINT "}) {
        const std::size_t at = line.find(w);
        if (at != std::string::npos)
          line =
              line.substr(0, at + std::strlen(w)) + "J" + std::to_string(n++);
      }
      unmapped += line + '\n';
    }
  }
  Archive a({{"dance.bvh", dance},
             {"dance2.bvh", dance},
             {"one.bvh", one_frame},
             {"odd.bvh", unmapped},
             {"gone.bvh", dance},
             {"edited.bvh", dance}});
  CompareParams by_pose;
  by_pose.by = CompareBy::kPose;
  auto error = [&](const std::string& x, const std::string& y) {
    Result<PerformanceComparison> r = a.Compare(x, y, by_pose);
    EXPECT_FALSE(r.ok()) << x << " vs " << y;
    return r.ok() ? std::string() : r.status().message();
  };
  const std::string ok = a.path("dance.bvh");
  EXPECT_NE(error(ok, "nosuch.bvh").find("no performance matches 'nosuch.bvh'"),
            std::string::npos);
  EXPECT_NE(error("ne.bvh", ok).find("'ne.bvh' is ambiguous"),
            std::string::npos);
  EXPECT_NE(error(ok, "one.bvh").find("1 frame(s)"), std::string::npos)
      << error(ok, "one.bvh");
  const std::string odd = error("odd.bvh", ok);
  EXPECT_NE(odd.find(a.path("odd.bvh")), std::string::npos) << odd;
  EXPECT_NE(odd.find("no pose descriptors"), std::string::npos) << odd;
  EXPECT_NE(odd.find("--by volume"), std::string::npos) << odd;
  // By default such a take is compared by its volume curve, saying why.
  Result<PerformanceComparison> by_volume = a.Compare("odd.bvh", ok);
  ASSERT_TRUE(by_volume.ok()) << by_volume.status().message();
  EXPECT_EQ(by_volume->comparison.by, CompareBy::kVolume);
  EXPECT_NE(by_volume->comparison.by_reason.find("no pose descriptors"),
            std::string::npos)
      << by_volume->comparison.by_reason;
  fs::remove(a.path("gone.bvh"));
  const std::string gone = error(ok, "gone.bvh");
  EXPECT_NE(gone.find(a.path("gone.bvh") + ": the file is gone"),
            std::string::npos)
      << gone;
  testing::WriteFile(a.path("edited.bvh"), DanceBvh(10, 30, 99));
  const std::string edited = error("edited.bvh", ok);
  EXPECT_NE(edited.find(a.path("edited.bvh") + ": the file has changed"),
            std::string::npos)
      << edited;
  EXPECT_TRUE(a.Compare(ok, "dance2.bvh").ok());
}

}  // namespace
}  // namespace kinesphere
