// Tests of the format dispatch (src/formats/read.cc): extensions, companion
// files, and damaged input of every format, which must give a Status naming
// the file, never a crash, a hang or a Motion with non-finite positions.
#include "kinesphere/read.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "kinesphere/ingest.h"
#include "test_support.h"

namespace kinesphere {
namespace {

namespace fs = std::filesystem;
using testing::FixturePath;
using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

TEST(Read, ChoosesTheReaderByExtensionCaseInsensitively) {
  EXPECT_TRUE(IsMotionFile("a.bvh"));
  EXPECT_TRUE(IsMotionFile("/x/TAKE.BVH"));
  EXPECT_TRUE(IsMotionFile("b.C3d"));
  EXPECT_TRUE(IsMotionFile("c.trc"));
  EXPECT_TRUE(IsMotionFile("d.amc"));
  EXPECT_FALSE(IsMotionFile("d.asf"));
  EXPECT_FALSE(IsMotionFile("notes.txt"));
  EXPECT_FALSE(IsMotionFile("bvh"));

  const std::string bvh = ReadFile(FixturePath("bvh/minimal.bvh"));
  Result<Motion> upper = ReadMotionFromBuffer("/x/MINIMAL.BVH", bvh);
  ASSERT_TRUE(upper.ok()) << upper.status().message();
  EXPECT_EQ(upper->format, "bvh");

  Result<Motion> other = ReadMotionFromBuffer("/x/notes.txt", bvh);
  ASSERT_FALSE(other.ok());
  EXPECT_EQ(other.status().code(), Status::Code::kUnsupported);
  EXPECT_NE(other.status().message().find("/x/notes.txt"), std::string::npos);
}

TEST(Read, CompanionFilesOfAnAmcAreItsAsf) {
  TempDir dir;
  WriteFile(dir.file("07_05.amc"), "");
  EXPECT_TRUE(CompanionFiles(dir.file("07_05.amc")).empty());  // no ASF yet
  WriteFile(dir.file("07.asf"), "");
  EXPECT_EQ(CompanionFiles(dir.file("07_05.amc")),
            std::vector<std::string>{dir.file("07.asf")});
  WriteFile(dir.file("07_05.asf"), "");  // <name>.asf wins over <subject>.asf
  EXPECT_EQ(CompanionFiles(dir.file("07_05.amc")),
            std::vector<std::string>{dir.file("07_05.asf")});
  ReadOptions named;
  named.asf_path = "/elsewhere/skeleton.asf";
  EXPECT_EQ(CompanionFiles(dir.file("07_05.amc"), named),
            std::vector<std::string>{"/elsewhere/skeleton.asf"});
  EXPECT_TRUE(CompanionFiles(dir.file("take.bvh")).empty());
  EXPECT_TRUE(CompanionFiles(dir.file("take.c3d")).empty());
}

// A damaged file that still reads must give a consistent Motion: one
// position per point per frame, finite wherever a point is present.
void ExpectSaneMotion(const Motion& m, const std::string& name) {
  const std::size_t P = m.point_count();
  ASSERT_EQ(m.positions.size(), static_cast<std::size_t>(m.frame_count) * P * 3)
      << name;
  for (int f = 0; f < m.frame_count; ++f)
    for (std::size_t p = 0; p < P; ++p) {
      if (!m.is_present(f, p)) continue;
      const double* q = m.frame(f) + 3 * p;
      ASSERT_TRUE(std::isfinite(q[0]) && std::isfinite(q[1]) &&
                  std::isfinite(q[2]))
          << name << " frame " << f << " point " << p;
    }
}

// Seeded damage to every fixture of every format: bits flipped in the
// header, bytes overwritten anywhere, the file cut short. Each read either
// succeeds with finite positions for present points or fails naming the
// file. (The same sweep over ../shared/mocap, 1302 damaged files, ran clean
// under ASan and UBSan.)
// Issue 9, faults 1 and 2: a FIFO named p.bvh blocked forever, /dev/zero
// (or a link to it named zero.bvh) was read until memory ran out. The kind
// is checked before anything is opened, the extension before anything is
// read.
TEST(Read, RegressionFifosAndDevicesAreRefusedBeforeAnyRead) {
  TempDir dir;
  const std::string fifo = dir.file("p.bvh");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  Result<Motion> r = ReadMotion(fifo);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            fifo + ": is a FIFO (named pipe), not a regular file");
  r = ReadMotion("/dev/zero");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            "/dev/zero: is a character device, not a regular file");
  const std::string link = dir.file("zero.bvh");
  fs::create_symlink("/dev/zero", link);
  r = ReadMotion(link);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            link + ": is a character device, not a regular file");
  WriteFile(dir.file("notes.txt"), "x");
  r = ReadMotion(dir.file("notes.txt"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not a motion file"), std::string::npos);
}

// Issue 9, Messages: junk quoted from a file and a path with a newline
// kept a message from being one line; control characters are escaped.
TEST(Read, RegressionMessagesEscapeControlCharactersInBytesAndPaths) {
  Result<Motion> r =
      ReadMotionFromBuffer("a\nb.bvh", std::string("\x01\x1b[2J\r\tjunk", 11));
  ASSERT_FALSE(r.ok());
  const std::string& msg = r.status().message();
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\x1b'), std::string::npos) << msg;
  EXPECT_EQ(msg.rfind("a\\nb.bvh:1:1:", 0), 0u) << msg;
  EXPECT_NE(msg.find("found '\\x01\\x1b[2J'"), std::string::npos) << msg;
}

TEST(Read, DamagedFilesOfEveryFormatFailCleanly) {
  std::vector<std::string> files;
  for (const char* sub : {"bvh", "c3d", "trc", "generated"})
    for (const auto& e : fs::directory_iterator(FixturePath(sub)))
      if (e.is_regular_file() && IsMotionFile(e.path().string()))
        files.push_back(e.path().string());
  ASSERT_GE(files.size(), 10u);
  std::mt19937 rng(20261212);
  int failed = 0, read = 0;
  for (const std::string& path : files) {
    const std::string good = ReadFile(path);
    ASSERT_FALSE(good.empty()) << path;
    for (int k = 0; k < 60; ++k) {
      std::string bad = good;
      switch (k % 3) {
        case 0: {
          const std::size_t head = std::min<std::size_t>(bad.size(), 4096);
          for (int i = 0; i < 1 + static_cast<int>(rng() % 4); ++i)
            bad[rng() % head] ^= static_cast<char>(1 << (rng() % 8));
          break;
        }
        case 1:
          for (int i = 0; i < 1 + static_cast<int>(rng() % 8); ++i)
            bad[rng() % bad.size()] = static_cast<char>(rng() % 256);
          break;
        default:
          bad.resize(1 + rng() % (bad.size() - 1));
      }
      const std::string name = "/damaged/" + std::to_string(k) + "_" +
                               fs::path(path).filename().string();
      Result<Motion> m = ReadMotionFromBuffer(name, bad);
      if (!m.ok()) {
        ++failed;
        EXPECT_EQ(m.status().message().rfind(name, 0), 0u)
            << "error does not start with the file name: "
            << m.status().message();
        continue;
      }
      ++read;
      ExpectSaneMotion(*m, name);
    }
  }
  // Both outcomes happen: damage in a channel value's digits can still read.
  EXPECT_GT(failed, 0);
  EXPECT_GT(read, 0);
}

// The same for CMU's pair: a damaged ASF or a damaged AMC.
TEST(Read, DamagedAsfOrAmcFailsCleanly) {
  TempDir dir;
  const std::string asf = ReadFile(FixturePath("asf_amc/synth_arms.asf"));
  const std::string amc = ReadFile(FixturePath("asf_amc/synth_arms.amc"));
  std::mt19937 rng(12122026);
  int failed = 0;
  for (int k = 0; k < 80; ++k) {
    std::string bad_asf = asf, bad_amc = amc;
    std::string& bad = k % 2 ? bad_amc : bad_asf;
    if (k % 4 < 2) {
      for (int i = 0; i < 1 + static_cast<int>(rng() % 6); ++i)
        bad[rng() % bad.size()] = static_cast<char>(rng() % 256);
    } else {
      bad.resize(1 + rng() % (bad.size() - 1));
    }
    const std::string asf_path = dir.file("s" + std::to_string(k) + ".asf");
    WriteFile(asf_path, bad_asf);
    ReadOptions o;
    o.asf_path = asf_path;
    const std::string name = "/damaged/" + std::to_string(k) + ".amc";
    Result<Motion> m = ReadMotionFromBuffer(name, bad_amc, o);
    if (m.ok()) {
      ExpectSaneMotion(*m, name);
      continue;
    }
    ++failed;
    const std::string& msg = m.status().message();
    EXPECT_TRUE(msg.rfind(name, 0) == 0 || msg.rfind(asf_path, 0) == 0)
        << "error names neither file: " << msg;
  }
  EXPECT_GT(failed, 0);
}

// Every input the fuzz targets found (fixtures/fuzz/, see its README.md)
// is read, and indexed when it reads, as the targets do, with the outcome
// its .expect file states.
TEST(Read, FuzzFoundInputsReadOrFailCleanly) {
  int inputs = 0;
  for (const auto& e : fs::recursive_directory_iterator(FixturePath("fuzz"))) {
    const std::string path = e.path().string();
    if (!e.is_regular_file() || !IsMotionFile(path)) continue;
    ++inputs;
    const std::string expect_path = path + ".expect";
    ASSERT_TRUE(fs::exists(expect_path)) << "no " << expect_path;
    std::string expect = ReadFile(expect_path);
    while (!expect.empty() && expect.back() == '\n') expect.pop_back();
    Result<Motion> m = ReadMotion(path);
    if (expect == "reads") {
      ASSERT_TRUE(m.ok()) << path << ": " << m.status().message();
      ExpectSaneMotion(*m, path);
      IndexedTake t = BuildTake(*m, TakeOptions{});
      EXPECT_EQ(t.curve.volume_l.size(),
                static_cast<std::size_t>(m->frame_count))
          << path;
    } else {
      ASSERT_EQ(expect.rfind("fails: ", 0), 0u)
          << expect_path << ": " << expect;
      ASSERT_FALSE(m.ok()) << path << " should not read";
      EXPECT_NE(m.status().message().find(expect.substr(7)), std::string::npos)
          << path << ": " << m.status().message();
      EXPECT_EQ(m.status().message().rfind(path, 0), 0u)
          << m.status().message();
    }
  }
  EXPECT_GT(inputs, 0) << "no fuzz-found inputs in " << FixturePath("fuzz");
}

}  // namespace
}  // namespace kinesphere
