// The archive catalog: an SQLite database (schema/*.sql, WAL mode) holding
// every indexed performance with its volume curve, key-frames and body
// points.
//
// Units at this boundary: litres, square metres, metres, seconds; frames
// 0-based. A Catalog object is used by one thread at a time; several
// processes may open the same file (SQLite's locking, 5 s busy timeout).
#ifndef KINESPHERE_CATALOG_H_
#define KINESPHERE_CATALOG_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/keyframes.h"
#include "kinesphere/metadata.h"
#include "kinesphere/pose_track.h"
#include "kinesphere/status.h"
#include "kinesphere/volume.h"

struct sqlite3;

namespace kinesphere {

namespace internal {
class StatementCache;          // src/store/sqlite_stmt.h
class BackgroundCheckpointer;  // src/store/checkpointer.h
class WriteTransaction;        // src/store/write_transaction.h
}  // namespace internal

struct PerformanceRecord {
  std::int64_t id = 0;
  std::string path;  // absolute
  std::int64_t size = 0;
  std::int64_t mtime_ns = 0;
  std::string content_hash;
  std::string format;
  int frames = 0;
  double fps = 0;
  int points = 0;
  std::string unit, unit_source, up, up_source, hull, selection;
  // The marker map it was indexed with: "" for the built-in rules, else
  // "PATH#HASH" (the map's path and the XXH3-64 of its bytes).
  std::string markers;
  int frames_with_gaps = 0;
  std::vector<std::string> warnings;
  std::optional<std::string> descriptor_note;
  // The pose descriptor version (descriptor.h) its key-frames were
  // described with.
  int descriptor_version = 0;
  // The seconds of the take's moving frames, and of those the seconds
  // within the cover radius of a selected key-frame (movement.h); nullopt
  // for a take indexed before they were measured.
  std::optional<double> moving_s, covered_s;
  // covered_s / moving_s; nullopt when not measured or nothing moves.
  std::optional<double> coverage() const {
    if (!moving_s || !covered_s || !(*moving_s > 0)) return std::nullopt;
    return *covered_s / *moving_s;
  }
  int keyframes = 0;           // filled by List(), Get(): all raw extrema
  int selected_keyframes = 0;  // filled by List(), Get()
  Metadata metadata;           // filled by List() (manifests, metadata.h)
  // A take that was indexed and whose file then failed to read: since when
  // (ISO 8601 UTC, the first failed run) and why (the reader's located
  // message). It keeps its id, metadata and the fields above as last
  // indexed, but no key-frames, curve or skeleton (MarkUnreadable).
  // Empty: readable.
  std::string unreadable_since;
  std::string unreadable_reason;
  bool unreadable() const { return !unreadable_since.empty(); }
  double duration_s() const { return fps > 0 ? frames / fps : 0; }
};

struct KeyframeRecord {
  std::int64_t id = 0;
  std::int64_t performance_id = 0;
  int frame = 0;
  double time_s = 0;
  ExtremumKind kind = ExtremumKind::kMax;
  double volume_l = 0, area_m2 = 0, height_m = 0, prominence_l = 0;
  bool selected = true;
  // 3 per body point (skeleton order), metres, the file's axes, NaN =
  // missing. Put stores them for selected key-frames only (int16 about the
  // points' centre: within 1/65534 of their largest distance from it, 15 um
  // for a body 2 m tall); read back, an unselected raw extremum has none
  // (empty): FillKeyframePoints (ingest.h) reads them from the take's file.
  std::vector<float> points;
  // Empty when none. Stored as int16 with a float32 scale: read back, each
  // component is within max|component| / 65534 of what was Put.
  std::vector<float> descriptor;
  // The bones the descriptor has (descriptor.h BoneMaskOf: bit b for
  // CanonicalBones()[b]); kAllBones for a whole one and for none. Stored
  // as NULL when whole (keyframes.bone_mask, schema 10).
  std::uint32_t bone_mask = kAllBones;
};

// One stored metadata value of a performance, with where it came from.
struct MetadataEntry {
  std::string value;
  std::string source;   // the manifest, absolute
  int source_line = 0;  // 1-based
  // The performance's path when the value was applied: a file that has
  // moved since keeps the value even when the manifest no longer names it.
  std::string applied_path;
  bool operator==(const MetadataEntry& o) const {
    return value == o.value && source == o.source &&
           source_line == o.source_line && applied_path == o.applied_path;
  }
  bool operator!=(const MetadataEntry& o) const { return !(*this == o); }
};
// performance id -> key -> entry.
using MetadataEntries =
    std::map<std::int64_t, std::map<std::string, MetadataEntry>>;

struct SkeletonPoint {
  std::string name;
  int parent = -1;  // -1 for roots and marker data
};

// Everything the catalog stores of one performance, as the ingest builds it.
struct IndexedTake {
  PerformanceRecord performance;  // id, keyframes counts ignored
  // The id of a performance this take replaces at another path (a file
  // moved: same content, old path gone); 0 for none. See Catalog::Put.
  std::int64_t moved_from_id = 0;
  std::vector<SkeletonPoint> skeleton;
  VolumeCurve curve;
  std::vector<KeyframeRecord> keyframes;  // ids ignored
  // The take's 10 fps rows and mean (pose_track.h); no rows when it has no
  // descriptors. A take whose rows all lack a descriptor while some
  // key-frames have one gets the mean of those key-frames' descriptors.
  // Stored packed (src/store/track_codec.h: the rebuilt rows within 5e-3
  // per component, about 42 bytes a row), the mean as int16 (within 1e-5).
  PoseTrack track;
};

// A take as Put stores it: the CPU part of a Put (quantizing the points
// and descriptors, the curve blob, the warnings' JSON) done before any
// database is touched, so that many threads can encode while one writes
// (Catalog::Encode). Holds no reference to anything.
struct EncodedTake {
  // The take, with every key-frame's points and descriptor moved into the
  // blobs below (empty vectors here).
  IndexedTake take;
  std::string warnings_json;
  std::string curve;
  // Per key-frame of take.keyframes: its points (empty for an unselected
  // key-frame: only selected ones keep them) and its descriptor.
  std::vector<std::string> points, descriptors;
  // The packed track (without its mean; take.track keeps only its step),
  // its number of rows, and the mean.
  std::string track, mean;
  std::int64_t track_rows = 0;
};

// What the indexer needs to decide whether a file changed.
struct FileState {
  std::int64_t id = 0;
  std::string path;
  std::int64_t size = 0;
  std::int64_t mtime_ns = 0;
  std::string content_hash;
  // The settings it was indexed with, to tell when options changed.
  std::string unit, unit_source, up, up_source, hull, selection;
  std::string markers;  // PerformanceRecord::markers
  int descriptor_version = 0;
  bool unreadable = false;  // PerformanceRecord::unreadable(): read it again
  // Its 10 fps rows are stored (false: indexed by a build before schema 9,
  // re-index it).
  bool has_motion_rows = false;
};

// A manifest the catalog remembers (metadata.h: re-read on every run while
// it exists).
struct ManifestRecord {
  std::string path;          // absolute, links resolved
  std::string content_hash;  // of its bytes when last read; "" unknown
  // 0: a folder's kinesphere.csv; > 0: a --metadata FILE, larger when given
  // more recently.
  std::int64_t given = 0;
  std::string read_at;  // ISO 8601 UTC, when last read (set by the catalog)
};

class Catalog {
 public:
  // Opens the catalog at `path`.
  //
  // With `create`, for writing: creates the file when absent, and checks and
  // brings its schema up to date in one write transaction, so that two
  // processes creating one new catalog at once both succeed.
  //
  // Without `create`, for reading only: nothing is created, written or
  // upgraded (an empty file, an SQLite database of another program or an
  // older schema are errors that say to run kinesphere-index). On read-only
  // media, where SQLite cannot make its shared-memory file, the file is
  // opened as immutable and read_only_note() says so.
  //
  // Only a regular file (or, with `create`, an absent one) is opened.
  // Errors name the path and say what it is instead: missing, a directory,
  // not a database, damaged (with how to recover), from a newer version.
  static Result<std::unique_ptr<Catalog>> Open(const std::string& path,
                                               bool create);
  ~Catalog();
  Catalog(const Catalog&) = delete;
  Catalog& operator=(const Catalog&) = delete;

