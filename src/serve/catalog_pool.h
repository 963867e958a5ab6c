// kinesphere-serve's read-only catalog connections: one per request at a
// time, kept between requests, and always of the file that is at the
// catalog's path now.
//
// A connection keeps reading the file it opened, even after that file is
// deleted or another is moved over its path (a backup restored with mv):
// its answers would be those of a file nobody can see. So every Borrow
// first looks at the path (a stat): when the file there is not the one the
// kept connections opened (device and inode), they are closed, those lent
// out are waited for (each request is bounded), and a new one is opened on
// the new file; when there is no file, Borrow fails with kNotFound saying
// the catalog is gone since the server started, and answers resume when a
// catalog is there again.
//
// One case is refused (kIOError): the old file's write-ahead log
// (PATH-wal, with frames in it) still beside the new file. SQLite would
// take it for the new file's and read the old file's last changes into it
// (a stale answer, or a damaged one). The message says how to clear it.
//
// Thread-safe.
#ifndef KINESPHERE_SERVE_CATALOG_POOL_H_
#define KINESPHERE_SERVE_CATALOG_POOL_H_

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// A file's identity: its device and inode.
struct FileId {
  std::uint64_t dev = 0, ino = 0;
  bool operator==(const FileId& o) const {
    return dev == o.dev && ino == o.ino;
  }
  bool operator!=(const FileId& o) const { return !(*this == o); }
};

class CatalogPool {
 public:
  explicit CatalogPool(std::string path);
  CatalogPool(const CatalogPool&) = delete;
  CatalogPool& operator=(const CatalogPool&) = delete;

  // A connection for one request; back to the pool when destroyed (closed
  // instead when the file changed meanwhile).
  class Lease {
   public:
    Lease(Lease&& o) noexcept
        : pool_(o.pool_), catalog_(std::move(o.catalog_)), gen_(o.gen_) {
      o.pool_ = nullptr;
    }
    Lease& operator=(Lease&&) = delete;
    ~Lease();
    Catalog& operator*() { return *catalog_; }
    Catalog* operator->() { return catalog_.get(); }

   private:
    friend class CatalogPool;
    Lease(CatalogPool* pool, std::unique_ptr<Catalog> c, int gen)
        : pool_(pool), catalog_(std::move(c)), gen_(gen) {}
    CatalogPool* pool_;
    std::unique_ptr<Catalog> catalog_;
    int gen_;
  };

  // A connection to the catalog file now at the path. Errors: NotFound
  // "... is gone ..." (deleted or moved away); IOError for the old file's
  // log beside a new one, or when the requests still reading a replaced
  // file do not end within `drain_s`; Catalog::Open's (a file that is not
  // a catalog; out of file descriptors).
  Result<Lease> Borrow(double drain_s = 30);

  // How many times another file (or none) was found at the path (tests).
  int files_changed() const;

 private:
  void Return(std::unique_ptr<Catalog> c, int gen);
  int OldLeasesLocked() const;

  const std::string path_;
  mutable std::mutex mu_;
  std::condition_variable returned_;
  bool known_ = false;  // whether file_ names the file the connections read
  FileId file_;
  int gen_ = 0;  // grows whenever the file at the path changes
  // The write-ahead log seen beside file_ (its identity), and the one of
  // the file before it, which must not be read with a new file.
  bool wal_known_ = false, old_wal_known_ = false;
  FileId wal_, old_wal_;
  int changes_ = 0;
  std::vector<std::unique_ptr<Catalog>> idle_;  // of gen_
  std::map<int, int> leased_;                   // generation -> lent out
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_SERVE_CATALOG_POOL_H_
