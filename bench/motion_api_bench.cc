// The player's motion API (/api/performances/ID/motion, issue 23) on a
// 10-minute take at 120 fps: 72,000 frames of the synthetic dance
// (src/synth, 16 joints, 51 channels, 27.4 MB of BVH), written and indexed
// once into a temporary directory (removed at exit; KEEP_TMP=1 keeps it).
//
//   BM_MotionColdRequest   a kinesphere::Server started afresh each
//                          iteration (its answer cache empty) and one GET
//                          of the take's motion over loopback: the wall
//                          time of the request alone (the server's start is
//                          not timed). Counters: bytes (the answer),
//                          cpu_ms (the process's CPU over the request:
//                          the server's and the client's), rss_mb (the
//                          process's peak resident memory).
//   BM_MotionWarmRequest   the same request answered from the cache.
//   BM_MotionStage/...     the stages of a cold request, one thread, in
//                          the order the server runs them: read (the file's
//                          bytes), hash (XXH3), curve (the catalog's volume
//                          curve), stream (EncodeBvhMotion: the text parsed,
//                          each frame's FK, canonical joints, hull and int16
//                          written as it is read); and, for comparison, the
//                          take read whole first: parse (BVH text -> Motion)
//                          and encode (EncodeMotion of that Motion).
//
// Target (issue 23): a cold request within 200 ms, in bounded memory.
//
//   build/bin/motion_api_bench [--benchmark_filter=Cold]
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/read.h"
#include "kinesphere/serve.h"
#include "kinesphere/take.h"
#include "loopback_http.h"
#include "serve/motion_data.h"
#include "synth/synth.h"
#include "take/content_hash.h"
#include "util/file_io.h"

namespace {

namespace fs = std::filesystem;
using namespace kinesphere;

constexpr int kFps = 120;
constexpr int kFrames = 10 * 60 * kFps;

struct Fixture {
  fs::path dir;
  std::string db, take;
  PerformanceRecord record;
  ~Fixture() {
    if (std::getenv("KEEP_TMP") == nullptr && !dir.empty()) {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  }
};

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "motion_api_bench: %s\n", what.c_str());
  std::exit(1);
}

Fixture& Take() {
  static Fixture f;
  if (!f.db.empty()) return f;
  f.dir = fs::temp_directory_path() /
          ("kinesphere-motion-bench-" + std::to_string(::getpid()));
  fs::remove_all(f.dir);
  fs::create_directories(f.dir / "takes");
  f.take = (f.dir / "takes" / "long.bvh").string();
  f.db = (f.dir / "k.db").string();
  synth::SynthOptions o;
  o.frames = kFrames;
  o.fps = kFps;
  o.dance = true;
  std::ofstream(f.take, std::ios::binary) << synth::SynthesizeBvh(o);
  IngestOptions in;
  in.db_path = f.db;
  in.paths = {(f.dir / "takes").string()};
  in.jobs = 1;
  if (Result<IngestReport> r = Ingest(in); !r.ok()) Die(r.status().message());
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(f.db, false);
  if (!c.ok()) Die(c.status().message());
  Result<PerformanceRecord> p = (*c)->GetWithoutCounts(1);
  if (!p.ok()) Die(p.status().message());
  f.record = *p;
  if (std::getenv("KEEP_TMP") != nullptr)
    std::fprintf(stderr, "take: %s (kept)\n", f.take.c_str());
  return f;
}

double PeakRssMb() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

double CpuMs() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 +
         (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e3;
}

std::unique_ptr<Server> StartServer(const Fixture& f) {
  ServeOptions o;
  o.db_path = f.db;
  o.port = 0;
  Result<std::unique_ptr<Server>> s = Server::Start(o);
  if (!s.ok()) Die(s.status().message());
  return std::move(s).value();
}

void Request(benchmark::State& state, bool cold) {
  Fixture& f = Take();
  std::unique_ptr<Server> server = cold ? nullptr : StartServer(f);
  const std::string url = "/api/performances/1/motion";
  if (!cold) testing::HttpGet(server->port(), url);  // fills the cache
  std::size_t bytes = 0;
  double cpu = 0;
  for (auto _ : state) {
    if (cold) {
      state.PauseTiming();
      server.reset();
      server = StartServer(f);
      state.ResumeTiming();
    }
    const auto t = std::chrono::steady_clock::now();
    const double c0 = CpuMs();
    testing::HttpReply r = testing::HttpGet(server->port(), url);
    cpu += CpuMs() - c0;
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t)
            .count());
    if (r.status != 200) {
      state.SkipWithError(("status " + std::to_string(r.status) + ": " +
                           r.body.substr(0, 200) + r.error)
                              .c_str());
      return;
    }
    bytes = r.body.size();
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.counters["cpu_ms"] = cpu / std::max<double>(1, state.iterations());
  state.counters["rss_mb"] = PeakRssMb();
}

void BM_MotionColdRequest(benchmark::State& state) { Request(state, true); }
void BM_MotionWarmRequest(benchmark::State& state) { Request(state, false); }

// One stage of a cold request: 0 read, 1 hash, 2 curve, 3 stream; 4 parse,
// 5 encode (the take read whole).
void BM_MotionStage(benchmark::State& state) {
  Fixture& f = Take();
  const int stage = static_cast<int>(state.range(0));
  std::string bytes;
  if (stage > 0 && !internal::ReadFileBytes(f.take, &bytes).ok())
    Die("cannot read " + f.take);
  Result<Motion> motion = Status::NotFound("not read");
  if (stage == 5) motion = ReadMotionFromBuffers(f.take, bytes, {});
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(f.db, false);
  if (!cat.ok()) Die(cat.status().message());
  Result<VolumeCurve> curve = (*cat)->Curve(1);
  if (!curve.ok()) Die(curve.status().message());
  for (auto _ : state) {
    switch (stage) {
      case 0: {
        std::string b;
        benchmark::DoNotOptimize(internal::ReadFileBytes(f.take, &b).ok());
        break;
      }
      case 1:
        benchmark::DoNotOptimize(internal::ContentHash(bytes, {}));
        break;
      case 2:
        benchmark::DoNotOptimize((*cat)->Curve(1).ok());
        break;
      case 3: {
        Result<std::string> e = internal::EncodeBvhMotion(
            f.take, bytes, f.record.frames, Unit::kCentimetre, UpAxis::kY,
            curve->volume_l, internal::MotionRequest{}, 64u << 20);
        if (!e.ok()) Die(e.status().message());
        break;
      }
      case 4: {
        Result<Motion> m = ReadMotionFromBuffers(f.take, bytes, {});
        benchmark::DoNotOptimize(m.ok());
        break;
      }
      default: {
        Result<std::string> e = internal::EncodeMotion(
            *motion, curve->volume_l, internal::MotionRequest{}, 64u << 20);
        benchmark::DoNotOptimize(e.ok());
      }
    }
  }
  static const char* const kNames[] = {"read",   "hash",  "curve",
                                       "stream", "parse", "encode"};
  state.SetLabel(kNames[stage]);
}

BENCHMARK(BM_MotionColdRequest)
    ->Iterations(5)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MotionWarmRequest)
    ->Iterations(5)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MotionStage)
    ->DenseRange(0, 5)
    ->Iterations(5)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