  // Whether Put/Touch/Remove may be used (Open with `create`).
  bool writable() const { return writable_; }
  // Empty, or why the catalog is read as an immutable file ("... is on
  // read-only media ...": changes another process makes meanwhile are not
  // seen), for the programs to say.
  const std::string& read_only_note() const { return read_only_note_; }

  const std::string& path() const { return path_; }
  // The schema version (PRAGMA user_version) of this build.
  static int SchemaVersion();

  Result<std::vector<FileState>> FileStates();
  // Replaces any performance with the same path (and, when
  // take.moved_from_id is set, that performance) by `take`, in one
  // transaction, and returns its id. Ids:
  //  - A performance keeps its id for as long as its path is in the
  //    catalog, however often it is re-indexed (new content, other options,
  //    a new descriptor version); a moved file takes over the id of the
  //    performance it replaces. Otherwise it gets an id never given before.
  //  - Key-frame ids are new with every Put of a take (its key-frames may
  //    differ), and never reused: an old key-frame id names the pose it
  //    named or nothing.
  // Storage (schema/005_compact_storage.sql): the curve is one blob of
  // float32 per take; key-frame points and descriptors are quantized as
  // KeyframeRecord says, and every key-frame must have its points (an
  // InvalidArgument otherwise).
  Result<std::int64_t> Put(const IndexedTake& take);
  // `take` encoded for Put/PutBatch. Pure and thread-safe (static: no
  // catalog needed). InvalidArgument, naming the path and frame, for a
  // key-frame without points.
  static Result<EncodedTake> Encode(IndexedTake take);
  // Put of every take of `takes` (distinct paths) in one transaction: all
  // or none. The ids are in `takes`' order; the generation grows by the
  // number of takes. The indexer's workers use it, one at a time, to
  // commit the takes finished meanwhile (encoded in parallel) at once: one
  // commit, one ids file, statements prepared once, no work but the rows.
  Result<std::vector<std::int64_t>> PutBatch(
      const std::vector<const EncodedTake*>& takes);
  // For a long run of writes (the indexer): the WAL checkpoints (copying
  // committed pages into the catalog file, with its fsyncs) run on a
  // thread and connection of their own after every commit that leaves 256
  // pages or more in the WAL (2 MB of a new catalog's 8 KiB pages), instead of
  // inside this connection's commits and its close (store/checkpointer.h).
  // Durability is unchanged. Writable catalogs only; a no-op when the second
  // connection cannot be opened. Not thread-safe with this catalog's other
  // calls (like them all).
  void CheckpointInBackground();
  // The file's bytes are unchanged but its size/mtime record is stale.
  Status Touch(std::int64_t id, std::int64_t size, std::int64_t mtime_ns);
  Status Remove(std::int64_t id);
  // The file of performance `id` no longer reads (`reason`, the reader's
  // message): keeps the performance (id, path, metadata, the record as last
  // indexed), drops its key-frames, curve and skeleton so that nothing is
  // answered from content the file no longer has, and marks it unreadable
  // (since now, unless it already was). Put of the take's path later replaces
  // it under the same id. A no-op when it is already unreadable for `reason`.
  Status MarkUnreadable(std::int64_t id, const std::string& reason);

