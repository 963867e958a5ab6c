// Load benchmark of kinesphere-serve (kinesphere::Server), loopback only:
// 1 and 8 concurrent clients (keep-alive connections) ask for similar poses
// (/api/keyframes/{random id}/similar?n=10) on a catalog of 100k synthetic
// key-frames (bench/synthetic_catalog.h: 100 takes of 1000), served by 8
// worker threads with the pose index in memory.
//
//   steady:    a fixed number of requests; counters p50_ms, p90_ms, p99_ms, mean_ms, max_ms,
//              rps, errors (non-200 answers or failed connections).
//   reindex:   the same while an indexer re-indexes the archive: passes
//              of 10 changed takes written again (one commit each, so the
//              catalog's state changes with every commit), 2 s apart;
//              every request must still be answered (errors = 0), each
//              with the state it read (a new state's searcher is the last
//              index with the changed takes' rows beside it; bases_built
//              counts the new indexes built from the changes in the
//              background); commits counts the writes.
//   cpu_ms_per_req: the process's CPU (server, clients, indexer) per
//              request.
//
// Bounded: 2000 requests per run (split among the clients), loopback, one
// catalog in a temporary directory removed at exit (KEEP_TMP=1 keeps it).
// Target (issue 12): p50
// <= 5 ms per similar-pose request.
//
// Run: serve_bench [--benchmark_filter=steady]
// SERVE_BENCH_FLOOR=1 serve_bench --benchmark_filter=steady: the floor (a
// 404 URL: HTTP, clients and kernel only).
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/serve.h"
#include "loopback_http.h"
#include "synthetic_catalog.h"

namespace {

namespace fs = std::filesystem;
using namespace kinesphere;

constexpr int kTakes = 100;
constexpr int kPerTake = 1000;

struct Fixture {
  fs::path dir;
  std::string db;
  std::int64_t max_keyframe = 0;
  ~Fixture() {
    if (std::getenv("KEEP_TMP") == nullptr && !dir.empty()) {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  }
};

Fixture& Catalogue() {
  static Fixture f;
  if (!f.db.empty()) return f;
  // Named by the process, so that two runs at once (several people share
  // this machine) do not remove each other's catalog.
  f.dir = fs::temp_directory_path() /
          ("kinesphere-serve-bench-" + std::to_string(::getpid()));
  fs::remove_all(f.dir);
  fs::create_directories(f.dir);
  f.db = (f.dir / "k.db").string();
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(f.db, true);
  Status st = c.ok() ? bench::WriteSyntheticTakes(**c, kTakes, kPerTake, 7)
                     : c.status();
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.message().c_str());
    std::exit(1);
  }
  f.max_keyframe = static_cast<std::int64_t>(kTakes) * kPerTake;
  if (std::getenv("KEEP_TMP") != nullptr)
    std::fprintf(stderr, "catalog: %s (kept)\n", f.db.c_str());
  return f;
}

