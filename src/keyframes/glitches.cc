// FindGlitches, GlitchFrames, WithoutGlitches and GlitchWarning
// (kinesphere/glitches.h).
#include "kinesphere/glitches.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

namespace kinesphere {
namespace {

double Distance(const Motion& m, int f, int g, std::size_t p, double metres) {
  const double* a = m.frame(f) + 3 * p;
  const double* b = m.frame(g) + 3 * p;
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz) * metres;
}

// Whether point p is present at every frame of [a, b].
bool PresentThrough(const Motion& m, int a, int b, std::size_t p) {
  for (int f = a; f <= b; ++f)
    if (!m.is_present(f, p)) return false;
  return true;
}

// "100, 300-301 and 4 more": the runs of `frames`, the first kShown.
std::string FrameSpans(const std::set<int>& frames, int* runs = nullptr) {
  std::vector<std::pair<int, int>> spans;  // [first, last]
  for (int f : frames) {
    if (!spans.empty() && spans.back().second + 1 == f)
      spans.back().second = f;
    else
      spans.push_back({f, f});
  }
  constexpr std::size_t kShown = 12;
  std::string out;
  for (std::size_t i = 0; i < spans.size() && i < kShown; ++i) {
    out += (i ? ", " : "") + std::to_string(spans[i].first);
    if (spans[i].second != spans[i].first)
      out += "-" + std::to_string(spans[i].second);
  }
  if (spans.size() > kShown)
    out += " and " + std::to_string(spans.size() - kShown) + " more";
  if (runs != nullptr) *runs = static_cast<int>(spans.size());
  return out;
}

}  // namespace

