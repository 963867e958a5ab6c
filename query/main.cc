// kinesphere-query: answers from a Kinesphere catalog.
//
// Exit codes: 0 answered, 2 usage error, bad input (unknown or ambiguous
// performance) or database error.
//
// One function per subcommand declares its options (each filling its
// options struct) and returns what runs it once the command line parsed;
// main only parses, resolves what the subcommands share (the catalog, the
// output format, the metadata filter) and runs the one given.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cli/cli_errors.h"
#include "kinesphere/pose_search.h"
#include "kinesphere/query.h"
#include "kinesphere/version.h"

namespace {

using kinesphere::Status;

// The options several subcommands share, as given.
struct SharedOptions {
  // --db before or after the subcommand (after wins); $KINESPHERE_DB when
  // given neither.
  std::string db = "kinesphere.db";
  std::string sub_db;
  std::string format = "table";
  std::vector<std::string> where, tags;  // the metadata filter
};

// The shared options once parsed and checked.
struct Context {
  std::string db;
  kinesphere::OutputFormat format = kinesphere::OutputFormat::kTable;
  kinesphere::MetadataFilter filter;
};

// A subcommand: its CLI11 app and what runs it once the command line has
// parsed (the options it declared are filled by then).
struct Command {
  CLI::App* app = nullptr;
  std::function<Status(const Context&)> run;
};

void AddDb(CLI::App* cmd, SharedOptions& shared) {
  cmd->add_option("--db", shared.sub_db,
                  "catalog database file (as before the "
                  "subcommand)");
}

void AddFormat(CLI::App* cmd, SharedOptions& shared) {
  AddDb(cmd, shared);
  cmd->add_option("--format", shared.format, "output: table, json or csv")
      ->check(CLI::IsMember({"table", "json", "csv"}))
      ->capture_default_str();
}

void AddFilter(CLI::App* cmd, SharedOptions& shared) {
  cmd->add_option("--where", shared.where,
                  "only takes whose metadata (a manifest column, or path "
                  "or format) has KEY=VALUE (ignoring case) or KEY~TEXT "
                  "(TEXT anywhere in it); repeatable, all must hold")
      ->type_name("KEY=VALUE|KEY~TEXT")
      ->allow_extra_args(false);
  cmd->add_option("--tag", shared.tags,
                  "only takes with this tag (the manifest's tags column); "
                  "repeatable, all must be there")
      ->type_name("TAG")
      ->allow_extra_args(false);
}

// --unit and --up of a motion file a subcommand reads, as given.
struct UnitUp {
  std::string unit, up;

