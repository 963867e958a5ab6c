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
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kinesphere/keyframes.h"
#include "kinesphere/status.h"
#include "kinesphere/volume.h"

struct sqlite3;

namespace kinesphere {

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
  int frames_with_gaps = 0;
  std::vector<std::string> warnings;
  std::optional<std::string> descriptor_note;
  // The pose descriptor version (descriptor.h) its key-frames were
  // described with.
  int descriptor_version = 0;
  int keyframes = 0;           // filled by List(): all raw extrema
  int selected_keyframes = 0;  // filled by List()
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
  std::vector<float> points;      // 3 per body point, metres, NaN = missing
  std::vector<float> descriptor;  // empty when none
};

struct SkeletonPoint {
  std::string name;
  int parent = -1;  // -1 for roots and marker data
};

// Everything the catalog stores of one performance, as the ingest builds it.
struct IndexedTake {
  PerformanceRecord performance;  // id, keyframes counts ignored
  std::vector<SkeletonPoint> skeleton;
  VolumeCurve curve;
  std::vector<KeyframeRecord> keyframes;  // ids ignored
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
  int descriptor_version = 0;
};

class Catalog {
 public:
  // Opens (with `create`, creating) the database at `path` and brings its
  // schema up to date. Errors name the path: not a database, from a newer
  // version, missing (without `create`).
  static Result<std::unique_ptr<Catalog>> Open(const std::string& path,
                                               bool create);
  // Opens the existing catalog at `path` for reading only: SQLite's
  // read-only mode and query_only, so that nothing done through this object
  // can write the database; the schema is not migrated (a catalog of
  // another schema version is an error saying to run kinesphere-index on
  // it). Put/Touch/Remove fail. Errors name the path as for Open.
  static Result<std::unique_ptr<Catalog>> OpenReadOnly(const std::string& path);
  ~Catalog();
  Catalog(const Catalog&) = delete;
  Catalog& operator=(const Catalog&) = delete;

  const std::string& path() const { return path_; }
  // The schema version (PRAGMA user_version) of this build.
  static int SchemaVersion();

  Result<std::vector<FileState>> FileStates();
  // Replaces any performance with the same path by `take`, in one
  // transaction. Returns the new performance id. Performance and key-frame
  // ids are never reused, even after Remove or a replacement: an old id
  // names what it named or nothing.
  Result<std::int64_t> Put(const IndexedTake& take);
  // The file's bytes are unchanged but its size/mtime record is stale.
  Status Touch(std::int64_t id, std::int64_t size, std::int64_t mtime_ns);
  Status Remove(std::int64_t id);

  Result<std::vector<PerformanceRecord>> List();
  Result<PerformanceRecord> Get(std::int64_t id);
  // Resolves what a person typed: an id, a path, or a unique file-name or
  // path suffix. Returns every candidate (none: empty; several: ambiguous).
  Result<std::vector<PerformanceRecord>> Find(const std::string& spec);
  Result<std::vector<KeyframeRecord>> Keyframes(std::int64_t performance_id,
                                                bool selected_only);
  Result<KeyframeRecord> Keyframe(std::int64_t keyframe_id);
  Result<std::vector<SkeletonPoint>> Skeleton(std::int64_t performance_id);
  Result<VolumeCurve> Curve(std::int64_t performance_id);
  // The pose descriptors of every key-frame that has one, of performances
  // described with descriptor `version` (only selected key-frames with
  // `selected_only`; only `performance_id`'s when given), in key-frame id
  // order.
  struct DescriptorSet {
    int dim = 0;
    std::vector<std::int64_t> keyframe_ids;
    std::vector<std::int64_t> performance_ids;  // parallel to keyframe_ids
    std::vector<float> values;                  // dim per key-frame
  };
  Result<DescriptorSet> Descriptors(
      bool selected_only, int version,
      std::optional<std::int64_t> performance_id = std::nullopt);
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
  // Grows with every Put/Remove; lets derived indexes notice changes.
  Result<std::int64_t> Generation();
  // A random 32-hex-digit identity given to the catalog when it is first
  // opened writable; "" for an old catalog opened from a read-only file.
  // With Generation, it names one state of one catalog.
  Result<std::string> Id();
  // A read transaction: the reads between BeginRead and EndRead see one
  // snapshot, whatever an indexer commits meanwhile (WAL). Not nestable,
  // and not to be mixed with Put/Touch/Remove.
  Status BeginRead();
  Status EndRead();

 private:
  Catalog(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  Status Exec(const char* sql);
  Status Error(const char* what) const;
  Status BumpGeneration();
  Status RecordLastIds();
  Result<std::int64_t> LastId(const char* table);
  // An integer of the meta table; `what` names the read in errors.
  Result<std::int64_t> MetaInt(const std::string& key, const char* what);

  sqlite3* db_;
  std::string path_;
};

}  // namespace kinesphere

#endif  // KINESPHERE_CATALOG_H_
