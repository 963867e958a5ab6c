// kinesphere-query: answers from a Kinesphere catalog.
//
// Exit codes: 0 answered, 2 usage error, bad input (unknown or ambiguous
// performance) or database error.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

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
      "  kinesphere-query --db archive.db summary 12 --all --format json\n\n"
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
  summary_cmd->add_option(
      "--svg", summary.svg_path,
      "also write a picture: the volume curve with the key-frames marked and "
      "a stick figure of the body at each (open it in a browser)");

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
  }
  std::cout.flush();
  if (!st.ok()) {
    std::fprintf(stderr, "kinesphere-query: %s\n", st.message().c_str());
    return 2;
  }
  return 0;
}
