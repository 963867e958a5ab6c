#include "ingest/batch_writer.h"

#include <exception>
#include <utility>

#include "kinesphere/descriptor.h"
#include "util/text_util.h"

namespace kinesphere::internal {

BatchWriter::BatchWriter(Catalog& catalog, const KnownStates& known,
                         Moves& moves, IngestReport* report,
                         std::vector<std::string>* unchanged, std::size_t total,
                         std::function<bool()> all_handed_out,
                         const IngestOptions::Progress& progress)
    : catalog_(catalog),
      known_(known),
      total_(total),
      all_handed_out_(std::move(all_handed_out)),
      progress_(progress),
      moves_(moves),
      report_(report),
      unchanged_(unchanged) {}

void BatchWriter::Add(Outcome outcome) {
  bool may_write, must_write;
  {
    std::lock_guard<std::mutex> l(pending_mu_);
    if (pending_.empty()) oldest_ = std::chrono::steady_clock::now();
    pending_frames_ += outcome.frames;
    pending_.push_back(std::move(outcome));
    may_write = Ready(false);
    must_write = pending_.size() >= kMaxPending;
  }
  if (!may_write) return;
  std::unique_lock<std::mutex> w(write_mu_, std::defer_lock);
  if (must_write)
    w.lock();
  else if (!w.try_lock())
    return;  // the worker writing now writes this one too, or the next
  WritePending(false);
}

void BatchWriter::Drain() {
  // Nothing more to read: what is pending is written now, by this worker
  // or (writing is under way) by the one writing.
  std::lock_guard<std::mutex> w(write_mu_);
  WritePending(true);
}

Status BatchWriter::fatal() {
  std::lock_guard<std::mutex> w(write_mu_);
  return fatal_;
}

bool BatchWriter::Ready(bool all) const {
  return !pending_.empty() &&
         (all || pending_.size() >= kBatchTakes ||
          pending_frames_ >= kBatchFrames || all_handed_out_() ||
          std::chrono::steady_clock::now() - oldest_ >= kBatchWait);
}

void BatchWriter::WritePending(bool all) {
  for (;;) {
    std::deque<Outcome> mine;
    {
      std::lock_guard<std::mutex> l(pending_mu_);
      if (!Ready(all)) return;
      mine.swap(pending_);
      pending_frames_ = 0;
    }
    std::string writing;  // for the message, should writing throw
    try {
      for (Outcome& o : mine) {
        writing = o.info.path;
        WriteOne(o);
      }
      writing.clear();
      if (fatal_.ok()) Flush();
    } catch (const std::exception& e) {
      fatal_ = Status::IOError(
          (writing.empty() ? "" : EscapeControl(writing) + ": ") +
          "internal error while writing to the catalog: " + e.what());
      batch_.clear();
    }
    if (!fatal_.ok()) stop_ = true;
    if (progress_) progress_(done_, static_cast<int>(total_), report_->frames);
  }
}

void BatchWriter::WriteOne(Outcome& o) {
  ++done_;
  if (!fatal_.ok()) return;  // drain the workers after a database error
  if (o.kind != Outcome::kIndexed) Flush();
  if (!fatal_.ok()) return;
  switch (o.kind) {
    case Outcome::kFailed:
      ++report_->failed;
      // The catalog must not keep describing content the file no longer
      // has, nor lose what a person gave the take: a file that was indexed
      // and now fails keeps its id and metadata, marked unreadable,
      // without its key-frames.
      if (o.existing_id != 0) {
        Status st = catalog_.MarkUnreadable(o.existing_id, o.failure);
        if (!st.ok()) fatal_ = st;
        ++report_->unreadable;
        o.failure +=
            " (performance " + std::to_string(o.existing_id) +
            " keeps its id and metadata, marked unreadable; its key-frames "
            "are not searched until the file reads again)";
      }
      report_->failures.push_back(o.failure);
      break;
    case Outcome::kUnchanged: {
      Status st = catalog_.Touch(o.existing_id, o.info.size, o.info.mtime_ns);
      if (!st.ok()) fatal_ = st;
      ++report_->unchanged;
      unchanged_->push_back(o.info.path);
      break;
    }
    case Outcome::kIndexed: {
      if (const FileState* from = moves_.TakeOver(
              o.info.path, o.take.take.performance.content_hash)) {
        o.take.take.moved_from_id = from->id;
        report_->moved.push_back(from->path + " -> " + o.info.path);
      }
      batch_frames_ += o.frames;
      batch_.push_back(std::move(o));
      if (batch_.size() >= kBatchTakes || batch_frames_ >= kBatchFrames)
        Flush();
      break;
    }
  }
}

void BatchWriter::Flush() {
  if (batch_.empty()) return;
  std::vector<const EncodedTake*> takes;
  for (const Outcome& b : batch_) takes.push_back(&b.take);
  Result<std::vector<std::int64_t>> ids = catalog_.PutBatch(takes);
  if (!ids.ok()) {
    fatal_ = ids.status();
  } else {
    for (Outcome& b : batch_) {
      ++report_->indexed;
      if (auto it = known_.find(b.info.path); it != known_.end()) {
        const bool older_descriptors =
            it->second.descriptor_version < kDescriptorVersion;
        const bool older_selection = OlderSelection(
            it->second.selection, b.take.take.performance.selection);
        if (older_descriptors) ++report_->descriptors_upgraded;
        if (older_selection) ++report_->selections_upgraded;
        if (!older_descriptors && !older_selection &&
            !it->second.has_motion_rows && !it->second.unreadable)
          ++report_->motion_rows_added;
      }
      report_->frames += b.frames;
      report_->bytes += b.info.size;
      for (const std::string& w : b.take.take.performance.warnings)
        report_->warnings.push_back(
            w.rfind(b.info.path, 0) == 0 ? w : b.info.path + ": " + w);
    }
  }
  batch_.clear();
  batch_frames_ = 0;
}

}  // namespace kinesphere::internal
