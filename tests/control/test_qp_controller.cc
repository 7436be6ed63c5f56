// The QP controller on the Panda model, closed-loop against the model's own forward dynamics
// (no simulator): interfaces, stacking, limits, naming of blocking rows, fallback, sequencer.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>

#include "control_fixtures.h"
#include "jolt/config/config.h"
#include "jolt/control/kinds/collision_avoidance.h"
#include "jolt/control/kinds/contact_constraint.h"
#include "jolt/control/kinds/contact_force_task.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/posture_task.h"
#include "jolt/control/pose_reference.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/sequencer.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/test_assets/panda.h"
#include "jolt/test_assets/panda_profile.h"

namespace jolt::control {
namespace {

using test_assets::panda;
using test_assets::pandaProfile;
using test_assets::readyPosture;

config::Node controllerSection() {
  static const config::Node root =
      config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml");
  return root["controller"];
}

JointHoldGains holdGains() {
  return {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Constant(7, 10.0)};
}

std::unique_ptr<QpController> makeController() {
  return buildQpController(panda(), controllerSection()["qp"], holdGains(), pandaProfile(),
                           test_fixtures::reachScene());
}

using Plant = test_assets::PandaPlant;

TEST(QpController, TorqueIsTheInverseDynamicsOfTheSolution) {
  auto controller = makeController();
  Plant plant;
  plant.qd[1] = 0.3;
  const ControlResult& result = controller->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  ASSERT_EQ(result.status, qp::Status::kOptimal) << result.message;
  EXPECT_FALSE(result.fallback_active);
  model::Data data(panda());
  const Eigen::VectorXd expected =
      model::inverseDynamics(panda(), data, plant.q, plant.qd, result.qdd);
  EXPECT_TRUE(result.tau.isApprox(expected, 1e-9)) << result.tau.transpose();
  EXPECT_EQ(controller->numRows(), 7 /*torque*/ + 7 /*torque rate*/ + 10 * 3 -
                                       1 /*collision pairs*/ + 20 /*self-collision pairs*/);
}

// Joint friction (qp.joint_friction) enters the bias: the torque is the inverse dynamics of the
// solution plus viscous .* qd + coulomb .* tanh(qd / v_c); bad coefficients are named.
TEST(QpController, JointFrictionIsCompensatedFeedForward) {
  YAML::Node qp = YAML::Clone(controllerSection()["qp"].yaml());
  qp["joint_friction"] = YAML::Load("{viscous: 0.2, coulomb: [0.1, 0.1, 0.1, 0.1, 0.3, 0.3, 0.3]}");
  YAML::Emitter out;
  out << qp;
  const config::Node section = config::loadString(out.c_str(), "friction.yaml");
  auto controller =
      buildQpController(panda(), section, holdGains(), pandaProfile(), test_fixtures::reachScene());
  Plant plant;
  plant.qd << 0.3, -0.2, 0.0, 0.1, 0.5, -0.005, 0.05;
  const ControlResult& result = controller->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  ASSERT_EQ(result.status, qp::Status::kOptimal) << result.message;
  model::Data data(panda());
  Eigen::VectorXd expected = model::inverseDynamics(panda(), data, plant.q, plant.qd, result.qdd);
  Eigen::VectorXd coulomb(7);
  coulomb << 0.1, 0.1, 0.1, 0.1, 0.3, 0.3, 0.3;
  expected.array() += 0.2 * plant.qd.array() + coulomb.array() * (plant.qd.array() / 0.01).tanh();
  EXPECT_TRUE(result.tau.isApprox(expected, 1e-9)) << result.tau.transpose() << "\n"
                                                   << expected.transpose();
  // Without friction the same state gives the plain inverse dynamics.
  auto plain = makeController();
  const ControlResult& plain_result = plain->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  EXPECT_TRUE(plain_result.tau.isApprox(
      model::inverseDynamics(panda(), data, plant.q, plant.qd, plain_result.qdd), 1e-9));
  QpControllerOptions options;
  options.friction.coulomb = Eigen::VectorXd::Constant(7, -0.1);
  EXPECT_THROW(QpController(panda(), options), std::invalid_argument);
  options.friction.coulomb = Eigen::VectorXd::Constant(3, 0.1);
  EXPECT_THROW(QpController(panda(), options), std::invalid_argument);
  options.friction.coulomb.resize(0);
  options.friction.coulomb_velocity = 0.0;
  EXPECT_THROW(QpController(panda(), options), std::invalid_argument);
}

TEST(QpController, ReachesAPoseInClosedLoop) {
  auto controller = makeController();
  auto* pose = controller->taskAs<EndEffectorPoseTask>("ee_pose");
  ASSERT_NE(pose, nullptr);
  Plant plant;
  controller->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  PoseReference target;
  target.position = pose->currentPose().translation() + Eigen::Vector3d(0.05, 0.1, -0.05);
  target.orientation = Eigen::Quaterniond(pose->currentPose().linear()) *
                       Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));
  pose->setReference(target);
  for (int k = 0; k < 3000; ++k) {
    const ControlResult& result = controller->compute(
        k * 1e-3, plant.q, plant.qd, k == 0 ? Eigen::VectorXd() : plant.tau_applied);
    ASSERT_FALSE(result.fallback_active) << k << ": " << result.message;
    plant.step(result.tau, 1e-3);
  }
  EXPECT_LT(pose->positionError(), 1e-4);
  EXPECT_LT(pose->orientationErrorDeg(), 0.05);
}

