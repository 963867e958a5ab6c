// Opening and reading files safely (internal): only regular files, never
// blocking on a FIFO or a device, never reading more than a cap.
//
// Every function here follows symbolic links, names the path in its errors,
// and is safe to call from any number of threads.
#ifndef KINESPHERE_UTIL_FILE_IO_H_
#define KINESPHERE_UTIL_FILE_IO_H_

#include <sys/types.h>

#include <cstdint>
#include <string>

#include "kinesphere/status.h"

namespace kinesphere::internal {

// "a directory", "a FIFO (named pipe)", "a socket", "a character device",
// "a block device", "a regular file", "a symbolic link", or "a special file",
// for messages; `mode` is a stat st_mode.
const char* FileKindName(mode_t mode);

// A file descriptor, closed when the object dies. Movable, not copyable.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd();
  UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  int get() const { return fd_; }
  // Gives up ownership: the caller closes the descriptor.
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  explicit operator bool() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

// Whether `path` names a regular file (after following symbolic links):
// OK if so; otherwise NotFound "path: no such file or directory" (also for a
// dangling link: "...: a symbolic link to a missing file"), "path: a
// symbolic link loop", or InvalidArgument "path: is a FIFO (named pipe),
// not a regular file" and the like. Nothing is opened.
Status CheckRegularFile(const std::string& path);

// For a file about to be written or replaced: OK when `path` does not exist
// or is a regular file; the CheckRegularFile error otherwise (opening a
// FIFO for writing blocks until someone reads it).
Status CheckRegularOrAbsent(const std::string& path);

// Opens `path` for reading, refusing anything but a regular file: the kind
// is checked with stat before the open (opening some devices has effects)
// and again with fstat on the open descriptor (the path may have been
// replaced in between). The open uses O_NONBLOCK, so even a FIFO swapped in
// at the last moment does not block; the flag is cleared again before the
// descriptor is returned. `*size` (optional) gets the file's size in bytes.
Result<UniqueFd> OpenRegularFile(const std::string& path,
                                 std::uint64_t* size = nullptr);

// The largest motion, skeleton or pose file read whole: 1 GiB.
constexpr std::uint64_t kMaxReadBytes = std::uint64_t{1} << 30;

// Replaces `*out` with the bytes of the regular file at `path`
// (OpenRegularFile), refusing a file larger than `max_bytes` before reading
// it (and stopping should it grow past that while being read). Errors:
// those of OpenRegularFile, InvalidArgument "path: N bytes, more than the
// M-byte limit", IOError with the system's reason.
Status ReadFileBytes(const std::string& path, std::string* out,
                     std::uint64_t max_bytes = kMaxReadBytes);

// Writes `bytes` to the file at `path`, created or replaced (refused, as
// CheckRegularOrAbsent says, when it is not a regular file). `what` names
// the contents for the message: IOError "path: cannot write the SVG: No
// such file or directory (there is no folder /x)", with the system's
// reason (errno) of the step that failed (open, write or close).
Status WriteFileBytes(const std::string& path, const std::string& bytes,
                      const std::string& what);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_UTIL_FILE_IO_H_
