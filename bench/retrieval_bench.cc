// Scratch study of descriptor variants (not committed as is).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "kinesphere/descriptor.h"
#include "kinesphere/ingest.h"
#include "kinesphere/read.h"

namespace fs = std::filesystem;
using namespace kinesphere;
using Vec = std::array<double, 3>;
using Body = std::array<Vec, kCanonicalJointCount>;

struct Take {
  std::string name, content, style, group;
  int dataset = 0;
  double fps = 0;
  std::vector<Body> frames;  // y-up metres
  std::vector<char> ok;
  std::vector<int> keys;  // selected key-frames
  double body_size = 0;
};

std::string GroupOf(const std::string& c) {
  if (c == "bye" || c == "byebye" || c.rfind("wave-", 0) == 0) return "waving";
  if (c.rfind("raise-up-", 0) == 0) return "raising";
  if (c == "walk" || c.rfind("walk-", 0) == 0) return "walking";
  if (c == "run" || c == "dash") return "running";
  return c;
}

std::vector<Take> Load(const std::string& root) {
  std::vector<Take> takes;
  std::vector<std::string> files;
  for (const char* d : {"bandai1", "bandai2"})
    for (auto& e : fs::directory_iterator(root + "/" + d))
      if (e.path().extension() == ".bvh") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    Result<Motion> m = ReadMotion(f);
    if (!m.ok()) continue;
    Take t;
    t.name = fs::path(f).stem().string();
    std::vector<std::string> parts;
    std::stringstream ss(t.name);
    std::string p;
    while (std::getline(ss, p, '_')) parts.push_back(p);
    t.dataset = parts[0] == "dataset-1" ? 1 : 2;
    t.content = parts[1];
    t.style = parts[2];
    t.group = GroupOf(t.content);
    t.fps = m->fps;
    auto map = MapSkeleton(m->point_names);
    if (!map.ok()) continue;
    t.body_size = TakeBodySize(*m, *map).value();
    for (int fr = 0; fr < m->frame_count; ++fr) {
      auto j = CanonicalJointPositions(m->frame(fr), m->point_count(),
                                       m->present_row(fr), *map, m->unit);
      Body b{};
      if (j.ok())
        for (int k = 0; k < kCanonicalJointCount; ++k)
          b[k] = ToYUp((*j)[k], m->up);
      t.frames.push_back(b);
      t.ok.push_back(j.ok());
    }
    IndexedTake it = BuildTake(*m, TakeOptions{});
    for (auto& k : it.keyframes)
      if (k.selected) t.keys.push_back(k.frame);
    takes.push_back(std::move(t));
  }
  return takes;
}

int I(CanonicalJoint j) { return static_cast<int>(j); }

std::array<double, 2> Heading(const Body& b) {
  using J = CanonicalJoint;
  double hx = b[I(J::kRightHip)][0] - b[I(J::kLeftHip)][0] +
              b[I(J::kRightShoulder)][0] - b[I(J::kLeftShoulder)][0];
  double hz = b[I(J::kRightHip)][2] - b[I(J::kLeftHip)][2] +
              b[I(J::kRightShoulder)][2] - b[I(J::kLeftShoulder)][2];
  double l = std::hypot(hx, hz);
  if (l < 1e-9) return {1, 0};
  return {hx / l, hz / l};
}

Vec Rot(const Vec& v, std::array<double, 2> cs) {
  return {v[0] * cs[0] + v[2] * cs[1], v[1], -v[0] * cs[1] + v[2] * cs[0]};
}

// Parts.
void Positions(const Body& b, std::array<double, 2> cs, double size,
               std::vector<float>* out, double w = 1) {
  for (int j = 1; j < kCanonicalJointCount; ++j) {
    Vec d = {b[j][0] - b[0][0], b[j][1] - b[0][1], b[j][2] - b[0][2]};
    Vec r = Rot(d, cs);
    for (int a = 0; a < 3; ++a) out->push_back(w * r[a] / size);
  }
}
void Bones(const Body& b, std::array<double, 2> cs, std::vector<float>* out,
           double w = 1, const std::vector<double>* bw = nullptr) {
  int bi = 0;
  for (auto [p, c] : CanonicalBones()) {
    Vec d = {b[I(c)][0] - b[I(p)][0], b[I(c)][1] - b[I(p)][1],
             b[I(c)][2] - b[I(p)][2]};
    double l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    Vec r = Rot(d, cs);
    double ww = w * (bw ? (*bw)[bi] : 1.0);
    for (int a = 0; a < 3; ++a) out->push_back(l > 1e-9 ? ww * r[a] / l : 0);
    ++bi;
  }
}

