#include "kinesphere/catalog.h"

#include <sqlite3.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "store/blob_codec.h"
#include "store/checkpointer.h"
#include "store/schema_sql.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere {

namespace internal {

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

}  // namespace internal

namespace {

// A prepared statement: from the connection's cache when one is given
// (and given back to it on destruction), else prepared for this use and
// finalized on destruction.
class Stmt {
 public:
  Stmt(sqlite3* db, internal::StatementCache* cache, const char* sql)
      : db_(db) {
    if (cache)
      s_ = cache->Take(db, sql, &slot_, &rc_);
    else
      rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr);
  }
  // Prepared for this use alone (statements a batch prepares once).
  Stmt(sqlite3* db, const char* sql) : Stmt(db, nullptr, sql) {}
  ~Stmt() { internal::StatementCache::Give(slot_, s_); }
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
static_assert(sizeof(float) == 4, "float32 blobs");

#define KINESPHERE_PERFORMANCE_ROW                                         \
  "p.id, p.path, p.size, p.mtime_ns, p.content_hash, p.format, p.frames, " \
  "p.fps, p.points, p.unit, p.unit_source, p.up, p.up_source, p.hull, "    \
  "p.selection, p.frames_with_gaps, p.warnings, p.descriptor_note, "
constexpr const char* kPerformanceColumns = KINESPHERE_PERFORMANCE_ROW
    "(SELECT count(*) FROM keyframes k WHERE k.performance_id = p.id), "
    "(SELECT count(*) FROM keyframes k WHERE k.performance_id = p.id AND "
    "k.selected), p.descriptor_version, p.unreadable_since, "
    "p.unreadable_reason";
// The same without the two counts (each visits every key-frame entry of
// the performance in the index), which read 0.
constexpr const char* kPerformanceRowColumns = KINESPHERE_PERFORMANCE_ROW
    "0, 0, p.descriptor_version, p.unreadable_since, p.unreadable_reason";
#undef KINESPHERE_PERFORMANCE_ROW

PerformanceRecord ReadPerformance(const Stmt& s) {
  PerformanceRecord p;
  p.id = s.Int(0);
  p.path = s.Text(1);
  p.size = s.Int(2);
  p.mtime_ns = s.Int(3);
  p.content_hash = s.Text(4);
  p.format = s.Text(5);
  p.frames = static_cast<int>(s.Int(6));
  p.fps = s.Double(7);
  p.points = static_cast<int>(s.Int(8));
  p.unit = s.Text(9);
  p.unit_source = s.Text(10);
  p.up = s.Text(11);
  p.up_source = s.Text(12);
  p.hull = s.Text(13);
  p.selection = s.Text(14);
  p.frames_with_gaps = static_cast<int>(s.Int(15));
  const std::string warnings = s.Text(16);
  if (warnings != "[]") {  // most takes have none: no parse
    nlohmann::json w = nlohmann::json::parse(warnings, nullptr, false);
    if (w.is_array())
      for (const auto& x : w)
        if (x.is_string()) p.warnings.push_back(x.get<std::string>());
  }
  if (!s.IsNull(17)) p.descriptor_note = s.Text(17);
  p.keyframes = static_cast<int>(s.Int(18));
  p.selected_keyframes = static_cast<int>(s.Int(19));
  p.descriptor_version = static_cast<int>(s.Int(20));
  if (!s.IsNull(21)) {
    p.unreadable_since = s.Text(21);
    p.unreadable_reason = s.Text(22);
  }
  return p;
}

constexpr const char* kKeyframeColumns =
    "id, performance_id, frame, time_s, kind, volume_l, area_m2, height_m, "
    "prominence_l, selected, points, descriptor";

KeyframeRecord ReadKeyframe(const Stmt& s) {
  KeyframeRecord k;
  k.id = s.Int(0);
  k.performance_id = s.Int(1);
  k.frame = static_cast<int>(s.Int(2));
  k.time_s = s.Double(3);
  k.kind = s.Text(4) == "min" ? ExtremumKind::kMin : ExtremumKind::kMax;
  k.volume_l = s.Double(5);
  k.area_m2 = s.Double(6);
  k.height_m = s.Double(7);
  k.prominence_l = s.Double(8);
  k.selected = s.Int(9) != 0;
  {
    const void* b = s.Blob(10);  // before Bytes, as SQLite asks
    (void)internal::UnpackPoints(b, b ? s.Bytes(10) : 0, &k.points);
  }
  const void* d = s.Blob(11);
  const int dim = d ? internal::PackedDescriptorDim(s.Bytes(11)) : -1;
  if (dim > 0) {
    k.descriptor.resize(dim);
    internal::UnpackDescriptor(d, s.Bytes(11), k.descriptor.data());
  }
  return k;
}

}  // namespace

int Catalog::SchemaVersion() {
  const auto& m = internal::SchemaMigrations();
  return m.empty() ? 0 : m.back().version;
}

Catalog::Catalog(sqlite3* db, std::string path, bool writable)
    : db_(db),
      stmts_(std::make_unique<internal::StatementCache>()),
      path_(std::move(path)),
      shown_(internal::EscapeControl(path_)),
      writable_(writable) {}

Catalog::~Catalog() {
  // Its connection closes first, so that this close deletes the WAL.
  checkpointer_.reset();
  stmts_.reset();  // finalized before the connection closes
  sqlite3_close_v2(db_);
}

void Catalog::CheckpointInBackground() {
  // 2 MB of 8 KiB pages: a few checkpoints for an archive like
  // ../shared/mocap (a 5 MB catalog), one per 2 MB for a large one.
  constexpr int kPages = 256;
  if (writable_ && !checkpointer_)
    checkpointer_ = internal::BackgroundCheckpointer::Start(db_, path_, kPages);
}

namespace {

// What to do about a damaged catalog, appended to its errors.
constexpr const char* kRecovery =
    ": the catalog is damaged; check it with sqlite3 FILE 'PRAGMA "
    "integrity_check', then restore it from a backup or index the archive "
    "into a new catalog (kinesphere-index --db NEW.db PATH...)";

bool IsDamage(int rc) {
  return (rc & 0xff) == SQLITE_CORRUPT || (rc & 0xff) == SQLITE_NOTADB;
}

// Whether the file starts like an SQLite database (so that "not a
// database" means damaged rather than some other kind of file).
bool HasSqliteMagic(const std::string& path) {
  std::string head;
  if (!internal::ReadFileBytes(path, &head, 1 << 20).ok()) return false;
  return head.compare(0, 16, std::string("SQLite format 3\0", 16)) == 0;
}

// "file:" URI of `path` for sqlite3_open_v2 with SQLITE_OPEN_URI.
std::string FileUri(const std::string& path) {
  std::string uri = "file:";
  const std::string abs =
      std::filesystem::absolute(path).lexically_normal().string();
  for (unsigned char c : abs) {
    if (std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' ||
        c == '~') {
      uri += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      uri += buf;
    }
  }
  return uri;
}

}  // namespace

Status Catalog::Error(const char* what) const {
  const int rc = sqlite3_extended_errcode(db_);
  std::string msg = shown_ + ": " + what + ": " + sqlite3_errmsg(db_);
  if (IsDamage(rc)) {
    std::string advice = kRecovery;
    advice.replace(advice.find("FILE"), 4, shown_);
    msg += advice;
  }
  return Status::Database(msg);
}

