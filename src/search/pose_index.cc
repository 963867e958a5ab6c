// PoseIndex: FLANN k-d forest / k-means tree or brute force, with a checked
// file format (see include/kinesphere/pose_index.h).
#include "kinesphere/pose_index.h"

#include <fcntl.h>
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
#include <optional>
#include <queue>
#include <string>
#include <utility>
#include <vector>

#include "search/fast_l2.h"
#include "search/kd_forest_format.h"

namespace kinesphere {
namespace {

using Distance = internal::FastL2;
using FlannIndex = flann::NNIndex<Distance>;

constexpr char kMagic[8] = {'K', 'S', 'P', 'O', 'S', 'E', 'I', 'X'};
// 3: the k-d forest in our checked format (kd_forest_format.h), not FLANN's.
constexpr std::uint32_t kVersion = 3;
constexpr std::size_t kHeaderSize = 96;
// Below this many rows approximate kinds are searched by brute force (FLANN
// gains nothing there, and its k-means tree needs more points than branches).
constexpr std::size_t kMinFlannRows = 256;

struct Header {
  std::uint32_t kind = 0;
  std::uint64_t rows = 0;
  std::uint64_t dim = 0;
  std::uint64_t fingerprint = 0;
  std::uint64_t body_size = 0;
  std::uint64_t body_hash = 0;
  std::uint32_t trees = 0;
  std::uint32_t branching = 0;
  std::uint64_t tag = 0;
  std::uint64_t flann_size = 0;
};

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

void EncodeHeader(const Header& h, unsigned char* out) {
  std::memset(out, 0, kHeaderSize);
  std::memcpy(out, kMagic, 8);
  Put<std::uint32_t>(out + 8, kVersion);
  Put<std::uint32_t>(out + 12, h.kind);
  Put<std::uint64_t>(out + 16, h.rows);
  Put<std::uint64_t>(out + 24, h.dim);
  Put<std::uint64_t>(out + 32, h.fingerprint);
  Put<std::uint64_t>(out + 40, h.body_size);
  Put<std::uint64_t>(out + 48, h.body_hash);
  Put<std::uint32_t>(out + 56, h.trees);
  Put<std::uint32_t>(out + 60, h.branching);
  Put<std::uint64_t>(out + 64, h.tag);
  Put<std::uint64_t>(out + 72, h.flann_size);
}

std::string ErrnoText() { return std::strerror(errno); }

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

bool UsesFlann(PoseIndexOptions::Kind kind, std::size_t rows) {
  return kind != PoseIndexOptions::Kind::kExact && rows >= kMinFlannRows;
}

// Creates the (unbuilt) FLANN index of `kind` over `data`.
std::unique_ptr<FlannIndex> MakeFlann(const PoseIndexOptions& o, float* data,
                                      std::size_t rows, int dim) {
  flann::Matrix<float> m(data, rows, static_cast<std::size_t>(dim));
  if (o.kind == PoseIndexOptions::Kind::kKMeans) {
    return std::make_unique<flann::KMeansIndex<Distance>>(
        m, flann::KMeansIndexParams(o.branching, o.iterations,
                                    flann::FLANN_CENTERS_KMEANSPP, 0.2f));
  }
  return std::make_unique<flann::KDTreeIndex<Distance>>(
      m, flann::KDTreeIndexParams(o.trees));
}

}  // namespace

struct PoseIndex::Impl {
  PoseIndexOptions options;
  int dim = 0;
  std::vector<float> data;
  std::vector<std::int64_t> ids;
  std::uint64_t fingerprint = 0;
  std::unique_ptr<FlannIndex> flann;  // null: brute force
};

PoseIndex::PoseIndex() : impl_(std::make_unique<Impl>()) {}
PoseIndex::~PoseIndex() = default;
PoseIndex::PoseIndex(PoseIndex&&) noexcept = default;
PoseIndex& PoseIndex::operator=(PoseIndex&&) noexcept = default;

std::size_t PoseIndex::size() const { return impl_ ? impl_->ids.size() : 0; }
int PoseIndex::dim() const { return impl_ ? impl_->dim : 0; }
const std::vector<float>& PoseIndex::descriptors() const { return impl_->data; }
const std::vector<std::int64_t>& PoseIndex::ids() const { return impl_->ids; }
std::uint64_t PoseIndex::fingerprint() const {
  return impl_ ? impl_->fingerprint : 0;
}
const PoseIndexOptions& PoseIndex::options() const { return impl_->options; }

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
  impl.fingerprint = Fingerprint(descriptors, ids, dim);
  impl.data = std::move(descriptors);
  impl.ids = std::move(ids);
  if (UsesFlann(options.kind, impl.ids.size())) {
    try {
      impl.flann = MakeFlann(options, impl.data.data(), impl.ids.size(), dim);
      impl.flann->buildIndex();
    } catch (const std::exception& e) {
      return Status::InvalidArgument(std::string("pose index: FLANN build "
                                                 "failed: ") +
                                     e.what());
    }
  }
  return index;
}

