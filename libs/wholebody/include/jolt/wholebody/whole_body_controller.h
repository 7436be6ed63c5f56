// The compliant whole-body controller of seed 003 section 2.2, one cycle per state sample:
//
//   1. tau_ext from measured signals: the momentum observer (jolt/control/momentum_observer.h)
//      on the whole tree, fed with the measured joint torques. Its residual r estimates the
//      external torque in the DRIVING convention (M qdd + h = tau + r), so the seed's load
//      torque is tau_ext = -r (joint_impedance.h), and the base's tau_b,ext = r_b
//      (base_admittance.h, driving convention).
//   2. whole-body IK (whole_body_ik.h): q_d, qd_d, qdd_d from the task hierarchy, on the
//      reference state;
//   3. base admittance (base_admittance.h): the base velocity command and qdd_b;
//   4. joint impedance with base/upper-body decoupling (joint_impedance.h): the upper-body
//      torques, with tau_ext measured, ignored, or M_d = M_qq (config);
//   5. the drives' friction the feed-forward model missed, from the joint torque sensors
//      (jolt/control/drive_friction_observer.h; off unless `friction_observer` is configured);
//   6. the null-space potentials (null_space_potentials.h; off unless `null_space` is
//      configured): safety (joint limits, self collision) in the null space of the hands,
//      performance (manipulability) below it.
// Outputs: torques for the upper-body joints (0 on the base) and the velocity command of the
// base joints (their joint drives are velocity servos: ROBOT_COMMAND MODE_VELOCITY).
// Allocation: none per cycle after construction (with allocation-free kinds).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/drive_friction_observer.h"
#include "jolt/control/momentum_observer.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/wholebody/base_admittance.h"
#include "jolt/wholebody/joint_impedance.h"
#include "jolt/wholebody/null_space_potentials.h"
#include "jolt/wholebody/whole_body_ik.h"

namespace jolt::wholebody {

// Which base acceleration qdd_b the decoupling term u_comp = [0; M_qb qdd_b + C_qb qd_b] uses
// (seed 003 eq. of section 2.2.3 assumes the base realises the admittance's qdd_b).
enum class BaseAccelerationUse {
  kCommanded,  // the admittance's qdd_b (the seed's)
  // The base's own, the finite difference of the measured base velocity over the last step:
  // a velocity-servoed platform follows its command with its own bandwidth, and on a torso
  // yaw joint the difference M_qb (qdd_b,actual - qdd_b) is what the impedance then feels.
  kMeasured,
};

struct WholeBodyControlConfig {
  JointImpedanceConfig impedance;
  BaseAdmittanceConfig admittance;  // one entry per base joint (unused without a base)
  // Momentum observer bandwidth K [1/s] of the tau_ext estimate (every joint).
  double observer_gain = kDefaultObserverGain;
  // Feed the observer's base residual to the admittance as tau_b,ext (else 0, as the seed
  // allows when it is not available).
  bool base_external_from_observer = true;
  // Correction of the drives' friction from the torque sensors (off by default).
  control::DriveFrictionObserverConfig friction_observer;
  BaseAccelerationUse base_acceleration = BaseAccelerationUse::kCommanded;
  NullSpacePotentialsConfig null_space;

  static constexpr double kDefaultObserverGain = 100.0;  // [1/s]
  static constexpr double kMinObserverGain = 1.0, kMaxObserverGain = 1e4;
  void Serialize(config::Archive* a) {
    a->Visit("impedance", &impedance);
    a->Visit("admittance", &admittance);
    a->Visit("observer_gain", &observer_gain, config::Range(kMinObserverGain, kMaxObserverGain));
    a->Visit("base_external_from_observer", &base_external_from_observer);
    a->Visit("friction_observer", &friction_observer);
    a->VisitChoice("base_acceleration", &base_acceleration,
                   {{"commanded", BaseAccelerationUse::kCommanded},
                    {"measured", BaseAccelerationUse::kMeasured}});
    a->Visit("null_space", &null_space);
  }
};

class WholeBodyController {
 public:
  // `ik` is owned by the caller and outlives the controller; `base_joints` the model indices of
  // the velocity-servoed base (empty for a fixed base); `robot` the profile the collision
  // potential takes its capsule pairs from (may be nullptr without one). Throws
  // std::invalid_argument naming the bad config entry.
  WholeBodyController(const model::Model& model, WholeBodyIk* ik, std::vector<int> base_joints,
                      const WholeBodyControlConfig& config, double dt,
                      const model::RobotProfile* robot = nullptr);

  // Starts the IK reference and the admittance at the measured state; forgets the observer.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q,
             const Eigen::Ref<const Eigen::VectorXd>& qd);

  struct Command {
    Eigen::VectorXd tau;            // n: upper-body torques, 0 on the base joints [Nm]
    Eigen::VectorXd base_velocity;  // n: the base joints' velocity command, 0 elsewhere
  };
  // One cycle at the measured state; `tau_measured` the joint torques that acted over the last
  // step (joint torque sensors; the servo torque on the base joints), `tau_applied` the torques
  // the drives applied over it (robot_state_t tau_commanded; read by the friction observer).
  const Command& compute(double time, const Eigen::Ref<const Eigen::VectorXd>& q,
                         const Eigen::Ref<const Eigen::VectorXd>& qd,
                         const Eigen::Ref<const Eigen::VectorXd>& tau_measured,
                         const Eigen::Ref<const Eigen::VectorXd>& tau_applied);

  // Whether the drives applied the last command (robot_state_t command_state OK or CLAMPED).
  // While they brake (or a reflex holds them) tau_commanded - tau_measured is the brake, not
  // friction: the friction observer forgets its correction and starts again from 0.
  void setDrivesObeyed(bool obeyed) { drives_obeyed_ = obeyed; }

  // The joint friction to compensate (joint_impedance.h setFriction).
  void setFriction(const control::JointFriction& friction) { impedance_.setFriction(friction); }

  const std::vector<int>& baseJoints() const { return base_joints_; }
  // tau_ext estimate in the seed's load convention (-r), n.
  const Eigen::VectorXd& externalTorque() const { return external_torque_; }
  const WholeBodyIk& ik() const { return *ik_; }
  const BaseAdmittance* admittance() const { return admittance_.get(); }
  // The friction correction the last command carried (0 when the observer is off), n.
  const Eigen::VectorXd& frictionCorrection() const { return friction_observer_.correction(); }
  // The null-space stage (nullptr when off).
  const NullSpacePotentials* nullSpace() const { return null_space_.get(); }

 private:
  const model::Model* model_;
  WholeBodyIk* ik_;
  std::vector<int> base_joints_;
  WholeBodyControlConfig config_;
  double dt_;
  model::Data data_;
  control::MomentumObserver observer_;
  JointImpedance impedance_;
  control::DriveFrictionObserver friction_observer_;
  std::unique_ptr<NullSpacePotentials> null_space_;
  bool drives_obeyed_ = true;
  std::unique_ptr<BaseAdmittance> admittance_;
  Command command_;
  Eigen::VectorXd q_, qd_, external_torque_, base_acceleration_, base_external_;
  Eigen::VectorXd base_q_, base_q_d_, base_qd_d_, base_qdd_d_;
  Eigen::VectorXd previous_base_velocity_;  // measured, for BaseAccelerationUse::kMeasured
  bool has_previous_base_velocity_ = false;
};

}  // namespace jolt::wholebody
