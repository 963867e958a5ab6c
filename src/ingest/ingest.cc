#include "kinesphere/ingest.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <set>
#include <thread>
#include <unordered_map>

#include "formats/readers.h"
#include "ingest/manifests.h"
#include "ingest/walk.h"
#include "kinesphere/descriptor.h"
#include "kinesphere/keyframes.h"
#include "kinesphere/selection.h"
#include "util/content_hash.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere {
namespace fs = std::filesystem;
namespace {

struct FileInfo {
  std::string path;
  std::int64_t size = 0;
  std::int64_t mtime_ns = 0;
  std::vector<std::string> companions;  // CompanionFiles(path), found once
};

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

// A take's size and mtime cover its companion files (an AMC's ASF): the
// summed sizes and the latest mtime, so editing either one is noticed.
// A companion that cannot be stat'ed is left to the reader to report.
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

// Whether `path` (as stored) lies under one of the PATHs given: a folder's
// tree (with the real folders its symbolic links led the walk to), or the
// file itself.
class Scope {
 public:
  Scope(const std::vector<std::string>& paths,
        const std::vector<std::string>& walked_folders) {
    for (const std::string& p : paths) {
      std::error_code ec;
      const bool dir = fs::is_directory(p, ec);
      std::string n = internal::StoredPath(p);
      if (dir && (n.empty() || n.back() != '/')) n += '/';
      (dir ? dirs_ : files_).push_back(n);
    }
    dirs_.insert(dirs_.end(), walked_folders.begin(), walked_folders.end());
  }
  bool Contains(const std::string& path) const {
    for (const std::string& f : files_)
      if (path == f) return true;
    for (const std::string& d : dirs_)
      if (path.compare(0, d.size(), d) == 0) return true;
    return false;
  }

 private:
  std::vector<std::string> dirs_, files_;
};

// The takes a .kinesphereignore keeps out (WalkResult::ignored_paths).
class Ignored {
 public:
  explicit Ignored(const internal::WalkResult& walk) {
    for (const std::string& p : walk.ignored_paths)
      (!p.empty() && p.back() == '/' ? folders_ : files_).insert(p);
  }
  bool Contains(const std::string& path) const {
    if (files_.count(path)) return true;
    if (folders_.empty()) return false;
    for (std::size_t slash = path.find('/'); slash != std::string::npos;
         slash = path.find('/', slash + 1))
      if (folders_.count(path.substr(0, slash + 1))) return true;
    return false;
  }
  bool empty() const { return files_.empty() && folders_.empty(); }

