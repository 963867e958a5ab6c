// PoseIndex: k-nearest-neighbor search over N pose descriptors of dimension
// D (float), approximate (a randomized k-d forest that FLANN builds, or a
// FLANN k-means tree) or exact (brute force), with a save/load format that
// refuses to pair an index file with a dataset it was not built from, and
// that a loading process uses where it lies (memory-mapped), so that a warm
// query reads only the pages its search touches.
//
// Ownership: a built PoseIndex owns a copy of the descriptors and ids; a
// loaded one maps its file read-only (the mapping lives as long as the
// index; the file may be replaced by rename meanwhile, as Save does, but
// must not be truncated in place). FLANN is an implementation detail (not
// in this header); its k-d trees are searched as flat arrays
// (src/search/kd_forest_format.h), the same search FLANN does.
// Thread safety: after Build/Load, Search, SearchExact, Verify and Save may
// be called from any number of threads at once (the search is const and
// allocates per call; a mapped file's block checks are atomic; no OpenMP).
// Build/Load/move-assignment must not race with anything.
// Errors are Status values; FLANN exceptions never escape.
//
// File format 4 (little-endian, as written by Save):
//   0    char[8]  "KSPOSEIX"
//   8    u32      format version (4)
//   12   u32      index kind (PoseIndexOptions::Kind)
//   16   u64      N (rows)
//   24   u64      D (dimension)
//   32   u64      fingerprint of the dataset (see Fingerprint)
//   40   u64      file size in bytes
//   48   u64      tag (the caller's name for what the dataset is a snapshot
//                 of; 0 = none)
//   56   u32,u32  trees T (0: no forest, for the exact kind and N < 256),
//                 branching (informational)
//   64   u64      block size B (1024)
//   72   u64      ids offset (4096, the header's size): N x i64
//   80   u64      descriptors offset (64-aligned): N x D x f32, row-major
//   88   u64      nodes offset (64-aligned): the T trees' nodes, 12 bytes
//                 each (kd_forest_format.h), tree after tree
//   96   u64      block table offset (8-aligned): one XXH3-64 per B bytes
//                 of everything from 4096 up to the table (the last block
//                 shorter)
//   104  u64      XXH3-64 of the block table
//   120  u64      XXH3-64 of bytes 0..4095 with this field zero
//   128  u64[T+1] tree t is nodes [start[t], start[t+1]), each 2N - 1 long
//   ...  zero up to 4096
// Every offset is a function of (N, D, T), so Load recomputes them rather
// than trusting them. Load and LoadStandalone check magic, version (another
// is Unsupported: rebuild), the header's checksum, shape, tag or
// fingerprint, sections and the file's size (a truncated or extended file
// is Corrupt) and the block table's checksum: nothing larger than the
// header and the table is read at load. Each block is then checked against
// its hash the first time a search reads it, and each tree node as the
// search reaches it (in range, after its parent), so a stale, foreign,
// truncated, corrupted or forged file (every checksum is public data, so
// anyone can fix them up) is an error naming the file or a Corrupt status
// from Search, never garbage results, a crash or a hang. Only regular files
// are opened (a FIFO at the path is refused, not waited on). K-means trees
// are not saved: Save returns Unsupported.
#ifndef KINESPHERE_POSE_INDEX_H_
#define KINESPHERE_POSE_INDEX_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kinesphere/status.h"

namespace kinesphere {

struct PoseIndexOptions {
  enum class Kind : std::uint32_t {
    kExact = 0,     // brute force over all rows; exact results
    kKdForest = 1,  // FLANN randomized k-d trees (default)
    kKMeans = 2,    // FLANN hierarchical k-means tree
  };
  Kind kind = Kind::kKdForest;
  // kKdForest: number of randomized trees. 4, by measurement at 1M rows of
  // 153-D context descriptors (bench/pose_index_bench.cc, k = 10, 512
  // checks, descriptors of real frames with noise): 4 trees give recall@10
  // 0.963 at a median 0.41 ms, built in 43 s; 8 trees 0.959 at 0.65 ms,
  // 38 s; 2 trees 0.948 at 0.34 ms. (Loading took 9 s / 11 s in format 3;
  // format 4 is mapped, and a query reads only what its search touches.)
  int trees = 4;
  int branching = 32;  // kKMeans: branching factor
  int iterations = 7;  // kKMeans: k-means iterations per level
  // Default leaves visited per query (FLANN "checks") for approximate kinds;
  // Search may override it. Higher = more accurate and slower: at 1M rows
  // (as above) 256 checks give recall@10 0.90, 512 0.963, 1024 0.987 at
  // 0.88 ms. On full-dimensional isotropic clusters (the hard case) the
  // forest needs far more.
  int checks = 512;
};

struct PoseNeighbor {
  std::int64_t id = 0;  // the caller's id of the row
  float distance = 0;   // plain (not squared) Euclidean distance
};

class PoseIndex {
 public:
  PoseIndex();  // empty: N = 0, D = 0; Search returns no neighbors
  ~PoseIndex();
  PoseIndex(PoseIndex&&) noexcept;
  PoseIndex& operator=(PoseIndex&&) noexcept;
  PoseIndex(const PoseIndex&) = delete;
  PoseIndex& operator=(const PoseIndex&) = delete;