  // The overrides of the reader's unit and up axis (ReadOptions'), when
  // given.
  void ApplyTo(std::optional<kinesphere::Unit>& unit_out,
               std::optional<kinesphere::UpAxis>& up_out) const {
    if (!unit.empty()) unit_out = kinesphere::ParseUnit(unit);
    if (!up.empty()) up_out = kinesphere::ParseUpAxis(up);
  }
};

// Declares --unit and --up of the file `what` names ("--file", "FILE");
// `unit_note` follows it in --unit's help. With `needs`, both need it.
void AddUnitUp(CLI::App* cmd, const std::string& what,
               const std::string& unit_note, CLI::Option* needs,
               UnitUp& unit_up) {
  CLI::Option* unit =
      cmd->add_option("--unit", unit_up.unit,
                      "unit of " + what + unit_note + " (mm, cm, m, in, cmu)")
          ->check(CLI::IsMember({"mm", "cm", "m", "in", "cmu"}));
  CLI::Option* up =
      cmd->add_option("--up", unit_up.up, "up axis of " + what + " (y, z, x)")
          ->check(CLI::IsMember({"y", "z", "x"}));
  if (needs != nullptr) {
    unit->needs(needs);
    up->needs(needs);
  }
}

// -n: a short message instead of CLI11's range text.
void AddCount(CLI::App* cmd, int& n,
              const char* what = "how many performances to return") {
  cmd->add_option("-n", n, what)
      ->check(kinesphere::cli::WholeNumber(1, kinesphere::kMaxResults))
      ->capture_default_str();
}

// The query take: PERF of the catalog, or --file (with its --unit and --up).
void AddTakeSource(CLI::App* cmd, std::string& performance, std::string& file,
                   UnitUp& unit_up) {
  CLI::Option* perf_opt = cmd->add_option(
      "PERF", performance,
      "performance id, path, or a unique file name / path suffix");
  CLI::Option* file_opt = cmd->add_option(
      "--file", file,
      "a motion file (need not be in the catalog) instead of PERF");
  perf_opt->excludes(file_opt);
  AddUnitUp(cmd, "--file", "", file_opt, unit_up);
}

// --svg -: the picture is the output; a --format would have nowhere to go.
Status CheckSvgToOutput(const CLI::App& cmd) {
  if (cmd.get_option("--svg")->as<std::string>() == "-" &&
      cmd.get_option("--format")->count() > 0)
    return Status::InvalidArgument(
        "--svg - writes the picture to standard output, so --format has "
        "nowhere to go (give --svg FILE to have both)");
  return Status::Ok();
}

Command AddListCommand(CLI::App& app, SharedOptions& shared) {
  auto list = std::make_shared<kinesphere::ListOptions>();
  CLI::App* cmd = app.add_subcommand(
      "list",
      "list the performances: id, path, frames, fps, duration, "
      "key-frames, and their metadata (performer, piece, style, tags, ...)");
  AddFormat(cmd, shared);
  AddFilter(cmd, shared);
  cmd->add_option("--copies-of", list->copies_of,
                  "only this performance and its byte-identical copies "
                  "(its copy group: the same recording at other paths)")
      ->type_name("PERF");
  cmd->add_flag("--unreadable", list->unreadable_only,
                "only the takes whose files no longer read: kept with "
                "their ids and metadata, without key-frames, until the "
                "file reads again (the table's status column says "
                "since when; summary ID says why)");
  cmd->footer(
      "Takes with byte-identical content at several paths (a calibration "
      "take copied into every session folder) form a copy group, named by "
      "its smallest id: the copies column says how many others there are "
      "and which group; --copies-of lists one group's paths.\n"
      "Examples:\n"
      "  kinesphere-query list --where style=Noh\n"
      "  kinesphere-query list --where performer~kanze --tag solo\n"
      "  kinesphere-query list --where path~/2019/ --format csv\n"
      "  kinesphere-query list --copies-of 12");
  return {cmd, [list](const Context& c) {
            list->db_path = c.db;
            list->format = c.format;
            list->filter = c.filter;
            list->notes = &std::cerr;
            return kinesphere::RunList(*list, std::cout);
          }};
}

Command AddSummaryCommand(CLI::App& app, SharedOptions& shared) {
  auto summary = std::make_shared<kinesphere::SummaryOptions>();
  CLI::App* cmd = app.add_subcommand(
      "summary",
      "one performance's key-frames: frame (0-based), time, max/min, volume "
      "(litres), floor area (m^2), height (m), prominence (litres)");
  cmd->add_option("PERF", summary->performance,
                  "performance id, path, or a unique file name / path suffix")
      ->required();
  cmd->add_flag("--all", summary->all,
                "every raw volume extremum, not only the selected "
                "key-frames");
  AddFormat(cmd, shared);
  CLI::Option* svg_opt = cmd->add_option(
      "--svg", summary->svg_path,
      "also write a picture (open it in a browser): the volume curve with "
      "the key-frames marked and numbered, and at each the body from the "
      "front and from the side on its floor hull, with its key-frame id; "
      "'-' writes only the picture, to standard output");
  cmd->add_option("--max", summary->svg_max_keyframes,
                  "draw at most N key-frames in the --svg picture, the most "
                  "prominent, in time order (the others are grey dots on the "
                  "curve); the default keeps the picture of a long take "
                  "readable; 0 draws all. The table lists every key-frame "
                  "either way")
      ->check(kinesphere::cli::WholeNumber(0, 100000))
      ->needs(svg_opt)
      ->capture_default_str();
  return {cmd, [summary, cmd](const Context& c) {
            KINESPHERE_RETURN_IF_ERROR(CheckSvgToOutput(*cmd));
            summary->db_path = c.db;
            summary->format = c.format;
            summary->notes = &std::cerr;
            return kinesphere::RunSummary(*summary, std::cout);
          }};
}

// --radius: a distance, with a short message.
CLI::Validator Distance() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        double r = 0;
        try {
          r = std::stod(v);
        } catch (...) {
          return "not a number";
        }
        if (!(r >= 0 && r < 1e9))
          return "must be a distance from 0 to below 1e9";
        return "";
      },
      "DISTANCE");
}