Status Catalog::Exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = shown_ + ": " + (err ? err : sqlite3_errmsg(db_));
    sqlite3_free(err);
    if (IsDamage(sqlite3_extended_errcode(db_))) {
      std::string advice = kRecovery;
      advice.replace(advice.find("FILE"), 4, shown_);
      msg += advice;
    }
    return Status::Database(msg);
  }
  return Status::Ok();
}

Status Catalog::CheckSchema(std::int64_t* version) {
  {
    Stmt s(db_, nullptr, "PRAGMA user_version");
    if (!s.ok() || s.Step() != SQLITE_ROW) {
      const int rc = sqlite3_extended_errcode(db_);
      if ((rc & 0xff) == SQLITE_NOTADB && !HasSqliteMagic(path_))
        return Status::Database(shown_ +
                                ": not an SQLite database, so not a "
                                "Kinesphere catalog");
      return Error("reading the schema version");
    }
    *version = s.Int(0);
  }
  if (*version > SchemaVersion())
    return Status::Database(
        shown_ + ": catalog schema version " + std::to_string(*version) +
        " is newer than this build's (" + std::to_string(SchemaVersion()) +
        "): use a newer kinesphere");
  if (*version == 0) {
    // A version-0 database must be empty, not someone else's.
    Stmt s(db_, nullptr, "SELECT count(*) FROM sqlite_master");
    if (!s.ok() || s.Step() != SQLITE_ROW) return Error("reading the schema");
    if (s.Int(0) != 0)
      return Status::Database(shown_ +
                              ": an SQLite database that is not a Kinesphere "
                              "catalog (user_version 0, tables present)");
  }
  return Status::Ok();
}

Status Catalog::NewStateToken() {
  return Exec(
      "INSERT OR REPLACE INTO meta (key, value) VALUES ('state_token', "
      "lower(hex(randomblob(16))))");
}

namespace {

// The first schema version whose migration frees much space (the per-frame
// curve rows, the raw extrema's points): opening an older catalog for
// writing vacuums it after migrating.
constexpr std::int64_t kCompactVersion = 5;

}  // namespace

Status Catalog::BringUpToDate() {
  KINESPHERE_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  auto fail = [&](Status st) {
    (void)Exec("ROLLBACK");
    return st;
  };
  // Checked again under the write lock: another process may have created
  // or migrated the catalog since.
  std::int64_t version = 0;
  if (Status st = CheckSchema(&version); !st.ok()) return fail(st);
  const bool created = version == 0;
  for (const auto& m : internal::SchemaMigrations()) {
    if (m.version <= version) continue;
    Status st = Exec(m.sql);
    if (st.ok())
      st = Exec(("PRAGMA user_version = " + std::to_string(m.version)).c_str());
    if (!st.ok())
      return fail(st.WithContext(std::string("applying schema/") + m.name));
  }
  // A random identity, so that files derived from this catalog (the pose
  // index) are never taken for another's; catalogs made before it existed
  // get one now. Likewise the state token.
  Status st = Exec(
      "INSERT OR IGNORE INTO meta (key, value) VALUES ('catalog_id', "
      "lower(hex(randomblob(16))))");
  if (st.ok())
    st = created ? NewStateToken()
                 : Exec(
                       "INSERT OR IGNORE INTO meta (key, value) VALUES "
                       "('state_token', lower(hex(randomblob(16))))");
  if (!st.ok()) return fail(st);
  KINESPHERE_RETURN_IF_ERROR(Exec("COMMIT"));
  // Give the pages the compacting migration freed back to the file system.
  // Best effort: VACUUM needs the database to itself for a moment, and
  // should another connection be reading, the free pages are simply reused
  // by later writes.
  if (!created && version < kCompactVersion &&
      SchemaVersion() >= kCompactVersion)
    (void)Exec("VACUUM");
  return Status::Ok();
}

