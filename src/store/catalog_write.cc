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
#include <functional>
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
#include "store/track_codec.h"
#include "store/write_transaction.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere {

using internal::Stmt;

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

Result<std::int64_t> Catalog::LastId(const char* table) {
  return MetaInt(std::string("last_") + table + "_id", "reading the last id");
}

std::string Catalog::IdsFilePath(const std::string& catalog_path) {
  return catalog_path + "-ids";
}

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
  e.track = internal::PackTrack(take.track);
  e.mean = internal::PackMean(take.track.mean);
  e.track_rows = static_cast<std::int64_t>(take.track.rows.size());
  const int step = take.track.step;
  take.track = PoseTrack();
  take.track.step = step;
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

namespace {

// The statements of a batch of Puts, prepared once for the batch, and the
// rows of one take written with them. Inside the caller's transaction.
class TakeRows {
 public:
  using ErrorOf = std::function<Status(const char* what)>;
  TakeRows(sqlite3* db, ErrorOf error)
      : error_(std::move(error)),
        find_(db, "SELECT id FROM performances WHERE path = ?"),
        del_(db, "DELETE FROM performances WHERE id = ?"),
        del_meta_(db,
                  "DELETE FROM performance_metadata WHERE performance_id = ?"),
        perf_(db,
              "INSERT INTO performances (path, size, mtime_ns, content_hash, "
              "format, frames, fps, points, unit, unit_source, up, up_source, "
              "hull, selection, frames_with_gaps, warnings, descriptor_note, "
              "id, descriptor_version, moving_s, covered_s, markers) VALUES "
              "(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)"),
        skel_(db,
              "INSERT INTO skeleton_points (performance_id, idx, name, "
              "parent) VALUES (?,?,?,?)"),
        curve_(db, "INSERT INTO curves (performance_id, curve) VALUES (?,?)"),
        motion_(db,
                "INSERT INTO take_motion (performance_id, step, rows, mean, "
                "track) VALUES (?,?,?,?,?)"),
        kfs_(db,
             "INSERT INTO keyframes (performance_id, frame, time_s, kind, "
             "volume_l, area_m2, height_m, prominence_l, selected, points, "
             "descriptor, id, bone_mask) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)") {}

  Status Prepared() {
    if (!find_.ok() || !del_.ok() || !del_meta_.ok() || !perf_.ok() ||
        !skel_.ok() || !curve_.ok() || !motion_.ok() || !kfs_.ok())
      return error_("preparing");
    return Status::Ok();
  }

  // The id `take` gets, its old rows (and those of a performance at its
  // path that it replaces) removed: the id of the entry at its path, if
  // any, or that of the performance it moved from; else 0 (a new one).
  Result<std::int64_t> ClearFor(const IndexedTake& take) {
    std::int64_t path_id = 0;
    find_.Bind(1, take.performance.path);
    if (const int rc = find_.Step(); rc == SQLITE_ROW)
      path_id = find_.Int(0);
    else if (rc != SQLITE_DONE)
      return error_("looking up the path");
    find_.Reset();
    const std::int64_t id =
        take.moved_from_id != 0 ? take.moved_from_id : path_id;
    // A move onto a path that had its own entry: that performance goes,
    // with its metadata. The take's own old rows go (its metadata stays).
    if (path_id != 0 && path_id != id) {
      del_meta_.Bind(1, path_id);
      if (del_meta_.Step() != SQLITE_DONE)
        return error_("removing old metadata");
      del_meta_.Reset();
      KINESPHERE_RETURN_IF_ERROR(Delete(path_id));
    }
    if (id != 0) KINESPHERE_RETURN_IF_ERROR(Delete(id));
    return id;
  }

