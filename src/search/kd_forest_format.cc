#include "search/kd_forest_format.h"

#include <xxhash.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <flann/flann.hpp>
#include <limits>
#include <string>
#include <vector>

namespace kinesphere::internal {
namespace {

// FLANN's serialisation into a byte string, uncompressed.
class BytesSaveArchive
    : public flann::serialization::OutputArchive<BytesSaveArchive> {
 public:
  explicit BytesSaveArchive(std::string* out) : out_(out) {}
  template <typename T>
  void save(const T& val) {
    out_->append(reinterpret_cast<const char*>(&val), sizeof(val));
  }
  template <typename T>
  void save_binary(T* ptr, std::size_t size) {
    out_->append(reinterpret_cast<const char*>(ptr), size);
  }

 private:
  std::string* out_;
};

// Reads FLANN's serialisation of KDTreeIndex<L2<float>> (FLANN 1.9):
//   IndexHeader: signature[24] version[16] data_type:i32 index_type:i32
//                rows:u64 cols:u64 compression:u64 first_block_size:u64
//   size:u64 veclen:u64 size_at_build:u64 save_dataset:bool
//   last_id:u64 ids:(u64 n, n x u64) removed:bool removed_count:u64
//   trees:i32, then per tree its nodes in preorder:
//   divfeat:i32 divval:f32 leaf:bool [children: two nodes when not a leaf]
class Parser {
 public:
  explicit Parser(const std::string& b) : b_(b) {}
  template <typename T>
  bool Read(T* v) {
    if (sizeof(T) > b_.size() - at_) return false;
    std::memcpy(v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return true;
  }
  bool ReadBool(bool* v) {
    unsigned char c;
    if (!Read(&c) || c > 1) return false;
    *v = c == 1;
    return true;
  }
  bool Skip(std::size_t n) {
    if (n > b_.size() - at_) return false;
    at_ += n;
    return true;
  }
  std::size_t at() const { return at_; }
  std::size_t left() const { return b_.size() - at_; }

 private:
  const std::string& b_;
  std::size_t at_ = 0;
};

Status Bad(const Parser& p, const std::string& what) {
  return Status::Corrupt("pose index: FLANN's forest, byte " +
                         std::to_string(p.at()) + ": " + what);
}

Status BadNode(int tree, std::uint64_t node, const char* what) {
  return Status::Corrupt("pose index: tree " + std::to_string(tree) +
                         ", node " + std::to_string(node) + ": " + what);
}

// FLANN's L2<float>::operator() without a worst distance, operation for
// operation (four at a time, then the rest), so that the sums round alike.
inline float L2(const float* a, const float* b, std::size_t size) {
  float result = 0;
  const float* last = a + size;
  const float* lastgroup = last - 3;
  while (a < lastgroup) {
    const float diff0 = a[0] - b[0];
    const float diff1 = a[1] - b[1];
    const float diff2 = a[2] - b[2];
    const float diff3 = a[3] - b[3];
    result += diff0 * diff0 + diff1 * diff1 + diff2 * diff2 + diff3 * diff3;
    a += 4;
    b += 4;
  }
  while (a < last) {
    const float diff0 = *a++ - *b++;
    result += diff0 * diff0;
  }
  return result;
}

// FLANN's KNNSimpleResultSet (k <= 250): a sorted array, ties in the order
// met.
class SimpleResults {
 public:
  explicit SimpleResults(std::size_t k)
      : k_(k), d_(k, {std::numeric_limits<float>::max(), 0}) {}
  bool full() const { return count_ == k_; }
  float worst() const { return worst_; }
  void Add(float dist, std::size_t index) {
    if (dist >= worst_) return;
    if (count_ < k_) ++count_;
    std::size_t i;
    for (i = count_ - 1; i > 0; --i) {
      if (d_[i - 1].first > dist)
        d_[i] = d_[i - 1];
      else
        break;
    }
    d_[i] = {dist, index};
    worst_ = d_[k_ - 1].first;
  }
  void Copy(std::vector<std::pair<float, std::size_t>>* out) const {
    out->assign(d_.begin(), d_.begin() + count_);
  }

