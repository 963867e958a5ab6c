#include "util/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "util/huge_pages.h"

namespace kinesphere::internal {
namespace {

std::string Why(int err) { return std::strerror(err); }

// The error for a path whose stat failed with `err`.
Status StatError(const std::string& path, int err) {
  if (err == ENOENT) {
    struct stat lst;
    if (::lstat(path.c_str(), &lst) == 0 && S_ISLNK(lst.st_mode))
      return Status::NotFound(path +
                              ": a symbolic link to a missing file "
                              "(dangling link)");
    return Status::NotFound(path + ": no such file or directory");
  }
  if (err == ELOOP)
    return Status::InvalidArgument(
        path + ": a symbolic link loop (too many levels of symbolic links)");
  if (err == ENOTDIR)
    return Status::NotFound(path + ": no such file or directory (" + Why(err) +
                            ")");
  return Status::IOError(path + ": cannot stat: " + Why(err));
}

Status NotRegular(const std::string& path, mode_t mode) {
  return Status::InvalidArgument(path + ": is " + FileKindName(mode) +
                                 ", not a regular file");
}

}  // namespace

const char* FileKindName(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "a special file";
}

UniqueFd::~UniqueFd() {
  if (fd_ >= 0) ::close(fd_);
}

UniqueFd& UniqueFd::operator=(UniqueFd&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.release();
  }
  return *this;
}

Status CheckRegularFile(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return StatError(path, errno);
  if (!S_ISREG(st.st_mode)) return NotRegular(path, st.st_mode);
  return Status::Ok();
}

Status CheckRegularOrAbsent(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT) {
      struct stat lst;
      // A dangling link would be followed by open(O_CREAT): refuse it too.
      if (::lstat(path.c_str(), &lst) == 0 && S_ISLNK(lst.st_mode))
        return StatError(path, err);
      return Status::Ok();
    }
    return StatError(path, err);
  }
  if (!S_ISREG(st.st_mode)) return NotRegular(path, st.st_mode);
  return Status::Ok();
}

Result<UniqueFd> OpenRegularFile(const std::string& path, std::uint64_t* size) {
  KINESPHERE_RETURN_IF_ERROR(CheckRegularFile(path));
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
  if (!fd) {
    const int err = errno;
    if (err == ENOENT || err == ELOOP) return StatError(path, err);
    return Status::IOError(path + ": cannot open: " + Why(err));
  }
  struct stat st;
  if (::fstat(fd.get(), &st) != 0)
    return Status::IOError(path + ": cannot stat: " + Why(errno));
  if (!S_ISREG(st.st_mode)) return NotRegular(path, st.st_mode);
  const int flags = ::fcntl(fd.get(), F_GETFL);
  if (flags == -1 || ::fcntl(fd.get(), F_SETFL, flags & ~O_NONBLOCK) == -1)
    return Status::IOError(path + ": cannot open: " + Why(errno));
  if (size) *size = static_cast<std::uint64_t>(st.st_size);
  return fd;
}

Status ReadFileBytes(const std::string& path, std::string* out,
                     std::uint64_t max_bytes) {
  out->clear();
  std::uint64_t size = 0;
  Result<UniqueFd> fd = OpenRegularFile(path, &size);
  if (!fd.ok()) return fd.status();
  auto too_big = [&](std::uint64_t n, bool at_least) {
    return Status::InvalidArgument(
        path + ": " + (at_least ? "more than " : "") + std::to_string(n) +
        " bytes, more than the " + std::to_string(max_bytes) +
        "-byte limit for one file");
  };
  if (size > max_bytes) return too_big(size, false);
  out->reserve(static_cast<std::size_t>(size));
  AdviseHugePages(out->data(), out->capacity());
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd->get(), buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      out->clear();
      return Status::IOError(path + ": read error: " + Why(err));
    }
    if (n == 0) break;
    if (out->size() + static_cast<std::size_t>(n) > max_bytes) {
      out->clear();
      return too_big(max_bytes, true);
    }
    out->append(buf, static_cast<std::size_t>(n));
  }
  return Status::Ok();
}

Status WriteFileBytes(const std::string& path, const std::string& bytes,
                      const std::string& what) {
  KINESPHERE_RETURN_IF_ERROR(CheckRegularOrAbsent(path));
  const std::string cannot = path + ": cannot write the " + what + ": ";
  UniqueFd fd(
      ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666));
  if (!fd) {
    const int err = errno;
    std::string why = Why(err);
    const std::size_t slash = path.rfind('/');
    const std::string folder =
        slash == std::string::npos ? "." : path.substr(0, slash);
    struct stat st;
    if (err == ENOENT && !folder.empty() && ::stat(folder.c_str(), &st) != 0)
      why += " (there is no folder " + folder + ")";
    return Status::IOError(cannot + why);
  }
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n =
        ::write(fd.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Status::IOError(cannot + Why(n < 0 ? errno : EIO));
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd.release()) != 0) return Status::IOError(cannot + Why(errno));
  return Status::Ok();
}

}  // namespace kinesphere::internal