 private:
  std::set<std::string> files_, folders_;
};

// A performance a run drops, and why ("file gone", "ignored").
struct PruneStep {
  const FileState* state = nullptr;
  std::string why;
};

// With `prune`: the performances under `scope` whose files are gone (and
// that no moved file took over) or that a .kinesphereignore now keeps out,
// counted in report->pruned. Without: none, and the ignored ones still in
// the catalog are counted in report->ignored_in_catalog. The one rule for
// the dry run and the run.
std::vector<PruneStep> PruneSteps(
    const std::unordered_map<std::string, FileState>& known, const Scope& scope,
    const Ignored& ignored, const std::set<std::int64_t>& taken_over,
    bool prune, IngestReport* report) {
  std::vector<PruneStep> steps;
  for (const auto& [path, state] : known) {
    if (taken_over.count(state.id) || !scope.Contains(path)) continue;
    std::error_code ec;
    const bool gone = !fs::exists(path, ec) && !ec;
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

// What one worker made of one file.
struct Outcome {
  enum Kind { kIndexed, kUnchanged, kFailed } kind = kFailed;
  FileInfo info;
  std::int64_t existing_id = 0;
  EncodedTake take;  // encoded by the worker that read it
  std::string failure;
  std::int64_t frames = 0;
};

bool SettingsMatch(const FileState& s, const IngestOptions& o) {
  if (s.hull != HullKindName(o.take.hull)) return false;
  if (s.selection != SelectionName(o.take)) return false;
  if (s.descriptor_version != kDescriptorVersion) return false;
  if (o.read.unit
          ? (s.unit_source != "user" || s.unit != UnitName(*o.read.unit))
          : s.unit_source == "user")
    return false;
  if (o.read.up ? (s.up_source != "user" || s.up != UpAxisName(*o.read.up))
                : s.up_source == "user")
    return false;
  return true;
}

class Progress {
 public:
  Progress(std::FILE* out, int total) : out_(out), total_(total) {
    start_ = std::chrono::steady_clock::now();
  }
  void Update(int done, std::int64_t frames, bool force = false) {
    if (!out_) return;
    auto now = std::chrono::steady_clock::now();
    if (!force && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double t = std::chrono::duration<double>(now - start_).count();
    const double fps = t > 0 ? frames / t : 0;
    const int width = 30;
    const int filled = total_ ? width * done / total_ : width;
    std::string bar(filled, '#');
    bar.resize(width, '.');
    char eta[32] = "--";
    if (done > 0 && done < total_)
      std::snprintf(eta, sizeof eta, "%.0fs", t / done * (total_ - done));
    else if (done == total_)
      std::snprintf(eta, sizeof eta, "0s");
    std::fprintf(out_, "\r[%s] %d/%d files  %.0f frames/s  ETA %s   ",
                 bar.c_str(), done, total_, fps, eta);
    std::fflush(out_);
  }
  void Finish() {
    if (out_) std::fprintf(out_, "\r\033[K");
  }

 private:
  std::FILE* out_;
  int total_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace

std::vector<float> KeyframePoints(const Motion& m, int frame) {
  const std::size_t P = m.point_count();
  std::vector<float> pts(3 * P);
  const double s = MetresPer(m.unit);
  const double* x = m.frame(frame);
  for (std::size_t p = 0; p < P; ++p)
    for (int a = 0; a < 3; ++a)
      pts[3 * p + a] = m.is_present(frame, p)
                           ? static_cast<float>(x[3 * p + a] * s)
                           : std::numeric_limits<float>::quiet_NaN();
  return pts;
}

namespace {

Status ReadIndexedBytes(const std::string& path, std::string* out) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    return Status::NotFound(internal::EscapeControl(path) +
                            ": the file is gone since it was indexed "
                            "(re-run kinesphere-index, with --prune to drop "
                            "it)");
  return internal::ReadFileBytes(path, out);
}

}  // namespace

Result<Motion> RereadTake(const PerformanceRecord& p) {
  std::string bytes;
  KINESPHERE_RETURN_IF_ERROR(ReadIndexedBytes(p.path, &bytes));
  ReadOptions read;
  if (p.unit_source == "user") read.unit = ParseUnit(p.unit);
  if (p.up_source == "user") read.up = ParseUpAxis(p.up);
  std::vector<CompanionFile> companions;
  for (const std::string& c : CompanionFiles(p.path, read)) {
    companions.push_back({c, {}});
    KINESPHERE_RETURN_IF_ERROR(ReadIndexedBytes(c, &companions.back().bytes));
  }
  const std::string hash = internal::ContentHash(bytes, companions);
  if (hash != p.content_hash)
    return Status::InvalidArgument(
        internal::EscapeControl(p.path) +
        ": the file has changed since it was indexed (content hash " + hash +
        ", catalog " + p.content_hash +
        "); re-run kinesphere-index to use what it holds now");
  Result<Motion> m = ReadMotionFromBuffers(p.path, bytes, companions, read);
  if (!m.ok()) return m.status();
  if (m->frame_count != p.frames)
    return Status::InvalidArgument(
        internal::EscapeControl(p.path) + ": reads as " +
        std::to_string(m->frame_count) + " frames but was indexed with " +
        std::to_string(p.frames) +
        " (an indexer of another version?); re-run kinesphere-index --force");
  return m;
}

Status FillKeyframePoints(const PerformanceRecord& p,
                          std::vector<KeyframeRecord>* keyframes) {
  if (std::none_of(keyframes->begin(), keyframes->end(),
                   [](const KeyframeRecord& k) { return k.points.empty(); }))
    return Status::Ok();
  Result<Motion> m = RereadTake(p);
  if (!m.ok()) return m.status();
  for (KeyframeRecord& k : *keyframes)
    if (k.points.empty() && k.frame >= 0 && k.frame < m->frame_count)
      k.points = KeyframePoints(*m, k.frame);
  return Status::Ok();
}

std::string SelectionName(const TakeOptions& options) {
  return options.raw ? "raw" : "default";
}

IndexedTake BuildTake(const Motion& m, const TakeOptions& options) {
  IndexedTake t;
  PerformanceRecord& p = t.performance;
  p.format = m.format;
  p.frames = m.frame_count;
  p.fps = m.fps;
  p.points = static_cast<int>(m.point_count());
  p.unit = std::string(UnitName(m.unit));
  p.unit_source = std::string(ProvenanceName(m.unit_source));
  p.up = std::string(UpAxisName(m.up));
  p.up_source = std::string(ProvenanceName(m.up_source));
  p.hull = std::string(HullKindName(options.hull));
  p.selection = SelectionName(options);
  p.warnings = m.warnings;
  p.descriptor_version = kDescriptorVersion;
  // Pose descriptors need the skeleton mapped onto the canonical body;
  // without it the take still has its key-frames.
  std::optional<SkeletonMap> map;
  if (Result<SkeletonMap> r = MapSkeleton(m.point_names); !r.ok())
    p.descriptor_note = r.status().message();
  else
    map = std::move(r).value();
  for (std::size_t i = 0; i < m.point_count(); ++i)
    t.skeleton.push_back(
        {m.point_names[i], i < m.parents.size() ? m.parents[i] : -1});
  t.curve = ComputeVolumeCurve(m, options.hull);
  p.frames_with_gaps = t.curve.frames_with_gaps;
  std::vector<Extremum> extrema = FindExtrema(t.curve.volume_l);
  SelectionOptions sel = options.selection;
  sel.raw = options.raw;
  SelectKeyframes(t.curve.volume_l, m.fps, sel, &extrema);
  for (const Extremum& e : extrema) {
    KeyframeRecord k;
    k.frame = e.frame;
    k.time_s = e.frame / m.fps;
    k.kind = e.kind;
    k.volume_l = e.value;
    k.area_m2 = t.curve.area_m2[e.frame];
    k.height_m = t.curve.height_m[e.frame];
    k.prominence_l = e.prominence;
    k.selected = e.selected;
    k.points = KeyframePoints(m, e.frame);
    if (map) {
      Result<std::vector<float>> d = FrameDescriptor(m, *map, e.frame);
      if (d.ok()) k.descriptor = std::move(d).value();
    }
    t.keyframes.push_back(std::move(k));
  }
  // Every key-frame lacked a canonical joint (markers missing there).
  if (map && !t.keyframes.empty() &&
      std::none_of(
          t.keyframes.begin(), t.keyframes.end(),
          [](const KeyframeRecord& k) { return !k.descriptor.empty(); }))
    p.descriptor_note =
        "no key-frame has every canonical joint present (markers missing)";
  return t;
}

// Reads the manifest at `path` (ReadManifest) and the hash of its bytes.
Result<Manifest> ReadManifestHashed(const std::string& path,
                                    std::string* hash) {
  const std::string shown = internal::EscapeControl(path);
  KINESPHERE_RETURN_IF_ERROR(internal::CheckRegularFile(path));
  std::string bytes;
  KINESPHERE_RETURN_IF_ERROR(internal::ReadFileBytes(path, &bytes));
  *hash = internal::HashHex(bytes);
  Manifest m =
      ParseManifest(bytes, shown, fs::path(path).parent_path().string());
  m.path = path;
  return m;
}

// The metadata stage: the manifests of this run (kinesphere.csv files the
// walk found and above the PATHs, --metadata) and those the catalog
// remembers, read while they exist, bring the metadata of `takes` in line
// (PlanMetadata's rules); with dry_run (or no catalog yet) it only counts,
// warns and plans. Unreadable manifests are warnings too. The catalog then
// remembers every manifest read, and forgets --metadata-forget's.
Status ApplyManifests(
    const IngestOptions& options, const std::vector<std::string>& walked,
    Catalog* catalog,
    const std::vector<std::pair<std::int64_t, std::string>>& takes,
    IngestReport* report) {
  std::vector<ManifestRecord> remembered;
  if (catalog) {
    Result<std::vector<ManifestRecord>> r = catalog->Manifests();
    if (!r.ok()) return r.status();
    remembered = std::move(r).value();
  }
  std::int64_t last_given = 0;
  std::map<std::string, internal::ManifestSource> by_path;
  std::map<std::string, std::string> old_hash;
  for (const ManifestRecord& r : remembered) {
    last_given = std::max(last_given, r.given);
    by_path[r.path] = {r.path, r.given, false, {}};
    old_hash[r.path] = r.content_hash;
  }
  for (const std::string& m :
       internal::FindManifests(options.paths, walked, {}))
    by_path.try_emplace(m, internal::ManifestSource{m, 0, false, {}});
  for (const std::string& g : options.metadata) {
    const std::string m = internal::ManifestPath(g);
    internal::ManifestSource& src = by_path[m];
    src.path = m;
    src.given = ++last_given;  // given now: the most recent
  }
  std::vector<std::string> forget;
  for (const std::string& f : options.metadata_forget) {
    const std::string m = internal::ManifestPath(f);
    if (!old_hash.count(m)) {
      std::string known;
      for (const ManifestRecord& r : remembered)
        known += "\n  " + internal::EscapeControl(r.path);
      report->manifest_warnings.push_back(
          "--metadata-forget " + internal::EscapeControl(f) +
          ": not a manifest the catalog remembers" +
          (known.empty() ? " (it remembers none)" : "; it remembers:" + known));
      continue;
    }
    forget.push_back(m);
    by_path.erase(m);
  }
  std::vector<internal::ManifestSource> sources;
  std::vector<ManifestRecord> remember;
  for (auto& [path, src] : by_path) {
    std::error_code ec;
    if (fs::exists(path, ec)) {
      std::string hash;
      Result<Manifest> m = ReadManifestHashed(path, &hash);
      if (m.ok()) {
        src.present = true;
        src.manifest = std::move(m).value();
        remember.push_back({path, hash, src.given, ""});
        if (auto it = old_hash.find(path);
            it != old_hash.end() && !it->second.empty() && it->second != hash)
          ++report->manifests_edited;
      } else {
        report->manifest_warnings.push_back(
            internal::EscapeControl(m.status().message()) +
            " (the manifest is not read; the values it gave are kept)");
      }
    }
    sources.push_back(std::move(src));
  }
  internal::SortByPrecedence(&sources);
  MetadataEntries current;
  if (catalog) {
    Result<MetadataEntries> c = catalog->AllMetadataEntries();
    if (!c.ok()) return c.status();
    current = std::move(c).value();
  }
  const internal::MetadataPlan plan =
      internal::PlanMetadata(sources, takes, current);
  report->manifests = static_cast<int>(remember.size());
  report->metadata_changed = static_cast<int>(plan.changes.size());
  report->takes_with_metadata = plan.takes_with_metadata;
  report->manifest_warnings.insert(report->manifest_warnings.end(),
                                   plan.warnings.begin(), plan.warnings.end());
  report->metadata_notes.insert(report->metadata_notes.end(),
                                plan.overridden.begin(), plan.overridden.end());
  if (!plan.kept_from_gone.empty()) {
    int values = 0;
    std::string which;
    for (const auto& [path, n] : plan.kept_from_gone) {
      values += n;
      which += (which.empty() ? "" : ", ") + internal::EscapeControl(path) +
               " (" + std::to_string(n) + ")";
    }
    report->values_from_gone = values;
    report->metadata_notes.push_back(
        std::to_string(values) + (values == 1 ? " value" : " values") +
        " from manifests no longer present, kept: " + which +
        "; kinesphere-index --metadata-forget FILE drops them");
  }
  for (const std::string& f : forget)
    report->metadata_notes.push_back(
        (options.dry_run ? "would forget " : "forgot ") +
        internal::EscapeControl(f) +
        (options.dry_run ? "" : " (its values are dropped)"));
  if (options.dry_run || !catalog) {
    std::map<std::int64_t, std::string> path_of(takes.begin(), takes.end());
    for (const auto& [id, keys] : plan.changes)
      report->plan.push_back("metadata " + path_of[id] + " (" +
                             std::to_string(keys.size()) + " values)");
    return Status::Ok();
  }
  return catalog->UpdateMetadata(plan.changes, remember, forget);
}

Result<IngestReport> DryRun(
    const IngestOptions& options, const std::vector<FileInfo>& todo,
    const std::unordered_map<std::string, FileState>& known,
    const internal::WalkResult& walk, const Scope& scope,
    const Ignored& ignored, Catalog* catalog, IngestReport report) {
  report.dry_run = true;
  std::unordered_multimap<std::string, const FileState*> by_hash;
  for (const auto& [path, state] : known)
    by_hash.emplace(state.content_hash, &state);
  std::set<std::int64_t> taken_over;
  for (const FileInfo& info : todo) {
    std::string bytes;
    Status st = internal::ReadFileBytes(info.path, &bytes);
    std::vector<CompanionFile> companions;
    for (const std::string& c : info.companions) {
      if (!st.ok()) break;
      companions.push_back({c, {}});
      st = internal::ReadFileBytes(c, &companions.back().bytes);
    }
    if (!st.ok()) {
      ++report.failed;
      report.failures.push_back(internal::EscapeControl(st.message()));
      continue;
    }
    const std::string hash = internal::ContentHash(bytes, companions);
    auto it = known.find(info.path);
    if (it == known.end()) {
      const FileState* from = nullptr;
      auto [lo, hi] = by_hash.equal_range(hash);
      for (auto h = lo; h != hi && !from; ++h) {
        std::error_code ec;
        if (!taken_over.count(h->second->id) &&
            !fs::exists(h->second->path, ec) && !ec)
          from = h->second;
      }
      if (from) {
        taken_over.insert(from->id);
        report.moved.push_back(from->path + " -> " + info.path);
        report.plan.push_back("move " + from->path + " -> " + info.path);
      } else {
        report.plan.push_back("index " + info.path + " (new)");
      }
      ++report.indexed;
      continue;
    }
    const bool settings = SettingsMatch(it->second, options);
    if (!options.force && !it->second.unreadable &&
        it->second.content_hash == hash && settings) {
      ++report.unchanged;
      continue;
    }
    report.plan.push_back("re-index " + info.path +
                          (options.force           ? " (--force)"
                           : it->second.unreadable ? " (unreadable last time)"
                           : it->second.content_hash != hash
                               ? " (content changed)"
                           : it->second.descriptor_version < kDescriptorVersion
                               ? " (older pose descriptors)"
                               : " (indexed with other options)"));
    ++report.indexed;
  }
  for (const PruneStep& step :
       PruneSteps(known, scope, ignored, taken_over, options.prune, &report))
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

// The warnings stored with the takes at `paths` (found unchanged, so not
// parsed), each naming its file, into report->stored_warnings.
Status AddStoredWarnings(Catalog& catalog,
                         const std::vector<std::string>& paths,
                         IngestReport* report) {
  if (paths.empty()) return Status::Ok();
  Result<std::map<std::string, std::vector<std::string>>> stored =
      catalog.StoredWarnings();
  if (!stored.ok()) return stored.status();
  std::vector<std::string> sorted = paths;
  std::sort(sorted.begin(), sorted.end());
  for (const std::string& path : sorted) {
    auto it = stored->find(path);
    if (it == stored->end()) continue;
    for (const std::string& w : it->second)
      report->stored_warnings.push_back(
          w.rfind(path, 0) == 0 ? w : internal::EscapeControl(path) + ": " + w);
  }
  return Status::Ok();
}

// A run with manifests (--metadata, --metadata-forget) and no PATH: only
// the metadata stage, over the whole catalog, which must exist.
Result<IngestReport> MetadataOnly(const IngestOptions& options,
                                  std::chrono::steady_clock::time_point start) {
  Result<std::unique_ptr<Catalog>> c =
      Catalog::Open(options.db_path, /*create=*/false);
  if (!c.ok()) return c.status();
  if (!options.dry_run) {
    c->reset();
    c = Catalog::Open(options.db_path, /*create=*/true);
    if (!c.ok()) return c.status();
  }
  IngestReport report;
  report.dry_run = options.dry_run;
  report.metadata_only = true;
  Result<std::vector<FileState>> states = (*c)->FileStates();
  if (!states.ok()) return states.status();
  std::vector<std::pair<std::int64_t, std::string>> takes;
  for (const FileState& s : *states) takes.emplace_back(s.id, s.path);
  KINESPHERE_RETURN_IF_ERROR(
      ApplyManifests(options, {}, c->get(), takes, &report));
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return report;
}

Result<IngestReport> Ingest(const IngestOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.paths.empty() && options.metadata.empty() &&
      options.metadata_forget.empty())
    return Status::InvalidArgument(
        "no PATH given: name the files or folders "
        "to index");
  if (options.paths.empty()) return MetadataOnly(options, start);
  internal::WalkResult walk;
  KINESPHERE_RETURN_IF_ERROR(internal::Walk(options.paths, &walk));
  const Scope scope(options.paths, walk.folders);
  const Ignored ignored(walk);
  // A dry run only reads the catalog, and an absent one is empty.
  std::unique_ptr<Catalog> opened;
  std::error_code db_ec;
  if (!options.dry_run || fs::exists(options.db_path, db_ec)) {
    Result<std::unique_ptr<Catalog>> c =
        Catalog::Open(options.db_path, !options.dry_run);
    if (!c.ok()) return c.status();
    opened = std::move(c).value();
  }
  std::unordered_map<std::string, FileState> known;
  if (opened) {
    Result<std::vector<FileState>> states = opened->FileStates();
    if (!states.ok()) return states.status();
    for (FileState& s : *states) known.emplace(s.path, std::move(s));
  }
  // Moves: a new path whose content is a known performance's whose file is
  // gone takes over its id. Each gone performance is taken over once.
  std::unordered_multimap<std::string, const FileState*> by_hash;
  for (const auto& [path, state] : known)
    by_hash.emplace(state.content_hash, &state);
  std::set<std::int64_t> taken_over;
  auto moved_from = [&](const std::string& path,
                        const std::string& hash) -> const FileState* {
    if (known.count(path)) return nullptr;
    auto [lo, hi] = by_hash.equal_range(hash);
    for (auto it = lo; it != hi; ++it) {
      std::error_code ec;
      const FileState* s = it->second;
      if (!taken_over.count(s->id) && !fs::exists(s->path, ec) && !ec) return s;
    }
    return nullptr;
  };

  IngestReport report;
  // A named PATH that failed counts as a file, and as failed.
  report.files = static_cast<int>(walk.files.size() + walk.failures.size());
  report.failed = static_cast<int>(walk.failures.size());
  report.failures = walk.failures;
  report.skipped = walk.skipped;
  report.ignored = walk.ignored;

  // Files whose size and mtime match (and settings) are skipped unread.
  std::vector<FileInfo> todo;
  // The files not parsed because unchanged: their stored warnings are the
  // report's (stored_warnings).
  std::vector<std::string> unchanged_paths;
  for (const std::string& f : walk.files) {
    FileInfo info;
    Status st = StatFile(f, options.read, &info);
    if (!st.ok()) {
      ++report.failed;
      report.failures.push_back(st.message());
      continue;
    }
    auto it = known.find(f);
    if (!options.force && it != known.end() && !it->second.unreadable &&
        it->second.size == info.size && it->second.mtime_ns == info.mtime_ns &&
        SettingsMatch(it->second, options)) {
      ++report.unchanged;
      unchanged_paths.push_back(f);
      continue;
    }
    todo.push_back(std::move(info));
  }
  if (options.dry_run)
    return DryRun(options, todo, known, walk, scope, ignored, opened.get(),
                  std::move(report));
  Catalog& catalog = *opened;
  catalog.CheckpointInBackground();

  int jobs = options.jobs > 0
                 ? options.jobs
                 : static_cast<int>(std::thread::hardware_concurrency());
  jobs =
      std::max(1, std::min<int>(jobs, std::max<std::size_t>(1, todo.size())));
  std::atomic<std::size_t> next{0};
  // What one file makes; `o` is filled in (kind kFailed and `failure` when
  // it fails).
  auto process = [&](Outcome& o) {
    std::string bytes;
    Status st = internal::ReadFileBytes(o.info.path, &bytes);
    if (!st.ok()) {
      o.failure = internal::EscapeControl(st.message());
      return;
    }
    // The hash covers the companion files' bytes too (an AMC's ASF),
    // which the reader then takes as they are.
    o.info.size = static_cast<std::int64_t>(bytes.size());
    std::vector<CompanionFile> companions;
    for (const std::string& c : o.info.companions) {
      companions.push_back({c, {}});
      st = internal::ReadFileBytes(c, &companions.back().bytes);
      if (!st.ok()) break;
      o.info.size += static_cast<std::int64_t>(companions.back().bytes.size());
    }
    if (!st.ok()) {
      o.failure = internal::EscapeControl(st.message());
      return;
    }
    const std::string hash = internal::ContentHash(bytes, companions);
    auto it = known.find(o.info.path);
    if (it != known.end()) o.existing_id = it->second.id;
    if (!options.force && it != known.end() && !it->second.unreadable &&
        it->second.content_hash == hash && SettingsMatch(it->second, options)) {
      o.kind = Outcome::kUnchanged;
      return;
    }
    Result<Motion> m =
        ReadMotionFromBuffers(o.info.path, bytes, companions, options.read);
    if (!m.ok()) {
      o.failure = m.status().message();
      return;
    }
    std::string().swap(bytes);
    std::vector<CompanionFile>().swap(companions);
    IndexedTake take = BuildTake(*m, options.take);
    PerformanceRecord& p = take.performance;
    p.path = o.info.path;
    p.size = o.info.size;
    p.mtime_ns = o.info.mtime_ns;
    p.content_hash = hash;
    o.frames = m->frame_count;
    Result<EncodedTake> encoded = Catalog::Encode(std::move(take));
    if (!encoded.ok()) {
      o.failure = encoded.status().message();
      return;
    }
    o.take = std::move(encoded).value();
    o.kind = Outcome::kIndexed;
  };
  // Writing. There is no writer thread: a worker that finishes a file
  // adds its outcome to `pending` and, when a batch is ready and no other
  // worker is writing, writes what is pending itself (Catalog::PutBatch,
  // one transaction: per take, a commit, the ids file and preparing the
  // statements cost as much as its rows), then reads on. So -jN runs N
  // threads, each reading, indexing or writing, and no more threads than
  // cores compete by default; -j1 does everything on one thread.
  //  - A batch is ready when it holds kBatchTakes takes or kBatchFrames
  //    frames, when its oldest waited kBatchWait, or once every file has
  //    been handed out (then the last takes are written as they come, and
  //    little is left to write when the last worker ends).
  //  - Outcomes are written in the order they were added, and a batch is
  //    written before any other kind of outcome (a failure's Remove, a
  //    Touch): the catalog changes in the files' order of completion, and
  //    a crash loses at most one batch (never half a take).
  //  - With kMaxPending outcomes waiting, a worker waits for its turn to
  //    write instead of reading on, so memory stays bounded when writing is
  //    slower than reading.
  constexpr std::size_t kBatchTakes = 64;
  constexpr std::int64_t kBatchFrames = 1 << 20;
  constexpr auto kBatchWait = std::chrono::milliseconds(250);
  constexpr std::size_t kMaxPending = 4 * kBatchTakes;
  std::mutex pending_mu;  // guards the three below
  std::deque<Outcome> pending;
  std::int64_t pending_frames = 0;
  std::chrono::steady_clock::time_point oldest;
  // Held while writing; guards everything the writing changes (the report,
  // the catalog, taken_over, the batch, progress).
  std::mutex write_mu;
  Progress progress(options.progress, static_cast<int>(todo.size()));
  int done = 0;
  Status fatal;
  std::atomic<bool> stop{false};  // after a database error: no more files
  std::vector<Outcome> batch;
  std::int64_t batch_frames = 0;
  const auto flush = [&] {
    if (batch.empty()) return;
    std::vector<const EncodedTake*> takes;
    for (const Outcome& b : batch) takes.push_back(&b.take);
    Result<std::vector<std::int64_t>> ids = catalog.PutBatch(takes);
    if (!ids.ok()) {
      fatal = ids.status();
    } else {
      for (Outcome& b : batch) {
        ++report.indexed;
        if (auto it = known.find(b.info.path);
            it != known.end() &&
            it->second.descriptor_version < kDescriptorVersion)
          ++report.descriptors_upgraded;
        report.frames += b.frames;
        report.bytes += b.info.size;
        for (const std::string& w : b.take.take.performance.warnings)
          report.warnings.push_back(
              w.rfind(b.info.path, 0) == 0 ? w : b.info.path + ": " + w);
      }
    }
    batch.clear();
    batch_frames = 0;
  };
  // One outcome, in order.
  const auto write_one = [&](Outcome& o) {
    ++done;
    if (!fatal.ok()) return;  // drain the workers after a database error
    if (o.kind != Outcome::kIndexed) flush();
    if (!fatal.ok()) return;
    switch (o.kind) {
      case Outcome::kFailed:
        ++report.failed;
        // The catalog must not keep describing content the file no longer
        // has, nor lose what a person gave the take: a file that was
        // indexed and now fails keeps its id and metadata, marked
        // unreadable, without its key-frames.
        if (o.existing_id != 0) {
          Status st = catalog.MarkUnreadable(o.existing_id, o.failure);
          if (!st.ok()) fatal = st;
          ++report.unreadable;
          o.failure +=
              " (performance " + std::to_string(o.existing_id) +
              " keeps its id and metadata, marked unreadable; its key-frames "
              "are not searched until the file reads again)";
        }
        report.failures.push_back(o.failure);
        break;
      case Outcome::kUnchanged: {
        Status st = catalog.Touch(o.existing_id, o.info.size, o.info.mtime_ns);
        if (!st.ok()) fatal = st;
        ++report.unchanged;
        unchanged_paths.push_back(o.info.path);
        break;
      }
      case Outcome::kIndexed: {
        if (const FileState* from =
                moved_from(o.info.path, o.take.take.performance.content_hash)) {
          o.take.take.moved_from_id = from->id;
          taken_over.insert(from->id);
          report.moved.push_back(from->path + " -> " + o.info.path);
        }
        batch_frames += o.frames;
        batch.push_back(std::move(o));
        if (batch.size() >= kBatchTakes || batch_frames >= kBatchFrames)
          flush();
        break;
      }
    }
  };
  // pending_mu held.
  const auto ready = [&](bool all) {
    return !pending.empty() &&
           (all || pending.size() >= kBatchTakes ||
            pending_frames >= kBatchFrames || next.load() >= todo.size() ||
            std::chrono::steady_clock::now() - oldest >= kBatchWait);
  };
  // Writes what is pending for as long as it is ready (all of it with
  // `all`). write_mu held. Lets no exception out: one here ends the run
  // with a message instead of an abort.
  const auto write_pending = [&](bool all) {
    for (;;) {
      std::deque<Outcome> mine;
      {
        std::lock_guard<std::mutex> l(pending_mu);
        if (!ready(all)) return;
        mine.swap(pending);
        pending_frames = 0;
      }
      std::string writing;  // for the message, should writing throw
      try {
        for (Outcome& o : mine) {
          writing = o.info.path;
          write_one(o);
        }
        writing.clear();
        if (fatal.ok()) flush();
      } catch (const std::exception& e) {
        fatal = Status::IOError(
            (writing.empty() ? "" : internal::EscapeControl(writing) + ": ") +
            "internal error while writing to the catalog: " + e.what());
        batch.clear();
      }
      if (!fatal.ok()) stop = true;
      progress.Update(done, report.frames);
    }
  };
  auto worker = [&]() {
    while (!stop) {
      const std::size_t i = next++;
      if (i >= todo.size()) break;
      Outcome o;
      // No exception leaves a worker: a file that fails in any way,
      // running out of memory included, fails alone.
      try {
        o.info = todo[i];
        process(o);
      } catch (const std::bad_alloc&) {
        o = Outcome();
        o.failure = internal::EscapeControl(todo[i].path) +
                    ": out of memory while reading or indexing it; the "
                    "other files are indexed";
      } catch (const std::exception& e) {
        o = Outcome();
        o.failure = internal::EscapeControl(todo[i].path) +
                    ": internal error while indexing it: " +
                    internal::EscapeControl(e.what());
      } catch (...) {
        o = Outcome();
        o.failure = internal::EscapeControl(todo[i].path) +
                    ": internal error while indexing it";
      }
      if (o.info.path.empty()) {  // an exception reset it
        o.info = todo[i];
        auto it = known.find(o.info.path);
        if (it != known.end()) o.existing_id = it->second.id;
      }
      bool may_write, must_write;
      {
        std::lock_guard<std::mutex> l(pending_mu);
        if (pending.empty()) oldest = std::chrono::steady_clock::now();
        pending_frames += o.frames;
        pending.push_back(std::move(o));
        may_write = ready(false);
        must_write = pending.size() >= kMaxPending;
      }
      if (!may_write) continue;
      std::unique_lock<std::mutex> w(write_mu, std::defer_lock);
      if (must_write)
        w.lock();
      else if (!w.try_lock())
        continue;  // the worker writing now writes this one too, or the next
      write_pending(false);
    }
    // Nothing more to read: what is pending is written now, by this worker
    // or (writing is under way) by the one writing.
    std::lock_guard<std::mutex> w(write_mu);
    write_pending(true);
  };
  {
    std::vector<std::thread> threads;
    for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
    worker();  // this thread is one of the jobs
    for (auto& t : threads) t.join();
  }
  progress.Finish();
  if (!fatal.ok()) return fatal;

  for (const PruneStep& step :
       PruneSteps(known, scope, ignored, taken_over, options.prune, &report))
    KINESPHERE_RETURN_IF_ERROR(catalog.Remove(step.state->id));
  {
    Result<std::vector<FileState>> states = catalog.FileStates();
    if (!states.ok()) return states.status();
    std::vector<std::pair<std::int64_t, std::string>> takes;
    for (const FileState& s : *states) takes.emplace_back(s.id, s.path);
    KINESPHERE_RETURN_IF_ERROR(
        ApplyManifests(options, walk.manifests, &catalog, takes, &report));
  }
  KINESPHERE_RETURN_IF_ERROR(
      AddStoredWarnings(catalog, unchanged_paths, &report));
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return report;
}

namespace {

// "1 take", "2 takes".
std::string Count(std::int64_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

// "; metadata from 2 manifests (1 edited): 3 takes described, 1 changed"
// and what goes with it.
std::string MetadataPart(const IngestReport& r) {
  std::string s;
  if (r.manifests > 0) {
    s += "; metadata from " + Count(r.manifests, "manifest", "manifests");
    if (r.manifests_edited > 0)
      s += " (" + std::to_string(r.manifests_edited) + " edited)";
    s += ": " + Count(r.takes_with_metadata, "take", "takes") + " described, " +
         std::to_string(r.metadata_changed) +
         (r.dry_run ? " would change" : " changed");
  }
  if (!r.manifest_warnings.empty())
    s += " (" +
         Count(static_cast<std::int64_t>(r.manifest_warnings.size()),
               "manifest warning", "manifest warnings") +
         ")";
  if (r.values_from_gone > 0)
    s += "; " + Count(r.values_from_gone, "value", "values") +
         " from manifests no longer present kept (--metadata-forget FILE "
         "drops them)";
  return s;
}

}  // namespace

std::string SummaryLine(const IngestReport& r) {
  std::string walk;
  if (!r.skipped.empty())
    walk += "; skipped " + std::to_string(r.skipped.size()) + " (named above)";
  if (!r.ignored.empty())
    walk += "; ignored " + std::to_string(r.ignored.size()) +
            " by .kinesphereignore";
  if (r.ignored_in_catalog > 0)
    walk += "; " + Count(r.ignored_in_catalog, "take", "takes") +
            " in the catalog now ignored (--prune drops them)";
  if (r.metadata_only) {
    // MetadataPart without its leading "; ", or what stands for it.
    std::string m = MetadataPart(r);
    m = r.manifests > 0 ? m.substr(2) : "no manifest read" + m;
    return (r.dry_run ? "dry run: " : "") + m +
           (r.dry_run ? "; nothing was changed" : "");
  }
  if (r.dry_run) {
    std::string s =
        "dry run: would index or re-index " + std::to_string(r.indexed) + " (" +
        std::to_string(r.moved.size()) + " of them moved), prune " +
        std::to_string(r.pruned) + "; unchanged " +
        std::to_string(r.unchanged) + ", failed " + std::to_string(r.failed);
    return s + walk + MetadataPart(r) + "; nothing was changed";
  }
  char buf[256];
  const double mb = r.bytes / 1e6;
  std::snprintf(buf, sizeof buf,
                "indexed %d, unchanged %d, failed %d, pruned %d: %lld %s, "
                "%.1f MB in %.2f s (%.0f frames/s, %.1f MB/s)",
                r.indexed, r.unchanged, r.failed, r.pruned,
                static_cast<long long>(r.frames),
                r.frames == 1 ? "frame" : "frames", mb, r.seconds,
                r.seconds > 0 ? r.frames / r.seconds : 0.0,
                r.seconds > 0 ? mb / r.seconds : 0.0);
  std::string s = buf;
  if (r.unreadable > 0)
    s += "; " + std::to_string(r.unreadable) +
         (r.unreadable == 1 ? " take that no longer reads is"
                            : " takes that no longer read are") +
         " kept, marked unreadable (kinesphere-query list --unreadable)";
  s += MetadataPart(r);
  if (r.descriptors_upgraded > 0)
    s += "; " + std::to_string(r.descriptors_upgraded) +
         " re-indexed for pose descriptor version " +
         std::to_string(kDescriptorVersion);
  if (!r.moved.empty()) {
    s += "; " + std::to_string(r.moved.size()) + " moved, keeping " +
         (r.moved.size() == 1 ? "its id (" : "their ids (");
    for (std::size_t i = 0; i < r.moved.size() && i < 3; ++i)
      s += (i ? ", " : "") + r.moved[i];
    s += r.moved.size() > 3 ? ", ...)" : ")";
  }
  s += walk;
  const std::size_t warnings = r.warnings.size() + r.stored_warnings.size();
  if (warnings > 0) {
    s += "; " +
         Count(static_cast<std::int64_t>(warnings), "warning", "warnings");
    if (!r.stored_warnings.empty())
      s += " (" + std::to_string(r.stored_warnings.size()) +
           " stored from earlier runs; -v prints them all)";
    else
      s += " (-v prints them)";
  }
  if (r.files > 0 && r.unchanged == r.files)
    s += r.metadata_changed == 0 && r.pruned == 0
             ? "; nothing changed, nothing parsed"
             : "; no motion file changed, nothing parsed";
  if (r.files == 0)
    s += "; no motion files (.bvh, .c3d, .trc, .amc) under the given paths";
  return s;
}

Result<std::vector<std::string>> RemovePerformances(
    const std::string& db_path, const std::vector<std::string>& specs,
    bool dry_run) {
  if (specs.empty())
    return Status::InvalidArgument("--remove needs the performances to remove");
  Result<std::unique_ptr<Catalog>> c = Catalog::Open(db_path, false);
  if (!c.ok()) return c.status();
  std::vector<PerformanceRecord> found;
  for (const std::string& spec : specs) {
    Result<PerformanceRecord> p =
        (*c)->FindOne(spec, Catalog::NameMatch::kWholeComponents);
    if (!p.ok()) {
      if (p.status().code() != Status::Code::kNotFound) return p.status();
      // Part of a name names nothing here; say what it would have.
      Result<std::vector<PerformanceRecord>> loose = (*c)->Find(spec);
      std::string msg = "no performance is named '" +
                        internal::EscapeControl(spec) +
                        "' (an id, a path, or a whole file name or trailing "
                        "path components such as noh/take.bvh)";
      if (loose.ok() && !loose->empty()) {
        msg += "; '" + internal::EscapeControl(spec) +
               "' is only part of the name of:";
        for (std::size_t i = 0; i < loose->size() && i < 10; ++i)
          msg += "\n  " + std::to_string((*loose)[i].id) + "  " +
                 internal::EscapeControl((*loose)[i].path);
        if (loose->size() > 10)
          msg += "\n  ... and " + std::to_string(loose->size() - 10) + " more";
      } else {
        msg += "; kinesphere-query list shows them";
      }
      return Status::NotFound(msg + "\nNothing was removed.");
    }
    found.push_back(std::move(p).value());
  }
  std::vector<std::string> removed;
  std::set<std::int64_t> done;
  std::vector<std::int64_t> ids;
  for (const PerformanceRecord& p : found) {
    if (!done.insert(p.id).second) continue;
    ids.push_back(p.id);
    removed.push_back(std::to_string(p.id) + " " +
                      internal::EscapeControl(p.path));
  }
  c->reset();
  if (dry_run) return removed;
  // Writable now that every spec resolved.
  Result<std::unique_ptr<Catalog>> w = Catalog::Open(db_path, true);
  if (!w.ok()) return w.status();
  for (std::int64_t id : ids) KINESPHERE_RETURN_IF_ERROR((*w)->Remove(id));
  return removed;
}

}  // namespace kinesphere
