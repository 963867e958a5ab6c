// Writes seed inputs for the fuzz targets that have no fixtures of their
// own, made with the project's code:
//   make_seeds index DIR      index files saved by PoseIndex::Save for a few
//                             small datasets (k-d forests of 1 and 4 trees,
//                             an exact index, an empty one)
//   make_seeds pose-json DIR  --pose-json files: a synthetic take's frame in
//                             metres z-up, and a short one in cm
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "kinesphere/pose_index.h"
#include "kinesphere/read.h"
#include "synth/synth.h"

namespace {

int PoseJsonSeeds(const std::string& dir) {
  kinesphere::synth::SynthOptions so;
  so.frames = 60;
  kinesphere::Result<kinesphere::Motion> m = kinesphere::ReadMotionFromBuffer(
      "seed.bvh", kinesphere::synth::SynthesizeBvh(so));
  if (!m.ok()) {
    std::fprintf(stderr, "%s\n", m.status().message().c_str());
    return 1;
  }
  nlohmann::json joints = nlohmann::json::object();
  const double* x = m->frame(15);
  for (std::size_t p = 0; p < m->point_count(); ++p)
    joints[m->point_names[p]] = {x[3 * p] / 100, -x[3 * p + 2] / 100,
                                 x[3 * p + 1] / 100};
  std::ofstream(dir + "/synth_frame.json")
      << nlohmann::json{{"unit", "m"}, {"up", "z"}, {"joints", joints}}.dump();
  std::ofstream(dir + "/short.json")
      << R"({"unit": "cm", "joints": {"Hips": [0, 90, 0], "Head": [0, 160, 0]}})";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s index|pose-json DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[2];
  if (std::string(argv[1]) == "pose-json") return PoseJsonSeeds(dir);
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-1, 1);
  struct Seed {
    const char* name;
    int n, d, trees;
    kinesphere::PoseIndexOptions::Kind kind;
  };
  const Seed seeds[] = {
      {"forest1", 300, 4, 1, kinesphere::PoseIndexOptions::Kind::kKdForest},
      {"forest4", 400, 3, 4, kinesphere::PoseIndexOptions::Kind::kKdForest},
      {"exact", 20, 5, 1, kinesphere::PoseIndexOptions::Kind::kExact},
      {"empty", 0, 3, 1, kinesphere::PoseIndexOptions::Kind::kKdForest},
  };
  for (const Seed& s : seeds) {
    std::vector<float> desc(static_cast<std::size_t>(s.n) * s.d);
    for (float& x : desc) x = u(rng);
    std::vector<std::int64_t> ids(s.n);
    for (int i = 0; i < s.n; ++i) ids[i] = 1000 + i;
    kinesphere::PoseIndexOptions o;
    o.kind = s.kind;
    o.trees = s.trees;
    auto idx = kinesphere::PoseIndex::Build(desc, ids, s.d, o);
    if (!idx.ok()) {
      std::fprintf(stderr, "%s\n", idx.status().message().c_str());
      return 1;
    }
    kinesphere::Status st = idx->Save(dir + "/" + s.name + ".idx", 12345);
    if (!st.ok()) {
      std::fprintf(stderr, "%s\n", st.message().c_str());
      return 1;
    }
  }
  return 0;
}