  Result<std::vector<PerformanceRecord>> List();
  // The warnings stored with each performance that has any, by path.
  Result<std::map<std::string, std::vector<std::string>>> StoredWarnings();
  // What a filter (metadata.h) needs of every performance, without List's
  // key-frame counts.
  struct PerformanceBrief {
    std::int64_t id = 0;
    std::string path, format, content_hash;
    int descriptor_version = 0;
    bool has_descriptors = false;  // descriptor_note is NULL
  };
  Result<std::vector<PerformanceBrief>> Briefs();
  Result<PerformanceRecord> Get(std::int64_t id);
  // The same record without the key-frame counts (keyframes and
  // selected_keyframes are 0), which cost most of a Get: for searches that
  // need the path, content hash and descriptor fields of many results.
  Result<PerformanceRecord> GetWithoutCounts(std::int64_t id);
  // The id of the performance stored at exactly `path`; 0 for none.
  Result<std::int64_t> IdOfPath(const std::string& path);
  // How a name that is neither an id nor a stored path matches paths.
  enum class NameMatch {
    // Whole trailing path components ("take.bvh", "noh/take.bvh") and,
    // failing that, any suffix ("_pro.bvh"): for looking takes up.
    kAnySuffix,
    // Whole trailing path components only: for changing the catalog
    // (--remove), where "oxing.bvh" must not name "Boxing.bvh".
    kWholeComponents,
  };
  // Resolves what a person typed: an id, a path, or a unique file-name or
  // path suffix. Returns every candidate (none: empty; several: ambiguous).
  Result<std::vector<PerformanceRecord>> Find(
      const std::string& spec, NameMatch match = NameMatch::kAnySuffix);
  // The one performance `spec` names: NotFound "no performance matches
  // 'spec' ..." or InvalidArgument "'spec' is ambiguous; it matches N
  // performances:" with one line per candidate (id and path), at most 20,
  // then how many more there are.
  Result<PerformanceRecord> FindOne(const std::string& spec,
                                    NameMatch match = NameMatch::kAnySuffix);
  Result<std::vector<KeyframeRecord>> Keyframes(std::int64_t performance_id,
                                                bool selected_only);
  Result<KeyframeRecord> Keyframe(std::int64_t keyframe_id);
  // The smallest and largest key-frame id of a performance ({0, 0} when it
  // has none): its key-frames, and no other's, have ids in that range.
  Result<std::pair<std::int64_t, std::int64_t>> KeyframeIdRange(
      std::int64_t performance_id);
  // Keyframe without reading its points and descriptor (both left empty):
  // what a search result names (frame, time, kind, volumes).
  Result<KeyframeRecord> KeyframeWithoutBlobs(std::int64_t keyframe_id);
  Result<std::vector<SkeletonPoint>> Skeleton(std::int64_t performance_id);
  // The volume curve as stored (float32: each value within a relative 6e-8
  // of what was Put); frames_with_gaps is left 0 (see PerformanceRecord).
  Result<VolumeCurve> Curve(std::int64_t performance_id);
  // The pose descriptors of every key-frame that has one, of performances
  // described with descriptor `version` (only selected key-frames with
  // `selected_only`; only `performance_id`'s when given; only the whole or
  // only the partial ones, KeyframeRecord::bone_mask, when `rows` says so),
  // in key-frame id order.
  enum class DescriptorRows { kAll, kWhole, kPartial };
  struct DescriptorSet {
    int dim = 0;
    std::vector<std::int64_t> keyframe_ids;
    std::vector<std::int64_t> performance_ids;  // parallel to keyframe_ids
    std::vector<float> values;                  // dim per key-frame
  };
  Result<DescriptorSet> Descriptors(
      bool selected_only, int version,
      std::optional<std::int64_t> performance_id = std::nullopt,
      DescriptorRows rows = DescriptorRows::kAll);
  // The 10 fps rows of a performance, with its mean (pose_track.h; the
  // rows rebuilt from the stored track, see IndexedTake::track). NotFound
  // when the performance has none stored (indexed before schema 9, or
  // unreadable).
  Result<PoseTrack> Track(std::int64_t performance_id);
  // Every performance's 10 fps rows (those that have some), by ascending
  // performance id; one read of the table.
  Result<std::vector<std::pair<std::int64_t, PoseTrack>>> Tracks();
  // How many performances have 10 fps rows stored.
  Result<int> TakesWithRows();
  // The take mean of every performance that has one (a take without rows
  // has none), by performance id.
  Result<std::map<std::int64_t, std::vector<float>>> TakeMeans();
  // One performance's take mean; empty when it has none.
  Result<std::vector<float>> TakeMean(std::int64_t performance_id);
  // How many performances with pose descriptors of `version` have no take
  // mean stored (indexed before schema 9).
  Result<int> PerformancesWithoutMeans(int version);
  // How many performances with pose descriptors each descriptor version
  // has.
  Result<std::map<int, int>> DescriptorVersions();
  // The performances whose content hash (PerformanceRecord::content_hash)
  // is `content_hash`: the same recording, wherever its files are.
  Result<std::vector<std::int64_t>> PerformancesWithHash(
      const std::string& content_hash);
  // The performance of each key-frame id, in order; NotFound for an id
  // that is not in the catalog.
  Result<std::vector<std::int64_t>> PerformancesOf(
      const std::vector<std::int64_t>& keyframe_ids);
  // Metadata (metadata.h). A performance keeps its metadata through Put (it
  // keeps its id); Remove deletes it. Changing metadata changes neither the
  // generation nor the state token: no derived index depends on it.
  Result<Metadata> MetadataOf(std::int64_t performance_id);
  Result<std::map<std::int64_t, Metadata>> AllMetadata();
  Result<MetadataEntries> AllMetadataEntries();
  // How many performances have each value of each metadata column (the
  // archive page's facets), counted as a filter (metadata.h) keeps them:
  // values that differ only in ASCII case are one (shown as the smallest
  // spelling), and `tags` counts each tag of a cell on its own; the take's
  // own format comes as the key "format" (a metadata column of that name is
  // left out: a filter's format=X is the take's). Of the performances `among`
  // only (ids not in the catalog ignored), or of all when it is nullptr. Sorted
  // by key, then count (most first), then value.
  struct ValueCount {
    std::string key, value;
    int count = 0;
  };
  Result<std::vector<ValueCount>> ValueCounts(
      const std::vector<std::int64_t>* among = nullptr);
  // For each performance in `entries`, replaces all of its metadata by its
  // entries there (an empty map clears it), in one transaction. Entries of
  // ids that are not in the catalog are ignored.
  Status ReplaceMetadata(const MetadataEntries& entries);
  // The manifests remembered, by path.
  Result<std::vector<ManifestRecord>> Manifests();
  // In one transaction: ReplaceMetadata(changes), then remembers
  // `remember` (replacing records of the same path; read_at is now) and
  // forgets the manifests at `forget` (their values stay unless `changes`
  // drops them).
  Status UpdateMetadata(const MetadataEntries& changes,
                        const std::vector<ManifestRecord>& remember,
                        const std::vector<std::string>& forget);

