#include "store/checkpointer.h"

#include <sqlite3.h>

namespace kinesphere::internal {

std::unique_ptr<BackgroundCheckpointer> BackgroundCheckpointer::Start(
    sqlite3* writer, const std::string& path, int pages) {
  sqlite3* own = nullptr;
  if (sqlite3_open_v2(path.c_str(), &own,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX,
                      nullptr) != SQLITE_OK) {
    sqlite3_close_v2(own);
    return nullptr;
  }
  // The same durability as the writer's (catalog.cc): a checkpoint fsyncs
  // the WAL before copying and the database file after.
  sqlite3_exec(own, "PRAGMA synchronous = NORMAL", nullptr, nullptr, nullptr);
  std::unique_ptr<BackgroundCheckpointer> c(
      new BackgroundCheckpointer(writer, own, pages));
  c->thread_ = std::thread([p = c.get()] { p->Run(); });
  sqlite3_wal_hook(writer, &BackgroundCheckpointer::OnCommit, c.get());
  return c;
}

BackgroundCheckpointer::BackgroundCheckpointer(sqlite3* writer, sqlite3* own,
                                               int pages)
    : writer_(writer), own_(own), pages_(pages) {}

BackgroundCheckpointer::~BackgroundCheckpointer() {
  sqlite3_wal_autocheckpoint(writer_, 1000);  // SQLite's default hook back
  {
    std::lock_guard<std::mutex> l(mu_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
  sqlite3_close_v2(own_);
}

int BackgroundCheckpointer::completed() const {
  std::lock_guard<std::mutex> l(mu_);
  return completed_;
}

// Called by SQLite in the writer's thread after each commit, with the
// pages now in the WAL; returns at once.
int BackgroundCheckpointer::OnCommit(void* self, sqlite3*, const char*,
                                     int pages) {
  auto* c = static_cast<BackgroundCheckpointer*>(self);
  if (pages >= c->pages_) {
    {
      std::lock_guard<std::mutex> l(c->mu_);
      c->wanted_ = true;
    }
    c->wake_.notify_one();
  }
  return SQLITE_OK;
}

void BackgroundCheckpointer::Run() {
  std::unique_lock<std::mutex> l(mu_);
  for (;;) {
    wake_.wait(l, [&] { return wanted_ || stop_; });
    if (stop_) return;
    wanted_ = false;
    l.unlock();
    // PASSIVE: copies what no reader still needs, without waiting; a
    // SQLITE_BUSY (another checkpoint running) leaves it to the next one.
    sqlite3_wal_checkpoint_v2(own_, nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr,
                              nullptr);
    l.lock();
    ++completed_;
  }
}

}  // namespace kinesphere::internal
