// SimNode over memq:// (in-process LCM): the sim behaves like a torque-controlled arm.
#include <gtest/gtest.h>

#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <cmath>
#include <limits>

#include "sim_node_test_util.h"

namespace jolt::sim_node {
namespace {

using jolt_msgs::robot_command_t;
using jolt_msgs::robot_state_t;
using test::GravityModel;
using test::pandaConfig;
using test::torqueCommand;

uint64_t fnv1a(uint64_t hash, const void* data, size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
  return hash;
}

struct StreamResult {
  uint64_t hash = 1469598103934665603ull;
  int64_t states = 0;
  int64_t last_seq = -1;
};

// Runs the node in lock-step for `duration` with a scripted controller (gravity compensation
// plus a sine on every joint) and hashes the encoded ROBOT_STATE stream.
StreamResult runLockstep(double amplitude, double duration) {
  lcmio::Bus bus("memq://");
  SimNode node(pandaConfig(Mode::kLockstep, duration), bus);
  GravityModel gravity(node.simulator().model());
  StreamResult result;
  bus.subscribe<robot_state_t>("ROBOT_STATE",
                               [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
                                 std::vector<uint8_t> buffer(s.getEncodedSize());
                                 s.encode(buffer.data(), 0, static_cast<int>(buffer.size()));
                                 result.hash = fnv1a(result.hash, buffer.data(), buffer.size());
                                 ++result.states;
                                 result.last_seq = s.seq;
                                 std::vector<double> tau = gravity.torque(s.q);
                                 for (size_t i = 0; i < tau.size(); ++i)
                                   tau[i] += amplitude * std::sin(0.02 * s.seq + i);
                                 bus.publish("ROBOT_COMMAND", torqueCommand(s, tau));
                               });
  EXPECT_EQ(node.run(), 0);
  bus.handlePending();  // the last state and heartbeat are still queued
  EXPECT_EQ(node.counter(sim::kReasonBraking), 0);
  EXPECT_EQ(node.counter("lockstep_timeouts"), 0);
  return result;
}

TEST(SimNode, LockstepGivesIdenticalStateStreams) {
  const StreamResult first = runLockstep(3.0, 0.5);
  const StreamResult second = runLockstep(3.0, 0.5);
  EXPECT_EQ(first.states, 501);  // states 0..500
  EXPECT_EQ(first.last_seq, 500);
  EXPECT_EQ(first.hash, second.hash);
  EXPECT_NE(first.hash, runLockstep(3.001, 0.5).hash) << "the hash must see a changed command";
}

TEST(SimNode, LockstepAppliesTheCommandAnsweringEachState) {
  lcmio::Bus bus("memq://");
  SimNode node(pandaConfig(Mode::kLockstep, 1.0), bus);
  GravityModel gravity(node.simulator().model());
  std::vector<double> q0;
  double max_deviation = 0;
  int clamped = 0;
  bus.subscribe<robot_state_t>(
      "ROBOT_STATE", [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
        if (q0.empty()) q0 = s.q;
        for (size_t i = 0; i < s.q.size(); ++i)
          max_deviation = std::max(max_deviation, std::abs(s.q[i] - q0[i]));
        if (s.seq > 0) {
          EXPECT_NE(int{s.command_state}, int{robot_state_t::COMMAND_BRAKING}) << s.seq;
          clamped += s.command_state == robot_state_t::COMMAND_CLAMPED;
        }
        bus.publish("ROBOT_COMMAND", torqueCommand(s, gravity.torque(s.q)));
      });
  node.run();
  bus.handlePending();  // the last state and heartbeat are still queued
  EXPECT_LT(max_deviation, 1e-3) << "gravity compensation holds every joint [rad]";
  EXPECT_EQ(clamped, 0);
}

// Sends `bad` as the answer to state 5 and checks the reason on the HEARTBEAT counters.
void expectRejected(const std::function<void(robot_command_t&)>& spoil, const char* reason) {
  SCOPED_TRACE(reason);
  lcmio::Bus bus("memq://");
  SimNodeConfig config = pandaConfig(Mode::kLockstep, 0.01);
  SimNode node(config, bus);
  GravityModel gravity(node.simulator().model());
  jolt_msgs::heartbeat_t last_heartbeat;
  bool braked_at_6 = false;
  bus.subscribe<jolt_msgs::heartbeat_t>(
      "HEARTBEAT",
      [&](const jolt_msgs::heartbeat_t& hb, const lcmio::ReceiveInfo&) { last_heartbeat = hb; });
  bus.subscribe<robot_state_t>("ROBOT_STATE",
                               [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
                                 robot_command_t cmd = torqueCommand(s, gravity.torque(s.q));
                                 if (s.seq == 6)
                                   braked_at_6 = s.command_state == robot_state_t::COMMAND_BRAKING;
                                 if (s.seq == 5) spoil(cmd);
                                 bus.publish("ROBOT_COMMAND", cmd);
                               });
  node.run();
  bus.handlePending();  // the last state and heartbeat are still queued
  EXPECT_EQ(node.counter(reason), 1);
  EXPECT_EQ(test::heartbeatCounter(last_heartbeat, reason), 1) << "final HEARTBEAT counter";
  EXPECT_NE(last_heartbeat.status.find(reason), std::string::npos) << last_heartbeat.status;
  if (std::string(reason) != sim::kReasonClamped) {
    EXPECT_TRUE(braked_at_6) << "no valid command for state 5: the drives brake";
  }
}

TEST(SimNode, EachBadCommandIsRejectedWithItsReason) {
  expectRejected([](robot_command_t& c) { c.tau_feedforward[2] = std::nan(""); },
                 sim::kReasonNonFinite);
  expectRejected(
      [](robot_command_t& c) { c.tau_feedforward[0] = std::numeric_limits<double>::infinity(); },
      sim::kReasonNonFinite);
  expectRejected(
      [](robot_command_t& c) {
        c.num_joints = 6;
        for (auto* v :
             {&c.tau_feedforward, &c.q_desired, &c.qd_desired, &c.stiffness, &c.damping}) {
          v->pop_back();
        }
      },
      sim::kReasonJointCount);
  expectRejected([](robot_command_t& c) { c.mode = 9; }, sim::kReasonBadMode);
  expectRejected([](robot_command_t& c) { c.tau_feedforward[6] = 50.0; }, sim::kReasonClamped);
}

TEST(SimNode, StaleCommandsAreLateAndTheTimeoutBrakes) {
  lcmio::Bus bus("memq://");
  SimNodeConfig config = pandaConfig(Mode::kLockstep, 0.02);
  config.lockstep_timeout_ms = 2.0;
  SimNode node(config, bus);
  GravityModel gravity(node.simulator().model());
  int braking = 0;
  bus.subscribe<robot_state_t>(
      "ROBOT_STATE", [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
        braking += s.command_state == robot_state_t::COMMAND_BRAKING && s.seq > 0;
        // Answer every state with the previous state's seq: always one step late.
        robot_command_t cmd = torqueCommand(s, gravity.torque(s.q));
        cmd.state_seq = s.seq - 1;
        bus.publish("ROBOT_COMMAND", cmd);
      });
  node.run();
  bus.handlePending();  // the last state and heartbeat are still queued
  EXPECT_EQ(node.simulator().seq(), 20);
  EXPECT_GE(node.counter(sim::kReasonLate), 19);
  EXPECT_EQ(node.counter("lockstep_timeouts"), 20);
  EXPECT_EQ(braking, 20);
}

TEST(SimNode, WithoutCommandsTheArmBrakesInsteadOfFalling) {
  lcmio::Bus bus("memq://");
  SimNode node(pandaConfig(Mode::kFast, 1.0), bus);
  std::vector<double> q0 = node.simulator().state().q;
  int braking = 0, states = 0;
  bus.subscribe<robot_state_t>("ROBOT_STATE",
                               [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
                                 ++states;
                                 braking += s.command_state == robot_state_t::COMMAND_BRAKING;
                               });
  node.run();
  bus.handlePending();  // the last state and heartbeat are still queued
  EXPECT_EQ(states, 1001);
  EXPECT_EQ(braking, states);
  EXPECT_EQ(node.counter(sim::kReasonBraking), 1000);
  for (size_t i = 0; i < q0.size(); ++i) {
    EXPECT_NEAR(node.simulator().state().q[i], q0[i], 0.05) << "joint " << i << " [rad] after 1 s";
  }
}

TEST(SimNode, LateJoiningControllerSeesTheRepublishedState) {
  lcmio::Bus bus("memq://");
  SimNodeConfig config = pandaConfig(Mode::kLockstep, 0.005);
  config.lockstep_republish_ms = 5;
  SimNode node(config, bus);
  GravityModel gravity(node.simulator().model());
  int seen_state0 = 0;
  bus.subscribe<robot_state_t>(
      "ROBOT_STATE", [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
        if (s.seq == 0 && ++seen_state0 < 3) return;  // "not started yet": ignore the first two
        bus.publish("ROBOT_COMMAND", torqueCommand(s, gravity.torque(s.q)));
      });
  node.run();
  bus.handlePending();  // the last state and heartbeat are still queued
  EXPECT_EQ(seen_state0, 3);
  EXPECT_GE(node.counter("lockstep_republished"), 2);
  EXPECT_EQ(node.counter("lockstep_timeouts"), 0);
  EXPECT_EQ(node.simulator().seq(), 5);
}

TEST(SimNode, SimControlPausesStepsResetsAndMovesObjects) {
  lcmio::Bus bus("memq://");
  SimNode node(pandaConfig(Mode::kFast, 0.0), bus);
  std::vector<int64_t> seqs;
  bool sent = false;
  jolt_msgs::sim_truth_t last_truth;
  bus.subscribe<jolt_msgs::sim_truth_t>(
      "SIM_TRUTH",
      [&](const jolt_msgs::sim_truth_t& t, const lcmio::ReceiveInfo&) { last_truth = t; });
  auto control = [&](int8_t command, int32_t steps = 0) {
    jolt_msgs::sim_control_t msg{};
    msg.command = command;
    msg.num_steps = steps;
    msg.orientation[0] = 1;
    bus.publish("SIM_CONTROL", msg);
  };
  bus.subscribe<robot_state_t>("ROBOT_STATE",
                               [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
                                 if (seqs.empty() || seqs.back() != s.seq) seqs.push_back(s.seq);
                                 if (!sent) {
                                   sent = true;
                                   control(jolt_msgs::sim_control_t::COMMAND_PAUSE);
                                   control(jolt_msgs::sim_control_t::COMMAND_STEP, 3);
                                   jolt_msgs::sim_control_t pose{};
                                   pose.command = jolt_msgs::sim_control_t::COMMAND_SET_OBJECT_POSE;
                                   pose.object_name = "box";
                                   pose.position[0] = 0.4;
                                   pose.position[1] = 0.2;
                                   pose.position[2] = 0.3;
                                   pose.orientation[0] = 1;
                                   bus.publish("SIM_CONTROL", pose);
                                   jolt_msgs::sim_control_t bad = pose;
                                   bad.object_name = "table";
                                   bus.publish("SIM_CONTROL", bad);
                                 }
                                 if (s.seq == 3) {
                                   control(jolt_msgs::sim_control_t::COMMAND_RESET);
                                 }
                                 if (s.seq == 4)
                                   control(jolt_msgs::sim_control_t::COMMAND_SHUTDOWN);
                               });
  EXPECT_EQ(node.run(), 0);
  bus.handlePending();
  // 0, then three single steps while paused, then the reset publishes state 4.
  ASSERT_GE(seqs.size(), 5u);
  EXPECT_EQ(std::vector<int64_t>(seqs.begin(), seqs.begin() + 5),
            (std::vector<int64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(node.counter("resets"), 1);
  EXPECT_EQ(node.counter("sim_control_rejected"), 1);
  // After the reset the box is back in its initial pose.
  ASSERT_EQ(last_truth.num_objects, 1);
  EXPECT_NEAR(last_truth.objects[0].position[2], 0.06, 1e-6);
}

TEST(SimNode, SynchronousCamerasRenderAtTheirSimRate) {
  lcmio::Bus bus("memq://");
  SimNodeConfig config = pandaConfig(Mode::kFast, 0.2);
  config.cameras.push_back({"cam_top", "CAMERA_cam_top", 160, 120, 10.0});
  SimNode node(config, bus);
  std::vector<jolt_msgs::camera_image_t> frames;
  bus.subscribe<jolt_msgs::camera_image_t>(
      "CAMERA_cam_top",
      [&](const jolt_msgs::camera_image_t& f, const lcmio::ReceiveInfo&) { frames.push_back(f); });
  node.run();
  bus.handlePending();           // the last state and heartbeat are still queued
  ASSERT_EQ(frames.size(), 3u);  // t = 0, 0.1, 0.2 s
  EXPECT_EQ(frames[1].utime, 100'000);
  EXPECT_EQ(frames[1].seq, 1);
  EXPECT_EQ(frames[0].width, 160);
  EXPECT_EQ(frames[0].size, 160 * 120 * 3);
  EXPECT_NEAR(frames[0].fy, 60.0 / std::tan(22.5 * M_PI / 180.0), 1e-9);
  EXPECT_NEAR(frames[0].cx, 79.5, 1e-12);
  EXPECT_NEAR(frames[0].camera_position[2], 1.3, 1e-9);
}

TEST(SimNode, BadConfigsNameTheKey) {
  auto error = [](const std::string& sim_section) -> std::string {
    try {
      parseConfig(config::loadString("sim:\n" + sim_section, "bad.yaml"));
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("  scene: x.xml\n  tiemstep: 0.001\n").find("tiemstep"), std::string::npos);
  EXPECT_NE(error("  scene: x.xml\n  mode: turbo\n").find("turbo"), std::string::npos);
  EXPECT_NE(error("  scene: x.xml\n  timestep: -1\n").find("timestep"), std::string::npos);
  EXPECT_NE(error("  mode: fast\n").find("scene"), std::string::npos);
  EXPECT_NE(error("  scene: x.xml\n  qd_max: [1, 0]\n").find("qd_max[1]"), std::string::npos);
  EXPECT_NE(error("  scene: x.xml\n  cameras: [{name: c, fps: 3}]\n").find("fps"),
            std::string::npos);
  // A camera that is not in the scene fails at start-up, naming it.
  SimNodeConfig config = pandaConfig(Mode::kFast, 0.0);
  config.cameras.push_back({"cam_nope", "CAMERA_cam_nope", 64, 48, 1.0});
  lcmio::Bus bus("memq://");
  try {
    SimNode node(config, bus);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cam_nope"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jolt::sim_node
