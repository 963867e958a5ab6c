// Metadata: what an archive knows of a take that is not in its file
// (performer, piece, choreographer, date, style, tags, notes, or any other
// column), read from manifests, and the filters that select takes by it.
//
// A manifest is a CSV file (UTF-8, RFC 4180) whose first row names the
// columns; one column is `path`. It is found as `kinesphere.csv` in any
// folder kinesphere-index walks, or given with --metadata FILE. Each row's
// path is relative to the manifest's folder or absolute, and may be
//   - a file:            noh/hagoromo_take2.bvh
//   - a folder:          noh/            (every take below it)
//   - a glob:            noh/*.bvh       (`*` and `?` within one folder
//                        name, `**` across folders, `[abc]` a class)
// Rows apply in file order; a later row's non-empty cells override an
// earlier row's for the same take, so a glob row can give defaults and a
// file row the exceptions. Column names are compared in lower case with
// spaces as `_` ("Performer " is `performer`). `tags` holds `;`-separated
// tags.
//
// Reading never fails for what is in the file: a row that matches no take,
// a repeated row, text that is not UTF-8 and a malformed line are warnings
// naming "manifest:line", and the rest is used.
//
// Reading is bounded by what is kept, whatever the file holds: time linear
// in its bytes (an unclosed quote is not re-read from every later line),
// no more cells per row than the header has (a line of a million commas
// makes no million strings), at most kMaxManifestColumns columns, values
// of at most kMaxManifestCellBytes, paths of at most kMaxManifestPathBytes
// (longer ones are warnings and left out), and at most
// kMaxManifestWarnings warnings kept (then one saying how many more).
//
// Pure functions; thread-safe.
#ifndef KINESPHERE_METADATA_H_
#define KINESPHERE_METADATA_H_

#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "kinesphere/status.h"

namespace kinesphere {

// The bounds of a manifest (see above).
inline constexpr std::size_t kMaxManifestColumns = 1000;
inline constexpr std::size_t kMaxManifestCellBytes = 64 * 1024;
inline constexpr std::size_t kMaxManifestPathBytes = 4096;  // PATH_MAX
inline constexpr std::size_t kMaxManifestWarnings = 100;

// Column name (normalised, see NormalKey) -> value (trimmed, never empty).
// `tags` is kept as the tags joined by ";" (NormalTags).
using Metadata = std::map<std::string, std::string>;

// The usual columns, in the order the outputs show them; others follow in
// alphabetical order.
inline constexpr std::string_view kUsualMetadataKeys[] = {
    "performer", "piece", "choreographer", "date", "style", "tags", "notes"};

// The keys of `keys`, the usual ones first (kUsualMetadataKeys order), then
// the others alphabetically.
std::vector<std::string> OrderMetadataKeys(std::vector<std::string> keys);

// The columns that name a take wherever it is shown (result tables, info,
// picture headers, pages), in this order.
inline constexpr std::string_view kNamingMetadataKeys[] = {"performer", "piece",
                                                           "style"};
// The naming columns that at least one of `takes` has (a table shows only
// those), in kNamingMetadataKeys order.
std::vector<std::string> NamingColumns(
    const std::vector<const Metadata*>& takes);
// "performer Ana · piece Bolero · style flamenco": the naming columns
// `m` has ("" when none), for a line under a take's title.
std::string NamingText(const Metadata& m);

// "Performer Name " -> "performer_name": trimmed, ASCII lower case, runs of
// white space as one '_'.
std::string NormalKey(std::string_view column);
// The tags of a `tags` cell: split on ';', trimmed, empty ones dropped,
// duplicates (ignoring ASCII case) dropped, in their order.
std::vector<std::string> SplitTags(std::string_view cell);
// SplitTags joined by ";".
std::string NormalTags(std::string_view cell);

struct ManifestRow {
  int line = 0;         // 1-based line of the manifest where the row starts
  std::string pattern;  // the path cell, '\' as '/', leading "./" removed
  Metadata values;      // the non-empty cells except path
};

struct Manifest {
  std::string path;    // the manifest: ReadManifest makes it absolute,
                       // with links resolved; ParseManifest's `shown`
  std::string folder;  // where relative row paths start (absolute)
  std::vector<std::string> columns;  // normalised, in file order, with path
  std::vector<ManifestRow> rows;
  // "manifest:line: what is wrong and what was done about it". At most
  // kMaxManifestWarnings, then one line counting the rest.
  std::vector<std::string> warnings;
  std::size_t warnings_not_shown = 0;  // counted by that last line
};

// Parses manifest text. `shown` names the manifest in warnings; `folder`
// is where relative paths start. Never fails: whatever cannot be used is a
// warning (no `path` column or UTF-16 text: no rows at all).
Manifest ParseManifest(std::string_view text, const std::string& shown,
                       const std::string& folder);
// Reads and parses the manifest at `path` (its folder made absolute, with
// symbolic links resolved, as catalog paths are). Errors: only a file that
// cannot be read (IOError/NotFound naming it).
Result<Manifest> ReadManifest(const std::string& path);

// Whether `path` (relative to the same folder as `pattern`, '/'-separated)
// is matched by the glob `pattern` (see above). A pattern without glob
// characters matches the path itself and, as a folder, everything below.
bool GlobMatch(std::string_view pattern, std::string_view path);
bool HasGlob(std::string_view pattern);

// Which takes a listing or a search keeps: all conditions must hold (AND).
struct MetadataFilter {
  struct Condition {
    std::string key;    // normalised; "path" and "format" are the take's own
    std::string value;  // compared ignoring ASCII case
    bool substring = false;  // KEY~TEXT: `value` anywhere in the value
    // "KEY=VALUE" or "KEY~TEXT": what ParseWhere reads back as this.
    std::string Text() const { return key + (substring ? "~" : "=") + value; }
  };
  std::vector<Condition> where;
  std::vector<std::string> tags;  // each must be one of the take's tags

  bool empty() const { return where.empty() && tags.empty(); }
  // Whether a take with `metadata`, stored at `path` in `format` (bvh, c3d,
  // ...), passes.
  bool Matches(const Metadata& metadata, const std::string& path,
               const std::string& format) const;
  // "performer=Kanze, tag noh" for messages.
  std::string Describe() const;
};

// Whether every --where KEY and --tag of `filter` can hold for some take:
// `columns` are the metadata keys the catalog's takes have (path and format
// always exist; `tags` must be there for --tag). OK, or InvalidArgument for
// the first that none has, in a person's words, naming the nearest column
// and the columns there are: "--where performr=x: no take has a column
// 'performr' (did you mean 'performer'?); the columns are performer,
// piece, style, tags, and path and format". `where_name` and `tag_name`
// name the options as the front end calls them ("--where", "--tag").
Status CheckFilterColumns(const MetadataFilter& filter,
                          const std::vector<std::string>& columns,
                          std::string_view where_name = "--where",
                          std::string_view tag_name = "--tag");

// Parses what --where takes: "KEY=VALUE" or "KEY~TEXT" (KEY normalised).
// InvalidArgument, with the expected form, for anything else.
Result<MetadataFilter::Condition> ParseWhere(const std::string& text);
// A filter from --where and --tag values; the first bad --where is the
// error.
Result<MetadataFilter> MakeFilter(const std::vector<std::string>& where,
                                  const std::vector<std::string>& tags);

}  // namespace kinesphere

#endif  // KINESPHERE_METADATA_H_
