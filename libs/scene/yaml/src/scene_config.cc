#include "jolt/scene/scene_config.h"

#include <stdexcept>

#include "jolt/config/yaml_archive.h"

namespace jolt::scene {
namespace {

constexpr const char* kSceneKey = "scene";
constexpr const char* kRobotKey = "robot";

// The former place of the robot (a scene's `robot:`) gets an error that says where it went: a
// second declaration could silently differ from the profile the controller models.
void rejectSceneRobot(const config::Node& node) {
  if (!node.has(kRobotKey)) return;
  node[kRobotKey].fail(
      "the robot is declared once, by the scenario's robot profile (`robot: <name>` -> "
      "configs/robots/<name>.yaml, its `" +
      std::string(kRobotProfileKey) + ":` section); remove it from the scene");
}

Scene loadAround(const config::Node& node, const config::Node& profile) {
  rejectSceneRobot(node);
  Scene scene = config::load<Scene>(node);
  scene.robot = robotFromProfile(profile);
  try {
    validate(scene);
  } catch (const std::invalid_argument& error) {
    throw config::ConfigError(node.source() + ": " + error.what());
  }
  return scene;
}

}  // namespace

Robot robotFromProfile(const config::Node& profile) {
  if (!profile.isMap()) {
    profile.fail(
        "a scene needs the scenario's robot profile (`robot: <name>`, "
        "configs/robots/<name>.yaml)");
  }
  const config::Node section = profile[kRobotProfileKey];
  if (!section.isDefined()) {
    profile.fail("missing required key '" + std::string(kRobotProfileKey) +
                 "' (the robot's MJCF and excluded contacts, read by the scene)");
  }
  return config::load<Robot>(section);
}

std::optional<Scene> sceneFromConfig(const config::Node& root) {
  const config::Node node = root[kSceneKey];
  if (!node.isDefined()) return std::nullopt;
  return loadAround(node, root[kRobotKey]);
}

Scene sceneFromFragment(const config::Node& fragment, const config::Node& profile) {
  return loadAround(fragment, profile);
}

}  // namespace jolt::scene
