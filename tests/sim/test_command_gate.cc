// The drives' safety logic: each bad command is rejected with its reason, over-limit torques are
// clamped and counted, and the watchdog brakes when no valid command is fresh.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "jolt/sim/command_gate.h"

namespace jolt::sim {
namespace {

JointLimits twoJointLimits() {
  JointLimits limits;
  limits.q_min = {-1, -1};
  limits.q_max = {1, 1};
  limits.qd_max = {2, 2};
  limits.tau_max = {10, 5};
  return limits;
}

JointCommand torque(int64_t seq, std::vector<double> tau) {
  JointCommand command;
  command.state_seq = seq;
  command.tau_feedforward = std::move(tau);
  return command;
}

TEST(CommandGate, AcceptsAValidCommandAndAppliesIt) {
  CommandGate gate(twoJointLimits(), GatePolicy{});
  EXPECT_EQ(gate.offer(torque(3, {1.0, -2.0}), 3), std::nullopt);
  const DriveDecision decision = gate.decide(3, {0, 0}, {0, 0});
  EXPECT_EQ(decision.state, DriveState::kOk);
  EXPECT_EQ(decision.tau_applied, (std::vector<double>{1.0, -2.0}));
}

struct BadCommand {
  const char* label;
  JointCommand command;
  const char* reason;
  const char* message_part;
};

TEST(CommandGate, RejectsEachBadCommandWithItsReason) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  JointCommand bad_mode = torque(5, {0, 0});
  bad_mode.mode = 7;
  JointCommand negative_gain = torque(5, {0, 0});
  negative_gain.mode = JointCommand::kModeJointImpedance;
  negative_gain.q_desired = {0, 0};
  negative_gain.qd_desired = {0, 0};
  negative_gain.stiffness = {10, -1};
  negative_gain.damping = {1, 1};
  JointCommand impedance_short = negative_gain;
  impedance_short.stiffness = {10};
  const std::vector<BadCommand> cases = {
      {"late", torque(4, {0, 0}), kReasonLate, "state_seq 4"},
      {"future", torque(6, {0, 0}), kReasonFutureSeq, "state_seq 6"},
      {"too few joints", torque(5, {0}), kReasonJointCount, "tau_feedforward has 1 entries"},
      {"too many joints", torque(5, {0, 0, 0}), kReasonJointCount, "has 3 entries, expected 2"},
      {"nan", torque(5, {0, nan}), kReasonNonFinite, "tau_feedforward[1] = nan"},
      {"inf", torque(5, {inf, 0}), kReasonNonFinite, "tau_feedforward[0] = inf"},
      {"mode", bad_mode, kReasonBadMode, "mode = 7"},
      {"gain", negative_gain, kReasonBadGain, "stiffness[1] = -1"},
      {"impedance arrays", impedance_short, kReasonJointCount, "stiffness has 1 entries"},
  };
  for (const BadCommand& c : cases) {
    SCOPED_TRACE(c.label);
    CommandGate gate(twoJointLimits(), GatePolicy{});
    const auto rejection = gate.offer(c.command, 5);
    ASSERT_TRUE(rejection.has_value());
    EXPECT_NE(rejection->find(c.reason), std::string::npos) << *rejection;
    EXPECT_NE(rejection->find(c.message_part), std::string::npos) << *rejection;
    EXPECT_EQ(gate.counter(c.reason), 1);
    EXPECT_EQ(gate.lastReason(), *rejection);
    // A rejected command never drives the joints.
    EXPECT_EQ(gate.decide(5, {0, 0}, {0, 0}).state, DriveState::kBraking);
  }
}

TEST(CommandGate, ClampsTorqueAtTheEffortLimitAndCountsIt) {
  CommandGate gate(twoJointLimits(), GatePolicy{});
  ASSERT_EQ(gate.offer(torque(0, {25.0, -6.0}), 0), std::nullopt);
  const DriveDecision decision = gate.decide(0, {0, 0}, {0, 0});
  EXPECT_EQ(decision.state, DriveState::kClamped);
  EXPECT_EQ(decision.tau_applied, (std::vector<double>{10.0, -5.0}));
  EXPECT_EQ(decision.tau_requested, (std::vector<double>{25.0, -6.0}));
  EXPECT_EQ(gate.counter(kReasonClamped), 1);
  EXPECT_NE(gate.lastReason().find("tau[0] = 25"), std::string::npos) << gate.lastReason();
}

TEST(CommandGate, ImpedanceModeComputesTheSpringDamperTorque) {
  CommandGate gate(twoJointLimits(), GatePolicy{});
  JointCommand command = torque(0, {1.0, 0.0});
  command.mode = JointCommand::kModeJointImpedance;
  command.q_desired = {0.5, 0.0};
  command.qd_desired = {0.0, 0.0};
  command.stiffness = {4.0, 0.0};
  command.damping = {2.0, 1.0};
  ASSERT_EQ(gate.offer(command, 0), std::nullopt);
  const DriveDecision decision = gate.decide(0, {0.25, 0.0}, {0.5, -1.0});
  EXPECT_DOUBLE_EQ(decision.tau_applied[0], 1.0 + 4.0 * 0.25 - 2.0 * 0.5);
  EXPECT_DOUBLE_EQ(decision.tau_applied[1], 1.0);
}

TEST(CommandGate, WatchdogBrakesOnceTheHeldCommandIsTooOld) {
  GatePolicy policy;
  policy.max_age_steps = 5;  // 5 ms at 1 kHz
  CommandGate gate(twoJointLimits(), policy);
  EXPECT_EQ(gate.decide(0, {0, 0}, {0, 0}).state, DriveState::kBraking);  // nothing yet
  ASSERT_EQ(gate.offer(torque(10, {1.0, 1.0}), 12), std::nullopt);        // 2 steps old: OK
  for (int64_t seq = 12; seq <= 15; ++seq) {
    EXPECT_EQ(gate.decide(seq, {0, 0}, {0, 0}).state, DriveState::kOk) << seq;
  }
  EXPECT_EQ(gate.decide(16, {0, 0}, {0, 0}).state, DriveState::kBraking);
  EXPECT_EQ(gate.counter(kReasonBraking), 2);
  // A command older than the timeout is late on arrival.
  EXPECT_TRUE(gate.offer(torque(10, {1.0, 1.0}), 16).has_value());
  EXPECT_EQ(gate.counter(kReasonLate), 1);
}

TEST(CommandGate, RejectsBadLimits) {
  JointLimits limits = twoJointLimits();
  limits.tau_max[1] = 0;
  EXPECT_THROW(CommandGate(limits, GatePolicy{}), std::invalid_argument);
}

}  // namespace
}  // namespace jolt::sim
