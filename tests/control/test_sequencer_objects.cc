// Sequencer: object-relative targets (relative_to, object_seen, ik), failure holds.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "control_fixtures.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/ee_velocity_task.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/control/kinds/posture_task.h"

namespace jolt::control {
namespace {

using namespace test_fixtures;  // NOLINT(build/namespaces): the shared fixtures

// --- Sequencer: object-relative targets ------------------------------------------------------

using Plant = test_assets::PandaPlant;

TEST(SequencerObjects, PhaseRelativeToAnUnseenObjectFailsAtEntry) {
  auto controller = strikeController();
  Sequencer sequencer = sequenceFrom(R"(
- name: wait
  until: {elapsed_s: 0.005}
- name: strike
  tasks:
    ee_velocity: {target: [0.5, 0, 0], relative_to: box, weight: 100}
  until: {elapsed_s: 1}
)",
                                     *controller);
  auto* velocity = controller->taskAs<EndEffectorVelocityTask>("ee_velocity");
  const Eigen::VectorXd q = readyPosture();
  // Rejected poses do not make the object seen.
  EXPECT_THROW(
      sequencer.setObjectPose("box", boxPose(2.0 * rotationZ(10), Eigen::Vector3d(0.6, 0, 0.06))),
      std::invalid_argument);
  sequencer.update(0.0, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "wait");
  EXPECT_EQ(sequencer.failureReason(), "");
  sequencer.update(0.006, q, *controller);
  ASSERT_TRUE(sequencer.failed());
  EXPECT_EQ(sequencer.phaseName(), "failed:strike");
  EXPECT_NE(sequencer.failureReason().find("'box'"), std::string::npos)
      << sequencer.failureReason();
  EXPECT_NE(sequencer.failureReason().find("ee_velocity"), std::string::npos)
      << sequencer.failureReason();
  // Nothing of the phase was applied: the velocity task is still off, at zero, in world axes.
  EXPECT_FALSE(velocity->active());
  EXPECT_TRUE(velocity->referenceVelocity().isZero(0.0));
  EXPECT_TRUE(velocity->taskAxes().isIdentity(0.0));
  // Seeing the object afterwards does not revive the sequence.
  sequencer.setObjectPose("box", boxPose(rotationZ(10), Eigen::Vector3d(0.6, 0, 0.06)));
  sequencer.update(0.01, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "failed:strike");
  EXPECT_FALSE(velocity->active());
}

TEST(SequencerObjects, ObjectSeenWaitsForAPoseDuringThePhase) {
  auto controller = strikeController();
  Sequencer sequencer = sequenceFrom(R"(
- name: look
  until: {object_seen: box, timeout_s: 5}
  on_timeout: fail
- name: next
  until: {elapsed_s: 10}
)",
                                     *controller);
  ASSERT_EQ(sequencer.phases()[0].until.object_seen, "box");
  const Eigen::VectorXd q = readyPosture();
  const Eigen::Isometry3d pose = boxPose(rotationZ(20), Eigen::Vector3d(0.6, -0.1, 0.06));
  sequencer.setObjectPose("box", pose);  // before the phase: does not count
  sequencer.update(0.0, q, *controller);
  sequencer.update(0.001, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "look");
  sequencer.setObjectPose("cup", pose);  // another object
  sequencer.update(0.002, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "look");
  // Bad poses are rejected, naming the object, and do not count either.
  Eigen::Isometry3d nan_position = pose;
  nan_position.translation().x() = std::numeric_limits<double>::quiet_NaN();
  Eigen::Isometry3d reflected = pose;
  reflected.linear() = pose.linear() * Eigen::Vector3d(1, 1, -1).asDiagonal();
  Eigen::Isometry3d scaled = pose;
  scaled.linear() *= 1.1;
  Eigen::Isometry3d nan_rotation = pose;
  nan_rotation.linear()(0, 0) = std::numeric_limits<double>::quiet_NaN();
  for (const Eigen::Isometry3d& bad : {nan_position, reflected, scaled, nan_rotation}) {
    try {
      sequencer.setObjectPose("box", bad);
      ADD_FAILURE() << "accepted\n" << bad.matrix();
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("object 'box'"), std::string::npos) << error.what();
    }
  }
  sequencer.update(0.003, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "look");
  sequencer.setObjectPose("box", pose);
  sequencer.update(0.004, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "next");
  ASSERT_EQ(sequencer.history().size(), 2u);
  EXPECT_DOUBLE_EQ(sequencer.history()[1].second, 0.004);
}

