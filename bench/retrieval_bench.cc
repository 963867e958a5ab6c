// Retrieval quality of query by pose on the Bandai takes of ../shared/mocap
// (bandai1: dataset-1, bandai2: dataset-2; SOURCES.md), for the version-1
// descriptor and both forms of version 2 (descriptor.h). Not timed: it
// prints how often the nearest performances are the right dance.
//
//   build/bin/retrieval_bench [MOCAP_DIR]      (default ../shared/mocap)
//
// Every take is read and its key-frames selected as kinesphere-index does
// (BuildTake with the default options); the descriptor of every selected
// key-frame is computed with the library's own functions. Two protocols:
//   leave one style out: a query ranks only takes of other styles (the
//     archive has never seen this performer's manner of the movement);
//   leave one take out:  a query ranks every other take (styles it knows).
// Queries are the selected key-frames of takes whose content another style
// performs too. Metrics (exact nearest neighbours, one result per take):
//   content / group p@1 and p@5 of the key-frame queries (p@5: the share of
//     the five nearest takes with the query's content or group); groups:
//     waving = bye, byebye, wave-*; raising = raise-up-*; walking = walk,
//     walk-*; running = run, dash; any other content is its own group;
//   bye->waving: the key-frames of the "bye" takes whose nearest take waves;
//   d2 content: content p@1 over the dataset-2 takes;
//   take p@1: whole takes ranked as FindSimilar ranks them (the symmetric
//     mean best distance: 0.5 (mean over the query's key-frames of the
//     nearest key-frame of the candidate + the same the other way)), and,
//     for comparison, by votes (each key-frame votes for its nearest take,
//     ties by mean best distance).
// It also prints the spread of the distance from a key-frame to the nearest
// key-frame of the same content in another style (percentiles), which sets
// the "nothing close" thresholds of pose_search.h.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/ingest.h"
#include "kinesphere/pose_track.h"
#include "kinesphere/read.h"
#include "search/phrase_match.h"
#include "search/sub_dtw.h"

namespace fs = std::filesystem;
using namespace kinesphere;

