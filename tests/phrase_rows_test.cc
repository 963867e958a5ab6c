// Phrase search's rows (src/search/phrase_rows.cc): the k-NN index over
// every take's rows finds the takes an exact scan finds (fixed seeds), its
// file is saved once and used while the catalog's state lasts, and a
// PoseIndexCache makes it once per state.
#include "search/phrase_rows.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <set>
#include <sstream>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/ingest.h"
#include "kinesphere/pose_index_cache.h"
#include "search/index_cache.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

namespace fs = std::filesystem;
using ::kinesphere::testing::TempDir;

// `takes` random walks of `rows` rows each (dim kDescriptorDim), as
// ArchiveRows and as PhraseRows over the same values (take t is
// performance t + 1, row r at frame 6 r).
struct Walks {
  ArchiveRows archive;
  PhraseRows indexed;
  Walks(std::size_t takes, std::size_t rows, PoseIndexOptions::Kind kind,
        unsigned seed) {
    // Like real rows, of low intrinsic dimension: a walk in 8 dimensions
    // seen through a fixed 153 x 8 matrix, plus a little noise.
    constexpr int kLatent = 8;
    std::mt19937 rng(seed);
    std::normal_distribution<float> step(0.f, 0.08f), basis(0.f, 0.3f),
        noise(0.f, 0.01f);
    std::vector<float> a(kDescriptorDim * kLatent);
    for (float& v : a) v = basis(rng);
    archive.dim_ = kDescriptorDim;
    archive.first.push_back(0);
    std::vector<std::int64_t> ids;
    std::vector<float> x(kDescriptorDim);
    for (std::size_t t = 0; t < takes; ++t) {
      std::vector<float> z(kLatent);
      for (float& v : z) v = step(rng) * 10;
      for (std::size_t r = 0; r < rows; ++r) {
        for (float& v : z) v += step(rng);
        for (int i = 0; i < kDescriptorDim; ++i) {
          x[i] = noise(rng);
          for (int k = 0; k < kLatent; ++k) x[i] += a[i * kLatent + k] * z[k];
        }
        archive.values.insert(archive.values.end(), x.begin(), x.end());
        ids.push_back((static_cast<std::int64_t>(t + 1) << kPhraseFrameBits) |
                      static_cast<std::int64_t>(6 * r));
      }
      archive.first.push_back(archive.values.size() / kDescriptorDim);
    }
    archive.means.assign(takes * kDescriptorDim, 0.f);
    PoseIndexOptions o;
    o.kind = kind;
    Result<PoseIndex> built =
        PoseIndex::Build(archive.values, ids, kDescriptorDim, o);
    EXPECT_TRUE(built.ok()) << built.status().message();
    indexed.index = std::move(built).value();
    indexed.exact = kind == PoseIndexOptions::Kind::kExact;
    for (std::size_t t = 0; t < takes; ++t)
      indexed.means[static_cast<std::int64_t>(t + 1)] =
          std::vector<float>(kDescriptorDim, 0.f);
  }
};

// Takes of `near` as performance ids.
std::set<std::size_t> Takes(const std::vector<NearRow>& near, bool ids) {
  std::set<std::size_t> s;
  for (const NearRow& n : near)
    if (n.primary) s.insert(ids ? n.take : n.take + 1);
  return s;
}

TEST(PhraseRows, TheIndexFindsTheTakesAnExactScanFinds) {
  for (auto kind :
       {PoseIndexOptions::Kind::kExact, PoseIndexOptions::Kind::kKdForest}) {
    Walks w(60, 150, kind, 7);
    TempDir dir;
    Result<std::unique_ptr<Catalog>> cat =
        Catalog::Open(dir.file("unused.db"), true);
    ASSERT_TRUE(cat.ok());
    IndexedPhraseSource source(w.indexed, **cat);
    PhraseScope scope;
    scope.separation = 40;
    std::mt19937 rng(11);
    std::uniform_int_distribution<std::size_t> pick(0, 60 * 150 - 1);
    std::size_t found = 0, asked = 0;
    for (int q = 0; q < 50; ++q) {
      const float* x = w.archive.row(pick(rng));
      std::vector<NearRow> exact, approx;
      ASSERT_TRUE(w.archive.NearestTakes(x, 10, scope, &exact).ok());
      ASSERT_TRUE(source.NearestTakes(x, 10, scope, &approx).ok());
      const std::set<std::size_t> want = Takes(exact, false);
      const std::set<std::size_t> got = Takes(approx, true);
      for (std::size_t t : want) found += got.count(t);
      asked += want.size();
      if (kind == PoseIndexOptions::Kind::kExact) {
        EXPECT_EQ(got, want);
        // The nearest rows themselves, with their distances.
        for (std::size_t i = 0; i < exact.size(); ++i)
          if (exact[i].primary) {
            auto a = std::find_if(approx.begin(), approx.end(), [&](auto& n) {
              return n.primary && n.take == exact[i].take + 1;
            });
            ASSERT_NE(a, approx.end());
            EXPECT_EQ(a->row, exact[i].row);
            EXPECT_NEAR(a->squared, exact[i].squared, 1e-3);
          }
      }
    }
    // Recall of the ten nearest takes (the forest is approximate).
    EXPECT_GE(static_cast<double>(found) / asked, 0.9) << int(kind);
  }
}