TEST(SequencerObjects, UnseenObjectTimesOutWithAReason) {
  auto controller = strikeController();
  Sequencer sequencer = sequenceFrom(R"(
- name: look
  until: {object_seen: box, timeout_s: 0.01}
  on_timeout: fail
)",
                                     *controller);
  const Eigen::VectorXd q = readyPosture();
  for (int k = 0; k <= 20; ++k) sequencer.update(k * 1e-3, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "failed:look");
  EXPECT_NE(sequencer.failureReason().find("timeout"), std::string::npos)
      << sequencer.failureReason();
}

// Phase timeouts are recorded (the run report's verdicts count them): once per phase, whatever
// on_timeout then does (next, stay, fail); a phase that meets its criteria is not recorded.
TEST(SequencerObjects, TimedOutPhasesAreRecordedOnceEach) {
  auto controller = strikeController();
  Sequencer sequencer = sequenceFrom(R"(
- name: quick
  until: {elapsed_s: 0.002, timeout_s: 1}
- name: look
  until: {object_seen: box, timeout_s: 0.005}
- name: wait
  until: {object_seen: cup, timeout_s: 0.005}
  on_timeout: stay
)",
                                     *controller);
  const Eigen::VectorXd q = readyPosture();
  for (int k = 0; k <= 30; ++k) sequencer.update(k * 1e-3, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "wait");
  EXPECT_EQ(sequencer.timedOut(), (std::vector<std::string>{"look", "wait"}));
}

TEST(SequencerObjects, TargetsAreResolvedInTheObjectFrameWhenThePhaseBegins) {
  auto controller = strikeController();
  Sequencer sequencer = sequenceFrom(R"(
- name: look
  until: {object_seen: box}
- name: aim
  tasks:
    ee_pose: {target: [-0.2, 0.05, 0.1, 0.7071068, 0, 0.7071068, 0], relative_to: box,
              weight: 1000, duration_s: 0.5}
    ee_velocity: {target: [0.5, 0, 0], relative_to: box}
  until: {elapsed_s: 1.0}
- name: world
  tasks:
    ee_velocity: {target: [0.1, 0, 0]}
  until: {elapsed_s: 1.0}
)",
                                     *controller);
  ASSERT_EQ(sequencer.phases()[1].tasks.size(), 2u);
  EXPECT_EQ(sequencer.phases()[1].tasks[0].relative_to, "box");
  EXPECT_EQ(sequencer.phases()[2].tasks[0].relative_to, "");
  auto* pose = controller->taskAs<EndEffectorPoseTask>("ee_pose");
  auto* velocity = controller->taskAs<EndEffectorVelocityTask>("ee_velocity");
  const Eigen::VectorXd q = readyPosture();
  const Eigen::Matrix3d R = tiltedRotation();
  const Eigen::Isometry3d seen = boxPose(R, Eigen::Vector3d(0.6, -0.1, 0.06));
  sequencer.update(0.0, q, *controller);
  sequencer.setObjectPose("box", seen);
  sequencer.update(0.001, q, *controller);  // look completes, aim begins with `seen`
  ASSERT_EQ(sequencer.phaseName(), "aim");
  EXPECT_TRUE(pose->taskAxes().isApprox(R, 1e-15));
  EXPECT_TRUE(velocity->taskAxes().isApprox(R, 1e-15));
  EXPECT_TRUE(velocity->referenceVelocity().isApprox(R * Eigen::Vector3d(0.5, 0, 0), 1e-12))
      << velocity->referenceVelocity().transpose();
  // The box moves (a new OBJECT_POSE) while aiming: the phase keeps the pose it began with.
  sequencer.setObjectPose("box", boxPose(rotationZ(-40), Eigen::Vector3d(0.5, 0.2, 0.06)));
  sequencer.update(0.7, q, *controller);  // past duration_s: the reference is the goal
  ASSERT_EQ(sequencer.phaseName(), "aim");
  const Eigen::Vector3d goal_position = seen * Eigen::Vector3d(-0.2, 0.05, 0.1);
  const Eigen::Quaterniond goal_orientation(
      R * Eigen::Quaterniond(0.7071068, 0, 0.7071068, 0).normalized().toRotationMatrix());
  EXPECT_LT((pose->reference().position - goal_position).norm(), 1e-9)
      << pose->reference().position.transpose() << " vs " << goal_position.transpose();
  EXPECT_LT(pose->reference().orientation.angularDistance(goal_orientation), 1e-9);
  EXPECT_TRUE(pose->taskAxes().isApprox(R, 1e-15));
  EXPECT_TRUE(velocity->referenceVelocity().isApprox(R * Eigen::Vector3d(0.5, 0, 0), 1e-12));
  // A phase that names the task without relative_to puts it back in world axes; a task the
  // phase does not mention keeps its axes (the strike's ee_hold through `push`).
  sequencer.update(1.002, q, *controller);
  ASSERT_EQ(sequencer.phaseName(), "world");
  EXPECT_TRUE(velocity->taskAxes().isIdentity(0.0));
  EXPECT_TRUE(velocity->referenceVelocity().isApprox(Eigen::Vector3d(0.1, 0, 0), 0.0));
  EXPECT_TRUE(pose->taskAxes().isApprox(R, 1e-15));
}

