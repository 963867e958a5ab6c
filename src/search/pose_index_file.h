// The pose index's file, format 4 (byte by byte in
// include/kinesphere/pose_index.h), apart from the index that uses it, as
// FLANN keeps util/saving.h apart from its indexes: the layout of the
// sections as a function of the shape, the header, writing a file whole and
// reading one in steps (internal).
//
// Reading checks everything that is read here: the header by its checksum
// and against plausible shapes, the sections against the shape, the file's
// size, the block table by its checksum. The blocks themselves are checked
// by their reader as they are read (CheckedBytes, kd_forest_format.h); the
// dataset the file is for (tag, fingerprint) is the index's to check, between
// Reader::Open and Reader::CheckSections. Errors name the file.
#ifndef KINESPHERE_SEARCH_POSE_INDEX_FILE_H_
#define KINESPHERE_SEARCH_POSE_INDEX_FILE_H_

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "kinesphere/status.h"
#include "search/kd_forest_format.h"

namespace kinesphere::internal::index_file {

// 3: the k-d forest in FLANN's serialisation, checked, then loaded by FLANN.
// 4: flat arrays used where they are mapped, block checksums.
inline constexpr std::uint32_t kVersion = 4;
inline constexpr std::uint64_t kHeaderSize = 4096;
// The checksummed blocks: small, as a search reads one row (612 bytes for
// 153 floats) here and one node there, and checks all of each block it
// touches; the table (8 bytes a KiB) is checked whole at load.
inline constexpr std::uint64_t kBlock = 1024;
// Where the header lists the trees' starts (one u64 each, and the end).
inline constexpr std::uint64_t kTreesAt = 128;
inline constexpr std::uint32_t kMaxSavedTrees =
    (kHeaderSize - kTreesAt) / 8 - 1;
// The most rows an index (and so a file) holds: 2^31 - 1.
inline constexpr std::uint64_t kMaxRows = std::uint64_t{1} << 31;

// Where each section of a file of this shape lies.
struct Layout {
  std::uint64_t ids = 0, data = 0, nodes = 0, table = 0, blocks = 0, size = 0;
};
// `nodes`: of all the trees together.
Layout MakeLayout(std::uint64_t rows, std::uint64_t dim, std::uint64_t nodes);

struct Header {
  std::uint32_t kind = 0;  // PoseIndexOptions::Kind
  std::uint64_t rows = 0;
  std::uint64_t dim = 0;
  std::uint64_t fingerprint = 0;
  std::uint64_t file_size = 0;
  std::uint64_t tag = 0;
  std::uint32_t trees = 0;
  std::uint32_t branching = 0;
  Layout layout;
  std::uint64_t table_hash = 0;
  std::vector<std::uint64_t> tree_start;  // trees + 1, or empty
};

// A read-only mapping of a whole file.
struct Mapping {
  void* addr = MAP_FAILED;
  std::size_t size = 0;
  Mapping() = default;
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  ~Mapping();
  const unsigned char* bytes() const {
    return static_cast<const unsigned char*>(addr);
  }
};

// Writes a file of `header`'s shape (kind, rows, dim, fingerprint, tag,
// trees, branching, tree_start; the layout, file size and table hash are
// computed here) with the sections `ids` (rows), `data` (rows x dim) and
// `nodes` (tree_start.back(), or none), to `path` via `path`.tmp and a
// rename, so that a reader never sees half a file. IOError naming the file.
Status Write(const std::string& path, Header header, const std::int64_t* ids,
             const float* data, const KdNode* nodes);

// Reads a file written by Write, in three steps: Open, then (after the
// caller checked that the header names the dataset it expects)
// CheckSections, then Map.
class Reader {
 public:
  // Opens `path` (only a regular file; a FIFO is refused, not waited on)
  // and reads and checks the header: NotFound (no such file), IOError,
  // Corrupt (not a pose index, truncated, checksum mismatch, an unknown
  // kind, an implausible shape), Unsupported (another format version).
  static Result<Reader> Open(const std::string& path);

  Reader(Reader&& other) noexcept;
  Reader& operator=(Reader&&) = delete;
  Reader(const Reader&) = delete;
  ~Reader();

  const Header& header() const { return header_; }
  // Checks the header's sections against its shape (`forest`: whether the
  // kind and the number of rows call for trees) and the file's size
  // against them: Corrupt saying which does not match. Fills the header's
  // tree starts and layout.
  Status CheckSections(bool forest);
  // Maps the whole file read-only and checks the block table's checksum
  // (Corrupt); IOError when it cannot be mapped.
  Result<std::unique_ptr<Mapping>> Map() const;

 private:
  Reader(std::string path, int fd, std::uint64_t file_size)
      : path_(std::move(path)), fd_(fd), file_size_(file_size) {}
  std::string path_;
  int fd_ = -1;
  std::uint64_t file_size_ = 0;
  Header header_;
  // The header's bytes, until CheckSections has read the tree starts and
  // section offsets from them.
  std::vector<unsigned char> head_;
};

}  // namespace kinesphere::internal::index_file

#endif  // KINESPHERE_SEARCH_POSE_INDEX_FILE_H_
