// Reading whole files (internal).
#ifndef KINESPHERE_UTIL_FILE_IO_H_
#define KINESPHERE_UTIL_FILE_IO_H_

#include <string>

#include "kinesphere/status.h"

namespace kinesphere::internal {

// Replaces `*out` with the bytes of the file at `path`. IOError naming the
// path and the system's reason when it cannot be opened or read.
Status ReadFileBytes(const std::string& path, std::string* out);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_FILE_IO_H_
