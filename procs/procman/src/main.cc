// jolt-procman: runs a scenario's process group (sheriff + deputy of this host), or, with a
// subcommand, talks to running managers over LCM. See docs/procman.md.
#include <jolt/cli/arg_parser.h>
#include <jolt/config/config.h>
#include <jolt/lcmio/auth.h>
#include <jolt/lcmio/bus.h>
#include <jolt/lcmio/heartbeat.h>
#include <jolt/lcmio/process_args.h>

#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "jolt/procman/cli.h"
#include "jolt/procman/group_config.h"
#include "jolt/procman/process_manager.h"

namespace {

constexpr const char* kCommands = R"(commands:
  jolt-procman [run] --config FILE [--host NAME] [--run-dir DIR] [--echo]
               [--duration S] [--until-run-end] [--lcm-url URL] [--allow-remote]
      Runs the processes of FILE whose host is NAME (default: localhost). Output files go to
      DIR/output/<name>.log (default DIR: runs/<scenario>-<timestamp>). SIGINT/SIGTERM stop the
      group (a second one kills it). --until-run-end: exit when the run ends (an ends_run
      process exits, a process fails for good, an order stops the ends_run process or all),
      with its status; --duration: stop after S seconds. $JOLT_MODE (tools/launch sets it) is
      the run's mode: `realtime:` entries apply when it is "realtime". Creates the run's key
      DIR/auth.key (mode 0600) and hands it to the processes ($JOLT_AUTH_KEY_FILE): commands on
      ROBOT_COMMAND, SIM_CONTROL and PROCMAN_ORDERS must be signed with it (docs/security.md).
  Exit status 78 on a config or usage error (of the group file, or of a process: its message
  is shown and it is not restarted).
  jolt-procman status [--config FILE] [--lcm-url URL] [--wait S]
  jolt-procman start|stop|restart NAME [--host NAME] [--config FILE] [--lcm-url URL] [--timeout S]
               [--run-dir DIR | --key-file FILE]
  jolt-procman stop-all [--host NAME] [--config FILE] [--lcm-url URL] [--run-dir DIR | --key-file FILE]
      Orders are signed with DIR/auth.key, FILE, or $JOLT_AUTH_KEY_FILE (a manager run by
      'jolt-procman run' ignores unsigned orders).
)";

constexpr const char* kAuthKeyFileName = "auth.key";

std::atomic<int> g_stop_requests{0};

void onStopSignal(int) { g_stop_requests.fetch_add(1); }

struct Options {
  std::string command = "run";
  std::string target;  // process name for orders
  std::string config;
  std::string host;
  std::string run_dir;
  std::string key_file;
  std::string lcm_url;
  bool allow_remote = false;
  bool echo = false;
  bool until_run_end = false;
  double duration_s = 0.0;
  double wait_s = 1.5;
  double timeout_s = 10.0;
};

[[noreturn]] void usageError(const std::string& message) {
  std::cerr << "jolt-procman: " << message << "\n(see jolt-procman --help)\n";
  std::exit(jolt::lcmio::kExitConfigError);
}

// Receive buffer of the manager's LCM socket: it hears every channel of the group (the kernel
// delivers all multicast datagrams to each member), and a heartbeat dropped because camera
// frames filled the default ~200 KiB buffer must not count as silence.
constexpr int kReceiveBufferBytes = 4 << 20;

