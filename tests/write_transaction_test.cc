// The catalog's write transactions (src/store/write_transaction.h): begun
// when made, rolled back when destroyed uncommitted.
#include "store/write_transaction.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <memory>
#include <string>

#include "kinesphere/catalog.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

using ::kinesphere::testing::TempDir;

// Whether another connection can take the write lock of `db` now (no busy
// wait).
bool OthersCanWrite(const std::string& db) {
  sqlite3* raw = nullptr;
  EXPECT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  const bool ok = sqlite3_exec(raw, "BEGIN IMMEDIATE", nullptr, nullptr,
                               nullptr) == SQLITE_OK;
  if (ok) sqlite3_exec(raw, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(raw);
  return ok;
}

TEST(WriteTransaction, HoldsTheWriteLockUntilCommittedOrDestroyed) {
  TempDir dir;
  const std::string db = dir.file("k.db");
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(db, true);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_TRUE(OthersCanWrite(db));
  {
    WriteTransaction tx(**c);
    ASSERT_TRUE(tx.status().ok()) << tx.status().message();
    EXPECT_FALSE(OthersCanWrite(db));
    // One at a time on a connection: a second one says why it cannot.
    WriteTransaction nested(**c);
    EXPECT_FALSE(nested.status().ok());
    EXPECT_NE(nested.status().message().find(db), std::string::npos)
        << nested.status().message();
  }  // destroyed uncommitted: rolled back
  EXPECT_TRUE(OthersCanWrite(db));
  {
    WriteTransaction tx(**c);
    ASSERT_TRUE(tx.status().ok());
    EXPECT_TRUE(tx.Commit().ok());
    EXPECT_TRUE(OthersCanWrite(db));
  }  // committed: nothing rolled back
  EXPECT_TRUE((*c)->Generation().ok());
}

}  // namespace
}  // namespace kinesphere::internal
