// Kind `collision`: distance CBFs between robot capsules and obstacles: for every (capsule,
// obstacle) pair not ignored, second order because the decision variable is qdd (seed 000 eq. (25)
// applied to h = d - d_safe, differentiated once more):
//   d_ddot + k1 d_dot + k2 (d - d_safe) >= 0,
// with d_dot = n^T J_p qd, d_ddot = n^T (J_p qdd + Jdot_p qd) (n: unit normal from the obstacle,
// p: the closest point on the capsule, fixed to its link for the step; the obstacle is static
// over one step and the rotation of n is neglected). k1 = 2 sqrt(k2) is critically damped.
// Rows collision[<capsule>-<obstacle>], inactive beyond the influence distance. Obstacles follow
// OBJECT_POSE by name (setObjectPose).
//
// YAML (controller.qp.constraints): collision: {influence [m] (0.1), safety [m] (0.02),
// gain_distance k2 [1/s^2] (100), gain_velocity k1 [1/s] (2 sqrt(k2)), capsules: [...]
// (default: the robot profile's), obstacles: [...], ignore: [[capsule, obstacle], ...]}.
// Obstacles come from the scenario's scene declaration (jolt/scene/scene.h), written once:
// without `obstacles:` every scene object marked `obstacle: true` (scene order); an entry
// {name: <object>} alone takes that scene object's geometry (the rows follow the list's
// order); a full entry {name, type: sphere|capsule|box|half_space, ...} is an obstacle the
// scene does not hold (a scenario without a scene declaration).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "jolt/collision/distance.h"
#include "jolt/config/archive.h"
#include "jolt/control/constraint.h"
#include "jolt/model/robot_profile.h"
#include "jolt/scene/scene.h"

namespace jolt::control {

// A robot capsule fixed to a model frame (frame coordinates).
struct RobotCapsule {
  std::string name;  // for row names, usually the link name
  int frame = -1;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0.0;
};
// The capsules of `specs` on `model`; FieldError("<field>[i].frame") on an unknown frame.
std::vector<RobotCapsule> robotCapsules(const model::Model& model,
                                        const std::vector<model::CapsuleSpec>& specs,
                                        const std::string& field);

// A scene obstacle. Its pose may change at run time (OBJECT_POSE).
struct Obstacle {
  enum class Kind { kSphere, kCapsule, kBox, kHalfSpace };
  std::string name;
  Kind kind = Kind::kSphere;
  collision::Sphere sphere;
  collision::Capsule capsule;
  collision::Box box;
  collision::HalfSpace half_space;
};

// An obstacle in YAML: {name, type: sphere, center, radius} | {name, type: capsule, a, b, radius}
// | {name, type: box, position, orientation (w, x, y, z), half_extents} | {name, type:
// half_space, normal, offset} (only the keys of its type).
struct ObstacleConfig {
  static constexpr double kMaxRadius = 100.0;  // [m]
  std::string name;
  bool from_scene = false;  // {name} alone: the geometry of scene object `name`
  Obstacle::Kind kind = Obstacle::Kind::kSphere;
  Eigen::Vector3d center = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero(),
                  b = Eigen::Vector3d::Zero(), position = Eigen::Vector3d::Zero(),
                  half_extents = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::UnitZ();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  double radius = 0.0, offset = 0.0;

  void Serialize(config::Archive* ar);
  Obstacle obstacle() const;
  // The obstacle of a scene object's shape.
  static ObstacleConfig fromScene(const scene::ObstacleShape& shape);
};

struct CollisionGains {
  double influence = 0.1;      // rows are active when d < influence [m]
  double safety = 0.02;        // d_safe [m]
  double gain_distance = 100;  // k2 [1/s^2]
  double gain_velocity = 20;   // k1 [1/s]
};

// The gains' keys (shared by collision and self_collision), k1 defaulting to 2 sqrt(k2).
struct CollisionGainsConfig {
  static constexpr double kMinInfluence = 1e-3, kMaxDistance = 10.0;  // [m]
  static constexpr double kMinGain = 1e-3, kMaxGain = 1e6;
  CollisionGains defaults;
  std::optional<double> gain_velocity;

