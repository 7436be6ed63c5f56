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
  command.mode.assign(2, JointCommand::kModeTorque);  // twoJointLimits' joints
  command.tau_feedforward = std::move(tau);
  return command;
}

// Joint 0 a velocity servo (a base axis: 5 kg at 2 Hz, 1 m/s^2: 5 N at full acceleration,
// inside twoJointLimits' 10 N), joint 1 a torque motor.
constexpr double kServoMass = 5.0;  // [kg]
VelocityServos baseServo() {
  VelocityServos servos;
  servos.joints = {0};
  servos.gain = {kServoMass * 2.0 * M_PI * 2.0};
  servos.acceleration_limit = {1.0};
  return servos;
}

// twoJointLimits with room to travel (a base axis covers metres).
JointLimits servoLimits() {
  JointLimits limits = twoJointLimits();
  limits.q_min[0] = -10.0;
  limits.q_max[0] = 10.0;
  return limits;
}

JointCommand baseVelocity(int64_t seq, double velocity, double tau1) {
  JointCommand command = torque(seq, {0.0, tau1});
  command.mode = {JointCommand::kModeVelocity, JointCommand::kModeTorque};
  command.qd_desired = {velocity, 0.0};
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
  bad_mode.mode = {0, 7};
  JointCommand negative_gain = torque(5, {0, 0});
  negative_gain.mode.assign(2, JointCommand::kModeJointImpedance);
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
      {"mode", bad_mode, kReasonBadMode, "mode[1] = 7"},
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
  command.mode.assign(2, JointCommand::kModeJointImpedance);
  command.q_desired = {0.5, 0.0};
  command.qd_desired = {0.0, 0.0};
  command.stiffness = {4.0, 0.0};
  command.damping = {2.0, 1.0};
  ASSERT_EQ(gate.offer(command, 0), std::nullopt);
  const DriveDecision decision = gate.decide(0, {0.25, 0.0}, {0.5, -1.0});
  EXPECT_DOUBLE_EQ(decision.tau_applied[0], 1.0 + 4.0 * 0.25 - 2.0 * 0.5);
  EXPECT_DOUBLE_EQ(decision.tau_applied[1], 1.0);
}

// Issue 16: a mode per joint; a joint takes only the modes its drive has.
TEST(CommandGate, RejectsAModeTheJointsDriveDoesNotAccept) {
  CommandGate gate(twoJointLimits(), GatePolicy{}, baseServo());
  const auto torque_on_servo = gate.offer(torque(0, {1.0, 1.0}), 0);
  ASSERT_TRUE(torque_on_servo.has_value());
  EXPECT_NE(torque_on_servo->find(kReasonModeMismatch), std::string::npos) << *torque_on_servo;
  EXPECT_NE(torque_on_servo->find("mode[0] = torque: joint 0 accepts velocity only"),
            std::string::npos)
      << *torque_on_servo;
  JointCommand velocity_on_motor = baseVelocity(0, 0.1, 0.0);
  velocity_on_motor.mode[1] = JointCommand::kModeVelocity;
  const auto rejection = gate.offer(velocity_on_motor, 0);
  ASSERT_TRUE(rejection.has_value());
  EXPECT_NE(rejection->find("mode[1] = velocity: joint 1 accepts torque or joint impedance"),
            std::string::npos)
      << *rejection;
  EXPECT_EQ(gate.counter(kReasonModeMismatch), 2);
  EXPECT_EQ(gate.decide(0, {0, 0}, {0, 0}).state, DriveState::kBraking);
  JointCommand short_modes = baseVelocity(0, 0.1, 0.0);
  short_modes.mode.pop_back();
  EXPECT_TRUE(gate.offer(short_modes, 0).has_value());
  EXPECT_EQ(gate.counter(kReasonJointCount), 1);
  // Without servos (an arm) velocity mode is refused on every joint.
  CommandGate arm(twoJointLimits(), GatePolicy{});
  EXPECT_TRUE(arm.offer(baseVelocity(0, 0.1, 0.0), 0).has_value());
  EXPECT_EQ(arm.counter(kReasonModeMismatch), 1);
  // Mixed modes are fine: the servo joint follows its velocity, the motor takes its torque.
  ASSERT_EQ(gate.offer(baseVelocity(1, 0.1, 2.0), 1), std::nullopt);
  const DriveDecision decision = gate.decide(1, {0, 0}, {0, 0});
  EXPECT_EQ(decision.state, DriveState::kOk);
  EXPECT_DOUBLE_EQ(decision.tau_applied[1], 2.0);
  // One step of the reference at 1 m/s^2 from rest: qd_ref = 1e-3 m/s, tau = gain qd_ref.
  EXPECT_NEAR(decision.tau_applied[0], baseServo().gain[0] * 1e-3, 1e-12);
}

