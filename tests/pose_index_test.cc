// PoseIndex: accuracy against brute force, persistence and its failure modes.
#include "kinesphere/pose_index.h"

#include <sys/stat.h>
#include <xxhash.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "search/distance.h"
#include "test_support.h"

namespace kinesphere {
namespace {

constexpr int kDim = 51;

// Clustered Gaussian data: `clusters` centres in [-0.2, 0.2]^D (always the
// same centres, seed 42), points with sigma 0.02 around them (descriptor-like
// scale) drawn with `seed`, so queries and data share the clusters.
std::vector<float> Clustered(std::size_t n, int dim, unsigned seed,
                             int clusters = 200) {
  std::mt19937 crng(42);
  std::uniform_real_distribution<float> centre(-0.2f, 0.2f);
  std::vector<float> centres(static_cast<std::size_t>(clusters) * dim);
  for (float& c : centres) c = centre(crng);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0, 0.02f);
  std::uniform_int_distribution<int> pick(0, clusters - 1);
  std::vector<float> out(n * dim);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = pick(rng);
    for (int a = 0; a < dim; ++a)
      out[i * dim + a] =
          centres[static_cast<std::size_t>(c) * dim + a] + noise(rng);
  }
  return out;
}

std::vector<std::int64_t> Ids(std::size_t n) {
  std::vector<std::int64_t> ids(n);
  for (std::size_t i = 0; i < n; ++i)
    ids[i] = 1000 + 7 * static_cast<std::int64_t>(i);
  return ids;
}

std::vector<float> Row(const std::vector<float>& data, std::size_t i) {
  return std::vector<float>(data.begin() + i * kDim,
                            data.begin() + (i + 1) * kDim);
}

// A saved-and-loaded index answers exactly as the one it was saved from.
void ExpectSameAnswers(const PoseIndex& a, const PoseIndex& b,
                       const std::vector<float>& queries) {
  for (std::size_t q = 0; q < queries.size() / kDim; ++q) {
    auto ra = a.Search(Row(queries, q), 10);
    auto rb = b.Search(Row(queries, q), 10);
    ASSERT_TRUE(ra.ok() && rb.ok());
    ASSERT_EQ(ra->size(), rb->size());
    for (std::size_t r = 0; r < ra->size(); ++r) {
      EXPECT_EQ((*ra)[r].id, (*rb)[r].id) << "query " << q << " rank " << r;
      EXPECT_EQ((*ra)[r].distance, (*rb)[r].distance);
    }
  }
}

double Recall(const PoseIndex& index, const std::vector<float>& queries, int k,
              int checks = 0) {
  const std::size_t nq = queries.size() / kDim;
  double hit = 0;
  for (std::size_t q = 0; q < nq; ++q) {
    const std::vector<float> query = Row(queries, q);
    auto approx = index.Search(query, k, checks);
    auto exact = index.SearchExact(query, k);
    EXPECT_TRUE(approx.ok() && exact.ok());
    std::set<std::int64_t> truth;
    for (const auto& nb : *exact) truth.insert(nb.id);
    for (const auto& nb : *approx) hit += truth.count(nb.id);
  }
  return hit / (static_cast<double>(nq) * k);
}

TEST(PoseIndex, KdForestRecallAgainstBruteForce) {
  const std::size_t n = 20000;
  Result<PoseIndex> index =
      PoseIndex::Build(Clustered(n, kDim, 1), Ids(n), kDim);
  ASSERT_TRUE(index.ok()) << index.status().message();
  EXPECT_EQ(index->size(), n);
  EXPECT_EQ(index->dim(), kDim);
  const std::vector<float> queries = Clustered(200, kDim, 2);
  const double recall = Recall(*index, queries, 10);  // default checks
  EXPECT_GT(recall, 0.9) << recall;
  const double more = Recall(*index, queries, 10, 2048);
  EXPECT_GT(more, 0.97) << more;
}

TEST(PoseIndex, KMeansRecallAgainstBruteForce) {
  const std::size_t n = 20000;
  PoseIndexOptions o;
  o.kind = PoseIndexOptions::Kind::kKMeans;
  Result<PoseIndex> index =
      PoseIndex::Build(Clustered(n, kDim, 3), Ids(n), kDim, o);
  ASSERT_TRUE(index.ok()) << index.status().message();
  const double recall = Recall(*index, Clustered(200, kDim, 4), 10, 1024);
  EXPECT_GT(recall, 0.9) << recall;
}

