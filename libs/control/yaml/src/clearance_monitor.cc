#include "jolt/control/yaml/clearance_monitor.h"

#include <cmath>

#include "jolt/config/yaml_archive.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/scene/scene_config.h"

namespace jolt::control {

std::unique_ptr<ClearanceMonitor> ClearanceMonitor::fromConfig(const config::Node& root) {
  const config::Node controller = root["controller"];
  const config::Node collision = controller["qp"]["constraints"]["collision"];
  if (!collision.isDefined()) return nullptr;
  std::unique_ptr<ClearanceMonitor> monitor(new ClearanceMonitor());
  ScenarioRobot robot = scenarioRobotFromConfig(root);
  monitor->model_ = std::move(robot.model);
  monitor->data_ = std::make_unique<model::Data>(*monitor->model_);
  // The controller's own constraint kind and config: the obstacles and capsules it avoids.
  const auto config = config::load<CollisionAvoidanceConfig>(
      collision, config::Dimensions{monitor->model_->nv()}, {"type", "enabled", "relaxable"});
  const std::optional<scene::Scene> scene = scene::sceneFromConfig(root);
  std::vector<Obstacle> obstacles;
  try {
    for (const ObstacleConfig& obstacle : config.resolvedObstacles(scene ? &*scene : nullptr)) {
      obstacles.push_back(obstacle.obstacle());
    }
  } catch (const FieldError& error) {
    nodeAtField(collision, error.field()).fail(error.what());
  }
  const CollisionGains gains = config.gains.gains();
  monitor->avoidance_ = std::make_unique<CollisionAvoidance>(
      *monitor->model_,
      robotCapsules(*monitor->model_, config.capsuleSpecs(robot.profile), config.capsuleField()),
      std::move(obstacles), gains, config.ignore);
  monitor->capsules_ = monitor->avoidance_->capsules();
  monitor->safety_ = gains.safety;
  monitor->influence_ = gains.influence;
  const std::vector<Obstacle>& placed = monitor->avoidance_->obstacles();
  for (size_t c = 0; c < monitor->capsules_.size(); ++c) {
    for (size_t o = 0; o < placed.size(); ++o) {
      const std::string& a = monitor->capsules_[c].name;
      const std::string& b = placed[o].name;
      bool skip = false;
      for (const auto& [x, y] : config.ignore)
        skip = skip || (x == a && y == b) || (x == b && y == a);
      if (!skip) monitor->pairs_.emplace_back(static_cast<int>(c), static_cast<int>(o));
    }
  }
  return monitor;
}

ClearanceMonitor::~ClearanceMonitor() = default;

int ClearanceMonitor::numJoints() const { return model_->nv(); }

bool ClearanceMonitor::update(const std::vector<double>& q) {
  if (static_cast<int>(q.size()) != model_->nv()) return false;
  for (double v : q) {
    if (!std::isfinite(v)) return false;
  }
  model::forwardKinematics(*model_, *data_, Eigen::Map<const Eigen::VectorXd>(q.data(), q.size()));
  Clearance best;
  for (const auto& [c, o] : pairs_) {
    const RobotCapsule& capsule = capsules_[c];
    const Eigen::Isometry3d pose = model::framePose(*model_, *data_, capsule.frame);
    const collision::Capsule world{pose * capsule.a, pose * capsule.b, capsule.radius};
    const collision::DistanceResult result = obstacleDistance(world, obstacles()[o], kReach);
    if (!result.within_influence || !(result.distance < best.distance)) continue;
    best.distance = result.distance;
    best.capsule = capsule.name;
    best.obstacle = obstacles()[o].name;
    best.robot_point = result.robot_point;
    best.obstacle_point = result.obstacle_point;
  }
  minimum_ = best;
  return true;
}

bool ClearanceMonitor::setObstaclePose(const std::string& name, const Eigen::Isometry3d& pose) {
  return avoidance_->setObstaclePose(name, pose);  // the controller's own rule
}

const std::vector<Obstacle>& ClearanceMonitor::obstacles() const { return avoidance_->obstacles(); }

}  // namespace jolt::control
