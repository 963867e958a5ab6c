// SQLite statements for the catalog (internal to the store): a cache of
// each connection's prepared statements, and Stmt, one use of one.
#ifndef KINESPHERE_STORE_SQLITE_STMT_H_
#define KINESPHERE_STORE_SQLITE_STMT_H_

#include <sqlite3.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>

namespace kinesphere::internal {

// The prepared statements of one connection, kept for its life and reused
// (reset, bindings cleared) instead of being parsed again for every call:
// a read of one row through a statement prepared anew cost ~5 times the
// read itself. One idle statement per SQL text; a statement in use when the
// same text is asked for again (a nested read) is not shared: the second
// user gets one of its own, finalized after use. At most kMax texts are
// kept (SQL with values written into it is not cached at all).
class StatementCache {
 public:
  static constexpr std::size_t kMax = 64;
  ~StatementCache() {
    for (auto& [sql, e] : entries_) sqlite3_finalize(e.idle);
  }
  // A statement of `sql`, ready to bind and step; *rc is SQLite's code.
  // *slot is where Give puts it back (nullptr: not kept).
  sqlite3_stmt* Take(sqlite3* db, const char* sql, sqlite3_stmt*** slot,
                     int* rc) {
    *slot = nullptr;
    sqlite3_stmt* s = nullptr;
    auto it = entries_.find(std::string_view(sql));
    if (it != entries_.end()) {
      if (it->second.idle != nullptr) {
        std::swap(s, it->second.idle);
        *slot = &it->second.idle;
        *rc = SQLITE_OK;
        return s;
      }
      // In use further up the stack: one of its own.
      *rc = sqlite3_prepare_v2(db, sql, -1, &s, nullptr);
      return s;
    }
    *rc =
        sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, &s, nullptr);
    if (*rc == SQLITE_OK && entries_.size() < kMax) {
      auto text = std::make_unique<std::string>(sql);
      const std::string_view key(*text);
      Entry& e = entries_[key];
      e.sql = std::move(text);
      *slot = &e.idle;
    }
    return s;
  }
  // Back from its user: reset (which ends its hold on the snapshot when no
  // transaction is open) and kept in `slot`, or finalized.
  static void Give(sqlite3_stmt** slot, sqlite3_stmt* s) {
    if (slot == nullptr || s == nullptr) {
      sqlite3_finalize(s);
      return;
    }
    sqlite3_reset(s);
    sqlite3_clear_bindings(s);
    *slot = s;
  }

 private:
  struct Entry {
    std::unique_ptr<std::string> sql;  // what the key views
    sqlite3_stmt* idle = nullptr;      // nullptr while in use
  };
  std::unordered_map<std::string_view, Entry> entries_;
};

// A prepared statement: from the connection's cache when one is given
// (and given back to it on destruction), else prepared for this use and
// finalized on destruction.
class Stmt {
 public:
  Stmt(sqlite3* db, StatementCache* cache, const char* sql) : db_(db) {
    if (cache)
      s_ = cache->Take(db, sql, &slot_, &rc_);
    else
      rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr);
  }
  // Prepared for this use alone (statements a batch prepares once).
  Stmt(sqlite3* db, const char* sql) : Stmt(db, nullptr, sql) {}
  ~Stmt() { StatementCache::Give(slot_, s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  bool ok() const { return rc_ == SQLITE_OK; }
  Stmt& Bind(int i, std::int64_t v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& Bind(int i, int v) { return Bind(i, static_cast<std::int64_t>(v)); }
  Stmt& Bind(int i, double v) {
    if (std::isnan(v))
      sqlite3_bind_null(s_, i);
    else
      sqlite3_bind_double(s_, i, v);
    return *this;
  }
  Stmt& Bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()),
                      SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& BindNull(int i) {
    sqlite3_bind_null(s_, i);
    return *this;
  }
  // A blob of `v`'s bytes; NULL when `null_if_empty` and `v` is empty.
  // `kept`: not copied, so `v` must outlive the next Step.
  Stmt& BindBytes(int i, const std::string& v, bool null_if_empty,
                  bool kept = false) {
    if (v.empty() && null_if_empty)
      sqlite3_bind_null(s_, i);
    else
      sqlite3_bind_blob(s_, i, v.data(), static_cast<int>(v.size()),
                        kept ? SQLITE_STATIC : SQLITE_TRANSIENT);
    return *this;
  }
  // SQLITE_ROW, SQLITE_DONE or an error code.
  int Step() { return rc_ = sqlite3_step(s_); }
  void Reset() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  std::int64_t Int(int c) const { return sqlite3_column_int64(s_, c); }
  double Double(int c) const {
    return sqlite3_column_type(s_, c) == SQLITE_NULL
               ? std::nan("")
               : sqlite3_column_double(s_, c);
  }
  bool IsNull(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  std::string Text(int c) const {
    const unsigned char* t = sqlite3_column_text(s_, c);
    return t ? std::string(reinterpret_cast<const char*>(t),
                           sqlite3_column_bytes(s_, c))
             : std::string();
  }
  int Bytes(int c) const { return sqlite3_column_bytes(s_, c); }
  const void* Blob(int c) const { return sqlite3_column_blob(s_, c); }

 private:
  sqlite3* db_;
  sqlite3_stmt** slot_ = nullptr;  // the cache's place for it, if any
  sqlite3_stmt* s_ = nullptr;
  int rc_;
};

// little-endian float32 blobs: this build assumes a little-endian host.

}  // namespace kinesphere::internal

#endif  // KINESPHERE_STORE_SQLITE_STMT_H_
