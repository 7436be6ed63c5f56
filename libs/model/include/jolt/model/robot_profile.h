// A robot profile: the robot data every process of a scenario shares, written once
// (configs/robots/<name>.yaml; a scenario says `robot: <name>`). The URDF gives the kinematics,
// inertias and the position, velocity and effort limits; the profile adds what a URDF does not
// hold: the datasheet joint acceleration and torque-rate limits, the collision capsules of the
// links and the self-collision pairs the controller avoids, a home posture. The simulator's
// drives (velocity and torque bounds) and the controller's constraints default from it.
//
// Sizes: per-joint vectors have one value per joint of the URDF (checked by validate()).
//
// Several robots in one scene are one profile composed of others (`compose:`, e.g.
// configs/robots/dual_panda.yaml; jolt/config/robot_composition.h): the config loader hands
// every reader the flat profile, names prefixed per robot, per-joint vectors concatenated in
// the model's joint order, and joint_groups naming each robot's joints by its prefix.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "jolt/config/archive.h"

namespace jolt::model {

class Model;

// A capsule fixed to a model frame (frame coordinates): segment a-b, radius [m].
struct CapsuleSpec {
  std::string name;  // row names; default: the frame's name
  std::string frame;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0.0;
  static constexpr double kMaxRadius = 1.0;  // [m]

  void Serialize(config::Archive* a_) {
    a_->Visit("name", &name);
    a_->Visit("frame", &frame, config::Required().nonEmpty());
    a_->Visit("a", &a, config::Required());
    a_->Visit("b", &b, config::Required());
    a_->Visit("radius", &radius, config::Range(0.0, kMaxRadius).required());
    if (name.empty()) name = frame;
  }
};

// Joints driven by a velocity servo instead of a torque motor: a mobile base, which seed 003 §2
// controls kinematically (a desired base velocity is sent and the platform tracks it). They take
// ROBOT_COMMAND's velocity mode only; the simulator's servo follows the command with this
// bandwidth and acceleration limit (sim/engine types.h VelocityServos).
struct VelocityServoSpec {
  std::vector<std::string> joints;                // joint names of the URDF
  double bandwidth = 2.0;                         // [Hz] of the platform's velocity loop
  std::vector<double> acceleration_limits;        // [m/s^2 or rad/s^2], one per joint
  static constexpr double kMaxBandwidth = 500.0;  // [Hz] below the 1 kHz drive rate
  void Serialize(config::Archive* a) {
    a->Visit("joints", &joints, config::Required().nonEmpty());
    a->Visit("bandwidth", &bandwidth, config::Range(0.0, kMaxBandwidth));
    a->Visit("acceleration_limits", &acceleration_limits, config::AtLeast(0.0).required());
  }
};

struct RobotProfile {
  std::string name;
  std::string urdf;  // asset path (config::resolveAssetPath)
  // Datasheet values a URDF does not hold [rad/s^2], [Nm/s]; empty: not given.
  std::optional<Eigen::VectorXd> acceleration_limits;
  std::optional<Eigen::VectorXd> torque_rate_limits;
  // The drives' velocity and torque bounds [rad/s], [Nm] when they differ from the URDF's
  // (the simulator flags violations against these); empty: the URDF's.
  std::optional<Eigen::VectorXd> velocity_limits;
  std::optional<Eigen::VectorXd> effort_limits;
  // Link capsules (collision avoidance and self collision).
  std::vector<CapsuleSpec> capsules;
  // Capsules on frames that never move (the base): self collision only.
  std::vector<CapsuleSpec> fixed_capsules;
  // Capsule pairs that may touch somewhere in the joint range (adjacent links never listed).
  std::vector<std::pair<std::string, std::string>> self_collision_pairs;
  std::optional<Eigen::VectorXd> home_q;            // [rad]
  std::optional<VelocityServoSpec> velocity_servo;  // none: every joint has a torque motor
  // Named joint groups: group -> the prefix of its joints' names (a composed profile's robots,
  // e.g. left_arm -> left_). Empty for a single robot.
  std::map<std::string, std::string> joint_groups;

  void Serialize(config::Archive* a) {
    a->Visit("name", &name, config::NonEmpty());
    a->Visit("urdf", &urdf);
    a->Visit("acceleration_limits", &acceleration_limits, config::AtLeast(0.0).nonEmpty());
    a->Visit("torque_rate_limits", &torque_rate_limits, config::AtLeast(0.0).nonEmpty());
    a->Visit("velocity_limits", &velocity_limits, config::AtLeast(0.0).nonEmpty());
    a->Visit("effort_limits", &effort_limits, config::AtLeast(0.0).nonEmpty());
    a->Visit("capsules", &capsules);
    a->Visit("fixed_capsules", &fixed_capsules);
    a->Visit("self_collision_pairs", &self_collision_pairs);
    a->Visit("home_q", &home_q);
    a->Visit("velocity_servo", &velocity_servo);
    a->Visit("joint_groups", &joint_groups, config::NonEmpty());
  }

  // The model joint indices (ascending) of group `name`, given by its group name (left_arm) or
  // its prefix (left_). std::invalid_argument naming the known groups on an unknown name.
  std::vector<int> jointGroup(const Model& model, const std::string& name) const;

  // std::invalid_argument naming the field when a per-joint vector does not have `nv` values,
  // a capsule names a frame the model does not have or a joint group matches no joint.
  void validate(const Model& model) const;
};

}  // namespace jolt::model
