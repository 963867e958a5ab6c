// The format readers behind ReadMotion (internal). Each takes the file's
// bytes and its path (for messages) and returns a Motion in the file's own
// units and axes, or a Status naming path:line:column (text formats) or the
// byte offset (binary formats) and what was expected.
//
// Readers set Motion::unit / up with their provenance: kFile when the file
// states it, kDefault for the format's convention. ReadMotion then infers the
// unit from the performer's size when it is not kFile, and applies the user's
// overrides last.
//
// Each reader also refuses a take that would occupy more memory than
// `limits` allow (see TakeBytesPerFrame), before allocating it, and a frame
// rate outside [kMinFps, kMaxFps]. Nothing a file holds makes a reader
// throw or allocate without bound.
#ifndef KINESPHERE_FORMATS_READERS_H_
#define KINESPHERE_FORMATS_READERS_H_

#include <string>
#include <string_view>

#include "formats/limits.h"
#include "kinesphere/motion.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

Result<Motion> ReadBvh(const std::string& path, std::string_view text,
                       const ReadLimits& limits = {});

// A BVH take's frames handed over one at a time, for a reader that keeps
// none of them (the server's motion API): no positions are held, so the
// memory is that of one frame, whatever the take's length.
class BvhFrameSink {
 public:
  virtual ~BvhFrameSink() = default;
  // Once, after the first frame's line was read: the take as ReadBvh's
  // Motion would hold it, without positions (frame_count 0; unit and up
  // the format's defaults: the caller knows better). An error stops the
  // reading and is returned.
  virtual Status Begin(const Motion& header) = 0;
  // Whether frame `f` (0-based) is wanted: frames not wanted are parsed
  // but their positions are not computed.
  virtual bool Wants(int f) const = 0;
  // Frame f's body points, 3 values each (x, y, z) in the file's units and
  // axes, in header.point_names' order; valid during the call only.
  virtual void Frame(int f, const double* points) = 0;
};

// Reads `text` as ReadBvh does, handing the frames to `sink` instead of
// keeping them; returns the frames read. Which roots are static reference
// roots (ReadBvh's Motion leaves them out) is decided from the first
// frame; kUnsupported when a later frame moves one of them (the take must
// then be read with ReadBvh). Errors otherwise as ReadBvh's.
Result<int> StreamBvh(const std::string& path, std::string_view text,
                      BvhFrameSink* sink, const ReadLimits& limits = {});
Result<Motion> ReadC3d(const std::string& path, std::string_view bytes,
                       const ReadLimits& limits = {});
Result<Motion> ReadTrc(const std::string& path, std::string_view text,
                       const ReadLimits& limits = {});
// `asf_path`/`asf_text`: the skeleton file belonging to the AMC motion. The
// default limit is that of both files' bytes.
Result<Motion> ReadAmc(const std::string& path, std::string_view text,
                       const std::string& asf_path, std::string_view asf_text,
                       const ReadLimits& limits = {});

}  // namespace kinesphere::internal

#endif  // KINESPHERE_FORMATS_READERS_H_
