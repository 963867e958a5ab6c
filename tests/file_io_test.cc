// Tests of the safe file reading of src/util/file_io.cc: only regular
// files, never blocking on a FIFO, never reading past a cap.
#include "util/file_io.h"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <future>
#include <string>

#include "test_support.h"

namespace kinesphere::internal {
namespace {

namespace fs = std::filesystem;
using ::kinesphere::testing::TempDir;
using ::kinesphere::testing::WriteFile;

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// Issue 9, fault 1: reading a FIFO blocked forever in open(). The read runs
// on another thread; should it block, the test opens the FIFO's other end
// to release it, and fails instead of hanging.
TEST(FileIo, RegressionFifoIsRefusedWithoutBlocking) {
  TempDir dir;
  const std::string fifo = dir.file("p.bvh");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  std::future<Status> read = std::async(std::launch::async, [&] {
    std::string bytes;
    return ReadFileBytes(fifo, &bytes);
  });
  if (read.wait_for(std::chrono::seconds(30)) != std::future_status::ready) {
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    ADD_FAILURE() << "reading a FIFO blocked";
  }
  const Status st = read.get();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.message(),
            fifo + ": is a FIFO (named pipe), not a regular file");
}

// Issue 9, fault 2: /dev/zero was read until memory ran out.
TEST(FileIo, RegressionDevicesAreRefusedBeforeReading) {
  std::string bytes;
  Status st = ReadFileBytes("/dev/zero", &bytes);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.message(),
            "/dev/zero: is a character device, not a regular file");
  TempDir dir;
  const std::string link = dir.file("zero.bvh");
  fs::create_symlink("/dev/zero", link);
  st = ReadFileBytes(link, &bytes);
  ASSERT_FALSE(st.ok());
  EXPECT_TRUE(Contains(st.message(), "is a character device")) << st.message();
  EXPECT_TRUE(bytes.empty());
}

TEST(FileIo, FilesLargerThanTheCapAreRefusedUnread) {
  TempDir dir;
  const std::string path = dir.file("f.bvh");
  WriteFile(path, std::string(100, 'x'));
  std::string bytes;
  ASSERT_TRUE(ReadFileBytes(path, &bytes, 100).ok());
  EXPECT_EQ(bytes, std::string(100, 'x'));
  const Status st = ReadFileBytes(path, &bytes, 99);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.message(),
            path + ": 100 bytes, more than the 99-byte limit for one file");
  EXPECT_TRUE(bytes.empty());
}

TEST(FileIo, EveryKindOfNonRegularFileIsNamed) {
  TempDir dir;
  const std::string loop = dir.file("loop.bvh");
  fs::create_symlink(loop, loop);
  const std::string dangling = dir.file("dangling.bvh");
  fs::create_symlink(dir.file("gone.bvh"), dangling);
  const std::string sock = dir.file("s.bvh");
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  ASSERT_LT(sock.size(), sizeof addr.sun_path);
  std::strcpy(addr.sun_path, sock.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ::close(fd);

  EXPECT_EQ(
      CheckRegularFile(loop).message(),
      loop + ": a symbolic link loop (too many levels of symbolic links)");
  EXPECT_EQ(CheckRegularFile(dangling).message(),
            dangling + ": a symbolic link to a missing file (dangling link)");
  EXPECT_EQ(CheckRegularFile(dir.file("none.bvh")).message(),
            dir.file("none.bvh") + ": no such file or directory");
  EXPECT_EQ(CheckRegularFile(dir.path().string()).message(),
            dir.path().string() + ": is a directory, not a regular file");
  EXPECT_EQ(CheckRegularFile(sock).message(),
            sock + ": is a socket, not a regular file");
  std::string bytes;
  EXPECT_EQ(ReadFileBytes(sock, &bytes).message(),
            sock + ": is a socket, not a regular file");
}

TEST(FileIo, CheckRegularOrAbsentAllowsWhatMayBeCreated) {
  TempDir dir;
  EXPECT_TRUE(CheckRegularOrAbsent(dir.file("new.idx")).ok());
  WriteFile(dir.file("old.idx"), "x");
  EXPECT_TRUE(CheckRegularOrAbsent(dir.file("old.idx")).ok());
  const std::string fifo = dir.file("p.idx");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(CheckRegularOrAbsent(fifo).message(),
            fifo + ": is a FIFO (named pipe), not a regular file");
  const std::string dangling = dir.file("d.idx");
  fs::create_symlink(dir.file("gone.idx"), dangling);
  EXPECT_FALSE(CheckRegularOrAbsent(dangling).ok());
}

TEST(FileIo, OpenRegularFileGivesABlockingDescriptorAndTheSize) {
  TempDir dir;
  WriteFile(dir.file("a"), "hello");
  std::uint64_t size = 0;
  Result<UniqueFd> fd = OpenRegularFile(dir.file("a"), &size);
  ASSERT_TRUE(fd.ok()) << fd.status().message();
  EXPECT_EQ(size, 5u);
  EXPECT_EQ(::fcntl(fd->get(), F_GETFL) & O_NONBLOCK, 0);
  char buf[8];
  EXPECT_EQ(::read(fd->get(), buf, sizeof buf), 5);
}

}  // namespace
}  // namespace kinesphere::internal
