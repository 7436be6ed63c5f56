// One command-line parser for every jolt executable (issue 14). A program declares each option
// once, with its value type, range and help; parsing and the usage text come from that one
// declaration, so the usage cannot drift from what is accepted.
//
//   std::string output;
//   double max_file_mb = 0;
//   cli::ArgParser parser("jolt-logger", "records LCM channels into event log files");
//   parser.option("--output", &output, "BASE", "log file base name");
//   parser.option("--max-file-mb", &max_file_mb, "N", "rotate after N MiB", cli::AtLeast(0));
//   if (const int exit = parser.parseOrExitCode(argc, argv); exit >= 0) return exit;
//
// Grammar: options (`--name VALUE`, `--name=VALUE`, flags `--name`) and positionals in any
// order; `--` ends the options; `-h` / `--help` prints the usage. A value is never taken from
// the next word when that word is missing. Targets keep their value when the argument is absent
// (their initial value is the default and is printed in the usage).
//
// Errors (UsageError, a std::invalid_argument) name the argument and the value: an unknown
// option, a missing value, a number that does not parse or is out of range, two options of one
// exclusive group, a missing required option or positional, a surplus positional.
#pragma once

#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace jolt::cli {

// Exit status on a usage error: EX_CONFIG of sysexits.h, the same as a configuration error
// (jolt::lcmio::kExitConfigError): jolt-procman does not restart a process that exits with it.
inline constexpr int kExitUsageError = 78;

class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Closed interval for numeric options; the bounds are part of the error message.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;  // (min, max]
};
inline Range AtLeast(double min) { return {min}; }
inline Range Positive() { return {0.0, std::numeric_limits<double>::infinity(), true}; }
inline Range Between(double min, double max) { return {min, max}; }

class ArgParser {
 public:
  explicit ArgParser(std::string program, std::string summary = "");

  // `--name`: sets *value to true.
  ArgParser& flag(const std::string& name, bool* value, const std::string& help);
  // `--name`: sets *target to `setting` (e.g. --lockstep sets mode = "lockstep"); put the flags
  // of one target in an exclusive() group when only one may be given.
  ArgParser& flagSetting(const std::string& name, std::string* target, const std::string& setting,
                         const std::string& help);
  ArgParser& option(const std::string& name, std::string* value, const std::string& metavar,
                    const std::string& help);
  ArgParser& option(const std::string& name, double* value, const std::string& metavar,
                    const std::string& help, Range range = {});
  ArgParser& option(const std::string& name, int* value, const std::string& metavar,
                    const std::string& help, Range range = {});
  // May be given several times; each value is appended.
  ArgParser& repeated(const std::string& name, std::vector<std::string>* values,
                      const std::string& metavar, const std::string& help);
  // Positionals are filled in declaration order.
  ArgParser& positional(const std::string& metavar, std::string* value, const std::string& help,
                        bool required = true);
  // Every positional after the declared ones (without it, a surplus positional is an error).
  ArgParser& rest(const std::string& metavar, std::vector<std::string>* values,
                  const std::string& help);
  // The last declared option must be given.
  ArgParser& required();
  // At most one of these options may be given.
  ArgParser& exclusive(std::vector<std::string> names);
  // Text after the option list in the usage (commands, environment, exit codes).
  ArgParser& epilog(std::string text);

  // Throws UsageError. After a `-h`/`--help` it stops and helpRequested() is true.
  void parse(int argc, const char* const* argv);
  void parse(const std::vector<std::string>& words);
  bool helpRequested() const { return help_requested_; }
  // Whether `name` (an option) was on the command line.
  bool given(const std::string& name) const;

  std::string usage() const;

  // What every main does: parses; on a usage error prints "<program>: <why>" and the usage to
  // stderr and returns kExitUsageError; on --help prints the usage to stdout and returns 0;
  // otherwise returns -1 (go on).
  int parseOrExitCode(int argc, const char* const* argv);

 private:
  struct Option {
    std::string name;
    std::string metavar;  // "" for flags
    std::string help;
    std::string default_text;
    bool required = false;
    bool given = false;
    std::function<void(const std::string&)> apply;
  };
  struct Positional {
    std::string metavar;
    std::string help;
    bool required = true;
    std::string* value = nullptr;
  };
  ArgParser& add(Option option);
  Option* find(const std::string& name);
  void checkAfterParse() const;

  std::string program_;
  std::string summary_;
  std::string epilog_;
  std::vector<Option> options_;
  std::vector<Positional> positionals_;
  std::vector<std::vector<std::string>> exclusive_groups_;
  std::string rest_metavar_;
  std::string rest_help_;
  std::vector<std::string>* rest_ = nullptr;
  size_t positionals_filled_ = 0;
  bool help_requested_ = false;
};

}  // namespace jolt::cli
