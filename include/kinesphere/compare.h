// Comparing two performances of one dance (after Hachimura's professional /
// amateur Noh experiment): B's time is aligned onto A's by dynamic time
// warping, the characteristic frames of A are paired with those of B, and
// the tempo of B relative to A is summarised.
//
// Units: seconds, litres; frames 0-based. Pose distances are plain L2
// distances between the per-frame pose features (the single-pose
// descriptor, see descriptor.h), in the descriptor's units.
//
// The alignment, as CompareTakes does it:
//  1. Features. Every frame's pose feature (the single-pose descriptor, no
//     time context, so tempo does not leak into the cost) and its volume as a
//     robust z-score of the take's own curve ((V - median) / IQR, so a tall
//     and a small performer compare) are resampled at `rate_hz` (30 Hz) by
//     linear interpolation, whatever each take's frame rate.
//  2. Still ends: a take's leading and trailing samples whose pose speed
//     (smoothed over `still_smooth_s`) stays below `still_fraction` of the
//     take's 90th-percentile speed are its still ends (each at most
//     `max_still_share` of the take).
//  3. Open-ended DTW: cost of a pair (i, j) = (|pose_a - pose_b| / s_pose +
//     w |z_a - z_b|) / (1 + w), w = `volume_weight`, s_pose the mean of the
//     two takes' RMS pose spread (distance to the take's mean pose), with
//     symmetric steps (diagonal 2c, horizontal and vertical c plus
//     `step_penalty`, so one take's stretch is not collapsed onto a single
//     moment of the other merely because the two are unlike there). The
//     path may begin anywhere within A's still lead paired with B's first
//     sample, or within B's still lead paired with A's first, and end
//     likewise within the still tails: a still lead-in or tail (as found in
//     2) is not forced onto the other take's first or last moment. Samples
//     left out are not compared.
//  4. Memory bound: coarse to fine (FastDTW): both sequences are halved
//     until the full matrix has at most 2^22 cells (4 MiB), aligned there,
//     and at each finer level only a window of `band_radius` samples round
//     the projected path is searched. Memory is one byte per window cell,
//     at most about (n_a + n_b) * (4 * band_radius + 4) bytes per level plus
//     O(n_a + n_b) (n = samples at `rate_hz`): linear in the takes' length;
//     the largest level measured 1.3 MB for two 10-minute takes
//     (bench/compare_bench.cc). Besides, the per-frame pose features hold 51
//     floats per frame of each take (about 15 MB for 10 minutes at 120 fps).
//     Time is linear too.
//  5. The warp: for each A sample on the path, the mean B time of the cells
//     pairing it. Before the path's first and after its last A sample (a
//     still part left out) the warp continues at slope 1, clamped to B's
//     duration.
//
// By volume (CompareBy::kVolume, the paper's own comparison; the default
// when either take has no pose descriptors): the same alignment, with each
// sample's feature the pair (z, volume_slope_s * dz/dt) of the volume's
// robust z-score z (1.) and its derivative per second after a Gaussian
// smoothing of volume_smooth_s, instead of the pose; pair distances are
// then distances between these (dimensionless) features.
//
// In sync (CompareParams::sync, for takes recorded together or exported
// twice): no warp. B's time is A's plus an offset, given or found: the lag,
// within max_sync_offset_s and with at least half the shorter take
// overlapping, that maximises the correlation of the two volume z-scores
// (in steps of 1 / rate_hz). The path is the diagonal over the overlap and
// the tempo 1 by construction.
//
// The verdict (CompareVerdict): a score, the alignment's mean cell cost
// (dtw_cost, the cost of 3. per sample, dimensionless) plus 0.3 times the
// largest |ln tempo_ratio| of its tempo segments (a warp that must race
// and crawl to fit is a sign of unrelated movements), against two
// thresholds per kind of feature, calibrated on the Bandai takes of
// ../shared/mocap (bench/compare_calibration.cc; bench/README.md has the
// figures): below `same_below` (which 5% of the pairs of different
// contents reach) the two look like the same movement; above
// `different_above` (which 5% of the pairs of one content in two styles
// pass) like different movements; in between it cannot tell.
//
// Thread safety: pure functions of their inputs.
#ifndef KINESPHERE_COMPARE_H_
#define KINESPHERE_COMPARE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "kinesphere/catalog.h"
#include "kinesphere/keyframes.h"
#include "kinesphere/motion.h"
#include "kinesphere/status.h"
#include "kinesphere/volume.h"

