// AsfAmcEquivalence: "a CMU ASF/AMC take gives the same volume curve as its
// BVH conversion within 1%". No real CMU pair is available, so the test
// writes ASF/AMC pairs that describe exactly the motion of a BVH take
// (synth::SynthesizeBvh, and a variant with rotations about all three axes
// in every channel order), reads both with ReadBvh / ReadAmc and requires
// the same points (to 1e-6 cm), the same volume curve (to 1e-9 relative,
// far inside the 1% requirement) and the same extrema frames.
//
// The correspondence. BVH (bvh_reader.cc): R_J = product of J's rotation
// channels in the listed order (Zrotation Xrotation Yrotation = Rz*Rx*Ry),
// G_J = G_parent(J) * R_J, pos_C = pos_J + G_J * offset_C for every child C
// (joint or End Site) of J; the root's position channels replace its OFFSET.
// ASF/AMC (asf_amc_reader.cc, the CMU convention): L_b = L_parent(b) * C_b *
// M_b * C_b^-1 with C_b the bone's `axis` rotation ("a1 a2 a3 XYZ" => Rz(a3)
// * Ry(a2) * Rx(a1)) and M_b the product of its dof rotations, the first
// listed applied first ("dof rx ry rz" => Rz*Ry*Rx); end(b) = end(parent(b))
// + L_b * direction * length; the root: L_root = C_root * M_root * C_root^-1,
// position = its AMC translation.
// Every non-root BVH node C becomes a bone b_C with direction =
// unit(offset_C), length = |offset_C| and parent bone b_parent(C) (the root
// when parent(C) is the BVH root). Then L_{b_C} = G_parent(C) if
//   C_root * M_root * C_root^-1 = R_root,
//   M_{b_C} = I                                 when parent(C) is the root,
//   C_{b_C} * M_{b_C} * C_{b_C}^-1 = R_parent(C)  otherwise
// (induction: L_{b_C} = L_{b_P} * R_P = G_parent(P) * R_P = G_P for P =
// parent(C)), so end(b_C) = pos_P + G_P * offset_C = pos_C. A joint's
// rotation is carried by the bones of all its children (siblings share it).
// Two ways to write M:
//  * kReversedChannels: axis 0 0 0 (C = I) and the dof list is the parent's
//    rotation channels reversed (Zrotation Xrotation Yrotation => dof ry rx
//    rz, since the reader applies the first dof first), values copied from
//    the BVH text verbatim.
//  * kCmu: dof rx ry rz on every bone, as in the CMU files, optionally with
//    non-zero `axis` angles (and root orientation); M = C^-1 * R * C is
//    decomposed into Rz*Ry*Rx angles.
// Points: ASF "root" = BVH "Hips"; bone b_C is named like C, the point it
// ends at ("<joint>/End" becoming "<joint>End"), so the bone carrying a
// joint's rotation is named after its child: LeftForeArm carries LeftArm's
// abduction.
// Units: `:units length 1.0` gives cm (the BVH's unit); `:units length 0.45`
// gives CMU units (1/0.45 inch): lengths and translations are divided by
// 2.54/0.45 and the reader states Unit::kCmu, which the volume honours.
//
// fixtures/asf_amc/synth_arms.{asf,amc} are one such pair (CMU style and
// units), written by this test under KINESPHERE_REGENERATE_FIXTURES=1 and
// checked against the generator otherwise.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "formats/readers.h"
#include "kinesphere/keyframes.h"
#include "kinesphere/read.h"
#include "kinesphere/volume.h"
#include "synth/synth.h"
#include "test_support.h"

namespace kinesphere::internal {
namespace {

using ::kinesphere::testing::FixturePath;
using ::kinesphere::testing::ReadFile;

constexpr double kPi = 3.14159265358979323846;

using Mat3 = std::array<double, 9>;  // row-major
using Vec3 = std::array<double, 3>;

constexpr Mat3 kIdentity = {1, 0, 0, 0, 1, 0, 0, 0, 1};

Mat3 Mul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
  return r;
}

Mat3 Transpose(const Mat3& a) {
  return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]};
}

