// Admittance interface to a velocity-controlled base (seed 003 section 2.2.2): the base is
// simulated as
//
//   M_adm qdd_b + D_adm qd_b = tau_b,virt + tau_b,ext                                  (2)
//
// and the integrated velocity qd_b is the base velocity command (the base's own servo tracks
// it). tau_b,ext is the external force/torque on the base in its joint coordinates (x, y, yaw
// of the planar base: [N, N, Nm]; positive along the joint axes, i.e. it DRIVES the base),
// from measured signals, or 0 when not configured. The virtual torque makes the base follow the
// whole-body IK's base reference (q_d, qd_d, qdd_d) as a mass-spring-damper:
//
//   tau_b,virt = M_adm qdd_d + D_adm qd_d + K_adm (q_d - q_b)
//   =>  M_adm e_dd + D_adm e_dot + K_adm e = -tau_b,ext,   e = q_d - q_b.
//
// K_adm = 0 leaves a pure admittance (the base yields to a push with velocity
// tau_b,ext / D_adm, time constant M_adm / D_adm). M_adm, D_adm, K_adm are diagonal (per base
// joint). Each step integrates (2) exactly over dt for a force held constant over the step (zero
// order hold): qd(t+dt) = qd(t) e^{-dt/T} + (f / D)(1 - e^{-dt/T}), T = M / D (qd + f dt / M when
// D = 0), f the right-hand side of (2). The acceleration it reports (for the decoupling term of
// joint_impedance.h) is (2)'s qdd_b = (f - D qd) / M at the start of the step.
// Allocation: none after construction.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "jolt/config/archive.h"

namespace jolt::wholebody {

struct BaseAdmittanceConfig {
  std::vector<double> inertia;    // M_adm [kg, kg, kg m^2] per base joint
  std::vector<double> damping;    // D_adm [N s/m, N s/m, Nm s/rad]
  std::vector<double> stiffness;  // K_adm [N/m, N/m, Nm/rad]; empty = 0 (pure admittance)

  static constexpr double kMinInertia = 1e-3, kMaxInertia = 1e4;
  static constexpr double kMaxDamping = 1e5, kMaxStiffness = 1e5;
  void Serialize(config::Archive* a) {
    a->Visit("inertia", &inertia, config::Range(kMinInertia, kMaxInertia));
    a->Visit("damping", &damping, config::Range(0.0, kMaxDamping));
    a->Visit("stiffness", &stiffness, config::Range(0.0, kMaxStiffness));
  }
};

class BaseAdmittance {
 public:
  // num_base_joints base coordinates. Throws std::invalid_argument naming the key and entry
  // for wrong sizes or values out of range.
  BaseAdmittance(int num_base_joints, const BaseAdmittanceConfig& config);

  int size() const { return static_cast<int>(velocity_.size()); }
  // The admittance's velocity state (e.g. the measured base velocity when control starts).
  void reset(const Eigen::Ref<const Eigen::VectorXd>& velocity);

  // One control period of dt [s] (> 0): q_b measured base position; q_d, qd_d, qdd_d the IK's
  // base reference; external the external base force (nullptr = 0). Updates velocity() (the
  // command) and acceleration().
  void step(double dt, const Eigen::Ref<const Eigen::VectorXd>& q_b,
            const Eigen::Ref<const Eigen::VectorXd>& q_d,
            const Eigen::Ref<const Eigen::VectorXd>& qd_d,
            const Eigen::Ref<const Eigen::VectorXd>& qdd_d, const Eigen::VectorXd* external);

  const Eigen::VectorXd& velocity() const { return velocity_; }             // qd_b command
  const Eigen::VectorXd& acceleration() const { return acceleration_; }     // qdd_b of (2)
  const Eigen::VectorXd& virtualTorque() const { return virtual_torque_; }  // tau_b,virt

 private:
  Eigen::VectorXd inertia_, damping_, stiffness_;
  Eigen::VectorXd velocity_, acceleration_, virtual_torque_;
};

}  // namespace jolt::wholebody
