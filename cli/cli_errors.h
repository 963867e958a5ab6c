// Command-line errors in the programs' own voice, for kinesphere-index,
// kinesphere-query and kinesphere-serve (CLI11).
//
// CLI11 words its parse errors its own way ("Could not convert: --keyframe
// = abc", "The following argument was not expected: --colour", a range of
// 0.000000 to 1.797e308, then "Run with --help for more information.").
// These functions say the same in one line, prefixed with the program's
// name as the programs' other errors are:
//
//   kinesphere-query: --keyframe: 'abc' is not a whole number
//   kinesphere-query: unknown subcommand 'lst' (did you mean 'list'? ...)
//   kinesphere-query: summary: unknown option '--colour' (...)
//
// Use in a program's main:
//
//   try {
//     app.parse(argc, argv);
//   } catch (const CLI::ParseError& e) {
//     return kinesphere::cli::ReportParseError(app, e, argc, argv);
//   }
//
// and the validators below instead of CLI::PositiveNumber and the like,
// whose messages print the whole range of a double.
//
// Not thread-safe with parsing `app` (call after parse returned or threw).
#ifndef KINESPHERE_CLI_CLI_ERRORS_H_
#define KINESPHERE_CLI_CLI_ERRORS_H_

#include <CLI/CLI.hpp>
#include <string>

namespace kinesphere::cli {

// What CLI11's parse error `e` of `app` (the program's top-level app, its
// name the program's) means, in one line without the program's name:
// "--keyframe: 'abc' is not a whole number", "--format: 'xml' is not one of
// table, json, csv", "summary: PERF is required (kinesphere-query summary
// --help)", "unknown subcommand 'lst' (did you mean 'list'? one of: ...)".
// `argv` is what was parsed: it tells which word was meant as the
// subcommand when none was recognised.
std::string DescribeParseError(const CLI::App& app, const CLI::ParseError& e,
                               int argc, const char* const* argv);

// Handles a parse error of `app`: --help and --version (exit code 0) are
// printed on stdout as CLI11 prints them, and 0 returned; any other error
// is written to stderr as "program: " + DescribeParseError(...) and
// `usage_exit` returned.
int ReportParseError(CLI::App& app, const CLI::ParseError& e, int argc,
                     const char* const* argv, int usage_exit = 2);

// Validators with short messages, in place of CLI11's ranges ("Value -1
// not in range 0.000000 to 179769313486231570814527423731704356798...").
// A whole number from `min` to `max`, both included: "-n: '2x' is not a
// whole number", "-n: must be between 1 and 1000".
CLI::Validator WholeNumber(long long min, long long max);
// A finite number above 0, or with `or_zero` 0 or above: "--window: 'x'
// is not a number", "--window: must be above 0".
CLI::Validator PositiveNumber(bool or_zero = false);

// An id of the catalog (a performance's or a key-frame's): a whole
// number from 1, "--keyframe: '0' is not an id (a whole number, 1 or
// more)"; a number too large for an id is refused as such, never read as
// the largest one.
CLI::Validator Id();
// A regular file that exists (after following links): "--metadata:
// notes.csv: no such file or directory", "...: is a FIFO (named pipe), not
// a regular file".
CLI::Validator ExistingFile();

}  // namespace kinesphere::cli

#endif  // KINESPHERE_CLI_CLI_ERRORS_H_
