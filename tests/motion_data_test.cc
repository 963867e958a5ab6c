// Tests of the motion API's answer (src/serve/motion_data.cc): the layout
// read back as a browser would, against the take's own canonical joints,
// floor hull and height; the rate asked; the size bound; the cache.
#include "serve/motion_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "kinesphere/volume.h"
#include "synth/synth.h"

namespace kinesphere::internal {
namespace {

Motion SynthTake(int frames, double fps) {
  synth::SynthOptions so;
  so.frames = frames;
  so.fps = fps;
  so.period_frames = 30;
  so.dance = true;
  Result<Motion> m =
      ReadMotionFromBuffer("/archive/take.bvh", synth::SynthesizeBvh(so));
  EXPECT_TRUE(m.ok()) << m.status().message();
  return *std::move(m);
}

template <typename T>
T At(const std::string& b, std::size_t off) {
  T v;
  std::memcpy(&v, b.data() + off, sizeof(T));
  return v;
}

// The answer decoded section by section, as player.js reads it.
struct Decoded {
  std::uint32_t n, p, b, v, flags;
  float rate, fps;
  std::vector<float> volume, grid;
  std::vector<std::uint32_t> frame;
  std::vector<std::int16_t> pts, ys, hull;
  std::vector<std::uint8_t> hull_n;
  // Coordinate q on `axis` of sample k.
  double Coord(std::uint32_t k, std::int16_t q, int axis) const {
    return grid[4 * k + axis] + static_cast<double>(Step(k)) * q;
  }
  float Step(std::uint32_t k) const { return grid[4 * k + 3]; }
};
Decoded Decode(const std::string& b) {
  Decoded d;
  EXPECT_EQ(b.substr(0, 4), "KSMO");
  EXPECT_EQ(At<std::uint32_t>(b, 4), 2u);
  d.n = At<std::uint32_t>(b, 8);
  d.p = At<std::uint32_t>(b, 12);
  d.b = At<std::uint32_t>(b, 16);
  d.v = At<std::uint32_t>(b, 20);
  d.rate = At<float>(b, 24);
  d.fps = At<float>(b, 28);
  d.flags = At<std::uint32_t>(b, 48);
  std::size_t at = kMotionHeaderBytes + 4 * d.b;
  for (std::uint32_t k = 0; k < d.n; ++k, at += 4)
    d.volume.push_back(At<float>(b, at));
  for (std::uint32_t k = 0; k < d.n; ++k, at += 4)
    d.frame.push_back(At<std::uint32_t>(b, at));
  for (std::uint32_t k = 0; k < 4 * d.n; ++k, at += 4)
    d.grid.push_back(At<float>(b, at));
  for (std::size_t k = 0; k < 3ull * d.n * d.p; ++k, at += 2)
    d.pts.push_back(At<std::int16_t>(b, at));
  for (std::uint32_t k = 0; k < 2 * d.n; ++k, at += 2)
    d.ys.push_back(At<std::int16_t>(b, at));
  for (std::uint32_t k = 0; k < 2 * d.v; ++k, at += 2)
    d.hull.push_back(At<std::int16_t>(b, at));
  for (std::uint32_t k = 0; k < d.n; ++k, ++at)
    d.hull_n.push_back(static_cast<std::uint8_t>(b[at]));
  EXPECT_EQ(at, b.size()) << "the sections fill the answer exactly";
  return d;
}

TEST(MotionData, TheCanonicalBodyTheHullAndTheHeightOfEveryFrame) {
  const Motion m = SynthTake(200, 60);
  const VolumeCurve curve = ComputeVolumeCurve(m);
  Result<std::string> enc = EncodeMotion(m, curve.volume_l, {}, 1u << 24);
  ASSERT_TRUE(enc.ok()) << enc.status().message();
  const Decoded d = Decode(*enc);
  ASSERT_EQ(d.n, 200u);
  EXPECT_EQ(d.p, static_cast<std::uint32_t>(kCanonicalJointCount));
  EXPECT_EQ(d.b, CanonicalBones().size());
  EXPECT_EQ(d.flags & 1u, 1u);
  EXPECT_EQ(d.rate, 60);
  Result<SkeletonMap> map = MapSkeleton(m.point_names);
  ASSERT_TRUE(map.ok());
  std::uint32_t hull_at = 0;
  for (std::uint32_t k = 0; k < d.n; ++k) {
    ASSERT_EQ(d.frame[k], k);
    EXPECT_NEAR(d.volume[k], curve.volume_l[k], 1e-3 * curve.volume_l[k]);
    auto joints = CanonicalJointPositions(m.frame(k), m.point_count(),
                                          m.present_row(k), *map, m.unit);
    ASSERT_TRUE(joints.ok());
    for (int j = 0; j < kCanonicalJointCount; ++j) {
      const auto want = ToYUp((*joints)[j], m.up);
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(d.Coord(k, d.pts[3 * (k * d.p + j) + a], a), want[a],
                    d.Step(k))
            << "frame " << k << " joint " << j << " axis " << a;
    }
    // H_b and S_c as the volume curve has them.
    EXPECT_NEAR(d.Coord(k, d.ys[2 * k + 1], 1) - d.Coord(k, d.ys[2 * k], 1),
                curve.height_m[k], 2 * d.Step(k));
    EXPECT_LT(d.Step(k), 1e-4) << "a body's own grid: under 0.1 mm a step";
    double area = 0;
    const std::uint32_t n = d.hull_n[k];
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t a = hull_at + i, b = hull_at + (i + 1) % n;
      area += d.Coord(k, d.hull[2 * a], 0) * d.Coord(k, d.hull[2 * b + 1], 2) -
              d.Coord(k, d.hull[2 * b], 0) * d.Coord(k, d.hull[2 * a + 1], 2);
    }
    hull_at += n;
    EXPECT_NEAR(std::abs(area) / 2, curve.area_m2[k],
                1e-3 + 1e-3 * curve.area_m2[k])
        << "frame " << k;
  }
  EXPECT_EQ(hull_at, d.v);
}

TEST(MotionData, ALowerRateSamplesTheTakesFrames) {
  const Motion m = SynthTake(241, 120);  // 2 s
  MotionRequest r;
  r.fps = 30;
  const MotionSampling at = SamplingOf(m.frame_count, m.fps, r);
  EXPECT_EQ(at.rate, 30);
  EXPECT_EQ(at.samples, 61);
  Result<std::string> enc = EncodeMotion(m, {}, r, 1u << 24);
  ASSERT_TRUE(enc.ok());
  const Decoded d = Decode(*enc);
  ASSERT_EQ(d.n, 61u);
  for (std::uint32_t k = 0; k < d.n; ++k) EXPECT_EQ(d.frame[k], 4 * k);
  EXPECT_TRUE(std::isnan(d.volume[0]));  // no curve given
  // A rate above the take's is the take's own.
  r.fps = 500;
  EXPECT_EQ(SamplingOf(m.frame_count, m.fps, r).rate, 120);
  EXPECT_EQ(SamplingOf(m.frame_count, m.fps, r).samples, 241);
}

// A window (the pose results' 0.7 s either side): the frames within it.
TEST(MotionData, AWindowSamplesItsFramesOnly) {
  const Motion m = SynthTake(241, 120);
  MotionRequest r;
  r.fps = 30;
  r.from_s = 0.5;
  r.to_s = 1.2;
  const MotionSampling at = SamplingOf(m.frame_count, m.fps, r);
  EXPECT_EQ(at.first, 60);
  EXPECT_EQ(at.samples, 22);  // frames 60, 64, ..., 144
  Result<std::string> enc = EncodeMotion(m, {}, r, 1u << 24);
  ASSERT_TRUE(enc.ok());
  const Decoded d = Decode(*enc);
  ASSERT_EQ(d.n, 22u);
  for (std::uint32_t k = 0; k < d.n; ++k) EXPECT_EQ(d.frame[k], 60 + 4 * k);
  r.from_s = 5;  // past the take's end: nothing
  EXPECT_EQ(SamplingOf(m.frame_count, m.fps, r).samples, 0);
  r.from_s = 1.9;  // clipped at its last frame
  r.to_s = 9;
  EXPECT_EQ(SamplingOf(m.frame_count, m.fps, r).samples, 4);  // 228 ... 240
}

TEST(MotionData, TheFilesOwnPointsOnRequestAndAMissingPointIsMarked) {
  Motion m = SynthTake(20, 30);
  m.present.assign(m.frame_count * m.point_count(), 1);
  m.present[5 * m.point_count() + 2] = 0;  // point 2 missing at frame 5
  MotionRequest r;
  r.file_points = true;
  Result<std::string> enc = EncodeMotion(m, {}, r, 1u << 24);
  ASSERT_TRUE(enc.ok());
  const Decoded d = Decode(*enc);
  EXPECT_EQ(d.p, m.point_count());
  EXPECT_EQ(d.flags & 1u, 0u);
  EXPECT_EQ(d.b, m.edges.size());
  EXPECT_EQ(d.pts[3 * (5 * d.p + 2)], -32768);
  EXPECT_NE(d.pts[3 * (4 * d.p + 2)], -32768);
}

// A BVH take encoded as it is parsed (no Motion held) gives the answer of
// the take read whole, byte for byte: at its rate and a lower one, the
// body and the file's points, y-up and z-up under a reference root.
TEST(MotionData, ABvhTakeEncodedAsItIsReadIsTheWholeTakesAnswer) {
  for (const bool z_up : {false, true}) {
    synth::SynthOptions so;
    so.frames = 241;
    so.fps = 120;
    so.dance = true;
    so.z_up = z_up;
    const std::string text = synth::SynthesizeBvh(so);
    Result<Motion> m = ReadMotionFromBuffer("/archive/take.bvh", text);
    ASSERT_TRUE(m.ok()) << m.status().message();
    ASSERT_EQ(m->up, z_up ? UpAxis::kZ : UpAxis::kY);
    const VolumeCurve curve = ComputeVolumeCurve(*m);
    for (const int fps : {0, 30})
      for (const bool file : {false, true}) {
        MotionRequest r;
        r.fps = fps;
        r.file_points = file;
        Result<std::string> whole =
            EncodeMotion(*m, curve.volume_l, r, 1u << 24);
        Result<std::string> streamed =
            EncodeBvhMotion("/archive/take.bvh", text, m->frame_count, m->unit,
                            m->up, curve.volume_l, r, 1u << 24);
        ASSERT_TRUE(whole.ok() && streamed.ok()) << streamed.status().message();
        EXPECT_TRUE(*whole == *streamed)
            << "z-up " << z_up << ", fps " << fps << ", file points " << file;
      }
  }
}

// Which roots are reference roots is decided from the first frame: one
// that moves later is refused (kUnsupported), and EncodeTakeMotion then
// reads the take whole, where it is a body point.
TEST(MotionData, AReferenceRootThatMovesLaterIsReadWhole) {
  synth::SynthOptions so;
  so.frames = 60;
  so.fps = 30;
  so.dance = true;
  so.reference_root = true;
  std::string text = synth::SynthesizeBvh(so);
  const std::size_t last = text.rfind('\n', text.size() - 2) + 1;
  text.replace(last, text.find(' ', last) - last, "12.5");  // Zrotation
  Result<Motion> m = ReadMotionFromBuffer("/archive/take.bvh", text);
  ASSERT_TRUE(m.ok());
  ASSERT_EQ(m->point_names.front(), "Reference") << "a body point now";
  Result<std::string> streamed =
      EncodeBvhMotion("/archive/take.bvh", text, m->frame_count, m->unit, m->up,
                      {}, {}, 1u << 24);
  ASSERT_FALSE(streamed.ok());
  EXPECT_EQ(streamed.status().code(), Status::Code::kUnsupported);
  PerformanceRecord p;
  p.path = "/archive/take.bvh";
  p.format = "bvh";
  p.frames = m->frame_count;
  p.unit = std::string(UnitName(m->unit));
  p.up = std::string(UpAxisName(m->up));
  TakeFiles files;
  files.bytes = text;
  Result<std::string> enc = EncodeTakeMotion(p, files, {}, {}, 1u << 24);
  ASSERT_TRUE(enc.ok()) << enc.status().message();
  EXPECT_TRUE(*enc == *EncodeMotion(*m, {}, {}, 1u << 24));
}

// A file that reads as another number of frames than indexed is said,
// whichever way it is read.
TEST(MotionData, AFileOfOtherFramesThanIndexedIsRefused) {
  synth::SynthOptions so;
  so.frames = 50;
  so.dance = true;
  const std::string text = synth::SynthesizeBvh(so);
  Result<std::string> enc =
      EncodeBvhMotion("/archive/take.bvh", text, 60, Unit::kCentimetre,
                      UpAxis::kY, {}, {}, 1u << 24);
  ASSERT_FALSE(enc.ok());
  EXPECT_EQ(enc.status().code(), Status::Code::kCorrupt);
  EXPECT_NE(enc.status().message().find("reads as 50 frames but was indexed "
                                        "with 60"),
            std::string::npos)
      << enc.status().message();
}

TEST(MotionData, AnAnswerPastTheBoundIsRefusedSayingItsSize) {
  const Motion m = SynthTake(100, 30);
  const std::size_t least = MotionBytesAtLeast(100, kCanonicalJointCount, 0);
  Result<std::string> enc = EncodeMotion(m, {}, {}, least);
  ASSERT_FALSE(enc.ok());
  EXPECT_NE(enc.status().message().find("at most " + std::to_string(least)),
            std::string::npos)
      << enc.status().message();
  EXPECT_TRUE(EncodeMotion(m, {}, {}, 4 * least).ok());
}

TEST(MotionCache, KeepsTheMostRecentlyUsedWithinItsBudget) {
  MotionCache cache(100);
  const auto bytes = [](int n) {
    return std::make_shared<const std::string>(std::string(n, 'x'));
  };
  cache.Put("a", bytes(40));
  cache.Put("b", bytes(40));
  ASSERT_NE(cache.Get("a"), nullptr);  // a is now the most recent
  cache.Put("c", bytes(40));           // b goes
  EXPECT_EQ(cache.Get("b"), nullptr);
  EXPECT_NE(cache.Get("a"), nullptr);
  EXPECT_NE(cache.Get("c"), nullptr);
  EXPECT_EQ(cache.bytes(), 80u);
  cache.Put("huge", bytes(101));  // larger than the whole budget: not kept
  EXPECT_EQ(cache.Get("huge"), nullptr);
  EXPECT_EQ(cache.bytes(), 80u);
}

}  // namespace
}  // namespace kinesphere::internal
