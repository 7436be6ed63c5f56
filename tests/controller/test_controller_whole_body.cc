// The controller node's `whole_body` law (seed 003 section 2; docs/wholebody.md) on the mobile
// YuMi scenario (configs/mobile_yumi_reach.yaml), driven on memq:// without a simulator: the
// velocity-servoed base gets MODE_VELOCITY commands and no torque, the upper body finite torques
// within its limits; the priority levels' config errors name the key and the culprit.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "controller_node.h"

namespace jolt::controller {
namespace {

const std::string kScenario = std::string(JOLT_SOURCE_DIR) + "/configs/mobile_yumi_reach.yaml";
constexpr int kJoints = 18;
constexpr int kBaseJoints = 3;
// The scenario's start posture (sim.initial_q).
const double kStart[kJoints] = {0,     0,     0,     0,      0.051,  -1.014, 0.157,  0.658,  -2.752,
                                0.385, 1.396, 0.305, -1.069, -0.333, 0.504,  -0.236, -0.383, 1.640};

jolt_msgs::robot_state_t startState(int64_t seq) {
  jolt_msgs::robot_state_t msg{};
  msg.utime = seq * 1000;
  msg.seq = seq;
  msg.num_joints = kJoints;
  msg.q.assign(kStart, kStart + kJoints);
  msg.qd.assign(kJoints, 0.0);
  msg.tau_measured.assign(kJoints, 0.0);
  msg.tau_commanded.assign(kJoints, 0.0);
  return msg;
}

// The scenario with its controller.whole_body.levels replaced by `levels` (YAML flow list).
config::Node withLevels(const std::string& levels) {
  return config::loadString(
      "include: " + kScenario + "\ncontroller:\n  whole_body:\n    levels: " + levels + "\n",
      "levels.yaml");
}

TEST(ControllerWholeBody, CommandsTheBaseInVelocityModeAndTheUpperBodyInTorque) {
  lcmio::Bus bus("memq://");
  ControllerNode node(config::loadFile(kScenario), bus);
  ASSERT_NE(node.wholeBody(), nullptr);
  for (int64_t seq = 0; seq < 5; ++seq) {
    const auto command = node.onState(startState(seq));
    ASSERT_TRUE(command.has_value());
    ASSERT_EQ(command->num_joints, kJoints);
    for (int j = 0; j < kJoints; ++j) {
      const bool base = j < kBaseJoints;
      EXPECT_EQ(command->mode[j], base ? int8_t{jolt_msgs::robot_command_t::MODE_VELOCITY}
                                       : int8_t{jolt_msgs::robot_command_t::MODE_TORQUE})
          << "joint " << j;
      EXPECT_TRUE(std::isfinite(command->tau_feedforward[j]));
      EXPECT_TRUE(std::isfinite(command->qd_desired[j]));
      if (base) {
        EXPECT_EQ(command->tau_feedforward[j], 0.0);
      } else {
        EXPECT_EQ(command->qd_desired[j], 0.0);
      }
    }
    // Gravity: the arms need torque to stay where they are.
    double upper = 0.0;
    for (int j = kBaseJoints; j < kJoints; ++j) upper += std::abs(command->tau_feedforward[j]);
    EXPECT_GT(upper, 1.0);
  }
  EXPECT_EQ(node.lastStatus().qp_status, int8_t{jolt_msgs::control_status_t::QP_OPTIMAL});
}

// A tracking error beyond what the drives can give (damping 1e4 Nm s/rad against 3 rad/s on
// every upper-body joint) saturates each torque at its effort limit, counted, and the robot keeps
// getting commands (regression: the node dropped every such command as bad_torque, and the
// drives braked).
TEST(ControllerWholeBody, TorquesBeyondTheEffortLimitsSaturateInsteadOfStoppingTheRobot) {
  constexpr double kDamping = 1e4;   // [Nm s/rad] the impedance config's upper bound
  constexpr double kVelocity = 3.0;  // [rad/s]
  std::string damping = "[";
  for (int j = kBaseJoints; j < kJoints; ++j) {
    damping += (j > kBaseJoints ? ", " : "") + std::to_string(kDamping);
  }
  damping += "]";
  lcmio::Bus bus("memq://");
  ControllerNode node(
      config::loadString("include: " + kScenario +
                             "\ncontroller:\n  whole_body:\n    impedance: {damping: " + damping +
                             "}\n",
                         "saturating.yaml"),
      bus);
  const Eigen::VectorXd effort = node.model().effortLimits();
  for (int64_t seq = 0; seq < 3; ++seq) {
    jolt_msgs::robot_state_t state = startState(seq);
    for (int j = kBaseJoints; j < kJoints; ++j) state.qd[j] = kVelocity;
    const auto command = node.onState(state);
    ASSERT_TRUE(command.has_value()) << "seq " << seq;
    for (int j = kBaseJoints; j < kJoints; ++j) {
      EXPECT_LE(std::abs(command->tau_feedforward[j]), effort[j]) << "joint " << j;
    }
    // Every upper-body joint is pushed against: its torque sits at the limit.
    EXPECT_DOUBLE_EQ(std::abs(command->tau_feedforward[kJoints - 1]), effort[kJoints - 1]);
  }
  EXPECT_GE(node.heartbeat().counters().at("torque_saturated"), 3 * (kJoints - kBaseJoints));
  EXPECT_EQ(node.heartbeat().counters().count("rejected_state_bad_torque"), 0u);
}

void expectConfigError(const config::Node& root, const std::string& expected) {
  lcmio::Bus bus("memq://");
  try {
    ControllerNode node(root, bus);
    ADD_FAILURE() << "accepted; expected an error containing: " << expected;
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
  }
}

TEST(ControllerWholeBody, LevelErrorsNameTheKeyAndTheCulprit) {
  expectConfigError(withLevels("[{name: limits, constraints: [joint_position, joint_velocity]}, "
                               "{name: hands, tasks: [right_hand, left_hand, nope]}, "
                               "{name: posture, tasks: [posture]}]"),
                    "levels[1].tasks[2]: no task 'nope' in controller.qp.tasks (declared: ");
  expectConfigError(withLevels("[{name: limits, constraints: [joint_position, joint_velocity]}, "
                               "{name: hands, tasks: [right_hand, left_hand]}]"),
                    "task 'posture' is in no level");
  expectConfigError(withLevels("[{name: limits, constraints: [joint_position, joint_velocity]}, "
                               "{name: hands, tasks: [right_hand, left_hand, posture]}, "
                               "{name: posture, tasks: [posture]}]"),
                    "levels[2].tasks[0]: 'posture' is already in level 'hands'");
  expectConfigError(withLevels("[{name: hands, tasks: [right_hand, left_hand, posture], "
                               "constraints: [joint_position, joint_velocity, no_such_limit]}]"),
                    "no constraint 'no_such_limit'");
}

}  // namespace
}  // namespace jolt::controller
