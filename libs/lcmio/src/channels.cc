#include "jolt/lcmio/channels.h"

#include "jolt/config/yaml_archive.h"
#include "jolt/lcmio/bus.h"

namespace jolt::lcmio {

std::string channel(const config::Node& root, const std::string& logical) {
  const config::Node channels = root["channels"];
  if (!channels.isDefined() || !channels.has(logical)) return logical;
  const std::string name = channels.get<std::string>(logical);
  if (name.empty()) channels.fail("channel '" + logical + "' is mapped to an empty name");
  return name;
}

LcmConfig lcmConfig(const config::Node& root) { return config::load<LcmConfig>(root["lcm"]); }

bool allowRemoteFromConfig(const config::Node& root) { return lcmConfig(root).allow_remote; }

std::string urlFromConfig(const config::Node& root) {
  const LcmConfig lcm = lcmConfig(root);
  try {
    return resolveUrl(lcm.url, lcm.allow_remote);
  } catch (const std::invalid_argument& error) {
    root["lcm"]["url"].fail(error.what());
  }
}

}  // namespace jolt::lcmio
