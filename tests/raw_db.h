// A direct SQLite connection for tests that look behind the Catalog's back,
// and row counts of the per-performance tables.
#ifndef KINESPHERE_TESTS_RAW_DB_H_
#define KINESPHERE_TESTS_RAW_DB_H_

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdint>
#include <string>

namespace kinesphere::testing {

// A direct SQLite connection, to look behind the Catalog's back.
class RawDb {
 public:
  // `read_only`: never creates the file (a missing one is a failure).
  explicit RawDb(const std::string& path, bool read_only = false) {
    EXPECT_EQ(
        sqlite3_open_v2(path.c_str(), &db_,
                        read_only ? SQLITE_OPEN_READONLY
                                  : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                        nullptr),
        SQLITE_OK)
        << path;
  }
  ~RawDb() { sqlite3_close_v2(db_); }
  RawDb(const RawDb&) = delete;
  sqlite3* handle() { return db_; }
  RawDb& operator=(const RawDb&) = delete;

  void Exec(const std::string& sql) {
    char* err = nullptr;
    int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
    EXPECT_EQ(rc, SQLITE_OK) << sql << ": " << (err ? err : "");
    sqlite3_free(err);
  }
  std::int64_t Int(const std::string& sql) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr), SQLITE_OK)
        << sql << ": " << sqlite3_errmsg(db_);
    std::int64_t v = -1;
    if (s && sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    return v;
  }
  std::string Text(const std::string& sql, int column = 0) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr), SQLITE_OK)
        << sql << ": " << sqlite3_errmsg(db_);
    std::string v;
    if (s && sqlite3_step(s) == SQLITE_ROW) {
      const unsigned char* t = sqlite3_column_text(s, column);
      if (t) v = reinterpret_cast<const char*>(t);
    }
    sqlite3_finalize(s);
    return v;
  }
  // The column's type and bytes of the first row.
  int Blob(const std::string& sql, std::string* bytes) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr), SQLITE_OK)
        << sql << ": " << sqlite3_errmsg(db_);
    int type = -1;
    if (s && sqlite3_step(s) == SQLITE_ROW) {
      type = sqlite3_column_type(s, 0);
      const void* b = sqlite3_column_blob(s, 0);
      int n = sqlite3_column_bytes(s, 0);
      if (b) bytes->assign(static_cast<const char*>(b), n);
    }
    sqlite3_finalize(s);
    return type;
  }

 private:
  sqlite3* db_ = nullptr;
};

// The tables whose rows belong to one performance.
inline constexpr const char* kPerformanceTables[] = {
    "keyframes", "curves", "take_motion", "skeleton_points"};

inline std::int64_t CountFor(RawDb& raw, const char* table, std::int64_t id) {
  return raw.Int(std::string("SELECT count(*) FROM ") + table +
                 " WHERE performance_id = " + std::to_string(id));
}

// Rows of performance `id` in all of kPerformanceTables.
inline std::int64_t RowsFor(const std::string& db, std::int64_t id) {
  RawDb raw(db, /*read_only=*/true);
  std::int64_t n = 0;
  for (const char* t : kPerformanceTables) n += CountFor(raw, t, id);
  return n;
}

// Rows of kPerformanceTables, whoever they belong to.
inline std::int64_t TotalRows(const std::string& db) {
  RawDb raw(db, /*read_only=*/true);
  std::int64_t n = 0;
  for (const char* t : kPerformanceTables)
    n += raw.Int(std::string("SELECT count(*) FROM ") + t);
  return n;
}

}  // namespace kinesphere::testing

#endif  // KINESPHERE_TESTS_RAW_DB_H_
