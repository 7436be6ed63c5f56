// The whole-body IK (whole_body_ik.h) with the bimanual and base tasks of issue 16 on the mobile
// YuMi: `relative_pose` one level below both hands gives way when they conflict and leaves them
// exactly as they are alone; below the right hand only, it carries the left hand along; `ee_pose`
// on base_link with selection [1, 1, 0, 0, 0, 1] is the planar base pose task (x, y, yaw) and, at
// stiffness 0, the base velocity task (vx, vy, yaw rate), no new kind needed; `manipulability`
// at the bottom climbs w without touching the levels above.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/manipulability_task.h"
#include "jolt/control/kinds/posture_task.h"
#include "jolt/control/kinds/relative_pose_task.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/test_assets/mobile_yumi.h"
#include "jolt/wholebody/whole_body_ik.h"

namespace jolt::wholebody {
namespace {

constexpr double kDt = 1e-3;
constexpr double kPriorityTolerance = 1e-9;
// [rad^2/(m^3 s^2)]: with the default damping 10 1/s, qd = 20 grad w (|grad w| ~ 0.02 m^3).
constexpr double kAscentGain = 200.0;

class TaskKindsIkTest : public ::testing::Test {
 protected:
  TaskKindsIkTest()
      : model_(
            model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/mobile_yumi.urdf")),
        n_(model_.nv()),
        right_("right_hand", model_, model_.frameId("yumi_contact_r")),
        left_("left_hand", model_, model_.frameId("yumi_contact_l")),
        relative_("left_in_right", model_, model_.frameId("yumi_contact_l"),
                  model_.frameId("yumi_contact_r")),
        posture_("posture", model_) {
    start_ = test_assets::mobileYumiHome();
    posture_.setReference(start_);
    posture_.setGains(Eigen::VectorXd::Constant(n_, 25.0), Eigen::VectorXd::Constant(n_, 10.0));
  }

  Eigen::Isometry3d pose(const model::Data& data, int frame) const {
    return model::framePose(model_, data, frame);
  }
  static void setTarget(control::EndEffectorPoseTask& task, const Eigen::Isometry3d& pose) {
    control::PoseReference reference;
    reference.position = pose.translation();
    reference.orientation = Eigen::Quaterniond(pose.linear());
    task.setReference(reference);
  }

  model::Model model_;
  int n_;
  control::EndEffectorPoseTask right_, left_;
  control::RelativePoseTask relative_;
  control::PostureTask posture_;
  Eigen::VectorXd start_;
};

// Both hands asked 5 cm apart each (10 cm between them), the relative pose below asked to keep
// their start relative pose: the hands get exactly what they get alone (< 1e-9), the relative
// task gets none of its demand: its residual is the hands' 100 1/s^2 x 0.1 m = 10 m/s^2.
TEST_F(TaskKindsIkTest, RelativePoseBelowTheHandsGivesWay) {
  model::Data data(model_);
  model::forwardKinematics(model_, data, start_);
  const Eigen::Isometry3d right = pose(data, right_.frame()), left = pose(data, left_.frame());
  const Eigen::Vector3d apart = (left.translation() - right.translation()).normalized() * 0.05;
  setTarget(right_, Eigen::Translation3d(-apart) * right);
  setTarget(left_, Eigen::Translation3d(apart) * left);
  relative_.hold(model_, data, start_);
  WholeBodyIk alone(model_, {{"hands", {&right_, &left_}, {}}}, kDt);
  WholeBodyIk stacked(model_, {{"hands", {&right_, &left_}, {}}, {"relative", {&relative_}, {}}},
                      kDt);
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(n_);
  alone.reset(start_, rest);
  stacked.reset(start_, rest);
  const qp::HierarchicalResult& a = alone.step(0.0);
  const qp::HierarchicalResult& s = stacked.step(0.0);
  ASSERT_EQ(s.status, qp::Status::kOptimal) << s.message;
  EXPECT_LT((s.levels[0].achieved - a.levels[0].achieved).norm(), kPriorityTolerance);
  EXPECT_LT(std::abs(s.levels[0].equality_error - a.levels[0].equality_error), kPriorityTolerance);
  // The levels' Tikhonov damping (qp::kDefaultLevelDamping) leaves ~3e-6 of the demands.
  EXPECT_LT(s.levels[0].equality_error, 1e-5);
  EXPECT_NEAR(s.levels[1].equality_error, control::RelativePoseTaskConfig::kDefaultStiffness * 0.1,
              1e-5);
}

// Over random states and targets, the relative pose (and the posture under it) never changes the
// hands' level by more than 1e-9, and the relative pose does change qdd.
TEST_F(TaskKindsIkTest, TheRelativePoseBelowNeverChangesTheHands) {
  std::mt19937 rng(61);
  std::normal_distribution<double> normal(0.0, 1.0);
  int acted = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = start_, qd(n_);
    for (int j = 0; j < n_; ++j) {
      q[j] += 0.2 * normal(rng);
      qd[j] = 0.3 * normal(rng);
    }
    model::Data data(model_);
    model::forwardKinematics(model_, data, q);
    const Eigen::Vector3d shift(0.1 * normal(rng), 0.1 * normal(rng), 0.1 * normal(rng));
    setTarget(right_, Eigen::Translation3d(shift) * pose(data, right_.frame()));
    setTarget(left_, pose(data, left_.frame()));
    relative_.hold(model_, data, q);
    WholeBodyIk alone(model_, {{"hands", {&right_, &left_}, {}}}, kDt);
    WholeBodyIk stacked(model_,
                        {{"hands", {&right_, &left_}, {}},
                         {"relative", {&relative_}, {}},
                         {"posture", {&posture_}, {}}},
                        kDt);
    alone.reset(q, qd);
    stacked.reset(q, qd);
    const qp::HierarchicalResult& a = alone.step(0.0);
    const qp::HierarchicalResult& s = stacked.step(0.0);
    ASSERT_EQ(a.status, qp::Status::kOptimal) << a.message;
    ASSERT_EQ(s.status, qp::Status::kOptimal) << s.message;
    EXPECT_LT((s.levels[0].achieved - a.levels[0].achieved).norm(), kPriorityTolerance)
        << "trial " << trial;
    acted += (stacked.qdd() - alone.qdd()).norm() > 1e-3;
  }
  EXPECT_GT(acted, 15);
}

// The bimanual carry at the IK level: only the right hand has a target (20 cm sideways, 10 cm
// up); the relative pose one level below keeps the left hand where it was relative to the right.
TEST_F(TaskKindsIkTest, TheLeftHandFollowsTheRightThroughTheRelativePose) {
  model::Data data(model_);
  model::forwardKinematics(model_, data, start_);
  const Eigen::Isometry3d right_start = pose(data, right_.frame());
  const Eigen::Vector3d left_start = pose(data, left_.frame()).translation();
  relative_.hold(model_, data, start_);
  const Eigen::Isometry3d relative_start = relative_.relativePose(model_, data);
  const Eigen::Isometry3d goal = Eigen::Translation3d(0.0, -0.2, 0.1) * right_start;
  setTarget(right_, goal);
  right_.setGains(control::Vector6d::Constant(16.0), control::Vector6d::Constant(8.0));
  WholeBodyIk ik(
      model_,
      {{"right", {&right_}, {}}, {"relative", {&relative_}, {}}, {"posture", {&posture_}, {}}},
      kDt);
  ik.reset(start_, Eigen::VectorXd::Zero(n_));
  double worst_relative = 0.0;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(ik.step(k * kDt).status, qp::Status::kOptimal);
    const Eigen::Isometry3d relative = relative_.relativePose(model_, ik.data());
    worst_relative =
        std::max(worst_relative, (relative.translation() - relative_start.translation()).norm());
  }
  model::forwardKinematics(model_, data, ik.q());
  EXPECT_LT((pose(data, right_.frame()).translation() - goal.translation()).norm(), 1e-3);
  std::printf("left-in-right drift while the right hand moves 0.22 m: %.3g m\n", worst_relative);
  EXPECT_LT(worst_relative, 1e-3);
  // The left hand did move in the world, with the right (0.22 m less its rotation's share).
  EXPECT_GT((pose(data, left_.frame()).translation() - left_start).norm(), 0.15);
}

// ee_pose on base_link, selection [1, 1, 0, 0, 0, 1]: its selected rows are exactly the planar
// base joints (x, y, yaw: the base frame sits on the yaw axis), the unselected ones (z, roll,
// pitch) are identically 0 on this base, so it is the planar base pose task.
TEST_F(TaskKindsIkTest, EePoseOnTheBaseLinkIsThePlanarBasePoseTask) {
  control::EndEffectorPoseTask base("base", model_, model_.frameId("base_link"));
  base.setSelection((Eigen::VectorXd(6) << 1, 1, 0, 0, 0, 1).finished());
  model::Data data(model_);
  Eigen::VectorXd q = start_;
  q.head<3>() << 0.4, -0.3, 0.7;
  model::forwardKinematics(model_, data, q, Eigen::VectorXd::Zero(n_));
  control::ControlContext context;
  context.model = &model_;
  context.data = &data;
  base.update(context);
  const int x = model_.jointId("base_x_joint"), y = model_.jointId("base_y_joint"),
            yaw = model_.jointId("base_yaw_joint");
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(6, n_);
  expected(0, x) = expected(1, y) = expected(5, yaw) = 1.0;
  EXPECT_LT((base.jacobian() - expected).norm(), 1e-12) << base.jacobian();

  // In the IK, above the posture: the base goes to (0.5, -0.3, yaw 0.6) and the arms keep their
  // posture (the posture's base rows weigh nothing).
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() << 0.5, -0.3, pose(data, base.frame()).translation().z();
  goal.linear() = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  setTarget(base, goal);
  base.setGains(control::Vector6d::Constant(16.0), control::Vector6d::Constant(8.0));
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(n_);
  weights.head<3>().setZero();
  posture_.setWeights(weights);
  WholeBodyIk ik(model_, {{"base", {&base}, {}}, {"posture", {&posture_}, {}}}, kDt);
  ik.reset(start_, Eigen::VectorXd::Zero(n_));
  for (int k = 0; k < 3000; ++k) ASSERT_EQ(ik.step(k * kDt).status, qp::Status::kOptimal);
  EXPECT_NEAR(ik.q()[x], 0.5, 1e-3);
  EXPECT_NEAR(ik.q()[y], -0.3, 1e-3);
  EXPECT_NEAR(ik.q()[yaw], 0.6, 1e-3);
  EXPECT_LT((ik.q().tail(n_ - 3) - start_.tail(n_ - 3)).norm(), 1e-6);
}

// The same task at stiffness 0 is the planar base velocity task: desired = a* + Kd (v* - v) on
// (vx, vy, yaw rate), world axes; the base reaches the commanded twist.
TEST_F(TaskKindsIkTest, EePoseAtStiffnessZeroIsThePlanarBaseVelocityTask) {
  control::EndEffectorPoseTask base("base", model_, model_.frameId("base_link"));
  base.setSelection((Eigen::VectorXd(6) << 1, 1, 0, 0, 0, 1).finished());
  base.setGains(control::Vector6d::Zero(), control::Vector6d::Constant(10.0));
  model::Data data(model_);
  model::forwardKinematics(model_, data, start_);
  control::PoseReference twist;
  const Eigen::Isometry3d here = pose(data, base.frame());
  twist.position = here.translation();
  twist.orientation = Eigen::Quaterniond(here.linear());
  twist.velocity << 0.2, -0.1, 0.0, 0.0, 0.0, 0.3;
  base.setReference(twist);
  WholeBodyIk ik(model_, {{"base", {&base}, {}}, {"posture", {&posture_}, {}}}, kDt);
  ik.reset(start_, Eigen::VectorXd::Zero(n_));
  for (int k = 0; k < 1000; ++k) ASSERT_EQ(ik.step(k * kDt).status, qp::Status::kOptimal);
  // First order with Kd = 10 1/s: after 1 s the velocity error is e^-10 of the step.
  const double residual = std::exp(-10.0);
  EXPECT_NEAR(ik.qd()[model_.jointId("base_x_joint")], 0.2, 0.2 * residual + 1e-4);
  EXPECT_NEAR(ik.qd()[model_.jointId("base_y_joint")], -0.1, 0.1 * residual + 1e-4);
  EXPECT_NEAR(ik.qd()[model_.jointId("base_yaw_joint")], 0.3, 0.3 * residual + 1e-4);
}

// Manipulability of the right arm at the bottom: the hands above are untouched (< 1e-9) while w
// grows over 2 s of IK.
TEST_F(TaskKindsIkTest, ManipulabilityAtTheBottomClimbsWithoutTouchingTheHands) {
  std::vector<bool> arm(n_, false);
  for (int i = 0; i < 7; ++i) arm[model_.jointId("yumi_joint_1_r") + i] = true;
  control::ManipulabilityTask dexterity("dexterity", model_, model_.frameId("yumi_contact_r"), 6,
                                        arm);
  model::Data data(model_);
  model::forwardKinematics(model_, data, start_);
  setTarget(right_, pose(data, right_.frame()));
  setTarget(left_, pose(data, left_.frame()));
  dexterity.setGains(kAscentGain, control::ManipulabilityTaskConfig::kDefaultDamping);
  const std::vector<IkLevel> hands = {{"hands", {&right_, &left_}, {}}};
  const std::vector<IkLevel> with_dexterity = {{"hands", {&right_, &left_}, {}},
                                               {"dexterity", {&dexterity}, {}}};
  WholeBodyIk run(model_, with_dexterity, kDt);
  // Fresh solves at states of the run (the warm starts of a running IK move the solver's own
  // ~1e-6 tolerance, not the hierarchy).
  WholeBodyIk alone(model_, hands, kDt), stacked(model_, with_dexterity, kDt);
  run.reset(start_, Eigen::VectorXd::Zero(n_));
  Eigen::VectorXd gradient(n_);
  const double w0 = dexterity.evaluate(model_, data, gradient);
  double worst = 0.0;
  constexpr int kSteps = 2000, kCompareEvery = 100;
  for (int k = 0; k < kSteps; ++k) {
    ASSERT_EQ(run.step(k * kDt).status, qp::Status::kOptimal);
    if (k % kCompareEvery != 0) continue;
    alone.reset(run.q(), run.qd());
    stacked.reset(run.q(), run.qd());
    const qp::HierarchicalResult& a = alone.step(k * kDt);
    const qp::HierarchicalResult& s = stacked.step(k * kDt);
    worst = std::max(worst, (s.levels[0].achieved - a.levels[0].achieved).norm());
  }
  const double w = dexterity.evaluate(model_, run.data(), gradient);
  std::printf("right-arm manipulability (hands held): %.5f -> %.5f m^3\n", w0, w);
  EXPECT_GT(w, 1.05 * w0);
  EXPECT_LT(worst, kPriorityTolerance);
}

}  // namespace
}  // namespace jolt::wholebody
