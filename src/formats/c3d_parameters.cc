// The C3D parameter section (internal): see c3d_parameters.h.
#include "formats/c3d_parameters.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

namespace kinesphere::internal::c3d {

Status Corrupt(const std::string& path, std::size_t offset,
               const std::string& why) {
  return Status::Corrupt(path + ": byte " + std::to_string(offset) + ": " +
                         why);
}

std::string Upper(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string Trim(std::string_view s) {
  auto junk = [](char c) {
    return c == '\0' || std::isspace(static_cast<unsigned char>(c));
  };
  std::size_t b = 0, e = s.size();
  while (b < e && junk(s[b])) ++b;
  while (e > b && junk(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

std::optional<double> Params::Number(const Bytes& b, const std::string& key,
                                     bool as_unsigned,
                                     std::size_t index) const {
  const Param* p = Find(key);
  if (!p || index >= p->count) return std::nullopt;
  switch (p->type) {
    case 1:
      return static_cast<double>(b.U8(p->data + index));
    case 2:
      return as_unsigned ? static_cast<double>(b.U16(p->data + 2 * index))
                         : static_cast<double>(b.I16(p->data + 2 * index));
    case 4:
      return b.F32(p->data + 4 * index);
    default:
      return std::nullopt;
  }
}

std::optional<std::vector<std::string>> Params::Strings(
    std::string_view bytes, const std::string& key) const {
  const Param* p = Find(key);
  if (!p || p->type != -1) return std::nullopt;
  std::vector<std::string> out;
  if (p->dims.empty()) {
    out.push_back(Trim(bytes.substr(p->data, p->count)));
    return out;
  }
  const std::size_t len = static_cast<std::size_t>(p->dims[0]);
  if (len == 0) return out;
  const std::size_t n = p->count / len;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(Trim(bytes.substr(p->data + i * len, len)));
  return out;
}

namespace {

// A parameter's type, dimensions and data, from `at` (just after its
// next-record offset) on; `name` is printable, for messages.
Status ReadParameterData(const std::string& path, const Bytes& b,
                         std::size_t at, const std::string& name, Param* p) {
  if (!b.Has(at, 2))
    return Corrupt(path, at, "parameter '" + name + "' is truncated");
  p->type = b.I8(at);
  if (p->type != -1 && p->type != 1 && p->type != 2 && p->type != 4)
    return Corrupt(path, at,
                   "parameter '" + name + "' has unknown type " +
                       std::to_string(p->type) + " (expected -1, 1, 2 or 4)");
  const int ndims = b.U8(at + 1);
  at += 2;
  if (!b.Has(at, static_cast<std::size_t>(ndims)))
    return Corrupt(path, at,
                   "parameter '" + name + "' dimensions are truncated");
  std::size_t count = 1;
  for (int d = 0; d < ndims; ++d) {
    const int dim = b.U8(at + d);
    p->dims.push_back(dim);
    count *= static_cast<std::size_t>(dim);
    // Saturate (255 dimensions of 255 would overflow); fails below.
    count = std::min<std::size_t>(count, std::size_t{1} << 40);
  }
  at += ndims;
  const std::size_t elem = static_cast<std::size_t>(std::abs(p->type));
  if (count > b.size() || !b.Has(at, count * elem))
    return Corrupt(path, at,
                   "parameter '" + name + "' data (" + std::to_string(count) +
                       " x " + std::to_string(elem) +
                       " bytes) run past the end of the file");
  p->data = at;
  p->count = count;
  return Status::Ok();
}

}  // namespace

Status ReadParameters(const std::string& path, std::string_view bytes,
                      const Bytes& b, std::size_t start, std::size_t end,
                      Params* params, std::vector<std::string>* warnings) {
  // Records begin after the 4-byte parameter header. Group ids are resolved
  // after the walk because a parameter may precede its group.
  std::map<int, std::string> group_names;
  struct Pending {
    int group;
    std::string name;
    Param param;
  };
  std::vector<Pending> pending;
  std::size_t pos = start + 4;
  while (true) {
    if (pos >= end || !b.Has(pos, 2)) break;  // past the section: the end
    const int name_len = std::abs(static_cast<int>(b.I8(pos)));
    const int group = b.I8(pos + 1);
    if (name_len == 0 || group == 0) break;
    const std::size_t name_at = pos + 2;
    const std::size_t next_at = name_at + name_len;
    if (!b.Has(name_at, static_cast<std::size_t>(name_len) + 2))
      return Corrupt(path, pos,
                     "parameter record runs past the end of the file");
    const std::string name = Upper(Trim(bytes.substr(name_at, name_len)));
    std::string printable = name;
    for (char& c : printable)
      if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
    const int next = b.I16(next_at);
    const std::size_t next_pos =
        next_at + static_cast<std::size_t>(next < 0 ? 0 : next);
    // A pointer leaving the section ends the walk after this record (SGI
    // sgi_int.c3d's last record points past the end of the file).
    const bool last = next <= 0 || next_pos >= end;
    if (next < 0 || (next != 0 && next_pos >= end))
      warnings->push_back(
          path + ": parameter record '" + printable + "' (byte " +
          std::to_string(pos) + ") points to byte " +
          std::to_string(static_cast<long long>(next_at) + next) +
          ", outside the parameter section (bytes " + std::to_string(start) +
          "-" + std::to_string(end) + "); taken as the last record");
    if (group < 0) {
      group_names[-group] = name;
    } else {
      Param p;
      KINESPHERE_RETURN_IF_ERROR(
          ReadParameterData(path, b, next_at + 2, printable, &p));
      const std::size_t data_end =
          p.data + p.count * static_cast<std::size_t>(std::abs(p.type));
      if (!last && next_pos < data_end)
        return Corrupt(path, next_at,
                       "parameter '" + printable +
                           "' next-record offset points inside its own data");
      pending.push_back({group, name, std::move(p)});
    }
    if (last || next_pos <= pos) break;
    pos = next_pos;
  }
  for (auto& [id, name] : group_names) params->groups.insert(name);
  for (Pending& p : pending) {
    auto it = group_names.find(p.group);
    const std::string group =
        it == group_names.end() ? "#" + std::to_string(p.group) : it->second;
    params->by_key.emplace(group + ":" + p.name, std::move(p.param));
  }
  return Status::Ok();
}

}  // namespace kinesphere::internal::c3d
