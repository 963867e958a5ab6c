// Tests of SelectKeyframes (src/keyframes/selection.cc), with FindExtrema's
// prominences checked against a direct implementation of the scipy
// definition, and the selection targets checked on the real takes.
#include "kinesphere/selection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "kinesphere/keyframes.h"
#include "kinesphere/movement.h"
#include "kinesphere/read.h"
#include "kinesphere/volume.h"
#include "test_support.h"

namespace kinesphere {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Slow sinusoids (periods 2 s and 4.3 s) around 500 L, plus Gaussian noise.
std::vector<double> SlowCurve(double fps, double seconds, double noise_l,
                              unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_l);
  std::vector<double> v;
  const int n = static_cast<int>(seconds * fps);
  for (int i = 0; i < n; ++i) {
    const double t = i / fps;
    v.push_back(500 + 100 * std::sin(2 * M_PI * 0.5 * t) +
                40 * std::sin(2 * M_PI * 0.23 * t + 1) +
                (noise_l > 0 ? noise(rng) : 0.0));
  }
  return v;
}

// Direct O(n^2) scipy.signal.find_peaks + peak_prominences on one signal:
// a peak is a frame or plateau with strictly lower neighbours (its middle
// frame, rounded down; never the first or last frame); its prominence is its
// height above the higher of the lowest points between it and the nearest
// strictly higher frame (or the end, or a NaN) on each side.
struct BrutePeak {
  int frame;
  double prominence;
};
std::vector<BrutePeak> BrutePeaks(const std::vector<double>& x) {
  std::vector<BrutePeak> out;
  const int n = static_cast<int>(x.size());
  for (int a = 1; a < n - 1; ++a) {
    if (!(x[a - 1] < x[a])) continue;
    int b = a;
    while (b + 1 < n && x[b + 1] == x[a]) ++b;
    if (b >= n - 1 || !(x[b + 1] < x[a])) continue;
    const int peak = (a + b) / 2;
    double left = x[peak], right = x[peak];
    for (int j = peak; j >= 0; --j) {
      bool blocked = std::isnan(x[j]) || x[j] > x[peak];
      if (blocked) break;
      left = std::min(left, x[j]);
    }
    for (int j = peak; j < n; ++j) {
      bool blocked = std::isnan(x[j]) || x[j] > x[peak];
      if (blocked) break;
      right = std::min(right, x[j]);
    }
    out.push_back({peak, x[peak] - std::max(left, right)});
  }
  return out;
}

TEST(Selection, FindExtremaMatchesBruteForceScipyDefinition) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + static_cast<int>(rng() % 80);
    std::vector<double> v(n);
    // Coarse values make plateaus; some NaNs split the curve.
    for (double& x : v) x = static_cast<double>(rng() % 7);
    if (trial % 3 == 0) v[rng() % n] = kNaN;
    std::vector<BrutePeak> maxima = BrutePeaks(v);
    std::vector<double> neg(v.size());
    for (int i = 0; i < n; ++i) neg[i] = -v[i];
    std::vector<BrutePeak> minima = BrutePeaks(neg);

    const std::vector<Extremum> got = FindExtrema(v);
    std::vector<BrutePeak> got_max, got_min;
    for (const Extremum& e : got) {
      (e.kind == ExtremumKind::kMax ? got_max : got_min)
          .push_back({e.frame, e.prominence});
      EXPECT_EQ(e.value, v[e.frame]);
    }
    ASSERT_EQ(got_max.size(), maxima.size()) << "trial " << trial;
    ASSERT_EQ(got_min.size(), minima.size()) << "trial " << trial;
    for (size_t i = 0; i < maxima.size(); ++i) {
      EXPECT_EQ(got_max[i].frame, maxima[i].frame);
      EXPECT_DOUBLE_EQ(got_max[i].prominence, maxima[i].prominence);
    }
    for (size_t i = 0; i < minima.size(); ++i) {
      EXPECT_EQ(got_min[i].frame, minima[i].frame);
      EXPECT_DOUBLE_EQ(got_min[i].prominence, minima[i].prominence);
    }
    for (size_t i = 1; i < got.size(); ++i) {
      EXPECT_LE(got[i - 1].frame, got[i].frame);
    }
  }
}

