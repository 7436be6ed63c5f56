// Issue 22 defect 3 end to end: jolt-controller (a real process) keeps commanding a jolt-sim
// that is stopped and started again, over real UDP multicast inside a private network namespace
// (tools/netns-run). Before the session id, the controller rejected every state of the new
// simulator until its seq passed the old one: the drives braked for the whole second run.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "jolt/lcmio/bus.h"

extern char** environ;

namespace jolt {
namespace {

using jolt_msgs::robot_state_t;
using Clock = std::chrono::steady_clock;

pid_t spawn(const char* exe, std::vector<std::string> args) {
  args.insert(args.begin(), exe);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, exe, nullptr, nullptr, argv.data(), environ), 0) << exe;
  return pid;
}

std::string writeConfig() {
  const std::string path = testing::TempDir() + "/restart.yaml";
  std::ofstream(path) << "sim:\n  scene: " << JOLT_BINARY_DIR << "/assets/panda_scene.xml\n"
                      << "  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\n"
                         "  heartbeat_period_ms: 100\n"
                         "controller:\n  robot_urdf: panda.urdf\n  law: joint_hold\n"
                         "  joint_hold:\n    stiffness: [50, 50, 50, 50, 20, 20, 10]\n"
                         "    damping: [10, 10, 10, 10, 4, 4, 2]\n";
  return path;
}

struct SimRun {
  int64_t states = 0, braking = 0, session = 0, last_seq = -1;
  int exit_code = -1;
};

int64_t counter(const jolt_msgs::heartbeat_t& hb, const std::string& name) {
  for (const auto& c : hb.counters) {
    if (c.name == name) return c.value;
  }
  return 0;
}

class ControllerRestart : public ::testing::TestWithParam<const char*> {};

TEST_P(ControllerRestart, Issue22Defect3ControllerFollowsARestartedSimulator) {
  const std::string mode = GetParam();
  const std::string config = writeConfig();
  lcmio::Bus bus;  // LCM_DEFAULT_URL from tools/netns-run
  SimRun* current = nullptr;
  bus.subscribe<robot_state_t>(
      "ROBOT_STATE", [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
        if (!current || s.seq == current->last_seq) return;
        ++current->states;
        current->last_seq = s.seq;
        current->session = s.session_id;
        current->braking += s.command_state == robot_state_t::COMMAND_BRAKING;
      });
  jolt_msgs::heartbeat_t controller_heartbeat;
  bus.subscribe<jolt_msgs::heartbeat_t>(
      "HEARTBEAT", [&](const jolt_msgs::heartbeat_t& hb, const lcmio::ReceiveInfo&) {
        if (hb.process == "controller") controller_heartbeat = hb;
      });
  const pid_t controller = spawn(JOLT_CONTROLLER_EXE, {"--config", config, "--" + mode});
  // The controller's first heartbeat: it is subscribed.
  const auto ready_deadline = Clock::now() + std::chrono::seconds(20);
  while (controller_heartbeat.process.empty() && Clock::now() < ready_deadline) {
    bus.handleOnce(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(controller_heartbeat.process.empty()) << "no controller heartbeat";
  SimRun runs[2];
  for (SimRun& run : runs) {
    current = &run;
    // 1.5 s each: the first run's last seq (1500) is beyond the plausibility window (1000), so
    // without sessions (lock-step keeps its id) the restart is a far jump that resyncs.
    const pid_t sim = spawn(JOLT_SIM_EXE, {"--config", config, "--" + mode, "--duration", "1.5"});
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (Clock::now() < deadline) {
      bus.handleOnce(std::chrono::milliseconds(5));
      int status = 0;
      if (waitpid(sim, &status, WNOHANG) == sim) {
        run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        break;
      }
    }
    if (run.exit_code < 0) {  // not done in time: do not leave it running
      kill(sim, SIGKILL);
      waitpid(sim, nullptr, 0);
    }
    bus.handleUntil(Clock::now() + std::chrono::milliseconds(100));
  }
  // Let the controller's heartbeat (1 Hz) report the counters of the second run.
  bus.handleUntil(Clock::now() + std::chrono::milliseconds(1200));
  kill(controller, SIGTERM);
  waitpid(controller, nullptr, 0);
  for (const SimRun& run : runs) {
    EXPECT_EQ(run.exit_code, 0);  // lock-step: only reachable with the controller answering
    // UDP may drop some states on their way to this test process on a loaded machine.
    EXPECT_GT(run.states, 750);
  }
  // Before the fix every state of the second run braked. Real time also brakes on start-up and
  // on the overruns of a loaded machine (stale states), so only a majority is asserted there.
  if (mode == "realtime") {
    EXPECT_LT(runs[1].braking, runs[1].states / 2) << "states braked after the restart";
  } else {
    EXPECT_LE(runs[1].braking, 5) << "lock-step: states braked after the restart";
  }
  if (mode == "realtime") {
    EXPECT_NE(runs[0].session, runs[1].session) << "a restarted simulator is a new session";
    EXPECT_EQ(counter(controller_heartbeat, "session_changes"), 1);
  } else {
    EXPECT_EQ(runs[0].session, runs[1].session) << "lock-step: the scenario's digest";
    EXPECT_EQ(counter(controller_heartbeat, "state_resyncs"), 1);
  }
  std::printf("%s: braked %lld of %lld, then %lld of %lld after the restart\n", mode.c_str(),
              static_cast<long long>(runs[0].braking), static_cast<long long>(runs[0].states),
              static_cast<long long>(runs[1].braking), static_cast<long long>(runs[1].states));
}

INSTANTIATE_TEST_SUITE_P(Modes, ControllerRestart, ::testing::Values("realtime", "lockstep"));

}  // namespace
}  // namespace jolt
