// kinesphere-query: answers from a Kinesphere catalog.
//
// Exit codes: 0 answered, 2 usage error, bad input (unknown or ambiguous
// performance) or database error.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <string>

#include "cli/cli_errors.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"
#include "kinesphere/version.h"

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
      "  kinesphere-query --db archive.db summary 12 --svg 12.svg --max 40\n"
      "  kinesphere-query --db archive.db pose --keyframe 1733 --exclude-self\n"
      "  kinesphere-query --db archive.db similar hagoromo_pro.bvh\n"
      "  kinesphere-query --db archive.db compare 12 31 --svg 12_vs_31.svg\n"
      "  kinesphere-query info take.bvh          # a file, no catalog needed\n"
      "  kinesphere-query pose-of 1733 > pose.json\n\n"
      "--db may also come after the subcommand; without it the catalog is "
      "$KINESPHERE_DB, else kinesphere.db.\n"
      "Exit status: 0 answered, 2 usage error, unknown or ambiguous "
      "performance, or database error (the message says which).");
  app.require_subcommand(1);
  app.set_version_flag(
      "--version", "kinesphere-query " + std::string(kinesphere::Version()));
  std::string db = "kinesphere.db", sub_db, format = "table";
  // --db before or after the subcommand (after wins); $KINESPHERE_DB when
  // given neither.
  app.add_option("--db", db,
                 "catalog database file (default: $KINESPHERE_DB, else "
                 "kinesphere.db); may also follow the subcommand")
      ->envname("KINESPHERE_DB");
  auto add_db = [&](CLI::App* a) {
    a->add_option("--db", sub_db,
                  "catalog database file (as before the "
                  "subcommand)");
  };
  auto add_format = [&](CLI::App* sub) {
    add_db(sub);
    sub->add_option("--format", format, "output: table, json or csv")
        ->check(CLI::IsMember({"table", "json", "csv"}))
        ->capture_default_str();
  };

  std::vector<std::string> where, tags;
  auto add_filter = [&](CLI::App* sub) {
    sub->add_option("--where", where,
                    "only takes whose metadata (a manifest column, or path "
                    "or format) has KEY=VALUE (ignoring case) or KEY~TEXT "
                    "(TEXT anywhere in it); repeatable, all must hold")
        ->type_name("KEY=VALUE|KEY~TEXT")
        ->allow_extra_args(false);
    sub->add_option("--tag", tags,
                    "only takes with this tag (the manifest's tags column); "
                    "repeatable, all must be there")
        ->type_name("TAG")
        ->allow_extra_args(false);
  };

  kinesphere::ListOptions list;
  CLI::App* list_cmd = app.add_subcommand(
      "list",
      "list the performances: id, path, frames, fps, duration, "
      "key-frames, and their metadata (performer, piece, style, tags, ...)");
  add_format(list_cmd);
  add_filter(list_cmd);
  list_cmd
      ->add_option("--copies-of", list.copies_of,
                   "only this performance and its byte-identical copies "
                   "(its copy group: the same recording at other paths)")
      ->type_name("PERF");
  list_cmd->add_flag("--unreadable", list.unreadable_only,
                     "only the takes whose files no longer read: kept with "
                     "their ids and metadata, without key-frames, until the "
                     "file reads again (the table's status column says "
                     "since when; summary ID says why)");
  list_cmd->footer(
      "Takes with byte-identical content at several paths (a calibration "
      "take copied into every session folder) form a copy group, named by "
      "its smallest id: the copies column says how many others there are "
      "and which group; --copies-of lists one group's paths.\n"
      "Examples:\n"
      "  kinesphere-query list --where style=Noh\n"
      "  kinesphere-query list --where performer~kanze --tag solo\n"
      "  kinesphere-query list --where path~/2019/ --format csv\n"
      "  kinesphere-query list --copies-of 12");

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
      "front and from the side on its floor hull, with its key-frame id; "
      "'-' writes only the picture, to standard output");
  summary_cmd
      ->add_option("--max", summary.svg_max_keyframes,
                   "draw at most N key-frames in the --svg picture, the most "
                   "prominent, in time order (the others are grey dots on the "
                   "curve); the default keeps the picture of a long take "
                   "readable; 0 draws all. The table lists every key-frame "
                   "either way")
      ->check(kinesphere::cli::WholeNumber(0, 100000))
      ->needs(svg_opt)
      ->capture_default_str();

  // -n: a short message instead of CLI11's range text.
  const CLI::Validator count_check =
      kinesphere::cli::WholeNumber(1, kinesphere::kMaxResults);

  kinesphere::PoseQueryOptions pose;
  int frame = 0;
  double time_s = 0;
  std::int64_t keyframe = 0;
  std::string unit, up;
  CLI::App* pose_cmd = app.add_subcommand(
      "pose",
      "find the performances with a characteristic pose like this one: one "
      "line per performance with its best-matching key-frame");
  pose_cmd->footer(
      "The pose is compared by its descriptor: the directions of the body's "
      "17 bones at that moment and 0.7 s before and after it, turned to face "
      "one way, so where the dancer stands, which way they face, how tall "
      "they are and how they lean do not matter much. A pose without time "
      "around it (--pose-json, a one-frame take) is compared by the bone "
      "directions alone. Results far beyond what the same movement scores "
      "across styles are marked 'far'.\n"
      "  kinesphere-query pose --file my_take.bvh --frame 412\n"
      "  kinesphere-query pose --keyframe 1733 --exclude-self\n"
      "  kinesphere-query pose --pose-json pose.json -n 20 --format json\n"
      "pose.json: {\"unit\": \"cm\", \"up\": \"y\", \"joints\": "
      "{\"Hips\": [x, y, z], \"LeftArm\": [x, y, z], ...}} (joint names "
      "as in any supported skeleton)");
  auto* file_opt = pose_cmd->add_option("--file", pose.file,
                                        "take the pose from this motion file");
  auto* frame_opt =
      pose_cmd->add_option("--frame", frame, "0-based frame of --file")
          ->needs(file_opt);
  auto* time_opt = pose_cmd
                       ->add_option("--time", time_s,
                                    "time of --file in seconds (nearest frame)")
                       ->needs(file_opt);
  pose_cmd->add_option("--unit", unit, "unit of --file (mm, cm, m, in, cmu)")
      ->needs(file_opt)
      ->check(CLI::IsMember({"mm", "cm", "m", "in", "cmu"}));
  pose_cmd->add_option("--up", up, "up axis of --file (y, z, x)")
      ->needs(file_opt)
      ->check(CLI::IsMember({"y", "z", "x"}));
  auto* keyframe_opt =
      pose_cmd->add_option("--keyframe", keyframe,
                           "take the pose of this key-frame id (see summary)");
  pose_cmd->add_option("--pose-json", pose.pose_json,
                       "take the pose from joint positions in a JSON file");
  pose_cmd->add_option("-n", pose.n, "how many performances to return")
      ->check(count_check)
      ->capture_default_str();
  pose_cmd->add_flag("--exclude-self", pose.exclude_self,
                     "leave out the query's own recording (its file, and any "
                     "byte-identical copy at another path)");
  pose_cmd->add_flag("--mirror", pose.mirror,
                     "also match the left-right mirror image of the pose");
  pose_cmd->add_flag("--all-extrema", pose.all_extrema,
                     "search every raw volume extremum, not only the selected "
                     "key-frames");
  pose_cmd->add_flag("--exact", pose.exact,
                     "brute-force scan instead of the FLANN index (small "
                     "catalogs are always scanned exactly)");
  double radius = 0;
  auto* radius_opt =
      pose_cmd
          ->add_option("--radius", radius,
                       "a performance's key-frames within this distance count "
                       "as its matches (default: the median distance of one "
                       "movement across styles, 1.0 for key-frames and frames "
                       "of a take, 0.75 for --pose-json)")
          ->check(CLI::Validator(
              [](std::string& v) -> std::string {
                try {
                  const double r = std::stod(v);
                  if (r >= 0 && r < 1e9) return "";
                } catch (...) {
                }
                return "must be a distance >= 0";
              },
              "DISTANCE"));
  add_format(pose_cmd);
  add_filter(pose_cmd);

  kinesphere::SimilarOptions similar;
  std::string similar_unit, similar_up;
  CLI::App* similar_cmd = app.add_subcommand(
      "similar",
      "other performances of this dance: the performances whose key poses, "
      "all taken together, are most like this one's");
  similar_cmd->footer(
      "Each take is compared by all its selected key-frames at once: the "
      "score is the mean distance from each key pose to the nearest key pose "
      "of the other take, both ways (lower is more alike); votes count the "
      "query's key poses whose nearest pose in the archive is in that take. "
      "The query's own recording (and byte-identical copies) is left out.\n"
      "  kinesphere-query similar hagoromo_pro.bvh\n"
      "  kinesphere-query similar 12 -n 5 --format json\n"
      "  kinesphere-query similar --file new_take.bvh");
  auto* similar_perf = similar_cmd->add_option(
      "PERF", similar.performance,
      "performance id, path, or a unique file name / path suffix");
  auto* similar_file = similar_cmd->add_option(
      "--file", similar.file,
      "a motion file (need not be in the catalog) instead of PERF");
  similar_perf->excludes(similar_file);
  similar_cmd
      ->add_option("--unit", similar_unit,
                   "unit of --file (mm, cm, m, in, cmu)")
      ->needs(similar_file)
      ->check(CLI::IsMember({"mm", "cm", "m", "in", "cmu"}));
  similar_cmd->add_option("--up", similar_up, "up axis of --file (y, z, x)")
      ->needs(similar_file)
      ->check(CLI::IsMember({"y", "z", "x"}));
  similar_cmd->add_option("-n", similar.n, "how many performances to return")
      ->check(count_check)
      ->capture_default_str();
  similar_cmd->add_flag("--exact", similar.exact,
                        "brute-force scans instead of the FLANN index");
  add_format(similar_cmd);
  add_filter(similar_cmd);

  kinesphere::CompareQueryOptions compare;
  CLI::App* compare_cmd = app.add_subcommand(
      "compare",
      "compare two performances of one dance: B's time aligned onto A's, "
      "the tempo of B against A, and A's key-frames paired with B's "
      "(labelled a, b, c...) with their pose distance");
  compare_cmd->footer(
      "Both files are read again from where they were indexed (a file gone "
      "or changed since is an error). B is aligned onto A by dynamic time "
      "warping at 30 Hz over the poses (bone directions, without time "
      "context) and the volume curves normalised per take; a still start "
      "or end of one take is left out rather than forced onto the other's. "
      "A key-frame of A is paired with the key-frame of B of the same kind "
      "(max/min) nearest its aligned time, within --window seconds; each "
      "key-frame of B is paired at most once. tempo_ratio is seconds of B "
      "per second of A (1.3: B is 1.3x slower).\n"
      "  kinesphere-query compare hagoromo_pro.bvh hagoromo_student.bvh\n"
      "  kinesphere-query compare 12 31 --format json\n"
      "  kinesphere-query compare 12 31 --svg pro_vs_student.svg");
  compare_cmd
      ->add_option("A", compare.a,
                   "the reference performance (id, path, or a unique file "
                   "name / path suffix)")
      ->required();
  compare_cmd
      ->add_option("B", compare.b,
                   "the performance compared with it (its time is aligned "
                   "onto A's)")
      ->required();
  compare_cmd
      ->add_option("--window", compare.params.match_window_s,
                   "seconds of B around a key-frame's aligned time in which "
                   "its partner may lie")
      ->check(kinesphere::cli::PositiveNumber())
      ->capture_default_str();
  add_format(compare_cmd);
  compare_cmd->add_option(
      "--svg", compare.svg_path,
      "also write a picture: both volume curves, B's also on A's time axis, "
      "lines joining aligned moments, and the stick figures of each pair "
      "(A above B); '-' writes only the picture, to standard output");

  kinesphere::InfoOptions info;
  std::string info_unit, info_up;
  CLI::App* info_cmd = app.add_subcommand(
      "info",
      "describe a motion file (no catalog needed) or a catalog performance: "
      "format, frames, fps, unit and up axis and why, the points and their "
      "parents, how they map onto the canonical body, key-frames, why there "
      "are no pose descriptors, warnings");
  info_cmd->footer(
      "A path to an existing file is read as a motion file and the catalog "
      "is not opened; anything else is a performance of the catalog (id, "
      "path, or a unique file name / path suffix).\n"
      "  kinesphere-query info take.bvh\n"
      "  kinesphere-query info take.bvh --unit m --format json\n"
      "  kinesphere-query info 12 --format csv   # the points");
  info_cmd
      ->add_option("FILE|PERF", info.target,
                   "a motion file, or a performance of the catalog")
      ->required();
  info_cmd
      ->add_option("--unit", info_unit,
                   "unit of FILE, as kinesphere-index --unit (mm, cm, m, in, "
                   "cmu)")
      ->check(CLI::IsMember({"mm", "cm", "m", "in", "cmu"}));
  info_cmd->add_option("--up", info_up, "up axis of FILE (y, z, x)")
      ->check(CLI::IsMember({"y", "z", "x"}));
  info_cmd->add_option("--asf", info.read.asf_path,
                       "ASF skeleton of an .amc FILE (default: the one beside "
                       "it)");
  add_format(info_cmd);

  kinesphere::PoseOfOptions pose_of;
  std::string pose_of_format = "json";
  CLI::App* pose_of_cmd = app.add_subcommand(
      "pose-of",
      "write a key-frame's body points in the --pose-json format (metres, "
      "the file's up axis), to keep or to search with: pose --pose-json "
      "finds that key-frame at distance 0");
  pose_of_cmd->footer(
      "  kinesphere-query pose-of 1733 > pose.json\n"
      "  kinesphere-query pose --pose-json pose.json\n"
      "Points missing at that frame (gaps) are left out.");
  pose_of_cmd
      ->add_option("KEYFRAME", pose_of.keyframe, "key-frame id (see summary)")
      ->required();
  add_db(pose_of_cmd);
  pose_of_cmd
      ->add_option("--format", pose_of_format,
                   "output: json (the --pose-json format), table or csv "
                   "(one line per point)")
      ->check(CLI::IsMember({"table", "json", "csv"}))
      ->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // In the program's voice: "kinesphere-query: --keyframe: 'abc' is not a
    // whole number", "unknown subcommand 'lst' (did you mean 'list'? ...)".
    return kinesphere::cli::ReportParseError(app, e, argc, argv);
  }
  // --svg -: the picture is the output; a --format would have nowhere to go.
  for (CLI::App* cmd : {summary_cmd, compare_cmd})
    if (*cmd && cmd->get_option("--svg")->as<std::string>() == "-" &&
        cmd->get_option("--format")->count() > 0) {
      std::fprintf(stderr,
                   "kinesphere-query: --svg - writes the picture to standard "
                   "output, so --format has nowhere to go (give --svg FILE to "
                   "have both)\n");
      return 2;
    }
  if (!sub_db.empty()) db = sub_db;
  kinesphere::Result<kinesphere::MetadataFilter> filter =
      kinesphere::MakeFilter(where, tags);
  if (!filter.ok()) {
    std::fprintf(stderr, "kinesphere-query: %s\n",
                 filter.status().message().c_str());
    return 2;
  }
  list.filter = pose.filter = similar.filter = *filter;
  const kinesphere::OutputFormat fmt = *kinesphere::ParseOutputFormat(format);
  kinesphere::Status st;
  if (*list_cmd) {
    list.db_path = db;
    list.format = fmt;
    list.notes = &std::cerr;
    st = kinesphere::RunList(list, std::cout);
  } else if (*summary_cmd) {
    summary.db_path = db;
    summary.format = fmt;
    summary.notes = &std::cerr;
    st = kinesphere::RunSummary(summary, std::cout);
  } else if (*pose_cmd) {
    pose.db_path = db;
    if (*frame_opt) pose.frame = frame;
    if (*time_opt) pose.time_s = time_s;
    if (*keyframe_opt) pose.keyframe = keyframe;
    if (*radius_opt) pose.match_radius = radius;
    if (!unit.empty()) pose.unit = kinesphere::ParseUnit(unit);
    if (!up.empty()) pose.up = kinesphere::ParseUpAxis(up);
    pose.notes = &std::cerr;
    st = kinesphere::RunPose(pose, fmt, std::cout);
  } else if (*similar_cmd) {
    similar.db_path = db;
    if (!similar_unit.empty())
      similar.unit = kinesphere::ParseUnit(similar_unit);
    if (!similar_up.empty()) similar.up = kinesphere::ParseUpAxis(similar_up);
    similar.notes = &std::cerr;
    st = kinesphere::RunSimilar(similar, fmt, std::cout);
  } else if (*compare_cmd) {
    compare.db_path = db;
    st = kinesphere::RunCompare(compare, fmt, std::cout);
  } else if (*info_cmd) {
    info.db_path = db;
    info.format = fmt;
    if (!info_unit.empty()) info.read.unit = kinesphere::ParseUnit(info_unit);
    if (!info_up.empty()) info.read.up = kinesphere::ParseUpAxis(info_up);
    st = kinesphere::RunInfo(info, std::cout);
  } else if (*pose_of_cmd) {
    pose_of.db_path = db;
    pose_of.format = *kinesphere::ParseOutputFormat(pose_of_format);
    st = kinesphere::RunPoseOf(pose_of, std::cout);
  }
  std::cout.flush();
  if (!st.ok()) {
    std::fprintf(stderr, "kinesphere-query: %s\n", st.message().c_str());
    return 2;
  }
  return 0;
}
