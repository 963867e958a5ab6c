#include "cli/cli_errors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <optional>
#include <set>
#include <string_view>
#include <vector>

#include "util/file_io.h"
#include "util/nearest_name.h"
#include "util/text_util.h"

namespace kinesphere::cli {
namespace {

using internal::NearestName;

bool StartsWith(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

// The subcommand being parsed when `e` was thrown (the deepest one seen),
// or `app` itself.
const CLI::App* Current(const CLI::App& app) {
  const CLI::App* at = &app;
  for (;;) {
    const std::vector<CLI::App*> subs = at->get_subcommands();
    if (subs.empty()) return at;
    at = subs.back();
  }
}

// "kinesphere-query summary" for the help hint.
std::string CommandLine(const CLI::App* at) {
  std::string out;
  for (; at != nullptr; at = at->get_parent())
    out = at->get_name() + (out.empty() ? "" : " ") + out;
  return out;
}

std::string HelpHint(const CLI::App* at) { return CommandLine(at) + " --help"; }

// The option `name` ("--keyframe", "-n", "PERF") of `at` or its parents.
const CLI::Option* FindOption(const CLI::App* at, const std::string& name) {
  for (; at != nullptr; at = at->get_parent())
    if (const CLI::Option* o = at->get_option_no_throw(name)) return o;
  return nullptr;
}

// The names of `at`'s options as typed ("--format", "-n").
std::vector<std::string> OptionNames(const CLI::App* at) {
  std::vector<std::string> out;
  for (const CLI::Option* o : at->get_options()) {
    for (const std::string& l : o->get_lnames()) out.push_back("--" + l);
    for (const std::string& s : o->get_snames()) out.push_back("-" + s);
  }
  return out;
}

std::vector<std::string> SubcommandNames(const CLI::App& app) {
  std::vector<std::string> out;
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (sub->get_name().empty()) continue;
    out.push_back(sub->get_name());
  }
  return out;
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string Quoted(std::string_view s) {
  return "'" + internal::EscapeControl(s) + "'";
}

// The first word of argv that is neither an option nor the value of one of
// `app`'s own options: what was meant as the subcommand, or "".
std::string FirstWord(const CLI::App& app, int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") return i + 1 < argc ? argv[i + 1] : "";
    if (a.empty() || a[0] != '-' || a == "-") return a;
    if (a.find('=') != std::string::npos) continue;  // --db=x
    const CLI::Option* o = app.get_option_no_throw(a);
    if (o != nullptr && o->get_expected_min() > 0) ++i;  // its value
  }
  return "";
}

// "0.000000" -> "0", "1.500000" -> "1.5".
std::string Trimmed(std::string number) {
  if (number.find('.') == std::string::npos) return number;
  while (!number.empty() && number.back() == '0') number.pop_back();
  if (!number.empty() && number.back() == '.') number.pop_back();
  return number;
}

// A ValidationError's message after "NAME: ", said plainly.
std::string Validation(const std::string& name, std::string msg) {
  // CLI::IsMember: "xml not in {table,json,csv}".
  const std::size_t not_in = msg.find(" not in {");
  if (not_in != std::string::npos && msg.back() == '}') {
    std::string members = msg.substr(not_in + 9, msg.size() - (not_in + 9) - 1);
    std::string shown;
    for (char c : members)
      shown += c == ',' ? std::string(", ") : std::string(1, c);
    return name + ": " + Quoted(msg.substr(0, not_in)) + " is not one of " +
           shown;
  }
  // CLI::Range: "Value x not in range 0.000000 to 1797...000.000000".
  if (StartsWith(msg, "Value ")) {
    const std::size_t range = msg.find(" not in range ");
    const std::size_t to =
        msg.find(" to ", range == std::string::npos ? 0 : range);
    if (range != std::string::npos && to != std::string::npos) {
      const std::string value = msg.substr(6, range - 6);
      const std::string lo = Trimmed(msg.substr(range + 14, to - range - 14));
      const std::string hi_text = msg.substr(to + 4);
      const double hi = std::atof(hi_text.c_str());
      return name + ": " + Quoted(value) +
             (hi > 1e300
                  ? " must be a number of at least " + lo
                  : " must be a number from " + lo + " to " + Trimmed(hi_text));
    }
  }
  return name + ": " + msg;
}

// A ConversionError ("Could not convert: NAME = V" or "The value V is not
// an allowed value for NAME"), said plainly.
std::string Conversion(const CLI::App* at, const std::string& msg) {
  std::string name, value;
  if (StartsWith(msg, "Could not convert: ")) {
    const std::size_t eq = msg.find(" = ");
    if (eq != std::string::npos) {
      name = msg.substr(19, eq - 19);
      value = msg.substr(eq + 3);
    }
  } else if (StartsWith(msg, "The value ")) {
    const std::size_t for_at = msg.rfind(" is not an allowed value for ");
    if (for_at != std::string::npos) {
      value = msg.substr(10, for_at - 10);
      name = msg.substr(for_at + 29);
    }
  }
  if (name.empty()) return msg;
  const CLI::Option* o = FindOption(at, name);
  const std::string type = o ? o->get_type_name() : std::string();
  std::string what = "is not a valid value";
  if (StartsWith(type, "INT") || StartsWith(type, "UINT"))
    what = "is not a whole number";
  else if (StartsWith(type, "FLOAT"))
    what = "is not a number";
  return name + ": " + Quoted(value) + " " + what;
}

std::string Unexpected(const CLI::App& app, const CLI::App* at,
                       const std::string& msg) {
  // "The following arguments were not expected: json --formt": CLI11
  // lists them last first. The first option among them is the one to name
  // (its values follow it), else the first word.
  const std::size_t colon = msg.find(": ");
  const std::string args =
      colon == std::string::npos ? msg : msg.substr(colon + 2);
  std::vector<std::string> words;
  for (std::size_t i = 0; i <= args.size();) {
    std::size_t sp = args.find(' ', i);
    if (sp == std::string::npos) sp = args.size();
    if (sp > i) words.push_back(args.substr(i, sp - i));
    i = sp + 1;
  }
  std::reverse(words.begin(), words.end());
  std::string first = words.empty() ? std::string() : words.front();
  for (const std::string& w : words)
    if (w.size() > 1 && w[0] == '-') {
      first = w;
      break;
    }
  const std::string where = at == &app ? std::string() : at->get_name() + ": ";
  if (first.empty() || first[0] != '-' || first == "-")
    return where + "unexpected argument " + Quoted(first) + " (" +
           HelpHint(at) + " describes what it takes)";
  const std::string option = first.substr(0, first.find('='));
  std::string out = where + "unknown option " + Quoted(option);
  std::string hint;
  const std::string near = NearestName(option, OptionNames(at));
  if (!near.empty()) hint = "did you mean " + Quoted(near) + "? ";
  // An option of another subcommand.
  if (near.empty() && at->get_parent() != nullptr) {
    std::vector<std::string> owners;
    for (const CLI::App* sub : app.get_subcommands({}))
      if (sub != at && sub->get_option_no_throw(option) != nullptr)
        owners.push_back(sub->get_name());
    if (!owners.empty()) hint = "it is an option of " + Join(owners) + "; ";
  }
  return out + " (" + hint + HelpHint(at) + " lists the options)";
}

}  // namespace

std::string DescribeParseError(const CLI::App& app, const CLI::ParseError& e,
                               int argc, const char* const* argv) {
  const CLI::App* at = Current(app);
  const std::string msg = e.what();
  const std::vector<std::string> subs = SubcommandNames(app);
  // A word where a subcommand should be that is none.
  if (!subs.empty() && at == &app) {
    const std::string word = FirstWord(app, argc, argv);
    if (!word.empty() &&
        std::find(subs.begin(), subs.end(), word) == subs.end()) {
      const std::string near = NearestName(word, subs);
      return "unknown subcommand " + Quoted(word) + " (" +
             (near.empty() ? "" : "did you mean " + Quoted(near) + "? ") +
             "one of: " + Join(subs) + "; " + HelpHint(&app) +
             " describes them)";
    }
    if (word.empty() && msg.find("subcommand") != std::string::npos)
      return "which subcommand? One of: " + Join(subs) + " (" + HelpHint(&app) +
             " describes them)";
  }
  const std::string where = at == &app ? std::string() : at->get_name() + ": ";
  if (dynamic_cast<const CLI::ConversionError*>(&e)) return Conversion(at, msg);
  if (dynamic_cast<const CLI::ValidationError*>(&e)) {
    const std::size_t colon = msg.find(": ");
    if (colon != std::string::npos)
      return Validation(msg.substr(0, colon), msg.substr(colon + 2));
    return msg;
  }
  if (dynamic_cast<const CLI::ExtrasError*>(&e))
    return Unexpected(app, at, msg);
  if (dynamic_cast<const CLI::RequiredError*>(&e)) {
    const std::size_t is = msg.rfind(" is required");
    if (is != std::string::npos && is + 12 == msg.size())
      return where + msg.substr(0, is) + " is required (" + HelpHint(at) + ")";
    return where + msg + " (" + HelpHint(at) + ")";
  }
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e)) {
    // "--db: 1 required TEXT missing"
    const std::size_t colon = msg.find(": ");
    if (colon != std::string::npos &&
        msg.find(" required ", colon) != std::string::npos && msg.size() >= 8 &&
        msg.compare(msg.size() - 8, 8, " missing") == 0)
      return msg.substr(0, colon) + " needs a value (" + HelpHint(at) + ")";
    return where + msg + " (" + HelpHint(at) + ")";
  }
  if (dynamic_cast<const CLI::RequiresError*>(&e)) {
    const std::size_t r = msg.find(" requires ");
    if (r != std::string::npos)
      return msg.substr(0, r) + " needs " + msg.substr(r + 10) + " too (" +
             HelpHint(at) + ")";
  }
  if (dynamic_cast<const CLI::ExcludesError*>(&e)) {
    const std::size_t x = msg.find(" excludes ");
    if (x != std::string::npos)
      return "give " + msg.substr(0, x) + " or " + msg.substr(x + 10) +
             ", not both (" + HelpHint(at) + ")";
  }
  return where + msg;
}