std::vector<Glitch> FindGlitches(const Motion& m, const GlitchOptions& opt) {
  std::vector<Glitch> out;
  const int n = m.frame_count;
  if (n < 3 || !(m.fps > 0)) return out;
  const double metres = MetresPer(m.unit);
  const double limit_m = opt.speed_limit_m_s / m.fps;  // per frame
  for (std::size_t p = 0; p < m.point_count(); ++p) {
    for (int f = 1; f + 1 < n; ++f) {
      for (int k = 1; k <= 2; ++k) {
        const int a = f - 1, b = f + k;
        if (b >= n || !PresentThrough(m, a, b, p)) continue;
        const double away = Distance(m, a, f, p, metres);
        const double back = Distance(m, f + k - 1, b, p, metres);
        const double jump = std::min(away, back);
        if (!(jump > limit_m)) continue;
        if (!(Distance(m, a, b, p, metres) <= opt.return_share * jump))
          continue;
        out.push_back({static_cast<int>(p), f, k, jump});
        f += k - 1;  // on after the glitch
        break;
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const Glitch& x, const Glitch& y) {
    return x.first_frame != y.first_frame ? x.first_frame < y.first_frame
                                          : x.point < y.point;
  });
  return out;
}

FrameFlags GlitchFrames(const Motion& m, const std::vector<Glitch>& glitches) {
  FrameFlags flags(static_cast<std::size_t>(std::max(0, m.frame_count)), 0);
  for (const Glitch& g : glitches)
    for (int f = g.first_frame; f < g.first_frame + g.frames; ++f)
      if (f >= 0 && f < m.frame_count) flags[f] = 1;
  return flags;
}

Motion WithoutGlitches(const Motion& m, const std::vector<Glitch>& glitches) {
  Motion out = m;
  const std::size_t P = m.point_count();
  for (const Glitch& g : glitches) {
    const int a = g.first_frame - 1, b = g.first_frame + g.frames;
    if (a < 0 || b >= m.frame_count) continue;
    for (int f = g.first_frame; f < b; ++f) {
      const double t = static_cast<double>(f - a) / (b - a);
      for (int axis = 0; axis < 3; ++axis) {
        const double xa = m.positions[(a * P + g.point) * 3 + axis];
        const double xb = m.positions[(b * P + g.point) * 3 + axis];
        out.positions[(f * P + g.point) * 3 + axis] = xa + t * (xb - xa);
      }
    }
  }
  return out;
}

std::vector<double> BridgeFrames(const std::vector<double>& v,
                                 const FrameFlags& flagged) {
  std::vector<double> out = v;
  const int n = static_cast<int>(v.size());
  auto bad = [&](int f) {
    return (static_cast<std::size_t>(f) < flagged.size() && flagged[f]) ||
           !std::isfinite(v[f]);
  };
  for (int f = 0; f < n; ++f) {
    if (static_cast<std::size_t>(f) >= flagged.size() || !flagged[f]) continue;
    int end = f;  // one past the run of flagged frames
    while (end < n && static_cast<std::size_t>(end) < flagged.size() &&
           flagged[end])
      ++end;
    int a = f - 1, b = end;
    while (a >= 0 && bad(a)) --a;
    while (b < n && bad(b)) ++b;
    for (int g = f; g < end; ++g) {
      if (a >= 0 && b < n)
        out[g] = v[a] + (v[b] - v[a]) * (g - a) / static_cast<double>(b - a);
      else if (a >= 0)
        out[g] = v[a];
      else if (b < n)
        out[g] = v[b];
      else
        out[g] = std::numeric_limits<double>::quiet_NaN();
    }
    f = end - 1;
  }
  return out;
}

std::string GlitchWarning(const Motion& m, const std::vector<Glitch>& glitches,
                          const GlitchOptions& opt) {
  if (glitches.empty()) return "";
  // Frame spans, each with its points.
  std::map<int, std::set<int>> by_frame;
  for (const Glitch& g : glitches)
    for (int f = g.first_frame; f < g.first_frame + g.frames; ++f)
      by_frame[f].insert(g.point);
  std::set<int> glitched;
  for (const auto& [f, points] : by_frame) glitched.insert(f);
  const std::string frames = FrameSpans(glitched);
  std::string points;
  const std::set<int>& first = by_frame.begin()->second;
  int shown = 0;
  for (int p : first) {
    if (shown == 3) {
      points += ", ...";
      break;
    }
    points += (shown++ ? ", " : "") + m.point_names[p];
  }
  char limit[32];
  std::snprintf(limit, sizeof limit, "%g", opt.speed_limit_m_s);
  const std::size_t count = by_frame.size();
  return "implausible jump" + std::string(count == 1 ? "" : "s") +
         " (a point moving faster than " + limit +
         " m/s and back within 2 frames: a joint flipping, markers "
         "swapped) at frame" +
         (count == 1 ? " " : "s ") + frames + " (at " +
         std::to_string(*glitched.begin()) + ": " + points +
         "); left out of the key-frames and pose descriptors, the volume "
         "curve keeps " +
         (count == 1 ? "it" : "them");
}

std::vector<VolumeSpike> FindVolumeSpikes(const std::vector<double>& v,
                                          double fps, const FrameFlags& skip,
                                          const GlitchOptions& opt) {
  std::vector<VolumeSpike> out;
  const int n = static_cast<int>(v.size());
  if (n < 3 || !(fps > 0)) return out;
  const double least =
      std::max(std::log1p(opt.spike_share), opt.spike_rate_per_s / fps);
  const auto usable = [&](int f) {
    return std::isfinite(v[f]) && v[f] > 0 &&
           !(static_cast<std::size_t>(f) < skip.size() && skip[f]);
  };
  for (int f = 1; f + 1 < n; ++f) {
    for (int k = 1; k <= 2; ++k) {
      const int a = f - 1, b = f + k;
      if (b >= n) continue;
      bool ok = usable(a) && usable(b);
      for (int g = f; ok && g < b; ++g) ok = usable(g);
      if (!ok) continue;
      const double away = std::log(v[f] / v[a]);
      const double back = std::log(v[f + k - 1] / v[b]);
      if (!(std::abs(away) > least && std::abs(back) > least)) continue;
      if ((away > 0) != (back > 0)) continue;
      // Every frame of the spike on its side of both neighbours.
      const double sign = away > 0 ? 1 : -1;
      const double lo = std::min(v[a], v[b]), hi = std::max(v[a], v[b]);
      bool inside = true;
      double extreme = v[f];
      for (int g = f; g < b; ++g) {
        inside &= sign > 0 ? v[g] > hi : v[g] < lo;
        if (sign * v[g] > sign * extreme) extreme = v[g];
      }
      if (!inside) continue;
      // Isolated: the curve around it moves far less (a real dip, the
      // feet passing each other in a dash, is as steep a frame before).
      double around = 0;
      if (a >= 1 && usable(a - 1))
        around = std::max(around, std::abs(std::log(v[a] / v[a - 1])));
      if (b + 1 < n && usable(b + 1))
        around = std::max(around, std::abs(std::log(v[b + 1] / v[b])));
      if (!(std::min(std::abs(away), std::abs(back)) >
            opt.spike_contrast * around))
        continue;
      if (!(std::abs(std::log(v[b] / v[a])) <=
            opt.return_share * std::min(std::abs(away), std::abs(back))))
        continue;
      out.push_back({f, k, extreme / v[a]});
      f += k - 1;
      break;
    }
  }
  return out;
}

std::string VolumeSpikeWarning(const std::vector<VolumeSpike>& spikes,
                               const GlitchOptions& opt) {
  if (spikes.empty()) return "";
  std::set<int> frames;
  for (const VolumeSpike& s : spikes)
    for (int f = s.first_frame; f < s.first_frame + s.frames; ++f)
      frames.insert(f);
  char share[32];
  std::snprintf(share, sizeof share, "%g%%", 100 * opt.spike_share);
  const bool one = frames.size() == 1;
  return std::string("volume spike") + (one ? "" : "s") +
         " (the volume leaving both neighbours by more than " + share +
         " and back within 2 frames, no point's jump explaining it: a ghost "
         "marker, a reflection) at frame" +
         (one ? " " : "s ") + FrameSpans(frames) +
         "; left out of the key-frames, the volume curve keeps " +
         (one ? "it" : "them");
}

}  // namespace kinesphere
