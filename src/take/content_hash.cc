#include "take/content_hash.h"

#include <xxhash.h>

#include <cstdio>

namespace kinesphere::internal {

std::string HashHex(std::string_view bytes) {
  const XXH64_hash_t h = XXH3_64bits(bytes.data(), bytes.size());
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string ContentHash(std::string_view bytes,
                        const std::vector<CompanionFile>& companions) {
  std::string hash = HashHex(bytes);
  for (const CompanionFile& c : companions) hash += HashHex(c.bytes);
  return hash;
}

}  // namespace kinesphere::internal
