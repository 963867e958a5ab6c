// libFuzzer target: one input is a pose index file (PoseIndex::Save's
// format 4, include/kinesphere/pose_index.h). As an attacker would, the
// target fixes up what is public before loading it: the magic and version,
// the block table's hashes, its checksum and the header's checksum, and it
// passes the tag the file names, so that the sections themselves are what
// is tested. A file that loads is searched (lazily checked), verified, and
// searched again.
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "kinesphere/pose_index.h"

namespace {

constexpr std::size_t kHeader = 4096;  // the header
constexpr std::size_t kBlock = 1024;   // the checksummed blocks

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
    const std::uint32_t version = 4;
    std::memcpy(&b[8], &version, 4);
    // The block table where the header says, when it fits the input.
    const std::uint64_t table = U64(b, 96);
    if (table >= kHeader && table <= b.size()) {
      const std::uint64_t blocks = (table - kHeader + kBlock - 1) / kBlock;
      if (blocks <= (b.size() - table) / 8) {
        for (std::uint64_t i = 0; i < blocks; ++i) {
          const std::uint64_t at = kHeader + i * kBlock;
          SetU64(b, table + 8 * i,
                 XXH3_64bits(b.data() + at,
                             std::min<std::uint64_t>(kBlock, table - at)));
        }
        SetU64(b, 104, XXH3_64bits(b.data() + table, blocks * 8));
      }
    }
    std::string head = b.substr(0, kHeader);
    std::memset(&head[120], 0, 8);
    SetU64(b, 120, XXH3_64bits(head.data(), kHeader));
  }
  {
    std::ofstream f(g_path, std::ios::binary | std::ios::trunc);
    f.write(b.data(), static_cast<std::streamsize>(b.size()));
  }
  const std::uint64_t tag = b.size() >= kHeader ? U64(b, 48) : 0;
  kinesphere::Result<kinesphere::PoseIndex> idx =
      kinesphere::PoseIndex::LoadStandalone(g_path, tag);
  if (!idx.ok() || idx->dim() <= 0 || idx->dim() > 4096) return 0;
  std::vector<float> q(static_cast<std::size_t>(idx->dim()), 0.5f);
  (void)idx->Search(q, 3);
  (void)idx->Search(q, 300, 64);
  (void)idx->SearchExact(q, 3);
  if (idx->Verify().ok()) (void)idx->Search(q, 3);
  return 0;
}
