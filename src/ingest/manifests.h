// Applying manifests (metadata.h) to the catalog's performances (internal to
// the ingest).
#ifndef KINESPHERE_INGEST_MANIFESTS_H_
#define KINESPHERE_INGEST_MANIFESTS_H_

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/metadata.h"

namespace kinesphere::internal {

// The manifests that apply to a run over `paths`, lowest precedence first:
// kinesphere.csv in the folders above each PATH (outermost first; for a
// file PATH, its own folder too), those the walk found in the folders
// (`walked`; shallower first), then `given` (--metadata) in order. Paths
// absolute, with symbolic links resolved; each once.
std::vector<std::string> FindManifests(const std::vector<std::string>& paths,
                                       const std::vector<std::string>& walked,
                                       const std::vector<std::string>& given);

struct MetadataPlan {
  // Per performance whose metadata changes: all of its new metadata.
  MetadataEntries changes;
  int takes_with_metadata = 0;  // of the performances given, after the plan
  // "manifest:line: ...", the manifests' own and rows matching no take.
  std::vector<std::string> warnings;
};

// What `manifests` (read this run, lowest precedence first) make of the
// metadata of `performances` ((id, stored path); id 0 for a take not yet in
// the catalog, as in a dry run: it is matched and counted, never changed).
// `current` is the stored metadata. An entry that came from a manifest read
// now, or from one that `vanished` says is gone, is replaced by what the
// rows give now, or dropped when no row gives its key any more, unless its
// take has moved since it was applied (the moved file keeps it until a row
// names its new path). An entry from a manifest not read this run (an
// earlier --metadata FILE) is kept, even where a manifest read now gives
// the key: the manifest given by hand keeps winning over the folders'.
MetadataPlan PlanMetadata(
    const std::vector<Manifest>& manifests,
    const std::vector<std::pair<std::int64_t, std::string>>& performances,
    const MetadataEntries& current,
    const std::function<bool(const std::string& source)>& vanished);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_INGEST_MANIFESTS_H_