Result<std::unique_ptr<Catalog>> Catalog::Open(const std::string& path,
                                               bool create) {
  const std::string shown = internal::EscapeControl(path);
  // Only regular files: SQLite would block on a FIFO, and a directory or a
  // device deserves a clear word.
  struct stat st;
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (!exists && (errno == ENOENT && !create))
    return Status::NotFound(shown +
                            ": no such catalog (run kinesphere-index first, "
                            "or give --db)");
  if (exists && S_ISDIR(st.st_mode))
    return Status::InvalidArgument(
        shown +
        ": is a directory, not a catalog file (give --db the path of "
        "the catalog's file)");
  {
    Status kind = create ? internal::CheckRegularOrAbsent(path)
                         : internal::CheckRegularFile(path);
    if (!kind.ok())
      return kind.WithMessage(internal::EscapeControl(kind.message()) +
                              " (a catalog is an SQLite file)");
  }
  if (!create && st.st_size == 0)
    return Status::InvalidArgument(
        shown +
        ": an empty file, not a Kinesphere catalog (kinesphere-index --db " +
        shown + " PATH... makes one; read commands never write)");

  auto open = [&](const std::string& name, int flags) -> Result<sqlite3*> {
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(name.c_str(), &db, flags, nullptr);
    if (rc != SQLITE_OK) {
      std::string msg = shown + ": cannot open: " +
                        (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
      sqlite3_close_v2(db);
      return Status::Database(msg);
    }
    sqlite3_busy_timeout(db, 5000);
    sqlite3_extended_result_codes(db, 1);
    return db;
  };
  const int flags = (create ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE
                            : SQLITE_OPEN_READONLY) |
                    SQLITE_OPEN_NOMUTEX;
  Result<sqlite3*> db = open(path, flags);
  if (!db.ok()) return db.status();
  std::unique_ptr<Catalog> c(new Catalog(*db, path, create));

  // Reading the version is the first access: it tells a non-database file,
  // and, reading, whether SQLite can use the file where it is. Version and
  // tables are read in one snapshot.
  std::int64_t version = 0;
  int rc = SQLITE_OK;  // SQLite's code when the check fails
  auto check = [&]() -> Status {
    KINESPHERE_RETURN_IF_ERROR(c->Exec("BEGIN DEFERRED"));
    Status st = c->CheckSchema(&version);
    rc = sqlite3_extended_errcode(c->db_) & 0xff;
    (void)c->Exec("COMMIT");
    return st;
  };
  Status checked = check();
  if (!checked.ok() && !create) {
    if (rc == SQLITE_CANTOPEN || rc == SQLITE_READONLY || rc == SQLITE_IOERR) {
      // Read-only media: no -shm file can be made beside a WAL catalog.
      // Immutable: SQLite reads the file as it is, without locks.
      Result<sqlite3*> imm =
          open(FileUri(path) + "?immutable=1",
               SQLITE_OPEN_READONLY | SQLITE_OPEN_URI | SQLITE_OPEN_NOMUTEX);
      if (!imm.ok()) return checked;
      c.reset(new Catalog(*imm, path, false));
      c->read_only_note_ =
          shown +
          ": read as an immutable file (it is on read-only media, or its "
          "folder cannot be written): changes another process makes "
          "meanwhile are not seen (" +
          checked.message() + ")";
      checked = check();
    }
  }
  if (!checked.ok()) return checked;

  if (!create) {
    if (version == 0)
      return Status::InvalidArgument(
          shown +
          ": an empty SQLite database, not a Kinesphere catalog yet "
          "(kinesphere-index --db " +
          shown + " PATH... makes one; read commands never write)");
    if (version < SchemaVersion())
      return Status::Database(
          shown + ": catalog schema version " + std::to_string(version) +
          " is older than this build's (" + std::to_string(SchemaVersion()) +
          "); read commands never change a catalog: run kinesphere-index "
          "--db " +
          shown + " PATH... to upgrade it");
    return c;
  }

  KINESPHERE_RETURN_IF_ERROR(c->Exec("PRAGMA foreign_keys = ON"));
  // 8 KiB pages for a new file (an existing one keeps its own): the curve
  // blobs of a take (12 bytes a frame) then mostly fit a page instead of
  // half-filling an overflow page, and the catalog of ../shared/mocap is
  // 3% smaller. Only takes effect before the first table is created.
  KINESPHERE_RETURN_IF_ERROR(c->Exec("PRAGMA page_size = 8192"));
  // Switching the journal mode needs the file to itself, and SQLite answers
  // "database is locked" at once, without its busy handler, while another
  // process holds a lock (two indexers creating one catalog): retry for as
  // long as the busy timeout.
  for (int attempt = 0;; ++attempt) {
    Stmt s(c->db_, nullptr, "PRAGMA journal_mode = WAL");
    const int step = s.ok() ? s.Step() : SQLITE_ERROR;
    if (step == SQLITE_ROW) break;
    if ((step & 0xff) != SQLITE_BUSY || attempt >= 500)
      return c->Error("cannot switch to WAL mode");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  KINESPHERE_RETURN_IF_ERROR(c->Exec("PRAGMA synchronous = NORMAL"));
  if (Status st = internal::RegisterCodecFunctions(c->db_); !st.ok())
    return st.WithContext(shown);
  KINESPHERE_RETURN_IF_ERROR(c->BringUpToDate());
  return c;
}

Result<std::string> Catalog::MetaText(const char* key, const char* what) {
  Stmt s(db_, stmts_.get(), "SELECT value FROM meta WHERE key = ?");
  if (!s.ok()) return Error(what);
  s.Bind(1, std::string(key));
  const int rc = s.Step();
  if (rc == SQLITE_ROW) return s.Text(0);
  if (rc == SQLITE_DONE) return std::string();
  return Error(what);
}

Result<std::string> Catalog::Id() {
  return MetaText("catalog_id", "reading the catalog id");
}

Result<std::string> Catalog::StateToken() {
  return MetaText("state_token", "reading the state token");
}

Status Catalog::Run(const char* sql, const char* what) {
  Stmt s(db_, stmts_.get(), sql);
  if (!s.ok()) return Error(what);
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
  }
  if (rc != SQLITE_DONE) return Error(what);
  return Status::Ok();
}

Status Catalog::BeginRead() {
  if (read_depth_ > 0) {  // inside the caller's snapshot
    ++read_depth_;
    return Status::Ok();
  }
  KINESPHERE_RETURN_IF_ERROR(Run("BEGIN DEFERRED", "starting a read"));
  // The snapshot starts with the first read, not with BEGIN.
  Status st = Run("SELECT 1 FROM meta LIMIT 1", "starting a read");
  if (!st.ok()) {
    (void)Run("COMMIT", "ending a read");
    return st;
  }
  read_depth_ = 1;
  return st;
}

Status Catalog::EndRead() {
  if (read_depth_ > 1) {
    --read_depth_;
    return Status::Ok();
  }
  read_depth_ = 0;
  return Run("COMMIT", "ending a read");
}

Result<std::vector<std::int64_t>> Catalog::PerformancesOf(
    const std::vector<std::int64_t>& keyframe_ids) {
  Stmt s(db_, stmts_.get(),
         "SELECT performance_id FROM keyframes WHERE id = ?");
  if (!s.ok()) return Error("reading key-frames");
  std::vector<std::int64_t> out;
  out.reserve(keyframe_ids.size());
  for (std::int64_t id : keyframe_ids) {
    s.Bind(1, id);
    const int rc = s.Step();
    if (rc == SQLITE_DONE)
      return Status::NotFound("no key-frame with id " + std::to_string(id));
    if (rc != SQLITE_ROW) return Error("reading key-frames");
    out.push_back(s.Int(0));
    s.Reset();
  }
  return out;
}

Result<std::vector<FileState>> Catalog::FileStates() {
  Stmt s(db_, stmts_.get(),
         "SELECT id, path, size, mtime_ns, content_hash, unit, unit_source, "
         "up, up_source, hull, selection, descriptor_version, "
         "unreadable_since IS NOT NULL FROM performances");
  if (!s.ok()) return Error("reading file states");
  std::vector<FileState> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW)
    out.push_back({s.Int(0), s.Text(1), s.Int(2), s.Int(3), s.Text(4),
                   s.Text(5), s.Text(6), s.Text(7), s.Text(8), s.Text(9),
                   s.Text(10), static_cast<int>(s.Int(11)), s.Int(12) != 0});
  if (rc != SQLITE_DONE) return Error("reading file states");
  return out;
}

// Ids are never handed out twice, so an id a person noted names that
// key-frame or nothing: meta keeps the largest id ever used per table
// (SQLite alone would reuse max(id) + 1 after the largest was deleted).
Status Catalog::RecordLastIds() {
  // Constant statements, so that the connection's cache keeps them.
  static constexpr const char* kRecord[] = {
      "INSERT OR REPLACE INTO meta (key, value) SELECT "
      "'last_performances_id', max(coalesce((SELECT CAST(value AS INTEGER) "
      "FROM meta WHERE key = 'last_performances_id'), 0), coalesce((SELECT "
      "max(id) FROM performances), 0))",
      "INSERT OR REPLACE INTO meta (key, value) SELECT "
      "'last_keyframes_id', max(coalesce((SELECT CAST(value AS INTEGER) FROM "
      "meta WHERE key = 'last_keyframes_id'), 0), coalesce((SELECT max(id) "
      "FROM keyframes), 0))"};
  for (const char* sql : kRecord)
    KINESPHERE_RETURN_IF_ERROR(Run(sql, "recording the last ids"));
  return Status::Ok();
}

Result<std::int64_t> Catalog::MetaInt(const std::string& key,
                                      const char* what) {
  Stmt s(db_, stmts_.get(),
         "SELECT CAST(value AS INTEGER) FROM meta WHERE key = ?");
  if (!s.ok()) return Error(what);
  s.Bind(1, key);
  if (s.Step() != SQLITE_ROW) return Error(what);
  return s.Int(0);
}

Result<std::int64_t> Catalog::LastId(const char* table) {
  return MetaInt(std::string("last_") + table + "_id", "reading the last id");
}

Status Catalog::BumpGeneration(std::int64_t steps) {
  KINESPHERE_RETURN_IF_ERROR(
      Exec(("UPDATE meta SET value = CAST(value AS INTEGER) + " +
            std::to_string(steps) + " WHERE key = 'generation'")
               .c_str()));
  return NewStateToken();
}

