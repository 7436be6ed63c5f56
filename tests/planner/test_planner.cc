// PlannerNode on configs/governor.yaml without a network: tick rate on the state time (on seq
// multiples in lock-step), target layout for the controller tasks, bad states re-send the last
// safe targets (PLANNER_STATUS).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "planner_node.h"

namespace jolt::planner {
namespace {

const std::string kConfig = std::string(JOLT_SOURCE_DIR) + "/configs/governor.yaml";

jolt_msgs::robot_state_t readyState(int64_t utime) {
  jolt_msgs::robot_state_t state{};
  state.utime = utime;
  state.seq = utime / 1000;
  state.num_joints = 7;
  state.q = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
  state.qd.assign(7, 0.0);
  state.tau_measured.assign(7, 0.0);
  state.tau_commanded.assign(7, 0.0);
  return state;
}

TEST(PlannerNode, TicksAtTheConfiguredRateOnStateTime) {
  lcmio::Bus bus("memq://");
  PlannerNode node(config::loadFile(kConfig), bus);
  int ticks = 0;
  for (int k = 0; k < 1000; ++k) {  // 1 s of 1 kHz states, 20 Hz planner
    const auto targets = node.onState(readyState(1000 * k));
    if (!targets) continue;
    ++ticks;
    EXPECT_EQ(int{node.lastStatus().status}, int{jolt_msgs::planner_status_t::STATUS_OK})
        << node.lastStatus().message;
    ASSERT_EQ(targets->num_targets, 2);
    EXPECT_EQ(targets->targets[0].task, "ee_pose");
    EXPECT_EQ(targets->targets[0].num_position, 7);
    EXPECT_EQ(targets->targets[1].task, "posture");
    EXPECT_EQ(targets->targets[1].num_position, 7);
    EXPECT_EQ(targets->utime, 1000 * k);
  }
  EXPECT_EQ(ticks, 20);
  EXPECT_EQ(node.lastStatus().horizon, 10);
}

// Lock-step (docs/mpc.md, "Lock-step protocol"): ticks on the seq multiples of 50 from
// lockstep_start_s = 0.2 s on, each seq once (a re-published state does not tick again).
TEST(PlannerNode, LockStepTicksOnStateSeqMultiplesOnce) {
  lcmio::Bus bus("memq://");
  PlannerNode node(config::loadFile(kConfig), bus);
  node.useLockStepTiming();
  std::vector<int64_t> tick_seqs;
  for (int k = 0; k < 1000; ++k) {
    if (node.onState(readyState(1000 * k))) tick_seqs.push_back(k);
    if (k == 250) {
      EXPECT_FALSE(node.onState(readyState(1000 * k)).has_value()) << "re-published tick state";
    }
  }
  EXPECT_EQ(node.tickPeriodStates(), 50);
  ASSERT_EQ(tick_seqs.size(), 16u);
  for (size_t i = 0; i < tick_seqs.size(); ++i) EXPECT_EQ(tick_seqs[i], 200 + 50 * int64_t(i));
  EXPECT_EQ(node.nextTickSeq(0), 200);
  EXPECT_EQ(node.nextTickSeq(250), 300);
}

TEST(PlannerNode, BadStateResendsTheLastSafeTargets) {
  lcmio::Bus bus("memq://");
  PlannerNode node(config::loadFile(kConfig), bus);
  const auto good = node.onState(readyState(0));
  ASSERT_TRUE(good.has_value());
  jolt_msgs::robot_state_t bad = readyState(1000);
  bad.q[3] = std::nan("");
  const auto resent = node.onState(bad);
  ASSERT_TRUE(resent.has_value());
  EXPECT_EQ(int{node.lastStatus().status}, int{jolt_msgs::planner_status_t::STATUS_BAD_STATE});
  EXPECT_EQ(resent->targets[0].position, good->targets[0].position);
  EXPECT_EQ(node.failedTicks(), 1);
  EXPECT_EQ(node.heartbeat().counter("bad_state"), 1);
}

// Issue 22 defect 3 in the planner: one state with a spoofed utime (1e15) made every later real
// state "bad state: time went back" (no plan). It is rejected and counted; the real stream
// ticks on. A restarted simulator (new session, time from 0) restarts the tick schedule.
TEST(PlannerNodeIssue22Defect3, SpoofedStateAndRestartDoNotStopThePlanner) {
  lcmio::Bus bus("memq://");
  PlannerNode node(config::loadFile(kConfig), bus);
  ASSERT_TRUE(node.onState(readyState(0)).has_value());
  jolt_msgs::robot_state_t spoofed = readyState(1000);
  spoofed.utime = 1'000'000'000'000'000;
  spoofed.seq = 1'000'000'000'000;
  EXPECT_FALSE(node.onState(spoofed).has_value());
  EXPECT_EQ(node.heartbeat().counter("rejected_state_seq_jump"), 1);
  int ticks = 0;
  for (int k = 1; k <= 200; ++k) {
    if (node.onState(readyState(1000 * k)).has_value()) {
      ++ticks;
      EXPECT_EQ(int{node.lastStatus().status}, int{jolt_msgs::planner_status_t::STATUS_OK})
          << node.lastStatus().message;
    }
  }
  EXPECT_EQ(ticks, 4) << "20 Hz over 0.2 s of state time";
  // Restart: a new session from t = 0.
  ticks = 0;
  for (int k = 0; k <= 100; ++k) {
    jolt_msgs::robot_state_t restarted = readyState(1000 * k);
    restarted.session_id = 7;
    ticks += node.onState(restarted).has_value();
  }
  EXPECT_EQ(ticks, 2) << "ticks at 1 and 51 ms of the new session (its first state confirms it)";
  EXPECT_EQ(node.heartbeat().counter("session_changes"), 1);
  EXPECT_EQ(node.heartbeat().counter("bad_state"), 0);
}

TEST(PlannerNode, BadStateBeforeAnyPlanSendsNothing) {
  lcmio::Bus bus("memq://");
  PlannerNode node(config::loadFile(kConfig), bus);
  jolt_msgs::robot_state_t bad = readyState(0);
  bad.num_joints = 6;
  EXPECT_FALSE(node.onState(bad).has_value());
  EXPECT_EQ(int{node.lastStatus().status}, int{jolt_msgs::planner_status_t::STATUS_BAD_STATE});
}

TEST(PlannerNode, PassthroughSendsTheGoal) {
  YAML::Node yaml = config::resolvedFile(kConfig);
  yaml["planner"]["mode"] = "passthrough";
  lcmio::Bus bus("memq://");
  PlannerNode node(config::Node(yaml, kConfig, ""), bus);
  const auto targets = node.onState(readyState(0));
  ASSERT_TRUE(targets.has_value());
  EXPECT_DOUBLE_EQ(targets->targets[0].position[0], node.config().goal.position.x());
  EXPECT_EQ(node.governor(), nullptr);
}

TEST(PlannerNode, ConfigErrorsNameTheKey) {
  YAML::Node yaml = config::resolvedFile(kConfig);
  yaml["planner"]["horizn"] = 10;
  lcmio::Bus bus("memq://");
  try {
    PlannerNode node(config::Node(yaml, kConfig, ""), bus);
    FAIL() << "no error";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("horizn"), std::string::npos) << error.what();
  }
  yaml = config::resolvedFile(kConfig);
  yaml["planner"]["pose_task"] = "nope";
  EXPECT_THROW(PlannerNode(config::Node(yaml, kConfig, ""), bus), config::ConfigError);
}

}  // namespace
}  // namespace jolt::planner