// Active rotation by `degrees` about axis 0 (x), 1 (y), 2 (z).
Mat3 Rot(int axis, double degrees) {
  const double t = degrees * kPi / 180.0;
  const double c = std::cos(t), s = std::sin(t);
  if (axis == 0) return {1, 0, 0, 0, c, -s, 0, s, c};
  if (axis == 1) return {c, 0, s, 0, 1, 0, -s, 0, c};
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

// Rz(v[2]) * Ry(v[1]) * Rx(v[0]): an ASF "XYZ" axis / orientation, and the
// motion rotation of "dof rx ry rz".
Mat3 EulerXyz(const Vec3& degrees) {
  return Mul(Rot(2, degrees[2]), Mul(Rot(1, degrees[1]), Rot(0, degrees[0])));
}

// The angles (degrees) of EulerXyz that give `m`.
Vec3 DecomposeXyz(const Mat3& m) {
  const double x = std::atan2(m[7], m[8]);
  const double y = std::atan2(-m[6], std::hypot(m[7], m[8]));
  const double z = std::atan2(m[3], m[0]);
  return {x * 180.0 / kPi, y * 180.0 / kPi, z * 180.0 / kPi};
}

std::string Num(double v) {
  if (v == 0) v = 0;  // no "-0"
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

// ---- A BVH take, parsed (enough for the well-formed files written here) --

struct Node {
  std::string name;  // BVH point name; "<joint>/End" for an End Site
  int parent = -1;
  bool end_site = false;
  Vec3 offset{0, 0, 0};
  std::vector<std::string> channels;  // "Xposition", "Zrotation", ...
  int first = 0;                      // index of channels[0] in a frame
};

struct Take {
  std::vector<Node> nodes;  // file order (pre-order)
  std::string frame_time;
  std::vector<std::vector<std::string>> frames;  // channel values, verbatim
};

int Axis(const std::string& channel) { return channel[0] - 'X'; }
bool IsRotation(const std::string& channel) {
  return channel.find("rotation") != std::string::npos;
}

bool ParseBvh(const std::string& text, Take* take) {
  std::istringstream in(text);
  std::string w;
  std::vector<int> open;
  int channels = 0;
  if (!(in >> w) || w != "HIERARCHY") return false;
  std::vector<Node>& nodes = take->nodes;
  while (in >> w) {
    if (w == "ROOT" || w == "JOINT" || w == "End") {
      Node n;
      n.parent = open.empty() ? -1 : open.back();
      in >> n.name;  // "Site" for an End Site
      if (w == "End") {
        if (n.parent < 0) return false;
        n.end_site = true;
        n.name = nodes[n.parent].name + "/End";
      }
      nodes.push_back(n);
    } else if (w == "{") {
      open.push_back(static_cast<int>(nodes.size()) - 1);
    } else if (w == "}") {
      if (open.empty()) return false;
      open.pop_back();
    } else if (w == "OFFSET") {
      Node& n = nodes[open.back()];
      in >> n.offset[0] >> n.offset[1] >> n.offset[2];
    } else if (w == "CHANNELS") {
      Node& n = nodes[open.back()];
      int k = 0;
      in >> k;
      n.first = channels;
      n.channels.resize(k);
      for (std::string& c : n.channels) in >> c;
      channels += k;
    } else if (w == "MOTION") {
      break;
    } else {
      return false;
    }
  }
  int frames = 0;
  in >> w >> frames >> w >> w >> take->frame_time;  // Frames: n Frame Time: t
  take->frames.assign(frames, std::vector<std::string>(channels));
  for (auto& f : take->frames)
    for (std::string& v : f) in >> v;
  return static_cast<bool>(in) && open.empty() && !nodes.empty();
}

std::string WriteBvh(const Take& t) {
  std::string h = "HIERARCHY\n";
  std::vector<int> open;
  auto indent = [&](std::size_t d) { h.append(d, '\t'); };
  auto close_to = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      open.pop_back();
      indent(open.size());
      h += "}\n";
    }
  };
  for (std::size_t i = 0; i < t.nodes.size(); ++i) {
    const Node& n = t.nodes[i];
    close_to(n.parent);
    indent(open.size());
    h += n.end_site ? "End Site" : (n.parent < 0 ? "ROOT " : "JOINT ") + n.name;
    h += "\n";
    indent(open.size());
    h += "{\n";
    open.push_back(static_cast<int>(i));
    indent(open.size());
    h += "OFFSET " + Num(n.offset[0]) + " " + Num(n.offset[1]) + " " +
         Num(n.offset[2]) + "\n";
    if (!n.end_site) {
      indent(open.size());
      h += "CHANNELS " + std::to_string(n.channels.size());
      for (const std::string& c : n.channels) h += " " + c;
      h += "\n";
    }
  }
  close_to(-1);
  h += "MOTION\nFrames: " + std::to_string(t.frames.size()) +
       "\nFrame Time: " + t.frame_time + "\n";
  for (const auto& f : t.frames) {
    for (std::size_t i = 0; i < f.size(); ++i) h += (i ? " " : "") + f[i];
    h += "\n";
  }
  return h;
}

