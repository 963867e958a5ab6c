// Command-line errors in the programs' voice (cli/cli_errors.cc): CLI11's
// parse errors of a small app like kinesphere-query's, said in one line.
#include "cli/cli_errors.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

namespace kinesphere::cli {
namespace {

// An app shaped like kinesphere-query's: --db, and subcommands with
// positionals, typed options, members, needs and excludes.
struct TestApp {
  CLI::App app{"test", "kinesphere-query"};
  std::string db, format = "table", perf, file;
  long long keyframe = 0;
  double time = 0, window = 0.5;
  int n = 10, max = 24;
  bool all = false;
  TestApp() {
    app.require_subcommand(1);
    app.add_option("--db", db);
    CLI::App* list = app.add_subcommand("list", "");
    list->add_option("--format", format)
        ->check(CLI::IsMember({"table", "json", "csv"}));
    CLI::App* summary = app.add_subcommand("summary", "");
    summary->add_option("PERF", perf)->required();
    summary->add_flag("--all", all);
    summary->add_option("--max", max)->check(WholeNumber(0, 1000));
    CLI::App* pose = app.add_subcommand("pose", "");
    auto* file_opt = pose->add_option("--file", file);
    pose->add_option("--time", time)->needs(file_opt);
    pose->add_option("--keyframe", keyframe)->excludes(file_opt);
    pose->add_option("-n", n)->check(WholeNumber(1, 1000));
    pose->add_option("--window", window)->check(PositiveNumber());
  }
  // The one line ReportParseError would print after the program's name,
  // or "parsed" when the arguments parse.
  std::string Error(std::vector<std::string> args) {
    args.insert(args.begin(), "kinesphere-query");
    std::vector<const char*> argv;
    for (const std::string& a : args) argv.push_back(a.c_str());
    std::vector<std::string> reversed(args.rbegin(), args.rend() - 1);
    try {
      app.parse(std::move(reversed));
    } catch (const CLI::ParseError& e) {
      return DescribeParseError(app, e, static_cast<int>(argv.size()),
                                argv.data());
    }
    return "parsed";
  }
};

std::string Error(const std::vector<std::string>& args) {
  TestApp t;
  return t.Error(args);
}

// Issue 19, polish: CLI11's messages ("Could not convert: --keyframe =
// abc", "Run with --help for more information.") in the program's voice.
TEST(CliErrors, RegressionValuesAreSaidPlainly) {
  EXPECT_EQ(Error({"pose", "--keyframe", "abc"}),
            "--keyframe: 'abc' is not a whole number");
  EXPECT_EQ(Error({"pose", "--file", "a.bvh", "--time", "soon"}),
            "--time: 'soon' is not a number");
  EXPECT_EQ(Error({"list", "--format", "xml"}),
            "--format: 'xml' is not one of table, json, csv");
  EXPECT_EQ(Error({"pose", "-n", "0"}), "-n: must be between 1 and 1000");
  EXPECT_EQ(Error({"pose", "-n", "2x"}), "-n: '2x' is not a whole number");
  EXPECT_EQ(Error({"pose", "--window", "-1"}), "--window: must be above 0");
  EXPECT_EQ(Error({"pose", "--window", "x"}), "--window: 'x' is not a number");
  EXPECT_EQ(Error({"summary", "1", "--max", "-1"}),
            "--max: must be between 0 and 1000");
  EXPECT_EQ(Error({"pose", "--keyframe", "12", "-n", "5"}), "parsed");
}

TEST(CliErrors, RegressionStructureErrorsSayWhereHelpIs) {
  EXPECT_EQ(Error({"summary"}),
            "summary: PERF is required (kinesphere-query summary --help)");
  EXPECT_EQ(Error({"summary", "1", "--colour"}),
            "summary: unknown option '--colour' (kinesphere-query summary "
            "--help lists the options)");
  EXPECT_EQ(Error({"list", "--formt", "json"}),
            "list: unknown option '--formt' (did you mean '--format'? "
            "kinesphere-query list --help lists the options)");
  EXPECT_EQ(Error({"list", "--all"}),
            "list: unknown option '--all' (it is an option of summary; "
            "kinesphere-query list --help lists the options)");
  EXPECT_EQ(Error({"summary", "1", "2"}),
            "summary: unexpected argument '2' (kinesphere-query summary "
            "--help describes what it takes)");
  EXPECT_EQ(Error({"pose", "--time", "2"}),
            "--time needs --file too (kinesphere-query pose --help)");
  EXPECT_EQ(Error({"pose", "--file", "a.bvh", "--keyframe", "2"}),
            "give --file or --keyframe, not both (kinesphere-query pose "
            "--help)");
  EXPECT_EQ(Error({"--db"}), "--db needs a value (kinesphere-query --help)");
}

// A mistyped subcommand is named, with the nearest one.
TEST(CliErrors, RegressionAMistypedSubcommandSuggestsTheNearest) {
  EXPECT_EQ(Error({"lst"}),
            "unknown subcommand 'lst' (did you mean 'list'? one of: list, "
            "summary, pose; kinesphere-query --help describes them)");
  EXPECT_EQ(Error({"--db", "x.db", "sumary", "3"}),
            "unknown subcommand 'sumary' (did you mean 'summary'? one of: "
            "list, summary, pose; kinesphere-query --help describes them)");
  EXPECT_EQ(Error({"frobnicate"}),
            "unknown subcommand 'frobnicate' (one of: list, summary, pose; "
            "kinesphere-query --help describes them)");
  EXPECT_EQ(Error({"--db", "x.db"}),
            "which subcommand? One of: list, summary, pose "
            "(kinesphere-query --help describes them)");
}

TEST(CliErrors, HelpAndVersionAreNoErrors) {
  TestApp t;
  t.app.set_version_flag("--version", "kinesphere-query 1.0");
  const char* argv[] = {"kinesphere-query", "--version"};
  try {
    t.app.parse(2, argv);
    ADD_FAILURE() << "--version did not throw";
  } catch (const CLI::ParseError& e) {
    ::testing::internal::CaptureStdout();
    EXPECT_EQ(ReportParseError(t.app, e, 2, argv), 0);
    EXPECT_EQ(::testing::internal::GetCapturedStdout(),
              "kinesphere-query 1.0\n");
  }
}

// An option naming a file says what is there instead, as the programs'
// own errors do ("no such file or directory", not CLI11's "File does not
// exist").
TEST(CliErrors, ExistingFileSaysWhatIsThere) {
  CLI::App app{"test", "kinesphere-index"};
  std::string manifest;
  app.add_option("--metadata", manifest)->check(ExistingFile());
  auto error = [&](const std::string& path) -> std::string {
    const char* argv[] = {"kinesphere-index", "--metadata", path.c_str()};
    try {
      app.parse(3, argv);
    } catch (const CLI::ParseError& e) {
      return DescribeParseError(app, e, 3, argv);
    }
    return "parsed";
  };
  EXPECT_EQ(error("/no/such/notes.csv"),
            "--metadata: /no/such/notes.csv: no such file or directory");
  EXPECT_EQ(error("/"), "--metadata: /: is a directory, not a regular file");
  EXPECT_EQ(error("/etc/passwd"), "parsed");
}

}  // namespace
}  // namespace kinesphere::cli