  void Serialize(config::Archive* a) {
    a->Visit("influence", &defaults.influence, config::Range(kMinInfluence, kMaxDistance));
    a->Visit("safety", &defaults.safety, config::Range(0.0, kMaxDistance));
    a->Visit("gain_distance", &defaults.gain_distance, config::Range(kMinGain, kMaxGain));
    a->Visit("gain_velocity", &gain_velocity, config::Range(kMinGain, kMaxGain));
  }
  CollisionGains gains() const {
    CollisionGains result = defaults;
    result.gain_velocity = gain_velocity ? *gain_velocity : 2.0 * std::sqrt(result.gain_distance);
    return result;
  }
};

struct CollisionAvoidanceConfig {
  CollisionGainsConfig gains;
  std::optional<std::vector<model::CapsuleSpec>> capsules;  // default: the robot's
  // Or a subset of the robot profile's capsules by name, in this order (e.g. the links that
  // must keep off obstacles while the hand strikes).
  std::optional<std::vector<std::string>> capsule_names;
  std::optional<std::vector<ObstacleConfig>> obstacles;     // default: the scene's
  std::vector<std::pair<std::string, std::string>> ignore;  // [capsule, obstacle]

  // Every obstacle with its geometry (see the YAML above): `scene` may be null (no
  // declaration). FieldError("obstacles[i].name") when an entry names no scene object or
  // repeats the geometry of one.
  std::vector<ObstacleConfig> resolvedObstacles(const scene::Scene* scene) const;

  void Serialize(config::Archive* a) {
    gains.Serialize(a);
    a->Visit("capsules", &capsules);
    a->Visit("capsule_names", &capsule_names);
    if (capsules && capsule_names) {
      a->fail("capsule_names", "give capsules or capsule_names (of the robot's), not both");
    }
    a->Visit("obstacles", &obstacles);
    a->Visit("ignore", &ignore);
  }
  // The capsules in use: `capsules`, the robot's named by `capsule_names`, or all the robot's.
  // FieldError("capsule_names[i]") on a name the robot profile does not have.
  std::vector<model::CapsuleSpec> capsuleSpecs(const model::RobotProfile& robot) const;
  // The key the capsules came from, for errors ("capsules" or "robot.capsules").
  const char* capsuleField() const { return capsules ? "capsules" : "robot.capsules"; }
};

class CollisionAvoidance : public Constraint {
 public:
  static constexpr const char* kType = "collision";

  CollisionAvoidance(const model::Model& model, std::vector<RobotCapsule> capsules,
                     std::vector<Obstacle> obstacles, CollisionGains gains,
                     const std::vector<std::pair<std::string, std::string>>& ignored_pairs);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

  // Moves an obstacle (world pose of its origin: sphere centre, box pose, capsule midpoint).
  // Returns false if no obstacle has that name.
  bool setObstaclePose(const std::string& name, const Eigen::Isometry3d& pose);
  bool setObjectPose(const std::string& object, const Eigen::Isometry3d& pose) override {
    return setObstaclePose(object, pose);
  }
  std::vector<std::string> trackedObjects() const override;
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  const std::vector<RobotCapsule>& capsules() const { return capsules_; }

  // Smallest signed distance over all pairs at the last update (+inf if none within influence)
  // and the world capsule of capsule i at the last update.
  double minimumDistance() const { return minimum_distance_; }
  collision::Capsule worldCapsule(const model::Model& model, const model::Data& data,
                                  int capsule) const;

 private:
  struct Pair {
    int capsule, obstacle;
  };
  std::vector<RobotCapsule> capsules_;
  std::vector<Obstacle> obstacles_;
  CollisionGains gains_;
  std::vector<Pair> pairs_;
  model::Matrix6Xd frame_jacobian_;
  double minimum_distance_ = kInfinity;
};

// Distance between a capsule and an obstacle of any kind.
collision::DistanceResult obstacleDistance(const collision::Capsule& capsule,
                                           const Obstacle& obstacle, double influence);

}  // namespace jolt::control