TEST(PoseIndex, DistancesArePlainL2AndSorted) {
  const std::size_t n = 3000;
  const std::vector<float> data = Clustered(n, kDim, 5);
  Result<PoseIndex> index = PoseIndex::Build(data, Ids(n), kDim);
  ASSERT_TRUE(index.ok());
  const std::vector<float> q = Clustered(1, kDim, 6);
  auto res = index->Search(q, 10);
  ASSERT_TRUE(res.ok());
  ASSERT_EQ(res->size(), 10u);
  for (std::size_t r = 0; r < res->size(); ++r) {
    const std::size_t row = static_cast<std::size_t>(((*res)[r].id - 1000) / 7);
    double s = 0;
    for (int a = 0; a < kDim; ++a) {
      const double d = data[row * kDim + a] - q[a];
      s += d * d;
    }
    EXPECT_NEAR((*res)[r].distance, std::sqrt(s), 1e-4);
    if (r) EXPECT_LE((*res)[r - 1].distance, (*res)[r].distance);
  }
  // A point of the dataset finds itself at distance 0.
  auto self = index->Search(Row(data, 17), 1);
  ASSERT_TRUE(self.ok());
  EXPECT_EQ((*self)[0].id, 1000 + 7 * 17);
  EXPECT_NEAR((*self)[0].distance, 0, 1e-6);
}

TEST(PoseIndex, ExactKindMatchesBruteForce) {
  const std::size_t n = 2000;
  PoseIndexOptions o;
  o.kind = PoseIndexOptions::Kind::kExact;
  Result<PoseIndex> index =
      PoseIndex::Build(Clustered(n, kDim, 7), Ids(n), kDim, o);
  ASSERT_TRUE(index.ok());
  EXPECT_DOUBLE_EQ(Recall(*index, Clustered(20, kDim, 8), 10), 1.0);
  // k larger than N returns N neighbors.
  Result<PoseIndex> small =
      PoseIndex::Build(Clustered(5, kDim, 9), Ids(5), kDim);
  ASSERT_TRUE(small.ok());
  auto res = small->Search(Clustered(1, kDim, 10), 10);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(res->size(), 5u);
}

TEST(PoseIndex, SaveLoadRoundTrip) {
  testing::TempDir tmp;
  const std::string path = tmp.file("poses.idx");
  for (auto kind :
       {PoseIndexOptions::Kind::kKdForest, PoseIndexOptions::Kind::kKMeans,
        PoseIndexOptions::Kind::kExact}) {
    const std::size_t n = 5000;
    const std::vector<float> data = Clustered(n, kDim, 11);
    PoseIndexOptions o;
    o.kind = kind;
    Result<PoseIndex> built = PoseIndex::Build(data, Ids(n), kDim, o);
    ASSERT_TRUE(built.ok());
    if (kind == PoseIndexOptions::Kind::kKMeans) {
      // Not saved: FLANN's k-means format could not be checked on reading.
      EXPECT_EQ(built->Save(path).code(), Status::Code::kUnsupported);
      continue;
    }
    ASSERT_TRUE(built->Save(path).ok());
    Result<PoseIndex> loaded = PoseIndex::Load(path, data, Ids(n), kDim);
    ASSERT_TRUE(loaded.ok()) << loaded.status().message();
    EXPECT_EQ(loaded->options().kind, kind);
    EXPECT_EQ(loaded->fingerprint(), built->fingerprint());
    ExpectSameAnswers(*built, *loaded, Clustered(50, kDim, 12));
  }
}

TEST(PoseIndex, FingerprintMismatchIsAnError) {
  testing::TempDir tmp;
  const std::string path = tmp.file("poses.idx");
  const std::size_t n = 3000;
  std::vector<float> data = Clustered(n, kDim, 13);
  Result<PoseIndex> built = PoseIndex::Build(data, Ids(n), kDim);
  ASSERT_TRUE(built.ok());
  ASSERT_TRUE(built->Save(path).ok());

  std::vector<float> changed = data;
  changed[1234] += 0.001f;
  Result<PoseIndex> a = PoseIndex::Load(path, changed, Ids(n), kDim);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(a.status().message().find(path), std::string::npos);
  EXPECT_NE(a.status().message().find("fingerprint"), std::string::npos);

  std::vector<std::int64_t> other_ids = Ids(n);
  std::swap(other_ids[0], other_ids[1]);
  EXPECT_FALSE(PoseIndex::Load(path, data, other_ids, kDim).ok());

  // Same dimension, different N (FLANN itself would std::terminate or
  // return garbage here).
  std::vector<float> fewer(data.begin(), data.end() - kDim);
  Result<PoseIndex> b = PoseIndex::Load(path, fewer, Ids(n - 1), kDim);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("rebuild"), std::string::npos);
  // Different shape.
  Result<PoseIndex> c = PoseIndex::Load(path, data, Ids(n * kDim / 17), 17);
  EXPECT_FALSE(c.ok());
}

