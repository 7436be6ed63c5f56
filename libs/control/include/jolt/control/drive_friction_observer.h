// Drive friction observer from joint torque sensing (issue 16 "Compliance"; the discrete
// first-order form of Le Tien, Albu-Schaeffer, Hirzinger, "Friction observer and compensation for
// control of robots with joint torque measurement", IROS 2008).
//
// A torque-controlled drive loses part of the torque it applies to its own friction before the
// joint torque sensor (robot_state_t): tau_measured = tau_applied - tau_loss, tau_applied the
// drive's torque after saturation (tau_commanded), tau_loss its viscous and dry friction. A
// feed-forward model (JointFriction, the seed 003 section 2.2.3 F_q qd_q) covers what is known
// of tau_loss; this observer estimates the rest from the sensor and the controller adds it to
// its next command:
//
//   residual_k   = (tau_applied_k - tau_measured_k) - feedforward_{k-1}          [Nm]
//   correction_k = clamp(correction_{k-1} + alpha (residual_k - correction_{k-1}),
//                        -max_correction, +max_correction),   alpha = 1 - exp(-bandwidth dt)
//
// with feedforward_{k-1} the model torque the previous command carried. Why it is needed: dry
// friction cannot be compensated from the measured velocity alone (a tanh(qd / v) model is
// anti-damping of slope coulomb / v near rest, and gives nothing while the joint sticks);
// through the sensor, a sticking joint's correction integrates the torque the drive failed to
// transmit (correction_k - correction_{k-1} = alpha (tau_d - tau_measured) while stuck) until it
// breaks away, and a sliding one converges to the friction the model missed. Contact and other
// link loads do not enter: they are downstream of the sensor (tau_measured includes them,
// tau_applied - tau_measured does not). The clamp bounds what a biased sensor can add.
//
// Joints without a torque-mode drive (velocity-servoed base joints) are masked out: their
// correction stays 0. Allocation: none after construction.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "jolt/config/archive.h"

namespace jolt::control {

struct DriveFrictionObserverConfig {
  // Bandwidth L of the correction [1/s]; 0 = off (no correction).
  double bandwidth = 0.0;
  // Largest correction per joint [Nm].
  double max_correction = kDefaultMaxCorrection;

  static constexpr double kDefaultMaxCorrection = 1.0;  // [Nm]
  static constexpr double kMaxBandwidth = 1e4;          // [1/s]
  static constexpr double kMaxCorrectionLimit = 1e3;    // [Nm]
  void Serialize(config::Archive* a) {
    a->Visit("bandwidth", &bandwidth, config::Range(0.0, kMaxBandwidth));
    a->Visit("max_correction", &max_correction, config::Range(0.0, kMaxCorrectionLimit));
  }
  bool enabled() const { return bandwidth > 0.0; }
};

class DriveFrictionObserver {
 public:
  // `torque_joints`: per joint, whether its drive takes torque (size n). Throws
  // std::invalid_argument for a bad config or dt.
  DriveFrictionObserver(const DriveFrictionObserverConfig& config, std::vector<bool> torque_joints,
                        double dt);

  // Forgets the correction (a new state stream).
  void reset();

  // One state sample: what the drives applied and what the sensors measured over the step that
  // ended at it, and the feed-forward friction torque the command of that step carried (all
  // size n). Non-finite inputs leave the correction unchanged and return false.
  bool update(const Eigen::Ref<const Eigen::VectorXd>& tau_applied,
              const Eigen::Ref<const Eigen::VectorXd>& tau_measured,
              const Eigen::Ref<const Eigen::VectorXd>& feedforward);

  // The torque to add to the next command [Nm], size n (0 on masked joints and when off).
  const Eigen::VectorXd& correction() const { return correction_; }

 private:
  DriveFrictionObserverConfig config_;
  std::vector<bool> torque_joints_;
  double alpha_ = 0.0;
  Eigen::VectorXd correction_;
};

}  // namespace jolt::control