namespace kinesphere {

// What the alignment compares (see the top of this file).
enum class CompareBy {
  kAuto,    // the poses when both takes have pose descriptors, else volumes
  kPose,    // the poses and the volumes
  kVolume,  // the volume curves only
};
// "auto", "pose", "volume".
const char* CompareByName(CompareBy by);

struct CompareParams {
  CompareBy by = CompareBy::kAuto;
  // The volume feature (kVolume): the derivative's weight (seconds) and the
  // smoothing before it is taken (Gaussian standard deviation, seconds).
  double volume_slope_s = 0.25;
  double volume_smooth_s = 0.1;
  // No warp: B's time is A's plus sync_offset_s when given, else the offset
  // found (see the top of this file), searched within +-max_sync_offset_s.
  bool sync = false;
  std::optional<double> sync_offset_s;
  double max_sync_offset_s = 10;
  double rate_hz = 30;   // the internal rate of the alignment, > 0
  int band_radius = 16;  // samples at rate_hz round the coarse path, >= 1
  double volume_weight = 0.5;
  // Added to the cost of each step that advances only one take (a moment of
  // one held against several of the other), in cell-cost units; see 3.
  double step_penalty = 0.3;
  double still_fraction = 0.1;
  double max_still_share = 0.25;
  double still_smooth_s = 0.5;
  // A key-frame of A is paired with the selected key-frame of B of the same
  // kind nearest to its aligned time, if no farther than this (seconds of
  // B's time), each key-frame of B at most once (closest pairs first).
  double match_window_s = 0.5;
  // The warp is summarised by at most this many tempo segments: the fewest
  // pieces, each at least 1 s and a tenth of the moving part of A long,
  // whose least-squares lines fit the warp to within 0.1 s RMS (optimal
  // breakpoints by dynamic programming over up to 400 points of the warp).
  int max_segments = 6;
};

struct CompareKeyframe {
  std::int64_t id = 0;  // catalog key-frame id (0 when not from a catalog)
  int frame = 0;
  double time_s = 0;
  ExtremumKind kind = ExtremumKind::kMax;
  double volume_l = 0;
};

// One take as the comparison reads it.
struct CompareInput {
  std::string name;  // names the take in error messages ("A" / "B" if empty)
  // Set when the take's poses cannot be compared (the catalog's reason it
  // has no pose descriptors): CompareBy::kAuto then compares volumes.
  std::optional<std::string> no_pose;
  Motion motion;
  std::vector<double> volume_l;  // one per frame of `motion`, NaN = none
  std::vector<CompareKeyframe> keyframes;  // its selected key-frames
};

// A stretch of A's time over which B's tempo is about constant.
struct TempoSegment {
  double a_from_s = 0, a_to_s = 0;
  double b_from_s = 0, b_to_s = 0;
  // (b_to_s - b_from_s) / (a_to_s - a_from_s): seconds of B per second of
  // A, so 1.3 means B is 1.3x slower there.
  double tempo_ratio = 1;
};

struct KeyframePair {
  // "a", "b", ..., "z", "aa", "ab", ... in A's time order for the matched
  // pairs; empty for a key-frame of A with no partner.
  std::string label;
  CompareKeyframe a;
  std::optional<CompareKeyframe> b;  // none: unmatched
  double b_aligned_time_s = 0;       // a.time_s through the warp
  double distance = 0;  // pose distance between a and b (NaN unmatched)
};

// Whether two takes look like the same movement (see the top of this
// file).
enum class VerdictKind { kSame, kDifferent, kCannotTell };
// "same movement", "different movements", "cannot tell".
const char* VerdictName(VerdictKind kind);

struct CompareVerdict {
  VerdictKind kind = VerdictKind::kCannotTell;
  double score = 0;  // see the top of this file
  // The thresholds of the features compared (pose or volume).
  double same_below = 0, different_above = 0;
};

struct Comparison {
  // What was compared: kPose or kVolume (never kAuto), and, when kAuto chose
  // volumes, why (the take without poses and its reason).
  CompareBy by = CompareBy::kPose;
  std::string by_reason;
  // In sync: B's time = A's + sync_offset_s, given or found.
  bool synced = false;
  double sync_offset_s = 0;
  bool sync_offset_found = false;
  CompareVerdict verdict;
  double duration_a_s = 0, duration_b_s = 0;  // (frames - 1) / fps
  double rate_hz = 30;
  // The mean pose distance between the paired samples along the alignment.
  double cost = 0;
  // The mean DTW cell cost (dimensionless) along the alignment.
  double dtw_cost = 0;
  // The moving part of A: its aligned times outside the still ends of
  // both takes (A's own, and those whose warp falls in B's still ends),
  // where a still pose held against a still pose leaves the warp
  // arbitrary. The whole aligned part when that leaves under 3 samples.
  double moving_from_s = 0, moving_to_s = 0;
  // Over the moving part: (B's time at its end - at its start) / (its
  // length): seconds of B per second of A.
  double tempo_ratio = 1;
  // The moving part cut where the tempo changes: in A's time order,
  // contiguous.
  std::vector<TempoSegment> segments;
  // The alignment at rate_hz: (A time, B time) per path cell, in order.
  std::vector<std::pair<double, double>> path;
  // The warp: warp[k] is the B time (s) of A's time k / rate_hz, for every
  // A sample (continued at slope 1 outside the path, see above).
  std::vector<double> warp;
  // Beside warp: warp_distance[k] is the mean pose distance of the path
  // cells pairing A's sample k (the descriptor's units), NaN for a sample
  // the path leaves out (a still end not compared).
  std::vector<double> warp_distance;
  // Still ends found (seconds).
  double a_still_lead_s = 0, a_still_tail_s = 0;
  double b_still_lead_s = 0, b_still_tail_s = 0;
  std::vector<KeyframePair> pairs;           // one per key-frame of A, in time
  std::vector<CompareKeyframe> unmatched_b;  // in time order
  int matched = 0;                           // pairs with a partner
  // 2 * matched / (key-frames of A + key-frames of B); 1 when neither has
  // any.
  double matched_share = 1;
  // Search size: DTW cells evaluated over all levels, the largest level's
  // window (bytes of step memory), coarse-to-fine levels.
  std::int64_t dtw_cells = 0, dtw_window_bytes = 0;
  int dtw_levels = 1;
};

// A time of A mapped through the comparison's warp onto B (seconds): `warp`
// interpolated linearly, held at its ends.
double AlignedTime(const Comparison& c, double a_s);

// Compares two takes (see the top of this file). Errors (InvalidArgument,
// prefixed with the take's name): a take with fewer than 2 frames or less than
// 2 samples at rate_hz; comparing poses (kPose, or kAuto when both have
// them): a skeleton that does not map onto the canonical body, no frame
// whose pose can be measured; comparing volumes: no volume at any frame;
// a volume curve whose length is not the frame count, a key-frame outside
// the take; in sync, no offset with enough overlap; parameters out of
// range.
Result<Comparison> CompareTakes(const CompareInput& a, const CompareInput& b,
                                const CompareParams& params = {});

// Everything a comparison of two catalogued performances yields, with what
// the presentation needs to draw it.
struct PerformanceComparison {
  PerformanceRecord a, b;
  VolumeCurve curve_a, curve_b;  // as catalogued
  std::vector<SkeletonPoint> skeleton_a, skeleton_b;
  std::vector<KeyframeRecord> keyframes_a, keyframes_b;  // selected
  Comparison comparison;
};

// Resolves `spec_a` and `spec_b` (an id, a path, or a unique file-name /
// path suffix) in `catalog`, reads both files again from the paths the
// catalog holds (with the unit and up axis they were indexed with when
// those were given by the user), and compares them. Errors: no performance
// matches (NotFound) or several do (InvalidArgument, listing them); the file
// (or an AMC's ASF) is gone (NotFound: "... is gone since it was indexed")
// or its content differs from what was indexed (InvalidArgument: "... has
// changed since it was indexed (content hash ...)"); the take has no pose
// descriptors and params.by is kPose (InvalidArgument, with the catalog's
// reason); and
// CompareTakes' errors, each prefixed with the file's path.
Result<PerformanceComparison> ComparePerformances(
    Catalog& catalog, const std::string& spec_a, const std::string& spec_b,
    const CompareParams& params = {});

}  // namespace kinesphere

#endif  // KINESPHERE_COMPARE_H_
