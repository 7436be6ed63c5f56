// Process manager tests: config validation, then real children on real multicast LCM inside a
// private network namespace (tools/netns-run).
#include <gtest/gtest.h>
#include <jolt/config/config.h>
#include <jolt/lcmio/bus.h>
#include <jolt/procman/child_process.h>
#include <jolt/procman/cli.h>
#include <jolt/procman/group_config.h>
#include <jolt/procman/process_manager.h>
#include <jolt_msgs/procman_orders_t.hpp>
#include <jolt_msgs/procman_output_t.hpp>
#include <jolt_msgs/procman_status_t.hpp>

#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "jolt/test_assets/time_factor.h"

namespace jolt::procman {
namespace {

using Process = jolt_msgs::procman_process_t;
using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

const std::string kChild = std::string(JOLT_BINARY_DIR) + "/bin/jolt-procman-test-child";
const std::string kProcman = std::string(JOLT_BINARY_DIR) + "/bin/jolt-procman";
const std::string kLogger = std::string(JOLT_BINARY_DIR) + "/bin/jolt-logger";
// EX_CONFIG (sysexits.h): what every jolt executable exits with on a config or usage error.
constexpr int kConfigErrorExit = 78;

class TempDir {
 public:
  TempDir() {
    char pattern[] = "/tmp/jolt-procman-test-XXXXXX";
    path_ = mkdtemp(pattern);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

GroupConfig parse(const std::string& yaml, const std::string& tmp = "/tmp") {
  Substitutions subs;
  subs.vars["CHILD"] = kChild;
  subs.vars["LOGGER"] = kLogger;
  subs.vars["TMP"] = tmp;
  subs.use_environment = false;
  return parseGroupConfig(config::loadString(yaml, "test.yaml"), subs);
}

std::string configError(const std::string& yaml) {
  try {
    parse(yaml);
  } catch (const config::ConfigError& error) {
    return error.what();
  }
  return "(no error)";
}

std::string readFile(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

pid_t readPid(const std::string& path) {
  std::ifstream file(path);
  pid_t pid = 0;
  file >> pid;
  return pid;
}

// Gone: no such process, or a zombie (reaped here if it is ours).
bool processGone(pid_t pid) {
  if (kill(pid, 0) != 0 && errno == ESRCH) return true;
  const std::string stat = readFile("/proc/" + std::to_string(pid) + "/stat");
  const size_t paren = stat.rfind(')');
  if (paren != std::string::npos && paren + 2 < stat.size() && stat[paren + 2] == 'Z') {
    waitpid(pid, nullptr, WNOHANG);
    return true;
  }
  return false;
}

bool waitGone(pid_t pid, milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!processGone(pid)) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(milliseconds(10));
  }
  return true;
}

bool waitForFile(const std::string& path, milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (readPid(path) <= 0) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(milliseconds(10));
  }
  return true;
}

int countOf(const std::string& text, const std::string& needle) {
  int count = 0;
  for (size_t pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + 1)) {
    ++count;
  }
  return count;
}

// --- config ------------------------------------------------------------------------------------

TEST(GroupConfig, RejectsBadInputNamingKeyAndValue) {
  {
    const std::string error = configError("processes:\n  - {name: a, command: x, restrt: {}}\n");
    EXPECT_NE(error.find("restrt"), std::string::npos) << error;
  }
  {
    const std::string error =
        configError("processes:\n  - {name: a, command: x, stop_signal: SIGFOO}\n");
    EXPECT_NE(error.find("stop_signal"), std::string::npos) << error;
    EXPECT_NE(error.find("SIGFOO"), std::string::npos) << error;
  }
  {
    const std::string error =
        configError("processes:\n  - {name: a, command: x, depends: [nosuch]}\n");
    EXPECT_NE(error.find("nosuch"), std::string::npos) << error;
  }
  {
    const std::string error = configError(
        "processes:\n  - {name: a, command: x, depends: [b]}\n"
        "  - {name: b, command: x, depends: [a]}\n");
    EXPECT_NE(error.find("cycle"), std::string::npos) << error;
  }
  {
    const std::string error = configError("processes:\n  - {name: a, command: '${NOPE_VAR}/x'}\n");
    EXPECT_NE(error.find("NOPE_VAR"), std::string::npos) << error;
    EXPECT_NE(error.find("processes[0].command"), std::string::npos) << error;
  }
  {
    const std::string error =
        configError("processes:\n  - {name: a, command: x, ready: {heartbeat: a, channel: B}}\n");
    EXPECT_NE(error.find("exactly one"), std::string::npos) << error;
  }
  {
    const std::string error =
        configError("processes:\n  - {name: a, command: x}\n  - {name: a, command: y}\n");
    EXPECT_NE(error.find("duplicate"), std::string::npos) << error;
  }
  {
    const std::string error = configError(
        "processes:\n  - {name: a, command: x, restart: {max: 2, backoff_initial_s: 3, "
        "backoff_max_s: 1}}\n");
    EXPECT_NE(error.find("backoff_max_s"), std::string::npos) << error;
  }
}

// Issue 14: the entry's defaults are ProcessSpec's initialisers (written once), and typos in
// nested maps list the allowed keys.
TEST(GroupConfig, DefaultsAreTheSpecsAndTyposListTheAllowedKeys) {
  const GroupConfig group = parse("processes:\n  - {name: a, command: x}\n");
  const ProcessSpec defaults;
  const ProcessSpec& a = group.processes.at(0);
  EXPECT_EQ(a.host, "localhost") << "the default deputy (the parser used to supply it)";
  EXPECT_EQ(a.ready_timeout_s, defaults.ready_timeout_s);
  EXPECT_EQ(a.stop_signal, defaults.stop_signal);
  EXPECT_EQ(a.stop_timeout_s, defaults.stop_timeout_s);
  EXPECT_EQ(a.restart.max_restarts, defaults.restart.max_restarts);
  EXPECT_EQ(a.restart.backoff_max_s, defaults.restart.backoff_max_s);
  EXPECT_EQ(a.heartbeat_timeout_s, kDefaultHeartbeatTimeoutS);
  EXPECT_EQ(a.heartbeat_name, "a");
  EXPECT_FALSE(a.realtime.enabled());
  const std::string ready =
      configError("processes:\n  - {name: a, command: x, ready: {hartbeat: a}}\n");
  EXPECT_NE(ready.find("processes[0].ready"), std::string::npos) << ready;
  EXPECT_NE(ready.find("hartbeat"), std::string::npos) << ready;
  EXPECT_NE(ready.find("heartbeat, channel, state"), std::string::npos) << ready;
  const std::string env = configError("processes:\n  - {name: a, command: x, env: {A: [1]}}\n");
  EXPECT_NE(env.find("processes[0].env.A"), std::string::npos) << env;
  const std::string lcm = configError("lcm: {ulr: x}\nprocesses:\n  - {name: a, command: x}\n");
  EXPECT_NE(lcm.find("ulr"), std::string::npos) << lcm;
  const std::string top_level_typo =
      configError("processes:\n  - {name: a, command: x, start_ordr: 1}\n");
  EXPECT_NE(top_level_typo.find("start_ordr"), std::string::npos) << top_level_typo;
  EXPECT_NE(top_level_typo.find("start_order"), std::string::npos) << top_level_typo;
}

// Defect (issue 22): `processes: []` was accepted and jolt-procman exited 0 (or waited forever
// with --until-run-end) instead of naming the mistake.
TEST(GroupConfig, EmptyProcessListIsAConfigError) {
  const std::string error = configError("processes: []\n");
  EXPECT_NE(error.find("processes"), std::string::npos) << error;
  EXPECT_NE(error.find("empty"), std::string::npos) << error;
}

TEST(GroupConfig, SortsByStartOrderAndDependsAndSubstitutes) {
  const GroupConfig group = parse(R"(
channels: {STATE: ROBOT_STATE_X}
processes:
  - {name: c, command: '${CHILD}', args: ['--name', '${NAME}', '${UNSET_VAR:-fallback}'],
     depends: [b], start_order: 2}
  - {name: b, command: '${CHILD}', start_order: 1, ready: {channel: STATE}}
  - {name: a, command: '${CHILD}', start_order: 0, ready: {heartbeat: a_hb}, stop_signal: TERM}
)");
  ASSERT_EQ(group.processes.size(), 3u);
  EXPECT_EQ(group.processes[0].name, "a");
  EXPECT_EQ(group.processes[1].name, "b");
  EXPECT_EQ(group.processes[2].name, "c");
  EXPECT_EQ(group.processes[2].command, kChild);
  EXPECT_EQ(group.processes[2].args, (std::vector<std::string>{"--name", "c", "fallback"}));
  EXPECT_EQ(group.processes[1].ready.kind, ReadyKind::kChannel);
  EXPECT_EQ(group.processes[1].ready.name, "ROBOT_STATE_X");
  EXPECT_EQ(group.processes[0].ready.name, "a_hb");
  EXPECT_EQ(group.processes[0].stop_signal, SIGTERM);
  EXPECT_EQ(group.processes[1].effective_depends, std::vector<std::string>{"a"});
}

// --- the manager with real children ------------------------------------------------------------

struct StatusRecorder {
  std::vector<jolt_msgs::procman_status_t> statuses;
  std::vector<jolt_msgs::procman_output_t> outputs;
  explicit StatusRecorder(lcmio::Bus& bus) {
    bus.subscribe<jolt_msgs::procman_status_t>(
        "PROCMAN_STATUS", [this](const jolt_msgs::procman_status_t& s, const lcmio::ReceiveInfo&) {
          statuses.push_back(s);
        });
    bus.subscribe<jolt_msgs::procman_output_t>(
        "PROCMAN_OUTPUT", [this](const jolt_msgs::procman_output_t& o, const lcmio::ReceiveInfo&) {
          outputs.push_back(o);
        });
  }
};

TEST(ProcessManager, StartsInDependencyOrderAfterReadiness) {
  lcmio::Bus bus;
  ProcessManager manager(parse(R"(
processes:
  - {name: a, command: '${CHILD}', args: [--heartbeat, a, --delay-ms, '300'],
     ready: {heartbeat: a}, ready_timeout_s: 5}
  - {name: b, command: '${CHILD}', depends: [a]}
)"),
                         bus, ManagerOptions{});
  const auto t0 = Clock::now();
  manager.startGroup();
  bool b_started = false;
  ASSERT_TRUE(manager.spinUntil(
      [&] {
        if (manager.processStatus("b").pid > 0 && !b_started) {
          b_started = true;
          EXPECT_EQ(manager.processStatus("a").state, +Process::STATE_READY)
              << "b started before its dependency was ready";
          EXPECT_GE(Clock::now() - t0, milliseconds(300));
        }
        if (!b_started) {
          EXPECT_EQ(manager.processStatus("b").pid, 0);
        }
        return manager.processStatus("b").state == +Process::STATE_READY;
      },
      milliseconds(5000)));
  manager.stopAll();
  ASSERT_TRUE(manager.spinUntil([&] { return manager.allStopped(); }, milliseconds(5000)));
  EXPECT_EQ(manager.processStatus("a").state, +Process::STATE_STOPPED);
  EXPECT_EQ(manager.processStatus("a").last_exit_code, 0);  // exited cleanly on SIGINT
}

TEST(ProcessManager, CrashedChildIsRestartedWithBackoffAndReported) {
  TempDir tmp;
  lcmio::Bus bus;
  lcmio::Bus listener;
  StatusRecorder recorder(listener);
  ManagerOptions options;
  options.output_dir = tmp.path();
  options.status_period_s = 0.1;
  ProcessManager manager(parse(R"(
processes:
  - {name: crasher, command: '${CHILD}', args: [--exit-after-ms, '100', --exit-code, '3'],
     restart: {max: 2, backoff_initial_s: 0.1, backoff_max_s: 0.15}}
)"),
                         bus, options);
  const auto t0 = Clock::now();
  manager.startGroup();
  ASSERT_TRUE(manager.spinUntil(
      [&] { return manager.processStatus("crasher").state == +Process::STATE_FAILED; },
      milliseconds(5000)));
  // Three runs of 100 ms and back-offs of 0.1 s then 0.15 s (capped, not 0.2 s).
  EXPECT_GE(Clock::now() - t0, milliseconds(550));
  const Process crasher = manager.processStatus("crasher");
  EXPECT_EQ(crasher.restarts, 2);
  EXPECT_EQ(crasher.last_exit_code, 3);
  EXPECT_TRUE(manager.runEnded());
  EXPECT_EQ(manager.runExitCode(), 3);

  manager.spinUntil([] { return false; }, milliseconds(200));  // let the last status arrive
  listener.handlePending();
  bool saw_backoff = false;
  bool saw_failed_with_restarts = false;
  for (const auto& status : recorder.statuses) {
    for (const Process& p : status.processes) {
      if (p.name != "crasher") continue;
      saw_backoff |= p.state == +Process::STATE_BACKOFF && p.last_exit_code == 3;
      saw_failed_with_restarts |= p.state == +Process::STATE_FAILED && p.restarts == 2;
    }
  }
  EXPECT_TRUE(saw_backoff) << "PROCMAN_STATUS never reported the crash";
  EXPECT_TRUE(saw_failed_with_restarts) << "PROCMAN_STATUS never reported the failure";
  const std::string output = readFile(tmp.path() + "/crasher.log");
  EXPECT_EQ(countOf(output, "started pid"), 3) << output;
  EXPECT_NE(output.find("restart 2 of 2 in 0.15 s"), std::string::npos) << output;
  EXPECT_NE(output.find("no restarts left"), std::string::npos) << output;
}

TEST(ProcessManager, StopSignalThenSigkillAfterTimeout) {
  lcmio::Bus bus;
  ProcessManager manager(parse(R"(
processes:
  - {name: stubborn, command: '${CHILD}', args: [--ignore-stop, --heartbeat, stubborn],
     ready: {heartbeat: stubborn}, stop_signal: SIGTERM, stop_timeout_s: 0.3}
)"),
                         bus, ManagerOptions{});
  manager.startGroup();
  ASSERT_TRUE(manager.spinUntil(
      [&] { return manager.processStatus("stubborn").state == +Process::STATE_READY; },
      milliseconds(2000)));
  const pid_t pid = manager.processStatus("stubborn").pid;
  const auto t0 = Clock::now();
  ASSERT_TRUE(manager.stop("stubborn"));
  ASSERT_TRUE(manager.spinUntil(
      [&] { return manager.processStatus("stubborn").state == +Process::STATE_STOPPED; },
      milliseconds(3000)));
  EXPECT_GE(Clock::now() - t0, milliseconds(300));
  EXPECT_LT(Clock::now() - t0, test_assets::kTestTimeFactor * milliseconds(1500));
  EXPECT_EQ(manager.processStatus("stubborn").last_exit_code, -SIGKILL);
  EXPECT_TRUE(processGone(pid));
  EXPECT_EQ(manager.processStatus("stubborn").restarts, 0) << "a stop is not a crash";
}

TEST(ProcessManager, StopAllLeavesNoProcess) {
  // As in jolt-procman's main: adopt orphans so that they can be reaped and checked.
  prctl(PR_SET_CHILD_SUBREAPER, 1);
  TempDir tmp;
  lcmio::Bus bus;
  ManagerOptions options;
  options.reap_all_children = true;
  ProcessManager manager(parse(R"(
processes:
  - {name: parent, command: '${CHILD}',
     args: [--pidfile, '${TMP}/parent.pid', --grandchild-pidfile, '${TMP}/grandchild.pid']}
  - {name: stubborn, command: '${CHILD}', args: [--ignore-stop, --pidfile, '${TMP}/stubborn.pid',
     --heartbeat, stubborn], ready: {heartbeat: stubborn}, stop_timeout_s: 0.3, start_order: 1}
  - {name: beating, command: '${CHILD}', args: [--heartbeat, beating, --pidfile,
     '${TMP}/beating.pid'], ready: {heartbeat: beating}, start_order: 2}
)",
                               tmp.path()),
                         bus, options);
  manager.startGroup();
  ASSERT_TRUE(manager.spinUntil(
      [&] { return manager.processStatus("beating").state == +Process::STATE_READY; },
      milliseconds(5000)));
  std::vector<pid_t> pids;
  for (const char* name : {"parent", "grandchild", "stubborn", "beating"}) {
    ASSERT_TRUE(waitForFile(tmp.path() + "/" + name + ".pid", milliseconds(2000))) << name;
    pids.push_back(readPid(tmp.path() + "/" + name + ".pid"));
    ASSERT_FALSE(processGone(pids.back())) << name;
  }
  manager.stopAll();
  ASSERT_TRUE(manager.spinUntil([&] { return manager.allStopped(); }, milliseconds(5000)));
  manager.spinUntil([] { return false; }, milliseconds(100));  // reap the adopted grandchild
  for (pid_t pid : pids) EXPECT_TRUE(waitGone(pid, milliseconds(1000))) << "pid " << pid;
  EXPECT_EQ(manager.processStatus("stubborn").last_exit_code, -SIGKILL);
  EXPECT_EQ(manager.processStatus("parent").last_exit_code, 0);
}

