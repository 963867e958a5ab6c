// Reading motion files of any supported format into a Motion.
#ifndef KINESPHERE_READ_H_
#define KINESPHERE_READ_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kinesphere/motion.h"
#include "kinesphere/status.h"

namespace kinesphere {

struct ReadOptions {
  // Override the unit / up axis the reader would state, infer or default to.
  std::optional<Unit> unit;
  std::optional<UpAxis> up;
  // ASF skeleton to pair with an AMC file; default: the .asf beside it.
  std::string asf_path;
  // The most memory, in bytes, one take may occupy once read (its
  // positions, presence flags and per-frame values); a file that would make
  // more fails with a message saying so. 0: TakeMemoryLimit of the bytes
  // read (the file and its companions).
  std::uint64_t max_take_bytes = 0;
};

// Plausible frame rates, in frames per second: a file stating a rate
// outside [kMinFps, kMaxFps] (0.1 Hz to 100 kHz) fails to read.
constexpr double kMinFps = 0.1;
constexpr double kMaxFps = 100000;

// The largest file (motion or companion) ReadMotion reads: 1 GiB.
constexpr std::uint64_t kMaxMotionFileBytes = std::uint64_t{1} << 30;

// The default memory budget of a take read from `file_bytes` bytes: 16 MiB
// plus 64 bytes per byte of file, at most 4 GiB. Real takes occupy at most
// about 3 bytes per byte of file (the worst of ../shared/mocap: 3.1); a
// small file that declares millions of points or frames it does not hold
// fails instead of exhausting the memory.
std::uint64_t TakeMemoryLimit(std::uint64_t file_bytes);

// True when `path`'s extension (case-insensitive) is one read_motion reads:
// .bvh, .c3d, .trc, .amc.
bool IsMotionFile(const std::string& path);
// The error for a file whose name is not a motion file's (!IsMotionFile),
// refused before a byte is read: Unsupported "path: not a motion file this
// version reads (.bvh, .c3d, .trc, .amc)".
Status NotAMotionFile(const std::string& path);

// The other files `path` is read with: for .amc, the ASF skeleton it pairs
// with (`options.asf_path`, else <name>.asf, else <subject>.asf for CMU's
// <subject>_<take>.amc, else the only .asf in its folder), none when no ASF
// is found; nothing for the other formats. The indexer watches these too, so
// an edited ASF re-indexes its AMC takes.
std::vector<std::string> CompanionFiles(const std::string& path,
                                        const ReadOptions& options = {});

// A file a take is read with besides its own (an AMC's ASF), already read.
struct CompanionFile {
  std::string path;
  std::string bytes;
};

// Reads the file at `path` by its extension, then applies unit and up-axis
// inference (see units.h) and `options`' overrides. Errors name the path and,
// for text, line:column; for binary, the byte offset. The extension is
// checked first, and only regular files are read (a FIFO or a device is
// refused without blocking or reading), at most kMaxMotionFileBytes each.
Result<Motion> ReadMotion(const std::string& path,
                          const ReadOptions& options = {});

// The same for a file's bytes already in memory; `path` is used for messages
// and to choose the reader by extension.
Result<Motion> ReadMotionFromBuffer(const std::string& path,
                                    std::string_view bytes,
                                    const ReadOptions& options = {});

// The same for a caller that has already found and read the take's
// companion files (CompanionFiles(path, options), in that order): nothing
// is looked for or read again. An .amc without its ASF is NotFound.
Result<Motion> ReadMotionFromBuffers(
    const std::string& path, std::string_view bytes,
    const std::vector<CompanionFile>& companions,
    const ReadOptions& options = {});

}  // namespace kinesphere

#endif  // KINESPHERE_READ_H_
