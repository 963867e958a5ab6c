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

#include "kinesphere/catalog.h"
#include "store/blob_codec.h"
#include "store/checkpointer.h"
#include "store/ids_file.h"
#include "store/schema_sql.h"
#include "store/sqlite_stmt.h"
#include "store/write_transaction.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere {

using internal::Stmt;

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
  internal::WriteTransaction tx(*this);
  KINESPHERE_RETURN_IF_ERROR(tx.status());
  // Checked again under the write lock: another process may have created
  // or migrated the catalog since.
  std::int64_t version = 0;
  KINESPHERE_RETURN_IF_ERROR(CheckSchema(&version));
  const bool created = version == 0;
  for (const auto& m : internal::SchemaMigrations()) {
    if (m.version <= version) continue;
    Status st = Exec(m.sql);
    if (st.ok())
      st = Exec(("PRAGMA user_version = " + std::to_string(m.version)).c_str());
    if (!st.ok())
      return st.WithContext(std::string("applying schema/") + m.name);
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
  KINESPHERE_RETURN_IF_ERROR(st);
  // The ids file names this file from now on (a restored backup moved over
  // the catalog is another file: CheckWalBelongs). Under the write lock, as
  // every write of it.
  const internal::IdsFile ids = internal::ReadIdsFile(IdsFilePath(path_));
  if (const std::string file = internal::FileIdentity(path_); ids.file != file)
    KINESPHERE_RETURN_IF_ERROR(internal::WriteIdsFile(
        IdsFilePath(path_), {ids.performances, ids.keyframes, file}));
  KINESPHERE_RETURN_IF_ERROR(tx.Commit());
  // Give the pages the compacting migration freed back to the file system.
  // Best effort: VACUUM needs the database to itself for a moment, and
  // should another connection be reading, the free pages are simply reused
  // by later writes.
  if (!created && version < kCompactVersion &&
      SchemaVersion() >= kCompactVersion)
    (void)Exec("VACUUM");
  return Status::Ok();
}

namespace {

// Whether `path` may be opened as a catalog: a regular file (or, to
// create, an absent one). SQLite would block on a FIFO, and a directory,
// a device or an empty file deserves a clear word.
Status CheckCatalogFile(const std::string& path, bool create) {
  const std::string shown = internal::EscapeControl(path);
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
  Status kind = create ? internal::CheckRegularOrAbsent(path)
                       : internal::CheckRegularFile(path);
  if (!kind.ok())
    return kind.WithMessage(internal::EscapeControl(kind.message()) +
                            " (a catalog is an SQLite file)");
  if (!create && st.st_size == 0)
    return Status::InvalidArgument(
        shown +
        ": an empty file, not a Kinesphere catalog (kinesphere-index --db " +
        shown + " PATH... makes one; read commands never write)");
  return Status::Ok();
}

// A connection to `name` (a path or a file: URI) with the catalog's
// settings: a 5 s busy timeout, extended result codes.
Result<sqlite3*> OpenConnection(const std::string& name, int flags,
                                const std::string& shown) {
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
}

}  // namespace

Status Catalog::ReadSchemaVersion(std::int64_t* version, int* rc) {
  // Version and tables are read in one snapshot.
  KINESPHERE_RETURN_IF_ERROR(Exec("BEGIN DEFERRED"));
  Status st = CheckSchema(version);
  *rc = sqlite3_extended_errcode(db_) & 0xff;
  (void)Exec("COMMIT");
  return st;
}

