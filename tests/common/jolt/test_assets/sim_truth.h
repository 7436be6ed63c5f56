// What the in-process lock-step experiments (tests/hitting, tests/grab) read from jolt::sim and
// write to it: vector conversions, a SIM_TRUTH object's pose and twist, the SIM_TRUTH bound
// flags of one sample in the verdicts' terms (logtool::BoundFlags), and one drive step with a
// torque. One definition for every experiment.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "jolt/logtool/verdicts.h"
#include "jolt/sim/simulator.h"

namespace jolt::test_assets {

inline std::vector<double> toStd(const Eigen::VectorXd& v) {
  return {v.data(), v.data() + v.size()};
}
inline Eigen::VectorXd toEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<int>(v.size()));
}

// The SIM_TRUTH state of the free body `name`; std::runtime_error naming `who` and the body when
// the scene has none.
inline const sim::ObjectState& objectState(const sim::Simulator& sim, const std::string& name,
                                           const std::string& who) {
  for (const sim::ObjectState& object : sim.truth().objects) {
    if (object.name == name) return object;
  }
  throw std::runtime_error(who + ": the scene has no body '" + name + "' on SIM_TRUTH");
}
inline Eigen::Vector3d objectPosition(const sim::ObjectState& object) {
  return {object.position[0], object.position[1], object.position[2]};
}
inline Eigen::Isometry3d objectPose(const sim::ObjectState& object) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = objectPosition(object);
  pose.linear() = Eigen::Quaterniond(object.orientation[0], object.orientation[1],
                                     object.orientation[2], object.orientation[3])
                      .normalized()
                      .toRotationMatrix();
  return pose;
}
// [v_com; omega], world.
inline Eigen::Matrix<double, 6, 1> objectTwist(const sim::ObjectState& object) {
  Eigen::Matrix<double, 6, 1> twist;
  twist << object.linear_velocity[0], object.linear_velocity[1], object.linear_velocity[2],
      object.angular_velocity[0], object.angular_velocity[1], object.angular_velocity[2];
  return twist;
}

// The bound flags of the sample just stepped, as the log verdicts read them from SIM_TRUTH.
inline logtool::BoundFlags boundFlags(const sim::SimTruth& truth) {
  auto any = [](const std::vector<bool>& flags) {
    return std::any_of(flags.begin(), flags.end(), [](bool f) { return f; });
  };
  logtool::BoundFlags flags;
  flags.torque = any(truth.torque_bound_exceeded);
  flags.velocity = any(truth.velocity_bound_exceeded);
  flags.position = any(truth.position_bound_exceeded);
  flags.carried_torque = any(truth.carried_torque_exceeded);
  flags.carried_peak = any(truth.carried_peak_exceeded);
  for (const sim::ImpactRecord& impact : truth.impacts) {
    flags.robot_impacts += !impact.carried_torque_average.empty();  // robot pairs only
  }
  return flags;
}

// One physics step with the drives on and `tau` requested and applied.
inline void stepWithTorque(sim::Simulator& sim, const Eigen::VectorXd& tau) {
  sim::DriveDecision decision;
  decision.state = sim::DriveState::kOk;
  decision.tau_requested = toStd(tau);
  decision.tau_applied = decision.tau_requested;
  sim.step(decision);
}

}  // namespace jolt::test_assets
