// ControllerNode impact detection (`controller.impact_detection`): the momentum observer on the
// measured state publishes IMPACT_EVENT once per impact and switches the sequencer to its
// post-impact phase (configs/impact_wall.yaml).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>

#include "controller_node.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/model/algorithms.h"

namespace jolt::controller {
namespace {

config::Node impactConfig() {
  return config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/impact_wall.yaml");
}

// The arm at rest at q with the sensor torque balancing gravity, joint 4 moving at `qd4`.
jolt_msgs::robot_state_t state(const model::Model& model, int64_t seq, double qd4) {
  jolt_msgs::robot_state_t msg{};
  msg.utime = 1000 * seq;
  msg.seq = seq;
  msg.num_joints = 7;
  msg.q = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
  msg.qd.assign(7, 0.0);
  msg.qd[3] = qd4;
  model::Data data(model);
  const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(msg.q.data(), 7);
  model::update(model, data, q, Eigen::VectorXd::Zero(7));
  msg.tau_measured.assign(data.bias.data(), data.bias.data() + 7);
  msg.tau_commanded = msg.tau_measured;
  return msg;
}

TEST(ControllerNodeImpact, DetectsPublishesOnceAndSwitchesToThePostImpactPhase) {
  const config::Node root = impactConfig();
  YAML::Node yaml = root.yaml();
  yaml["controller"]["sequence"][0]["on_impact"] = "retreat";  // jump from pre_position
  // The pad corner at the ready pose is ~0.4 m from the wall plane: inside a 0.6 m zone.
  yaml["controller"]["qp"]["constraints"]["impact"]["contacts"][0]["zone_distance"] = 0.6;
  lcmio::Bus bus("memq://");
  int received = 0;
  jolt_msgs::impact_event_t event{};
  bus.subscribe<jolt_msgs::impact_event_t>(
      "IMPACT_EVENT", [&](const jolt_msgs::impact_event_t& msg, const lcmio::ReceiveInfo&) {
        ++received;
        event = msg;
      });
  ControllerNode node(root, bus);
  ASSERT_NE(node.observer(), nullptr);
  EXPECT_DOUBLE_EQ(node.config().impact_detection->gain, 200.0);
  EXPECT_DOUBLE_EQ(node.config().impact_detection->threshold, 2.0);
  int64_t seq = 1;
  for (; seq <= 20; ++seq) ASSERT_TRUE(node.onState(state(node.model(), seq, 0.0)));
  EXPECT_EQ(node.impactEventCount(), 0);
  EXPECT_LT(node.observer()->residualNorm(), 0.1);
  EXPECT_EQ(node.lastStatus().phase, "pre_position");
  // A velocity jump without a torque that explains it: an external impulse.
  ASSERT_TRUE(node.onState(state(node.model(), seq++, 0.3)));
  EXPECT_EQ(node.impactEventCount(), 1);
  EXPECT_GT(node.observer()->residualNorm(), 5.0);
  EXPECT_EQ(node.lastStatus().phase, "retreat");
  // The residual stays high for a few samples: still one event.
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(node.onState(state(node.model(), seq++, 0.3)));
  EXPECT_EQ(node.impactEventCount(), 1);
  while (bus.handleOnce(std::chrono::milliseconds(10))) {
  }
  ASSERT_EQ(received, 1);
  EXPECT_EQ(event.state_seq, 21);
  EXPECT_EQ(event.num_joints, 7);
  EXPECT_DOUBLE_EQ(event.threshold, 2.0);
  EXPECT_GT(event.residual_norm, 5.0);
  ASSERT_EQ(event.residual.size(), 7u);
  ASSERT_EQ(event.predicted_velocity_jump.size(), 7u);
  // Attributed to the wall (the only contact in its zone) with its predicted jump: at rest the
  // QP's qdd of the previous cycle is small, and so is the predicted jump, but it is finite.
  EXPECT_EQ(event.contact, "wall");
  for (double v : event.predicted_velocity_jump) EXPECT_TRUE(std::isfinite(v));
}

TEST(ControllerNodeImpact, NoObserverWithoutTheSectionAndBadKeysAreNamed) {
  {
    const config::Node root = impactConfig();
    YAML::Node yaml = root.yaml();
    yaml["controller"].remove("impact_detection");
    lcmio::Bus bus("memq://");
    ControllerNode node(root, bus);
    EXPECT_EQ(node.observer(), nullptr);
  }
  const config::Node root = impactConfig();
  YAML::Node yaml = root.yaml();
  yaml["controller"]["impact_detection"]["treshold"] = 3;
  lcmio::Bus bus("memq://");
  try {
    ControllerNode node(root, bus);
    FAIL() << "expected a ConfigError";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("treshold"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace jolt::controller

namespace jolt::controller {
namespace {

// Online identification (issue 21): a synthetic hit of the wall contact's point (the pad corner
// at the ready pose moving along -n at kApproach, then its normal velocity rising to
// +kRestitution x kApproach over four samples): the node's ImpactIdentifier estimates e and the
// phase from the measured state and the residual, CONTROL_STATUS carries them, and with
// `robust.identify` the wall narrows its set to the estimate widened by the margins.
constexpr double kApproach = 0.3;  // [m/s]
constexpr double kRestitution = 0.2;

// The joint velocity moving the wall contact point at unit speed towards the wall (min norm).
Eigen::VectorXd towardsTheWall(const model::Model& model, const Eigen::VectorXd& q) {
  model::Data data(model);
  model::forwardKinematics(model, data, q);
  const int frame = model.frameId("panda_contact");
  model::Matrix6Xd J(6, model.nv());
  model::frameJacobian(model, data, frame, J);
  const Eigen::Vector3d r =
      model::framePose(model, data, frame).linear() * Eigen::Vector3d(0.04, -0.04, 0.0);
  Eigen::Matrix3d r_cross;
  r_cross << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  const Eigen::MatrixXd Jp = J.topRows<3>() - r_cross * J.bottomRows<3>();
  const Eigen::Vector3d direction(1.0, 0.0, 0.0);  // -n of the wall
  return Jp.transpose() * (Jp * Jp.transpose()).ldlt().solve(direction);
}

jolt_msgs::robot_state_t movingState(const model::Model& model, int64_t seq,
                                     const Eigen::VectorXd& qd) {
  jolt_msgs::robot_state_t msg = state(model, seq, 0.0);
  msg.qd.assign(qd.data(), qd.data() + qd.size());
  return msg;
}

jolt_msgs::control_status_t hitTheWall(bool identify, const control::ImpactConstraint** wall,
                                       std::unique_ptr<ControllerNode>* node_out, lcmio::Bus& bus) {
  const config::Node root = impactConfig();
  YAML::Node yaml = root.yaml();
  YAML::Node contact = yaml["controller"]["qp"]["constraints"]["impact"]["contacts"][0];
  contact["zone_distance"] = 0.6;
  contact["robust"] = YAML::Load(
      "{restitution: [0.0, 0.6], impact_duration: [0.003, 0.015], restitution_margin: 0.03, "
      "duration_margin: 0.001, identification_window: 1}");
  contact["robust"]["identify"] = identify;
  auto node = std::make_unique<ControllerNode>(root, bus);
  for (const auto& constraint : node->qp()->constraints()) {
    if (!*wall) *wall = dynamic_cast<const control::ImpactConstraint*>(constraint.get());
  }
  const Eigen::VectorXd q =
      Eigen::Map<const Eigen::VectorXd>(state(node->model(), 0, 0.0).q.data(), node->model().nv());
  const Eigen::VectorXd u = towardsTheWall(node->model(), q);
  int64_t seq = 1;
  for (; seq <= 20; ++seq)
    EXPECT_TRUE(node->onState(movingState(node->model(), seq, kApproach * u)));
  EXPECT_EQ(node->impactEventCount(), 0);
  // v_n: -0.3 (before) -> -0.1, 0, +0.04, +0.06, +0.06 (the restitution is over).
  for (double v_n : {-0.1, 0.0, 0.04, 0.06, 0.06, 0.06}) {
    EXPECT_TRUE(node->onState(movingState(node->model(), seq++, -v_n * u)));
  }
  EXPECT_EQ(node->impactEventCount(), 1);
  const jolt_msgs::control_status_t status = node->lastStatus();
  *node_out = std::move(node);
  return status;
}

TEST(ControllerNodeImpact, IdentifiesTheImpactAndNarrowsTheWallSet) {
  lcmio::Bus bus("memq://");
  const control::ImpactConstraint* wall = nullptr;
  std::unique_ptr<ControllerNode> node;
  const jolt_msgs::control_status_t status = hitTheWall(true, &wall, &node, bus);
  ASSERT_NE(wall, nullptr);
  EXPECT_EQ(status.impacts_identified, 1);
  EXPECT_EQ(status.impacts_rejected, 0);
  EXPECT_EQ(status.identified_contact, "wall");
  EXPECT_NEAR(status.identified_restitution, kRestitution, 1e-3);
  // Before = seq 20, the first sample with the contact torque seq 21, end = seq 25 (the first
  // sample no longer rising): 5 state periods.
  EXPECT_EQ(status.identified_utime_start, 21000);
  EXPECT_EQ(status.identified_utime_end, 25000);
  EXPECT_NEAR(status.identified_impact_duration, 0.005, 1e-12);
  EXPECT_NEAR(status.identified_normal_velocity_before, -kApproach, 1e-3);
  EXPECT_TRUE(status.identified_learned);
  // The estimate +- the margins, inside the configured set.
  EXPECT_NEAR(status.restitution_set[0], kRestitution - 0.03, 1e-3);
  EXPECT_NEAR(status.restitution_set[1], kRestitution + 0.03, 1e-3);
  EXPECT_NEAR(status.impact_duration_set[0], 0.004, 1e-9);
  EXPECT_NEAR(status.impact_duration_set[1], 0.006, 1e-9);
  EXPECT_NEAR(wall->uncertainty()->restitution[1], kRestitution + 0.03, 1e-3);
  EXPECT_EQ(wall->observedImpacts(), 1);
}

TEST(ControllerNodeImpact, PublishesTheEstimateButKeepsTheSetWithoutIdentify) {
  lcmio::Bus bus("memq://");
  const control::ImpactConstraint* wall = nullptr;
  std::unique_ptr<ControllerNode> node;
  const jolt_msgs::control_status_t status = hitTheWall(false, &wall, &node, bus);
  ASSERT_NE(wall, nullptr);
  EXPECT_EQ(status.impacts_identified, 1);
  EXPECT_NEAR(status.identified_restitution, kRestitution, 1e-3);
  EXPECT_FALSE(status.identified_learned);
  EXPECT_DOUBLE_EQ(status.restitution_set[0], 0.0);
  EXPECT_DOUBLE_EQ(status.restitution_set[1], 0.6);
  EXPECT_EQ(wall->observedImpacts(), 0);
}

}  // namespace
}  // namespace jolt::controller
