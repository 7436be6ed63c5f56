#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "controller_node.h"

namespace jolt::controller {
namespace {

const char* kConfig = R"(
lcm: {url: "memq://"}
controller:
  robot_urdf: panda.urdf
  law: joint_hold
  joint_hold:
    stiffness: [50, 50, 50, 50, 20, 20, 10]
    damping: [5, 5, 5, 5, 2, 2, 1]
)";

jolt_msgs::robot_state_t state(int64_t seq, int joints = 7) {
  jolt_msgs::robot_state_t msg{};
  msg.utime = seq * 1000;
  msg.seq = seq;
  msg.num_joints = joints;
  msg.q.assign(joints, 0.0);
  msg.q[1] = -0.5;
  msg.q[3] = -2.0;
  msg.q[5] = 1.6;
  msg.qd.assign(joints, 0.0);
  msg.tau_measured.assign(joints, 0.0);
  msg.tau_commanded.assign(joints, 0.0);
  return msg;
}

TEST(ControllerNode, AnswersEachStateWithAFiniteCommand) {
  lcmio::Bus bus("memq://");
  ControllerNode node(config::loadString(kConfig, "test.yaml"), bus);
  const auto command = node.onState(state(3));
  ASSERT_TRUE(command.has_value());
  EXPECT_EQ(command->state_seq, 3);
  EXPECT_EQ(command->utime, 3000);
  EXPECT_EQ(command->mode, std::vector<int8_t>(7, int8_t{jolt_msgs::robot_command_t::MODE_TORQUE}));
  ASSERT_EQ(command->tau_feedforward.size(), 7u);
  double norm = 0;
  for (double tau : command->tau_feedforward) {
    EXPECT_TRUE(std::isfinite(tau));
    norm += tau * tau;
  }
  EXPECT_GT(norm, 1.0);  // gravity compensation is not zero at this posture
  EXPECT_EQ(node.lastStatus().state_seq, 3);
}

TEST(ControllerNode, RejectsAndCountsBadStates) {
  lcmio::Bus bus("memq://");
  ControllerNode node(config::loadString(kConfig, "test.yaml"), bus);
  EXPECT_FALSE(node.onState(state(1, 6)).has_value());
  jolt_msgs::robot_state_t nan_state = state(2);
  nan_state.qd[4] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(node.onState(nan_state).has_value());
  EXPECT_TRUE(node.onState(state(5)).has_value());
  EXPECT_FALSE(node.onState(state(4)).has_value());  // older than the last answered
  EXPECT_TRUE(node.onState(state(5)).has_value());   // a re-sent state is answered again
  EXPECT_EQ(node.heartbeat().counter("rejected_state_joint_count"), 1);
  EXPECT_EQ(node.heartbeat().counter("rejected_state_non_finite"), 1);
  EXPECT_EQ(node.heartbeat().counter("rejected_state_out_of_order"), 1);
  EXPECT_EQ(node.lastStatus().rejected_messages, 3);
}

// A wrist F/T reading (robot_state_t ft_sensors, issue 19) is part of the state: a finite one is
// accepted, a non-finite force or torque rejects the state and counts it like any other field.
TEST(ControllerNode, RejectsAndCountsNonFiniteWristWrenches) {
  lcmio::Bus bus("memq://");
  ControllerNode node(config::loadString(kConfig, "test.yaml"), bus);
  jolt_msgs::robot_state_t with_sensor = state(1);
  with_sensor.num_ft_sensors = 1;
  with_sensor.ft_sensors.resize(1);
  with_sensor.ft_sensors[0].frame = "tray_ft_sensor";
  with_sensor.ft_sensors[0].force[2] = -12.9;
  EXPECT_TRUE(node.onState(with_sensor).has_value());
  with_sensor.seq = 2;
  with_sensor.utime = 2000;
  with_sensor.ft_sensors[0].force[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(node.onState(with_sensor).has_value());
  with_sensor.seq = 3;
  with_sensor.utime = 3000;
  with_sensor.ft_sensors[0].force[1] = 0.0;
  with_sensor.ft_sensors[0].torque[2] = -std::numeric_limits<double>::infinity();
  EXPECT_FALSE(node.onState(with_sensor).has_value());
  EXPECT_EQ(node.heartbeat().counter("rejected_state_non_finite"), 2);
  EXPECT_EQ(node.lastStatus().rejected_messages, 2);
}

// Issue 22 defect 3: one spoofed ROBOT_STATE with seq 1e12 made the controller reject every
// real state from then on (out_of_order). It is rejected as implausible and the real stream,
// which continues from the last answered state, is answered.
TEST(ControllerIssue22Defect3, OneSpoofedStateDoesNotLockOutTheRealStream) {
  lcmio::Bus bus("memq://");
  ControllerNode node(config::loadString(kConfig, "test.yaml"), bus);
  for (int64_t seq = 0; seq < 10; ++seq) ASSERT_TRUE(node.onState(state(seq)).has_value());
  jolt_msgs::robot_state_t spoofed = state(10);
  spoofed.seq = 1'000'000'000'000;
  spoofed.utime = 1'000'000'000'000'000;
  EXPECT_FALSE(node.onState(spoofed).has_value());
  int answered = 0;
  for (int64_t seq = 10; seq < 30; ++seq) answered += node.onState(state(seq)).has_value();
  EXPECT_EQ(answered, 20) << "the real stream after one spoofed state";
  EXPECT_EQ(node.heartbeat().counter("rejected_state_seq_jump"), 1);
  EXPECT_EQ(node.lastStatus().state_seq, 29);
  // Forged in the other direction (utime far ahead, seq plausible; seq far back): the same.
  spoofed = state(30);
  spoofed.utime = std::numeric_limits<int64_t>::max();
  EXPECT_FALSE(node.onState(spoofed).has_value());
  spoofed = state(-5'000'000);
  EXPECT_FALSE(node.onState(spoofed).has_value());
  EXPECT_TRUE(node.onState(state(31)).has_value());
  EXPECT_EQ(node.heartbeat().counter("rejected_state_utime_jump"), 1);
  EXPECT_EQ(node.heartbeat().counter("rejected_state_out_of_order"), 1);
}

// Defect 3: after a simulator restart (seq and utime start again) the controller rejected states
// until the new seq passed the old one. A new session id is followed after one state; a restart
// without a new id (a lock-step restart has the same id) once the first state is re-sent or
// the next one follows it.
TEST(ControllerIssue22Defect3, FollowsARestartedSimulator) {
  lcmio::Bus bus("memq://");
  ControllerNode node(config::loadString(kConfig, "test.yaml"), bus);
  auto session_state = [](int64_t session, int64_t seq) {
    jolt_msgs::robot_state_t s = state(seq);
    s.session_id = session;
    return s;
  };
  for (int64_t seq = 0; seq < 5000; ++seq) {
    ASSERT_TRUE(node.onState(session_state(11, seq)).has_value()) << seq;
  }
  EXPECT_FALSE(node.onState(session_state(22, 0)).has_value());  // new session: one state
  int answered = 0;
  for (int64_t seq = 1; seq < 100; ++seq)
    answered += node.onState(session_state(22, seq)).has_value();
  EXPECT_EQ(answered, 99);
  EXPECT_EQ(node.heartbeat().counter("rejected_state_new_session"), 1);
  EXPECT_EQ(node.heartbeat().counter("session_changes"), 1);
  // The old session's states are now the implausible ones (a late packet of it).
  EXPECT_FALSE(node.onState(session_state(11, 5000)).has_value());
  for (int64_t seq = 100; seq < 2000; ++seq) {
    ASSERT_TRUE(node.onState(session_state(22, seq)).has_value()) << seq;
  }
  // Same id, seq back to 0 (lock-step restart): rejected once, the re-sent state 0 is answered.
  EXPECT_FALSE(node.onState(session_state(22, 0)).has_value());
  EXPECT_TRUE(node.onState(session_state(22, 0)).has_value());
  EXPECT_TRUE(node.onState(session_state(22, 1)).has_value());
  EXPECT_EQ(node.heartbeat().counter("state_resyncs"), 1);
}

// A genuine jump (the controller stalled for 5 s while the simulator ran on) costs one state.
TEST(ControllerNode, ResynchronisesAfterAGenuineJump) {
  lcmio::Bus bus("memq://");
  ControllerNode node(config::loadString(kConfig, "test.yaml"), bus);
  for (int64_t seq = 0; seq < 10; ++seq) ASSERT_TRUE(node.onState(state(seq)).has_value());
  EXPECT_FALSE(node.onState(state(5010)).has_value());
  EXPECT_TRUE(node.onState(state(5011)).has_value());
  EXPECT_TRUE(node.onState(state(5012)).has_value());
  EXPECT_EQ(node.heartbeat().counter("rejected_state_seq_jump"), 1);
  EXPECT_EQ(node.heartbeat().counter("state_resyncs"), 1);
  EXPECT_EQ(node.heartbeat().counter("missed_states"), 0) << "a resync is no missed state";
}

TEST(ControllerNode, ConfigErrorsNameTheKey) {
  lcmio::Bus bus("memq://");
  const std::string bad_gain = std::string(kConfig).replace(
      std::string(kConfig).find("[5, 5, 5, 5, 2, 2, 1]"), 21, "[5, 5, 5, -5, 2, 2, 1]");
  try {
    ControllerNode node(config::loadString(bad_gain, "bad.yaml"), bus);
    FAIL() << "negative damping accepted";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("controller.joint_hold.damping[3]"), std::string::npos)
        << error.what();
  }
  const std::string short_gain = std::string(kConfig).replace(
      std::string(kConfig).find("[50, 50, 50, 50, 20, 20, 10]"), 28, "[50, 50]");
  EXPECT_THROW(ControllerNode(config::loadString(short_gain, "short.yaml"), bus),
               config::ConfigError);
  const std::string missing_urdf =
      std::string(kConfig).replace(std::string(kConfig).find("panda.urdf"), 10, "nope.urdf");
  try {
    ControllerNode node(config::loadString(missing_urdf, "urdf.yaml"), bus);
    FAIL() << "missing URDF accepted";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("controller.robot_urdf"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace jolt::controller