  // Builds an index over `descriptors` (ids.size() rows of `dim` floats,
  // row-major) whose row i is reported as ids[i]. N = 0 is allowed (an empty
  // index). Errors: InvalidArgument for dim <= 0, a size mismatch, or a
  // non-finite value (naming the row). Note FLANN's k-d build seeds from
  // std::random_device, so two builds differ slightly: persist with Save
  // rather than rebuilding when results must be reproducible.
  static Result<PoseIndex> Build(std::vector<float> descriptors,
                                 std::vector<std::int64_t> ids, int dim,
                                 const PoseIndexOptions& options = {});

  // The k nearest rows to `query` (dim() floats), nearest first, distances
  // plain L2. Fewer than k when N < k. `checks` <= 0 uses options.checks;
  // ignored by the exact kind. Errors: InvalidArgument for a query of the
  // wrong size or k <= 0.
  Result<std::vector<PoseNeighbor>> Search(const std::vector<float>& query,
                                           int k, int checks = 0) const;
  // Exact k-NN by brute force regardless of the index kind (ground truth,
  // or when the caller wants certainty).
  Result<std::vector<PoseNeighbor>> SearchExact(const std::vector<float>& query,
                                                int k) const;

  // The same searches by row (0 to size() - 1, the row of ids()[row]) with
  // squared distances, in the same order: for callers that keep facts per
  // row. Search's distances are the square roots of these.
  struct RowHit {
    std::size_t row = 0;
    float squared = 0;
  };
  Result<std::vector<RowHit>> SearchRows(const std::vector<float>& query, int k,
                                         int checks = 0) const;
  Result<std::vector<RowHit>> SearchExactRows(const std::vector<float>& query,
                                              int k) const;
  // SearchExact's distance of two rows of `dim` floats, squared (a float
  // sum in index order: the exact search's ties and bits).
  static float SquaredDistance(const float* a, const float* b, std::size_t dim);

  // Writes the index and its dataset to `path` (via `path`.tmp + rename, so
  // a reader never sees a half-written file), labelled with `tag`. A mapped
  // index is verified first (Verify). Errors: IOError naming the file;
  // Unsupported for a k-means tree; Corrupt from Verify.
  Status Save(const std::string& path, std::uint64_t tag = 0) const;

  // Loads an index saved by Save for exactly this dataset (which the caller
  // keeps, e.g. in SQLite, and which is searched instead of the stored
  // copy); the whole file is verified (Verify), as it is paired with data it
  // does not hold. Errors naming the file: NotFound (no such file), IOError,
  // Unsupported (another format version), Corrupt (bad magic, truncated,
  // checksum mismatch, a malformed tree), InvalidArgument (the file was
  // built for a different dataset: N, D or fingerprint differ; rebuild).
  static Result<PoseIndex> Load(const std::string& path,
                                std::vector<float> descriptors,
                                std::vector<std::int64_t> ids, int dim);

  // Maps an index and the dataset stored with it, without the caller
  // holding the dataset: `tag` must equal the one it was saved with (else
  // InvalidArgument: built for something else; rebuild). Only the header
  // and the block table are read and checked here; the rest is checked as
  // searches read it (Search and SearchExact then return Corrupt for a bad
  // block or node: rebuild), or all at once by Verify. Other errors as for
  // Load.
  static Result<PoseIndex> LoadStandalone(const std::string& path,
                                          std::uint64_t tag);

  // XXH3-64 over (N, D, the ids as int64 LE, the descriptors as float32 LE).
  static std::uint64_t Fingerprint(const std::vector<float>& descriptors,
                                   const std::vector<std::int64_t>& ids,
                                   int dim);

  // Checks a mapped file completely: every block against its checksum and
  // every tree (each a full binary tree over the N points, in range). After
  // Verify returned OK, Search and SearchExact no longer fail with Corrupt
  // and descriptors() / ids() are the bytes Save wrote. OK at once for a
  // built index. Errors: Corrupt saying what (the caller adds the path).
  Status Verify() const;

  std::size_t size() const;  // N
  int dim() const;           // D
  // The N x D descriptors (row-major, row i is ids()[i]) and N ids it was
  // built or loaded with; valid as long as this index is. For an index
  // mapped by LoadStandalone they are the file's bytes, checked only where a
  // search read them until Verify returned OK.
  const float* descriptors() const;
  const std::int64_t* ids() const;
  bool mapped() const;  // loaded from a file (Load, LoadStandalone)
  // The rows whose ids lie in [first_id, last_id], as [begin, end) (begin
  // == end for none): one take's key-frames, whose ids a Put hands out as
  // one block. For a mapped index those rows' ids and descriptors are
  // checked against their blocks' checksums, and the first call checks
  // that the ids ascend (every index built from Catalog::Descriptors,
  // which reads them by id); Corrupt for a bad block, Unsupported when the
  // ids do not ascend (ask the catalog instead). Thread-safe.
  Result<std::pair<std::size_t, std::size_t>> RowsWithIds(
      std::int64_t first_id, std::int64_t last_id) const;
  std::uint64_t fingerprint() const;
  const PoseIndexOptions& options() const;

 private:
  struct Impl;
  static Result<PoseIndex> ReadFile(const std::string& path,
                                    std::vector<float>* given_descriptors,
                                    std::vector<std::int64_t>* given_ids,
                                    int given_dim,
                                    std::optional<std::uint64_t> tag);
  Status CheckQuery(const std::vector<float>& query, int k) const;
  // Rows as the caller's ids with plain distances.
  Result<std::vector<PoseNeighbor>> Neighbors(
      Result<std::vector<RowHit>> rows) const;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kinesphere

#endif  // KINESPHERE_POSE_INDEX_H_
