// The generated fixtures (fixtures/generated) are what the generator writes,
// and the pipeline finds their analytic volume extrema.
#include "synth/synth.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "kinesphere/ingest.h"
#include "kinesphere/read.h"
#include "test_support.h"

namespace kinesphere {
namespace {

struct Generated {
  const char* file;
  synth::SynthOptions options;
};

std::vector<Generated> GeneratedFixtures() {
  std::vector<Generated> g;
  synth::SynthOptions a;
  a.frames = 240;
  a.fps = 60;
  a.period_frames = 60;
  g.push_back({"arms_wave_60fps.bvh", a});
  synth::SynthOptions b = a;
  b.z_up = true;
  b.scale = 10;
  g.push_back({"arms_wave_zup_mm.bvh", b});
  synth::SynthOptions c;
  c.frames = 180;
  c.fps = 30;
  c.period_frames = 40;
  c.reference_root = true;
  c.scale = 0.01;
  g.push_back({"arms_wave_reference_root_m.bvh", c});
  synth::SynthOptions d;
  d.frames = 960;
  d.fps = 120;
  d.period_frames = 240;
  d.noise_deg = 0.5;
  d.seed = 7;
  g.push_back({"arms_wave_noisy_120fps.bvh", d});
  synth::SynthOptions e;
  e.frames = 600;
  e.fps = 120;
  e.period_frames = 240;
  e.noise_deg = 0.5;
  e.seed = 3;
  e.flip_frames = {100, 300, 301};
  g.push_back({"arms_wave_flip_120fps.bvh", e});
  return g;
}

TEST(Synth, CommittedFixturesMatchTheGenerator) {
  for (const Generated& g : GeneratedFixtures())
    testing::MatchesFixture(std::string("generated/") + g.file,
                            synth::SynthesizeBvh(g.options));
}

TEST(Synth, PipelineFindsTheAnalyticExtrema) {
  for (const Generated& g : GeneratedFixtures()) {
    Result<Motion> m =
        ReadMotion(testing::FixturePath(std::string("generated/") + g.file));
    ASSERT_TRUE(m.ok()) << m.status().message();
    IndexedTake raw = BuildTake(*m, TakeOptions{HullKind::kPrism, true, {}});
    IndexedTake sel = BuildTake(*m, TakeOptions{});
    std::vector<int> want_max = synth::SynthMaxima(g.options);
    std::vector<int> want_min = synth::SynthMinima(g.options);
    if (g.options.noise_deg == 0) {
      // Noise-free: the raw extrema are exactly the analytic ones.
      std::vector<int> got_max, got_min;
      for (const auto& k : raw.keyframes)
        (k.kind == ExtremumKind::kMax ? got_max : got_min).push_back(k.frame);
      EXPECT_EQ(got_max, want_max) << g.file;
      EXPECT_EQ(got_min, want_min) << g.file;
    }
    // The selection keeps one key-frame near each analytic extremum, and
    // nothing else.
    std::vector<int> sel_max, sel_min;
    for (const auto& k : sel.keyframes)
      if (k.selected)
        (k.kind == ExtremumKind::kMax ? sel_max : sel_min).push_back(k.frame);
    const int tol =
        g.options.noise_deg > 0 ? static_cast<int>(0.1 * g.options.fps) : 0;
    ASSERT_EQ(sel_max.size(), want_max.size()) << g.file;
    ASSERT_EQ(sel_min.size(), want_min.size()) << g.file;
    for (std::size_t i = 0; i < want_max.size(); ++i)
      EXPECT_NEAR(sel_max[i], want_max[i], tol) << g.file;
    for (std::size_t i = 0; i < want_min.size(); ++i)
      EXPECT_NEAR(sel_min[i], want_min[i], tol) << g.file;
  }
}

TEST(Synth, UnitsAndUpAxisDoNotChangeTheLitres) {
  synth::SynthOptions base;
  base.frames = 120;
  Result<Motion> ref =
      ReadMotionFromBuffer("a.bvh", synth::SynthesizeBvh(base));
  ASSERT_TRUE(ref.ok());
  VolumeCurve want = ComputeVolumeCurve(*ref);
  for (double scale : {10.0, 0.01, 1 / 2.54}) {
    for (bool z_up : {false, true}) {
      synth::SynthOptions o = base;
      o.scale = scale;
      o.z_up = z_up;
      Result<Motion> m = ReadMotionFromBuffer("b.bvh", synth::SynthesizeBvh(o));
      ASSERT_TRUE(m.ok());
      EXPECT_EQ(m->up, z_up ? UpAxis::kZ : UpAxis::kY);
      VolumeCurve got = ComputeVolumeCurve(*m);
      for (int f = 0; f < base.frames; ++f)
        EXPECT_NEAR(got.volume_l[f], want.volume_l[f], 1e-3 * want.volume_l[f])
            << "scale " << scale << " z_up " << z_up << " frame " << f;
    }
  }
}

}  // namespace
}  // namespace kinesphere