double Value(const Take& t, int frame, const Node& n, std::size_t c) {
  return std::strtod(t.frames[frame][n.first + c].c_str(), nullptr);
}

// R_J: J's rotation channels multiplied in the listed order.
Mat3 JointRotation(const Take& t, int frame, const Node& n) {
  Mat3 r = kIdentity;
  for (std::size_t c = 0; c < n.channels.size(); ++c)
    if (IsRotation(n.channels[c]))
      r = Mul(r, Rot(Axis(n.channels[c]), Value(t, frame, n, c)));
  return r;
}

bool HasRotation(const Node& n) {
  return std::any_of(n.channels.begin(), n.channels.end(), IsRotation);
}

// ---- The equivalent ASF/AMC -------------------------------------------

enum class AsfUnits { kCentimetre, kCmu };  // :units length 1.0 / 0.45
enum class DofStyle { kReversedChannels, kCmu };

struct AsfOptions {
  std::string name = "synth";
  AsfUnits units = AsfUnits::kCentimetre;
  DofStyle dofs = DofStyle::kReversedChannels;
  bool axes = false;  // kCmu only: non-zero bone axes and root orientation
};

// BVH centimetres per ASF length unit.
double CmPerUnit(AsfUnits u) {
  return u == AsfUnits::kCmu
             ? MetresPer(Unit::kCmu) / MetresPer(Unit::kCentimetre)
             : 1.0;
}

// The ASF point name of BVH node `n` (the root is "root").
std::string AsfName(const Node& n) {
  if (n.parent < 0) return "root";
  std::string s = n.name;
  if (n.end_site) s = s.substr(0, s.size() - 4) + "End";
  return s;
}

// Deterministic, varied axis angles (degrees) for bone/root number `k`.
Vec3 AxisAngles(int k) {
  return {static_cast<double>((k * 37) % 61 - 30),
          static_cast<double>((k * 53) % 71 - 35),
          static_cast<double>((k * 29) % 41 - 20)};
}

std::string RotDof(const std::string& channel) {
  return std::string("r") + static_cast<char>('x' + Axis(channel));
}

struct AsfAmc {
  std::string asf, amc;
};

