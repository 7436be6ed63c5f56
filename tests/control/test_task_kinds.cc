// The task kinds `relative_pose` and `manipulability` (issue 16): their Jacobians, drifts and
// gradients against central finite differences of the task values at random states of the
// mobile YuMi and the Panda, both tracked by the task-space QP in closed loop, and their config
// errors naming the key.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "control_fixtures.h"
#include "jolt/config/config.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/manipulability_task.h"
#include "jolt/control/kinds/posture_task.h"
#include "jolt/control/kinds/relative_pose_task.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/sequencer.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/test_assets/mobile_yumi.h"
#include "jolt/test_assets/panda.h"
#include "jolt/test_assets/panda_profile.h"

namespace jolt::control {
namespace {

using test_assets::panda;
using test_assets::readyPosture;

const model::Model& mobileYumi() {
  static const model::Model model =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/mobile_yumi.urdf");
  return model;
}

// configs/mobile_yumi_reach.yaml's start (chain order 1 2 7 3 4 5 6 per arm).
constexpr int kTrials = 10;
constexpr double kStep = 1e-6;              // [rad] central differences of positions
constexpr double kRateStep = 1e-5;          // [s] central differences in time
constexpr double kFiniteDifference = 1e-7;  // agreement of the analytic and the numeric values

// The model at a state, and a context for direct task updates.
struct At {
  model::Data data;
  ControlContext context;
  At(const model::Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) : data(model) {
    model::forwardKinematics(model, data, q, qd);
    context.model = &model;
    context.data = &data;
    context.contact_torque_map.resize(model.nv(), 0);
  }
};

Eigen::VectorXd randomVector(std::mt19937& rng, int n, double scale) {
  std::normal_distribution<double> normal(0.0, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = normal(rng);
  return v;
}

// J_rel dq against the central difference of (p_rel, R_rel) along dq, and J_rel qdd + Jdot qd
// against the central difference in time of v_rel along q(t) = q + qd t + qdd t^2 / 2.
void checkRelativePose(const model::Model& model, const std::string& a, const std::string& b,
                       const Eigen::VectorXd& q0, unsigned seed) {
  RelativePoseTask task("rel", model, model.frameId(a), model.frameId(b));
  std::mt19937 rng(seed);
  const int n = model.nv();
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::VectorXd q = q0 + randomVector(rng, n, 0.3), qd = randomVector(rng, n, 0.5);
    const Eigen::VectorXd qdd = randomVector(rng, n, 1.0), dq = randomVector(rng, n, 1.0);
    At here(model, q, qd);
    task.update(here.context);
    const Eigen::MatrixXd jacobian = task.jacobian();
    const Eigen::VectorXd bias = task.bias();
    At plus(model, q + kStep * dq, qd), minus(model, q - kStep * dq, qd);
    const Eigen::Isometry3d p = task.relativePose(model, plus.data);
    const Eigen::Isometry3d m = task.relativePose(model, minus.data);
    const Eigen::Vector3d linear = (p.translation() - m.translation()) / (2.0 * kStep);
    const Eigen::AngleAxisd turn(p.linear() * m.linear().transpose());
    const Eigen::Vector3d angular = turn.angle() * turn.axis() / (2.0 * kStep);
    const Vector6d analytic = jacobian * dq;
    EXPECT_LT((analytic.head<3>() - linear).norm(), kFiniteDifference) << a << " trial " << trial;
    EXPECT_LT((analytic.tail<3>() - angular).norm(), kFiniteDifference) << a << " trial " << trial;
    EXPECT_LT((task.currentVelocity() - jacobian * qd).norm(), 1e-12);

    const auto velocityAt = [&](double t) {
      At state(model, q + qd * t + 0.5 * qdd * t * t, qd + qdd * t);
      task.update(state.context);
      return Vector6d(task.currentVelocity());
    };
    const Vector6d rate = (velocityAt(kRateStep) - velocityAt(-kRateStep)) / (2.0 * kRateStep);
    EXPECT_LT((jacobian * qdd + bias - rate).norm(), 1e-6 * (1.0 + rate.norm()))
        << a << " trial " << trial << "\n"
        << (jacobian * qdd + bias).transpose() << "\n"
        << rate.transpose();
  }
}

TEST(RelativePoseTask, JacobianAndDriftMatchFiniteDifferencesOnTheMobileYumi) {
  checkRelativePose(mobileYumi(), "yumi_contact_r", "yumi_contact_l", test_assets::mobileYumiHome(),
                    7);
  // One frame on the base side of the other's chain (the torso below the hand).
  checkRelativePose(mobileYumi(), "yumi_contact_l", "torso_link", test_assets::mobileYumiHome(), 8);
}

TEST(RelativePoseTask, JacobianAndDriftMatchFiniteDifferencesOnThePanda) {
  checkRelativePose(panda(), "panda_contact", "panda_link2", readyPosture(), 9);
}

// A relative pose whose frames move together has a zero Jacobian column: the hand in link 4 of
// the Panda does not depend on joints 1-4.
TEST(RelativePoseTask, JointsMovingBothFramesDropOut) {
  RelativePoseTask task("rel", panda(), panda().frameId("panda_contact"),
                        panda().frameId("panda_link4"));
  At here(panda(), readyPosture(), Eigen::VectorXd::Constant(7, 0.3));
  task.update(here.context);
  EXPECT_LT(task.jacobian().leftCols(4).norm(), 1e-12);
  EXPECT_GT(task.jacobian().rightCols(3).norm(), 0.1);
}

// grad w against central differences, per coordinate.
void checkGradient(const model::Model& model, const std::string& frame, int rows,
                   const std::vector<bool>& columns, const Eigen::VectorXd& q0, unsigned seed) {
  ManipulabilityTask task("m", model, model.frameId(frame), rows, columns);
  std::mt19937 rng(seed);
  const int n = model.nv();
  Eigen::VectorXd gradient(n), unused(n);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::VectorXd q = q0 + randomVector(rng, n, 0.3);
    At here(model, q, Eigen::VectorXd::Zero(n));
    const double w = task.evaluate(model, here.data, gradient);
    ASSERT_GT(w, ManipulabilityTask::kMinManipulability) << frame << " trial " << trial;
    Eigen::VectorXd numeric(n);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
      e[i] = kStep;
      At plus(model, q + e, Eigen::VectorXd::Zero(n)),
          minus(model, q - e, Eigen::VectorXd::Zero(n));
      numeric[i] =
          (task.evaluate(model, plus.data, unused) - task.evaluate(model, minus.data, unused)) /
          (2.0 * kStep);
    }
    EXPECT_LT((gradient - numeric).norm(), 1e-6 * (1.0 + numeric.norm()))
        << frame << " rows " << rows << " trial " << trial << "\n"
        << gradient.transpose() << "\n"
        << numeric.transpose();
    EXPECT_GT(gradient.norm(), 1e-4);  // a non-trivial gradient (the check would be empty)
  }
}

