// Composed robot profiles (issue 16): several robots in one scene as ONE kinematic tree, e.g.
// configs/robots/dual_panda.yaml:
//
//   name: dual_panda
//   urdf: dual_panda.urdf                  # generated at build time (sim/models)
//   mujoco: {model: dual_panda_robot.xml}  # generated from that URDF
//   compose:
//     - {profile: panda, prefix: left_, group: left_arm,
//        base: {position: [0, 0.475, 0], orientation: [0.7071, 0, 0, -0.7071]}}
//     - {profile: panda, prefix: right_, group: right_arm, base: {...}}
//
// A scenario's `robot: dual_panda` (and jolt-scene --robot dual_panda) reads the flat profile
// composeRobotProfile() makes of it, so every reader of a robot profile (RobotProfile, the
// scene's `mujoco:` section, the simulator's drive bounds) sees one robot whose names carry the
// prefixes. The build composes the URDF from the same `compose:` list
// (jolt::model::composeUrdf: a `world` root link, one fixed mount joint per part, in list
// order, so the model's joints are the parts' joints in list order).
//
// Composition, part by part in list order (a part profile is configs/robots/<profile>.yaml):
// - per-joint vectors (acceleration_limits, torque_rate_limits, velocity_limits, effort_limits,
//   home_q) are concatenated; every part gives a key or none does;
// - capsules, fixed_capsules: name and frame prefixed; self_collision_pairs: both names
//   prefixed; mujoco.exclude_contacts: both bodies prefixed, except MuJoCo's `world`;
// - velocity_servo: joints prefixed, acceleration_limits concatenated, one bandwidth (the parts
//   that have a servo must write the same one);
// - collision pairs BETWEEN robots: for every two parts, each capsule of the one listed in its
//   `cross_collision` (default: all its capsules and fixed capsules) against each of the other's,
//   except two fixed capsules (two bases never move); appended to self_collision_pairs;
// - joint_groups: {group: prefix} per part (group defaults to the prefix without a trailing
//   '_'); RobotProfile::jointGroup accepts the group or the prefix;
// - the composed profile's own keys: name, urdf, mujoco.model (required), mujoco.exclude_contacts
//   and self_collision_pairs (prefixed names, appended), compose. Any other key is an error:
//   per-robot values belong in the part profiles.
// Errors (ConfigError naming the file, the key and the value): a repeated prefix or group, an
// unknown profile, a part that is itself composed (nested compose is not supported), a part key
// composition does not know how to combine, a per-joint key some parts give and others do not,
// a cross_collision name the part has no capsule of.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/config/config.h"

namespace jolt::config {

inline constexpr const char* kComposeKey = "compose";

// Where a part's root link sits in the world frame [m], (w, x, y, z).
struct RobotBaseConfig {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  static constexpr double kMaxDistance = 100.0;  // [m]
  void Serialize(Archive* a) {
    a->Visit("position", &position, Range(-kMaxDistance, kMaxDistance));
    a->Visit("orientation", &orientation);
  }
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = position;
    pose.linear() = orientation.toRotationMatrix();
    return pose;
  }
};

struct RobotPartConfig {
  std::string profile;  // configs/robots/<profile>.yaml
  std::string prefix;   // prepended to its link, joint, capsule and body names
  std::string group;    // its joint group; default: the prefix without a trailing '_'
  RobotBaseConfig base;
  std::optional<std::vector<std::string>> cross_collision;  // capsule names (unprefixed)
  void Serialize(Archive* a) {
    a->Visit("profile", &profile, Required().nonEmpty());
    a->Visit("prefix", &prefix, Required().nonEmpty());
    a->Visit("group", &group);
    a->Visit("base", &base);
    a->Visit("cross_collision", &cross_collision);
    if (group.empty() && !prefix.empty())
      group = prefix.back() == '_' ? prefix.substr(0, prefix.size() - 1) : prefix;
  }
};

// True when a robot profile map has a `compose:` list.
bool isComposedProfile(const YAML::Node& profile);

// The parts of a composed profile, checked (repeated prefix or group named).
std::vector<RobotPartConfig> robotParts(const Node& composite);

// The part profile file of `part` (of `composite`): next to the composed profile, then
// robots/<profile>.yaml next to it, in $JOLT_CONFIG_DIR and in the source configs/.
// ConfigError naming compose[i].profile when there is none.
std::string partProfileFile(const Node& composite, size_t index, const std::string& profile);

// The flat robot profile of a composed one (see above).
YAML::Node composeRobotProfile(const Node& composite);

}  // namespace jolt::config
