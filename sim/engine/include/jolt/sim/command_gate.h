// The drives' safety logic, as on a real torque-controlled arm: validates each incoming command,
// keeps the newest valid one, saturates it at the effort and torque-rate limits, brakes when no
// valid command is fresh enough (watchdog) or when the torque it would apply is not finite, and
// trips latched reflexes at the joint velocity and position limits. Every rejection, clamp,
// brake and reflex is counted by reason.
//
// Torque per step, joint i (state q, qd of the step's start):
//   tau_req = tau_ff                                         (torque mode)
//   tau_req = tau_ff + K (q_des - q) + D (qd_des - qd)       (joint impedance)
//   tau_req = gain (qd_ref - qd), qd_ref rate-limited to qd_des   (velocity: VelocityServos)
//   tau_sat = clamp(tau_req, -tau_max, tau_max)
//   tau     = clamp(tau_sat, tau_prev - rate dt, tau_prev + rate dt)   (rate = tau_rate_max,
//             with a relative 1e-9 allowance: a controller's own rate rows at the same limit
//             are met to its solver's tolerance, and that rounding is not clipped)
// tau_prev is the torque applied in the previous step; after a braked step (brake engaged, no
// motor torque) the drive starts afresh from the command, as a real arm releases its brakes
// into the controller's first command. A non-finite tau_req or tau (finite inputs can overflow,
// or sum to inf - inf = NaN) brakes the step and drops the held command: NaN never reaches a
// motor.
//
// Reflexes (like Franka's joint_velocity_violation / joint_position_limits_violation): at the
// start of a step, |qd_i| > qd_max_i or q_i outside [q_min_i, q_max_i] (the SIM_TRUTH bound
// flags' thresholds) trips the reflex: the drives brake from that step on, ignoring commands,
// until recover() (SIM_CONTROL RECOVER) or clear() (reset). Recovery is refused while a joint is
// faster than its velocity limit. A joint still beyond its position limit at recovery may be
// driven back: its position reflex then trips only if it moves more than
// kPositionReflexRecoverySlack further out than the innermost position it has reached since;
// back inside the range it is armed at the limit again.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "jolt/sim/types.h"

namespace jolt::sim {

// Counter names (also the reasons shown on HEARTBEAT).
inline constexpr const char* kReasonLate = "rejected_late";
inline constexpr const char* kReasonFutureSeq = "rejected_future_seq";
inline constexpr const char* kReasonJointCount = "rejected_wrong_joint_count";
inline constexpr const char* kReasonNonFinite = "rejected_non_finite";
inline constexpr const char* kReasonBadMode = "rejected_bad_mode";
inline constexpr const char* kReasonModeMismatch = "rejected_mode_mismatch";
inline constexpr const char* kReasonBadGain = "rejected_bad_gain";
inline constexpr const char* kReasonClamped = "clamped_torque";
inline constexpr const char* kReasonBraking = "braking_no_valid_command";
inline constexpr const char* kReasonRateLimited = "rate_limited_torque";
inline constexpr const char* kReasonNonFiniteTorque = "braking_non_finite_torque";
inline constexpr const char* kReasonReflexVelocity = "reflex_joint_velocity";  // trips
inline constexpr const char* kReasonReflexPosition = "reflex_joint_position";  // trips
inline constexpr const char* kReasonReflexBraking = "braking_reflex";          // braked steps
inline constexpr const char* kReasonReflexRecovered = "reflex_recoveries";

// [rad or m] how far a joint recovered beyond its position limit may drift further out.
inline constexpr double kPositionReflexRecoverySlack = 0.005;

// A latched reflex.
struct ReflexState {
  Reflex kind = Reflex::kNone;
  int joint = -1;
  double value = 0.0;  // qd or q that tripped it [rad/s or rad]
  double limit = 0.0;  // the limit it crossed
  int64_t seq = -1;    // state at which it tripped
  std::string message;
};

struct GatePolicy {
  // A command answering state s may drive the steps from states s .. s + max_age_steps.
  // Lock-step: 0 (only the command answering the current state). Real time: the command
  // timeout (default 5 ms) in steps.
  int64_t max_age_steps = 0;
  // Impedance gains above these are rejected (a typo of 1e6 must not reach the drives).
  double max_stiffness = 1e4;  // [Nm/rad]
  double max_damping = 1e3;    // [Nm s/rad]
  double timestep = 1e-3;      // [s] one drive step (torque-rate limit)
  bool reflexes = true;        // joint velocity / position reflexes (off: flags only)
};

class CommandGate {
 public:
  CommandGate(JointLimits limits, GatePolicy policy, VelocityServos servos = {});

  // Offers a command received while the sim is at state `current_seq`. Returns std::nullopt if
  // accepted, else the rejection message (quantity and value), also kept in lastReason().
  std::optional<std::string> offer(const JointCommand& command, int64_t current_seq);

  // What the drives do for the step leaving state `current_seq` (q, qd of that state).
  DriveDecision decide(int64_t current_seq, const std::vector<double>& q,
                       const std::vector<double>& qd);

  // Clears a latched reflex at state (q, qd). Returns std::nullopt when cleared (or when none was
  // latched), else why not (a joint still faster than its velocity limit).
  std::optional<std::string> recover(const std::vector<double>& q, const std::vector<double>& qd);
  const ReflexState& reflex() const { return reflex_; }

  // Forgets the held command, the torque-rate reference and any reflex (after a reset: the arm
  // is back in its initial state).
  void clear();

  const std::map<std::string, int64_t>& counters() const { return counters_; }
  int64_t counter(const std::string& name) const;
  const std::string& lastReason() const { return last_reason_; }
  const JointLimits& limits() const { return limits_; }
  const GatePolicy& policy() const { return policy_; }
  const VelocityServos& servos() const { return servos_; }

 private:
  std::string reject(const char* counter, const std::string& message);
  // Trips a reflex when (q, qd) is beyond the limits; returns whether one is latched.
  bool checkReflexes(int64_t current_seq, const std::vector<double>& q,
                     const std::vector<double>& qd);
  void trip(Reflex kind, const char* counter, int joint, double value, double limit,
            int64_t current_seq);
  DriveDecision brake(DriveDecision decision, DriveState state, const char* counter);
  std::optional<std::string> checkModes(const JointCommand& command);
  // The velocity servo's torque for joint i (advances its reference by one step).
  double servoTorque(size_t i, double qd_commanded, double qd);

  JointLimits limits_;
  GatePolicy policy_;
  VelocityServos servos_;
  std::vector<int> servo_of_joint_;      // index into servos_ per joint, -1: a torque motor
  std::vector<double> servo_reference_;  // qd_ref per joint (servo joints only) [rad/s or m/s]
  bool servo_reference_valid_ = false;   // false after a brake: restart from the measured qd
  std::optional<JointCommand> held_;
  ReflexState reflex_;
  // Position reflex thresholds (q_min/q_max, or beyond them after a recovery out of range).
  std::vector<double> position_guard_low_, position_guard_high_;
  std::vector<double> tau_previous_;  // applied in the previous step
  bool has_previous_ = false;         // the previous step applied a command (no brake)
  std::map<std::string, int64_t> counters_;
  std::string last_reason_;
};

}  // namespace jolt::sim
