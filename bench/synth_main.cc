// kinesphere-synth: writes synthetic BVH takes with analytically known
// volume extrema (see src/synth/synth.h).
//
//   kinesphere-synth -o take.bvh --frames 240 --fps 60 --period 60
//   kinesphere-synth --archive DIR --takes 200 --frames 600 --fps 120
//   --extra-joints 15
//   kinesphere-synth --rewrite take.bvh --warp 0:0,13:10,21:20 --copy-fps 60
//   --yaw 90 -o copy.bvh     (a time-warped, resampled, turned copy)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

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
  std::string rewrite, warp;
  kinesphere::synth::RewriteOptions ro;
  app.add_option("--rewrite", rewrite,
                 "instead: write a copy of this BVH file (with --output)");
  app.add_option("--warp", warp,
                 "the copy's time warp: copy_s:source_s knots, e.g. "
                 "0:0,13:10,21:20 (first 10 s 1.3x slower, then 0.8x)");
  app.add_option("--copy-fps", ro.fps,
                 "the copy's frame rate (0: the source's)");
  app.add_option("--scale", ro.scale, "scale the copy's offsets and positions");
  app.add_option("--yaw", ro.yaw_deg, "turn the copy's root, degrees about +y");
  CLI11_PARSE(app, argc, argv);
  if (!rewrite.empty()) {
    if (out.empty()) {
      std::cerr << "--rewrite needs --output\n";
      return 2;
    }
    std::stringstream knots(warp);
    for (std::string k; std::getline(knots, k, ',');) {
      double c = 0, src = 0;
      if (std::sscanf(k.c_str(), "%lf:%lf", &c, &src) != 2) {
        std::cerr << "--warp: '" << k << "' is not copy_s:source_s\n";
        return 2;
      }
      ro.knots.emplace_back(c, src);
    }
    std::ifstream in(rewrite, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    if (!in) {
      std::cerr << rewrite << ": cannot read\n";
      return 1;
    }
    std::string error;
    const std::string copy =
        kinesphere::synth::RewriteBvh(text.str(), ro, &error);
    if (copy.empty()) {
      std::cerr << rewrite << ": " << error << "\n";
      return 1;
    }
    std::ofstream f(out, std::ios::binary);
    f << copy;
    return f ? 0 : 1;
  }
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