int ReportParseError(CLI::App& app, const CLI::ParseError& e, int argc,
                     const char* const* argv, int usage_exit) {
  if (e.get_exit_code() == 0) {
    // --help, --version: CLI11 prints them (on stdout).
    return app.exit(e) == 0 ? 0 : usage_exit;
  }
  std::cout.flush();
  std::fprintf(stderr, "%s: %s\n", app.get_name().c_str(),
               DescribeParseError(app, e, argc, argv).c_str());
  return usage_exit;
}

CLI::Validator WholeNumber(long long min, long long max) {
  return CLI::Validator(
      [min, max](std::string& v) -> std::string {
        const std::optional<long> n = internal::ParseInteger(v);
        if (!n)
          return "'" + internal::EscapeControl(v) + "' is not a whole number";
        if (*n < min || *n > max)
          return "must be between " + std::to_string(min) + " and " +
                 std::to_string(max);
        return "";
      },
      std::to_string(min) + "-" + std::to_string(max));
}

CLI::Validator PositiveNumber(bool or_zero) {
  return CLI::Validator(
      [or_zero](std::string& v) -> std::string {
        const std::optional<double> x = internal::ParseNumber(v);
        if (!x) return "'" + internal::EscapeControl(v) + "' is not a number";
        if (or_zero ? *x < 0 : *x <= 0)
          return or_zero ? "must be 0 or more" : "must be above 0";
        return "";
      },
      or_zero ? "NUMBER >= 0" : "NUMBER > 0");
}

CLI::Validator Id() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        const std::optional<long> n = internal::ParseInteger(v);
        if (!n || *n < 1)
          return "'" + internal::EscapeControl(v) +
                 "' is not an id (a whole number, 1 or more)";
        return "";
      },
      "ID");
}

CLI::Validator ExistingFile() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        Status kind = internal::CheckRegularFile(v);
        return kind.ok() ? std::string() : kind.message();
      },
      "FILE");
}

}  // namespace kinesphere::cli
