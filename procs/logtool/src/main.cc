// jolt-log: list, export, plot, report, replay and play LCM logs of jolt runs. See docs/procman.md.
#include <jolt/cli/arg_parser.h>
#include <jolt/config/config.h>
#include <jolt/lcmio/bus.h>
#include <jolt/lcmio/process_args.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "jolt/lcmio/channels.h"
#include "jolt/logtool/controller_process.h"
#include "jolt/logtool/export.h"
#include "jolt/logtool/log_files.h"
#include "jolt/logtool/player.h"
#include "jolt/logtool/poses.h"
#include "jolt/logtool/replay.h"
#include "jolt/logtool/report.h"
#include "jolt/logtool/verdicts.h"

namespace {

const std::string kUsage = R"(commands:
  LOG is a log file, a rotation base (BASE for BASE.00, BASE.01, ...) or a run folder.
  list   LOG                              channels, types, counts, rates
  config SCENARIO.yaml                    the scenario with its include: fragments merged
                                          (what tools/launch snapshots as config.yaml)
  export LOG CHANNEL OUT.csv              every field of every message type (numbers and
                                          names), one row per message, with the phase;
                                          a camera channel (camera_image_t): OUT is a folder of
                                          PNG frames frame_<index>_<log_utime>.png + frames.csv
  poses  LOG OUT_DIR [--frame F]          derived poses (with the run's config): ee_pose.csv
                                          (FK of the logged q: the end-effector frame, default
                                          the controller's pose-task frame) and objects.csv
                                          (OBJECT_POSE vs SIM_TRUTH, position/angle errors)
  play   LOG [--speed S] [--channel C]... [--lcm-url URL]
                                          republishes the log paced by its sim time (ROBOT_STATE
                                          / SIM_TRUTH utime), not by the wall-clock log stamps
  plot   LOG [--out DIR]                  PNGs: joint velocity/torque vs bounds, solve time,
                                          contact velocity, clearance (with the config), phases
                                          marked (default DIR: LOG's folder/plots)
  report LOG [--section NAME]...          the run report
  replay LOG (--lcm [--no-start] | --controller NAME) [--tolerance T] [--timeout-ms MS]
             [--state-channel C] [--command-channel C] [--lcm-url URL]
                                          feeds the logged states to a controller and compares
                                          its commands with the logged ones (exit 1 if differ);
                                          --lcm starts its own jolt-controller --lockstep with
                                          the run's config on a private URL:
                                          )" +
                           std::string(jolt::logtool::kReplayUrl) + R"(
                                          --no-start: one already on the bus (--lcm-url)
  bounds for report/plot: --config SCENARIO.yaml (report.bounds, sim.qd_max/tau_max or the robot
  profile's velocity/effort limits; a run folder's config.yaml is used by default), or
  --qd-max a,b,... --tau-max a,b,...; the report's verdicts: the same file's expect: section
  (docs/procman.md "Verdicts").
  Malformed events (corrupt records, undecodable messages) are skipped and counted.
  Exit status 78 on a usage or config error; report: 3 when a verdict FAILs.
)";

[[noreturn]] void usageError(const std::string& message) {
  std::cerr << "jolt-log: " << message << "\n(see jolt-log --help)\n";
  std::exit(jolt::lcmio::kExitConfigError);
}

// The replay's wait for each answer of a controller on LCM [ms] (the largest accepted: an hour),
// and the largest |difference| of a replayed command from the logged one that still matches
// (lock-step runs are bit-identical; this absorbs printing/parsing of configs only).
constexpr int kDefaultReplayTimeoutMs = 1000;
constexpr int kLargestReplayTimeoutMs = 3'600'000;
constexpr double kDefaultReplayTolerance = 1e-9;
// How long the replay's own jolt-controller may take to answer its first state (model loading,
// QP set-up; ~0.3 s for the Panda) before the replay gives up on it [ms].
constexpr int kControllerStartupMs = 20'000;

struct Args {
  std::string command;
  std::string log;
  std::vector<std::string> positional;
  std::string config;
  std::string out_dir;
  std::string qd_max;
  std::string tau_max;
  std::vector<std::string> sections;
  std::string controller;
  bool lcm = false;
  std::string lcm_url;
  double tolerance = kDefaultReplayTolerance;
  int timeout_ms = kDefaultReplayTimeoutMs;
  std::string state_channel;    // "": the config's channels: ROBOT_STATE, else ROBOT_STATE
  std::string command_channel;  // "": likewise ROBOT_COMMAND
  bool no_start = false;
  std::string frame;
  double speed = 1.0;
  std::vector<std::string> channels;
};

// Exits with the usage on --help (0) or a usage error (78).
Args parseArgs(int argc, char** argv) {
  Args args;
  jolt::cli::ArgParser parser("jolt-log",
                              "list, export, plot, report, replay and play jolt run logs");
  parser.positional("COMMAND", &args.command,
                    "list, config, export, poses, plot, report, replay, play");
  parser.positional("LOG", &args.log, "a log file, a rotation base or a run folder");
  parser.rest("ARG", &args.positional,
              "the command's own arguments (export: CHANNEL OUT.csv, poses: OUT_DIR)");
  parser.option("--config", &args.config, "FILE", "the scenario (bounds, limits)");
  parser.option("--out", &args.out_dir, "DIR", "plot: output folder");
  parser.option("--qd-max", &args.qd_max, "A,B,...", "joint velocity bounds [rad/s]");
  parser.option("--tau-max", &args.tau_max, "A,B,...", "joint torque bounds [Nm]");
  parser.repeated("--section", &args.sections, "NAME", "report: an extra section");
  parser.option("--controller", &args.controller, "NAME", "replay: an in-process controller");
  parser.flag("--lcm", &args.lcm, "replay: through a controller on LCM");
  parser.option("--lcm-url", &args.lcm_url, "URL", "LCM URL");
  parser.option("--tolerance", &args.tolerance, "T", "replay: largest |difference|",
                jolt::cli::AtLeast(0.0));
  parser.option("--timeout-ms", &args.timeout_ms, "MS", "replay: wait per answer",
                jolt::cli::Between(1, kLargestReplayTimeoutMs));
  parser.option("--state-channel", &args.state_channel, "C",
                "replay: states channel (default: the config's ROBOT_STATE)");
  parser.option("--command-channel", &args.command_channel, "C",
                "replay: commands channel (default: the config's ROBOT_COMMAND)");
  parser.flag("--no-start", &args.no_start,
              "replay --lcm: do not start a controller, use one already on the bus");
  parser.option("--frame", &args.frame, "F", "poses: the end-effector frame of the model");
  parser.option("--speed", &args.speed, "S", "play: sim seconds per wall second",
                jolt::cli::Between(jolt::logtool::PlayOptions::kMinSpeed,
                                   jolt::logtool::PlayOptions::kMaxSpeed));
  parser.repeated("--channel", &args.channels, "C", "play: only this channel");
  parser.exclusive({"--lcm", "--controller"});
  parser.epilog(kUsage);
  if (const int exit_code = parser.parseOrExitCode(argc, argv); exit_code >= 0) {
    std::exit(exit_code);
  }
  return args;
}

// --config, else a run folder's config.yaml snapshot, else "".
std::string configFile(const Args& args) {
  if (!args.config.empty()) return args.config;
  if (std::filesystem::is_directory(args.log) &&
      std::filesystem::exists(args.log + "/config.yaml")) {
    return args.log + "/config.yaml";
  }
  return "";
}

jolt::logtool::Bounds bounds(const Args& args) {
  jolt::logtool::Bounds result;
  const std::string config = configFile(args);
  if (!config.empty()) result = jolt::logtool::boundsFromConfig(config);
  if (!args.qd_max.empty()) result.qd_max = jolt::logtool::parseList("--qd-max", args.qd_max);
  if (!args.tau_max.empty()) result.tau_max = jolt::logtool::parseList("--tau-max", args.tau_max);
  return result;
}

// "jolt-log: malformed events 1 skipped (1 undecodable message: ROBOT_STATE 1)" when any was
// skipped (or a file ends in a partial record).
void printHealth(const jolt::logtool::LogHealth& health) {
  if (health.malformed() == 0 && health.truncated_files == 0) return;
  std::cout << "jolt-log: malformed events " << health.summary() << "\n";
}

// The replay's bus: a scenario's lcm.url (its controller uses it: a --lcm-url that differs is a
// usage error), else --lcm-url, else kReplayUrl when the replay starts its own controller
// (a private port) or the default bus when it looks for a running one (--no-start).
std::string replayUrl(const Args& args, const std::string& config,
                      const jolt::config::Node* scenario) {
  const std::string configured = scenario ? jolt::lcmio::lcmConfig(*scenario).url : "";
  if (!configured.empty() && !args.lcm_url.empty() && configured != args.lcm_url) {
    usageError("replay: " + config + " sets lcm.url " + configured +
               ", which its controller uses; --lcm-url " + args.lcm_url + " differs");
  }
  if (!configured.empty()) return configured;
  if (!args.lcm_url.empty()) return args.lcm_url;
  return args.no_start || !scenario ? "" : jolt::logtool::kReplayUrl;
}

// jolt-controller --config CONFIG --lockstep on `url`, or nullptr when it cannot be started
// (said in one line; a controller already on the bus may answer, or the replay says none does).
std::unique_ptr<jolt::logtool::ControllerProcess> startOwnController(const std::string& config,
                                                                     const std::string& url) {
  if (config.empty()) {
    std::cout << "replay: cannot start a controller: no --config and no RUN/config.yaml; "
                 "looking for one on the bus\n";
    return nullptr;
  }
  const std::string binary = jolt::logtool::defaultControllerBinary();
  const std::string output = (std::filesystem::temp_directory_path() /
                              ("jolt-log-replay-controller-" + std::to_string(getpid()) + ".log"))
                                 .string();
  try {
    auto own = std::make_unique<jolt::logtool::ControllerProcess>(
        jolt::logtool::ControllerProcess::Options{binary, config, url, output});
    std::cout << "replay: started " << binary << " (pid " << own->pid() << ") --config " << config
              << " --lockstep on " << url << std::endl;
    return own;
  } catch (const std::runtime_error& error) {
    std::cout << "replay: " << error.what() << "; looking for one on the bus\n";
    return nullptr;
  }
}

int run(const Args& args) {
  jolt::logtool::LogHealth health;
  if (args.command == "config") {
    // LOG is the scenario file here: printed with every include: fragment merged in.
    YAML::Emitter yaml;
    yaml << jolt::config::resolvedFile(args.log);
    std::cout << "# " << args.log << " with its include: fragments merged (jolt-log config)\n"
              << yaml.c_str() << "\n";
    return 0;
  }
  const std::vector<std::string> files = jolt::logtool::resolveLogFiles(args.log);
  if (args.command == "list") {
    jolt::logtool::Report report;
    report.add(jolt::logtool::makeChannelSection());
    report.run(files, std::cout);
    printHealth(report.health());
    return 0;
  }
  if (args.command == "export") {
    if (args.positional.size() != 2) usageError("export: give CHANNEL and OUT.csv (or OUT_DIR)");
    const jolt::logtool::ExportResult result =
        jolt::logtool::exportChannel(files, args.positional[0], args.positional[1], &health);
    if (result.type == "camera_image_t") {
      std::cout << "wrote " << result.frames << " PNG frames to " << args.positional[1]
                << " (index " << result.csv << ", " << result.rows << " rows"
                << (result.bad_frames ? ", " + std::to_string(result.bad_frames) +
                                            " images of inconsistent size or format not written"
                                      : std::string())
                << ")\n";
    } else {
      std::cout << "wrote " << result.rows << " rows to " << result.csv << "\n";
    }
    printHealth(health);
    return 0;
  }
  if (args.command == "poses") {
    if (args.positional.size() != 1) usageError("poses: give OUT_DIR");
    const std::string config = configFile(args);
    if (config.empty())
      usageError(
          "poses: the robot model comes from the run's config: give "
          "--config SCENARIO.yaml or a run folder with config.yaml");
    const jolt::logtool::PosesResult result = jolt::logtool::exportPoses(
        files, jolt::config::loadFile(config), args.positional[0], args.frame, &health);
    std::cout << "wrote " << result.states << " end-effector poses (" << result.frame << ") to "
              << result.ee_csv
              << (result.skipped_states ? " (" + std::to_string(result.skipped_states) +
                                              " states not matching the model skipped)"
                                        : std::string())
              << "\nwrote " << result.estimates << " object estimates to " << result.objects_csv
              << " (" << result.compared << " against truth, max error "
              << result.max_position_error_m << " m, " << result.max_angle_error_deg << " deg)\n";
    printHealth(health);
    return 0;
  }
  if (args.command == "play") {
    if (!args.positional.empty()) usageError("play: no arguments after LOG");
    jolt::lcmio::Bus bus(args.lcm_url);
    jolt::logtool::PlayOptions options;
    options.speed = args.speed;
    options.channels = args.channels;
    std::cout << "playing " << args.log << " on " << bus.url() << " at speed " << args.speed
              << " (sim time)" << std::endl;
    const jolt::logtool::PlayResult result = jolt::logtool::playLog(
        files, options,
        [&bus](const jolt::logtool::Event& event) {
          bus.raw().publish(event.channel, event.data, static_cast<unsigned>(event.size));
        },
        jolt::logtool::steadyPlayClock());
    std::cout << "played " << result.published << " events, "
              << (result.paced_by_log_stamps ? "log-stamp" : "sim") << " time "
              << result.sim_span_us * 1e-6 << " s in " << result.wall_us * 1e-6 << " s wall"
              << (result.sim_restarts
                      ? ", sim time restarted " + std::to_string(result.sim_restarts) + " times"
                      : std::string())
              << (result.paced_by_log_stamps ? " (no ROBOT_STATE/SIM_TRUTH: paced by log stamps)"
                                             : std::string())
              << "\n";
    printHealth(result.health);
    return 0;
  }
  if (args.command == "plot") {
    std::string out = args.out_dir;
    if (out.empty()) {
      const std::filesystem::path log(args.log);
      out = (std::filesystem::is_directory(log) ? log : log.parent_path()).string();
      out = (out.empty() ? std::string(".") : out) + "/plots";
    }
    // The scenario (its controller's obstacles) for the clearance plot.
    const std::string config = configFile(args);
    const std::optional<jolt::config::Node> scenario =
        config.empty() ? std::nullopt : std::optional(jolt::config::loadFile(config));
    const std::vector<std::string> pngs = jolt::logtool::drawPlots(
        files, bounds(args), out, &health, scenario ? &*scenario : nullptr);
    if (pngs.empty()) std::cout << "no plottable data (ROBOT_STATE, CONTROL_STATUS, SIM_TRUTH)\n";
    for (const std::string& png : pngs) std::cout << "wrote " << png << "\n";
    printHealth(health);
    return 0;
  }
  if (args.command == "report") {
    const jolt::logtool::Bounds run_bounds = bounds(args);
    const std::string config = configFile(args);
    jolt::logtool::Report report = jolt::logtool::Report::standard(run_bounds);
    for (const std::string& name : args.sections) {
      report.add(jolt::logtool::makeReportSection(name, run_bounds));
    }
    // The verdicts last: the scenario's expect: (without a config, the real-time checks only).
    std::unique_ptr<jolt::logtool::VerdictSection> verdicts = jolt::logtool::makeVerdictSection(
        config.empty() ? jolt::config::loadString("{}") : jolt::config::loadFile(config));
    const jolt::logtool::VerdictSection* judged = verdicts.get();
    report.add(std::move(verdicts));
    std::cout << "jolt run report: " << args.log << " (" << files.size() << " file"
              << (files.size() == 1 ? "" : "s") << ")\n";
    report.run(files, std::cout);
    return judged->passed() ? 0 : jolt::logtool::kExitVerdictFail;
  }
  if (args.command == "replay") {
    if (args.lcm == !args.controller.empty()) {
      usageError("replay: give exactly one of --lcm or --controller NAME");
    }
    if (args.no_start && !args.lcm) usageError("replay: --no-start goes with --lcm");
    const std::string config = configFile(args);
    const std::optional<jolt::config::Node> scenario =
        config.empty() ? std::nullopt : std::optional(jolt::config::loadFile(config));
    jolt::logtool::ReplayOptions options;
    options.state_channel = !args.state_channel.empty() ? args.state_channel
                            : scenario ? jolt::lcmio::channel(*scenario, "ROBOT_STATE")
                                       : "ROBOT_STATE";
    options.command_channel = !args.command_channel.empty() ? args.command_channel
                              : scenario ? jolt::lcmio::channel(*scenario, "ROBOT_COMMAND")
                                         : "ROBOT_COMMAND";
    options.tolerance = args.tolerance;
    // jolt-controller's other inputs, re-sent in log order between the states.
    for (const char* input : {"TASK_TARGETS", "OBJECT_POSE"}) {
      options.input_channels.push_back(scenario ? jolt::lcmio::channel(*scenario, input) : input);
    }
    std::unique_ptr<jolt::lcmio::Bus> bus;
    std::unique_ptr<jolt::logtool::ControllerProcess> own;
    std::unique_ptr<jolt::logtool::ReplayController> controller;
    if (args.lcm) {
      const std::string url = replayUrl(args, config, scenario ? &*scenario : nullptr);
      if (!args.no_start) own = startOwnController(config, url);
      bus = std::make_unique<jolt::lcmio::Bus>(url);
      auto lcm_controller = std::make_unique<jolt::logtool::LcmReplayController>(
          *bus, options.state_channel, options.command_channel,
          std::chrono::milliseconds(args.timeout_ms));
      if (own) {
        jolt::logtool::ControllerProcess* process = own.get();
        lcm_controller->expectStartup(std::chrono::milliseconds(kControllerStartupMs), [process]() {
          return process->running() ? std::string()
                                    : "no controller answers: the replay's jolt-controller " +
                                          process->exitSummary() + " before answering";
        });
      }
      controller = std::move(lcm_controller);
    } else {
      controller = jolt::logtool::makeReplayController(args.controller, args.config);
    }
    const jolt::logtool::ReplayResult result =
        jolt::logtool::replayLog(files, *controller, options);
    if (own) {
      const int status = own->stop();
      std::cout << "replay: jolt-controller stopped (status " << status << ")\n";
      std::filesystem::remove(own->outputFile());
    }
    std::cout << "replay: " << result.states << " states, " << result.compared
              << " commands compared, " << result.mismatches << " beyond tolerance "
              << args.tolerance << ", max |difference| " << result.max_abs_difference
              << (result.worst_field.empty() ? "" : " at " + result.worst_field) << ", "
              << result.not_replayed << " logged commands not reproduced, " << result.not_in_log
              << " extra; " << result.inputs << " inputs re-sent (";
    for (size_t i = 0; i < options.input_channels.size(); ++i) {
      std::cout << (i ? ", " : "") << options.input_channels[i];
    }
    std::cout << ")\n";
    for (const std::string& line : result.reports) std::cout << "  " << line << "\n";
    printHealth(result.health);
    std::cout << (result.passed() ? "replay: PASS\n" : "replay: FAIL\n");
    return result.passed() ? 0 : 1;
  }
  usageError("unknown command '" + args.command + "'");
}

// "jolt-log: <message>", unless the library's message names jolt-log already.
std::string prefixed(const std::string& message) {
  return message.rfind("jolt-log", 0) == 0 ? message : "jolt-log: " + message;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parseArgs(argc, argv);
  try {
    return run(args);
  } catch (const jolt::config::ConfigError& error) {
    std::cerr << "jolt-log: config error: " << error.what() << "\n";
    return jolt::lcmio::kExitConfigError;
  } catch (const std::invalid_argument& error) {  // a bad option value (--qd-max, --section)
    std::cerr << prefixed(error.what()) << "\n";
    return jolt::lcmio::kExitConfigError;
  } catch (const std::exception& error) {
    std::cerr << prefixed(error.what()) << "\n";
    return 1;
  }
}
