#include "kinesphere/compare.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "compare/dtw.h"
#include "compare/features.h"

namespace kinesphere {
namespace {

using internal::AlignSequences;
using internal::DtwCost;
using internal::DtwOptions;
using internal::DtwPath;
using internal::DtwSequence;
using internal::FeatureTrack;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// "a".."z", "aa".."az", "ba", ...: the n-th (0-based) pair label.
std::string PairLabel(int n) {
  std::string s;
  for (++n; n > 0; n = (n - 1) / 26)
    s.insert(s.begin(), static_cast<char>('a' + (n - 1) % 26));
  return s;
}

// The RMS L2 distance of a track's samples to their mean pose.
double PoseSpread(const FeatureTrack& t) {
  if (t.n == 0 || t.dim == 0) return 0;
  std::vector<double> mean(t.dim, 0);
  for (int k = 0; k < t.n; ++k)
    for (int d = 0; d < t.dim; ++d)
      mean[d] += t.pose[static_cast<std::size_t>(k) * t.dim + d];
  for (double& m : mean) m /= t.n;
  double s = 0;
  for (int k = 0; k < t.n; ++k)
    for (int d = 0; d < t.dim; ++d) {
      const double e =
          t.pose[static_cast<std::size_t>(k) * t.dim + d] - mean[d];
      s += e * e;
    }
  return std::sqrt(s / t.n);
}

double L2(const float* p, const float* q, int dim) {
  double s = 0;
  for (int d = 0; d < dim; ++d) s += (p[d] - q[d]) * double(p[d] - q[d]);
  return std::sqrt(s);
}

struct Prepared {
  std::vector<std::vector<float>> pose;  // per frame, gaps filled
  FeatureTrack track;
  internal::StillEnds still;
};

// `by`: kPose or kVolume.
Result<Prepared> Prepare(const CompareInput& in, const CompareParams& p,
                         CompareBy by) {
  const Motion& m = in.motion;
  if (m.frame_count < 2)
    return Status::InvalidArgument("the take has " +
                                   std::to_string(m.frame_count) +
                                   " frame(s); a comparison needs at least 2");
  if (!(m.fps > 0))
    return Status::InvalidArgument("the take has no frame rate");
  if (static_cast<int>(in.volume_l.size()) != m.frame_count)
    return Status::InvalidArgument(
        "the volume curve has " + std::to_string(in.volume_l.size()) +
        " values for " + std::to_string(m.frame_count) + " frames");
  for (const CompareKeyframe& k : in.keyframes)
    if (k.frame < 0 || k.frame >= m.frame_count)
      return Status::InvalidArgument("key-frame at frame " +
                                     std::to_string(k.frame) +
                                     " is outside the take's " +
                                     std::to_string(m.frame_count) + " frames");
  Result<std::vector<std::vector<float>>> pose =
      by == CompareBy::kVolume
          ? internal::VolumeFrameFeatures(in.volume_l, m.fps, p.volume_slope_s,
                                          p.volume_smooth_s)
          : internal::FramePoseFeatures(m);
  if (!pose.ok()) return pose.status();
  Prepared out;
  out.pose = internal::FillPoseGaps(std::move(pose).value());
  out.track = internal::ResampleTake(out.pose, in.volume_l, m.fps, p.rate_hz);
  if (out.track.n < 2)
    return Status::InvalidArgument(
        "the take lasts " + std::to_string((m.frame_count - 1) / m.fps) +
        " s, less than 2 samples at " + std::to_string(p.rate_hz) + " Hz");
  out.still = internal::FindStillEnds(out.track, p.still_fraction,
                                      p.max_still_share, p.still_smooth_s);
  return out;
}

DtwSequence ToSequence(FeatureTrack t) {
  DtwSequence s;
  s.n = t.n;
  s.dim = t.dim;
  s.pose = std::move(t.pose);
  s.volume = std::move(t.volume);
  return s;
}

// Least-squares segmentation of the points (x, y) into at most `max_k`
// pieces of at least `min_len` points each: the breakpoints (point indices,
// first 0, last n - 1) of the fewest pieces whose RMS residual is at most
// `tol` (else of `max_k` pieces).
std::vector<int> Segment(const std::vector<double>& x,
                         const std::vector<double>& y, int max_k, int min_len,
                         double tol) {
  const int n = static_cast<int>(x.size());
  std::vector<double> sx(n + 1, 0), sy(n + 1, 0), sxx(n + 1, 0), sxy(n + 1, 0),
      syy(n + 1, 0);
  for (int i = 0; i < n; ++i) {
    sx[i + 1] = sx[i] + x[i];
    sy[i + 1] = sy[i] + y[i];
    sxx[i + 1] = sxx[i] + x[i] * x[i];
    sxy[i + 1] = sxy[i] + x[i] * y[i];
    syy[i + 1] = syy[i] + y[i] * y[i];
  }
  // Residual sum of squares of the line through points s..e (inclusive).
  auto sse = [&](int s, int e) {
    const double c = e - s + 1;
    const double mx = (sx[e + 1] - sx[s]) / c, my = (sy[e + 1] - sy[s]) / c;
    const double vxx = (sxx[e + 1] - sxx[s]) - c * mx * mx;
    const double vxy = (sxy[e + 1] - sxy[s]) - c * mx * my;
    const double vyy = (syy[e + 1] - syy[s]) - c * my * my;
    return std::max(0.0, vxx > 1e-12 ? vyy - vxy * vxy / vxx : vyy);
  };
  const double kInf = std::numeric_limits<double>::infinity();
  min_len = std::max(2, std::min(min_len, n));
  max_k = std::max(1, std::min(max_k, n / min_len));
  // best[k][e]: the least SSE of points 0..e in k+1 pieces; from[k][e]: the
  // first point of its last piece.
  std::vector<std::vector<double>> best(max_k, std::vector<double>(n, kInf));
  std::vector<std::vector<int>> from(max_k, std::vector<int>(n, 0));
  for (int e = min_len - 1; e < n; ++e) best[0][e] = sse(0, e);
  for (int k = 1; k < max_k; ++k)
    for (int e = (k + 1) * min_len - 1; e < n; ++e)
      for (int s = k * min_len; s + min_len - 1 <= e; ++s) {
        if (best[k - 1][s - 1] == kInf) continue;
        const double v = best[k - 1][s - 1] + sse(s, e);
        if (v < best[k][e]) {
          best[k][e] = v;
          from[k][e] = s;
        }
      }
  int k = 0;
  while (k + 1 < max_k && std::sqrt(best[k][n - 1] / n) > tol) ++k;
  std::vector<int> cuts = {n - 1};
  for (int e = n - 1; k > 0; --k) {
    const int s = from[k][e];
    cuts.push_back(s);
    e = s - 1;
  }
  cuts.push_back(0);
  std::reverse(cuts.begin(), cuts.end());
  // Adjacent pieces share their boundary: piece s..e then e..next.
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
  return cuts;
}

Status CheckParams(const CompareParams& p) {
  if (!(p.rate_hz > 0) || p.band_radius < 1 || p.max_segments < 1 ||
      !(p.match_window_s >= 0) || !(p.step_penalty >= 0) ||
      !(p.volume_weight >= 0) || !(p.volume_slope_s >= 0) ||
      !(p.volume_smooth_s >= 0) || !(p.max_sync_offset_s >= 0) ||
      (p.sync_offset_s && !std::isfinite(*p.sync_offset_s)))
    return Status::InvalidArgument(
        "comparison parameters: rate_hz must be > 0, band_radius and "
        "max_segments >= 1, match_window_s, step_penalty, volume_weight, "
        "volume_slope_s, volume_smooth_s and max_sync_offset_s >= 0, "
        "sync_offset_s finite");
  return Status::Ok();
}

// The two takes' sequences and the path that aligns them.
struct Alignment {
  DtwSequence a, b;
  DtwPath path;
  DtwCost cost;
  double step_penalty = 0;  // the cost of a step that holds one take still
};

// The cost of a cell: the features scaled by their spread, the volumes
// counted beside poses when both takes have them.
DtwCost CellCost(const Prepared& pa, const Prepared& pb, const CompareParams& p,
                 CompareBy by) {
  DtwCost cost;
  cost.pose_scale =
      std::max(0.5 * (PoseSpread(pa.track) + PoseSpread(pb.track)), 1e-9);
  cost.volume_scale = 1;
  cost.volume_weight =
      by == CompareBy::kPose && pa.track.has_volume && pb.track.has_volume
          ? p.volume_weight
          : 0;
  cost.step_penalty = std::max(0.0, p.step_penalty);
  return cost;
}

// Aligns the prepared takes, whose tracks it moves into the sequences (cost
// as CellCost); the still ends are left out.
Alignment Align(Prepared* pa, Prepared* pb, const CompareParams& p,
                CompareBy by) {
  const DtwCost cost = CellCost(*pa, *pb, p, by);
  DtwOptions opt;
  opt.a_lead = pa->still.lead;
  opt.a_tail = pa->still.tail;
  opt.b_lead = pb->still.lead;
  opt.b_tail = pb->still.tail;
  opt.radius = p.band_radius;
  Alignment al;
  al.cost = cost;
  al.step_penalty = cost.step_penalty;
  al.a = ToSequence(std::move(pa->track));
  al.b = ToSequence(std::move(pb->track));
  al.path = AlignSequences(al.a, al.b, cost, opt);
  return al;
}

// The lag (samples of B after A's) within +-max_lag, with an overlap of at
// least half the shorter sequence, whose overlapping volumes correlate
// best (Pearson; the smaller lag on a tie). Without volumes, the first
// feature stands for them. nullopt when no lag overlaps enough.
std::optional<int> BestLag(const DtwSequence& a, const DtwSequence& b,
                           bool volumes, int max_lag) {
  auto value = [&](const DtwSequence& s, int k) {
    return volumes ? s.volume[k] : s.pose[static_cast<std::size_t>(k) * s.dim];
  };
  const int min_overlap = std::max(2, (std::min(a.n, b.n) + 1) / 2);
  std::optional<int> best;
  double best_r = -2;
  for (int lag = -max_lag; lag <= max_lag; ++lag) {
    const int i0 = std::max(0, -lag), i1 = std::min(a.n, b.n - lag);
    if (i1 - i0 < min_overlap) continue;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int i = i0; i < i1; ++i) {
      const double x = value(a, i), y = value(b, i + lag);
      sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
    }
    const double c = i1 - i0;
    const double vx = sxx - sx * sx / c, vy = syy - sy * sy / c;
    const double r =
        vx > 1e-12 && vy > 1e-12 ? (sxy - sx * sy / c) / std::sqrt(vx * vy) : 0;
    if (r > best_r + 1e-12 || (std::abs(r - best_r) <= 1e-12 && best &&
                               std::abs(lag) < std::abs(*best))) {
      best_r = r;
      best = lag;
    }
  }
  return best;
}

// In sync: the diagonal path over the overlap at B's lag behind A (the
// offset given, rounded to a sample, or BestLag's), costed cell by cell as
// a diagonal DTW path would be.
Result<Alignment> SyncAlign(Prepared* pa, Prepared* pb, const CompareParams& p,
                            CompareBy by, Comparison* c) {
  const DtwCost cost = CellCost(*pa, *pb, p, by);
  const bool volumes = pa->track.has_volume && pb->track.has_volume;
  Alignment al;
  al.cost = cost;
  al.a = ToSequence(std::move(pa->track));
  al.b = ToSequence(std::move(pb->track));
  int lag = 0;
  if (p.sync_offset_s) {
    lag = static_cast<int>(std::lround(*p.sync_offset_s * p.rate_hz));
  } else {
    const std::optional<int> found =
        BestLag(al.a, al.b, volumes,
                static_cast<int>(std::floor(p.max_sync_offset_s * p.rate_hz)));
    if (!found)
      return Status::InvalidArgument(
          "no offset within " + std::to_string(p.max_sync_offset_s) +
          " s leaves half of the shorter take overlapping the other");
    lag = *found;
    c->sync_offset_found = true;
  }
  c->synced = true;
  c->sync_offset_s = lag / p.rate_hz;
  const int i0 = std::max(0, -lag), i1 = std::min(al.a.n, al.b.n - lag);
  if (i1 - i0 < 1)
    return Status::InvalidArgument(
        "with B's time " + std::to_string(c->sync_offset_s) +
        " s after A's, the two takes do not overlap");
  for (int i = i0; i < i1; ++i) {
    al.path.cells.emplace_back(i, i + lag);
    al.path.total += 2 * internal::DtwCellCost(al.a, i, al.b, i + lag, cost);
  }
  al.path.window_cells = i1 - i0;
  return al;
}

// Path figures and the warp: the path in seconds, the mean pose distance
// along it, the DTW cost per step, and for each sample of A the mean B
// sample aligned with it (continued at slope 1 beyond the path's ends).
void ReadPath(const DtwPath& path, const DtwSequence& sa, const DtwSequence& sb,
              double step_penalty, double rate_hz, Comparison* c) {
  const int n = sa.n, m = sb.n, dim = sa.dim;
  const int i0 = path.cells.front().first, i1 = path.cells.back().first;
  const int j0 = path.cells.front().second, j1 = path.cells.back().second;
  std::vector<double> sum(n, 0);
  std::vector<int> count(n, 0);
  c->warp_distance.assign(n, 0);
  double dist = 0;
  c->path.reserve(path.cells.size());
  for (const auto& [i, j] : path.cells) {
    c->path.emplace_back(i / rate_hz, j / rate_hz);
    sum[i] += j;
    ++count[i];
    const double d = L2(&sa.pose[static_cast<std::size_t>(i) * dim],
                        &sb.pose[static_cast<std::size_t>(j) * dim], dim);
    c->warp_distance[i] += d;
    dist += d;
  }
  for (int i = 0; i < n; ++i)
    c->warp_distance[i] = count[i] > 0
                              ? c->warp_distance[i] / count[i]
                              : std::numeric_limits<double>::quiet_NaN();
  c->cost = dist / path.cells.size();
  int off_diagonal = 0;
  for (std::size_t k = 1; k < path.cells.size(); ++k)
    off_diagonal += path.cells[k].first == path.cells[k - 1].first ||
                    path.cells[k].second == path.cells[k - 1].second;
  c->dtw_cost = (path.total - off_diagonal * step_penalty) /
                ((i1 - i0 + 1) + (j1 - j0 + 1));
  const double b_end = (m - 1) / rate_hz;
  c->warp.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    double bj;
    if (i < i0)
      bj = sum[i0] / count[i0] - (i0 - i);
    else if (i > i1)
      bj = sum[i1] / count[i1] + (i - i1);
    else
      bj = sum[i] / count[i];
    c->warp[i] = std::clamp(bj / rate_hz, 0.0, b_end);
  }
}

