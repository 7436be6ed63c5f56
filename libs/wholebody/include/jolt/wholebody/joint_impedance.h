// Joint impedance with base/upper-body decoupling (seed 003 section 2.2.3).
//
// Joints split into the base q_b (velocity-servoed: the admittance interface drives them, see
// base_admittance.h) and the upper body q_q (torque-controlled). Seed dynamics of the upper
// body, sign convention of the seed:
//
//   M_qb qdd_b + M_qq qdd_q + C_qb qd_b + C_qq qd_q + g_q = tau_q - tau_ext      (1)
//
// tau_ext is the external LOAD torque: a force F applied to the robot at a point with Jacobian
// J gives tau_ext = -J^T F. With e = q_d - q (q_d from the whole-body IK), the control is
//
//   kMeasured:        y = qdd_d + M_d^-1 (D_d e_dot + K_d e - tau_ext),
//                     tau_q = M_qq y + n + tau_ext + u_comp
//   kIgnored:         the same with tau_ext = 0 in both
//   kInertiaShaping:  M_d = M_qq, which needs no tau_ext:
//                     tau_q = M_qq qdd_d + D_d e_dot + K_d e + n + u_comp
//
// with n = C_qq qd_q + g_q and u_comp = M_qb qdd_b + C_qb qd_b (the decoupling term, qdd_b the
// admittance's base acceleration). The closed loops (tested against these equations on the
// model's own dynamics):
//
//   kMeasured:        M_d e_dd + D_d e_dot + K_d e = tau_ext
//   kIgnored:         M_d e_dd + D_d e_dot + K_d e = M_d M_qq^-1 tau_ext
//   kInertiaShaping:  M_qq e_dd + D_d e_dot + K_d e = tau_ext
//
// n + u_comp + M_qq y are the upper-body rows of the inverse dynamics at qdd = [qdd_b; y], so the
// torque is one RNEA pass: tau_q = rows_q(RNEA(q, qd, [qdd_b; y])) (+ tau_ext for kMeasured).
// Friction (the seed's F_q qd_q in n): setFriction() adds the joint friction the rigid-body model
// leaves out (control::JointFriction: viscous .* qd + coulomb .* tanh(qd / coulomb_velocity), the
// QP law's `joint_friction`) to the upper-body torques as feed-forward compensation; none by
// default.
// M_d, D_d, K_d are diagonal (per-joint inertia, damping, stiffness), from config.
// Allocation: compute() does not allocate after construction.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/qp_controller.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::wholebody {

enum class ExternalTorqueUse {
  kMeasured,        // tau_ext measured (momentum observer / sensor) in y and in tau
  kIgnored,         // tau_ext = 0 in the control laws
  kInertiaShaping,  // M_d = M_qq: tau_ext cancels, none needed
};

// Per upper-body joint (sizes: the number of upper-body joints).
struct JointImpedanceConfig {
  std::vector<double> stiffness;  // K_d [Nm/rad]
  std::vector<double> damping;    // D_d [Nm s/rad]
  std::vector<double> inertia;    // M_d [kg m^2] (unused by kInertiaShaping)
  ExternalTorqueUse external_torque = ExternalTorqueUse::kMeasured;

  static constexpr double kMaxStiffness = 1e5;                    // [Nm/rad]
  static constexpr double kMaxDamping = 1e4;                      // [Nm s/rad]
  static constexpr double kMinInertia = 1e-4, kMaxInertia = 1e3;  // [kg m^2]
  void Serialize(config::Archive* a) {
    a->Visit("stiffness", &stiffness, config::Range(0.0, kMaxStiffness));
    a->Visit("damping", &damping, config::Range(0.0, kMaxDamping));
    a->Visit("inertia", &inertia, config::Range(kMinInertia, kMaxInertia));
    a->VisitChoice("external_torque", &external_torque,
                   {{"measured", ExternalTorqueUse::kMeasured},
                    {"ignored", ExternalTorqueUse::kIgnored},
                    {"inertia_shaping", ExternalTorqueUse::kInertiaShaping}});
  }
};

// The reference and the measurements of one cycle (full-size n vectors, model joint order).
struct ImpedanceInput {
  const Eigen::VectorXd* q = nullptr;          // measured
  const Eigen::VectorXd* qd = nullptr;         // measured
  const Eigen::VectorXd* q_desired = nullptr;  // from the IK (base entries unused)
  const Eigen::VectorXd* qd_desired = nullptr;
  const Eigen::VectorXd* qdd_desired = nullptr;
  // The admittance's base acceleration, in the base entries (other entries unused).
  const Eigen::VectorXd* base_acceleration = nullptr;
  // tau_ext (load convention, see above); nullptr = 0. Only kMeasured reads it.
  const Eigen::VectorXd* external_torque = nullptr;
};

class JointImpedance {
 public:
  // `base_joints`: model joint indices of the velocity-servoed base (may be empty: a fixed-base
  // robot). Throws std::invalid_argument naming the key ("stiffness", "inertia[3]", ...) for a
  // config of the wrong size or out of range, or a base joint that does not exist.
  JointImpedance(const model::Model& model, std::vector<int> base_joints,
                 const JointImpedanceConfig& config);

  // Per model joint (vectors of size n, or empty for none); std::invalid_argument otherwise.
  void setFriction(const control::JointFriction& friction);

  const std::vector<int>& baseJoints() const { return base_joints_; }
  const std::vector<int>& upperBodyJoints() const { return upper_joints_; }
  // The friction feed-forward the last compute() put into tau, n (0 before the first).
  const Eigen::VectorXd& frictionFeedforward() const { return friction_feedforward_; }

  // Upper-body torques into tau (size n; the base entries are set to 0: the base takes
  // velocity commands). Runs the model's RNEA on `data` (its kinematics end at input.q).
  void compute(const model::Model& model, model::Data& data, const ImpedanceInput& input,
               Eigen::VectorXd* tau);

 private:
  std::vector<int> base_joints_;
  std::vector<int> upper_joints_;
  JointImpedanceConfig config_;
  Eigen::VectorXd stiffness_, damping_, inertia_;  // per upper-body joint
  Eigen::VectorXd acceleration_;                   // [qdd_b; y] in model order
  Eigen::VectorXd viscous_, coulomb_;              // per model joint (zero: none)
  Eigen::VectorXd friction_feedforward_;           // per model joint, of the last compute()
  double coulomb_velocity_ = 1.0;
};

}  // namespace jolt::wholebody
