#include "jolt/control/controller_config.h"

#include <cmath>
#include <stdexcept>

#include "jolt/control/com_constraint.h"
#include "jolt/control/constraints.h"
#include "jolt/control/impact.h"
#include "jolt/control/tasks.h"

namespace jolt::control {
namespace {

Eigen::VectorXd toEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// A scalar or a list of `size` numbers (each >= 0).
Eigen::VectorXd scalarOrVector(const config::Node& node, const std::string& key, int size,
                               std::optional<double> fallback = std::nullopt) {
  const config::Node child = node[key];
  if (!child.isDefined()) {
    if (!fallback) node.fail("missing required key '" + key + "'");
    return Eigen::VectorXd::Constant(size, *fallback);
  }
  Eigen::VectorXd values;
  if (child.isSequence()) {
    values = toEigen(node.getVector(key, size));
  } else {
    values = Eigen::VectorXd::Constant(size, child.as<double>());
  }
  for (int i = 0; i < size; ++i) {
    if (!std::isfinite(values[i]) || values[i] < 0.0) {
      child.fail("expected finite values >= 0, got " + std::to_string(values[i]));
    }
  }
  return values;
}

int frameOf(const model::Model& model, const config::Node& node, const std::string& key) {
  const std::string name = node.get<std::string>(key);
  try {
    return model.frameId(name);
  } catch (const std::out_of_range& error) {
    node[key].fail(std::string("unknown frame: ") + error.what());
  }
}

Eigen::Vector3d vector3(const config::Node& node, const std::string& key) {
  const std::vector<double> v = node.getVector(key, 3);
  return {v[0], v[1], v[2]};
}

Eigen::Isometry3d poseOf(const config::Node& node) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = vector3(node, "position");
  if (node.has("orientation")) {
    const std::vector<double> q = node.getVector("orientation", 4);
    const Eigen::Quaterniond rotation(q[0], q[1], q[2], q[3]);
    if (!(rotation.norm() > 1e-6)) node["orientation"].fail("zero quaternion");
    pose.linear() = rotation.normalized().toRotationMatrix();
  }
  return pose;
}

void addTasks(const model::Model& model, const config::Node& tasks, QpController& controller) {
  if (!tasks.isMap()) tasks.fail("expected a map of task name -> settings");
  const int nv = model.nv();
  for (const std::string& name : tasks.keys()) {
    const config::Node node = tasks[name];
    const std::string type = node.getChoice(
        "type", {"ee_pose", "ee_velocity", "posture", "joint_regularisation", "contact_force"});
    std::unique_ptr<Task> task;
    if (type == "ee_pose") {
      node.checkKeys({"type", "frame", "stiffness", "damping", "weight", "selection"});
      auto pose = std::make_unique<EndEffectorPoseTask>(name, model, frameOf(model, node, "frame"));
      const Eigen::VectorXd stiffness = scalarOrVector(node, "stiffness", 6, 100.0);
      // Default damping: critical, 2 sqrt(K).
      const Eigen::VectorXd damping = node.has("damping")
                                          ? scalarOrVector(node, "damping", 6)
                                          : Eigen::VectorXd(2.0 * stiffness.cwiseSqrt());
      pose->setGains(stiffness, damping);
      task = std::move(pose);
      task->setWeights(scalarOrVector(node, "weight", 6, 1.0));
      if (node.has("selection")) task->setSelection(toEigen(node.getVector("selection", 6)));
    } else if (type == "ee_velocity") {
      node.checkKeys({"type", "frame", "damping", "weight", "selection"});
      auto velocity =
          std::make_unique<EndEffectorVelocityTask>(name, model, frameOf(model, node, "frame"));
      velocity->setGain(scalarOrVector(node, "damping", 3, 20.0));
      task = std::move(velocity);
      task->setWeights(scalarOrVector(node, "weight", 3, 0.0));
      if (node.has("selection")) task->setSelection(toEigen(node.getVector("selection", 3)));
    } else if (type == "posture") {
      node.checkKeys({"type", "stiffness", "damping", "weight", "target"});
      auto posture = std::make_unique<PostureTask>(name, model);
      const Eigen::VectorXd stiffness = scalarOrVector(node, "stiffness", nv, 10.0);
      const Eigen::VectorXd damping = node.has("damping")
                                          ? scalarOrVector(node, "damping", nv, 0.0)
                                          : Eigen::VectorXd(2.0 * stiffness.cwiseSqrt());
      posture->setGains(stiffness, damping);
      if (node.has("target")) posture->setReference(toEigen(node.getVector("target", nv)));
      task = std::move(posture);
      task->setWeights(scalarOrVector(node, "weight", nv, 1.0));
    } else if (type == "joint_regularisation") {
      node.checkKeys({"type", "weight", "damping"});
      task = std::make_unique<JointRegularisationTask>(name, model,
                                                       node.getInRange("damping", 0, 1e6, 0.0));
      task->setWeights(scalarOrVector(node, "weight", nv, 1e-3));
    } else {  // contact_force
      node.checkKeys({"type", "contact", "weight", "target"});
      auto force =
          std::make_unique<ContactForceTask>(name, model, node.get<std::string>("contact"));
      if (node.has("target")) force->setTarget(vector3(node, "target"));
      task = std::move(force);
      task->setWeights(scalarOrVector(node, "weight", 3, 1e-3));
    }
    controller.addTask(std::move(task));
  }
}

std::vector<RobotCapsule> capsulesFrom(const model::Model& model, const config::Node& list) {
  if (!list.isSequence()) list.fail("expected a list of capsules");
  std::vector<RobotCapsule> capsules;
  for (size_t i = 0; i < list.size(); ++i) {
    const config::Node node = list[i];
    node.checkKeys({"name", "frame", "a", "b", "radius"});
    RobotCapsule capsule;
    capsule.frame = frameOf(model, node, "frame");
    capsule.name = node.get<std::string>("name", node.get<std::string>("frame"));
    capsule.a = vector3(node, "a");
    capsule.b = vector3(node, "b");
    capsule.radius = node.getInRange("radius", 0.0, 1.0);
    capsules.push_back(capsule);
  }
  return capsules;
}

std::vector<Obstacle> obstaclesFrom(const config::Node& list) {
  if (!list.isSequence()) list.fail("expected a list of obstacles");
  std::vector<Obstacle> obstacles;
  for (size_t i = 0; i < list.size(); ++i) {
    const config::Node node = list[i];
    Obstacle obstacle;
    obstacle.name = node.get<std::string>("name");
    const std::string type = node.getChoice("type", {"sphere", "capsule", "box", "half_space"});
    if (type == "sphere") {
      node.checkKeys({"name", "type", "center", "radius"});
      obstacle.kind = Obstacle::Kind::kSphere;
      obstacle.sphere = {vector3(node, "center"), node.getInRange("radius", 0.0, 100.0)};
    } else if (type == "capsule") {
      node.checkKeys({"name", "type", "a", "b", "radius"});
      obstacle.kind = Obstacle::Kind::kCapsule;
      obstacle.capsule = {vector3(node, "a"), vector3(node, "b"),
                          node.getInRange("radius", 0.0, 100.0)};
    } else if (type == "box") {
      node.checkKeys({"name", "type", "position", "orientation", "half_extents"});
      obstacle.kind = Obstacle::Kind::kBox;
      obstacle.box.pose = poseOf(node);
      obstacle.box.half_extents = vector3(node, "half_extents");
    } else {
      node.checkKeys({"name", "type", "normal", "offset"});
      obstacle.kind = Obstacle::Kind::kHalfSpace;
      obstacle.half_space.normal = vector3(node, "normal");
      if (!(obstacle.half_space.normal.norm() > 1e-9)) node["normal"].fail("zero normal");
      obstacle.half_space.normal.normalize();
      obstacle.half_space.offset = node.get<double>("offset", 0.0);
    }
    obstacles.push_back(obstacle);
  }
  return obstacles;
}

CollisionGains collisionGainsFrom(const config::Node& node) {
  CollisionGains gains;
  gains.influence = node.getInRange("influence", 1e-3, 10.0, gains.influence);
  gains.safety = node.getInRange("safety", 0.0, 10.0, gains.safety);
  gains.gain_distance = node.getInRange("gain_distance", 1e-3, 1e6, gains.gain_distance);
  gains.gain_velocity =
      node.getInRange("gain_velocity", 1e-3, 1e6, 2.0 * std::sqrt(gains.gain_distance));
  return gains;
}

// A list of [name, name] (an undefined node: none).
std::vector<std::pair<std::string, std::string>> namePairsFrom(const config::Node& list,
                                                               const std::string& expected) {
  std::vector<std::pair<std::string, std::string>> pairs;
  if (!list.isDefined()) return pairs;
  if (!list.isSequence()) list.fail("expected a list of " + expected);
  for (size_t i = 0; i < list.size(); ++i) {
    if (!list[i].isSequence() || list[i].size() != 2) list[i].fail("expected " + expected);
    pairs.emplace_back(list[i][size_t{0}].as<std::string>(), list[i][size_t{1}].as<std::string>());
  }
  return pairs;
}

void addConstraints(const model::Model& model, const config::Node& constraints,
                    QpController& controller) {
  constraints.checkKeys({"joint_position", "joint_velocity", "joint_acceleration", "torque",
                         "torque_rate", "collision", "self_collision", "contact", "com_half_plane",
                         "impact"});
  const int nv = model.nv();
  // Acceleration limits are not in the URDF; the position and velocity limits brake with them.
  Eigen::VectorXd acceleration_limits = Eigen::VectorXd::Constant(nv, 10.0);
  const config::Node acceleration = constraints["joint_acceleration"];
  if (acceleration.isDefined()) {
    acceleration.checkKeys({"limits", "scale", "enabled"});
    acceleration_limits = scalarOrVector(acceleration, "limits", nv) *
                          acceleration.getInRange("scale", 0.01, 1.0, 1.0);
  }
  auto enabled = [](const config::Node& node) { return node.get<bool>("enabled", true); };
  auto add = [&](const config::Node& node, std::unique_ptr<Constraint> constraint) {
    constraint->setEnabled(enabled(node));
    if (node.has("relaxable")) constraint->setRelaxable(node.get<bool>("relaxable"));
    controller.addConstraint(std::move(constraint));
  };
  for (const std::string& name : constraints.keys()) {
    const config::Node node = constraints[name];
    try {
      if (name == "joint_position") {
        node.checkKeys({"margin", "gain", "enabled"});
        add(node, std::make_unique<JointPositionLimit>(model, node.getInRange("margin", 0, 1, 0.05),
                                                       node.getInRange("gain", 1e-3, 1e4, 5.0),
                                                       acceleration_limits));
      } else if (name == "joint_velocity") {
        node.checkKeys({"scale", "limits", "enabled"});
        const Eigen::VectorXd limits =
            node.has("limits") ? scalarOrVector(node, "limits", nv) : model.velocityLimits();
        add(node,
            std::make_unique<JointVelocityLimit>(
                model, limits * node.getInRange("scale", 0.01, 1.0, 0.9), acceleration_limits));
      } else if (name == "joint_acceleration") {
        add(node, std::make_unique<JointAccelerationLimit>(model, acceleration_limits));
      } else if (name == "torque") {
        node.checkKeys({"scale", "enabled"});
        add(node, std::make_unique<TorqueLimit>(
                      model, model.effortLimits() * node.getInRange("scale", 0.01, 1.0, 0.95)));
      } else if (name == "torque_rate") {
        node.checkKeys({"rate", "relaxable", "enabled"});
        add(node, std::make_unique<TorqueRateLimit>(model, scalarOrVector(node, "rate", nv, 1000)));
      } else if (name == "collision") {
        node.checkKeys({"influence", "safety", "gain_distance", "gain_velocity", "capsules",
                        "obstacles", "ignore", "enabled"});
        add(node,
            std::make_unique<CollisionAvoidance>(
                model, capsulesFrom(model, node["capsules"]), obstaclesFrom(node["obstacles"]),
                collisionGainsFrom(node), namePairsFrom(node["ignore"], "[capsule, obstacle]")));
      } else if (name == "self_collision") {
        // Capsules: those of `collision` plus this section's own (e.g. the fixed base).
        node.checkKeys({"influence", "safety", "gain_distance", "gain_velocity", "capsules",
                        "pairs", "relaxable", "enabled"});
        std::vector<RobotCapsule> capsules;
        const config::Node obstacle_section = constraints["collision"];
        if (obstacle_section.isDefined() && obstacle_section.has("capsules")) {
          capsules = capsulesFrom(model, obstacle_section["capsules"]);
        }
        if (node.has("capsules")) {
          for (RobotCapsule& capsule : capsulesFrom(model, node["capsules"])) {
            capsules.push_back(std::move(capsule));
          }
        }
        if (!node.has("pairs")) node.fail("missing required key 'pairs'");
        add(node, std::make_unique<SelfCollisionAvoidance>(
                      model, std::move(capsules), collisionGainsFrom(node),
                      namePairsFrom(node["pairs"], "[capsule, capsule]")));
      } else if (name == "com_half_plane") {
        // CoM half-plane CBF (com_constraint.h), inserted within `margin`.
        node.checkKeys(
            {"normal", "offset", "safety", "margin", "gain_distance", "gain_velocity", "enabled"});
        ComHalfPlaneSettings settings;
        settings.normal = vector3(node, "normal");
        if (!(settings.normal.norm() > 1e-9)) node["normal"].fail("zero normal");
        settings.normal.normalize();
        settings.offset = node.get<double>("offset");
        settings.safety = node.getInRange("safety", 0.0, 10.0, settings.safety);
        settings.margin = node.getInRange("margin", 0.0, 10.0, settings.margin);
        settings.gain_distance = node.getInRange("gain_distance", 0.0, 1e6, settings.gain_distance);
        settings.gain_velocity =
            node.getInRange("gain_velocity", 0.0, 1e6, 2.0 * std::sqrt(settings.gain_distance));
        add(node, std::make_unique<ComHalfPlaneConstraint>(model, settings));
      } else if (name == "impact") {
        // One ImpactConstraint per expected contact (docs/impact.md).
        for (ImpactConstraintSettings& settings : impactConstraintsFromConfig(model, node)) {
          const Eigen::Vector3d object_point = settings.contact.surface_point;
          const Eigen::Vector3d object_normal = settings.contact.normal;
          auto constraint = std::make_unique<ImpactConstraint>(model, std::move(settings.contact),
                                                               std::move(settings.bounds));
          if (!settings.object.empty()) {
            constraint->attachToObject(settings.object, object_point, object_normal);
          }
          add(node, std::move(constraint));
        }
      } else if (name == "contact") {
        node.checkKeys({"contacts", "enabled"});
        std::vector<ContactPoint> points;
        const config::Node list = node["contacts"];
        if (!list.isSequence()) list.fail("expected a list of contacts");
        for (size_t i = 0; i < list.size(); ++i) {
          const config::Node entry = list[i];
          entry.checkKeys({"name", "frame", "normal", "friction", "max_normal_force"});
          ContactPoint point;
          point.name = entry.get<std::string>("name");
          point.frame = frameOf(model, entry, "frame");
          point.normal = vector3(entry, "normal");
          if (!(point.normal.norm() > 1e-9)) entry["normal"].fail("zero normal");
          point.normal.normalize();
          point.friction = entry.getInRange("friction", 1e-3, 10.0, 0.5);
          point.max_normal_force = entry.getInRange("max_normal_force", 1e-3, 1e6, 100.0);
          points.push_back(point);
        }
        controller.setContactPoints(points);
        add(node, std::make_unique<ContactConstraint>(model, points));
      }
    } catch (const std::invalid_argument& error) {
      node.fail(error.what());
    }
  }
}

}  // namespace

