// PoseIndex: a FLANN-built k-d forest (searched as flat arrays, in memory or
// in a memory-mapped file), a FLANN k-means tree, or brute force
// (include/kinesphere/pose_index.h).
#include "kinesphere/pose_index.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <flann/flann.hpp>
#include <memory>
#include <mutex>
#include <optional>
#include <queue>
#include <string>
#include <utility>
#include <vector>

#include "search/kd_forest_format.h"

namespace kinesphere {
namespace {

using Distance = flann::L2<float>;
using FlannIndex = flann::NNIndex<Distance>;
using internal::CheckedBytes;
using internal::KdNode;

constexpr char kMagic[8] = {'K', 'S', 'P', 'O', 'S', 'E', 'I', 'X'};
// 3: the k-d forest in FLANN's serialisation, checked, then loaded by FLANN.
// 4: flat arrays used where they are mapped, block checksums.
constexpr std::uint32_t kVersion = 4;
constexpr std::uint64_t kHeader = 4096;  // the header's size
// The checksummed blocks: small, as a search reads one row (612 bytes for
// 153 floats) here and one node there, and checks all of each block it
// touches; the table (8 bytes a KiB) is checked whole at load.
constexpr std::uint64_t kBlock = 1024;
constexpr std::uint64_t kTreesAt = 128;
constexpr std::uint32_t kMaxSavedTrees = (kHeader - kTreesAt) / 8 - 1;
constexpr std::uint64_t kMaxRows = std::uint64_t{1} << 31;
// Below this many rows approximate kinds are searched by brute force (FLANN
// gains nothing there, and its k-means tree needs more points than branches).
constexpr std::size_t kMinFlannRows = 256;

template <typename T>
void Put(unsigned char* p, T v) {
  std::memcpy(p, &v, sizeof(T));  // little-endian hosts only (x86-64, arm64)
}
template <typename T>
T Get(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

std::uint64_t Align(std::uint64_t at, std::uint64_t to) {
  return (at + to - 1) / to * to;
}

// Where each section of a file of this shape lies (pose_index.h).
struct Layout {
  std::uint64_t ids = 0, data = 0, nodes = 0, table = 0, blocks = 0, size = 0;
};
Layout MakeLayout(std::uint64_t rows, std::uint64_t dim, std::uint64_t nodes) {
  Layout l;
  l.ids = kHeader;
  l.data = Align(l.ids + rows * sizeof(std::int64_t), 64);
  l.nodes = Align(l.data + rows * dim * sizeof(float), 64);
  l.table = Align(l.nodes + nodes * sizeof(KdNode), 8);
  l.blocks = (l.table - kHeader + kBlock - 1) / kBlock;
  l.size = l.table + l.blocks * 8;
  return l;
}

struct Header {
  std::uint32_t kind = 0;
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

std::uint64_t HeaderHash(const unsigned char* page) {
  unsigned char copy[kHeader];
  std::memcpy(copy, page, kHeader);
  std::memset(copy + 120, 0, 8);
  return XXH3_64bits(copy, kHeader);
}

void EncodeHeader(const Header& h, unsigned char* out) {
  std::memset(out, 0, kHeader);
  std::memcpy(out, kMagic, 8);
  Put<std::uint32_t>(out + 8, kVersion);
  Put<std::uint32_t>(out + 12, h.kind);
  Put<std::uint64_t>(out + 16, h.rows);
  Put<std::uint64_t>(out + 24, h.dim);
  Put<std::uint64_t>(out + 32, h.fingerprint);
  Put<std::uint64_t>(out + 40, h.file_size);
  Put<std::uint64_t>(out + 48, h.tag);
  Put<std::uint32_t>(out + 56, h.trees);
  Put<std::uint32_t>(out + 60, h.branching);
  Put<std::uint64_t>(out + 64, kBlock);
  Put<std::uint64_t>(out + 72, h.layout.ids);
  Put<std::uint64_t>(out + 80, h.layout.data);
  Put<std::uint64_t>(out + 88, h.layout.nodes);
  Put<std::uint64_t>(out + 96, h.layout.table);
  Put<std::uint64_t>(out + 104, h.table_hash);
  for (std::size_t t = 0; t < h.tree_start.size(); ++t)
    Put<std::uint64_t>(out + kTreesAt + 8 * t, h.tree_start[t]);
  Put<std::uint64_t>(out + 120, HeaderHash(out));
}

std::string ErrnoText() { return std::strerror(errno); }

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// A read-only mapping of a whole file.
struct Mapping {
  void* addr = MAP_FAILED;
  std::size_t size = 0;
  ~Mapping() {
    if (addr != MAP_FAILED) ::munmap(addr, size);
  }
  const unsigned char* bytes() const {
    return static_cast<const unsigned char*>(addr);
  }
};

// The body (after the header) written in blocks of kBlock bytes, each
// hashed for the block table.
class BodyWriter {
 public:
  explicit BodyWriter(std::FILE* f) : f_(f), buf_(kBlock) {}
  void Put(const void* p, std::uint64_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    while (n > 0 && ok_) {
      const std::size_t take =
          static_cast<std::size_t>(std::min<std::uint64_t>(n, kBlock - fill_));
      std::memcpy(buf_.data() + fill_, c, take);
      fill_ += take;
      c += take;
      n -= take;
      at_ += take;
      if (fill_ == kBlock) Flush();
    }
  }
  void PadTo(std::uint64_t offset) {
    static const unsigned char zeros[64] = {};
    while (at_ < offset && ok_)
      Put(zeros, std::min<std::uint64_t>(sizeof zeros, offset - at_));
  }
  void Finish() {
    if (fill_ > 0) Flush();
  }
  bool ok() const { return ok_; }
  const std::vector<std::uint64_t>& hashes() const { return hashes_; }

 private:
  void Flush() {
    hashes_.push_back(XXH3_64bits(buf_.data(), fill_));
    if (std::fwrite(buf_.data(), 1, fill_, f_) != fill_) ok_ = false;
    fill_ = 0;
  }
  std::FILE* f_;
  std::vector<unsigned char> buf_;
  std::size_t fill_ = 0;
  std::uint64_t at_ = kHeader;  // file offset of the next byte
  bool ok_ = true;
  std::vector<std::uint64_t> hashes_;
};

bool UsesForest(PoseIndexOptions::Kind kind, std::size_t rows) {
  return kind != PoseIndexOptions::Kind::kExact && rows >= kMinFlannRows;
}

}  // namespace

struct PoseIndex::Impl {
  PoseIndexOptions options;
  int dim = 0;
  std::size_t rows = 0;
  std::uint64_t fingerprint = 0;
  // Built in memory (or given to Load): owned here.
  std::vector<float> own_data;
  std::vector<std::int64_t> own_ids;
  internal::FlatKdForest own_forest;
  // Loaded: the mapped file, checked block by block as it is read.
  std::unique_ptr<Mapping> map;
  std::unique_ptr<CheckedBytes> checked;
  std::vector<std::uint64_t> tree_start;  // of a mapped forest
  // What is searched, in either.
  const float* data = nullptr;
  const std::int64_t* ids = nullptr;
  const CheckedBytes* data_checked = nullptr;  // data and ids, when mapped
  internal::KdForestView forest;               // trees = 0: none
  // Whether ids ascend (RowsWithIds), found once.
  mutable std::once_flag ascending_once;
  mutable int ascending = 0;
  std::unique_ptr<flann::KMeansIndex<Distance>> kmeans;  // kKMeans, built

  // Row i's id, or nothing when its bytes do not match their checksum.
  bool Id(std::size_t i, std::int64_t* id) const {
    if (data_checked && !data_checked->Check(ids + i, sizeof(std::int64_t)))
      return false;
    *id = ids[i];
    return true;
  }
};

PoseIndex::PoseIndex() : impl_(std::make_unique<Impl>()) {}
PoseIndex::~PoseIndex() = default;
PoseIndex::PoseIndex(PoseIndex&&) noexcept = default;
PoseIndex& PoseIndex::operator=(PoseIndex&&) noexcept = default;

std::size_t PoseIndex::size() const { return impl_ ? impl_->rows : 0; }
int PoseIndex::dim() const { return impl_ ? impl_->dim : 0; }
const float* PoseIndex::descriptors() const { return impl_->data; }
const std::int64_t* PoseIndex::ids() const { return impl_->ids; }
std::uint64_t PoseIndex::fingerprint() const {
  return impl_ ? impl_->fingerprint : 0;
}
const PoseIndexOptions& PoseIndex::options() const { return impl_->options; }
bool PoseIndex::mapped() const { return impl_ && impl_->map != nullptr; }

Result<std::pair<std::size_t, std::size_t>> PoseIndex::RowsWithIds(
    std::int64_t first_id, std::int64_t last_id) const {
  const Impl& impl = *impl_;
  const std::size_t n = impl.rows;
  std::call_once(impl.ascending_once, [&] {
    bool ok = !impl.data_checked ||
              impl.data_checked->Check(impl.ids, n * sizeof(std::int64_t));
    for (std::size_t i = 1; ok && i < n; ++i)
      ok = impl.ids[i - 1] < impl.ids[i];
    impl.ascending = ok ? 1 : 0;
  });
  if (!impl.ascending)
    return Status::Unsupported(
        "pose index: the ids do not ascend (or their blocks do not match "
        "their checksums)");
  const std::int64_t* b = std::lower_bound(impl.ids, impl.ids + n, first_id);
  const std::int64_t* e = std::upper_bound(b, impl.ids + n, last_id);
  const std::size_t begin = static_cast<std::size_t>(b - impl.ids);
  const std::size_t end = static_cast<std::size_t>(e - impl.ids);
  if (impl.data_checked && end > begin &&
      !impl.data_checked->Check(
          impl.data + begin * static_cast<std::size_t>(impl.dim),
          (end - begin) * static_cast<std::size_t>(impl.dim) * sizeof(float)))
    return Status::Corrupt(
        "pose index: a block of descriptors does not match its checksum");
  return std::make_pair(begin, end);
}

std::uint64_t PoseIndex::Fingerprint(const std::vector<float>& descriptors,
                                     const std::vector<std::int64_t>& ids,
                                     int dim) {
  XXH3_state_t* state = XXH3_createState();
  XXH3_64bits_reset(state);
  const std::uint64_t n = ids.size();
  const std::uint64_t d = dim > 0 ? static_cast<std::uint64_t>(dim) : 0;
  XXH3_64bits_update(state, &n, sizeof n);
  XXH3_64bits_update(state, &d, sizeof d);
  if (!ids.empty())
    XXH3_64bits_update(state, ids.data(), ids.size() * sizeof(std::int64_t));
  if (!descriptors.empty())
    XXH3_64bits_update(state, descriptors.data(),
                       descriptors.size() * sizeof(float));
  const std::uint64_t h = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  return h;
}

static Status CheckShape(const std::vector<float>& descriptors,
                         const std::vector<std::int64_t>& ids, int dim) {
  if (dim <= 0) {
    return Status::InvalidArgument(
        "pose index: dimension must be positive, "
        "got " +
        std::to_string(dim));
  }
  if (descriptors.size() != ids.size() * static_cast<std::size_t>(dim)) {
    return Status::InvalidArgument(
        "pose index: " + std::to_string(descriptors.size()) +
        " descriptor values do not make " + std::to_string(ids.size()) +
        " rows of " + std::to_string(dim));
  }
  if (ids.size() >= kMaxRows) {
    return Status::InvalidArgument("pose index: " + std::to_string(ids.size()) +
                                   " rows, at most 2^31 - 1 are indexed");
  }
  return Status::Ok();
}

Result<PoseIndex> PoseIndex::Build(std::vector<float> descriptors,
                                   std::vector<std::int64_t> ids, int dim,
                                   const PoseIndexOptions& options) {
  KINESPHERE_RETURN_IF_ERROR(CheckShape(descriptors, ids, dim));
  if (options.kind != PoseIndexOptions::Kind::kExact &&
      options.kind != PoseIndexOptions::Kind::kKdForest &&
      options.kind != PoseIndexOptions::Kind::kKMeans) {
    return Status::InvalidArgument("pose index: unknown index kind");
  }
  if (options.trees <= 0 || options.branching < 2 || options.checks <= 0) {
    return Status::InvalidArgument(
        "pose index: trees and checks must be positive, branching >= 2");
  }
  for (std::size_t i = 0; i < descriptors.size(); ++i) {
    if (!std::isfinite(descriptors[i])) {
      return Status::InvalidArgument(
          "pose index: row " + std::to_string(i / dim) + " (id " +
          std::to_string(ids[i / dim]) + ") has a non-finite value");
    }
  }
  PoseIndex index;
  Impl& impl = *index.impl_;
  impl.options = options;
  impl.dim = dim;
  impl.rows = ids.size();
  impl.fingerprint = Fingerprint(descriptors, ids, dim);
  impl.own_data = std::move(descriptors);
  impl.own_ids = std::move(ids);
  impl.data = impl.own_data.data();
  impl.ids = impl.own_ids.data();
  if (!UsesForest(options.kind, impl.rows)) return index;
  flann::Matrix<float> m(impl.own_data.data(), impl.rows,
                         static_cast<std::size_t>(dim));
  try {
    if (options.kind == PoseIndexOptions::Kind::kKMeans) {
      impl.kmeans = std::make_unique<flann::KMeansIndex<Distance>>(
          m, flann::KMeansIndexParams(options.branching, options.iterations,
                                      flann::FLANN_CENTERS_KMEANSPP, 0.2f));
      impl.kmeans->buildIndex();
      return index;
    }
    // FLANN builds the trees; they are searched flat (kd_forest_format.h).
    internal::KdForest built(m, flann::KDTreeIndexParams(options.trees));
    built.buildIndex();
    Result<internal::FlatKdForest> flat = internal::FlattenKdForest(
        built, impl.rows, static_cast<std::size_t>(dim));
    if (!flat.ok()) return flat.status();
    impl.own_forest = std::move(flat).value();
  } catch (const std::exception& e) {
    return Status::InvalidArgument(std::string("pose index: FLANN build "
                                               "failed: ") +
                                   e.what());
  }
  internal::KdForestView& v = impl.forest;
  v.nodes = impl.own_forest.nodes.data();
  v.tree_start = impl.own_forest.tree_start.data();
  v.trees = static_cast<int>(impl.own_forest.tree_start.size()) - 1;
  v.data = impl.data;
  v.rows = impl.rows;
  v.dim = static_cast<std::size_t>(dim);
  return index;
}

Status PoseIndex::CheckQuery(const std::vector<float>& query, int k) const {
  if (k <= 0) {
    return Status::InvalidArgument("pose search: k must be positive, got " +
                                   std::to_string(k));
  }
  if (impl_->rows != 0 &&
      query.size() != static_cast<std::size_t>(impl_->dim)) {
    return Status::InvalidArgument(
        "pose search: query has " + std::to_string(query.size()) +
        " values, the index has dimension " + std::to_string(impl_->dim));
  }
  return Status::Ok();
}

float PoseIndex::SquaredDistance(const float* row, const float* q,
                                 std::size_t d) {
  float s = 0;
  for (std::size_t a = 0; a < d; ++a) {
    const float diff = row[a] - q[a];
    s += diff * diff;
  }
  return s;
}

Result<std::vector<PoseIndex::RowHit>> PoseIndex::SearchExactRows(
    const std::vector<float>& query, int k) const {
  KINESPHERE_RETURN_IF_ERROR(CheckQuery(query, k));
  const Impl& impl = *impl_;
  std::vector<RowHit> out;
  if (impl.rows == 0) return out;
  const std::size_t n = impl.rows;
  const std::size_t d = static_cast<std::size_t>(impl.dim);
  if (impl.data_checked &&
      (!impl.data_checked->Check(impl.data, n * d * sizeof(float)) ||
       !impl.data_checked->Check(impl.ids, n * sizeof(std::int64_t))))
    return Status::Corrupt(
        "pose index: the stored descriptors do not match their checksums");
  const std::size_t kk = std::min<std::size_t>(static_cast<std::size_t>(k), n);
  // Max-heap of (squared distance, row) holding the best kk so far.
  std::priority_queue<std::pair<float, std::size_t>> heap;
  const float* q = query.data();
  for (std::size_t i = 0; i < n; ++i) {
    const float s = SquaredDistance(impl.data + i * d, q, d);
    if (heap.size() < kk) {
      heap.emplace(s, i);
    } else if (s < heap.top().first) {
      heap.pop();
      heap.emplace(s, i);
    }
  }
  out.resize(heap.size());
  for (std::size_t r = heap.size(); r-- > 0;) {
    out[r] = {heap.top().second, heap.top().first};
    heap.pop();
  }
  return out;
}

Result<std::vector<PoseIndex::RowHit>> PoseIndex::SearchRows(
    const std::vector<float>& query, int k, int checks) const {
  const Impl& impl = *impl_;
  if (impl.forest.trees == 0 && !impl.kmeans) return SearchExactRows(query, k);
  KINESPHERE_RETURN_IF_ERROR(CheckQuery(query, k));
  const std::size_t kk =
      std::min<std::size_t>(static_cast<std::size_t>(k), impl.rows);
  const int leaves = checks > 0 ? checks : impl.options.checks;
  std::vector<std::pair<float, std::size_t>> found;
  if (impl.kmeans) {
    std::vector<std::size_t> idx(kk);
    std::vector<float> dist(kk);
    flann::Matrix<float> qm(const_cast<float*>(query.data()), 1,
                            static_cast<std::size_t>(impl.dim));
    flann::Matrix<std::size_t> im(idx.data(), 1, kk);
    flann::Matrix<float> dm(dist.data(), 1, kk);
    flann::SearchParams params(leaves);
    params.cores = 1;  // FLANN's multi-core search needs OpenMP: never
    int n = 0;
    try {
      n = impl.kmeans->knnSearch(qm, im, dm, kk, params);
    } catch (const std::exception& e) {
      return Status::InvalidArgument(
          std::string("pose search: FLANN failed: ") + e.what());
    }
    for (std::size_t r = 0; r < kk && static_cast<int>(r) < n; ++r)
      if (idx[r] < impl.rows) found.emplace_back(dist[r], idx[r]);
  } else {
    KINESPHERE_RETURN_IF_ERROR(internal::SearchKdForest(
        impl.forest, query.data(), kk, leaves, &found));
  }
  std::vector<RowHit> out;
  out.reserve(found.size());
  for (const auto& [dist, row] : found) {
    // A mapped row's id is checked here, so that ids()[row] of every row
    // returned is what Save wrote.
    std::int64_t id;
    if (!impl.Id(row, &id))
      return Status::Corrupt(
          "pose index: the stored ids do not match their checksums");
    out.push_back({row, std::max(0.0f, dist)});
  }
  return out;
}

Result<std::vector<PoseNeighbor>> PoseIndex::Neighbors(
    Result<std::vector<RowHit>> rows) const {
  if (!rows.ok()) return rows.status();
  std::vector<PoseNeighbor> out;
  out.reserve(rows->size());
  for (const RowHit& h : *rows)
    out.push_back({impl_->ids[h.row], std::sqrt(h.squared)});
  return out;
}

Result<std::vector<PoseNeighbor>> PoseIndex::SearchExact(
    const std::vector<float>& query, int k) const {
  return Neighbors(SearchExactRows(query, k));
}

Result<std::vector<PoseNeighbor>> PoseIndex::Search(
    const std::vector<float>& query, int k, int checks) const {
  return Neighbors(SearchRows(query, k, checks));
}

Status PoseIndex::Verify() const {
  const Impl& impl = *impl_;
  if (impl.checked && !impl.checked->CheckAll())
    return Status::Corrupt("pose index: a block does not match its checksum");
  if (impl.forest.trees > 0)
    KINESPHERE_RETURN_IF_ERROR(internal::CheckKdForest(impl.forest));
  return Status::Ok();
}

Status PoseIndex::Save(const std::string& path, std::uint64_t tag) const {
  const Impl& impl = *impl_;
  if (impl.kmeans)
    return Status::Unsupported(
        path +
        ": only k-d forests are saved (a k-means tree could not be "
        "checked when read back)");
  if (impl.data_checked) {
    // Every byte written must be one that was checked.
    Status ok = Verify();
    if (!ok.ok()) return ok.WithContext(path);
  }
  const internal::KdForestView& f = impl.forest;
  if (f.trees > static_cast<int>(kMaxSavedTrees))
    return Status::Unsupported(path + ": at most " +
                               std::to_string(kMaxSavedTrees) +
                               " trees are saved");
  Header h;
  h.kind = static_cast<std::uint32_t>(impl.options.kind);
  h.rows = impl.rows;
  h.dim = static_cast<std::uint64_t>(impl.dim);
  h.fingerprint = impl.fingerprint;
  h.tag = tag;
  h.trees = static_cast<std::uint32_t>(f.trees);
  h.branching = static_cast<std::uint32_t>(impl.options.branching);
  if (f.trees > 0)
    h.tree_start.assign(f.tree_start, f.tree_start + f.trees + 1);
  const std::uint64_t node_count = f.trees > 0 ? f.tree_start[f.trees] : 0;
  h.layout = MakeLayout(h.rows, h.dim, node_count);
  h.file_size = h.layout.size;

  const std::string tmp = path + ".tmp";
  File file(std::fopen(tmp.c_str(), "wb"));
  if (!file) return Status::IOError(tmp + ": cannot create: " + ErrnoText());
  std::vector<unsigned char> head(kHeader, 0);
  bool ok = std::fwrite(head.data(), 1, kHeader, file.get()) == kHeader;
  BodyWriter body(file.get());
  if (ok) {
    body.Put(impl.ids, h.rows * sizeof(std::int64_t));
    body.PadTo(h.layout.data);
    body.Put(impl.data, h.rows * h.dim * sizeof(float));
    body.PadTo(h.layout.nodes);
    body.Put(f.nodes, node_count * sizeof(KdNode));
    body.PadTo(h.layout.table);
    body.Finish();
    ok = body.ok() && body.hashes().size() == h.layout.blocks;
  }
  if (ok && h.layout.blocks > 0) {
    const std::vector<std::uint64_t>& hashes = body.hashes();
    ok = std::fwrite(hashes.data(), 8, hashes.size(), file.get()) ==
         hashes.size();
    h.table_hash = XXH3_64bits(hashes.data(), hashes.size() * 8);
  } else {
    h.table_hash = XXH3_64bits(nullptr, 0);
  }
  EncodeHeader(h, head.data());
  ok = ok && std::fseek(file.get(), 0, SEEK_SET) == 0 &&
       std::fwrite(head.data(), 1, kHeader, file.get()) == kHeader;
  ok = (std::fflush(file.get()) == 0) && ok;
  const std::string err = ErrnoText();
  if (std::fclose(file.release()) != 0) ok = false;
  if (!ok) {
    std::remove(tmp.c_str());
    return Status::IOError(tmp + ": write failed: " + err);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string e = ErrnoText();
    std::remove(tmp.c_str());
    return Status::IOError(path + ": cannot replace: " + e);
  }
  return Status::Ok();
}

// Maps and checks a file written by Save: the header by its checksum, the
// layout against the shape, the block table by its checksum; the blocks
// themselves are checked as they are read (CheckedBytes). With `given` (a
// dataset the caller holds), the file must have been built from exactly
// that dataset, which is then searched instead of the stored copy; without,
// `tag` must match.
Result<PoseIndex> PoseIndex::ReadFile(const std::string& path,
                                      std::vector<float>* given_descriptors,
                                      std::vector<std::int64_t>* given_ids,
                                      int given_dim,
                                      std::optional<std::uint64_t> tag) {
  const bool given = given_descriptors != nullptr;
  if (given) {
    Status shape = CheckShape(*given_descriptors, *given_ids, given_dim);
    if (!shape.ok()) return shape.WithContext(path);
  }
  // Non-blocking, so that a FIFO at the path cannot hang the open; only a
  // regular file is read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT)
      return Status::NotFound(path + ": no such pose index file");
    return Status::IOError(path + ": cannot open: " + ErrnoText());
  }
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct stat st;
  if (fstat(fd, &st) != 0)
    return Status::IOError(path + ": cannot stat: " + ErrnoText());
  if (!S_ISREG(st.st_mode))
    return Status::InvalidArgument(
        path + ": not a regular file (a pose index is one)");
  const std::uint64_t file_size = static_cast<std::uint64_t>(st.st_size);
  std::vector<unsigned char> head(kHeader);
  auto read_at = [&](std::size_t n) {
    std::size_t got = 0;
    while (got < n) {
      const ssize_t r =
          ::pread(fd, head.data() + got, n - got, static_cast<off_t>(got));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) return false;
      got += static_cast<std::size_t>(r);
    }
    return true;
  };
  if (file_size < 12 || !read_at(12))
    return Status::Corrupt(path + ": not a pose index (truncated header: " +
                           std::to_string(file_size) + " bytes)");
  if (std::memcmp(head.data(), kMagic, 8) != 0)
    return Status::Corrupt(path + ": not a pose index (bad magic)");
  const std::uint32_t version = Get<std::uint32_t>(head.data() + 8);
  if (version != kVersion) {
    return Status::Unsupported(path + ": pose index format version " +
                               std::to_string(version) + ", expected " +
                               std::to_string(kVersion) + "; rebuild it");
  }
  if (file_size < kHeader || !read_at(kHeader))
    return Status::Corrupt(path + ": not a pose index (truncated header: " +
                           std::to_string(file_size) + " bytes)");
  const unsigned char* p = head.data();
  if (Get<std::uint64_t>(p + 120) != HeaderHash(p))
    return Status::Corrupt(path +
                           ": pose index header is corrupted (checksum "
                           "mismatch)");
  Header h;
  h.kind = Get<std::uint32_t>(p + 12);
  h.rows = Get<std::uint64_t>(p + 16);
  h.dim = Get<std::uint64_t>(p + 24);
  h.fingerprint = Get<std::uint64_t>(p + 32);
  h.file_size = Get<std::uint64_t>(p + 40);
  h.tag = Get<std::uint64_t>(p + 48);
  h.trees = Get<std::uint32_t>(p + 56);
  h.branching = Get<std::uint32_t>(p + 60);
  const std::uint64_t block = Get<std::uint64_t>(p + 64);
  h.table_hash = Get<std::uint64_t>(p + 104);
  // The header's checksum is public: everything it says is checked anyway.
  if (h.kind > 2)
    return Status::Corrupt(path + ": unknown index kind " +
                           std::to_string(h.kind));
  if (h.dim == 0 || h.dim > (1u << 16) || h.rows >= kMaxRows ||
      block != kBlock || h.trees > kMaxSavedTrees)
    return Status::Corrupt(
        path + ": implausible shape " + std::to_string(h.rows) + " x " +
        std::to_string(h.dim) + " (" + std::to_string(h.trees) + " trees)");
  if (given) {
    if (h.rows != given_ids->size() ||
        h.dim != static_cast<std::uint64_t>(given_dim)) {
      return Status::InvalidArgument(
          path + ": pose index was built for " + std::to_string(h.rows) +
          " descriptors of dimension " + std::to_string(h.dim) +
          ", the dataset has " + std::to_string(given_ids->size()) +
          " of dimension " + std::to_string(given_dim) + "; rebuild the index");
    }
    if (Fingerprint(*given_descriptors, *given_ids, given_dim) !=
        h.fingerprint) {
      return Status::InvalidArgument(path +
                                     ": pose index was built for different "
                                     "descriptors (fingerprint mismatch); "
                                     "rebuild the index");
    }
  } else if (tag && h.tag != *tag) {
    return Status::InvalidArgument(
        path +
        ": pose index was built for another state of the catalog; "
        "rebuild the index");
  }
  const auto kind = static_cast<PoseIndexOptions::Kind>(h.kind);
  if (kind == PoseIndexOptions::Kind::kKMeans)
    return Status::Corrupt(path + ": a k-means tree (never saved)");
  const std::uint64_t per_tree = h.rows == 0 ? 0 : 2 * h.rows - 1;
  if ((h.trees > 0) != UsesForest(kind, h.rows))
    return Status::Corrupt(path +
                           ": pose index payload does not match its "
                           "kind and size");
  for (std::uint32_t t = 0; t <= h.trees && h.trees > 0; ++t) {
    h.tree_start.push_back(Get<std::uint64_t>(p + kTreesAt + 8 * t));
    if (h.tree_start.back() != t * per_tree)
      return Status::Corrupt(path + ": tree " + std::to_string(t) +
                             " is not a tree over the " +
                             std::to_string(h.rows) + " points");
  }
  const std::uint64_t node_count = h.trees > 0 ? h.tree_start.back() : 0;
  h.layout = MakeLayout(h.rows, h.dim, node_count);
  if (Get<std::uint64_t>(p + 72) != h.layout.ids ||
      Get<std::uint64_t>(p + 80) != h.layout.data ||
      Get<std::uint64_t>(p + 88) != h.layout.nodes ||
      Get<std::uint64_t>(p + 96) != h.layout.table ||
      h.file_size != h.layout.size)
    return Status::Corrupt(path +
                           ": pose index sections do not match its shape");
  if (file_size != h.layout.size) {
    return Status::Corrupt(path + ": pose index is " +
                           std::to_string(file_size) + " bytes, expected " +
                           std::to_string(h.layout.size) +
                           " (truncated or extended)");
  }
  auto map = std::make_unique<Mapping>();
  map->size = static_cast<std::size_t>(file_size);
  map->addr = ::mmap(nullptr, map->size, PROT_READ, MAP_SHARED, fd, 0);
  if (map->addr == MAP_FAILED)
    return Status::IOError(path + ": cannot map: " + ErrnoText());
  const unsigned char* base = map->bytes();
  const auto* hashes =
      reinterpret_cast<const std::uint64_t*>(base + h.layout.table);
  if (XXH3_64bits(hashes, h.layout.blocks * 8) != h.table_hash)
    return Status::Corrupt(path +
                           ": pose index block table is corrupted "
                           "(checksum mismatch)");

