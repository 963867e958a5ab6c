#include "search/kd_forest_format.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <flann/flann.hpp>
#include <stdexcept>
#include <vector>

#include "search/fast_l2.h"

namespace kinesphere::internal {
namespace {

// FLANN's serialisation into / out of a byte string, uncompressed.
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

class BytesLoadArchive
    : public flann::serialization::InputArchive<BytesLoadArchive> {
 public:
  explicit BytesLoadArchive(const std::string& in) : in_(in) {}
  template <typename T>
  void load(T& val) {
    Take(&val, sizeof(val));
  }
  template <typename T>
  void load_binary(T* ptr, std::size_t size) {
    Take(ptr, size);
  }
  bool done() const { return at_ == in_.size(); }

 private:
  void Take(void* dst, std::size_t n) {
    if (n > in_.size() - at_)
      throw std::runtime_error("pose index: FLANN section ends early");
    std::memcpy(dst, in_.data() + at_, n);
    at_ += n;
  }
  const std::string& in_;
  std::size_t at_ = 0;
};

// Reads the grammar of kd_forest_format.h.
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
  std::size_t at() const { return at_; }
  std::size_t left() const { return b_.size() - at_; }

 private:
  const std::string& b_;
  std::size_t at_ = 0;
};

Status Bad(const Parser& p, const std::string& what) {
  return Status::Corrupt("pose index: FLANN section, byte " +
                         std::to_string(p.at()) + ": " + what);
}

}  // namespace

std::string SaveKdForest(KdForest& forest) {
  std::string out;
  BytesSaveArchive ar(&out);
  ar& forest;
  return out;
}

Status CheckKdForest(const std::string& bytes, std::size_t rows,
                     std::size_t dim, int trees) {
  static_assert(sizeof(bool) == 1 && sizeof(std::size_t) == 8 &&
                    sizeof(int) == 4 && sizeof(float) == 4,
                "the FLANN section assumes LP64");
  Parser p(bytes);
  flann::IndexHeaderStruct h;
  char signature[24], version[16];
  std::int32_t data_type, index_type;
  if (!p.Read(&signature) || !p.Read(&version) || !p.Read(&data_type) ||
      !p.Read(&index_type) || !p.Read(&h.rows) || !p.Read(&h.cols) ||
      !p.Read(&h.compression) || !p.Read(&h.first_block_size))
    return Bad(p, "truncated header");
  if (std::strncmp(signature, FLANN_SIGNATURE_,
                   std::strlen(FLANN_SIGNATURE_)) != 0)
    return Bad(p, "not a FLANN index");
  if (data_type != flann::FLANN_FLOAT32 ||
      index_type != flann::FLANN_INDEX_KDTREE)
    return Bad(p, "not a k-d forest over floats");
  if (h.rows != rows || h.cols != dim)
    return Bad(p, "the header's shape " + std::to_string(h.rows) + " x " +
                      std::to_string(h.cols) + " is not the dataset's");
  std::uint64_t size, veclen, size_at_build, last_id, n_ids, removed_count;
  bool save_dataset, removed;
  if (!p.Read(&size) || !p.Read(&veclen) || !p.Read(&size_at_build) ||
      !p.ReadBool(&save_dataset))
    return Bad(p, "truncated index fields");
  if (size != rows || veclen != dim || size_at_build != rows || save_dataset)
    return Bad(p, "index fields do not describe the dataset");
  if (!p.Read(&last_id) || !p.Read(&n_ids)) return Bad(p, "truncated ids");
  if (n_ids != 0 && n_ids != rows) return Bad(p, "wrong number of ids");
  if (n_ids * 8 > p.left()) return Bad(p, "ids run past the end");
  for (std::uint64_t i = 0; i < n_ids; ++i) {
    std::uint64_t id = 0;
    if (!p.Read(&id) || id != i) return Bad(p, "ids are not the points' own");
  }
  if (!p.ReadBool(&removed) || !p.Read(&removed_count))
    return Bad(p, "truncated removal fields");
  if (removed || removed_count != 0) return Bad(p, "removed points");
  std::int32_t n_trees;
  if (!p.Read(&n_trees)) return Bad(p, "truncated tree count");
  if (n_trees != trees)
    return Bad(p, std::to_string(n_trees) + " trees, the header says " +
                      std::to_string(trees));
  // Each tree in preorder with an explicit stack: (depth) of nodes still to
  // read.
  const std::uint64_t max_nodes = 2 * static_cast<std::uint64_t>(rows) - 1;
  for (int t = 0; t < n_trees; ++t) {
    std::vector<int> pending = {0};
    std::uint64_t nodes = 0;
    while (!pending.empty()) {
      const int depth = pending.back();
      pending.pop_back();
      if (++nodes > max_nodes)
        return Bad(p, "tree " + std::to_string(t) + " has more nodes than " +
                          "a tree over the points can");
      std::int32_t divfeat;
      float divval;
      bool leaf;
      if (!p.Read(&divfeat) || !p.Read(&divval) || !p.ReadBool(&leaf))
        return Bad(p, "truncated node");
      if (leaf) {
        if (divfeat < 0 || static_cast<std::uint64_t>(divfeat) >= rows)
          return Bad(p, "a leaf names point " + std::to_string(divfeat) +
                            " of " + std::to_string(rows));
        continue;
      }
      if (divfeat < 0 || static_cast<std::uint64_t>(divfeat) >= dim ||
          !std::isfinite(divval))
        return Bad(p, "a split on dimension " + std::to_string(divfeat) +
                          " of " + std::to_string(dim));
      if (depth + 1 > kMaxKdDepth) return Bad(p, "a tree is too deep");
      pending.push_back(depth + 1);
      pending.push_back(depth + 1);
    }
  }
  if (p.left() != 0)
    return Bad(p, std::to_string(p.left()) + " bytes after the last tree");
  return Status::Ok();
}

Status LoadKdForest(const std::string& bytes, std::size_t rows, std::size_t dim,
                    int trees, KdForest& forest) {
  Status ok = CheckKdForest(bytes, rows, dim, trees);
  if (!ok.ok()) return ok;
  try {
    BytesLoadArchive ar(bytes);
    ar& forest;
    if (!ar.done())
      return Status::Corrupt("pose index: FLANN read less than it wrote");
  } catch (const std::exception& e) {
    return Status::Corrupt(std::string("pose index: FLANN could not load the "
                                       "forest: ") +
                           e.what());
  }
  return Status::Ok();
}

}  // namespace kinesphere::internal
