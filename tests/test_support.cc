#include "test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "kinesphere/descriptor.h"

namespace kinesphere::testing {
namespace fs = std::filesystem;

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  std::random_device rd;
  for (int attempt = 0; attempt < 100; ++attempt) {
    fs::path p =
        fs::temp_directory_path() / ("kinesphere-test-" + std::to_string(rd()) +
                                     "-" + std::to_string(counter++));
    std::error_code ec;
    if (fs::create_directory(p, ec)) {
      path_ = p;
      return;
    }
  }
  throw std::runtime_error("cannot create a temporary directory");
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string FixturePath(const std::string& relative) {
  return (fs::path(KINESPHERE_FIXTURES_DIR) / relative).string();
}

std::string SharedMocapDir() {
  const char* env = std::getenv("KINESPHERE_SHARED_MOCAP");
  fs::path p = env ? fs::path(env) : fs::path(KINESPHERE_SHARED_MOCAP_DIR);
  std::error_code ec;
  if (fs::is_directory(p, ec)) return fs::canonical(p).string();
  return "";
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  if (!out) throw std::runtime_error("cannot write " + path);
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

CommandResult RunProgram(const std::string& program, const std::string& args) {
  TempDir tmp;
  std::string out = tmp.file("out"), err = tmp.file("err");
  std::string cmd = Quote(std::string(KINESPHERE_BIN_DIR) + "/" + program) +
                    " " + args + " >" + Quote(out) + " 2>" + Quote(err) +
                    " </dev/null";
  int rc = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

std::string ChromiumPath() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser",
                        "/usr/bin/google-chrome"}) {
    if (::access(p, X_OK) == 0) return p;
  }
  return "";
}

std::string ChromiumDumpDom(const std::string& url, std::string* err,
                            int timeout_s, const std::string& screenshot) {
  const std::string chromium = ChromiumPath();
  if (chromium.empty()) {
    *err = "chromium is not installed";
    return "";
  }
  TempDir tmp;
  // Its own profile in the temp dir; --no-sandbox because tests may run as
  // root; no GPU, no first-run work.
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --no-first-run "
      "--disable-extensions --disable-dev-shm-usage --user-data-dir=" +
      Quote(tmp.file("profile")) + " --window-size=1400,900 ";
  const std::string out = tmp.file("dom"), log = tmp.file("log");
  std::string cmd = "timeout " + std::to_string(timeout_s) + " " +
                    Quote(chromium) + flags + "--dump-dom " + Quote(url) +
                    " >" + Quote(out) + " 2>" + Quote(log) + " </dev/null";
  int rc = std::system(cmd.c_str());
  if (!WIFEXITED(rc) || WEXITSTATUS(rc) != 0) {
    *err = "chromium failed (" + std::to_string(rc) + "): " + ReadFile(log);
    return "";
  }
  if (!screenshot.empty()) {
    cmd = "timeout " + std::to_string(timeout_s) + " " + Quote(chromium) +
          flags + "--screenshot=" + Quote(screenshot) + " " + Quote(url) +
          " >/dev/null 2>&1 </dev/null";
    (void)std::system(cmd.c_str());
  }
  return ReadFile(out);
}