Command AddPoseCommand(CLI::App& app, SharedOptions& shared) {
  // The options struct, and the values given only when their option is.
  struct Pose {
    kinesphere::PoseQueryOptions options;
    int frame = 0;
    double time_s = 0;
    std::int64_t keyframe = 0;
    double radius = 0;
    UnitUp unit_up;
  };
  auto pose = std::make_shared<Pose>();
  CLI::App* cmd = app.add_subcommand(
      "pose",
      "find the performances with a characteristic pose like this one: one "
      "line per performance with its best-matching key-frame");
  cmd->footer(
      "The pose is compared by its descriptor: the directions of the body's "
      "17 bones at that moment and 0.7 s before and after it, turned to face "
      "one way, so where the dancer stands, which way they face, how tall "
      "they are and how they lean do not matter much. A pose from a take "
      "(--keyframe, --file) is compared centred: minus its take's mean "
      "posture, against every key-frame minus its own take's, so a "
      "performer's constant stoop or lean counts for nothing (--uncentred "
      "compares them as they are). A pose without time around it "
      "(--pose-json, a one-frame take) is compared by the bone directions "
      "alone, uncentred. Results far beyond what the same movement scores "
      "across styles are marked 'far'.\n"
      "  kinesphere-query pose --file my_take.bvh --frame 412\n"
      "  kinesphere-query pose --keyframe 1733 --exclude-self\n"
      "  kinesphere-query pose --pose-json pose.json -n 20 --format json\n"
      "pose.json: {\"unit\": \"cm\", \"up\": \"y\", \"joints\": "
      "{\"Hips\": [x, y, z], \"LeftArm\": [x, y, z], ...}} (joint names "
      "as in any supported skeleton)");
  kinesphere::PoseQueryOptions& o = pose->options;
  CLI::Option* file_opt =
      cmd->add_option("--file", o.file, "take the pose from this motion file");
  CLI::Option* frame_opt =
      cmd->add_option("--frame", pose->frame, "0-based frame of --file")
          ->needs(file_opt);
  CLI::Option* time_opt =
      cmd->add_option("--time", pose->time_s,
                      "time of --file in seconds (nearest frame)")
          ->needs(file_opt);
  AddUnitUp(cmd, "--file", "", file_opt, pose->unit_up);
  CLI::Option* keyframe_opt =
      cmd->add_option("--keyframe", pose->keyframe,
                      "take the pose of this key-frame id (see summary)")
          ->check(kinesphere::cli::Id());
  cmd->add_option("--pose-json", o.pose_json,
                  "take the pose from joint positions in a JSON file");
  AddCount(cmd, o.n);
  cmd->add_flag("--exclude-self", o.exclude_self,
                "leave out the query's own recording (its file, and any "
                "byte-identical copy at another path)");
  cmd->add_flag("--mirror", o.mirror,
                "also match the left-right mirror image of the pose");
  cmd->add_flag("--all-extrema", o.all_extrema,
                "search every raw volume extremum, not only the selected "
                "key-frames");
  cmd->add_flag("--exact", o.exact,
                "brute-force scan instead of the FLANN index (small "
                "catalogs are always scanned exactly)");
  cmd->add_flag("--uncentred", o.uncentred,
                "compare the descriptors as they are, not each minus its "
                "take's mean posture (as before centring was added; "
                "--pose-json is always uncentred)");
  CLI::Option* radius_opt =
      cmd->add_option("--radius", pose->radius,
                      "a performance's key-frames within this distance count "
                      "as its matches (default: the median distance of one "
                      "movement across styles: 0.65 for key-frames and "
                      "frames of a take, compared centred; 1.0 with "
                      "--uncentred; 0.75 for --pose-json)")
          ->check(Distance());
  AddFormat(cmd, shared);
  AddFilter(cmd, shared);
  return {cmd, [pose, frame_opt, time_opt, keyframe_opt,
                radius_opt](const Context& c) {
            kinesphere::PoseQueryOptions& o = pose->options;
            o.db_path = c.db;
            o.filter = c.filter;
            if (*frame_opt) o.frame = pose->frame;
            if (*time_opt) o.time_s = pose->time_s;
            if (*keyframe_opt) o.keyframe = pose->keyframe;
            if (*radius_opt) o.match_radius = pose->radius;
            pose->unit_up.ApplyTo(o.unit, o.up);
            o.notes = &std::cerr;
            return kinesphere::RunPose(o, c.format, std::cout);
          }};
}