TEST(SequencerObjects, WeightOnlySettingKeepsTheTaskAxes) {
  auto controller = strikeController();
  Sequencer sequencer = sequenceFrom(R"(
- name: look
  until: {object_seen: box}
- name: strike
  tasks:
    ee_hold: {target: [-0.2, 0, 0.1], relative_to: box, weight: 1000}
  until: {elapsed_s: 0.01}
- name: soften
  tasks:
    ee_hold: {weight: 500}
  until: {elapsed_s: 1}
)",
                                     *controller);
  auto* hold = controller->taskAs<EndEffectorPoseTask>("ee_hold");
  const Eigen::VectorXd q = readyPosture();
  const Eigen::Matrix3d R = rotationZ(30);
  sequencer.update(0.0, q, *controller);
  sequencer.setObjectPose("box", boxPose(R, Eigen::Vector3d(0.6, -0.1, 0.06)), 0.0);
  sequencer.update(0.001, q, *controller);
  ASSERT_EQ(sequencer.phaseName(), "strike");
  sequencer.update(0.012, q, *controller);
  ASSERT_EQ(sequencer.phaseName(), "soften");
  // Only the weight changed: the selection still frees the box's x axis, not world x.
  EXPECT_TRUE(hold->taskAxes().isApprox(R, 1e-15));
}

TEST(SequencerObjects, StalePoseFailsThePhaseAndFailureHoldsTheArm) {
  auto controller = strikeController();
  SequencerLimits limits;
  limits.max_object_age = 0.2;
  Sequencer sequencer = sequencerFromConfig(config::loadString(R"(
- name: look
  until: {object_seen: box}
- name: wait
  tasks:
    ee_velocity: {target: [0.3, 0, 0], weight: 100}
  until: {elapsed_s: 0.5}
- name: strike
  tasks:
    ee_velocity: {target: [0.5, 0, 0], relative_to: box, weight: 100}
  until: {elapsed_s: 1}
)",
                                                               "sequence.yaml"),
                                            *controller, limits);
  auto* velocity = controller->taskAs<EndEffectorVelocityTask>("ee_velocity");
  auto* pose = controller->taskAs<EndEffectorPoseTask>("ee_pose");
  const Eigen::VectorXd q = readyPosture();
  sequencer.update(0.0, q, *controller);
  sequencer.setObjectPose("box", boxPose(rotationZ(10), Eigen::Vector3d(0.6, 0, 0.06)), 0.0);
  sequencer.update(0.001, q, *controller);
  ASSERT_EQ(sequencer.phaseName(), "wait");
  EXPECT_TRUE(velocity->referenceVelocity().isApprox(Eigen::Vector3d(0.3, 0, 0), 0.0));
  // The last pose is 0.5 s old when `strike` begins (max_object_age 0.2 s): it must not start.
  sequencer.update(0.502, q, *controller);
  ASSERT_TRUE(sequencer.failed());
  EXPECT_EQ(sequencer.phaseName(), "failed:strike");
  EXPECT_NE(sequencer.failureReason().find("last seen"), std::string::npos)
      << sequencer.failureReason();
  // Failure holds the arm: no velocity target left over from `wait`, pose held where it is.
  EXPECT_TRUE(velocity->referenceVelocity().isZero(0.0));
  model::Data data(panda());
  model::forwardKinematics(panda(), data, q);
  const Eigen::Isometry3d here = model::framePose(panda(), data, pose->frame());
  EXPECT_LT((pose->reference().position - here.translation()).norm(), 1e-12);
  EXPECT_TRUE(pose->reference().velocity.isZero(0.0));
  // A fresh pose (timestamped now) would have been accepted.
  Sequencer fresh = sequencerFromConfig(config::loadString(R"(
- name: strike
  tasks:
    ee_velocity: {target: [0.5, 0, 0], relative_to: box, weight: 100}
  until: {elapsed_s: 1}
)",
                                                           "sequence.yaml"),
                                        *controller, limits);
  fresh.setObjectPose("box", boxPose(rotationZ(10), Eigen::Vector3d(0.6, 0, 0.06)), 0.9);
  fresh.update(1.0, q, *controller);
  EXPECT_EQ(fresh.phaseName(), "strike");
  EXPECT_FALSE(fresh.failed());
}

