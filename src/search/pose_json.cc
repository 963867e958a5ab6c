#include "search/pose_json.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <vector>

#include "kinesphere/units.h"

namespace kinesphere::internal {

using nlohmann::json;

Result<Motion> ParsePoseJson(const std::string& text, const std::string& path) {
  // Duplicate keys would silently keep one of two values: refuse them.
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  json j = json::parse(
      text,
      [&](int, json::parse_event_t event, json& parsed) {
        if (event == json::parse_event_t::object_start) {
          keys.emplace_back();
        } else if (event == json::parse_event_t::object_end) {
          if (!keys.empty()) keys.pop_back();
        } else if (event == json::parse_event_t::key && !keys.empty() &&
                   !keys.back().insert(parsed.get<std::string>()).second &&
                   duplicate.empty()) {
          duplicate = parsed.get<std::string>();
        }
        return true;
      },
      false);
  if (j.is_discarded()) {
    // Again with exceptions, for where it went wrong.
    std::size_t byte = 0;
    std::string what = "not valid JSON";
    try {
      const json again = json::parse(text);
      (void)again;
    } catch (const json::parse_error& e) {
      byte = e.byte;
      what = e.what();
      if (const std::size_t at = what.find("syntax error");
          at != std::string::npos)
        what = what.substr(at);
    }
    int line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    return Status::InvalidArgument(path + ":" + std::to_string(line) + ":" +
                                   std::to_string(column) +
                                   ": not valid JSON (" + what + ")");
  }
  if (!duplicate.empty())
    return Status::InvalidArgument(path + ": the key \"" + duplicate +
                                   "\" appears twice in one object");
  if (!j.is_object() || !j.contains("joints") || !j["joints"].is_object())
    return Status::InvalidArgument(
        path +
        ": expected {\"unit\": \"cm\", \"up\": \"y\", \"joints\": "
        "{\"Hips\": [x, y, z], ...}}");
  Motion m;
  m.format = "json";
  m.fps = 1;
  m.frame_count = 1;
  if (!j.contains("unit") || !j["unit"].is_string())
    return Status::InvalidArgument(path +
                                   ": \"unit\" is missing (mm, cm, m, "
                                   "in or cmu)");
  const std::string unit = j["unit"].get<std::string>();
  std::optional<Unit> u = ParseUnit(unit);
  if (!u)
    return Status::InvalidArgument(path + ": unknown unit '" + unit +
                                   "' (expected mm, cm, m, in or cmu)");
  m.unit = *u;
  std::string up = "y";
  if (j.contains("up")) {
    if (!j["up"].is_string())
      return Status::InvalidArgument(path +
                                     ": \"up\" must be \"y\", \"z\" "
                                     "or \"x\"");
    up = j["up"].get<std::string>();
  }
  std::optional<UpAxis> a = ParseUpAxis(up);
  if (!a)
    return Status::InvalidArgument(path + ": unknown up axis '" + up +
                                   "' (y, z or x)");
  m.up = *a;
  for (const auto& [name, v] : j["joints"].items()) {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() ||
        !v[1].is_number() || !v[2].is_number())
      return Status::InvalidArgument(path + ": joint '" + name +
                                     "' must be [x, y, z] numbers");
    m.point_names.push_back(name);
    for (int i = 0; i < 3; ++i) {
      const double c = v[i].get<double>();
      if (!std::isfinite(c) || std::fabs(c) > kMaxPoseJsonCoordinate) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "' has the coordinate %g, beyond any body (at most "
                      "%g %s from the origin)",
                      c, kMaxPoseJsonCoordinate, unit.c_str());
        return Status::InvalidArgument(path + ": joint '" + name + buf);
      }
      m.positions.push_back(c);
    }
  }
  return m;
}

}  // namespace kinesphere::internal
