// kinesphere-query: answers from a Kinesphere catalog.
//
// Exit codes: 0 answered, 2 usage error, bad input (unknown or ambiguous
// performance) or database error.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Ask a Kinesphere catalog (made by kinesphere-index) about its "
      "performances and their characteristic frames: the frames where the "
      "kinesphere volume (floor convex hull area x body height, litres) has a "
      "local maximum or minimum.",
      "kinesphere-query"};
  app.footer(
      "Examples:\n"
      "  kinesphere-query --db archive.db list\n"
      "  kinesphere-query --db archive.db summary hagoromo_pro.bvh\n"
      "  kinesphere-query --db archive.db summary 12 --all --format json\n"
      "  kinesphere-query --db archive.db summary 12 --svg 12.svg --max 40\n\n"
      "Exit status: 0 answered, 2 usage error, unknown or ambiguous "
      "performance, or database error (the message says which).");
  app.require_subcommand(1);
  std::string db = "kinesphere.db", format = "table";
  app.add_option("--db", db, "catalog database file")->capture_default_str();
  auto add_format = [&](CLI::App* sub) {
    sub->add_option("--format", format, "output: table, json or csv")
        ->check(CLI::IsMember({"table", "json", "csv"}))
        ->capture_default_str();
  };

  kinesphere::ListOptions list;
  CLI::App* list_cmd = app.add_subcommand(
      "list",
      "list the performances: id, path, frames, fps, duration, "
      "key-frames");
  add_format(list_cmd);

  kinesphere::SummaryOptions summary;
  CLI::App* summary_cmd = app.add_subcommand(
      "summary",
      "one performance's key-frames: frame (0-based), time, max/min, volume "
      "(litres), floor area (m^2), height (m), prominence (litres)");
  summary_cmd
      ->add_option("PERF", summary.performance,
                   "performance id, path, or a unique file name / path suffix")
      ->required();
  summary_cmd->add_flag("--all", summary.all,
                        "every raw volume extremum, not only the selected "
                        "key-frames");
  add_format(summary_cmd);
  CLI::Option* svg_opt = summary_cmd->add_option(
      "--svg", summary.svg_path,
      "also write a picture (open it in a browser): the volume curve with "
      "the key-frames marked and numbered, and at each the body from the "
      "front and from the side on its floor hull, with its key-frame id");
  summary_cmd
      ->add_option("--max", summary.svg_max_keyframes,
                   "draw at most N key-frames in the --svg picture, the most "
                   "prominent, in time order (the others are grey dots on the "
                   "curve); the default keeps the picture of a long take "
                   "readable; 0 draws all. The table lists every key-frame "
                   "either way")
      ->check(CLI::NonNegativeNumber)
      ->needs(svg_opt)
      ->capture_default_str();

  kinesphere::PoseQueryOptions pose;
  int frame = -1;
  double time_s = -1;
  std::int64_t keyframe = -1;
  std::string unit, up;
  CLI::App* pose_cmd = app.add_subcommand(
      "pose",
      "find the performances with a characteristic pose like this one: one "
      "line per performance with its best-matching key-frame");
  pose_cmd->footer(
      "The pose is compared by its descriptor: the canonical joints relative "
      "to the pelvis, turned to face one way and scaled by the body's size, "
      "so where the dancer stands, which way they face and how tall they are "
      "do not matter.\n"
      "  kinesphere-query pose --file my_take.bvh --frame 412\n"
      "  kinesphere-query pose --keyframe 1733 --exclude-self\n"
      "  kinesphere-query pose --pose-json pose.json -n 20 --format json\n"
      "pose.json: {\"unit\": \"cm\", \"up\": \"y\", \"joints\": "
      "{\"Hips\": [x, y, z], \"LeftArm\": [x, y, z], ...}} (joint names "
      "as in any supported skeleton)");
  auto* file_opt = pose_cmd->add_option("--file", pose.file,
                                        "take the pose from this motion file");
  pose_cmd->add_option("--frame", frame, "0-based frame of --file")
      ->needs(file_opt)
      ->check(CLI::NonNegativeNumber);
  pose_cmd
      ->add_option("--time", time_s,
                   "time of --file in seconds (nearest frame)")
      ->needs(file_opt)
      ->check(CLI::NonNegativeNumber);
  pose_cmd->add_option("--unit", unit, "unit of --file (mm, cm, m, in, cmu)")
      ->needs(file_opt)
      ->check(CLI::IsMember({"mm", "cm", "m", "in", "cmu"}));
  pose_cmd->add_option("--up", up, "up axis of --file (y, z, x)")
      ->needs(file_opt)
      ->check(CLI::IsMember({"y", "z", "x"}));
  pose_cmd->add_option("--keyframe", keyframe,
                       "take the pose of this key-frame id (see summary)");
  pose_cmd->add_option("--pose-json", pose.pose_json,
                       "take the pose from joint positions in a JSON file");
  pose_cmd->add_option("-n", pose.n, "how many performances to return")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  pose_cmd->add_flag("--exclude-self", pose.exclude_self,
                     "leave out the query's own performance");
  pose_cmd->add_flag("--mirror", pose.mirror,
                     "also match the left-right mirror image of the pose");
  pose_cmd->add_flag("--all-extrema", pose.all_extrema,
                     "search every raw volume extremum, not only the selected "
                     "key-frames");
  pose_cmd->add_flag("--exact", pose.exact,
                     "brute-force scan instead of the FLANN index (for "
                     "comparison)");
  pose_cmd
      ->add_option("--radius", pose.match_radius,
                   "a performance's key-frames within this distance count "
                   "as its matches")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  add_format(pose_cmd);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const kinesphere::OutputFormat fmt = *kinesphere::ParseOutputFormat(format);
  kinesphere::Status st;
  if (*list_cmd) {
    list.db_path = db;
    list.format = fmt;
    st = kinesphere::RunList(list, std::cout);
  } else if (*summary_cmd) {
    summary.db_path = db;
    summary.format = fmt;
    st = kinesphere::RunSummary(summary, std::cout);
  } else if (*pose_cmd) {
    pose.db_path = db;
    pose.format = fmt;
    if (frame >= 0) pose.frame = frame;
    if (time_s >= 0) pose.time_s = time_s;
    if (keyframe >= 0) pose.keyframe = keyframe;
    if (!unit.empty()) pose.unit = kinesphere::ParseUnit(unit);
    if (!up.empty()) pose.up = kinesphere::ParseUpAxis(up);
    pose.notes = &std::cerr;
    st = kinesphere::RunPose(pose, std::cout);
  }
  std::cout.flush();
  if (!st.ok()) {
    std::fprintf(stderr, "kinesphere-query: %s\n", st.message().c_str());
    return 2;
  }
  return 0;
}