TEST(QpController, JointLimitsHoldWhileTheTargetPullsBeyondThem) {
  auto controller = makeController();
  auto* posture = controller->taskAs<PostureTask>("posture");
  controller->task("ee_pose")->setWeight(0.0);
  posture->setWeight(100.0);
  Plant plant;
  Eigen::VectorXd beyond = readyPosture();
  beyond[3] = 0.5;  // joint 4 upper limit is -0.0698
  beyond[0] = 4.0;  // joint 1 upper limit is 2.8973
  posture->setReference(beyond);
  const Eigen::VectorXd q_max = panda().upperPositionLimits();
  const Eigen::VectorXd qd_max = panda().velocityLimits();
  const Eigen::VectorXd tau_max = panda().effortLimits();
  bool position_bound_active = false;
  for (int k = 0; k < 4000; ++k) {
    const ControlResult& result = controller->compute(
        k * 1e-3, plant.q, plant.qd, k == 0 ? Eigen::VectorXd() : plant.tau_applied);
    ASSERT_FALSE(result.fallback_active) << k << ": " << result.message;
    for (const std::string* row : result.active_rows) {
      position_bound_active |= *row == "joint_position[panda_joint4]";
    }
    plant.step(result.tau, 1e-3);
    for (int i = 0; i < 7; ++i) {
      ASSERT_LE(plant.q[i], q_max[i]) << "joint " << i << " step " << k;
      ASSERT_LE(std::abs(plant.qd[i]), qd_max[i]) << "joint " << i << " step " << k;
      ASSERT_LE(std::abs(result.tau[i]), tau_max[i]) << "joint " << i << " step " << k;
    }
  }
  EXPECT_TRUE(position_bound_active);
  EXPECT_NEAR(plant.q[3], q_max[3] - 0.05, 0.01);  // parked at the margin
}

// A constraint written outside the library: it plugs in without touching the controller, and
// when it conflicts with the acceleration limits the failing rows are named and the fallback
// holds.
class ImpossibleAcceleration : public Constraint {
 public:
  ImpossibleAcceleration() : Constraint("impossible") { row_names_ = {"impossible[joint1]"}; }
  void update(const ControlContext&, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd>, BoundSet&) override {
    A(0, 0) = 1.0;
    lower[0] = 100.0;  // qdd1 >= 100, beyond the 15 rad/s^2 limit
  }
};

TEST(QpController, InfeasibleQpNamesTheRowsAndFallsBack) {
  auto controller = makeController();
  controller->addConstraint(std::make_unique<ImpossibleAcceleration>());
  Plant plant;
  plant.qd[0] = 0.2;
  const ControlResult& result = controller->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  EXPECT_EQ(result.status, qp::Status::kInfeasible);
  EXPECT_TRUE(result.fallback_active);
  std::vector<std::string> names;
  for (const std::string* row : result.active_rows) names.push_back(*row);
  EXPECT_NE(std::find(names.begin(), names.end(), "impossible[joint1]"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "joint_acceleration[panda_joint1]"), names.end())
      << ::testing::PrintToString(names);
  // The fallback: damped hold with gravity compensation.
  model::Data data(panda());
  const Eigen::VectorXd gravity = model::gravity(panda(), data, plant.q);
  EXPECT_NEAR(result.tau[0], gravity[0] - 10.0 * 0.2, 1e-9);
  EXPECT_TRUE(result.tau.allFinite());
}

