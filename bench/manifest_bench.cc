// Reading manifests (ParseManifest, issue 19 point 13): a usual manifest
// of 10,000 rows, and the shapes that once took time or memory many times
// the file's (a line of 32 MB of commas, unclosed quotes on every line, a
// million bad lines, 200,000 tags, globs of 30 `**`).
//
// Run: manifest_bench [--benchmark_filter=commas]. Peak memory: run one
// shape under /usr/bin/time -v (bench/README.md has the figures).
#include <benchmark/benchmark.h>

#include <string>

#include "kinesphere/metadata.h"

namespace {

using namespace kinesphere;

void Parse(benchmark::State& state, const std::string& text) {
  std::size_t rows = 0, warnings = 0;
  for (auto _ : state) {
    const Manifest m = ParseManifest(text, "m.csv", "/archive");
    rows = m.rows.size();
    warnings = m.warnings.size();
    benchmark::DoNotOptimize(rows);
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["warnings"] = static_cast<double>(warnings);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(text.size()));
}

void BM_Usual10kRows(benchmark::State& state) {
  std::string text = "path,performer,piece,style,tags,notes\n";
  for (int i = 0; i < 10000; ++i)
    text += "session_" + std::to_string(i / 20) + "/take_" + std::to_string(i) +
            ".bvh,Performer " + std::to_string(i % 37) + ",Piece " +
            std::to_string(i % 11) +
            ",Noh,solo;mask,\"a note, with a comma\"\n";
  Parse(state, text);
}
BENCHMARK(BM_Usual10kRows)->Unit(benchmark::kMillisecond);

void BM_LineOf32MBOfCommas(benchmark::State& state) {
  Parse(state, "path,style\na.bvh,Noh" + std::string(32 << 20, ',') + "\n");
}
BENCHMARK(BM_LineOf32MBOfCommas)->Unit(benchmark::kMillisecond);

void BM_UnclosedQuotesOnEveryLine(benchmark::State& state) {
  std::string text = "path,style\n\"\n";
  for (int i = 0; i < 200000; ++i) text += "a\",\"\n";
  Parse(state, text);
}
BENCHMARK(BM_UnclosedQuotesOnEveryLine)->Unit(benchmark::kMillisecond);

void BM_AMillionLinesWithoutAPath(benchmark::State& state) {
  std::string text = "path,style\n";
  for (int i = 0; i < 1000000; ++i) text += ",Noh\n";
  Parse(state, text);
}
BENCHMARK(BM_AMillionLinesWithoutAPath)->Unit(benchmark::kMillisecond);

void BM_SplitTags200k(benchmark::State& state) {
  std::string cell;
  for (int i = 0; i < 200000; ++i) cell += "t" + std::to_string(i) + ";";
  for (auto _ : state) benchmark::DoNotOptimize(SplitTags(cell).size());
}
BENCHMARK(BM_SplitTags200k)->Unit(benchmark::kMillisecond);

void BM_Glob30DoubleStars(benchmark::State& state) {
  std::string pattern, path;
  for (int i = 0; i < 30; ++i) pattern += "**/";
  for (int i = 0; i < 40; ++i) path += "a/";
  pattern += "x.bvh";
  path += "y.bvh";
  for (auto _ : state) benchmark::DoNotOptimize(GlobMatch(pattern, path));
}
BENCHMARK(BM_Glob30DoubleStars)->Unit(benchmark::kMicrosecond);

void BM_GlobUsual(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(
        GlobMatch("noh/**/take_[0-9]*.bvh", "noh/a/b/take_12.bvh"));
}
BENCHMARK(BM_GlobUsual);

}  // namespace

BENCHMARK_MAIN();