std::string Catalog::IdsFilePath(const std::string& catalog_path) {
  return catalog_path + "-ids";
}

namespace {

// The ids file: "kinesphere last ids\nperformances N\nkeyframes M\n". One
// that is absent, not a regular file or not of this form counts as 0s.
void ReadIdsFile(const std::string& path, std::int64_t* perf,
                 std::int64_t* kf) {
  *perf = *kf = 0;
  std::string text;
  if (!internal::ReadFileBytes(path, &text, 4096).ok()) return;
  long long p = 0, k = 0;
  if (std::sscanf(text.c_str(),
                  "kinesphere last ids\nperformances %lld\nkeyframes %lld", &p,
                  &k) == 2 &&
      p >= 0 && k >= 0) {
    *perf = p;
    *kf = k;
  }
}

// Replaces the ids file (a new file renamed over it).
Status WriteIdsFile(const std::string& path, std::int64_t perf,
                    std::int64_t kf) {
  const std::string tmp = path + ".tmp";
  const std::string text = "kinesphere last ids\nperformances " +
                           std::to_string(perf) + "\nkeyframes " +
                           std::to_string(kf) + "\n";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f)
    return Status::IOError(
        internal::EscapeControl(tmp) +
        ": cannot record the last ids: " + std::strerror(errno));
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    return Status::IOError(
        internal::EscapeControl(path) +
        ": cannot record the last ids: " + std::strerror(err));
  }
  return Status::Ok();
}

}  // namespace

Result<EncodedTake> Catalog::Encode(IndexedTake take) {
  const PerformanceRecord& p = take.performance;
  EncodedTake e;
  // A key-frame without points would read as one whose points are not
  // stored: refused, as the NOT NULL of schema 1 refused it.
  for (const KeyframeRecord& k : take.keyframes)
    if (k.points.empty())
      return Status::InvalidArgument(
          internal::EscapeControl(p.path) + ": key-frame at frame " +
          std::to_string(k.frame) + " has no body points");
  // Warnings may quote file names or joint names that are not UTF-8.
  const nlohmann::json w = p.warnings;
  e.warnings_json =
      w.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  e.curve = internal::PackCurve(take.curve);
  e.points.reserve(take.keyframes.size());
  e.descriptors.reserve(take.keyframes.size());
  for (KeyframeRecord& k : take.keyframes) {
    // Only selected key-frames keep their points (blob_codec.h).
    e.points.push_back(k.selected ? internal::PackPoints(k.points)
                                  : std::string());
    e.descriptors.push_back(
        internal::PackDescriptor(k.descriptor.data(), k.descriptor.size()));
    std::vector<float>().swap(k.points);
    std::vector<float>().swap(k.descriptor);
  }
  e.take = std::move(take);
  return e;
}

Result<std::int64_t> Catalog::Put(const IndexedTake& take) {
  Result<EncodedTake> e = Encode(take);
  if (!e.ok()) return e.status();
  Result<std::vector<std::int64_t>> ids = PutBatch({&*e});
  if (!ids.ok()) return ids.status();
  return ids->front();
}

Result<std::vector<std::int64_t>> Catalog::PutBatch(
    const std::vector<const EncodedTake*>& takes) {
  std::vector<std::int64_t> ids;
  if (takes.empty()) return ids;
  KINESPHERE_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  const std::string* failing = &takes.front()->take.performance.path;
  auto fail = [&](const char* what) -> Status {
    Status st = Error(what).WithContext(*failing);
    Exec("ROLLBACK");
    return st;
  };
  if (!RecordLastIds().ok()) return fail("recording the last ids");
  Result<std::int64_t> last_perf = LastId("performances");
  Result<std::int64_t> last_kf = LastId("keyframes");
  if (!last_perf.ok() || !last_kf.ok()) return fail("reading the last ids");
  // Ids handed out by this file before it was restored from a backup are
  // in the ids file beside it (see IdsFilePath).
  std::int64_t file_perf = 0, file_kf = 0;
  ReadIdsFile(IdsFilePath(path_), &file_perf, &file_kf);
  std::int64_t next_perf = std::max(*last_perf, file_perf);
  std::int64_t next_kf = std::max(*last_kf, file_kf);
  // Prepared once for the whole batch.
  Stmt find(db_, "SELECT id FROM performances WHERE path = ?");
  Stmt del(db_, "DELETE FROM performances WHERE id = ?");
  Stmt del_meta(db_,
                "DELETE FROM performance_metadata WHERE performance_id = ?");
  Stmt perf(db_,
            "INSERT INTO performances (path, size, mtime_ns, content_hash, "
            "format, frames, fps, points, unit, unit_source, up, up_source, "
            "hull, selection, frames_with_gaps, warnings, descriptor_note, "
            "id, descriptor_version) VALUES "
            "(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  Stmt skel(db_,
            "INSERT INTO skeleton_points (performance_id, idx, name, parent) "
            "VALUES (?,?,?,?)");
  Stmt curve(db_, "INSERT INTO curves (performance_id, curve) VALUES (?,?)");
  Stmt kfs(db_,
           "INSERT INTO keyframes (performance_id, frame, time_s, kind, "
           "volume_l, area_m2, height_m, prominence_l, selected, points, "
           "descriptor, id) VALUES (?,?,?,?,?,?,?,?,?,?,?,?)");
  if (!find.ok() || !del.ok() || !del_meta.ok() || !perf.ok() || !skel.ok() ||
      !curve.ok() || !kfs.ok())
    return fail("preparing");
  std::int64_t keyframes = 0;
  for (const EncodedTake* encoded : takes) {
    const IndexedTake* take = &encoded->take;
    const PerformanceRecord& p = take->performance;
    failing = &p.path;
    if (encoded->points.size() != take->keyframes.size() ||
        encoded->descriptors.size() != take->keyframes.size()) {
      Exec("ROLLBACK");
      throw std::invalid_argument(
          "Catalog::PutBatch: a take not made by Catalog::Encode");
    }
    // The id of the entry at this path, if any, and the id the take gets:
    // that one, or that of the performance it moved from.
    std::int64_t path_id = 0;
    find.Bind(1, p.path);
    if (const int rc = find.Step(); rc == SQLITE_ROW)
      path_id = find.Int(0);
    else if (rc != SQLITE_DONE)
      return fail("looking up the path");
    find.Reset();
    std::int64_t id = take->moved_from_id != 0 ? take->moved_from_id : path_id;
    // A move onto a path that had its own entry: that performance goes,
    // with its metadata. The take's own old rows go (its metadata stays).
    if (path_id != 0 && path_id != id) {
      del_meta.Bind(1, path_id);
      if (del_meta.Step() != SQLITE_DONE) return fail("removing old metadata");
      del_meta.Reset();
      del.Bind(1, path_id);
      if (del.Step() != SQLITE_DONE) return fail("removing the old rows");
      del.Reset();
    }
    if (id != 0) {
      del.Bind(1, id);
      if (del.Step() != SQLITE_DONE) return fail("removing the old rows");
      del.Reset();
    }
    if (id == 0) id = ++next_perf;
    next_perf = std::max(next_perf, id);
    perf.Bind(18, id).Bind(19, p.descriptor_version);
    perf.Bind(1, p.path).Bind(2, p.size).Bind(3, p.mtime_ns);
    perf.Bind(4, p.content_hash).Bind(5, p.format).Bind(6, p.frames);
    perf.Bind(7, p.fps).Bind(8, p.points).Bind(9, p.unit);
    perf.Bind(10, p.unit_source).Bind(11, p.up).Bind(12, p.up_source);
    perf.Bind(13, p.hull).Bind(14, p.selection).Bind(15, p.frames_with_gaps);
    perf.Bind(16, encoded->warnings_json);
    if (p.descriptor_note)
      perf.Bind(17, *p.descriptor_note);
    else
      perf.BindNull(17);
    if (perf.Step() != SQLITE_DONE) return fail("inserting the performance");
    perf.Reset();
    for (std::size_t i = 0; i < take->skeleton.size(); ++i) {
      skel.Bind(1, id)
          .Bind(2, static_cast<int>(i))
          .Bind(3, take->skeleton[i].name);
      if (take->skeleton[i].parent >= 0)
        skel.Bind(4, take->skeleton[i].parent);
      else
        skel.BindNull(4);
      if (skel.Step() != SQLITE_DONE) return fail("inserting the skeleton");
      skel.Reset();
    }
    curve.Bind(1, id).BindBytes(2, encoded->curve, false, /*kept=*/true);
    if (curve.Step() != SQLITE_DONE) return fail("inserting the volume curve");
    curve.Reset();
    static const std::string kMax(ExtremumKindName(ExtremumKind::kMax)),
        kMin(ExtremumKindName(ExtremumKind::kMin));
    for (std::size_t i = 0; i < take->keyframes.size(); ++i) {
      const KeyframeRecord& k = take->keyframes[i];
      kfs.Bind(12, ++next_kf);
      kfs.Bind(1, id).Bind(2, k.frame).Bind(3, k.time_s);
      kfs.Bind(4, k.kind == ExtremumKind::kMax ? kMax : kMin);
      kfs.Bind(5, k.volume_l).Bind(6, k.area_m2).Bind(7, k.height_m);
      kfs.Bind(8, k.prominence_l).Bind(9, k.selected ? 1 : 0);
      kfs.BindBytes(10, encoded->points[i], false, /*kept=*/true);
      kfs.BindBytes(11, encoded->descriptors[i], true, /*kept=*/true);
      if (kfs.Step() != SQLITE_DONE) return fail("inserting a key-frame");
      kfs.Reset();
    }
    keyframes += static_cast<std::int64_t>(take->keyframes.size());
    ids.push_back(id);
  }
  failing = &takes.back()->take.performance.path;
  // The largest ids handed out, which no later Put may hand out again:
  // next_perf and next_kf started above the recorded ones.
  {
    Stmt record(db_, stmts_.get(),
                "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)");
    if (!record.ok()) return fail("recording the last ids");
    for (const auto& [key, value] : {std::pair<const char*, std::int64_t>{
                                         "last_performances_id", next_perf},
                                     {"last_keyframes_id", next_kf}}) {
      record.Bind(1, std::string(key)).Bind(2, std::to_string(value));
      if (record.Step() != SQLITE_DONE) return fail("recording the last ids");
      record.Reset();
    }
  }
  // One step of the generation per take, as if each were Put alone.
  if (Status st = BumpGeneration(static_cast<std::int64_t>(takes.size()));
      !st.ok()) {
    Exec("ROLLBACK");
    return st;
  }
  // Written under the write lock, before the commit: should the commit
  // fail, the ids are merely skipped.
  if (Status st = WriteIdsFile(IdsFilePath(path_), next_perf,
                               std::max(next_kf, file_kf));
      !st.ok()) {
    Exec("ROLLBACK");
    return st.WithContext(shown_);
  }
  KINESPHERE_RETURN_IF_ERROR(Exec("COMMIT"));
  return ids;
}

