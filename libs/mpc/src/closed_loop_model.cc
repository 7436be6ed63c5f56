#include "jolt/mpc/closed_loop_model.h"

#include <Eigen/Cholesky>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace jolt::mpc {
namespace {

void requireNonNegative(const Eigen::Ref<const Eigen::VectorXd>& values, int size,
                        const char* what) {
  if (values.size() != size) {
    throw std::invalid_argument(std::string("closed-loop model: ") + what + " has size " +
                                std::to_string(values.size()) + ", expected " +
                                std::to_string(size));
  }
  if (!values.allFinite() || (values.array() < 0.0).any()) {
    throw std::invalid_argument(std::string("closed-loop model: ") + what +
                                " must be finite and >= 0");
  }
}

// Joint-space acceleration regularisation the controller adds to keep its Hessian positive
// definite (QpControllerOptions::acceleration_regularisation).
constexpr double kControllerAccelerationRegularisation = 1e-8;

}  // namespace

void ControllerTaskGains::validate(int nv) const {
  requireNonNegative(pose_stiffness, 6, "pose_stiffness");
  requireNonNegative(pose_damping, 6, "pose_damping");
  requireNonNegative(pose_weight, 6, "pose_weight");
  requireNonNegative(posture_stiffness, nv, "posture_stiffness");
  requireNonNegative(posture_damping, nv, "posture_damping");
  requireNonNegative(posture_weight, nv, "posture_weight");
  requireNonNegative(regularisation_weight, nv, "regularisation_weight");
  if (!(regularisation_damping >= 0.0)) {
    throw std::invalid_argument("closed-loop model: regularisation_damping must be >= 0");
  }
}

ClosedLoopModel::ClosedLoopModel(const model::Model& model, int end_effector_frame,
                                 ControllerTaskGains gains)
    : model_(model),
      frame_(end_effector_frame),
      nv_(model.nv()),
      gains_(std::move(gains)),
      data_(model) {
  if (frame_ < 0 || frame_ >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("closed-loop model: end-effector frame index out of range: " +
                                std::to_string(frame_));
  }
  gains_.validate(nv_);
  const int nx = numStates(), nu = numInputs();
  lin_.jacobian.resize(6, nv_);
  lin_.com_jacobian.resize(3, nv_);
  acceleration_state_.setZero(nv_, nx);
  acceleration_input_.setZero(nv_, nu);
  acceleration_offset_.setZero(nv_);
  a_continuous_.setZero(nx, nx);
  b_continuous_.setZero(nx, nu);
  c_continuous_.setZero(nx);
  augmented_.setZero(nx + nu + 1, nx + nu + 1);
}

void ClosedLoopModel::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                             const Eigen::Ref<const Eigen::VectorXd>& qd,
                             const Eigen::Quaterniond& orientation_target, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("closed-loop model: dt must be finite and > 0");
  }
  if (!orientation_target.coeffs().allFinite()) {
    throw std::invalid_argument("closed-loop model: non-finite orientation target");
  }
  model::update(model_, data_, q, qd);  // validates sizes and finiteness
  const int n = nv_, nx = numStates(), nu = numInputs();
  lin_.q0 = q;
  lin_.qd0 = qd;
  const Eigen::Isometry3d pose = model::framePose(model_, data_, frame_);
  lin_.p0 = pose.translation();
  const Eigen::AngleAxisd rotation_error(orientation_target.normalized().toRotationMatrix() *
                                         pose.linear().transpose());
  lin_.orientation_error0 = rotation_error.angle() * rotation_error.axis();
  model::frameJacobian(model_, data_, frame_, lin_.jacobian);
  const Vector6d jdot_qd = model::frameJdotQd(model_, data_, frame_);
  lin_.mass_matrix = data_.mass_matrix;
  lin_.bias = data_.bias;
  lin_.com0 = data_.com;
  lin_.com_jacobian = data_.com_jacobian;

  // Closed form of the unconstrained WBQP (eqs. (6)-(8)) with per-row weights:
  //   G qdd = J^T W_p (a_pose - Jdot qd) + W_q a_posture + W_r a_reg.
  const model::Matrix6Xd& J = lin_.jacobian;
  const Vector6d& kp = gains_.pose_stiffness;
  const Vector6d& kd = gains_.pose_damping;
  const Eigen::MatrixXd jt_w = J.transpose() * gains_.pose_weight.asDiagonal();  // n x 6
  Eigen::MatrixXd hessian = jt_w * J;
  hessian.diagonal() += gains_.posture_weight + gains_.regularisation_weight;
  hessian.diagonal().array() += kControllerAccelerationRegularisation;

  // a_pose = -K_p J q - K_d J qd + K_p,lin p* + K_p [J_p q0 - p0; e0 + J_w q0]  (eq. (29),
  // linearised: p ~ p0 + J_p (q - q0), log(R* R^T) ~ e0 - J_w (q - q0)).
  Vector6d pose_offset;
  pose_offset.head<3>() = lin_.jacobian.topRows<3>() * q - lin_.p0;
  pose_offset.tail<3>() = lin_.orientation_error0 + lin_.jacobian.bottomRows<3>() * q;
  Eigen::MatrixXd& kx = acceleration_state_;
  kx.leftCols(n).noalias() = -jt_w * kp.asDiagonal() * J;
  kx.rightCols(n).noalias() = -jt_w * kd.asDiagonal() * J;
  acceleration_input_.leftCols<kPositionTargets>().noalias() =
      jt_w.leftCols<3>() * kp.head<3>().asDiagonal();
  acceleration_offset_.noalias() = jt_w * (kp.cwiseProduct(pose_offset) - jdot_qd);
  // a_posture = K_q (q* - q) - D_q qd (eq. (30), zero velocity and acceleration targets);
  // a_reg = -d qd.
  kx.leftCols(n).diagonal() -= gains_.posture_weight.cwiseProduct(gains_.posture_stiffness);
  kx.rightCols(n).diagonal() -= gains_.posture_weight.cwiseProduct(gains_.posture_damping) +
                                gains_.regularisation_damping * gains_.regularisation_weight;
  acceleration_input_.rightCols(n).setZero();
  acceleration_input_.rightCols(n).diagonal() =
      gains_.posture_weight.cwiseProduct(gains_.posture_stiffness);

  const Eigen::LDLT<Eigen::MatrixXd> factor(hessian);  // G of eq. (7), positive definite
  kx = factor.solve(kx);
  acceleration_input_ = factor.solve(acceleration_input_);
  acceleration_offset_ = factor.solve(acceleration_offset_);

  // xdot = A_c x + B_c u + c with x = [q; qd].
  a_continuous_.setZero();
  a_continuous_.topRightCorner(n, n).setIdentity();
  a_continuous_.bottomRows(n) = kx;
  b_continuous_.setZero();
  b_continuous_.bottomRows(n) = acceleration_input_;
  c_continuous_.setZero();
  c_continuous_.tail(n) = acceleration_offset_;

  // Eq. (10) with the constant as an input fixed to 1.
  augmented_.setZero();
  augmented_.topLeftCorner(nx, nx) = a_continuous_ * dt;
  augmented_.block(0, nx, nx, nu) = b_continuous_ * dt;
  augmented_.block(0, nx + nu, nx, 1) = c_continuous_ * dt;
  const Eigen::MatrixXd exponential = augmented_.exp();
  a_discrete_ = exponential.topLeftCorner(nx, nx);
  b_discrete_ = exponential.block(0, nx, nx, nu);
  e_discrete_ = exponential.block(0, nx + nu, nx, 1);
  dt_ = dt;
}

}  // namespace jolt::mpc
