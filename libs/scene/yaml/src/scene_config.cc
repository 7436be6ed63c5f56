#include "jolt/scene/scene_config.h"

#include <stdexcept>

#include "jolt/config/yaml_archive.h"

namespace jolt::scene {

std::optional<Scene> sceneFromConfig(const config::Node& root) {
  const config::Node node = root["scene"];
  if (!node.isDefined()) return std::nullopt;
  Scene scene = config::load<Scene>(node);
  try {
    validate(scene);
  } catch (const std::invalid_argument& error) {
    throw config::ConfigError(node.source() + ": " + error.what());
  }
  return scene;
}

}  // namespace jolt::scene
