// A pose query with a metadata filter (--where / --tag, issue 11) at 1M
// key-frames: how long the whole FindPose takes when the filter keeps 1%,
// 10% or 50% of the archive, against the same query unfiltered, and that
// each answers n results.
//
// The catalog (a temporary directory, removed at exit) holds `takes`
// synthetic performances of 100 selected key-frames each (1M key-frames by
// default: 10,000 takes), with the "manifold" descriptors of
// synthetic_descriptors.h. Performance i is tagged "p1" when i % 100 == 0
// (1%), "p10" when i % 10 == 0 (10%) and "p50" when i is even. The first
// unfiltered query builds and saves the pose index; the timed iterations are
// warm queries by key-frame id, each a whole FindPose (open, snapshot,
// filter, search, results).
//
// Run: filter_bench [--benchmark_filter=p1] [--takes=N]  (setting up 1M
// key-frames takes minutes). KEEP_TMP=1 keeps the catalog in $TMPDIR.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/metadata.h"
#include "kinesphere/pose_search.h"
#include "synthetic_catalog.h"

namespace {

namespace fs = std::filesystem;
using namespace kinesphere;

constexpr int kPerTake = 100;
int g_takes = 10000;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

struct Fixture {
  fs::path dir;
  std::string db;
  std::vector<std::int64_t> query_keyframes;
  double setup_s = 0, cold_s = 0;
  ~Fixture() {
    if (!std::getenv("KEEP_TMP") && !dir.empty()) fs::remove_all(dir);
  }
};

Fixture& Catalogue() {
  static std::unique_ptr<Fixture> f;
  if (f) return *f;
  f = std::make_unique<Fixture>();
  f->dir = fs::temp_directory_path() /
           ("kinesphere-filter-bench-" + std::to_string(::getpid()));
  fs::create_directories(f->dir);
  f->db = (f->dir / "k.db").string();
  const auto t0 = std::chrono::steady_clock::now();
  auto c = Catalog::Open(f->db, true);
  if (!c.ok()) std::abort();
  if (!bench::WriteSyntheticTakes(**c, g_takes, kPerTake, 11).ok())
    std::abort();
  auto list = (*c)->Briefs();
  if (!list.ok()) std::abort();
  MetadataEntries entries;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const Catalog::PerformanceBrief& b = (*list)[i];
    std::string tags;
    if (i % 100 == 0) tags += "p1;";
    if (i % 10 == 0) tags += "p10;";
    if (i % 2 == 0) tags += "p50;";
    if (tags.empty()) continue;
    tags.pop_back();
    entries[b.id]["tags"] = {tags, "/synthetic/kinesphere.csv",
                             static_cast<int>(i) + 2, b.path};
  }
  if (!(*c)->ReplaceMetadata(entries).ok()) std::abort();
  // Query key-frames spread over the archive.
  auto set = (*c)->Descriptors(true, kDescriptorVersion);
  if (!set.ok()) std::abort();
  for (std::size_t r = 0; r < set->keyframe_ids.size();
       r += set->keyframe_ids.size() / 64)
    f->query_keyframes.push_back(set->keyframe_ids[r]);
  f->setup_s = Seconds(t0);
  PoseQueryOptions o;
  o.db_path = f->db;
  o.keyframe = f->query_keyframes[0];
  const auto t1 = std::chrono::steady_clock::now();
  if (!FindPose(o).ok()) std::abort();  // builds and saves the index
  f->cold_s = Seconds(t1);
  return *f;
}

void BM_FilteredPose(benchmark::State& state, const char* tag) {
  Fixture& f = Catalogue();
  PoseQueryOptions o;
  o.db_path = f.db;
  o.n = 10;
  if (tag[0]) o.filter.tags = {tag};
  std::size_t q = 0;
  int answered = 0, short_answers = 0;
  for (auto _ : state) {
    o.keyframe = f.query_keyframes[q++ % f.query_keyframes.size()];
    Result<PoseAnswer> r = FindPose(o);
    if (!r.ok()) {
      state.SkipWithError(r.status().message().c_str());
      return;
    }
    ++answered;
    if (r->results.size() < 10u) ++short_answers;
    state.counters["searched_keyframes"] = r->searched;
    state.counters["exact"] = r->exact;
  }
  state.counters["short_answers"] = short_answers;
  state.counters["keyframes"] = static_cast<double>(g_takes) * kPerTake;
  state.counters["setup_s"] = f.setup_s;
  state.counters["cold_s"] = f.cold_s;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "--takes=", 8) == 0)
      g_takes = std::atoi(argv[i] + 8);
  benchmark::Initialize(&argc, argv);
  for (const char* tag : {"", "p1", "p10", "p50"})
    benchmark::RegisterBenchmark(
        (std::string("BM_FilteredPose/") + (tag[0] ? tag : "none")).c_str(),
        [tag](benchmark::State& s) { BM_FilteredPose(s, tag); })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(16);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
