// SelectKeyframes and SmoothCurve (kinesphere/selection.h).
#include "kinesphere/selection.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace kinesphere {

std::vector<double> SmoothCurve(const std::vector<double>& v,
                                double sigma_frames) {
  if (!(sigma_frames > 0)) return v;
  const int n = static_cast<int>(v.size());
  const int half = std::max(1, static_cast<int>(std::ceil(3 * sigma_frames)));
  std::vector<double> kernel(half + 1);
  for (int k = 0; k <= half; ++k) {
    kernel[k] = std::exp(-0.5 * (k / sigma_frames) * (k / sigma_frames));
  }
  std::vector<double> out(v.size(), std::numeric_limits<double>::quiet_NaN());
  int begin = 0;
  while (begin < n) {
    if (!std::isfinite(v[begin])) {
      ++begin;
      continue;
    }
    int end = begin;  // one past the run of finite frames
    while (end < n && std::isfinite(v[end])) ++end;
    for (int i = begin; i < end; ++i) {
      double sum = 0, weight = 0;
      const int lo = std::max(begin, i - half),
                hi = std::min(end - 1, i + half);
      for (int j = lo; j <= hi; ++j) {
        const double w = kernel[std::abs(j - i)];
        sum += w * v[j];
        weight += w;
      }
      out[i] = sum / weight;
    }
    begin = end;
  }
  return out;
}

SelectionOptions SelectionOptions::Legacy() { return SelectionOptions(); }

// Fill-up candidates need at least this fraction of the take's range, when
// the range is at least kMotionOfLevel of the largest volume.
constexpr double kFillFloorOfRange = 0.05;
constexpr double kMotionOfLevel = 0.02;

void SelectKeyframes(const std::vector<double>& volume_l, double fps,
                     const SelectionOptions& opt,
                     std::vector<Extremum>* extrema,
                     const std::vector<std::uint8_t>& moving) {
  const int n = static_cast<int>(volume_l.size());
  if (opt.raw) {
    for (Extremum& e : *extrema) e.selected = e.frame >= 0 && e.frame < n;
    return;
  }
  for (Extremum& e : *extrema) e.selected = false;
  if (extrema->empty() || n == 0 || !(fps > 0)) return;

  // The range of the volume, and the frames that have one: the "motion"
  // the rates below are relative to.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  int finite_frames = 0;
  for (double x : volume_l) {
    if (!std::isfinite(x)) continue;
    lo = std::min(lo, x), hi = std::max(hi, x);
    ++finite_frames;
  }
  if (!(hi > lo)) return;
  const double threshold =
      std::max(opt.min_relative_prominence * (hi - lo), opt.min_prominence_l);
  // The fill-up floor is relative too where the litres are tiny but the
  // motion is not (a take whose unit could not be inferred has volumes off
  // by 10^3 or more); a range that is a sliver of the volume itself is
  // sensor noise, whatever the unit, and gets no such help.
  const double relative_floor = (hi - lo) >= kMotionOfLevel * std::abs(hi)
                                    ? kFillFloorOfRange * (hi - lo)
                                    : opt.min_fill_prominence_l;
  const double floor_l =
      std::min({opt.min_fill_prominence_l, threshold, relative_floor});

  const std::vector<double> smooth =
      SmoothCurve(volume_l, opt.smoothing_s * fps);
  std::vector<Extremum> candidates = FindExtrema(smooth);

  // Raw extrema by kind, in frame order (indices into *extrema).
  std::vector<int> raw_index[2];
  for (int i = 0; i < static_cast<int>(extrema->size()); ++i) {
    const Extremum& e = (*extrema)[i];
    if (e.frame < 0 || e.frame >= n) continue;
    raw_index[e.kind == ExtremumKind::kMax ? 0 : 1].push_back(i);
  }
  const int snap = std::max(2, static_cast<int>(std::lround(opt.snap_s * fps)));

  struct Pick {
    int raw;            // index into *extrema
    double prominence;  // on the smoothed curve
  };
  std::vector<Pick> picks;
  for (const Extremum& c : candidates) {
    if (!(c.prominence >= floor_l)) continue;
    const bool is_max = c.kind == ExtremumKind::kMax;
    const std::vector<int>& same = raw_index[is_max ? 0 : 1];
    auto first = std::lower_bound(
        same.begin(), same.end(), c.frame - snap,
        [&](int idx, int frame) { return (*extrema)[idx].frame < frame; });
    int best = -1;
    for (auto it = first;
         it != same.end() && (*extrema)[*it].frame <= c.frame + snap; ++it) {
      const double value = volume_l[(*extrema)[*it].frame];
      if (best < 0) {
        best = *it;
        continue;
      }
      const double best_value = volume_l[(*extrema)[best].frame];
      if (is_max ? value > best_value : value < best_value) best = *it;
    }
    if (best >= 0) picks.push_back({best, c.prominence});
  }

  std::stable_sort(
      picks.begin(), picks.end(),
      [](const Pick& a, const Pick& b) { return a.prominence > b.prominence; });
  const double seconds = finite_frames / fps;
  const int min_count =
      static_cast<int>(std::ceil(opt.min_keyframes_per_s * seconds));
  const int max_count = std::max(
      1, static_cast<int>(std::floor(opt.max_keyframes_per_s * seconds)));

  const double separation = opt.min_separation_s * fps;
  const double gap = opt.min_gap_s * fps;
  std::vector<int> kept[2];  // frames of the kept key-frames, by kind
  int count = 0;
  for (const Pick& p : picks) {
    if (count >= max_count) break;
    if (!(p.prominence >= threshold) && count >= min_count) break;
    Extremum& e = (*extrema)[p.raw];
    if (e.selected) continue;  // two candidates snapped to one raw extremum
    std::vector<int>& same = kept[e.kind == ExtremumKind::kMax ? 0 : 1];
    const std::vector<int>& other = kept[e.kind == ExtremumKind::kMax ? 1 : 0];
    bool too_close = false;
    for (int f : same) too_close |= std::abs(f - e.frame) < separation;
    for (int f : other) too_close |= std::abs(f - e.frame) < gap;
    if (too_close) continue;
    e.selected = true;
    same.push_back(e.frame);
    ++count;
  }
}

}  // namespace kinesphere
