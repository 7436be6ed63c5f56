#include "jolt/tray/combined_dynamics.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace jolt::tray {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

}  // namespace

CombinedDynamics::Evaluation::Evaluation(const model::Model& model)
    : data(model),
      tray_jacobian(6, model.nv()),
      jacobian(6, model.nv()),
      mass(model.nv(), model.nv()),
      bias(model.nv()),
      gravity(model.nv()),
      factor(model.nv()),
      mo_j(6, model.nv()),
      minv_jt(model.nv(), 6),
      k(6, model.nv()) {
  twist.setZero();
  jdot_qd.setZero();
  object_bias.setZero();
  tray_jacobian.setZero();
  jacobian.setZero();
  mass.setZero();
  bias.setZero();
  gravity.setZero();
  k.setZero();
}

CombinedDynamics::CombinedDynamics(const model::Model& model, std::string_view tray_frame,
                                   const ObjectConfig& object)
    : model_(model),
      tray_frame_(model.frameId(tray_frame)),
      object_(object),
      main_(model),
      scratch_(model),
      q_(model.nv()),
      qd_(model.nv()),
      q_shift_(model.nv()),
      qd_shift_(model.nv()),
      a_(6, model.nv()),
      b_(6, model.nv()),
      drift_qd_(6, model.nv()),
      minv_drift_qd_t_(model.nv(), 6) {
  a_.setZero();
  b_.setZero();
  c_.setZero();
}

void CombinedDynamics::checkVector(const char* what,
                                   const Eigen::Ref<const Eigen::VectorXd>& v) const {
  if (v.size() != nv()) {
    throw std::invalid_argument(std::string("tray dynamics: ") + what + " has " +
                                std::to_string(v.size()) +
                                " entries, expected nv = " + std::to_string(nv()));
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      throw std::invalid_argument(std::string("tray dynamics: ") + what + "[" + std::to_string(i) +
                                  "] = " + std::to_string(v[i]) + " is not finite");
    }
  }
}

void CombinedDynamics::evaluate(Evaluation& e, const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd, bool with_mass) const {
  if (with_mass) {
    model::update(model_, e.data, q, qd);  // M_m, h_m, g_m, factorisation
  } else {
    model::bias(model_, e.data, q, qd);  // kinematics with velocities and h_m only
  }
  const Eigen::Isometry3d tray = model::framePose(model_, e.data, tray_frame_);
  e.pose = tray * object_.poseInTray();
  const Eigen::Matrix3d& rotation = e.pose.linear();
  const Eigen::Matrix3d rotation_t = rotation.transpose();
  e.lever = e.pose.translation() - tray.translation();

  // Velocity and qdd = 0 acceleration of {O}, from those of {T} (rigid attachment).
  const model::Vector6d tray_velocity = model::frameVelocity(model_, e.data, tray_frame_);
  const model::Vector6d tray_accel = model::frameJdotQd(model_, e.data, tray_frame_);
  const Eigen::Vector3d omega = tray_velocity.tail<3>();
  const Eigen::Vector3d alpha = tray_accel.tail<3>();
  const Eigen::Vector3d velocity = tray_velocity.head<3>() + omega.cross(e.lever);
  const Eigen::Vector3d accel =
      tray_accel.head<3>() + alpha.cross(e.lever) + omega.cross(omega.cross(e.lever));
  e.twist.head<3>() = rotation_t * velocity;
  e.twist.tail<3>() = rotation_t * omega;
  e.jdot_qd.head<3>() = rotation_t * accel - e.twist.tail<3>().cross(e.twist.head<3>());
  e.jdot_qd.tail<3>() = rotation_t * alpha;
  const Eigen::Vector3d& g = model_.gravity();
  e.object_bias = object_.massMatrix() * e.jdot_qd + object_.objectBias(e.twist, rotation, g);

  // J_o: world-aligned at {T} -> world-aligned at {O} -> body coordinates of {O}.
  model::frameJacobian(model_, e.data, tray_frame_, e.tray_jacobian);
  e.jacobian.topRows<3>().noalias() = rotation_t * e.tray_jacobian.topRows<3>();
  e.jacobian.topRows<3>().noalias() -= rotation_t * Skew(e.lever) * e.tray_jacobian.bottomRows<3>();
  e.jacobian.bottomRows<3>().noalias() = rotation_t * e.tray_jacobian.bottomRows<3>();

  e.bias = e.data.bias;
  e.bias.noalias() += e.jacobian.transpose() * e.object_bias;
  if (!with_mass) return;

  e.mass = e.data.mass_matrix;
  e.mo_j.noalias() = object_.massMatrix() * e.jacobian;
  e.mass.noalias() += e.jacobian.transpose() * e.mo_j;
  Vector6d gravity_wrench = Vector6d::Zero();  // n_o
  gravity_wrench.head<3>() = -object_.config().mass * rotation_t * g;
  e.gravity = e.data.gravity_torque;
  e.gravity.noalias() += e.jacobian.transpose() * gravity_wrench;
  e.factor.compute(e.mass);
  // K = M_o J_o M~^-1 = (M~^-1 J_o^T M_o)^T (M~, M_o symmetric).
  e.minv_jt = e.jacobian.transpose();
  e.factor.solveInPlace(e.minv_jt);
  e.k.noalias() = object_.massMatrix() * e.minv_jt.transpose();
}

