#include "jolt/lcmio/process_args.h"

#include "jolt/cli/arg_parser.h"

namespace jolt::lcmio {
namespace {

static_assert(kExitConfigError == cli::kExitUsageError, "one exit code for usage and config");

// The one declaration of the shared command line (parsing and usage both come from it).
cli::ArgParser makeParser(const std::string& program, const ProcessArgsSpec& spec,
                          ProcessArgs* args) {
  cli::ArgParser parser(program);
  parser.option("--config", &args->config_path, "FILE", "scenario config (YAML)").required();
  if (spec.modes) {
    parser.flagSetting("--lockstep", &args->mode, "lockstep", "lock-step with jolt-sim");
    parser.flagSetting("--realtime", &args->mode, "realtime", "real time (wall clock)");
    parser.flagSetting("--fast", &args->mode, "fast", "as fast as possible");
    parser.exclusive({"--lockstep", "--realtime", "--fast"});
  }
  if (spec.duration) {
    parser.option("--duration", &args->duration_s, "S", "stop after S seconds of sim time",
                  cli::AtLeast(0.0));
  }
  return parser;
}

}  // namespace

ProcessArgs parseProcessArgs(int argc, const char* const* argv, const ProcessArgsSpec& spec) {
  ProcessArgs args;
  cli::ArgParser parser = makeParser("", spec, &args);
  parser.parse(argc, argv);
  args.help = parser.helpRequested();
  return args;
}

std::string processUsage(const std::string& program, const ProcessArgsSpec& spec) {
  ProcessArgs args;
  return makeParser(program, spec, &args).usage();
}

int parseProcessArgsOrExitCode(int argc, const char* const* argv, const std::string& program,
                               const ProcessArgsSpec& spec, ProcessArgs* args) {
  *args = ProcessArgs{};
  cli::ArgParser parser = makeParser(program, spec, args);
  const int exit_code = parser.parseOrExitCode(argc, argv);
  args->help = parser.helpRequested();
  return exit_code;
}

}  // namespace jolt::lcmio