TEST(ProcessManager, ReadyTimeoutCountsAsFailureAndBlocksDependents) {
  lcmio::Bus bus;
  ProcessManager manager(parse(R"(
processes:
  - {name: silent, command: '${CHILD}', ready: {heartbeat: never}, ready_timeout_s: 0.2,
     restart: {max: 1, backoff_initial_s: 0.05}}
  - {name: dependent, command: '${CHILD}', depends: [silent]}
)"),
                         bus, ManagerOptions{});
  manager.startGroup();
  ASSERT_TRUE(manager.spinUntil(
      [&] { return manager.processStatus("silent").state == +Process::STATE_FAILED; },
      milliseconds(5000)));
  EXPECT_EQ(manager.processStatus("silent").restarts, 1);
  EXPECT_EQ(manager.processStatus("dependent").started_utime, 0) << "started without readiness";
  EXPECT_TRUE(manager.runEnded());
  EXPECT_NE(manager.runEndReason().find("silent"), std::string::npos);
}

TEST(ProcessManager, CapturesOutputAndEndsRun) {
  TempDir tmp;
  lcmio::Bus bus;
  lcmio::Bus listener;
  StatusRecorder recorder(listener);
  ManagerOptions options;
  options.output_dir = tmp.path();
  ProcessManager manager(parse(R"(
processes:
  - {name: logger_like, command: '${CHILD}'}
  - {name: talker, command: '${CHILD}', args: [--print-lines, '3', --exit-after-ms, '100'],
     ends_run: true}
)"),
                         bus, options);
  manager.startGroup();
  ASSERT_TRUE(manager.spinUntil([&] { return manager.runEnded(); }, milliseconds(3000)));
  EXPECT_EQ(manager.runExitCode(), 0);
  EXPECT_EQ(manager.processStatus("talker").state, +Process::STATE_EXITED);
  EXPECT_EQ(manager.processStatus("logger_like").state, +Process::STATE_READY);
  const std::string output = readFile(tmp.path() + "/talker.log");
  EXPECT_NE(output.find("stdout line 2\n"), std::string::npos) << output;
  EXPECT_NE(output.find("stderr line 2\n"), std::string::npos) << output;
  listener.handleUntil(Clock::now() + milliseconds(200));
  bool saw_stdout = false;
  bool saw_stderr = false;
  for (const auto& out : recorder.outputs) {
    if (out.process != "talker") continue;
    saw_stdout |= out.stream == +jolt_msgs::procman_output_t::STREAM_STDOUT &&
                  out.text.find("stdout line 0") != std::string::npos;
    saw_stderr |= out.stream == +jolt_msgs::procman_output_t::STREAM_STDERR &&
                  out.text.find("stderr line 0") != std::string::npos;
  }
  EXPECT_TRUE(saw_stdout);
  EXPECT_TRUE(saw_stderr);
}

