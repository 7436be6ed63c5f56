// Joint hold, task axes (setTaskAxes), the sequencer's object-relative targets and the impact
// surface attached to a tracked object, on the Panda model (no simulator).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/control/controller_config.h"
#include "jolt/control/impact.h"
#include "jolt/control/joint_hold.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/sequencer.h"
#include "jolt/control/tasks.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using test_assets::panda;
using test_assets::readyPosture;

JointHoldGains gains(double stiffness, double damping) {
  return {Eigen::VectorXd::Constant(7, stiffness), Eigen::VectorXd::Constant(7, damping)};
}

TEST(JointHold, CompensatesGravityAtTheHoldPosture) {
  JointHold hold(panda(), gains(100, 10));
  Eigen::VectorXd q(7);
  q << 0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8;
  model::Data data(panda());
  const Eigen::VectorXd expected = model::gravity(panda(), data, q);
  const Eigen::VectorXd tau = hold.torque(q, Eigen::VectorXd::Zero(7));  // first call holds q
  EXPECT_TRUE(tau.isApprox(expected, 1e-12)) << tau.transpose() << "\n" << expected.transpose();
  EXPECT_GT(expected.norm(), 1.0);  // the posture does load the joints
}

TEST(JointHold, SpringAndDamperPullTowardsThePosture) {
  JointHold hold(panda(), gains(100, 10));
  const Eigen::VectorXd q_hold = Eigen::VectorXd::Zero(7);
  hold.setHoldPosture(q_hold);
  model::Data data(panda());
  Eigen::VectorXd q = q_hold;
  q[0] = 0.1;
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(7);
  qd[2] = 0.5;
  const Eigen::VectorXd tau = hold.torque(q, qd);
  const Eigen::VectorXd gravity_torque = model::gravity(panda(), data, q);
  EXPECT_NEAR(tau[0] - gravity_torque[0], -10.0, 1e-9);  // K * (0 - 0.1)
  EXPECT_NEAR(tau[2] - gravity_torque[2], -5.0, 1e-9);   // -D * 0.5
}

TEST(JointHold, SaturatesAtTheEffortLimits) {
  JointHold hold(panda(), gains(1e5, 0));
  hold.setHoldPosture(Eigen::VectorXd::Zero(7));
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.5);
  const Eigen::VectorXd tau = hold.torque(q, Eigen::VectorXd::Zero(7));
  EXPECT_TRUE(hold.saturated());
  const Eigen::VectorXd limits = panda().effortLimits();
  for (int i = 0; i < 7; ++i) EXPECT_DOUBLE_EQ(std::abs(tau[i]), limits[i]) << i;
}

