// The scene declaration from a scenario config (jolt/scene/scene.h): the top-level `scene:`
// section, read with the one generic loader of typed configs, around the robot the scenario's
// robot profile declares (`robot: panda` -> configs/robots/panda.yaml, its `mujoco:` section).
// The robot is declared once: a `scene.robot` key is an error that says where it belongs.
#pragma once

#include <optional>

#include "jolt/config/config.h"
#include "jolt/scene/scene.h"

namespace jolt::scene {

// `root.scene` with scene.robot from `root.robot`, or nullopt when the scenario declares no
// scene (it then names an MJCF file in `sim.scene` and its obstacles in full). ConfigError
// naming the file, the key path and the value on a bad entry, on a `scene.robot` key and on a
// scene without a robot profile.
std::optional<Scene> sceneFromConfig(const config::Node& root);

// A scene fragment (configs/scenes/*.yaml: the declaration at the top level) around the robot
// of `profile` (a robot profile node: `robot:` of a config). jolt-scene and the tests.
Scene sceneFromFragment(const config::Node& fragment, const config::Node& profile);

// The simulator's robot from a robot profile node (its `mujoco:` section).
Robot robotFromProfile(const config::Node& profile);

}  // namespace jolt::scene