std::vector<bool> rightArmOnly(const model::Model& model) {
  std::vector<bool> columns(model.nv(), false);
  for (int i = 1; i <= 7; ++i) {
    columns[model.jointId("yumi_joint_" + std::to_string(i) + "_r")] = true;
  }
  return columns;
}

TEST(ManipulabilityTask, GradientMatchesCentralDifferencesOnTheMobileYumi) {
  checkGradient(mobileYumi(), "yumi_contact_r", 3, {}, test_assets::mobileYumiHome(), 11);
  checkGradient(mobileYumi(), "yumi_contact_r", 6, {}, test_assets::mobileYumiHome(), 12);
  checkGradient(mobileYumi(), "yumi_contact_r", 6, rightArmOnly(mobileYumi()),
                test_assets::mobileYumiHome(), 13);
  checkGradient(mobileYumi(), "yumi_contact_l", 3, {}, test_assets::mobileYumiHome(), 14);
}

TEST(ManipulabilityTask, GradientMatchesCentralDifferencesOnThePanda) {
  checkGradient(panda(), "panda_contact", 3, {}, readyPosture(), 15);
  checkGradient(panda(), "panda_contact", 6, {}, readyPosture(), 16);
}

// w of the right arm's columns is invariant to the planar base (its translation moves and its yaw
// rotates the arm's Jacobian as a whole: det(R A R^T) = det A), so the base gets a zero
// gradient; the left arm is off the chain.
TEST(ManipulabilityTask, TheArmsManipulabilityIgnoresTheBase) {
  const model::Model& model = mobileYumi();
  ManipulabilityTask task("m", model, model.frameId("yumi_contact_r"), 6, rightArmOnly(model));
  std::mt19937 rng(17);
  Eigen::VectorXd gradient(model.nv());
  At here(model, test_assets::mobileYumiHome() + randomVector(rng, model.nv(), 0.3),
          Eigen::VectorXd::Zero(18));
  task.evaluate(model, here.data, gradient);
  for (const char* joint : {"base_x_joint", "base_y_joint", "base_yaw_joint"}) {
    EXPECT_LT(std::abs(gradient[model.jointId(joint)]), 1e-12) << joint;
  }
  for (int i = 1; i <= 7; ++i) {
    EXPECT_EQ(gradient[model.jointId("yumi_joint_" + std::to_string(i) + "_l")], 0.0);
  }
}