Status Catalog::Touch(std::int64_t id, std::int64_t size,
                      std::int64_t mtime_ns) {
  KINESPHERE_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  {
    Stmt s(db_, stmts_.get(),
           "UPDATE performances SET size = ?, mtime_ns = ? WHERE id = ?");
    if (!s.ok() || (s.Bind(1, size).Bind(2, mtime_ns).Bind(3, id),
                    s.Step() != SQLITE_DONE)) {
      Status st = Error("updating a file record");
      Exec("ROLLBACK");
      return st;
    }
  }
  if (Status st = NewStateToken(); !st.ok()) {
    Exec("ROLLBACK");
    return st;
  }
  return Exec("COMMIT");
}

Status Catalog::Remove(std::int64_t id) {
  KINESPHERE_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  if (Status st = RecordLastIds(); !st.ok()) {
    Exec("ROLLBACK");
    return st;
  }
  for (const char* sql : {"DELETE FROM performance_metadata WHERE "
                          "performance_id = ?",
                          "DELETE FROM performances WHERE id = ?"}) {
    Stmt s(db_, stmts_.get(), sql);
    if (!s.ok() || (s.Bind(1, id), s.Step()) != SQLITE_DONE) {
      Status st = Error("removing a performance");
      Exec("ROLLBACK");
      return st;
    }
  }
  if (Status st = BumpGeneration(); !st.ok()) {
    Exec("ROLLBACK");
    return st;
  }
  return Exec("COMMIT");
}

Status Catalog::MarkUnreadable(std::int64_t id, const std::string& reason) {
  KINESPHERE_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  auto fail = [&](const char* what) {
    Status st = Error(what);
    Exec("ROLLBACK");
    return st;
  };
  {
    Stmt s(db_, stmts_.get(),
           "SELECT unreadable_reason IS ? FROM performances WHERE id = ?");
    if (!s.ok()) return fail("marking a performance unreadable");
    s.Bind(1, reason).Bind(2, id);
    const int rc = s.Step();
    if (rc == SQLITE_DONE || (rc == SQLITE_ROW && s.Int(0) != 0)) {
      s.Reset();
      return Exec("COMMIT");  // gone, or already marked so
    }
    if (rc != SQLITE_ROW) return fail("marking a performance unreadable");
  }
  if (Status st = RecordLastIds(); !st.ok()) {
    Exec("ROLLBACK");
    return st;
  }
  {
    Stmt s(db_, stmts_.get(),
           "UPDATE performances SET unreadable_since = coalesce("
           "unreadable_since, strftime('%Y-%m-%dT%H:%M:%SZ', 'now')), "
           "unreadable_reason = ?, descriptor_note = 'the file no longer "
           "reads (see unreadable_reason)' WHERE id = ?");
    if (!s.ok() || (s.Bind(1, reason).Bind(2, id), s.Step()) != SQLITE_DONE)
      return fail("marking a performance unreadable");
  }
  for (const char* sql :
       {"DELETE FROM keyframes WHERE performance_id = ?",
        "DELETE FROM curves WHERE performance_id = ?",
        "DELETE FROM skeleton_points WHERE performance_id = ?"}) {
    Stmt s(db_, stmts_.get(), sql);
    if (!s.ok() || (s.Bind(1, id), s.Step()) != SQLITE_DONE)
      return fail("dropping an unreadable take's key-frames");
  }
  if (Status st = BumpGeneration(); !st.ok()) {
    Exec("ROLLBACK");
    return st;
  }
  return Exec("COMMIT");
}