  // The rows of `e` under performance `id`; its key-frames get the ids
  // after *last_keyframe_id, which is advanced.
  Status Insert(std::int64_t id, const EncodedTake& e,
                std::int64_t* last_keyframe_id) {
    KINESPHERE_RETURN_IF_ERROR(InsertPerformance(id, e));
    const IndexedTake& take = e.take;
    for (std::size_t i = 0; i < take.skeleton.size(); ++i) {
      skel_.Bind(1, id)
          .Bind(2, static_cast<int>(i))
          .Bind(3, take.skeleton[i].name);
      if (take.skeleton[i].parent >= 0)
        skel_.Bind(4, take.skeleton[i].parent);
      else
        skel_.BindNull(4);
      if (skel_.Step() != SQLITE_DONE) return error_("inserting the skeleton");
      skel_.Reset();
    }
    curve_.Bind(1, id).BindBytes(2, e.curve, false, /*kept=*/true);
    if (curve_.Step() != SQLITE_DONE)
      return error_("inserting the volume curve");
    curve_.Reset();
    motion_.Bind(1, id).Bind(2, take.track.step).Bind(3, e.track_rows);
    motion_.BindBytes(4, e.mean, false, /*kept=*/true);
    motion_.BindBytes(5, e.track, false, /*kept=*/true);
    if (motion_.Step() != SQLITE_DONE)
      return error_("inserting the 10 fps rows");
    motion_.Reset();
    static const std::string kKinds[] = {
        std::string(ExtremumKindName(ExtremumKind::kMax)),
        std::string(ExtremumKindName(ExtremumKind::kMin)),
        std::string(ExtremumKindName(ExtremumKind::kSlope))};
    for (std::size_t i = 0; i < take.keyframes.size(); ++i) {
      const KeyframeRecord& k = take.keyframes[i];
      kfs_.Bind(12, ++*last_keyframe_id);
      kfs_.Bind(1, id).Bind(2, k.frame).Bind(3, k.time_s);
      kfs_.Bind(4, kKinds[static_cast<int>(k.kind)]);
      kfs_.Bind(5, k.volume_l).Bind(6, k.area_m2).Bind(7, k.height_m);
      kfs_.Bind(8, k.prominence_l).Bind(9, k.selected ? 1 : 0);
      kfs_.BindBytes(10, e.points[i], false, /*kept=*/true);
      kfs_.BindBytes(11, e.descriptors[i], true, /*kept=*/true);
      if (k.descriptor.empty() || k.bone_mask == kAllBones)
        kfs_.BindNull(13);
      else
        kfs_.Bind(13, static_cast<std::int64_t>(k.bone_mask));
      if (kfs_.Step() != SQLITE_DONE) return error_("inserting a key-frame");
      kfs_.Reset();
    }
    return Status::Ok();
  }

 private:
  Status Delete(std::int64_t id) {
    del_.Bind(1, id);
    if (del_.Step() != SQLITE_DONE) return error_("removing the old rows");
    del_.Reset();
    return Status::Ok();
  }

  Status InsertPerformance(std::int64_t id, const EncodedTake& e) {
    const PerformanceRecord& p = e.take.performance;
    perf_.Bind(18, id).Bind(19, p.descriptor_version).Bind(22, p.markers);
    perf_.Bind(1, p.path).Bind(2, p.size).Bind(3, p.mtime_ns);
    perf_.Bind(4, p.content_hash).Bind(5, p.format).Bind(6, p.frames);
    perf_.Bind(7, p.fps).Bind(8, p.points).Bind(9, p.unit);
    perf_.Bind(10, p.unit_source).Bind(11, p.up).Bind(12, p.up_source);
    perf_.Bind(13, p.hull).Bind(14, p.selection).Bind(15, p.frames_with_gaps);
    perf_.Bind(16, e.warnings_json);
    if (p.descriptor_note)
      perf_.Bind(17, *p.descriptor_note);
    else
      perf_.BindNull(17);
    if (p.moving_s)
      perf_.Bind(20, *p.moving_s);
    else
      perf_.BindNull(20);
    if (p.covered_s)
      perf_.Bind(21, *p.covered_s);
    else
      perf_.BindNull(21);
    if (perf_.Step() != SQLITE_DONE) return error_("inserting the performance");
    perf_.Reset();
    return Status::Ok();
  }