 private:
  std::size_t k_;
  std::vector<std::pair<float, std::size_t>> d_;
  std::size_t count_ = 0;
  float worst_ = std::numeric_limits<float>::max();
};

// FLANN's KNNResultSet2 (k > 250): a max-heap once full, sorted at the end
// by (distance, row).
class HeapResults {
 public:
  explicit HeapResults(std::size_t k) : k_(k) { d_.reserve(k); }
  bool full() const { return full_; }
  float worst() const { return worst_; }
  void Add(float dist, std::size_t index) {
    if (dist >= worst_) return;
    if (d_.size() == k_) {
      std::pop_heap(d_.begin(), d_.end());
      d_.pop_back();
    }
    d_.emplace_back(dist, index);
    if (full_) std::push_heap(d_.begin(), d_.end());
    if (d_.size() == k_) {
      if (!full_) {
        std::make_heap(d_.begin(), d_.end());
        full_ = true;
      }
      worst_ = d_[0].first;
    }
  }
  void Copy(std::vector<std::pair<float, std::size_t>>* out) {
    std::sort(d_.begin(), d_.end());
    *out = d_;
  }

 private:
  std::size_t k_;
  std::vector<std::pair<float, std::size_t>> d_;
  bool full_ = false;
  float worst_ = std::numeric_limits<float>::max();
};

// A branch not taken: FLANN's BranchStruct, ordered by mindist alone.
struct Branch {
  std::uint64_t node;  // position in the nodes array (all trees)
  float mindist;
  int tree;
};
struct BranchAfter {  // FLANN's Heap::CompareT: a min-heap
  bool operator()(const Branch& a, const Branch& b) const {
    return b.mindist < a.mindist;
  }
};

// FLANN's KDTreeIndex::getNeighbors and searchLevel (without removed
// points), the recursion on the nearer child as a loop.
template <typename Results>
class Search {
 public:
  Search(const KdForestView& f, const float* query, int max_checks,
         Results* results)
      : f_(f),
        q_(query),
        max_checks_(max_checks),
        results_(*results),
        checked_((f.rows + 63) / 64, 0) {}

  Status Run() {
    for (int t = 0; t < f_.trees; ++t)
      KINESPHERE_RETURN_IF_ERROR(Level(t, f_.tree_start[t], 0));
    while (!heap_.empty()) {
      const Branch b = heap_.front();
      std::pop_heap(heap_.begin(), heap_.end(), BranchAfter());
      heap_.pop_back();
      if (!(check_count_ < max_checks_ || !results_.full())) break;
      // The branches likely popped next: the new front (the next one in
      // 95% of pops, measured on serve_bench's catalog) and the nearer of
      // its children in the heap.
      if (!heap_.empty()) {
        ahead_[0] = {heap_[0].tree, heap_[0].node};
        if (heap_.size() > 1) {
          const std::size_t i =
              heap_.size() > 2 && heap_[2].mindist < heap_[1].mindist ? 2 : 1;
          ahead_[1] = {heap_[i].tree, heap_[i].node};
        }
      }
      KINESPHERE_RETURN_IF_ERROR(Level(b.tree, b.node, b.mindist));
    }
    return Status::Ok();
  }

