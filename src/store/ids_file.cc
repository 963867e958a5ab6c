#include "store/ids_file.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere::internal {

IdsFile ReadIdsFile(const std::string& path) {
  IdsFile ids;
  std::string text;
  if (!ReadFileBytes(path, &text, 4096).ok()) return ids;
  long long p = 0, k = 0;
  int consumed = 0;
  if (std::sscanf(text.c_str(),
                  "kinesphere last ids\nperformances %lld\nkeyframes %lld%n",
                  &p, &k, &consumed) != 2 ||
      p < 0 || k < 0)
    return ids;
  ids.performances = p;
  ids.keyframes = k;
  char file[64] = "";
  if (std::sscanf(text.c_str() + consumed, "\nfile %63[0-9:]", file) == 1)
    ids.file = file;
  return ids;
}

Status WriteIdsFile(const std::string& path, const IdsFile& ids) {
  const std::string tmp = path + ".tmp";
  std::string text = "kinesphere last ids\nperformances " +
                     std::to_string(ids.performances) + "\nkeyframes " +
                     std::to_string(ids.keyframes) + "\n";
  if (!ids.file.empty()) text += "file " + ids.file + "\n";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f)
    return Status::IOError(
        EscapeControl(tmp) +
        ": cannot record the last ids: " + std::strerror(errno));
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    return Status::IOError(
        EscapeControl(path) +
        ": cannot record the last ids: " + std::strerror(err));
  }
  return Status::Ok();
}

std::string FileIdentity(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return "";
  return std::to_string(static_cast<unsigned long long>(st.st_dev)) + ":" +
         std::to_string(static_cast<unsigned long long>(st.st_ino));
}

Status CheckWalBelongs(const std::string& catalog_path,
                       const std::string& ids_path) {
  const std::string wal = catalog_path + "-wal";
  struct stat st;
  if (::stat(wal.c_str(), &st) != 0 || st.st_size == 0) return Status::Ok();
  const IdsFile ids = ReadIdsFile(ids_path);
  const std::string now = FileIdentity(catalog_path);
  if (ids.file.empty() || now.empty() || ids.file == now) return Status::Ok();
  const std::string shown = EscapeControl(catalog_path);
  return Status::Database(
      shown +
      ": the catalog file was replaced (a restored backup moved over it?) "
      "while the write-ahead log of the file it replaced, " +
      shown +
      "-wal, is still beside it; SQLite would read that log's pages as this "
      "file's and the next write would fold them in, damaging it. Stop "
      "every program using the catalog, move " +
      shown + "-wal and " + shown +
      "-shm aside (they belong to the old file), and run again");
}

}  // namespace kinesphere::internal
