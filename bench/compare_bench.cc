// Benchmark of comparing two performances (kinesphere/compare.h), one
// thread.
//
// A: the synthetic dance (src/synth, 16 joints) at 120 fps, M minutes long;
// B: its copy played 1.3x slower for the first half and 0.8x for the
// second (RewriteBvh), also 120 fps. Both are parsed and given their
// volume curve and selected key-frames as the indexer does (BuildTake)
// once, outside the timing.
//
//   BM_CompareTakes/M      CompareTakes: pose features of every frame, the
//                          30 Hz resampling, still ends, the coarse-to-fine
//                          DTW, the warp, the tempo segments and the
//                          key-frame pairs; M = 1, 2, 5, 10, 20 minutes
//   BM_ComparePerformances/10  what `kinesphere-query compare` does after
//                          opening the catalog: resolve both, read both
//                          files again (about 50 MB of BVH text each),
//                          check their content hash, parse them and
//                          CompareTakes
//
// Counters: a_frames / b_frames, samples (of A at 30 Hz), dtw_cells
// (evaluated, all levels), window_MB (the largest level's step memory),
// peak_MB (the process's peak resident memory during the timed runs,
// inputs included: VmHWM after resetting it through /proc/self/clear_refs)
// and base_MB (resident memory before them).
//
//   build/bin/compare_bench [--benchmark_filter=CompareTakes/10]
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "kinesphere/catalog.h"
#include "kinesphere/compare.h"
#include "kinesphere/ingest.h"
#include "kinesphere/read.h"
#include "synth/synth.h"

namespace {

using namespace kinesphere;

// A field of /proc/self/status in MB ("VmRSS", "VmHWM"); 0 if unknown.
double StatusMB(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0)
      return std::stod(line.substr(key.size())) / 1024;
  return 0;
}

// Resets the peak resident memory (VmHWM) to the current one (Linux >= 4.0).
void ResetPeak() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
}

struct Pair {
  std::string a_text, b_text;
  CompareInput a, b;
};

synth::WarpKnots SlowThenFast(double seconds) {
  const double h = seconds / 2;
  return {{0, 0}, {1.3 * h, h}, {1.3 * h + 0.8 * h, seconds}};
}

CompareInput Input(const std::string& name, const std::string& text) {
  Result<Motion> m = ReadMotionFromBuffer(name, text);
  if (!m.ok()) {
    std::fprintf(stderr, "%s\n", m.status().message().c_str());
    std::abort();
  }
  const IndexedTake take = BuildTake(*m, TakeOptions{});
  CompareInput in;
  in.volume_l = take.curve.volume_l;
  for (const KeyframeRecord& k : take.keyframes)
    if (k.selected)
      in.keyframes.push_back({0, k.frame, k.time_s, k.kind, k.volume_l});
  in.motion = std::move(m).value();
  return in;
}

// The takes of `minutes`, made once (only the last length asked for is
// kept, so base_MB is that length's inputs).
const Pair& Takes(int minutes) {
  static int cached = -1;
  static std::unique_ptr<Pair> p;
  if (cached != minutes) {
    p.reset();
    cached = minutes;
    p = std::make_unique<Pair>();
    synth::SynthOptions o;
    o.dance = true;
    o.fps = 120;
    o.frames = minutes * 60 * 120 + 1;
    p->a_text = synth::SynthesizeBvh(o);
    synth::RewriteOptions r;
    r.knots = SlowThenFast(minutes * 60.0);
    std::string error;
    p->b_text = synth::RewriteBvh(p->a_text, r, &error);
    if (p->b_text.empty()) {
      std::fprintf(stderr, "RewriteBvh: %s\n", error.c_str());
      std::abort();
    }
    p->a = Input("a.bvh", p->a_text);
    p->b = Input("b.bvh", p->b_text);
  }
  return *p;
}

void Report(benchmark::State& state, const Comparison& c, const Pair& p,
            double base_mb) {
  state.counters["a_frames"] = p.a.motion.frame_count;
  state.counters["b_frames"] = p.b.motion.frame_count;
  state.counters["samples"] = static_cast<double>(c.warp.size());
  state.counters["dtw_cells"] = static_cast<double>(c.dtw_cells);
  state.counters["window_MB"] = c.dtw_window_bytes / 1e6;
  state.counters["tempo_ratio"] = c.tempo_ratio;
  state.counters["pairs"] = c.matched;
  state.counters["base_MB"] = base_mb;
  state.counters["peak_MB"] = StatusMB("VmHWM");
}

void BM_CompareTakes(benchmark::State& state) {
  const Pair& p = Takes(static_cast<int>(state.range(0)));
  const double base = StatusMB("VmRSS");
  ResetPeak();
  Comparison last;
  for (auto _ : state) {
    Result<Comparison> c = CompareTakes(p.a, p.b);
    if (!c.ok()) {
      state.SkipWithError(c.status().message().c_str());
      return;
    }
    last = std::move(c).value();
    benchmark::DoNotOptimize(last);
  }
  Report(state, last, p, base);
}
BENCHMARK(BM_CompareTakes)
    ->Arg(1)
    ->Arg(2)
    ->Arg(5)
    ->Arg(10)
    ->Arg(20)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_ComparePerformances(benchmark::State& state) {
  const int minutes = static_cast<int>(state.range(0));
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() /
                       ("compare_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    const Pair& p = Takes(minutes);
    std::ofstream(dir / "a.bvh", std::ios::binary) << p.a_text;
    std::ofstream(dir / "b.bvh", std::ios::binary) << p.b_text;
  }
  IngestOptions io;
  io.db_path = (dir / "bench.db").string();
  io.paths = {dir.string()};
  Result<IngestReport> ingest = Ingest(io);
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(io.db_path, false);
  if (!ingest.ok() || !cat.ok()) {
    state.SkipWithError("cannot index the takes");
    fs::remove_all(dir);
    return;
  }
  const double base = StatusMB("VmRSS");
  ResetPeak();
  Comparison last;
  for (auto _ : state) {
    Result<PerformanceComparison> c = ComparePerformances(
        **cat, (dir / "a.bvh").string(), (dir / "b.bvh").string());
    if (!c.ok()) {
      state.SkipWithError(c.status().message().c_str());
      break;
    }
    last = std::move(c->comparison);
  }
  Report(state, last, Takes(minutes), base);
  cat->reset();
  fs::remove_all(dir);
}
BENCHMARK(BM_ComparePerformances)
    ->Arg(10)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
