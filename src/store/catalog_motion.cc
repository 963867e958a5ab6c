// The catalog's 10 fps rows and take means (schema/009_motion_rows.sql,
// include/kinesphere/pose_track.h): reads.
#include <sqlite3.h>

#include "kinesphere/catalog.h"
#include "store/sqlite_stmt.h"
#include "store/track_codec.h"

namespace kinesphere {

using internal::Stmt;

Result<PoseTrack> Catalog::Track(std::int64_t performance_id) {
  Stmt s(db_, stmts_.get(),
         "SELECT track, mean FROM take_motion WHERE performance_id = ?");
  if (!s.ok()) return Error("reading the 10 fps rows");
  s.Bind(1, performance_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE)
    return Status::NotFound(path_ + ": performance " +
                            std::to_string(performance_id) +
                            " has no 10 fps rows stored (re-run "
                            "kinesphere-index to add them)");
  if (rc != SQLITE_ROW) return Error("reading the 10 fps rows");
  PoseTrack t;
  const void* blob = s.Blob(0);
  Status st =
      internal::UnpackTrack(blob, static_cast<std::size_t>(s.Bytes(0)), &t);
  if (st.ok()) {
    const void* mean = s.Blob(1);
    st = internal::UnpackMean(mean, static_cast<std::size_t>(s.Bytes(1)),
                              &t.mean);
  }
  if (!st.ok())
    return st.WithContext(path_ + ": performance " +
                          std::to_string(performance_id));
  return t;
}

Result<std::vector<std::pair<std::int64_t, PoseTrack>>> Catalog::Tracks() {
  Stmt s(db_, stmts_.get(),
         "SELECT performance_id, track, mean FROM take_motion ORDER BY "
         "performance_id");
  if (!s.ok()) return Error("reading the 10 fps rows");
  std::vector<std::pair<std::int64_t, PoseTrack>> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    PoseTrack t;
    const void* blob = s.Blob(1);
    Status st =
        internal::UnpackTrack(blob, static_cast<std::size_t>(s.Bytes(1)), &t);
    if (st.ok()) {
      const void* mean = s.Blob(2);
      st = internal::UnpackMean(mean, static_cast<std::size_t>(s.Bytes(2)),
                                &t.mean);
    }
    if (!st.ok())
      return st.WithContext(path_ + ": performance " +
                            std::to_string(s.Int(0)));
    if (t.size() > 0) out.emplace_back(s.Int(0), std::move(t));
  }
  if (rc != SQLITE_DONE) return Error("reading the 10 fps rows");
  return out;
}

Result<int> Catalog::TakesWithRows() {
  Stmt s(db_, stmts_.get(),
         "SELECT count(*) FROM take_motion WHERE length(mean) > 0");
  if (!s.ok() || s.Step() != SQLITE_ROW)
    return Error("counting the 10 fps rows");
  return static_cast<int>(s.Int(0));
}

Result<std::map<std::int64_t, std::vector<float>>> Catalog::TakeMeans() {
  Stmt s(db_, stmts_.get(),
         "SELECT performance_id, mean FROM take_motion WHERE length(mean) > 0");
  if (!s.ok()) return Error("reading the take means");
  std::map<std::int64_t, std::vector<float>> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    const void* blob = s.Blob(1);
    std::vector<float> mean;
    Status st =
        internal::UnpackMean(blob, static_cast<std::size_t>(s.Bytes(1)), &mean);
    if (!st.ok())
      return st.WithContext(path_ + ": performance " +
                            std::to_string(s.Int(0)));
    out.emplace(s.Int(0), std::move(mean));
  }
  if (rc != SQLITE_DONE) return Error("reading the take means");
  return out;
}

Result<std::vector<float>> Catalog::TakeMean(std::int64_t performance_id) {
  Stmt s(db_, stmts_.get(),
         "SELECT mean FROM take_motion WHERE performance_id = ?");
  if (!s.ok()) return Error("reading a take mean");
  s.Bind(1, performance_id);
  std::vector<float> mean;
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return mean;
  if (rc != SQLITE_ROW) return Error("reading a take mean");
  const void* blob = s.Blob(0);
  Status st =
      internal::UnpackMean(blob, static_cast<std::size_t>(s.Bytes(0)), &mean);
  if (!st.ok())
    return st.WithContext(path_ + ": performance " +
                          std::to_string(performance_id));
  return mean;
}

Result<int> Catalog::PerformancesWithoutMeans(int version) {
  Stmt s(db_, stmts_.get(),
         "SELECT count(*) FROM performances p WHERE p.descriptor_note IS NULL "
         "AND p.descriptor_version = ? AND NOT EXISTS (SELECT 1 FROM "
         "take_motion m WHERE m.performance_id = p.id AND length(m.mean) > 0)");
  if (!s.ok()) return Error("counting take means");
  s.Bind(1, version);
  if (s.Step() != SQLITE_ROW) return Error("counting take means");
  return static_cast<int>(s.Int(0));
}

}  // namespace kinesphere
