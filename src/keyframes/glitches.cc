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
  std::vector<std::pair<int, int>> spans;  // [first, last]
  for (const auto& [f, points] : by_frame) {
    if (!spans.empty() && spans.back().second + 1 == f)
      spans.back().second = f;
    else
      spans.push_back({f, f});
  }
  constexpr std::size_t kShown = 12;
  std::string frames;
  for (std::size_t i = 0; i < spans.size() && i < kShown; ++i) {
    frames += (i ? ", " : "") + std::to_string(spans[i].first);
    if (spans[i].second != spans[i].first)
      frames += "-" + std::to_string(spans[i].second);
  }
  if (spans.size() > kShown)
    frames += " and " + std::to_string(spans.size() - kShown) + " more";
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
         std::to_string(spans.front().first) + ": " + points +
         "); left out of the key-frames and pose descriptors, the volume "
         "curve keeps " +
         (count == 1 ? "it" : "them");
}

}  // namespace kinesphere