TEST(JointHold, RejectsNonFiniteInputAndBadGains) {
  JointHold hold(panda(), gains(1, 1));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[3] = std::numeric_limits<double>::quiet_NaN();
  try {
    hold.torque(q, Eigen::VectorXd::Zero(7));
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("joint position q[3]"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW(hold.torque(Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(7)),
               std::invalid_argument);
  JointHoldGains negative = gains(1, 1);
  negative.damping[4] = -2;
  try {
    JointHold bad(panda(), negative);
    FAIL() << "negative damping accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("damping[4] must be >= 0, got -2"), std::string::npos)
        << error.what();
  }
}

// --- requireRotation / task axes -------------------------------------------------------------

Eigen::Matrix3d rotationZ(double degrees) {
  return Eigen::AngleAxisd(degrees * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// A rotation with every axis non-trivial, so that a transpose or a half mix-up shows.
Eigen::Matrix3d tiltedRotation() {
  return rotationZ(30.0) *
         Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

int contactFrame() { return panda().frameId("panda_contact"); }

// blockdiag(R^T, R^T): world rows [linear; angular] -> task rows.
Eigen::Matrix<double, 6, 6> taskFromWorld6(const Eigen::Matrix3d& world_from_task) {
  Eigen::Matrix<double, 6, 6> B = Eigen::Matrix<double, 6, 6>::Zero();
  B.topLeftCorner<3, 3>() = world_from_task.transpose();
  B.bottomRightCorner<3, 3>() = world_from_task.transpose();
  return B;
}

// The model evaluated at a moving state, and a context for direct task / constraint updates.
struct Evaluated {
  model::Data data{panda()};
  ControlContext context;
  Evaluated(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    model::update(panda(), data, q, qd);
    context.model = &panda();
    context.data = &data;
    context.dt = 0.001;
    context.contact_torque_map.resize(panda().nv(), 0);
  }
  Evaluated(const Evaluated&) = delete;
  Evaluated& operator=(const Evaluated&) = delete;
};

Eigen::VectorXd movingQ() {
  Eigen::VectorXd q = readyPosture();
  q += (Eigen::VectorXd(7) << 0.1, 0.05, -0.1, 0.1, 0.2, -0.1, 0.3).finished();
  return q;
}

Eigen::VectorXd movingQd() {
  return (Eigen::VectorXd(7) << 0.1, -0.2, 0.15, 0.3, -0.1, 0.2, 0.05).finished();
}

// A reference off the current pose with feed-forward velocity and acceleration.
PoseReference offsetReference(const Evaluated& at) {
  const Eigen::Isometry3d pose = model::framePose(panda(), at.data, contactFrame());
  PoseReference reference;
  reference.position = pose.translation() + Eigen::Vector3d(0.03, -0.02, 0.05);
  reference.orientation =
      Eigen::Quaterniond(pose.linear()) *
      Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 1, 0).normalized()));
  reference.velocity << 0.1, -0.05, 0.02, 0.1, 0.2, -0.1;
  reference.acceleration << 0.5, 0.2, -0.3, 0.1, -0.4, 0.2;
  return reference;
}

// The world-frame pose task quantities written out: J, Jdot qd, the error e and v* - v.
struct WorldPoseRows {
  model::Matrix6Xd jacobian = model::Matrix6Xd(6, 7);
  Vector6d bias, error, velocity_error;
};

WorldPoseRows worldPoseRows(const Evaluated& at, const PoseReference& reference) {
  WorldPoseRows rows;
  model::frameJacobian(panda(), at.data, contactFrame(), rows.jacobian);
  rows.bias = model::frameJdotQd(panda(), at.data, contactFrame());
  const Eigen::Isometry3d pose = model::framePose(panda(), at.data, contactFrame());
  rows.error.head<3>() = reference.position - pose.translation();
  rows.error.tail<3>() = orientationError(reference.orientation.toRotationMatrix(), pose.linear());
  rows.velocity_error = reference.velocity - rows.jacobian * at.data.qd;
  return rows;
}

Vector6d vector6(double a, double b, double c, double d, double e, double f) {
  return (Vector6d() << a, b, c, d, e, f).finished();
}

TEST(RequireRotation, AcceptsRotationsAndNamesTheCulprit) {
  EXPECT_NO_THROW(requireRotation(Eigen::Matrix3d::Identity(), "r"));
  EXPECT_NO_THROW(requireRotation(tiltedRotation(), "r"));
  Eigen::Matrix3d nearly = tiltedRotation();
  nearly(0, 1) += 1e-9;  // well inside the 1e-6 tolerance
  EXPECT_NO_THROW(requireRotation(nearly, "r"));
  const Eigen::Matrix3d reflection = Eigen::Vector3d(1, 1, -1).asDiagonal();
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(2, 2) = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix3d shear = Eigen::Matrix3d::Identity();
  shear(0, 1) = 0.1;
  for (const Eigen::Matrix3d& bad : {Eigen::Matrix3d(1.01 * tiltedRotation()), reflection, nan,
                                     shear, Eigen::Matrix3d(Eigen::Matrix3d::Zero())}) {
    try {
      requireRotation(bad, "the thing");
      ADD_FAILURE() << "accepted\n" << bad;
    } catch (const std::invalid_argument& error) {
      EXPECT_EQ(std::string(error.what()).rfind("the thing: not a rotation", 0), 0u)
          << error.what();
    }
  }
}

TEST(TaskAxes, PoseTaskWithIdentityAxesKeepsTheWorldRows) {
  Evaluated at(movingQ(), movingQd());
  const Vector6d kp = vector6(100, 200, 300, 400, 500, 600);
  const Vector6d kd = vector6(10, 20, 30, 40, 50, 60);
  const PoseReference reference = offsetReference(at);
  EndEffectorPoseTask task("ee", panda(), contactFrame());
  task.setGains(kp, kd);
  task.setReference(reference);
  EXPECT_TRUE(task.taskAxes().isIdentity(0.0));  // the default
  task.setTaskAxes(Eigen::Matrix3d::Identity());
  task.update(at.context);
  const WorldPoseRows world = worldPoseRows(at, reference);
  const Vector6d expected =
      reference.acceleration + kd.cwiseProduct(world.velocity_error) + kp.cwiseProduct(world.error);
  EXPECT_TRUE(task.jacobian().isApprox(world.jacobian, 1e-12));
  EXPECT_TRUE(task.bias().isApprox(world.bias, 1e-12));
  EXPECT_TRUE(task.desired().isApprox(expected, 1e-12)) << task.desired().transpose() << "\n"
                                                        << expected.transpose();
  EXPECT_NEAR(task.positionError(), world.error.head<3>().norm(), 1e-12);
}

TEST(TaskAxes, PoseTaskRowsAreExpressedInTheTaskAxes) {
  Evaluated at(movingQ(), movingQd());
  const Eigen::Matrix3d R = tiltedRotation();
  const Eigen::Matrix<double, 6, 6> B = taskFromWorld6(R);
  const PoseReference reference = offsetReference(at);
  const WorldPoseRows world = worldPoseRows(at, reference);

  // Isotropic gains per half: the task rows are the world rows rotated.
  const Vector6d kp_iso = vector6(900, 900, 900, 2500, 2500, 2500);
  const Vector6d kd_iso = vector6(60, 60, 60, 100, 100, 100);
  EndEffectorPoseTask world_task("ee", panda(), contactFrame());
  EndEffectorPoseTask task("ee", panda(), contactFrame());
  for (EndEffectorPoseTask* t : {&world_task, &task}) {
    t->setGains(kp_iso, kd_iso);
    t->setReference(reference);
  }
  task.setTaskAxes(R);
  EXPECT_TRUE(task.taskAxes().isApprox(R, 0.0));
  world_task.update(at.context);
  task.update(at.context);
  EXPECT_TRUE(task.jacobian().isApprox(B * world.jacobian, 1e-12));
  EXPECT_TRUE(task.jacobian().isApprox(B * world_task.jacobian(), 1e-12));
  EXPECT_TRUE(task.bias().isApprox(B * world_task.bias(), 1e-12));
  EXPECT_TRUE(task.desired().isApprox(B * world_task.desired(), 1e-12))
      << task.desired().transpose() << "\n"
      << (B * world_task.desired()).transpose();
  EXPECT_FALSE(task.desired().isApprox(world_task.desired(), 1e-3)) << "R was not applied";
  // The reported errors are frame-independent.
  EXPECT_NEAR(task.positionError(), world_task.positionError(), 1e-12);
  EXPECT_NEAR(task.orientationErrorDeg(), world_task.orientationErrorDeg(), 1e-12);

  // Per-axis gains act on the task-axis components (rotation before the gains).
  const Vector6d kp = vector6(100, 200, 300, 400, 500, 600);
  const Vector6d kd = vector6(10, 20, 30, 40, 50, 60);
  task.setGains(kp, kd);
  task.update(at.context);
  const Vector6d expected = B * reference.acceleration + kd.cwiseProduct(B * world.velocity_error) +
                            kp.cwiseProduct(B * world.error);
  EXPECT_TRUE(task.desired().isApprox(expected, 1e-12)) << task.desired().transpose() << "\n"
                                                        << expected.transpose();
  // Back to identity: the world rows again.
  task.setTaskAxes(Eigen::Matrix3d::Identity());
  task.update(at.context);
  EXPECT_TRUE(task.jacobian().isApprox(world.jacobian, 1e-12));
}

TEST(TaskAxes, SelectionFreesTheMotionAlongTheTaskXAxis) {
  Evaluated at(movingQ(), movingQd());
  const Eigen::Matrix3d R = rotationZ(30.0);
  const Vector6d selection = vector6(0, 1, 1, 1, 1, 1);
  EndEffectorPoseTask task("ee_hold", panda(), contactFrame());
  EndEffectorPoseTask world_task("ee_hold", panda(), contactFrame());
  task.setSelection(selection);
  world_task.setSelection(selection);
  task.setTaskAxes(R);
  task.update(at.context);
  world_task.update(at.context);
  EXPECT_EQ(task.rowWeights()[0], 0.0);
  EXPECT_GT(task.rowWeights().tail<5>().minCoeff(), 0.0);
  // Row 0 is the linear motion along R's x axis.
  model::Matrix6Xd J(6, 7);
  model::frameJacobian(panda(), at.data, contactFrame(), J);
  EXPECT_TRUE(task.jacobian().row(0).isApprox(R.col(0).transpose() * J.topRows<3>(), 1e-12));
  // A joint acceleration that accelerates the frame along R's x only (no rotation) ...
  Vector6d along = Vector6d::Zero();
  along.head<3>() = R.col(0);
  const Eigen::VectorXd qdd = J.completeOrthogonalDecomposition().solve(along);
  ASSERT_TRUE((J * qdd).isApprox(along, 1e-9));
  // ... costs nothing in the task axes (only the unselected row sees it) ...
  const Eigen::VectorXd task_acceleration = task.jacobian() * qdd;
  EXPECT_NEAR(task_acceleration[0], 1.0, 1e-9);
  EXPECT_LT(task.rowWeights().cwiseProduct(task_acceleration).norm(), 1e-9);
  // ... but is penalised along world y (sin 30 deg = 0.5) with world axes.
  const Eigen::VectorXd world_acceleration = world_task.jacobian() * qdd;
  EXPECT_NEAR(world_acceleration[1], 0.5, 1e-9);
  EXPECT_GT(world_task.rowWeights().cwiseProduct(world_acceleration).norm(), 0.4);
}

TEST(TaskAxes, VelocityTaskRowsAreExpressedInTheTaskAxes) {
  Evaluated at(movingQ(), movingQd());
  const Eigen::Matrix3d R = tiltedRotation();
  model::Matrix6Xd J(6, 7);
  model::frameJacobian(panda(), at.data, contactFrame(), J);
  const Eigen::Vector3d jdot_qd = model::frameJdotQd(panda(), at.data, contactFrame()).head<3>();
  const Eigen::Vector3d velocity_target(0.5, -0.1, 0.2), acceleration_target(0.3, 0.1, -0.2);
  const Eigen::Vector3d velocity_error = velocity_target - J.topRows<3>() * at.data.qd;

  EndEffectorVelocityTask world_task("ee_velocity", panda(), contactFrame());
  EndEffectorVelocityTask task("ee_velocity", panda(), contactFrame());
  for (EndEffectorVelocityTask* t : {&world_task, &task}) {
    t->setGain(Eigen::Vector3d::Constant(30.0));
    t->setReference(velocity_target, acceleration_target);
  }
  EXPECT_TRUE(task.taskAxes().isIdentity(0.0));
  task.setTaskAxes(R);
  world_task.update(at.context);
  task.update(at.context);
  // Identity axes: the world rows.
  EXPECT_TRUE(world_task.jacobian().isApprox(J.topRows<3>(), 1e-12));
  EXPECT_TRUE(world_task.bias().isApprox(jdot_qd, 1e-12));
  EXPECT_TRUE(world_task.desired().isApprox(acceleration_target + 30.0 * velocity_error, 1e-12));
  // R: everything rotated by R^T; the reference stays world-frame, the error metric too.
  EXPECT_TRUE(task.jacobian().isApprox(R.transpose() * J.topRows<3>(), 1e-12));
  EXPECT_TRUE(task.bias().isApprox(R.transpose() * jdot_qd, 1e-12));
  EXPECT_TRUE(task.desired().isApprox(R.transpose() * world_task.desired(), 1e-12));
  EXPECT_TRUE(task.referenceVelocity().isApprox(velocity_target, 0.0));
  EXPECT_NEAR(task.errorValues()[0], velocity_error.norm(), 1e-12);
  EXPECT_NEAR(task.errorValues()[0], world_task.errorValues()[0], 1e-12);
  // Per-axis damping acts on the task-axis components.
  const Eigen::Vector3d damping(10, 20, 30);
  task.setGain(damping);
  task.update(at.context);
  const Eigen::Vector3d expected =
      R.transpose() * acceleration_target + damping.cwiseProduct(R.transpose() * velocity_error);
  EXPECT_TRUE(task.desired().isApprox(expected, 1e-12)) << task.desired().transpose() << "\n"
                                                        << expected.transpose();
}

TEST(TaskAxes, NonRotationsAreRejectedNamingTheTask) {
  EndEffectorPoseTask pose("ee_hold", panda(), contactFrame());
  EndEffectorVelocityTask velocity("ee_velocity", panda(), contactFrame());
  const Eigen::Matrix3d R = rotationZ(30.0);
  pose.setTaskAxes(R);
  velocity.setTaskAxes(R);
  Eigen::Matrix3d nan = R;
  nan(1, 0) = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix3d inf = R;
  inf(2, 2) = std::numeric_limits<double>::infinity();
  const Eigen::Matrix3d reflected = R * Eigen::Vector3d(1, -1, 1).asDiagonal();
  for (const Eigen::Matrix3d& bad : {Eigen::Matrix3d(2.0 * R), reflected, nan, inf}) {
    try {
      pose.setTaskAxes(bad);
      ADD_FAILURE() << "pose task accepted\n" << bad;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("task 'ee_hold' axes"), std::string::npos)
          << error.what();
      EXPECT_NE(std::string(error.what()).find("not a rotation"), std::string::npos)
          << error.what();
    }
    try {
      velocity.setTaskAxes(bad);
      ADD_FAILURE() << "velocity task accepted\n" << bad;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("task 'ee_velocity' axes"), std::string::npos)
          << error.what();
    }
    // A rejected matrix leaves the axes as they were.
    EXPECT_TRUE(pose.taskAxes().isApprox(R, 0.0));
    EXPECT_TRUE(velocity.taskAxes().isApprox(R, 0.0));
  }
}

