// The controller's view of the obstacles, for the viewer and the log tools (the report's
// clearance verdict, the clearance plot): the collision obstacles and robot capsules of the
// scenario's `controller.qp.constraints.collision` (built by the controller's own config code,
// the obstacles from the scene declaration, so both see exactly what the controller avoids), the
// robot's kinematics from its URDF (jolt::model), and the smallest clearance over every capsule /
// obstacle pair the controller checks (pairs under `ignore` left out).
//
// Distance: signed, < 0 when penetrating [m], between the capsule and the obstacle surfaces
// (obstacleDistance, the CBF's own distance). Pairs farther than kReach are not
// measured (clearance reports +inf when every pair is).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/control/kinds/collision_avoidance.h"

namespace jolt::model {
class Model;
struct Data;
}  // namespace jolt::model

namespace jolt::control {

struct Clearance {
  double distance = std::numeric_limits<double>::infinity();
  std::string capsule, obstacle;
  Eigen::Vector3d robot_point = Eigen::Vector3d::Zero();
  Eigen::Vector3d obstacle_point = Eigen::Vector3d::Zero();
};

class ClearanceMonitor {
 public:
  static constexpr double kReach = 1.0;  // [m] pairs farther apart are not measured

  // nullptr when the scenario's controller has no collision constraint (nothing to show).
  // Config errors are the controller's (config::ConfigError naming file, key and value).
  static std::unique_ptr<ClearanceMonitor> fromConfig(const config::Node& root);
  ~ClearanceMonitor();

  // Robot joint positions in the controller model's order (= ROBOT_STATE order); false if the
  // size differs or a value is not finite (nothing is updated then).
  bool update(const std::vector<double>& q);
  const Clearance& minimum() const { return minimum_; }
  const std::vector<Obstacle>& obstacles() const;
  // Moves an obstacle the way the controller does for an OBJECT_POSE of the same name.
  bool setObstaclePose(const std::string& name, const Eigen::Isometry3d& pose);
  double safetyDistance() const { return safety_; }
  double influenceDistance() const { return influence_; }
  int numJoints() const;

 private:
  ClearanceMonitor() = default;
  std::unique_ptr<model::Model> model_;
  std::unique_ptr<model::Data> data_;
  std::vector<RobotCapsule> capsules_;
  // The controller's collision constraint: the obstacles, moved as the controller moves them.
  std::unique_ptr<CollisionAvoidance> avoidance_;
  std::vector<std::pair<int, int>> pairs_;  // (capsule, obstacle) checked
  double safety_ = 0.0, influence_ = 0.0;
  Clearance minimum_;
};

}  // namespace jolt::control