TEST(ProcessManager, ObeysOrdersOnLcm) {
  lcmio::Bus bus;
  lcmio::Bus sender;
  ProcessManager manager(parse(R"(
processes:
  - {name: worker, command: '${CHILD}'}
)"),
                         bus, ManagerOptions{});
  manager.startGroup();
  auto state = [&] { return manager.processStatus("worker").state; };
  ASSERT_TRUE(
      manager.spinUntil([&] { return state() == +Process::STATE_READY; }, milliseconds(2000)));
  const pid_t first_pid = manager.processStatus("worker").pid;
  auto order = [&](int8_t code, const std::string& host) {
    jolt_msgs::procman_orders_t message{};
    message.host = host;
    message.order = code;
    message.process = "worker";
    sender.publish("PROCMAN_ORDERS", message);
  };
  order(jolt_msgs::procman_orders_t::ORDER_STOP, "other-host");  // not ours: ignored
  manager.spinUntil([] { return false; }, milliseconds(200));
  EXPECT_EQ(state(), +Process::STATE_READY);
  order(jolt_msgs::procman_orders_t::ORDER_STOP, "");
  ASSERT_TRUE(
      manager.spinUntil([&] { return state() == +Process::STATE_STOPPED; }, milliseconds(2000)));
  order(jolt_msgs::procman_orders_t::ORDER_START, "localhost");
  ASSERT_TRUE(
      manager.spinUntil([&] { return state() == +Process::STATE_READY; }, milliseconds(2000)));
  const pid_t second_pid = manager.processStatus("worker").pid;
  EXPECT_NE(second_pid, first_pid);
  order(jolt_msgs::procman_orders_t::ORDER_RESTART, "");
  ASSERT_TRUE(manager.spinUntil(
      [&] {
        return manager.processStatus("worker").pid != second_pid &&
               state() == +Process::STATE_READY;
      },
      milliseconds(2000)));
  EXPECT_EQ(manager.processStatus("worker").restarts, 1);
  EXPECT_TRUE(processGone(second_pid));
}

