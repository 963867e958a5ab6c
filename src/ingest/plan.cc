#include "ingest/plan.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "ingest/manifests.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/take.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace fs = std::filesystem;

namespace {

Status StatOne(const std::string& path, std::int64_t* size,
               std::int64_t* mtime_ns) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
    return Status::IOError(path + ": " + std::strerror(errno));
  *size = st.st_size;
  *mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 +
              st.st_mtim.tv_nsec;
  return Status::Ok();
}

// Whether the file of a known performance is gone (not merely unreadable
// for a moment: an error other than "no such file" is not "gone").
bool Gone(const std::string& path) {
  std::error_code ec;
  return !fs::exists(path, ec) && !ec;
}

}  // namespace

Status StatFile(const std::string& path, const ReadOptions& read,
                FileInfo* info) {
  info->path = path;
  KINESPHERE_RETURN_IF_ERROR(StatOne(path, &info->size, &info->mtime_ns));
  info->companions = CompanionFiles(path, read);
  for (const std::string& c : info->companions) {
    std::int64_t size = 0, mtime = 0;
    if (!StatOne(c, &size, &mtime).ok()) continue;
    info->size += size;
    info->mtime_ns = std::max(info->mtime_ns, mtime);
  }
  return Status::Ok();
}

bool SettingsMatch(const FileState& s, const IngestOptions& o,
                   const TakeOptions& take) {
  if (s.hull != HullKindName(take.hull)) return false;
  if (s.selection != SelectionName(take)) return false;
  if (s.markers != take.markers_setting) return false;
  if (s.descriptor_version != kDescriptorVersion) return false;
  if (!s.has_motion_rows) return false;
  if (o.read.unit
          ? (s.unit_source != "user" || s.unit != UnitName(*o.read.unit))
          : s.unit_source == "user")
    return false;
  if (o.read.up ? (s.up_source != "user" || s.up != UpAxisName(*o.read.up))
                : s.up_source == "user")
    return false;
  return true;
}

bool OlderSelection(const std::string& stored, const std::string& now) {
  auto base = [](const std::string& name) {
    return name.substr(0, name.find(' '));
  };
  return stored != now && base(stored) == base(now);
}

Scope::Scope(const std::vector<std::string>& paths,
             const std::vector<std::string>& walked_folders) {
  for (const std::string& p : paths) {
    std::error_code ec;
    const bool dir = fs::is_directory(p, ec);
    std::string n = StoredPath(p);
    if (dir && (n.empty() || n.back() != '/')) n += '/';
    (dir ? dirs_ : files_).push_back(n);
  }
  dirs_.insert(dirs_.end(), walked_folders.begin(), walked_folders.end());
}

bool Scope::Contains(const std::string& path) const {
  for (const std::string& f : files_)
    if (path == f) return true;
  for (const std::string& d : dirs_)
    if (path.compare(0, d.size(), d) == 0) return true;
  return false;
}

Ignored::Ignored(const WalkResult& walk) {
  for (const std::string& p : walk.ignored_paths)
    (!p.empty() && p.back() == '/' ? folders_ : files_).insert(p);
}

bool Ignored::Contains(const std::string& path) const {
  if (files_.count(path)) return true;
  if (folders_.empty()) return false;
  for (std::size_t slash = path.find('/'); slash != std::string::npos;
       slash = path.find('/', slash + 1))
    if (folders_.count(path.substr(0, slash + 1))) return true;
  return false;
}

Moves::Moves(const KnownStates& known) : known_(known) {
  for (const auto& [path, state] : known)
    by_hash_.emplace(state.content_hash, &state);
}

const FileState* Moves::TakeOver(const std::string& path,
                                 const std::string& hash) {
  if (known_.count(path)) return nullptr;
  auto [lo, hi] = by_hash_.equal_range(hash);
  for (auto it = lo; it != hi; ++it) {
    const FileState* s = it->second;
    if (!taken_over_.count(s->id) && Gone(s->path)) {
      taken_over_.insert(s->id);
      return s;
    }
  }
  return nullptr;
}