Command AddSimilarCommand(CLI::App& app, SharedOptions& shared) {
  auto similar = std::make_shared<kinesphere::SimilarOptions>();
  auto unit_up = std::make_shared<UnitUp>();
  CLI::App* cmd = app.add_subcommand(
      "similar",
      "other performances of this dance: the performances whose key poses, "
      "all taken together, are most like this one's");
  cmd->footer(
      "Each take is compared by all its selected key-frames at once: the "
      "score is the mean distance from each key pose to the nearest key pose "
      "of the other take, both ways (lower is more alike), each pose minus "
      "its take's mean posture; votes count the query's key poses whose "
      "nearest pose in the archive is in that take. The 10 best by score are "
      "then ranked by their movement: the two takes' poses at 10 per second "
      "matched in time (each take inside the other, at 1/3 to 2 times its "
      "tempo), the mean distance of the matched poses. The query's own "
      "recording (and byte-identical copies) is left out.\n"
      "  kinesphere-query similar hagoromo_pro.bvh\n"
      "  kinesphere-query similar 12 -n 5 --format json\n"
      "  kinesphere-query similar --file new_take.bvh");
  AddTakeSource(cmd, similar->performance, similar->file, *unit_up);
  AddCount(cmd, similar->n);
  cmd->add_flag("--exact", similar->exact,
                "brute-force scans instead of the FLANN index");
  cmd->add_flag("--uncentred", similar->uncentred,
                "compare key poses and movement as they are, not each minus "
                "its take's mean posture");
  cmd->add_flag("--no-rerank", similar->no_rerank,
                "rank by the key poses alone (no second stage by movement)");
  AddFormat(cmd, shared);
  AddFilter(cmd, shared);
  return {cmd, [similar, unit_up](const Context& c) {
            similar->db_path = c.db;
            similar->filter = c.filter;
            unit_up->ApplyTo(similar->unit, similar->up);
            similar->notes = &std::cerr;
            return kinesphere::RunSimilar(*similar, c.format, std::cout);
          }};
}