std::vector<ImpactConstraintSettings> impactConstraintsFromConfig(const model::Model& model,
                                                                  const config::Node& node) {
  node.checkKeys({"contacts", "joint_velocity_bounds", "torque_resilience_fraction", "enabled"});
  const int nv = model.nv();
  ImpactBounds bounds;
  bounds.joint_velocity = node.has("joint_velocity_bounds")
                              ? scalarOrVector(node, "joint_velocity_bounds", nv)
                              : model.velocityLimits();
  if (!(bounds.joint_velocity.array() > 0.0).all()) {
    node["joint_velocity_bounds"].fail("joint velocity bounds must be > 0");
  }
  // Impact-resilience torque bounds: a fraction of the effort limits (design "torque + torque
  // jump within torque (or impact-resilience) bounds"); above 1 when the hardware is known to
  // survive short impulsive loads beyond its continuous rating.
  bounds.torque =
      model.effortLimits() * node.getInRange("torque_resilience_fraction", 1e-3, 10.0, 1.0);
  const config::Node list = node["contacts"];
  if (!list.isSequence() || list.size() == 0) list.fail("expected a non-empty list of contacts");
  std::vector<ImpactConstraintSettings> result;
  for (size_t i = 0; i < list.size(); ++i) {
    const config::Node entry = list[i];
    entry.checkKeys({"name", "frame", "normal", "surface_point", "restitution", "impact_duration",
                     "zone_distance", "max_impulsive_force", "impulse_model", "prediction_horizon",
                     "offset", "approach_deceleration", "object"});
    ExpectedContact contact;
    contact.name = entry.get<std::string>("name");
    for (const ImpactConstraintSettings& other : result) {
      if (other.contact.name == contact.name) entry["name"].fail("duplicate contact name");
    }
    contact.frame = frameOf(model, entry, "frame");
    contact.normal = vector3(entry, "normal");
    if (!(contact.normal.norm() > 1e-9)) entry["normal"].fail("zero normal");
    contact.normal.normalize();
    contact.surface_point = vector3(entry, "surface_point");
    if (entry.has("offset")) contact.offset = vector3(entry, "offset");
    contact.restitution = entry.getInRange("restitution", 0.0, 1.0);
    contact.impact_duration = entry.getInRange("impact_duration", 1e-4, 1.0);
    contact.zone_distance = entry.getInRange("zone_distance", 0.0, 100.0, contact.zone_distance);
    contact.max_impulsive_force = entry.getInRange("max_impulsive_force", 1e-3, 1e9, kInfinity);
    contact.prediction_horizon = entry.getInRange("prediction_horizon", 0.0, 1.0, 0.0);
    contact.approach_deceleration = entry.getInRange("approach_deceleration", 0.0, 1e3, 0.0);
    const std::string impulse_model =
        entry.getChoice("impulse_model", {"sticking", "frictionless"}, "sticking");
    contact.impulse_model =
        impulse_model == "sticking" ? ImpulseModel::kSticking : ImpulseModel::kFrictionless;
    try {
      validateExpectedContact(model, contact);
    } catch (const std::invalid_argument& error) {
      entry.fail(error.what());
    }
    result.push_back({std::move(contact), bounds, entry.get<std::string>("object", "")});
    if (entry.has("object") && result.back().object.empty()) {
      entry["object"].fail("empty object name");
    }
  }
  return result;
}

