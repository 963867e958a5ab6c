// The flat k-d forest (src/search/kd_forest_format.h): the same answers as
// FLANN's own search over the same trees, and checked nodes and blocks.
#include <xxhash.h>

#include <cstdint>
#include <flann/flann.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "search/kd_forest_format.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

constexpr std::size_t kDim = 51;

// Clustered Gaussian data (as in pose_index_test): queries and points
// share the clusters, with duplicates of a few rows (ties in distance).
std::vector<float> Clustered(std::size_t n, unsigned seed) {
  std::mt19937 crng(42);
  std::uniform_real_distribution<float> centre(-0.2f, 0.2f);
  std::vector<float> centres(100 * kDim);
  for (float& c : centres) c = centre(crng);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0, 0.02f);
  std::uniform_int_distribution<int> pick(0, 99);
  std::vector<float> out(n * kDim);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = pick(rng);
    for (std::size_t a = 0; a < kDim; ++a)
      out[i * kDim + a] = centres[c * kDim + a] + noise(rng);
  }
  for (std::size_t i = 0; i + 1 < n; i += 97)  // exact copies
    std::copy(out.begin() + i * kDim, out.begin() + (i + 1) * kDim,
              out.begin() + (i + 1) * kDim);
  return out;
}

KdForestView View(const FlatKdForest& f, const std::vector<float>& data) {
  KdForestView v;
  v.nodes = f.nodes.data();
  v.tree_start = f.tree_start.data();
  v.trees = static_cast<int>(f.tree_start.size()) - 1;
  v.data = data.data();
  v.rows = data.size() / kDim;
  v.dim = kDim;
  return v;
}

