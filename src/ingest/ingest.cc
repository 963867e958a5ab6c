#include "kinesphere/ingest.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <new>
#include <set>
#include <thread>

#include "ingest/batch_writer.h"
#include "ingest/manifests.h"
#include "ingest/plan.h"
#include "ingest/walk.h"
#include "kinesphere/descriptor.h"
#include "util/text_util.h"

namespace kinesphere {
namespace fs = std::filesystem;
using internal::ApplyManifests;
using internal::BatchWriter;
using internal::DryRun;
using internal::EscapeControl;
using internal::FileInfo;
using internal::FilePlan;
using internal::Ignored;
using internal::KnownStates;
using internal::Moves;
using internal::Outcome;
using internal::PlanFiles;
using internal::PruneStep;
using internal::PruneSteps;
using internal::Scope;
using internal::SettingsMatch;
using internal::Walk;
using internal::WalkResult;

namespace {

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

// What one file makes: `o.info` in, the rest filled in (kind kFailed and
// `failure` when it fails). Throws only what the reader or the allocator
// throws (the worker catches it).
void ProcessFile(const IngestOptions& options, const KnownStates& known,
                 Outcome& o) {
  // The hash covers the companion files' bytes too (an AMC's ASF), which
  // the reader then takes as they are.
  Result<TakeFiles> files = ReadTakeFiles(o.info.path, o.info.companions);
  if (!files.ok()) {
    o.failure = EscapeControl(files.status().message());
    return;
  }
  o.info.size = files->size;
  const std::string hash = files->content_hash;
  auto it = known.find(o.info.path);
  if (it != known.end()) o.existing_id = it->second.id;
  if (!options.force && it != known.end() && !it->second.unreadable &&
      it->second.content_hash == hash && SettingsMatch(it->second, options)) {
    o.kind = Outcome::kUnchanged;
    return;
  }
  Result<Motion> m = ReadMotionFromBuffers(o.info.path, files->bytes,
                                           files->companions, options.read);
  if (!m.ok()) {
    o.failure = m.status().message();
    return;
  }
  files = TakeFiles();  // the bytes are the take now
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
}

// ProcessFile, letting no exception out: a file that fails in any way,
// running out of memory included, fails alone.
Outcome ProcessSafely(const IngestOptions& options, const KnownStates& known,
                      const FileInfo& info) {
  Outcome o;
  try {
    o.info = info;
    ProcessFile(options, known, o);
    return o;
  } catch (const std::bad_alloc&) {
    o = Outcome();
    o.failure = EscapeControl(info.path) +
                ": out of memory while reading or indexing it; the other "
                "files are indexed";
  } catch (const std::exception& e) {
    o = Outcome();
    o.failure =
        EscapeControl(info.path) +
        ": internal error while indexing it: " + EscapeControl(e.what());
  } catch (...) {
    o = Outcome();
    o.failure = EscapeControl(info.path) + ": internal error while indexing it";
  }
  o.info = info;
  if (auto it = known.find(info.path); it != known.end())
    o.existing_id = it->second.id;
  return o;
}

// Reads and indexes `todo` on `jobs` threads (this one among them), each
// writing in turn (BatchWriter).
Status IndexFiles(const IngestOptions& options, const KnownStates& known,
                  const std::vector<FileInfo>& todo, Catalog& catalog,
                  Moves& moves, IngestReport* report,
                  std::vector<std::string>* unchanged) {
  int jobs = options.jobs > 0
                 ? options.jobs
                 : static_cast<int>(std::thread::hardware_concurrency());
  jobs =
      std::max(1, std::min<int>(jobs, std::max<std::size_t>(1, todo.size())));
  std::atomic<std::size_t> next{0};
  BatchWriter writer(
      catalog, known, moves, report, unchanged, todo.size(),
      [&] { return next.load() >= todo.size(); }, options.progress);
  auto worker = [&]() {
    while (!writer.stopped()) {
      const std::size_t i = next++;
      if (i >= todo.size()) break;
      writer.Add(ProcessSafely(options, known, todo[i]));
    }
    writer.Drain();
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();  // this thread is one of the jobs
  for (auto& t : threads) t.join();
  return writer.fatal();
}

// The catalog a run uses: writable, or (a dry run) read-only, or none
// (a dry run before there is a catalog).
Result<std::unique_ptr<Catalog>> OpenFor(const IngestOptions& options) {
  std::error_code ec;
  if (options.dry_run && !fs::exists(options.db_path, ec))
    return std::unique_ptr<Catalog>();
  return Catalog::Open(options.db_path, !options.dry_run);
}

}  // namespace

Result<IngestReport> Ingest(const IngestOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.paths.empty() && options.metadata.empty() &&
      options.metadata_forget.empty())
    return Status::InvalidArgument(
        "no PATH given: name the files or folders to index");
  if (options.paths.empty()) return MetadataOnly(options, start);
  // 1. Walk.
  WalkResult walk;
  KINESPHERE_RETURN_IF_ERROR(Walk(options.paths, &walk));
  const Scope scope(options.paths, walk.folders);
  const Ignored ignored(walk);
  Result<std::unique_ptr<Catalog>> opened = OpenFor(options);
  if (!opened.ok()) return opened.status();
  KnownStates known;
  if (*opened) {
    Result<std::vector<FileState>> states = (*opened)->FileStates();
    if (!states.ok()) return states.status();
    for (FileState& s : *states) known.emplace(s.path, std::move(s));
  }
  IngestReport report;
  // A named PATH that failed counts as a file, and as failed.
  report.files = static_cast<int>(walk.files.size() + walk.failures.size());
  report.failed = static_cast<int>(walk.failures.size());
  report.failures = walk.failures;
  report.skipped = walk.skipped;
  report.ignored = walk.ignored;
  // 2. Plan: files whose size and mtime match (and settings) are skipped
  // unread; a dry run says what the rest would do.
  FilePlan plan = PlanFiles(walk.files, known, options, &report);
  if (options.dry_run)
    return DryRun(options, plan.todo, known, walk, scope, ignored,
                  opened->get(), std::move(report));
  Catalog& catalog = **opened;
  catalog.CheckpointInBackground();
  // 3. Read, index and write.
  Moves moves(known);
  if (Status st = IndexFiles(options, known, plan.todo, catalog, moves, &report,
                             &plan.unchanged);
      !st.ok()) {
    report.stopped = st.message();
    report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    return report;
  }
  // 4. Prune, then metadata, over the catalog as it is now.
  for (const PruneStep& step : PruneSteps(
           known, scope, ignored, moves.taken_over(), options.prune, &report))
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
      AddStoredWarnings(catalog, plan.unchanged, &report));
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
         Count(static_cast<std::int64_t>(r.manifest_warnings.size()) +
                   r.manifest_warnings_not_listed,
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
  if (!r.stopped.empty())
    s = "stopped early by a catalog error (above), after " + s +
        "; the other files were not indexed, nothing was pruned and no "
        "manifest was applied: free what the error names and run again";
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
  if (r.selections_upgraded > 0)
    s += "; " + std::to_string(r.selections_upgraded) +
         " re-indexed for the key-frame selection that covers every "
         "movement and leaves glitches and volume spikes out (" +
         (r.selections_upgraded == 1 ? "its" : "their") +
         " key-frames were selected by an older one)";
  if (r.motion_rows_added > 0)
    s += "; " + std::to_string(r.motion_rows_added) +
         " re-indexed to add their 10 fps movement rows (catalog schema 9)";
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