// The moving part: A's aligned samples outside both takes' still ends
// (where a still pose against a still pose leaves the warp arbitrary), and
// the tempo over it. Returns its first and last sample of A.
std::pair<int, int> FindMovingPart(const DtwPath& path,
                                   const internal::StillEnds& still_a,
                                   const internal::StillEnds& still_b, int n,
                                   int m, double rate_hz, Comparison* c) {
  const int i0 = path.cells.front().first, i1 = path.cells.back().first;
  int lo = std::max(i0, still_a.lead);
  int hi = std::min(i1, n - 1 - still_a.tail);
  const double b_lo = still_b.lead / rate_hz;
  const double b_hi = (m - 1 - still_b.tail) / rate_hz;
  while (lo < hi && c->warp[lo] < b_lo) ++lo;
  while (hi > lo && c->warp[hi] > b_hi) --hi;
  if (hi - lo < 2) lo = i0, hi = i1;
  c->moving_from_s = lo / rate_hz;
  c->moving_to_s = hi / rate_hz;
  c->tempo_ratio =
      hi > lo ? (c->warp[hi] - c->warp[lo]) * rate_hz / (hi - lo) : 1;
  return {lo, hi};
}

// Tempo segments over the moving part, samples lo..hi of A (lo < hi).
void SegmentTempo(int lo, int hi, int max_segments, double rate_hz,
                  Comparison* c) {
  const int points = std::min(hi - lo + 1, 400);
  std::vector<double> x(points), y(points);
  for (int k = 0; k < points; ++k) {
    const int i = lo + static_cast<int>(std::lround(double(k) * (hi - lo) /
                                                    std::max(1, points - 1)));
    x[k] = i / rate_hz;
    y[k] = c->warp[i];
  }
  // Pieces of at least 1 s and a tenth of the aligned part, as few as fit
  // the warp to within 0.1 s (or 1.5 samples) RMS.
  const double step_s = (x.back() - x.front()) / std::max(1, points - 1);
  const double min_s = std::max(1.0, 0.1 * (x.back() - x.front()));
  const int min_len =
      step_s > 0 ? static_cast<int>(std::ceil(min_s / step_s)) + 1 : 2;
  const std::vector<int> cuts =
      Segment(x, y, max_segments, min_len, std::max(0.1, 1.5 / rate_hz));
  for (std::size_t s = 0; s + 1 < cuts.size(); ++s) {
    TempoSegment seg;
    seg.a_from_s = x[cuts[s]];
    seg.a_to_s = x[cuts[s + 1]];
    seg.b_from_s = y[cuts[s]];
    seg.b_to_s = y[cuts[s + 1]];
    seg.tempo_ratio =
        seg.a_to_s > seg.a_from_s
            ? (seg.b_to_s - seg.b_from_s) / (seg.a_to_s - seg.a_from_s)
            : 1;
    c->segments.push_back(seg);
  }
}