namespace {

enum Form { kV1 = 0, kContext = 1, kSingle = 2, kCentred = 3, kForms = 4 };
const char* const kFormNames[kForms] = {"v1 joint positions (51)",
                                        "v2 context (153)", "v2 single (51)",
                                        "v2 context, centred (153)"};
// Stage 2 of `similar` (find_similar.cc): the K best takes of the symmetric
// score re-ranked by CSD over their 10 fps rows.
constexpr int kRerankK = 10;

struct Row {
  int take = 0;
  int frame = 0;
  std::vector<float> d[kForms];
};

struct Take {
  std::string name, content, style, group;
  int dataset = 0;
  std::vector<int> rows;  // indices into the rows
  // The 10 fps rows (pose_track.h), as they are and centred.
  std::vector<float> motion, centred_motion, mean;
  std::size_t motion_rows = 0;
};

std::string GroupOf(const std::string& c) {
  if (c == "bye" || c == "byebye" || c.rfind("wave-", 0) == 0) return "waving";
  if (c.rfind("raise-up-", 0) == 0) return "raising";
  if (c == "walk" || c.rfind("walk-", 0) == 0) return "walking";
  if (c == "run" || c == "dash") return "running";
  return c;
}

bool Load(const std::string& root, std::vector<Take>* takes,
          std::vector<Row>* rows) {
  std::vector<std::string> files;
  for (const char* d : {"bandai1", "bandai2"}) {
    std::error_code ec;
    for (fs::directory_iterator it(fs::path(root) / d, ec), end;
         !ec && it != end; it.increment(ec))
      if (it->path().extension() == ".bvh") files.push_back(it->path());
  }
  if (files.empty()) return false;
  std::sort(files.begin(), files.end());
  for (const std::string& f : files) {
    // dataset-1_bye_active_001.bvh: dataset, content, style, number.
    std::vector<std::string> parts;
    std::stringstream ss(fs::path(f).stem().string());
    for (std::string p; std::getline(ss, p, '_');) parts.push_back(p);
    if (parts.size() < 3) continue;
    Result<Motion> m = ReadMotion(f);
    if (!m.ok()) {
      std::fprintf(stderr, "%s\n", m.status().message().c_str());
      continue;
    }
    Result<SkeletonMap> map = MapSkeleton(m->point_names);
    Result<double> size = map.ok() ? TakeBodySize(*m, *map) : map.status();
    if (!size.ok()) continue;
    Take t;
    t.name = fs::path(f).stem().string();
    t.dataset = parts[0] == "dataset-1" ? 1 : 2;
    t.content = parts[1];
    t.style = parts[2];
    t.group = GroupOf(t.content);
    const IndexedTake it = BuildTake(*m, TakeOptions{});
    t.motion = TrackRows(it.track);
    t.motion_rows = it.track.size();
    t.mean = it.track.mean;
    t.centred_motion = t.motion;
    for (std::size_t i = 0; i < t.centred_motion.size(); ++i)
      t.centred_motion[i] -= it.track.mean[i % kDescriptorDim];
    for (const KeyframeRecord& k : it.keyframes) {
      if (!k.selected) continue;
      Row r;
      r.take = static_cast<int>(takes->size());
      r.frame = k.frame;
      Result<std::vector<float>> v1 =
          FrameDescriptorV1(*m, *map, k.frame, *size);
      Result<std::vector<float>> v2 = FrameDescriptor(*m, *map, k.frame);
      if (!v1.ok() || !v2.ok()) continue;
      r.d[kV1] = *v1;
      r.d[kContext] = *v2;
      r.d[kSingle] = SinglePoseOf(*v2);
      r.d[kCentred] = *v2;
      for (int a = 0; a < kDescriptorDim; ++a)
        r.d[kCentred][a] -= it.track.mean[a];
      t.rows.push_back(static_cast<int>(rows->size()));
      rows->push_back(std::move(r));
    }
    takes->push_back(std::move(t));
  }
  return true;
}

struct Report {
  int queries = 0, bye = 0, d2 = 0, takes = 0;
  double c1 = 0, c5 = 0, g1 = 0, g5 = 0, bye_wave = 0, d2c1 = 0;
  double take_c1 = 0, take_g1 = 0, vote_c1 = 0, vote_g1 = 0;
  // Re-ranked by CSD (context forms only: has_csd), and how often a take
  // of the right content is within the re-ranked top 3.
  bool has_csd = false;
  double csd_c1 = 0, csd_g1 = 0, csd_c3 = 0;
  std::vector<double> same_content_best;  // leave-one-style-out only
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(
      v.size() - 1, static_cast<std::size_t>(std::ceil(p * v.size())) - 1);
  return v[i];
}

// Sorts `stage1` (symmetric score, take), keeps its best kRerankK and
// re-ranks them by CSD over the 10 fps rows (centred or not), ties and
// infinite scores by the first stage; returns the first.
int Rerank(const std::vector<Take>& takes, int q, bool centred,
           std::vector<std::pair<double, int>>* stage1) {
  std::sort(stage1->begin(), stage1->end());
  if (stage1->size() > static_cast<std::size_t>(kRerankK))
    stage1->resize(kRerankK);
  std::vector<float> scratch;
  const auto rows = [&](int c) {
    return centred ? takes[c].centred_motion.data() : takes[c].motion.data();
  };
  std::vector<std::tuple<double, double, int>> order;
  for (const auto& [score, c] : *stage1)
    order.emplace_back(internal::SymmetricSubDtw(rows(q), takes[q].motion_rows,
                                                 rows(c), takes[c].motion_rows,
                                                 kDescriptorDim, &scratch),
                       score, c);
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < order.size(); ++i)
    (*stage1)[i] = {std::get<1>(order[i]), std::get<2>(order[i])};
  return std::get<2>(order.front());
}