// Exits with the usage on --help (0) or a usage error (78).
Options parseArgs(int argc, char** argv) {
  Options options;
  std::string command;
  jolt::cli::ArgParser parser("jolt-procman",
                              "runs a scenario's process group, or orders running managers");
  parser.positional("COMMAND", &command, "run (default), status, start, stop, restart, stop-all",
                    false);
  parser.positional("PROCESS", &options.target, "the process of start, stop, restart", false);
  parser.option("--config", &options.config, "FILE", "the scenario (its `procman:` group)");
  parser.option("--host", &options.host, "NAME", "this host's name in the group");
  parser.option("--run-dir", &options.run_dir, "DIR", "the run folder");
  parser.option("--key-file", &options.key_file, "FILE", "key that signs orders");
  parser.option("--lcm-url", &options.lcm_url, "URL", "LCM URL");
  parser.flag("--allow-remote", &options.allow_remote, "allow a URL with ttl > 0");
  parser.flag("--echo", &options.echo, "echo the processes' output");
  parser.flag("--until-run-end", &options.until_run_end, "exit when the run ends");
  parser.option("--duration", &options.duration_s, "S", "stop after S seconds",
                jolt::cli::Positive());
  parser.option("--wait", &options.wait_s, "S", "status: listen this long", jolt::cli::Positive());
  parser.option("--timeout", &options.timeout_s, "S", "orders: wait this long for the answer",
                jolt::cli::Positive());
  parser.exclusive({"--run-dir", "--key-file"});
  parser.epilog(kCommands);
  if (const int exit_code = parser.parseOrExitCode(argc, argv); exit_code >= 0) {
    std::exit(exit_code);
  }
  if (!command.empty()) options.command = command;
  const std::string& name = options.command;
  const bool names_process = name == "start" || name == "stop" || name == "restart";
  if (names_process && options.target.empty()) usageError(name + ": missing process name");
  if (!names_process && name != "run" && name != "status" && name != "stop-all") {
    usageError("unknown command '" + name + "'");
  }
  if (!names_process && !options.target.empty()) {
    usageError(name + ": unexpected argument '" + options.target + "'");
  }
  return options;
}

// The build tree this executable belongs to (<build>/bin/jolt-procman), unless overridden.
std::string buildDir() {
  if (const char* env = std::getenv("JOLT_BUILD_DIR")) return env;
  std::error_code error;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::string("build") : exe.parent_path().parent_path().string();
}

std::string timestamp() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof(text), "%Y%m%d-%H%M%S", std::localtime(&now));
  return text;
}

int runGroup(const Options& options) {
  if (options.config.empty()) usageError("run: --config FILE is required");
  jolt::procman::Substitutions subs;
  subs.vars["JOLT_BUILD_DIR"] = buildDir();
  const char* source_env = std::getenv("JOLT_SOURCE_DIR");
  subs.vars["JOLT_SOURCE_DIR"] = source_env ? source_env : JOLT_PROCMAN_SOURCE_DIR;
  const std::string host = options.host.empty() ? "localhost" : options.host;
  subs.vars["HOST"] = host;
  std::string run_dir = options.run_dir;
  if (run_dir.empty()) {
    run_dir = "runs/" + std::filesystem::path(options.config).stem().string() + "-" + timestamp();
  }
  run_dir = std::filesystem::absolute(run_dir).lexically_normal().string();
  subs.vars["RUN_DIR"] = run_dir;
  jolt::procman::GroupConfig group = jolt::procman::loadGroupConfig(options.config, subs);

  // The run's key: created here, inherited by every child through the environment, and used by
  // this manager's bus to verify PROCMAN_ORDERS. A manager restarted on the same run folder
  // reuses it (the children it restarts still hold it).
  std::filesystem::create_directories(run_dir);
  const std::string key_file = run_dir + "/" + kAuthKeyFileName;
  if (!std::filesystem::exists(key_file)) jolt::lcmio::createAuthKeyFile(key_file);
  setenv(jolt::lcmio::kAuthKeyEnv, key_file.c_str(), 1);

  // Orphaned grandchildren get re-parented to us, so the manager can reap them.
  prctl(PR_SET_CHILD_SUBREAPER, 1);
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);

  const bool allow_remote = options.allow_remote || group.lcm_allow_remote;
  const std::string url = jolt::lcmio::withReceiveBuffer(
      jolt::lcmio::resolveUrl(options.lcm_url.empty() ? group.lcm_url : options.lcm_url,
                              allow_remote),
      kReceiveBufferBytes);
  if (const std::string warning = jolt::lcmio::receiveBufferWarning(url, kReceiveBufferBytes);
      !warning.empty()) {
    std::cerr << "jolt-procman: warning: " << warning << "\n";
  }
  jolt::lcmio::Bus bus(url, allow_remote);
  jolt::procman::ManagerOptions manager_options;
  manager_options.host = host;
  manager_options.output_dir = run_dir + "/output";
  manager_options.echo_output = options.echo;
  manager_options.reap_all_children = true;
  const char* mode = std::getenv("JOLT_MODE");
  if (mode != nullptr && mode[0] != '\0') manager_options.run_mode = mode;
  jolt::procman::ProcessManager manager(std::move(group), bus, manager_options);
  std::cerr << "jolt-procman: host " << host << ", " << manager.status().num_processes
            << " process(es) from " << options.config << ", output in "
            << manager_options.output_dir << ", url " << bus.url() << ", "
            << manager_options.run_mode << " run\n";
  manager.startGroup();

  const auto started = std::chrono::steady_clock::now();
  bool stopping = false;
  bool killed = false;
  int exit_code = 0;
  while (true) {
    manager.spinOnce(std::chrono::milliseconds(20));
    const int stop_requests = g_stop_requests.load();
    if (stop_requests > 0 && !stopping) {
      std::cerr << "jolt-procman: signal received\n";
      stopping = true;
      manager.stopAll();
    }
    if (stop_requests > 1 && !killed) {
      std::cerr << "jolt-procman: second signal: SIGKILL to every process\n";
      killed = true;
      manager.killAll();
    }
    if (options.until_run_end && manager.runEnded() && !stopping) {
      std::cerr << "jolt-procman: run ended: " << manager.runEndReason() << "\n";
      stopping = true;
      exit_code = manager.runExitCode();
      manager.stopAll();
    }
    if (options.duration_s > 0 && !stopping &&
        std::chrono::steady_clock::now() - started >=
            std::chrono::duration<double>(options.duration_s)) {
      std::cerr << "jolt-procman: duration of " << options.duration_s << " s reached\n";
      stopping = true;
      manager.stopAll();
    }
    if (stopping && manager.allStopped()) break;
  }
  // A last status so that watchers (and the log) see the final states.
  bus.publish(manager.group().procman_channels.status, manager.status());
  return exit_code;
}