TEST(PoseIndex, CorruptOrTruncatedFileNamesTheFile) {
  testing::TempDir tmp;
  const std::string path = tmp.file("poses.idx");
  const std::size_t n = 3000;
  const std::vector<float> data = Clustered(n, kDim, 14);
  Result<PoseIndex> built = PoseIndex::Build(data, Ids(n), kDim);
  ASSERT_TRUE(built.ok());
  ASSERT_TRUE(built->Save(path).ok());
  const std::string bytes = testing::ReadFile(path);
  ASSERT_GT(bytes.size(), 1000u);

  auto expect_corrupt = [&](const std::string& content, const char* what) {
    testing::WriteFile(path, content);
    Result<PoseIndex> r = PoseIndex::Load(path, data, Ids(n), kDim);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_EQ(r.status().code(), Status::Code::kCorrupt) << what;
    EXPECT_NE(r.status().message().find(path), std::string::npos)
        << what << ": " << r.status().message();
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x5a;
  expect_corrupt(flipped, "flipped payload byte");
  expect_corrupt(bytes.substr(0, bytes.size() - 100), "truncated payload");
  expect_corrupt(bytes.substr(0, 30), "truncated header");
  expect_corrupt("", "empty file");
  std::string magic = bytes;
  magic[0] = 'X';
  expect_corrupt(magic, "bad magic");
  expect_corrupt(bytes + "trailing", "trailing bytes");

  Result<PoseIndex> missing =
      PoseIndex::Load(tmp.file("nope.idx"), data, Ids(n), kDim);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), Status::Code::kNotFound);
  EXPECT_NE(missing.status().message().find("nope.idx"), std::string::npos);

  Status unwritable = built->Save(tmp.file("no/such/dir/poses.idx"));
  EXPECT_FALSE(unwritable.ok());
  EXPECT_EQ(unwritable.code(), Status::Code::kIOError);
}