AsfAmc ToAsfAmc(const Take& t, const AsfOptions& o) {
  const double u = CmPerUnit(o.units);
  const bool cmu = o.dofs == DofStyle::kCmu;
  const bool axes = cmu && o.axes;
  const std::vector<Node>& nodes = t.nodes;
  const Node& root = nodes[0];
  // Hips position per frame: OFFSET with position channels replacing.
  auto root_position = [&](int f) {
    Vec3 p = root.offset;
    for (std::size_t c = 0; c < root.channels.size(); ++c)
      if (!IsRotation(root.channels[c]))
        p[Axis(root.channels[c])] = Value(t, f, root, c);
    return p;
  };
  // Bone b_C carries R_parent(C) when the parent is not the root.
  auto carries = [&](const Node& n) {
    return n.parent > 0 && HasRotation(nodes[n.parent]);
  };
  auto axis_of = [&](std::size_t i) {  // node index; 0 = the root
    return axes ? AxisAngles(static_cast<int>(i) + 1) : Vec3{0, 0, 0};
  };

  std::string a;
  a += "# Generated by tests/asf_amc_equivalence_test.cc: the same motion as\n";
  a += "# the BVH take it was converted from (see the test for the mapping).\n";
  a += ":version 1.10\n:name " + o.name + "\n:units\n  mass 1.0\n";
  a += o.units == AsfUnits::kCmu ? "  length 0.45\n" : "  length 1.0\n";
  a += "  angle deg\n:documentation\n";
  a += "  Synthetic Kinesphere take (not from any capture).\n";
  // Root.
  std::vector<std::string> root_order;
  std::vector<int> root_channel;  // BVH channel index per root_order entry
  if (cmu) {
    root_order = {"TX", "TY", "TZ", "RX", "RY", "RZ"};
  } else {
    for (std::size_t c = 0; c < root.channels.size(); ++c) {
      if (!IsRotation(root.channels[c])) {
        root_order.push_back(std::string("T") + root.channels[c][0]);
        root_channel.push_back(static_cast<int>(c));
      }
    }
    for (std::size_t c = root.channels.size(); c-- > 0;) {
      if (IsRotation(root.channels[c])) {
        root_order.push_back(std::string("R") + root.channels[c][0]);
        root_channel.push_back(static_cast<int>(c));
      }
    }
  }
  a += ":root\n  order";
  for (const std::string& s : root_order) a += " " + s;
  const Vec3 ro = axis_of(0);
  a += "\n  axis XYZ\n  position " + Num(root.offset[0] / u) + " " +
       Num(root.offset[1] / u) + " " + Num(root.offset[2] / u) +
       "\n  orientation " + Num(ro[0]) + " " + Num(ro[1]) + " " + Num(ro[2]) +
       "\n";
  // Bones.
  a += ":bonedata\n";
  std::vector<std::size_t> with_dofs;
  for (std::size_t i = 1; i < nodes.size(); ++i) {
    const Node& n = nodes[i];
    const double len =
        std::sqrt(n.offset[0] * n.offset[0] + n.offset[1] * n.offset[1] +
                  n.offset[2] * n.offset[2]);
    const Vec3 d =
        len > 0 ? Vec3{n.offset[0] / len, n.offset[1] / len, n.offset[2] / len}
                : Vec3{0, 0, 0};
    const Vec3 ax = axis_of(i);
    a += "  begin\n    id " + std::to_string(i) + "\n    name " + AsfName(n) +
         "\n    direction " + Num(d[0]) + " " + Num(d[1]) + " " + Num(d[2]) +
         "\n    length " + Num(len / u) + "\n    axis " + Num(ax[0]) + " " +
         Num(ax[1]) + " " + Num(ax[2]) + " XYZ\n";
    if (carries(n)) {
      with_dofs.push_back(i);
      std::vector<std::string> dofs;
      if (cmu) {
        dofs = {"rx", "ry", "rz"};
      } else {
        const Node& p = nodes[n.parent];
        for (std::size_t c = p.channels.size(); c-- > 0;)
          if (IsRotation(p.channels[c])) dofs.push_back(RotDof(p.channels[c]));
      }
      a += "    dof";
      for (const std::string& s : dofs) a += " " + s;
      a += "\n    limits";
      for (std::size_t k = 0; k < dofs.size(); ++k)
        a += std::string(k ? "\n          " : " ") + "(-180.0 180.0)";
      a += "\n";
    }
    a += "  end\n";
  }
  a += ":hierarchy\n  begin\n";
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    std::string line;
    for (std::size_t k = i + 1; k < nodes.size(); ++k)
      if (nodes[k].parent == static_cast<int>(i))
        line += " " + AsfName(nodes[k]);
    if (!line.empty()) a += "    " + AsfName(nodes[i]) + line + "\n";
  }
  a += "  end\n";

  // Motion.
  std::string m = "#!OML:ASF " + o.name + ".asf\n:FULLY-SPECIFIED\n:DEGREES\n";
  const Mat3 root_c = EulerXyz(ro);
  for (int f = 0; f < static_cast<int>(t.frames.size()); ++f) {
    m += std::to_string(f + 1) + "\nroot";
    if (cmu) {
      const Vec3 p = root_position(f);
      const Vec3 r = DecomposeXyz(
          Mul(Transpose(root_c), Mul(JointRotation(t, f, root), root_c)));
      for (double v : {p[0] / u, p[1] / u, p[2] / u, r[0], r[1], r[2]})
        m += " " + Num(v);
    } else {
      for (std::size_t k = 0; k < root_order.size(); ++k) {
        const std::string& v = t.frames[f][root.first + root_channel[k]];
        m += " " + (root_order[k][0] == 'T' && u != 1.0
                        ? Num(std::strtod(v.c_str(), nullptr) / u)
                        : v);
      }
    }
    m += "\n";
    for (std::size_t i : with_dofs) {
      const Node& n = nodes[i];
      const Node& p = nodes[n.parent];
      m += AsfName(n);
      if (cmu) {
        const Mat3 c = EulerXyz(axis_of(i));
        const Vec3 r =
            DecomposeXyz(Mul(Transpose(c), Mul(JointRotation(t, f, p), c)));
        for (double v : r) m += " " + Num(v);
      } else {
        for (std::size_t c = p.channels.size(); c-- > 0;)
          if (IsRotation(p.channels[c])) m += " " + t.frames[f][p.first + c];
      }
      m += "\n";
    }
  }
  return {a, m};
}

