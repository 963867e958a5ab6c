#include "kinesphere/units.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "formats/point_extent.h"

namespace kinesphere {

std::optional<double> PerformerHeight(const Motion& m) {
  const int F = m.frame_count;
  const std::size_t P = m.point_count();
  if (F == 0 || P == 0) return std::nullopt;
  const int u = UpIndex(m.up);
  const int samples = std::min(F, 240);
  std::vector<double> extents;
  extents.reserve(samples);
  for (int s = 0; s < samples; ++s) {
    const int f = static_cast<int>(static_cast<long long>(s) * F / samples);
    std::array<double, 3> e;
    if (internal::PresentExtent(m, f, &e) >= 2) extents.push_back(e[u]);
  }
  if (extents.empty()) return std::nullopt;
  std::size_t k = (extents.size() * 9) / 10;
  if (k >= extents.size()) k = extents.size() - 1;
  std::nth_element(extents.begin(), extents.begin() + k, extents.end());
  return extents[k];
}

std::optional<UpAxis> InferUpAxis(const Motion& m) {
  const int F = m.frame_count;
  const std::size_t P = m.point_count();
  if (F == 0 || P < 2) return std::nullopt;
  const int samples = std::min(F, 240);
  std::vector<double> ey, ez;
  for (int s = 0; s < samples; ++s) {
    const int f = static_cast<int>(static_cast<long long>(s) * F / samples);
    std::array<double, 3> e;
    if (internal::PresentExtent(m, f, &e) < 2) continue;
    ey.push_back(e[1]);
    ez.push_back(e[2]);
  }
  if (ey.empty()) return std::nullopt;
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double y = median(ey), z = median(ez);
  if (y >= 1.5 * z) return UpAxis::kY;
  if (z >= 1.5 * y) return UpAxis::kZ;
  return std::nullopt;
}

std::optional<Unit> UnitForHeight(double height) {
  if (!(height > 0) || !std::isfinite(height)) return std::nullopt;
  const Unit candidates[] = {Unit::kMillimetre, Unit::kCentimetre, Unit::kMetre,
                             Unit::kInch, Unit::kCmu};
  Unit best = Unit::kMetre;
  double best_d = std::numeric_limits<double>::infinity();
  for (Unit c : candidates) {
    double d = std::abs(std::log(height * MetresPer(c) / 1.6));
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  const double metres = height * MetresPer(best);
  if (metres < kMinPersonHeightM || metres > kMaxPersonHeightM)
    return std::nullopt;
  return best;
}

}  // namespace kinesphere