int runClient(const Options& options) {
  jolt::procman::ProcmanChannels channels;
  std::string url = options.lcm_url;
  bool allow_remote = options.allow_remote;
  if (!options.config.empty()) {
    jolt::procman::Substitutions subs;
    subs.vars["JOLT_BUILD_DIR"] = buildDir();
    subs.vars["JOLT_SOURCE_DIR"] = JOLT_PROCMAN_SOURCE_DIR;
    subs.vars["HOST"] = options.host;
    subs.vars["RUN_DIR"] = ".";
    const jolt::procman::GroupConfig group = jolt::procman::loadGroupConfig(options.config, subs);
    channels = group.procman_channels;
    if (url.empty()) url = group.lcm_url;
    allow_remote = allow_remote || group.lcm_allow_remote;
  }
  jolt::lcmio::Bus bus(url, allow_remote);
  if (!options.key_file.empty()) {
    bus.setAuthKeyFile(options.key_file);
  } else if (!options.run_dir.empty()) {
    bus.setAuthKeyFile(options.run_dir + "/" + kAuthKeyFileName);
  }
  if (options.command == "status") {
    const auto statuses = jolt::procman::collectStatus(
        bus, channels, std::chrono::milliseconds(static_cast<int64_t>(options.wait_s * 1000)));
    if (statuses.empty()) {
      std::cerr << "jolt-procman: no process manager published on " << channels.status << " within "
                << options.wait_s << " s (url " << bus.url() << ")\n";
      return 1;
    }
    jolt::procman::printStatusTable(statuses, jolt::lcmio::wallUtime(), std::cout);
    return 0;
  }
  return jolt::procman::sendOrder(
      bus, channels, options.command, options.target, options.host,
      std::chrono::milliseconds(static_cast<int64_t>(options.timeout_s * 1000)), std::cout,
      std::cerr);
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parseArgs(argc, argv);
  try {
    return options.command == "run" ? runGroup(options) : runClient(options);
  } catch (const jolt::config::ConfigError& error) {
    std::cerr << "jolt-procman: config error: " << error.what() << "\n";
    return jolt::lcmio::kExitConfigError;
  } catch (const std::invalid_argument& error) {  // --lcm-url
    std::cerr << "jolt-procman: config error: " << error.what() << "\n";
    return jolt::lcmio::kExitConfigError;
  } catch (const std::exception& error) {
    std::cerr << "jolt-procman: error: " << error.what() << "\n";
    return 1;
  }
}
