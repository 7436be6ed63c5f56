// Shared test fixture: the mobile YuMi's robot profile (configs/robots/mobile_yumi.yaml), as a
// scenario saying `robot: mobile_yumi` gets it, and its collision-free start posture (home_q,
// the model's joint order: base x, y, yaw, torso, left arm, right arm in chain order
// 1 2 7 3 4 5 6).
#pragma once

#include <Eigen/Core>

#include "jolt/config/config.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/robot_profile.h"

namespace jolt::test_assets {

inline const model::RobotProfile& mobileYumiProfile() {
  static const model::RobotProfile profile = control::robotProfileFromConfig(
      config::loadString("robot: mobile_yumi\n", "mobile_yumi_profile"));
  return profile;
}

inline Eigen::VectorXd mobileYumiHome() { return *mobileYumiProfile().home_q; }

}  // namespace jolt::test_assets