Command AddPhraseCommand(CLI::App& app, SharedOptions& shared) {
  auto phrase = std::make_shared<kinesphere::PhraseOptions>();
  auto unit_up = std::make_shared<UnitUp>();
  auto window = std::make_shared<std::pair<double, double>>();
  CLI::App* cmd = app.add_subcommand(
      "phrase",
      "where else this phrase is danced: the stretch --from S --to E of a "
      "take, found inside other takes (and elsewhere in its own), whoever "
      "dances it and at whatever tempo");
  cmd->footer(
      "The phrase's poses at 10 per second are matched in time inside each "
      "take (at 1/3 to 2 times the phrase's duration), as they are and each "
      "side minus its own mean posture; the score is the mean distance of "
      "the matched poses (lower is closer), tempo the seconds of the match "
      "per second of the phrase. A take can hold several matches (a phrase "
      "repeated) when their ranges do not overlap; the phrase's own window "
      "is never a match. A phrase lasts 1 to 30 s. The first query after "
      "the catalog changes builds the index of every take's rows "
      "(<db>.phrase-rows.idx).\n"
      "  kinesphere-query phrase dataset-2_wave-both-hands_normal_001.bvh "
      "--from 1 --to 5\n"
      "  kinesphere-query phrase 12 --from 12 --to 16 -n 5 --exclude-self "
      "--format json\n"
      "  kinesphere-query phrase --file new_take.bvh --from 0 --to 4 --tag "
      "solo");
  AddTakeSource(cmd, phrase->performance, phrase->file, *unit_up);
  cmd->add_option("--from", window->first,
                  "the phrase's start, seconds into the take")
      ->required()
      ->check(kinesphere::cli::PositiveNumber(/*or_zero=*/true));
  cmd->add_option("--to", window->second,
                  "the phrase's end, seconds into the take (1 to 30 s after "
                  "--from)")
      ->required()
      ->check(kinesphere::cli::PositiveNumber());
  AddCount(cmd, phrase->n,
           "how many matches to return (several may be of one take)");
  cmd->add_flag("--exclude-self", phrase->exclude_self,
                "leave out the query's whole recording (its take and "
                "byte-identical copies), not only the phrase's own window");
  cmd->add_flag("--exact", phrase->exact,
                "find the seeds by a brute-force scan instead of the FLANN "
                "index (small catalogs are always scanned exactly)");
  AddFormat(cmd, shared);
  AddFilter(cmd, shared);
  return {cmd, [phrase, unit_up, window](const Context& c) {
            phrase->db_path = c.db;
            phrase->filter = c.filter;
            phrase->from_s = window->first;
            phrase->to_s = window->second;
            unit_up->ApplyTo(phrase->unit, phrase->up);
            phrase->notes = &std::cerr;
            return kinesphere::RunPhrase(*phrase, c.format, std::cout);
          }};
}