// ---- A variant with rotations about all three axes ---------------------

// The take with every joint's rotation channels in one of the six orders
// (by joint) and, on top of the original angles, a wobble about every axis.
Take MultiAxis(const Take& in) {
  static const char* const kOrders[6] = {"ZXY", "XYZ", "YZX",
                                         "ZYX", "XZY", "YXZ"};
  Take t = in;
  for (int f = 0; f < static_cast<int>(in.frames.size()); ++f) {
    for (std::size_t i = 0; i < in.nodes.size(); ++i) {
      const Node& old = in.nodes[i];
      if (!HasRotation(old)) continue;
      Vec3 angle{0, 0, 0};
      std::size_t first_rot = old.channels.size();
      for (std::size_t c = 0; c < old.channels.size(); ++c) {
        if (!IsRotation(old.channels[c])) continue;
        first_rot = std::min(first_rot, c);
        angle[Axis(old.channels[c])] = Value(in, f, old, c);
      }
      const double amp = i == 0 ? 12.0 : 25.0;
      for (int a = 0; a < 3; ++a)
        angle[a] += amp * std::sin(2 * kPi * f / (23.0 + 7 * a) +
                                   0.7 * static_cast<double>(i) + a);
      Node& n = t.nodes[i];
      const char* order = kOrders[i % 6];
      for (int k = 0; k < 3; ++k) {
        n.channels[first_rot + k] = std::string(1, order[k]) + "rotation";
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.6f", angle[order[k] - 'X']);
        t.frames[f][n.first + first_rot + k] = buf;
      }
    }
  }
  return t;
}

// ---- The comparison -----------------------------------------------------

struct Agreement {
  double max_position_cm = 0;      // over every point and frame
  double max_volume_relative = 0;  // over every frame, prism and 3-D hull
};

