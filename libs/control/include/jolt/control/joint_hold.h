// Damped joint hold with gravity compensation:
//   tau = g(q) + K (q_hold - q) - D qd,   saturated at the effort limits.
// It is the controller's defined fallback when the QP fails (design: "damped hold with gravity
// compensation") and the law of the simplest scenario (the arm holds its posture).
#pragma once

#include <Eigen/Core>
#include <string>

#include "jolt/control/validation.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::control {

struct JointHoldGains {
  Eigen::VectorXd stiffness;  // K [Nm/rad], >= 0 per joint
  Eigen::VectorXd damping;    // D [Nm s/rad], >= 0 per joint
};

class JointHold {
 public:
  // Throws std::invalid_argument naming the gain and its value if sizes differ from the model's
  // nv or a gain is negative or not finite.
  JointHold(const model::Model& model, JointHoldGains gains);

  // Sets the posture to hold (size nv, finite).
  void setHoldPosture(const Eigen::Ref<const Eigen::VectorXd>& q_hold);
  const Eigen::VectorXd& holdPosture() const { return q_hold_; }
  bool hasHoldPosture() const { return has_hold_posture_; }

  // The torque for state (q, qd); the first call without a hold posture holds q. Throws
  // std::invalid_argument on wrong sizes or non-finite input, so NaN never becomes a torque.
  // The result is finite and within the effort limits; `saturated` tells if it was clipped.
  const Eigen::VectorXd& torque(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd);
  bool saturated() const { return saturated_; }

 private:
  const model::Model& model_;
  model::Data data_;
  JointHoldGains gains_;
  Eigen::VectorXd effort_limits_;
  Eigen::VectorXd q_hold_;
  Eigen::VectorXd tau_;
  bool has_hold_posture_ = false;
  bool saturated_ = false;
};

}  // namespace jolt::control
