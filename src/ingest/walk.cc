#include "ingest/walk.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <set>
#include <utility>

#include "kinesphere/metadata.h"
#include "kinesphere/read.h"
#include "util/file_io.h"
#include "util/text_util.h"

namespace kinesphere::internal {
namespace fs = std::filesystem;

// ---------------------------------------------------------------- IgnoreRules

IgnoreRules::IgnoreRules(std::string_view text, std::string shown)
    : shown_(std::move(shown)) {
  int line = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view l = text.substr(start, end - start);
    start = end + 1;
    ++line;
    while (!l.empty() &&
           (l.back() == '\r' || l.back() == ' ' || l.back() == '\t'))
      l.remove_suffix(1);
    if (l.empty() || l.front() == '#') continue;
    Rule r;
    r.line = line;
    if (l.front() == '!') {
      r.negate = true;
      l.remove_prefix(1);
    } else if (l.size() > 1 && l[0] == '\\' && (l[1] == '!' || l[1] == '#')) {
      l.remove_prefix(1);  // "\!name", "\#name": the name itself
    }
    if (!l.empty() && l.back() == '/') {
      r.folders_only = true;
      while (!l.empty() && l.back() == '/') l.remove_suffix(1);
    }
    if (!l.empty() && l.front() == '/') {
      r.anchored = true;
      while (!l.empty() && l.front() == '/') l.remove_prefix(1);
    }
    if (l.empty()) continue;
    if (l.find('/') != std::string_view::npos) r.anchored = true;
    r.pattern = std::string(l);
    rules_.push_back(std::move(r));
  }
}

IgnoreRules::Verdict IgnoreRules::Decide(std::string_view relative,
                                         bool is_folder, int* line) const {
  Verdict v = Verdict::kNone;
  std::string_view name = relative;
  if (const std::size_t slash = relative.rfind('/');
      slash != std::string_view::npos)
    name = relative.substr(slash + 1);
  for (const Rule& r : rules_) {
    if (r.folders_only && !is_folder) continue;
    // Both sides have no '/' to spare: GlobMatch is then a whole match.
    const bool hit = r.anchored ? GlobMatch(r.pattern, relative) &&
                                      (HasGlob(r.pattern) ||
                                       r.pattern.size() == relative.size())
                                : GlobMatch(r.pattern, name);
    if (!hit) continue;
    v = r.negate ? Verdict::kKeep : Verdict::kIgnore;
    if (line) *line = r.line;
  }
  return v;
}

// ----------------------------------------------------------------------- Walk

std::string StoredPath(const std::string& p) {
  std::error_code ec;
  fs::path c = fs::canonical(p, ec);
  if (!ec) return c.string();
  fs::path a = fs::absolute(p, ec);
  return (ec ? fs::path(p) : a).lexically_normal().string();
}

namespace {

std::string Slashed(std::string s) {
  if (s.empty() || s.back() != '/') s += '/';
  return s;
}

// The ignore files in force while walking, outermost first: each with the
// (walked, not resolved) folder its patterns are relative to.
struct IgnoreStack {
  std::vector<std::pair<std::string, IgnoreRules>> files;

  // Whether the entry at `logical` is ignored; `why` gets "FILE:LINE".
  bool Ignored(const std::string& logical, bool is_folder,
               std::string* why) const {
    IgnoreRules::Verdict v = IgnoreRules::Verdict::kNone;
    for (const auto& [folder, rules] : files) {
      const std::string prefix = Slashed(folder);
      if (logical.compare(0, prefix.size(), prefix) != 0) continue;
      int line = 0;
      const IgnoreRules::Verdict d = rules.Decide(
          std::string_view(logical).substr(prefix.size()), is_folder, &line);
      if (d == IgnoreRules::Verdict::kNone) continue;
      v = d;
      *why = rules.shown() + ":" + std::to_string(line);
    }
    return v == IgnoreRules::Verdict::kIgnore;
  }
};

class Walker {
 public:
  explicit Walker(WalkResult* out) : out_(out) {}

  // The ignore files of `folder` (walked path) and, with `above`, of every
  // folder above it, pushed on the stack; returns how many.
  std::size_t PushIgnoreFiles(const fs::path& folder, bool above) {
    std::vector<fs::path> chain{folder};
    if (above)
      for (fs::path d = folder.parent_path();; d = d.parent_path()) {
        chain.push_back(d);
        if (d == d.root_path() || d.empty()) break;
      }
    std::size_t pushed = 0;
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const fs::path file = *it / kIgnoreFileName;
      std::error_code ec;
      if (!fs::exists(file, ec)) continue;
      const std::string shown = EscapeControl(file.string());
      std::string text;
      Status st = ReadFileBytes(file.string(), &text, 1 << 20);
      if (!st.ok()) {
        out_->skipped.push_back(EscapeControl(st.message()) +
                                " (its patterns are not applied)");
        continue;
      }
      stack_.files.emplace_back(it->lexically_normal().string(),
                                IgnoreRules(text, shown));
      ++pushed;
    }
    return pushed;
  }

