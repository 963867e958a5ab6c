// Characteristic-frame candidates: the local extrema of a volume curve.
//
// Frames are 0-based indices into the curve. Pure functions; thread-safe.
#ifndef KINESPHERE_KEYFRAMES_H_
#define KINESPHERE_KEYFRAMES_H_

#include <optional>
#include <string_view>
#include <vector>

namespace kinesphere {

// kMax and kMin are extrema of the volume curve (FindExtrema). kSlope is a
// key-frame of the selection's coverage step (selection.h, step 5) where a
// movement has no extremum of the volume: the frame of its steepest rise or
// fall (the largest |dV/dt| of the smoothed curve); it has no prominence (0).
enum class ExtremumKind { kMax, kMin, kSlope };
// "max", "min", "slope".
std::string_view ExtremumKindName(ExtremumKind k);
// The kind named (as ExtremumKindName writes it); nullopt when unknown.
std::optional<ExtremumKind> ParseExtremumKind(std::string_view name);

struct Extremum {
  int frame = 0;
  ExtremumKind kind = ExtremumKind::kMax;
  double value = 0;       // the curve's value at `frame` (litres for V)
  double prominence = 0;  // scipy.signal.peak_prominences of the peak (of -v
                          // for minima), same unit as the curve
  bool selected = true;   // kept by the selection (see selection.h)
};

// Every local maximum and minimum of `v`, in frame order, with exactly the
// semantics of scipy.signal.find_peaks (no thresholds) applied to v and -v:
// a peak has strictly lower neighbours; a plateau of equal values yields its
// middle frame, rounded down; the first and last frame never count. NaN
// entries (frames without volume) split the curve: no extremum is found on a
// NaN or with one as its neighbour, and prominence bases stop at NaN.
std::vector<Extremum> FindExtrema(const std::vector<double>& v);

}  // namespace kinesphere

#endif  // KINESPHERE_KEYFRAMES_H_