// Defect (issue 22): a SIGSTOPped (hung) process showed READY forever. Silent past its
// heartbeat_timeout_s it is reported HUNG on PROCMAN_STATUS, killed and restarted per policy.
TEST(ProcessManager, SigstoppedProcessIsReportedHungAndRestarted) {
  lcmio::Bus bus;
  lcmio::Bus listener;
  StatusRecorder recorder(listener);
  ManagerOptions options;
  options.status_period_s = 0.1;
  ProcessManager manager(parse(R"(
processes:
  - {name: worker, command: '${CHILD}', args: [--heartbeat, worker, --period-ms, '100'],
     ready: {heartbeat: worker}, heartbeat_timeout_s: 0.5,
     restart: {max: 1, backoff_initial_s: 0.1}}
)"),
                         bus, options);
  manager.startGroup();
  auto worker = [&] { return manager.processStatus("worker"); };
  ASSERT_TRUE(manager.spinUntil([&] { return worker().state == +Process::STATE_READY; },
                                milliseconds(5000)));
  const pid_t first = worker().pid;
  ASSERT_EQ(kill(first, SIGSTOP), 0);
  bool saw_hung = false;
  ASSERT_TRUE(manager.spinUntil(
      [&] {
        const Process p = worker();
        saw_hung |= p.state == +Process::STATE_HUNG;
        return p.pid > 0 && p.pid != first && p.state == +Process::STATE_READY;
      },
      milliseconds(5000)))
      << "state " << +worker().state;
  EXPECT_TRUE(saw_hung);
  EXPECT_EQ(worker().restarts, 1);
  EXPECT_TRUE(waitGone(first, milliseconds(1000))) << "the hung process was left behind";
  manager.spinUntil([] { return false; }, milliseconds(200));
  listener.handlePending();
  bool status_showed_hung = false;
  for (const auto& status : recorder.statuses) {
    for (const Process& p : status.processes) {
      if (p.name == "worker" && p.state == +Process::STATE_HUNG) {
        status_showed_hung = true;
        EXPECT_NE(p.detail.find("heartbeat"), std::string::npos) << p.detail;
      }
    }
  }
  EXPECT_TRUE(status_showed_hung) << "PROCMAN_STATUS never reported HUNG";
}

// A process that never heartbeats is not supervised by heartbeat (nothing to miss); one that
// does is killed when it stops, even without a ready criterion.
TEST(ProcessManager, HeartbeatSupervisionStartsWithTheFirstHeartbeat) {
  lcmio::Bus bus;
  ProcessManager manager(parse(R"(
processes:
  - {name: quiet, command: '${CHILD}', heartbeat_timeout_s: 0.3}
  - {name: beating, command: '${CHILD}', args: [--heartbeat, beating, --period-ms, '50'],
     heartbeat_timeout_s: 0.3}
)"),
                         bus, ManagerOptions{});
  manager.startGroup();
  ASSERT_TRUE(manager.spinUntil(
      [&] { return manager.processStatus("beating").state == +Process::STATE_READY; },
      milliseconds(2000)));
  manager.spinUntil([] { return false; }, milliseconds(800));
  EXPECT_EQ(manager.processStatus("quiet").state, +Process::STATE_READY);
  EXPECT_EQ(manager.processStatus("beating").state, +Process::STATE_READY);
  kill(manager.processStatus("beating").pid, SIGSTOP);
  ASSERT_TRUE(manager.spinUntil(
      [&] { return manager.processStatus("beating").state == +Process::STATE_FAILED; },
      milliseconds(3000)));
  EXPECT_NE(manager.processStatus("beating").detail.find("hung"), std::string::npos)
      << manager.processStatus("beating").detail;
  EXPECT_EQ(manager.processStatus("quiet").state, +Process::STATE_READY);
}

// Defect (issue 22): a process that exits with the config-error code (78) was restarted like a
// crash, and its message reached nobody but its output file.
TEST(ProcessManager, ConfigErrorExitIsNotRetriedAndItsMessageIsKept) {
  TempDir tmp;
  lcmio::Bus bus;
  ManagerOptions options;
  options.output_dir = tmp.path();
  ProcessManager manager(parse(R"(
processes:
  - {name: badconf, command: '${CHILD}',
     args: [--exit-after-ms, '50', --exit-code, '78',
            --stderr-message, 'badconf: config error: test.yaml: badconf.gain = -1 must be > 0'],
     restart: {max: 3, backoff_initial_s: 0.05}}
)"),
                         bus, options);
  manager.startGroup();
  ASSERT_TRUE(manager.spinUntil(
      [&] { return manager.processStatus("badconf").state == +Process::STATE_FAILED; },
      milliseconds(3000)));
  manager.spinUntil([] { return false; }, milliseconds(300));  // a retry would start now
  const Process badconf = manager.processStatus("badconf");
  EXPECT_EQ(badconf.state, +Process::STATE_FAILED);
  EXPECT_EQ(badconf.restarts, 0);
  EXPECT_EQ(badconf.last_exit_code, kConfigErrorExit);
  EXPECT_NE(badconf.detail.find("badconf.gain = -1"), std::string::npos) << badconf.detail;
  EXPECT_TRUE(manager.runEnded());
  EXPECT_EQ(manager.runExitCode(), kConfigErrorExit);
  EXPECT_NE(manager.runEndReason().find("badconf.gain = -1"), std::string::npos)
      << manager.runEndReason();
  const std::string output = readFile(tmp.path() + "/badconf.log");
  EXPECT_EQ(countOf(output, "started pid"), 1) << output;
  EXPECT_NE(output.find("not restarted"), std::string::npos) << output;
}

