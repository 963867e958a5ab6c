// Tests of FindGlitches, GlitchFrames, BridgeFrames, WithoutGlitches and
// GlitchWarning (src/keyframes/glitches.cc), and of what BuildTake does with
// a take that carries a known flip (src/synth: SynthOptions::flip_frames).
#include "kinesphere/glitches.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "kinesphere/volume.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

synth::SynthOptions Wave120() {
  synth::SynthOptions o;
  o.frames = 600;
  o.fps = 120;
  o.period_frames = 240;
  o.noise_deg = 0.5;
  o.seed = 3;
  return o;
}

Motion Read(const synth::SynthOptions& o) {
  Result<Motion> m = ReadMotionFromBuffer("take.bvh", synth::SynthesizeBvh(o));
  EXPECT_TRUE(m.ok()) << m.status().message();
  return m.ok() ? std::move(m).value() : Motion();
}

std::set<int> FramesOf(const FrameFlags& f) {
  std::set<int> s;
  for (int i = 0; i < static_cast<int>(f.size()); ++i)
    if (f[i]) s.insert(i);
  return s;
}

TEST(Glitches, AOneAndATwoFrameFlipAreFoundAndNothingElse) {
  synth::SynthOptions o = Wave120();
  EXPECT_TRUE(FindGlitches(Read(o)).empty());  // the noisy wave itself
  o.flip_frames = {100, 300, 301};
  const Motion m = Read(o);
  const std::vector<Glitch> g = FindGlitches(m);
  ASSERT_FALSE(g.empty());
  EXPECT_EQ(FramesOf(GlitchFrames(m, g)), (std::set<int>{100, 300, 301}));
  for (const Glitch& x : g) {
    // Only the left arm's points below the shoulder move.
    const std::string& name = m.point_names[x.point];
    EXPECT_NE(name.find("Left"), std::string::npos) << name;
    EXPECT_EQ(x.frames, x.first_frame == 100 ? 1 : 2);
    EXPECT_GT(x.jump_m, 10.0 / 120);
  }
  // Dance (every limb moving) at 30 fps: a flip is still found.
  synth::SynthOptions d;
  d.dance = true;
  d.frames = 300;
  d.fps = 30;
  EXPECT_TRUE(FindGlitches(Read(d)).empty());
  d.flip_frames = {150};
  const Motion dm = Read(d);
  EXPECT_EQ(FramesOf(GlitchFrames(dm, FindGlitches(dm))), std::set<int>{150});
}

TEST(Glitches, AFastMovementThatGoesOnIsNoGlitch) {
  // A point at 30 m/s for 3 frames, never coming back: beyond the speed
  // limit, but not a jump and back.
  Motion m;
  m.fps = 100;
  m.frame_count = 50;
  m.unit = Unit::kMetre;
  m.point_names = {"hand"};
  for (int f = 0; f < 50; ++f) {
    const double x = f < 20 ? 0 : f < 23 ? 0.3 * (f - 19) : 0.9;
    m.positions.insert(m.positions.end(), {x, 1, 0});
  }
  EXPECT_TRUE(FindGlitches(m).empty());
  // The same jump coming back at once is one.
  m.positions[21 * 3] = 0.9;
  for (int f = 22; f < 50; ++f) m.positions[f * 3] = 0;
  const std::vector<Glitch> g = FindGlitches(m);
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].first_frame, 20);
  EXPECT_EQ(g[0].frames, 2);
  // A missing point around it: nothing can be said.
  m.present.assign(50, 1);
  m.present[19] = 0;
  EXPECT_TRUE(FindGlitches(m).empty());
}

TEST(Glitches, BridgeFramesDrawsTheLineAroundTheFlaggedRuns) {
  const std::vector<double> v = {1, 2, 100, 100, 5, kNaN, 7, 50};
  FrameFlags f(v.size(), 0);
  f[2] = f[3] = 1;
  f[7] = 1;
  const std::vector<double> b = BridgeFrames(v, f);
  EXPECT_DOUBLE_EQ(b[2], 3);
  EXPECT_DOUBLE_EQ(b[3], 4);
  EXPECT_DOUBLE_EQ(b[7], 7);      // the end: the nearest value
  EXPECT_TRUE(std::isnan(b[5]));  // unflagged frames are kept as they are
  EXPECT_DOUBLE_EQ(b[0], 1);
  // Nothing finite around: NaN.
  EXPECT_TRUE(std::isnan(BridgeFrames({kNaN, 3}, FrameFlags{0, 1})[1]));
}

