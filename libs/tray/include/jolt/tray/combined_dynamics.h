// Combined robot/object dynamics of non-sliding tray transport and the contact-parameter rate map
// of the jerk MPC (seed 003 sections 3.1 and 3.2).
//
// Problem. A robot carries an object (TrayObject, object.h) on a tray whose frame {T} is a frame
// of the robot model. While the object does not slide (the MPC's constraint Lambda >= 0), its
// frame {O} is rigidly attached to {T}, so its body twist is V_o = J_o(q) qd and the robot and the
// object move as one rigid-body system driven by the joint torques tau:
//
//   M~(q) qdd + C~(q, qd) qd + n~(q) = tau                                     (seed 003, 3.1)
//   M~     = M_m + J_o^T M_o J_o
//   C~ qd  = C_m qd + J_o^T (C_o J_o qd + M_o Jdot_o qd)
//   n~     = n_m + J_o^T n_o
//
// with M_m, C_m qd + n_m = h_m the robot's (jolt::model, tau = M qdd + h), M_o, C_o, n_o the
// object's Newton-Euler terms in {O} (object.h) and J_o (6 x nv) the object's body Jacobian:
// V_o = [R^T pdot_o; R^T omega] = J_o qd, R = R_{W,O}, p_o the object's centre of mass. Only the
// product C~ qd is formed (that is what the dynamics need); bias() = C~ qd + n~ = h~.
// The tray exerts F_o (in {O}) on the object and the object F_o's reaction on the tray, which
// enters the robot's joints as -J_o^T F_o (J_o^T maps body wrenches at {O} to joint torques):
//
//   F_o(q, qd, tau) = M_o (J_o qdd + Jdot_o qd) + C_o V_o + n_o,  qdd = M~^-1 (tau - h~).   (1)
//
// J_o from the tray frame's world-aligned Jacobian J_T = [J_v; J_w] (jolt::model), with
// r = p_o - p_T (world): J_o = [R^T (J_v - [r]x J_w); R^T J_w]. Jdot_o qd (the body acceleration
// of {O} for qdd = 0) from the tray's classical acceleration (a_T, alpha) for qdd = 0:
//   a_o = a_T + alpha x r + omega x (omega x r),  Jdot_o qd = [R^T a_o - w x v; R^T alpha].
//
// Lambda_dot map (the seed's fourth state equation). The contact parameters realise the wrench,
// W Lambda = F_o with the constant W = G F^_c (object.h), so along a motion
//   Lambda_dot = W^+ F_o_dot = W^+ (A tau_dot + B tau + C).                                (2)
// Derivation. Write (1) as F_o = K(q) tau + f(q, qd) with K = M_o J_o M~^-1 (6 x nv) and
// f = b_o - K h~, b_o = M_o Jdot_o qd + C_o V_o + n_o. Differentiating along qdot = qd,
// qd_dot = qdd = M~^-1 (tau - h~):
//   F_o_dot = K tau_dot + (dK/dq . qd) tau + df/dq . qd + (df/dqd) M~^-1 (tau - h~),
// which is exactly affine in (tau_dot, tau) at a given (q, qd):
//   A = K = M_o J_o M~^-1                                   (the seed's A)
//   B = dK/dq . qd + (df/dqd) M~^-1                         (6 x nv)
//   C = df/dq . qd - (df/dqd) M~^-1 h~                      (6)
// Nothing is dropped: the derivatives of M~^-1, J_o, Jdot_o qd, C_o, n_o and h~ along the motion
// are all in B and C, including the ones through qd's derivative qdd. The seed's
// B = M_o Jdot_o M~^-1 and C = -2 M_o Jdot_o M~^-1 n~ keep only the part of dK/dq . qd that comes
// from J_o's rate (and a gravity term whose factor we can not reproduce); test_tray measures how
// far that is from finite differences.
// Evaluation (choice: exact up to rounding where the structure allows it, no symbolic
// second-order kinematics):
//   - df/dqd: f is exactly quadratic in qd at fixed q (h_m, Jdot_o qd and C_o(V_o) V_o are), so
//     the central difference (f(q, qd + s e_i) - f(q, qd - s e_i)) / (2 s) is exact for any s;
//     s = kVelocityStep, 2 nv bias evaluations (RNEA) at q.
//   - dK/dq . qd and df/dq . qd: central difference along qd, (X(q + h qd) - X(q - h qd)) / (2 h)
//     with h |qd|_inf = kPositionStep: truncation O((h |qd|)^2) ~ 1e-10 relative, two full
//     evaluations (CRBA + RNEA + factorisation); updateWrenchRate costs 2 + 2 nv evaluations.
//   - Lambda_dot is exact for the least-norm parametrisation: integrating (2) from a Lambda(0)
//     with W Lambda(0) = F_o(0) (e.g. a non-negative one from the measured wrench) keeps
//     W Lambda(t) = F_o(t); the part of Lambda in W's null space stays where it started.
// Validity: the model assumes the object stays put (persistent contacts). Where the MPC's
// Lambda >= 0 fails, the real object slides or tips and these equations no longer describe it.
//
// Units: q [rad or m], qd [rad/s], tau [Nm or N], tau_dot [Nm/s], F_o [N, Nm], Lambda [N],
// Lambda_dot [N/s].
//
// Allocation: the constructor sizes everything; update(), forwardDynamics(), objectWrench(),
// updateWrenchRate() and lambdaRate() do not touch the heap (test_tray counts).
// Arguments are checked (size, finiteness): std::invalid_argument naming the argument.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string_view>

