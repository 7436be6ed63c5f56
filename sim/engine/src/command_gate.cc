#include "jolt/sim/command_gate.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace jolt::sim {
namespace {

// Relative slack of the torque-rate limit: a command whose rate is at the limit to 1e-9 (the QP
// feasibility tolerance of jolt's controller; its rate rows end at the limit to ~1e-13 Nm) is
// applied as sent.
constexpr double kTorqueRateRoundingAllowance = 1e-9;

std::string describeIndex(const char* what, size_t index, double value) {
  std::ostringstream out;
  out << what << "[" << index << "] = " << value;
  return out.str();
}

// Returns the index of the first non-finite entry, or -1.
int firstNonFinite(const std::vector<double>& values) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) return static_cast<int>(i);
  }
  return -1;
}

const char* modeName(int8_t mode) {
  switch (mode) {
    case JointCommand::kModeTorque:
      return "torque";
    case JointCommand::kModeJointImpedance:
      return "joint impedance";
    case JointCommand::kModeVelocity:
      return "velocity";
  }
  return "unknown";
}

}  // namespace

bool VelocityServos::drives(int joint) const {
  return std::find(joints.begin(), joints.end(), joint) != joints.end();
}

const char* reflexName(Reflex reflex) {
  switch (reflex) {
    case Reflex::kNone:
      return "none";
    case Reflex::kJointVelocity:
      return "joint_velocity";
    case Reflex::kJointPosition:
      return "joint_position";
  }
  return "?";
}

CommandGate::CommandGate(JointLimits limits, GatePolicy policy, VelocityServos servos)
    : limits_(std::move(limits)), policy_(policy), servos_(std::move(servos)) {
  if (limits_.tau_max.empty())
    throw std::invalid_argument("CommandGate: no joints (tau_max empty)");
  const size_t n = limits_.tau_max.size();
  for (size_t i = 0; i < n; ++i) {
    if (!(limits_.tau_max[i] > 0)) {
      throw std::invalid_argument(
          "CommandGate: " + describeIndex("tau_max", i, limits_.tau_max[i]) + " must be > 0");
    }
  }
  // Absent bounds are unbounded.
  auto fill = [n](const char* name, std::vector<double>* values, double absent) {
    if (values->empty()) values->assign(n, absent);
    if (values->size() != n) {
      throw std::invalid_argument("CommandGate: " + std::string(name) + " has " +
                                  std::to_string(values->size()) + " entries, tau_max " +
                                  std::to_string(n));
    }
  };
  fill("q_min", &limits_.q_min, -kInfinity);
  fill("q_max", &limits_.q_max, kInfinity);
  fill("qd_max", &limits_.qd_max, kInfinity);
  fill("tau_rate_max", &limits_.tau_rate_max, kInfinity);
  for (size_t i = 0; i < n; ++i) {
    if (!(limits_.qd_max[i] > 0) || !(limits_.tau_rate_max[i] > 0) ||
        !(limits_.q_min[i] <= limits_.q_max[i])) {
      throw std::invalid_argument("CommandGate: joint " + std::to_string(i) +
                                  " needs qd_max > 0, tau_rate_max > 0 and q_min <= q_max");
    }
  }
  if (policy_.max_age_steps < 0) {
    throw std::invalid_argument(
        "CommandGate: max_age_steps = " + std::to_string(policy_.max_age_steps) + " must be >= 0");
  }
  if (!(policy_.timestep > 0) || !std::isfinite(policy_.timestep)) {
    throw std::invalid_argument("CommandGate: timestep = " + std::to_string(policy_.timestep) +
                                " s must be > 0");
  }
  position_guard_low_ = limits_.q_min;
  position_guard_high_ = limits_.q_max;
  tau_previous_.assign(n, 0.0);
  const size_t servo_count = servos_.joints.size();
  if (servos_.gain.size() != servo_count || servos_.acceleration_limit.size() != servo_count) {
    throw std::invalid_argument(
        "CommandGate: velocity servos need one gain and one "
        "acceleration limit per servo joint");
  }
  servo_of_joint_.assign(n, -1);
  for (size_t k = 0; k < servo_count; ++k) {
    const int joint = servos_.joints[k];
    if (joint < 0 || static_cast<size_t>(joint) >= n || servo_of_joint_[joint] >= 0) {
      throw std::invalid_argument("CommandGate: velocity servo joint " + std::to_string(joint) +
                                  " is not a distinct robot joint");
    }
    if (!(servos_.gain[k] > 0) || !std::isfinite(servos_.gain[k]) ||
        !(servos_.acceleration_limit[k] > 0)) {
      throw std::invalid_argument("CommandGate: velocity servo of joint " + std::to_string(joint) +
                                  " needs gain > 0 and acceleration_limit > 0");
    }
    servo_of_joint_[joint] = static_cast<int>(k);
  }
  servo_reference_.assign(n, 0.0);
}