  // What tells cheaply whether a performance's key-frames differ between
  // two states of the catalog (for indexes kept in memory that follow it):
  // Put gives all of a take's key-frames ids never handed out before (one
  // range), and key-frames are never changed in place, so equal stamps mean
  // the same key-frames (the content hash and indexing time guard against
  // ids handed out again after a restore of both the catalog and its ids
  // file). One per performance, in id order.
  struct KeyframeStamp {
    std::int64_t performance_id = 0;
    std::int64_t first_keyframe_id = 0;  // 0 when it has none
    std::int64_t last_keyframe_id = 0;
    int descriptor_version = 0;
    std::string content_hash;
    std::string indexed_at;
    bool operator==(const KeyframeStamp& o) const {
      return performance_id == o.performance_id &&
             first_keyframe_id == o.first_keyframe_id &&
             last_keyframe_id == o.last_keyframe_id &&
             descriptor_version == o.descriptor_version &&
             content_hash == o.content_hash && indexed_at == o.indexed_at;
    }
    bool operator!=(const KeyframeStamp& o) const { return !(*this == o); }
  };
  Result<std::vector<KeyframeStamp>> KeyframeStamps();
  // Grows with every Put/Remove; lets derived indexes notice changes.
  Result<std::int64_t> Generation();
  // A random 32-hex-digit identity given to the catalog when it is first
  // opened writable; "" for an old catalog opened from a read-only file.
  Result<std::string> Id();
  // A random 32-hex-digit token written anew with every commit (Put, Touch,
  // Remove, and the opening that creates the catalog). It names one state
  // of one catalog: unlike Generation, a restored backup that is written
  // again cannot repeat a token of the original, so a file derived from a
  // state (the pose index) is never taken for another's. "" for an old
  // catalog never written since, opened from a read-only file.
  Result<std::string> StateToken();