Result<std::map<std::string, std::vector<std::string>>>
Catalog::StoredWarnings() {
  Stmt s(db_, stmts_.get(),
         "SELECT path, warnings FROM performances WHERE warnings != '[]'");
  if (!s.ok()) return Error("reading warnings");
  std::map<std::string, std::vector<std::string>> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    nlohmann::json w = nlohmann::json::parse(s.Text(1), nullptr, false);
    std::vector<std::string>& v = out[s.Text(0)];
    if (w.is_array())
      for (const auto& x : w)
        if (x.is_string()) v.push_back(x.get<std::string>());
  }
  if (rc != SQLITE_DONE) return Error("reading warnings");
  return out;
}

Result<std::vector<PerformanceRecord>> Catalog::List() {
  std::string sql = std::string("SELECT ") + kPerformanceColumns +
                    " FROM performances p ORDER BY p.path";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("listing performances");
  std::vector<PerformanceRecord> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(ReadPerformance(s));
  if (rc != SQLITE_DONE) return Error("listing performances");
  Result<std::map<std::int64_t, Metadata>> meta = AllMetadata();
  if (!meta.ok()) return meta.status();
  for (PerformanceRecord& p : out)
    if (auto it = meta->find(p.id); it != meta->end())
      p.metadata = std::move(it->second);
  return out;
}

Result<PerformanceRecord> Catalog::Get(std::int64_t id) {
  return GetPerformance(id, true);
}

Result<PerformanceRecord> Catalog::GetWithoutCounts(std::int64_t id) {
  return GetPerformance(id, false);
}

Result<PerformanceRecord> Catalog::GetPerformance(std::int64_t id,
                                                  bool counts) {
  static const std::string kCounted = std::string("SELECT ") +
                                      kPerformanceColumns +
                                      " FROM performances p WHERE p.id = ?";
  static const std::string kUncounted = std::string("SELECT ") +
                                        kPerformanceRowColumns +
                                        " FROM performances p WHERE p.id = ?";
  Stmt s(db_, stmts_.get(), (counts ? kCounted : kUncounted).c_str());
  if (!s.ok()) return Error("reading a performance");
  s.Bind(1, id);
  int rc = s.Step();
  if (rc == SQLITE_ROW) return ReadPerformance(s);
  if (rc == SQLITE_DONE)
    return Status::NotFound("no performance with id " + std::to_string(id));
  return Error("reading a performance");
}

Result<std::int64_t> Catalog::IdOfPath(const std::string& path) {
  Stmt s(db_, stmts_.get(), "SELECT id FROM performances WHERE path = ?");
  if (!s.ok()) return Error("looking up a path");
  s.Bind(1, path);
  const int rc = s.Step();
  if (rc == SQLITE_ROW) return s.Int(0);
  if (rc == SQLITE_DONE) return std::int64_t{0};
  return Error("looking up a path");
}

Result<PerformanceRecord> Catalog::FindOne(const std::string& spec,
                                           NameMatch match) {
  Result<std::vector<PerformanceRecord>> found = Find(spec, match);
  if (!found.ok()) return found.status();
  if (found->empty())
    return Status::NotFound("no performance matches '" + spec +
                            "' (kinesphere-query list shows them)");
  if (found->size() > 1) {
    std::string msg = "'" + spec + "' is ambiguous; it matches:";
    for (const auto& p : *found)
      msg += "\n  " + std::to_string(p.id) + "  " + p.path;
    return Status::InvalidArgument(msg);
  }
  return std::move(found->front());
}

Result<std::vector<PerformanceRecord>> Catalog::Find(const std::string& spec,
                                                     NameMatch match) {
  // An id, then a path exactly (absolute or relative to the current
  // directory): one indexed lookup each (the rowid; path is UNIQUE), so
  // that they cost the same at any archive size.
  if (!spec.empty() &&
      spec.find_first_not_of("0123456789") == std::string::npos &&
      spec.size() < 19) {
    Result<PerformanceRecord> p = Get(std::stoll(spec));
    if (p.ok()) return std::vector<PerformanceRecord>{std::move(p).value()};
    if (p.status().code() != Status::Code::kNotFound) return p.status();
  }
  std::error_code ec;
  const std::string abs =
      std::filesystem::absolute(spec, ec).lexically_normal().string();
  {
    Stmt s(db_,
           "SELECT id FROM performances WHERE path = ? OR path = ? ORDER BY "
           "path LIMIT 1");
    if (!s.ok()) return Error("finding a performance");
    s.Bind(1, spec).Bind(2, abs);
    const int rc = s.Step();
    if (rc == SQLITE_ROW) {
      Result<PerformanceRecord> p = Get(s.Int(0));
      if (!p.ok()) return p.status();
      return std::vector<PerformanceRecord>{std::move(p).value()};
    }
    if (rc != SQLITE_DONE) return Error("finding a performance");
  }
  // Else matched on ids and paths alone; only the candidates are read in
  // full (List would count every performance's key-frames).
  struct Entry {
    std::int64_t id;
    std::string path;
  };
  std::vector<Entry> all;
  {
    Stmt s(db_, stmts_.get(),
           "SELECT id, path FROM performances ORDER BY path");
    if (!s.ok()) return Error("listing performances");
    int rc;
    while ((rc = s.Step()) == SQLITE_ROW) all.push_back({s.Int(0), s.Text(1)});
    if (rc != SQLITE_DONE) return Error("listing performances");
  }
  auto records = [&](const std::vector<const Entry*>& entries)
      -> Result<std::vector<PerformanceRecord>> {
    std::vector<PerformanceRecord> out;
    for (const Entry* e : entries) {
      Result<PerformanceRecord> p = Get(e->id);
      if (!p.ok()) return p.status();
      out.push_back(std::move(p).value());
    }
    return out;
  };
  // A suffix that starts at a path component boundary ("take.bvh",
  // "noh/take.bvh"); failing that, any suffix of the path ("_pro.bvh").
  std::vector<const Entry*> out, loose;
  for (const Entry& e : all) {
    const std::string& path = e.path;
    if (spec.empty() || path.size() < spec.size() ||
        path.compare(path.size() - spec.size(), spec.size(), spec) != 0)
      continue;
    std::size_t before = path.size() - spec.size();
    if (before == 0 || path[before - 1] == '/' || spec.front() == '/')
      out.push_back(&e);
    else
      loose.push_back(&e);
  }
  if (out.empty() && match == NameMatch::kAnySuffix) return records(loose);
  return records(out);
}

Result<std::vector<KeyframeRecord>> Catalog::Keyframes(
    std::int64_t performance_id, bool selected_only) {
  std::string sql = std::string("SELECT ") + kKeyframeColumns +
                    " FROM keyframes WHERE performance_id = ?" +
                    (selected_only ? " AND selected" : "") + " ORDER BY frame";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading key-frames");
  s.Bind(1, performance_id);
  std::vector<KeyframeRecord> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(ReadKeyframe(s));
  if (rc != SQLITE_DONE) return Error("reading key-frames");
  return out;
}