Command AddCompareCommand(CLI::App& app, SharedOptions& shared) {
  auto compare = std::make_shared<kinesphere::CompareQueryOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "compare two performances of one dance: B's time aligned onto A's, "
      "the tempo of B against A, and A's key-frames paired with B's "
      "(labelled a, b, c...) with their pose distance");
  cmd->footer(
      "Both files are read again from where they were indexed (a file gone "
      "or changed since is an error). B is aligned onto A by dynamic time "
      "warping at 30 Hz over the poses (bone directions, without time "
      "context) and the volume curves normalised per take; a still start "
      "or end of one take is left out rather than forced onto the other's. "
      "A key-frame of A is paired with the key-frame of B of the same kind "
      "(max/min) nearest its aligned time, within --window seconds; each "
      "key-frame of B is paired at most once. tempo_ratio is seconds of B "
      "per second of A (1.3: B is 1.3x slower).\n"
      "The verdict says whether the two look like the same movement, "
      "different movements, or that it cannot tell, from the alignment's "
      "mean cost per sample against thresholds calibrated on the Bandai "
      "motion dataset (same content in other styles against other "
      "contents); a warp found between unrelated dances is not a finding.\n"
      "  kinesphere-query compare hagoromo_pro.bvh hagoromo_student.bvh\n"
      "  kinesphere-query compare 12 31 --format json\n"
      "  kinesphere-query compare 12 31 --svg pro_vs_student.svg\n"
      "  kinesphere-query compare Dance.c3d 31 --by volume\n"
      "  kinesphere-query compare lead.c3d follow.c3d --sync");
  cmd->add_option("A", compare->a,
                  "the reference performance (id, path, or a unique file "
                  "name / path suffix)")
      ->required();
  cmd->add_option("B", compare->b,
                  "the performance compared with it (its time is aligned "
                  "onto A's)")
      ->required();
  cmd->add_option("--window", compare->params.match_window_s,
                  "seconds of B around a key-frame's aligned time in which "
                  "its partner may lie")
      ->check(kinesphere::cli::PositiveNumber())
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         "--by",
         [compare](const std::string& v) {
           compare->params.by = v == "pose"     ? kinesphere::CompareBy::kPose
                                : v == "volume" ? kinesphere::CompareBy::kVolume
                                                : kinesphere::CompareBy::kAuto;
         },
         "what is aligned: pose (the poses and the volume curves), volume "
         "(the volume curves only, the paper's own comparison: for takes "
         "without pose descriptors, such as unlabelled markers), or auto "
         "(pose when both takes have pose descriptors, else volume; the "
         "answer says which)")
      ->check(CLI::IsMember({"auto", "pose", "volume"}).description(""))
      ->type_name("auto|pose|volume")
      ->default_str("auto");
  CLI::Option* sync = cmd->add_flag(
      "--sync", compare->params.sync,
      "no time warp, for takes recorded together (a couple, an ensemble, "
      "the same capture exported twice): B's time is A's plus an offset, "
      "found by correlating the volume curves within --max-offset, or "
      "given with --offset; tempo 1 by construction");
  cmd->add_option("--offset", compare->params.sync_offset_s,
                  "with --sync: B's time minus A's, seconds (negative: B "
                  "starts later in the movement)")
      ->needs(sync);
  cmd->add_option("--max-offset", compare->params.max_sync_offset_s,
                  "with --sync: the largest offset searched, seconds")
      ->check(CLI::NonNegativeNumber)
      ->needs(sync)
      ->capture_default_str();
  AddFormat(cmd, shared);
  cmd->add_option(
      "--svg", compare->svg_path,
      "also write a picture: both volume curves, B's also on A's time axis, "
      "lines joining aligned moments, and the stick figures of each pair "
      "(A above B); '-' writes only the picture, to standard output");
  return {cmd, [compare, cmd](const Context& c) {
            KINESPHERE_RETURN_IF_ERROR(CheckSvgToOutput(*cmd));
            compare->db_path = c.db;
            return kinesphere::RunCompare(*compare, c.format, std::cout);
          }};
}

Command AddInfoCommand(CLI::App& app, SharedOptions& shared) {
  auto info = std::make_shared<kinesphere::InfoOptions>();
  auto unit_up = std::make_shared<UnitUp>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "describe a motion file (no catalog needed) or a catalog performance: "
      "format, frames, fps, unit and up axis and why, the points and their "
      "parents, how they map onto the canonical body, key-frames, why there "
      "are no pose descriptors, warnings");
  cmd->footer(
      "A path to an existing file is read as a motion file and the catalog "
      "is not opened; anything else is a performance of the catalog (id, "
      "path, or a unique file name / path suffix).\n"
      "  kinesphere-query info take.bvh\n"
      "  kinesphere-query info take.bvh --unit m --format json\n"
      "  kinesphere-query info 12 --format csv   # the points");
  cmd->add_option("FILE|PERF", info->target,
                  "a motion file, or a performance of the catalog")
      ->required();
  AddUnitUp(cmd, "FILE", ", as kinesphere-index --unit", nullptr, *unit_up);
  cmd->add_option("--asf", info->read.asf_path,
                  "ASF skeleton of an .amc FILE (default: the one beside "
                  "it)");
  cmd->add_option("--markers", info->markers,
                  "a marker map for a marker FILE, as kinesphere-index "
                  "--markers (CSV: label,joint[,weight])");
  cmd->add_option("--write-markers", info->write_markers,
                  "write a template marker map of FILE here: every label "
                  "with the canonical joint the marker rules chose, or "
                  "blank for a person to fill in");
  AddFormat(cmd, shared);
  return {cmd, [info, unit_up](const Context& c) {
            info->db_path = c.db;
            info->format = c.format;
            unit_up->ApplyTo(info->read.unit, info->read.up);
            return kinesphere::RunInfo(*info, std::cout);
          }};
}

