// Phrase search at archive scale (issue 21 §3: "at 100 hours of motion at
// most 1 s per query, with the memory it needs stated"): the 10 fps rows of
// `--hours` of synthetic takes in one PhraseRows (the k-d forest the
// command builds over every take's rows, src/search/phrase_rows.h) and
// MatchPhrase over it (the seeded method, src/search/phrase_match.h), for
// 4 s windows cut from the takes and danced again, slower, in others.
//
// Takes: kinesphere-synth's "dance" (src/synth, 16 joints, every limb
// moving, 60 s at 30 fps), `--bases` of them with their own seeds, read
// and described as the indexer does (MakePoseTrack). The archive is made
// of variants of them: each base's rows resampled at a tempo of 0.7 to 1.4
// (rows interpolated), started at a random row, with noise (sigma 0.01 per
// value), one take of 60 s each, until `--hours` of rows (36,000 an hour).
// Each query is a 4 s window of a base (its rows, context clamped as the
// command does) whose variants are in the archive.
//
//   build/bin/phrase_scale_bench --hours=100 --bases=200
//
// Prints the build time, the memory of the rows and index (the process's
// RSS before and after), and the query times (mean, max) and how often the
// first match is a variant of the window's own base.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/pose_track.h"
#include "kinesphere/read.h"
#include "kinesphere/take.h"
#include "search/phrase_match.h"
#include "search/phrase_rows.h"
#include "synth/synth.h"

namespace kinesphere {
namespace {

using internal::kPhraseFrameBits;

double Now() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double RssMb() {
  FILE* f = std::fopen("/proc/self/statm", "r");
  long pages = 0, resident = 0;
  if (f) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return resident * 4096.0 / 1e6;
}

// A base take's rows (kDescriptorDim floats each).
std::vector<float> BaseRows(std::uint32_t seed) {
  synth::SynthOptions o;
  o.dance = true;
  o.seed = seed;
  o.fps = 30;
  o.frames = 60 * 30;
  Result<Motion> m =
      ReadMotionFromBuffer("/bench/base.bvh", synth::SynthesizeBvh(o));
  if (!m.ok()) return {};
  Result<SkeletonMap> map = MapSkeleton(m->point_names);
  if (!map.ok()) return {};
  return TrackRows(MakePoseTrack(*m, *map));
}

// Rows of `base` played at `tempo` (rows of the copy per row of the base)
// from row `start`, `n` rows, with noise.
void Variant(const std::vector<float>& base, double tempo, double start,
             std::size_t n, std::mt19937& rng, std::vector<float>* out) {
  const std::size_t d = kDescriptorDim;
  const std::size_t rows = base.size() / d;
  std::normal_distribution<float> noise(0.f, 0.01f);
  for (std::size_t k = 0; k < n; ++k) {
    double at = start + k / tempo;
    at = std::fmod(at, static_cast<double>(rows - 1));
    const std::size_t i = static_cast<std::size_t>(at);
    const double f = at - i;
    for (std::size_t c = 0; c < d; ++c)
      out->push_back(static_cast<float>((1 - f) * base[i * d + c] +
                                        f * base[(i + 1) * d + c]) +
                     noise(rng));
  }
}

int Run(double hours, int bases, int queries) {
  const std::size_t d = kDescriptorDim;
  const std::size_t per_take = 600;  // 60 s at 10 fps
  const std::size_t takes =
      static_cast<std::size_t>(std::ceil(hours * 36000 / per_take));
  std::printf("archive: %.1f h, %zu takes of %zu rows (%zu rows), %d bases\n",
              hours, takes, per_take, takes * per_take, bases);
  double t0 = Now();
  std::vector<std::vector<float>> base;
  for (int b = 0; b < bases; ++b) base.push_back(BaseRows(100 + b));
  std::printf("bases described: %.1f s\n", Now() - t0);
  const double rss0 = RssMb();
  t0 = Now();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> tempo(0.7, 1.4), start(0, 500);
  std::vector<float> values;
  values.reserve(takes * per_take * d);
  std::vector<std::int64_t> ids;
  ids.reserve(takes * per_take);
  std::vector<int> base_of(takes + 1, 0);
  internal::PhraseRows rows;
  for (std::size_t t = 0; t < takes; ++t) {
    const int b = static_cast<int>(t % bases);
    base_of[t + 1] = b;
    const std::size_t from = values.size() / d;
    Variant(base[b], tempo(rng), start(rng), per_take, rng, &values);
    const std::size_t n = values.size() / d - from;
    for (std::size_t r = 0; r < n; ++r)
      ids.push_back((static_cast<std::int64_t>(t + 1) << kPhraseFrameBits) |
                    static_cast<std::int64_t>(3 * r));
    rows.means[static_cast<std::int64_t>(t + 1)] =
        RowsMean(values.data() + from * d, n);
  }
  std::printf("rows made: %.1f s, RSS %.0f MB (+%.0f)\n", Now() - t0, RssMb(),
              RssMb() - rss0);
  t0 = Now();
  Result<PoseIndex> built =
      PoseIndex::Build(std::move(values), std::move(ids), kDescriptorDim);
  if (!built.ok()) {
    std::fprintf(stderr, "%s\n", built.status().message().c_str());
    return 1;
  }
  rows.index = std::move(built).value();
  rows.takes = takes;
  std::printf("index built: %.1f s, RSS %.0f MB (+%.0f over the bases)\n",
              Now() - t0, RssMb(), RssMb() - rss0);
  // The command's source reads the catalog only for means it lacks: none.
  Result<std::unique_ptr<Catalog>> none =
      Catalog::Open("/tmp/phrase_scale_bench_unused.db", true);
  if (!none.ok()) return 1;
  internal::IndexedPhraseSource source(rows, **none);
  std::uniform_int_distribution<int> pick(0, bases - 1);
  std::uniform_int_distribution<std::size_t> at(10, 500);
  double total = 0, worst = 0;
  int right = 0;
  for (int q = 0; q < queries; ++q) {
    const int b = pick(rng);
    const std::size_t from = at(rng);
    const float* window = base[b].data() + from * d;
    std::vector<internal::PhraseHit> hits;
    const double s = Now();
    Status st = internal::MatchPhrase(window, 40, source,
                                      internal::PhraseScope{}, &hits);
    const double took = Now() - s;
    if (!st.ok()) {
      std::fprintf(stderr, "%s\n", st.message().c_str());
      return 1;
    }
    total += took;
    worst = std::max(worst, took);
    right += !hits.empty() && base_of[hits[0].take] == b;
  }
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  std::printf(
      "%d queries of 4 s: mean %.0f ms, max %.0f ms; first match a variant "
      "of the window's take: %d/%d; peak RSS %.0f MB\n",
      queries, 1000 * total / queries, 1000 * worst, right, queries,
      ru.ru_maxrss / 1024.0);
  return 0;
}

}  // namespace
}  // namespace kinesphere

int main(int argc, char** argv) {
  double hours = 100;
  int bases = 200, queries = 30;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--hours=", 8) == 0)
      hours = std::atof(argv[i] + 8);
    else if (std::strncmp(argv[i], "--bases=", 8) == 0)
      bases = std::atoi(argv[i] + 8);
    else if (std::strncmp(argv[i], "--queries=", 10) == 0)
      queries = std::atoi(argv[i] + 10);
    else {
      std::fprintf(stderr,
                   "usage: phrase_scale_bench [--hours=100] [--bases=200] "
                   "[--queries=30]\n");
      return 2;
    }
  }
  if (hours <= 0 || bases < 1 || queries < 1) return 2;
  return kinesphere::Run(hours, bases, queries);
}