int Clamp(const Take& t, int f) {
  return std::max(0, std::min<int>(f, t.frames.size() - 1));
}

struct Variant {
  std::string name;
  std::function<std::vector<float>(const Take&, int)> fn;
};

struct Scores {
  double kf_content1 = 0, kf_content5 = 0, kf_group1 = 0, kf_group5 = 0,
         wave1 = 0, take_content1 = 0, take_group1 = 0, d2c1 = 0;
  int queries = 0, wave_q = 0, takes = 0, d2q = 0;
  std::map<std::string, std::pair<int, int>> per;
  double take_mean1 = 0, take_soft1 = 0, take_sym1 = 0;
};

bool g_take_out = false;
Scores Evaluate(const std::vector<Take>& takes, const Variant& v) {
  struct Row {
    int take, frame;
    std::vector<float> d;
  };
  std::vector<Row> rows;
  for (int t = 0; t < (int)takes.size(); ++t)
    for (int f : takes[t].keys) {
      if (!takes[t].ok[f]) continue;
      rows.push_back({t, f, v.fn(takes[t], f)});
    }
  auto dist = [&](const Row& a, const Row& b) {
    double s = 0;
    for (size_t i = 0; i < a.d.size(); ++i) {
      double x = a.d[i] - b.d[i];
      s += x * x;
    }
    return std::sqrt(s);
  };
  auto answerable = [&](int t) {
    for (auto& o : takes)
      if (o.content == takes[t].content && o.style != takes[t].style)
        return true;
    return false;
  };
  Scores s;
  std::map<int, std::vector<std::pair<int, double>>> take_nn;  // per take
  std::map<int, std::map<int, double>> take_best;  // take -> perf -> sum best
  std::map<int, int> take_rows;
  std::map<int, std::map<int, double>> soft;
  for (size_t i = 0; i < rows.size(); ++i) {
    const int self = rows[i].take;
    if (!answerable(self)) continue;
    const Take& q = takes[self];
    std::map<int, double> best;
    for (size_t j = 0; j < rows.size(); ++j) {
      const Take& c = takes[rows[j].take];
      if (g_take_out ? rows[j].take == self : c.style == q.style) continue;
      double d = dist(rows[i], rows[j]);
      auto it = best.find(rows[j].take);
      if (it == best.end() || d < it->second) best[rows[j].take] = d;
    }
    std::vector<std::pair<double, int>> order;
    for (auto [p, d] : best) order.push_back({d, p});
    std::sort(order.begin(), order.end());
    ++s.queries;
    s.kf_content1 += takes[order[0].second].content == q.content;
    s.per[q.content].first += takes[order[0].second].content == q.content;
    s.per[q.content].second++;
    s.kf_group1 += takes[order[0].second].group == q.group;
    for (int r = 0; r < 5 && r < (int)order.size(); ++r) {
      s.kf_content5 += takes[order[r].second].content == q.content;
      s.kf_group5 += takes[order[r].second].group == q.group;
    }
    if (q.dataset == 2) {
      ++s.d2q;
      s.d2c1 += takes[order[0].second].content == q.content;
    }
    if (q.content == "bye") {
      ++s.wave_q;
      s.wave1 += takes[order[0].second].group == "waving";
    }
    take_nn[self].push_back({order[0].second, order[0].first});
    for (int r = 0; r < 3 && r < (int)order.size(); ++r)
      soft[self][order[r].second] += 1.0 / (r + 1);
    for (auto [p, d] : best) take_best[self][p] += d;
    take_rows[self]++;
  }
  for (auto& [t, nn] : take_nn) {
    std::map<int, int> votes;
    for (auto [p, d] : nn) votes[p]++;
    int bestp = -1;
    for (auto [p, n] : votes) {
      if (bestp < 0 || n > votes[bestp] ||
          (n == votes[bestp] && take_best[t][p] < take_best[t][bestp]))
        bestp = p;
    }
    ++s.takes;
    {
      int bm = -1;
      for (auto& [p, sum] : take_best[t])
        if (bm < 0 || sum < take_best[t][bm]) bm = p;
      s.take_mean1 += takes[bm].content == takes[t].content;
      int bs = -1;
      for (auto& [p, w] : soft[t])
        if (bs < 0 || w > soft[t][bs]) bs = p;
      s.take_soft1 += takes[bs].content == takes[t].content;
      // symmetric: directed(t->p)/rows_t + directed(p->t)/rows_p
      int bsym = -1;
      double bv = 1e300;
      for (auto& [p, sum] : take_best[t]) {
        if (!take_best.count(p) || !take_best[p].count(t)) continue;
        double v = sum / take_rows[t] + take_best[p][t] / take_rows[p];
        if (v < bv) {
          bv = v;
          bsym = p;
        }
      }
      if (bsym >= 0) s.take_sym1 += takes[bsym].content == takes[t].content;
    }
    s.take_content1 += takes[bestp].content == takes[t].content;
    s.take_group1 += takes[bestp].group == takes[t].group;
  }
  s.kf_content1 /= s.queries;
  s.kf_group1 /= s.queries;
  s.kf_content5 /= 5.0 * s.queries;
  s.kf_group5 /= 5.0 * s.queries;
  s.wave1 /= std::max(1, s.wave_q);
  s.d2c1 /= std::max(1, s.d2q);
  s.take_content1 /= s.takes;
  s.take_group1 /= s.takes;
  s.take_mean1 /= s.takes;
  s.take_soft1 /= s.takes;
  s.take_sym1 /= s.takes;
  return s;
}

