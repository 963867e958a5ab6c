// Marker maps: a CSV of label,joint[,weight] onto the canonical body
// (include/kinesphere/descriptor.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "pose/skeleton_map_internal.h"
#include "util/nearest_name.h"

namespace kinesphere {
namespace {

std::string Trim(std::string s) {
  const auto space = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '"';
  };
  while (!s.empty() && space(s.back())) s.pop_back();
  std::size_t b = 0;
  while (b < s.size() && space(s[b])) ++b;
  return s.substr(b);
}

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(Trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(Trim(cur));
  return out;
}

std::vector<std::string> JointNames() {
  std::vector<std::string> names;
  for (int j = 0; j < kCanonicalJointCount; ++j)
    names.emplace_back(CanonicalJointName(static_cast<CanonicalJoint>(j)));
  return names;
}

}  // namespace

Result<MarkerMap> ParseMarkerMap(const std::string& text,
                                 const std::string& path) {
  MarkerMap map;
  map.path = path;
  const std::vector<std::string> joints = JointNames();
  std::size_t start = 0;
  for (int line = 1; start < text.size() || (start == 0 && !text.empty());
       ++line) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string raw = Trim(text.substr(start, end - start));
    start = end + 1;
    const std::string where = path + ":" + std::to_string(line) + ": ";
    if (raw.empty() || raw[0] == '#') {
      if (end >= text.size()) break;
      continue;
    }
    const std::vector<std::string> f = Fields(raw);
    if (line == 1 && f.size() >= 2 && f[0] == "label" && f[1] == "joint") {
      if (end >= text.size()) break;
      continue;
    }
    if (f.size() < 2 || f.size() > 3 || f[0].empty())
      return Status::InvalidArgument(where + "expected label,joint[,weight] (" +
                                     std::to_string(f.size()) + " fields)");
    MarkerMapEntry e;
    e.label = f[0];
    e.line = line;
    if (f.size() == 3 && !f[2].empty()) {
      char* stop = nullptr;
      e.weight = std::strtod(f[2].c_str(), &stop);
      if (stop == f[2].c_str() || *stop != '\0' || !std::isfinite(e.weight))
        return Status::InvalidArgument(where + "the weight '" + f[2] +
                                       "' is not a number");
    }
    if (f[1].empty()) {  // a template's blank: not mapped
      if (end >= text.size()) break;
      continue;
    }
    auto it = std::find(joints.begin(), joints.end(), f[1]);
    if (it == joints.end()) {
      const std::string near = internal::NearestName(f[1], joints);
      map.warnings.push_back(
          where + "'" + f[1] + "' is not a canonical joint name" +
          (near.empty() ? "" : "; did you mean '" + near + "'?") +
          " (the line is left out)");
    } else {
      e.joint = static_cast<CanonicalJoint>(it - joints.begin());
      map.entries.push_back(e);
    }
    if (end >= text.size()) break;
  }
  return map;
}

Result<SkeletonMap> ApplyMarkerMap(const MarkerMap& map,
                                   const std::vector<std::string>& names,
                                   std::vector<std::string>* warnings) {
  std::vector<std::vector<std::string>> keys;
  for (const std::string& n : names)
    keys.push_back(internal::MarkerLabelKeys(n));
  std::array<internal::JointWeights, kCanonicalJointCount> joints;
  std::array<double, kCanonicalJointCount> sums{};
  for (const MarkerMapEntry& e : map.entries) {
    const std::string key = internal::MarkerLabelKeys(e.label).front();
    bool found = false;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i].front() != key) continue;
      joints[static_cast<int>(e.joint)].emplace_back(static_cast<int>(i),
                                                     e.weight);
      sums[static_cast<int>(e.joint)] += e.weight;
      found = true;
    }
    if (!found && warnings)
      warnings->push_back(map.path + ":" + std::to_string(e.line) +
                          ": no marker '" + e.label + "' in the file");
  }
  for (int j = 0; j < kCanonicalJointCount; ++j) {
    if (joints[j].empty()) continue;
    if (std::abs(sums[j]) < 1e-9) {
      if (warnings)
        warnings->push_back(
            map.path + ": the weights of " +
            std::string(CanonicalJointName(static_cast<CanonicalJoint>(j))) +
            " sum to 0 (the joint is left out)");
      joints[j].clear();
      continue;
    }
    for (auto& [i, w] : joints[j]) w /= sums[j];
  }
  SkeletonMap out;
  out.source = SkeletonMap::Source::kMarkers;
  const std::vector<std::string> missing =
      internal::FinishMarkerMap(&joints, &out);
  if (missing.empty() || internal::UsablePartialMap(out)) return out;
  std::string list;
  for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
  return Status::InvalidArgument(
      "cannot map the points onto the canonical "
      "body by " +
      map.path + ": no markers for " + list);
}

}  // namespace kinesphere