  // A read transaction: the reads between BeginRead and EndRead see one
  // snapshot, whatever an indexer commits meanwhile (WAL). Nestable: only
  // the outermost pair begins and ends the transaction, so that a caller
  // holding one (a web request) can call functions that open their own
  // and all of it reads one snapshot. Not to be mixed with
  // Put/Touch/Remove. ReadScope does both.
  Status BeginRead();
  Status EndRead();

  // A read transaction for the object's life: every read through the
  // catalog meanwhile sees one snapshot. Check status() before reading.
  class ReadScope {
   public:
    explicit ReadScope(Catalog& c) : c_(c), status_(c.BeginRead()) {}
    ~ReadScope() {
      if (status_.ok()) (void)c_.EndRead();
    }
    ReadScope(const ReadScope&) = delete;
    ReadScope& operator=(const ReadScope&) = delete;
    const Status& status() const { return status_; }

   private:
    Catalog& c_;
    Status status_;
  };

  // Ids and restores. Performance and key-frame ids are never handed out
  // twice by one catalog file. A restored backup of the file would, on its
  // own, hand out again the ids used after the backup was made: to prevent
  // that, the largest ids ever handed out are also kept in "<path>-ids"
  // beside the catalog (written with every Put; never needed for reading),
  // and Put starts above both. Restoring the catalog file alone therefore
  // keeps ids unique; restoring or deleting "<path>-ids" as well, or moving
  // the restored file elsewhere, lets ids used after the backup come back.
  static std::string IdsFilePath(const std::string& catalog_path);