Result<KeyframeRecord> Catalog::Keyframe(std::int64_t keyframe_id) {
  std::string sql = std::string("SELECT ") + kKeyframeColumns +
                    " FROM keyframes WHERE id = ?";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading a key-frame");
  s.Bind(1, keyframe_id);
  int rc = s.Step();
  if (rc == SQLITE_ROW) return ReadKeyframe(s);
  if (rc == SQLITE_DONE)
    return Status::NotFound("no key-frame with id " +
                            std::to_string(keyframe_id));
  return Error("reading a key-frame");
}

Result<KeyframeRecord> Catalog::KeyframeWithoutBlobs(std::int64_t keyframe_id) {
  Stmt s(db_, stmts_.get(),
         "SELECT id, performance_id, frame, time_s, kind, volume_l, area_m2, "
         "height_m, prominence_l, selected, NULL, NULL FROM keyframes WHERE id "
         "= ?");
  if (!s.ok()) return Error("reading a key-frame");
  s.Bind(1, keyframe_id);
  const int rc = s.Step();
  if (rc == SQLITE_ROW) return ReadKeyframe(s);
  if (rc == SQLITE_DONE)
    return Status::NotFound("no key-frame with id " +
                            std::to_string(keyframe_id));
  return Error("reading a key-frame");
}

Result<std::vector<SkeletonPoint>> Catalog::Skeleton(
    std::int64_t performance_id) {
  Stmt s(db_, stmts_.get(),
         "SELECT name, parent FROM skeleton_points WHERE performance_id = ? "
         "ORDER BY idx");
  if (!s.ok()) return Error("reading a skeleton");
  s.Bind(1, performance_id);
  std::vector<SkeletonPoint> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW)
    out.push_back({s.Text(0), s.IsNull(1) ? -1 : static_cast<int>(s.Int(1))});
  if (rc != SQLITE_DONE) return Error("reading a skeleton");
  return out;
}

Result<VolumeCurve> Catalog::Curve(std::int64_t performance_id) {
  Stmt s(db_, stmts_.get(),
         "SELECT curve FROM curves WHERE performance_id = ?");
  if (!s.ok()) return Error("reading a volume curve");
  s.Bind(1, performance_id);
  VolumeCurve c;
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return c;  // no such performance: no frames
  if (rc != SQLITE_ROW) return Error("reading a volume curve");
  const void* b = s.Blob(0);
  Status st = internal::UnpackCurve(b, b ? s.Bytes(0) : 0, &c);
  if (!st.ok())
    return Status::Database(shown_ + ": performance " +
                            std::to_string(performance_id) + ": " +
                            st.message());
  return c;
}

Result<Catalog::DescriptorSet> Catalog::Descriptors(
    bool selected_only, int version,
    std::optional<std::int64_t> performance_id) {
  // Bound values, not written into the SQL: the statements are the
  // connection's, prepared once.
  const std::string where =
      std::string(
          " FROM keyframes k JOIN performances p ON p.id = k.performance_id "
          "WHERE k.descriptor IS NOT NULL AND p.descriptor_version = ?1") +
      (selected_only ? " AND k.selected" : "") +
      (performance_id ? " AND k.performance_id = ?2" : "");
  const auto bind = [&](Stmt& st) {
    st.Bind(1, version);
    if (performance_id) st.Bind(2, *performance_id);
  };
  DescriptorSet d;
  // Sized up front: at a million key-frames, growing the vectors row by row
  // cost as much as reading them (one performance's are few: not counted).
  std::size_t rows = 0;
  if (!performance_id) {
    const std::string sql =
        "SELECT count(*), max(length(k.descriptor))" + where;
    Stmt count(db_, stmts_.get(), sql.c_str());
    if (!count.ok()) return Error("counting pose descriptors");
    bind(count);
    if (count.Step() != SQLITE_ROW) return Error("counting pose descriptors");
    rows = static_cast<std::size_t>(count.Int(0));
    d.keyframe_ids.reserve(rows);
    d.performance_ids.reserve(rows);
    const int dim = internal::PackedDescriptorDim(count.Int(1));
    d.values.reserve(rows * static_cast<std::size_t>(std::max(dim, 0)));
  }
  const std::string sql =
      "SELECT k.id, k.performance_id, k.descriptor" + where + " ORDER BY k.id";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading pose descriptors");
  bind(s);
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    const void* blob = s.Blob(2);  // before Bytes, as SQLite asks
    const int bytes = s.Bytes(2);
    const int n = internal::PackedDescriptorDim(bytes);
    if (d.dim == 0) d.dim = n;
    if (n != d.dim || n <= 0)
      return Status::Database(
          path_ + ": key-frame " + std::to_string(s.Int(0)) +
          " has a pose descriptor of " + std::to_string(bytes) +
          " bytes, others " + std::to_string(4 + 2 * d.dim));
    d.keyframe_ids.push_back(s.Int(0));
    d.performance_ids.push_back(s.Int(1));
    const std::size_t at = d.values.size();
    d.values.resize(at + static_cast<std::size_t>(n));
    internal::UnpackDescriptor(blob, bytes, d.values.data() + at);
  }
  if (rc != SQLITE_DONE) return Error("reading pose descriptors");
  return d;
}

Result<std::map<int, int>> Catalog::DescriptorVersions() {
  Stmt s(db_, stmts_.get(),
         "SELECT descriptor_version, count(*) FROM performances WHERE "
         "descriptor_note IS NULL GROUP BY descriptor_version");
  if (!s.ok()) return Error("reading descriptor versions");
  std::map<int, int> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW)
    out[static_cast<int>(s.Int(0))] = static_cast<int>(s.Int(1));
  if (rc != SQLITE_DONE) return Error("reading descriptor versions");
  return out;
}

Result<std::vector<std::int64_t>> Catalog::PerformancesWithHash(
    const std::string& content_hash) {
  Stmt s(db_, stmts_.get(),
         "SELECT id FROM performances WHERE content_hash = ? ORDER BY id");
  if (!s.ok()) return Error("reading content hashes");
  s.Bind(1, content_hash);
  std::vector<std::int64_t> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(s.Int(0));
  if (rc != SQLITE_DONE) return Error("reading content hashes");
  return out;
}

namespace {

// The smallest and largest key-frame id of performance p, found in the
// index on (performance_id, selected), which holds the ids in order within
// each (performance, selected) pair: four lookups a performance (0.2 ms for
// 100 performances of 1000 key-frames, where counting their key-frames
// through the same index took 43 ms). Four columns; read by IdRange.
constexpr const char* kKeyframeIdRange =
    "(SELECT min(id) FROM keyframes WHERE performance_id = p.id AND "
    "selected = 0), (SELECT min(id) FROM keyframes WHERE performance_id = "
    "p.id AND selected = 1), (SELECT max(id) FROM keyframes WHERE "
    "performance_id = p.id AND selected = 0), (SELECT max(id) FROM "
    "keyframes WHERE performance_id = p.id AND selected = 1)";

// {first, last} from the four columns of kKeyframeIdRange at
// `c`; {0, 0} for a performance without key-frames.
std::pair<std::int64_t, std::int64_t> IdRange(const Stmt& s, int c) {
  const std::int64_t first = s.IsNull(c) ? s.Int(c + 1)  // NULL reads 0
                             : s.IsNull(c + 1)
                                 ? s.Int(c)
                                 : std::min(s.Int(c), s.Int(c + 1));
  return {first, std::max(s.Int(c + 2), s.Int(c + 3))};
}

}  // namespace