// Reads `bvh_text` and the pair, and checks that they are the same take.
Agreement ExpectEquivalent(const std::string& bvh_text, const AsfAmc& pair,
                           AsfUnits units, const std::string& label) {
  SCOPED_TRACE(label);
  Agreement ag;
  Result<Motion> rb = ReadBvh("synth.bvh", bvh_text);
  Result<Motion> ra = ReadAmc("synth.amc", pair.amc, "synth.asf", pair.asf);
  EXPECT_TRUE(rb.ok()) << rb.status().message();
  EXPECT_TRUE(ra.ok()) << ra.status().message();
  if (!rb.ok() || !ra.ok()) return ag;
  const Motion& b = *rb;
  const Motion& a = *ra;
  EXPECT_EQ(b.unit, Unit::kCentimetre);
  if (units == AsfUnits::kCmu) {
    EXPECT_EQ(a.unit, Unit::kCmu);
    EXPECT_EQ(a.unit_source, Provenance::kFile);
  } else {
    EXPECT_EQ(a.unit, Unit::kCentimetre);
  }
  EXPECT_EQ(a.up, b.up);
  EXPECT_EQ(a.frame_count, b.frame_count);
  EXPECT_GT(b.frame_count, 0);
  EXPECT_EQ(a.point_count(), b.point_count());
  EXPECT_TRUE(a.present.empty());
  EXPECT_TRUE(b.present.empty());
  // No warning but the assumed frame rate.
  EXPECT_EQ(a.warnings.size(), 1u);
  if (a.frame_count != b.frame_count || a.point_count() != b.point_count())
    return ag;

  // The name mapping: BVH Hips = ASF root, "J/End" = "JEnd", else the same.
  Take take;
  EXPECT_TRUE(ParseBvh(bvh_text, &take));
  std::map<std::string, int> asf_point;
  for (std::size_t p = 0; p < a.point_count(); ++p)
    asf_point[a.point_names[p]] = static_cast<int>(p);
  std::vector<int> match(b.point_count(), -1);
  for (std::size_t p = 0; p < b.point_count(); ++p) {
    const auto node =
        std::find_if(take.nodes.begin(), take.nodes.end(),
                     [&](const Node& n) { return n.name == b.point_names[p]; });
    EXPECT_NE(node, take.nodes.end()) << b.point_names[p];
    if (node == take.nodes.end()) return ag;
    const auto it = asf_point.find(AsfName(*node));
    EXPECT_NE(it, asf_point.end()) << AsfName(*node);
    if (it == asf_point.end()) return ag;
    match[p] = it->second;
    // The same skeleton: the parents correspond too.
    const int bp = b.parents[p];
    EXPECT_EQ(a.parents[it->second], bp < 0 ? -1 : match[bp])
        << b.point_names[p];
  }
  EXPECT_EQ(std::set<int>(match.begin(), match.end()).size(), match.size());

  const double u = CmPerUnit(units);
  for (int f = 0; f < b.frame_count; ++f) {
    for (std::size_t p = 0; p < b.point_count(); ++p) {
      const double* pb = b.frame(f) + 3 * p;
      const double* pa = a.frame(f) + 3 * match[p];
      for (int k = 0; k < 3; ++k)
        ag.max_position_cm =
            std::max(ag.max_position_cm, std::fabs(pa[k] * u - pb[k]));
    }
  }
  EXPECT_LT(ag.max_position_cm, 1e-6);

  for (HullKind hull : {HullKind::kPrism, HullKind::k3d}) {
    const VolumeCurve vb = ComputeVolumeCurve(b, hull);
    const VolumeCurve va = ComputeVolumeCurve(a, hull);
    EXPECT_EQ(va.volume_l.size(), vb.volume_l.size());
    if (va.volume_l.size() != vb.volume_l.size()) return ag;
    for (std::size_t f = 0; f < vb.volume_l.size(); ++f) {
      EXPECT_TRUE(std::isfinite(vb.volume_l[f]) && vb.volume_l[f] > 0) << f;
      const double rel =
          std::fabs(va.volume_l[f] - vb.volume_l[f]) / vb.volume_l[f];
      ag.max_volume_relative = std::max(ag.max_volume_relative, rel);
      EXPECT_LT(rel, 0.01) << "frame " << f;  // the requirement
    }
    const std::vector<Extremum> eb = FindExtrema(vb.volume_l);
    const std::vector<Extremum> ea = FindExtrema(va.volume_l);
    EXPECT_FALSE(eb.empty());
    EXPECT_EQ(ea.size(), eb.size()) << HullKindName(hull);
    for (std::size_t i = 0; i < std::min(ea.size(), eb.size()); ++i) {
      EXPECT_EQ(ea[i].frame, eb[i].frame) << HullKindName(hull) << " " << i;
      EXPECT_EQ(ea[i].kind, eb[i].kind) << HullKindName(hull) << " " << i;
    }
  }
  EXPECT_LT(ag.max_volume_relative, 1e-9);  // what exactness gives
  std::printf(
      "[ %s ] max position error %.3g cm, max relative volume error "
      "%.3g\n",
      label.c_str(), ag.max_position_cm, ag.max_volume_relative);
  return ag;
}

