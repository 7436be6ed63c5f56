// One URDF of several robots (issue 16): a `world` root link and, per robot, a fixed joint that
// places that robot's root link, every link and joint name prefixed. jolt::model loads the
// result as one kinematic tree (one model, one q); the build turns it into the MuJoCo robot MJCF
// with the same names (sim/models, configs/robots/dual_panda.yaml).
//
// Renamed with the part's prefix: link names, joint names, the links a joint's <parent>,
// <child> name, a <mimic>'s joint, collision and visual names (MuJoCo geom names are global).
// Kept once: top-level <material> elements (a name two parts define differently is an error)
// and the <mujoco> compiler element (the parts must agree). Any other top-level element
// (transmission, gazebo, ...) is an error: composition would have to know what it refers to.
//
// Joint order: jolt::model and MuJoCo both take the children of a link in urdfdom's order,
// which sorts joints by name. The mount joints are named "mount<NN>_<prefix>base" with NN the
// part's two-digit index, so the robots' joints follow the order of the parts (the order in
// which a composed profile concatenates its per-joint vectors).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace jolt::model {

// The root link of a composed URDF (MuJoCo's world body in the generated MJCF).
inline constexpr const char* kComposedRootLink = "world";
inline constexpr int kMaxComposedParts = 100;  // two-digit mount indices keep the order

struct UrdfPart {
  std::string prefix;  // prepended to every name of the part (non-empty)
  std::string urdf;    // the part's URDF text
  std::string source;  // for errors (the part's file or profile)
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();  // its root link in the world frame
};

// The name of the fixed joint that mounts part `index` with `prefix` on the world link.
std::string mountJointName(int index, const std::string& prefix);

// The composed URDF text (robot name `name`). ModelError naming the part (its source) and the
// element on an unparsable part, a part with no single root link, a part named "world", an
// unsupported top-level element, conflicting materials or <mujoco> elements, an empty or
// repeated prefix, more than kMaxComposedParts parts.
std::string composeUrdf(const std::string& name, const std::vector<UrdfPart>& parts);

}  // namespace jolt::model
