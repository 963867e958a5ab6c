#include "kinesphere/read.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formats/limits.h"
#include "formats/readers.h"
#include "kinesphere/units.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere {
namespace {

std::string LowerExtension(const std::string& path) {
  return internal::ToLower(std::filesystem::path(path).extension().string());
}

// Where the ASF skeleton of an AMC take is: the one named, else <stem>.asf,
// else <subject>.asf for CMU's <subject>_<take>.amc, else the only .asf in
// the folder.
std::string FindAsf(const std::string& amc_path, const ReadOptions& options) {
  namespace fs = std::filesystem;
  if (!options.asf_path.empty()) return options.asf_path;
  fs::path p(amc_path);
  std::error_code ec;
  for (std::string ext : {".asf", ".ASF"}) {
    fs::path c = p;
    c.replace_extension(ext);
    if (fs::exists(c, ec)) return c.string();
    std::string stem = p.stem().string();
    auto us = stem.find('_');
    if (us != std::string::npos) {
      fs::path s = p.parent_path() / (stem.substr(0, us) + ext);
      if (fs::exists(s, ec)) return s.string();
    }
  }
  std::string only;
  int count = 0;
  for (const auto& e : fs::directory_iterator(
           p.parent_path().empty() ? "." : p.parent_path(), ec)) {
    if (LowerExtension(e.path().string()) == ".asf") {
      only = e.path().string();
      ++count;
    }
  }
  return count == 1 ? only : std::string();
}

void ApplyUnitAndUp(const std::string& path, const ReadOptions& options,
                    Motion* m) {
  if (options.up) {
    m->up = *options.up;
    m->up_source = Provenance::kUser;
  } else if (m->up_source == Provenance::kDefault) {
    std::optional<UpAxis> up = InferUpAxis(*m);
    if (up && *up != m->up) {
      m->warnings.push_back(path + ": the body is " + "taller along " +
                            std::string(UpAxisName(*up)) +
                            " than along the format's usual up "
                            "axis " +
                            std::string(UpAxisName(m->up)) + ": read as " +
                            std::string(UpAxisName(*up)) +
                            "-up (--up overrides)");
      m->up = *up;
      m->up_source = Provenance::kInferred;
    }
  }
  if (options.unit) {
    m->unit = *options.unit;
    m->unit_source = Provenance::kUser;
    // A forced unit is kept, but one that makes no person is worth saying.
    if (std::optional<double> h = PerformerHeight(*m)) {
      const double metres = *h * MetresPer(m->unit);
      if (metres < kMinPersonHeightM || metres > kMaxPersonHeightM) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      ": with --unit %s the performer is %.3g m tall, no "
                      "person's height (%.1f to %.0f m): is the unit right?",
                      std::string(UnitName(m->unit)).c_str(), metres,
                      kMinPersonHeightM, kMaxPersonHeightM);
        m->warnings.push_back(path + buf);
      }
    }
    return;
  }
  if (m->unit_source == Provenance::kFile) return;
  std::optional<double> h = PerformerHeight(*m);
  std::optional<Unit> u = h ? UnitForHeight(*h) : std::nullopt;
  if (u) {
    m->unit = *u;
    m->unit_source = Provenance::kInferred;
  } else {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", h ? *h : 0.0);
    m->warnings.push_back(
        path + ": cannot infer the unit from the body's height (" + buf +
        " file units is no person's height in mm, cm, "
        "m, in or cmu); assumed " +
        std::string(UnitName(m->unit)) + ", use --unit");
  }
}

}  // namespace

std::vector<std::string> CompanionFiles(const std::string& path,
                                        const ReadOptions& options) {
  if (LowerExtension(path) != ".amc") return {};
  std::string asf = FindAsf(path, options);
  if (asf.empty()) return {};
  return {asf};
}

bool IsMotionFile(const std::string& path) {
  const std::string ext = LowerExtension(path);
  return ext == ".bvh" || ext == ".c3d" || ext == ".trc" || ext == ".amc";
}

Status NotAMotionFile(const std::string& path) {
  return Status::Unsupported(
      internal::EscapeControl(path) +
      ": not a motion file this version reads (.bvh, .c3d, .trc, .amc)");
}

Result<Motion> ReadMotionFromBuffers(
    const std::string& path, std::string_view bytes,
    const std::vector<CompanionFile>& companions, const ReadOptions& options) {
  const std::string ext = LowerExtension(path);
  std::size_t total = bytes.size();
  for (const CompanionFile& c : companions) total += c.bytes.size();
  internal::ReadLimits limits;
  limits.max_take_bytes =
      options.max_take_bytes ? options.max_take_bytes : TakeMemoryLimit(total);
  Result<Motion> r = NotAMotionFile(path);
  if (ext == ".bvh") {
    r = internal::ReadBvh(path, bytes, limits);
  } else if (ext == ".c3d") {
    r = internal::ReadC3d(path, bytes, limits);
  } else if (ext == ".trc") {
    r = internal::ReadTrc(path, bytes, limits);
  } else if (ext == ".amc") {
    if (companions.empty())
      return Status::NotFound(internal::EscapeControl(path) +
                              ": no ASF skeleton found beside this AMC file "
                              "(looked for <name>.asf, <subject>.asf and a "
                              "single .asf in the folder); name it with --asf");
    r = internal::ReadAmc(path, bytes, companions[0].path, companions[0].bytes,
                          limits);
  }
  // Messages quote paths, names and bytes of the file: one line each.
  if (!r.ok())
    return r.status().WithMessage(
        internal::EscapeControl(r.status().message()));
  Motion& m = r.value();
  for (std::string& w : m.warnings) w = internal::EscapeControl(w);
  for (std::string& w : m.notes) w = internal::EscapeControl(w);
  // Every reader checks its rate where the file states it; this keeps the
  // promise for any reader.
  KINESPHERE_RETURN_IF_ERROR(internal::CheckFrameRate(
      internal::EscapeControl(path), m.fps, "the frame rate"));
  ApplyUnitAndUp(path, options, &m);
  return r;
}

Result<Motion> ReadMotionFromBuffer(const std::string& path,
                                    std::string_view bytes,
                                    const ReadOptions& options) {
  std::vector<CompanionFile> companions;
  for (std::string& c : CompanionFiles(path, options)) {
    companions.push_back({std::move(c), {}});
    Status st = internal::ReadFileBytes(
        companions.back().path, &companions.back().bytes, kMaxMotionFileBytes);
    if (!st.ok()) return st.WithMessage(internal::EscapeControl(st.message()));
  }
  return ReadMotionFromBuffers(path, bytes, companions, options);
}

Result<Motion> ReadMotion(const std::string& path, const ReadOptions& options) {
  // The name first: /dev/zero or a FIFO named by mistake is refused before
  // a byte is read.
  if (!IsMotionFile(path)) {
    Status kind = internal::CheckRegularFile(path);
    if (!kind.ok())
      return kind.WithMessage(internal::EscapeControl(kind.message()));
    return NotAMotionFile(path);
  }
  std::string bytes;
  Status st = internal::ReadFileBytes(path, &bytes, kMaxMotionFileBytes);
  if (!st.ok()) return st.WithMessage(internal::EscapeControl(st.message()));
  return ReadMotionFromBuffer(path, bytes, options);
}

}  // namespace kinesphere