FilePlan PlanFiles(const std::vector<std::string>& files,
                   const KnownStates& known, const IngestOptions& options,
                   const TakeSettings& settings, IngestReport* report) {
  FilePlan plan;
  for (const std::string& f : files) {
    FileInfo info;
    Status st = StatFile(f, options.read, &info);
    if (!st.ok()) {
      ++report->failed;
      report->failures.push_back(st.message());
      continue;
    }
    auto it = known.find(f);
    if (!options.force && it != known.end() && !it->second.unreadable &&
        it->second.size == info.size && it->second.mtime_ns == info.mtime_ns &&
        SettingsMatch(it->second, options, settings.For(f))) {
      ++report->unchanged;
      plan.unchanged.push_back(f);
      continue;
    }
    plan.todo.push_back(std::move(info));
  }
  return plan;
}

std::vector<PruneStep> PruneSteps(const KnownStates& known, const Scope& scope,
                                  const Ignored& ignored,
                                  const std::set<std::int64_t>& taken_over,
                                  bool prune, IngestReport* report) {
  std::vector<PruneStep> steps;
  for (const auto& [path, state] : known) {
    if (taken_over.count(state.id) || !scope.Contains(path)) continue;
    const bool gone = Gone(path);
    const bool kept_out = !gone && ignored.Contains(path);
    if (!gone && !kept_out) continue;
    if (!prune) {
      if (kept_out) ++report->ignored_in_catalog;
      continue;
    }
    steps.push_back({&state, gone ? "file gone" : "ignored"});
  }
  std::sort(steps.begin(), steps.end(),
            [](const PruneStep& a, const PruneStep& b) {
              return a.state->path < b.state->path;
            });
  report->pruned += static_cast<int>(steps.size());
  return steps;
}

Result<IngestReport> DryRun(const IngestOptions& options,
                            const TakeSettings& settings,
                            const std::vector<FileInfo>& todo,
                            const KnownStates& known, const WalkResult& walk,
                            const Scope& scope, const Ignored& ignored,
                            Catalog* catalog, IngestReport report) {
  report.dry_run = true;
  Moves moves(known);
  for (const FileInfo& info : todo) {
    Result<TakeFiles> files = ReadTakeFiles(info.path, info.companions);
    if (!files.ok()) {
      ++report.failed;
      report.failures.push_back(EscapeControl(files.status().message()));
      continue;
    }
    const std::string& hash = files->content_hash;
    auto it = known.find(info.path);
    if (it == known.end()) {
      if (const FileState* from = moves.TakeOver(info.path, hash)) {
        report.moved.push_back(from->path + " -> " + info.path);
        report.plan.push_back("move " + from->path + " -> " + info.path);
      } else {
        report.plan.push_back("index " + info.path + " (new)");
      }
      ++report.indexed;
      continue;
    }
    const TakeOptions& take = settings.For(info.path);
    if (!options.force && !it->second.unreadable &&
        it->second.content_hash == hash &&
        SettingsMatch(it->second, options, take)) {
      ++report.unchanged;
      continue;
    }
    report.plan.push_back(
        "re-index " + info.path +
        (options.force                     ? " (--force)"
         : it->second.unreadable           ? " (unreadable last time)"
         : it->second.content_hash != hash ? " (content changed)"
         : it->second.descriptor_version < kDescriptorVersion
             ? " (older pose descriptors)"
         : OlderSelection(it->second.selection, SelectionName(take))
             ? " (older key-frame selection)"
         : it->second.markers != take.markers_setting
             ? " (another marker map, or the map edited)"
         : !it->second.has_motion_rows ? " (no 10 fps movement rows yet)"
                                       : " (indexed with other options)"));
    ++report.indexed;
  }
  for (const PruneStep& step : PruneSteps(
           known, scope, ignored, moves.taken_over(), options.prune, &report))
    report.plan.push_back("prune " + step.state->path + " (" + step.why + ")");
  for (const std::string& i : walk.ignored)
    report.plan.push_back("ignore " + i);
  std::vector<std::pair<std::int64_t, std::string>> takes;
  for (const auto& [path, state] : known) takes.emplace_back(state.id, path);
  for (const FileInfo& info : todo)
    if (!known.count(info.path)) takes.emplace_back(0, info.path);
  KINESPHERE_RETURN_IF_ERROR(
      ApplyManifests(options, walk.manifests, catalog, takes, &report));
  std::sort(report.plan.begin(), report.plan.end());
  return report;
}

}  // namespace kinesphere::internal