TEST(Glitches, AVolumeSpikeIsOneThatLeavesAndComesBackAtOnce) {
  // 30 fps: a 25% jump and back within 2 frames, up or down.
  std::vector<double> v(40, 100);
  for (int f = 0; f < 40; ++f) v[f] += f;  // a slow rise
  v[10] = 200;                             // a 1-frame spike up
  v[20] = v[21] = 50;                      // a 2-frame dip
  std::vector<VolumeSpike> s = FindVolumeSpikes(v, 30, {});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].first_frame, 10);
  EXPECT_EQ(s[0].frames, 1);
  EXPECT_NEAR(s[0].ratio, 200.0 / 109, 1e-9);
  EXPECT_EQ(s[1].first_frame, 20);
  EXPECT_EQ(s[1].frames, 2);
  // A step that stays (the arms opened and held) is no spike.
  std::vector<double> step(40, 100);
  for (int f = 10; f < 40; ++f) step[f] = 200;
  EXPECT_TRUE(FindVolumeSpikes(step, 30, {}).empty());
  // 10% is movement at 120 fps, and a doubling over 3 frames too.
  std::vector<double> soft(40, 100);
  soft[10] = 110;
  soft[20] = 150, soft[21] = 200, soft[22] = 150;
  EXPECT_TRUE(FindVolumeSpikes(soft, 120, {}).empty());
  // At 5 fps a 40% change a frame is within the rate (6.9/s: 1.38/frame).
  std::vector<double> slow(40, 100);
  slow[10] = 140;
  EXPECT_TRUE(FindVolumeSpikes(slow, 5, {}).empty());
  EXPECT_EQ(FindVolumeSpikes(slow, 30, {}).size(), 1u);
  // Frames already flagged (a point's glitch) are not found again.
  FrameFlags skip(40, 0);
  skip[10] = 1;
  s = FindVolumeSpikes(v, 30, skip);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].first_frame, 20);
  // No volume (NaN) next to it: nothing said.
  v[9] = kNaN;
  EXPECT_EQ(FindVolumeSpikes(v, 30, {}).size(), 1u);
}

// Issue 22.3: a ghost marker, present for one frame only 2 m beside the
// body, makes a volume spike no point's jump explains (FindGlitches cannot
// see a point absent before and after); it is warned and no key-frame.
TEST(Glitches, AGhostMarkersVolumeSpikeIsWarnedAndNotSelected) {
  Motion m = Read(Wave120());
  const IndexedTake clean = BuildTake(m, TakeOptions());
  const std::size_t P = m.point_count();
  Motion g = m;
  g.point_names.push_back("Ghost");
  g.parents.push_back(-1);
  g.positions.clear();
  g.present.clear();
  constexpr int kGhost = 250;
  for (int f = 0; f < m.frame_count; ++f) {
    const double* row = m.frame(f);
    g.positions.insert(g.positions.end(), row, row + 3 * P);
    // 2 m to the side of the root, at hip height.
    g.positions.insert(g.positions.end(), {row[0] + 200, row[1], row[2]});
    for (std::size_t p = 0; p < P; ++p) g.present.push_back(1);
    g.present.push_back(f == kGhost);
  }
  EXPECT_TRUE(FindGlitches(g).empty());
  const IndexedTake t = BuildTake(g, TakeOptions());
  EXPECT_GT(t.curve.volume_l[kGhost], 1.5 * clean.curve.volume_l[kGhost]);
  ASSERT_EQ(t.performance.warnings.size(), 1u);
  const std::string& w = t.performance.warnings[0];
  EXPECT_NE(w.find("volume spike (the volume leaving"), std::string::npos) << w;
  EXPECT_NE(w.find("at frame 250;"), std::string::npos) << w;
  bool raw_extremum = false;
  for (const Extremum& e : FindExtrema(t.curve.volume_l))
    raw_extremum |= e.frame == kGhost;
  EXPECT_TRUE(raw_extremum);
  for (const KeyframeRecord& k : t.keyframes) EXPECT_NE(k.frame, kGhost);
  EXPECT_EQ(t.curve.volume_l[kGhost - 5], clean.curve.volume_l[kGhost - 5]);
}