synth::SynthOptions TravelOptions() {
  synth::SynthOptions o;
  o.frames = 120;
  o.fps = 120;  // the AMC rate (the curve does not depend on it)
  o.period_frames = 40;
  o.travel = true;
  return o;
}

// The frames of the prism curve's maxima and minima.
void ExpectAnalyticExtrema(const synth::SynthOptions& o, const AsfAmc& pair) {
  Result<Motion> ra = ReadAmc("synth.amc", pair.amc, "synth.asf", pair.asf);
  ASSERT_TRUE(ra.ok()) << ra.status().message();
  std::vector<int> max, min;
  for (const Extremum& e : FindExtrema(ComputeVolumeCurve(*ra).volume_l))
    (e.kind == ExtremumKind::kMax ? max : min).push_back(e.frame);
  EXPECT_EQ(max, synth::SynthMaxima(o));
  EXPECT_EQ(min, synth::SynthMinima(o));
}

Take Parsed(const std::string& bvh) {
  Take t;
  EXPECT_TRUE(ParseBvh(bvh, &t));
  return t;
}

TEST(AsfAmcEquivalence, ParserRoundTripsTheSynthBvh) {
  // The test's own BVH reading and writing keep the take: the rewritten
  // text reads to the same positions.
  const std::string bvh = synth::SynthesizeBvh(TravelOptions());
  const Take t = Parsed(bvh);
  EXPECT_EQ(t.nodes.size(), 21u);  // 16 joints + 5 End Sites
  EXPECT_EQ(t.frames.size(), 120u);
  Result<Motion> a = ReadBvh("a.bvh", bvh);
  Result<Motion> b = ReadBvh("b.bvh", WriteBvh(t));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->point_names, b->point_names);
  EXPECT_EQ(a->positions, b->positions);
}

TEST(AsfAmcEquivalence, SynthTakeReversedChannelsCentimetres) {
  const synth::SynthOptions o = TravelOptions();
  const std::string bvh = synth::SynthesizeBvh(o);
  AsfOptions ao;
  const AsfAmc pair = ToAsfAmc(Parsed(bvh), ao);
  // Zrotation Xrotation Yrotation = Rz*Rx*Ry is the reader's dof ry rx rz.
  EXPECT_NE(pair.asf.find("dof ry rx rz"), std::string::npos);
  EXPECT_NE(pair.asf.find("order TX TY TZ RY RX RZ"), std::string::npos);
  ExpectEquivalent(bvh, pair, ao.units, "synth, dof = reversed channels, cm");
  ExpectAnalyticExtrema(o, pair);
}

TEST(AsfAmcEquivalence, SynthTakeCmuDofsAndUnits) {
  const synth::SynthOptions o = TravelOptions();
  const std::string bvh = synth::SynthesizeBvh(o);
  AsfOptions ao;
  ao.units = AsfUnits::kCmu;
  ao.dofs = DofStyle::kCmu;
  const AsfAmc pair = ToAsfAmc(Parsed(bvh), ao);
  ExpectEquivalent(bvh, pair, ao.units, "synth, dof rx ry rz, CMU units");
  ExpectAnalyticExtrema(o, pair);
  ao.axes = true;
  ExpectEquivalent(bvh, ToAsfAmc(Parsed(bvh), ao), ao.units,
                   "synth, dof rx ry rz, bone axes, CMU units");
}

TEST(AsfAmcEquivalence, SynthTakeWithExtraJointsAndNoise) {
  synth::SynthOptions o = TravelOptions();
  o.extra_joints = 3;
  o.noise_deg = 0.5;
  const std::string bvh = synth::SynthesizeBvh(o);
  AsfOptions ao;
  ExpectEquivalent(bvh, ToAsfAmc(Parsed(bvh), ao), ao.units,
                   "synth + extra joints + noise, reversed channels, cm");
}