TEST(PoseIndex, LoadStandaloneReadsTheStoredDatasetAndChecksTheTag) {
  testing::TempDir tmp;
  const std::string path = tmp.file("poses.idx");
  const std::size_t n = 4000;
  const std::vector<float> data = Clustered(n, kDim, 21);
  std::vector<std::int64_t> ids = Ids(n);
  for (std::int64_t& id : ids) id = 3 * id + 7;
  Result<PoseIndex> built = PoseIndex::Build(data, ids, kDim);
  ASSERT_TRUE(built.ok());
  ASSERT_TRUE(built->Save(path, 0xfeedULL).ok());

  Result<PoseIndex> loaded = PoseIndex::LoadStandalone(path, 0xfeedULL);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded->size(), n);
  EXPECT_EQ(loaded->dim(), kDim);
  EXPECT_TRUE(loaded->mapped());
  EXPECT_TRUE(loaded->Verify().ok());
  EXPECT_EQ(std::vector<float>(loaded->descriptors(),
                               loaded->descriptors() + n * kDim),
            data);
  EXPECT_EQ(std::vector<std::int64_t>(loaded->ids(), loaded->ids() + n), ids);
  EXPECT_EQ(loaded->fingerprint(), built->fingerprint());
  ExpectSameAnswers(*built, *loaded, Clustered(30, kDim, 22));
  // The same file still loads against the caller's copy of the dataset.
  EXPECT_TRUE(PoseIndex::Load(path, data, ids, kDim).ok());

  Result<PoseIndex> other = PoseIndex::LoadStandalone(path, 0xbeefULL);
  ASSERT_FALSE(other.ok());
  EXPECT_EQ(other.status().code(), Status::Code::kInvalidArgument);
  EXPECT_NE(other.status().message().find(path), std::string::npos);

  // One flipped byte in the header or the block table: refused at load.
  const std::string bytes = testing::ReadFile(path);
  for (std::size_t at : {std::size_t{20}, std::size_t{200}, bytes.size() - 3}) {
    std::string flipped = bytes;
    flipped[at] ^= 0x10;
    testing::WriteFile(path, flipped);
    Result<PoseIndex> r = PoseIndex::LoadStandalone(path, 0xfeedULL);
    ASSERT_FALSE(r.ok()) << "byte " << at;
    EXPECT_EQ(r.status().code(), Status::Code::kCorrupt) << "byte " << at;
    EXPECT_NE(r.status().message().find(path), std::string::npos);
  }
  // In the stored ids or descriptors: found when read, never used.
  for (std::size_t at : {std::size_t{4096}, std::size_t{4096 + 8 * n + 5}}) {
    std::string flipped = bytes;
    flipped[at] ^= 0x10;
    testing::WriteFile(path, flipped);
    Result<PoseIndex> r = PoseIndex::LoadStandalone(path, 0xfeedULL);
    ASSERT_TRUE(r.ok()) << "byte " << at << ": " << r.status().message();
    EXPECT_EQ(r->Verify().code(), Status::Code::kCorrupt) << "byte " << at;
    Result<std::vector<PoseNeighbor>> all =
        r->SearchExact(Row(data, 0), 3);  // reads every row
    ASSERT_FALSE(all.ok()) << "byte " << at;
    EXPECT_EQ(all.status().code(), Status::Code::kCorrupt);
    EXPECT_EQ(r->Save(tmp.file("copy.idx")).code(), Status::Code::kCorrupt);
  }
  // A file of format version 1 (before the dataset was stored), or 3 (the
  // forest in FLANN's serialisation), is refused as such, so the caller
  // rebuilds it.
  std::string v1 = bytes;
  v1[8] = 1;
  testing::WriteFile(path, v1);
  Result<PoseIndex> old = PoseIndex::LoadStandalone(path, 0xfeedULL);
  ASSERT_FALSE(old.ok());
  EXPECT_EQ(old.status().code(), Status::Code::kUnsupported);
  EXPECT_NE(old.status().message().find("version 1"), std::string::npos);
  v1[8] = 3;
  testing::WriteFile(path, v1);
  old = PoseIndex::LoadStandalone(path, 0xfeedULL);
  ASSERT_FALSE(old.ok());
  EXPECT_EQ(old.status().code(), Status::Code::kUnsupported);
  EXPECT_NE(old.status().message().find("version 3"), std::string::npos);
}

// A take's rows by its key-frame id range (similar and pose read the rows
// of candidates from a mapped file this way): the range, checked blocks,
// and ids that do not ascend refused.
TEST(PoseIndex, RowsWithIdsFindsARangeAndChecksItsBlocks) {
  testing::TempDir tmp;
  const std::string path = tmp.file("poses.idx");
  const std::size_t n = 4000;
  const std::vector<float> data = Clustered(n, kDim, 31);
  const std::vector<std::int64_t> ids = Ids(n);  // 1000 + 7 i
  Result<PoseIndex> built = PoseIndex::Build(data, ids, kDim);
  ASSERT_TRUE(built.ok());
  using Range = std::pair<std::size_t, std::size_t>;
  const auto rows = [](const PoseIndex& index, std::int64_t a, std::int64_t b) {
    Result<Range> r = index.RowsWithIds(a, b);
    EXPECT_TRUE(r.ok()) << r.status().message();
    return r.ok() ? *r : Range{999999, 999999};
  };
  EXPECT_EQ(rows(*built, 1000 + 7 * 100, 1000 + 7 * 199), Range(100, 200));
  EXPECT_EQ(rows(*built, 1003, 1010), Range(1, 2));
  EXPECT_EQ(rows(*built, 1, 999).first, rows(*built, 1, 999).second);
  EXPECT_EQ(rows(*built, 1000 + 7 * 3999, 1 << 30), Range(3999, 4000));
  ASSERT_TRUE(built->Save(path, 5).ok());
  {
    Result<PoseIndex> loaded = PoseIndex::LoadStandalone(path, 5);
    ASSERT_TRUE(loaded.ok()) << loaded.status().message();
    EXPECT_EQ(rows(*loaded, 1000 + 7 * 100, 1000 + 7 * 199), Range(100, 200));
  }
  // One flipped byte in row 150's descriptor: the range holding it is
  // Corrupt, another range is read.
  std::string bytes = testing::ReadFile(path);
  bytes[4096 + 8 * n + 150 * kDim * sizeof(float) + 5] ^= 0x10;
  testing::WriteFile(path, bytes);
  Result<PoseIndex> flipped = PoseIndex::LoadStandalone(path, 5);
  ASSERT_TRUE(flipped.ok()) << flipped.status().message();
  Result<Range> bad = flipped->RowsWithIds(1000 + 7 * 100, 1000 + 7 * 199);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), Status::Code::kCorrupt);
  EXPECT_EQ(rows(*flipped, 1000 + 7 * 3000, 1000 + 7 * 3099),
            Range(3000, 3100));
  // Ids that do not ascend: Unsupported (the caller reads the catalog).
  std::vector<std::int64_t> down(ids.rbegin(), ids.rend());
  Result<PoseIndex> reversed = PoseIndex::Build(data, down, kDim);
  ASSERT_TRUE(reversed.ok());
  EXPECT_EQ(reversed->RowsWithIds(1000, 2000).status().code(),
            Status::Code::kUnsupported);
}