// Key-frame pairs: same kind, within the window of the aligned time,
// closest first, each at most once, and in the same order in both takes (a
// pair that would cross one already made is not made: the alignment is
// monotone, so must its pairs be) (c->warp is set).
void PairKeyframes(const CompareInput& a, const CompareInput& b,
                   const Prepared& pa, const Prepared& pb, int dim,
                   double match_window_s, Comparison* c) {
  std::vector<CompareKeyframe> ka = a.keyframes, kb = b.keyframes;
  auto by_time = [](const CompareKeyframe& x, const CompareKeyframe& y) {
    return x.time_s < y.time_s;
  };
  std::stable_sort(ka.begin(), ka.end(), by_time);
  std::stable_sort(kb.begin(), kb.end(), by_time);
  std::vector<double> aligned(ka.size());
  struct Candidate {
    double gap;
    int ia, ib;
  };
  std::vector<Candidate> cand;
  for (std::size_t ia = 0; ia < ka.size(); ++ia) {
    aligned[ia] = AlignedTime(*c, ka[ia].time_s);
    for (std::size_t ib = 0; ib < kb.size(); ++ib) {
      const double gap = std::abs(kb[ib].time_s - aligned[ia]);
      if (kb[ib].kind == ka[ia].kind && gap <= match_window_s)
        cand.push_back({gap, static_cast<int>(ia), static_cast<int>(ib)});
    }
  }
  std::stable_sort(
      cand.begin(), cand.end(),
      [](const Candidate& x, const Candidate& y) { return x.gap < y.gap; });
  std::vector<int> partner(ka.size(), -1);
  std::vector<bool> used(kb.size(), false);
  const auto crosses = [&](const Candidate& cd) {
    for (std::size_t ia = 0; ia < ka.size(); ++ia)
      if (partner[ia] >= 0 &&
          (static_cast<int>(ia) < cd.ia) != (partner[ia] < cd.ib))
        return true;
    return false;
  };
  for (const Candidate& cd : cand)
    if (partner[cd.ia] < 0 && !used[cd.ib] && !crosses(cd)) {
      partner[cd.ia] = cd.ib;
      used[cd.ib] = true;
    }
  for (std::size_t ia = 0; ia < ka.size(); ++ia) {
    KeyframePair pr;
    pr.a = ka[ia];
    pr.b_aligned_time_s = aligned[ia];
    pr.distance = kNaN;
    if (partner[ia] >= 0) {
      pr.b = kb[partner[ia]];
      pr.label = PairLabel(c->matched++);
      pr.distance =
          L2(pa.pose[pr.a.frame].data(), pb.pose[pr.b->frame].data(), dim);
    }
    c->pairs.push_back(std::move(pr));
  }
  for (std::size_t ib = 0; ib < kb.size(); ++ib)
    if (!used[ib]) c->unmatched_b.push_back(kb[ib]);
  const std::size_t total = ka.size() + kb.size();
  c->matched_share = total > 0 ? 2.0 * c->matched / total : 1;
}

}  // namespace