Status PoseIndex::CheckQuery(const std::vector<float>& query, int k) const {
  if (k <= 0) {
    return Status::InvalidArgument("pose search: k must be positive, got " +
                                   std::to_string(k));
  }
  if (!impl_->ids.empty() &&
      query.size() != static_cast<std::size_t>(impl_->dim)) {
    return Status::InvalidArgument(
        "pose search: query has " + std::to_string(query.size()) +
        " values, the index has dimension " + std::to_string(impl_->dim));
  }
  return Status::Ok();
}

Result<std::vector<PoseIndex::RowHit>> PoseIndex::SearchExactRows(
    const std::vector<float>& query, int k) const {
  KINESPHERE_RETURN_IF_ERROR(CheckQuery(query, k));
  const Impl& impl = *impl_;
  std::vector<RowHit> out;
  if (impl.ids.empty()) return out;
  const std::size_t n = impl.ids.size();
  const std::size_t d = static_cast<std::size_t>(impl.dim);
  const std::size_t kk = std::min<std::size_t>(static_cast<std::size_t>(k), n);
  // Max-heap of (squared distance, row) holding the best kk so far.
  std::priority_queue<std::pair<float, std::size_t>> heap;
  const float* q = query.data();
  for (std::size_t i = 0; i < n; ++i) {
    const float s = SquaredDistance(impl.data.data() + i * d, q, d);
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

float PoseIndex::SquaredDistance(const float* row, const float* q,
                                 std::size_t d) {
  float s = 0;
  for (std::size_t a = 0; a < d; ++a) {
    const float diff = row[a] - q[a];
    s += diff * diff;
  }
  return s;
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

Result<std::vector<PoseIndex::RowHit>> PoseIndex::SearchRows(
    const std::vector<float>& query, int k, int checks) const {
  const Impl& impl = *impl_;
  if (!impl.flann) return SearchExactRows(query, k);
  KINESPHERE_RETURN_IF_ERROR(CheckQuery(query, k));
  const std::size_t kk =
      std::min<std::size_t>(static_cast<std::size_t>(k), impl.ids.size());
  std::vector<std::size_t> idx(kk);
  std::vector<float> dist(kk);
  flann::Matrix<float> qm(const_cast<float*>(query.data()), 1,
                          static_cast<std::size_t>(impl.dim));
  flann::Matrix<std::size_t> im(idx.data(), 1, kk);
  flann::Matrix<float> dm(dist.data(), 1, kk);
  flann::SearchParams params(checks > 0 ? checks : impl.options.checks);
  params.cores = 1;  // FLANN's multi-core search needs OpenMP: never
  int found = 0;
  try {
    found = impl.flann->knnSearch(qm, im, dm, kk, params);
  } catch (const std::exception& e) {
    return Status::InvalidArgument(std::string("pose search: FLANN failed: ") +
                                   e.what());
  }
  std::vector<RowHit> out;
  out.reserve(kk);
  for (std::size_t r = 0; r < kk && static_cast<int>(r) < found; ++r) {
    if (idx[r] >= impl.ids.size()) continue;  // unfilled slot
    out.push_back({idx[r], std::max(0.0f, dist[r])});
  }
  return out;
}

Result<std::vector<PoseNeighbor>> PoseIndex::Search(
    const std::vector<float>& query, int k, int checks) const {
  if (!impl_->flann) return SearchExact(query, k);
  return Neighbors(SearchRows(query, k, checks));
}

Status PoseIndex::Save(const std::string& path, std::uint64_t tag) const {
  const Impl& impl = *impl_;
  // FLANN's payload into memory first, to checksum it.
  std::string forest;
  if (impl.flann) {
    if (impl.options.kind != PoseIndexOptions::Kind::kKdForest)
      return Status::Unsupported(
          path +
          ": only k-d forests are saved (a k-means tree could not be "
          "checked when read back)");
    try {
      forest =
          internal::SaveKdForest(static_cast<internal::KdForest&>(*impl.flann));
    } catch (const std::exception& e) {
      return Status::IOError(
          path + ": FLANN could not serialize the index: " + e.what());
    }
  }
  const char* buf = forest.data();
  const std::size_t buf_size = forest.size();
  const std::size_t ids_bytes = impl.ids.size() * sizeof(std::int64_t);
  const std::size_t data_bytes = impl.data.size() * sizeof(float);
  Header h;
  h.kind = static_cast<std::uint32_t>(impl.options.kind);
  h.rows = impl.ids.size();
  h.dim = static_cast<std::uint64_t>(impl.dim);
  h.fingerprint = impl.fingerprint;
  h.body_size = ids_bytes + data_bytes + buf_size;
  h.flann_size = buf_size;
  h.tag = tag;
  {
    XXH3_state_t* state = XXH3_createState();
    XXH3_64bits_reset(state);
    if (ids_bytes) XXH3_64bits_update(state, impl.ids.data(), ids_bytes);
    if (data_bytes) XXH3_64bits_update(state, impl.data.data(), data_bytes);
    if (buf_size) XXH3_64bits_update(state, buf, buf_size);
    h.body_hash = XXH3_64bits_digest(state);
    XXH3_freeState(state);
  }
  h.trees = static_cast<std::uint32_t>(impl.options.trees);
  h.branching = static_cast<std::uint32_t>(impl.options.branching);
  unsigned char head[kHeaderSize];
  EncodeHeader(h, head);

  const std::string tmp = path + ".tmp";
  File f(std::fopen(tmp.c_str(), "wb"));
  if (!f) return Status::IOError(tmp + ": cannot create: " + ErrnoText());
  bool ok = std::fwrite(head, 1, kHeaderSize, f.get()) == kHeaderSize;
  if (ok && ids_bytes)
    ok = std::fwrite(impl.ids.data(), 1, ids_bytes, f.get()) == ids_bytes;
  if (ok && data_bytes)
    ok = std::fwrite(impl.data.data(), 1, data_bytes, f.get()) == data_bytes;
  if (ok && buf_size) ok = std::fwrite(buf, 1, buf_size, f.get()) == buf_size;
  ok = (std::fflush(f.get()) == 0) && ok;
  const std::string err = ErrnoText();
  if (std::fclose(f.release()) != 0) ok = false;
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

// Reads and checks a file written by Save. With `given` (a dataset the
// caller holds), the file must have been built from exactly that dataset
// and the stored copy is only checksummed; without, the stored dataset is
// read and `tag` must match. Either way nothing reaches FLANN before the
// whole body's checksum matched.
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
  struct stat st;
  if (fstat(fd, &st) != 0) {
    const std::string e = ErrnoText();
    ::close(fd);
    return Status::IOError(path + ": cannot stat: " + e);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return Status::InvalidArgument(
        path + ": not a regular file (a pose index is one)");
  }
  File f(fdopen(fd, "rb"));
  if (!f) {
    const std::string e = ErrnoText();
    ::close(fd);
    return Status::IOError(path + ": cannot open: " + e);
  }
  const std::uint64_t file_size = static_cast<std::uint64_t>(st.st_size);
  unsigned char head[kHeaderSize];
  if (file_size < 12 || std::fread(head, 1, 12, f.get()) != 12)
    return Status::Corrupt(path + ": not a pose index (truncated header: " +
                           std::to_string(file_size) + " bytes)");
  if (std::memcmp(head, kMagic, 8) != 0)
    return Status::Corrupt(path + ": not a pose index (bad magic)");
  const std::uint32_t version = Get<std::uint32_t>(head + 8);
  if (version != kVersion) {
    return Status::Unsupported(path + ": pose index format version " +
                               std::to_string(version) + ", expected " +
                               std::to_string(kVersion) + "; rebuild it");
  }
  if (file_size < kHeaderSize ||
      std::fread(head + 12, 1, kHeaderSize - 12, f.get()) != kHeaderSize - 12)
    return Status::Corrupt(path + ": not a pose index (truncated header: " +
                           std::to_string(file_size) + " bytes)");
  Header h;
  h.kind = Get<std::uint32_t>(head + 12);
  h.rows = Get<std::uint64_t>(head + 16);
  h.dim = Get<std::uint64_t>(head + 24);
  h.fingerprint = Get<std::uint64_t>(head + 32);
  h.body_size = Get<std::uint64_t>(head + 40);
  h.body_hash = Get<std::uint64_t>(head + 48);
  h.trees = Get<std::uint32_t>(head + 56);
  h.branching = Get<std::uint32_t>(head + 60);
  h.tag = Get<std::uint64_t>(head + 64);
  h.flann_size = Get<std::uint64_t>(head + 72);
  if (h.kind > 2)
    return Status::Corrupt(path + ": unknown index kind " +
                           std::to_string(h.kind));
  if (h.dim == 0 || h.dim > (1u << 16) || h.rows > (std::uint64_t{1} << 40))
    return Status::Corrupt(path + ": implausible shape " +
                           std::to_string(h.rows) + " x " +
                           std::to_string(h.dim));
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
  const std::uint64_t ids_bytes = h.rows * sizeof(std::int64_t);
  const std::uint64_t data_bytes = h.rows * h.dim * sizeof(float);
  if (h.body_size != ids_bytes + data_bytes + h.flann_size ||
      file_size != kHeaderSize + h.body_size) {
    return Status::Corrupt(
        path + ": pose index is " + std::to_string(file_size) +
        " bytes, expected " +
        std::to_string(kHeaderSize + ids_bytes + data_bytes + h.flann_size) +
        " (truncated or extended)");
  }
  // The stored dataset: into the index's vectors (or a scratch buffer when
  // the caller gave it), checksummed on the way, then FLANN's payload.
  std::vector<std::int64_t> ids;
  std::vector<float> data;
  XXH3_state_t* state = XXH3_createState();
  XXH3_64bits_reset(state);
  bool read_ok = true;
  auto read_hashed = [&](void* dst, std::uint64_t bytes) {
    if (bytes && std::fread(dst, 1, bytes, f.get()) != bytes) read_ok = false;
    if (read_ok && bytes) XXH3_64bits_update(state, dst, bytes);
  };
  std::vector<char> chunk(1 << 20);
  auto skim_hashed = [&](std::uint64_t bytes) {
    while (read_ok && bytes > 0) {
      const std::size_t want = static_cast<std::size_t>(
          std::min<std::uint64_t>(bytes, chunk.size()));
      read_hashed(chunk.data(), want);
      bytes -= want;
    }
  };
  if (given) {
    skim_hashed(ids_bytes + data_bytes);
  } else {
    ids.resize(h.rows);
    data.resize(h.rows * h.dim);
    read_hashed(ids.data(), ids_bytes);
    read_hashed(data.data(), data_bytes);
  }
  std::string forest;
  if (read_ok && h.flann_size > 0) {
    forest.resize(h.flann_size);
    read_hashed(forest.data(), h.flann_size);
  }
  const std::uint64_t digest = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  if (!read_ok) return Status::IOError(path + ": read failed: " + ErrnoText());
  if (digest != h.body_hash)
    return Status::Corrupt(path +
                           ": pose index is corrupted (checksum mismatch)");
  PoseIndexOptions options;
  options.kind = static_cast<PoseIndexOptions::Kind>(h.kind);
  if (h.trees > 0 && h.trees < (1u << 16))
    options.trees = static_cast<int>(h.trees);
  if (h.branching >= 2 && h.branching < (1u << 16))
    options.branching = static_cast<int>(h.branching);

  PoseIndex index;
  Impl& impl = *index.impl_;
  impl.options = options;
  impl.dim = static_cast<int>(h.dim);
  impl.fingerprint = h.fingerprint;
  impl.data = given ? std::move(*given_descriptors) : std::move(data);
  impl.ids = given ? std::move(*given_ids) : std::move(ids);
  const bool wants_flann = UsesFlann(options.kind, impl.ids.size());
  if (wants_flann != (h.flann_size > 0)) {
    return Status::Corrupt(path +
                           ": pose index payload does not match its "
                           "kind and size");
  }
  if (wants_flann) {
    if (options.kind != PoseIndexOptions::Kind::kKdForest)
      return Status::Unsupported(path + ": only k-d forests are read back");
    try {
      impl.flann =
          MakeFlann(options, impl.data.data(), impl.ids.size(), impl.dim);
    } catch (const std::exception& e) {
      return Status::Corrupt(path + ": FLANN: " + e.what());
    }
    Status loaded = internal::LoadKdForest(
        forest, impl.ids.size(), static_cast<std::size_t>(impl.dim),
        options.trees, static_cast<internal::KdForest&>(*impl.flann));
    if (!loaded.ok()) {
      impl.flann.reset();
      return loaded.WithContext(path);
    }
    if (impl.flann->size() != impl.ids.size() ||
        impl.flann->veclen() != static_cast<std::size_t>(impl.dim)) {
      return Status::Corrupt(path +
                             ": FLANN index does not match the "
                             "dataset's shape");
    }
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