TEST(PhraseRows, AWindowIsFoundAlikeByTheIndexAndTheScan) {
  Walks w(40, 200, PoseIndexOptions::Kind::kKdForest, 3);
  TempDir dir;
  Result<std::unique_ptr<Catalog>> cat =
      Catalog::Open(dir.file("unused.db"), true);
  ASSERT_TRUE(cat.ok());
  IndexedPhraseSource source(w.indexed, **cat);
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::size_t> take(0, 39), at(0, 150);
  for (int q = 0; q < 10; ++q) {
    const std::size_t t = take(rng), r = at(rng);
    const float* window = w.archive.row(w.archive.first[t] + r);
    std::vector<PhraseHit> exact, approx;
    ASSERT_TRUE(MatchPhrase(window, 40, w.archive, PhraseScope{}, &exact).ok());
    ASSERT_TRUE(MatchPhrase(window, 40, source, PhraseScope{}, &approx).ok());
    ASSERT_FALSE(exact.empty());
    ASSERT_FALSE(approx.empty());
    EXPECT_EQ(exact[0].take, t);
    EXPECT_EQ(approx[0].take, t + 1);
    EXPECT_EQ(approx[0].raw.first, exact[0].raw.first);
    EXPECT_NEAR(approx[0].score, exact[0].score, 1e-4);
    Result<int> frame = source.RowFrame(t + 1, approx[0].raw.first);
    ASSERT_TRUE(frame.ok());
    EXPECT_EQ(*frame, static_cast<int>(6 * r));
  }
}

// A catalog of a few generated dances.
std::string SmallCatalog(const TempDir& dir) {
  fs::create_directory(dir.path() / "takes");
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    synth::SynthOptions o;
    o.dance = true;
    o.seed = seed;
    o.frames = 600;
    o.fps = 60;
    testing::WriteFile(dir.file("takes/d" + std::to_string(seed) + ".bvh"),
                       synth::SynthesizeBvh(o));
  }
  IngestOptions io;
  io.db_path = dir.file("k.db");
  io.paths = {dir.file("takes")};
  io.jobs = 1;
  Result<IngestReport> r = Ingest(io);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return io.db_path;
}

TEST(PhraseRows, TheFileIsSavedOnceAndUsedForItsState) {
  TempDir dir;
  const std::string db = SmallCatalog(dir);
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(db, false);
  ASSERT_TRUE(cat.ok());
  std::ostringstream notes;
  Result<std::shared_ptr<const PhraseRows>> first =
      OpenPhraseRows(db, **cat, false, 0, &notes, true, true);
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_TRUE((*first)->rebuilt);
  EXPECT_EQ((*first)->takes, 4u);
  EXPECT_EQ((*first)->index.size(), 4u * 100);  // 10 s at 10 fps each
  EXPECT_TRUE(fs::exists(PhraseIndexPath(db)));
  EXPECT_NE(notes.str().find("phrase index built: 400 rows of 4 takes"),
            std::string::npos)
      << notes.str();
  Result<std::shared_ptr<const PhraseRows>> again =
      OpenPhraseRows(db, **cat, false, 0, &notes, true, true);
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE((*again)->rebuilt);
  EXPECT_TRUE((*again)->lazily_checked);
  EXPECT_EQ((*again)->index.fingerprint(), (*first)->index.fingerprint());
  // Small archives are scanned: no file.
  Result<std::shared_ptr<const PhraseRows>> scan =
      OpenPhraseRows(db, **cat, false, 8000, &notes, true, false);
  ASSERT_TRUE(scan.ok());
  EXPECT_TRUE((*scan)->exact);
  EXPECT_EQ((*scan)->index.size(), 400u);
}

TEST(PhraseRows, ACacheMakesTheRowsOncePerState) {
  TempDir dir;
  const std::string db = SmallCatalog(dir);
  Result<std::unique_ptr<Catalog>> cat = Catalog::Open(db, false);
  ASSERT_TRUE(cat.ok());
  PoseIndexCache cache;
  Result<std::shared_ptr<const PhraseRows>> a =
      PhraseRowsOf(db, **cat, false, 0, nullptr, &cache);
  Result<std::shared_ptr<const PhraseRows>> b =
      PhraseRowsOf(db, **cat, false, 0, nullptr, &cache);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->get(), b->get());
  EXPECT_EQ(cache.made(), 1);
  // Kept in memory: the means too, and nothing saved.
  EXPECT_EQ((*a)->means.size(), 4u);
  EXPECT_FALSE(fs::exists(PhraseIndexPath(db)));
}

}  // namespace
}  // namespace kinesphere::internal