const char* CompareByName(CompareBy by) {
  switch (by) {
    case CompareBy::kAuto:
      return "auto";
    case CompareBy::kPose:
      return "pose";
    case CompareBy::kVolume:
      return "volume";
  }
  return "?";
}

const char* VerdictName(VerdictKind kind) {
  switch (kind) {
    case VerdictKind::kSame:
      return "same movement";
    case VerdictKind::kDifferent:
      return "different movements";
    case VerdictKind::kCannotTell:
      return "cannot tell";
  }
  return "?";
}

double AlignedTime(const Comparison& c, double a_s) {
  if (c.warp.empty()) return a_s;
  const double u = a_s * c.rate_hz;
  if (u <= 0) return c.warp.front();
  const int last = static_cast<int>(c.warp.size()) - 1;
  if (u >= last) return c.warp.back();
  const int k = static_cast<int>(u);
  return c.warp[k] + (u - k) * (c.warp[k + 1] - c.warp[k]);
}

namespace {

std::string NameOf(const CompareInput& in, const char* which) {
  return in.name.empty() ? which : in.name;
}

// Both takes prepared for the features `params.by` asks for; kAuto compares
// poses unless a take has none (its no_pose, or poses that cannot be
// measured), then volumes, saying why in c->by_reason.
Status PrepareBoth(const CompareInput& a, const CompareInput& b,
                   const CompareParams& p, Prepared* pa, Prepared* pb,
                   Comparison* c) {
  c->by = p.by == CompareBy::kVolume ? CompareBy::kVolume : CompareBy::kPose;
  if (p.by == CompareBy::kAuto)
    for (const CompareInput* in : {&a, &b})
      if (in->no_pose && c->by == CompareBy::kPose) {
        c->by = CompareBy::kVolume;
        c->by_reason = NameOf(*in, in == &a ? "A" : "B") +
                       " has no pose descriptors: " + *in->no_pose;
      }
  for (;;) {
    Result<Prepared> ra = Prepare(a, p, c->by);
    Result<Prepared> rb = ra.ok() ? Prepare(b, p, c->by) : ra.status();
    const Status& failed = !ra.ok() ? ra.status() : rb.status();
    const CompareInput& which = !ra.ok() ? a : b;
    if (ra.ok() && rb.ok()) {
      *pa = std::move(ra).value();
      *pb = std::move(rb).value();
      return Status::Ok();
    }
    // Poses that cannot be measured: kAuto compares volumes instead.
    if (p.by != CompareBy::kAuto || c->by != CompareBy::kPose)
      return failed.WithContext(NameOf(which, &which == &a ? "A" : "B"));
    c->by = CompareBy::kVolume;
    c->by_reason = NameOf(which, &which == &a ? "A" : "B") +
                   "'s poses cannot be compared: " + failed.message();
  }
}

// Calibrated on the Bandai takes of ../shared/mocap (bench/README.md,
// "compare_calibration"): the mean cell cost below which two takes look
// like the same movement, and above which like different ones.
constexpr double kTempoWeight = 0.3;
constexpr double kPoseSameBelow = 1.08, kPoseDifferentAbove = 2.91;
constexpr double kVolumeSameBelow = 0.56, kVolumeDifferentAbove = 1.52;

CompareVerdict Judge(const Comparison& c) {
  CompareVerdict v;
  double worst_tempo = 0;
  for (const TempoSegment& s : c.segments)
    worst_tempo = std::max(worst_tempo,
                           std::abs(std::log(std::max(s.tempo_ratio, 1e-3))));
  v.score = c.dtw_cost + kTempoWeight * worst_tempo;
  const bool pose = c.by == CompareBy::kPose;
  v.same_below = pose ? kPoseSameBelow : kVolumeSameBelow;
  v.different_above = pose ? kPoseDifferentAbove : kVolumeDifferentAbove;
  v.kind = v.score < v.same_below        ? VerdictKind::kSame
           : v.score > v.different_above ? VerdictKind::kDifferent
                                         : VerdictKind::kCannotTell;
  return v;
}

}  // namespace