// User and system CPU time of the whole process so far.
double CpuSeconds() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec +
         (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

double Ms(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

void RunLoad(benchmark::State& state, bool reindex) {
  const int kClients = static_cast<int>(state.range(0));
  const int kRequestsPerClient = 2000 / kClients;
  // SERVE_BENCH_FLOOR=1: the same load on a URL that is a 404 at once
  // (the HTTP round trip, clients and kernel without the search).
  const bool floor = std::getenv("SERVE_BENCH_FLOOR") != nullptr;
  Fixture& f = Catalogue();
  ServeOptions o;
  o.db_path = f.db;
  o.port = 0;
  o.threads = 8;
  Result<std::unique_ptr<Server>> server = Server::Start(o);
  if (!server.ok()) {
    state.SkipWithError(server.status().message().c_str());
    return;
  }
  const int port = (*server)->port();
  // One request first: the index is made (counter index_s).
  testing::HttpConnection warm(port, "127.0.0.1", 300);
  const auto t_index = std::chrono::steady_clock::now();
  const testing::HttpReply first = warm.Get(
      "/api/keyframes/" + std::to_string(f.max_keyframe) + "/similar?n=10");
  const double index_s = Ms(std::chrono::steady_clock::now() - t_index) / 1000;
  if (first.status != 200) {
    state.SkipWithError("the first request failed");
    return;
  }
  std::vector<double> latencies;
  int errors = 0, commits = 0;
  double wall_s = 0, cpu_s = 0;
  for (auto _ : state) {
    std::atomic<bool> done{false};
    std::atomic<int> written{0};
    std::thread indexer;
    if (reindex) {
      // The indexer: changed takes of the first half written again, 5 at
      // a time, until the clients are done (each commit a new catalog
      // state).
      indexer = std::thread([&] {
        Result<std::unique_ptr<Catalog>> c = Catalog::Open(f.db, true);
        if (!c.ok()) return;
        unsigned seed = 100;
        for (int pass = 0; !done.load(); ++pass) {
          // One pass re-indexes 10 changed files, one commit each, as
          // kinesphere-index does; then the archive rests for 2 s.
          for (int t = 0; t < 10; ++t) {
            if (!bench::WriteSyntheticTakes(**c, 1, kPerTake, seed++,
                                            (pass * 10 + t) % (kTakes / 2))
                     .ok())
              return;
            ++written;
          }
          for (int i = 0; i < 20 && !done.load(); ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
      });
    }
    std::vector<std::vector<double>> per(kClients);
    std::atomic<int> failed{0};
    const double cpu0 = CpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> clients;
    for (int c = 0; c < kClients; ++c) {
      clients.emplace_back([&, c] {
        testing::HttpConnection cl(port, "127.0.0.1", 300);
        std::mt19937 rng(c + 1);
        for (int i = 0; i < kRequestsPerClient; ++i) {
          // Replaced takes get new key-frame ids (ids are never reused), so
          // the queries are key-frames of the takes the indexer leaves
          // alone (the second half); every answer must be a 200.
          std::uniform_int_distribution<std::int64_t> pick(
              f.max_keyframe / 2 + 1, f.max_keyframe);
          const std::string target =
              floor ? "/api/nothing/" + std::to_string(pick(rng))
                    : "/api/keyframes/" + std::to_string(pick(rng)) +
                          "/similar?n=10";
          const auto t = std::chrono::steady_clock::now();
          const testing::HttpReply r = cl.Get(target);
          per[c].push_back(Ms(std::chrono::steady_clock::now() - t));
          if (r.status != (floor ? 404 : 200)) ++failed;
        }
      });
    }
    for (auto& t : clients) t.join();
    wall_s = Ms(std::chrono::steady_clock::now() - t0) / 1000;
    cpu_s += CpuSeconds() - cpu0;
    done = true;
    if (indexer.joinable()) indexer.join();
    for (auto& v : per) latencies.insert(latencies.end(), v.begin(), v.end());
    errors += failed.load();
    commits += written.load();
  }
  std::sort(latencies.begin(), latencies.end());
  const auto q = [&](double p) {
    return latencies.empty()
               ? 0.0
               : latencies[std::min(
                     latencies.size() - 1,
                     static_cast<std::size_t>(p * latencies.size()))];
  };
  state.counters["p50_ms"] = q(0.50);
  state.counters["p90_ms"] = q(0.90);
  state.counters["p99_ms"] = q(0.99);
  double sum_ms = 0;
  for (double l : latencies) sum_ms += l;
  state.counters["mean_ms"] =
      latencies.empty() ? 0 : sum_ms / latencies.size();
  state.counters["max_ms"] = latencies.empty() ? 0 : latencies.back();
  state.counters["rps"] = latencies.size() / std::max(wall_s, 1e-9);
  state.counters["errors"] = errors;
  // The whole process's CPU (server, clients and, re-indexing, the indexer
  // and background index builds) per request: with 2 cores, p50 <= 5 ms at
  // 8 clients needs about 1.2 ms or less.
  state.counters["cpu_ms_per_req"] =
      latencies.empty() ? 0 : 1000 * cpu_s / latencies.size();
  state.counters["bases_built"] = (*server)->index_bases_built();
  state.counters["index_s"] = index_s;
  state.counters["indexes_made"] = (*server)->indexes_made();
  if (reindex) state.counters["commits"] = commits;
  (*server)->Stop();
}

void BM_ServeSimilarPoses_steady(benchmark::State& state) {
  RunLoad(state, false);
}
void BM_ServeSimilarPoses_reindex(benchmark::State& state) {
  RunLoad(state, true);
}

// What the speed costs in answers: for 200 key-frames of the catalog
// (fixed seed), FindPose as the server calls it (n = 10, the in-memory
// index) against the exact scan. agree10: the share of the exact answer's
// 10 performances that the index's answer has; same_order: the share of
// queries whose 10 performances come in the exact order; ms_per_query: the
// index's, one thread.
void BM_ServeAgreement(benchmark::State& state) {
  Fixture& f = Catalogue();
  PoseIndexCache cache;
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(f.db, false);
  if (!cat.ok()) {
    state.SkipWithError(cat.status().message().c_str());
    return;
  }
  constexpr int kQueries = 200;
  std::mt19937 rng(17);
  std::uniform_int_distribution<std::int64_t> pick(1, f.max_keyframe);
  std::vector<std::int64_t> ids;
  for (int i = 0; i < kQueries; ++i) ids.push_back(pick(rng));
  const auto answer = [&](std::int64_t id, bool exact) {
    PoseQueryOptions o;
    o.catalog = cat->get();
    o.keyframe = id;
    o.n = 10;
    o.exact = exact;
    o.index_cache = &cache;
    std::vector<std::int64_t> perfs;
    Result<PoseAnswer> a = FindPose(o);
    if (a.ok())
      for (const PoseMatch& m : a->results) perfs.push_back(m.performance_id);
    return perfs;
  };
  answer(ids.front(), false);  // the index is made
  double agree = 0, same = 0, seconds = 0;
  for (auto _ : state) {
    for (std::int64_t id : ids) {
      const auto t = std::chrono::steady_clock::now();
      const std::vector<std::int64_t> got = answer(id, false);
      seconds += Ms(std::chrono::steady_clock::now() - t) / 1000;
      const std::vector<std::int64_t> want = answer(id, true);
      int common = 0;
      for (std::int64_t p : want)
        common += std::count(got.begin(), got.end(), p) > 0;
      agree += want.empty() ? 1.0 : common / static_cast<double>(want.size());
      same += got == want;
    }
  }
  state.counters["agree10"] = agree / kQueries;
  state.counters["same_order"] = same / kQueries;
  state.counters["ms_per_query"] = 1000 * seconds / kQueries;
}

BENCHMARK(BM_ServeAgreement)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ServeSimilarPoses_steady)
    ->Arg(1)
    ->Arg(8)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ServeSimilarPoses_reindex)
    ->Arg(1)
    ->Arg(8)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
