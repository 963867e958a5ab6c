// Inferring a take's length unit from the performer's size.
#ifndef KINESPHERE_UNITS_H_
#define KINESPHERE_UNITS_H_

#include <optional>

#include "kinesphere/motion.h"

namespace kinesphere {

// The performer's height in the motion's own units: the 90th percentile,
// over (up to 240 evenly sampled) frames, of the body points' extent along
// the up axis. nullopt when no frame has two present points.
std::optional<double> PerformerHeight(const Motion& motion);

// The unit in which `height` (file units) is a plausible human height: a
// person is 1.0 to 2.2 m tall, so the candidate units (mm, cm, m, in, cmu)
// never overlap there. Picks the unit putting the height nearest to 1.6 m on
// a log scale; nullopt when that is still outside 0.5 to 3 m (not a person:
// a robot arm, a face, a prop).
std::optional<Unit> UnitForHeight(double height);

// The heights, in metres, outside which a take is no person: UnitForHeight
// gives up there, and a unit forced with --unit that puts the performer
// there is a warning.
inline constexpr double kMinPersonHeightM = 0.5;
inline constexpr double kMaxPersonHeightM = 3.0;

// The up axis a standing body suggests: the median over sampled frames of
// the body points' extent along y and along z; the one at least 1.5 times
// the other is up. nullopt when neither clearly is (the caller keeps the
// format's usual axis).
std::optional<UpAxis> InferUpAxis(const Motion& motion);

}  // namespace kinesphere

#endif  // KINESPHERE_UNITS_H_