// --- Sequencer: object-relative targets ------------------------------------------------------

// The strike controller of configs/vision_strike.yaml, cut down: an ee_hold with a free x row,
// a velocity task, and an impact contact attached to the box's -x face.
const char* kStrikeQp = R"(
qp:
  period_s: 0.001
  tasks:
    ee_pose:
      type: ee_pose
      frame: panda_contact
      stiffness: [900, 900, 900, 2500, 2500, 2500]
      weight: 0
    ee_hold:
      type: ee_pose
      frame: panda_contact
      stiffness: [900, 900, 900, 2500, 2500, 2500]
      selection: [0, 1, 1, 1, 1, 1]
      weight: 0
    ee_velocity: {type: ee_velocity, frame: panda_contact, damping: 30, weight: 0}
    posture:
      type: posture
      stiffness: 10
      weight: 1
      target: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
    regularisation: {type: joint_regularisation, weight: 0.001, damping: 1.0}
  constraints:
    joint_acceleration: {limits: [15, 7.5, 10, 12.5, 15, 20, 20]}
    joint_position: {margin: 0.05, gain: 3}
    joint_velocity: {scale: 0.9}
    torque: {scale: 0.95}
    impact:
      contacts:
        - name: box_face
          frame: panda_contact
          object: box
          normal: [-2, 0, 0]
          surface_point: [-0.06, 0, 0]
          restitution: 0.2
          impact_duration: 0.007
          max_impulsive_force: 2000
)";