Result<std::pair<std::int64_t, std::int64_t>> Catalog::KeyframeIdRange(
    std::int64_t performance_id) {
  static const std::string sql = std::string("SELECT ") + kKeyframeIdRange +
                                 " FROM performances p WHERE p.id = ?";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading key-frame ids");
  s.Bind(1, performance_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE)
    return std::make_pair(std::int64_t{0}, std::int64_t{0});
  if (rc != SQLITE_ROW) return Error("reading key-frame ids");
  return IdRange(s, 0);
}

Result<std::vector<Catalog::KeyframeStamp>> Catalog::KeyframeStamps() {
  static const std::string sql =
      std::string(
          "SELECT p.id, p.descriptor_version, p.content_hash, p.indexed_at, ") +
      kKeyframeIdRange + " FROM performances p ORDER BY p.id";
  Stmt s(db_, stmts_.get(), sql.c_str());
  if (!s.ok()) return Error("reading key-frame stamps");
  std::vector<KeyframeStamp> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    KeyframeStamp k;
    k.performance_id = s.Int(0);
    k.descriptor_version = static_cast<int>(s.Int(1));
    k.content_hash = s.Text(2);
    k.indexed_at = s.Text(3);
    std::tie(k.first_keyframe_id, k.last_keyframe_id) = IdRange(s, 4);
    out.push_back(std::move(k));
  }
  if (rc != SQLITE_DONE) return Error("reading key-frame stamps");
  return out;
}

Result<std::int64_t> Catalog::Generation() {
  return MetaInt("generation", "reading the generation");
}

Result<std::vector<Catalog::PerformanceBrief>> Catalog::Briefs() {
  Stmt s(db_,
         "SELECT id, path, format, content_hash, descriptor_version, "
         "descriptor_note IS NULL FROM performances ORDER BY id");
  if (!s.ok()) return Error("listing performances");
  std::vector<PerformanceBrief> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    PerformanceBrief b;
    b.id = s.Int(0);
    b.path = s.Text(1);
    b.format = s.Text(2);
    b.content_hash = s.Text(3);
    b.descriptor_version = static_cast<int>(s.Int(4));
    b.has_descriptors = s.Int(5) != 0;
    out.push_back(std::move(b));
  }
  if (rc != SQLITE_DONE) return Error("listing performances");
  return out;
}

Result<Metadata> Catalog::MetadataOf(std::int64_t performance_id) {
  Stmt s(db_,
         "SELECT key, value FROM performance_metadata WHERE performance_id "
         "= ?");
  if (!s.ok()) return Error("reading metadata");
  s.Bind(1, performance_id);
  Metadata out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out[s.Text(0)] = s.Text(1);
  if (rc != SQLITE_DONE) return Error("reading metadata");
  return out;
}

Result<std::map<std::int64_t, Metadata>> Catalog::AllMetadata() {
  Stmt s(db_, "SELECT performance_id, key, value FROM performance_metadata");
  if (!s.ok()) return Error("reading metadata");
  std::map<std::int64_t, Metadata> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out[s.Int(0)][s.Text(1)] = s.Text(2);
  if (rc != SQLITE_DONE) return Error("reading metadata");
  return out;
}

Result<MetadataEntries> Catalog::AllMetadataEntries() {
  Stmt s(db_,
         "SELECT performance_id, key, value, source, source_line, "
         "applied_path FROM performance_metadata");
  if (!s.ok()) return Error("reading metadata");
  MetadataEntries out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    MetadataEntry& e = out[s.Int(0)][s.Text(1)];
    e.value = s.Text(2);
    e.source = s.Text(3);
    e.source_line = static_cast<int>(s.Int(4));
    e.applied_path = s.Text(5);
  }
  if (rc != SQLITE_DONE) return Error("reading metadata");
  return out;
}

Result<std::vector<ManifestRecord>> Catalog::Manifests() {
  Stmt s(db_, stmts_.get(),
         "SELECT path, content_hash, given, read_at FROM manifests ORDER BY "
         "path");
  if (!s.ok()) return Error("reading the manifests remembered");
  std::vector<ManifestRecord> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW)
    out.push_back({s.Text(0), s.Text(1), s.Int(2), s.Text(3)});
  if (rc != SQLITE_DONE) return Error("reading the manifests remembered");
  return out;
}

Status Catalog::UpdateMetadata(const MetadataEntries& changes,
                               const std::vector<ManifestRecord>& remember,
                               const std::vector<std::string>& forget) {
  if (changes.empty() && remember.empty() && forget.empty())
    return Status::Ok();
  KINESPHERE_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  auto fail = [&](const char* what) {
    Status st = Error(what);
    Exec("ROLLBACK");
    return st;
  };
  if (Status st = WriteMetadata(changes); !st.ok()) {
    Exec("ROLLBACK");
    return st;
  }
  Stmt put(db_,
           "INSERT OR REPLACE INTO manifests (path, content_hash, given, "
           "read_at) VALUES (?, ?, ?, strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))");
  Stmt del(db_, "DELETE FROM manifests WHERE path = ?");
  if (!put.ok() || !del.ok()) return fail("preparing to remember manifests");
  for (const ManifestRecord& m : remember) {
    put.Reset();
    put.Bind(1, m.path).Bind(2, m.content_hash).Bind(3, m.given);
    if (put.Step() != SQLITE_DONE) return fail("remembering a manifest");
  }
  for (const std::string& path : forget) {
    del.Reset();
    if ((del.Bind(1, path), del.Step()) != SQLITE_DONE)
      return fail("forgetting a manifest");
  }
  return Exec("COMMIT");
}

Status Catalog::ReplaceMetadata(const MetadataEntries& entries) {
  if (entries.empty()) return Status::Ok();
  KINESPHERE_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
  if (Status st = WriteMetadata(entries); !st.ok()) {
    Exec("ROLLBACK");
    return st;
  }
  return Exec("COMMIT");
}

Status Catalog::WriteMetadata(const MetadataEntries& entries) {
  auto fail = [&](const char* what) { return Error(what); };
  Stmt del(db_, "DELETE FROM performance_metadata WHERE performance_id = ?");
  Stmt ins(db_,
           "INSERT INTO performance_metadata (performance_id, key, value, "
           "source, source_line, applied_path) SELECT ?, ?, ?, ?, ?, ? "
           "WHERE EXISTS (SELECT 1 FROM performances WHERE id = ?1)");
  if (!del.ok() || !ins.ok()) return fail("preparing to write metadata");
  for (const auto& [id, keys] : entries) {
    del.Reset();
    if ((del.Bind(1, id), del.Step()) != SQLITE_DONE)
      return fail("removing old metadata");
    for (const auto& [key, e] : keys) {
      ins.Reset();
      ins.Bind(1, id).Bind(2, key).Bind(3, e.value).Bind(4, e.source);
      ins.Bind(5, e.source_line).Bind(6, e.applied_path);
      if (ins.Step() != SQLITE_DONE) return fail("writing metadata");
    }
  }
  return Status::Ok();
}

}  // namespace kinesphere
