// The ingest's second stage: what a run does with the files the walk found
// (internal to the ingest). Which files changed (size, mtime and settings;
// then the content hash), which moved (a known performance's content at a
// new path), which the catalog drops (--prune), and the dry run, which says
// all of it and changes nothing.
#ifndef KINESPHERE_INGEST_PLAN_H_
#define KINESPHERE_INGEST_PLAN_H_

#include <cstdint>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "ingest/walk.h"
#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

// The catalog's performances by stored path, as the run found them.
using KnownStates = std::unordered_map<std::string, FileState>;

// A motion file about to be read, with what stat said.
struct FileInfo {
  std::string path;  // stored form (StoredPath)
  // The file's and its companions' (an AMC's ASF): the summed sizes and
  // the latest mtime, so that editing either one is noticed.
  std::int64_t size = 0;
  std::int64_t mtime_ns = 0;
  std::vector<std::string> companions;  // CompanionFiles(path), found once
};

// Fills `info` for the file at `path` (a companion that cannot be stat'ed
// is left to the reader to report). IOError naming the file.
Status StatFile(const std::string& path, const ReadOptions& read,
                FileInfo* info);

// Whether a performance was indexed with the settings `options` ask for
// (hull, selection, descriptor version, a unit or up axis given by hand).
bool SettingsMatch(const FileState& s, const IngestOptions& options);

// Whether key-frames selected by `stored` (FileState::selection) were
// selected by an older version of the selection named `now` (SelectionName):
// "default" or "default v2" for "default v3", the same choice of --raw or not.
bool OlderSelection(const std::string& stored, const std::string& now);

// Whether `path` (as stored) lies under one of the PATHs given: a folder's
// tree (with the real folders its symbolic links led the walk to), or the
// file itself.
class Scope {
 public:
  Scope(const std::vector<std::string>& paths,
        const std::vector<std::string>& walked_folders);
  bool Contains(const std::string& path) const;

 private:
  std::vector<std::string> dirs_, files_;
};

// The takes a .kinesphereignore keeps out (WalkResult::ignored_paths).
class Ignored {
 public:
  explicit Ignored(const WalkResult& walk);
  bool Contains(const std::string& path) const;

 private:
  std::set<std::string> files_, folders_;
};

// Moves: a new path whose content is a known performance's whose file is
// gone takes over its id. Each gone performance is taken over once. Not
// thread-safe (the batch writer calls it with its write lock held).
class Moves {
 public:
  explicit Moves(const KnownStates& known);
  // The performance a file new at `path` with `hash` takes over, or
  // nullptr; it is then taken.
  const FileState* TakeOver(const std::string& path, const std::string& hash);
  const std::set<std::int64_t>& taken_over() const { return taken_over_; }

 private:
  const KnownStates& known_;
  std::unordered_multimap<std::string, const FileState*> by_hash_;
  std::set<std::int64_t> taken_over_;
};

// The files of the walk split by stat: `todo` to read (new, or size, mtime
// or settings changed, or unreadable last time) and `unchanged` (counted in
// the report, never read). A file that cannot be stat'ed is a failure of
// the report.
struct FilePlan {
  std::vector<FileInfo> todo;
  std::vector<std::string> unchanged;
};
FilePlan PlanFiles(const std::vector<std::string>& files,
                   const KnownStates& known, const IngestOptions& options,
                   IngestReport* report);

// A performance a run drops, and why ("file gone", "ignored").
struct PruneStep {
  const FileState* state = nullptr;
  std::string why;
};

// With `prune`: the performances under `scope` whose files are gone (and
// that no moved file took over) or that a .kinesphereignore now keeps out,
// counted in report->pruned. Without: none, and the ignored ones still in
// the catalog are counted in report->ignored_in_catalog. The one rule for
// the dry run and the run; in path order.
std::vector<PruneStep> PruneSteps(const KnownStates& known, const Scope& scope,
                                  const Ignored& ignored,
                                  const std::set<std::int64_t>& taken_over,
                                  bool prune, IngestReport* report);

// What a run would do with `todo`, one line each in report.plan, hashing the
// files but parsing nothing and changing nothing; the metadata stage too
// (ApplyManifests with dry_run). `catalog` may be null (none yet).
Result<IngestReport> DryRun(const IngestOptions& options,
                            const std::vector<FileInfo>& todo,
                            const KnownStates& known, const WalkResult& walk,
                            const Scope& scope, const Ignored& ignored,
                            Catalog* catalog, IngestReport report);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_INGEST_PLAN_H_
