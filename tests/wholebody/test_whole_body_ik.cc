// The whole-body IK (jolt/wholebody/whole_body_ik.h) with the controller's own kinds on the
// mobile YuMi: strict priority between the hands and the posture, a conflicting lower task
// giving way, the joint limits holding at every level, and the base carrying both hands to
// targets beyond the arms' reach (seed 003 section 2.2.1; issue 16 "Reach beyond the arms").
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/joint_position_limit.h"
#include "jolt/control/kinds/joint_velocity_limit.h"
#include "jolt/control/kinds/posture_task.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/test_assets/mobile_yumi.h"
#include "jolt/wholebody/whole_body_ik.h"

namespace jolt::wholebody {
namespace {

const std::string kAssets = std::string(JOLT_BINARY_DIR) + "/assets/";
constexpr double kDt = 1e-3;
constexpr double kPriorityTolerance = 1e-9;
constexpr double kIkAcceleration = 20.0;  // [rad/s^2] the reference's braking limit

class WholeBodyIkTest : public ::testing::Test {
 protected:
  WholeBodyIkTest()
      : model_(model::Model::fromUrdfFile(kAssets + "mobile_yumi.urdf")), n_(model_.nv()) {
    right_ = std::make_unique<control::EndEffectorPoseTask>("right_hand", model_,
                                                            model_.frameId("yumi_contact_r"));
    left_ = std::make_unique<control::EndEffectorPoseTask>("left_hand", model_,
                                                           model_.frameId("yumi_contact_l"));
    posture_ = std::make_unique<control::PostureTask>("posture", model_);
    const Eigen::VectorXd deceleration = Eigen::VectorXd::Constant(n_, kIkAcceleration);
    position_limits_ = std::make_unique<control::JointPositionLimit>(model_, /*margin=*/0.05,
                                                                     /*gain=*/5.0, deceleration);
    velocity_limits_ = std::make_unique<control::JointVelocityLimit>(
        model_, model_.velocityLimits(), deceleration);
    start_ = test_assets::mobileYumiHome();
    posture_->setReference(start_);
    posture_->setGains(Eigen::VectorXd::Constant(n_, 25.0), Eigen::VectorXd::Constant(n_, 10.0));
  }

  // Level 0: the hands; level 1: the posture (the limits are bounds: hard at every level).
  std::vector<IkLevel> handsThenPosture(bool with_posture) {
    std::vector<IkLevel> levels = {
        {"hands", {right_.get(), left_.get()}, {position_limits_.get(), velocity_limits_.get()}}};
    if (with_posture) levels.push_back({"posture", {posture_.get()}, {}});
    return levels;
  }

  Eigen::Isometry3d handPose(const model::Data& data, const control::EndEffectorPoseTask& task) {
    return model::framePose(model_, data, task.frame());
  }

  void setTarget(control::EndEffectorPoseTask& task, const Eigen::Vector3d& position,
                 const Eigen::Quaterniond& orientation) {
    control::PoseReference reference;
    reference.position = position;
    reference.orientation = orientation;
    task.setReference(reference);
  }