TEST(AsfAmcEquivalence, MultiAxisRotationsInEveryOrder) {
  const Take t = MultiAxis(Parsed(synth::SynthesizeBvh(TravelOptions())));
  const std::string bvh = WriteBvh(t);
  AsfOptions ao;
  const AsfAmc reversed = ToAsfAmc(t, ao);
  // All six orders appear, the CMU one (Zrotation Yrotation Xrotation =>
  // dof rx ry rz) among them.
  for (const char* dof : {"dof ry rx rz", "dof rz ry rx", "dof rx rz ry",
                          "dof rx ry rz", "dof ry rz rx", "dof rz rx ry"})
    EXPECT_NE(reversed.asf.find(dof), std::string::npos) << dof;
  ExpectEquivalent(bvh, reversed, ao.units,
                   "multi-axis, dof = reversed channels, cm");
  ao.units = AsfUnits::kCmu;
  ao.dofs = DofStyle::kCmu;
  ao.axes = true;
  ExpectEquivalent(bvh, ToAsfAmc(t, ao), ao.units,
                   "multi-axis, dof rx ry rz, bone axes, CMU units");
}

// A non-equivalent pair is caught: the check is not vacuous.
TEST(AsfAmcEquivalence, AWrongDofOrderIsCaught) {
  const Take t = MultiAxis(Parsed(synth::SynthesizeBvh(TravelOptions())));
  AsfAmc pair = ToAsfAmc(t, AsfOptions{});
  // Take the BVH's order instead of its reverse for the first joint.
  const std::string::size_type at = pair.asf.find("dof ry rx rz");
  ASSERT_NE(at, std::string::npos);
  pair.asf.replace(at, 12, "dof rz rx ry");
  Result<Motion> b = ReadBvh("m.bvh", WriteBvh(t));
  Result<Motion> a = ReadAmc("m.amc", pair.amc, "m.asf", pair.asf);
  ASSERT_TRUE(a.ok() && b.ok());
  double worst = 0;
  for (std::size_t i = 0; i < a->positions.size(); ++i)
    worst = std::max(worst, std::fabs(a->positions[i] - b->positions[i]));
  EXPECT_GT(worst, 1.0);  // cm
}

// fixtures/asf_amc/synth_arms.{asf,amc}: a small equivalent pair in the CMU
// style (dof rx ry rz, :units length 0.45), as the generator writes it.
synth::SynthOptions FixtureOptions() {
  synth::SynthOptions o;
  o.frames = 16;
  o.fps = 120;
  o.period_frames = 8;
  o.travel = true;
  return o;
}

TEST(AsfAmcEquivalence, CommittedFixtureMatchesTheGenerator) {
  AsfOptions ao;
  ao.name = "synth_arms";
  ao.units = AsfUnits::kCmu;
  ao.dofs = DofStyle::kCmu;
  const std::string bvh = synth::SynthesizeBvh(FixtureOptions());
  const AsfAmc pair = ToAsfAmc(Parsed(bvh), ao);
  const std::string asf = FixturePath("asf_amc/synth_arms.asf");
  const std::string amc = FixturePath("asf_amc/synth_arms.amc");
  testing::MatchesFixture("asf_amc/synth_arms.asf", pair.asf);
  testing::MatchesFixture("asf_amc/synth_arms.amc", pair.amc);
  ExpectEquivalent(bvh, {ReadFile(asf), ReadFile(amc)}, ao.units,
                   "fixture synth_arms");
  ExpectAnalyticExtrema(FixtureOptions(), pair);

  // Read as a user would: the .asf beside the .amc is found, the CMU unit
  // is stated by the file and kept, and the curve is the BVH's.
  Result<Motion> m = ReadMotion(amc);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ(m->unit, Unit::kCmu);
  EXPECT_EQ(m->unit_source, Provenance::kFile);
  Result<Motion> b = ReadBvh("synth.bvh", bvh);
  ASSERT_TRUE(b.ok());
  const VolumeCurve vm = ComputeVolumeCurve(*m);
  const VolumeCurve vb = ComputeVolumeCurve(*b);
  ASSERT_EQ(vm.volume_l.size(), vb.volume_l.size());
  for (std::size_t f = 0; f < vb.volume_l.size(); ++f)
    EXPECT_NEAR(vm.volume_l[f], vb.volume_l[f], 1e-9 * vb.volume_l[f]) << f;
}

}  // namespace
}  // namespace kinesphere::internal
