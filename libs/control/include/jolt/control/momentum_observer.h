// Generalized momentum observer (De Luca & Mattone 2005; Haddadin, De Luca, Albu-Schaeffer,
// "Robot collisions: a survey on detection, isolation, and identification", IEEE T-RO 2017,
// eq. (26)): impact detection from measured signals only (design "Impact-aware constraints":
// "detected from the joint-torque residual / momentum observer jump"; never SIM_TRUTH).
//
// With p = M(q) qd the generalized momentum, the link dynamics give
//   pdot = tau + C^T(q, qd) qd - g(q) + tau_ext        (Mdot = C + C^T)
// and the residual
//   r(t) = K ( p(t) - p(0) - integral_0^t (tau + C^T qd - g + r) ds )
// obeys rdot = K (tau_ext - r): a first-order low-pass of the external joint torque with
// bandwidth K, free of joint accelerations. Discrete at the state period (explicit Euler on the
// integral, the previous sample's beta = g - C^T qd and the torque that acted over the step).
// C^T qd = Mdot qd - (h - g), Mdot qd by a central difference of M along qd.
//
// `tau` is the joint torque acting on the links: the joint torque sensor (RobotState
// tau_measured, Franka's tau_J), which includes the drive's friction and damping, so the
// residual is the contact torque J^T f only. (With the commanded torque the residual would also
// contain the drive friction and must use a larger threshold.)
#pragma once

#include <Eigen/Core>

#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::control {

class MomentumObserver {
 public:
  // gain: K per joint [1/s] (> 0); threshold: detection on ||r||_2 > threshold [Nm] (> 0).
  MomentumObserver(const model::Model& model, const Eigen::VectorXd& gain, double threshold);

  // Forgets the history: the next update() initialises p(0) and returns r = 0.
  void reset();

  // One state sample: measured q, qd and the torque tau that acted on the links during the
  // step that ended at this sample, dt the time since the previous sample [s] (ignored for the
  // first). Returns the residual r [Nm]. Does not allocate (workspace sized at construction).
  const Eigen::VectorXd& update(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd,
                                const Eigen::Ref<const Eigen::VectorXd>& tau, double dt);

  const Eigen::VectorXd& residual() const { return residual_; }
  double residualNorm() const { return residual_.norm(); }
  double threshold() const { return threshold_; }
  // ||r|| above the threshold at the last update.
  bool exceeded() const { return residualNorm() > threshold_; }

 private:
  // beta_ = g - C^T qd at (q, qd); uses data_ updated at (q, qd).
  void computeBeta(const Eigen::Ref<const Eigen::VectorXd>& q,
                   const Eigen::Ref<const Eigen::VectorXd>& qd);

  const model::Model& model_;
  model::Data data_, scratch_;
  Eigen::VectorXd gain_;
  double threshold_;
  bool initialised_ = false;
  Eigen::VectorXd initial_momentum_, integral_, residual_, beta_, mdot_qd_;
  // Workspace of update(): p = M qd, q +- epsilon qd, M(q - epsilon qd) qd.
  Eigen::VectorXd momentum_, q_shifted_, mdot_minus_;
};

}  // namespace jolt::control
