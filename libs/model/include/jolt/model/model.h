// Rigid-body model of a fixed-base robot (tree of 1-dof joints), built from a URDF.
//
// Conventions (docs/model.md):
// - One "body" per moving joint; body i is moved by joint i and carries the link of that joint
//   plus every link rigidly attached to it by fixed joints (their inertias are merged in).
//   Bodies are ordered so that parent(i) < i; parent -1 is the fixed base.
// - nq == nv == number of moving joints (revolute, continuous, prismatic). A planar or mobile
//   base is modelled as prismatic + revolute joints; floating/planar URDF joints are rejected.
// - Every URDF link is a frame (same name), attached to a body (or the base, body -1).
// - World frame = URDF root link frame. SI units.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace jolt::model {

// Thrown when a URDF can not be turned into a valid model; the message names the culprit link or
// joint.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class JointType { kRevolute, kContinuous, kPrismatic };

struct JointLimits {
  double lower = -std::numeric_limits<double>::infinity();  // rad or m (infinite: continuous)
  double upper = std::numeric_limits<double>::infinity();
  // From <limit>, always finite and > 0 when given; infinite only for a continuous joint
  // without <limit> (revolute and prismatic joints must have one).
  double velocity = std::numeric_limits<double>::infinity();  // rad/s or m/s
  double effort = std::numeric_limits<double>::infinity();    // Nm or N
};

struct Joint {
  std::string name;
  JointType type = JointType::kRevolute;
  int parent = -1;                                              // parent body, -1 = fixed base
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  // joint frame in parent body
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();              // unit, in the joint frame
  JointLimits limits;
  std::string link;  // the child link, whose frame is the body frame
};

// Inertia of one body expressed in its body frame.
struct BodyInertia {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotational = Eigen::Matrix3d::Zero();  // about the centre of mass
};

struct Frame {
  std::string name;
  int body = -1;                                                // -1 = fixed base
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  // in the body frame
};

class Model {
 public:
  // Throw ModelError naming the bad link/joint: missing inertia on a moving link, unknown parent
  // or child link, zero-mass moving link, kinematic loop, unsupported joint type, a non-finite
  // number in an inertial/origin/axis/limit attribute (named), a rotational inertia that is not
  // positive semi-definite or violates the triangle inequalities (per link and per merged body),
  // a velocity or effort limit <= 0, a mass matrix that is not positive definite at the
  // reference configuration q = 0 clamped into the limits (names the joint), ...
  static Model fromUrdfFile(const std::string& path);
  static Model fromUrdfString(const std::string& xml);

  const std::string& name() const { return name_; }
  int nq() const { return static_cast<int>(joints_.size()); }
  int nv() const { return nq(); }
  int numBodies() const { return nq(); }

  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<BodyInertia>& bodyInertias() const { return inertias_; }
  const std::vector<Frame>& frames() const { return frames_; }
  int parent(int body) const { return joints_[body].parent; }

  // Index lookups; throw std::out_of_range listing the existing names.
  int jointId(std::string_view name) const;
  int frameId(std::string_view name) const;

  // Limits gathered per joint (size nq).
  Eigen::VectorXd lowerPositionLimits() const;
  Eigen::VectorXd upperPositionLimits() const;
  Eigen::VectorXd velocityLimits() const;
  Eigen::VectorXd effortLimits() const;

  // Mass of the links fixed to the base (they count in the centre of mass) and their first
  // moment (mass * centre of mass, world frame).
  double baseMass() const { return base_mass_; }
  const Eigen::Vector3d& baseFirstMoment() const { return base_first_moment_; }
  double totalMass() const;

  const Eigen::Vector3d& gravity() const { return gravity_; }
  void setGravity(const Eigen::Vector3d& gravity) { gravity_ = gravity; }

  // Used by the builder (urdf.cc); validates the tree structure.
  struct Builder;

 private:
  std::string name_;
  std::vector<Joint> joints_;
  std::vector<BodyInertia> inertias_;
  std::vector<Frame> frames_;
  double base_mass_ = 0.0;
  Eigen::Vector3d base_first_moment_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
};

}  // namespace jolt::model
