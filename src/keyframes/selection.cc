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

SelectionOptions SelectionOptions::Legacy() {
  SelectionOptions o;
  o.cover_radius_s = 0;
  return o;
}

namespace {

// Fill-up candidates need at least this fraction of the take's range, when
// the range is at least kMotionOfLevel of the largest volume.
constexpr double kFillFloorOfRange = 0.05;
constexpr double kMotionOfLevel = 0.02;

// A raw extremum that may become a key-frame, with its prominence on the
// smoothed curve (a raw extremum no smoothed candidate snapped to has none:
// -1).
struct Pick {
  int raw;  // index into the extrema
  double prominence;
};

// The take's volume range, and the frames that have a volume: the "motion"
// the rates are relative to.
struct CurveRange {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  int finite_frames = 0;
};
CurveRange RangeOf(const std::vector<double>& v) {
  CurveRange r;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    r.lo = std::min(r.lo, x), r.hi = std::max(r.hi, x);
    ++r.finite_frames;
  }
  return r;
}

// Steps 1-3 of selection.h: the candidates of the smoothed curve with a
// prominence of at least `floor_l`, each carried to its raw extremum, most
// prominent first.
std::vector<Pick> SnappedCandidates(const std::vector<double>& volume_l,
                                    double fps, const SelectionOptions& opt,
                                    const std::vector<Extremum>& extrema,
                                    double floor_l) {
  const int n = static_cast<int>(volume_l.size());
  const std::vector<double> smooth =
      SmoothCurve(volume_l, opt.smoothing_s * fps);
  // Raw extrema by kind, in frame order (indices into extrema).
  std::vector<int> raw_index[2];
  for (int i = 0; i < static_cast<int>(extrema.size()); ++i) {
    const Extremum& e = extrema[i];
    if (e.frame < 0 || e.frame >= n) continue;
    raw_index[e.kind == ExtremumKind::kMax ? 0 : 1].push_back(i);
  }
  const int snap = std::max(2, static_cast<int>(std::lround(opt.snap_s * fps)));
  std::vector<Pick> picks;
  for (const Extremum& c : FindExtrema(smooth)) {
    if (!(c.prominence >= floor_l)) continue;
    const bool is_max = c.kind == ExtremumKind::kMax;
    const std::vector<int>& same = raw_index[is_max ? 0 : 1];
    auto first = std::lower_bound(
        same.begin(), same.end(), c.frame - snap,
        [&](int idx, int frame) { return extrema[idx].frame < frame; });
    int best = -1;
    for (auto it = first;
         it != same.end() && extrema[*it].frame <= c.frame + snap; ++it) {
      const double value = volume_l[extrema[*it].frame];
      if (best < 0) {
        best = *it;
        continue;
      }
      const double best_value = volume_l[extrema[best].frame];
      if (is_max ? value > best_value : value < best_value) best = *it;
    }
    if (best >= 0) picks.push_back({best, c.prominence});
  }
  std::stable_sort(
      picks.begin(), picks.end(),
      [](const Pick& a, const Pick& b) { return a.prominence > b.prominence; });
  return picks;
}

// The key-frames kept so far, and the spacing rules of step 4 (a slope
// key-frame keeps min_separation_s from another slope, min_gap_s from an
// extremum); an excluded frame is always too close.
class Kept {
 public:
  Kept(double fps, const SelectionOptions& opt, const FrameFlags& excluded)
      : separation_(opt.min_separation_s * fps),
        gap_(opt.min_gap_s * fps),
        excluded_(excluded) {}
  bool TooClose(int frame, ExtremumKind kind) const {
    if (static_cast<std::size_t>(frame) < excluded_.size() && excluded_[frame])
      return true;
    for (int k = 0; k < 3; ++k)
      for (int f : frames_[k])
        if (std::abs(f - frame) < (k == Index(kind) ? separation_ : gap_))
          return true;
    return false;
  }
  void Add(Extremum* e) {
    e->selected = true;
    frames_[Index(e->kind)].push_back(e->frame);
    ++count_;
  }
  int count() const { return count_; }

 private:
  static int Index(ExtremumKind k) { return static_cast<int>(k); }
  double separation_, gap_;
  const FrameFlags& excluded_;
  std::vector<int> frames_[3];  // by kind
  int count_ = 0;
};

// The moving frames step 5 has yet to cover.
class Uncovered {
 public:
  Uncovered(const FrameFlags& moving, int n, int radius)
      : radius_(radius), open_(moving.begin(), moving.begin() + n) {}
  void Cover(int frame) {
    const int n = static_cast<int>(open_.size());
    for (int f = std::max(0, frame - radius_);
         f <= std::min(n - 1, frame + radius_); ++f)
      open_[f] = 0;
  }
  bool open(int f) const { return open_[f] != 0; }
  int size() const { return static_cast<int>(open_.size()); }

 private:
  int radius_;
  std::vector<std::uint8_t> open_;
};

