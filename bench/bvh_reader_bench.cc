// Per-stage benchmark of indexing one BVH take (see bench/README.md).
//
// The take is synthesized once (src/synth): 31 joints (the 16-joint body and
// 15 still torso joints, 96 channels), 120 fps, 7,300 frames, about 5 MB of
// text, the same takes as bench/index_bench.sh's archive only longer.
//
//   BM_ReadBvh             internal::ReadBvh: text -> Motion (parse + FK);
//                          reports MB/s of BVH text and frames/s
//   BM_ReadMotionFromBuffer ReadBvh plus the unit / up-axis inference
//   BM_ComputeVolumeCurve  the per-frame floor hull and height (prism)
//   BM_FindExtrema         local maxima / minima and their prominences
//   BM_BuildTake           all of a take's catalog rows (volume curve,
//                          extrema, selection, key-frame points)
//
// Every benchmark reports frames/s (items) and ns_per_frame; the ones that
// read text also report MB/s (bytes). One thread.
//
//   build/bin/bvh_reader_bench [--benchmark_filter=ReadBvh]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "formats/readers.h"
#include "kinesphere/ingest.h"
#include "kinesphere/keyframes.h"
#include "kinesphere/read.h"
#include "kinesphere/volume.h"
#include "synth/synth.h"

namespace {

using namespace kinesphere;

constexpr int kFrames = 7300;  // ~5 MB of text at 96 channels

const std::string& TakeText() {
  static const std::string text = [] {
    synth::SynthOptions o;
    o.frames = kFrames;
    o.fps = 120;
    o.extra_joints = 15;
    o.period_frames = 60;
    return synth::SynthesizeBvh(o);
  }();
  return text;
}

const Motion& TakeMotion() {
  static const Motion motion = [] {
    Result<Motion> m =
        ReadMotionFromBuffer("bench.bvh", TakeText(), ReadOptions());
    if (!m.ok()) {
      std::fprintf(stderr, "bvh_reader_bench: %s\n",
                   m.status().message().c_str());
      std::exit(1);
    }
    return std::move(*m);
  }();
  return motion;
}

void SetFrameCounters(benchmark::State& state, int frames) {
  state.SetItemsProcessed(state.iterations() * frames);
  state.counters["ns_per_frame"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * frames * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["frames"] = frames;
}

// Times read(path, text) on the take, counting its bytes and frames.
template <typename Read>
void RunRead(benchmark::State& state, Read read) {
  const std::string& text = TakeText();
  const std::string path = "bench.bvh";
  int frames = 0;
  for (auto _ : state) {
    Result<Motion> m = read(path, text);
    if (!m.ok()) {
      state.SkipWithError(m.status().message().c_str());
      return;
    }
    frames = m->frame_count;
    benchmark::DoNotOptimize(m->positions.data());
  }
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(text.size()));
  SetFrameCounters(state, frames);
}

void BM_ReadBvh(benchmark::State& state) {
  RunRead(state, [](const std::string& path, const std::string& text) {
    return internal::ReadBvh(path, text);
  });
  state.counters["MB"] = TakeText().size() / 1e6;
  state.counters["points"] = static_cast<double>(TakeMotion().point_count());
}
BENCHMARK(BM_ReadBvh)->Unit(benchmark::kMillisecond);

void BM_ReadMotionFromBuffer(benchmark::State& state) {
  RunRead(state, [](const std::string& path, const std::string& text) {
    return ReadMotionFromBuffer(path, text, ReadOptions());
  });
}
BENCHMARK(BM_ReadMotionFromBuffer)->Unit(benchmark::kMillisecond);

void BM_ComputeVolumeCurve(benchmark::State& state) {
  const Motion& m = TakeMotion();
  for (auto _ : state) {
    VolumeCurve c = ComputeVolumeCurve(m, HullKind::kPrism);
    benchmark::DoNotOptimize(c.volume_l.data());
  }
  SetFrameCounters(state, m.frame_count);
}
BENCHMARK(BM_ComputeVolumeCurve)->Unit(benchmark::kMillisecond);

void BM_FindExtrema(benchmark::State& state) {
  const Motion& m = TakeMotion();
  const VolumeCurve c = ComputeVolumeCurve(m, HullKind::kPrism);
  std::size_t found = 0;
  for (auto _ : state) {
    std::vector<Extremum> e = FindExtrema(c.volume_l);
    found = e.size();
    benchmark::DoNotOptimize(e.data());
  }
  SetFrameCounters(state, m.frame_count);
  state.counters["extrema"] = static_cast<double>(found);
}
BENCHMARK(BM_FindExtrema)->Unit(benchmark::kMicrosecond);

void BM_BuildTake(benchmark::State& state) {
  const Motion& m = TakeMotion();
  const TakeOptions options;
  std::size_t keyframes = 0;
  for (auto _ : state) {
    IndexedTake t = BuildTake(m, options);
    keyframes = t.keyframes.size();
    benchmark::DoNotOptimize(t.curve.volume_l.data());
  }
  SetFrameCounters(state, m.frame_count);
  state.counters["keyframes"] = static_cast<double>(keyframes);
}
BENCHMARK(BM_BuildTake)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