// bot-procman shows CPU and memory per process; so do PROCMAN_STATUS and `jolt-procman status`.
TEST(ProcessManager, ReportsCpuAndMemoryOfEachProcess) {
  lcmio::Bus bus;
  ManagerOptions options;
  options.status_period_s = 0.2;
  ProcessManager manager(parse(R"(
processes:
  - {name: burner, command: '${CHILD}', args: [--burn, --alloc-mb, '64']}
  - {name: sleeper, command: '${CHILD}'}
)"),
                         bus, options);
  manager.startGroup();
  manager.spinUntil([] { return false; }, milliseconds(1500));
  const Process burner = manager.processStatus("burner");
  const Process sleeper = manager.processStatus("sleeper");
  // A busy loop gets at least a tenth of a core even on this shared machine; the sleeper
  // wakes every 5 ms and uses far less.
  EXPECT_GT(burner.cpu_percent, 10.0);
  EXPECT_LT(sleeper.cpu_percent, burner.cpu_percent);
  EXPECT_GE(burner.memory_mb, 64.0);
  EXPECT_GT(sleeper.memory_mb, 0.0);
  EXPECT_LT(sleeper.memory_mb, 64.0);

  std::ostringstream table;
  jolt_msgs::procman_status_t status = manager.status();
  printStatusTable({status}, status.utime, table);
  EXPECT_NE(table.str().find("CPU%"), std::string::npos) << table.str();
  EXPECT_NE(table.str().find("MEM_MB"), std::string::npos) << table.str();
  char memory[32];
  std::snprintf(memory, sizeof(memory), "%.1f", burner.memory_mb);
  EXPECT_NE(table.str().find(memory), std::string::npos) << table.str();
}

TEST(Cli, StatusTableNamesHungProcessesAndWhy) {
  jolt_msgs::procman_status_t status{};
  status.host = "localhost";
  Process hung{};
  hung.name = "controller";
  hung.state = Process::STATE_HUNG;
  hung.pid = 1234;
  hung.detail = "no HEARTBEAT for 5.0 s";
  status.processes = {hung};
  status.num_processes = 1;
  std::ostringstream table;
  printStatusTable({status}, 0, table);
  EXPECT_NE(table.str().find("HUNG"), std::string::npos) << table.str();
  EXPECT_NE(table.str().find("no HEARTBEAT for 5.0 s"), std::string::npos) << table.str();
}

// Defect (issue 22): a foreign STOP of the ends_run process left the run waiting for the
// wall-clock guard. A stop order (or stop-all) ends the run with a non-zero status.
TEST(ProcessManager, StopOrderOfTheEndsRunProcessEndsTheRun) {
  lcmio::Bus bus;
  lcmio::Bus sender;
  ProcessManager manager(parse(R"(
processes:
  - {name: idle, command: '${CHILD}'}
  - {name: sim, command: '${CHILD}', ends_run: true, start_order: 1}
)"),
                         bus, ManagerOptions{});
  manager.startGroup();
  ASSERT_TRUE(
      manager.spinUntil([&] { return manager.processStatus("sim").state == +Process::STATE_READY; },
                        milliseconds(2000)));
  jolt_msgs::procman_orders_t order{};
  order.order = jolt_msgs::procman_orders_t::ORDER_STOP;
  order.process = "sim";
  sender.publish("PROCMAN_ORDERS", order);
  ASSERT_TRUE(manager.spinUntil([&] { return manager.runEnded(); }, milliseconds(3000)));
  EXPECT_NE(manager.runExitCode(), 0);
  EXPECT_NE(manager.runEndReason().find("stopped by an order"), std::string::npos)
      << manager.runEndReason();
}

TEST(ProcessManager, StopAllOrderEndsTheRun) {
  lcmio::Bus bus;
  lcmio::Bus sender;
  ProcessManager manager(parse(R"(
processes:
  - {name: sim, command: '${CHILD}', ends_run: true}
)"),
                         bus, ManagerOptions{});
  manager.startGroup();
  ASSERT_TRUE(
      manager.spinUntil([&] { return manager.processStatus("sim").state == +Process::STATE_READY; },
                        milliseconds(2000)));
  jolt_msgs::procman_orders_t order{};
  order.order = jolt_msgs::procman_orders_t::ORDER_STOP_ALL;
  sender.publish("PROCMAN_ORDERS", order);
  ASSERT_TRUE(manager.spinUntil([&] { return manager.runEnded(); }, milliseconds(3000)));
  EXPECT_NE(manager.runExitCode(), 0);
  EXPECT_NE(manager.runEndReason().find("stop-all"), std::string::npos) << manager.runEndReason();
}

bool schedulingPermitted(int priority) {
  rlimit limit{};
  getrlimit(RLIMIT_RTPRIO, &limit);
  return geteuid() == 0 || limit.rlim_cur >= static_cast<rlim_t>(priority);
}

int64_t lockedKib(pid_t pid) {
  std::istringstream status(readFile("/proc/" + std::to_string(pid) + "/status"));
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmLck:", 0) == 0) return std::atoll(line.c_str() + 6);
  }
  return -1;
}

std::vector<pid_t> threadsOf(pid_t pid) {
  std::vector<pid_t> tids;
  for (const auto& entry :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
    tids.push_back(static_cast<pid_t>(std::atoi(entry.path().filename().c_str())));
  }
  return tids;
}

