#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "jolt/collision/distance.h"

namespace jolt::collision {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Distance, CapsuleToSphereClosedForm) {
  const Capsule capsule{{0, 0, 0}, {1, 0, 0}, 0.1};
  const Sphere sphere{{0.5, 0.5, 0}, 0.2};
  const DistanceResult result = distance(capsule, sphere, kInf);
  EXPECT_TRUE(result.within_influence);
  EXPECT_NEAR(result.distance, 0.5 - 0.1 - 0.2, 1e-12);
  EXPECT_TRUE(result.normal.isApprox(Eigen::Vector3d(0, -1, 0)));  // obstacle -> robot
  EXPECT_TRUE(result.robot_point.isApprox(Eigen::Vector3d(0.5, 0.1, 0)));
  EXPECT_TRUE(result.obstacle_point.isApprox(Eigen::Vector3d(0.5, 0.3, 0)));
  // Beyond the end: the closest point is the end cap.
  const DistanceResult end = distance(capsule, Sphere{{2, 0, 0}, 0.2}, kInf);
  EXPECT_NEAR(end.distance, 1.0 - 0.3, 1e-12);
  // Outside the influence distance the pair is dropped.
  EXPECT_FALSE(distance(capsule, sphere, 0.1).within_influence);
  // Penetration gives a negative distance.
  EXPECT_NEAR(distance(capsule, Sphere{{0.5, 0.25, 0}, 0.2}, kInf).distance, -0.05, 1e-12);
}

TEST(Distance, CapsuleToCapsuleCrossingAndParallel) {
  const Capsule robot{{0, 0, 0}, {1, 0, 0}, 0.05};
  const Capsule crossing{{0.3, -1, 0.5}, {0.3, 1, 0.5}, 0.05};
  const DistanceResult result = distance(robot, crossing, kInf);
  EXPECT_NEAR(result.distance, 0.4, 1e-12);
  EXPECT_TRUE(result.normal.isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(result.robot_point.isApprox(Eigen::Vector3d(0.3, 0, 0.05)));
  const Capsule parallel{{0.5, 0.3, 0}, {2, 0.3, 0}, 0.05};
  EXPECT_NEAR(distance(robot, parallel, kInf).distance, 0.2, 1e-12);
}

TEST(Distance, CapsuleToHalfSpace) {
  const HalfSpace table{{0, 0, 1}, 0.0};
  const Capsule tilted{{0, 0, 0.3}, {0.2, 0, 0.1}, 0.05};
  const DistanceResult result = distance(tilted, table, kInf);
  EXPECT_NEAR(result.distance, 0.05, 1e-12);
  EXPECT_TRUE(result.robot_point.isApprox(Eigen::Vector3d(0.2, 0, 0.05)));
  EXPECT_TRUE(result.obstacle_point.isApprox(Eigen::Vector3d(0.2, 0, 0.0)));
  EXPECT_FALSE(distance(tilted, table, 0.01).within_influence);
}

// libccd on the inflated capsule must agree with the exact box distance wherever the pair is
// inside the influence distance, and drop it outside.
TEST(Distance, CapsuleToBoxMatchesTheExactDistance) {
  Box box;
  box.pose.translation() << 0.75, 0.35, 0.25;
  box.half_extents << 0.02, 0.25, 0.25;
  const double influence = 0.2;
  // Face region: a vertical capsule in front of the x = 0.73 face.
  const Capsule front{{0.6, 0.3, 0.1}, {0.6, 0.3, 0.3}, 0.05};
  DistanceResult result = distance(front, box, influence);
  ASSERT_TRUE(result.within_influence);
  EXPECT_NEAR(result.distance, 0.73 - 0.6 - 0.05, 1e-5);
  EXPECT_NEAR(result.normal.x(), -1.0, 1e-4);
  EXPECT_NEAR(result.robot_point.x(), 0.65, 1e-5);
  // Edge region: closest feature is the box edge at (0.73, 0.1, z).
  const Capsule edge{{0.65, 0.0, 0.2}, {0.65, 0.0, 0.3}, 0.03};
  result = distance(edge, box, influence);
  ASSERT_TRUE(result.within_influence);
  EXPECT_NEAR(result.distance, std::hypot(0.08, 0.1) - 0.03, 1e-4);
  // Penetration: the capsule axis 1 cm inside the face.
  const Capsule inside{{0.74, 0.3, 0.2}, {0.74, 0.3, 0.25}, 0.05};
  result = distance(inside, box, influence);
  ASSERT_TRUE(result.within_influence);
  EXPECT_LT(result.distance, -0.05);
  // Far away: beyond the influence distance.
  EXPECT_FALSE(distance(Capsule{{0, 0, 0}, {0, 0, 0.1}, 0.05}, box, influence).within_influence);
}

TEST(Distance, CapsuleToBoxRandomisedAgainstSampling) {
  std::mt19937 generator(7);
  std::uniform_real_distribution<double> coordinate(-0.4, 0.4);
  Box box;
  box.pose = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized());
  box.half_extents << 0.1, 0.05, 0.15;
  // Exact box-point distance, for sampling the segment.
  auto pointDistance = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d local = box.pose.inverse() * p;
    const Eigen::Vector3d outside = (local.cwiseAbs() - box.half_extents).cwiseMax(0.0);
    return outside.norm();
  };
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Capsule capsule{{coordinate(generator), coordinate(generator), coordinate(generator)},
                          {coordinate(generator), coordinate(generator), coordinate(generator)},
                          0.02};
    double exact = kInf;
    bool penetrating = false;
    for (int i = 0; i <= 2000; ++i) {
      const Eigen::Vector3d p = capsule.a + (i / 2000.0) * (capsule.b - capsule.a);
      const double d = pointDistance(p);
      if (d == 0.0) penetrating = true;
      exact = std::min(exact, d - capsule.radius);
    }
    if (penetrating) continue;
    const DistanceResult result = distance(capsule, box, 0.3);
    if (exact > 0.3) {
      EXPECT_FALSE(result.within_influence) << trial;
      continue;
    }
    if (!result.within_influence) {
      ADD_FAILURE() << "trial " << trial << ": exact " << exact << " reported beyond influence";
      continue;
    }
    EXPECT_NEAR(result.distance, exact, 2e-4) << trial;
    // The witness points are consistent with the distance and the normal.
    EXPECT_NEAR((result.robot_point - result.obstacle_point).dot(result.normal), result.distance,
                1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(Distance, ValidationNamesTheShape) {
  try {
    validate(Sphere{{0, 0, std::nan("")}, 0.1}, "obstacle 'ball'");
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("obstacle 'ball': center is not finite"),
              std::string::npos)
        << error.what();
  }
  EXPECT_THROW(validate(Capsule{{0, 0, 0}, {1, 0, 0}, -0.1}, "capsule"), std::invalid_argument);
  Box flat;
  flat.half_extents << 0.1, 0, 0.1;
  EXPECT_THROW(validate(flat, "box"), std::invalid_argument);
  EXPECT_THROW(validate(HalfSpace{{0, 0, 2}, 0}, "table"), std::invalid_argument);
  EXPECT_THROW(distance(Capsule{}, Box{}, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace jolt::collision