// FLANN's answer and ours, for the same trees: identical rows and
// distances, in the same order, for both of FLANN's result sets (k <= 250
// and above) and few or many checks.
TEST(KdForest, SearchIsFlannsSearch) {
  const std::size_t n = 6000;
  std::vector<float> data = Clustered(n, 1);
  flann::Matrix<float> m(data.data(), n, kDim);
  KdForest flann_index(m, flann::KDTreeIndexParams(4));
  flann_index.buildIndex();
  Result<FlatKdForest> flat = FlattenKdForest(flann_index, n, kDim);
  ASSERT_TRUE(flat.ok()) << flat.status().message();
  ASSERT_EQ(flat->tree_start.size(), 5u);
  ASSERT_EQ(flat->nodes.size(), 4 * (2 * n - 1));
  const KdForestView view = View(*flat, data);
  EXPECT_TRUE(CheckKdForest(view).ok());

  std::vector<float> queries = Clustered(40, 2);
  // Some queries that are points of the dataset (distance 0, and ties).
  std::copy(data.begin(), data.begin() + 2 * kDim, queries.begin());
  int compared = 0;
  for (std::size_t k : {1, 10, 100, 300, 700}) {
    for (int checks : {16, 512, 4096}) {
      for (std::size_t q = 0; q < queries.size() / kDim; ++q) {
        const float* query = queries.data() + q * kDim;
        std::vector<std::size_t> idx(k);
        std::vector<float> dist(k);
        flann::Matrix<float> qm(const_cast<float*>(query), 1, kDim);
        flann::Matrix<std::size_t> im(idx.data(), 1, k);
        flann::Matrix<float> dm(dist.data(), 1, k);
        flann::SearchParams params(checks);
        params.cores = 1;
        const int found = flann_index.knnSearch(qm, im, dm, k, params);
        std::vector<std::pair<float, std::size_t>> ours;
        ASSERT_TRUE(SearchKdForest(view, query, k, checks, &ours).ok());
        ASSERT_EQ(ours.size(), static_cast<std::size_t>(found))
            << "k " << k << " checks " << checks << " query " << q;
        for (std::size_t r = 0; r < ours.size(); ++r) {
          EXPECT_EQ(ours[r].second, idx[r]) << "k " << k << " checks " << checks
                                            << " query " << q << " rank " << r;
          EXPECT_EQ(ours[r].first, dist[r]);
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 5 * 3 * 40);
}

// Nodes that are out of range are refused by the walk and by a search that
// reaches them; a node order that is not a tree is refused by the walk.
TEST(KdForest, BadNodesAreCorruptNeverFollowed) {
  const std::size_t n = 500;
  std::vector<float> data = Clustered(n, 3);
  flann::Matrix<float> m(data.data(), n, kDim);
  KdForest flann_index(m, flann::KDTreeIndexParams(2));
  flann_index.buildIndex();
  Result<FlatKdForest> flat = FlattenKdForest(flann_index, n, kDim);
  ASSERT_TRUE(flat.ok());
  const std::vector<float> query(data.begin(), data.begin() + kDim);
  std::vector<std::pair<float, std::size_t>> out;

  // The root of tree 0 splits on a dimension that does not exist.
  FlatKdForest bad = *flat;
  bad.nodes[0].index = static_cast<std::int32_t>(kDim);
  Status walk = CheckKdForest(View(bad, data));
  EXPECT_EQ(walk.code(), Status::Code::kCorrupt);
  EXPECT_NE(walk.message().find("tree 0, node 0"), std::string::npos)
      << walk.message();
  Status s = SearchKdForest(View(bad, data), query.data(), 5, 64, &out);
  EXPECT_EQ(s.code(), Status::Code::kCorrupt) << s.message();

  // A second child before its first, or past the tree.
  for (std::uint32_t right : {1u, static_cast<std::uint32_t>(2 * n - 1)}) {
    bad = *flat;
    bad.nodes[0].right = right;
    EXPECT_EQ(CheckKdForest(View(bad, data)).code(), Status::Code::kCorrupt);
    EXPECT_EQ(SearchKdForest(View(bad, data), query.data(), 5, 64, &out).code(),
              Status::Code::kCorrupt);
  }
  // Every leaf names no point (negative): the search reaches one at once.
  bad = *flat;
  for (KdNode& node : bad.nodes)
    if (node.right == 0) node.index = -3;
  EXPECT_EQ(CheckKdForest(View(bad, data)).code(), Status::Code::kCorrupt);
  EXPECT_EQ(SearchKdForest(View(bad, data), query.data(), 5, 64, &out).code(),
            Status::Code::kCorrupt);
  // Two leaves of one tree name the same point: not a tree over every
  // point (a search over it is still safe).
  bad = *flat;
  std::size_t first_leaf = 0, second_leaf = 0;
  for (std::size_t i = 0; i < 2 * n - 1; ++i)
    if (bad.nodes[i].right == 0) {
      if (first_leaf == 0) {
        first_leaf = i;
      } else {
        second_leaf = i;
        break;
      }
    }
  bad.nodes[second_leaf].index = bad.nodes[first_leaf].index;
  walk = CheckKdForest(View(bad, data));
  EXPECT_NE(walk.message().find("a point in two leaves"), std::string::npos)
      << walk.message();
  EXPECT_TRUE(SearchKdForest(View(bad, data), query.data(), 5, 64, &out).ok());
}

// Blocks are hashed once on first use; a changed byte fails the checks of
// its block (and only those), and ranges outside the bytes are refused.
TEST(KdForest, CheckedBytesFindsAChangedBlock) {
  std::vector<unsigned char> bytes(3 * 4096 + 100);
  for (std::size_t i = 0; i < bytes.size(); ++i)
    bytes[i] = static_cast<unsigned char>(i * 31);
  std::vector<std::uint64_t> hashes;
  for (std::size_t at = 0; at < bytes.size(); at += 4096)
    hashes.push_back(XXH3_64bits(
        bytes.data() + at, std::min<std::size_t>(4096, bytes.size() - at)));
  bytes[5000] ^= 1;  // in block 1
  CheckedBytes c(bytes.data(), bytes.size(), hashes.data(), 4096);
  EXPECT_EQ(c.blocks(), 4u);
  EXPECT_TRUE(c.Check(bytes.data(), 4096));
  EXPECT_TRUE(c.Check(bytes.data() + 3 * 4096, 100));  // the short last block
  EXPECT_FALSE(c.Check(bytes.data() + 4090, 10));      // spans into block 1
  EXPECT_FALSE(c.Check(bytes.data() + 8000, 1));
  EXPECT_TRUE(c.Check(bytes.data() + 8192, 4096));
  EXPECT_FALSE(c.Check(bytes.data() + 3 * 4096, 101));  // past the end
  EXPECT_FALSE(c.CheckAll());
  bytes[5000] ^= 1;
  EXPECT_TRUE(c.CheckAll());
}

}  // namespace
}  // namespace kinesphere::internal