  ErrorOf error_;
  Stmt find_, del_, del_meta_, perf_, skel_, curve_, motion_, kfs_;
};

}  // namespace

Result<std::vector<std::int64_t>> Catalog::PutBatch(
    const std::vector<const EncodedTake*>& takes) {
  std::vector<std::int64_t> ids;
  if (takes.empty()) return ids;
  internal::WriteTransaction tx(*this);
  KINESPHERE_RETURN_IF_ERROR(tx.status());
  const std::string* failing = &takes.front()->take.performance.path;
  auto fail = [&](const char* what) -> Status {
    return Error(what).WithContext(*failing);
  };
  if (!RecordLastIds().ok()) return fail("recording the last ids");
  Result<std::int64_t> last_perf = LastId("performances");
  Result<std::int64_t> last_kf = LastId("keyframes");
  if (!last_perf.ok() || !last_kf.ok()) return fail("reading the last ids");
  // Ids handed out by this file before it was restored from a backup are
  // in the ids file beside it (see IdsFilePath).
  const internal::IdsFile file_ids = internal::ReadIdsFile(IdsFilePath(path_));
  const std::int64_t file_perf = file_ids.performances;
  const std::int64_t file_kf = file_ids.keyframes;
  std::int64_t next_perf = std::max(*last_perf, file_perf);
  std::int64_t next_kf = std::max(*last_kf, file_kf);
  TakeRows rows(db_, fail);
  KINESPHERE_RETURN_IF_ERROR(rows.Prepared());
  for (const EncodedTake* encoded : takes) {
    const IndexedTake& take = encoded->take;
    failing = &take.performance.path;
    if (encoded->points.size() != take.keyframes.size() ||
        encoded->descriptors.size() != take.keyframes.size())
      throw std::invalid_argument(  // the transaction rolls back
          "Catalog::PutBatch: a take not made by Catalog::Encode");
    Result<std::int64_t> id = rows.ClearFor(take);
    if (!id.ok()) return id.status();
    if (*id == 0) *id = ++next_perf;
    next_perf = std::max(next_perf, *id);
    KINESPHERE_RETURN_IF_ERROR(rows.Insert(*id, *encoded, &next_kf));
    ids.push_back(*id);
  }
  failing = &takes.back()->take.performance.path;
  KINESPHERE_RETURN_IF_ERROR(RecordIds(next_perf, next_kf, fail));
  // One step of the generation per take, as if each were Put alone.
  KINESPHERE_RETURN_IF_ERROR(
      BumpGeneration(static_cast<std::int64_t>(takes.size())));
  // Written under the write lock, before the commit: should the commit
  // fail, the ids are merely skipped.
  if (Status st = internal::WriteIdsFile(IdsFilePath(path_),
                                         {next_perf, std::max(next_kf, file_kf),
                                          internal::FileIdentity(path_)});
      !st.ok())
    return st.WithContext(shown_);
  KINESPHERE_RETURN_IF_ERROR(tx.Commit());
  return ids;
}

// The largest ids handed out, which no later Put may hand out again (the
// batch's ids started above the recorded ones).
Status Catalog::RecordIds(std::int64_t last_performance_id,
                          std::int64_t last_keyframe_id,
                          const std::function<Status(const char*)>& fail) {
  Stmt record(db_, stmts_.get(),
              "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)");
  if (!record.ok()) return fail("recording the last ids");
  for (const auto& [key, value] :
       {std::pair<const char*, std::int64_t>{"last_performances_id",
                                             last_performance_id},
        {"last_keyframes_id", last_keyframe_id}}) {
    record.Bind(1, std::string(key)).Bind(2, std::to_string(value));
    if (record.Step() != SQLITE_DONE) return fail("recording the last ids");
    record.Reset();
  }
  return Status::Ok();
}

