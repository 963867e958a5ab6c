// The k-d forest of a pose index as flat arrays that a search can use where
// they lie (in a memory-mapped index file), and the search over them.
//
// FLANN builds the forest (KDTreeIndex<L2<float>>, FLANN 1.9: randomized
// trees, each a full binary tree of 2N - 1 nodes over N points). Loading
// FLANN's own serialisation means allocating and linking every node anew
// (8 million nodes at 1M key-frames, most of a warm query's time), so the
// trees are flattened into KdNode arrays, one tree after another, each in
// preorder: a node's first child is the next node, its second child is
// named by `right`. SearchKdForest is FLANN's KDTreeIndex::getNeighbors
// over these arrays, step by step (the same branch heap, the same result
// sets, the same float arithmetic), so it returns what FLANN returns for the
// same trees; tests/kd_forest_test.cc checks that against FLANN itself.
// Beside each descent it walks ahead from the branches likely popped next
// and prefetches their leaves' rows (memory latency, not arithmetic, is
// most of a search); the walk reads but decides nothing.
//
// The arrays may come from a file nobody checked completely: every node is
// checked as the search reaches it (a child after its parent and inside its
// tree, a leaf's point < rows, a split's dimension < dim) and, when the
// bytes are a mapped file's, every block is checked against its checksum
// before it is first read (CheckedBytes). A bad node or block is a Corrupt
// status, never a crash, a hang or a wrong answer from bytes the writer did
// not write.
#ifndef KINESPHERE_SEARCH_KD_FOREST_FORMAT_H_
#define KINESPHERE_SEARCH_KD_FOREST_FORMAT_H_

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/status.h"

namespace flann {
template <class T>
struct L2;
template <typename Distance>
class KDTreeIndex;
}  // namespace flann

namespace kinesphere::internal {

using KdForest = flann::KDTreeIndex<flann::L2<float>>;

// One node, 12 bytes, little-endian in the file.
struct KdNode {
  std::int32_t index = 0;   // a leaf: its point (row); else the split dimension
  float value = 0;          // the split value (0 in a leaf)
  std::uint32_t right = 0;  // 0: a leaf; else the second child's position
                            // in its tree (the first child is the next node)
};
static_assert(sizeof(KdNode) == 12, "KdNode is stored as 12 bytes");

// A forest as flat arrays: tree t is nodes[tree_start[t], tree_start[t+1]).
struct FlatKdForest {
  std::vector<KdNode> nodes;
  std::vector<std::uint64_t> tree_start;  // trees + 1 entries, [0] = 0
};

// The trees of a built FLANN forest over `rows` points, flattened (from
// FLANN's serialisation, the only public view of its trees). Errors:
// Corrupt when FLANN's bytes are not the grammar this expects (another
// FLANN version).
Result<FlatKdForest> FlattenKdForest(KdForest& forest, std::size_t rows,
                                     std::size_t dim);

// A read-only byte range (a mapped file) whose blocks of `block` bytes (a
// power of two) are each checked against their XXH3-64 in `hashes` the
// first time anything in them is read, and remembered as good. The last
// block may be shorter. Does not own the bytes or the hashes. Thread-safe:
// Check may be called from any number of threads at once (two threads may
// both hash a block; the answer is the same).
class CheckedBytes {
 public:
  CheckedBytes(const unsigned char* base, std::size_t size,
               const std::uint64_t* hashes, std::size_t block);
  // Whether [p, p + len) lies inside the range and every block it touches
  // matches its hash.
  bool Check(const void* p, std::size_t len) const {
    const std::size_t at =
        static_cast<std::size_t>(static_cast<const unsigned char*>(p) - base_);
    if (at > size_ || len > size_ - at) return false;
    if (len == 0) return true;
    const std::size_t first = at >> shift_, last = (at + len - 1) >> shift_;
    for (std::size_t b = first; b <= last; ++b)
      if (!Seen(b) && !CheckBlock(b)) return false;
    return true;
  }
  // Checks every block.
  bool CheckAll() const;
  std::size_t blocks() const { return blocks_; }

 private:
  bool Seen(std::size_t b) const {
    return (seen_[b >> 6].load(std::memory_order_relaxed) >> (b & 63)) & 1;
  }
  bool CheckBlock(std::size_t b) const;

  const unsigned char* base_;
  std::size_t size_;
  const std::uint64_t* hashes_;
  int shift_;
  std::size_t blocks_;
  std::unique_ptr<std::atomic<std::uint64_t>[]> seen_;
};

// What SearchKdForest reads; nothing owned.
struct KdForestView {
  const KdNode* nodes = nullptr;
  const std::uint64_t* tree_start = nullptr;  // trees + 1 entries, checked
  int trees = 0;
  const float* data = nullptr;  // rows x dim, row-major
  std::size_t rows = 0;
  std::size_t dim = 0;
  // When set, the nodes (data) lie in its range and are checked before use.
  const CheckedBytes* node_bytes = nullptr;
  const CheckedBytes* data_bytes = nullptr;
};

// The k nearest rows to `query` (dim floats) as (squared L2 distance, row),
// nearest first, at most k: FLANN's approximate search with `checks` leaves
// (FLANN's SearchParams(checks), eps 0, sorted, the result set FLANN picks
// for k). Errors: Corrupt naming the tree and node of a bad node or block.
Status SearchKdForest(const KdForestView& forest, const float* query,
                      std::size_t k, int checks,
                      std::vector<std::pair<float, std::size_t>>* out);

// Walks every node of every tree (each tree a full binary tree of exactly
// 2 rows - 1 nodes, every leaf's point < rows, every split dimension < dim,
// every point a leaf of each tree once). Errors: Corrupt saying where.
Status CheckKdForest(const KdForestView& forest);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_KD_FOREST_FORMAT_H_