void CombinedDynamics::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                              const Eigen::Ref<const Eigen::VectorXd>& qd) {
  checkVector("q", q);
  checkVector("qd", qd);
  q_ = q;
  qd_ = qd;
  evaluate(main_, q_, qd_, true);
  updated_ = true;
  rate_updated_ = false;
}

void CombinedDynamics::forwardDynamics(const Eigen::Ref<const Eigen::VectorXd>& tau,
                                       Eigen::Ref<Eigen::VectorXd> qdd) const {
  if (!updated_) throw std::logic_error("tray dynamics: forwardDynamics before update");
  checkVector("tau", tau);
  if (qdd.size() != nv()) throw std::invalid_argument("tray dynamics: qdd has the wrong size");
  qdd = tau - main_.bias;
  main_.factor.solveInPlace(qdd);
}

Vector6d CombinedDynamics::objectWrench(const Eigen::Ref<const Eigen::VectorXd>& tau) const {
  if (!updated_) throw std::logic_error("tray dynamics: objectWrench before update");
  checkVector("tau", tau);
  // M_o J_o M~^-1 (tau - h~) + b_o = K (tau - h~) + b_o.
  return main_.k * tau - main_.k * main_.bias + main_.object_bias;
}

Vector6d CombinedDynamics::drift(const Evaluation& e, const Evaluation& k_from) {
  return e.object_bias - k_from.k * e.bias;
}

void CombinedDynamics::updateWrenchRate() {
  if (!updated_) throw std::logic_error("tray dynamics: updateWrenchRate before update");
  a_ = main_.k;

  // df/dqd, column by column: exact central differences of a quadratic in qd (header).
  for (int i = 0; i < nv(); ++i) {
    qd_shift_ = qd_;
    qd_shift_[i] += kVelocityStep;
    evaluate(scratch_, q_, qd_shift_, false);
    const Vector6d plus = drift(scratch_, main_);
    qd_shift_[i] = qd_[i] - kVelocityStep;
    evaluate(scratch_, q_, qd_shift_, false);
    drift_qd_.col(i) = (plus - drift(scratch_, main_)) / (2.0 * kVelocityStep);
  }
  // (df/dqd) M~^-1 = (M~^-1 (df/dqd)^T)^T.
  minv_drift_qd_t_ = drift_qd_.transpose();
  main_.factor.solveInPlace(minv_drift_qd_t_);
  b_ = minv_drift_qd_t_.transpose();
  c_.noalias() = -b_ * main_.bias;

  // dK/dq . qd and df/dq . qd: central differences along qd.
  const double speed = qd_.lpNorm<Eigen::Infinity>();
  if (speed > 0.0) {
    const double h = kPositionStep / speed;
    q_shift_ = q_ + h * qd_;
    evaluate(scratch_, q_shift_, qd_, true);
    b_ += scratch_.k / (2.0 * h);
    c_ += drift(scratch_, scratch_) / (2.0 * h);
    q_shift_ = q_ - h * qd_;
    evaluate(scratch_, q_shift_, qd_, true);
    b_ -= scratch_.k / (2.0 * h);
    c_ -= drift(scratch_, scratch_) / (2.0 * h);
  }
  rate_updated_ = true;
}

Vector6d CombinedDynamics::wrenchRate(const Eigen::Ref<const Eigen::VectorXd>& tau,
                                      const Eigen::Ref<const Eigen::VectorXd>& tau_dot) const {
  if (!rate_updated_) throw std::logic_error("tray dynamics: wrenchRate before updateWrenchRate");
  checkVector("tau", tau);
  checkVector("tau_dot", tau_dot);
  Vector6d rate = c_;
  rate.noalias() += a_ * tau_dot;
  rate.noalias() += b_ * tau;
  return rate;
}

void CombinedDynamics::lambdaRate(const Eigen::Ref<const Eigen::VectorXd>& tau,
                                  const Eigen::Ref<const Eigen::VectorXd>& tau_dot,
                                  Eigen::Ref<Eigen::VectorXd> lambda_dot) const {
  object_.leastNormLambda(wrenchRate(tau, tau_dot), lambda_dot);
}

}  // namespace jolt::tray
