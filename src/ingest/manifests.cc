#include "ingest/manifests.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "take/content_hash.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace fs = std::filesystem;

namespace {

constexpr const char* kManifestName = "kinesphere.csv";

std::string Canonical(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(p, ec);
  if (ec) c = p;
  std::string s = c.lexically_normal().string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

bool IsRegular(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::size_t Depth(const std::string& p) {
  return static_cast<std::size_t>(std::count(p.begin(), p.end(), '/'));
}

bool HasPrefixDir(const std::string& path, const std::string& dir) {
  if (dir == "/") return !path.empty() && path[0] == '/';
  return path.size() > dir.size() && path.compare(0, dir.size(), dir) == 0 &&
         path[dir.size()] == '/';
}

}  // namespace

std::vector<std::string> FindManifests(const std::vector<std::string>& paths,
                                       const std::vector<std::string>& walked,
                                       const std::vector<std::string>& given) {
  std::vector<std::string> above, below;
  for (const std::string& p : paths) {
    std::error_code ec;
    const bool dir = fs::is_directory(p, ec);
    fs::path start = fs::path(Canonical(fs::absolute(p, ec)));
    // A folder's own manifest is found by the walk; a file's folder's is
    // looked for here, with the folders above.
    if (dir && start == start.root_path()) continue;
    fs::path d = start.parent_path();
    std::vector<std::string> chain;
    for (;;) {
      const fs::path m = d / kManifestName;
      if (IsRegular(m)) chain.push_back(Canonical(m));
      if (d == d.root_path() || d.empty()) break;
      d = d.parent_path();
    }
    above.insert(above.end(), chain.rbegin(), chain.rend());
  }
  for (const std::string& w : walked) below.push_back(Canonical(w));
  std::stable_sort(above.begin(), above.end(),
                   [](const std::string& a, const std::string& b) {
                     return Depth(a) < Depth(b);
                   });
  std::sort(below.begin(), below.end(),
            [](const std::string& a, const std::string& b) {
              return Depth(a) != Depth(b) ? Depth(a) < Depth(b) : a < b;
            });
  std::vector<std::string> out;
  std::set<std::string> seen;
  auto add = [&](const std::string& m) {
    if (seen.insert(m).second) out.push_back(m);
  };
  for (const std::string& m : above) add(m);
  for (const std::string& m : below) add(m);
  for (const std::string& g : given) {
    std::error_code ec;
    const std::string c = Canonical(fs::absolute(g, ec));
    // An explicit manifest wins over the folders' even when it is one of
    // them: move it to the end.
    if (seen.count(c)) out.erase(std::find(out.begin(), out.end(), c));
    seen.insert(c);
    out.push_back(c);
  }
  return out;
}

std::string ManifestPath(const std::string& path) {
  std::error_code ec;
  return Canonical(fs::absolute(path, ec));
}

void SortByPrecedence(std::vector<ManifestSource>* sources) {
  std::stable_sort(sources->begin(), sources->end(),
                   [](const ManifestSource& a, const ManifestSource& b) {
                     if ((a.given > 0) != (b.given > 0)) return b.given > 0;
                     if (a.given != b.given) return a.given < b.given;
                     if (Depth(a.path) != Depth(b.path))
                       return Depth(a.path) < Depth(b.path);
                     return a.path < b.path;
                   });
}

namespace {

// Why `winner` (later in precedence order) wins over `loser`.
std::string WhyItWins(const ManifestSource& winner,
                      const ManifestSource& loser) {
  std::string why;
  if (winner.given > 0 && loser.given == 0)
    why = "a --metadata file wins over the folders' kinesphere.csv";
  else if (winner.given > 0)
    why = "given with --metadata more recently";
  else if (Depth(winner.path) > Depth(loser.path))
    why = "the manifest of a deeper folder wins";
  else
    why = "it comes later in path order";
  if (!winner.present) why += "; it is no longer present, its values kept";
  return why;
}

// A stored or planned value with the index of the source that gave it.
struct Given {
  MetadataEntry entry;
  std::size_t source = 0;
};

// PlanMetadata's state: the takes, what the catalog holds, and the values
// each take is to have, source by source in precedence order.
class MetadataPlanner {
 public:
  using Take = std::pair<std::string, std::size_t>;  // path, index
  using StoredValue =
      std::tuple<std::size_t, std::string, const MetadataEntry*>;

  MetadataPlanner(
      const std::vector<ManifestSource>& sources,
      const std::vector<std::pair<std::int64_t, std::string>>& performances,
      const MetadataEntries& current);

  // Gives the values of sources_[si] (its rows, or, when gone, what it gave)
  // and adds its warnings to the plan, in line order.
  void PlanSource(std::size_t si);
  // The plan's notes of overridden values, changes and counts.
  MetadataPlan Finish();

 private:
  // Calls visit(Take) for the takes whose path is `dir` or lies below it.
  template <typename Visit>
  void Under(const std::string& dir, Visit&& visit) const;
  const std::map<std::string, MetadataEntry>& Stored(std::size_t take) const;
  // The stored values that `source` gave: (take, key, entry).
  const std::vector<StoredValue>& ValuesOf(const std::string& source) const;
  void Give(std::size_t take, const std::string& key, MetadataEntry e,
            std::size_t source);
  // Gives the values of one row of a present manifest; false when it
  // matches no take.
  bool PlanRow(std::size_t si, const ManifestRow& row,
               std::set<std::pair<std::size_t, std::string>>* by_rows);

  const std::vector<ManifestSource>& sources_;
  const std::vector<std::pair<std::int64_t, std::string>>& performances_;
  const MetadataEntries& current_;
  // Paths in sorted order, for the takes below a folder or a glob's fixed
  // prefix.
  std::vector<Take> sorted_;
  std::map<std::string, std::vector<StoredValue>> by_source_;
  std::vector<std::map<std::string, Given>> desired_;
  // Overridden values: (loser source, line, key, value, winner source,
  // line, value) -> takes, first take.
  struct Lost {
    int takes = 0;
    std::string first;
  };
  std::map<std::tuple<std::size_t, int, std::string, std::string, std::size_t,
                      int, std::string>,
           Lost>
      lost_;
  MetadataPlan plan_;
};

MetadataPlanner::MetadataPlanner(
    const std::vector<ManifestSource>& sources,
    const std::vector<std::pair<std::int64_t, std::string>>& performances,
    const MetadataEntries& current)
    : sources_(sources),
      performances_(performances),
      current_(current),
      desired_(performances.size()) {
  sorted_.reserve(performances.size());
  for (std::size_t i = 0; i < performances.size(); ++i)
    sorted_.emplace_back(performances[i].second, i);
  std::sort(sorted_.begin(), sorted_.end());
  for (std::size_t t = 0; t < performances.size(); ++t)
    for (const auto& [key, e] : Stored(t))
      by_source_[e.source].emplace_back(t, key, &e);
}

template <typename Visit>
void MetadataPlanner::Under(const std::string& dir, Visit&& visit) const {
  const std::string start = dir == "/" ? "/" : dir;
  for (auto it = std::lower_bound(sorted_.begin(), sorted_.end(),
                                  std::make_pair(start, std::size_t{0}));
       it != sorted_.end() && it->first.compare(0, start.size(), start) == 0;
       ++it)
    if (it->first == dir || HasPrefixDir(it->first, dir)) visit(*it);
}

const std::map<std::string, MetadataEntry>& MetadataPlanner::Stored(
    std::size_t take) const {
  static const std::map<std::string, MetadataEntry> kNone;
  const std::int64_t id = performances_[take].first;
  auto it = id == 0 ? current_.end() : current_.find(id);
  return it == current_.end() ? kNone : it->second;
}

const std::vector<MetadataPlanner::StoredValue>& MetadataPlanner::ValuesOf(
    const std::string& source) const {
  static const std::vector<StoredValue> kNoValues;
  auto it = by_source_.find(source);
  return it == by_source_.end() ? kNoValues : it->second;
}

void MetadataPlanner::Give(std::size_t take, const std::string& key,
                           MetadataEntry e, std::size_t source) {
  auto [it, fresh] = desired_[take].try_emplace(key);
  if (!fresh && it->second.source != source &&
      it->second.entry.value != e.value) {
    Lost& l = lost_[{it->second.source, it->second.entry.source_line, key,
                     it->second.entry.value, source, e.source_line, e.value}];
    if (l.takes++ == 0) l.first = performances_[take].second;
  }
  it->second = {std::move(e), source};
}

bool MetadataPlanner::PlanRow(
    std::size_t si, const ManifestRow& row,
    std::set<std::pair<std::size_t, std::string>>* by_rows) {
  const ManifestSource& src = sources_[si];
  const Manifest& m = src.manifest;
  const std::string abs =
      row.pattern[0] == '/'
          ? fs::path(row.pattern).lexically_normal().string()
          : (fs::path(m.folder) / row.pattern).lexically_normal().string();
  bool matched = false;
  auto apply = [&](const Take& take) {
    matched = true;
    for (const auto& [key, value] : row.values) {
      by_rows->emplace(take.second, key);
      Give(take.second, key, {value, src.path, row.line, take.first}, si);
    }
  };
  if (!HasGlob(abs)) {
    Under(Canonical(abs), apply);
  } else {
    // The folder before the first glob character, with its links resolved
    // as the stored paths' are.
    const std::size_t glob = abs.find_first_of("*?[");
    const std::size_t slash = abs.rfind('/', glob);
    const std::string fixed =
        Canonical(slash == 0 ? "/" : abs.substr(0, slash));
    const std::string pattern = (fixed == "/" ? "" : fixed) + abs.substr(slash);
    Under(fixed, [&](const Take& take) {
      if (GlobMatch(pattern, take.first)) apply(take);
    });
  }
  return matched;
}

void MetadataPlanner::PlanSource(std::size_t si) {
  const ManifestSource& src = sources_[si];
  if (!src.present) {
    // Gone: what it gave stands for it.
    for (const auto& [t, key, e] : ValuesOf(src.path)) Give(t, key, *e, si);
    return;
  }
  const Manifest& m = src.manifest;
  // This manifest's warnings in line order: its own, and rows that match
  // nothing.
  std::vector<std::pair<int, std::string>> warnings;
  for (const std::string& w : m.warnings) {
    // "manifest:LINE: ..." (a manifest-wide one has no line: first).
    const std::size_t end = w.find(": ");
    const std::size_t colon = end == std::string::npos || end == 0
                                  ? std::string::npos
                                  : w.rfind(':', end - 1);
    int line = 0;
    if (colon != std::string::npos) line = std::atoi(w.c_str() + colon + 1);
    warnings.emplace_back(line, w);
  }
  std::set<std::pair<std::size_t, std::string>> by_rows;
  for (const ManifestRow& row : m.rows)
    if (!PlanRow(si, row, &by_rows))
      warnings.emplace_back(
          row.line,
          EscapeControl(m.path) + ":" + std::to_string(row.line) + ": '" +
              EscapeControl(row.pattern) +
              "' matches no take in the catalog (a misspelt path, a file "
              "that failed to index, or one not under the PATHs indexed)");
  // A take that moved since this manifest described it keeps what it gave,
  // until a row names the new path.
  for (const auto& [t, key, e] : ValuesOf(src.path))
    if (e->applied_path != performances_[t].second && !by_rows.count({t, key}))
      Give(t, key, *e, si);
  std::stable_sort(
      warnings.begin(), warnings.end(),
      [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [line, w] : warnings) plan_.warnings.push_back(std::move(w));
}

MetadataPlan MetadataPlanner::Finish() {
  for (const auto& [k, l] : lost_) {
    const auto& [loser, loser_line, key, loser_value, winner, winner_line,
                 winner_value] = k;
    plan_.overridden.push_back(
        EscapeControl(sources_[loser].path) + ":" + std::to_string(loser_line) +
        ": " + key + " '" + EscapeControl(loser_value) +
        "' is not applied to " +
        (l.takes == 1 ? EscapeControl(l.first)
                      : std::to_string(l.takes) + " takes (" +
                            EscapeControl(l.first) + ", ...)") +
        ": " + EscapeControl(sources_[winner].path) + ":" +
        std::to_string(winner_line) + " gives '" + EscapeControl(winner_value) +
        "' (" + WhyItWins(sources_[winner], sources_[loser]) + ")");
  }
  for (std::size_t i = 0; i < performances_.size(); ++i) {
    for (const auto& [key, g] : desired_[i])
      if (!sources_[g.source].present) ++plan_.kept_from_gone[g.entry.source];
    if (performances_[i].first == 0) {
      if (!desired_[i].empty()) ++plan_.takes_with_metadata;
      continue;
    }
    std::map<std::string, MetadataEntry> next;
    for (auto& [key, g] : desired_[i]) next[key] = g.entry;
    if (next != Stored(i)) plan_.changes[performances_[i].first] = next;
    if (!next.empty()) ++plan_.takes_with_metadata;
  }
  plan_.values.reserve(performances_.size());
  for (const auto& d : desired_) {
    std::map<std::string, MetadataEntry> v;
    for (const auto& [key, g] : d) v[key] = g.entry;
    plan_.values.push_back(std::move(v));
  }
  return std::move(plan_);
}

}  // namespace

MetadataPlan PlanMetadata(
    const std::vector<ManifestSource>& sources,
    const std::vector<std::pair<std::int64_t, std::string>>& performances,
    const MetadataEntries& current) {
  MetadataPlanner planner(sources, performances, current);
  for (std::size_t si = 0; si < sources.size(); ++si) planner.PlanSource(si);
  return planner.Finish();
}

namespace {

// Reads the manifest at `path` (ReadManifest) and the hash of its bytes.
Result<Manifest> ReadManifestHashed(const std::string& path,
                                    std::string* hash) {
  const std::string shown = EscapeControl(path);
  KINESPHERE_RETURN_IF_ERROR(CheckRegularFile(path));
  std::string bytes;
  KINESPHERE_RETURN_IF_ERROR(ReadFileBytes(path, &bytes));
  *hash = HashHex(bytes);
  Manifest m =
      ParseManifest(bytes, shown, fs::path(path).parent_path().string());
  m.path = path;
  return m;
}

}  // namespace

namespace {

// The manifests of a run: the remembered ones, the folders' and the given
// ones, less those to forget, each present one read, in precedence order.
struct RunManifests {
  std::vector<ManifestSource> sources;
  std::vector<ManifestRecord> remember;  // every manifest read, with its hash
  std::vector<std::string> forget;       // ManifestPath of each
};

Result<RunManifests> GatherManifests(const IngestOptions& options,
                                     const std::vector<std::string>& walked,
                                     Catalog* catalog, IngestReport* report) {
  std::vector<ManifestRecord> remembered;
  if (catalog) {
    Result<std::vector<ManifestRecord>> r = catalog->Manifests();
    if (!r.ok()) return r.status();
    remembered = std::move(r).value();
  }
  std::int64_t last_given = 0;
  std::map<std::string, ManifestSource> by_path;
  std::map<std::string, std::string> old_hash;
  for (const ManifestRecord& r : remembered) {
    last_given = std::max(last_given, r.given);
    by_path[r.path] = {r.path, r.given, false, {}};
    old_hash[r.path] = r.content_hash;
  }
  for (const std::string& m : FindManifests(options.paths, walked, {}))
    by_path.try_emplace(m, ManifestSource{m, 0, false, {}});
  for (const std::string& g : options.metadata) {
    const std::string m = ManifestPath(g);
    ManifestSource& src = by_path[m];
    src.path = m;
    src.given = ++last_given;  // given now: the most recent
  }
  RunManifests run;
  for (const std::string& f : options.metadata_forget) {
    const std::string m = ManifestPath(f);
    if (!old_hash.count(m)) {
      std::string known;
      for (const ManifestRecord& r : remembered)
        known += "\n  " + EscapeControl(r.path);
      report->manifest_warnings.push_back(
          "--metadata-forget " + EscapeControl(f) +
          ": not a manifest the catalog remembers" +
          (known.empty() ? " (it remembers none)" : "; it remembers:" + known));
      continue;
    }
    run.forget.push_back(m);
    by_path.erase(m);
  }
  for (auto& [path, src] : by_path) {
    std::error_code ec;
    if (fs::exists(path, ec)) {
      std::string hash;
      Result<Manifest> m = ReadManifestHashed(path, &hash);
      if (m.ok()) {
        src.present = true;
        src.manifest = std::move(m).value();
        if (src.manifest.warnings_not_shown > 0)
          report->manifest_warnings_not_listed +=
              static_cast<int>(src.manifest.warnings_not_shown) - 1;
        run.remember.push_back({path, hash, src.given, ""});
        if (auto it = old_hash.find(path);
            it != old_hash.end() && !it->second.empty() && it->second != hash)
          ++report->manifests_edited;
      } else {
        report->manifest_warnings.push_back(
            EscapeControl(m.status().message()) +
            " (the manifest is not read; the values it gave are kept)");
      }
    }
    run.sources.push_back(std::move(src));
  }
  SortByPrecedence(&run.sources);
  return run;
}

// The plan's counts, warnings and notes in the run's report.
void ReportPlan(const IngestOptions& options, const MetadataPlan& plan,
                const RunManifests& run, IngestReport* report) {
  report->manifests = static_cast<int>(run.remember.size());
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
      which += (which.empty() ? "" : ", ") + EscapeControl(path) + " (" +
               std::to_string(n) + ")";
    }
    report->values_from_gone = values;
    report->metadata_notes.push_back(
        std::to_string(values) + (values == 1 ? " value" : " values") +
        " from manifests no longer present, kept: " + which +
        "; kinesphere-index --metadata-forget FILE drops them");
  }
  for (const std::string& f : run.forget)
    report->metadata_notes.push_back(
        (options.dry_run ? "would forget " : "forgot ") + EscapeControl(f) +
        (options.dry_run ? "" : " (its values are dropped)"));
}

}  // namespace

Result<MetadataPlan> PlanRunMetadata(
    const IngestOptions& options, const std::vector<std::string>& walked,
    Catalog* catalog,
    const std::vector<std::pair<std::int64_t, std::string>>& takes) {
  IngestReport scratch;  // ApplyManifests reports the manifests
  Result<RunManifests> run =
      GatherManifests(options, walked, catalog, &scratch);
  if (!run.ok()) return run.status();
  MetadataEntries current;
  if (catalog) {
    Result<MetadataEntries> c = catalog->AllMetadataEntries();
    if (!c.ok()) return c.status();
    current = std::move(c).value();
  }
  return PlanMetadata(run->sources, takes, current);
}

Status ApplyManifests(
    const IngestOptions& options, const std::vector<std::string>& walked,
    Catalog* catalog,
    const std::vector<std::pair<std::int64_t, std::string>>& takes,
    IngestReport* report) {
  Result<RunManifests> run = GatherManifests(options, walked, catalog, report);
  if (!run.ok()) return run.status();
  MetadataEntries current;
  if (catalog) {
    Result<MetadataEntries> c = catalog->AllMetadataEntries();
    if (!c.ok()) return c.status();
    current = std::move(c).value();
  }
  const MetadataPlan plan = PlanMetadata(run->sources, takes, current);
  ReportPlan(options, plan, *run, report);
  if (options.dry_run || !catalog) {
    std::map<std::int64_t, std::string> path_of(takes.begin(), takes.end());
    for (const auto& [id, keys] : plan.changes)
      report->plan.push_back("metadata " + path_of[id] + " (" +
                             std::to_string(keys.size()) + " values)");
    return Status::Ok();
  }
  return catalog->UpdateMetadata(plan.changes, run->remember, run->forget);
}

}  // namespace kinesphere::internal