Command AddCurveCommand(CLI::App& app, SharedOptions& shared) {
  auto curve = std::make_shared<kinesphere::CurveOptions>();
  auto unit_up = std::make_shared<UnitUp>();
  CLI::App* cmd = app.add_subcommand(
      "curve",
      "export a take's volume curve frame by frame: time (s), volume "
      "(litres), floor hull area S_c (m^2), height H_b (m), and whether the "
      "frame is a raw volume extremum and a selected key-frame");
  cmd->footer(
      "PERF is answered from the catalog (its stored curve and extrema; the "
      "file is not read). --file computes the curve of a motion file as "
      "kinesphere-index would, without a catalog. The JSON holds one array "
      "per column under \"curve\", so that pandas' "
      "DataFrame(json.load(f)[\"curve\"]) or R's "
      "as.data.frame(fromJSON(f)$curve) is the table.\n"
      "  kinesphere-query curve 12 --format csv > 12.csv\n"
      "  kinesphere-query curve hagoromo_pro.bvh --format json\n"
      "  kinesphere-query curve --file new_take.bvh --format csv");
  CLI::Option* perf_opt = cmd->add_option(
      "PERF", curve->performance,
      "performance id, path, or a unique file name / path suffix");
  CLI::Option* file_opt = cmd->add_option(
      "--file", curve->file, "a motion file (need not be in the catalog)");
  perf_opt->excludes(file_opt);
  AddUnitUp(cmd, "--file", "", file_opt, *unit_up);
  cmd->add_option("--asf", curve->read.asf_path,
                  "ASF skeleton of an .amc --file (default: the one beside "
                  "it)")
      ->needs(file_opt);
  AddFormat(cmd, shared);
  return {cmd, [curve, unit_up, perf_opt, file_opt](const Context& c) {
            if (!*perf_opt && !*file_opt)
              return Status::InvalidArgument(
                  "curve: give a performance (PERF) or --file FILE");
            curve->db_path = c.db;
            curve->format = c.format;
            unit_up->ApplyTo(curve->read.unit, curve->read.up);
            return kinesphere::RunCurve(*curve, std::cout);
          }};
}

Command AddPoseOfCommand(CLI::App& app, SharedOptions& shared) {
  auto pose_of = std::make_shared<kinesphere::PoseOfOptions>();
  // Its own --format, json by default (the others' default is table).
  auto format = std::make_shared<std::string>("json");
  CLI::App* cmd = app.add_subcommand(
      "pose-of",
      "write a key-frame's body points in the --pose-json format (metres, "
      "the file's up axis), to keep or to search with: pose --pose-json "
      "finds that key-frame at distance 0");
  cmd->footer(
      "  kinesphere-query pose-of 1733 > pose.json\n"
      "  kinesphere-query pose --pose-json pose.json\n"
      "Points missing at that frame (gaps) are left out.");
  cmd->add_option("KEYFRAME", pose_of->keyframe, "key-frame id (see summary)")
      ->check(kinesphere::cli::Id())
      ->required();
  AddDb(cmd, shared);
  cmd->add_option("--format", *format,
                  "output: json (the --pose-json format), table or csv "
                  "(one line per point)")
      ->check(CLI::IsMember({"table", "json", "csv"}))
      ->capture_default_str();
  return {cmd, [pose_of, format](const Context& c) {
            pose_of->db_path = c.db;
            pose_of->format = *kinesphere::ParseOutputFormat(*format);
            return kinesphere::RunPoseOf(*pose_of, std::cout);
          }};
}

