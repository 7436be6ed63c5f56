// A task kind added in one file (point_distance_task.cc, registered by one line) works end to
// end through the kind-neutral interfaces: built from YAML by `type:`, driven by a sequencer
// phase target and by TASK_TARGETS through the controller node, reported in CONTROL_STATUS.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "controller_node.h"
#include "jolt/control/kind.h"
#include "jolt/model/algorithms.h"
#include "jolt/test_assets/panda.h"

namespace jolt::controller {
namespace {

const Eigen::Vector3d kPoint(0.4, 0.0, 0.3);

// panda_reach.yaml with a point_distance task and a sequence driving it (edited by key).
config::Node distanceScenario(double phase_distance) {
  YAML::Node root =
      config::resolvedFile(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml");
  YAML::Node qp = root["controller"]["qp"];
  qp["tasks"]["ee_pose"]["weight"] = 0.0;  // the distance task alone moves the hand
  qp["tasks"]["near_point"] = YAML::Load(
      "{type: point_distance, frame: panda_contact, point: [0.4, 0.0, 0.3], distance: 0.5,"
      " stiffness: 50, weight: 100}");
  YAML::Node phase;
  phase["name"] = "approach";
  phase["tasks"]["near_point"]["target"].push_back(phase_distance);
  phase["until"]["elapsed_s"] = 10.0;
  root["controller"]["sequence"] = YAML::Node(YAML::NodeType::Sequence);
  root["controller"]["sequence"].push_back(phase);
  YAML::Emitter out;
  out << root;
  return config::loadString(out.c_str(), "point_distance.yaml");
}

jolt_msgs::robot_state_t stateOf(const test_assets::PandaPlant& plant, int64_t seq) {
  jolt_msgs::robot_state_t msg{};
  msg.utime = seq * 1000;
  msg.seq = seq;
  msg.num_joints = 7;
  msg.q.assign(plant.q.data(), plant.q.data() + 7);
  msg.qd.assign(plant.qd.data(), plant.qd.data() + 7);
  msg.tau_measured.assign(7, 0.0);
  msg.tau_commanded.assign(7, 0.0);
  return msg;
}

double distanceToPoint(const test_assets::PandaPlant& plant) {
  model::Data data(test_assets::panda());
  model::forwardKinematics(test_assets::panda(), data, plant.q);
  const int frame = test_assets::panda().frameId("panda_contact");
  return (model::framePose(test_assets::panda(), data, frame).translation() - kPoint).norm();
}

// Runs the node on the rigid-body plant for `steps` states from `first_seq`.
void run(ControllerNode& node, test_assets::PandaPlant& plant, int64_t first_seq, int steps) {
  for (int k = 0; k < steps; ++k) {
    const auto command = node.onState(stateOf(plant, first_seq + k));
    ASSERT_TRUE(command.has_value()) << "state " << first_seq + k << " rejected";
    const Eigen::Map<const Eigen::VectorXd> tau(command->tau_feedforward.data(), 7);
    plant.step(tau, 1e-3);
  }
}

TEST(ExampleKind, RegisteredByItsOwnFile) {
  const auto types = control::KindRegistry::global().taskTypes();
  EXPECT_NE(std::find(types.begin(), types.end(), "point_distance"), types.end());
}

TEST(ExampleKind, FromYamlThroughThePhaseTargetAndTaskTargets) {
  lcmio::Bus bus("memq://");
  ControllerNode node(distanceScenario(0.35), bus);
  test_assets::PandaPlant plant;
  const double start = distanceToPoint(plant);
  run(node, plant, 1, 3000);
  // The phase's target [0.35] was decoded by the kind and reached.
  EXPECT_NEAR(distanceToPoint(plant), 0.35, 2e-3) << "from " << start;
  bool reported = false;
  const jolt_msgs::control_status_t& status = node.lastStatus();
  for (int i = 0; i < status.num_tasks; ++i) {
    if (status.task_names[i] != "near_point.distance_m") continue;
    reported = true;
    EXPECT_NEAR(status.task_errors[i], 0.35 - distanceToPoint(plant), 1e-3);
  }
  EXPECT_TRUE(reported) << "CONTROL_STATUS lacks near_point.distance_m";

  // A planner target (TASK_TARGETS) for the same kind overrides it.
  jolt_msgs::task_targets_t targets{};
  targets.utime = 3000 * 1000;
  jolt_msgs::task_target_t target{};
  target.task = "near_point";
  target.position = {0.30};
  target.num_position = 1;
  targets.targets = {target};
  targets.num_targets = 1;
  ASSERT_EQ(node.onTargets(targets), 1);
  for (int k = 0; k < 2000; ++k) {
    targets.utime = (3001 + k) * 1000;  // fresh every cycle
    node.onTargets(targets);
    run(node, plant, 3001 + k, 1);
  }
  EXPECT_NEAR(distanceToPoint(plant), 0.30, 2e-3);

  // Its own decoding rejects what it cannot take, counted like any kind's.
  target.position = {0.3, 0.1};
  target.num_position = 2;
  targets.targets = {target};
  EXPECT_EQ(node.onTargets(targets), 0);
  EXPECT_EQ(node.heartbeat().counter("rejected_target_size"), 1);
}

TEST(ExampleKind, ItsConfigErrorsNameTheKey) {
  YAML::Node root =
      config::resolvedFile(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml");
  root["controller"]["qp"]["tasks"]["near_point"] =
      YAML::Load("{type: point_distance, frame: panda_contact, pointt: [0, 0, 0]}");
  YAML::Emitter out;
  out << root;
  lcmio::Bus bus("memq://");
  try {
    ControllerNode node(config::loadString(out.c_str(), "typo.yaml"), bus);
    FAIL() << "typo accepted";
  } catch (const config::ConfigError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("controller.qp.tasks.near_point"), std::string::npos) << what;
    EXPECT_NE(what.find("pointt"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace jolt::controller
