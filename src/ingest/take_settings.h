// The take options each file of a run is indexed with (internal to the
// ingest): the run's (IngestOptions::take), with the marker map a
// manifest's `markers` column names for the file in place of --markers.
#ifndef KINESPHERE_INGEST_TAKE_SETTINGS_H_
#define KINESPHERE_INGEST_TAKE_SETTINGS_H_

#include <map>
#include <string>
#include <vector>

#include "ingest/manifests.h"
#include "kinesphere/ingest.h"
#include "kinesphere/take.h"

namespace kinesphere::internal {

// The manifest column that names a take's marker map: a path relative to
// the manifest's folder (or absolute).
inline constexpr const char* kMarkersColumn = "markers";

// Immutable once made; For is thread-safe.
class TakeSettings {
 public:
  // Every file with the run's options.
  explicit TakeSettings(const TakeOptions& run) : run_(run) {}
  // `files` (stored paths) with `values` (MetadataPlan::values of the same
  // files, in order): a file whose metadata has `markers` gets that map,
  // each map read once. A map that cannot be read or parsed leaves the
  // file with the run's map (or the built-in rules), its setting
  // "PATH#unreadable" (so that mending the map re-indexes it) and a
  // warning naming the manifest's line, stored with the take.
  static TakeSettings Make(
      const TakeOptions& run, const std::vector<std::string>& files,
      const std::vector<std::map<std::string, MetadataEntry>>& values);

  const TakeOptions& For(const std::string& path) const;

 private:
  TakeOptions run_;
  std::map<std::string, TakeOptions> by_map_;   // map path -> options
  std::map<std::string, std::string> by_file_;  // stored path -> map path
};

}  // namespace kinesphere::internal

#endif  // KINESPHERE_INGEST_TAKE_SETTINGS_H_
