#include "jolt/control/momentum_observer.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "jolt/control/joint_hold.h"

namespace jolt::control {

MomentumObserver::MomentumObserver(const model::Model& model, const Eigen::VectorXd& gain,
                                   double threshold)
    : model_(model), data_(model), scratch_(model), gain_(gain), threshold_(threshold) {
  requireFiniteVector(gain_, model.nv(), "momentum observer gain");
  if (!(gain_.array() > 0.0).all()) {
    throw std::invalid_argument("momentum observer gain must be > 0 per joint");
  }
  if (!(threshold_ > 0.0) || !std::isfinite(threshold_)) {
    throw std::invalid_argument("momentum observer threshold must be > 0, got " +
                                std::to_string(threshold_));
  }
  reset();
}

void MomentumObserver::reset() {
  const int nv = model_.nv();
  initialised_ = false;
  initial_momentum_.setZero(nv);
  integral_.setZero(nv);
  residual_.setZero(nv);
  beta_.setZero(nv);
  mdot_qd_.setZero(nv);
  momentum_.setZero(nv);
  q_shifted_.setZero(nv);
  mdot_minus_.setZero(nv);
}

void MomentumObserver::computeBeta(const Eigen::Ref<const Eigen::VectorXd>& q,
                                   const Eigen::Ref<const Eigen::VectorXd>& qd) {
  // Mdot qd = (dM/dq . qd) qd by a central difference along qd (step of 1e-6 rad).
  const double speed = qd.lpNorm<Eigen::Infinity>();
  if (speed > 0.0) {
    const double epsilon = 1e-6 / speed;
    // Preallocated operands and noalias products: no heap in the 1 kHz loop.
    q_shifted_ = q + epsilon * qd;
    mdot_qd_.noalias() = model::massMatrix(model_, scratch_, q_shifted_) * qd;
    q_shifted_ = q - epsilon * qd;
    mdot_minus_.noalias() = model::massMatrix(model_, scratch_, q_shifted_) * qd;
    mdot_qd_ -= mdot_minus_;
    mdot_qd_ /= 2.0 * epsilon;
  } else {
    mdot_qd_.setZero();
  }
  // C qd = h - g; C^T qd = Mdot qd - C qd; beta = g - C^T qd.
  beta_ = data_.gravity_torque - (mdot_qd_ - (data_.bias - data_.gravity_torque));
}

const Eigen::VectorXd& MomentumObserver::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                                                const Eigen::Ref<const Eigen::VectorXd>& qd,
                                                const Eigen::Ref<const Eigen::VectorXd>& tau,
                                                double dt) {
  const int nv = model_.nv();
  requireFiniteVector(q, nv, "momentum observer q");
  requireFiniteVector(qd, nv, "momentum observer qd");
  requireFiniteVector(tau, nv, "momentum observer tau");
  if (initialised_ && (!(dt > 0.0) || !std::isfinite(dt))) {
    throw std::invalid_argument("momentum observer dt must be > 0, got " + std::to_string(dt));
  }
  if (initialised_) {
    // integral += dt (tau + C^T qd - g + r), with beta and r of the previous sample.
    integral_ += dt * (tau - beta_ + residual_);
  }
  model::update(model_, data_, q, qd);
  momentum_.noalias() = data_.mass_matrix * qd;
  if (!initialised_) {
    initial_momentum_ = momentum_;
    initialised_ = true;
  }
  residual_ = gain_.cwiseProduct(momentum_ - initial_momentum_ - integral_);
  computeBeta(q, qd);
  return residual_;
}

}  // namespace jolt::control
