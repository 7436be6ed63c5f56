#include "jolt/procman/group_config.h"

#include <jolt/config/yaml_archive.h>
#include <jolt/lcmio/bus.h>
#include <jolt/lcmio/channels.h>

#include <algorithm>
#include <cctype>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>

namespace jolt::procman {
namespace {

struct SignalEntry {
  const char* name;
  int number;
};
constexpr SignalEntry kSignals[] = {
    {"SIGINT", SIGINT},   {"SIGTERM", SIGTERM}, {"SIGKILL", SIGKILL}, {"SIGHUP", SIGHUP},
    {"SIGQUIT", SIGQUIT}, {"SIGUSR1", SIGUSR1}, {"SIGUSR2", SIGUSR2}, {"SIGABRT", SIGABRT}};

// `ready: {heartbeat: NAME, state: any|ready}` or `{channel: NAME}` as written.
struct ReadyEntry {
  std::optional<std::string> heartbeat;  // "": the process's own name
  std::optional<std::string> channel;
  std::optional<std::string> state;
  void Serialize(config::Archive* a) {
    a->Visit("heartbeat", &heartbeat);
    a->Visit("channel", &channel, config::NonEmpty());
    a->Visit("state", &state, config::OneOf({"any", "ready"}));
  }
};

ReadySpec parseReady(const config::Node& node, const GroupConfig& group, const std::string& name) {
  ReadySpec ready;
  if (!node.isDefined()) return ready;
  if (!node.isMap()) {
    const std::string text = node.as<std::string>();
    if (text == "none") return ready;
    node.fail("expected 'none', {heartbeat: NAME} or {channel: NAME}, got '" + text + "'");
  }
  const ReadyEntry entry = config::load<ReadyEntry>(node);
  if (entry.heartbeat.has_value() == entry.channel.has_value()) {
    node.fail("give exactly one of 'heartbeat' or 'channel'");
  }
  if (entry.heartbeat) {
    ready.kind = ReadyKind::kHeartbeat;
    ready.name = entry.heartbeat->empty() ? name : *entry.heartbeat;
    ready.require_ready_state = entry.state.value_or("any") == "ready";
  } else {
    if (entry.state) node.fail("'state' applies to heartbeat readiness only");
    ready.kind = ReadyKind::kChannel;
    ready.name = group.channel(*entry.channel);
  }
  return ready;
}

constexpr int kMaxFifoPriority = 99;  // sched_get_priority_max(SCHED_FIFO) on Linux
constexpr int kMaxCpuIndex = 1023;    // CPU_SETSIZE - 1
constexpr int kMaxStartOrder = 1000;
constexpr int kMaxRestarts = 1'000'000;
constexpr double kMaxSeconds = 3600;  // any timeout or backoff longer is a typo
constexpr double kMinReadyTimeoutS = 0.01;

// ${VAR} in command, args and env values (`node` is the process entry, for errors).
void substituteAll(ProcessSpec* spec, const Substitutions& subs, const config::Node& node) {
  spec->command = substitute(spec->command, subs, node["command"]);
  if (spec->command.empty()) node["command"].fail("empty command");
  for (size_t a = 0; a < spec->args.size(); ++a) {
    spec->args[a] = substitute(spec->args[a], subs, node["args"][a]);
  }
  for (auto& [key, value] : spec->env) value = substitute(value, subs, node["env"][key]);
}

// One `processes:` entry: typed keys, then the parts that depend on other keys.
ProcessSpec parseProcess(const config::Node& node, const GroupConfig& group,
                         const ProcmanSection& defaults, const Substitutions& base_subs) {
  if (!node.isMap()) node.fail("expected a map describing one process");
  ProcessSpec spec;
  spec.heartbeat_timeout_s = defaults.heartbeat_timeout_s;
  config::load(node, &spec, {}, {"ready"});
  if (spec.name.find_first_of(" /\t") != std::string::npos) {
    node["name"].fail("expected a name without spaces or '/', got '" + spec.name + "'");
  }
  Substitutions subs = base_subs;
  subs.vars["NAME"] = spec.name;
  substituteAll(&spec, subs, node);
  spec.ready = parseReady(node["ready"], group, spec.name);
  if (spec.heartbeat_name.empty()) {
    spec.heartbeat_name = spec.ready.kind == ReadyKind::kHeartbeat ? spec.ready.name : spec.name;
  }
  return spec;
}

// Orders processes so that every process comes after its effective dependencies; throws on
// cycles, naming them.
void sortByDependencies(GroupConfig& group, const config::Node& list) {
  std::map<std::string, const ProcessSpec*> by_name;
  for (const ProcessSpec& spec : group.processes) by_name[spec.name] = &spec;
  std::vector<ProcessSpec> sorted;
  std::map<std::string, int> mark;  // 1 = visiting, 2 = done
  std::vector<std::string> stack;
  std::function<void(const ProcessSpec&)> visit = [&](const ProcessSpec& spec) {
    if (mark[spec.name] == 2) return;
    if (mark[spec.name] == 1) {
      std::string cycle;
      for (const std::string& n : stack) cycle += n + " -> ";
      list.fail("dependency cycle: " + cycle + spec.name +
                " (start_order makes a process depend on every process with a lower start_order)");
    }
    mark[spec.name] = 1;
    stack.push_back(spec.name);
    for (const std::string& dep : spec.effective_depends) visit(*by_name.at(dep));
    stack.pop_back();
    mark[spec.name] = 2;
    sorted.push_back(spec);
  };
  // Visit in (start_order, file order) so independent processes keep a predictable order.
  std::vector<const ProcessSpec*> roots;
  for (const ProcessSpec& spec : group.processes) roots.push_back(&spec);
  std::stable_sort(roots.begin(), roots.end(), [](const ProcessSpec* a, const ProcessSpec* b) {
    return a->start_order < b->start_order;
  });
  for (const ProcessSpec* spec : roots) visit(*spec);
  group.processes = std::move(sorted);
}

}  // namespace

std::string ProcessSpec::commandLine() const {
  std::string line = command;
  for (const std::string& arg : args) line += " " + arg;
  return line;
}

void RestartPolicy::Serialize(config::Archive* a) {
  a->Visit("max", &max_restarts, config::Range(0, kMaxRestarts));
  a->Visit("backoff_initial_s", &backoff_initial_s, config::Range(0, kMaxSeconds));
  a->Visit("backoff_max_s", &backoff_max_s, config::Range(0, kMaxSeconds));
  if (backoff_max_s < backoff_initial_s) {
    a->fail("backoff_max_s",
            "must be >= backoff_initial_s (" + std::to_string(backoff_initial_s) + ")");
  }
}

void RealtimeSpec::Serialize(config::Archive* a) {
  a->Visit("priority", &priority, config::Range(1, kMaxFifoPriority).required());
  a->Visit("lock_memory", &lock_memory);
  // Leave `cpus` out for every CPU: an empty list is a mistake, not a setting.
  a->Visit("cpus", &cpus, config::Range(0, kMaxCpuIndex).nonEmpty());
}

void ProcessSpec::Serialize(config::Archive* a) {
  a->Visit("name", &name, config::Required().nonEmpty());
  a->Visit("command", &command, config::Required().nonEmpty());
  a->Visit("args", &args);
  a->Visit("env", &env);
  a->Visit("group", &group);
  a->Visit("host", &host, config::NonEmpty());
  a->Visit("start_order", &start_order, config::Range(-kMaxStartOrder, kMaxStartOrder));
  a->Visit("depends", &depends);
  a->Visit("ready_timeout_s", &ready_timeout_s, config::Range(kMinReadyTimeoutS, kMaxSeconds));
  a->Visit("restart", &restart);
  std::string signal = signalName(stop_signal);
  a->Visit("stop_signal", &signal, config::NonEmpty());
  stop_signal = parseSignal(signal);
  if (stop_signal <= 0) {
    a->fail("stop_signal",
            "unknown signal '" + signal +
                "' (use SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, ... or a number)");
  }
  a->Visit("stop_timeout_s", &stop_timeout_s, config::Range(0, kMaxSeconds));
  a->Visit("heartbeat_name", &heartbeat_name, config::NonEmpty());
  a->Visit("heartbeat_timeout_s", &heartbeat_timeout_s, config::Range(0, kMaxSeconds));
  if (a->present("realtime")) a->Visit("realtime", &realtime);
  a->Visit("ends_run", &ends_run);
  a->Visit("autostart", &autostart);
}

void ProcmanSection::Serialize(config::Archive* a) {
  a->Visit("heartbeat_timeout_s", &heartbeat_timeout_s, config::Range(0, kMaxSeconds));
}

const ProcessSpec* GroupConfig::find(const std::string& name) const {
  for (const ProcessSpec& spec : processes) {
    if (spec.name == name) return &spec;
  }
  return nullptr;
}

std::string GroupConfig::channel(const std::string& logical) const {
  const auto it = channels.find(logical);
  return it == channels.end() ? logical : it->second;
}

std::string substitute(const std::string& text, const Substitutions& subs,
                       const config::Node& where) {
  std::string out;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t start = text.find("${", pos);
    if (start == std::string::npos) {
      out += text.substr(pos);
      break;
    }
    out += text.substr(pos, start - pos);
    const size_t end = text.find('}', start);
    if (end == std::string::npos) where.fail("unterminated '${' in '" + text + "'");
    std::string var = text.substr(start + 2, end - start - 2);
    // ${VAR:-default}, as in the shell: the default when VAR is unset or empty.
    std::optional<std::string> fallback;
    if (const size_t dash = var.find(":-"); dash != std::string::npos) {
      fallback = var.substr(dash + 2);
      var = var.substr(0, dash);
    }
    const auto it = subs.vars.find(var);
    const char* env = subs.use_environment ? std::getenv(var.c_str()) : nullptr;
    if (it != subs.vars.end() && !(fallback && it->second.empty())) {
      out += it->second;
    } else if (env && !(fallback && *env == '\0')) {
      out += env;
    } else if (fallback) {
      out += *fallback;
    } else {
      std::string known;
      for (const auto& [name, value] : subs.vars) known += (known.empty() ? "" : ", ") + name;
      where.fail("unknown variable '${" + var + "}' in '" + text + "' (known: " + known +
                 (subs.use_environment ? ", or any environment variable)" : ")"));
    }
    pos = end + 1;
  }
  return out;
}