 private:
  // Walks ahead from a branch likely popped next towards its leaf, one
  // node per node of the real descent, so that their chains of dependent
  // loads overlap; at the leaf, fetches the leaf's row. The path from a
  // node to its leaf depends only on the query, so the walk reads what that
  // branch's descent will read. It changes nothing the search decides and
  // reads only inside the branch's tree (bytes perhaps not yet checked: an
  // out-of-range node ends the walk; the descent checks what it uses).
  struct Ahead {
    int tree = 0;
    std::uint64_t at = kNowhere;
  };
  static constexpr std::uint64_t kNowhere = ~std::uint64_t{0};
  void WalkAhead(Ahead& w) {
    if (w.at == kNowhere) return;
    const KdNode* n = f_.nodes + w.at;
    if (n->right == 0) {
      const std::uint32_t index = static_cast<std::uint32_t>(n->index);
      if (index < f_.rows) {
        const char* row =
            reinterpret_cast<const char*>(f_.data + index * f_.dim);
        const std::size_t bytes = f_.dim * sizeof(float);
        for (std::size_t b = 0; b < bytes; b += 64) __builtin_prefetch(row + b);
        __builtin_prefetch(row + bytes - 1);
      }
      w.at = kNowhere;
      return;
    }
    const std::uint32_t feat = static_cast<std::uint32_t>(n->index);
    const std::uint64_t second = f_.tree_start[w.tree] + n->right;
    if (feat >= f_.dim || second <= w.at + 1 ||
        second >= f_.tree_start[w.tree + 1]) {
      w.at = kNowhere;
      return;
    }
    w.at = q_[feat] - n->value < 0 ? w.at + 1 : second;
  }

  Status Level(int tree, std::uint64_t at, float mindist) {
    const std::uint64_t begin = f_.tree_start[tree];
    const std::uint64_t end = f_.tree_start[tree + 1];
    for (;;) {
      if (results_.worst() < mindist) return Status::Ok();
      WalkAhead(ahead_[0]);
      WalkAhead(ahead_[1]);
      const KdNode* n = f_.nodes + at;
      if (f_.node_bytes && !f_.node_bytes->Check(n, sizeof(KdNode)))
        return BadNode(tree, at - begin, "checksum mismatch");
      if (n->right == 0) {  // a leaf
        const std::uint32_t index = static_cast<std::uint32_t>(n->index);
        if (index >= f_.rows)
          return BadNode(tree, at - begin, "a leaf names no point");
        std::uint64_t& word = checked_[index >> 6];
        const std::uint64_t bit = std::uint64_t{1} << (index & 63);
        if ((word & bit) || (check_count_ >= max_checks_ && results_.full()))
          return Status::Ok();
        word |= bit;
        ++check_count_;
        const float* point = f_.data + index * f_.dim;
        if (f_.data_bytes &&
            !f_.data_bytes->Check(point, f_.dim * sizeof(float)))
          return BadNode(tree, at - begin, "point checksum mismatch");
        results_.Add(L2(point, q_, f_.dim), index);
        return Status::Ok();
      }
      const std::uint32_t feat = static_cast<std::uint32_t>(n->index);
      const std::uint64_t first = at + 1;
      const std::uint64_t second = begin + n->right;
      if (feat >= f_.dim || n->right <= first - begin || second >= end)
        return BadNode(tree, at - begin, "a split out of range");
      const float val = q_[feat];
      const float diff = val - n->value;
      const std::uint64_t best = diff < 0 ? first : second;
      const std::uint64_t other = diff < 0 ? second : first;
      const float new_distsq = mindist + (val - n->value) * (val - n->value);
      if (new_distsq < results_.worst() || !results_.full()) {
        // FLANN's Heap holds at most `rows` branches.
        if (heap_.size() < f_.rows) {
          heap_.push_back({other, new_distsq, tree});
          std::push_heap(heap_.begin(), heap_.end(), BranchAfter());
        }
      }
      at = best;
    }
  }

