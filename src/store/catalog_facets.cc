// The catalog's facet counts (Catalog::ValueCounts): one GROUP BY over the
// metadata and one over the formats, of a set of performances passed as a
// JSON array (json_each), so that no statement grows with the set. A
// metadata column named `format` is left out: a filter's format=X is the
// take's own.
#include <sqlite3.h>

#include <algorithm>
#include <map>
#include <string>
#include <tuple>

#include "kinesphere/catalog.h"
#include "store/sqlite_stmt.h"
#include "util/text_util.h"

namespace kinesphere {

using internal::Stmt;

namespace {

// "[1,2,3]": what json_each reads the set from.
std::string JsonIds(const std::vector<std::int64_t>& ids) {
  std::string out = "[";
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (i) out += ',';
    out += std::to_string(ids[i]);
  }
  return out + "]";
}

// One value's count, merged over ASCII case.
struct Tally {
  std::string shown;  // the smallest spelling
  int count = 0;
  void Add(const std::string& value, int n) {
    if (shown.empty() || value < shown) shown = value;
    count += n;
  }
};

}  // namespace

Result<std::vector<Catalog::ValueCount>> Catalog::ValueCounts(
    const std::vector<std::int64_t>* among) {
  // lower() is SQLite's ASCII-only one, as EqualsIgnoreCase.
  static const char* kAll =
      "SELECT key, MIN(value), COUNT(*) FROM performance_metadata "
      "WHERE key != 'format' GROUP BY key, lower(value) UNION ALL "
      "SELECT 'format', MIN(format), COUNT(*) FROM performances "
      "GROUP BY lower(format)";
  static const char* kAmong =
      "SELECT key, MIN(value), COUNT(*) FROM performance_metadata "
      "WHERE key != 'format' AND "
      "performance_id IN (SELECT value FROM json_each(?1)) "
      "GROUP BY key, lower(value) UNION ALL "
      "SELECT 'format', MIN(format), COUNT(*) FROM performances "
      "WHERE id IN (SELECT value FROM json_each(?1)) GROUP BY lower(format)";
  Stmt s(db_, stmts_.get(), among ? kAmong : kAll);
  if (!s.ok()) return Error("counting metadata values");
  if (among) s.Bind(1, JsonIds(*among));
  // key -> lowered value -> tally.
  std::map<std::string, std::map<std::string, Tally>> tallies;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    const std::string key = s.Text(0), value = s.Text(1);
    const int n = static_cast<int>(s.Int(2));
    if (key == "tags") {
      for (const std::string& tag : SplitTags(value))
        tallies[key][internal::ToLower(tag)].Add(tag, n);
    } else {
      tallies[key][internal::ToLower(value)].Add(value, n);
    }
  }
  if (rc != SQLITE_DONE) return Error("counting metadata values");
  std::vector<ValueCount> out;
  for (const auto& [key, values] : tallies)
    for (const auto& [lowered, t] : values)
      out.push_back({key, t.shown, t.count});
  std::sort(out.begin(), out.end(),
            [](const ValueCount& a, const ValueCount& b) {
              return std::make_tuple(a.key, -a.count, a.value) <
                     std::make_tuple(b.key, -b.count, b.value);
            });
  return out;
}

}  // namespace kinesphere
