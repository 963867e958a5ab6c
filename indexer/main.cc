// kinesphere-index: index motion files into a Kinesphere catalog.
//
// Exit codes: 0 every file indexed (or unchanged), 1 some files failed (the
// others are indexed), 2 usage or database error (nothing done).
#include <malloc.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "cli/cli_errors.h"
#include "kinesphere/ingest.h"
#include "kinesphere/version.h"

namespace {

// The progress bar on a terminal: files, frames/s and ETA, redrawn at most
// every 100 ms, and cleared at the end.
class ProgressBar {
 public:
  explicit ProgressBar(std::FILE* out) : out_(out) {}
  void Update(int done, int total, std::int64_t frames) {
    const auto now = std::chrono::steady_clock::now();
    if (done < total && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double t = std::chrono::duration<double>(now - start_).count();
    const double fps = t > 0 ? frames / t : 0;
    const int width = 30;
    const int filled = total ? width * done / total : width;
    std::string bar(filled, '#');
    bar.resize(width, '.');
    char eta[32] = "--";
    if (done > 0 && done < total)
      std::snprintf(eta, sizeof eta, "%.0fs", t / done * (total - done));
    else if (done == total)
      std::snprintf(eta, sizeof eta, "0s");
    std::fprintf(out_, "\r[%s] %d/%d files  %.0f frames/s  ETA %s   ",
                 bar.c_str(), done, total, fps, eta);
    std::fflush(out_);
    drawn_ = true;
  }
  ~ProgressBar() {
    if (drawn_) std::fprintf(out_, "\r\033[K");
  }

 private:
  std::FILE* out_;
  const std::chrono::steady_clock::time_point start_ =
      std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_;
  bool drawn_ = false;
};

// What the command line asks, besides the IngestOptions it fills.
struct Args {
  kinesphere::IngestOptions ingest;
  std::string unit, up, hull = "prism", markers;
  bool verbose = false;
  std::vector<std::string> remove;
  CLI::Option* remove_opt = nullptr;  // given: a removal, not a run
};

// The program's description, examples and exit statuses (--help).
void Describe(CLI::App& app) {
  app.description(
      "Index the motion files of a dance archive into a Kinesphere catalog.\n"
      "For every take it computes the kinesphere volume of each frame (floor "
      "convex hull area x body height, in litres), finds the frames where the "
      "volume has a local maximum or minimum (the characteristic frames), and "
      "stores them with the body points in an SQLite database.\n\n"
      "Files are found by extension, case-insensitively, in the given folders "
      "recursively: .bvh, .c3d, .trc, and .amc (with the ASF skeleton beside "
      "it: <name>.asf, <subject>.asf, or the folder's only .asf). Re-running "
      "skips files whose size and mtime are unchanged, and files whose "
      "content hash is unchanged.");

  app.footer(
      "Examples:\n"
      "  kinesphere-index --db archive.db ~/dance-archive\n"
      "  kinesphere-index --db archive.db --prune ~/dance-archive   # drop "
      "deleted takes\n"
      "  kinesphere-index --unit m --up z take.bvh\n"
      "  kinesphere-index --db archive.db --prune --dry-run ~/dance-archive\n"
      "  kinesphere-index --db archive.db --remove 12 hagoromo_old.bvh\n"
      "  kinesphere-index --db archive.db --metadata notes.csv ~/archive\n"
      "  kinesphere-index --db archive.db --metadata archive_v2.csv   # "
      "apply a newer export\n\n"
      "Metadata: a kinesphere.csv in a folder (or --metadata FILE) describes "
      "its takes, e.g.\n"
      "  path,performer,piece,style,tags\n"
      "  noh/*.bvh,,,Noh,\n"
      "  noh/hagoromo_1.bvh,Kanze,Hagoromo,,solo;mask\n"
      "Paths are relative to the manifest (or absolute); a folder or a glob "
      "(* ? ** [..]) names many takes, and later rows override earlier ones. "
      "Every manifest read is remembered and read again on every run while "
      "it exists; where two give a take's value, the deeper folder's wins, "
      "a --metadata file wins over the folders', and the one given last "
      "wins among --metadata files (each value not applied is named once, "
      "with why). The values of a manifest that is gone are kept and "
      "reported until --metadata-forget FILE. Bad rows are warnings naming "
      "the line. kinesphere-query list --where style=Noh --tag solo filters "
      "by it.\n\n"
      "Keeping takes out: a .kinesphereignore in a folder lists names and "
      "globs to leave out, as .gitignore does (calibration.bvh, raw/, "
      "sessions/*/warmup.c3d, !keep.bvh).\n\n"
      "Exit status: 0 all indexed, 1 some files or PATHs failed (listed on "
      "stderr as path:line:col: reason; the others are indexed), 2 usage or "
      "database error. Nothing is skipped silently: entries of a folder "
      "named like motion files that are not regular files (FIFOs, devices, "
      "dangling links), links to folders already walked and link loops are "
      "named on stderr as skipped. A take that was indexed and no longer "
      "reads keeps its id and metadata, marked unreadable.");
}

// The options, into `a`.
void AddOptions(CLI::App& app, Args* a) {
  app.set_version_flag(
      "--version", "kinesphere-index " + std::string(kinesphere::Version()));
  app.add_option("PATH", a->ingest.paths, "motion files and folders to index");
  app.add_option("--db", a->ingest.db_path,
                 "catalog database file, created if absent (default: "
                 "$KINESPHERE_DB, else kinesphere.db)")
      ->envname("KINESPHERE_DB");
  app.add_option("-j,--jobs", a->ingest.jobs,
                 "threads, each reading, indexing or writing to the catalog in "
                 "turn; -j1 does all on one thread (default: all cores)")
      ->check(kinesphere::cli::WholeNumber(0, 4096));
  app.add_option("--unit", a->unit,
                 "length unit of the files, overriding what is stated or "
                 "inferred from the performer's height: mm, cm, m, in, cmu "
                 "(CMU's 1/0.45 inch)")
      ->check(CLI::IsMember({"mm", "cm", "m", "in", "cmu"}));
  app.add_option("--up", a->up,
                 "up axis (y, z or x), overriding the format's convention and "
                 "the inference")
      ->check(CLI::IsMember({"y", "z", "x"}));
  app.add_option("--asf", a->ingest.read.asf_path,
                 "ASF skeleton for every .amc file (default: the one beside "
                 "each)")
      ->check(kinesphere::cli::ExistingFile());
  app.add_option("--hull", a->hull,
                 "volume: prism = floor hull area x height (the paper), 3d = "
                 "3-D convex hull")
      ->check(CLI::IsMember({"prism", "3d"}))
      ->capture_default_str();
  app.add_option("--markers", a->markers,
                 "a marker map (CSV: label,joint[,weight]; joint a canonical "
                 "joint: pelvis, chest, neck, head, l_shoulder, l_elbow, "
                 "l_wrist, r_shoulder, r_elbow, r_wrist, l_hip, l_knee, "
                 "l_ankle, l_toe, r_hip, r_knee, r_ankle, r_toe) for the "
                 "marker takes (C3D, TRC) instead of the built-in marker "
                 "rules; editing it re-indexes the takes")
      ->check(kinesphere::cli::ExistingFile());
  app.add_flag("--raw", a->ingest.take.raw,
               "keep every raw volume extremum as a key-frame (the paper "
               "exactly)");
  app.add_option("--metadata", a->ingest.metadata,
                 "a manifest (CSV with a header: path, then any columns such "
                 "as performer, piece, choreographer, date, style, tags, "
                 "notes) to read after the kinesphere.csv files found in and "
                 "above the folders; it wins where both give a value, and "
                 "the one given last wins among --metadata files. The "
                 "catalog remembers it and reads it again on every run while "
                 "it exists (edit it and re-run: the new values apply). "
                 "Repeatable; without PATHs, only the manifests are applied")
      ->check(kinesphere::cli::ExistingFile())
      ->allow_extra_args(false);  // one FILE per --metadata: PATHs follow
  app.add_option("--metadata-forget", a->ingest.metadata_forget,
                 "stop reading this remembered manifest and drop the values "
                 "it gave (those another manifest gives stay); for a "
                 "manifest deleted or replaced, whose values are otherwise "
                 "kept. Repeatable")
      ->allow_extra_args(false);
  app.add_flag("-v,--verbose", a->verbose,
               "print every file's warnings (they are stored either way: "
               "kinesphere-query summary shows them)");
  app.add_flag("--force", a->ingest.force,
               "re-index files even when unchanged");
  app.add_flag("--prune", a->ingest.prune,
               "drop performances whose files no longer exist, among those "
               "under the PATHs given (others are left alone)");
  app.add_flag("--dry-run", a->ingest.dry_run,
               "print what would be indexed, re-indexed, moved and pruned, "
               "and change nothing");
  a->remove_opt =
      app.add_option("--remove", a->remove,
                     "remove these performances from the catalog, touching no "
                     "file: ids, paths, or whole file names or trailing path "
                     "components (noh/take.bvh), never part of a name; with "
                     "--dry-run, say what would be removed. Names after -- "
                     "are performances too (--remove -- -odd-name.bvh). A "
                     "removed take comes back the next time its folder is "
                     "indexed unless a .kinesphereignore names it")
          ->expected(0, -1);
}

// --remove: resolves every name, then removes (or, dry, says what it
// would). Exit 0, or 2 with the error.
int RunRemove(Args a) {
  // PATHs given with --remove (after --, say) are performances too. A
  // --remove given no value reads as one empty value.
  a.remove.erase(std::remove(a.remove.begin(), a.remove.end(), std::string()),
                 a.remove.end());
  a.remove.insert(a.remove.end(), a.ingest.paths.begin(), a.ingest.paths.end());
  kinesphere::Result<std::vector<std::string>> removed =
      kinesphere::RemovePerformances(a.ingest.db_path, a.remove,
                                     a.ingest.dry_run);
  if (!removed.ok()) {
    std::fprintf(stderr, "kinesphere-index: %s\n",
                 removed.status().message().c_str());
    return 2;
  }
  for (const std::string& r : *removed)
    std::printf("%s %s\n", a.ingest.dry_run ? "would remove" : "removed",
                r.c_str());
  const std::size_t n = removed->size();
  if (a.ingest.dry_run)
    std::printf("dry run: would remove %zu %s; nothing was changed\n", n,
                n == 1 ? "performance" : "performances");
  else
    std::printf(
        "removed %zu %s (a removed take comes back the next time its "
        "folder is indexed, unless a .kinesphereignore names it)\n",
        n, n == 1 ? "performance" : "performances");
  return 0;
}

// The run's messages (stderr) and plan and summary line (stdout).
void PrintReport(const kinesphere::IngestReport& report, bool verbose,
                 bool dry_run) {
  const kinesphere::IngestReport* r = &report;
  if (verbose) {
    for (const std::string& w : r->stored_warnings)
      std::fprintf(stderr, "warning: %s\n", w.c_str());
    for (const std::string& w : r->warnings)
      std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  for (const std::string& w : r->manifest_warnings)
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  for (const std::string& n : r->metadata_notes)
    std::fprintf(stderr, "note: %s\n", n.c_str());
  for (const std::string& f : r->failures)
    std::fprintf(stderr, "%s\n", f.c_str());
  for (const std::string& f : r->skipped)
    std::fprintf(stderr, "skipped: %s\n", f.c_str());
  if (verbose && !dry_run)
    for (const std::string& f : r->ignored)
      std::fprintf(stderr, "ignored: %s\n", f.c_str());
  for (const std::string& step : r->plan) std::printf("%s\n", step.c_str());
  if (!r->stopped.empty())
    std::fprintf(stderr, "kinesphere-index: %s\n", r->stopped.c_str());
  std::printf("%s\n", kinesphere::SummaryLine(*r).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  // Each worker allocates and frees a take's buffers (the file's bytes, the
  // positions: megabytes) once per file. With glibc's defaults, blocks that
  // large are mmap'ed and unmapped again, or trimmed off the heap, so every
  // file pays its page faults and zeroing anew; keeping them in the heap
  // lets the next file reuse the pages (peak memory is unchanged: still
  // what the largest takes in flight need).
#ifdef M_MMAP_THRESHOLD
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
  CLI::App app{"", "kinesphere-index"};
  Describe(app);
  Args a;
  AddOptions(app, &a);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return kinesphere::cli::ReportParseError(app, e, argc, argv);
  }
  if (a.remove_opt->count() > 0) return RunRemove(std::move(a));
  kinesphere::IngestOptions& o = a.ingest;
  if (o.paths.empty() && o.metadata.empty() && o.metadata_forget.empty()) {
    std::fprintf(stderr,
                 "kinesphere-index: give the PATHs to index (or --remove "
                 "PERF..., or --metadata CSV to apply a manifest)\nRun with "
                 "--help for more information.\n");
    return 2;
  }
  if (!a.unit.empty()) o.read.unit = kinesphere::ParseUnit(a.unit);
  if (!a.up.empty()) o.read.up = kinesphere::ParseUpAxis(a.up);
  o.take.hull = *kinesphere::ParseHullKind(a.hull);
  if (!a.markers.empty()) {
    if (kinesphere::Status st = kinesphere::LoadMarkerMap(a.markers, &o.take);
        !st.ok()) {
      std::fprintf(stderr, "kinesphere-index: --markers: %s\n",
                   st.message().c_str());
      return 2;
    }
  }
  std::optional<ProgressBar> bar;
  if (isatty(STDERR_FILENO)) {
    bar.emplace(stderr);
    o.progress = [&bar](int done, int total, std::int64_t frames) {
      bar->Update(done, total, frames);
    };
  }
  kinesphere::Result<kinesphere::IngestReport> r = kinesphere::Ingest(o);
  bar.reset();  // cleared before anything else is printed
  if (!r.ok()) {
    std::fprintf(stderr, "kinesphere-index: %s\n",
                 r.status().message().c_str());
    return 2;
  }
  PrintReport(*r, a.verbose, o.dry_run);
  if (!r->stopped.empty()) return 2;
  return r->failed > 0 ? 1 : 0;
}
