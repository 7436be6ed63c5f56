// SimNode over memq:// (in-process LCM): the sim behaves like a torque-controlled arm.
#include <gtest/gtest.h>

#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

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
  jolt_msgs::heartbeat_t last_heartbeat{};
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
        c.mode.pop_back();
        for (auto* v :
             {&c.tau_feedforward, &c.q_desired, &c.qd_desired, &c.stiffness, &c.damping}) {
          v->pop_back();
        }
      },
      sim::kReasonJointCount);
  expectRejected([](robot_command_t& c) { c.mode[1] = 9; }, sim::kReasonBadMode);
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
  jolt_msgs::sim_truth_t last_truth{};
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
  // After the reset the box is back in its initial pose (0.3 m up before it). The last truth is
  // one step after the reset: on the table plane the box settles ~1e-5 m into its contact.
  ASSERT_EQ(last_truth.num_objects, 1);
  EXPECT_NEAR(last_truth.objects[0].position[2], 0.06, 1e-4);
}

TEST(SimNode, SynchronousCamerasRenderAtTheirSimRate) {
  lcmio::Bus bus("memq://");
  SimNodeConfig config = pandaConfig(Mode::kFast, 0.2);
  config.cameras.push_back({"cam_top", "CAMERA_cam_top", 160, 120, 10.0, {}});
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

// The velocity reflex in the process: ROBOT_STATE says COMMAND_REFLEX, SIM_TRUTH names the
// reflex and the joint, HEARTBEAT is DEGRADED with the reflex in its status and counters; the
// drives ignore commands until SIM_CONTROL RECOVER (refused while a joint is too fast: the gate
// test ReflexLatchesUntilRecovery; here the brake has stopped the wrist within a step).
TEST(SimNode, ReflexIsReportedAndClearedBySimControlRecover) {
  lcmio::Bus bus("memq://");
  SimNode node(pandaConfig(Mode::kLockstep, 1.5), bus);
  GravityModel gravity(node.simulator().model());
  jolt_msgs::heartbeat_t reflex_heartbeat{};
  jolt_msgs::sim_truth_t reflex_truth{};  // value-initialised: seq == 0 means "none yet"
  int64_t trip_seq = -1, recover_sent_seq = -1, first_ok_after = -1;
  int reflex_states = 0;
  bus.subscribe<jolt_msgs::heartbeat_t>(
      "HEARTBEAT", [&](const jolt_msgs::heartbeat_t& hb, const lcmio::ReceiveInfo&) {
        if (hb.status.find("reflex") != std::string::npos && reflex_heartbeat.status.empty()) {
          reflex_heartbeat = hb;
        }
      });
  bus.subscribe<jolt_msgs::sim_truth_t>(
      "SIM_TRUTH", [&](const jolt_msgs::sim_truth_t& t, const lcmio::ReceiveInfo&) {
        if (t.reflex != jolt_msgs::sim_truth_t::REFLEX_NONE && reflex_truth.seq == 0) {
          reflex_truth = t;
        }
      });
  auto control = [&](int8_t command) {
    jolt_msgs::sim_control_t msg{};
    msg.command = command;
    msg.orientation[0] = 1;
    bus.publish("SIM_CONTROL", msg);
  };
  bus.subscribe<robot_state_t>(
      "ROBOT_STATE", [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
        const bool reflex = s.command_state == robot_state_t::COMMAND_REFLEX;
        reflex_states += reflex;
        if (reflex && trip_seq < 0) trip_seq = s.seq;
        std::vector<double> tau = gravity.torque(s.q);
        if (trip_seq < 0) tau[6] += 1e3;  // saturated at 12 Nm: spins the wrist up
        if (reflex && recover_sent_seq < 0 && s.seq > trip_seq + 300) {
          recover_sent_seq = s.seq;
          control(jolt_msgs::sim_control_t::COMMAND_RECOVER);
        }
        if (recover_sent_seq >= 0 && first_ok_after < 0 &&
            s.command_state == robot_state_t::COMMAND_OK) {
          first_ok_after = s.seq;
        }
        bus.publish("ROBOT_COMMAND", torqueCommand(s, tau));
      });
  node.run();
  bus.handlePending();
  ASSERT_GT(trip_seq, 0);
  EXPECT_EQ(int{reflex_truth.reflex}, int{jolt_msgs::sim_truth_t::REFLEX_JOINT_VELOCITY});
  EXPECT_EQ(reflex_truth.reflex_joint, 6);
  EXPECT_EQ(int{reflex_heartbeat.state}, int{jolt_msgs::heartbeat_t::STATE_DEGRADED});
  EXPECT_NE(reflex_heartbeat.status.find("reflex_joint_velocity: joint 6"), std::string::npos)
      << reflex_heartbeat.status;
  EXPECT_EQ(node.counter(sim::kReasonReflexVelocity), 1);
  EXPECT_EQ(node.counter("sim_control_rejected"), 0);
  EXPECT_EQ(node.counter(sim::kReasonReflexRecovered), 1);
  // Braked from the trip until the RECOVER (received while the sim waits for state
  // recover_sent_seq's command), then driven again.
  EXPECT_EQ(first_ok_after, recover_sent_seq + 1);
  EXPECT_EQ(reflex_states, recover_sent_seq - trip_seq + 1);
  EXPECT_EQ(node.counter(sim::kReasonReflexBraking), reflex_states);
}

// Issue 22 defect 5: `tau_max: 1e300` was accepted as an effort limit. The bounds have sane
// ranges and a bad value is a config error naming the key, index, value and range.
TEST(SimNodeIssue22Defect5, OutOfRangeBoundsAreConfigErrors) {
  auto error = [](const std::string& sim_section) -> std::string {
    try {
      parseConfig(config::loadString("sim:\n  scene: x.xml\n" + sim_section, "bad.yaml"));
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const std::string tau = error("  tau_max: [1e300, 87, 87, 87, 12, 12, 12]\n");
  EXPECT_NE(tau.find("bad.yaml: sim.tau_max[0]: 1e+300 must be in (0, 10000] Nm"),
            std::string::npos)
      << tau;
  EXPECT_NE(error("  qd_max: [2, 1e300]\n").find("sim.qd_max[1]: 1e+300 must be in (0, 100]"),
            std::string::npos);
  EXPECT_NE(error("  q_min: [-1e9]\n").find("sim.q_min[0]"), std::string::npos);
  EXPECT_NE(error("  q_min: [1]\n  q_max: [0.5]\n").find("must be below q_max[0]"),
            std::string::npos);
  EXPECT_NE(error("  tau_rate_max: [0]\n").find("sim.tau_rate_max[0]"), std::string::npos);
  EXPECT_EQ(error("  tau_max: [87, 87, 87, 87, 12, 12, 12]\n  tau_rate_max: [1000]\n"), "");
}

// Issue 14: the Panda's drive bounds were copied into every scenario's sim section. They come
// from the robot profile (`robot: panda`) unless the sim section gives its own; `[]` is none.
TEST(SimNode, DriveBoundsComeFromTheRobotProfile) {
  const SimNodeConfig profile =
      parseConfig(config::loadString("robot: panda\nsim:\n  scene: x.xml\n", "p.yaml"));
  const std::vector<double> velocity{2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  const std::vector<double> effort{87, 87, 87, 87, 12, 12, 12};
  EXPECT_EQ(profile.sim.qd_max, velocity);
  EXPECT_EQ(profile.sim.tau_max, effort);
  EXPECT_EQ(profile.sim.tau_rate_max, std::vector<double>(7, 1000.0));
  const SimNodeConfig own = parseConfig(
      config::loadString("robot: panda\nsim:\n  scene: x.xml\n  qd_max: [1, 1, 1, 1, 1, 1, 1]\n"
                         "  tau_rate_max: []\n",
                         "own.yaml"));
  EXPECT_EQ(own.sim.qd_max, std::vector<double>(7, 1.0));
  EXPECT_EQ(own.sim.tau_max, effort);
  EXPECT_TRUE(own.sim.tau_rate_max.empty());
  const SimNodeConfig none = parseConfig(config::loadString("sim:\n  scene: x.xml\n", "n.yaml"));
  EXPECT_TRUE(none.sim.qd_max.empty() && none.sim.tau_max.empty());
  // A bad profile value is named where it is written.
  try {
    parseConfig(config::loadString(
        "robot: {name: r, effort_limits: [1e300]}\nsim:\n  scene: x.xml\n", "bad.yaml"));
    ADD_FAILURE() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("robot.effort_limits[0]: 1e+300 must be in"),
              std::string::npos)
        << e.what();
  }
}

// Issue 16: the mobile YuMi's profile makes its base joints velocity servos of the simulator.
TEST(SimNode, VelocityServosComeFromTheRobotProfile) {
  const SimNodeConfig mobile =
      parseConfig(config::loadString("robot: mobile_yumi\nsim:\n  scene: x.xml\n", "m.yaml"));
  EXPECT_EQ(mobile.sim.velocity_servo.joints,
            (std::vector<std::string>{"base_x_joint", "base_y_joint", "base_yaw_joint"}));
  EXPECT_DOUBLE_EQ(mobile.sim.velocity_servo.bandwidth, 2.0);
  EXPECT_EQ(mobile.sim.velocity_servo.acceleration_limits, (std::vector<double>{1.0, 1.0, 1.5}));
  EXPECT_TRUE(parseConfig(config::loadString("robot: panda\nsim:\n  scene: x.xml\n", "p.yaml"))
                  .sim.velocity_servo.joints.empty());
  try {
    parseConfig(config::loadString(
        "robot: {name: r, velocity_servo: {joints: [a, b], acceleration_limits: [1]}}\n"
        "sim:\n  scene: x.xml\n",
        "bad.yaml"));
    ADD_FAILURE() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("robot.velocity_servo.acceleration_limits: needs one "
                                         "value per joint (2 joints)"),
              std::string::npos)
        << e.what();
  }
}

// Issue 16: two Pandas composed into one robot (configs/robots/dual_panda.yaml) in their scene:
// ROBOT_STATE carries the 14 joints in the model's order, the drive bounds are the profile's
// concatenated, and both arms hold their ready posture under gravity compensation.
TEST(SimNode, RunsTheComposedDualPandaScene) {
  const std::string home =
      "[0, -0.785, 0, -2.356, 0, 1.571, 0.785, 0, -0.785, 0, -2.356, 0, "
      "1.571, 0.785]";
  SimNodeConfig config = parseConfig(config::loadString(
      "robot: dual_panda\nscene: {include: scenes/dual_panda_scene.yaml}\nsim:\n  initial_q: " +
          home + "\n  heartbeat_period_ms: 50\n",
      "dual.yaml"));
  constexpr int kJoints = 14;
  ASSERT_EQ(config.sim.qd_max.size(), static_cast<size_t>(kJoints));
  EXPECT_EQ(config.sim.tau_max[6], 12.0);
  EXPECT_EQ(config.sim.tau_max[7], 87.0) << "the right arm's joint 1";
  config.mode = Mode::kLockstep;
  config.duration = 0.5;
  lcmio::Bus bus("memq://");
  SimNode node(config, bus);
  ASSERT_EQ(node.simulator().numJoints(), kJoints);
  EXPECT_EQ(node.simulator().jointNames().front(), "left_panda_joint1");
  EXPECT_EQ(node.simulator().jointNames().back(), "right_panda_joint7");
  GravityModel gravity(node.simulator().model());
  std::vector<double> q0;
  double max_deviation = 0;
  int states = 0;
  bus.subscribe<robot_state_t>(
      "ROBOT_STATE", [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
        ASSERT_EQ(s.num_joints, kJoints);
        ASSERT_EQ(s.q.size(), static_cast<size_t>(kJoints));
        if (q0.empty()) q0 = s.q;
        for (int i = 0; i < kJoints; ++i) {
          max_deviation = std::max(max_deviation, std::abs(s.q[i] - q0[i]));
        }
        ++states;
        bus.publish("ROBOT_COMMAND", torqueCommand(s, gravity.torque(s.q)));
      });
  EXPECT_EQ(node.run(), 0);
  bus.handlePending();
  EXPECT_EQ(states, 501);
  EXPECT_EQ(node.counter(sim::kReasonBraking), 0);
  EXPECT_EQ(node.counter("lockstep_timeouts"), 0);
  // Gravity compensation holds both arms (joint damping and friction loss do the rest).
  EXPECT_LT(max_deviation, 1e-2);
}

// The session id of ROBOT_STATE: new on each start (random) in real time and fast mode, the
// scenario's digest in lock-step (lock-step runs stay bit-identical).
TEST(SimNode, SessionIdIsNewPerStartAndDeterministicInLockstep) {
  lcmio::Bus bus("memq://");
  int64_t published = 0;
  bus.subscribe<robot_state_t>(
      "ROBOT_STATE",
      [&](const robot_state_t& s, const lcmio::ReceiveInfo&) { published = s.session_id; });
  auto start = [&](Mode mode) {
    SimNode node(pandaConfig(mode, 0.002), bus);
    node.run();
    bus.handlePending();
    EXPECT_EQ(published, node.sessionId());
    EXPECT_GT(node.sessionId(), 0);
    return node.sessionId();
  };
  const int64_t fast_a = start(Mode::kFast), fast_b = start(Mode::kFast);
  EXPECT_NE(fast_a, fast_b);
  EXPECT_EQ(start(Mode::kLockstep), start(Mode::kLockstep));
  SimNodeConfig other = pandaConfig(Mode::kLockstep, 0.0);
  other.config_digest ^= 1;
  EXPECT_NE(sessionId(other), sessionId(pandaConfig(Mode::kLockstep, 0.0)));
}

// Issue 14: sim_node.h's initialisers are the defaults of the `sim:` keys (the parser repeated
// them), and a typo lists the allowed keys.
TEST(SimNode, ConfigDefaultsAreTheStructsAndTyposListTheKeys) {
  const SimNodeConfig parsed =
      parseConfig(config::loadString("sim:\n  scene: x.xml\n  cameras: [{name: c}]\n", "d.yaml"));
  const SimNodeConfig defaults;
  const CameraConfig camera;
  EXPECT_EQ(parsed.mode, defaults.mode);
  EXPECT_EQ(parsed.sim.timestep, kDefaultTimestep);
  EXPECT_EQ(parsed.command_timeout_ms, defaults.command_timeout_ms);
  EXPECT_EQ(parsed.lockstep_timeout_ms, defaults.lockstep_timeout_ms);
  EXPECT_EQ(parsed.lockstep_republish_ms, defaults.lockstep_republish_ms);
  EXPECT_EQ(parsed.max_stiffness, defaults.max_stiffness);
  EXPECT_EQ(parsed.heartbeat_period_ms, defaults.heartbeat_period_ms);
  EXPECT_EQ(parsed.sim.brake_damping, defaults.sim.brake_damping);
  EXPECT_EQ(parsed.sim.impact.max_duration, defaults.sim.impact.max_duration);
  EXPECT_EQ(parsed.sim.impact_loads.peak_load_factor, defaults.sim.impact_loads.peak_load_factor);
  ASSERT_EQ(parsed.cameras.size(), 1u);
  EXPECT_EQ(parsed.cameras[0].width, camera.width);
  EXPECT_EQ(parsed.cameras[0].rate_hz, camera.rate_hz);
  EXPECT_EQ(parsed.cameras[0].channel, "CAMERA_c");
  std::string typo;
  try {
    parseConfig(config::loadString("sim:\n  scene: x.xml\n  impact: {max_duraton: 1}\n", "t.yaml"));
  } catch (const config::ConfigError& e) {
    typo = e.what();
  }
  EXPECT_NE(typo.find("t.yaml: sim.impact"), std::string::npos) << typo;
  EXPECT_NE(typo.find("max_duraton"), std::string::npos) << typo;
  EXPECT_NE(typo.find("max_duration"), std::string::npos) << "allowed keys listed: " << typo;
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
  config.cameras.push_back({"cam_nope", "CAMERA_cam_nope", 64, 48, 1.0, {}});
  lcmio::Bus bus("memq://");
  try {
    SimNode node(config, bus);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cam_nope"), std::string::npos) << e.what();
  }
}

// Per-camera render settings: absent keys keep the fast defaults, bad ones name the key.
TEST(SimNode, CameraRenderSettingsParseAndBadValuesNameTheKey) {
  const auto parse = [](const std::string& render) {
    return parseConfig(config::loadString(
        "sim:\n  scene: x.xml\n  cameras:\n    - {name: c, render: " + render + "}\n", "r.yaml"));
  };
  const SimNodeConfig defaults =
      parseConfig(config::loadString("sim:\n  scene: x.xml\n  cameras: [{name: c}]\n", "r.yaml"));
  EXPECT_FALSE(defaults.cameras.at(0).render.shadows);
  EXPECT_EQ(defaults.cameras.at(0).render.multisamples, 0);
  const SimNodeConfig scene_like =
      parse("{shadows: true, reflections: true, multisamples: 4, shadow_size: 1024}");
  EXPECT_TRUE(scene_like.cameras.at(0).render.shadows);
  EXPECT_TRUE(scene_like.cameras.at(0).render.reflections);
  EXPECT_EQ(scene_like.cameras.at(0).render.multisamples, 4);
  EXPECT_EQ(scene_like.cameras.at(0).render.shadow_size, 1024);
  auto error = [&](const std::string& render) -> std::string {
    try {
      parse(render);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("{multisample: 4}").find("multisample"), std::string::npos);
  EXPECT_NE(error("{multisamples: 3.5}").find("multisamples"), std::string::npos);
  EXPECT_NE(error("{multisamples: 64}").find("multisamples"), std::string::npos);
  EXPECT_NE(error("{shadow_size: 10}").find("shadow_size"), std::string::npos);
  EXPECT_NE(error("{shadows: maybe}").find("shadows"), std::string::npos);
}

// --- sim.object_poses ------------------------------------------------------------------------

// The Panda scene config of pandaConfig() with `sim_lines` appended to the sim section.
SimNodeConfig parseSim(const std::string& sim_lines) {
  const std::string text = "sim:\n  scene: " + std::string(JOLT_BINARY_DIR) +
                           "/assets/panda_scene.xml\n"
                           "  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\n" +
                           sim_lines;
  return parseConfig(config::loadString(text, "poses.yaml"));
}

std::string configError(const std::string& sim_lines) {
  try {
    parseSim(sim_lines);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

// A placement of the box around (0.69, -0.10, 0.06), yaw 10 deg, drawn with `seed`.
sim::ObjectPlacement randomBox(const std::string& seed, std::vector<std::string>* notes = nullptr) {
  const SimNodeConfig config = parseSim(
      "  object_poses:\n"
      "    - object: box\n"
      "      position: [0.69, -0.10, 0.06]\n"
      "      yaw_deg: 10\n"
      "      random: {seed: " +
      seed + ", position_range: [0.03, 0.06, 0.0], yaw_range_deg: 15}\n");
  EXPECT_EQ(config.sim.object_placements.size(), 1u);
  if (notes) *notes = config.placement_notes;
  return config.sim.object_placements.at(0);
}

// Yaw [deg] of a (w, x, y, z) rotation about world z; checks that it is one.
double yawDeg(const std::array<double, 4>& q) {
  EXPECT_NEAR(q[1], 0.0, 1e-12);
  EXPECT_NEAR(q[2], 0.0, 1e-12);
  EXPECT_NEAR(q[0] * q[0] + q[3] * q[3], 1.0, 1e-12);
  return 2.0 * std::atan2(q[3], q[0]) * 180.0 / M_PI;
}

const sim::ObjectState& boxTruth(const sim::Simulator& simulator) {
  for (const sim::ObjectState& object : simulator.truth().objects) {
    if (object.name == "box") return object;
  }
  throw std::logic_error("no box on SIM_TRUTH");
}

// The truth pose matches the placement (the box rests on the table: it hardly moves in a step).
void expectBoxAt(const sim::Simulator& simulator, const sim::ObjectPlacement& placement) {
  const sim::ObjectState& box = boxTruth(simulator);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(box.position[k], placement.position[k], 1e-3) << k;
  double dot = 0;
  for (int k = 0; k < 4; ++k) dot += box.orientation[k] * placement.orientation[k];
  EXPECT_GT(std::abs(dot), 1.0 - 1e-6) << "orientation";
}

sim::DriveDecision brake(int joints) {
  sim::DriveDecision decision;
  decision.tau_requested.assign(joints, 0.0);
  decision.tau_applied.assign(joints, 0.0);
  return decision;
}

TEST(SimObjectPoses, FixedPlacementsParse) {
  EXPECT_TRUE(parseSim("").sim.object_placements.empty());
  const SimNodeConfig config = parseSim(R"(
  object_poses:
    - {object: box, position: [0.6, 0.05, 0.06], yaw_deg: 90}
    - {object: other, position: [0.1, 0.2, 0.3], orientation: [2, 0, 0, 0]}
    - {object: third, position: [0, 0, 1]}
)");
  ASSERT_EQ(config.sim.object_placements.size(), 3u);
  const sim::ObjectPlacement& box = config.sim.object_placements[0];
  EXPECT_EQ(box.object, "box");
  EXPECT_EQ(box.position, (std::array<double, 3>{0.6, 0.05, 0.06}));
  EXPECT_NEAR(box.orientation[0], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(box.orientation[3], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(yawDeg(box.orientation), 90.0, 1e-9);
  const sim::ObjectPlacement& other = config.sim.object_placements[1];
  EXPECT_EQ(other.object, "other");
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(other.orientation[k], k == 0 ? 1.0 : 0.0, 1e-12) << k;
  EXPECT_EQ(config.sim.object_placements[2].orientation, (std::array<double, 4>{1, 0, 0, 0}));
  EXPECT_TRUE(config.placement_notes.empty()) << "notes are for random placements only";
}

TEST(SimObjectPoses, RandomPlacementsAreReproducibleAndInRange) {
  std::vector<std::string> notes_a, notes_b;
  const sim::ObjectPlacement a = randomBox("7", &notes_a);
  const sim::ObjectPlacement b = randomBox("7", &notes_b);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.orientation, b.orientation);
  ASSERT_EQ(notes_a.size(), 1u);
  EXPECT_EQ(notes_a, notes_b);
  EXPECT_NE(notes_a[0].find("'box'"), std::string::npos) << notes_a[0];
  EXPECT_NE(notes_a[0].find("seed 7"), std::string::npos) << notes_a[0];
  const sim::ObjectPlacement c = randomBox("8");
  EXPECT_NE(a.position, c.position);
  EXPECT_NE(a.orientation, c.orientation);
  // Every draw stays in the ranges; together they spread over them.
  double min_dx = 1, max_dx = -1, min_dy = 1, max_dy = -1, min_yaw = 1e3, max_yaw = -1e3;
  for (int seed = 0; seed < 40; ++seed) {
    SCOPED_TRACE(seed);
    const sim::ObjectPlacement p = randomBox(std::to_string(seed));
    const double dx = p.position[0] - 0.69, dy = p.position[1] + 0.10;
    const double yaw = yawDeg(p.orientation);
    EXPECT_LE(std::abs(dx), 0.03);
    EXPECT_LE(std::abs(dy), 0.06);
    EXPECT_EQ(p.position[2], 0.06) << "zero range: z unchanged";
    EXPECT_LE(std::abs(yaw - 10.0), 15.0 + 1e-9) << yaw;
    min_dx = std::min(min_dx, dx), max_dx = std::max(max_dx, dx);
    min_dy = std::min(min_dy, dy), max_dy = std::max(max_dy, dy);
    min_yaw = std::min(min_yaw, yaw), max_yaw = std::max(max_yaw, yaw);
  }
  EXPECT_GT(max_dx - min_dx, 0.03);
  EXPECT_GT(max_dy - min_dy, 0.06);
  EXPECT_GT(max_yaw - min_yaw, 15.0);
  // Golden draw (SplitMix64, draws in the order x, y, z, yaw): a seed names the same placement
  // on every machine and in every version (docs/vision.md's seeds rely on it).
  EXPECT_NEAR(a.position[0], 0.6833897849034762, 1e-12);
  EXPECT_NEAR(a.position[1], -0.15798540465662125, 1e-12);
  EXPECT_NEAR(yawDeg(a.orientation), 12.487908790842344, 1e-9);
  // seed: random draws a seed and reports it.
  std::vector<std::string> notes;
  randomBox("random", &notes);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("(seed "), std::string::npos) << notes[0];
}

TEST(SimObjectPoses, BadPlacementsNameTheKey) {
  const std::string both = configError(
      "  object_poses: [{object: box, position: [0.6, 0, 0.06], yaw_deg: 5, "
      "orientation: [1, 0, 0, 0]}]\n");
  EXPECT_NE(both.find("yaw_deg or orientation"), std::string::npos) << both;
  EXPECT_NE(both.find("object_poses[0]"), std::string::npos) << both;
  const std::string typo =
      configError("  object_poses: [{object: box, position: [0.6, 0, 0.06], yaw: 5}]\n");
  EXPECT_NE(typo.find("yaw"), std::string::npos) << typo;
  const std::string random_typo = configError(
      "  object_poses: [{object: box, position: [0.6, 0, 0.06], random: {seed: 1, range: 3}}]\n");
  EXPECT_NE(random_typo.find("range"), std::string::npos) << random_typo;
  const std::string missing = configError("  object_poses: [{object: box}]\n");
  EXPECT_NE(missing.find("position"), std::string::npos) << missing;
  const std::string short_position =
      configError("  object_poses: [{object: box, position: [0.6, 0]}]\n");
  EXPECT_NE(short_position.find("position"), std::string::npos) << short_position;
  const std::string zero_quaternion = configError(
      "  object_poses: [{object: box, position: [0.6, 0, 0.06], orientation: [0, 0, 0, 0]}]\n");
  EXPECT_NE(zero_quaternion.find("orientation"), std::string::npos) << zero_quaternion;
  const std::string range = configError(
      "  object_poses: [{object: box, position: [0.6, 0, 0.06], "
      "random: {seed: 1, position_range: [0.1, 2, 0]}}]\n");
  EXPECT_NE(range.find("position_range[1]"), std::string::npos) << range;
  const std::string yaw_range = configError(
      "  object_poses: [{object: box, position: [0.6, 0, 0.06], "
      "random: {seed: 1, yaw_range_deg: 200}}]\n");
  EXPECT_NE(yaw_range.find("yaw_range_deg"), std::string::npos) << yaw_range;
  const std::string seed = configError(
      "  object_poses: [{object: box, position: [0.6, 0, 0.06], random: {seed: -3}}]\n");
  EXPECT_NE(seed.find("seed"), std::string::npos) << seed;
  const std::string not_a_list = configError("  object_poses: {object: box}\n");
  EXPECT_NE(not_a_list.find("object_poses"), std::string::npos) << not_a_list;
}

TEST(SimObjectPoses, SimulatorPlacesTheBoxAtStartAndOnReset) {
  SimNodeConfig config = parseSim(
      "  object_poses:\n"
      "    - {object: box, position: [0.69, -0.10, 0.06], yaw_deg: 10,\n"
      "       random: {seed: 3, position_range: [0.03, 0.06, 0], yaw_range_deg: 15}}\n");
  const sim::ObjectPlacement placement = config.sim.object_placements.at(0);
  ASSERT_GT(std::abs(placement.position[0] - 0.55), 0.05) << "away from the scene's box pose";
  sim::Simulator simulator(config.sim);
  const int n = simulator.numJoints();
  expectBoxAt(simulator, placement);
  simulator.step(brake(n));
  expectBoxAt(simulator, placement);
  // Moved elsewhere, then reset: back at the configured placement.
  simulator.setObjectPose("box", {0.4, 0.3, 0.06}, {1, 0, 0, 0});
  simulator.step(brake(n));
  EXPECT_NEAR(boxTruth(simulator).position[0], 0.4, 1e-3);
  simulator.reset();
  expectBoxAt(simulator, placement);
  simulator.step(brake(n));
  expectBoxAt(simulator, placement);
  // The node applies the same placement.
  lcmio::Bus bus("memq://");
  config.mode = Mode::kFast;
  config.duration = 0.0;
  SimNode node(config, bus);
  expectBoxAt(node.simulator(), placement);
}

TEST(SimObjectPoses, UnknownObjectFailsAtStartNamingIt) {
  for (const char* name : {"nope", "table"}) {  // not in the scene / not free-jointed
    const SimNodeConfig config = parseSim("  object_poses: [{object: " + std::string(name) +
                                          ", position: [0.6, 0, 0.06]}]\n");
    try {
      sim::Simulator simulator(config.sim);
      ADD_FAILURE() << name << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + name + "'"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace jolt::sim_node
