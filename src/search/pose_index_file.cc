// The pose index's file, format 4 (src/search/pose_index_file.h).
#include "search/pose_index_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

#include "kinesphere/pose_index.h"

namespace kinesphere::internal::index_file {
namespace {

constexpr char kMagic[8] = {'K', 'S', 'P', 'O', 'S', 'E', 'I', 'X'};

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

std::uint64_t HeaderHash(const unsigned char* page) {
  unsigned char copy[kHeaderSize];
  std::memcpy(copy, page, kHeaderSize);
  std::memset(copy + 120, 0, 8);
  return XXH3_64bits(copy, kHeaderSize);
}

void EncodeHeader(const Header& h, unsigned char* out) {
  std::memset(out, 0, kHeaderSize);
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
  std::uint64_t at_ = kHeaderSize;  // file offset of the next byte
  bool ok_ = true;
  std::vector<std::uint64_t> hashes_;
};

// Writes `h` (its table hash filled here) and the body to the open `file`;
// false on a failed write.
bool WriteSections(std::FILE* file, Header& h, const std::int64_t* ids,
                   const float* data, const KdNode* nodes) {
  const std::uint64_t node_count = h.trees > 0 ? h.tree_start.back() : 0;
  std::vector<unsigned char> head(kHeaderSize, 0);
  bool ok = std::fwrite(head.data(), 1, kHeaderSize, file) == kHeaderSize;
  BodyWriter body(file);
  if (ok) {
    body.Put(ids, h.rows * sizeof(std::int64_t));
    body.PadTo(h.layout.data);
    body.Put(data, h.rows * h.dim * sizeof(float));
    body.PadTo(h.layout.nodes);
    body.Put(nodes, node_count * sizeof(KdNode));
    body.PadTo(h.layout.table);
    body.Finish();
    ok = body.ok() && body.hashes().size() == h.layout.blocks;
  }
  if (ok && h.layout.blocks > 0) {
    const std::vector<std::uint64_t>& hashes = body.hashes();
    ok = std::fwrite(hashes.data(), 8, hashes.size(), file) == hashes.size();
    h.table_hash = XXH3_64bits(hashes.data(), hashes.size() * 8);
  } else {
    h.table_hash = XXH3_64bits(nullptr, 0);
  }
  EncodeHeader(h, head.data());
  return ok && std::fseek(file, 0, SEEK_SET) == 0 &&
         std::fwrite(head.data(), 1, kHeaderSize, file) == kHeaderSize;
}

}  // namespace

Layout MakeLayout(std::uint64_t rows, std::uint64_t dim, std::uint64_t nodes) {
  Layout l;
  l.ids = kHeaderSize;
  l.data = Align(l.ids + rows * sizeof(std::int64_t), 64);
  l.nodes = Align(l.data + rows * dim * sizeof(float), 64);
  l.table = Align(l.nodes + nodes * sizeof(KdNode), 8);
  l.blocks = (l.table - kHeaderSize + kBlock - 1) / kBlock;
  l.size = l.table + l.blocks * 8;
  return l;
}

Mapping::~Mapping() {
  if (addr != MAP_FAILED) ::munmap(addr, size);
}

Status Write(const std::string& path, Header h, const std::int64_t* ids,
             const float* data, const KdNode* nodes) {
  const std::uint64_t node_count = h.trees > 0 ? h.tree_start.back() : 0;
  h.layout = MakeLayout(h.rows, h.dim, node_count);
  h.file_size = h.layout.size;
  const std::string tmp = path + ".tmp";
  File file(std::fopen(tmp.c_str(), "wb"));
  if (!file) return Status::IOError(tmp + ": cannot create: " + ErrnoText());
  bool ok = WriteSections(file.get(), h, ids, data, nodes);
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

Reader::Reader(Reader&& other) noexcept
    : path_(std::move(other.path_)),
      fd_(std::exchange(other.fd_, -1)),
      file_size_(other.file_size_),
      header_(std::move(other.header_)),
      head_(std::move(other.head_)) {}

Reader::~Reader() {
  if (fd_ >= 0) ::close(fd_);
}

Result<Reader> Reader::Open(const std::string& path) {
  // Non-blocking, so that a FIFO at the path cannot hang the open; only a
  // regular file is read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT)
      return Status::NotFound(path + ": no such pose index file");
    return Status::IOError(path + ": cannot open: " + ErrnoText());
  }
  Reader r(path, fd, 0);  // closes the file on every return
  struct stat st;
  if (fstat(fd, &st) != 0)
    return Status::IOError(path + ": cannot stat: " + ErrnoText());
  if (!S_ISREG(st.st_mode))
    return Status::InvalidArgument(
        path + ": not a regular file (a pose index is one)");
  r.file_size_ = static_cast<std::uint64_t>(st.st_size);
  std::vector<unsigned char>& head = r.head_;
  head.resize(kHeaderSize);
  auto read_at = [&](std::size_t n) {
    std::size_t got = 0;
    while (got < n) {
      const ssize_t read =
          ::pread(fd, head.data() + got, n - got, static_cast<off_t>(got));
      if (read < 0 && errno == EINTR) continue;
      if (read <= 0) return false;
      got += static_cast<std::size_t>(read);
    }
    return true;
  };
  const std::uint64_t file_size = r.file_size_;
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
  if (file_size < kHeaderSize || !read_at(kHeaderSize))
    return Status::Corrupt(path + ": not a pose index (truncated header: " +
                           std::to_string(file_size) + " bytes)");
  const unsigned char* p = head.data();
  if (Get<std::uint64_t>(p + 120) != HeaderHash(p))
    return Status::Corrupt(path +
                           ": pose index header is corrupted (checksum "
                           "mismatch)");
  Header& h = r.header_;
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
  return r;
}

Status Reader::CheckSections(bool forest) {
  Header& h = header_;
  const unsigned char* p = head_.data();
  const std::string& path = path_;
  if (static_cast<PoseIndexOptions::Kind>(h.kind) ==
      PoseIndexOptions::Kind::kKMeans)
    return Status::Corrupt(path + ": a k-means tree (never saved)");
  const std::uint64_t per_tree = h.rows == 0 ? 0 : 2 * h.rows - 1;
  if ((h.trees > 0) != forest)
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
  if (file_size_ != h.layout.size) {
    return Status::Corrupt(path + ": pose index is " +
                           std::to_string(file_size_) + " bytes, expected " +
                           std::to_string(h.layout.size) +
                           " (truncated or extended)");
  }
  return Status::Ok();
}

Result<std::unique_ptr<Mapping>> Reader::Map() const {
  auto map = std::make_unique<Mapping>();
  map->size = static_cast<std::size_t>(file_size_);
  map->addr = ::mmap(nullptr, map->size, PROT_READ, MAP_SHARED, fd_, 0);
  if (map->addr == MAP_FAILED)
    return Status::IOError(path_ + ": cannot map: " + ErrnoText());
  const auto* hashes = reinterpret_cast<const std::uint64_t*>(
      map->bytes() + header_.layout.table);
  if (XXH3_64bits(hashes, header_.layout.blocks * 8) != header_.table_hash)
    return Status::Corrupt(path_ +
                           ": pose index block table is corrupted "
                           "(checksum mismatch)");
  return map;
}

}  // namespace kinesphere::internal::index_file
