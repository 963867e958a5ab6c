// A performance's metadata as every JSON document of the query layer
// writes it (internal): each column's text, tags as an array of tags.
#ifndef KINESPHERE_QUERY_METADATA_JSON_H_
#define KINESPHERE_QUERY_METADATA_JSON_H_

#include <nlohmann/json.hpp>

#include "kinesphere/metadata.h"

namespace kinesphere::internal {

inline nlohmann::json MetadataJson(const Metadata& m) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, value] : m)
    j[key] = key == "tags" ? nlohmann::json(SplitTags(value))
                           : nlohmann::json(value);
  return j;
}

}  // namespace kinesphere::internal

#endif  // KINESPHERE_QUERY_METADATA_JSON_H_
