// The scene declaration from a scenario config (jolt/scene/scene.h): the top-level `scene:`
// section, read with the one generic loader of typed configs.
#pragma once

#include <optional>

#include "jolt/config/config.h"
#include "jolt/scene/scene.h"

namespace jolt::scene {

// `root.scene`, or nullopt when the scenario declares none (it then names an MJCF file in
// `sim.scene` and its obstacles in full). config::ConfigError naming the file, the key path and
// the value on a bad entry.
std::optional<Scene> sceneFromConfig(const config::Node& root);

}  // namespace jolt::scene
