// The drives' safety logic, as on a real torque-controlled arm: validates each incoming command,
// keeps the newest valid one, saturates it at the effort limits and brakes when no valid command
// is fresh enough (watchdog). Every rejection, clamp and brake is counted by reason.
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
inline constexpr const char* kReasonBadGain = "rejected_bad_gain";
inline constexpr const char* kReasonClamped = "clamped_torque";
inline constexpr const char* kReasonBraking = "braking_no_valid_command";

struct GatePolicy {
  // A command answering state s may drive the steps from states s .. s + max_age_steps.
  // Lock-step: 0 (only the command answering the current state). Real time: the command
  // timeout (default 5 ms) in steps.
  int64_t max_age_steps = 0;
  // Impedance gains above these are rejected (a typo of 1e6 must not reach the drives).
  double max_stiffness = 1e4;  // [Nm/rad]
  double max_damping = 1e3;    // [Nm s/rad]
};

class CommandGate {
 public:
  CommandGate(JointLimits limits, GatePolicy policy);

  // Offers a command received while the sim is at state `current_seq`. Returns std::nullopt if
  // accepted, else the rejection message (quantity and value), also kept in lastReason().
  std::optional<std::string> offer(const JointCommand& command, int64_t current_seq);

  // What the drives do for the step leaving state `current_seq` (q, qd of that state).
  DriveDecision decide(int64_t current_seq, const std::vector<double>& q,
                       const std::vector<double>& qd);

  // Forgets the held command (after a reset).
  void clear() { held_.reset(); }

  const std::map<std::string, int64_t>& counters() const { return counters_; }
  int64_t counter(const std::string& name) const;
  const std::string& lastReason() const { return last_reason_; }
  const JointLimits& limits() const { return limits_; }
  const GatePolicy& policy() const { return policy_; }

 private:
  std::string reject(const char* counter, const std::string& message);

  JointLimits limits_;
  GatePolicy policy_;
  std::optional<JointCommand> held_;
  std::map<std::string, int64_t> counters_;
  std::string last_reason_;
};

}  // namespace jolt::sim
