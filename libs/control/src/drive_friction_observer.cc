#include "jolt/control/drive_friction_observer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace jolt::control {

DriveFrictionObserver::DriveFrictionObserver(const DriveFrictionObserverConfig& config,
                                             std::vector<bool> torque_joints, double dt)
    : config_(config), torque_joints_(std::move(torque_joints)) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("drive friction observer: dt is " + std::to_string(dt));
  }
  if (!(config.bandwidth >= 0.0) || !std::isfinite(config.bandwidth)) {
    throw std::invalid_argument("drive friction observer: bandwidth is " +
                                std::to_string(config.bandwidth) + ", must be >= 0");
  }
  if (!(config.max_correction >= 0.0) || !std::isfinite(config.max_correction)) {
    throw std::invalid_argument("drive friction observer: max_correction is " +
                                std::to_string(config.max_correction) + ", must be >= 0");
  }
  alpha_ = 1.0 - std::exp(-config.bandwidth * dt);
  correction_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(torque_joints_.size()));
}

void DriveFrictionObserver::reset() { correction_.setZero(); }

bool DriveFrictionObserver::update(const Eigen::Ref<const Eigen::VectorXd>& tau_applied,
                                   const Eigen::Ref<const Eigen::VectorXd>& tau_measured,
                                   const Eigen::Ref<const Eigen::VectorXd>& feedforward) {
  const Eigen::Index n = correction_.size();
  if (tau_applied.size() != n || tau_measured.size() != n || feedforward.size() != n) {
    throw std::invalid_argument(
        "drive friction observer: inputs of size " + std::to_string(tau_applied.size()) + "/" +
        std::to_string(tau_measured.size()) + "/" + std::to_string(feedforward.size()) +
        ", expected " + std::to_string(n));
  }
  if (!config_.enabled()) return true;
  if (!tau_applied.allFinite() || !tau_measured.allFinite() || !feedforward.allFinite()) {
    return false;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!torque_joints_[j]) continue;
    const double residual = (tau_applied[j] - tau_measured[j]) - feedforward[j];
    const double next = correction_[j] + alpha_ * (residual - correction_[j]);
    correction_[j] = std::clamp(next, -config_.max_correction, config_.max_correction);
  }
  return true;
}

}  // namespace jolt::control
