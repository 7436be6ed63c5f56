// ControllerNode with the `qp` law: CONTROL_STATUS contents, stale/re-sent states, planner
// target validation, OBJECT_POSE updates of the collision obstacles.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>

#include "controller_node.h"
#include "jolt/control/kinds/collision_avoidance.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/test_assets/counting_allocator.h"

namespace jolt::controller {
namespace {

config::Node qpConfig() {
  return config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml");
}

jolt_msgs::robot_state_t state(int64_t seq, int64_t utime) {
  jolt_msgs::robot_state_t msg{};
  msg.utime = utime;
  msg.seq = seq;
  msg.num_joints = 7;
  msg.q = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
  msg.qd.assign(7, 0.0);
  msg.tau_measured.assign(7, 0.0);
  msg.tau_commanded.assign(7, 0.0);
  return msg;
}

constexpr int kWarmUpStates = 5;
constexpr int kCountedCycles = 200;
constexpr double kPeriod = 1e-3;  // [s], the 1 kHz loop

jolt_msgs::task_target_t poseTarget(double x, double y, double z) {
  jolt_msgs::task_target_t target{};
  target.task = "ee_pose";
  target.position = {x, y, z, 0, 1, 0, 0};
  target.num_position = 7;
  target.num_velocity = 0;
  return target;
}

TEST(ControllerNodeQp, AnswersWithTheQpAndReportsStatus) {
  lcmio::Bus bus("memq://");
  ControllerNode node(qpConfig(), bus);
  ASSERT_NE(node.qp(), nullptr);
  const auto command = node.onState(state(1, 1000));
  ASSERT_TRUE(command.has_value());
  EXPECT_EQ(command->state_seq, 1);
  for (double tau : command->tau_feedforward) EXPECT_TRUE(std::isfinite(tau));
  const jolt_msgs::control_status_t& status = node.lastStatus();
  EXPECT_EQ(status.qp_status, int8_t{jolt_msgs::control_status_t::QP_OPTIMAL});
  EXPECT_FALSE(status.fallback_active);
  EXPECT_EQ(status.phase, "reach_left");
  EXPECT_GT(status.cycle_time_us, 0.0);
  ASSERT_EQ(status.num_tasks, static_cast<int>(status.task_names.size()));
  EXPECT_EQ(status.task_names[0], "ee_pose.position_m");
  EXPECT_EQ(status.num_active, static_cast<int>(status.active_rows.size()));
}

TEST(ControllerNodeQp, ResendsTheSameAnswerAndRejectsStaleStamps) {
  lcmio::Bus bus("memq://");
  ControllerNode node(qpConfig(), bus);
  const auto first = node.onState(state(1, 1000));
  const auto resent = node.onState(state(1, 1000));
  ASSERT_TRUE(first && resent);
  EXPECT_EQ(first->tau_feedforward, resent->tau_feedforward);
  EXPECT_FALSE(node.onState(state(2, 1000)).has_value());  // utime did not advance
  EXPECT_FALSE(node.onState(state(0, 500)).has_value());   // seq went back
  EXPECT_EQ(node.heartbeat().counter("rejected_state_stale_utime"), 1);
  EXPECT_EQ(node.heartbeat().counter("rejected_state_out_of_order"), 1);
  EXPECT_TRUE(node.onState(state(2, 2000)).has_value());
}

TEST(ControllerNodeQp, RejectsBadPlannerTargets) {
  lcmio::Bus bus("memq://");
  ControllerNode node(qpConfig(), bus);
  jolt_msgs::task_targets_t targets{};
  targets.utime = 0;
  targets.targets.push_back(poseTarget(0.4, 0.1, 0.4));           // fine
  targets.targets.push_back(poseTarget(std::nan(""), 0.1, 0.4));  // NaN
  targets.targets.push_back(poseTarget(2.0, 0.0, 0.4));           // outside
  jolt_msgs::task_target_t unknown = poseTarget(0.4, 0.1, 0.4);
  unknown.task = "no_such_task";
  targets.targets.push_back(unknown);
  jolt_msgs::task_target_t short_pose = poseTarget(0.4, 0.1, 0.4);
  short_pose.position.resize(3);
  short_pose.num_position = 3;
  targets.targets.push_back(short_pose);
  targets.num_targets = static_cast<int>(targets.targets.size());
  EXPECT_EQ(node.onTargets(targets), 1);
  EXPECT_EQ(node.heartbeat().counter("rejected_target_non_finite"), 1);
  EXPECT_EQ(node.heartbeat().counter("rejected_target_out_of_workspace"), 1);
  EXPECT_EQ(node.heartbeat().counter("rejected_target_unknown_task"), 1);
  EXPECT_EQ(node.heartbeat().counter("rejected_target_size"), 1);
  // The accepted target overrides the sequencer reference.
  ASSERT_TRUE(node.onState(state(1, 1000)).has_value());
  const auto* pose = node.qp()->taskAs<control::EndEffectorPoseTask>("ee_pose");
  EXPECT_TRUE(pose->reference().position.isApprox(Eigen::Vector3d(0.4, 0.1, 0.4)));
  EXPECT_EQ(node.lastStatus().rejected_messages, 4);
}

// CONTROL_STATUS pose_targets: the reference of each pose task as the QP used it this cycle
// (here a planner override, so the expected values are exact), one entry per pose task.
TEST(ControllerNodeQp, StatusCarriesThePoseTaskReferences) {
  lcmio::Bus bus("memq://");
  ControllerNode node(qpConfig(), bus);
  jolt_msgs::task_targets_t targets{};
  targets.targets.push_back(poseTarget(0.42, 0.11, 0.43));
  targets.num_targets = 1;
  ASSERT_EQ(node.onTargets(targets), 1);
  ASSERT_TRUE(node.onState(state(1, 1000)).has_value());
  const jolt_msgs::control_status_t& status = node.lastStatus();
  ASSERT_EQ(status.num_pose_targets, 1);  // panda_reach has one pose task, ee_pose
  ASSERT_EQ(status.pose_targets.size(), 1u);
  const jolt_msgs::pose_target_t& target = status.pose_targets[0];
  EXPECT_EQ(target.task, "ee_pose");
  EXPECT_EQ(target.frame, "panda_contact");
  EXPECT_NEAR(target.position[0], 0.42, 1e-12);
  EXPECT_NEAR(target.position[1], 0.11, 1e-12);
  EXPECT_NEAR(target.position[2], 0.43, 1e-12);
  EXPECT_NEAR(std::abs(target.orientation[1]), 1.0, 1e-12);  // (0, 1, 0, 0)
  EXPECT_TRUE(target.active);
  // The message encodes and decodes with the new arrays (counts consistent).
  std::vector<uint8_t> buffer(status.getEncodedSize());
  ASSERT_EQ(status.encode(buffer.data(), 0, static_cast<int>(buffer.size())),
            static_cast<int>(buffer.size()));
  jolt_msgs::control_status_t decoded{};
  ASSERT_EQ(decoded.decode(buffer.data(), 0, static_cast<int>(buffer.size())),
            static_cast<int>(buffer.size()));
  EXPECT_EQ(decoded.pose_targets[0].position[2], status.pose_targets[0].position[2]);
}

// Issue 22 defect 3: TASK_TARGETS stamped INT64_MAX never expired (target_timeout_ms compares
// the age, which is negative), and OBJECT_POSE took any stamp. Both are rejected outside
// kStampWindowUs of the state time, and a target stored before the first state (no state time
// to judge it by) is not applied when it lies in the future.
TEST(ControllerNodeQpIssue22Defect3, StampsFarFromTheStateTimeAreRejected) {
  lcmio::Bus bus("memq://");
  ControllerNode node(qpConfig(), bus);
  jolt_msgs::task_targets_t early{};
  early.utime = std::numeric_limits<int64_t>::max();
  early.targets.push_back(poseTarget(0.45, -0.1, 0.45));
  early.num_targets = 1;
  node.onTargets(early);  // before any state: stored, judged at use
  ASSERT_TRUE(node.onState(state(0, 0)).has_value());
  const auto* pose = node.qp()->taskAs<control::EndEffectorPoseTask>("ee_pose");
  EXPECT_FALSE(pose->reference().position.isApprox(Eigen::Vector3d(0.45, -0.1, 0.45)))
      << "a target stamped INT64_MAX applied";
  jolt_msgs::task_targets_t targets = early;
  targets.targets[0] = poseTarget(0.4, 0.1, 0.4);
  EXPECT_EQ(node.onTargets(targets), 0);
  targets.utime = -5'000'000;  // 5 s before the state time
  EXPECT_EQ(node.onTargets(targets), 0);
  EXPECT_EQ(node.heartbeat().counter("rejected_target_implausible_time"), 2);
  targets.utime = 0;
  EXPECT_EQ(node.onTargets(targets), 1);
  ASSERT_TRUE(node.onState(state(1, 1000)).has_value());
  EXPECT_TRUE(pose->reference().position.isApprox(Eigen::Vector3d(0.4, 0.1, 0.4)));

  jolt_msgs::object_pose_t object{};
  object.object_name = "obstacle";
  object.position[0] = 0.1;
  object.orientation[0] = 1.0;
  object.status = jolt_msgs::object_pose_t::STATUS_OK;
  object.utime = std::numeric_limits<int64_t>::max();
  EXPECT_FALSE(node.onObjectPose(object));
  EXPECT_EQ(node.heartbeat().counter("rejected_target_object_pose_time"), 1);
  object.utime = 900;
  EXPECT_TRUE(node.onObjectPose(object));
}

TEST(ControllerNodeQp, ObjectPoseMovesTheObstacle) {
  lcmio::Bus bus("memq://");
  ControllerNode node(qpConfig(), bus);
  jolt_msgs::object_pose_t pose{};
  pose.object_name = "obstacle";
  pose.position[0] = 0.1;
  pose.position[1] = 0.2;
  pose.position[2] = 0.3;
  pose.orientation[0] = 1.0;
  pose.status = jolt_msgs::object_pose_t::STATUS_OK;
  EXPECT_TRUE(node.onObjectPose(pose));
  const auto* collision = node.qp()->constraintAs<control::CollisionAvoidance>("collision");
  EXPECT_TRUE(collision->obstacles()[0].sphere.center.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  pose.status = jolt_msgs::object_pose_t::STATUS_NOT_SEEN;
  EXPECT_FALSE(node.onObjectPose(pose));
  pose.status = jolt_msgs::object_pose_t::STATUS_OK;
  pose.object_name = "unknown";
  EXPECT_FALSE(node.onObjectPose(pose));
}

// configs/vision_strike.yaml: OBJECT_POSE of the box moves the attached impact surface and is
// used by the sequencer; an attached object nobody names (a typo) stops the node at start.
TEST(ControllerNodeQp, AttachedImpactSurfacesFollowTheirObjectAndTyposAreConfigErrors) {
  const std::string path = std::string(JOLT_SOURCE_DIR) + "/configs/vision_strike.yaml";
  lcmio::Bus bus("memq://");
  {
    ControllerNode node(config::loadFile(path), bus);
    const auto* impact = node.qp()->constraintAs<control::ImpactConstraint>("impact[box_face]");
    ASSERT_NE(impact, nullptr);
    EXPECT_FALSE(impact->surfaceKnown());
    jolt_msgs::object_pose_t pose{};
    pose.object_name = "box";
    pose.position[0] = 0.7;
    pose.position[2] = 0.06;
    pose.orientation[0] = 1.0;
    pose.status = jolt_msgs::object_pose_t::STATUS_OK;
    EXPECT_TRUE(node.onObjectPose(pose));
    EXPECT_TRUE(impact->surfaceKnown());
    EXPECT_TRUE(
        impact->impactModel().contact().surface_point.isApprox(Eigen::Vector3d(0.64, 0, 0.06)));
    EXPECT_TRUE(node.sequencer()->tracksObject("box"));
  }
  YAML::Node yaml = config::resolvedFile(path);
  yaml["controller"]["qp"]["constraints"]["impact"]["contacts"][0]["object"] = "Box";
  YAML::Emitter out;
  out << yaml;
  try {
    ControllerNode node(config::loadString(out.c_str(), "typo.yaml"), bus);
    ADD_FAILURE() << "a contact attached to an unknown object was accepted";
  } catch (const config::ConfigError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("contacts[0].object"), std::string::npos) << what;
    EXPECT_NE(what.find("'Box'"), std::string::npos) << what;
  }
}

// The task-space QP law's 1 kHz step (QpController::compute with panda_reach's tasks and
// constraints as the node builds them, on memq://) does not touch the heap after warm-up
// (qp_controller.h): counted with the malloc-family counter, so Eigen temporaries count. The
// state moves along the QP's own accelerations, so task errors and active rows change.
TEST(ControllerNodeQp, TheQpLawStepDoesNotAllocateAfterWarmUp) {
  lcmio::Bus bus("memq://");
  ControllerNode node(qpConfig(), bus);
  for (int seq = 1; seq <= kWarmUpStates; ++seq) {
    ASSERT_TRUE(node.onState(state(seq, 1000 * seq)).has_value());
  }
  control::QpController& qp = *node.qp();
  const jolt_msgs::robot_state_t start = state(kWarmUpStates, 1000 * kWarmUpStates);
  Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(start.q.data(), 7);
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(7);
  Eigen::VectorXd tau_previous = node.qp()->compute(kWarmUpStates * kPeriod, q, qd, qd).tau;
  int optimal = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 1; cycle <= kCountedCycles; ++cycle) {
    const control::ControlResult& result =
        qp.compute((kWarmUpStates + cycle) * kPeriod, q, qd, tau_previous);
    optimal += result.status == qp::Status::kOptimal;
    tau_previous = result.tau;
    qd += kPeriod * result.qdd;
    q += kPeriod * qd;
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(optimal, kCountedCycles);
  EXPECT_GT(qd.norm(), 0.0);  // the arm moved: not the same problem every cycle
}

// The node's whole 1 kHz step (ControllerNode::step on memq://: checks, observer, sequencer, the
// QP law, CONTROL_STATUS, the command filled in place) after warm-up. Regression: it allocated
// 14 times per cycle (the torque vector, copies of the model's limits, a fresh robot_command_t
// with 6 vectors, the heartbeat's status string, the task-error labels rebuilt, a workspace
// warning key built before its check).
TEST(ControllerNodeQp, TheWholeNodeStepDoesNotAllocateAfterWarmUp) {
  lcmio::Bus bus("memq://");
  ControllerNode node(qpConfig(), bus);
  for (int seq = 1; seq <= kWarmUpStates; ++seq) {
    ASSERT_TRUE(node.onState(state(seq, 1000 * seq)).has_value());
  }
  std::vector<jolt_msgs::robot_state_t> states;
  for (int seq = kWarmUpStates + 1; seq <= kWarmUpStates + kCountedCycles; ++seq) {
    states.push_back(state(seq, 1000 * seq));
  }
  int answered = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (const jolt_msgs::robot_state_t& next : states) answered += node.step(next) != nullptr;
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(answered, kCountedCycles);
}

}  // namespace
}  // namespace jolt::controller