  PoseIndex index;
  Impl& impl = *index.impl_;
  impl.options.kind = kind;
  if (h.trees > 0) impl.options.trees = static_cast<int>(h.trees);
  if (h.branching >= 2 && h.branching < (1u << 16))
    impl.options.branching = static_cast<int>(h.branching);
  impl.dim = static_cast<int>(h.dim);
  impl.rows = h.rows;
  impl.fingerprint = h.fingerprint;
  impl.checked = std::make_unique<CheckedBytes>(
      base + kHeader, h.layout.table - kHeader, hashes, kBlock);
  impl.tree_start = std::move(h.tree_start);
  if (given) {
    impl.own_data = std::move(*given_descriptors);
    impl.own_ids = std::move(*given_ids);
    impl.data = impl.own_data.data();
    impl.ids = impl.own_ids.data();
  } else {
    impl.data = reinterpret_cast<const float*>(base + h.layout.data);
    impl.ids = reinterpret_cast<const std::int64_t*>(base + h.layout.ids);
    impl.data_checked = impl.checked.get();
  }
  internal::KdForestView& v = impl.forest;
  if (h.trees > 0) {
    v.nodes = reinterpret_cast<const KdNode*>(base + h.layout.nodes);
    v.tree_start = impl.tree_start.data();
    v.trees = static_cast<int>(h.trees);
    v.data = impl.data;
    v.rows = impl.rows;
    v.dim = static_cast<std::size_t>(impl.dim);
    v.node_bytes = impl.checked.get();
    v.data_bytes = impl.data_checked;
  }
  impl.map = std::move(map);
  if (given) {
    // The caller's dataset replaces the stored copy: the whole file must be
    // what was written for it.
    Status ok = index.Verify();
    if (!ok.ok()) return ok.WithContext(path);
  }
  return index;
}

Result<PoseIndex> PoseIndex::Load(const std::string& path,
                                  std::vector<float> descriptors,
                                  std::vector<std::int64_t> ids, int dim) {
  return ReadFile(path, &descriptors, &ids, dim, std::nullopt);
}

Result<PoseIndex> PoseIndex::LoadStandalone(const std::string& path,
                                            std::uint64_t tag) {
  return ReadFile(path, nullptr, nullptr, 0, tag);
}

}  // namespace kinesphere
