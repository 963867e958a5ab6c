// The ingest's first stage: which motion files the PATHs name (internal to
// the ingest). Folders are walked recursively, following symbolic links to
// folders once per real folder, and honouring .kinesphereignore files.
#ifndef KINESPHERE_INGEST_WALK_H_
#define KINESPHERE_INGEST_WALK_H_

#include <string>
#include <string_view>
#include <vector>

#include "kinesphere/status.h"

namespace kinesphere::internal {

inline constexpr const char* kIgnoreFileName = ".kinesphereignore";

// The rules of one .kinesphereignore file, in the manner of .gitignore:
//  - one pattern a line; blank lines and lines starting with '#' are
//    nothing; trailing white space is dropped;
//  - '*' and '?' match within a name, '[abc]' a set, '**' any number of
//    folders;
//  - a pattern without '/' (but a trailing one) matches a name at any depth
//    below the file's folder; one with '/' is relative to that folder (a
//    leading '/' is optional);
//  - a trailing '/' matches folders only;
//  - '!' before a pattern takes an entry back in; the last matching line
//    decides. An ignored folder is not walked, so nothing below it can be
//    taken back in.
// Patterns are compared byte for byte (case-sensitively), as paths are.
class IgnoreRules {
 public:
  // Parses `text`; `shown` names the file in Which().
  IgnoreRules(std::string_view text, std::string shown);

  enum class Verdict { kNone, kIgnore, kKeep };
  // What the rules say of the entry at `relative` (to the file's folder,
  // '/'-separated, no leading '/'); `line` gets the deciding line.
  Verdict Decide(std::string_view relative, bool is_folder, int* line) const;
  const std::string& shown() const { return shown_; }
  bool empty() const { return rules_.empty(); }

 private:
  struct Rule {
    std::string pattern;  // without '!', leading and trailing '/'
    bool negate = false;
    bool folders_only = false;
    bool anchored = false;  // matched against the whole relative path
    int line = 0;
  };
  std::vector<Rule> rules_;
  std::string shown_;
};

struct WalkResult {
  // The motion files: stored form (absolute, links resolved), sorted,
  // each once however many links lead to it.
  std::vector<std::string> files;
  // Named PATHs that are missing, not regular files or folders, or files
  // without a motion file's extension (each "path: reason").
  std::vector<std::string> failures;
  // Entries of walked folders that were not walked or read, each "path:
  // why": entries named like motion files that are not regular files
  // (FIFOs, devices, dangling links), symbolic links to folders already
  // walked or to a folder that holds them (a loop), folders that cannot be
  // read. Nothing is left out without a line here or in `ignored`.
  std::vector<std::string> skipped;
  // The kinesphere.csv manifests found in the walked folders (as walked).
  std::vector<std::string> manifests;
  // Motion files and folders a .kinesphereignore kept out: "path
  // (FILE:LINE)", a folder's path ending in '/'.
  std::vector<std::string> ignored;
  // The stored form of each ignored motion file, and of each ignored
  // folder with a trailing '/' (for the takes of the catalog they cover).
  std::vector<std::string> ignored_paths;
  // Every real folder walked (absolute, links resolved, '/'-terminated):
  // where the PATHs' takes may be stored.
  std::vector<std::string> folders;
};

// Walks `paths`. A named regular file with a motion file's extension is
// taken (one without is a failure, refused by name before a byte is read);
// .kinesphereignore files apply to the entries of walked folders only,
// never to a file named on the command line. The ignore files that apply to a
// folder are its own and those of the folders above it (up to the root). Only a
// PATH folder that cannot be read is an error.
Status Walk(const std::vector<std::string>& paths, WalkResult* out);

// The path stored for a file: absolute, with symbolic links resolved, so
// that one recording reached through a link is one performance.
std::string StoredPath(const std::string& path);

}  // namespace kinesphere::internal

#endif  // KINESPHERE_INGEST_WALK_H_