#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/tray/object.h"

namespace jolt::tray {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

class CombinedDynamics {
 public:
  // Largest joint displacement of the q-direction central difference [rad or m].
  static constexpr double kPositionStep = 1e-5;
  // Velocity step of the (exact) qd central difference [rad/s or m/s].
  static constexpr double kVelocityStep = 1.0;

  // `tray_frame`: a frame of `model` (the tray {T}); throws std::out_of_range listing the frames.
  // `model` must outlive this object.
  CombinedDynamics(const model::Model& model, std::string_view tray_frame,
                   const ObjectConfig& object);

  const model::Model& robot() const { return model_; }
  const TrayObject& object() const { return object_; }
  TrayObject& object() { return object_; }
  int trayFrame() const { return tray_frame_; }
  int nv() const { return model_.nv(); }

  // Evaluates the combined model at (q, qd); the accessors below read this evaluation.
  void update(const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& qd);

  const Eigen::MatrixXd& massMatrix() const { return main_.mass; }        // M~ (nv x nv)
  const Eigen::VectorXd& bias() const { return main_.bias; }              // C~ qd + n~ (nv)
  const Eigen::VectorXd& gravity() const { return main_.gravity; }        // n~ (nv)
  const Matrix6Xd& objectJacobian() const { return main_.jacobian; }      // J_o (6 x nv)
  const Vector6d& objectJdotQd() const { return main_.jdot_qd; }          // Jdot_o qd
  const Vector6d& objectTwist() const { return main_.twist; }             // V_o
  const Vector6d& objectBiasWrench() const { return main_.object_bias; }  // b_o
  const Eigen::Isometry3d& objectPose() const { return main_.pose; }      // {O} in world
  const model::Data& robotData() const { return main_.data; }             // M_m, h_m, ...

  // qdd = M~^-1 (tau - h~).
  void forwardDynamics(const Eigen::Ref<const Eigen::VectorXd>& tau,
                       Eigen::Ref<Eigen::VectorXd> qdd) const;
  // F_o of equation (1): the wrench the tray must exert on the object under torque tau.
  Vector6d objectWrench(const Eigen::Ref<const Eigen::VectorXd>& tau) const;

  // A, B, C of equation (2) at the last update's (q, qd).
  void updateWrenchRate();
  const Matrix6Xd& wrenchRateA() const { return a_; }
  const Matrix6Xd& wrenchRateB() const { return b_; }
  const Vector6d& wrenchRateC() const { return c_; }
  // F_o_dot = A tau_dot + B tau + C, and Lambda_dot = W^+ F_o_dot (needs updateWrenchRate).
  Vector6d wrenchRate(const Eigen::Ref<const Eigen::VectorXd>& tau,
                      const Eigen::Ref<const Eigen::VectorXd>& tau_dot) const;
  void lambdaRate(const Eigen::Ref<const Eigen::VectorXd>& tau,
                  const Eigen::Ref<const Eigen::VectorXd>& tau_dot,
                  Eigen::Ref<Eigen::VectorXd> lambda_dot) const;

 private:
  // One evaluation of the combined model (the main one and the perturbed ones of the rate map).
  struct Evaluation {
    explicit Evaluation(const model::Model& model);
    model::Data data;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    Eigen::Vector3d lever = Eigen::Vector3d::Zero();  // r = p_o - p_T, world
    Matrix6Xd tray_jacobian, jacobian;
    Vector6d twist, jdot_qd, object_bias;
    Eigen::MatrixXd mass;
    Eigen::VectorXd bias, gravity;
    Eigen::LLT<Eigen::MatrixXd> factor;  // of M~
    Matrix6Xd mo_j;                      // M_o J_o
    Eigen::MatrixXd minv_jt;             // M~^-1 J_o^T (nv x 6)
    Matrix6Xd k;                         // K = M_o J_o M~^-1
  };
  // Kinematics of {O}, b_o and h~ at (q, qd); with `with_mass` also J_o, M~, n~, K.
  void evaluate(Evaluation& e, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd, bool with_mass) const;
  // f = b_o - K h~ with e's b_o and h~ and the K of `k_from`.
  static Vector6d drift(const Evaluation& e, const Evaluation& k_from);
  void checkVector(const char* what, const Eigen::Ref<const Eigen::VectorXd>& v) const;

  const model::Model& model_;
  int tray_frame_;
  TrayObject object_;
  Evaluation main_, scratch_;
  bool updated_ = false, rate_updated_ = false;
  Eigen::VectorXd q_, qd_, q_shift_, qd_shift_;
  Matrix6Xd a_, b_, drift_qd_;
  Eigen::MatrixXd minv_drift_qd_t_;  // M~^-1 (df/dqd)^T, nv x 6
  Vector6d c_;
};

}  // namespace jolt::tray