TEST(PoseIndex, EmptyIndex) {
  PoseIndex none;
  EXPECT_EQ(none.size(), 0u);
  auto r0 = none.Search(std::vector<float>(kDim, 0), 5);
  ASSERT_TRUE(r0.ok());
  EXPECT_TRUE(r0->empty());

  Result<PoseIndex> empty = PoseIndex::Build({}, {}, kDim);
  ASSERT_TRUE(empty.ok()) << empty.status().message();
  auto r1 = empty->Search(std::vector<float>(kDim, 0), 5);
  ASSERT_TRUE(r1.ok());
  EXPECT_TRUE(r1->empty());
  testing::TempDir tmp;
  const std::string path = tmp.file("empty.idx");
  ASSERT_TRUE(empty->Save(path).ok());
  Result<PoseIndex> loaded = PoseIndex::Load(path, {}, {}, kDim);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  EXPECT_EQ(loaded->size(), 0u);
}

TEST(PoseIndex, BadInputIsAnError) {
  EXPECT_FALSE(PoseIndex::Build(std::vector<float>(10), Ids(1), kDim).ok());
  EXPECT_FALSE(PoseIndex::Build({}, {}, 0).ok());
  std::vector<float> nan = Clustered(300, kDim, 15);
  nan[kDim * 3 + 2] = std::nanf("");
  Result<PoseIndex> r = PoseIndex::Build(nan, Ids(300), kDim);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("row 3"), std::string::npos);

  Result<PoseIndex> index =
      PoseIndex::Build(Clustered(500, kDim, 16), Ids(500), kDim);
  ASSERT_TRUE(index.ok());
  EXPECT_FALSE(index->Search(std::vector<float>(kDim - 1), 5).ok());
  EXPECT_FALSE(index->Search(std::vector<float>(kDim), 0).ok());
  EXPECT_FALSE(index->SearchExact(std::vector<float>(kDim + 1), 5).ok());
}

}  // namespace
}  // namespace kinesphere