Status Catalog::Touch(std::int64_t id, std::int64_t size,
                      std::int64_t mtime_ns) {
  internal::WriteTransaction tx(*this);
  KINESPHERE_RETURN_IF_ERROR(tx.status());
  {
    Stmt s(db_, stmts_.get(),
           "UPDATE performances SET size = ?, mtime_ns = ? WHERE id = ?");
    if (!s.ok() || (s.Bind(1, size).Bind(2, mtime_ns).Bind(3, id),
                    s.Step() != SQLITE_DONE))
      return Error("updating a file record");
  }
  KINESPHERE_RETURN_IF_ERROR(NewStateToken());
  return tx.Commit();
}

Status Catalog::Remove(std::int64_t id) {
  internal::WriteTransaction tx(*this);
  KINESPHERE_RETURN_IF_ERROR(tx.status());
  KINESPHERE_RETURN_IF_ERROR(RecordLastIds());
  for (const char* sql : {"DELETE FROM performance_metadata WHERE "
                          "performance_id = ?",
                          "DELETE FROM performances WHERE id = ?"}) {
    Stmt s(db_, stmts_.get(), sql);
    if (!s.ok() || (s.Bind(1, id), s.Step()) != SQLITE_DONE)
      return Error("removing a performance");
  }
  KINESPHERE_RETURN_IF_ERROR(BumpGeneration());
  return tx.Commit();
}

Status Catalog::MarkUnreadable(std::int64_t id, const std::string& reason) {
  constexpr const char* kWhat = "marking a performance unreadable";
  internal::WriteTransaction tx(*this);
  KINESPHERE_RETURN_IF_ERROR(tx.status());
  {
    Stmt s(db_, stmts_.get(),
           "SELECT unreadable_reason IS ? FROM performances WHERE id = ?");
    if (!s.ok()) return Error(kWhat);
    s.Bind(1, reason).Bind(2, id);
    const int rc = s.Step();
    if (rc == SQLITE_DONE || (rc == SQLITE_ROW && s.Int(0) != 0))
      return Status::Ok();  // gone, or already marked so: nothing to write
    if (rc != SQLITE_ROW) return Error(kWhat);
  }
  KINESPHERE_RETURN_IF_ERROR(RecordLastIds());
  {
    Stmt s(db_, stmts_.get(),
           "UPDATE performances SET unreadable_since = coalesce("
           "unreadable_since, strftime('%Y-%m-%dT%H:%M:%SZ', 'now')), "
           "unreadable_reason = ?, descriptor_note = 'the file no longer "
           "reads (see unreadable_reason)' WHERE id = ?");
    if (!s.ok() || (s.Bind(1, reason).Bind(2, id), s.Step()) != SQLITE_DONE)
      return Error(kWhat);
  }
  for (const char* sql :
       {"DELETE FROM keyframes WHERE performance_id = ?",
        "DELETE FROM curves WHERE performance_id = ?",
        "DELETE FROM take_motion WHERE performance_id = ?",
        "DELETE FROM skeleton_points WHERE performance_id = ?"}) {
    Stmt s(db_, stmts_.get(), sql);
    if (!s.ok() || (s.Bind(1, id), s.Step()) != SQLITE_DONE)
      return Error("dropping an unreadable take's key-frames");
  }
  KINESPHERE_RETURN_IF_ERROR(BumpGeneration());
  return tx.Commit();
}

Status Catalog::UpdateMetadata(const MetadataEntries& changes,
                               const std::vector<ManifestRecord>& remember,
                               const std::vector<std::string>& forget) {
  if (changes.empty() && remember.empty() && forget.empty())
    return Status::Ok();
  internal::WriteTransaction tx(*this);
  KINESPHERE_RETURN_IF_ERROR(tx.status());
  KINESPHERE_RETURN_IF_ERROR(WriteMetadata(changes));
  auto fail = [&](const char* what) { return Error(what); };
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
  return tx.Commit();
}

Status Catalog::ReplaceMetadata(const MetadataEntries& entries) {
  if (entries.empty()) return Status::Ok();
  internal::WriteTransaction tx(*this);
  KINESPHERE_RETURN_IF_ERROR(tx.status());
  KINESPHERE_RETURN_IF_ERROR(WriteMetadata(entries));
  return tx.Commit();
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
