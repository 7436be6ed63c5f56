#include "jolt/control/kinds/collision_avoidance.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "distance_rows.h"
#include "jolt/control/kind.h"
#include "jolt/model/algorithms.h"

namespace jolt::control {

std::vector<RobotCapsule> robotCapsules(const model::Model& model,
                                        const std::vector<model::CapsuleSpec>& specs,
                                        const std::string& field) {
  std::vector<RobotCapsule> capsules;
  for (size_t i = 0; i < specs.size(); ++i) {
    const model::CapsuleSpec& spec = specs[i];
    RobotCapsule capsule;
    capsule.name = spec.name.empty() ? spec.frame : spec.name;
    capsule.frame = frameIdOrThrow(model, spec.frame, field + "[" + std::to_string(i) + "].frame");
    capsule.a = spec.a;
    capsule.b = spec.b;
    capsule.radius = spec.radius;
    capsules.push_back(capsule);
  }
  return capsules;
}

std::vector<model::CapsuleSpec> CollisionAvoidanceConfig::capsuleSpecs(
    const model::RobotProfile& robot) const {
  if (capsules) return *capsules;
  if (!capsule_names) return robot.capsules;
  std::vector<model::CapsuleSpec> selected;
  for (size_t i = 0; i < capsule_names->size(); ++i) {
    const std::string& name = (*capsule_names)[i];
    const auto it = std::find_if(robot.capsules.begin(), robot.capsules.end(),
                                 [&](const model::CapsuleSpec& c) { return c.name == name; });
    if (it == robot.capsules.end()) {
      throw FieldError("capsule_names[" + std::to_string(i) + "]",
                       "the robot profile '" + robot.name + "' has no capsule '" + name + "'");
    }
    selected.push_back(*it);
  }
  return selected;
}

void ObstacleConfig::Serialize(config::Archive* ar) {
  ar->Visit("name", &name, config::Required().nonEmpty());
  // {name} alone: the scene object of that name (CollisionAvoidanceConfig::resolvedObstacles).
  from_scene = !ar->present("type");
  if (from_scene) return;
  ar->VisitChoice("type", &kind,
                  {{"sphere", Obstacle::Kind::kSphere},
                   {"capsule", Obstacle::Kind::kCapsule},
                   {"box", Obstacle::Kind::kBox},
                   {"half_space", Obstacle::Kind::kHalfSpace}},
                  config::Required());
  // Only the keys of its type are allowed.
  switch (kind) {
    case Obstacle::Kind::kSphere:
      ar->Visit("center", &center, config::Required());
      ar->Visit("radius", &radius, config::Range(0.0, kMaxRadius).required());
      break;
    case Obstacle::Kind::kCapsule:
      ar->Visit("a", &a, config::Required());
      ar->Visit("b", &b, config::Required());
      ar->Visit("radius", &radius, config::Range(0.0, kMaxRadius).required());
      break;
    case Obstacle::Kind::kBox:
      ar->Visit("position", &position, config::Required());
      ar->Visit("orientation", &orientation);
      ar->Visit("half_extents", &half_extents, config::Required());
      break;
    case Obstacle::Kind::kHalfSpace:
      ar->Visit("normal", &normal, config::Unit().required());
      ar->Visit("offset", &offset);
      break;
  }
}

Obstacle ObstacleConfig::obstacle() const {
  Obstacle result;
  result.name = name;
  result.kind = kind;
  result.sphere = {center, radius};
  result.capsule = {a, b, radius};
  result.box.pose.translation() = position;
  result.box.pose.linear() = orientation.toRotationMatrix();
  result.box.half_extents = half_extents;
  result.half_space.normal = normal;
  result.half_space.offset = offset;
  return result;
}

ObstacleConfig ObstacleConfig::fromScene(const scene::ObstacleShape& shape) {
  ObstacleConfig config;
  config.name = shape.name;
  switch (shape.kind) {
    case scene::ObstacleShape::Kind::kSphere:
      config.kind = Obstacle::Kind::kSphere;
      config.center = shape.position;
      config.radius = shape.radius;
      break;
    case scene::ObstacleShape::Kind::kBox:
      config.kind = Obstacle::Kind::kBox;
      config.position = shape.position;
      config.orientation = shape.orientation;
      config.half_extents = shape.half_extents;
      break;
    case scene::ObstacleShape::Kind::kHalfSpace:
      config.kind = Obstacle::Kind::kHalfSpace;
      config.normal = shape.normal;
      config.offset = shape.offset;
      break;
  }
  return config;
}

std::vector<ObstacleConfig> CollisionAvoidanceConfig::resolvedObstacles(
    const scene::Scene* scene) const {
  std::vector<ObstacleConfig> result;
  if (!obstacles) {
    if (scene) {
      for (const scene::ObstacleShape& shape : scene::defaultObstacles(*scene)) {
        result.push_back(ObstacleConfig::fromScene(shape));
      }
    }
    return result;
  }
  for (size_t i = 0; i < obstacles->size(); ++i) {
    const ObstacleConfig& entry = (*obstacles)[i];
    const std::string field = "obstacles[" + std::to_string(i) + "]";
    const bool in_scene = scene && scene->object(entry.name) != nullptr;
    if (!entry.from_scene) {
      if (in_scene) {
        throw FieldError(field + ".type", "'" + entry.name +
                                              "' is declared in scene.objects: give its name "
                                              "alone, its geometry comes from the scene");
      }
      result.push_back(entry);
      continue;
    }
    if (!scene) {
      throw FieldError(field + ".name", "{name: " + entry.name +
                                            "} takes its geometry from the scene, but the "
                                            "scenario declares no `scene:`; give its type");
    }
    try {
      result.push_back(ObstacleConfig::fromScene(scene::obstacleShape(*scene, entry.name)));
    } catch (const std::invalid_argument& error) {
      throw FieldError(field + ".name", error.what());
    }
  }
  return result;
}

std::vector<std::string> CollisionAvoidance::trackedObjects() const {
  std::vector<std::string> names;
  for (const Obstacle& obstacle : obstacles_) names.push_back(obstacle.name);
  return names;
}

// --- collision -------------------------------------------------------------------------------
collision::DistanceResult obstacleDistance(const collision::Capsule& capsule,
                                           const Obstacle& obstacle, double influence) {
  switch (obstacle.kind) {
    case Obstacle::Kind::kSphere:
      return collision::distance(capsule, obstacle.sphere, influence);
    case Obstacle::Kind::kCapsule:
      return collision::distance(capsule, obstacle.capsule, influence);
    case Obstacle::Kind::kBox:
      return collision::distance(capsule, obstacle.box, influence);
    case Obstacle::Kind::kHalfSpace:
      return collision::distance(capsule, obstacle.half_space, influence);
  }
  return {};
}

CollisionAvoidance::CollisionAvoidance(
    const model::Model& model, std::vector<RobotCapsule> capsules, std::vector<Obstacle> obstacles,
    CollisionGains gains, const std::vector<std::pair<std::string, std::string>>& ignored_pairs)
    : Constraint(kType),
      capsules_(std::move(capsules)),
      obstacles_(std::move(obstacles)),
      gains_(gains),
      frame_jacobian_(6, model.nv()) {
  distance_rows::validateCollisionSettings(model, capsules_, gains_, "collision");
  for (const Obstacle& obstacle : obstacles_) {
    const std::string what = "obstacle '" + obstacle.name + "'";
    switch (obstacle.kind) {
      case Obstacle::Kind::kSphere:
        collision::validate(obstacle.sphere, what);
        break;
      case Obstacle::Kind::kCapsule:
        collision::validate(obstacle.capsule, what);
        break;
      case Obstacle::Kind::kBox:
        collision::validate(obstacle.box, what);
        break;
      case Obstacle::Kind::kHalfSpace:
        collision::validate(obstacle.half_space, what);
        break;
    }
  }
  auto ignored = [&](const std::string& capsule, const std::string& obstacle) {
    for (const auto& pair : ignored_pairs) {
      if (pair.first == capsule && pair.second == obstacle) return true;
    }
    return false;
  };
  for (int c = 0; c < static_cast<int>(capsules_.size()); ++c) {
    for (int o = 0; o < static_cast<int>(obstacles_.size()); ++o) {
      if (ignored(capsules_[c].name, obstacles_[o].name)) continue;
      pairs_.push_back({c, o});
      row_names_.push_back("collision[" + capsules_[c].name + "-" + obstacles_[o].name + "]");
    }
  }
}

bool CollisionAvoidance::setObstaclePose(const std::string& name, const Eigen::Isometry3d& pose) {
  for (Obstacle& obstacle : obstacles_) {
    if (obstacle.name != name) continue;
    switch (obstacle.kind) {
      case Obstacle::Kind::kSphere:
        obstacle.sphere.center = pose.translation();
        break;
      case Obstacle::Kind::kBox:
        obstacle.box.pose = pose;
        break;
      case Obstacle::Kind::kCapsule: {
        const Eigen::Vector3d half = 0.5 * (obstacle.capsule.b - obstacle.capsule.a);
        const double half_length = half.norm();
        const Eigen::Vector3d axis = pose.linear() * Eigen::Vector3d::UnitZ();
        obstacle.capsule.a = pose.translation() - half_length * axis;
        obstacle.capsule.b = pose.translation() + half_length * axis;
        break;
      }
      case Obstacle::Kind::kHalfSpace: {
        obstacle.half_space.normal = pose.linear() * Eigen::Vector3d::UnitZ();
        obstacle.half_space.offset = obstacle.half_space.normal.dot(pose.translation());
        break;
      }
    }
    return true;
  }
  return false;
}

collision::Capsule CollisionAvoidance::worldCapsule(const model::Model& model,
                                                    const model::Data& data, int index) const {
  const RobotCapsule& capsule = capsules_[index];
  const Eigen::Isometry3d pose = model::framePose(model, data, capsule.frame);
  return {pose * capsule.a, pose * capsule.b, capsule.radius};
}

void CollisionAvoidance::update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                                Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd>,
                                BoundSet&) {
  const model::Model& model = *context.model;
  const model::Data& data = *context.data;
  const int nv = context.nv();
  minimum_distance_ = kInfinity;
  int last_capsule = -1;
  collision::Capsule world;
  Eigen::Isometry3d frame_pose;
  model::Vector6d frame_velocity, frame_bias;
  for (int row = 0; row < static_cast<int>(pairs_.size()); ++row) {
    const Pair& pair = pairs_[row];
    if (pair.capsule != last_capsule) {  // pairs are grouped by capsule
      last_capsule = pair.capsule;
      const RobotCapsule& capsule = capsules_[pair.capsule];
      frame_pose = model::framePose(model, data, capsule.frame);
      world = {frame_pose * capsule.a, frame_pose * capsule.b, capsule.radius};
      frame_velocity.setZero();  // computed lazily below, only for pairs within influence
      frame_bias.setConstant(std::nan(""));
    }
    const collision::DistanceResult result =
        obstacleDistance(world, obstacles_[pair.obstacle], gains_.influence);
    if (!result.within_influence) continue;
    minimum_distance_ = std::min(minimum_distance_, result.distance);
    if (std::isnan(frame_bias[0])) {
      model::frameJacobian(model, data, capsules_[pair.capsule].frame, frame_jacobian_);
      frame_velocity = frame_jacobian_ * data.qd;
      frame_bias = model::frameJdotQd(model, data, capsules_[pair.capsule].frame);
    }
    // Point p on the link: v_p = v_o + w x r, so n^T v_p = n^T v_o + (r x n)^T w.
    const Eigen::Vector3d& n = result.normal;
    const Eigen::Vector3d r = result.robot_point - frame_pose.translation();
    const Eigen::Vector3d r_cross_n = r.cross(n);
    // noalias: a sum of products is otherwise evaluated into a heap temporary row first.
    A.row(row).head(nv).noalias() = n.transpose() * frame_jacobian_.topRows<3>() +
                                    r_cross_n.transpose() * frame_jacobian_.bottomRows<3>();
    const Eigen::Vector3d w = frame_velocity.tail<3>();
    const double normal_bias = n.dot(frame_bias.head<3>()) + r_cross_n.dot(frame_bias.tail<3>()) +
                               n.dot(w.cross(w.cross(r)));
    const double distance_rate = A.row(row).head(nv).dot(data.qd);
    lower[row] = -normal_bias - gains_.gain_velocity * distance_rate -
                 gains_.gain_distance * (result.distance - gains_.safety);
  }
}

namespace {

std::vector<std::unique_ptr<Constraint>> buildCollisionAvoidance(
    const CollisionAvoidanceConfig& config, const KindBuildContext& context) {
  const model::Model& model = *context.model;
  std::vector<Obstacle> obstacles;
  for (const ObstacleConfig& obstacle : config.resolvedObstacles(context.scene)) {
    obstacles.push_back(obstacle.obstacle());
  }
  return single(std::make_unique<CollisionAvoidance>(
      model, robotCapsules(model, config.capsuleSpecs(*context.robot), config.capsuleField()),
      std::move(obstacles), config.gains.gains(), config.ignore));
}

}  // namespace

JOLT_REGISTER_CONSTRAINT_KIND(CollisionAvoidance::kType, CollisionAvoidanceConfig,
                              buildCollisionAvoidance);

}  // namespace jolt::control
