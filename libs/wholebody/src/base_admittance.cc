#include "jolt/wholebody/base_admittance.h"

#include "per_entry.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace jolt::wholebody {

BaseAdmittance::BaseAdmittance(int num_base_joints, const BaseAdmittanceConfig& config) {
  inertia_ = perEntry("base admittance", "base joint", config.inertia, "inertia", num_base_joints,
                      config.kMinInertia, config.kMaxInertia);
  damping_ = perEntry("base admittance", "base joint", config.damping, "damping", num_base_joints,
                      0.0, config.kMaxDamping);
  stiffness_ = config.stiffness.empty()
                   ? Eigen::VectorXd::Zero(num_base_joints)
                   : perEntry("base admittance", "base joint", config.stiffness, "stiffness",
                              num_base_joints, 0.0, config.kMaxStiffness);
  velocity_ = Eigen::VectorXd::Zero(num_base_joints);
  acceleration_ = Eigen::VectorXd::Zero(num_base_joints);
  virtual_torque_ = Eigen::VectorXd::Zero(num_base_joints);
}

void BaseAdmittance::reset(const Eigen::Ref<const Eigen::VectorXd>& velocity) {
  if (velocity.size() != size()) {
    throw std::invalid_argument("base admittance: reset velocity has " +
                                std::to_string(velocity.size()) + " entries, expected " +
                                std::to_string(size()));
  }
  velocity_ = velocity;
  acceleration_.setZero();
}

void BaseAdmittance::step(double dt, const Eigen::Ref<const Eigen::VectorXd>& q_b,
                          const Eigen::Ref<const Eigen::VectorXd>& q_d,
                          const Eigen::Ref<const Eigen::VectorXd>& qd_d,
                          const Eigen::Ref<const Eigen::VectorXd>& qdd_d,
                          const Eigen::VectorXd* external) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("base admittance: dt is " + std::to_string(dt));
  }
  for (int i = 0; i < size(); ++i) {
    virtual_torque_[i] =
        inertia_[i] * qdd_d[i] + damping_[i] * qd_d[i] + stiffness_[i] * (q_d[i] - q_b[i]);
    const double force = virtual_torque_[i] + (external ? (*external)[i] : 0.0);
    acceleration_[i] = (force - damping_[i] * velocity_[i]) / inertia_[i];
    if (damping_[i] > 0.0) {
      const double decay = std::exp(-dt * damping_[i] / inertia_[i]);
      velocity_[i] = velocity_[i] * decay + force / damping_[i] * (1.0 - decay);
    } else {
      velocity_[i] += force * dt / inertia_[i];
    }
  }
}

}  // namespace jolt::wholebody
