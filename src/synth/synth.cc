#include "synth/synth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace kinesphere::synth {
namespace {

void Append(std::string* out, const char* fmt, double a, double b, double c) {
  char buf[128];
  int n = std::snprintf(buf, sizeof buf, fmt, a, b, c);
  out->append(buf, n);
}

void Value(std::string* out, double v) {
  char buf[32];
  int n = std::snprintf(buf, sizeof buf, "%.4f ", v);
  out->append(buf, n);
}

// Dance channel `c` at `t` seconds: a sum of three sines of incommensurate
// frequencies, in [-1, 1].
class DanceWaves {
 public:
  static constexpr int kChannels = 15;
  explicit DanceWaves(std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> phase(0, 2 * M_PI);
    for (auto& c : phase_)
      for (double& p : c) p = phase(rng);
  }
  double operator()(int c, double t) const {
    static constexpr double kBase[3] = {0.13, 0.29, 0.61};  // Hz
    static constexpr double kAmp[3] = {1.0, 0.6, 0.35};
    const double m = 1 + 0.07 * c;
    double v = 0;
    for (int k = 0; k < 3; ++k)
      v += kAmp[k] * std::sin(2 * M_PI * kBase[k] * m * t + phase_[c][k]);
    return v / (kAmp[0] + kAmp[1] + kAmp[2]);
  }

 private:
  double phase_[kChannels][3];
};

void Values(std::string* out, double a, double b, double c) {
  Value(out, a);
  Value(out, b);
  Value(out, c);
}

// One frame of the dance (SynthOptions::dance), after any wrapping root's
// channels: the Hips' 6 channels, then 3 (Z X Y) per joint in file order.
bool Flipped(const SynthOptions& o, int f) {
  return std::find(o.flip_frames.begin(), o.flip_frames.end(), f) !=
         o.flip_frames.end();
}

void DanceFrame(const SynthOptions& o, const DanceWaves& w, int f,
                std::string* h) {
  const double t = f / o.fps;
  const double s = o.scale;
  Values(h, o.travel ? 10 * t * s : 0, (90 + 3 * w(9, t)) * s, 0);
  Values(h, 5 * w(10, t), 0, o.travel ? 6 * t : 0);
  Values(h, 8 * w(5, t), 12 * w(6, t), 20 * w(7, t));  // Spine
  for (int e = 0; e < o.extra_joints; ++e) Values(h, 0, 0, 0);
  Values(h, 0, 0, 0);             // Neck
  Values(h, 0, 10 * w(8, t), 0);  // Head
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1 : -1;
    const double flip = side == 0 && Flipped(o, f) ? 180 : 0;
    Values(h, sign * (45 + 40 * w(side * 3, t)) + flip, 35 * w(side * 3 + 1, t),
           0);
    Values(h, 0, -(45 + 45 * w(side * 3 + 2, t)), 0);  // ForeArm
    Values(h, 0, 0, 0);                                // Hand
  }
  for (int side = 0; side < 2; ++side) {
    Values(h, 0, 25 * w(11 + side, t), 0);          // UpLeg
    Values(h, 0, -(25 + 25 * w(13 + side, t)), 0);  // Leg
    Values(h, 0, 0, 0);                             // Foot
  }
}

}  // namespace

double SynthTheta(const SynthOptions& o, int f) {
  return 45.0 + 35.0 * std::sin(2 * M_PI * f / o.period_frames);
}

std::vector<int> SynthMaxima(const SynthOptions& o) {
  std::vector<int> r;
  for (int f = o.period_frames / 4; f < o.frames - 1; f += o.period_frames)
    if (f > 0) r.push_back(f);
  return r;
}

std::vector<int> SynthMinima(const SynthOptions& o) {
  std::vector<int> r;
  for (int f = 3 * o.period_frames / 4; f < o.frames - 1; f += o.period_frames)
    if (f > 0) r.push_back(f);
  return r;
}