bool HasWarning(const Motion& m, const std::string& part) {
  for (const std::string& w : m.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

std::string AllWarnings(const Motion& m) {
  std::string s;
  for (const std::string& w : m.warnings) s += w + "\n";
  return s;
}

bool MatchesFixture(const std::string& relative, const std::string& bytes) {
  const std::string path = FixturePath(relative);
  if (std::getenv("KINESPHERE_REGENERATE_FIXTURES") != nullptr) {
    std::filesystem::create_directories(
        std::filesystem::path(path).parent_path());
    WriteFile(path, bytes);
  }
  const bool same = ReadFile(path) == bytes;
  EXPECT_TRUE(same)
      << path << " is stale: KINESPHERE_REGENERATE_FIXTURES=1 rewrites it";
  return same;
}

bool WellFormedXml(const std::string& x, std::string* why) {
  std::vector<std::string> stack;
  size_t i = 0;
  auto fail = [&](const std::string& m) {
    *why = m + " at " + std::to_string(i);
    return false;
  };
  auto check_amp = [&](size_t from, size_t to) {
    for (size_t j = from; j < to; ++j) {
      if (x[j] == '<') return false;
      if (x[j] != '&') continue;
      bool ok = false;
      for (const char* e : {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;"}) {
        ok |= x.compare(j, std::string(e).size(), e) == 0;
      }
      if (!ok) return false;
    }
    return true;
  };
  bool root_seen = false;
  while (i < x.size()) {
    const size_t lt = x.find('<', i);
    if (lt == std::string::npos) {
      if (!check_amp(i, x.size())) return fail("bad text");
      break;
    }
    if (!check_amp(i, lt)) return fail("bad text");
    if (stack.empty() && root_seen && x.find_first_not_of(" \n\t", lt) != lt) {
      return fail("content after root");
    }
    i = lt;
    if (x.compare(i, 5, "<?xml") == 0) {
      const size_t e = x.find("?>", i);
      if (e == std::string::npos) return fail("unclosed declaration");
      i = e + 2;
      continue;
    }
    const size_t gt = x.find('>', i);
    if (gt == std::string::npos) return fail("unclosed tag");
    std::string tag = x.substr(i + 1, gt - i - 1);
    i = gt + 1;
    if (!tag.empty() && tag[0] == '/') {
      if (stack.empty() || stack.back() != tag.substr(1)) {
        return fail("mismatched </" + tag.substr(1) + ">");
      }
      stack.pop_back();
      continue;
    }
    const bool self_closing = !tag.empty() && tag.back() == '/';
    if (self_closing) tag.pop_back();
    const size_t sp = tag.find_first_of(" \n\t");
    const std::string name = tag.substr(0, sp);
    if (name.empty()) return fail("empty tag name");
    // Attributes: name="value" pairs.
    size_t j = sp == std::string::npos ? tag.size() : sp;
    while (j < tag.size()) {
      j = tag.find_first_not_of(" \n\t", j);
      if (j == std::string::npos) break;
      const size_t eq = tag.find('=', j);
      if (eq == std::string::npos || eq + 1 >= tag.size() ||
          tag[eq + 1] != '"') {
        return fail("unquoted attribute in <" + name + ">");
      }
      const size_t close = tag.find('"', eq + 2);
      if (close == std::string::npos) return fail("unclosed attribute");
      for (size_t k = eq + 2; k < close; ++k) {
        if (tag[k] == '<') return fail("'<' in attribute");
        if (tag[k] == '&' && tag.compare(k, 5, "&amp;") != 0 &&
            tag.compare(k, 4, "&lt;") != 0 && tag.compare(k, 4, "&gt;") != 0 &&
            tag.compare(k, 6, "&quot;") != 0) {
          return fail("bad '&' in attribute");
        }
      }
      j = close + 1;
    }
    if (stack.empty() && root_seen) return fail("second root");
    root_seen = true;
    if (!self_closing) stack.push_back(name);
  }
  if (!stack.empty()) {
    *why = "unclosed <" + stack.back() + ">";
    return false;
  }
  return root_seen;
}

Motion MarkerTakeOf(const Motion& skeleton) {
  static const char* kLabels[kCanonicalJointCount] = {
      "PELV", "STRN", "C7",   "HEAD", "LSHO", "LELB", "LWRI", "RSHO", "RELB",
      "RWRI", "LHIP", "LKNE", "LANK", "LTOE", "RHIP", "RKNE", "RANK", "RTOE"};
  Motion m;
  m.format = "trc";
  m.fps = skeleton.fps;
  m.frame_count = skeleton.frame_count;
  m.unit = Unit::kMetre;
  m.unit_source = Provenance::kFile;
  m.up = skeleton.up;
  m.up_source = skeleton.up_source;
  Result<SkeletonMap> map = MapSkeleton(skeleton.point_names);
  if (!map.ok()) return m;
  for (const char* l : kLabels) m.point_names.push_back(l);
  for (int f = 0; f < skeleton.frame_count; ++f) {
    auto joints =
        CanonicalJointPositions(skeleton.frame(f), skeleton.point_count(),
                                nullptr, *map, skeleton.unit);
    for (const auto& j : *joints)
      m.positions.insert(m.positions.end(), j.begin(), j.end());
  }
  return m;
}

std::string TrcText(const Motion& m) {
  const std::size_t P = m.point_count();
  std::ostringstream o;
  o.precision(9);
  o << "PathFileType\t4\t(X/Y/Z)\tmarkers.trc\n"
    << "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t"
       "OrigDataStartFrame\tOrigNumFrames\n"
    << m.fps << '\t' << m.fps << '\t' << m.frame_count << '\t' << P << "\tm\t"
    << m.fps << "\t1\t" << m.frame_count << "\nFrame#\tTime";
  for (const std::string& n : m.point_names) o << '\t' << n << "\t\t";
  o << "\n\t";
  for (std::size_t p = 0; p < P; ++p)
    o << "\tX" << p + 1 << "\tY" << p + 1 << "\tZ" << p + 1;
  o << "\n\n";
  for (int f = 0; f < m.frame_count; ++f) {
    o << f + 1 << '\t' << f / m.fps;
    for (std::size_t p = 0; p < P; ++p)
      for (int a = 0; a < 3; ++a) {
        o << '\t';
        if (m.is_present(f, p)) o << m.frame(f)[3 * p + a];
      }
    o << '\n';
  }
  return o.str();
}

}  // namespace kinesphere::testing