// The task row: J = grad w^T, desired = gain |grad w|^2 - damping grad w . qd, no drift.
TEST(ManipulabilityTask, RowIsTheDampedAscent) {
  ManipulabilityTask task("m", panda(), panda().frameId("panda_contact"), 3);
  task.setGains(4.0, 2.0);
  const Eigen::VectorXd qd = Eigen::VectorXd::Constant(7, 0.2);
  At here(panda(), readyPosture(), qd);
  task.update(here.context);
  Eigen::VectorXd gradient(7);
  const double w = task.evaluate(panda(), here.data, gradient);
  EXPECT_DOUBLE_EQ(task.value(), w);
  EXPECT_TRUE(task.jacobian().row(0).transpose().isApprox(gradient));
  EXPECT_NEAR(task.desired()[0], 4.0 * gradient.squaredNorm() - 2.0 * gradient.dot(qd), 1e-12);
  EXPECT_EQ(task.bias()[0], 0.0);
}

JointHoldGains holdGains() {
  return {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Constant(7, 10.0)};
}

std::unique_ptr<QpController> pandaController(const std::string& yaml) {
  const config::Node root = config::loadString(yaml, "kinds.yaml");
  return buildQpController(panda(), root["qp"], holdGains(), test_assets::pandaProfile());
}

constexpr const char* kRelativeQp = R"(
qp:
  period_s: 0.001
  tasks:
    hand_in_link1: {type: relative_pose, frame: panda_contact, relative_to_frame: panda_link1}
    regularisation: {type: joint_regularisation, weight: 0.001, damping: 1.0}
  constraints:
    joint_position: {margin: 0.05, gain: 3}
    joint_velocity: {scale: 0.9}
)";

// The QP tracks a relative pose step (3 cm and 0.2 rad in link 1's axes) in closed loop.
TEST(RelativePoseTask, TheQpTracksARelativePose) {
  auto controller = pandaController(kRelativeQp);
  auto* task = controller->taskAs<RelativePoseTask>("hand_in_link1");
  ASSERT_NE(task, nullptr);
  test_assets::PandaPlant plant;
  controller->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  EXPECT_LT(task->positionError(), 1e-12);  // holds the first relative pose it sees
  PoseReference target;
  target.position = task->currentPose().translation() + Eigen::Vector3d(0.03, -0.02, 0.02);
  target.orientation = Eigen::Quaterniond(task->currentPose().linear()) *
                       Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  task->setReference(target);
  for (int k = 0; k < 3000; ++k) {
    const ControlResult& result = controller->compute(
        k * 1e-3, plant.q, plant.qd, k == 0 ? Eigen::VectorXd() : plant.tau_applied);
    ASSERT_FALSE(result.fallback_active) << k << ": " << result.message;
    plant.step(result.tau, 1e-3);
  }
  EXPECT_LT(task->positionError(), 1e-4);
  EXPECT_LT(task->orientationErrorDeg(), 0.05);
  // The pose of the hand in link 1 from the plant's own kinematics.
  model::Data data(panda());
  model::forwardKinematics(panda(), data, plant.q);
  EXPECT_LT((task->relativePose(panda(), data).translation() - target.position).norm(), 1e-4);
}

