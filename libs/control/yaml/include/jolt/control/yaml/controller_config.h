// The YAML builder of the controller (its own target: the control core has no YAML): a
// QpController from `controller.qp`, the Sequencer from `controller.sequence`, the robot profile
// from `robot`. Schema in docs/controller.md; every error is a config::ConfigError naming the
// file, the key path and the value.
//
// Tasks and constraints are looked up by their `type:` in the kind registry
// (jolt/control/kind.h) and read with the one generic loader of typed configs
// (jolt/config/yaml_archive.h); this file knows no kind, except two robot-wide facts: the joint
// acceleration limits (kind joint_acceleration) are what the position and velocity limits brake
// with, and without a robot profile the capsules of the kind collision are the robot's link
// capsules (self_collision uses them too).
//
//   controller.qp.tasks.<name>:        {type: <task kind>, ...its keys}
//   controller.qp.constraints.<name>:  {type: <constraint kind> (default: <name>), enabled,
//                                       relaxable, ...its keys}
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/sequencer.h"
#include "jolt/model/robot_profile.h"
#include "jolt/scene/scene.h"

namespace jolt::control {

// `root.robot` (a robot profile; `robot: <name>` is resolved by config::loadFile), or an empty
// profile when the scenario names none. Per-joint sizes are checked against a model later
// (RobotProfile::validate).
model::RobotProfile robotProfileFromConfig(const config::Node& root);

// The robot of a scenario: its profile (`robot`), its model from `controller.robot_urdf`, else
// the profile's urdf (an asset path: config::resolveAssetPath), the profile validated against
// the model. ConfigError naming the key.
struct ScenarioRobot {
  model::RobotProfile profile;
  std::unique_ptr<model::Model> model;
  std::string urdf;  // resolved path
};
ScenarioRobot scenarioRobotFromConfig(const config::Node& root);

// `robot` defaults the kinds that read robot data (capsules, self-collision pairs, acceleration
// and torque-rate limits); it is validated against `model` here. `scene` (the scenario's
// declaration, may be null) defaults the kinds that read scene data (the obstacles).
std::unique_ptr<QpController> buildQpController(const model::Model& model,
                                                const config::Node& qp_section,
                                                const JointHoldGains& fallback_gains,
                                                const model::RobotProfile& robot = {},
                                                const scene::Scene* scene = nullptr);

// `controller.qp.constraints.impact` (schema in docs/impact.md): every contact with the joint
// velocity bounds (default: the URDF velocity limits) and the impact-resilience torque bounds.
std::vector<ImpactConstraintSettings> impactConstraintsFromConfig(const model::Model& model,
                                                                  const config::Node& impact);

// `controller.qp.sequencer_limits` (optional) for the derived trajectory durations.
SequencerLimits sequencerLimitsFromConfig(const config::Node& qp_section);

// `controller.sequence` (a list of phases; docs/controller.md): each task setting is checked by
// the task's kind (Task::makeGoal) and its errors name the key.
Sequencer sequencerFromConfig(const config::Node& sequence, const QpController& controller,
                              SequencerLimits limits = {});

// The node at `field` below `node` ("target", "ik.task", "capsules[2].frame").
config::Node nodeAtField(const config::Node& node, const std::string& field);

}  // namespace jolt::control