  model::Model model_;
  int n_;
  std::unique_ptr<control::EndEffectorPoseTask> right_, left_;
  std::unique_ptr<control::PostureTask> posture_;
  std::unique_ptr<control::JointPositionLimit> position_limits_;
  std::unique_ptr<control::JointVelocityLimit> velocity_limits_;
  Eigen::VectorXd start_;
};

// Adding the posture below the hands changes neither what the hands' rows get (A qdd) nor their
// task error by more than 1e-9, at random states with random targets; the posture does change
// qdd (the test would be empty otherwise).
TEST_F(WholeBodyIkTest, ThePostureBelowNeverChangesTheHands) {
  std::mt19937 rng(43);
  std::normal_distribution<double> normal(0.0, 1.0);
  int posture_acted = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = start_, qd(n_);
    for (int j = 0; j < n_; ++j) {
      q[j] += 0.2 * normal(rng);
      qd[j] = 0.3 * normal(rng);
    }
    const Eigen::Vector3d shift(0.1 * normal(rng), 0.1 * normal(rng), 0.1 * normal(rng));
    model::Data data(model_);
    model::forwardKinematics(model_, data, q);
    for (control::EndEffectorPoseTask* hand : {right_.get(), left_.get()}) {
      const Eigen::Isometry3d pose = handPose(data, *hand);
      setTarget(*hand, pose.translation() + shift, Eigen::Quaterniond(pose.rotation()));
    }
    WholeBodyIk hands_only(model_, handsThenPosture(false), kDt);
    WholeBodyIk full(model_, handsThenPosture(true), kDt);
    hands_only.reset(q, qd);
    full.reset(q, qd);
    const qp::HierarchicalResult& alone = hands_only.step(0.0);
    const qp::HierarchicalResult& stacked = full.step(0.0);
    ASSERT_EQ(alone.status, qp::Status::kOptimal) << alone.message;
    ASSERT_EQ(stacked.status, qp::Status::kOptimal) << stacked.message;
    EXPECT_NEAR(stacked.levels[0].equality_error, alone.levels[0].equality_error,
                kPriorityTolerance)
        << "trial " << trial;
    EXPECT_LT((stacked.levels[0].achieved - alone.levels[0].achieved).norm(), kPriorityTolerance)
        << "trial " << trial;
    posture_acted += (full.qdd() - hands_only.qdd()).norm() > 1e-3;
  }
  EXPECT_GT(posture_acted, 15);
}

// A second task on the right hand's frame, one level down, asking for a pose 0.2 m away: it
// gives way entirely (its error stays the 0.2 m step's acceleration demand), the first one
// gets exactly what it gets alone.
TEST_F(WholeBodyIkTest, AConflictingLowerTaskGivesWay) {
  control::EndEffectorPoseTask rival("right_hand_rival", model_, model_.frameId("yumi_contact_r"));
  model::Data data(model_);
  model::forwardKinematics(model_, data, start_);
  const Eigen::Isometry3d pose = handPose(data, *right_);
  const Eigen::Quaterniond orientation(pose.rotation());
  setTarget(*right_, pose.translation(), orientation);
  setTarget(rival, pose.translation() + Eigen::Vector3d(0.0, 0.0, 0.2), orientation);
  WholeBodyIk alone(model_, {{"right", {right_.get()}, {}}}, kDt);
  WholeBodyIk stacked(model_, {{"right", {right_.get()}, {}}, {"rival", {&rival}, {}}}, kDt);
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(n_);
  alone.reset(start_, rest);
  stacked.reset(start_, rest);
  const qp::HierarchicalResult& a = alone.step(0.0);
  const qp::HierarchicalResult& s = stacked.step(0.0);
  ASSERT_EQ(s.status, qp::Status::kOptimal) << s.message;
  EXPECT_LT((s.levels[0].achieved - a.levels[0].achieved).norm(), kPriorityTolerance);
  EXPECT_LT(s.levels[0].equality_error, 1e-6);  // the right hand is held
  // The rival wants 100 1/s^2 x 0.2 m = 20 m/s^2 up and gets none of it.
  EXPECT_NEAR(s.levels[1].equality_error,
              control::EndEffectorPoseTaskConfig::kDefaultStiffness * 0.2, 1e-6);
}

// Issue 16, "Reach beyond the arms", at the IK level: both hands to targets 1.5 m ahead. The
// arms alone reach ~0.6 m; the base carries them. The joint position and velocity limits (bounds,
// hard at every level) hold all along.
TEST_F(WholeBodyIkTest, TheBaseCarriesBothHandsBeyondTheArmsReach) {
  model::Data data(model_);
  model::forwardKinematics(model_, data, start_);
  const Eigen::Vector3d reach(1.5, 0.0, 0.0);
  for (control::EndEffectorPoseTask* hand : {right_.get(), left_.get()}) {
    const Eigen::Isometry3d pose = handPose(data, *hand);
    setTarget(*hand, pose.translation() + reach, Eigen::Quaterniond(pose.rotation()));
    // Gentle gains: the 1.5 m error must not ask for more than the velocity limits give.
    hand->setGains(control::Vector6d::Constant(4.0), control::Vector6d::Constant(4.0));
  }
  WholeBodyIk ik(model_, handsThenPosture(true), kDt);
  ik.reset(start_, Eigen::VectorXd::Zero(n_));
  const Eigen::VectorXd lower = model_.lowerPositionLimits(), upper = model_.upperPositionLimits();
  const Eigen::VectorXd velocity_limit = model_.velocityLimits();
  int limit_violations = 0;
  const int steps = 8000;
  for (int k = 0; k < steps; ++k) {
    const qp::HierarchicalResult& result = ik.step(k * kDt);
    ASSERT_NE(result.failed_level, 0) << result.message;
    for (int j = 0; j < n_; ++j) {
      limit_violations += ik.q()[j] < lower[j] - 1e-9 || ik.q()[j] > upper[j] + 1e-9 ||
                          std::abs(ik.qd()[j]) > velocity_limit[j] + 1e-9;
    }
  }
  model::forwardKinematics(model_, data, ik.q());
  for (control::EndEffectorPoseTask* hand : {right_.get(), left_.get()}) {
    EXPECT_LT((handPose(data, *hand).translation() - hand->reference().position).norm(), 1e-3)
        << hand->name();
  }
  EXPECT_GT(ik.q()[model_.jointId("base_x_joint")], 1.2);  // the base did most of it
  EXPECT_EQ(limit_violations, 0);
}

}  // namespace
}  // namespace jolt::wholebody
