// Real UDP multicast round trip (run by ctest inside tools/netns-run): two LCM instances on the
// default jolt URL, as two processes would be.
#include <gtest/gtest.h>
#include <jolt_msgs/robot_command_t.hpp>

#include <chrono>
#include <cstdlib>

#include "jolt/lcmio/bus.h"

namespace jolt::lcmio {
namespace {

TEST(Multicast, RoundTripBetweenTwoEndpoints) {
  ASSERT_STREQ(std::getenv("JOLT_IN_NETNS"), "1") << "run through tools/netns-run";
  Bus sender(kDefaultUrl);
  Bus receiver(kDefaultUrl);
  std::vector<jolt_msgs::robot_command_t> received;
  receiver.subscribe<jolt_msgs::robot_command_t>(
      "ROBOT_COMMAND",
      [&](const jolt_msgs::robot_command_t& msg, const ReceiveInfo&) { received.push_back(msg); });
  jolt_msgs::robot_command_t command{};
  command.num_joints = 7;
  command.mode.assign(7, int8_t{jolt_msgs::robot_command_t::MODE_TORQUE});
  for (auto* field : {&command.tau_feedforward, &command.q_desired, &command.qd_desired,
                      &command.stiffness, &command.damping}) {
    field->assign(7, 0.0);
  }
  // Request/answer pacing, as between the simulator and the controller in lock-step.
  for (int seq = 0; seq < 100; ++seq) {
    command.state_seq = seq;
    command.tau_feedforward[seq % 7] = 0.5 * seq;
    sender.publish("ROBOT_COMMAND", command);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (received.size() < static_cast<size_t>(seq + 1) &&
           std::chrono::steady_clock::now() < deadline) {
      receiver.handleOnce(std::chrono::milliseconds(100));
    }
  }
  ASSERT_EQ(received.size(), 100u);
  for (int seq = 0; seq < 100; ++seq) EXPECT_EQ(received[seq].state_seq, seq);
  EXPECT_DOUBLE_EQ(received[99].tau_feedforward[99 % 7], 0.5 * 99);
  EXPECT_EQ(receiver.totalDecodeFailures(), 0);
}

}  // namespace
}  // namespace jolt::lcmio