  const KdForestView& f_;
  const float* q_;
  int max_checks_;
  Results& results_;
  int check_count_ = 0;
  std::vector<std::uint64_t> checked_;
  std::vector<Branch> heap_;
  Ahead ahead_[2];
};

template <typename Results>
Status RunSearch(const KdForestView& f, const float* query, std::size_t k,
                 int checks, std::vector<std::pair<float, std::size_t>>* out) {
  Results results(k);
  Search<Results> search(f, query, checks, &results);
  KINESPHERE_RETURN_IF_ERROR(search.Run());
  results.Copy(out);
  return Status::Ok();
}

}  // namespace

Result<FlatKdForest> FlattenKdForest(KdForest& forest, std::size_t rows,
                                     std::size_t dim) {
  static_assert(sizeof(bool) == 1 && sizeof(std::size_t) == 8 &&
                    sizeof(int) == 4 && sizeof(float) == 4,
                "FLANN's serialisation is read assuming LP64");
  std::string bytes;
  try {
    BytesSaveArchive ar(&bytes);
    ar& forest;
  } catch (const std::exception& e) {
    return Status::Corrupt(std::string("pose index: FLANN could not "
                                       "serialise its forest: ") +
                           e.what());
  }
  Parser p(bytes);
  char signature[24], version[16];
  std::int32_t data_type, index_type;
  std::uint64_t h_rows, h_cols, compression, first_block;
  if (!p.Read(&signature) || !p.Read(&version) || !p.Read(&data_type) ||
      !p.Read(&index_type) || !p.Read(&h_rows) || !p.Read(&h_cols) ||
      !p.Read(&compression) || !p.Read(&first_block))
    return Bad(p, "truncated header");
  if (std::strncmp(signature, FLANN_SIGNATURE_,
                   std::strlen(FLANN_SIGNATURE_)) != 0 ||
      data_type != flann::FLANN_FLOAT32 ||
      index_type != flann::FLANN_INDEX_KDTREE || h_rows != rows ||
      h_cols != dim)
    return Bad(p, "not a k-d forest over this dataset");
  std::uint64_t size, veclen, size_at_build, last_id, n_ids, removed_count;
  bool save_dataset, removed;
  if (!p.Read(&size) || !p.Read(&veclen) || !p.Read(&size_at_build) ||
      !p.ReadBool(&save_dataset) || !p.Read(&last_id) || !p.Read(&n_ids) ||
      n_ids > rows || !p.Skip(n_ids * 8) || !p.ReadBool(&removed) ||
      !p.Read(&removed_count))
    return Bad(p, "truncated index fields");
  if (size != rows || veclen != dim || save_dataset || removed)
    return Bad(p, "index fields do not describe the dataset");
  std::int32_t n_trees;
  if (!p.Read(&n_trees) || n_trees < 1) return Bad(p, "no trees");
  FlatKdForest flat;
  const std::uint64_t per_tree = 2 * static_cast<std::uint64_t>(rows) - 1;
  if (rows == 0 || per_tree > std::numeric_limits<std::uint32_t>::max())
    return Bad(p, "too many points for a flat tree");
  flat.nodes.reserve(per_tree * static_cast<std::uint64_t>(n_trees));
  flat.tree_start.push_back(0);
  for (int t = 0; t < n_trees; ++t) {
    const std::uint64_t begin = flat.nodes.size();
    // Internal nodes whose second child has not started, and whether their
    // first has: the parent of the next node read is on top.
    std::vector<std::pair<std::uint64_t, bool>> open;
    do {
      KdNode node;
      bool leaf;
      if (!p.Read(&node.index) || !p.Read(&node.value) || !p.ReadBool(&leaf))
        return Bad(p, "truncated node");
      const std::uint64_t at = flat.nodes.size() - begin;
      if (at >= per_tree) return Bad(p, "a tree with too many nodes");
      if (!open.empty()) {
        if (open.back().second) {
          flat.nodes[begin + open.back().first].right =
              static_cast<std::uint32_t>(at);
          open.pop_back();
        } else {
          open.back().second = true;
        }
      }
      if (leaf) {
        node.value = 0;  // FLANN leaves it uninitialised
        node.right = 0;
        if (node.index < 0 || static_cast<std::uint64_t>(node.index) >= rows)
          return Bad(p, "a leaf names no point");
      } else {
        if (node.index < 0 || static_cast<std::uint64_t>(node.index) >= dim)
          return Bad(p, "a split on no dimension");
        open.emplace_back(at, false);
      }
      flat.nodes.push_back(node);
    } while (!open.empty());
    if (flat.nodes.size() - begin != per_tree)
      return Bad(p, "a tree that is not over every point");
    flat.tree_start.push_back(flat.nodes.size());
  }
  if (p.left() != 0) return Bad(p, "bytes after the last tree");
  return flat;
}

CheckedBytes::CheckedBytes(const unsigned char* base, std::size_t size,
                           const std::uint64_t* hashes, std::size_t block)
    : base_(base), size_(size), hashes_(hashes), shift_(0) {
  while ((std::size_t{1} << shift_) < block) ++shift_;
  blocks_ = size == 0 ? 0 : ((size - 1) >> shift_) + 1;
  const std::size_t words = (blocks_ + 63) / 64;
  seen_ = std::make_unique<std::atomic<std::uint64_t>[]>(words);
  for (std::size_t i = 0; i < words; ++i) seen_[i].store(0);
}

bool CheckedBytes::CheckBlock(std::size_t b) const {
  const std::size_t at = b << shift_;
  const std::size_t len = std::min(size_ - at, std::size_t{1} << shift_);
  if (XXH3_64bits(base_ + at, len) != hashes_[b]) return false;
  seen_[b >> 6].fetch_or(std::uint64_t{1} << (b & 63),
                         std::memory_order_relaxed);
  return true;
}

bool CheckedBytes::CheckAll() const {
  for (std::size_t b = 0; b < blocks_; ++b)
    if (!Seen(b) && !CheckBlock(b)) return false;
  return true;
}

Status SearchKdForest(const KdForestView& forest, const float* query,
                      std::size_t k, int checks,
                      std::vector<std::pair<float, std::size_t>>* out) {
  out->clear();
  if (k == 0 || forest.rows == 0) return Status::Ok();
  // FLANN's knnSearch: KNNSimpleResultSet up to KNN_HEAP_THRESHOLD (250).
  if (k > 250) return RunSearch<HeapResults>(forest, query, k, checks, out);
  return RunSearch<SimpleResults>(forest, query, k, checks, out);
}

Status CheckKdForest(const KdForestView& f) {
  std::vector<std::uint64_t> leaf_of(f.rows == 0 ? 0 : (f.rows + 63) / 64);
  const std::uint64_t per_tree = f.rows == 0 ? 0 : 2 * f.rows - 1;
  for (int t = 0; t < f.trees; ++t) {
    const std::uint64_t begin = f.tree_start[t];
    if (f.tree_start[t + 1] - begin != per_tree)
      return BadNode(t, 0, "the tree is not over every point");
    std::fill(leaf_of.begin(), leaf_of.end(), 0);
    if (f.node_bytes &&
        !f.node_bytes->Check(f.nodes + begin, per_tree * sizeof(KdNode)))
      return BadNode(t, 0, "checksum mismatch");
    // Preorder: the subtree of each open node must end where its parent's
    // second child starts; track the position each pending subtree needs.
    std::vector<std::uint64_t> expect;  // start positions still to come
    std::uint64_t at = 0;
    expect.push_back(0);
    while (!expect.empty()) {
      if (expect.back() != at || at >= per_tree)
        return BadNode(t, at, "not a preorder full binary tree");
      expect.pop_back();
      const KdNode& n = f.nodes[begin + at];
      if (n.right == 0) {
        const std::uint32_t index = static_cast<std::uint32_t>(n.index);
        if (index >= f.rows) return BadNode(t, at, "a leaf names no point");
        std::uint64_t& w = leaf_of[index >> 6];
        const std::uint64_t bit = std::uint64_t{1} << (index & 63);
        if (w & bit) return BadNode(t, at, "a point in two leaves");
        w |= bit;
      } else {
        if (static_cast<std::uint32_t>(n.index) >= f.dim)
          return BadNode(t, at, "a split on no dimension");
        if (n.right <= at + 1 || n.right >= per_tree)
          return BadNode(t, at, "a split out of range");
        expect.push_back(n.right);
        expect.push_back(at + 1);
      }
      ++at;
    }
    if (at != per_tree) return BadNode(t, at, "nodes after the tree");
  }
  return Status::Ok();
}

}  // namespace kinesphere::internal