// The program's own text, its --version and the --db before the subcommand.
void DescribeProgram(CLI::App& app, SharedOptions& shared) {
  app.description(
      "Ask a Kinesphere catalog (made by kinesphere-index) about its "
      "performances and their characteristic frames: the frames where the "
      "kinesphere volume (floor convex hull area x body height, litres) has a "
      "local maximum or minimum.");
  app.footer(
      "Examples:\n"
      "  kinesphere-query --db archive.db list\n"
      "  kinesphere-query --db archive.db summary hagoromo_pro.bvh\n"
      "  kinesphere-query --db archive.db summary 12 --all --format json\n"
      "  kinesphere-query --db archive.db summary 12 --svg 12.svg --max 40\n"
      "  kinesphere-query --db archive.db pose --keyframe 1733 --exclude-self\n"
      "  kinesphere-query --db archive.db similar hagoromo_pro.bvh\n"
      "  kinesphere-query --db archive.db phrase 12 --from 12 --to 16\n"
      "  kinesphere-query --db archive.db compare 12 31 --svg 12_vs_31.svg\n"
      "  kinesphere-query --db archive.db curve 12 --format csv > 12.csv\n"
      "  kinesphere-query info take.bvh          # a file, no catalog needed\n"
      "  kinesphere-query pose-of 1733 > pose.json\n\n"
      "--db may also come after the subcommand; without it the catalog is "
      "$KINESPHERE_DB, else kinesphere.db.\n"
      "Exit status: 0 answered, 2 usage error, unknown or ambiguous "
      "performance, or database error (the message says which).");
  app.require_subcommand(1);
  app.set_version_flag(
      "--version", "kinesphere-query " + std::string(kinesphere::Version()));
  app.add_option("--db", shared.db,
                 "catalog database file (default: $KINESPHERE_DB, else "
                 "kinesphere.db); may also follow the subcommand")
      ->envname("KINESPHERE_DB");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"", "kinesphere-query"};
  SharedOptions shared;
  DescribeProgram(app, shared);
  // In the order `--help` lists them.
  const std::vector<Command> commands = {
      AddListCommand(app, shared),   AddSummaryCommand(app, shared),
      AddPoseCommand(app, shared),   AddSimilarCommand(app, shared),
      AddPhraseCommand(app, shared), AddCompareCommand(app, shared),
      AddCurveCommand(app, shared),  AddInfoCommand(app, shared),
      AddPoseOfCommand(app, shared)};

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // In the program's voice: "kinesphere-query: --keyframe: 'abc' is not a
    // whole number", "unknown subcommand 'lst' (did you mean 'list'? ...)".
    return kinesphere::cli::ReportParseError(app, e, argc, argv);
  }
  kinesphere::Result<kinesphere::MetadataFilter> filter =
      kinesphere::MakeFilter(shared.where, shared.tags);
  if (!filter.ok()) {
    std::fprintf(stderr, "kinesphere-query: %s\n",
                 filter.status().message().c_str());
    return 2;
  }
  Context context;
  context.db = shared.sub_db.empty() ? shared.db : shared.sub_db;
  context.format = *kinesphere::ParseOutputFormat(shared.format);
  context.filter = *filter;
  Status st;
  for (const Command& command : commands)
    if (*command.app) st = command.run(context);
  std::cout.flush();
  if (!st.ok()) {
    std::fprintf(stderr, "kinesphere-query: %s\n", st.message().c_str());
    return 2;
  }
  return 0;
}
