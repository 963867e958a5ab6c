// PoseIndex: a FLANN-built k-d forest (searched as flat arrays, in memory or
// in a memory-mapped file), a FLANN k-means tree, or brute force
// (include/kinesphere/pose_index.h).
#include "kinesphere/pose_index.h"

#include <xxhash.h>

#include <algorithm>
#include <cmath>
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
#include "search/pose_index_file.h"

namespace kinesphere {
namespace {

using Distance = flann::L2<float>;
using FlannIndex = flann::NNIndex<Distance>;
using internal::CheckedBytes;
using internal::KdNode;

using internal::index_file::kMaxRows;
// Below this many rows approximate kinds are searched by brute force (FLANN
// gains nothing there, and its k-means tree needs more points than branches).
constexpr std::size_t kMinFlannRows = 256;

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
  std::unique_ptr<internal::index_file::Mapping> map;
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

  // Searches the mapped file `mapped` of header `h` (its sections checked);
  // with `given_*`, the caller's dataset instead of the file's copy.
  void Use(internal::index_file::Header h,
           std::unique_ptr<internal::index_file::Mapping> mapped,
           std::vector<float>* given_descriptors,
           std::vector<std::int64_t>* given_ids);

  // Row i's id, or nothing when its bytes do not match their checksum.
  bool Id(std::size_t i, std::int64_t* id) const {
    if (data_checked && !data_checked->Check(ids + i, sizeof(std::int64_t)))
      return false;
    *id = ids[i];
    return true;
  }
};

void PoseIndex::Impl::Use(internal::index_file::Header h,
                          std::unique_ptr<internal::index_file::Mapping> mapped,
                          std::vector<float>* given_descriptors,
                          std::vector<std::int64_t>* given_ids) {
  using internal::index_file::kBlock;
  using internal::index_file::kHeaderSize;
  const unsigned char* base = mapped->bytes();
  const auto* hashes =
      reinterpret_cast<const std::uint64_t*>(base + h.layout.table);
  options.kind = static_cast<PoseIndexOptions::Kind>(h.kind);
  if (h.trees > 0) options.trees = static_cast<int>(h.trees);
  if (h.branching >= 2 && h.branching < (1u << 16))
    options.branching = static_cast<int>(h.branching);
  dim = static_cast<int>(h.dim);
  rows = h.rows;
  fingerprint = h.fingerprint;
  checked = std::make_unique<CheckedBytes>(
      base + kHeaderSize, h.layout.table - kHeaderSize, hashes, kBlock);
  tree_start = std::move(h.tree_start);
  if (given_descriptors) {
    own_data = std::move(*given_descriptors);
    own_ids = std::move(*given_ids);
    data = own_data.data();
    ids = own_ids.data();
  } else {
    data = reinterpret_cast<const float*>(base + h.layout.data);
    ids = reinterpret_cast<const std::int64_t*>(base + h.layout.ids);
    data_checked = checked.get();
  }
  if (h.trees > 0) {
    forest.nodes = reinterpret_cast<const KdNode*>(base + h.layout.nodes);
    forest.tree_start = tree_start.data();
    forest.trees = static_cast<int>(h.trees);
    forest.data = data;
    forest.rows = rows;
    forest.dim = static_cast<std::size_t>(dim);
    forest.node_bytes = checked.get();
    forest.data_bytes = data_checked;
  }
  map = std::move(mapped);
}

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
  if (f.trees > static_cast<int>(internal::index_file::kMaxSavedTrees))
    return Status::Unsupported(
        path + ": at most " +
        std::to_string(internal::index_file::kMaxSavedTrees) +
        " trees are saved");
  internal::index_file::Header h;
  h.kind = static_cast<std::uint32_t>(impl.options.kind);
  h.rows = impl.rows;
  h.dim = static_cast<std::uint64_t>(impl.dim);
  h.fingerprint = impl.fingerprint;
  h.tag = tag;
  h.trees = static_cast<std::uint32_t>(f.trees);
  h.branching = static_cast<std::uint32_t>(impl.options.branching);
  if (f.trees > 0)
    h.tree_start.assign(f.tree_start, f.tree_start + f.trees + 1);
  return internal::index_file::Write(path, std::move(h), impl.ids, impl.data,
                                     f.nodes);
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
  Result<internal::index_file::Reader> reader =
      internal::index_file::Reader::Open(path);
  if (!reader.ok()) return reader.status();
  const internal::index_file::Header& h = reader->header();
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
  KINESPHERE_RETURN_IF_ERROR(reader->CheckSections(UsesForest(kind, h.rows)));
  Result<std::unique_ptr<internal::index_file::Mapping>> map = reader->Map();
  if (!map.ok()) return map.status();
  PoseIndex index;
  index.impl_->Use(reader->header(), std::move(map).value(), given_descriptors,
                   given_ids);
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
