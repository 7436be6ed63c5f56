#include "jolt/lcmio/channels.h"

#include "jolt/lcmio/bus.h"

namespace jolt::lcmio {

std::string channel(const config::Node& root, const std::string& logical) {
  const config::Node channels = root["channels"];
  if (!channels.isDefined() || !channels.has(logical)) return logical;
  const std::string name = channels.get<std::string>(logical);
  if (name.empty()) channels.fail("channel '" + logical + "' is mapped to an empty name");
  return name;
}

bool allowRemoteFromConfig(const config::Node& root) {
  const config::Node lcm = root["lcm"];
  return lcm.isDefined() ? lcm.get<bool>("allow_remote", false) : false;
}

std::string urlFromConfig(const config::Node& root) {
  const config::Node lcm = root["lcm"];
  const std::string configured = lcm.isDefined() ? lcm.get<std::string>("url", "") : "";
  try {
    return resolveUrl(configured, allowRemoteFromConfig(root));
  } catch (const std::invalid_argument& error) {
    lcm.fail(error.what());
  }
}

}  // namespace jolt::lcmio
