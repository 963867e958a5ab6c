// Indexing: motion files -> volume curve -> key-frames -> catalog.
#ifndef KINESPHERE_INGEST_H_
#define KINESPHERE_INGEST_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/motion.h"
#include "kinesphere/read.h"
#include "kinesphere/selection.h"
#include "kinesphere/status.h"
#include "kinesphere/take.h"
#include "kinesphere/volume.h"

namespace kinesphere {

struct IngestOptions {
  std::string db_path = "kinesphere.db";
  std::vector<std::string> paths;  // files and directories (recursive)
  int jobs = 0;      // threads (reading, indexing, writing in turn); 0 = cores
  ReadOptions read;  // --unit, --up overrides
  TakeOptions take;
  bool force = false;  // re-index even unchanged files
  // Drop performances whose files are gone, among those under the PATHs
  // given (a folder: everything below it; a file: that file). Others, on
  // an unmounted drive say, are left alone.
  bool prune = false;
  // Say what would be indexed, re-indexed, moved and pruned, and change
  // nothing (files are hashed, not parsed; the catalog is only read).
  bool dry_run = false;
  // Manifests to read after the kinesphere.csv files of the folders (they
  // win where both give a value, the one given last winning among them;
  // metadata.h). The catalog remembers them and reads them again on
  // every later run while they exist.
  std::vector<std::string> metadata;
  // Remembered manifests to forget: no longer read, and the values they
  // gave dropped (where no other manifest gives the key).
  std::vector<std::string> metadata_forget;
  // Called as files are written (from the thread writing, one call at a
  // time): files done, files to read in all, frames indexed so far. The
  // indexer draws its terminal progress bar with it. Empty: none.
  using Progress =
      std::function<void(int done, int total, std::int64_t frames)>;
  Progress progress;
};

struct IngestReport {
  int files = 0;      // motion files found under the paths, and named PATHs
                      // that failed
  int indexed = 0;    // parsed and written (new or changed)
  int unchanged = 0;  // same size and mtime, or same content hash
  int failed = 0;
  // Of `failed`: takes of the catalog whose files no longer read. They
  // keep their ids and metadata, marked unreadable (Catalog::
  // MarkUnreadable), and come back under the same id once they read.
  int unreadable = 0;
  int pruned = 0;  // performances dropped (--prune): file gone, or ignored
  // Files found at a new path with the content of a performance whose file
  // is gone: they kept its id ("old path -> new path").
  std::vector<std::string> moved;
  // With dry_run: what a run would do, one line each ("index PATH (new)",
  // "re-index PATH (changed)", "move OLD -> NEW", "prune PATH"), and
  // nothing was changed.
  bool dry_run = false;
  std::vector<std::string> plan;
  // A run with manifests only (no PATH): just the metadata stage.
  bool metadata_only = false;
  // Of `indexed`: takes re-indexed because their pose descriptors were of
  // an older version (descriptor.h kDescriptorVersion).
  int descriptors_upgraded = 0;
  // Of `indexed`: takes re-indexed because their key-frames were selected
  // by an older selection (take.h SelectionName: "default" before the
  // coverage step of issue 22).
  int selections_upgraded = 0;
  // Of `indexed`: takes re-indexed because they had no 10 fps movement
  // rows (pose_track.h; indexed by a build before catalog schema 9).
  int motion_rows_added = 0;
  std::int64_t frames = 0;  // frames of the indexed files
  std::int64_t bytes = 0;   // bytes of the indexed files
  double seconds = 0;
  // Not empty when a catalog error (the disk full, say) stopped the run
  // midway: the error, naming the catalog. What was written before it is
  // counted above and stays in the catalog (each batch is one
  // transaction); the files not written yet, pruning and metadata were
  // not done.
  std::string stopped;
  // One line per failed file: "path:line:col: reason" (or byte offset),
  // including each named PATH that is missing or not a regular file or
  // folder (the other PATHs are still indexed).
  std::vector<std::string> failures;
  // One line per entry of a walked folder that has a motion file's name
  // but is not a regular file, so was not read: "path: is a FIFO (named
  // pipe), not a regular file", "path: a symbolic link loop (...)",
  // "path: a symbolic link to a missing file (dangling link)". Not
  // failures: nothing was there to index.
  std::vector<std::string> skipped;
  // Motion files and folders of walked folders that a .kinesphereignore
  // kept out: "path (FILE:LINE)" (a folder's path ends in '/'). Never read.
  std::vector<std::string> ignored;
  // Performances of the catalog under the PATHs that a .kinesphereignore
  // keeps out now, left in the catalog because --prune was not given.
  int ignored_in_catalog = 0;
  // Warnings of the files indexed this run, each naming its file.
  std::vector<std::string> warnings;
  // Warnings stored with the takes found unchanged (not parsed this run),
  // each naming its file: what the reader said when they were indexed.
  std::vector<std::string> stored_warnings;
  // Metadata (metadata.h): the manifests read, the performances whose
  // metadata changed (with dry_run: would change), and how many takes have
  // any. Manifest problems never fail a run: each is a warning naming
  // "manifest:line".
  int manifests = 0;         // read this run (found, given or remembered)
  int manifests_edited = 0;  // of those, changed since the catalog read them
  int metadata_changed = 0;
  int takes_with_metadata = 0;
  std::vector<std::string> manifest_warnings;
  // Manifest warnings that were counted, not listed (a manifest's line
  // "N more warnings ... are not shown" stands for N of them).
  int manifest_warnings_not_listed = 0;
  // Said once per run, whether or not anything changed: values not applied
  // because another manifest wins ("A:LINE: KEY 'v' is not applied to ...:
  // B:LINE gives 'w' (why)"), the values kept from manifests no longer
  // present, manifests forgotten.
  std::vector<std::string> metadata_notes;
  int values_from_gone = 0;
};

// Indexes `options.paths` into the catalog at `options.db_path`. A file that
// fails for any reason (unreadable, malformed, too large for its memory
// budget, even out of memory) is listed in the report and leaves no rows;
// the others are still indexed. So is a PATH that is missing or is not a
// regular file or folder (a FIFO or a device is never opened). A non-OK
// Status means nothing could be done: an unusable database or folder.
Result<IngestReport> Ingest(const IngestOptions& options);

// "indexed 3, unchanged 0, failed 1, pruned 0: 12345 frames, 4.2 MB in
// 0.31 s (39822 frames/s, 13.5 MB/s)", then what else the run did (moves,
// metadata, skipped and ignored entries, warnings: "; 27 warnings (24
// stored from earlier runs; -v prints them all)").
std::string SummaryLine(const IngestReport& report);

// Removes the performances `specs` name from the catalog at `db_path`,
// touching no file. A spec is an id, a path (absolute, or relative to the
// current folder), or a whole file name or whole trailing path components
// ("hagoromo.bvh", "noh/hagoromo.bvh"), never a part of a name. All are
// resolved first: an unknown or ambiguous one is an error and nothing is
// removed. With `dry_run`, nothing is removed (the catalog is only read).
// Returns "ID PATH" of each performance removed (or that would be).
Result<std::vector<std::string>> RemovePerformances(
    const std::string& db_path, const std::vector<std::string>& specs,
    bool dry_run = false);

}  // namespace kinesphere

#endif  // KINESPHERE_INGEST_H_
