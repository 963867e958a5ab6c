// WAL checkpoints on a thread of their own, for a connection that writes a
// lot (the indexer's, written by its workers in turn).
//
// In WAL mode every commit appends pages to "<db>-wal"; a checkpoint copies
// them into the database file and fsyncs it. SQLite's own automatic
// checkpoint runs inside the commit that crosses 1000 pages, so the writer
// waits for the copy and the fsyncs, and closing the last connection copies
// whatever is left (the whole WAL of a run under 1000 pages: 37 ms of a
// 300 ms ingest of ../shared/mocap, with both cores idle). This replaces it
// with PASSIVE checkpoints, which never wait for or block readers and
// writers, on a second connection and thread, started after every commit
// that leaves `pages` or more pages in the WAL.

#ifndef KINESPHERE_STORE_CHECKPOINTER_H_
#define KINESPHERE_STORE_CHECKPOINTER_H_

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

struct sqlite3;

namespace kinesphere::internal {

class BackgroundCheckpointer {
 public:
  // Takes over the WAL hook of `writer` (a connection to `path` in WAL
  // mode, which must outlive this object). nullptr when the second
  // connection cannot be opened: `writer` then keeps SQLite's own
  // automatic checkpoints.
  static std::unique_ptr<BackgroundCheckpointer> Start(sqlite3* writer,
                                                       const std::string& path,
                                                       int pages);
  // Finishes a checkpoint under way, closes the second connection and gives
  // `writer` back SQLite's automatic checkpoints. Call before closing
  // `writer`, so that closing it can still delete the WAL.
  ~BackgroundCheckpointer();
  BackgroundCheckpointer(const BackgroundCheckpointer&) = delete;
  BackgroundCheckpointer& operator=(const BackgroundCheckpointer&) = delete;

  // Checkpoints completed so far (for tests).
  int completed() const;

 private:
  BackgroundCheckpointer(sqlite3* writer, sqlite3* own, int pages);
  static int OnCommit(void* self, sqlite3* db, const char* name, int pages);
  void Run();

  sqlite3* writer_;
  sqlite3* own_;
  const int pages_;
  mutable std::mutex mu_;
  std::condition_variable wake_;
  bool wanted_ = false;
  bool stop_ = false;
  int completed_ = 0;
  std::thread thread_;
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_STORE_CHECKPOINTER_H_