int parseSignal(const std::string& text) {
  if (!text.empty() && std::all_of(text.begin(), text.end(), ::isdigit)) {
    const int number = std::atoi(text.c_str());
    return number > 0 && number < NSIG ? number : -1;
  }
  std::string upper;
  for (char c : text) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (upper.rfind("SIG", 0) != 0) upper = "SIG" + upper;
  for (const SignalEntry& entry : kSignals) {
    if (upper == entry.name) return entry.number;
  }
  return -1;
}

std::string signalName(int signal_number) {
  for (const SignalEntry& entry : kSignals) {
    if (entry.number == signal_number) return entry.name;
  }
  // Signals a child may die or stop by but that are no stop_signal (SIGSEGV, SIGSTOP, ...).
  if (const char* abbreviation = sigabbrev_np(signal_number)) {
    return std::string("SIG") + abbreviation;
  }
  return "signal " + std::to_string(signal_number);
}

GroupConfig parseGroupConfig(const config::Node& root, const Substitutions& base_subs) {
  GroupConfig group;
  group.source = root.source();
  group.scenario_name = std::filesystem::path(root.source()).stem().string();
  if (root["scenario"].isDefined()) {
    group.scenario_name = root["scenario"].get<std::string>("name", group.scenario_name);
  }
  const lcmio::LcmConfig lcm = lcmio::lcmConfig(root);
  group.lcm_url = lcm.url;
  group.lcm_allow_remote = lcm.allow_remote;
  if (!group.lcm_url.empty()) lcmio::urlFromConfig(root);  // throws naming lcm.url
  const ProcmanSection defaults = config::load<ProcmanSection>(root["procman"]);
  // The `channels:` map (logical -> actual), read like every other section; the rest of the
  // file belongs to the processes, so no unknown-key check at the top level here.
  config::YamlReader(root, {}).Visit("channels", &group.channels, config::NonEmpty());
  group.procman_channels.status = group.channel("PROCMAN_STATUS");
  group.procman_channels.orders = group.channel("PROCMAN_ORDERS");
  group.procman_channels.output = group.channel("PROCMAN_OUTPUT");
  group.procman_channels.heartbeat = group.channel("HEARTBEAT");

  const config::Node list = root["processes"];
  if (!list.isDefined()) root.fail("missing required key 'processes'");
  if (!list.isSequence()) list.fail("expected a list of processes");
  if (list.size() == 0) list.fail("empty list: a group needs at least one process");
  std::set<std::string> names;
  for (size_t i = 0; i < list.size(); ++i) {
    ProcessSpec spec = parseProcess(list[i], group, defaults, base_subs);
    if (!names.insert(spec.name).second) {
      list[i]["name"].fail("duplicate process name '" + spec.name + "'");
    }
    group.processes.push_back(std::move(spec));
  }

  // Dependencies: explicit ones must exist; lower start_order adds implicit ones.
  for (size_t i = 0; i < group.processes.size(); ++i) {
    ProcessSpec& spec = group.processes[i];
    for (const std::string& dep : spec.depends) {
      if (!names.count(dep)) {
        list[i]["depends"].fail("unknown process '" + dep + "'");
      }
      if (dep == spec.name) list[i]["depends"].fail("a process cannot depend on itself");
    }
    std::set<std::string> effective(spec.depends.begin(), spec.depends.end());
    // Only between processes that both give start_order: one that orders itself with
    // `depends` alone must not become a dependency of every higher start_order.
    const bool ordered = list[i].has("start_order");
    for (size_t j = 0; j < group.processes.size(); ++j) {
      const ProcessSpec& other = group.processes[j];
      if (ordered && list[j].has("start_order") && other.start_order < spec.start_order) {
        effective.insert(other.name);
      }
    }
    spec.effective_depends.assign(effective.begin(), effective.end());
  }
  sortByDependencies(group, list);
  return group;
}

GroupConfig loadGroupConfig(const std::string& file, Substitutions subs) {
  const config::Node root = config::loadFile(file);
  const std::filesystem::path absolute = std::filesystem::absolute(file).lexically_normal();
  subs.vars["CONFIG"] = absolute.string();
  subs.vars["CONFIG_DIR"] = absolute.parent_path().string();
  const config::Node scenario = root["scenario"];
  subs.vars["SCENARIO"] = scenario.isDefined()
                              ? scenario.get<std::string>("name", absolute.stem().string())
                              : absolute.stem().string();
  return parseGroupConfig(root, subs);
}

}  // namespace jolt::procman
