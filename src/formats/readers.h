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