  // Walks the folder at `logical` (absolute, lexically normal, as walked)
  // whose real path is `real`.
  void WalkFolder(const fs::path& logical, const std::string& real) {
    out_->folders.push_back(Slashed(real));
    ancestors_.push_back(real);
    const std::size_t pushed = PushIgnoreFiles(logical, false);
    std::error_code ec;
    fs::directory_iterator it(logical, ec);
    if (ec) {
      out_->skipped.push_back(EscapeControl(logical.string()) + ": " +
                              ec.message() + " (the folder is not walked)");
    } else {
      std::vector<fs::directory_entry> entries;
      for (; it != fs::directory_iterator(); it.increment(ec)) {
        if (ec) break;
        entries.push_back(*it);
      }
      if (ec)
        out_->skipped.push_back(EscapeControl(logical.string()) + ": " +
                                ec.message() +
                                " (the folder is not walked "
                                "to its end)");
      std::sort(entries.begin(), entries.end(),
                [](const fs::directory_entry& a, const fs::directory_entry& b) {
                  return a.path().filename() < b.path().filename();
                });
      for (const fs::directory_entry& e : entries) Entry(e);
    }
    stack_.files.erase(stack_.files.end() - pushed, stack_.files.end());
    ancestors_.pop_back();
  }

  void Entry(const fs::directory_entry& e) {
    const fs::path path = e.path().lexically_normal();
    const std::string shown = EscapeControl(path.string());
    std::error_code ec;
    const bool link = e.is_symlink(ec);
    const fs::file_status st = link ? fs::status(path, ec) : e.status(ec);
    if (fs::is_directory(st)) {
      std::string why;
      if (stack_.Ignored(path.string(), true, &why)) {
        out_->ignored.push_back(shown + "/ (" + why + ")");
        out_->ignored_paths.push_back(Slashed(StoredPath(path.string())));
        return;
      }
      const std::string real = StoredPath(path.string());
      if (std::find(ancestors_.begin(), ancestors_.end(), real) !=
          ancestors_.end()) {
        out_->skipped.push_back(
            shown + ": a symbolic link to " + EscapeControl(real) +
            ", a folder that holds it (a loop); not walked again");
        return;
      }
      if (!walked_.insert(real).second) {
        if (named_.count(real)) return;  // a PATH of its own: walked once
        out_->skipped.push_back(shown + ": " +
                                (link ? "a symbolic link to " : "") +
                                "the folder " + EscapeControl(real) +
                                ", already walked; its takes are indexed once");
        return;
      }
      WalkFolder(path, real);
      return;
    }
    const std::string name = path.filename().string();
    if (fs::is_regular_file(st)) {
      if (IsMotionFile(path.string())) {
        std::string why;
        if (stack_.Ignored(path.string(), false, &why)) {
          out_->ignored.push_back(shown + " (" + why + ")");
          out_->ignored_paths.push_back(StoredPath(path.string()));
          return;
        }
        found_.insert(StoredPath(path.string()));
      } else if (name == "kinesphere.csv") {
        out_->manifests.push_back(path.string());
      }
      return;
    }
    // Not a regular file nor a folder: named when it looks like a motion
    // file (or a link to one), so that nothing is skipped silently.
    bool looks = IsMotionFile(path.string());
    if (!looks && link) {
      const fs::path target = fs::read_symlink(path, ec);
      looks = !ec && IsMotionFile(target.string());
    }
    if (!looks) return;
    std::string why;
    if (stack_.Ignored(path.string(), false, &why)) return;
    Status kind = CheckRegularFile(path.string());
    if (!kind.ok()) out_->skipped.push_back(EscapeControl(kind.message()));
  }

  void Named(const std::string& p) {
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (!ec && fs::is_directory(st)) {
      const fs::path logical = fs::absolute(p, ec).lexically_normal();
      const std::string real = StoredPath(p);
      named_.insert(real);
      if (!walked_.insert(real).second) return;  // named twice, or below
      const std::size_t pushed =
          logical.has_parent_path() && logical != logical.root_path()
              ? PushIgnoreFiles(logical.parent_path(), true)
              : 0;
      WalkFolder(logical, real);
      stack_.files.erase(stack_.files.end() - pushed, stack_.files.end());
      return;
    }
    if (Status kind = CheckRegularFile(p); !kind.ok()) {
      out_->failures.push_back(EscapeControl(kind.message()));
      return;
    }
    if (!IsMotionFile(p)) {
      out_->failures.push_back(NotAMotionFile(p).message());
      return;
    }
    found_.insert(StoredPath(p));
  }

  void Finish() { out_->files.assign(found_.begin(), found_.end()); }

 private:
  WalkResult* out_;
  IgnoreStack stack_;
  std::vector<std::string> ancestors_;  // real paths of the folders open
  std::set<std::string> walked_;        // real paths of the folders walked
  std::set<std::string> named_;         // real paths of the PATH folders
  std::set<std::string> found_;
};

}  // namespace

Status Walk(const std::vector<std::string>& paths, WalkResult* out) {
  *out = WalkResult();
  Walker w(out);
  for (const std::string& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      fs::directory_iterator probe(p, ec);
      if (ec) return Status::IOError(EscapeControl(p) + ": " + ec.message());
    }
    w.Named(p);
  }
  w.Finish();
  return Status::Ok();
}

}  // namespace kinesphere::internal
