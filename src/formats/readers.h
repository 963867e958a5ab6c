// The format readers behind ReadMotion (internal). Each takes the file's
// bytes and its path (for messages) and returns a Motion in the file's own
// units and axes, or a Status naming path:line:column (text formats) or the
// byte offset (binary formats) and what was expected.
//
// Readers set Motion::unit / up with their provenance: kFile when the file
// states it, kDefault for the format's convention. ReadMotion then infers the
// unit from the performer's size when it is not kFile, and applies the user's
// overrides last.
#ifndef KINESPHERE_FORMATS_READERS_H_
#define KINESPHERE_FORMATS_READERS_H_

#include <string>
#include <string_view>

#include "kinesphere/motion.h"
#include "kinesphere/status.h"

namespace kinesphere::internal {

Result<Motion> ReadBvh(const std::string& path, std::string_view text);
Result<Motion> ReadC3d(const std::string& path, std::string_view bytes);
Result<Motion> ReadTrc(const std::string& path, std::string_view text);
// `asf_path`/`asf_text`: the skeleton file belonging to the AMC motion.
Result<Motion> ReadAmc(const std::string& path, std::string_view text,
                       const std::string& asf_path, std::string_view asf_text);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_FORMATS_READERS_H_