// The servo follows its velocity reference, which is rate-limited to the acceleration limit:
// integrated on a 5 kg point mass the joint reaches the commanded velocity as a first-order lag
// of 2 Hz behind a 1 m/s^2 ramp, never faster than the limit.
TEST(CommandGate, VelocityServoFollowsTheCommandWithinItsAccelerationLimit) {
  CommandGate gate(servoLimits(), GatePolicy{}, baseServo());
  const double mass = kServoMass, dt = 1e-3, commanded = 0.5;  // [kg], [s], [m/s]
  double x = 0.0, v = 0.0, max_acceleration = 0.0, max_lag = 0.0;
  for (int64_t seq = 0; seq < 3000; ++seq) {
    ASSERT_EQ(gate.offer(baseVelocity(seq, commanded, 0.0), seq), std::nullopt);
    const DriveDecision decision = gate.decide(seq, {x, 0}, {v, 0});
    const double a = decision.tau_applied[0] / mass;
    max_acceleration = std::max(max_acceleration, std::abs(a));
    const double reference = std::min(commanded, (seq + 1) * dt * 1.0);
    max_lag = std::max(max_lag, reference - v);
    v += a * dt;
    x += v * dt;
  }
  EXPECT_NEAR(v, commanded, 1e-3);
  EXPECT_LE(max_acceleration, 1.0 + 1e-9);
  // A first-order lag of time constant T = 1 / (2 pi 2 Hz) behind a ramp of slope 1 m/s^2
  // trails it by 1 m/s^2 x T = 0.0796 m/s in steady state.
  EXPECT_NEAR(max_lag, 1.0 / (2.0 * M_PI * 2.0), 0.005);
  // After a brake the reference restarts from the measured velocity (no jump).
  EXPECT_EQ(gate.decide(5000, {x, 0}, {v, 0}).state, DriveState::kBraking);
  ASSERT_EQ(gate.offer(baseVelocity(5001, commanded, 0.0), 5001), std::nullopt);
  EXPECT_NEAR(gate.decide(5001, {x, 0}, {0.2, 0}).tau_applied[0], baseServo().gain[0] * 1e-3, 1e-9);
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

// Issue 22 defect 2: impedance terms that sum to inf - inf gave a NaN torque; std::clamp(NaN)
// is NaN, so the gate reported CLAMPED and applied it (the arm reached 3.2 x qd_max). Every
// input is finite and within its range, so offer() accepts the command: the torque the drives
// would apply must be checked.
TEST(CommandGateIssue22Defect2, ImpedanceTermsSummingToInfMinusInfBrake) {
  JointCommand command = torque(0, {0.0, 0.0});
  command.mode.assign(2, JointCommand::kModeJointImpedance);
  command.q_desired = {1e308, 0.0};    // stiffness * (q_desired - q) = +inf
  command.qd_desired = {-1e308, 0.0};  // damping * (qd_desired - qd) = -inf
  command.stiffness = {1e4, 0.0};
  command.damping = {1e3, 0.0};
  for (const bool both_terms : {true, false}) {
    CommandGate gate(twoJointLimits(), GatePolicy{});
    JointCommand c = command;
    if (!both_terms) c.qd_desired[0] = 0.0;  // a single term overflowing to +inf
    ASSERT_EQ(gate.offer(c, 0), std::nullopt);
    const DriveDecision decision = gate.decide(0, {0.25, 0.0}, {0.5, 0.0});
    EXPECT_EQ(decision.state, DriveState::kBraking) << (both_terms ? "inf - inf" : "inf");
    for (double tau : decision.tau_applied) EXPECT_EQ(tau, 0.0);
    EXPECT_EQ(gate.counter(kReasonNonFiniteTorque), 1);
    EXPECT_EQ(gate.counter(kReasonClamped), 0);
    EXPECT_NE(gate.lastReason().find(both_terms ? "nan" : "tau[0] = inf"), std::string::npos)
        << gate.lastReason();
    // The command that produced it is dropped: the next step brakes for want of a command.
    EXPECT_EQ(gate.decide(0, {0.25, 0.0}, {0.5, 0.0}).state, DriveState::kBraking);
    EXPECT_EQ(gate.counter(kReasonBraking), 1);
  }
}

// The applied torque changes by at most tau_rate_max * timestep per step (Panda: 1000 Nm/s);
// the first step after braking starts from the command.
TEST(CommandGate, LimitsTheTorqueRateBetweenDrivenSteps) {
  JointLimits limits = twoJointLimits();
  limits.tau_rate_max = {1000.0, 1000.0};  // 1 Nm per 1 ms step
  CommandGate gate(limits, GatePolicy{});
  ASSERT_EQ(gate.offer(torque(0, {4.0, -3.0}), 0), std::nullopt);
  EXPECT_EQ(gate.decide(0, {0, 0}, {0, 0}).tau_applied, (std::vector<double>{4.0, -3.0}));
  ASSERT_EQ(gate.offer(torque(1, {9.0, -3.5}), 1), std::nullopt);
  const DriveDecision limited = gate.decide(1, {0, 0}, {0, 0});
  EXPECT_EQ(limited.state, DriveState::kClamped);
  EXPECT_EQ(limited.tau_requested, (std::vector<double>{9.0, -3.5}));
  EXPECT_NEAR(limited.tau_applied[0], 5.0, 1e-8);  // 4 + 1000 Nm/s x 1 ms (+ 1e-9 rounding)
  EXPECT_EQ(limited.tau_applied[1], -3.5);
  EXPECT_EQ(gate.counter(kReasonRateLimited), 1);
  ASSERT_EQ(gate.offer(torque(2, {9.0, -3.5}), 2), std::nullopt);
  EXPECT_NEAR(gate.decide(2, {0, 0}, {0, 0}).tau_applied[0], 6.0, 1e-8);
  EXPECT_EQ(gate.decide(3, {0, 0}, {0, 0}).state, DriveState::kBraking);  // no command for 3
  ASSERT_EQ(gate.offer(torque(4, {-9.0, 5.0}), 4), std::nullopt);
  const DriveDecision fresh = gate.decide(4, {0, 0}, {0, 0});
  EXPECT_EQ(fresh.state, DriveState::kOk);  // after braking: no rate reference
  EXPECT_EQ(fresh.tau_applied, (std::vector<double>{-9.0, 5.0}));
}

// A reflex latches: the drives brake whatever is commanded until recover(), which is refused
// while the joint is still too fast; clear() (reset) forgets it.
TEST(CommandGate, ReflexLatchesUntilRecovery) {
  CommandGate gate(twoJointLimits(), GatePolicy{});
  ASSERT_EQ(gate.offer(torque(0, {1.0, 1.0}), 0), std::nullopt);
  DriveDecision decision = gate.decide(0, {0.0, 0.0}, {0.0, -2.5});  // qd_max 2
  EXPECT_EQ(decision.state, DriveState::kReflex);
  EXPECT_EQ(decision.reflex, Reflex::kJointVelocity);
  EXPECT_EQ(decision.reflex_joint, 1);
  EXPECT_EQ(decision.tau_applied, (std::vector<double>{0.0, 0.0}));
  EXPECT_NE(gate.reflex().message.find("joint 1 qd = -2.5"), std::string::npos)
      << gate.reflex().message;
  for (int64_t seq = 1; seq < 4; ++seq) {
    ASSERT_EQ(gate.offer(torque(seq, {1.0, 1.0}), seq), std::nullopt);
    EXPECT_EQ(gate.decide(seq, {0.0, 0.0}, {0.0, 0.0}).state, DriveState::kReflex);
  }
  EXPECT_EQ(gate.counter(kReasonReflexVelocity), 1);
  EXPECT_EQ(gate.counter(kReasonReflexBraking), 4);
  const auto refused = gate.recover({0.0, 0.0}, {3.0, 0.0});
  ASSERT_TRUE(refused.has_value());
  EXPECT_NE(refused->find("joint 0 still moves"), std::string::npos) << *refused;
  EXPECT_EQ(gate.recover({0.0, 0.0}, {0.1, 0.0}), std::nullopt);
  EXPECT_EQ(gate.reflex().kind, Reflex::kNone);
  ASSERT_EQ(gate.offer(torque(5, {1.0, 1.0}), 5), std::nullopt);
  EXPECT_EQ(gate.decide(5, {0.0, 0.0}, {0.0, 0.0}).state, DriveState::kOk);
  // Position: q beyond q_max = 1 trips it; clear() forgets it.
  EXPECT_EQ(gate.decide(5, {1.01, 0.0}, {0.0, 0.0}).reflex, Reflex::kJointPosition);
  gate.clear();
  EXPECT_EQ(gate.reflex().kind, Reflex::kNone);
  // Reflexes off: flags only, the command drives.
  GatePolicy off;
  off.reflexes = false;
  CommandGate flags_only(twoJointLimits(), off);
  ASSERT_EQ(flags_only.offer(torque(0, {1.0, 1.0}), 0), std::nullopt);
  EXPECT_EQ(flags_only.decide(0, {5.0, 0.0}, {9.0, 0.0}).state, DriveState::kOk);
}

}  // namespace
}  // namespace jolt::sim
