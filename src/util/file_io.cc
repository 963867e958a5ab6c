#include "util/file_io.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace kinesphere::internal {

Status ReadFileBytes(const std::string& path, std::string* out) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f)
    return Status::IOError(path + ": cannot open: " + std::strerror(errno));
  out->clear();
  struct stat st;
  if (::fstat(fileno(f), &st) == 0 && st.st_size > 0)
    out->reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out->append(buf, n);
  const bool failed = std::ferror(f);
  std::fclose(f);
  if (failed) return Status::IOError(path + ": read error");
  return Status::Ok();
}

}  // namespace kinesphere::internal