// The analytic extrema of the noiseless curve survive the selection on the
// noisy one (same kind, within max(2 frames, 0.05 s)); nothing else does.
void CheckSlowCurve(double fps, double noise_l) {
  SCOPED_TRACE("fps " + std::to_string(fps));
  const std::vector<double> clean = SlowCurve(fps, 20, 0, 0);
  const std::vector<double> noisy = SlowCurve(fps, 20, noise_l, 7);
  const std::vector<Extremum> truth = FindExtrema(clean);
  ASSERT_GE(truth.size(), 15u);
  std::vector<Extremum> ex = FindExtrema(noisy);
  ASSERT_GT(ex.size(), 2 * truth.size());  // noise makes many raw extrema
  SelectKeyframes(noisy, fps, SelectionOptions(), &ex);
  const double tolerance = std::max(2.0, 0.05 * fps);
  std::vector<bool> matched(ex.size(), false);
  for (const Extremum& t : truth) {
    bool found = false;
    for (size_t i = 0; i < ex.size(); ++i) {
      if (ex[i].selected && ex[i].kind == t.kind &&
          std::abs(ex[i].frame - t.frame) <= tolerance) {
        found = matched[i] = true;
      }
    }
    EXPECT_TRUE(found) << ExtremumKindName(t.kind) << " at frame " << t.frame;
  }
  for (size_t i = 0; i < ex.size(); ++i) {
    if (ex[i].selected) {
      EXPECT_TRUE(matched[i]) << "noise extremum selected at " << ex[i].frame;
    }
  }
}

TEST(Selection, AnalyticExtremaSurviveNoiseDoesNot30Fps) {
  CheckSlowCurve(30, 1.5);
}
TEST(Selection, AnalyticExtremaSurviveNoiseDoesNot120Fps) {
  CheckSlowCurve(120, 0.3);
}
TEST(Selection, AnalyticExtremaSurviveNoiseDoesNot240Fps) {
  CheckSlowCurve(240, 0.2);
}

TEST(Selection, KeepsRawFramesValuesAndProminences) {
  const std::vector<double> v = SlowCurve(60, 10, 1.0, 3);
  const std::vector<Extremum> before = FindExtrema(v);
  std::vector<Extremum> after = before;
  SelectKeyframes(v, 60, SelectionOptions(), &after);
  ASSERT_EQ(after.size(), before.size());
  int selected = 0;
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(after[i].frame, before[i].frame);
    EXPECT_EQ(after[i].kind, before[i].kind);
    EXPECT_EQ(after[i].value, before[i].value);
    EXPECT_EQ(after[i].prominence, before[i].prominence);
    selected += after[i].selected;
  }
  EXPECT_GT(selected, 0);
  EXPECT_LT(selected, static_cast<int>(before.size()) / 3);
}

TEST(Selection, RawOptionSelectsAll) {
  const std::vector<double> v = SlowCurve(60, 10, 1.0, 3);
  std::vector<Extremum> ex = FindExtrema(v);
  for (Extremum& e : ex) e.selected = false;
  SelectionOptions opt;
  opt.raw = true;
  ASSERT_FALSE(ex.empty());
  SelectKeyframes(v, 60, opt, &ex);
  for (const Extremum& e : ex) EXPECT_TRUE(e.selected);
}

TEST(Selection, SameMotionAtDifferentFrameRatesGivesSameKeyframes) {
  std::vector<int> counts;
  for (double fps : {30.0, 60.0, 120.0, 240.0}) {
    const std::vector<double> v = SlowCurve(fps, 20, 0.5, 11);
    std::vector<Extremum> ex = FindExtrema(v);
    SelectKeyframes(v, fps, SelectionOptions(), &ex);
    counts.push_back(static_cast<int>(std::count_if(
        ex.begin(), ex.end(), [](const Extremum& e) { return e.selected; })));
  }
  EXPECT_GT(counts[0], 0);
  for (int c : counts) EXPECT_EQ(c, counts[0]);
}

// Regression: a take whose unit could not be inferred (SIMI basketball.c3d,
// metres read as mm) has volumes 10^9 too small; the absolute litre floor of
// the fill-up then selected nothing at all.
TEST(Selection, TakeInAWrongUnitStillGetsItsFillUp) {
  std::vector<double> v;
  for (int i = 0; i < 400; ++i)
    v.push_back(1e-7 * (200 + 60 * std::sin(i * 0.05)));
  std::vector<Extremum> ex = FindExtrema(v);
  ASSERT_FALSE(ex.empty());
  SelectKeyframes(v, 100, SelectionOptions(), &ex);
  const int selected = static_cast<int>(std::count_if(
      ex.begin(), ex.end(), [](const Extremum& e) { return e.selected; }));
  EXPECT_GE(selected,
            static_cast<int>(std::ceil(SelectionOptions().min_keyframes_per_s *
                                       400 / 100.0)));
}

TEST(Selection, RateIsCappedOnFastMotion) {
  // 6 Hz oscillation: 12 extrema per second, all equally prominent.
  std::vector<double> v;
  for (int i = 0; i < 600; ++i) v.push_back(300 + 50 * std::sin(i * 0.3));
  std::vector<Extremum> ex = FindExtrema(v);
  SelectKeyframes(v, 120, SelectionOptions(), &ex);
  const int selected = static_cast<int>(std::count_if(
      ex.begin(), ex.end(), [](const Extremum& e) { return e.selected; }));
  EXPECT_LE(selected, static_cast<int>(SelectionOptions().max_keyframes_per_s *
                                       600 / 120.0));
  EXPECT_GT(selected, 0);
}