Report Evaluate(const std::vector<Take>& takes, const std::vector<Row>& rows,
                Form form, bool leave_style_out) {
  const int n = static_cast<int>(takes.size());
  auto excluded = [&](int q, int c) {
    return leave_style_out ? takes[c].style == takes[q].style : c == q;
  };
  auto answerable = [&](int q) {
    for (int c = 0; c < n; ++c)
      if (!excluded(q, c) && c != q && takes[c].content == takes[q].content)
        return true;
    return false;
  };
  // best[q][c]: for each key-frame of q, its distance to the nearest
  // key-frame of take c.
  Report r;
  std::vector<std::vector<std::vector<double>>> best(n);
  for (int q = 0; q < n; ++q) {
    best[q].assign(n, {});
    for (int c = 0; c < n; ++c) {
      if (c == q) continue;
      for (int qi : takes[q].rows) {
        double b = HUGE_VAL;
        for (int ci : takes[c].rows)
          b = std::min<double>(
              b, DescriptorDistance(rows[qi].d[form], rows[ci].d[form]));
        best[q][c].push_back(b);
      }
    }
  }
  for (int q = 0; q < n; ++q) {
    if (!answerable(q) || takes[q].rows.empty()) continue;
    const Take& t = takes[q];
    std::map<int, int> votes;
    std::vector<double> mean(n, HUGE_VAL);
    for (std::size_t k = 0; k < t.rows.size(); ++k) {
      std::vector<std::pair<double, int>> order;
      double same = HUGE_VAL;
      for (int c = 0; c < n; ++c) {
        if (c == q || excluded(q, c) || takes[c].rows.empty()) continue;
        order.push_back({best[q][c][k], c});
        if (takes[c].content == t.content) same = std::min(same, best[q][c][k]);
      }
      std::sort(order.begin(), order.end());
      ++r.queries;
      r.c1 += takes[order[0].second].content == t.content;
      r.g1 += takes[order[0].second].group == t.group;
      for (std::size_t i = 0; i < 5 && i < order.size(); ++i) {
        r.c5 += takes[order[i].second].content == t.content;
        r.g5 += takes[order[i].second].group == t.group;
      }
      if (t.content == "bye") {
        ++r.bye;
        r.bye_wave += takes[order[0].second].group == "waving";
      }
      if (t.dataset == 2) {
        ++r.d2;
        r.d2c1 += takes[order[0].second].content == t.content;
      }
      ++votes[order[0].second];
      if (leave_style_out) r.same_content_best.push_back(same);
    }
    int sym = -1, voted = -1;
    double sym_best = HUGE_VAL;
    std::vector<std::pair<double, int>> stage1;
    for (int c = 0; c < n; ++c) {
      if (c == q || excluded(q, c) || takes[c].rows.empty()) continue;
      double fwd = 0, back = 0;
      for (double d : best[q][c]) fwd += d;
      for (double d : best[c][q]) back += d;
      mean[c] = fwd / best[q][c].size();
      const double score = 0.5 * (mean[c] + back / best[c][q].size());
      stage1.push_back({score, c});
      if (score < sym_best) sym_best = score, sym = c;
    }
    if (form == kContext || form == kCentred) {
      const int re = Rerank(takes, q, form == kCentred, &stage1);
      const auto right = [&](int c) { return takes[c].content == t.content; };
      r.csd_c1 += right(re);
      r.csd_g1 += takes[re].group == t.group;
      bool in3 = false;
      for (std::size_t i = 0; i < 3 && i < stage1.size(); ++i)
        in3 = in3 || right(stage1[i].second);
      r.csd_c3 += in3;
    }
    for (const auto& [c, v] : votes)
      if (voted < 0 || v > votes[voted] ||
          (v == votes[voted] && mean[c] < mean[voted]))
        voted = c;
    ++r.takes;
    r.take_c1 += takes[sym].content == t.content;
    r.take_g1 += takes[sym].group == t.group;
    r.vote_c1 += takes[voted].content == t.content;
    r.vote_g1 += takes[voted].group == t.group;
  }
  const double q = std::max(1, r.queries);
  r.c1 /= q, r.g1 /= q, r.c5 /= 5 * q, r.g5 /= 5 * q;
  r.bye_wave /= std::max(1, r.bye);
  r.d2c1 /= std::max(1, r.d2);
  const double tk = std::max(1, r.takes);
  r.take_c1 /= tk, r.take_g1 /= tk, r.vote_c1 /= tk, r.vote_g1 /= tk;
  r.has_csd = form == kContext || form == kCentred;
  r.csd_c1 /= tk, r.csd_g1 /= tk, r.csd_c3 /= tk;
  return r;
}

