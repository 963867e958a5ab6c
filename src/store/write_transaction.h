// A write transaction of a catalog (internal to the store), in the manner
// of RAII locks: BEGIN IMMEDIATE when made, COMMIT on Commit(), ROLLBACK
// when destroyed uncommitted, so that an error's early return never leaves
// a write half done and no rollback path is written by hand.
#ifndef KINESPHERE_STORE_WRITE_TRANSACTION_H_
#define KINESPHERE_STORE_WRITE_TRANSACTION_H_

#include "kinesphere/catalog.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

class WriteTransaction {
 public:
  // Begins; status() says whether it did (SQLite's busy timeout waits for
  // another writer first).
  explicit WriteTransaction(Catalog& catalog);
  // Rolls back unless committed (a failed rollback leaves nothing to do:
  // SQLite then rolls back itself).
  ~WriteTransaction();
  WriteTransaction(const WriteTransaction&) = delete;
  WriteTransaction& operator=(const WriteTransaction&) = delete;

  const Status& status() const { return status_; }
  // Commits; an error (the disk full) leaves the transaction to roll back.
  Status Commit();

 private:
  Catalog& catalog_;
  Status status_;
  bool open_ = false;
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_STORE_WRITE_TRANSACTION_H_
