// External wrenches through the node (issue 16, seed 003 compliance tests), over memq://:
// SIM_CONTROL APPLY_WRENCH pushes a link for exactly its steps and SIM_TRUTH records it with
// tau_external; bad pushes are rejected, counted and named; `sim.disturbances` parses, names
// bad keys and bodies, fires at its sim time, and lock-step runs give identical SIM_TRUTH.
#include <gtest/gtest.h>

#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sim_node_test_util.h"

namespace jolt::sim_node {
namespace {

using jolt_msgs::robot_state_t;
using jolt_msgs::sim_control_t;
using jolt_msgs::sim_truth_t;
using test::GravityModel;
using test::torqueCommand;

std::string pandaYaml(const std::string& sim_lines) {
  return "sim:\n  scene: " + std::string(JOLT_BINARY_DIR) +
         "/assets/panda_scene.xml\n"
         "  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\n"
         "  heartbeat_period_ms: 50\n" +
         sim_lines;
}

SimNodeConfig parseSim(const std::string& sim_lines) {
  return parseConfig(config::loadString(pandaYaml(sim_lines), "push.yaml"));
}

std::string configError(const std::string& sim_lines) {
  try {
    parseSim(sim_lines);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

sim_control_t wrenchCommand(const std::string& body, double fy, double duration) {
  sim_control_t msg{};
  msg.command = sim_control_t::COMMAND_APPLY_WRENCH;
  msg.orientation[0] = 1;
  msg.body_name = body;
  msg.force[1] = fy;
  msg.point[2] = 0.05;
  msg.duration = duration;
  return msg;
}

// Encoded SIM_TRUTH stream of a lock-step run, and the seqs whose truth carried a wrench.
struct TruthRun {
  uint64_t hash = 1469598103934665603ull;
  std::vector<int64_t> pushed_seqs;
  std::vector<int64_t> pushed_utimes;
  std::vector<int32_t> steps_left;
  std::vector<sim_truth_t> pushed;
  std::string last_status;
  int64_t wrench_commands = 0, wrench_rejected = 0, sim_control_rejected = 0;
};

// Lock-step run with a gravity-compensating controller; `control(seq)` may publish SIM_CONTROL
// before the command answering state seq.
template <class Control>
TruthRun runLockstep(SimNodeConfig config, double duration, Control control) {
  config.mode = Mode::kLockstep;
  config.duration = duration;
  lcmio::Bus bus("memq://");
  SimNode node(config, bus);
  GravityModel gravity(node.simulator().model());
  TruthRun run;
  bus.subscribe<sim_truth_t>("SIM_TRUTH", [&](const sim_truth_t& t, const lcmio::ReceiveInfo&) {
    std::vector<uint8_t> buffer(t.getEncodedSize());
    t.encode(buffer.data(), 0, static_cast<int>(buffer.size()));
    for (uint8_t byte : buffer) run.hash = (run.hash ^ byte) * 1099511628211ull;
    if (t.num_wrenches > 0) {
      run.pushed_seqs.push_back(t.seq);
      run.pushed_utimes.push_back(t.utime);
      run.steps_left.push_back(t.wrenches[0].steps_left);
      run.pushed.push_back(t);
    }
  });
  bus.subscribe<jolt_msgs::heartbeat_t>(
      "HEARTBEAT", [&](const jolt_msgs::heartbeat_t& hb, const lcmio::ReceiveInfo&) {
        run.last_status = hb.status;
      });
  bus.subscribe<robot_state_t>(
      "ROBOT_STATE", [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
        control(bus, s.seq);
        bus.publish("ROBOT_COMMAND", torqueCommand(s, gravity.torque(s.q)));
      });
  EXPECT_EQ(node.run(), 0);
  bus.handlePending();
  EXPECT_EQ(node.counter("lockstep_timeouts"), 0);
  run.wrench_commands = node.counter("wrench_commands");
  run.wrench_rejected = node.counter("wrench_rejected");
  run.sim_control_rejected = node.counter("sim_control_rejected");
  return run;
}

TEST(SimNodeWrench, SimControlPushesALinkForItsStepsAndTruthRecordsTauExternal) {
  bool sent = false;
  const TruthRun run = runLockstep(parseSim(""), 0.05, [&](lcmio::Bus& bus, int64_t seq) {
    if (seq != 10 || sent) return;  // states are re-published: send once
    sent = true;
    bus.publish("SIM_CONTROL", wrenchCommand("panda_link7", 10.0, 0.005));
  });
  // Received while the node waits for the answer to state 10: acts on steps 10..14, i.e. the
  // truths of states 11..15, counting down.
  EXPECT_EQ(run.pushed_seqs, (std::vector<int64_t>{11, 12, 13, 14, 15}));
  EXPECT_EQ(run.steps_left, (std::vector<int32_t>{4, 3, 2, 1, 0}));
  ASSERT_FALSE(run.pushed.empty());
  const sim_truth_t& first = run.pushed[0];
  EXPECT_EQ(first.wrenches[0].body, "panda_link7");
  EXPECT_EQ(first.wrenches[0].force[1], 10.0);
  EXPECT_EQ(first.wrenches[0].point[2], 0.05);
  EXPECT_NEAR(first.wrenches[0].time_left, 0.004, 1e-12);
  ASSERT_EQ(first.num_joints, 7);
  ASSERT_EQ(first.tau_external.size(), 7u);
  // A sideways push on the hand turns joint 1 (about world z) by about -|F| x reach.
  EXPECT_GT(std::abs(first.tau_external[0]), 1.0);
  EXPECT_EQ(run.wrench_commands, 1);
  EXPECT_EQ(run.sim_control_rejected, 0);
}

TEST(SimNodeWrench, BadPushesAreRejectedCountedAndNamed) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  bool sent = false;
  const TruthRun run = runLockstep(parseSim(""), 0.02, [&](lcmio::Bus& bus, int64_t seq) {
    if (seq != 5 || sent) return;
    sent = true;
    bus.publish("SIM_CONTROL", wrenchCommand("no_such_body", 1.0, 0.01));
    bus.publish("SIM_CONTROL", wrenchCommand("panda_link3", nan, 0.01));
    bus.publish("SIM_CONTROL", wrenchCommand("panda_link3", 1.0, -1.0));
    bus.publish("SIM_CONTROL", wrenchCommand("panda_link3", 1.0, 1e6));
    sim_control_t clear{};
    clear.command = sim_control_t::COMMAND_CLEAR_WRENCH;
    clear.body_name = "not_a_body_either";
    bus.publish("SIM_CONTROL", clear);
    bus.publish("SIM_CONTROL", wrenchCommand("panda_link3", 2e4, 0.01));  // the last culprit
  });
  EXPECT_TRUE(run.pushed_seqs.empty()) << "nothing rejected reaches the physics";
  EXPECT_EQ(run.wrench_rejected, 6);
  EXPECT_EQ(run.sim_control_rejected, 6);
  EXPECT_EQ(run.wrench_commands, 0);
  // The stopping heartbeat names the last culprit.
  EXPECT_NE(run.last_status.find("on body 'panda_link3': |force| = 20000 N exceeds 10000 N"),
            std::string::npos)
      << run.last_status;
}

const char* kSchedule =
    "  disturbances:\n"
    "    - {body: panda_link6, force: [0, 0, -20], point: [0, 0, 0.05], start: 0.0301,\n"
    "       duration: 0.01}\n"
    "    - {body: box, force: [0, 3, 0], torque: [0, 0, 0.2], start: 0.005, duration: 0.002}\n";

TEST(SimNodeWrench, DisturbancesParseAndBadOnesNameTheKey) {
  const SimNodeConfig config = parseSim(kSchedule);
  ASSERT_EQ(config.sim.disturbances.size(), 2u);
  const sim::Disturbance& d = config.sim.disturbances[0];
  EXPECT_EQ(d.wrench.body, "panda_link6");
  EXPECT_EQ(d.wrench.force[2], -20.0);
  EXPECT_EQ(d.wrench.point[2], 0.05);
  EXPECT_EQ(d.wrench.torque[0], 0.0);
  EXPECT_DOUBLE_EQ(d.start, 0.0301);
  EXPECT_DOUBLE_EQ(d.wrench.duration, 0.01);
  EXPECT_EQ(config.sim.disturbances[1].wrench.torque[2], 0.2);

  const std::string typo =
      configError("  disturbances: [{body: box, forse: [1, 0, 0], start: 0, duration: 1}]\n");
  EXPECT_NE(typo.find("forse"), std::string::npos) << typo;
  const std::string no_start =
      configError("  disturbances: [{body: box, force: [1, 0, 0], duration: 1}]\n");
  EXPECT_NE(no_start.find("start"), std::string::npos) << no_start;
  const std::string huge =
      configError("  disturbances: [{body: box, force: [1e9, 0, 0], start: 0, duration: 1}]\n");
  EXPECT_NE(huge.find("force"), std::string::npos) << huge;
  EXPECT_NE(huge.find("disturbances[0].force[0]"), std::string::npos) << huge;
  EXPECT_NE(huge.find("'1e9'"), std::string::npos) << huge;
  const std::string zero =
      configError("  disturbances: [{body: box, force: [1, 0, 0], start: 0, duration: 0}]\n");
  EXPECT_NE(zero.find("duration"), std::string::npos) << zero;
  const std::string wrong_size =
      configError("  disturbances: [{body: box, force: [1, 0], start: 0, duration: 1}]\n");
  EXPECT_NE(wrong_size.find("force"), std::string::npos) << wrong_size;

  // A body the model lacks fails at start-up, naming the entry and the body.
  const SimNodeConfig unknown =
      parseSim("  disturbances: [{body: nope, force: [1, 0, 0], start: 0, duration: 1}]\n");
  lcmio::Bus bus("memq://");
  try {
    SimNode node(unknown, bus);
    FAIL() << "unknown body accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("disturbances[0] on body 'nope'"), std::string::npos)
        << e.what();
  }
}

TEST(SimNodeWrench, ScheduleFiresAtItsSimTimeAndLockstepRunsAreIdentical) {
  auto none = [](lcmio::Bus&, int64_t) {};
  const TruthRun first = runLockstep(parseSim(kSchedule), 0.06, none);
  const TruthRun second = runLockstep(parseSim(kSchedule), 0.06, none);
  // The box push: steps starting at 5, 6 ms (truth stamps 6, 7 ms); the link push: start 30.1
  // ms -> the step starting at 30 ms, 10 steps (truth stamps 31..40 ms).
  std::vector<int64_t> expected{6000, 7000};
  for (int64_t t = 31000; t <= 40000; t += 1000) expected.push_back(t);
  EXPECT_EQ(first.pushed_utimes, expected);
  ASSERT_EQ(first.pushed.size(), expected.size());
  EXPECT_EQ(first.pushed[0].wrenches[0].body, "box");
  for (double tau : first.pushed[0].tau_external) EXPECT_EQ(tau, 0.0) << "the box is no joint";
  EXPECT_EQ(first.pushed[2].wrenches[0].body, "panda_link6");
  EXPECT_GT(std::abs(first.pushed[2].tau_external[1]), 1.0) << "20 N down on the wrist: joint 2";
  EXPECT_EQ(first.hash, second.hash) << "lock-step SIM_TRUTH streams must be bit-identical";
  const TruthRun other = runLockstep(
      parseSim("  disturbances:\n"
               "    - {body: panda_link6, force: [0, 0, -20.001], point: [0, 0, 0.05],\n"
               "       start: 0.0301, duration: 0.01}\n"
               "    - {body: box, force: [0, 3, 0], torque: [0, 0, 0.2], start: 0.005,\n"
               "       duration: 0.002}\n"),
      0.06, none);
  EXPECT_NE(first.hash, other.hash) << "the hash must see the push";
}

}  // namespace
}  // namespace jolt::sim_node
