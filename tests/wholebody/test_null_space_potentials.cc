// NullSpacePotentials (jolt/wholebody/null_space_potentials.h, seed 003 section 2.2.4) on the
// mobile YuMi with its profile's capsule pairs: the safety torque is minus the gradient of its
// potential (central differences of V_s), it leaves the hands alone (static: J tau = 0, dynamic:
// J M^-1 tau = 0), the performance torque leaves the safety level alone and climbs the
// manipulability, and config errors name the key.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>
#include <string>
#include <vector>

#include "jolt/model/model.h"
#include "jolt/test_assets/mobile_yumi.h"
#include "jolt/wholebody/null_space_potentials.h"

namespace jolt::wholebody {
namespace {

const std::string kAssets = std::string(JOLT_BINARY_DIR) + "/assets/";
constexpr int kNumBase = 3;
constexpr int kSamples = 20;
constexpr double kStep = 1e-6;  // [rad] central differences

class Potentials : public ::testing::Test {
 protected:
  Potentials() : model_(model::Model::fromUrdfFile(kAssets + "mobile_yumi.urdf")) {
    for (int j = kNumBase; j < model_.nv(); ++j) upper_.push_back(j);
    config_.main_frames = {"yumi_contact_r", "yumi_contact_l"};
    config_.joint_limits.gain = 20.0;
    config_.joint_limits.margin = 0.3;
    config_.collision.gain = 400.0;
    config_.collision.margin = 0.08;
    config_.manipulability.gain = 5.0;
    config_.manipulability.frame = "yumi_contact_r";
  }

  // A state in the joint range, within 0.3 rad of a limit on some joints (the joint-limit
  // potential active) and sometimes with two capsules within 8 cm.
  Eigen::VectorXd randomState(std::mt19937_64& rng) const {
    const Eigen::VectorXd low = model_.lowerPositionLimits(), high = model_.upperPositionLimits();
    Eigen::VectorXd q = Eigen::VectorXd::Zero(model_.nq());
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int j = kNumBase; j < model_.nq(); ++j) {
      const double span = high[j] - low[j];
      q[j] = low[j] + (0.02 + 0.96 * unit(rng)) * span;
    }
    return q;
  }

