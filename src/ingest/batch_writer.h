// The ingest's last stage: writing what the workers made of their files to
// the catalog, in batches, by the workers themselves (internal to the
// ingest). In the manner of leveldb's group commit (DBImpl::Write, its
// `writers_` queue and BuildBatchGroup): there is no writer thread; a
// worker that finishes a file adds its outcome to the pending queue and,
// when a batch is ready and no other worker is writing, writes what is
// pending itself (Catalog::PutBatch, one transaction: per take, a commit,
// the ids file and preparing the statements cost as much as its rows), then
// reads on. So -jN runs N threads, each reading, indexing or writing, and no
// more threads than cores compete by default; -j1 does everything on one.
//  - A batch is ready when it holds kBatchTakes takes or kBatchFrames
//    frames, when its oldest waited kBatchWait, or once every file has been
//    handed out (then the last takes are written as they come, and little
//    is left to write when the last worker ends).
//  - Outcomes are written in the order they were added, and a batch is
//    written before any other kind of outcome (a failure's MarkUnreadable,
//    a Touch): the catalog changes in the files' order of completion, and a
//    crash loses at most one batch (never half a take).
//  - With kMaxPending outcomes waiting, a worker waits for its turn to
//    write instead of reading on, so memory stays bounded when writing is
//    slower than reading.
#ifndef KINESPHERE_INGEST_BATCH_WRITER_H_
#define KINESPHERE_INGEST_BATCH_WRITER_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "ingest/plan.h"
#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/status.h"
#include "util/thread_annotations.h"

namespace kinesphere::internal {

// What one worker made of one file.
struct Outcome {
  enum Kind { kIndexed, kUnchanged, kFailed } kind = kFailed;
  FileInfo info;
  std::int64_t existing_id = 0;  // the performance at this path, if any
  EncodedTake take;              // kIndexed: encoded by the worker
  std::string failure;           // kFailed: the located message
  std::int64_t frames = 0;
};

class BatchWriter {
 public:
  static constexpr std::size_t kBatchTakes = 64;
  static constexpr std::int64_t kBatchFrames = 1 << 20;
  static constexpr std::chrono::milliseconds kBatchWait{250};
  static constexpr std::size_t kMaxPending = 4 * kBatchTakes;

  // Writes into `catalog`, counting in `report` (indexed, unchanged,
  // failed, moves, warnings...) and adding the paths of takes found
  // unchanged by their hash to `unchanged`. `known` and `moves` are the
  // run's (moves are decided here, in writing order). `total` files are to
  // come; `all_handed_out` says whether the workers have taken the last
  // one. `progress` (may be empty) is called after each write with the
  // outcomes written, `total` and the frames indexed. All must outlive the
  // writer.
  BatchWriter(Catalog& catalog, const KnownStates& known, Moves& moves,
              IngestReport* report, std::vector<std::string>* unchanged,
              std::size_t total, std::function<bool()> all_handed_out,
              const IngestOptions::Progress& progress);
  BatchWriter(const BatchWriter&) = delete;
  BatchWriter& operator=(const BatchWriter&) = delete;

  // A worker hands over its outcome; when a batch is ready and no other
  // worker is writing, it writes what is pending (or, with kMaxPending
  // waiting, waits for its turn and writes). Thread-safe.
  void Add(Outcome outcome) LOCKS_EXCLUDED(pending_mu_, write_mu_);
  // A worker with no more files writes what is pending, or leaves it to
  // the one writing now. Thread-safe.
  void Drain() LOCKS_EXCLUDED(pending_mu_, write_mu_);
  // After a database error the workers stop taking files.
  bool stopped() const { return stop_.load(); }
  // The database error that ended the writing (OK: none). Call once every
  // worker has drained.
  Status fatal() LOCKS_EXCLUDED(write_mu_);

 private:
  // Whether what is pending should be written now (all of it with `all`).
  bool Ready(bool all) const EXCLUSIVE_LOCKS_REQUIRED(pending_mu_);
  // Writes what is pending for as long as it is ready. Lets no exception
  // out: one here ends the run with a message instead of an abort.
  void WritePending(bool all) EXCLUSIVE_LOCKS_REQUIRED(write_mu_)
      LOCKS_EXCLUDED(pending_mu_);
  // One outcome, in order.
  void WriteOne(Outcome& o) EXCLUSIVE_LOCKS_REQUIRED(write_mu_);
  // The batch of indexed takes, in one transaction.
  void Flush() EXCLUSIVE_LOCKS_REQUIRED(write_mu_);

  Catalog& catalog_;
  const KnownStates& known_;
  const std::size_t total_;
  const std::function<bool()> all_handed_out_;
  const IngestOptions::Progress progress_;
  std::atomic<bool> stop_{false};

  // Held while writing: one writer at a time.
  std::mutex write_mu_;
  Moves& moves_ GUARDED_BY(write_mu_);
  IngestReport* const report_ GUARDED_BY(write_mu_);
  std::vector<std::string>* const unchanged_ GUARDED_BY(write_mu_);
  std::vector<Outcome> batch_ GUARDED_BY(write_mu_);
  std::int64_t batch_frames_ GUARDED_BY(write_mu_) = 0;
  int done_ GUARDED_BY(write_mu_) = 0;
  Status fatal_ GUARDED_BY(write_mu_);

  // The outcomes handed over and not yet taken by a writer. Held briefly;
  // a writer takes it with write_mu_ held, never the other way round.
  std::mutex pending_mu_ ACQUIRED_AFTER(write_mu_);
  std::deque<Outcome> pending_ GUARDED_BY(pending_mu_);
  std::int64_t pending_frames_ GUARDED_BY(pending_mu_) = 0;
  std::chrono::steady_clock::time_point oldest_ GUARDED_BY(pending_mu_);
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_INGEST_BATCH_WRITER_H_
