// Shared test fixture: the Panda's robot profile (configs/robots/panda.yaml), as a scenario
// saying `robot: panda` gets it. For tests that build controllers from scenario sections.
#pragma once

#include "jolt/config/config.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/robot_profile.h"

namespace jolt::test_assets {

inline const model::RobotProfile& pandaProfile() {
  static const model::RobotProfile profile =
      control::robotProfileFromConfig(config::loadString("robot: panda\n", "panda_profile"));
  return profile;
}

}  // namespace jolt::test_assets
