// Shared fixtures of the control library tests (tests/control): rotations, the Panda evaluated
// at a moving state, and the cut-down strike controller of configs/vision_strike.yaml.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "jolt/config/config.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/sequencer.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/scene/scene_config.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control::test_fixtures {

// The scene of a scenario file (its `scene:` declaration: the obstacles the `collision`
// constraint takes by name), kept for the test binary's life; null when it declares none.
inline const scene::Scene* sceneOf(const std::string& config_file) {
  static std::map<std::string, std::optional<scene::Scene>> scenes;
  auto it = scenes.find(config_file);
  if (it == scenes.end()) {
    it = scenes.emplace(config_file, scene::sceneFromConfig(config::loadFile(config_file))).first;
  }
  return it->second ? &*it->second : nullptr;
}

// configs/panda_reach.yaml's scene.
inline const scene::Scene* reachScene() {
  return sceneOf(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml");
}

using test_assets::panda;
using test_assets::readyPosture;

inline Eigen::Matrix3d rotationZ(double degrees) {
  return Eigen::AngleAxisd(degrees * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// A rotation with every axis non-trivial, so that a transpose or a half mix-up shows.
inline Eigen::Matrix3d tiltedRotation() {
  return rotationZ(30.0) *
         Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

inline int contactFrame() { return panda().frameId("panda_contact"); }

// The model evaluated at a moving state, and a context for direct task / constraint updates.
struct Evaluated {
  model::Data data{panda()};
  ControlContext context;
  Evaluated(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    model::update(panda(), data, q, qd);
    context.model = &panda();
    context.data = &data;
    context.dt = 0.001;
    context.contact_torque_map.resize(panda().nv(), 0);
  }
  Evaluated(const Evaluated&) = delete;
  Evaluated& operator=(const Evaluated&) = delete;
};

inline Eigen::VectorXd movingQ() {
  Eigen::VectorXd q = readyPosture();
  q += (Eigen::VectorXd(7) << 0.1, 0.05, -0.1, 0.1, 0.2, -0.1, 0.3).finished();
  return q;
}

inline Eigen::VectorXd movingQd() {
  return (Eigen::VectorXd(7) << 0.1, -0.2, 0.15, 0.3, -0.1, 0.2, 0.05).finished();
}

// The strike controller of configs/vision_strike.yaml, cut down: an ee_hold with a free x row,
// a velocity task, and an impact contact attached to the box's -x face.
inline const char* const kStrikeQp = R"(
qp:
  period_s: 0.001
  tasks:
    ee_pose:
      type: ee_pose
      frame: panda_contact
      stiffness: [900, 900, 900, 2500, 2500, 2500]
      weight: 0
    ee_hold:
      type: ee_pose
      frame: panda_contact
      stiffness: [900, 900, 900, 2500, 2500, 2500]
      selection: [0, 1, 1, 1, 1, 1]
      weight: 0
    ee_velocity: {type: ee_velocity, frame: panda_contact, damping: 30, weight: 0}
    posture:
      type: posture
      stiffness: 10
      weight: 1
      target: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
    regularisation: {type: joint_regularisation, weight: 0.001, damping: 1.0}
  constraints:
    joint_acceleration: {limits: [15, 7.5, 10, 12.5, 15, 20, 20]}
    joint_position: {margin: 0.05, gain: 3}
    joint_velocity: {scale: 0.9}
    torque: {scale: 0.95}
    impact:
      contacts:
        - name: box_face
          frame: panda_contact
          object: box
          normal: [-2, 0, 0]
          surface_point: [-0.06, 0, 0]
          restitution: 0.2
          impact_duration: 0.007
          max_impulsive_force: 2000
)";

inline JointHoldGains strikeHoldGains() {
  return {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Constant(7, 10.0)};
}

inline std::unique_ptr<QpController> strikeController() {
  static const config::Node root = config::loadString(kStrikeQp, "strike.yaml");
  return buildQpController(panda(), root["qp"], strikeHoldGains());
}

inline Sequencer sequenceFrom(const std::string& yaml, const QpController& controller) {
  return sequencerFromConfig(config::loadString(yaml, "sequence.yaml"), controller);
}

inline Eigen::Isometry3d boxPose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = position;
  return pose;
}

}  // namespace jolt::control::test_fixtures