std::string SynthesizeBvh(const SynthOptions& o) {
  const double s = o.scale;
  std::string h = "HIERARCHY\n";
  std::string indent;
  const bool wrap = o.z_up || o.reference_root;
  if (wrap) {
    h += "ROOT Reference\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Xrotation "
         "Yrotation\n\tJOINT Hips\n\t{\n";
    indent = "\t\t";
  } else {
    h += "ROOT Hips\n{\n";
    indent = "\t";
  }
  auto line = [&](int depth, const std::string& text) {
    h += indent;
    for (int i = 0; i < depth; ++i) h += '\t';
    h += text;
    h += '\n';
  };
  auto offset = [&](int depth, double x, double y, double z) {
    std::string t;
    Append(&t, "OFFSET %.4f %.4f %.4f", x * s, y * s, z * s);
    line(depth, t);
  };
  const std::string rot3 = "CHANNELS 3 Zrotation Xrotation Yrotation";
  // Opens a 3-channel joint at `depth` (its body at depth + 1).
  auto joint = [&](int depth, const std::string& name, double x, double y,
                   double z) {
    line(depth, "JOINT " + name);
    line(depth, "{");
    offset(depth + 1, x, y, z);
    line(depth + 1, rot3);
  };
  auto end_site = [&](int depth, double x, double y, double z) {
    line(depth, "End Site");
    line(depth, "{");
    offset(depth + 1, x, y, z);
    line(depth, "}");
  };
  // Closes the joints opened at depths from .. to (innermost first).
  auto close = [&](int from, int to) {
    for (int d = from; d >= to; --d) line(d, "}");
  };
  offset(0, 0, 0, 0);
  line(0,
       "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
       "Yrotation");
  // Torso: Spine, Neck, Head.
  joint(0, "Spine", 0, 20, 0);
  for (int e = 0; e < o.extra_joints; ++e)
    joint(1 + e, "Extra" + std::to_string(e), 0, 0.5, 0);
  if (o.extra_joints > 0) {
    end_site(1 + o.extra_joints, 0, 0.5, 0);
    close(o.extra_joints, 1);
  }
  joint(1, "Neck", 0, 25, 0);
  joint(2, "Head", 0, 15, 0);
  end_site(3, 0, 10, 0);
  close(2, 2);
  for (int side = 0; side < 2; ++side) {
    const std::string n = side == 0 ? "Left" : "Right";
    const double x = side == 0 ? 15 : -15;
    joint(2, n + "Arm", x, -5, 0);
    joint(3, n + "ForeArm", 0, -28, 0);
    joint(4, n + "Hand", 0, -25, 0);
    end_site(5, 0, -8, 0);
    close(4, 2);
  }
  close(1, 0);
  for (int side = 0; side < 2; ++side) {
    const std::string n = side == 0 ? "Left" : "Right";
    const double x = side == 0 ? 10 : -10;
    joint(0, n + "UpLeg", x, 0, 0);
    joint(1, n + "Leg", 0, -42, 0);
    joint(2, n + "Foot", 0, -40, 0);
    end_site(3, 0, -8, 15);
    close(2, 0);
  }
  if (wrap) h += "\t}\n";
  h += "}\nMOTION\n";
  h += "Frames: " + std::to_string(o.frames) + "\n";
  char ft[64];
  std::snprintf(ft, sizeof ft, "Frame Time: %.7f\n", 1.0 / o.fps);
  h += ft;

  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0,
                                         o.noise_deg > 0 ? o.noise_deg : 1);
  const DanceWaves waves(o.seed);
  h.reserve(h.size() + static_cast<std::size_t>(o.frames) *
                           (6 + 3 * (15 + o.extra_joints) + 3) * 10);
  for (int f = 0; f < o.frames; ++f) {
    if (wrap) {
      Value(&h, 0);
      Value(&h, o.z_up ? 90 : 0);  // Rx(90) maps the body's y onto z
      Value(&h, 0);
    }
    if (o.dance) {
      DanceFrame(o, waves, f, &h);
      h.back() = '\n';
      continue;
    }
    const double t = static_cast<double>(f) / o.frames;
    Value(&h, o.travel ? 150 * t * s : 0);
    Value(&h, 90 * s);
    Value(&h, o.travel ? -80 * t * s : 0);
    Value(&h, 0);
    Value(&h, 0);
    Value(&h, o.travel ? 120 * t : 0);  // heading about the up axis
    double theta = SynthTheta(o, f);
    if (o.noise_deg > 0) theta += noise(rng);
    // Spine, extras, Neck, Head
    for (int j = 0; j < 3 + o.extra_joints; ++j) {
      Value(&h, 0);
      Value(&h, 0);
      Value(&h, 0);
    }
    for (int side = 0; side < 2; ++side) {
      const double flip = side == 0 && Flipped(o, f) ? 180 : 0;
      Value(&h, side == 0 ? theta + flip : -theta);  // arm abduction about z
      Value(&h, 0);
      Value(&h, 0);
      for (int j = 0; j < 6; ++j) Value(&h, 0);  // forearm, hand
    }
    for (int j = 0; j < 6 * 3; ++j) Value(&h, 0);  // legs
    h.back() = '\n';
  }
  return h;
}

}  // namespace kinesphere::synth
