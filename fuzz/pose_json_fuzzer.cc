// libFuzzer target: one input is a --pose-json file, queried against a
// small catalog of synthetic takes made once at start-up (FindPose, as
// `kinesphere-query pose --pose-json FILE`).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "kinesphere/ingest.h"
#include "kinesphere/pose_search.h"
#include "synth/synth.h"

namespace {

std::string g_dir, g_db, g_pose;

void WriteAll(const std::string& path, const char* data, std::size_t size) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(data, static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  char tmpl[] = "/tmp/kinesphere-fuzz-XXXXXX";
  if (!::mkdtemp(tmpl)) std::abort();
  g_dir = tmpl;
  std::filesystem::create_directory(g_dir + "/takes");
  for (int i = 0; i < 2; ++i) {
    kinesphere::synth::SynthOptions o;
    o.frames = 120;
    o.period_frames = 40 + 20 * i;
    const std::string bvh = kinesphere::synth::SynthesizeBvh(o);
    WriteAll(g_dir + "/takes/take" + std::to_string(i) + ".bvh", bvh.data(),
             bvh.size());
  }
  g_db = g_dir + "/k.db";
  g_pose = g_dir + "/pose.json";
  kinesphere::IngestOptions io;
  io.db_path = g_db;
  io.paths = {g_dir + "/takes"};
  io.jobs = 1;
  if (!kinesphere::Ingest(io).ok()) std::abort();
  std::atexit([] { std::filesystem::remove_all(g_dir); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  WriteAll(g_pose, reinterpret_cast<const char*>(data), size);
  kinesphere::PoseQueryOptions o;
  o.db_path = g_db;
  o.pose_json = g_pose;
  o.n = 3;
  kinesphere::Result<kinesphere::PoseAnswer> r = kinesphere::FindPose(o);
  (void)r;
  return 0;
}