// Issue 22.3: a generated take with a known flip warns with the frames, has
// no key-frame (nor raw extremum) there, keeps the spike in its stored
// curve, and its key-frames and descriptors are those of the same take
// without the flip.
TEST(Glitches, AFlippedTakeIsWarnedAndItsKeyframesAreTheCleanOnes) {
  synth::SynthOptions o = Wave120();
  const IndexedTake clean = BuildTake(Read(o), TakeOptions());
  o.flip_frames = {100, 300, 301};
  const Motion m = Read(o);
  const IndexedTake t = BuildTake(m, TakeOptions());

  ASSERT_EQ(t.performance.warnings.size(), 1u);
  const std::string& w = t.performance.warnings[0];
  EXPECT_NE(w.find("frames 100, 300-301"), std::string::npos) << w;
  EXPECT_NE(w.find("10 m/s"), std::string::npos) << w;
  EXPECT_NE(w.find("LeftForeArm"), std::string::npos) << w;
  EXPECT_TRUE(clean.performance.warnings.empty());

  // The raw curve keeps the spike.
  EXPECT_GT(std::abs(t.curve.volume_l[100] - clean.curve.volume_l[100]), 20.0);
  EXPECT_EQ(t.curve.volume_l[50], clean.curve.volume_l[50]);

  // Away from the glitches, the same key-frames with the same descriptors:
  // the context frames +-0.7 s of some of them (frames 184, 216) are
  // glitched, and read the arm interpolated over 1 or 2 frames of a slow
  // noisy wave (0.5 deg of noise per frame: within 0.03 of the clean
  // descriptor; a flipped arm would be off by more than 1).
  std::map<int, const KeyframeRecord*> clean_at;
  for (const KeyframeRecord& c : clean.keyframes) clean_at[c.frame] = &c;
  int compared = 0, with_glitched_context = 0;
  for (const KeyframeRecord& k : t.keyframes) {
    EXPECT_TRUE(k.frame != 100 && k.frame != 300 && k.frame != 301);
    if (std::abs(k.frame - 100) <= 12 || std::abs(k.frame - 300) <= 12)
      continue;
    auto it = clean_at.find(k.frame);
    ASSERT_NE(it, clean_at.end()) << k.frame;
    const KeyframeRecord& c = *it->second;
    EXPECT_EQ(k.selected, c.selected) << k.frame;
    ASSERT_EQ(k.descriptor.size(), c.descriptor.size()) << k.frame;
    for (std::size_t j = 0; j < k.descriptor.size(); ++j)
      EXPECT_NEAR(k.descriptor[j], c.descriptor[j], 0.03) << k.frame;
    ++compared;
    for (int g : {100, 300, 301})
      with_glitched_context += std::abs(std::abs(k.frame - g) - 84) <= 1;
  }
  EXPECT_GT(compared, 100);
  EXPECT_GT(with_glitched_context, 0);
  // The analytic maximum at 300 (a glitched frame) still has a selected
  // key-frame next to it.
  bool near_300 = false;
  for (const KeyframeRecord& k : t.keyframes)
    near_300 |= k.selected && k.kind == ExtremumKind::kMax &&
                std::abs(k.frame - 300) <= 12;
  EXPECT_TRUE(near_300);
  // Without the exclusion the flip's spike is a key-frame (what issue 22.3
  // saw): the raw curve's extremum at 100 exists and is prominent.
  bool spike = false;
  for (const Extremum& e : FindExtrema(t.curve.volume_l))
    spike |= e.frame == 100 && e.prominence > 20;
  EXPECT_TRUE(spike);
  // With --raw too, no key-frame at a glitch.
  TakeOptions raw;
  raw.raw = true;
  for (const KeyframeRecord& k : BuildTake(m, raw).keyframes)
    EXPECT_TRUE(k.frame != 100 && k.frame != 300 && k.frame != 301);
}

TEST(Glitches, TheCommittedFlipFixtureIsWarned) {
  Result<Motion> m =
      ReadMotion(testing::FixturePath("generated/arms_wave_flip_120fps.bvh"));
  ASSERT_TRUE(m.ok()) << m.status().message();
  const std::vector<Glitch> g = FindGlitches(*m);
  EXPECT_EQ(FramesOf(GlitchFrames(*m, g)), (std::set<int>{100, 300, 301}));
}

// The real takes of ../shared/mocap get no glitch warnings en masse: the
// limit and the return test leave real movement alone.
TEST(Glitches, RealTakesAreRarelyWarned) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  int takes = 0, warned = 0;
  std::string names;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string path = e.path().string();
    if (!e.is_regular_file() || !IsMotionFile(path)) continue;
    Result<Motion> m = ReadMotion(path);
    if (!m.ok()) continue;
    ++takes;
    const std::vector<Glitch> g = FindGlitches(*m);
    const std::vector<VolumeSpike> s = FindVolumeSpikes(
        ComputeVolumeCurve(*m).volume_l, m->fps, GlitchFrames(*m, g));
    if (g.empty() && s.empty()) continue;
    ++warned;
    names += "\n  " + path + ": " + GlitchWarning(*m, g) + " " +
             VolumeSpikeWarning(s);
  }
  std::printf("[ info ] %d of %d takes have glitches:%s\n", warned, takes,
              names.c_str());
  ASSERT_GT(takes, 100);
  EXPECT_LE(warned, takes / 20) << names;
}

}  // namespace
}  // namespace kinesphere
