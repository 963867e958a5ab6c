// A one-page SVG summary of a take: its volume curve with the key-frames
// marked, and the body at each key-frame seen from the front and from the
// side, standing on its floor hull.
//
// Pure function of its input; thread-safe.
#ifndef KINESPHERE_SUMMARY_SVG_H_
#define KINESPHERE_SUMMARY_SVG_H_

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "kinesphere/keyframes.h"

namespace kinesphere {

// How many key-frames a picture draws unless told otherwise: 24 figures are
// five rows of a page, and 24 numbered markers stay apart on the curve of a
// 10-minute take.
inline constexpr int kDefaultSummaryMaxKeyframes = 24;

struct SummaryKeyframe {
  std::int64_t id = 0;  // the catalog's key-frame id (`pose --keyframe`);
                        // 0 = none (not shown)
  int frame = 0;        // 0-based frame of the take
  double time_s = 0;    // its time, seconds from the first frame
  ExtremumKind kind = ExtremumKind::kMax;
  double volume_l = 0;      // the volume there, litres
  double area_m2 = 0;       // the floor hull's area there, m^2 (NaN: none)
  double height_m = 0;      // the body's height there, metres (NaN: none)
  double prominence_l = 0;  // litres; decides which key-frames a picture
                            // with max_keyframes keeps (NaN counts least)
  // The body points at that frame, the ones whose floor hull the volume
  // measures; metres, y up, turned so that the performer faces the viewer
  // of the front view: x to the viewer's right, z toward the viewer.
  // Points with a non-finite coordinate are missing and not drawn.
  std::vector<std::array<double, 3>> points;
  // Joints derived from the points (a marker set's canonical body), same
  // axes; drawn with SummaryPicture::joint_bones, not part of the floor
  // hull. Non-finite = missing.
  std::vector<std::array<double, 3>> joints;
  // Bones of this key-frame's own body (pairs of indices into `points`),
  // for pictures that mix the bodies of several takes (compare_svg.h);
  // RenderSummarySvg draws these as well as SummaryPicture::bones.
  // Out-of-range pairs are ignored.
  std::vector<std::pair<int, int>> edges;
};

struct SummaryPicture {
  std::string title;  // shown at the top, e.g. the performance's path
  // What names the take besides ("performer Ana · piece Bolero", metadata.h
  // NamingText): the header's facts start with it when not empty.
  std::string names;
  double fps = 0;  // frame rate of `volume_l`, > 0
  // The volume curve, litres, one entry per frame; NaN = no volume at that
  // frame (the line is broken there).
  std::vector<double> volume_l;
  // The key-frames, in any order (drawn in time order).
  std::vector<SummaryKeyframe> keyframes;
  // At most this many key-frames get a marker and a figure: the most
  // prominent ones (ties: the earlier), drawn in time order; the others are
  // small grey dots on the curve. <= 0: all.
  int max_keyframes = kDefaultSummaryMaxKeyframes;

  // How a body is drawn. Out-of-range pairs are ignored.
  std::vector<std::pair<int, int>> bones;        // indices into `points`
  std::vector<std::pair<int, int>> joint_bones;  // indices into `joints`
  bool markers = false;  // the points are markers: drawn as dots
  // Point names (the dots' tooltips); empty or one per point.
  std::vector<std::string> point_names;
  // Shown above the figures when not empty, e.g. why the skeleton is
  // unknown. When there are neither bones nor joint_bones, the points are
  // joined by a nearest-neighbour tree (the same for every key-frame: the
  // shortest connections by their median length over the key-frames).
  std::string body_note;
  // Appended to the header's facts when not empty: how much of the take's
  // movement its key-frames cover (e.g. "coverage 100% of 6.7 s moving").
  std::string coverage_note;
};

// A standalone SVG document (UTF-8, no external resources, 1200 px wide;
// the height grows with the number of figure rows):
//  * a header: the title (its end, when too long for the page), the take's
//    frames, rate and duration, how many key-frames there are and how many
//    are drawn, and a legend;
//  * the volume curve, seconds on x and litres on y, with axes, ticks at
//    1-2-5 steps and labels; each drawn key-frame marked by a triangle just
//    outside the curve (above it, red: maximum; below it, blue: minimum;
//    class "kf-marker max" / "kf-marker min"), numbered 1.. in time order
//    (class "kf-label": placed clear of the curve, the markers and each
//    other, the most prominent first; a number that finds no free place is
//    left out, the figure still has it); the key-frames not drawn are grey
//    dots on the curve (class "kf-other");
//  * one cell per drawn key-frame (class "figure max" / "figure min"), in
//    rows that wrap to the page width, all at one scale with a scale bar:
//    the body from the front and from the performer's right side (bones
//    behind the body's middle lighter), both seen from 15 degrees above,
//    standing on the shaded floor hull of its points (the convex hull the
//    volume measures, at the height of the lowest point of all drawn
//    key-frames); under it the number, the key-frame id, the frame, the
//    time, the kind and the volume.
// Every text from the input (title, point names, body note) is sanitized
// (invalid UTF-8 and control characters replaced) and XML-escaped, and no
// two texts overlap (their widths are bounded with DejaVu Sans Bold's
// metrics).
std::string RenderSummarySvg(const SummaryPicture& p);

// The body at the picture's first key-frame (in time order) alone, as an
// inline <svg class="pose-figure max|min"> element (no XML declaration, so
// that it can be put in an HTML page): the front and the side view on the
// floor hull as in RenderSummarySvg, the body `height_px` tall, no text but
// its <title> (key-frame id, kind, frame, time, and the body note). The
// picture's curve and max_keyframes are ignored.
std::string RenderFigureSvg(const SummaryPicture& p, double height_px = 120);

// The body at the picture's first key-frame (in time order) as a thumbnail
// for a list: an inline <svg class="pose-figure pose-thumb max|min">, the
// front view alone seen from 15 degrees above, `height_px` tall, on its
// shaded floor hull, the bones as two paths (those behind the body's middle
// lighter; a body without bones as its points), in the kind's colour;
// about a tenth of RenderFigureSvg's bytes. Its <title> as there.
std::string RenderPoseThumbSvg(const SummaryPicture& p, double height_px = 42);

}  // namespace kinesphere

#endif  // KINESPHERE_SUMMARY_SVG_H_