// Phrase search (search/phrase_match.h, the seeded method) on windows of
// `seconds` cut from every Bandai take (one after another from its start,
// whole windows only), leave one style out: the archive is every take of
// another style. The window's rows are the take's own 10 fps rows (their
// context reaches 0.7 s outside the window, unlike the command's); only
// takes whose content another style performs give windows. Prints
// take-level content and group p@1 and the mean time per window.
void PhraseBench(const std::vector<Take>& takes, double seconds) {
  internal::ArchiveRows a;
  a.dim_ = kDescriptorDim;
  a.first.push_back(0);
  for (const Take& t : takes) {
    a.values.insert(a.values.end(), t.motion.begin(), t.motion.end());
    a.first.push_back(a.values.size() / kDescriptorDim);
    std::vector<float> m = t.mean;
    m.resize(kDescriptorDim, 0.f);
    a.means.insert(a.means.end(), m.begin(), m.end());
  }
  const std::size_t lq = static_cast<std::size_t>(std::lround(seconds * 10));
  int windows = 0;
  double content = 0, group = 0, ms = 0;
  for (std::size_t q = 0; q < takes.size(); ++q) {
    const Take& t = takes[q];
    // Only windows whose content another style performs (as above).
    bool answerable = false;
    for (const Take& c : takes)
      answerable |= c.style != t.style && c.content == t.content;
    if (!answerable) continue;
    for (std::size_t at = 0; at + lq <= t.motion_rows; at += lq) {
      const auto other_style = [&](std::size_t c) {
        return takes[c].style != t.style;
      };
      const auto start = std::chrono::steady_clock::now();
      const std::vector<internal::PhraseHit> hits = internal::FindPhrase(
          t.motion.data() + at * kDescriptorDim, lq, a, other_style);
      ms += std::chrono::duration<double, std::milli>(
                std::chrono::steady_clock::now() - start)
                .count();
      ++windows;
      if (hits.empty()) continue;
      content += takes[hits[0].take].content == t.content;
      group += takes[hits[0].take].group == t.group;
    }
  }
  const double n = std::max(1, windows);
  std::printf("| %.0f s | %d | %.3f | %.3f | %.1f |\n", seconds, windows,
              content / n, group / n, ms / n);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string root = argc > 1 ? argv[1] : "../shared/mocap";
  std::vector<Take> takes;
  std::vector<Row> rows;
  if (!Load(root, &takes, &rows)) {
    std::fprintf(stderr,
                 "retrieval_bench: no Bandai takes under %s/bandai1 or "
                 "%s/bandai2; give the mocap folder as the argument\n",
                 root.c_str(), root.c_str());
    return 2;
  }
  std::printf("%zu takes, %zu selected key-frames with descriptors\n\n",
              takes.size(), rows.size());
  for (bool style_out : {true, false}) {
    std::printf("%s\n\n",
                style_out ? "leave one style out" : "leave one take out");
    std::printf(
        "| descriptor | content p@1 | content p@5 | group p@1 | group p@5 | "
        "bye->waving p@1 | d2 content p@1 | take content p@1 | take group "
        "p@1 | take by votes content / group | take re-ranked by CSD content "
        "/ group p@1 | right content in re-ranked top 3 |\n|---|---|---|---|"
        "---|---|---|---|---|---|---|---|\n");
    std::vector<Report> reports;
    for (int f = 0; f < kForms; ++f) {
      Report r = Evaluate(takes, rows, static_cast<Form>(f), style_out);
      char csd[64] = "- | -";
      if (r.has_csd)
        std::snprintf(csd, sizeof csd, "%.3f / %.3f | %.3f", r.csd_c1, r.csd_g1,
                      r.csd_c3);
      std::printf(
          "| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | "
          "%.3f / %.3f | %s |\n",
          kFormNames[f], r.c1, r.c5, r.g1, r.g5, r.bye_wave, r.d2c1, r.take_c1,
          r.take_g1, r.vote_c1, r.vote_g1, csd);
      reports.push_back(std::move(r));
    }
    std::printf(
        "\n(%d key-frame queries, %d of them bye, %d dataset-2; %d "
        "takes)\n\n",
        reports[0].queries, reports[0].bye, reports[0].d2, reports[0].takes);
    if (!style_out) continue;
    std::printf(
        "distance to the nearest key-frame of the same content in another "
        "style\n\n| descriptor | p50 | p90 | p95 | p99 | max |\n"
        "|---|---|---|---|---|---|\n");
    for (int f = 0; f < kForms; ++f) {
      const std::vector<double>& v = reports[f].same_content_best;
      std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.3f |\n", kFormNames[f],
                  Percentile(v, 0.5), Percentile(v, 0.9), Percentile(v, 0.95),
                  Percentile(v, 0.99), Percentile(v, 1.0));
    }
    std::printf("\n");
  }
  std::printf(
      "phrase search, seeded (leave one style out; take-level p@1 of the "
      "first result)\n\n| window | windows | content p@1 | group p@1 | ms "
      "per window |\n|---|---|---|---|---|\n");
  for (double seconds : {2.0, 4.0}) PhraseBench(takes, seconds);
  return 0;
}
