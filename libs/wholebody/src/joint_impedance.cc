#include "jolt/wholebody/joint_impedance.h"

#include "per_entry.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace jolt::wholebody {

JointImpedance::JointImpedance(const model::Model& model, std::vector<int> base_joints,
                               const JointImpedanceConfig& config)
    : base_joints_(std::move(base_joints)), config_(config) {
  const int n = model.nv();
  std::vector<char> is_base(n, 0);
  for (int joint : base_joints_) {
    if (joint < 0 || joint >= n || is_base[joint]) {
      throw std::invalid_argument("joint impedance: base joint index " + std::to_string(joint) +
                                  " is out of range or repeated (model has " + std::to_string(n) +
                                  " joints)");
    }
    is_base[joint] = 1;
  }
  for (int j = 0; j < n; ++j) {
    if (!is_base[j]) upper_joints_.push_back(j);
  }
  const int m = static_cast<int>(upper_joints_.size());
  stiffness_ = perEntry("joint impedance", "upper-body joint", config.stiffness, "stiffness", m,
                        0.0, config.kMaxStiffness);
  damping_ = perEntry("joint impedance", "upper-body joint", config.damping, "damping", m, 0.0,
                      config.kMaxDamping);
  if (config.external_torque == ExternalTorqueUse::kInertiaShaping && config.inertia.empty()) {
    inertia_ = Eigen::VectorXd::Ones(m);  // unused
  } else {
    inertia_ = perEntry("joint impedance", "upper-body joint", config.inertia, "inertia", m,
                        config.kMinInertia, config.kMaxInertia);
  }
  acceleration_ = Eigen::VectorXd::Zero(n);
  viscous_ = Eigen::VectorXd::Zero(n);
  coulomb_ = Eigen::VectorXd::Zero(n);
  friction_feedforward_ = Eigen::VectorXd::Zero(n);
}

void JointImpedance::setFriction(const control::JointFriction& friction) {
  const int n = static_cast<int>(acceleration_.size());
  for (const auto& [values, key] :
       {std::pair{&friction.viscous, "viscous"}, std::pair{&friction.coulomb, "coulomb"}}) {
    if (values->size() != 0 && values->size() != n) {
      throw std::invalid_argument(std::string("joint impedance: friction ") + key + " has " +
                                  std::to_string(values->size()) + " entries, expected " +
                                  std::to_string(n) + " (or none)");
    }
    if (values->size() != 0 && !((values->array() >= 0.0).all() && values->allFinite())) {
      throw std::invalid_argument(std::string("joint impedance: friction ") + key +
                                  " must be finite and >= 0");
    }
  }
  if (!(friction.coulomb_velocity > 0.0) || !std::isfinite(friction.coulomb_velocity)) {
    throw std::invalid_argument("joint impedance: friction coulomb_velocity must be > 0");
  }
  viscous_ = friction.viscous.size() ? friction.viscous : Eigen::VectorXd::Zero(n);
  coulomb_ = friction.coulomb.size() ? friction.coulomb : Eigen::VectorXd::Zero(n);
  coulomb_velocity_ = friction.coulomb_velocity;
}

void JointImpedance::compute(const model::Model& model, model::Data& data,
                             const ImpedanceInput& input, Eigen::VectorXd* tau) {
  const bool measured = config_.external_torque == ExternalTorqueUse::kMeasured;
  const bool shaping = config_.external_torque == ExternalTorqueUse::kInertiaShaping;
  const Eigen::VectorXd& q = *input.q;
  const Eigen::VectorXd& qd = *input.qd;
  for (int joint : base_joints_) acceleration_[joint] = (*input.base_acceleration)[joint];
  const int m = static_cast<int>(upper_joints_.size());
  for (int i = 0; i < m; ++i) {
    const int j = upper_joints_[i];
    const double spring = damping_[i] * ((*input.qd_desired)[j] - qd[j]) +
                          stiffness_[i] * ((*input.q_desired)[j] - q[j]);
    const double load = measured && input.external_torque ? (*input.external_torque)[j] : 0.0;
    // kInertiaShaping: y = qdd_d here; the spring enters tau directly below (M_d = M_qq).
    acceleration_[j] = (*input.qdd_desired)[j] + (shaping ? 0.0 : (spring - load) / inertia_[i]);
  }
  const Eigen::VectorXd& rnea = model::inverseDynamics(model, data, q, qd, acceleration_);
  tau->setZero(model.nv());
  for (int i = 0; i < m; ++i) {
    const int j = upper_joints_[i];
    friction_feedforward_[j] =
        viscous_[j] * qd[j] + coulomb_[j] * std::tanh(qd[j] / coulomb_velocity_);
    double value = rnea[j] + friction_feedforward_[j];
    if (measured && input.external_torque) value += (*input.external_torque)[j];
    if (shaping) {
      value += damping_[i] * ((*input.qd_desired)[j] - qd[j]) +
               stiffness_[i] * ((*input.q_desired)[j] - q[j]);
    }
    (*tau)[j] = value;
  }
}

}  // namespace jolt::wholebody
