// How a result names its take by the manifest (internal to the query
// layer): the "metadata" object of a JSON document, and the performer /
// piece / style columns of a table or CSV that some result has.
#ifndef KINESPHERE_QUERY_NAMING_H_
#define KINESPHERE_QUERY_NAMING_H_

#include <string>
#include <vector>

#include "kinesphere/metadata.h"
#include "util/json_writer.h"

namespace kinesphere::internal {

// "metadata": the performance's columns (tags as an array), as list and
// summary write them.
inline void AddMetadata(JsonWriter& w, const Metadata& m) {
  w.Key("metadata").BeginObject();
  for (const auto& [key, value] : m) {
    w.Key(key);
    if (key == "tags")
      w.Strings(SplitTags(value));
    else
      w.String(value);
  }
  w.EndObject();
}

// The naming columns (NamingColumns, metadata.h) some result has; `Match`
// has a `metadata`.
template <typename Match>
std::vector<std::string> NamingColumnsOf(const std::vector<Match>& results) {
  std::vector<const Metadata*> all;
  for (const Match& m : results) all.push_back(&m.metadata);
  return NamingColumns(all);
}

// A result's cells in `columns` ("" where it has none).
inline std::vector<std::string> Cells(const Metadata& m,
                                      const std::vector<std::string>& columns) {
  std::vector<std::string> out;
  for (const std::string& c : columns) {
    auto it = m.find(c);
    out.push_back(it == m.end() ? "" : it->second);
  }
  return out;
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_QUERY_NAMING_H_
