// Tests for store/checkpointer.h: WAL checkpoints on their own thread.
#include "store/checkpointer.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "raw_db.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

using kinesphere::testing::RawDb;
using kinesphere::testing::TempDir;

// `db` in WAL mode with one table, t (b BLOB).
void MakeWalTable(RawDb& db) {
  db.Exec("PRAGMA journal_mode = WAL");
  db.Exec("CREATE TABLE t (b BLOB)");
}

// `commits` commits of `rows` rows of 1 KiB into t.
void WriteCommits(RawDb& db, int commits, int rows) {
  for (int c = 0; c < commits; ++c) {
    db.Exec("BEGIN");
    for (int r = 0; r < rows; ++r)
      db.Exec("INSERT INTO t (b) VALUES (randomblob(1024))");
    db.Exec("COMMIT");
  }
}

std::uintmax_t SizeOf(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

// Waits (at most 10 s) until `c` has completed `n` checkpoints.
bool WaitForCheckpoints(const BackgroundCheckpointer& c, int n) {
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (c.completed() < n) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST(BackgroundCheckpointer, CopiesCommittedPagesIntoTheFileWhileOpen) {
  TempDir dir;
  const std::string path = dir.file("c.db");
  RawDb db(path);
  MakeWalTable(db);
  const std::uintmax_t before = SizeOf(path);
  {
    std::unique_ptr<BackgroundCheckpointer> c =
        BackgroundCheckpointer::Start(db.handle(), path, 64);
    ASSERT_TRUE(c);
    // 4 commits of ~1 MB: over 64 pages each time.
    WriteCommits(db, 4, 1000);
    ASSERT_TRUE(WaitForCheckpoints(*c, 1));
    // The rows are in the database file itself, not only in the WAL.
    EXPECT_GT(SizeOf(path), before + (1u << 20));
  }
  EXPECT_EQ(db.Int("SELECT count(*) FROM t"), 4000);
}

TEST(BackgroundCheckpointer, SmallCommitsWaitForTheThreshold) {
  TempDir dir;
  const std::string path = dir.file("c.db");
  RawDb db(path);
  MakeWalTable(db);
  std::unique_ptr<BackgroundCheckpointer> c =
      BackgroundCheckpointer::Start(db.handle(), path, 1000000);
  ASSERT_TRUE(c);
  WriteCommits(db, 3, 10);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(c->completed(), 0);
}

// Stopped, it gives the writer SQLite's own checkpoints back: closing the
// writer then checkpoints the rest and deletes the WAL.
TEST(BackgroundCheckpointer, AfterItTheWriterClosesWithoutAWal) {
  TempDir dir;
  const std::string path = dir.file("c.db");
  {
    RawDb db(path);
    MakeWalTable(db);
    {
      std::unique_ptr<BackgroundCheckpointer> c =
          BackgroundCheckpointer::Start(db.handle(), path, 16);
      ASSERT_TRUE(c);
      WriteCommits(db, 3, 200);
    }
    WriteCommits(db, 1, 10);
  }
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
  RawDb again(path, /*read_only=*/true);
  EXPECT_EQ(again.Int("SELECT count(*) FROM t"), 610);
  EXPECT_EQ(again.Int("SELECT count(*) FROM pragma_integrity_check WHERE "
                      "integrity_check = 'ok'"),
            1);
}

TEST(BackgroundCheckpointer, NoSecondConnectionNoCheckpointer) {
  TempDir dir;
  const std::string path = dir.file("c.db");
  RawDb db(path);
  db.Exec("PRAGMA journal_mode = WAL");
  EXPECT_FALSE(
      BackgroundCheckpointer::Start(db.handle(), dir.file("missing/x.db"), 16));
}

}  // namespace
}  // namespace kinesphere::internal
