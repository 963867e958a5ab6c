// The FLANN k-d forest's part of a pose index file, in a form that is
// checked completely before FLANN sees it.
//
// FLANN's own saveIndex/loadIndex (LZ4 blocks, then its serialisation) is
// not memory-safe on bytes it did not write: a node's point index or split
// dimension out of range, a vector length of 2^60 or a tree without end
// reach FLANN as they are (heap overflows at load, SEGV at search). So the
// forest is written with our own archive, FLANN's serialisation of
// KDTreeIndex<FastL2> (FLANN 1.9; the distance is not in it) uncompressed, and
// CheckKdForest parses those bytes by that grammar first:
//
//   IndexHeader: signature[24] version[16] data_type:i32 index_type:i32
//                rows:u64 cols:u64 compression:u64 first_block_size:u64
//   size:u64 veclen:u64 size_at_build:u64 save_dataset:bool
//   last_id:u64 ids:(u64 n, n x u64) removed:bool removed_count:u64
//   trees:i32, then per tree its nodes in preorder:
//   divfeat:i32 divval:f32 leaf:bool [children: two nodes when not a leaf]
//
// and accepts them only when every value is what FLANN itself writes for a
// forest over `rows` points of `dim` floats: float data, a k-d forest, the
// shape, no stored dataset, no removed points, ids empty or the identity,
// `trees` trees, each a full binary tree of at most 2 rows - 1 nodes and
// depth at most kMaxKdDepth, every leaf naming a point in [0, rows), every
// split a dimension in [0, dim) at a finite value, and no byte left over.
// Only then are the bytes handed to FLANN's own loader (through the same
// archive), which then reads nothing it was not checked for.
#ifndef KINESPHERE_SEARCH_KD_FOREST_FORMAT_H_
#define KINESPHERE_SEARCH_KD_FOREST_FORMAT_H_

#include <cstddef>
#include <string>

#include "kinesphere/status.h"

namespace flann {
template <typename Distance>
class KDTreeIndex;
}  // namespace flann

namespace kinesphere::internal {

struct FastL2;  // search/fast_l2.h
using KdForest = flann::KDTreeIndex<FastL2>;

// Deeper trees are refused (FLANN searches recursively). FLANN's forests
// over real descriptors are far shallower (about 40 levels at 1M rows).
inline constexpr int kMaxKdDepth = 512;

// FLANN's serialisation of a built forest.
std::string SaveKdForest(KdForest& forest);

// Checks `bytes` as described above; the error says what is wrong and at
// which byte offset of the forest's section.
Status CheckKdForest(const std::string& bytes, std::size_t rows,
                     std::size_t dim, int trees);

// CheckKdForest, then loads the trees into `forest` (constructed over the
// same rows x dim dataset, not built). Anything FLANN throws is an error.
Status LoadKdForest(const std::string& bytes, std::size_t rows, std::size_t dim,
                    int trees, KdForest& forest);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SEARCH_KD_FOREST_FORMAT_H_