namespace kinesphere {
namespace {

constexpr std::size_t kHeader = 4096;  // the header
constexpr std::size_t kBlock = 1024;   // the checksummed blocks

std::uint64_t U64At(const std::string& b, std::size_t at) {
  std::uint64_t v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}

// A saved file with every checksum fixed up after a change, as a forger
// would: the block table, its hash and the header's hash.
std::string FixChecksums(std::string bytes) {
  const std::size_t table = U64At(bytes, 96);
  const std::size_t blocks = (table - kHeader + kBlock - 1) / kBlock;
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t at = kHeader + b * kBlock;
    const std::uint64_t h =
        XXH3_64bits(bytes.data() + at, std::min(kBlock, table - at));
    std::memcpy(&bytes[table + 8 * b], &h, 8);
  }
  const std::uint64_t th = XXH3_64bits(bytes.data() + table, blocks * 8);
  std::memcpy(&bytes[104], &th, 8);
  std::string head = bytes.substr(0, kHeader);
  std::memset(&head[120], 0, 8);
  const std::uint64_t hh = XXH3_64bits(head.data(), kHeader);
  std::memcpy(&bytes[120], &hh, 8);
  return bytes;
}

// Regression (issue 9, fault 10), for format 4: mutations of the forest's
// nodes with every checksum fixed up. The file maps (its header is valid);
// each search then either answers with ids of the dataset or says the
// index is corrupt, and Verify refuses any tree that is not a full binary
// tree over the points. Never a crash or a hang. Fixed seed, 400 mutations.
TEST(PoseIndex, ForgedForestNeverCrashes) {
  testing::TempDir tmp;
  const std::string path = tmp.file("poses.idx");
  const std::size_t n = 2000;
  Result<PoseIndex> built =
      PoseIndex::Build(Clustered(n, kDim, 21), Ids(n), kDim);
  ASSERT_TRUE(built.ok());
  ASSERT_TRUE(built->Save(path, 7).ok());
  const std::string good = testing::ReadFile(path);
  const std::size_t nodes_at = U64At(good, 88);
  const std::size_t nodes_end = U64At(good, 96);
  ASSERT_GT(nodes_end, nodes_at);
  std::mt19937 rng(5);
  const std::vector<float> queries = Clustered(5, kDim, 22);
  const std::vector<std::int64_t> ids = Ids(n);
  const std::set<std::int64_t> known(ids.begin(), ids.end());
  int refused = 0, searched = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::string bad = good;
    const int bytes = 1 + static_cast<int>(rng() % 8);
    for (int b = 0; b < bytes; ++b) {
      const std::size_t at = nodes_at + rng() % (nodes_end - nodes_at);
      bad[at] = static_cast<char>(rng() % 256);
    }
    testing::WriteFile(path, FixChecksums(bad));
    Result<PoseIndex> loaded = PoseIndex::LoadStandalone(path, 7);
    ASSERT_TRUE(loaded.ok()) << loaded.status().message();
    for (std::size_t q = 0; q < 5; ++q) {
      Result<std::vector<PoseNeighbor>> nn =
          loaded->Search(Row(queries, q), 10, 64 + 300 * (q % 2));
      if (!nn.ok()) {
        EXPECT_EQ(nn.status().code(), Status::Code::kCorrupt);
        continue;
      }
      ++searched;
      for (const PoseNeighbor& nb : *nn) EXPECT_TRUE(known.count(nb.id));
    }
    if (!loaded->Verify().ok()) ++refused;
  }
  EXPECT_GT(refused, 100);
  EXPECT_GT(searched, 0);
  std::printf("forged forests: %d refused by Verify, %d searches answered\n",
              refused, searched);
}

// Item 4 of issue 13: a truncated file, or one byte flipped anywhere (no
// checksum fixed up), is always found: at load (header, sizes, block
// table) or, for the blocks a load does not read, by Verify and by every
// search that reads them, which otherwise answers as the intact file.
TEST(PoseIndex, TruncatedOrFlippedFileIsAlwaysDetected) {
  testing::TempDir tmp;
  const std::string path = tmp.file("poses.idx");
  const std::size_t n = 3000;
  const std::vector<float> data = Clustered(n, kDim, 31);
  Result<PoseIndex> built = PoseIndex::Build(data, Ids(n), kDim);
  ASSERT_TRUE(built.ok());
  ASSERT_TRUE(built->Save(path, 9).ok());
  const std::string good = testing::ReadFile(path);
  const std::vector<float> queries = Clustered(4, kDim, 32);
  std::vector<std::vector<PoseNeighbor>> want;
  for (std::size_t q = 0; q < 4; ++q)
    want.push_back(*built->Search(Row(queries, q), 10));
  std::mt19937 rng(11);
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t keep = rng() % good.size();
    testing::WriteFile(path, good.substr(0, keep));
    Result<PoseIndex> r = PoseIndex::LoadStandalone(path, 9);
    ASSERT_FALSE(r.ok()) << keep << " bytes";
    EXPECT_EQ(r.status().code(), Status::Code::kCorrupt) << keep << " bytes";
    EXPECT_NE(r.status().message().find(path), std::string::npos);
  }
  int at_load = 0, by_search = 0;
  for (int trial = 0; trial < 300; ++trial) {
    // Half in the header and the block table, half anywhere.
    std::size_t at = rng() % good.size();
    if (trial % 4 == 0) at = rng() % kHeader;
    if (trial % 4 == 1)
      at = U64At(good, 96) + rng() % (good.size() - U64At(good, 96));
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ (1 + rng() % 255));
    testing::WriteFile(path, bad);
    Result<PoseIndex> r = PoseIndex::LoadStandalone(path, 9);
    if (!r.ok()) {
      ++at_load;
      EXPECT_TRUE(r.status().code() == Status::Code::kCorrupt ||
                  r.status().code() == Status::Code::kUnsupported ||
                  r.status().code() == Status::Code::kInvalidArgument)
          << r.status().message();
      continue;
    }
    ASSERT_GE(at, kHeader) << "a flipped header byte loaded";
    for (std::size_t q = 0; q < 4; ++q) {
      Result<std::vector<PoseNeighbor>> nn = r->Search(Row(queries, q), 10);
      if (!nn.ok()) {
        ++by_search;
        EXPECT_EQ(nn.status().code(), Status::Code::kCorrupt);
        continue;
      }
      ASSERT_EQ(nn->size(), want[q].size());
      for (std::size_t i = 0; i < nn->size(); ++i) {
        EXPECT_EQ((*nn)[i].id, want[q][i].id) << "byte " << at;
        EXPECT_EQ((*nn)[i].distance, want[q][i].distance) << "byte " << at;
      }
    }
    EXPECT_EQ(r->Verify().code(), Status::Code::kCorrupt) << "byte " << at;
  }
  EXPECT_GT(at_load, 100);
  EXPECT_GT(by_search, 0);
  std::printf("flipped bytes: %d found at load, %d searches found one\n",
              at_load, by_search);
}

