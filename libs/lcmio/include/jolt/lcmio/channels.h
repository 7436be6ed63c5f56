// Channel names from the scenario config: `channels: {LOGICAL: ACTUAL}`; a logical name that
// the config does not map is its own channel name (ROBOT_STATE -> ROBOT_STATE).
#pragma once

#include <string>

#include "jolt/config/archive.h"
#include "jolt/config/config.h"

namespace jolt::lcmio {

// The channel for `logical` in `root["channels"]`. Throws config::ConfigError if the entry is
// present but empty or not a string.
std::string channel(const config::Node& root, const std::string& logical);

// The `lcm:` section, shared by every process of a scenario.
struct LcmConfig {
  std::string url;            // "": $LCM_DEFAULT_URL, else LCM's default (resolveUrl)
  bool allow_remote = false;  // a ttl > 0 URL is intended (multi-host runs, docs/security.md)
  void Serialize(config::Archive* a) {
    a->Visit("url", &url);
    a->Visit("allow_remote", &allow_remote);
  }
};

// `root["lcm"]` read with config::load (an unknown key is an error naming it).
LcmConfig lcmConfig(const config::Node& root);

// The LCM URL from `root["lcm"]["url"]` (empty when absent), resolved with resolveUrl(), and
// `lcm.allow_remote` (default false).
std::string urlFromConfig(const config::Node& root);
bool allowRemoteFromConfig(const config::Node& root);

}  // namespace jolt::lcmio
