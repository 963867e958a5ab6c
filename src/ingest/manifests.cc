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

}  // namespace

MetadataPlan PlanMetadata(
    const std::vector<ManifestSource>& sources,
    const std::vector<std::pair<std::int64_t, std::string>>& performances,
    const MetadataEntries& current) {
  MetadataPlan plan;
  // Paths in sorted order, for the takes below a folder or a glob's fixed
  // prefix.
  std::vector<std::pair<std::string, std::size_t>> sorted;
  sorted.reserve(performances.size());
  for (std::size_t i = 0; i < performances.size(); ++i)
    sorted.emplace_back(performances[i].second, i);
  std::sort(sorted.begin(), sorted.end());
  // The takes whose path is `dir` or lies below it.
  auto under = [&](const std::string& dir, auto&& visit) {
    const std::string start = dir == "/" ? "/" : dir;
    for (auto it = std::lower_bound(sorted.begin(), sorted.end(),
                                    std::make_pair(start, std::size_t{0}));
         it != sorted.end() && it->first.compare(0, start.size(), start) == 0;
         ++it)
      if (it->first == dir || HasPrefixDir(it->first, dir)) visit(*it);
  };
  static const std::map<std::string, MetadataEntry> kNone;
  auto stored =
      [&](std::size_t take) -> const std::map<std::string, MetadataEntry>& {
    const std::int64_t id = performances[take].first;
    auto it = id == 0 ? current.end() : current.find(id);
    return it == current.end() ? kNone : it->second;
  };

  // The stored values of each source: (take, key, entry).
  std::map<
      std::string,
      std::vector<std::tuple<std::size_t, std::string, const MetadataEntry*>>>
      by_source;
  for (std::size_t t = 0; t < performances.size(); ++t)
    for (const auto& [key, e] : stored(t))
      by_source[e.source].emplace_back(t, key, &e);
  static const std::vector<
      std::tuple<std::size_t, std::string, const MetadataEntry*>>
      kNoValues;
  auto values_of = [&](const std::string& source) -> const auto& {
    auto it = by_source.find(source);
    return it == by_source.end() ? kNoValues : it->second;
  };

  std::vector<std::map<std::string, Given>> desired(performances.size());
  // Overridden values: (loser source, line, key, value, winner source,
  // line, value) -> takes, first take.
  struct Lost {
    int takes = 0;
    std::string first;
  };
  std::map<std::tuple<std::size_t, int, std::string, std::string, std::size_t,
                      int, std::string>,
           Lost>
      lost;
  auto give = [&](std::size_t take, const std::string& key, MetadataEntry e,
                  std::size_t source) {
    auto [it, fresh] = desired[take].try_emplace(key);
    if (!fresh && it->second.source != source &&
        it->second.entry.value != e.value) {
      Lost& l = lost[{it->second.source, it->second.entry.source_line, key,
                      it->second.entry.value, source, e.source_line, e.value}];
      if (l.takes++ == 0) l.first = performances[take].second;
    }
    it->second = {std::move(e), source};
  };

  for (std::size_t si = 0; si < sources.size(); ++si) {
    const ManifestSource& src = sources[si];
    if (!src.present) {
      // Gone: what it gave stands for it.
      for (const auto& [t, key, e] : values_of(src.path)) give(t, key, *e, si);
      continue;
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
    for (const ManifestRow& row : m.rows) {
      const std::string abs =
          row.pattern[0] == '/'
              ? fs::path(row.pattern).lexically_normal().string()
              : (fs::path(m.folder) / row.pattern).lexically_normal().string();
      bool matched = false;
      auto apply = [&](const std::pair<std::string, std::size_t>& take) {
        matched = true;
        for (const auto& [key, value] : row.values) {
          by_rows.emplace(take.second, key);
          give(take.second, key, {value, src.path, row.line, take.first}, si);
        }
      };
      if (!HasGlob(abs)) {
        under(Canonical(abs), apply);
      } else {
        // The folder before the first glob character, with its links
        // resolved as the stored paths' are.
        const std::size_t glob = abs.find_first_of("*?[");
        const std::size_t slash = abs.rfind('/', glob);
        const std::string fixed =
            Canonical(slash == 0 ? "/" : abs.substr(0, slash));
        const std::string pattern =
            (fixed == "/" ? "" : fixed) + abs.substr(slash);
        under(fixed, [&](const auto& take) {
          if (GlobMatch(pattern, take.first)) apply(take);
        });
      }
      if (!matched)
        warnings.emplace_back(
            row.line,
            EscapeControl(m.path) + ":" + std::to_string(row.line) + ": '" +
                EscapeControl(row.pattern) +
                "' matches no take in the catalog (a misspelt path, a file "
                "that failed to index, or one not under the PATHs indexed)");
    }
    // A take that moved since this manifest described it keeps what it
    // gave, until a row names the new path.
    for (const auto& [t, key, e] : values_of(src.path))
      if (e->applied_path != performances[t].second && !by_rows.count({t, key}))
        give(t, key, *e, si);
    std::stable_sort(
        warnings.begin(), warnings.end(),
        [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [line, w] : warnings) plan.warnings.push_back(std::move(w));
  }

  for (const auto& [k, l] : lost) {
    const auto& [loser, loser_line, key, loser_value, winner, winner_line,
                 winner_value] = k;
    plan.overridden.push_back(
        EscapeControl(sources[loser].path) + ":" + std::to_string(loser_line) +
        ": " + key + " '" + EscapeControl(loser_value) +
        "' is not applied to " +
        (l.takes == 1 ? EscapeControl(l.first)
                      : std::to_string(l.takes) + " takes (" +
                            EscapeControl(l.first) + ", ...)") +
        ": " + EscapeControl(sources[winner].path) + ":" +
        std::to_string(winner_line) + " gives '" + EscapeControl(winner_value) +
        "' (" + WhyItWins(sources[winner], sources[loser]) + ")");
  }

  for (std::size_t i = 0; i < performances.size(); ++i) {
    for (const auto& [key, g] : desired[i])
      if (!sources[g.source].present) ++plan.kept_from_gone[g.entry.source];
    if (performances[i].first == 0) {
      if (!desired[i].empty()) ++plan.takes_with_metadata;
      continue;
    }
    std::map<std::string, MetadataEntry> next;
    for (auto& [key, g] : desired[i]) next[key] = g.entry;
    if (next != stored(i)) plan.changes[performances[i].first] = next;
    if (!next.empty()) ++plan.takes_with_metadata;
  }
  return plan;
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
  std::vector<std::string> forget;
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
    forget.push_back(m);
    by_path.erase(m);
  }
  std::vector<ManifestSource> sources;
  std::vector<ManifestRecord> remember;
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
        remember.push_back({path, hash, src.given, ""});
        if (auto it = old_hash.find(path);
            it != old_hash.end() && !it->second.empty() && it->second != hash)
          ++report->manifests_edited;
      } else {
        report->manifest_warnings.push_back(
            EscapeControl(m.status().message()) +
            " (the manifest is not read; the values it gave are kept)");
      }
    }
    sources.push_back(std::move(src));
  }
  SortByPrecedence(&sources);
  MetadataEntries current;
  if (catalog) {
    Result<MetadataEntries> c = catalog->AllMetadataEntries();
    if (!c.ok()) return c.status();
    current = std::move(c).value();
  }
  const MetadataPlan plan = PlanMetadata(sources, takes, current);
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
      which += (which.empty() ? "" : ", ") + EscapeControl(path) + " (" +
               std::to_string(n) + ")";
    }
    report->values_from_gone = values;
    report->metadata_notes.push_back(
        std::to_string(values) + (values == 1 ? " value" : " values") +
        " from manifests no longer present, kept: " + which +
        "; kinesphere-index --metadata-forget FILE drops them");
  }
  for (const std::string& f : forget)
    report->metadata_notes.push_back(
        (options.dry_run ? "would forget " : "forgot ") + EscapeControl(f) +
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

}  // namespace kinesphere::internal
