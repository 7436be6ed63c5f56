#include "jolt/sim/command_gate.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace jolt::sim {
namespace {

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

}  // namespace

CommandGate::CommandGate(JointLimits limits, GatePolicy policy)
    : limits_(std::move(limits)), policy_(policy) {
  if (limits_.tau_max.empty())
    throw std::invalid_argument("CommandGate: no joints (tau_max empty)");
  for (size_t i = 0; i < limits_.tau_max.size(); ++i) {
    if (!(limits_.tau_max[i] > 0)) {
      throw std::invalid_argument(
          "CommandGate: " + describeIndex("tau_max", i, limits_.tau_max[i]) + " must be > 0");
    }
  }
  if (policy_.max_age_steps < 0) {
    throw std::invalid_argument(
        "CommandGate: max_age_steps = " + std::to_string(policy_.max_age_steps) + " must be >= 0");
  }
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
  if (command.mode != JointCommand::kModeTorque &&
      command.mode != JointCommand::kModeJointImpedance) {
    return reject(kReasonBadMode, "mode = " + std::to_string(command.mode));
  }
  const bool impedance = command.mode == JointCommand::kModeJointImpedance;
  const std::vector<std::pair<const char*, const std::vector<double>*>> fields = {
      {"tau_feedforward", &command.tau_feedforward},
      {"q_desired", &command.q_desired},
      {"qd_desired", &command.qd_desired},
      {"stiffness", &command.stiffness},
      {"damping", &command.damping}};
  for (const auto& [name, values] : fields) {
    // Torque mode only needs the feedforward; the other arrays may be empty or full.
    const bool required = impedance || values == &command.tau_feedforward;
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

DriveDecision CommandGate::decide(int64_t current_seq, const std::vector<double>& q,
                                  const std::vector<double>& qd) {
  const size_t n = limits_.tau_max.size();
  DriveDecision decision;
  decision.tau_requested.assign(n, 0.0);
  decision.tau_applied.assign(n, 0.0);
  if (!held_ || held_->state_seq < current_seq - policy_.max_age_steps) {
    held_.reset();
    decision.state = DriveState::kBraking;
    ++counters_[kReasonBraking];
    return decision;
  }
  const bool impedance = held_->mode == JointCommand::kModeJointImpedance;
  bool clamped = false;
  for (size_t i = 0; i < n; ++i) {
    double tau = held_->tau_feedforward[i];
    if (impedance) {
      tau += held_->stiffness[i] * (held_->q_desired[i] - q.at(i)) +
             held_->damping[i] * (held_->qd_desired[i] - qd.at(i));
    }
    decision.tau_requested[i] = tau;
    const double limit = limits_.tau_max[i];
    decision.tau_applied[i] = std::clamp(tau, -limit, limit);
    clamped |= decision.tau_applied[i] != tau;
  }
  decision.state = clamped ? DriveState::kClamped : DriveState::kOk;
  if (clamped) {
    ++counters_[kReasonClamped];
    for (size_t i = 0; i < n; ++i) {
      if (decision.tau_applied[i] != decision.tau_requested[i]) {
        last_reason_ = std::string(kReasonClamped) + ": " +
                       describeIndex("tau", i, decision.tau_requested[i]) + " exceeds tau_max " +
                       std::to_string(limits_.tau_max[i]);
        break;
      }
    }
  }
  return decision;
}

}  // namespace jolt::sim