std::unique_ptr<QpController> buildQpController(const model::Model& model, const config::Node& qp,
                                                const JointHoldGains& fallback_gains) {
  qp.checkKeys({"period_s", "force_regularisation", "warm_start", "tasks", "constraints",
                "sequencer_limits", "max_iterations", "joint_friction"});
  QpControllerOptions options;
  options.dt = qp.getInRange("period_s", 1e-5, 1.0, 0.001);
  options.force_regularisation = qp.getInRange("force_regularisation", 1e-12, 1.0, 1e-6);
  options.warm_start = qp.get<bool>("warm_start", true);
  options.solver.max_iterations = static_cast<int>(qp.getInRange("max_iterations", 0, 1e6, 0));
  options.fallback_gains = fallback_gains;
  const config::Node friction = qp["joint_friction"];
  if (friction.isDefined()) {
    friction.checkKeys({"viscous", "coulomb", "coulomb_velocity"});
    options.friction.viscous = scalarOrVector(friction, "viscous", model.nv(), 0.0);
    options.friction.coulomb = scalarOrVector(friction, "coulomb", model.nv(), 0.0);
    options.friction.coulomb_velocity = friction.getInRange("coulomb_velocity", 1e-6, 10.0, 0.01);
  }
  auto controller = std::make_unique<QpController>(model, options);
  const config::Node tasks = qp["tasks"];
  if (!tasks.isDefined()) qp.fail("missing required key 'tasks'");
  try {
    addTasks(model, tasks, *controller);
  } catch (const std::invalid_argument& error) {
    tasks.fail(error.what());
  }
  const config::Node constraints = qp["constraints"];
  if (constraints.isDefined()) addConstraints(model, constraints, *controller);
  return controller;
}

SequencerLimits sequencerLimitsFromConfig(const config::Node& qp) {
  SequencerLimits limits;
  const config::Node node = qp["sequencer_limits"];
  if (!node.isDefined()) return limits;
  node.checkKeys({"max_linear_speed", "max_angular_speed", "max_joint_speed", "min_duration",
                  "max_object_age"});
  limits.max_linear_speed = node.getInRange("max_linear_speed", 1e-3, 10, limits.max_linear_speed);
  limits.max_angular_speed =
      node.getInRange("max_angular_speed", 1e-3, 20, limits.max_angular_speed);
  limits.max_joint_speed = node.getInRange("max_joint_speed", 1e-3, 20, limits.max_joint_speed);
  limits.min_duration = node.getInRange("min_duration", 0.0, 100, limits.min_duration);
  limits.max_object_age = node.getInRange("max_object_age", 0.0, 1e6, limits.max_object_age);
  return limits;
}

}  // namespace jolt::control