TEST(QpController, TorqueRateIsRelaxedBeforeFallingBack) {
  auto controller = makeController();
  Plant plant;
  // A previous torque far from gravity compensation: holding the rate is impossible because
  // the accelerations it implies violate the acceleration bounds.
  Eigen::VectorXd previous = Eigen::VectorXd::Zero(7);
  previous[1] = 80.0;
  const ControlResult& result = controller->compute(0.0, plant.q, plant.qd, previous);
  EXPECT_EQ(result.status, qp::Status::kOptimal) << result.message;
  EXPECT_TRUE(result.relaxed);
  EXPECT_FALSE(result.fallback_active);
  EXPECT_NE(result.message.find("relaxed"), std::string::npos);
}

TEST(QpController, RejectsNonFiniteState) {
  auto controller = makeController();
  Eigen::VectorXd q = readyPosture();
  q[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(controller->compute(0.0, q, Eigen::VectorXd::Zero(7), Eigen::VectorXd()),
               std::invalid_argument);
}

TEST(QpController, CollisionCbfKeepsTheHandOutOfTheSphere) {
  auto controller = makeController();
  auto* pose = controller->taskAs<EndEffectorPoseTask>("ee_pose");
  auto* collision = controller->constraintAs<CollisionAvoidance>("collision");
  ASSERT_NE(collision, nullptr);
  Plant plant;
  controller->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  // Put the obstacle 12 cm in front of the hand along the motion, aim 12 cm beyond it.
  const Eigen::Vector3d start = pose->currentPose().translation();
  const Eigen::Vector3d direction(0, 1, 0);
  collision->setObstaclePose("obstacle",
                             Eigen::Isometry3d(Eigen::Translation3d(start + 0.2 * direction)));
  PoseReference target;
  target.position = start + 0.35 * direction;
  target.orientation = Eigen::Quaterniond(pose->currentPose().linear());
  pose->setReference(target);
  double closest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3000; ++k) {
    const ControlResult& result = controller->compute(
        k * 1e-3, plant.q, plant.qd, k == 0 ? Eigen::VectorXd() : plant.tau_applied);
    ASSERT_FALSE(result.fallback_active) << k << ": " << result.message;
    plant.step(result.tau, 1e-3);
    closest = std::min(closest, collision->minimumDistance());
  }
  EXPECT_GT(closest, 0.0);
  EXPECT_LT(closest, 0.05);  // it did press towards the sphere
}

TEST(QpController, FrictionConeContactForcesEnterTheTorque) {
  auto controller = makeController();
  ContactPoint pad;
  pad.name = "pad";
  pad.frame = panda().frameId("panda_contact");
  pad.normal = Eigen::Vector3d(0, 0, 1);  // the environment pushes the pad up
  pad.friction = 0.5;
  pad.max_normal_force = 30.0;
  controller->setContactPoints({pad});
  controller->addConstraint(std::make_unique<ContactConstraint>(panda(), std::vector{pad}));
  auto force_task = std::make_unique<ContactForceTask>("pad_force", panda(), "pad");
  force_task->setTarget(Eigen::Vector3d(0, 0, 20.0));
  force_task->setWeight(1.0);
  controller->addTask(std::move(force_task));
  controller->setEstablishedContacts({"pad"});
  Plant plant;
  const ControlResult& result = controller->compute(0.0, plant.q, plant.qd, Eigen::VectorXd());
  ASSERT_EQ(result.status, qp::Status::kOptimal) << result.message;
  ASSERT_EQ(result.lambda.size(), 4);
  EXPECT_GE(result.lambda.minCoeff(), -1e-9);
  const Eigen::Vector3d force = frictionConeGenerators(pad.normal, pad.friction) * result.lambda;
  EXPECT_NEAR(force.z(), 20.0, 0.5);
  model::Data data(panda());
  model::update(panda(), data, plant.q, plant.qd);
  model::Matrix6Xd J(6, 7);
  model::frameJacobian(panda(), data, pad.frame, J);
  const Eigen::VectorXd expected =
      data.mass_matrix * result.qdd + data.bias - J.topRows<3>().transpose() * force;
  EXPECT_TRUE(result.tau.isApprox(expected, 1e-9));
  // The contact point does not accelerate.
  const Eigen::Vector3d contact_acceleration =
      J.topRows<3>() * result.qdd + model::frameJdotQd(panda(), data, pad.frame).head<3>();
  EXPECT_LT(contact_acceleration.norm(), 1e-6);
}

