// jolt::cli::ArgParser: the one argv parser of every executable (issue 14).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "jolt/cli/arg_parser.h"

namespace jolt::cli {
namespace {

struct LoggerLike {
  std::string config;
  std::string output = "lcmlog";
  double max_file_mb = 0;
  int port = 7667;
  bool echo = false;
  std::string mode;
  std::vector<std::string> sections;
  std::string command;
  std::string run;
  std::vector<std::string> rest;
  ArgParser parser{"jolt-x", "a test program"};

  LoggerLike() {
    parser.option("--config", &config, "FILE", "scenario").required();
    parser.option("--output", &output, "BASE", "log base name");
    parser.option("--max-file-mb", &max_file_mb, "N", "rotation size", AtLeast(0));
    parser.option("--port", &port, "P", "port", Between(1, 65535));
    parser.flag("--echo", &echo, "echo children");
    parser.flagSetting("--lockstep", &mode, "lockstep", "lock-step");
    parser.flagSetting("--realtime", &mode, "realtime", "real time");
    parser.exclusive({"--lockstep", "--realtime"});
    parser.repeated("--section", &sections, "NAME", "extra report section");
    parser.positional("COMMAND", &command, "what to do");
    parser.positional("RUN", &run, "run folder", false);
    parser.rest("ARG", &rest, "more");
  }
  void parse(const std::vector<std::string>& words) { parser.parse(words); }
};

std::string errorOf(const std::vector<std::string>& words) {
  LoggerLike program;
  try {
    program.parse(words);
  } catch (const UsageError& error) {
    return error.what();
  }
  return "";
}

TEST(ArgParser, ParsesOptionsFlagsAndPositionalsInAnyOrder) {
  LoggerLike program;
  program.parse({"report", "--config", "a.yaml", "--max-file-mb=2.5", "run1", "--echo", "--section",
                 "impacts", "--section", "phases", "--lockstep", "x", "--port", "80"});
  EXPECT_EQ(program.config, "a.yaml");
  EXPECT_DOUBLE_EQ(program.max_file_mb, 2.5);
  EXPECT_TRUE(program.echo);
  EXPECT_EQ(program.mode, "lockstep");
  EXPECT_EQ(program.sections, (std::vector<std::string>{"impacts", "phases"}));
  EXPECT_EQ(program.command, "report");
  EXPECT_EQ(program.run, "run1");
  EXPECT_EQ(program.rest, std::vector<std::string>{"x"});
  EXPECT_EQ(program.port, 80);
  EXPECT_EQ(program.output, "lcmlog") << "an absent option keeps its default";
  EXPECT_TRUE(program.parser.given("--port"));
  EXPECT_FALSE(program.parser.given("--output"));
}

TEST(ArgParser, ErrorsNameTheArgumentAndTheValue) {
  EXPECT_EQ(errorOf({"r", "--config", "a", "--bogus"}), "unknown option '--bogus'");
  EXPECT_EQ(errorOf({"r", "--config"}), "--config needs a value (FILE)");
  EXPECT_EQ(errorOf({"r"}), "--config is required");
  EXPECT_EQ(errorOf({"--config", "a"}), "missing COMMAND");
  EXPECT_EQ(errorOf({"r", "--config", "a", "--max-file-mb", "-1"}),
            "--max-file-mb: expected a number >= 0, got '-1'");
  EXPECT_EQ(errorOf({"r", "--config", "a", "--max-file-mb", "2x"}),
            "--max-file-mb: expected a number >= 0, got '2x'");
  EXPECT_EQ(errorOf({"r", "--config", "a", "--max-file-mb", "nan"}),
            "--max-file-mb: expected a number >= 0, got 'nan'");
  EXPECT_EQ(errorOf({"r", "--config", "a", "--port", "1.5"}),
            "--port: expected an integer [1, 65535], got '1.5'");
  EXPECT_EQ(errorOf({"r", "--config", "a", "--port", "70000"}),
            "--port: expected an integer [1, 65535], got '70000'");
  EXPECT_EQ(errorOf({"r", "--config", "a", "--lockstep", "--realtime"}),
            "give only one of --lockstep and --realtime");
  EXPECT_EQ(errorOf({"r", "--config", "a", "--echo=1"}), "--echo takes no value, got '--echo=1'");
}

TEST(ArgParser, HelpStopsParsingAndTheUsageListsEveryOptionWithItsDefault) {
  LoggerLike program;
  program.parse({"--help", "--bogus"});
  EXPECT_TRUE(program.parser.helpRequested());
  const std::string usage = program.parser.usage();
  EXPECT_EQ(usage.rfind("usage: jolt-x --config FILE [--output BASE]", 0), 0u) << usage;
  for (const char* text : {"--max-file-mb N", "rotation size (>= 0)", "[default: lcmlog]",
                           "--section NAME", "(repeatable)", "COMMAND", "[RUN]", "-h, --help"}) {
    EXPECT_NE(usage.find(text), std::string::npos) << text << " not in\n" << usage;
  }
}

TEST(ArgParser, DoubleDashEndsTheOptions) {
  LoggerLike program;
  program.parse({"--config", "a", "--", "-weird-name", "run"});
  EXPECT_EQ(program.command, "-weird-name");
  EXPECT_EQ(program.run, "run");
}

TEST(ArgParser, SurplusPositionalIsAnErrorWithoutRest) {
  std::string only;
  ArgParser parser("jolt-y");
  parser.positional("ONE", &only, "one");
  EXPECT_THROW(parser.parse({"a", "b"}), UsageError);
  const char* argv[] = {"jolt-y", "a", "b"};
  EXPECT_EQ(parser.parseOrExitCode(3, argv), kExitUsageError);
  const char* help[] = {"jolt-y", "-h"};
  EXPECT_EQ(parser.parseOrExitCode(2, help), 0);
}

TEST(ArgParser, DeclaringAnOptionTwiceIsAProgrammingError) {
  bool a = false;
  ArgParser parser("jolt-z");
  parser.flag("--a", &a, "a");
  EXPECT_THROW(parser.flag("--a", &a, "again"), std::logic_error);
  EXPECT_THROW(parser.exclusive({"--a", "--b"}), std::logic_error);
}

}  // namespace
}  // namespace jolt::cli
