// The process group of a scenario: the `processes:` list of a scenario YAML file.
//
//   processes:
//     - name: sim
//       command: ${JOLT_BUILD_DIR}/bin/jolt-sim
//       args: [--config, ${CONFIG}, --lockstep]
//       start_order: 1              # or depends: [logger]
//       ready: {heartbeat: sim}     # | {channel: ROBOT_STATE} | none
//       ready_timeout_s: 10
//       restart: {max: 3, backoff_initial_s: 0.5, backoff_max_s: 8}
//       stop_signal: SIGINT
//       stop_timeout_s: 5
//       heartbeat_timeout_s: 5      # silent this long: HUNG, killed, restart policy
//       realtime: {priority: 80, lock_memory: true, cpus: [1]}   # real-time runs only
//       ends_run: true
//
// See docs/procman.md for every key.
#pragma once

#include <jolt/config/archive.h>
#include <jolt/config/config.h>

#include <csignal>
#include <map>
#include <string>
#include <vector>

namespace jolt::procman {

enum class ReadyKind { kNone, kHeartbeat, kChannel };

struct ReadySpec {
  ReadyKind kind = ReadyKind::kNone;
  // Heartbeat: the `process` field to wait for. Channel: the LCM channel (logical names from
  // the `channels:` map are resolved).
  std::string name;
  // Heartbeat only: wait for STATE_READY instead of the first heartbeat of any state. Off by
  // default because a lock-step simulator may stay "starting" until the controller it waits for
  // is up, and the controller starts after it.
  bool require_ready_state = false;
};

struct RestartPolicy {
  int max_restarts = 0;  // restarts after crashes; 0 = never restart
  double backoff_initial_s = 0.5;
  double backoff_max_s = 8.0;
  void Serialize(config::Archive* a);  // `restart: {max, backoff_initial_s, backoff_max_s}`
};

// Heartbeat silence after which a heartbeating process counts as hung, unless the group
// (`procman.heartbeat_timeout_s`) or the process says otherwise: five periods of the 1 Hz
// HEARTBEAT, so that a loaded machine or one lost datagram does not kill a healthy process.
inline constexpr double kDefaultHeartbeatTimeoutS = 5.0;

// Real-time scheduling of a process in real-time runs (docs/procman.md "Real time").
struct RealtimeSpec {
  int priority = 0;         // SCHED_FIFO priority 1..99; 0 = no `realtime:` entry
  bool lock_memory = true;  // ask the process to mlockall (jolt processes, JOLT_LOCK_MEMORY)
  std::vector<int> cpus;    // CPU affinity; empty = every CPU
  bool enabled() const { return priority > 0; }
  void Serialize(config::Archive* a);  // `realtime: {priority, lock_memory, cpus}`
};

struct ProcessSpec {
  std::string name;
  std::string group;
  std::string host = "localhost";  // deputy that runs it
  std::string command;             // executable (a path, or a name looked up in PATH), substituted
  std::vector<std::string> args;
  std::map<std::string, std::string> env;
  int start_order = 0;
  std::vector<std::string> depends;  // explicit dependencies (names)
  // depends plus, if it gives start_order, every process with a lower start_order given: what
  // must be ready (or exited with 0) before it starts, and what it must be stopped before.
  std::vector<std::string> effective_depends;
  ReadySpec ready;
  double ready_timeout_s = 10.0;
  RestartPolicy restart;
  int stop_signal = SIGINT;
  double stop_timeout_s = 5.0;
  // The `process` field of its heartbeats: ready.heartbeat's name, else the process name
  // (heartbeats carrying the child's pid count too).
  std::string heartbeat_name;
  // Silent (no heartbeat, or stopped by a signal) this long once it has heartbeated: HUNG.
  // 0 = no heartbeat supervision.
  double heartbeat_timeout_s = kDefaultHeartbeatTimeoutS;
  RealtimeSpec realtime;
  bool ends_run = false;
  bool autostart = true;

  // "command arg1 arg2" for status displays.
  std::string commandLine() const;
  // The keys of one `processes:` entry as written (before ${VAR} substitution; `ready` is read
  // apart, it is a word or a map). Defaults: the member initialisers above.
  void Serialize(config::Archive* a);
};

// The group-wide `procman:` section: defaults of the process entries.
struct ProcmanSection {
  double heartbeat_timeout_s = kDefaultHeartbeatTimeoutS;
  void Serialize(config::Archive* a);
};

// Channel names the process manager uses, after the `channels:` map.
struct ProcmanChannels {
  std::string status = "PROCMAN_STATUS";
  std::string orders = "PROCMAN_ORDERS";
  std::string output = "PROCMAN_OUTPUT";
  std::string heartbeat = "HEARTBEAT";
};

struct GroupConfig {
  std::string source;             // file the group came from
  std::string scenario_name;      // scenario.name, or the file's base name
  std::string lcm_url;            // lcm.url, "" if absent
  bool lcm_allow_remote = false;  // lcm.allow_remote: a ttl > 0 URL is intended (multi-host)
  std::map<std::string, std::string> channels;  // the `channels:` map, logical -> actual
  ProcmanChannels procman_channels;
  std::vector<ProcessSpec> processes;  // sorted so that dependencies come first

  const ProcessSpec* find(const std::string& name) const;
  // `logical` through the channels map, unchanged if it is not a logical name.
  std::string channel(const std::string& logical) const;
};

// Variables that ${NAME} may reference in command, args and env values. Supported by
// loadGroupConfig: CONFIG (absolute path of the scenario file), CONFIG_DIR, SCENARIO,
// JOLT_BUILD_DIR, JOLT_SOURCE_DIR, RUN_DIR, HOST, NAME (the process's own name); with
// `use_environment`, any environment variable too. ${VAR:-default} gives `default` when VAR is
// unset or empty. Anything else is an error naming the key.
struct Substitutions {
  std::map<std::string, std::string> vars;
  bool use_environment = true;
};

// Replaces every ${VAR} in `text`. `where` names the key in errors.
std::string substitute(const std::string& text, const Substitutions& subs,
                       const config::Node& where);

// Signal name ("SIGINT", "INT", "TERM", ...) or number to a signal number; -1 if unknown.
int parseSignal(const std::string& text);
std::string signalName(int signal_number);

// Parses and validates the group in `root` (the whole scenario file).
GroupConfig parseGroupConfig(const config::Node& root, const Substitutions& subs);
// Loads `file`, adding CONFIG, CONFIG_DIR and SCENARIO to `subs`.
GroupConfig loadGroupConfig(const std::string& file, Substitutions subs);

}  // namespace jolt::procman
