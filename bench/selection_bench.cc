// How well the key-frame selection covers the movement of the real takes
// of ../shared/mocap. Not timed: it prints, for a selection, per take and in
// all, the three figures of issue 22.4:
//   coverage: the share of a take's moving time (movement.h: the smoothed
//     mean point speed at least 0.1 m/s) within 0.75 s of a selected
//     key-frame (target: >= 0.9 on every Bandai take);
//   rate: selected key-frames per second of frames with a volume (target:
//     0.2 to 4 on every take);
//   big extrema: the share of the raw extrema with a prominence of at least
//     a quarter of their take's range that are selected or have a selected
//     key-frame within 0.15 s (target: >= 95% over all takes; the check of
//     tests/selection_test.cc).
//
//   build/bin/selection_bench [--takes] [--legacy] [MOCAP_DIR]
//
// --legacy measures the selection before issue 22 (prominence against the
// whole take's range, no coverage fill: SelectionOptions::Legacy()), the
// default measures today's. --takes prints one line per take.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "kinesphere/keyframes.h"
#include "kinesphere/movement.h"
#include "kinesphere/read.h"
#include "kinesphere/selection.h"
#include "kinesphere/volume.h"

namespace fs = std::filesystem;
using namespace kinesphere;

namespace {

struct TakeFigures {
  std::string name;
  bool bandai = false;
  double seconds = 0, rate = 0;
  Coverage coverage;
  int selected = 0, slopes = 0, big = 0, big_covered = 0;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1) + 0.5)];
}

// One take: its moving stretches, body speed, and every extremum with its
// prominence (selected ones marked *).
void PrintDetail(const std::string& name, const Motion& m,
                 const std::vector<double>& v, const std::vector<Extremum>& ex,
                 const FrameFlags& moving, const MovementOptions& mov) {
  std::printf("%s: %d frames at %.0f fps\nmoving:", name.c_str(),
              m.frame_count, m.fps);
  for (int f = 0; f < static_cast<int>(moving.size()); ++f)
    if (moving[f] && (f == 0 || !moving[f - 1])) {
      int e = f;
      while (e + 1 < static_cast<int>(moving.size()) && moving[e + 1]) ++e;
      std::printf(" %.2f-%.2f s", f / m.fps, e / m.fps);
    }
  const std::vector<double> speed = BodySpeed(m, mov);
  std::printf("\nbody speed (m/s) every 0.25 s:");
  for (int f = 0; f < m.frame_count; f += std::max(1, (int)(m.fps / 4)))
    std::printf(" %.2f", speed[f]);
  std::printf("\nextrema (s kind L prominence):");
  for (const Extremum& e : ex)
    std::printf(" %s%.2f%s%.0f/%.2f", e.selected ? "*" : "", e.frame / m.fps,
                e.kind == ExtremumKind::kMax ? "+" : "-", v[e.frame],
                e.prominence);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = "../shared/mocap";
  std::string detail;  // --take NAME: that take's moving stretches, extrema
  bool per_take = false, legacy = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--takes")
      per_take = true;
    else if (a == "--take" && i + 1 < argc)
      detail = argv[++i];
    else if (a == "--legacy")
      legacy = true;
    else
      dir = a;
  }
  if (!fs::is_directory(dir)) {
    std::fprintf(stderr, "selection_bench: %s is not a folder\n", dir.c_str());
    return 2;
  }
  std::vector<std::string> paths;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && IsMotionFile(e.path().string()))
      paths.push_back(e.path().string());
  std::sort(paths.begin(), paths.end());

  const SelectionOptions sel =
      legacy ? SelectionOptions::Legacy() : SelectionOptions();
  const MovementOptions mov;
  std::vector<TakeFigures> takes;
  for (const std::string& path : paths) {
    Result<Motion> m = ReadMotion(path);
    if (!m.ok()) continue;
    const VolumeCurve curve = ComputeVolumeCurve(*m);
    const std::vector<double>& v = curve.volume_l;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    int finite = 0;
    for (double x : v)
      if (std::isfinite(x))
        lo = std::min(lo, x), hi = std::max(hi, x), ++finite;
    if (finite < 2) continue;
    const std::vector<std::uint8_t> moving = MovingFrames(*m, mov);
    std::vector<Extremum> ex = FindExtrema(v);
    SelectKeyframes(v, m->fps, sel, &ex, moving);
    TakeFigures t;
    t.name = fs::relative(path, dir).string();
    t.bandai = t.name.rfind("bandai", 0) == 0;
    t.seconds = finite / m->fps;
    std::vector<int> frames;
    for (const Extremum& e : ex)
      if (e.selected) frames.push_back(e.frame);
    t.selected = static_cast<int>(frames.size());
    for (const Extremum& e : ex) t.slopes += e.kind == ExtremumKind::kSlope;
    t.rate = t.selected / t.seconds;
    t.coverage = KeyframeCoverage(moving, m->fps, frames);
    for (const Extremum& e : ex) {
      if (e.prominence < (hi - lo) / 4) continue;
      ++t.big;
      for (int f : frames)
        if (std::abs(f - e.frame) <= 0.15 * m->fps + 1e-9) {
          ++t.big_covered;
          break;
        }
    }
    if (!detail.empty() && t.name.find(detail) != std::string::npos)
      PrintDetail(t.name, *m, v, ex, moving, mov);
    takes.push_back(t);
  }

  std::printf("selection: %s\n", legacy ? "legacy (before issue 22)"
                                        : "default (local, covering)");
  if (per_take) {
    std::printf("%-62s %6s %6s %6s %5s %8s\n", "take", "s", "moving", "cover",
                "kf", "kf/s");
    for (const TakeFigures& t : takes)
      std::printf("%-62s %6.1f %6.1f %6s %5d %8.2f\n", t.name.c_str(),
                  t.seconds, t.coverage.moving_s,
                  t.coverage.share
                      ? std::to_string(*t.coverage.share).substr(0, 5).c_str()
                      : "-",
                  t.selected, t.rate);
  }
  for (int bandai_only = 1; bandai_only >= 0; --bandai_only) {
    std::vector<double> cover, rates;
    long big = 0, big_covered = 0, selected = 0, slopes = 0;
    int below = 0, count = 0;
    std::string worst;
    double worst_share = 2;
    for (const TakeFigures& t : takes) {
      if (bandai_only && !t.bandai) continue;
      ++count;
      rates.push_back(t.rate);
      big += t.big, big_covered += t.big_covered;
      selected += t.selected, slopes += t.slopes;
      if (!t.coverage.share) continue;
      cover.push_back(*t.coverage.share);
      below += *t.coverage.share < 0.9;
      if (*t.coverage.share < worst_share)
        worst_share = *t.coverage.share, worst = t.name;
    }
    std::printf(
        "%s: %d takes; coverage min %.3f p10 %.3f median %.3f, %d below 0.9 "
        "(worst %s); key-frames/s min %.2f median %.2f max %.2f; big extrema "
        "%.1f%% of %ld; %ld key-frames, %ld of them slopes\n",
        bandai_only ? "Bandai" : "all", count, Quantile(cover, 0),
        Quantile(cover, 0.1), Quantile(cover, 0.5), below, worst.c_str(),
        Quantile(rates, 0), Quantile(rates, 0.5), Quantile(rates, 1),
        100.0 * big_covered / std::max(1L, big), big, selected, slopes);
  }
  return 0;
}