// A phase target [x, y, z] of the pose of the hand in link 1 (a min-jerk trajectory in link 1's
// axes from the measured relative pose) ends on the sequencer's position criterion, which reads
// the kind's <name>.position_m; relative_to and bad sizes are errors naming the key.
TEST(RelativePoseTask, APhaseTargetMovesTheRelativePose) {
  auto controller = pandaController(kRelativeQp);
  auto* task = controller->taskAs<RelativePoseTask>("hand_in_link1");
  model::Data data(panda());
  model::forwardKinematics(panda(), data, readyPosture());
  const Eigen::Vector3d goal =
      task->relativePose(panda(), data).translation() + Eigen::Vector3d(0.03, 0.0, -0.02);
  std::ostringstream yaml;
  yaml << "- name: move\n  tasks: {hand_in_link1: {target: [" << goal.x() << ", " << goal.y()
       << ", " << goal.z() << "], duration_s: 1.0}}\n"
       << "  until: {ee_position_error_below: 0.001, pose_task: hand_in_link1, settle_s: 0.2,\n"
       << "          timeout_s: 5}\n";
  Sequencer sequencer = test_fixtures::sequenceFrom(yaml.str(), *controller);
  test_assets::PandaPlant plant;
  int k = 0;
  for (; k < 5000 && !sequencer.finished(); ++k) {
    sequencer.update(k * 1e-3, plant.q, *controller);
    const ControlResult& result = controller->compute(
        k * 1e-3, plant.q, plant.qd, k == 0 ? Eigen::VectorXd() : plant.tau_applied);
    ASSERT_FALSE(result.fallback_active) << k << ": " << result.message;
    plant.step(result.tau, 1e-3);
  }
  ASSERT_TRUE(sequencer.finished());
  EXPECT_FALSE(sequencer.failed());
  EXPECT_GT(k, 1000);  // not before the 1 s trajectory
  EXPECT_LT(k, 2000);  // on its criterion, not the timeout
  model::forwardKinematics(panda(), data, plant.q);
  EXPECT_LT((task->relativePose(panda(), data).translation() - goal).norm(), 1e-3);

  for (const auto& [setting, key] :
       {std::pair<std::string, std::string>{"{target: [0, 0, 0.1], relative_to: box}",
                                            "[0].tasks.hand_in_link1.relative_to"},
        {"{target: [0, 0, 0.1, 1, 0]}", "[0].tasks.hand_in_link1.target"}}) {
    try {
      test_fixtures::sequenceFrom("- name: a\n  tasks: {hand_in_link1: " + setting + "}\n",
                                  *controller);
      ADD_FAILURE() << setting << " accepted";
    } catch (const config::ConfigError& error) {
      EXPECT_NE(std::string(error.what()).find(key), std::string::npos) << error.what();
    }
  }
}

// Planner targets: 7 positions (a in b) and 0 or 6 rates; other sizes and zero quaternions are
// rejected with their reason.
TEST(RelativePoseTask, PlannerTargetsAreDecodedOrRejected) {
  RelativePoseTask task("rel", panda(), panda().frameId("panda_contact"),
                        panda().frameId("panda_link1"));
  const std::vector<double> pose = {0.1, 0.2, 0.3, 1, 0, 0, 0}, twist = {1, 2, 3, 4, 5, 6};
  const std::vector<double> short_pose = {0.1, 0.2, 0.3}, zero = {0.1, 0.2, 0.3, 0, 0, 0, 0};
  const std::vector<double> none;
  const TargetLimits limits;
  const TargetDecode good = task.decodeTarget({&pose, &twist, &twist}, limits);
  ASSERT_NE(good.reference, nullptr) << good.detail;
  good.reference->applyTo(task);
  EXPECT_TRUE(task.reference().velocity.isApprox(Eigen::Map<const Vector6d>(twist.data())));
  EXPECT_EQ(task.decodeTarget({&short_pose, &none, &none}, limits).reason, "size");
  EXPECT_EQ(task.decodeTarget({&zero, &none, &none}, limits).reason, "bad_quaternion");
  // Rates without accelerations read as zero accelerations.
  const TargetDecode no_acceleration = task.decodeTarget({&pose, &twist, &none}, limits);
  ASSERT_NE(no_acceleration.reference, nullptr);
  no_acceleration.reference->applyTo(task);
  EXPECT_TRUE(task.reference().acceleration.isZero());
}

// task.h allows a planner target's accelerations to be empty (zero) with rates given: ee_pose
// and posture read them as zero and reject any other size (regression: both read 6 / nv
// accelerations past the end of an empty vector).
TEST(PlannerTargets, RatesWithoutAccelerationsReadAsZero_RegressionReadPastTheEnd) {
  const TargetLimits limits;
  const std::vector<double> none, pose = {0.4, 0.0, 0.5, 1, 0, 0, 0}, twist = {1, 2, 3, 4, 5, 6};
  const std::vector<double> three = {1, 2, 3};
  EndEffectorPoseTask hand("hand", panda(), panda().frameId("panda_contact"));
  const TargetDecode pose_decoded = hand.decodeTarget({&pose, &twist, &none}, limits);
  ASSERT_NE(pose_decoded.reference, nullptr) << pose_decoded.detail;
  pose_decoded.reference->applyTo(hand);
  EXPECT_TRUE(hand.reference().acceleration.isZero());
  EXPECT_EQ(hand.decodeTarget({&pose, &twist, &three}, limits).reason, "size");
  PostureTask posture("posture", panda());
  const std::vector<double> q(panda().nv(), 0.1), qd(panda().nv(), 0.2);
  const TargetDecode posture_decoded = posture.decodeTarget({&q, &qd, &none}, limits);
  ASSERT_NE(posture_decoded.reference, nullptr) << posture_decoded.detail;
  EXPECT_EQ(posture.decodeTarget({&q, &qd, &three}, limits).reason, "size");
}

