// Channel names from the scenario config: `channels: {LOGICAL: ACTUAL}`; a logical name that
// the config does not map is its own channel name (ROBOT_STATE -> ROBOT_STATE).
#pragma once

#include <string>

#include "jolt/config/config.h"

namespace jolt::lcmio {

// The channel for `logical` in `root["channels"]`. Throws config::ConfigError if the entry is
// present but empty or not a string.
std::string channel(const config::Node& root, const std::string& logical);

// The LCM URL from `root["lcm"]["url"]` (empty when absent), resolved with resolveUrl(), and
// `lcm.allow_remote` (default false).
std::string urlFromConfig(const config::Node& root);
bool allowRemoteFromConfig(const config::Node& root);

}  // namespace jolt::lcmio