// Defect 8 (issue 22): no process asked for real-time scheduling or locked its memory. In a
// real-time run procman gives a `realtime:` process SCHED_FIFO and its CPUs before exec (so every
// thread has them) and a jolt process locks its memory; a lock-step run gets none of it.
TEST(ProcessManager, RealtimeRunAppliesFifoAffinityAndMemoryLocking) {
  constexpr const char* kGroup = R"(
processes:
  - {name: rt, command: '${CHILD}', args: [--heartbeat, rt], ready: {heartbeat: rt},
     realtime: {priority: 10, cpus: [0], lock_memory: false}}
  - {name: logger, command: '${LOGGER}', args: [--output, '${TMP}/log', --name, rtlog],
     ready: {heartbeat: rtlog}, realtime: {priority: 5}}
)";
  for (const std::string mode : {"realtime", "lockstep"}) {
    SCOPED_TRACE(mode);
    TempDir tmp;
    lcmio::Bus bus;
    ManagerOptions options;
    options.run_mode = mode;
    options.output_dir = tmp.path() + "/output";
    ProcessManager manager(parse(kGroup, tmp.path()), bus, options);
    manager.startGroup();
    ASSERT_TRUE(manager.spinUntil(
        [&] {
          return manager.processStatus("rt").state == +Process::STATE_READY &&
                 manager.processStatus("logger").state == +Process::STATE_READY;
        },
        milliseconds(5000)));
    const pid_t rt = manager.processStatus("rt").pid;
    const pid_t logger = manager.processStatus("logger").pid;
    const std::string notes = readFile(tmp.path() + "/output/rt.log");
    if (mode == "lockstep") {
      EXPECT_EQ(sched_getscheduler(rt), SCHED_OTHER);
      EXPECT_EQ(lockedKib(logger), 0);
    } else if (!schedulingPermitted(10)) {
      EXPECT_NE(notes.find("not permitted"), std::string::npos) << notes;
    } else if (!realtimeThrottlingProblem().empty()) {
      // A kernel that leaves no CPU time to other tasks (sched_rt_runtime_us = period): procman
      // refuses SCHED_FIFO and says why, but still pins the CPUs.
      EXPECT_NE(notes.find("SCHED_FIFO not given"), std::string::npos) << notes;
      EXPECT_EQ(sched_getscheduler(rt), SCHED_OTHER);
      cpu_set_t cpus;
      CPU_ZERO(&cpus);
      ASSERT_EQ(sched_getaffinity(rt, sizeof(cpus), &cpus), 0);
      EXPECT_EQ(CPU_COUNT(&cpus), 1);
      EXPECT_TRUE(CPU_ISSET(0, &cpus));
    } else {
      for (const pid_t tid : threadsOf(rt)) {
        EXPECT_EQ(sched_getscheduler(tid), SCHED_FIFO) << "thread " << tid;
        sched_param param{};
        sched_getparam(tid, &param);
        EXPECT_EQ(param.sched_priority, 10) << "thread " << tid;
        cpu_set_t cpus;
        CPU_ZERO(&cpus);
        ASSERT_EQ(sched_getaffinity(tid, sizeof(cpus), &cpus), 0);
        EXPECT_EQ(CPU_COUNT(&cpus), 1);
        EXPECT_TRUE(CPU_ISSET(0, &cpus));
      }
      EXPECT_EQ(sched_getscheduler(logger), SCHED_FIFO);
      EXPECT_EQ(lockedKib(rt), 0) << "lock_memory: false";
#if defined(__SANITIZE_ADDRESS__)
      // ASan's mlockall locks nothing: the logger must say so instead of "memory locked".
      EXPECT_NE(readFile(tmp.path() + "/output/logger.log").find("nothing is locked"),
                std::string::npos)
          << readFile(tmp.path() + "/output/logger.log");
#else
      EXPECT_GT(lockedKib(logger), 0) << readFile(tmp.path() + "/output/logger.log");
#endif
      EXPECT_NE(notes.find("SCHED_FIFO priority 10"), std::string::npos) << notes;
    }
    manager.stopAll();
    ASSERT_TRUE(manager.spinUntil([&] { return manager.allStopped(); }, milliseconds(5000)));
  }
}

TEST(GroupConfig, RealtimeRunsOfTheScenariosAskForFifoAndLockedMemory) {
  for (const char* scenario : {"panda_reach", "impact_wall", "governor", "vision_strike"}) {
    SCOPED_TRACE(scenario);
    Substitutions subs;
    subs.vars["JOLT_BUILD_DIR"] = JOLT_BINARY_DIR;
    subs.vars["JOLT_SOURCE_DIR"] = JOLT_SOURCE_DIR;
    subs.vars["RUN_DIR"] = "/tmp";
    subs.vars["HOST"] = "localhost";
    const GroupConfig group =
        loadGroupConfig(std::string(JOLT_SOURCE_DIR) + "/configs/" + scenario + ".yaml", subs);
    for (const char* name : {"sim", "controller"}) {
      const ProcessSpec* spec = group.find(name);
      ASSERT_NE(spec, nullptr) << name;
      EXPECT_GT(spec->realtime.priority, 0) << name;
      EXPECT_TRUE(spec->realtime.lock_memory) << name;
      EXPECT_FALSE(spec->realtime.cpus.empty()) << name;
    }
    // One CPU for the pair that hands each step back and forth (docs/procman.md "Real time").
    EXPECT_EQ(group.find("sim")->realtime.cpus, group.find("controller")->realtime.cpus);
  }
}

TEST(GroupConfig, RejectsBadRealtimeAndHeartbeatSettings) {
  EXPECT_NE(configError("processes:\n  - {name: a, command: x, realtime: {priority: 100}}\n")
                .find("realtime.priority"),
            std::string::npos);
  EXPECT_NE(
      configError("processes:\n  - {name: a, command: x, realtime: {priority: 5, cpus: [-1]}}\n")
          .find("cpus"),
      std::string::npos);
  EXPECT_NE(
      configError("processes:\n  - {name: a, command: x, realtime: {prio: 3}}\n").find("prio"),
      std::string::npos);
  EXPECT_NE(configError("processes:\n  - {name: a, command: x, heartbeat_timeout_s: -1}\n")
                .find("heartbeat_timeout_s"),
            std::string::npos);
  EXPECT_NE(
      configError("procman: {heartbeat_timeout_s: x}\nprocesses:\n  - {name: a, command: x}\n")
          .find("procman.heartbeat_timeout_s"),
      std::string::npos);
}

// --- the executable and its CLI ----------------------------------------------------------------