// The best raw extremum to cover frame f: within `radius` frames, allowed
// by the spacing, the most prominent on the smoothed curve (`smoothed`, -1
// for none), then on the raw curve; -1 when there is none.
int BestExtremumNear(int f, int radius, const std::vector<double>& volume_l,
                     const std::vector<Extremum>& extrema,
                     const std::vector<double>& smoothed, const Kept& kept) {
  const auto lo = std::lower_bound(
      extrema.begin(), extrema.end(), f - radius,
      [](const Extremum& e, int frame) { return e.frame < frame; });
  int best = -1;
  for (auto it = lo; it != extrema.end() && it->frame <= f + radius; ++it) {
    const int i = static_cast<int>(it - extrema.begin());
    if (it->selected || it->frame < 0 ||
        it->frame >= static_cast<int>(volume_l.size()) ||
        !std::isfinite(volume_l[it->frame]) ||
        kept.TooClose(it->frame, it->kind))
      continue;
    if (best < 0 || smoothed[i] > smoothed[best] ||
        (smoothed[i] == smoothed[best] &&
         it->prominence > extrema[best].prominence))
      best = i;
  }
  return best;
}

// Where the curve has no extremum near f: the frame of [f, f + radius] with
// the steepest smoothed volume (largest |dV/dt|) that the spacing allows, as
// a slope key-frame; frame -1 when there is none.
Extremum SlopeNear(int f, int radius, const std::vector<double>& volume_l,
                   const std::vector<double>& smooth, const Kept& kept) {
  const int n = static_cast<int>(smooth.size());
  Extremum best{-1, ExtremumKind::kSlope, 0, 0, false};
  double steepest = -1;
  for (int g = std::max(1, f); g <= std::min(n - 2, f + radius); ++g) {
    const double d = std::abs(smooth[g + 1] - smooth[g - 1]);
    if (!std::isfinite(d) || !std::isfinite(volume_l[g]) || !(d > steepest) ||
        kept.TooClose(g, ExtremumKind::kSlope))
      continue;
    steepest = d;
    best.frame = g;
    best.value = volume_l[g];
  }
  return best;
}

// Step 5 of selection.h: while a moving frame f has no key-frame within the
// cover radius, the best extremum near it is kept (BestExtremumNear), else a
// slope key-frame (SlopeNear), until max_count.
void CoverMovement(const std::vector<double>& volume_l, double fps,
                   const SelectionOptions& opt, const FrameFlags& moving,
                   const std::vector<Pick>& picks, int max_count, Kept* kept,
                   std::vector<Extremum>* extrema) {
  const int n = static_cast<int>(std::min(volume_l.size(), moving.size()));
  const int radius =
      static_cast<int>(std::floor(opt.cover_radius_s * fps + 1e-9));
  Uncovered open(moving, n, radius);
  for (const Extremum& e : *extrema)
    if (e.selected) open.Cover(e.frame);
  std::vector<double> smoothed(extrema->size(), -1);
  for (const Pick& p : picks)
    smoothed[p.raw] = std::max(smoothed[p.raw], p.prominence);
  const std::vector<double> smooth =
      SmoothCurve(volume_l, opt.smoothing_s * fps);
  std::vector<Extremum> slopes;
  for (int f = 0; f < n && kept->count() < max_count; ++f) {
    if (!open.open(f)) continue;
    const int best =
        BestExtremumNear(f, radius, volume_l, *extrema, smoothed, *kept);
    if (best >= 0) {
      kept->Add(&(*extrema)[best]);
      open.Cover((*extrema)[best].frame);  // f among them
      continue;
    }
    Extremum slope = SlopeNear(f, radius, volume_l, smooth, *kept);
    if (slope.frame < 0) continue;  // f stays uncovered
    kept->Add(&slope);
    open.Cover(slope.frame);
    slopes.push_back(slope);
  }
  if (slopes.empty()) return;
  extrema->insert(extrema->end(), slopes.begin(), slopes.end());
  std::stable_sort(
      extrema->begin(), extrema->end(),
      [](const Extremum& a, const Extremum& b) { return a.frame < b.frame; });
}

}  // namespace

void SelectKeyframes(const std::vector<double>& volume_l, double fps,
                     const SelectionOptions& opt,
                     std::vector<Extremum>* extrema, const FrameFlags& moving,
                     const FrameFlags& excluded) {
  const int n = static_cast<int>(volume_l.size());
  if (opt.raw) {
    for (Extremum& e : *extrema)
      e.selected = e.frame >= 0 && e.frame < n &&
                   !(static_cast<std::size_t>(e.frame) < excluded.size() &&
                     excluded[e.frame]);
    return;
  }
  for (Extremum& e : *extrema) e.selected = false;
  if (extrema->empty() || n == 0 || !(fps > 0)) return;
  const CurveRange range = RangeOf(volume_l);
  const double lo = range.lo, hi = range.hi;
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
  const std::vector<Pick> picks =
      SnappedCandidates(volume_l, fps, opt, *extrema, floor_l);

  const double seconds = range.finite_frames / fps;
  const int min_count =
      static_cast<int>(std::ceil(opt.min_keyframes_per_s * seconds));
  const int max_count = std::max(
      1, static_cast<int>(std::floor(opt.max_keyframes_per_s * seconds)));
  Kept kept(fps, opt, excluded);
  for (const Pick& p : picks) {
    if (kept.count() >= max_count) break;
    if (!(p.prominence >= threshold) && kept.count() >= min_count) break;
    Extremum& e = (*extrema)[p.raw];
    if (e.selected) continue;  // two candidates snapped to one raw extremum
    if (kept.TooClose(e.frame, e.kind)) continue;
    kept.Add(&e);
  }
  if (opt.cover_radius_s > 0 && !moving.empty())
    CoverMovement(volume_l, fps, opt, moving, picks, max_count, &kept, extrema);
}

}  // namespace kinesphere
