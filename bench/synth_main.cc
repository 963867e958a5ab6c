// kinesphere-synth: writes synthetic BVH takes with analytically known
// volume extrema (see src/synth/synth.h).
//
//   kinesphere-synth -o take.bvh --frames 240 --fps 60 --period 60
//   kinesphere-synth --archive DIR --takes 200 --frames 600 --fps 120
//   --extra-joints 15
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "synth/synth.h"

int main(int argc, char** argv) {
  kinesphere::synth::SynthOptions o;
  std::string out, archive;
  int takes = 1;
  std::string unit = "cm";
  CLI::App app{"Write synthetic BVH takes whose volume extrema are known."};
  app.add_option("-o,--output", out, "BVH file to write");
  app.add_option("--archive", archive, "write --takes files into this folder");
  app.add_option("--takes", takes, "number of takes for --archive")
      ->check(CLI::PositiveNumber);
  app.add_option("--frames", o.frames, "frames per take")
      ->check(CLI::PositiveNumber);
  app.add_option("--fps", o.fps, "frames per second")
      ->check(CLI::PositiveNumber);
  app.add_option("--period", o.period_frames,
                 "arm-wave period in frames (multiple of 4)")
      ->check(CLI::PositiveNumber);
  app.add_option("--unit", unit, "length unit of the file")
      ->check(CLI::IsMember({"mm", "cm", "m", "in"}));
  app.add_flag("--z-up", o.z_up,
               "write z-up data under a static reference root");
  app.add_flag("--reference-root", o.reference_root,
               "add a static zero reference root");
  app.add_option("--extra-joints", o.extra_joints,
                 "still joints inside the torso");
  app.add_option("--noise", o.noise_deg,
                 "Gaussian noise on the arm angle, degrees");
  app.add_option("--seed", o.seed, "noise seed (and the dance's phases)");
  app.add_flag("--dance", o.dance,
               "the non-periodic dance (every limb moving) instead of the "
               "arm wave");
  CLI11_PARSE(app, argc, argv);
  o.scale = unit == "mm"   ? 10
            : unit == "m"  ? 0.01
            : unit == "in" ? 1 / 2.54
                           : 1;
  if (out.empty() == archive.empty()) {
    std::cerr << "give exactly one of --output or --archive\n";
    return 2;
  }
  auto write = [](const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
    if (!f) {
      std::cerr << path << ": cannot write\n";
      return false;
    }
    return true;
  };
  if (!out.empty())
    return write(out, kinesphere::synth::SynthesizeBvh(o)) ? 0 : 1;
  std::filesystem::create_directories(archive);
  for (int i = 0; i < takes; ++i) {
    o.seed = static_cast<std::uint32_t>(i + 1);
    o.period_frames = 40 + 4 * (i % 10);
    char name[64];
    std::snprintf(name, sizeof name, "take_%04d.bvh", i);
    if (!write((std::filesystem::path(archive) / name).string(),
               kinesphere::synth::SynthesizeBvh(o)))
      return 1;
  }
  return 0;
}