TEST(Sequencer, RunsPhasesOnCompletionCriteria) {
  auto controller = makeController();
  const config::Node sequence = config::loadString(R"(
- name: approach
  tasks:
    ee_pose: {target: [0.45, 0.15, 0.45, 0, 1, 0, 0], duration_s: 1.0}
  until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1, settle_s: 0.2,
          timeout_s: 5}
- name: wait
  until: {elapsed_s: 0.3}
- name: retreat
  tasks:
    ee_pose: {target: [0.4, 0.25, 0.5, 0, 1, 0, 0]}
  until: {ee_position_error_below: 0.002, settle_s: 0.1, timeout_s: 5}
)",
                                                   "sequence.yaml");
  Sequencer sequencer = sequencerFromConfig(sequence, *controller);
  Plant plant;
  auto* pose = controller->taskAs<EndEffectorPoseTask>("ee_pose");
  for (int k = 0; k < 8000 && !sequencer.finished(); ++k) {
    const double time = k * 1e-3;
    sequencer.update(time, plant.q, *controller);
    const ControlResult& result = controller->compute(
        time, plant.q, plant.qd, k == 0 ? Eigen::VectorXd() : plant.tau_applied);
    ASSERT_FALSE(result.fallback_active) << k << ": " << result.message;
    plant.step(result.tau, 1e-3);
  }
  ASSERT_TRUE(sequencer.finished()) << sequencer.phaseName();
  ASSERT_EQ(sequencer.history().size(), 3u);
  EXPECT_EQ(sequencer.history()[1].first, "wait");
  EXPECT_NEAR(sequencer.history()[2].second - sequencer.history()[1].second, 0.3, 2e-3);
  EXPECT_LT((pose->currentPose().translation() - Eigen::Vector3d(0.4, 0.25, 0.5)).norm(), 0.002);
  EXPECT_LT(sequencer.history()[2].second, 2.5);  // approach ended on its criteria
}

TEST(Sequencer, ConfigErrorsNameTheKey) {
  auto controller = makeController();
  try {
    sequencerFromConfig(
        config::loadString("- name: a\n  tasks: {nope: {target: [1, 2, 3]}}\n", "bad.yaml"),
        *controller);
    FAIL() << "unknown task accepted";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("nope"), std::string::npos) << error.what();
  }
  try {
    sequencerFromConfig(
        config::loadString("- name: a\n  tasks: {ee_pose: {target: [1, 2]}}\n", "bad.yaml"),
        *controller);
    FAIL() << "short target accepted";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("[0].tasks.ee_pose.target"), std::string::npos)
        << error.what();
  }
}

// Issue 16: a phase of a robot with several hands waits for every pose task it lists
// (`until.pose_tasks`); `pose_task` and `pose_tasks` together are an error naming the key.
TEST(Sequencer, PoseTasksWaitForEveryHand) {
  const config::Node qp = config::loadString(R"(
tasks:
  first: {type: ee_pose, frame: panda_contact}
  second: {type: ee_pose, frame: panda_link7}
)",
                                             "two_hands.yaml");
  auto controller = buildQpController(panda(), qp, holdGains(), pandaProfile());
  const Sequencer sequencer = sequencerFromConfig(
      config::loadString("- name: a\n  until: {ee_position_error_below: 0.002, "
                         "ee_orientation_error_below_deg: 1, pose_tasks: [first, second]}\n",
                         "sequence.yaml"),
      *controller);
  std::vector<std::string> errors;
  for (const auto& criterion : sequencer.phases()[0].until.errors_below) {
    errors.push_back(criterion.label);
  }
  EXPECT_EQ(errors, (std::vector<std::string>{"first.position_m", "first.orientation_deg",
                                              "second.position_m", "second.orientation_deg"}));
  try {
    sequencerFromConfig(config::loadString("- name: a\n  until: {ee_position_error_below: 0.002, "
                                           "pose_task: first, pose_tasks: [second]}\n",
                                           "bad.yaml"),
                        *controller);
    FAIL() << "pose_task and pose_tasks accepted together";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("[0].until.pose_tasks"), std::string::npos)
        << error.what();
  }
}

TEST(ControllerConfig, ErrorsNameTheKey) {
  const config::Node root = config::loadString(R"(
qp:
  tasks:
    ee_pose: {type: ee_pose, frame: no_such_frame}
)",
                                               "bad.yaml");
  try {
    buildQpController(panda(), root["qp"], holdGains(), pandaProfile());
    FAIL();
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("qp.tasks.ee_pose.frame"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace jolt::control
