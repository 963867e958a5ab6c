// libFuzzer target: one input is a pose index file (PoseIndex::Save's
// format, include/kinesphere/pose_index.h). As an attacker would, the
// target fixes up what is public before loading it: the magic and version,
// the body size and its XXH3 checksum, the dataset's fingerprint, and it
// passes the tag the file names, so that the forest itself is what is
// tested. A file that loads is searched.
#include <unistd.h>
#include <xxhash.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "kinesphere/pose_index.h"

namespace {

constexpr std::size_t kHeader = 96;

std::uint64_t U64(const std::string& b, std::size_t at) {
  std::uint64_t v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}
void SetU64(std::string& b, std::size_t at, std::uint64_t v) {
  std::memcpy(&b[at], &v, 8);
}

std::string g_path;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_path = "/tmp/kinesphere-fuzz-index-" + std::to_string(::getpid()) + ".idx";
  std::atexit([] { std::remove(g_path.c_str()); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  std::string b(reinterpret_cast<const char*>(data), size);
  if (b.size() >= kHeader) {
    std::memcpy(&b[0], "KSPOSEIX", 8);
    const std::uint32_t version = 3;
    std::memcpy(&b[8], &version, 4);
    const std::uint64_t n = U64(b, 16), d = U64(b, 24);
    const std::size_t body = b.size() - kHeader;
    SetU64(b, 40, body);
    // The fingerprint of the stored dataset, when the sizes allow it.
    if (n < (1u << 20) && d > 0 && d < 4096 && n * 8 + n * d * 4 <= body) {
      std::vector<std::int64_t> ids(n);
      std::vector<float> desc(n * d);
      if (n) std::memcpy(ids.data(), b.data() + kHeader, n * 8);
      if (n) std::memcpy(desc.data(), b.data() + kHeader + n * 8, n * d * 4);
      SetU64(
          b, 32,
          kinesphere::PoseIndex::Fingerprint(desc, ids, static_cast<int>(d)));
    }
    SetU64(b, 48, XXH3_64bits(b.data() + kHeader, body));
  }
  {
    std::ofstream f(g_path, std::ios::binary | std::ios::trunc);
    f.write(b.data(), static_cast<std::streamsize>(b.size()));
  }
  const std::uint64_t tag = b.size() >= kHeader ? U64(b, 64) : 0;
  kinesphere::Result<kinesphere::PoseIndex> idx =
      kinesphere::PoseIndex::LoadStandalone(g_path, tag);
  if (!idx.ok() || idx->dim() <= 0 || idx->dim() > 4096) return 0;
  std::vector<float> q(static_cast<std::size_t>(idx->dim()), 0.5f);
  (void)idx->Search(q, 3);
  (void)idx->Search(q, 3, 64);
  return 0;
}
