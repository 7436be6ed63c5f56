// Linearised closed-loop model "unconstrained WBQP + robot" in joint space (seed 000 section 3,
// eqs. (4)-(10)), the prediction model of the MPC reference governor.
//
// The controller (jolt::control::QpController) minimises, without its constraints,
//   sum_t || J_t qdd + Jdot_t qd - a_t ||^2_{W_t}
// over the end-effector pose task (6 rows, desired acceleration of eq. (29)), the posture task
// (eq. (30)) and the joint regularisation (a_reg = -d qd). Its closed form (eqs. (6)-(8), with
// per-row weights instead of the scalar w_p, w_q) is
//   qdd = G^-1 sum_t J_t^T W_t (a_t - Jdot_t qd),   G = sum_t J_t^T W_t J_t.
// With the Jacobians frozen at the state s0 of the tick (re-linearised every tick), the forward
// kinematics linearised, p(q) ~ p0 + J_p (q - q0), the orientation error e(q) ~ e0 - J_w (q - q0)
// and Jdot qd frozen at s0, every a_t is affine in x = [q; qd] and in the governed targets
// u = [p*; q*] (end-effector position target, posture target; their velocity and acceleration
// targets are zero), so
//   qdd = K_x x + K_u u + k,   xdot = A_c x + B_c u + c,  A_c = [0 I; K_x],  B_c = [0; K_u],
//   c = [0; k],
// discretised for a zero-order hold of length dt with the matrix exponential of eq. (10), the
// constant c carried as one more input column fixed to 1:
//   exp([A_c B_c c; 0 0 0] dt) = [A_d B_d e_d; 0 I 0],   x_{i+1} = A_d x_i + B_d u_i + e_d  (9).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::mpc {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// The gains and weights of the controller tasks the model reproduces; they must equal the
// controller's (the planner reads them from the same `controller.qp.tasks` section).
struct ControllerTaskGains {
  Vector6d pose_stiffness = Vector6d::Constant(100.0);  // P_p of eq. (29), [linear; angular]
  Vector6d pose_damping = Vector6d::Constant(20.0);     // D_p
  Vector6d pose_weight = Vector6d::Constant(1000.0);    // w_p (per row: weight * selection)
  Eigen::VectorXd posture_stiffness;                    // P_q of eq. (30), size nv
  Eigen::VectorXd posture_damping;                      // D_q
  Eigen::VectorXd posture_weight;                       // w_q
  Eigen::VectorXd regularisation_weight;                // nv (zero: no regularisation task)
  double regularisation_damping = 0.0;
  // Throws std::invalid_argument naming the member when sizes differ from nv or values are
  // negative / not finite.
  void validate(int nv) const;
};

// Everything the governor needs at the linearisation point s0 = (q0, qd0).
struct Linearisation {
  Eigen::VectorXd q0, qd0;
  Eigen::Vector3d p0;                  // end-effector position
  Eigen::Vector3d orientation_error0;  // log(R* R0^T), R* the held orientation target
  model::Matrix6Xd jacobian;           // [J_p; J_w] of the end-effector frame at q0
  Eigen::MatrixXd mass_matrix;         // M(q0), for the torque rows of eq. (24)
  Eigen::VectorXd bias;                // h(q0, qd0) (Coriolis + gravity), frozen over the horizon
  Eigen::Vector3d com0;                // centre of mass and its Jacobian at q0
  model::Matrix3Xd com_jacobian;
};

class ClosedLoopModel {
 public:
  static constexpr int kPositionTargets = 3;  // p* (world)

  ClosedLoopModel(const model::Model& model, int end_effector_frame, ControllerTaskGains gains);

  int nv() const { return nv_; }
  int numStates() const { return 2 * nv_; }                 // x = [q; qd]
  int numInputs() const { return kPositionTargets + nv_; }  // u = [p*; q*]

  // Linearises at (q, qd) with the held end-effector orientation target, then discretises for
  // the step `dt` > 0 (eqs. (9), (10)). Throws std::invalid_argument on non-finite input.
  void update(const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& qd,
              const Eigen::Quaterniond& orientation_target, double dt);

  // Closed-form acceleration of the unconstrained WBQP (eq. (8)): qdd = K_x x + K_u u + k.
  const Eigen::MatrixXd& accelerationStateMap() const { return acceleration_state_; }  // nv x 2nv
  const Eigen::MatrixXd& accelerationInputMap() const { return acceleration_input_; }  // nv x nu
  const Eigen::VectorXd& accelerationOffset() const { return acceleration_offset_; }   // nv

  const Eigen::MatrixXd& Ac() const { return a_continuous_; }
  const Eigen::MatrixXd& Bc() const { return b_continuous_; }
  const Eigen::VectorXd& cc() const { return c_continuous_; }
  const Eigen::MatrixXd& Ad() const { return a_discrete_; }
  const Eigen::MatrixXd& Bd() const { return b_discrete_; }
  const Eigen::VectorXd& ed() const { return e_discrete_; }
  double dt() const { return dt_; }

  const Linearisation& linearisation() const { return lin_; }
  const model::Model& model() const { return model_; }
  const model::Data& data() const { return data_; }
  int endEffectorFrame() const { return frame_; }
  const ControllerTaskGains& gains() const { return gains_; }

 private:
  const model::Model& model_;
  int frame_;
  int nv_;
  ControllerTaskGains gains_;
  model::Data data_;
  Linearisation lin_;
  Eigen::MatrixXd acceleration_state_, acceleration_input_;
  Eigen::VectorXd acceleration_offset_;
  Eigen::MatrixXd a_continuous_, b_continuous_, a_discrete_, b_discrete_;
  Eigen::VectorXd c_continuous_, e_discrete_;
  Eigen::MatrixXd augmented_;  // the block matrix of eq. (10)
  double dt_ = 0.0;
};

}  // namespace jolt::mpc
