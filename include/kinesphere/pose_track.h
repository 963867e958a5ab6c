// The 10 fps rows of a take (issue 21): the context descriptor
// (descriptor.h, version 2) of every s-th frame, s = max(1, round(fps /
// 10)), which movement searches compare (the take mean for centring, the
// subsequence DTW of `similar` and phrase search).
//
// Rows: X_k = D(k s) for k = 0 .. ceil(F / s) - 1, a frame without a
// descriptor (more than kMaxMissingBones bones missing, or no heading)
// skipped; a partial descriptor is a partial row (its missing bones 0, as
// in descriptor.h), so a take missing a marker throughout still has rows. They
// are kept as a pose track: the single-pose form P(g; g) and the heading angle
// of each frame g that some row uses (its centre, and the two context frames
// the context form chose for it, see FrameDescriptor), and per row the three
// frames' indices. A row is rebuilt as
//   D(t) = [R(t - g-) P(g-; g-), P(t; t), R(t - g+) P(g+; g+)] / sqrt(3)
// where R(t - g) turns by heading(t) - heading(g) about +y, each context
// pose keeping the bones of P(t; t) only: exactly the context form of t,
// because P(g; t) = R_t R_g^-1 P(g; g). When round(0.7
// fps) is a multiple of s (30, 60, 100, 120 fps ...) the context frames are
// row frames themselves and the track holds about one pose per row.
//
// Units: poses as in descriptor.h (weighted unit bone directions), headings
// in radians, frames 0-based. Pure functions; PoseTrack is a plain value.
#ifndef KINESPHERE_POSE_TRACK_H_
#define KINESPHERE_POSE_TRACK_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/motion.h"

namespace kinesphere {

// The rate of the rows.
inline constexpr double kRowRateHz = 10;

// s = max(1, round(fps / kRowRateHz)): frames between two rows.
int RowStep(double fps);

struct PoseTrack {
  int step = 0;                 // s, frames between rows (0: no track)
  std::vector<int> frames;      // the frames whose poses are kept, ascending
  std::vector<float> poses;     // kPoseDim per frame of `frames`: P(g; g)
  std::vector<float> headings;  // radians per frame of `frames`
  // A row: the indices into `frames` of its context frame before, its
  // centre (the row's frame k s) and its context frame after.
  struct Row {
    std::uint32_t before = 0, centre = 0, after = 0;
  };
  std::vector<Row> rows;  // in frame order
  // The take mean m: the mean of the rows (kDescriptorDim floats; RowsMean,
  // each bone over the rows that have it); empty when there are no rows.
  std::vector<float> mean;

  std::size_t size() const { return rows.size(); }
  int RowFrame(std::size_t r) const { return frames[rows[r].centre]; }
};

// The track of a whole take. No rows when the take has no frame with a
// descriptor (or no frames).
PoseTrack MakePoseTrack(const Motion& motion, const SkeletonMap& map);

// Row r of `track` as a context descriptor: kDescriptorDim floats to `out`.
void TrackRow(const PoseTrack& track, std::size_t r, float* out);
// Every row, kDescriptorDim floats each, in order.
std::vector<float> TrackRows(const PoseTrack& track);
// The mean of `n` rows of kDescriptorDim floats (empty when n is 0): each
// bone's values over the rows that have the bone (BoneMaskOf), so that a
// missing bone does not pull the mean toward 0; 0 for a bone no row has.
// For whole rows, the plain mean.
std::vector<float> RowsMean(const float* rows, std::size_t n);

}  // namespace kinesphere

#endif  // KINESPHERE_POSE_TRACK_H_
