// The content hash the catalog stores for a take (internal to the take
// module; ReadTakeFiles computes it).
#ifndef KINESPHERE_TAKE_CONTENT_HASH_H_
#define KINESPHERE_TAKE_CONTENT_HASH_H_

#include <string>
#include <string_view>
#include <vector>

#include "kinesphere/read.h"

namespace kinesphere::internal {

// XXH3-64 of `bytes` as 16 lower-case hex digits.
std::string HashHex(std::string_view bytes);

// A take's content hash (PerformanceRecord::content_hash): HashHex of its
// file's bytes, followed by HashHex of each companion file's (an AMC's ASF),
// in CompanionFiles order.
std::string ContentHash(std::string_view bytes,
                        const std::vector<CompanionFile>& companions);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_TAKE_CONTENT_HASH_H_
