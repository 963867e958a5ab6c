// Whole-query benchmark of `kinesphere-query pose` (FindPose): what a person
// waits for, from opening the catalog to the ranked performances, at 10k,
// 100k and 1M key-frames. pose_index_bench measures the FLANN search alone;
// this adds reading the descriptors from SQLite, checking the persisted
// index's fingerprint, loading it, and resolving the results.
//
// Each catalog (in a temporary directory, removed at exit) holds N / 1000
// synthetic performances of 1000 selected key-frames, whose 153-D descriptors
// are the "manifold" distribution of synthetic_descriptors.h, 22 body
// points each. The first query builds and saves the pose index (counter
// build_s: the cold query); the timed iterations are warm queries by
// key-frame id (the index file is loaded, not rebuilt), or exact scans
// (exact:1) of the catalog's rows, to find where the two cross. Counters:
// descriptors_s (Catalog::Descriptors alone), cold_s, and the per-query
// wall time as the benchmark's time.
//
// Run: pose_query_bench [--benchmark_filter=/100000/]  (1M takes minutes to
// set up). KEEP_TMP=1 keeps the catalogs in $TMPDIR.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_search.h"
#include "synthetic_catalog.h"
#include "synthetic_descriptors.h"

namespace {

namespace fs = std::filesystem;
using namespace kinesphere;

using kinesphere::bench::kDim;
constexpr int kPerTake = 1000;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

struct Fixture {
  fs::path dir;
  std::string db;
  double descriptors_s = 0, cold_s = 0;
};

Fixture& Catalogue(int n) {
  static std::map<int, std::unique_ptr<Fixture>> made;
  auto& f = made[n];
  if (f) return *f;
  f = std::make_unique<Fixture>();
  f->dir = fs::temp_directory_path() /
           ("kinesphere-pose-query-bench-" + std::to_string(n));
  fs::remove_all(f->dir);
  fs::create_directories(f->dir);
  f->db = (f->dir / "k.db").string();
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(f->db, true);
  if (!c.ok()) {
    fprintf(stderr, "%s\n", c.status().message().c_str());
    std::exit(1);
  }
  Status written =
      kinesphere::bench::WriteSyntheticTakes(**c, n / kPerTake, kPerTake, 7);
  if (!written.ok()) {
    fprintf(stderr, "%s\n", written.message().c_str());
    std::exit(1);
  }
  auto t0 = std::chrono::steady_clock::now();
  Result<Catalog::DescriptorSet> set =
      (*c)->Descriptors(true, kinesphere::kDescriptorVersion);
  f->descriptors_s = Seconds(t0);
  if (!set.ok() || set->keyframe_ids.size() != static_cast<std::size_t>(n))
    std::exit(1);
  PoseQueryOptions o;
  o.db_path = f->db;
  o.keyframe = 1;
  o.exact_scan_below = 0;  // build the index even where FindPose would scan
  t0 = std::chrono::steady_clock::now();
  Result<PoseAnswer> a = FindPose(o);
  f->cold_s = Seconds(t0);
  if (!a.ok() || !a->index_rebuilt) {
    fprintf(stderr, "cold query failed\n");
    std::exit(1);
  }
  return *f;
}

// Through the saved index (state.range(1) == 0) or the exact scan of the
// catalog's rows (1): where they cross is FindPose's kExactScanBelow.
void BM_PoseQuery(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool exact = state.range(1) != 0;
  Fixture& f = Catalogue(n);
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::int64_t> pick(1, n);
  for (auto _ : state) {
    PoseQueryOptions o;
    o.db_path = f.db;
    o.keyframe = pick(rng);
    o.exact = exact;
    o.exact_scan_below = 0;
    Result<PoseAnswer> a = FindPose(o);
    if (!a.ok() || a->index_rebuilt || a->results.empty()) {
      state.SkipWithError("warm query failed or rebuilt the index");
      break;
    }
    benchmark::DoNotOptimize(a->results.front().distance);
  }
  state.counters["descriptors_s"] = f.descriptors_s;
  state.counters["cold_s"] = f.cold_s;
}
BENCHMARK(BM_PoseQuery)
    ->ArgNames({"n", "exact"})
    ->ArgsProduct({{5000, 10000, 20000, 50000, 100000}, {0, 1}})
    ->Args({1000000, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  // KEEP_TMP=1 keeps the catalogs (for profiling kinesphere-query on them).
  const char* keep = std::getenv("KEEP_TMP");
  if (keep == nullptr || std::string(keep) != "1")
    for (int n : {5000, 10000, 20000, 50000, 100000, 1000000})
      fs::remove_all(fs::temp_directory_path() /
                     ("kinesphere-pose-query-bench-" + std::to_string(n)));
  return 0;
}
