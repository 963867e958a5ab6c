#include "formats/limits.h"

#include <algorithm>
#include <cstdio>

namespace kinesphere {

std::uint64_t TakeMemoryLimit(std::uint64_t file_bytes) {
  constexpr std::uint64_t kFloor = std::uint64_t{16} << 20;
  constexpr std::uint64_t kCap = std::uint64_t{4} << 30;
  constexpr std::uint64_t kPerByte = 64;
  if (file_bytes >= (kCap - kFloor) / kPerByte) return kCap;
  return kFloor + kPerByte * file_bytes;
}

namespace internal {
namespace {

// "79.3 MB", "4.3 GB", "512 bytes".
std::string Bytes(double n) {
  char buf[32];
  if (n >= 1e9)
    std::snprintf(buf, sizeof buf, "%.1f GB", n / 1e9);
  else if (n >= 1e6)
    std::snprintf(buf, sizeof buf, "%.1f MB", n / 1e6);
  else if (n >= 1e3)
    std::snprintf(buf, sizeof buf, "%.1f kB", n / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.0f bytes", n);
  return buf;
}

}  // namespace

Status TakeTooLarge(const std::string& where, std::size_t points,
                    std::size_t frames, std::uint64_t limit,
                    std::size_t file_bytes) {
  const bool default_rule = limit == TakeMemoryLimit(file_bytes);
  return Status::Corrupt(
      where + ": too large for memory: " + std::to_string(points) +
      " points x more than " + std::to_string(frames) +
      " frames need more than the " + Bytes(static_cast<double>(limit)) +
      " a take of this " + Bytes(static_cast<double>(file_bytes)) +
      " file may use" +
      (default_rule ? " (16 MiB + 64 bytes per byte of file, at most 4 GiB)"
                    : ""));
}

Status CheckFrameRate(const std::string& where, double fps,
                      const std::string& what) {
  if (fps >= kMinFps && fps <= kMaxFps) return Status::Ok();
  char buf[48];
  std::snprintf(buf, sizeof buf, "%g", fps);
  return Status::Corrupt(where + ": " + what + " gives " + buf +
                         " frames per second, outside the plausible 0.1 to "
                         "100000");
}

}  // namespace internal
}  // namespace kinesphere
