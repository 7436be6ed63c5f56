// GroupImpactDetector (jolt/control/group_impact_detector.h): latching per-group detection on a
// residual; the MuJoCo check (each arm of the dual Panda detected at its own pad's impact) is
// test_impact_sim GroupImpactDetectorSim.
#include "jolt/control/group_impact_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace jolt::control {
namespace {

constexpr int kJoints = 6;

std::vector<ImpactGroup> twoArms() { return {{"left", {0, 1, 2}, 1.0}, {"right", {3, 4, 5}, 2.0}}; }

TEST(GroupImpactDetector, EachGroupLatchesOnItsOwnJointsAndThreshold) {
  GroupImpactDetector detector(twoArms(), kJoints);
  Eigen::VectorXd residual = Eigen::VectorXd::Zero(kJoints);
  residual << 0.6, 0.6, 0.6, 1.5, 0.0, 0.0;  // left ||r|| 1.04 > 1; right 1.5 < 2
  detector.update(0.1, residual);
  EXPECT_TRUE(detector.detected()[0]);
  EXPECT_FALSE(detector.detected()[1]);
  EXPECT_DOUBLE_EQ(detector.detectionTime(0), 0.1);
  EXPECT_TRUE(std::isnan(detector.detectionTime(1)));
  EXPECT_NEAR(detector.residualNorm(0), std::sqrt(3 * 0.36), 1e-12);
  residual.setZero();  // the residual decays: the detection stays
  residual[4] = 2.5;
  detector.update(0.2, residual);
  EXPECT_TRUE(detector.detected()[0]);
  EXPECT_TRUE(detector.detected()[1]);
  EXPECT_DOUBLE_EQ(detector.detectionTime(0), 0.1);
  EXPECT_DOUBLE_EQ(detector.detectionTime(1), 0.2);
  detector.reset();
  EXPECT_TRUE(detector.detected().none());
  EXPECT_TRUE(std::isnan(detector.detectionTime(0)));
}

TEST(GroupImpactDetector, BadGroupsNameTheGroup) {
  auto message = [](std::vector<ImpactGroup> groups) -> std::string {
    try {
      GroupImpactDetector detector(std::move(groups), kJoints);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  std::vector<ImpactGroup> groups = twoArms();
  groups[1].joints.push_back(2);  // joint 2 in both
  EXPECT_NE(message(groups).find("'left'"), std::string::npos) << message(groups);
  groups = twoArms();
  groups[0].joints.push_back(kJoints);
  EXPECT_NE(message(groups).find("joint index 6"), std::string::npos) << message(groups);
  groups = twoArms();
  groups[1].threshold = 0.0;
  EXPECT_NE(message(groups).find("'right'"), std::string::npos) << message(groups);
  EXPECT_NE(message({}).find("0 groups"), std::string::npos);
  GroupImpactDetector detector(twoArms(), kJoints);
  EXPECT_THROW(detector.update(0.0, Eigen::VectorXd::Zero(kJoints + 1)), std::invalid_argument);
}

}  // namespace
}  // namespace jolt::control
