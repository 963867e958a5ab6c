// The ids file beside a catalog, "<catalog>-ids" (internal to the store;
// Catalog::IdsFilePath says why it exists): the largest ids ever handed
// out, and which file they were handed out for.
#ifndef KINESPHERE_STORE_IDS_FILE_H_
#define KINESPHERE_STORE_IDS_FILE_H_

#include <cstdint>
#include <string>

#include "kinesphere/status.h"

namespace kinesphere::internal {

struct IdsFile {
  std::int64_t performances = 0;  // the largest performance id handed out
  std::int64_t keyframes = 0;     // the largest key-frame id
  // FileIdentity of the catalog file when it was last written: a restored
  // backup moved over the catalog is another file. "" when unknown.
  std::string file;
};

// "kinesphere last ids\nperformances N\nkeyframes M\nfile DEV:INO\n". One
// that is absent, not a regular file or not of this form counts as 0s and
// no file (written before the file line existed: no file either).
IdsFile ReadIdsFile(const std::string& path);
// Replaces the ids file (a new file renamed over it). IOError naming it.
Status WriteIdsFile(const std::string& path, const IdsFile& ids);

// "DEV:INO" of the file at `path` (links followed); "" when it cannot be
// stat'ed.
std::string FileIdentity(const std::string& path);

// Refuses a catalog whose file was replaced (a restored backup moved over
// it) while the write-ahead log of the file it replaced, "<catalog>-wal",
// is still beside it: SQLite would read that log's pages as this file's,
// and the next write would fold them in, damaging the restored catalog.
// Known by the ids file naming another file than the catalog's own. OK
// when there is no log, an empty one, or no ids file to tell.
Status CheckWalBelongs(const std::string& catalog_path,
                       const std::string& ids_path);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_STORE_IDS_FILE_H_