TEST(Selection, FlatOrEmptyOrNaNCurvesAreSafe) {
  std::vector<Extremum> none;
  SelectKeyframes({}, 30, SelectionOptions(), &none);
  EXPECT_TRUE(none.empty());

  std::vector<double> flat(100, 250.0);
  std::vector<Extremum> ex = FindExtrema(flat);
  SelectKeyframes(flat, 30, SelectionOptions(), &ex);
  for (const Extremum& e : ex) EXPECT_FALSE(e.selected);

  // Noise of +-0.05 L only: below every prominence floor.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<double> quiet(300);
  for (double& x : quiet) x = 250 + u(rng);
  ex = FindExtrema(quiet);
  ASSERT_FALSE(ex.empty());
  SelectKeyframes(quiet, 30, SelectionOptions(), &ex);
  for (const Extremum& e : ex) EXPECT_FALSE(e.selected);

  std::vector<double> gappy = SlowCurve(30, 10, 0.2, 1);
  for (int i = 100; i < 130; ++i) gappy[i] = kNaN;
  ex = FindExtrema(gappy);
  SelectKeyframes(gappy, 30, SelectionOptions(), &ex);
  EXPECT_TRUE(std::any_of(ex.begin(), ex.end(),
                          [](const Extremum& e) { return e.selected; }));
  for (const Extremum& e : ex) {
    if (e.selected) EXPECT_TRUE(std::isfinite(gappy[e.frame]));
  }
  EXPECT_EQ(SmoothCurve(gappy, 3).size(), gappy.size());
  EXPECT_TRUE(std::isnan(SmoothCurve(gappy, 3)[110]));
}

TEST(Selection, SmoothCurveKeepsConstantsAndMeans) {
  std::vector<double> c(50, 7.0);
  for (double x : SmoothCurve(c, 4)) EXPECT_NEAR(x, 7.0, 1e-12);
  std::vector<double> ramp;
  for (int i = 0; i < 50; ++i) ramp.push_back(i);
  const std::vector<double> s = SmoothCurve(ramp, 2);
  for (int i = 10; i < 40; ++i) EXPECT_NEAR(s[i], i, 1e-9);  // symmetric kernel
}

// Issue 22.4, bandai2/dataset-2_wave-both-hands_normal_001.bvh in small: a
// 240 L peak early, then waves of 10 L for 6 s. Against the take's range
// the waves are noise; with the take's moving frames given, every wave
// stretch gets key-frames (coverage 1), and the big peak stays selected.
std::vector<double> PeakThenWaves(double fps) {
  std::vector<double> v;
  for (int i = 0; i < static_cast<int>(7 * fps); ++i) {
    const double t = i / fps;
    v.push_back(150 + 90 * std::exp(-0.5 * std::pow((t - 0.3) / 0.12, 2)) +
                (t > 1 ? 5 * std::sin(2 * M_PI * 1.5 * t) : 0.0));
  }
  return v;
}

TEST(Selection, EveryMovingStretchGetsAKeyframe) {
  for (double fps : {30.0, 120.0}) {
    SCOPED_TRACE(fps);
    const std::vector<double> v = PeakThenWaves(fps);
    const FrameFlags moving(v.size(), 1);
    std::vector<Extremum> legacy = FindExtrema(v);
    SelectKeyframes(v, fps, SelectionOptions::Legacy(), &legacy, moving);
    std::vector<Extremum> ex = FindExtrema(v);
    SelectKeyframes(v, fps, SelectionOptions(), &ex, moving);
    auto frames = [](const std::vector<Extremum>& e) {
      std::vector<int> f;
      for (const Extremum& x : e)
        if (x.selected) f.push_back(x.frame);
      return f;
    };
    const Coverage before = KeyframeCoverage(moving, fps, frames(legacy));
    const Coverage after = KeyframeCoverage(moving, fps, frames(ex));
    EXPECT_LT(*before.share, 0.5);  // the waves were hidden by the peak
    EXPECT_DOUBLE_EQ(*after.share, 1.0);
    // The big peak is still there, and every key-frame is a raw extremum.
    EXPECT_TRUE(std::any_of(ex.begin(), ex.end(), [&](const Extremum& e) {
      return e.selected && std::abs(e.frame / fps - 0.3) < 0.02;
    }));
    for (const Extremum& e : ex) EXPECT_NE(e.kind, ExtremumKind::kSlope);
    EXPECT_LE(frames(ex).size(), 3.8 * 7);
    // Without moving frames (or with none moving), nothing is added.
    std::vector<Extremum> still = FindExtrema(v);
    SelectKeyframes(v, fps, SelectionOptions(), &still,
                    FrameFlags(v.size(), 0));
    EXPECT_EQ(frames(still), frames(legacy));
  }
}

