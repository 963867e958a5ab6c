// PoseIndex benchmark: build time, median / p99 single-query latency and
// recall@10 against exact search, for synthetic descriptors of the real
// dimension (kDescriptorDim = 153, the context form of version 2).
//
// The data: bench/synthetic_descriptors.h ("iso" and "manifold"), and
// "real" (dataset 2): the context descriptors of every frame of every BVH
// take under ../shared/mocap (KINESPHERE_MOCAP=DIR to point elsewhere;
// skipped when absent), tiled to N rows, every copy after the first with
// Gaussian noise of sigma 0.03 per value (a bone turned by about 2-3
// degrees); queries are frames of the same takes with their own noise.
//
// Arguments: kind (0 exact, 1 k-d forest, 2 k-means), N, checks, dataset
// (0 iso, 1 manifold, 2 real), trees (k-d forest; 0 = the default). Counters:
// build_s (one build, cached across benchmarks of the same
// kind/N/dataset/trees), load_s (Save, then LoadStandalone: what a one-shot
// query process pays), p50_us / p99_us (per query, k=10, one thread),
// recall10 (mean over 200 queries vs brute force).
//
// Run: pose_index_bench --benchmark_filter=... (1M cases take minutes:
// filter them out with --benchmark_filter='-/1000000/' style patterns).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/pose_index.h"
#include "kinesphere/read.h"
#include "synthetic_descriptors.h"