  model::Model model_;
  std::vector<int> upper_;
  NullSpacePotentialsConfig config_;
};

TEST_F(Potentials, TheSafetyTorqueIsMinusTheGradientOfItsPotential) {
  NullSpacePotentials potentials(model_, upper_, config_, &test_assets::mobileYumiProfile());
  std::mt19937_64 rng(11);
  int with_collision = 0, checked = 0;
  for (int sample = 0; checked < kSamples && sample < 2000; ++sample) {
    const Eigen::VectorXd q = randomState(rng), qd = Eigen::VectorXd::Zero(model_.nv());
    potentials.compute(q, qd);
    if (!potentials.safetyActive()) continue;
    const Eigen::VectorXd tau = potentials.safetyTorque();
    // Which part is active: the collision part when tau differs from the joint-limit part alone.
    NullSpacePotentialsConfig limits_only = config_;
    limits_only.collision.gain = 0.0;
    NullSpacePotentials joint_limits(model_, upper_, limits_only,
                                     &test_assets::mobileYumiProfile());
    joint_limits.compute(q, qd);
    with_collision += (tau - joint_limits.safetyTorque()).norm() > 1e-9;
    ++checked;
    for (int j : upper_) {
      Eigen::VectorXd plus = q, minus = q;
      plus[j] += kStep;
      minus[j] -= kStep;
      potentials.compute(plus, qd);
      const double v_plus = potentials.safetyPotential();
      potentials.compute(minus, qd);
      const double v_minus = potentials.safetyPotential();
      EXPECT_NEAR(tau[j], -(v_plus - v_minus) / (2.0 * kStep), 1e-4 * (1.0 + std::abs(tau[j])))
          << "sample " << sample << " joint " << j;
    }
  }
  EXPECT_EQ(checked, kSamples);
  EXPECT_GE(with_collision, 3) << "the collision potential must be active in some samples";
}

TEST_F(Potentials, TheJointLimitTorquePushesOffTheLimitWithinTheMarginOnly) {
  config_.collision.gain = 0.0;
  config_.manipulability.gain = 0.0;
  NullSpacePotentials potentials(model_, upper_, config_, &test_assets::mobileYumiProfile());
  const Eigen::VectorXd low = model_.lowerPositionLimits(), high = model_.upperPositionLimits();
  Eigen::VectorXd q = 0.5 * (low + high);
  for (int j = 0; j < kNumBase; ++j) q[j] = 0.0;
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(model_.nv());
  potentials.compute(q, qd);
  EXPECT_FALSE(potentials.safetyActive()) << "mid-range: no potential";
  EXPECT_EQ(potentials.torque().norm(), 0.0);
  constexpr int kJoint = 8;        // yumi_joint_4_l
  constexpr double kInside = 0.1;  // [rad] inside the 0.3 rad margin
  q[kJoint] = high[kJoint] - (config_.joint_limits.margin - kInside);
  potentials.compute(q, qd);
  ASSERT_TRUE(potentials.safetyActive());
  EXPECT_NEAR(potentials.safetyTorque()[kJoint], -config_.joint_limits.gain * kInside, 1e-12);
  EXPECT_EQ(potentials.safetyTorque().norm(), std::abs(potentials.safetyTorque()[kJoint]));
  q[kJoint] = low[kJoint] + (config_.joint_limits.margin - kInside);
  potentials.compute(q, qd);
  EXPECT_NEAR(potentials.safetyTorque()[kJoint], config_.joint_limits.gain * kInside, 1e-12);
}

// tau_ns = N_2 tau_safety + N_3 tau_performance: no hand task force (static, J tau = 0) or no hand
// acceleration (dynamic, J M^-1 tau = 0); the performance part adds no acceleration along the
// safety potential's gradient (dynamic), and, as M^-1 N is positive semi-definite, it never
// accelerates w downwards.
TEST_F(Potentials, ProjectedTorquesLeaveTheHandsAndTheSafetyLevelAlone) {
  for (const NullSpaceMetric metric : {NullSpaceMetric::kStatic, NullSpaceMetric::kDynamic}) {
    config_.metric = metric;
    NullSpacePotentials potentials(model_, upper_, config_, &test_assets::mobileYumiProfile());
    std::mt19937_64 rng(5);
    int active = 0;
    for (int sample = 0; sample < kSamples; ++sample) {
      const Eigen::VectorXd q = randomState(rng), qd = Eigen::VectorXd::Zero(model_.nv());
      const Eigen::VectorXd tau = potentials.compute(q, qd);
      const int m = static_cast<int>(upper_.size());
      Eigen::VectorXd tau_upper(m), safety(m), performance(m);
      for (int i = 0; i < m; ++i) {
        tau_upper[i] = tau[upper_[i]];
        safety[i] = potentials.safetyTorque()[upper_[i]];
        performance[i] = potentials.performanceTorque()[upper_[i]];
      }
      Eigen::MatrixXd M(m, m);
      for (int r = 0; r < m; ++r) {
        for (int c = 0; c < m; ++c) M(r, c) = potentials.data().mass_matrix(upper_[r], upper_[c]);
      }
      const Eigen::LLT<Eigen::MatrixXd> llt(M);
      const Eigen::MatrixXd& J = potentials.mainJacobian();
      const double scale = 1.0 + tau_upper.norm();
      if (metric == NullSpaceMetric::kStatic) {
        EXPECT_LT((J * tau_upper).norm(), 1e-9 * scale) << "sample " << sample;
      } else {
        EXPECT_LT((J * llt.solve(tau_upper)).norm(), 1e-9 * scale) << "sample " << sample;
        const NullSpaceHierarchy& hierarchy = potentials.hierarchy();
        const Eigen::VectorXd projected_performance =
            hierarchy.projector(hierarchy.numTasks() - 1) * performance;
        if (potentials.safetyActive()) {
          ++active;
          EXPECT_LT(std::abs(safety.dot(llt.solve(projected_performance))),
                    1e-9 * (1.0 + safety.norm() * projected_performance.norm()))
              << "sample " << sample;
        }
        EXPECT_GE(performance.dot(llt.solve(projected_performance)), -1e-12) << "sample " << sample;
      }
      EXPECT_GT(potentials.manipulability(), 0.0);
    }
    if (metric == NullSpaceMetric::kDynamic) {
      EXPECT_GE(active, kSamples / 2);
    }
  }
}

TEST_F(Potentials, ConfigErrorsNameTheKey) {
  auto expect = [&](NullSpacePotentialsConfig config, const model::RobotProfile* robot,
                    const std::string& expected) {
    try {
      NullSpacePotentials potentials(model_, upper_, config, robot);
      ADD_FAILURE() << "accepted; expected: " << expected;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  };
  NullSpacePotentialsConfig bad = config_;
  bad.main_frames = {"yumi_contact_r", "no_such_frame"};
  expect(bad, &test_assets::mobileYumiProfile(),
         "null_space.main_frames[1]: no frame named 'no_such_frame'");
  bad = config_;
  bad.manipulability.frame = "nowhere";
  expect(bad, &test_assets::mobileYumiProfile(), "null_space.manipulability.frame");
  expect(config_, nullptr, "null_space.collision: the robot profile has no capsules");
  bad = config_;
  bad.manipulability.joints = {"yumi_joint_1_r", "no_joint"};
  expect(bad, &test_assets::mobileYumiProfile(), "null_space.manipulability.joints[1]");
}

}  // namespace
}  // namespace jolt::wholebody