// A movement during which the volume only rises (an arm raised for 2 s)
// has no extremum: its key-frame is a slope, at the steepest rise.
TEST(Selection, AMovementWithoutAnExtremumGetsASlopeKeyframe) {
  const double fps = 60;
  std::vector<double> v;
  FrameFlags moving;
  for (int i = 0; i < 6 * 60; ++i) {
    const double t = i / fps;
    // Still, then a smooth rise from 1 s to 3 s (steepest at 2 s), a peak
    // at 4 s, and down.
    double x = 150 + 40 / (1 + std::exp(-(t - 2) * 4));
    x += 30 * std::exp(-0.5 * std::pow((t - 4.5) / 0.3, 2));
    v.push_back(x);
    moving.push_back(t >= 1 && t < 3);
  }
  std::vector<Extremum> ex = FindExtrema(v);
  SelectKeyframes(v, fps, SelectionOptions(), &ex, moving);
  int slopes = 0;
  for (std::size_t i = 0; i < ex.size(); ++i) {
    if (i > 0) EXPECT_LE(ex[i - 1].frame, ex[i].frame);
    if (ex[i].kind != ExtremumKind::kSlope) continue;
    ++slopes;
    EXPECT_TRUE(ex[i].selected);
    EXPECT_EQ(ex[i].prominence, 0);
    EXPECT_EQ(ex[i].value, v[ex[i].frame]);
    EXPECT_TRUE(moving[ex[i].frame]);
  }
  EXPECT_GE(slopes, 1);
  std::vector<int> frames;
  for (const Extremum& e : ex)
    if (e.selected) frames.push_back(e.frame);
  EXPECT_DOUBLE_EQ(*KeyframeCoverage(moving, fps, frames).share, 1.0);
  // The raw option adds none.
  std::vector<Extremum> raw = FindExtrema(v);
  SelectionOptions opt;
  opt.raw = true;
  SelectKeyframes(v, fps, opt, &raw, moving);
  EXPECT_EQ(raw.size(), FindExtrema(v).size());
}

// The targets on the real takes (BVH, C3D, TRC), with the default options
// and the takes' moving frames (movement.h):
// every take with a volume curve gets 0.2-4 key-frames per second of motion,
// the median is <= 2, and >= 95% of the raw extrema with a prominence of at
// least 1/4 of their take's range are selected or have a selected key-frame
// within 0.15 s.
TEST(Selection, RealTakesMeetTheTargets) {
  KINESPHERE_REQUIRE_SHARED_MOCAP(dir);
  std::vector<double> rates;
  long big = 0, covered = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string path = entry.path().string();
    if (!entry.is_regular_file() || !IsMotionFile(path)) continue;
    Result<Motion> motion = ReadMotion(path);
    ASSERT_TRUE(motion.ok()) << motion.status().message();
    const VolumeCurve curve = ComputeVolumeCurve(*motion);
    const std::vector<double>& v = curve.volume_l;
    std::vector<Extremum> ex = FindExtrema(v);
    // As kinesphere-index selects them (BuildTake), with the coverage step.
    SelectKeyframes(v, motion->fps, SelectionOptions(), &ex,
                    MovingFrames(*motion));

    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    int finite = 0;
    for (double x : v) {
      if (!std::isfinite(x)) continue;
      lo = std::min(lo, x), hi = std::max(hi, x);
      ++finite;
    }
    if (finite < 2) continue;
    int selected = 0;
    for (const Extremum& e : ex) selected += e.selected;
    const double rate = selected / (finite / motion->fps);
    rates.push_back(rate);
    EXPECT_GE(rate, 0.2) << path;
    EXPECT_LE(rate, 4.0) << path;
    for (const Extremum& e : ex) {
      if (e.prominence < (hi - lo) / 4) continue;
      ++big;
      for (const Extremum& s : ex) {
        if (s.selected &&
            std::abs(s.frame - e.frame) <= 0.15 * motion->fps + 1e-9) {
          ++covered;
          break;
        }
      }
    }
  }
  ASSERT_FALSE(rates.empty()) << "no motion files under " << dir;
  std::sort(rates.begin(), rates.end());
  const double median = rates[rates.size() / 2];
  const double coverage = 100.0 * covered / std::max(1L, big);
  std::printf(
      "[ info ] %zu takes: key-frames/s min %.2f median %.2f max %.2f; "
      "coverage of prominent extrema %.2f%% (%ld)\n",
      rates.size(), rates.front(), median, rates.back(), coverage, big);
  EXPECT_LE(median, 2.0);
  EXPECT_GE(coverage, 95.0);
}

}  // namespace
}  // namespace kinesphere