TEST(SequencerObjects, PostureFromInverseKinematicsOfAnObjectRelativePose) {
  auto controller = strikeController();
  Sequencer sequencer = sequenceFrom(R"(
- name: look
  until: {object_seen: box}
- name: get_ready
  tasks:
    posture: {ik: {task: ee_pose, relative_to: box,
                   target: [-0.1746, 0, 0.0846, 0.7329629, 0.2329629, 0.5624222, 0.3036032],
                   seed: [-1.1693, 0.7149, 0.6355, -2.6066, 2.4361, 1.5061, 1.2101]},
              duration_s: 1.0}
  until: {elapsed_s: 2}
- name: unreachable
  tasks:
    posture: {ik: {task: ee_pose, target: [3, 0, 0.5, 1, 0, 0, 0]}}
  until: {elapsed_s: 1}
)",
                                     *controller);
  auto* posture = controller->taskAs<PostureTask>("posture");
  const Eigen::VectorXd q = readyPosture();
  const Eigen::Isometry3d box = boxPose(rotationZ(12), Eigen::Vector3d(0.71, -0.13, 0.06));
  sequencer.update(0.0, q, *controller);
  sequencer.setObjectPose("box", box, 0.0);
  sequencer.update(0.001, q, *controller);
  ASSERT_EQ(sequencer.phaseName(), "get_ready");
  sequencer.update(1.5, q, *controller);  // past duration_s: the reference is the IK goal
  ASSERT_EQ(sequencer.phaseName(), "get_ready");
  model::Data data(panda());
  model::forwardKinematics(panda(), data, posture->referencePosition());
  const Eigen::Isometry3d reached =
      model::framePose(panda(), data, panda().frameId("panda_contact"));
  const Eigen::Vector3d aim = box * Eigen::Vector3d(-0.1746, 0, 0.0846);
  EXPECT_LT((reached.translation() - aim).norm(), 1e-4) << reached.translation().transpose();
  const Eigen::Matrix3d aim_rotation =
      box.linear() * Eigen::Quaterniond(0.7329629, 0.2329629, 0.5624222, 0.3036032)
                         .normalized()
                         .toRotationMatrix();
  EXPECT_LT(Eigen::AngleAxisd(reached.linear().transpose() * aim_rotation).angle(), 1e-3);
  // A pose out of reach fails the phase at entry with the residual in the reason.
  sequencer.update(2.002, q, *controller);
  ASSERT_TRUE(sequencer.failed());
  EXPECT_EQ(sequencer.phaseName(), "failed:unreachable");
  EXPECT_NE(sequencer.failureReason().find("inverse kinematics"), std::string::npos)
      << sequencer.failureReason();
  // ik belongs to posture tasks, and excludes a posture target.
  EXPECT_THROW(sequenceFrom(R"(
- name: bad
  tasks:
    ee_pose: {ik: {task: ee_pose, target: [0.5, 0, 0.5, 1, 0, 0, 0]}}
)",
                            *controller),
               config::ConfigError);
  EXPECT_THROW(sequenceFrom(R"(
- name: bad
  tasks:
    posture: {target: [0, 0, 0, -2, 0, 2, 0], ik: {task: ee_pose, target: [0.5, 0, 0.5, 1, 0, 0, 0]}}
)",
                            *controller),
               config::ConfigError);
}

