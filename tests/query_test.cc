// Tests of the list and summary answers (src/query/query.cc) in-process:
// what they read from the catalog while an indexer writes it.
#include "kinesphere/query.h"

#include <gtest/gtest.h>

#include <atomic>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/read.h"
#include "synth/synth.h"
#include "test_support.h"
#include "util/content_hash.h"

namespace kinesphere {
namespace {

using ::kinesphere::testing::TempDir;
using nlohmann::json;

// Issue 9, fault 5: while a take was re-indexed, `summary` printed a header
// saying N key-frames and then listed none, or failed with "no performance
// with id 44": its reads were separate snapshots. A writer replaces the
// take over and over; every summary must agree with itself.
TEST(Query, RegressionSummaryIsOneSnapshotWhileTheTakeIsReindexed) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  synth::SynthOptions so;
  so.frames = 240;
  so.fps = 60;
  so.period_frames = 30;
  Result<Motion> m =
      ReadMotionFromBuffer("/archive/take.bvh", synth::SynthesizeBvh(so));
  ASSERT_TRUE(m.ok()) << m.status().message();
  IndexedTake take = BuildTake(*m, TakeOptions{});
  take.performance.path = "/archive/take.bvh";
  take.performance.content_hash = "0123456789abcdef";
  ASSERT_GT(take.keyframes.size(), 2u);
  Result<std::unique_ptr<Catalog>> writer = Catalog::Open(db, true);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  ASSERT_TRUE((*writer)->Put(take).ok());

  std::atomic<bool> stop{false};
  std::atomic<int> puts{0};
  std::thread indexer([&] {
    while (!stop) {
      if (!(*writer)->Put(take).ok()) break;
      ++puts;
    }
  });
  int runs = 0, inconsistent = 0;
  std::string first_problem;
  for (; runs < 400 || puts < 50; ++runs) {
    if (runs > 20000) break;
    SummaryOptions o;
    o.db_path = db;
    o.performance = "take.bvh";
    o.format = OutputFormat::kJson;
    std::ostringstream out;
    Status st = RunSummary(o, out);
    std::string problem;
    if (!st.ok()) {
      problem = st.message();
    } else {
      json j = json::parse(out.str());
      const int said = j["performance"]["selected_keyframes"].get<int>();
      const std::size_t listed = j["keyframes"].size();
      if (said != static_cast<int>(listed) || listed == 0)
        problem = "the header says " + std::to_string(said) +
                  " key-frames, the list has " + std::to_string(listed);
    }
    if (!problem.empty() && inconsistent++ == 0) first_problem = problem;
  }
  stop = true;
  indexer.join();
  EXPECT_GT(puts.load(), 0);
  EXPECT_EQ(inconsistent, 0)
      << inconsistent << " of " << runs
      << " summaries were not one snapshot, e.g.: " << first_problem;
}

// The same for compare: both takes are replaced over and over while they
// are compared; each comparison must see both whole.
TEST(Query, CompareIsOneSnapshotWhileTheTakesAreReindexed) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  std::vector<IndexedTake> takes;
  for (int i = 0; i < 2; ++i) {
    synth::SynthOptions so;
    so.frames = 240;
    so.fps = 60;
    so.period_frames = 30 + 10 * i;
    // compare reads the files themselves too.
    const std::string path = dir.file("take" + std::to_string(i) + ".bvh");
    const std::string bvh = synth::SynthesizeBvh(so);
    testing::WriteFile(path, bvh);
    Result<Motion> m = ReadMotionFromBuffer(path, bvh);
    ASSERT_TRUE(m.ok()) << m.status().message();
    takes.push_back(BuildTake(*m, TakeOptions{}));
    takes.back().performance.path = path;
    takes.back().performance.content_hash = internal::ContentHash(bvh, {});
  }
  Result<std::unique_ptr<Catalog>> writer = Catalog::Open(db, true);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  for (const IndexedTake& t : takes) ASSERT_TRUE((*writer)->Put(t).ok());
  std::atomic<bool> stop{false};
  std::atomic<int> puts{0};
  std::thread indexer([&] {
    for (int i = 0; !stop; ++i) {
      if (!(*writer)->Put(takes[i % 2]).ok()) break;
      ++puts;
    }
  });
  int runs = 0, failed = 0;
  std::string first_problem;
  for (; runs < 200 || puts < 50; ++runs) {
    if (runs > 5000) break;
    CompareQueryOptions o;
    o.db_path = db;
    o.a = "take0.bvh";
    o.b = "take1.bvh";
    std::ostringstream out;
    Status st = RunCompare(o, OutputFormat::kJson, out);
    if (!st.ok() && failed++ == 0) first_problem = st.message();
  }
  stop = true;
  indexer.join();
  EXPECT_GT(puts.load(), 0);
  EXPECT_EQ(failed, 0) << failed << " of " << runs
                       << " comparisons failed, e.g.: " << first_problem;
}

}  // namespace
}  // namespace kinesphere
