// Desired object trajectories for the jerk MPC (seed 003 section 4.4): the object's pose {O} in
// world and its world-frame velocities, sampled at any time t [s].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace jolt::tray {

struct ObjectSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // p_o in world [m]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // R_{W,O}
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();        // pdot_o in world [m/s]
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();       // omega in world [rad/s]
};

class ObjectReference {
 public:
  virtual ~ObjectReference() = default;
  // Must not allocate (it is called inside JerkMpc::solve).
  virtual ObjectSample sample(double t) const = 0;
};

// The seed's rest-to-rest line (seed 003 section 4.4): p(t) = p_0 + s(tau) (p_1 - p_0),
// s = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = clamp((t - t_0) / T, 0, 1); constant orientation.
// Zero velocity and acceleration at both ends; peak speed 1.875 |p_1 - p_0| / T, peak
// acceleration 5.774 |p_1 - p_0| / T^2.
class QuinticLine : public ObjectReference {
 public:
  QuinticLine(const Eigen::Vector3d& start, const Eigen::Vector3d& end,
              const Eigen::Quaterniond& orientation, double start_time, double duration);
  ObjectSample sample(double t) const override;

 private:
  Eigen::Vector3d start_, end_;
  Eigen::Quaterniond orientation_;
  double start_time_, duration_;
};

}  // namespace jolt::tray