int main(int argc, char** argv) {
  std::string root = argc > 1 ? argv[1] : "../shared/mocap";
  g_take_out = argc > 2;
  std::vector<Take> takes = Load(root);
  std::fprintf(stderr, "%zu takes\n", takes.size());
  std::vector<Variant> vs;
  vs.push_back({"v1 positions", [](const Take& t, int f) {
                  std::vector<float> o;
                  Positions(t.frames[f], Heading(t.frames[f]), t.body_size, &o);
                  return o;
                }});
  vs.push_back({"bones", [](const Take& t, int f) {
                  std::vector<float> o;
                  Bones(t.frames[f], Heading(t.frames[f]), &o);
                  return o;
                }});
  auto bones_ctx = [&](std::string name, std::vector<double> offs,
                       std::vector<double> bw) {
    vs.push_back({name, [offs, bw](const Take& t, int f) {
                    std::vector<float> o;
                    auto cs = Heading(t.frames[f]);
                    for (double w : offs) {
                      int d = (int)std::lround(w * t.fps);
                      Bones(t.frames[Clamp(t, f + d)], cs, &o, 1, &bw);
                    }
                    return o;
                  }});
  };
  std::vector<double> ones(17, 1.0), notorso = ones, nocl = ones, limbs = ones;
  notorso[0] = notorso[1] = notorso[2] = 0;
  // bones: 0 pelvis-chest 1 chest-neck 2 neck-head 3 neck-lsh 4 lsh-lel 5
  // lel-lwr 6 neck-rsh 7 8 ; 9 pelvis-lhip 10 11 12 ; 13 pelvis-rhip 14 15 16
  limbs = notorso;
  limbs[3] = limbs[6] = limbs[9] = limbs[13] = 0;
  std::vector<double> half = ones;
  half[0] = half[1] = half[2] = 0.5;
  bones_ctx("bones ctx3 0.6", {-0.6, 0, 0.6}, ones);
  bones_ctx("bones ctx3 0.7", {-0.7, 0, 0.7}, ones);
  bones_ctx("bones ctx3 0.8", {-0.8, 0, 0.8}, ones);
  bones_ctx("bones ctx3 half 0.6", {-0.6, 0, 0.6}, half);
  bones_ctx("bones ctx3 half 0.8", {-0.8, 0, 0.8}, half);
  std::printf("%-36s %6s %6s %6s %6s %6s %6s %6s %6s\n", "variant", "c@1",
              "c@5", "g@1", "g@5", "wave1", "Tc@1", "Tg@1", "d2c@1");
  for (auto& v : vs) {
    Scores s = Evaluate(takes, v);
    std::printf(
        "%-36s %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f (%d q, %d "
        "wave, %d takes, %d d2)\n",
        v.name.c_str(), s.kf_content1, s.kf_content5, s.kf_group1, s.kf_group5,
        s.wave1, s.take_content1, s.take_group1, s.d2c1, s.queries, s.wave_q,
        s.takes, s.d2q);
    std::printf("   take c@1: mean best %.3f soft3 %.3f sym %.3f;",
                s.take_mean1, s.take_soft1, s.take_sym1);
    for (auto& [c, pr] : s.per)
      std::printf(" %s %.2f", c.c_str(), double(pr.first) / pr.second);
    std::printf("\n");
    std::fflush(stdout);
  }
}