TEST(SequencerObjects, StrikeAlongARotatedObjectAxisInClosedLoop) {
  auto controller = strikeController();
  Plant plant;
  model::Data data(panda());
  model::forwardKinematics(panda(), data, plant.q);
  const Eigen::Isometry3d start = model::framePose(panda(), data, contactFrame());
  const Eigen::Matrix3d R = rotationZ(30.0);
  const Eigen::Isometry3d box = boxPose(R, start.translation() + R * Eigen::Vector3d(0.2, 0, 0));
  const Eigen::Isometry3d hold_in_box = box.inverse() * start;  // hold where the hand is

  Phase look;
  look.name = "look";
  look.until.object_seen = "box";
  Phase strike;
  strike.name = "strike";
  PhaseTaskSetting hold;
  hold.task = "ee_hold";
  hold.relative_to = "box";
  hold.weight = 1000.0;
  const Eigen::Quaterniond hold_rotation(hold_in_box.linear());
  hold.target = (Eigen::VectorXd(7) << hold_in_box.translation(), hold_rotation.w(),
                 hold_rotation.x(), hold_rotation.y(), hold_rotation.z())
                    .finished();
  PhaseTaskSetting velocity;
  velocity.task = "ee_velocity";
  velocity.relative_to = "box";
  velocity.weight = 100.0;
  velocity.target = Eigen::Vector3d(0.1, 0, 0);
  PhaseTaskSetting posture;
  posture.task = "posture";
  posture.weight = 0.01;
  strike.tasks = {hold, velocity, posture};
  strike.until.elapsed_s = 10.0;
  Sequencer sequencer({look, strike}, *controller);

  auto* impact = controller->constraintAs<ImpactConstraint>("impact[box_face]");
  ASSERT_NE(impact, nullptr);
  for (int k = 0; k < 600; ++k) {
    const double time = k * 1e-3;
    if (k == 1) sequencer.setObjectPose("box", box);
    sequencer.update(time, plant.q, *controller);
    const ControlResult& result = controller->compute(
        time, plant.q, plant.qd, k == 0 ? Eigen::VectorXd() : plant.tau_applied);
    ASSERT_FALSE(result.fallback_active) << k << ": " << result.message;
    plant.step(result.tau, 1e-3);
  }
  ASSERT_EQ(sequencer.phaseName(), "strike");
  EXPECT_FALSE(impact->surfaceKnown()) << "only the sequencer was told the box pose";
  EXPECT_FALSE(impact->active());
  model::forwardKinematics(panda(), data, plant.q, plant.qd);
  const Eigen::Vector3d final_velocity =
      model::frameVelocity(panda(), data, contactFrame()).head<3>();
  const Eigen::Vector3d moved =
      R.transpose() *
      (model::framePose(panda(), data, contactFrame()).translation() - start.translation());
  // ~0.1 m/s for ~0.6 s along the box x axis (30 deg off world x), held across it.
  EXPECT_GT(moved.x(), 0.05) << moved.transpose();
  EXPECT_LT(std::abs(moved.y()), 1e-3) << moved.transpose();
  EXPECT_LT(std::abs(moved.z()), 1e-3) << moved.transpose();
  EXPECT_NEAR((R.transpose() * final_velocity).x(), 0.1, 0.01) << final_velocity.transpose();
  EXPECT_LT((R.transpose() * final_velocity).tail<2>().norm(), 0.01) << final_velocity.transpose();
}

TEST(SequencerObjects, RelativeToIsOnlyForPoseAndVelocityTasks) {
  auto controller = strikeController();
  auto configError = [&](const std::string& yaml) -> std::string {
    try {
      sequenceFrom(yaml, *controller);
    } catch (const config::ConfigError& error) {
      return error.what();
    }
    return "";
  };
  const std::string posture = configError(R"(
- name: a
  tasks:
    posture: {target: [0, -0.785, 0, -2.356, 0, 1.571, 0.785], relative_to: box}
)");
  EXPECT_NE(posture.find("relative_to"), std::string::npos) << posture;
  EXPECT_NE(posture.find("posture"), std::string::npos) << posture;
  const std::string empty = configError("- name: a\n  tasks: {ee_velocity: {relative_to: ''}}\n");
  EXPECT_NE(empty.find("relative_to"), std::string::npos) << empty;
  EXPECT_NE(empty.find("empty object name"), std::string::npos) << empty;
  const std::string typo = configError("- name: a\n  until: {object_sen: box}\n");
  EXPECT_NE(typo.find("object_sen"), std::string::npos) << typo;
  // The same check without YAML.
  Phase phase;
  phase.name = "a";
  PhaseTaskSetting setting;
  setting.task = "posture";
  setting.relative_to = "box";
  phase.tasks = {setting};
  try {
    const Sequencer rejected({phase}, *controller);
    FAIL() << "relative_to accepted on a posture task";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("relative_to"), std::string::npos) << error.what();
  }
  // Pose and velocity tasks take it, also without a target (axes only).
  EXPECT_NO_THROW(sequenceFrom(
      "- name: a\n  tasks: {ee_hold: {relative_to: box}, ee_velocity: {relative_to: box}}\n",
      *controller));
}

}  // namespace
}  // namespace jolt::control