Result<Comparison> CompareTakes(const CompareInput& a, const CompareInput& b,
                                const CompareParams& p) {
  KINESPHERE_RETURN_IF_ERROR(CheckParams(p));
  Comparison c;
  Prepared prepared_a, prepared_b;
  KINESPHERE_RETURN_IF_ERROR(
      PrepareBoth(a, b, p, &prepared_a, &prepared_b, &c));
  Prepared* pa = &prepared_a;
  Prepared* pb = &prepared_b;
  if (pa->track.dim != pb->track.dim)
    return Status::InvalidArgument(
        "the two takes' pose features differ in length");
  c.rate_hz = p.rate_hz;
  c.duration_a_s = (a.motion.frame_count - 1) / a.motion.fps;
  c.duration_b_s = (b.motion.frame_count - 1) / b.motion.fps;
  const int n = pa->track.n, m = pb->track.n, dim = pa->track.dim;
  c.a_still_lead_s = pa->still.lead / p.rate_hz;
  c.a_still_tail_s = pa->still.tail / p.rate_hz;
  c.b_still_lead_s = pb->still.lead / p.rate_hz;
  c.b_still_tail_s = pb->still.tail / p.rate_hz;

  Alignment al;
  if (p.sync) {
    Result<Alignment> synced = SyncAlign(pa, pb, p, c.by, &c);
    if (!synced.ok()) return synced.status();
    al = std::move(synced).value();
  } else {
    al = Align(pa, pb, p, c.by);
  }
  const DtwPath& path = al.path;
  c.dtw_cells = path.window_cells;
  c.dtw_window_bytes = path.largest_window;
  c.dtw_levels = path.levels;
  ReadPath(path, al.a, al.b, al.step_penalty, p.rate_hz, &c);
  const auto [lo, hi] =
      FindMovingPart(path, pa->still, pb->still, n, m, p.rate_hz, &c);
  if (p.sync) {
    // One piece at tempo 1 over the overlap.
    c.tempo_ratio = 1;
    const double from = path.cells.front().first / p.rate_hz;
    const double to = path.cells.back().first / p.rate_hz;
    if (to > from)
      c.segments.push_back(
          {from, to, from + c.sync_offset_s, to + c.sync_offset_s, 1.0});
  } else if (hi > lo) {
    SegmentTempo(lo, hi, p.max_segments, p.rate_hz, &c);
  }
  PairKeyframes(a, b, *pa, *pb, dim, p.match_window_s, &c);
  c.verdict = Judge(c);
  return c;
}

}  // namespace kinesphere
