// kinesphere-serve's catalog connections (serve/catalog_pool.h).
#include "serve/catalog_pool.h"

#include <sys/stat.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace kinesphere::internal {
namespace {

struct Seen {
  bool exists = false;
  FileId id;
  std::int64_t size = 0;
};

// What is at `path` now; an error only for a failing stat (not for none).
Result<Seen> Look(const std::string& path) {
  struct stat st;
  Seen s;
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) return s;
    return Status::IOError(
        path + ": cannot look at the catalog file: " + std::strerror(errno));
  }
  s.exists = true;
  s.id = {static_cast<std::uint64_t>(st.st_dev),
          static_cast<std::uint64_t>(st.st_ino)};
  s.size = static_cast<std::int64_t>(st.st_size);
  return s;
}

}  // namespace

CatalogPool::CatalogPool(std::string path) : path_(std::move(path)) {}

CatalogPool::Lease::~Lease() {
  if (pool_ != nullptr && catalog_ != nullptr)
    pool_->Return(std::move(catalog_), gen_);
}

int CatalogPool::OldLeasesLocked() const {
  int n = 0;
  for (const auto& [gen, count] : leased_)
    if (gen != gen_) n += count;
  return n;
}

Result<CatalogPool::Lease> CatalogPool::Borrow(double drain_s) {
  for (int attempt = 0;; ++attempt) {
    Result<Seen> now = Look(path_);
    if (!now.ok()) return now.status();
    const Result<Seen> wal = Look(path_ + "-wal");
    std::vector<std::unique_ptr<Catalog>> dropped;  // closed unlocked
    int gen = 0;
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (!now->exists || !known_ || now->id != file_) {
        // Another file (or none): the connections to the old one go.
        if (known_) {
          ++changes_;
          ++gen_;
          old_wal_known_ = wal_known_;
          old_wal_ = wal_;
          wal_known_ = false;
        }
        dropped.swap(idle_);
        known_ = now->exists;
        file_ = now->id;
        if (!now->exists) {
          lock.unlock();
          dropped.clear();
          return Status::NotFound(
              path_ +
              ": the catalog is gone (deleted or moved away) since the "
              "server started; it answers again as soon as a catalog is "
              "there (restore it, or index again with kinesphere-index)");
        }
      }
      // Requests still reading the old file finish first: its connections
      // hold its log and shared memory open, which a connection to the new
      // file must not share.
      if (!returned_.wait_for(lock, std::chrono::duration<double>(drain_s),
                              [&] { return OldLeasesLocked() == 0; }))
        return Status::IOError(path_ +
                               ": the catalog file was replaced and the "
                               "requests still reading the old one have "
                               "not ended; try again in a moment");
      if (wal.ok() && wal->exists && wal->size > 0 && old_wal_known_ &&
          wal->id == old_wal_)
        return Status::IOError(
            path_ +
            ": the catalog file was replaced (a restored backup?) while the "
            "write-ahead log of the file it replaced, " +
            path_ +
            "-wal, is still beside it: SQLite would read that file's last "
            "changes into this one. Once no program has the old file open "
            "(stop kinesphere-index), remove " +
            path_ + "-wal and " + path_ +
            "-shm; the server then reads the new file.");
      old_wal_known_ = false;  // not there (or empty): forgotten
      if (wal.ok() && wal->exists) {
        wal_known_ = true;
        wal_ = wal->id;
      }
      gen = gen_;
      if (!idle_.empty()) {
        std::unique_ptr<Catalog> c = std::move(idle_.back());
        idle_.pop_back();
        ++leased_[gen];
        return Lease(this, std::move(c), gen);
      }
      ++leased_[gen];  // counted while it opens, so that a change waits
    }
    dropped.clear();
    Result<std::unique_ptr<Catalog>> c = Catalog::Open(path_, /*create=*/false);
    Result<Seen> after = Look(path_);
    if (c.ok() && after.ok() && after->exists && after->id == now->id)
      return Lease(this, std::move(c).value(), gen);
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (--leased_[gen] == 0) leased_.erase(gen);
    }
    returned_.notify_all();
    if (!c.ok()) return c.status();
    // The file was replaced while it opened: look again.
    if (attempt >= 2)
      return Status::IOError(path_ +
                             ": the catalog file keeps being replaced; try "
                             "again in a moment");
  }
}

void CatalogPool::Return(std::unique_ptr<Catalog> c, int gen) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (--leased_[gen] == 0) leased_.erase(gen);
    if (gen == gen_ && known_) {
      idle_.push_back(std::move(c));
      return;
    }
  }
  // Of a file no longer at the path: closed, then the waiting are told.
  c.reset();
  returned_.notify_all();
}

int CatalogPool::files_changed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return changes_;
}

}  // namespace kinesphere::internal