constexpr const char* kManipulabilityQp = R"(
qp:
  period_s: 0.001
  tasks:
    dexterity: {type: manipulability, frame: panda_contact, gain: 10, damping: 10}
    regularisation: {type: joint_regularisation, weight: 0.001, damping: 1.0}
  constraints:
    joint_position: {margin: 0.05, gain: 3}
    joint_velocity: {scale: 0.9}
)";

// The QP climbs w from the ready posture: it grows, never by a step back beyond roundoff, and
// settles (w_dot -> 0) at a local maximum or the joint limits.
TEST(ManipulabilityTask, TheQpClimbsTheManipulability) {
  auto controller = pandaController(kManipulabilityQp);
  auto* task = controller->taskAs<ManipulabilityTask>("dexterity");
  ASSERT_NE(task, nullptr);
  test_assets::PandaPlant plant;
  controller->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  const double start = task->value();
  double previous = start;
  int decreases = 0;
  for (int k = 1; k < 4000; ++k) {
    const ControlResult& result =
        controller->compute(k * 1e-3, plant.q, plant.qd, plant.tau_applied);
    ASSERT_FALSE(result.fallback_active) << k << ": " << result.message;
    plant.step(result.tau, 1e-3);
    decreases += task->value() < previous - 1e-9;
    previous = task->value();
  }
  std::printf("manipulability: start %.5f m^3, after 4 s %.5f m^3\n", start, task->value());
  EXPECT_GT(task->value(), 1.2 * start);
  EXPECT_EQ(decreases, 0);
}

void expectConfigError(const std::string& yaml, const std::string& key) {
  try {
    pandaController(yaml);
    ADD_FAILURE() << "accepted: " << yaml;
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find(key), std::string::npos) << error.what();
  }
}

TEST(TaskKindsConfig, ErrorsNameTheKey) {
  expectConfigError(R"(
qp:
  tasks:
    rel: {type: relative_pose, frame: panda_contact, relative_to_frame: no_such_frame}
)",
                    "qp.tasks.rel.relative_to_frame");
  expectConfigError(R"(
qp:
  tasks:
    rel: {type: relative_pose, frame: nope, relative_to_frame: panda_link1}
)",
                    "qp.tasks.rel.frame");
  expectConfigError(R"(
qp:
  tasks:
    rel: {type: relative_pose, frame: panda_contact, relative_to_frame: panda_link1,
          target: [0, 0, 0.1, 1, 0, 0]}
)",
                    "qp.tasks.rel.target");
  expectConfigError(R"(
qp:
  tasks:
    rel: {type: relative_pose, frame: panda_contact, relative_to_frame: panda_contact}
)",
                    "qp.tasks.rel.relative_to_frame");
  expectConfigError(R"(
qp:
  tasks:
    m: {type: manipulability, frame: no_such_frame}
)",
                    "qp.tasks.m.frame");
  expectConfigError(R"(
qp:
  tasks:
    m: {type: manipulability, frame: panda_contact, joints: [panda_joint1, elbow]}
)",
                    "qp.tasks.m.joints");
  expectConfigError(R"(
qp:
  tasks:
    m: {type: manipulability, frame: panda_contact, rows: orientation}
)",
                    "qp.tasks.m.rows");
}

// A configured target is the reference from the start (not the measured relative pose).
TEST(RelativePoseTask, ConfiguredTargetIsTheReference) {
  auto controller = pandaController(R"(
qp:
  tasks:
    rel: {type: relative_pose, frame: panda_contact, relative_to_frame: panda_link1,
          target: [0.1, 0.2, 0.3, 0, 1, 0, 0]}
)");
  const auto* task = controller->taskAs<RelativePoseTask>("rel");
  ASSERT_NE(task, nullptr);
  EXPECT_TRUE(task->reference().position.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  EXPECT_NEAR(std::abs(task->reference().orientation.x()), 1.0, 1e-12);
}

}  // namespace
}  // namespace jolt::control
