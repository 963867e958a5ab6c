#include "ingest/manifests.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>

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

MetadataPlan PlanMetadata(
    const std::vector<Manifest>& manifests,
    const std::vector<std::pair<std::int64_t, std::string>>& performances,
    const MetadataEntries& current,
    const std::function<bool(const std::string& source)>& vanished) {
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

  std::vector<std::map<std::string, MetadataEntry>> desired(
      performances.size());
  std::set<std::string> read;
  for (const Manifest& m : manifests) {
    read.insert(m.path);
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
    for (const ManifestRow& row : m.rows) {
      const std::string abs =
          row.pattern[0] == '/'
              ? fs::path(row.pattern).lexically_normal().string()
              : (fs::path(m.folder) / row.pattern).lexically_normal().string();
      bool matched = false;
      auto apply = [&](const std::pair<std::string, std::size_t>& take) {
        matched = true;
        for (const auto& [key, value] : row.values) {
          MetadataEntry& e = desired[take.second][key];
          e.value = value;
          e.source = m.path;
          e.source_line = row.line;
          e.applied_path = take.first;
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
    std::stable_sort(
        warnings.begin(), warnings.end(),
        [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [line, w] : warnings) plan.warnings.push_back(std::move(w));
  }

  for (std::size_t i = 0; i < performances.size(); ++i) {
    const auto& [id, path] = performances[i];
    if (id == 0) {
      if (!desired[i].empty()) ++plan.takes_with_metadata;
      continue;
    }
    static const std::map<std::string, MetadataEntry> kNone;
    auto cur_it = current.find(id);
    const auto& cur = cur_it == current.end() ? kNone : cur_it->second;
    std::map<std::string, MetadataEntry> next;
    std::set<std::string> sticky;  // from a manifest not read this run
    for (const auto& [key, e] : cur) {
      const bool from_now = read.count(e.source) || vanished(e.source);
      if (!from_now) sticky.insert(key);
      if (!from_now || e.applied_path != path) next[key] = e;
    }
    for (auto& [key, e] : desired[i])
      if (!sticky.count(key)) next[key] = e;
    if (next != cur) plan.changes[id] = next;
    if (!next.empty()) ++plan.takes_with_metadata;
  }
  return plan;
}

}  // namespace kinesphere::internal