namespace {

using kinesphere::PoseIndex;
using kinesphere::PoseIndexOptions;

using kinesphere::bench::kDim;
constexpr int kRecallQueries = 200;
constexpr int kLatencyQueries = 2000;

// The context descriptors of every frame of the BVH takes under the mocap
// folder (empty when there is none).
const std::vector<float>& RealFrames() {
  static const std::vector<float> frames = [] {
    std::vector<float> out;
    const char* env = std::getenv("KINESPHERE_MOCAP");
    const std::filesystem::path root = env ? env : "../shared/mocap";
    std::error_code ec;
    std::vector<std::filesystem::path> files;
    for (std::filesystem::recursive_directory_iterator it(root, ec), end;
         !ec && it != end; it.increment(ec))
      if (it->path().extension() == ".bvh") files.push_back(it->path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      auto m = kinesphere::ReadMotion(f.string());
      if (!m.ok()) continue;
      auto map = kinesphere::MapSkeleton(m->point_names);
      if (!map.ok()) continue;
      for (int fr = 0; fr < m->frame_count; ++fr) {
        auto d = kinesphere::FrameDescriptor(*m, *map, fr);
        if (d.ok()) out.insert(out.end(), d->begin(), d->end());
      }
    }
    return out;
  }();
  return frames;
}

std::vector<float> Generate(std::size_t n, int dataset, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<float> out(n * kDim);
  if (dataset < 2) {
    kinesphere::bench::GenerateDescriptors(rng, dataset, n, out.data());
    return out;
  }
  const std::vector<float>& real = RealFrames();
  const std::size_t rows = real.size() / kDim;
  std::normal_distribution<float> noise(0, 0.03f);
  std::uniform_int_distribution<std::size_t> pick(0, rows - 1);
  for (std::size_t i = 0; i < n; ++i) {
    // Data (seed 1): every real frame once, then noisy copies; queries:
    // random frames, all noisy.
    const bool first = seed == 1 && i < rows;
    const std::size_t r = seed == 1 ? i % rows : pick(rng);
    for (int a = 0; a < kDim; ++a)
      out[i * kDim + a] = real[r * kDim + a] + (first ? 0.f : noise(rng));
  }
  return out;
}

struct Data {
  std::vector<float> points;
  std::vector<std::int64_t> ids;
  std::vector<float> queries;                 // kLatencyQueries rows
  std::vector<std::set<std::int64_t>> truth;  // kRecallQueries sets
};

const Data& GetData(std::size_t n, int dataset) {
  static std::map<std::pair<std::size_t, int>, std::unique_ptr<Data>> cache;
  auto& slot = cache[{n, dataset}];
  if (slot) return *slot;
  slot = std::make_unique<Data>();
  slot->points = Generate(n, dataset, 1);
  slot->ids.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    slot->ids[i] = static_cast<std::int64_t>(i);
  slot->queries = Generate(kLatencyQueries, dataset, 2);
  PoseIndexOptions exact;
  exact.kind = PoseIndexOptions::Kind::kExact;
  auto index = PoseIndex::Build(slot->points, slot->ids, kDim, exact);
  for (int q = 0; q < kRecallQueries; ++q) {
    std::vector<float> query(slot->queries.begin() + q * kDim,
                             slot->queries.begin() + (q + 1) * kDim);
    auto res = index->SearchExact(query, 10);
    std::set<std::int64_t> t;
    for (const auto& nb : *res) t.insert(nb.id);
    slot->truth.push_back(std::move(t));
  }
  return *slot;
}

struct Built {
  PoseIndex index;
  double build_s = 0;
  double load_s = 0;  // Save, then LoadStandalone of the saved file
};

Built& GetIndex(int kind, std::size_t n, int dataset, int trees) {
  static std::map<std::tuple<int, std::size_t, int, int>,
                  std::unique_ptr<Built>>
      cache;
  auto& slot = cache[{kind, n, dataset, trees}];
  if (slot) return *slot;
  // Only one large index alive at a time.
  for (auto it = cache.begin(); it != cache.end();) {
    if (it->second && std::get<1>(it->first) != n)
      it = cache.erase(it);
    else
      ++it;
  }
  const Data& data = GetData(n, dataset);
  slot = std::make_unique<Built>();
  PoseIndexOptions o;
  o.kind = static_cast<PoseIndexOptions::Kind>(kind);
  if (trees > 0) o.trees = trees;
  const auto t0 = std::chrono::steady_clock::now();
  auto index = PoseIndex::Build(data.points, data.ids, kDim, o);
  const auto t1 = std::chrono::steady_clock::now();
  slot->index = std::move(*index);
  slot->build_s = std::chrono::duration<double>(t1 - t0).count();
  // What a one-shot query process pays: reading the saved index back.
  const std::string path =
      (std::filesystem::temp_directory_path() / "kinesphere-bench-pose.idx")
          .string();
  if (slot->index.Save(path, 1).ok()) {
    const auto t2 = std::chrono::steady_clock::now();
    auto loaded = PoseIndex::LoadStandalone(path, 1);
    const auto t3 = std::chrono::steady_clock::now();
    if (loaded.ok())
      slot->load_s = std::chrono::duration<double>(t3 - t2).count();
    std::filesystem::remove(path);
  }
  return *slot;
}

void BM_PoseIndex(benchmark::State& state) {
  const int kind = static_cast<int>(state.range(0));
  const std::size_t n = static_cast<std::size_t>(state.range(1));
  if (state.range(3) == 2 && RealFrames().empty()) {
    state.SkipWithError(
        "no BVH takes under ../shared/mocap (KINESPHERE_MOCAP)");
    for (auto _ : state) {
    }
    return;
  }
  const int checks = static_cast<int>(state.range(2));
  const int dataset = static_cast<int>(state.range(3));
  const int trees = static_cast<int>(state.range(4));
  const Data& data = GetData(n, dataset);
  Built& built = GetIndex(kind, n, dataset, trees);
  std::vector<double> latencies;
  std::size_t q = 0;
  std::vector<float> query(kDim);
  for (auto _ : state) {
    const float* src = data.queries.data() + (q % kLatencyQueries) * kDim;
    std::copy(src, src + kDim, query.begin());
    const auto t0 = std::chrono::steady_clock::now();
    auto res = built.index.Search(query, 10, checks);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(res);
    latencies.push_back(
        std::chrono::duration<double, std::micro>(t1 - t0).count());
    ++q;
  }
  double hits = 0;
  for (int i = 0; i < kRecallQueries; ++i) {
    std::vector<float> qq(data.queries.begin() + i * kDim,
                          data.queries.begin() + (i + 1) * kDim);
    auto res = built.index.Search(qq, 10, checks);
    for (const auto& nb : *res) hits += data.truth[i].count(nb.id);
  }
  std::sort(latencies.begin(), latencies.end());
  state.counters["build_s"] = built.build_s;
  state.counters["load_s"] = built.load_s;
  state.counters["p50_us"] = latencies[latencies.size() / 2];
  state.counters["p99_us"] = latencies[latencies.size() * 99 / 100];
  state.counters["recall10"] = hits / (kRecallQueries * 10.0);
}

void Args(benchmark::internal::Benchmark* b) {
  for (int dataset : {0, 1, 2}) {
    for (std::int64_t n : {10000, 100000, 1000000}) {
      if (n <= 100000) b->Args({0, n, 0, dataset, 0});  // exact baseline
      for (int kind : {1, 2}) {
        for (int checks : {64, 128, 256, 512, 1024, 2048, 4096})
          b->Args({kind, n, checks, dataset, 0});
      }
      // Fewer trees load faster (a one-shot query pays for the load).
      for (int trees : {2, 8})
        for (int checks : {256, 512, 1024})
          b->Args({1, n, checks, dataset, trees});
    }
  }
}

BENCHMARK(BM_PoseIndex)
    ->Apply(Args)
    ->ArgNames({"kind", "n", "checks", "dataset", "trees"})
    ->Iterations(kLatencyQueries)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
