// RewriteBvh and the warp knots (synth/synth.h): time-warped, resampled,
// moved / turned / scaled copies of a BVH take, for the comparison tests.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "synth/synth.h"
#include "util/mat3.h"

namespace kinesphere::synth {
namespace {

using internal::AxisRotation;
using internal::Mat3;
using internal::Mul;

// Channel kinds in a BVH CHANNELS list: 0-2 position x/y/z, 3-5 rotation
// about x/y/z.
struct Channel {
  int joint = 0;
  int kind = 0;
};

struct Joint {
  bool root = false;
  std::vector<int> channels;  // indices into the frame's values
};

bool ChannelKind(const std::string& name, int* kind) {
  static const char* kNames[6] = {"Xposition", "Yposition", "Zposition",
                                  "Xrotation", "Yrotation", "Zrotation"};
  for (int k = 0; k < 6; ++k)
    if (name == kNames[k]) {
      *kind = k;
      return true;
    }
  return false;
}

double WrapDegrees(double d) {
  d = std::fmod(d + 180.0, 360.0);
  if (d < 0) d += 360.0;
  return d - 180.0;
}

// Euler angles (radians) of `r` = R_i(a) R_j(b) R_k(c) for the axis order
// (i, j, k), a permutation of (0, 1, 2).
std::array<double, 3> Decompose(const Mat3& r, int i, int j, int k) {
  const double s = (j - i + 3) % 3 == 1 ? 1.0 : -1.0;
  auto at = [&](int row, int col) { return r[row * 3 + col]; };
  const double b = std::asin(std::clamp(s * at(i, k), -1.0, 1.0));
  const double a = std::atan2(-s * at(j, k), at(k, k));
  const double c = std::atan2(-s * at(i, j), at(i, i));
  return {a, b, c};
}

std::string Format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5f", v);
  return buf;
}

// The number after the ':' of "Frames: 12" / "Frame Time: 0.0333".
bool NumberAfterColon(const std::string& line, double* v) {
  const std::size_t c = line.find(':');
  if (c == std::string::npos) return false;
  std::istringstream in(line.substr(c + 1));
  return static_cast<bool>(in >> *v);
}

}  // namespace

double SourceTime(const WarpKnots& knots, double copy_s) {
  if (knots.empty()) return copy_s;
  if (copy_s <= knots.front().first) return knots.front().second;
  for (std::size_t i = 1; i < knots.size(); ++i) {
    const auto& [c0, s0] = knots[i - 1];
    const auto& [c1, s1] = knots[i];
    if (copy_s <= c1) return s0 + (s1 - s0) * (copy_s - c0) / (c1 - c0);
  }
  return knots.back().second;
}

double CopyTime(const WarpKnots& knots, double source_s) {
  if (knots.empty()) return source_s;
  if (source_s <= knots.front().second) return knots.front().first;
  for (std::size_t i = 1; i < knots.size(); ++i) {
    const auto& [c0, s0] = knots[i - 1];
    const auto& [c1, s1] = knots[i];
    if (source_s <= s1 && s1 > s0)
      return c0 + (c1 - c0) * (source_s - s0) / (s1 - s0);
  }
  return knots.back().first;
}

