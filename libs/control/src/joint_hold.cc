#include "jolt/control/joint_hold.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace jolt::control {

namespace {
void requireNonNegativeGains(const Eigen::VectorXd& gains, int nv, const char* what) {
  requireFiniteVector(gains, nv, what);
  for (int i = 0; i < gains.size(); ++i) {
    if (gains[i] < 0.0) {
      std::ostringstream message;
      message << what << "[" << i << "] must be >= 0, got " << gains[i];
      throw std::invalid_argument(message.str());
    }
  }
}
}  // namespace

JointHold::JointHold(const model::Model& model, JointHoldGains gains)
    : model_(model),
      data_(model),
      gains_(std::move(gains)),
      effort_limits_(model.effortLimits()),
      q_hold_(Eigen::VectorXd::Zero(model.nv())),
      tau_(Eigen::VectorXd::Zero(model.nv())) {
  requireNonNegativeGains(gains_.stiffness, model.nv(), "joint hold stiffness");
  requireNonNegativeGains(gains_.damping, model.nv(), "joint hold damping");
}

void JointHold::setHoldPosture(const Eigen::Ref<const Eigen::VectorXd>& q_hold) {
  requireFiniteVector(q_hold, model_.nv(), "joint hold posture");
  q_hold_ = q_hold;
  has_hold_posture_ = true;
}

const Eigen::VectorXd& JointHold::torque(const Eigen::Ref<const Eigen::VectorXd>& q,
                                         const Eigen::Ref<const Eigen::VectorXd>& qd) {
  requireFiniteVector(q, model_.nv(), "joint position q");
  requireFiniteVector(qd, model_.nv(), "joint velocity qd");
  if (!has_hold_posture_) setHoldPosture(q);
  const Eigen::VectorXd& gravity_torque = model::gravity(model_, data_, q);
  tau_ =
      gravity_torque + gains_.stiffness.cwiseProduct(q_hold_ - q) - gains_.damping.cwiseProduct(qd);
  saturated_ = false;
  for (int i = 0; i < tau_.size(); ++i) {
    // Effort limits are finite for a real arm; an infinite one leaves the joint unclipped.
    if (std::abs(tau_[i]) > effort_limits_[i]) {
      tau_[i] = std::copysign(effort_limits_[i], tau_[i]);
      saturated_ = true;
    }
  }
  return tau_;
}

}  // namespace jolt::control