// Regression (issue 9, fault 1): a FIFO at the index path hung the query.
TEST(PoseIndex, AFifoAtTheIndexPathIsRefusedNotWaitedOn) {
  testing::TempDir tmp;
  const std::string path = tmp.file("poses.idx");
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  Result<PoseIndex> loaded = PoseIndex::LoadStandalone(path, 1);
  ASSERT_FALSE(loaded.ok());
  EXPECT_NE(loaded.status().message().find("not a regular file"),
            std::string::npos)
      << loaded.status().message();
}

// The quick float bound (search/searcher.h) never rules out a row the exact
// computations keep, whatever the lane count: rows at, just inside and
// just outside the limit, and far ones.
TEST(PoseIndex, QuickBoundsNeverRuleOutACloseRow) {
  std::mt19937 rng(5);
  std::normal_distribution<float> unit(0, 0.1f);
  std::uniform_real_distribution<double> scale(0.5, 1.5);
  int ruled_out = 0;
  for (int dim : {3, 16, 51, 153}) {
    for (int t = 0; t < 2000; ++t) {
      std::vector<float> a(dim), b(dim);
      for (int i = 0; i < dim; ++i) {
        a[i] = unit(rng);
        b[i] = unit(rng);
      }
      const float seq = PoseIndex::SquaredDistance(a.data(), b.data(), dim);
      double exact = 0;
      for (int i = 0; i < dim; ++i) {
        const double d = static_cast<double>(a[i]) - b[i];
        exact += d * d;
      }
      EXPECT_NEAR(seq, exact, 1e-4 * exact);
      // Limits around the distance, from far below to far above.
      for (double limit :
           {exact * scale(rng), exact, exact * (1 - 1e-7), exact * (1 + 1e-7),
            static_cast<double>(seq), exact * 1e-3, exact * 10}) {
        const bool out =
            internal::SurelyFartherThan(a.data(), b.data(), dim, limit);
        ruled_out += out;
        if (out) {
          EXPECT_GT(exact, limit) << dim << " " << t;
          EXPECT_GT(seq, limit) << dim << " " << t;
        }
        const float* rows[] = {a.data(), b.data(), a.data()};
        std::vector<std::uint32_t> maybe;
        internal::RowsNotSurelyFarther(b.data(), dim, limit, rows, 3, &maybe);
        ASSERT_GE(maybe.size(), 1u);  // b itself, at 0
        EXPECT_EQ(maybe.size() == 1, out);
        internal::BlockRowsNotSurelyFarther(b.data(), dim, limit, a.data(), 1,
                                            &maybe);
        EXPECT_EQ(maybe.empty(), out);
      }
    }
  }
  EXPECT_GT(ruled_out, 1000);  // it does rule out the far ones
}

}  // namespace
}  // namespace kinesphere