namespace {

// A BVH read for rewriting: the hierarchy's text (offsets already scaled),
// its joints and channels, and the frames' values.
struct SourceBvh {
  std::string hierarchy;  // up to and including the MOTION line
  std::vector<Joint> joints;
  std::vector<Channel> channels;
  std::vector<double> values;  // frames x channels
  int frames = 0;
  double frame_time = 0;
};

bool ReadHierarchy(const std::vector<std::string>& lines, double scale,
                   std::size_t* li, SourceBvh* bvh, std::string* error) {
  bool motion = false;
  for (; *li < lines.size() && !motion; ++*li) {
    const std::string& line = lines[*li];
    std::istringstream ls(line);
    std::string w;
    ls >> w;
    if (w == "ROOT" || w == "JOINT") {
      bvh->joints.push_back({w == "ROOT", {}});
    } else if (w == "OFFSET") {
      double v[3];
      if (!(ls >> v[0] >> v[1] >> v[2])) {
        *error = "line " + std::to_string(*li + 1) + ": OFFSET needs 3 numbers";
        return false;
      }
      bvh->hierarchy += line.substr(0, line.find_first_not_of(" \t")) +
                        "OFFSET " + Format(v[0] * scale) + ' ' +
                        Format(v[1] * scale) + ' ' + Format(v[2] * scale) +
                        '\n';
      continue;
    } else if (w == "CHANNELS") {
      int n = 0;
      ls >> n;
      if (bvh->joints.empty()) {
        *error =
            "line " + std::to_string(*li + 1) + ": CHANNELS outside a joint";
        return false;
      }
      for (int c = 0; c < n; ++c) {
        std::string name;
        int kind = 0;
        if (!(ls >> name) || !ChannelKind(name, &kind)) {
          *error = "line " + std::to_string(*li + 1) + ": bad channel '" +
                   name + "'";
          return false;
        }
        bvh->joints.back().channels.push_back(
            static_cast<int>(bvh->channels.size()));
        bvh->channels.push_back(
            {static_cast<int>(bvh->joints.size()) - 1, kind});
      }
    } else if (w == "MOTION") {
      motion = true;
    }
    bvh->hierarchy += line + '\n';
  }
  if (!motion) {
    *error = "no MOTION section with Frames: and Frame Time:";
    return false;
  }
  return true;
}

bool ReadSource(const std::string& source, double scale, SourceBvh* bvh,
                std::string* error) {
  std::vector<std::string> lines;
  {
    std::istringstream in(source);
    for (std::string l; std::getline(in, l);) {
      if (!l.empty() && l.back() == '\r') l.pop_back();
      lines.push_back(l);
    }
  }
  std::size_t li = 0;
  if (!ReadHierarchy(lines, scale, &li, bvh, error)) return false;
  double frames = 0;
  if (li + 1 >= lines.size() || !NumberAfterColon(lines[li], &frames) ||
      !NumberAfterColon(lines[li + 1], &bvh->frame_time) ||
      !(bvh->frame_time > 0)) {
    *error = "no MOTION section with Frames: and Frame Time:";
    return false;
  }
  li += 2;
  const std::size_t C = bvh->channels.size();
  for (; li < lines.size(); ++li) {
    std::istringstream ls(lines[li]);
    std::size_t count = 0;
    for (double v; ls >> v; ++count) bvh->values.push_back(v);
    if (count == 0) continue;
    if (count != C) {
      *error = "line " + std::to_string(li + 1) + ": " + std::to_string(count) +
               " values for " + std::to_string(C) + " channels";
      return false;
    }
    ++bvh->frames;
  }
  if (bvh->frames == 0) {
    *error = "no frames";
    return false;
  }
  return true;
}

// A root to move or turn: its 3 position and 3 rotation channels.
struct Placed {
  int pos[3] = {-1, -1, -1};
  std::vector<int> rot;  // channel indices in order
};

bool PlacedRoots(const SourceBvh& bvh, std::vector<Placed>* roots,
                 std::string* error) {
  for (const Joint& j : bvh.joints) {
    if (!j.root) continue;
    Placed p;
    for (int c : j.channels) {
      if (bvh.channels[c].kind < 3)
        p.pos[bvh.channels[c].kind] = c;
      else
        p.rot.push_back(c);
    }
    bool axes[3] = {false, false, false};
    for (int c : p.rot) axes[bvh.channels[c].kind - 3] = true;
    if (p.pos[0] < 0 || p.pos[1] < 0 || p.pos[2] < 0 || p.rot.size() != 3 ||
        !axes[0] || !axes[1] || !axes[2]) {
      *error =
          "a ROOT without 3 position and 3 rotation channels cannot "
          "be moved or turned";
      return false;
    }
    roots->push_back(p);
  }
  return true;
}

// Moves and turns each root of one frame's values `v` by o's offset and yaw.
void Place(const std::vector<Placed>& roots,
           const std::vector<Channel>& channels, const Mat3& yaw,
           const RewriteOptions& o, std::vector<double>* v) {
  for (const Placed& p : roots) {
    double* f = v->data();
    const double x = f[p.pos[0]], y = f[p.pos[1]], z = f[p.pos[2]];
    for (int r = 0; r < 3; ++r)
      f[p.pos[r]] = yaw[r * 3] * x + yaw[r * 3 + 1] * y + yaw[r * 3 + 2] * z +
                    o.offset[r];
    Mat3 rot = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int c : p.rot)
      rot = Mul(rot, AxisRotation(channels[c].kind - 3, f[c] * M_PI / 180));
    const std::array<double, 3> e =
        Decompose(Mul(yaw, rot), channels[p.rot[0]].kind - 3,
                  channels[p.rot[1]].kind - 3, channels[p.rot[2]].kind - 3);
    for (int r = 0; r < 3; ++r) f[p.rot[r]] = e[r] * 180 / M_PI;
  }
}

}  // namespace

std::string RewriteBvh(const std::string& source, const RewriteOptions& o,
                       std::string* error) {
  SourceBvh bvh;
  if (!ReadSource(source, o.scale, &bvh, error)) return "";
  const bool place = o.yaw_deg != 0 || o.offset != std::array<double, 3>{};
  std::vector<Placed> roots;
  if (place && !PlacedRoots(bvh, &roots, error)) return "";
  const std::vector<Channel>& channels = bvh.channels;
  const std::size_t C = channels.size();
  const int n = bvh.frames;
  const double src_fps = 1.0 / bvh.frame_time;
  const double fps = o.fps > 0 ? o.fps : src_fps;
  const double duration = CopyTime(o.knots, (n - 1) / src_fps);
  // (A "Frame Time" rounded to 7 digits must not lose the last frame.)
  const int count =
      static_cast<int>(std::floor(duration * fps * (1 + 2e-6) + 1e-3)) + 1;
  std::string out = std::move(bvh.hierarchy);
  out += "Frames: " + std::to_string(count) + "\n";
  char ft[64];
  std::snprintf(ft, sizeof ft, "Frame Time: %.7f\n", 1.0 / fps);
  out += ft;
  const Mat3 yaw = AxisRotation(1, o.yaw_deg * M_PI / 180.0);
  std::vector<double> v(C);
  for (int k = 0; k < count; ++k) {
    const double u =
        std::clamp(SourceTime(o.knots, k / fps) * src_fps, 0.0, n - 1.0);
    const int i0 = std::min(static_cast<int>(u), n - 1);
    const int i1 = std::min(i0 + 1, n - 1);
    const double a = u - i0;
    const double* v0 = &bvh.values[static_cast<std::size_t>(i0) * C];
    const double* v1 = &bvh.values[static_cast<std::size_t>(i1) * C];
    for (std::size_t c = 0; c < C; ++c) {
      if (channels[c].kind < 3)
        v[c] = (v0[c] + a * (v1[c] - v0[c])) * o.scale;
      else
        v[c] = v0[c] + a * WrapDegrees(v1[c] - v0[c]);
    }
    Place(roots, channels, yaw, o, &v);
    for (std::size_t c = 0; c < C; ++c) {
      out += Format(v[c]);
      out += c + 1 < C ? ' ' : '\n';
    }
  }
  return out;
}

}  // namespace kinesphere::synth