void CommandGate::clear() {
  held_.reset();
  has_previous_ = false;
  servo_reference_valid_ = false;
  reflex_ = ReflexState{};
  position_guard_low_ = limits_.q_min;
  position_guard_high_ = limits_.q_max;
}

void CommandGate::trip(Reflex kind, const char* counter, int joint, double value, double limit,
                       int64_t current_seq) {
  ++counters_[counter];
  reflex_.kind = kind;
  reflex_.joint = joint;
  reflex_.value = value;
  reflex_.limit = limit;
  reflex_.seq = current_seq;
  std::ostringstream out;
  out << counter << ": joint " << joint << (kind == Reflex::kJointVelocity ? " qd = " : " q = ")
      << value << (kind == Reflex::kJointVelocity ? " beyond qd_max " : " beyond its limit ")
      << limit << " at state " << current_seq << "; braked until SIM_CONTROL RECOVER";
  reflex_.message = out.str();
  last_reason_ = reflex_.message;
  held_.reset();
}

bool CommandGate::checkReflexes(int64_t current_seq, const std::vector<double>& q,
                                const std::vector<double>& qd) {
  if (reflex_.kind != Reflex::kNone) return true;
  if (!policy_.reflexes) return false;
  const size_t n = limits_.tau_max.size();
  for (size_t i = 0; i < n; ++i) {
    const double speed = std::abs(qd.at(i));
    // !(<=): a NaN velocity trips it too.
    if (!(speed <= limits_.qd_max[i])) {
      trip(Reflex::kJointVelocity, kReasonReflexVelocity, static_cast<int>(i), qd[i],
           limits_.qd_max[i], current_seq);
      return true;
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const double position = q.at(i);
    // A joint recovered beyond its limit: the guard follows it inward, and is the limit again
    // once the joint is back in range.
    if (position >= limits_.q_min[i]) {
      position_guard_low_[i] = limits_.q_min[i];
    } else {
      position_guard_low_[i] =
          std::max(position_guard_low_[i], position - kPositionReflexRecoverySlack);
    }
    if (position <= limits_.q_max[i]) {
      position_guard_high_[i] = limits_.q_max[i];
    } else {
      position_guard_high_[i] =
          std::min(position_guard_high_[i], position + kPositionReflexRecoverySlack);
    }
    if (!(position >= position_guard_low_[i] && position <= position_guard_high_[i])) {
      const bool low = !(position >= position_guard_low_[i]);
      trip(Reflex::kJointPosition, kReasonReflexPosition, static_cast<int>(i), position,
           low ? limits_.q_min[i] : limits_.q_max[i], current_seq);
      return true;
    }
  }
  return false;
}

std::optional<std::string> CommandGate::recover(const std::vector<double>& q,
                                                const std::vector<double>& qd) {
  if (reflex_.kind == Reflex::kNone) return std::nullopt;
  const size_t n = limits_.tau_max.size();
  for (size_t i = 0; i < n; ++i) {
    if (!(std::abs(qd.at(i)) <= limits_.qd_max[i])) {
      std::ostringstream out;
      out << "reflex recovery refused: joint " << i << " still moves at qd = " << qd[i]
          << " beyond qd_max " << limits_.qd_max[i];
      return out.str();
    }
  }
  for (size_t i = 0; i < n; ++i) {
    // Out of range: may be driven back in, not further out (checkReflexes).
    position_guard_low_[i] = std::min(limits_.q_min[i], q.at(i) - kPositionReflexRecoverySlack);
    position_guard_high_[i] = std::max(limits_.q_max[i], q[i] + kPositionReflexRecoverySlack);
    if (q[i] >= limits_.q_min[i]) position_guard_low_[i] = limits_.q_min[i];
    if (q[i] <= limits_.q_max[i]) position_guard_high_[i] = limits_.q_max[i];
  }
  ++counters_[kReasonReflexRecovered];
  reflex_ = ReflexState{};
  held_.reset();
  has_previous_ = false;
  return std::nullopt;
}

DriveDecision CommandGate::brake(DriveDecision decision, DriveState state, const char* counter) {
  std::fill(decision.tau_requested.begin(), decision.tau_requested.end(), 0.0);
  std::fill(decision.tau_applied.begin(), decision.tau_applied.end(), 0.0);
  decision.state = state;
  ++counters_[counter];
  has_previous_ = false;
  servo_reference_valid_ = false;
  return decision;
}

int64_t CommandGate::counter(const std::string& name) const {
  const auto it = counters_.find(name);
  return it == counters_.end() ? 0 : it->second;
}

std::string CommandGate::reject(const char* counter, const std::string& message) {
  ++counters_[counter];
  last_reason_ = std::string(counter) + ": " + message;
  return last_reason_;
}

std::optional<std::string> CommandGate::offer(const JointCommand& command, int64_t current_seq) {
  const size_t n = limits_.tau_max.size();
  if (command.state_seq > current_seq) {
    return reject(kReasonFutureSeq, "state_seq " + std::to_string(command.state_seq) +
                                        " is newer than the current state " +
                                        std::to_string(current_seq));
  }
  if (command.state_seq < current_seq - policy_.max_age_steps) {
    return reject(kReasonLate, "state_seq " + std::to_string(command.state_seq) +
                                   " is older than the current state " +
                                   std::to_string(current_seq) + " by more than " +
                                   std::to_string(policy_.max_age_steps) + " steps");
  }
  if (const auto rejection = checkModes(command)) return rejection;
  const bool impedance =
      std::count(command.mode.begin(), command.mode.end(), JointCommand::kModeJointImpedance) > 0;
  const bool velocity =
      std::count(command.mode.begin(), command.mode.end(), JointCommand::kModeVelocity) > 0;
  const std::vector<std::pair<const char*, const std::vector<double>*>> fields = {
      {"tau_feedforward", &command.tau_feedforward},
      {"q_desired", &command.q_desired},
      {"qd_desired", &command.qd_desired},
      {"stiffness", &command.stiffness},
      {"damping", &command.damping}};
  for (const auto& [name, values] : fields) {
    // Torque mode only needs the feedforward, velocity mode qd_desired too; the other arrays may
    // be empty or full.
    const bool required = impedance || values == &command.tau_feedforward ||
                          (velocity && values == &command.qd_desired);
    if (values->size() != n && (required || !values->empty())) {
      return reject(kReasonJointCount, std::string(name) + " has " +
                                           std::to_string(values->size()) + " entries, expected " +
                                           std::to_string(n));
    }
    const int bad = firstNonFinite(*values);
    if (bad >= 0 && (required || !values->empty())) {
      return reject(kReasonNonFinite, describeIndex(name, bad, (*values)[bad]));
    }
  }
  if (impedance) {
    for (size_t i = 0; i < n; ++i) {
      if (command.mode[i] != JointCommand::kModeJointImpedance) continue;
      if (command.stiffness[i] < 0 || command.stiffness[i] > policy_.max_stiffness) {
        return reject(kReasonBadGain, describeIndex("stiffness", i, command.stiffness[i]) +
                                          " outside [0, " + std::to_string(policy_.max_stiffness) +
                                          "]");
      }
      if (command.damping[i] < 0 || command.damping[i] > policy_.max_damping) {
        return reject(kReasonBadGain, describeIndex("damping", i, command.damping[i]) +
                                          " outside [0, " + std::to_string(policy_.max_damping) +
                                          "]");
      }
    }
  }
  if (!held_ || command.state_seq >= held_->state_seq) held_ = command;
  return std::nullopt;
}

std::optional<std::string> CommandGate::checkModes(const JointCommand& command) {
  const size_t n = limits_.tau_max.size();
  if (command.mode.size() != n) {
    return reject(kReasonJointCount, "mode has " + std::to_string(command.mode.size()) +
                                         " entries, expected " + std::to_string(n));
  }
  for (size_t i = 0; i < n; ++i) {
    const int8_t mode = command.mode[i];
    if (mode != JointCommand::kModeTorque && mode != JointCommand::kModeJointImpedance &&
        mode != JointCommand::kModeVelocity) {
      return reject(kReasonBadMode, "mode[" + std::to_string(i) + "] = " + std::to_string(mode));
    }
    const bool servo = servo_of_joint_[i] >= 0;
    if (servo != (mode == JointCommand::kModeVelocity)) {
      return reject(kReasonModeMismatch,
                    "mode[" + std::to_string(i) + "] = " + modeName(mode) + ": joint " +
                        std::to_string(i) + " accepts " +
                        (servo ? "velocity only (a velocity servo)"
                               : "torque or joint impedance only (a torque motor)"));
    }
  }
  return std::nullopt;
}

double CommandGate::servoTorque(size_t i, double qd_commanded, double qd) {
  const int k = servo_of_joint_[i];
  const double step = servos_.acceleration_limit[k] * policy_.timestep;
  double& reference = servo_reference_[i];
  reference += std::clamp(qd_commanded - reference, -step, step);
  return servos_.gain[k] * (reference - qd);
}

DriveDecision CommandGate::decide(int64_t current_seq, const std::vector<double>& q,
                                  const std::vector<double>& qd) {
  const size_t n = limits_.tau_max.size();
  DriveDecision decision;
  decision.tau_requested.assign(n, 0.0);
  decision.tau_applied.assign(n, 0.0);
  if (checkReflexes(current_seq, q, qd)) {
    decision.reflex = reflex_.kind;
    decision.reflex_joint = reflex_.joint;
    return brake(std::move(decision), DriveState::kReflex, kReasonReflexBraking);
  }
  if (!held_ || held_->state_seq < current_seq - policy_.max_age_steps) {
    held_.reset();
    return brake(std::move(decision), DriveState::kBraking, kReasonBraking);
  }
  if (!servo_reference_valid_) {
    for (const int joint : servos_.joints) servo_reference_[joint] = qd.at(joint);
    servo_reference_valid_ = true;
  }
  bool clamped = false, rate_limited = false;
  int first_clamped = -1;
  for (size_t i = 0; i < n; ++i) {
    const int8_t mode = held_->mode[i];
    double tau = 0.0;
    if (mode == JointCommand::kModeVelocity) {
      tau = servoTorque(i, held_->qd_desired[i], qd.at(i));
    } else {
      tau = held_->tau_feedforward[i];
    }
    if (mode == JointCommand::kModeJointImpedance) {
      tau += held_->stiffness[i] * (held_->q_desired[i] - q.at(i)) +
             held_->damping[i] * (held_->qd_desired[i] - qd.at(i));
    }
    decision.tau_requested[i] = tau;
    const double limit = limits_.tau_max[i];
    double applied = std::clamp(tau, -limit, limit);
    if (applied != tau && first_clamped < 0) first_clamped = static_cast<int>(i);
    clamped |= applied != tau;
    if (has_previous_) {
      // inf: no limit. A controller that bounds its own torque rate at the same limit meets it
      // only to its solver's tolerance: that rounding is not clipped.
      const double step =
          limits_.tau_rate_max[i] * policy_.timestep * (1.0 + kTorqueRateRoundingAllowance);
      const double limited = std::clamp(applied, tau_previous_[i] - step, tau_previous_[i] + step);
      rate_limited |= limited != applied;
      applied = limited;
    }
    // The torque the motor would get (after impedance terms, saturation and rate limit) must be
    // finite: std::clamp(NaN) is NaN, and finite inputs can overflow (inf - inf).
    if (!std::isfinite(tau) || !std::isfinite(applied)) {
      last_reason_ = std::string(kReasonNonFiniteTorque) + ": " + describeIndex("tau", i, tau) +
                     (mode == JointCommand::kModeJointImpedance
                          ? " (tau_feedforward + stiffness (q_desired - q) + damping "
                            "(qd_desired - qd))"
                      : mode == JointCommand::kModeVelocity ? " (velocity servo)"
                                                            : " (tau_feedforward)");
      held_.reset();
      return brake(std::move(decision), DriveState::kBraking, kReasonNonFiniteTorque);
    }
    decision.tau_applied[i] = applied;
  }
  decision.state = clamped || rate_limited ? DriveState::kClamped : DriveState::kOk;
  if (clamped) {
    ++counters_[kReasonClamped];
    last_reason_ = std::string(kReasonClamped) + ": " +
                   describeIndex("tau", first_clamped, decision.tau_requested[first_clamped]) +
                   " exceeds tau_max " + std::to_string(limits_.tau_max[first_clamped]);
  }
  if (rate_limited) {
    ++counters_[kReasonRateLimited];
    if (!clamped) {
      last_reason_ = std::string(kReasonRateLimited) +
                     ": the torque changed faster than tau_rate_max in one step";
    }
  }
  tau_previous_ = decision.tau_applied;
  has_previous_ = true;
  return decision;
}

}  // namespace jolt::sim
