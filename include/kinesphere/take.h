// A take: one motion file (with its companion files, an AMC's ASF) as the
// catalog stores it, and back. Below the ingest pipeline, the searches,
// comparisons and queries, which all need it: reading a take's files and
// their content hash, building its catalog rows (volume curve, key-frames,
// body points, pose descriptors), and reading an indexed take again.
//
// Units: metres for body points (the file's axes), litres, seconds; frames
// 0-based. Every function is thread-safe (no shared state).
#ifndef KINESPHERE_TAKE_H_
#define KINESPHERE_TAKE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/motion.h"
#include "kinesphere/read.h"
#include "kinesphere/selection.h"
#include "kinesphere/status.h"
#include "kinesphere/volume.h"

namespace kinesphere {

// The bytes of a take's files, read once, and what the catalog keys on.
struct TakeFiles {
  std::string bytes;                      // the motion file's
  std::vector<CompanionFile> companions;  // in the order asked, read
  // PerformanceRecord::content_hash: XXH3-64 of the file's bytes as 16 hex
  // digits, then that of each companion file's.
  std::string content_hash;
  std::int64_t size = 0;  // bytes of the file and its companions
};

// Reads the motion file at `path` and the companion files at `companions`
// (CompanionFiles(path, read): an AMC's ASF), and hashes them. Errors:
// those of reading a regular file (NotFound, InvalidArgument for a FIFO or
// a file over the 1 GiB limit, IOError), each naming the file.
Result<TakeFiles> ReadTakeFiles(const std::string& path,
                                const std::vector<std::string>& companions);

// How one take becomes catalog rows.
struct TakeOptions {
  HullKind hull = HullKind::kPrism;
  // Select every raw extremum (the paper exactly) instead of the
  // characteristic ones.
  bool raw = false;
  SelectionOptions selection;  // the selection's parameters (not `raw`)
};

// How key-frames are selected, as stored in the catalog: "raw v3" or
// "default v3" (selection.h with its coverage step, glitched frames and
// volume spikes left out: glitches.h; "v2" without the volume spikes, and
// "raw" and "default" before the coverage step and glitches, in older
// catalogs). A take stored with another name is re-indexed (SettingsMatch in
// src/ingest/plan.h).
std::string SelectionName(const TakeOptions& options);

// The catalog rows of one take read into `motion` (path, size, mtime and
// hash are left for the caller): the volume curve, the key-frames selected
// with the take's moving frames (movement.h), and their coverage
// (PerformanceRecord::moving_s, covered_s). Glitched frames (glitches.h)
// get no key-frame (no raw extremum either) and their points are
// interpolated for the descriptors; the curve keeps them; the take gets a
// warning naming them. Pure; thread-safe.
IndexedTake BuildTake(const Motion& motion, const TakeOptions& options);

// The take of performance `p` read again from its file (and companion
// files) with the settings it was indexed with. Errors: the file is gone
// (NotFound), its content hash differs from the catalog's, or it reads as
// another number of frames (InvalidArgument, saying to re-run
// kinesphere-index). Thread-safe.
Result<Motion> RereadTake(const PerformanceRecord& p);

// The body points of one frame as BuildTake stores them: 3 floats per point
// (x, y, z), metres, the file's axes, NaN for a missing point.
std::vector<float> KeyframePoints(const Motion& motion, int frame);

// Gives every key-frame of `keyframes` (all of performance `p`) whose
// points are not stored in the catalog (KeyframeRecord::points empty: an
// unselected raw extremum) its points, read from the take's file
// (RereadTake, once). Without such key-frames, nothing is read. The
// returned Status is RereadTake's when the file cannot give them (the
// key-frames are then left without points); callers that can go on without
// the points (a picture) say so, others fail.
Status FillKeyframePoints(const PerformanceRecord& p,
                          std::vector<KeyframeRecord>* keyframes);

}  // namespace kinesphere

#endif  // KINESPHERE_TAKE_H_