int runCommand(const std::string& command, std::string* output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return -1;
  char buffer[4096];
  size_t n = 0;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) output->append(buffer, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

pid_t startProcman(const TempDir& tmp, const std::string& extra_args) {
  const std::string config = tmp.path() + "/group.yaml";
  std::ofstream(config) << "scenario: {name: cli_test}\nprocesses:\n"
                        << "  - {name: a, command: " << kChild << ", args: [--heartbeat, a, "
                        << "--pidfile, " << tmp.path() << "/a.pid], ready: {heartbeat: a}}\n"
                        << "  - {name: b, command: " << kChild << ", args: [--pidfile, "
                        << tmp.path() << "/b.pid], depends: [a], stop_timeout_s: 0.5}\n";
  const SpawnedChild child =
      spawnChild("/bin/sh", "sh",
                 {"-c", "exec " + kProcman + " --config " + config + " --run-dir " + tmp.path() +
                            "/run " + extra_args + " > " + tmp.path() + "/procman.out 2>&1"},
                 {});
  close(child.stdout_fd);
  close(child.stderr_fd);
  return child.pid;
}

TEST(JoltProcman, CliOrdersAndSigtermLeaveNoProcess) {
  TempDir tmp;
  const pid_t procman = startProcman(tmp, "");
  ASSERT_TRUE(waitForFile(tmp.path() + "/b.pid", milliseconds(5000)))
      << readFile(tmp.path() + "/procman.out");
  std::string status;
  EXPECT_EQ(runCommand(kProcman + " status", &status), 0) << status;
  EXPECT_NE(status.find("READY"), std::string::npos) << status;
  EXPECT_NE(status.find(" b "), std::string::npos) << status;

  const pid_t b_first = readPid(tmp.path() + "/b.pid");
  std::string out;
  // The manager created the run's key: an unsigned order is ignored (docs/security.md), and
  // the CLI says why; orders signed with the run's key (--run-dir) are obeyed.
  EXPECT_EQ(runCommand(kProcman + " stop b --timeout 1.5", &out), 1) << out;
  EXPECT_NE(out.find("unsigned"), std::string::npos) << out;
  EXPECT_FALSE(waitGone(b_first, milliseconds(200)));
  struct stat key_info {};
  ASSERT_EQ(stat((tmp.path() + "/run/auth.key").c_str(), &key_info), 0);
  EXPECT_EQ(key_info.st_mode & 0777, 0600u);
  const std::string key = " --run-dir " + tmp.path() + "/run";
  out.clear();
  EXPECT_EQ(runCommand(kProcman + " restart b" + key, &out), 0) << out;
  EXPECT_NE(out.find("restart b: READY"), std::string::npos) << out;
  EXPECT_TRUE(waitGone(b_first, milliseconds(2000)));
  out.clear();
  EXPECT_EQ(runCommand(kProcman + " stop b" + key, &out), 0) << out;
  EXPECT_NE(out.find("stop b: STOPPED"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(runCommand(kProcman + " stop nosuch --timeout 1.5" + key, &out), 1) << out;
  EXPECT_NE(out.find("nosuch"), std::string::npos) << out;

  const pid_t a_pid = readPid(tmp.path() + "/a.pid");
  kill(procman, SIGTERM);
  int wait_status = 0;
  ASSERT_EQ(waitpid(procman, &wait_status, 0), procman);
  EXPECT_TRUE(WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0)
      << readFile(tmp.path() + "/procman.out");
  EXPECT_TRUE(waitGone(a_pid, milliseconds(1000)));
  EXPECT_TRUE(std::filesystem::exists(tmp.path() + "/run/output/a.log"));
}

TEST(JoltProcman, KillNineOfTheManagerTakesTheChildrenDown) {
  TempDir tmp;
  const pid_t procman = startProcman(tmp, "");
  ASSERT_TRUE(waitForFile(tmp.path() + "/b.pid", milliseconds(5000)))
      << readFile(tmp.path() + "/procman.out");
  const pid_t a_pid = readPid(tmp.path() + "/a.pid");
  const pid_t b_pid = readPid(tmp.path() + "/b.pid");
  kill(procman, SIGKILL);
  waitpid(procman, nullptr, 0);
  EXPECT_TRUE(waitGone(a_pid, milliseconds(1000))) << "PR_SET_PDEATHSIG did not fire";
  EXPECT_TRUE(waitGone(b_pid, milliseconds(1000))) << "PR_SET_PDEATHSIG did not fire";
}

// Waits up to `timeout` for `pid` to exit; returns its wait status, or -1 (then kills it).
int waitExit(pid_t pid, milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (Clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(milliseconds(20));
  }
  return status;
}

pid_t startProcmanWith(const TempDir& tmp, const std::string& processes) {
  const std::string config = tmp.path() + "/group.yaml";
  std::ofstream(config) << "scenario: {name: foreign_stop}\nprocesses:\n" << processes;
  const SpawnedChild child =
      spawnChild("/bin/sh", "sh",
                 {"-c", "exec " + kProcman + " --config " + config + " --run-dir " + tmp.path() +
                            "/run --until-run-end > " + tmp.path() + "/procman.out 2>&1"},
                 {});
  close(child.stdout_fd);
  close(child.stderr_fd);
  return child.pid;
}

// Defect (issue 22): `jolt-procman stop` of the ends_run process from another shell left
// jolt-procman --until-run-end (and tools/launch) waiting for the wall-clock guard.
TEST(JoltProcman, ForeignStopOrderOfTheEndsRunProcessEndsTheRun) {
  TempDir tmp;
  const pid_t procman = startProcmanWith(
      tmp, "  - {name: sim, command: " + kChild + ", args: [--heartbeat, sim, --pidfile, " +
               tmp.path() + "/sim.pid], ready: {heartbeat: sim}, ends_run: true}\n");
  ASSERT_TRUE(waitForFile(tmp.path() + "/sim.pid", milliseconds(5000)))
      << readFile(tmp.path() + "/procman.out");
  std::string out;
  // A signed order (the run's key), as an operator's shell would send it.
  EXPECT_EQ(runCommand(kProcman + " stop sim --run-dir " + tmp.path() + "/run", &out), 0) << out;
  const int status = waitExit(procman, milliseconds(10000));
  const std::string log = readFile(tmp.path() + "/procman.out");
  ASSERT_NE(status, -1) << "jolt-procman still waiting after the stop order\n" << log;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0) << log;
  EXPECT_NE(log.find("stopped by an order"), std::string::npos) << log;
}

// Defect (issue 22): a SIGSTOP of the ends_run process from another shell left the run waiting:
// it is found hung, killed, and (no restarts) the run ends non-zero.
TEST(JoltProcman, SigstopOfTheEndsRunProcessEndsTheRun) {
  TempDir tmp;
  const pid_t procman = startProcmanWith(
      tmp, "  - {name: sim, command: " + kChild + ", args: [--heartbeat, sim, --pidfile, " +
               tmp.path() + "/sim.pid], ready: {heartbeat: sim}, ends_run: true, " +
               "heartbeat_timeout_s: 1}\n");
  ASSERT_TRUE(waitForFile(tmp.path() + "/sim.pid", milliseconds(5000)))
      << readFile(tmp.path() + "/procman.out");
  std::this_thread::sleep_for(milliseconds(300));  // ready and heartbeating
  const pid_t sim = readPid(tmp.path() + "/sim.pid");
  ASSERT_EQ(kill(sim, SIGSTOP), 0);
  const int status = waitExit(procman, milliseconds(10000));
  const std::string log = readFile(tmp.path() + "/procman.out");
  ASSERT_NE(status, -1) << "jolt-procman still waiting after SIGSTOP of the ends_run process\n"
                        << log;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0) << log;
  EXPECT_NE(log.find("hung"), std::string::npos) << log;
  EXPECT_TRUE(waitGone(sim, milliseconds(1000)));
}

TEST(JoltProcman, EmptyProcessListExitsWithTheConfigErrorCode) {
  TempDir tmp;
  const std::string config = tmp.path() + "/empty.yaml";
  std::ofstream(config) << "processes: []\n";
  std::string out;
  EXPECT_EQ(runCommand("timeout 10 " + kProcman + " --config " + config + " --run-dir " +
                           tmp.path() + "/run --until-run-end",
                       &out),
            kConfigErrorExit)
      << out;
  EXPECT_NE(out.find("processes"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(runCommand(kProcman + " --bogus", &out), kConfigErrorExit) << out;
}

TEST(JoltProcman, UntilRunEndExitsWithTheEndingProcessStatus) {
  TempDir tmp;
  const std::string config = tmp.path() + "/group.yaml";
  std::ofstream(config) << "processes:\n"
                        << "  - {name: idle, command: " << kChild << "}\n"
                        << "  - {name: sim, command: " << kChild
                        << ", args: [--exit-after-ms, '200'], ends_run: true, start_order: 1}\n";
  std::string out;
  const auto t0 = Clock::now();
  EXPECT_EQ(runCommand(kProcman + " --config " + config + " --run-dir " + tmp.path() +
                           "/run --until-run-end",
                       &out),
            0)
      << out;
  EXPECT_LT(Clock::now() - t0, test_assets::kTestTimeFactor * milliseconds(3000));
  EXPECT_NE(out.find("run ended: sim finished"), std::string::npos) << out;
}

}  // namespace
}  // namespace jolt::procman

namespace jolt::procman {
namespace {

TEST(Launch, RunsAScenarioThroughProcmanAndWritesTheRunFolder) {
  TempDir tmp;
  const std::string run_dir = tmp.path() + "/run";
  std::string out;
  const std::string command = std::string("JOLT_IN_NETNS=1 JOLT_BUILD_DIR=") + JOLT_BINARY_DIR +
                              " " + JOLT_SOURCE_DIR + "/tools/launch " + JOLT_SOURCE_DIR +
                              "/configs/test_launch.yaml --headless --duration 5 --run-dir " +
                              run_dir;
  const auto t0 = Clock::now();
  ASSERT_EQ(runCommand(command, &out), 0) << out;
  EXPECT_LT(Clock::now() - t0, test_assets::kTestTimeFactor * milliseconds(10000));
  for (const char* file : {"config.yaml", "versions.txt", "lcmlog.00", "output/sim.log",
                           "output/logger.log", "output/worker.log", "report.txt", "procman.log"}) {
    EXPECT_TRUE(std::filesystem::exists(run_dir + "/" + file)) << file << "\n" << out;
  }
  const std::string report = readFile(run_dir + "/report.txt");
  EXPECT_NE(report.find("== Channels"), std::string::npos) << report;
  EXPECT_NE(report.find("PROCMAN_STATUS"), std::string::npos) << report;
  EXPECT_NE(report.find("sim: "), std::string::npos) << "the sim's heartbeats\n" << report;
  EXPECT_NE(report.find("localhost/sim"), std::string::npos) << report;
  EXPECT_NE(readFile(run_dir + "/output/sim.log").find("stdout line 1"), std::string::npos);
  EXPECT_NE(readFile(run_dir + "/versions.txt").find("jolt-procman"), std::string::npos);
  EXPECT_NE(out.find("run ended: sim finished"), std::string::npos) << out;
}

// Defect (issue 22): with --headless a process's config error showed only as "crashed" (and was
// retried). tools/launch exits 78 and shows the process's own message.
TEST(Launch, HeadlessShowsTheConfigErrorOfAProcess) {
  TempDir tmp;
  const std::string config = tmp.path() + "/bad_logger.yaml";
  std::ofstream(config) << R"(scenario: {name: bad_logger}
processes:
  - name: logger
    command: ${JOLT_BUILD_DIR}/bin/jolt-logger
    args: [--config, '${CONFIG}', --output, '${RUN_DIR}/lcmlog']
    ready: {heartbeat: logger}
    restart: {max: 3, backoff_initial_s: 0.1}
  - name: sim
    command: ${JOLT_BUILD_DIR}/bin/jolt-procman-test-child
    args: [--exit-after-ms, '800']
    depends: [logger]
    ends_run: true
logger:
  max_file_mb: -5
)";
  const std::string run_dir = tmp.path() + "/run";
  std::string out;
  const int status = runCommand(std::string("JOLT_IN_NETNS=1 JOLT_BUILD_DIR=") + JOLT_BINARY_DIR +
                                    " " + JOLT_SOURCE_DIR + "/tools/launch " + config +
                                    " --headless --duration 1 --run-dir " + run_dir,
                                &out);
  EXPECT_EQ(status, kConfigErrorExit) << out;
  EXPECT_NE(out.find("logger.max_file_mb"), std::string::npos) << out;
  EXPECT_NE(out.find("not restarted"), std::string::npos) << out;
  EXPECT_NE(out.find("launch: run ended: logger failed (config error"), std::string::npos)
      << "the reason, last\n"
      << out;
  EXPECT_EQ(countOf(readFile(run_dir + "/output/logger.log"), "started pid"), 1)
      << readFile(run_dir + "/output/logger.log");
}

TEST(Launch, RejectsBadArgumentsClearly) {
  std::string out;
  EXPECT_EQ(runCommand(std::string(JOLT_SOURCE_DIR) + "/tools/launch configs/nosuch.yaml", &out),
            kConfigErrorExit);
  EXPECT_NE(out.find("nosuch.yaml"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(runCommand(std::string(JOLT_SOURCE_DIR) + "/tools/launch " + JOLT_SOURCE_DIR +
                           "/configs/test_launch.yaml --duration abc",
                       &out),
            kConfigErrorExit);
  EXPECT_NE(out.find("'abc'"), std::string::npos) << out;
}

TEST(Spy, PutsTheTypesJarOnTheClassPath) {
  std::string out;
  ASSERT_EQ(
      runCommand(std::string("JOLT_SPY_DRY_RUN=1 JOLT_BUILD_DIR=") + JOLT_BINARY_DIR + " " +
                     JOLT_SOURCE_DIR + "/tools/spy --lcm-url 'udpm://239.255.76.67:7667?ttl=0'",
                 &out),
      0)
      << out;
  EXPECT_NE(out.find(std::string(JOLT_BINARY_DIR) + "/lcmtypes/jolt_lcmtypes.jar"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("--lcm-url=udpm://239.255.76.67:7667?ttl=0"), std::string::npos) << out;
}

}  // namespace
}  // namespace jolt::procman