 private:
  friend class internal::WriteTransaction;  // Exec
  Catalog(sqlite3* db, std::string path, bool writable);
  // Checks the version (and, at version 0, that the file holds no tables)
  // in the current transaction; `*version` gets it.
  Status CheckSchema(std::int64_t* version);
  // The write transaction of Open: check, migrate, identity, token.
  Status BringUpToDate();
  // Open's first read: the schema version (CheckSchema) in one snapshot;
  // `*rc` gets SQLite's primary result code when it fails.
  Status ReadSchemaVersion(std::int64_t* version, int* rc);
  // Open for writing: the connection's settings (foreign keys, the page
  // size of a new file, WAL, synchronous), the codec functions, the schema.
  Status SetUpForWriting();
  Status NewStateToken();
  Status Exec(const char* sql);
  Result<PerformanceRecord> GetPerformance(std::int64_t id, bool counts);
  // ReplaceMetadata's writes, inside the caller's transaction.
  Status WriteMetadata(const MetadataEntries& entries);
  // Steps `sql` (no parameters) to its end through the statement cache;
  // `what` names it in errors.
  Status Run(const char* sql, const char* what);
  Status Error(const char* what) const;
  Status BumpGeneration(std::int64_t steps = 1);
  Status RecordLastIds();
  // PutBatch's record of the largest ids it handed out; `fail` words an
  // SQLite error.
  Status RecordIds(std::int64_t last_performance_id,
                   std::int64_t last_keyframe_id,
                   const std::function<Status(const char*)>& fail);
  Result<std::int64_t> LastId(const char* table);
  // An integer of the meta table; `what` names the read in errors.
  Result<std::int64_t> MetaInt(const std::string& key, const char* what);
  Result<std::string> MetaText(const char* key, const char* what);

  sqlite3* db_;
  // This connection's prepared statements, reused (catalog.cc).
  std::unique_ptr<internal::StatementCache> stmts_;
  std::unique_ptr<internal::BackgroundCheckpointer> checkpointer_;
  std::string path_;
  std::string shown_;  // path_ for messages (control characters escaped)
  bool writable_ = false;
  std::string read_only_note_;
  int read_depth_ = 0;  // BeginRead calls not yet ended
};

}  // namespace kinesphere

#endif  // KINESPHERE_CATALOG_H_
