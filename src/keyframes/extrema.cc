#include <algorithm>

#include "kinesphere/keyframes.h"

namespace kinesphere {
namespace {

// scipy.signal._peak_finding_utils._local_maxima_1d. Comparisons with NaN are
// false, so NaN frames can be neither peaks nor strictly lower neighbours.
std::vector<int> LocalMaxima(const std::vector<double>& x) {
  std::vector<int> peaks;
  const int n = static_cast<int>(x.size());
  int i = 1;
  const int i_max = n - 1;
  while (i < i_max) {
    if (x[i - 1] < x[i]) {
      int ahead = i + 1;
      while (ahead < i_max && x[ahead] == x[i]) ++ahead;
      if (x[ahead] < x[i]) {
        peaks.push_back((i + ahead - 1) / 2);
        i = ahead;
      }
    }
    ++i;
  }
  return peaks;
}

// scipy.signal.peak_prominences without a window.
double Prominence(const std::vector<double>& x, int peak) {
  const double h = x[peak];
  double left_min = h, right_min = h;
  for (int i = peak; i >= 0 && x[i] <= h; --i)
    left_min = std::min(left_min, x[i]);
  for (int i = peak; i < static_cast<int>(x.size()) && x[i] <= h; ++i)
    right_min = std::min(right_min, x[i]);
  return h - std::max(left_min, right_min);
}

}  // namespace

std::string_view ExtremumKindName(ExtremumKind k) {
  switch (k) {
    case ExtremumKind::kMax:
      return "max";
    case ExtremumKind::kMin:
      return "min";
    case ExtremumKind::kSlope:
      return "slope";
  }
  return "max";
}

std::optional<ExtremumKind> ParseExtremumKind(std::string_view name) {
  for (ExtremumKind k :
       {ExtremumKind::kMax, ExtremumKind::kMin, ExtremumKind::kSlope})
    if (name == ExtremumKindName(k)) return k;
  return std::nullopt;
}

std::vector<Extremum> FindExtrema(const std::vector<double>& v) {
  std::vector<double> neg(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) neg[i] = -v[i];
  std::vector<Extremum> out;
  for (int p : LocalMaxima(v))
    out.push_back({p, ExtremumKind::kMax, v[p], Prominence(v, p), true});
  for (int p : LocalMaxima(neg))
    out.push_back({p, ExtremumKind::kMin, v[p], Prominence(neg, p), true});
  std::sort(out.begin(), out.end(), [](const Extremum& a, const Extremum& b) {
    return a.frame < b.frame;
  });
  return out;
}

}  // namespace kinesphere