JointHoldGains strikeHoldGains() {
  return {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Constant(7, 10.0)};
}

std::unique_ptr<QpController> strikeController() {
  static const config::Node root = config::loadString(kStrikeQp, "strike.yaml");
  return buildQpController(panda(), root["qp"], strikeHoldGains());
}

Sequencer sequenceFrom(const std::string& yaml, const QpController& controller) {
  return Sequencer::fromConfig(config::loadString(yaml, "sequence.yaml"), controller);
}

Eigen::Isometry3d boxPose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = position;
  return pose;
}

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
  Sequencer sequencer = Sequencer::fromConfig(config::loadString(R"(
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
  Sequencer fresh = Sequencer::fromConfig(config::loadString(R"(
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
  hold.position = hold_in_box.translation();
  hold.orientation = Eigen::Quaterniond(hold_in_box.linear());
  PhaseTaskSetting velocity;
  velocity.task = "ee_velocity";
  velocity.relative_to = "box";
  velocity.weight = 100.0;
  velocity.velocity = Eigen::Vector3d(0.1, 0, 0);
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

// --- Impact surface attached to an object ----------------------------------------------------

ExpectedContact padContact() {
  ExpectedContact contact;
  contact.name = "pad";
  contact.frame = contactFrame();
  contact.restitution = 0.2;
  contact.impact_duration = 0.007;
  contact.zone_distance = 0.05;
  contact.max_impulsive_force = 2000.0;
  return contact;
}

ImpactBounds padBounds() { return {panda().velocityLimits(), panda().effortLimits()}; }

struct Rows {
  Eigen::MatrixXd A;
  Eigen::VectorXd lower, upper;
};

Rows updateRows(ImpactConstraint& constraint, const Evaluated& at) {
  Rows rows;
  rows.A = Eigen::MatrixXd::Zero(constraint.numRows(), at.context.numVariables());
  rows.lower = Eigen::VectorXd::Constant(constraint.numRows(), -kInfinity);
  rows.upper = Eigen::VectorXd::Constant(constraint.numRows(), kInfinity);
  BoundSet bounds;
  bounds.reset(at.context.numVariables());
  constraint.update(at.context, rows.A, rows.lower, rows.upper, bounds);
  return rows;
}

bool allInactive(const Rows& rows) {
  return (rows.lower.array() == -kInfinity).all() && (rows.upper.array() == kInfinity).all();
}

TEST(ImpactObject, AttachedSurfaceIsInactiveUntilThePoseArrivesThenFollowsIt) {
  Evaluated at(readyPosture(), movingQd());
  // A surface 2 cm ahead of the contact point, facing it as it approaches.
  model::Matrix6Xd J(6, 7);
  model::frameJacobian(panda(), at.data, contactFrame(), J);
  const Eigen::Vector3d v = J.topRows<3>() * at.data.qd;
  ASSERT_GT(v.norm(), 0.05);
  const Eigen::Vector3d n_world = -v.normalized();
  const Eigen::Vector3d s_world =
      model::framePose(panda(), at.data, contactFrame()).translation() - 0.02 * n_world;
  const Eigen::Isometry3d T = boxPose(tiltedRotation(), s_world + Eigen::Vector3d(0.05, 0.02, 0));
  const Eigen::Vector3d s_object = T.inverse() * s_world;
  const Eigen::Vector3d n_object = T.linear().transpose() * n_world;

  ExpectedContact world_contact = padContact();
  world_contact.surface_point = s_world;
  world_contact.normal = n_world;
  ImpactConstraint fixed(panda(), world_contact, padBounds());
  const Rows fixed_rows = updateRows(fixed, at);
  ASSERT_TRUE(fixed.active()) << "the reference case must be in the zone and approaching";
  ASSERT_TRUE(fixed_rows.upper.allFinite());
  EXPECT_TRUE(fixed.surfaceKnown());
  EXPECT_EQ(fixed.attachedObject(), "");
  EXPECT_FALSE(fixed.setObjectPose("box", T)) << "not attached: nothing to move";
  EXPECT_TRUE(fixed.impactModel().contact().surface_point.isApprox(s_world, 0.0));

  // The same contact attached to the box: the world surface it was built with is ignored.
  ImpactConstraint attached(panda(), world_contact, padBounds());
  attached.attachToObject("box", s_object, 3.0 * n_object);  // normalised
  EXPECT_EQ(attached.attachedObject(), "box");
  EXPECT_FALSE(attached.surfaceKnown());
  EXPECT_TRUE(allInactive(updateRows(attached, at)));
  EXPECT_FALSE(attached.active());
  EXPECT_FALSE(attached.setObjectPose("cup", T));
  EXPECT_FALSE(attached.surfaceKnown());
  EXPECT_TRUE(allInactive(updateRows(attached, at)));

  ASSERT_TRUE(attached.setObjectPose("box", T));
  EXPECT_TRUE(attached.surfaceKnown());
  const ExpectedContact& contact = attached.impactModel().contact();
  EXPECT_LT((contact.surface_point - s_world).norm(), 1e-12) << contact.surface_point.transpose();
  EXPECT_LT((contact.normal - n_world).norm(), 1e-12) << contact.normal.transpose();
  const Rows rows = updateRows(attached, at);
  EXPECT_TRUE(attached.active());
  EXPECT_TRUE(rows.A.isApprox(fixed_rows.A, 1e-9));
  EXPECT_TRUE(rows.upper.isApprox(fixed_rows.upper, 1e-9));
  EXPECT_TRUE(rows.lower.head(14).isApprox(fixed_rows.lower.head(14), 1e-9));

  // The box moves away (surface 30 cm behind the contact point): out of the zone, inactive.
  const Eigen::Isometry3d away = Eigen::Translation3d(-0.3 * n_world) * T;
  ASSERT_TRUE(attached.setObjectPose("box", away));
  EXPECT_LT((attached.impactModel().contact().surface_point - (s_world - 0.3 * n_world)).norm(),
            1e-12);
  EXPECT_TRUE(allInactive(updateRows(attached, at)));
  EXPECT_FALSE(attached.active());
}

TEST(ImpactObject, ApproachRowWaitsForTheObjectToo) {
  Evaluated at(readyPosture(), movingQd());
  model::Matrix6Xd J(6, 7);
  model::frameJacobian(panda(), at.data, contactFrame(), J);
  const Eigen::Vector3d n_world = -(J.topRows<3>() * at.data.qd).normalized();
  ExpectedContact contact = padContact();
  contact.approach_deceleration = 5.0;
  contact.normal = n_world;
  contact.surface_point =
      model::framePose(panda(), at.data, contactFrame()).translation() - 0.2 * n_world;
  ImpactConstraint fixed(panda(), contact, padBounds());
  ImpactConstraint attached(panda(), contact, padBounds());
  attached.attachToObject("box", contact.surface_point, contact.normal);
  const Rows fixed_rows = updateRows(fixed, at);
  ASSERT_TRUE(std::isfinite(fixed_rows.lower[fixed.numRows() - 1])) << "approach row active";
  EXPECT_TRUE(allInactive(updateRows(attached, at)));
  EXPECT_FALSE(std::isfinite(attached.allowedApproachSpeed()));
  ASSERT_TRUE(attached.setObjectPose("box", Eigen::Isometry3d::Identity()));
  const Rows rows = updateRows(attached, at);
  EXPECT_NEAR(rows.lower[attached.numRows() - 1], fixed_rows.lower[fixed.numRows() - 1], 1e-9);
}

TEST(ImpactObject, BadSurfacesAreRejected) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ImpactConstraint constraint(panda(), padContact(), padBounds());
  EXPECT_THROW(constraint.attachToObject("", Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()),
               std::invalid_argument);
  EXPECT_THROW(
      constraint.attachToObject("box", Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d::UnitX()),
      std::invalid_argument);
  EXPECT_THROW(constraint.attachToObject("box", Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()),
               std::invalid_argument);
  EXPECT_EQ(constraint.attachedObject(), "") << "a rejected attachment changes nothing";
  EXPECT_TRUE(constraint.surfaceKnown());

  ImpactModel model(panda(), padContact());
  model.setSurface(Eigen::Vector3d(0.5, 0, 0.1), Eigen::Vector3d(0, 0, 4));
  EXPECT_TRUE(model.contact().normal.isApprox(Eigen::Vector3d::UnitZ(), 1e-15));
  EXPECT_TRUE(model.contact().surface_point.isApprox(Eigen::Vector3d(0.5, 0, 0.1), 0.0));
  using Surface = std::pair<Eigen::Vector3d, Eigen::Vector3d>;  // point, normal
  const std::vector<Surface> bad_surfaces = {
      {Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d::UnitX()},
      {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, kInfinity, 0)},
      {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  for (const auto& [point, normal] : bad_surfaces) {
    try {
      model.setSurface(point, normal);
      ADD_FAILURE() << "accepted " << point.transpose() << " / " << normal.transpose();
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("'pad'"), std::string::npos) << error.what();
    }
    EXPECT_TRUE(model.contact().normal.isApprox(Eigen::Vector3d::UnitZ(), 1e-15));
  }
}

TEST(ImpactObject, ConfigObjectKeyAttachesTheContact) {
  const config::Node root = config::loadString(kStrikeQp, "strike.yaml");
  const config::Node impact = root["qp"]["constraints"]["impact"];
  const std::vector<ImpactConstraintSettings> settings =
      impactConstraintsFromConfig(panda(), impact);
  ASSERT_EQ(settings.size(), 1u);
  EXPECT_EQ(settings[0].object, "box");
  EXPECT_TRUE(settings[0].contact.normal.isApprox(Eigen::Vector3d(-1, 0, 0), 1e-15));
  EXPECT_TRUE(settings[0].contact.surface_point.isApprox(Eigen::Vector3d(-0.06, 0, 0), 0.0));

  auto controller = strikeController();
  auto* constraint = controller->constraintAs<ImpactConstraint>("impact[box_face]");
  ASSERT_NE(constraint, nullptr);
  EXPECT_EQ(constraint->attachedObject(), "box");
  EXPECT_FALSE(constraint->surfaceKnown());
  const Eigen::Matrix3d R = rotationZ(30.0);
  const Eigen::Isometry3d T = boxPose(R, Eigen::Vector3d(0.6, -0.1, 0.06));
  ASSERT_TRUE(constraint->setObjectPose("box", T));
  const ExpectedContact& contact = constraint->impactModel().contact();
  EXPECT_LT((contact.surface_point - T * Eigen::Vector3d(-0.06, 0, 0)).norm(), 1e-12);
  EXPECT_LT((contact.normal - R * Eigen::Vector3d(-1, 0, 0)).norm(), 1e-12);

  // Without `object:` the contact is fixed in the world.
  const config::Node world = config::loadString(R"(
contacts:
  - {name: wall, frame: panda_contact, normal: [1, 0, 0], surface_point: [0.7, 0, 0],
     restitution: 0.2, impact_duration: 0.007}
)",
                                                "impact.yaml");
  EXPECT_EQ(impactConstraintsFromConfig(panda(), world)[0].object, "");
  const config::Node empty = config::loadString(R"(
contacts:
  - {name: wall, frame: panda_contact, normal: [1, 0, 0], surface_point: [0.7, 0, 0],
     restitution: 0.2, impact_duration: 0.007, object: ''}
)",
                                                "impact.yaml");
  try {
    impactConstraintsFromConfig(panda(), empty);
    FAIL() << "empty object accepted";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("contacts[0].object"), std::string::npos)
        << error.what();
  }
}

// The shipped scenario parses: its impact contact follows the box, its sequence waits for it.
TEST(ImpactObject, VisionStrikeConfigParses) {
  const config::Node root =
      config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/vision_strike.yaml");
  auto controller = buildQpController(panda(), root["controller"]["qp"], strikeHoldGains());
  bool attached = false;
  for (const auto& constraint : controller->constraints()) {
    if (auto* impact = dynamic_cast<ImpactConstraint*>(constraint.get())) {
      attached |= impact->attachedObject() == "box" && !impact->surfaceKnown();
    }
  }
  EXPECT_TRUE(attached);
  const Sequencer sequencer = Sequencer::fromConfig(root["controller"]["sequence"], *controller);
  ASSERT_GT(sequencer.numPhases(), 0);
  EXPECT_EQ(sequencer.phases()[0].until.object_seen, "box");
}

}  // namespace
}  // namespace jolt::control