Status Catalog::SetUpForWriting() {
  KINESPHERE_RETURN_IF_ERROR(Exec("PRAGMA foreign_keys = ON"));
  // 8 KiB pages for a new file (an existing one keeps its own): the curve
  // blobs of a take (12 bytes a frame) then mostly fit a page instead of
  // half-filling an overflow page, and the catalog of ../shared/mocap is
  // 3% smaller. Only takes effect before the first table is created.
  KINESPHERE_RETURN_IF_ERROR(Exec("PRAGMA page_size = 8192"));
  // Switching the journal mode needs the file to itself, and SQLite answers
  // "database is locked" at once, without its busy handler, while another
  // process holds a lock (two indexers creating one catalog): retry for as
  // long as the busy timeout.
  for (int attempt = 0;; ++attempt) {
    Stmt s(db_, nullptr, "PRAGMA journal_mode = WAL");
    const int step = s.ok() ? s.Step() : SQLITE_ERROR;
    if (step == SQLITE_ROW) break;
    if ((step & 0xff) != SQLITE_BUSY || attempt >= 500)
      return Error("cannot switch to WAL mode");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  KINESPHERE_RETURN_IF_ERROR(Exec("PRAGMA synchronous = NORMAL"));
  if (Status st = internal::RegisterCodecFunctions(db_); !st.ok())
    return st.WithContext(shown_);
  return BringUpToDate();
}

Result<std::unique_ptr<Catalog>> Catalog::Open(const std::string& path,
                                               bool create) {
  const std::string shown = internal::EscapeControl(path);
  KINESPHERE_RETURN_IF_ERROR(CheckCatalogFile(path, create));
  KINESPHERE_RETURN_IF_ERROR(
      internal::CheckWalBelongs(path, IdsFilePath(path)));
  const int flags = (create ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE
                            : SQLITE_OPEN_READONLY) |
                    SQLITE_OPEN_NOMUTEX;
  Result<sqlite3*> db = OpenConnection(path, flags, shown);
  if (!db.ok()) return db.status();
  std::unique_ptr<Catalog> c(new Catalog(*db, path, create));

  // Reading the version is the first access: it tells a non-database file,
  // and, reading, whether SQLite can use the file where it is.
  std::int64_t version = 0;
  int rc = SQLITE_OK;  // SQLite's code when the check fails
  Status checked = c->ReadSchemaVersion(&version, &rc);
  if (!checked.ok() && !create &&
      (rc == SQLITE_CANTOPEN || rc == SQLITE_READONLY || rc == SQLITE_IOERR)) {
    // Read-only media: no -shm file can be made beside a WAL catalog.
    // Immutable: SQLite reads the file as it is, without locks.
    Result<sqlite3*> imm = OpenConnection(
        FileUri(path) + "?immutable=1",
        SQLITE_OPEN_READONLY | SQLITE_OPEN_URI | SQLITE_OPEN_NOMUTEX, shown);
    if (!imm.ok()) return checked;
    c.reset(new Catalog(*imm, path, false));
    c->read_only_note_ =
        shown +
        ": read as an immutable file (it is on read-only media, or its "
        "folder cannot be written): changes another process makes "
        "meanwhile are not seen (" +
        checked.message() + ")";
    checked = c->ReadSchemaVersion(&version, &rc);
  }
  if (!checked.ok()) return checked;
  if (create) {
    KINESPHERE_RETURN_IF_ERROR(c->SetUpForWriting());
    return c;
  }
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

Result<std::int64_t> Catalog::MetaInt(const std::string& key,
                                      const char* what) {
  Stmt s(db_, stmts_.get(),
         "SELECT CAST(value AS INTEGER) FROM meta WHERE key = ?");
  if (!s.ok()) return Error(what);
  s.Bind(1, key);
  if (s.Step() != SQLITE_ROW) return Error(what);
  return s.Int(0);
}

Result<std::int64_t> Catalog::Generation() {
  return MetaInt("generation", "reading the generation");
}

Status Catalog::BumpGeneration(std::int64_t steps) {
  KINESPHERE_RETURN_IF_ERROR(
      Exec(("UPDATE meta SET value = CAST(value AS INTEGER) + " +
            std::to_string(steps) + " WHERE key = 'generation'")
               .c_str()));
  return NewStateToken();
}

namespace internal {

WriteTransaction::WriteTransaction(Catalog& catalog)
    : catalog_(catalog), status_(catalog.Exec("BEGIN IMMEDIATE")) {
  open_ = status_.ok();
}

WriteTransaction::~WriteTransaction() {
  if (open_) (void)catalog_.Exec("ROLLBACK");
}

Status WriteTransaction::Commit() {
  Status st = catalog_.Exec("COMMIT");
  if (st.ok()) open_ = false;
  return st;
}

}  // namespace internal

}  // namespace kinesphere
