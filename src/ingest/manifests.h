// Applying manifests (metadata.h) to the catalog's performances (internal to
// the ingest).
#ifndef KINESPHERE_INGEST_MANIFESTS_H_
#define KINESPHERE_INGEST_MANIFESTS_H_

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/ingest.h"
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

// The absolute path, links resolved, by which a manifest is remembered
// (as FindManifests gives them); a missing file is made absolute only.
std::string ManifestPath(const std::string& path);

// One manifest as a run sees it.
struct ManifestSource {
  std::string path;  // ManifestPath
  // 0: a folder's kinesphere.csv; > 0: a --metadata FILE, larger when
  // given more recently (ManifestRecord::given).
  std::int64_t given = 0;
  // Read this run; `manifest` holds it. Otherwise it is gone (or could not
  // be read): the values it gave, as stored, stand for it.
  bool present = false;
  Manifest manifest;
};

// The order in which manifests' values win, lowest first: the folders'
// kinesphere.csv (a shallower folder first, then by path), then the
// --metadata files, the one given longest ago first.
void SortByPrecedence(std::vector<ManifestSource>* sources);

struct MetadataPlan {
  // Per performance whose metadata changes: all of its new metadata.
  MetadataEntries changes;
  int takes_with_metadata = 0;  // of the performances given, after the plan
  // "manifest:line: ...", the manifests' own and rows matching no take.
  std::vector<std::string> warnings;
  // Values not applied because another manifest gives the key another
  // value and wins, once each (a row's value for all the takes it lost):
  // "LOSER:LINE: KEY 'v' is not applied to N takes: WINNER:LINE gives 'w'
  // (why it wins)".
  std::vector<std::string> overridden;
  // Per manifest no longer present (or not readable now): how many values
  // of the plan's metadata are still the ones it gave.
  std::map<std::string, int> kept_from_gone;
  // Per performance given, in their order: all of its metadata after the
  // plan (ids 0 included).
  std::vector<std::map<std::string, MetadataEntry>> values;
};

// What `sources` (SortByPrecedence order) make of the metadata of
// `performances` ((id, stored path); id 0 for a take not yet in the
// catalog, as in a dry run: it is matched and counted, never changed).
// `current` is the stored metadata. The rules (README, "Metadata"):
//  - each key of a take gets the value of the last source that gives it
//    one; within a manifest, later rows win;
//  - a present manifest gives what its rows say now, and also keeps what
//    it gave a take that has moved since (the moved file keeps it until a
//    row names its new path);
//  - a source that is not present gives the values it gave before, as
//    stored;
//  - a stored value from a manifest not among `sources` (forgotten) is
//    dropped.
MetadataPlan PlanMetadata(
    const std::vector<ManifestSource>& sources,
    const std::vector<std::pair<std::int64_t, std::string>>& performances,
    const MetadataEntries& current);

// What the manifests of a run (as ApplyManifests gathers them, without
// reporting them: it does) make of the metadata of `takes`, before
// anything is indexed: the stage that chooses each take's marker map
// (take_settings.h) reads its `markers` from the plan's values.
Result<MetadataPlan> PlanRunMetadata(
    const IngestOptions& options, const std::vector<std::string>& walked,
    Catalog* catalog,
    const std::vector<std::pair<std::int64_t, std::string>>& takes);

// The metadata stage of a run: the manifests of this run (kinesphere.csv
// files the walk found, `walked`, and above the PATHs; --metadata) and those
// the catalog remembers, read while they exist, bring the metadata of
// `takes` ((id, stored path); id 0 for a take not yet in the catalog) in
// line, by PlanMetadata's rules. With options.dry_run (or a null `catalog`:
// none yet) it only counts, warns and plans (report->plan). Then the
// catalog remembers every manifest read, and forgets --metadata-forget's.
// Unreadable manifests are warnings, never failures.
Status ApplyManifests(
    const IngestOptions& options, const std::vector<std::string>& walked,
    Catalog* catalog,
    const std::vector<std::pair<std::int64_t, std::string>>& takes,
    IngestReport* report);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_INGEST_MANIFESTS_H_
