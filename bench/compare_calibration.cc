// Calibration of the comparison's verdict (compare.h): every pair of takes
// within each Bandai dataset of ../shared/mocap (bandai1: 6 contents in 15
// styles, bandai2: 10 contents in 7 styles; the few single takes of other
// contents included), compared by pose and by volume. For the pairs of one
// content in two styles and the pairs of different contents: the verdict's
// score as quantiles, how well it tells them apart (AUC), the thresholds
// the calibration suggests (the 5th percentile of the different contents'
// scores, the 95th of the same content's) and how the thresholds in use
// (compare.cc) sort the pairs.
//
//   build/bin/compare_calibration [MOCAP_DIR]   (default ../shared/mocap)
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "kinesphere/compare.h"
#include "kinesphere/read.h"
#include "kinesphere/volume.h"

namespace fs = std::filesystem;
using namespace kinesphere;

namespace {

struct Take {
  std::string dataset, content, style;
  CompareInput input;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

double ShareBelow(const std::vector<double>& v, double x) {
  return v.empty() ? 0
                   : double(std::count_if(v.begin(), v.end(),
                                          [&](double y) { return y < x; })) /
                         v.size();
}

// The probability that a score of `lo` is below one of `hi` (ties half).
double Auc(const std::vector<double>& lo, std::vector<double> hi) {
  std::sort(hi.begin(), hi.end());
  double wins = 0;
  for (double x : lo) {
    const auto l = std::lower_bound(hi.begin(), hi.end(), x);
    const auto u = std::upper_bound(hi.begin(), hi.end(), x);
    wins += (hi.end() - u) + 0.5 * (u - l);
  }
  return lo.empty() || hi.empty() ? 0 : wins / (lo.size() * hi.size());
}

// The Bandai takes of `root`, or an error message.
std::string ReadTakes(const std::string& root, std::vector<Take>* takes) {
  for (const char* dataset : {"bandai1", "bandai2"}) {
    const fs::path dir = fs::path(root) / dataset;
    if (!fs::is_directory(dir))
      return dir.string() + ": not a folder (give the mocap folder)";
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".bvh") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      // dataset-N_<content>_<style>_001.bvh
      const std::string name = f.filename().string();
      const std::size_t a = name.find('_'), c = name.rfind('_');
      const std::size_t b = name.rfind('_', c - 1);
      if (a == b) continue;
      Result<Motion> m = ReadMotion(f.string());
      if (!m.ok()) return m.status().message();
      Take t{dataset,
             name.substr(a + 1, b - a - 1),
             name.substr(b + 1, c - b - 1),
             {}};
      t.input.name = name;
      t.input.volume_l = ComputeVolumeCurve(*m).volume_l;
      t.input.motion = std::move(m).value();
      takes->push_back(std::move(t));
    }
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  const std::string root = argc > 1 ? argv[1] : "../shared/mocap";
  std::vector<Take> takes;
  if (const std::string error = ReadTakes(root, &takes); !error.empty()) {
    std::fprintf(stderr, "compare_calibration: %s\n", error.c_str());
    return 2;
  }
  for (CompareBy by : {CompareBy::kPose, CompareBy::kVolume}) {
    CompareParams p;
    p.by = by;
    std::vector<double> same, other;
    CompareVerdict in_use;
    for (std::size_t i = 0; i < takes.size(); ++i)
      for (std::size_t j = i + 1; j < takes.size(); ++j) {
        if (takes[i].dataset != takes[j].dataset) continue;
        const bool same_content = takes[i].content == takes[j].content;
        if (same_content && takes[i].style == takes[j].style) continue;
        Result<Comparison> r = CompareTakes(takes[i].input, takes[j].input, p);
        if (!r.ok()) {
          std::fprintf(stderr, "compare_calibration: %s\n",
                       r.status().message().c_str());
          return 2;
        }
        (same_content ? same : other).push_back(r->verdict.score);
        in_use = r->verdict;
      }
    std::printf(
        "by %s: %zu pairs of one content in two styles, %zu of "
        "different contents; AUC %.3f\n",
        CompareByName(by), same.size(), other.size(), Auc(same, other));
    std::printf("  one content:        p50 %.3f  p90 %.3f  p95 %.3f\n",
                Quantile(same, 0.5), Quantile(same, 0.9), Quantile(same, 0.95));
    std::printf("  different contents: p05 %.3f  p10 %.3f  p50 %.3f\n",
                Quantile(other, 0.05), Quantile(other, 0.1),
                Quantile(other, 0.5));
    std::printf(
        "  suggested thresholds: same below %.2f, different above "
        "%.2f\n",
        Quantile(other, 0.05), Quantile(same, 0.95));
    const double lo = in_use.same_below, hi = in_use.different_above;
    std::printf(
        "  in use %.2f / %.2f: one content called same %.1f%%, cannot tell "
        "%.1f%%, different %.1f%%; different contents called same %.1f%%, "
        "cannot tell %.1f%%, different %.1f%%\n",
        lo, hi, 100 * ShareBelow(same, lo),
        100 * (ShareBelow(same, hi) - ShareBelow(same, lo)),
        100 * (1 - ShareBelow(same, hi)), 100 * ShareBelow(other, lo),
        100 * (ShareBelow(other, hi) - ShareBelow(other, lo)),
        100 * (1 - ShareBelow(other, hi)));
  }
  return 0;
}
