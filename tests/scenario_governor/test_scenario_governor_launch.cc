// The governed loop of configs/governor.yaml as real processes: tools/launch starts logger,
// controller, planner and simulator over LCM in lock-step inside tools/netns-run (the planner
// paces the simulator so each tick's targets take effect from the next state; docs/mpc.md,
// "Lock-step protocol"). Judged from the run's log: every CONTROL_STATUS optimal without
// fallback, MuJoCo clearance to the sphere and CoM margin (at the logged q) never negative, the
// goal reached, every planner tick OK, and two launches log identical ROBOT_STATE streams.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/planner_status_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>
#include <string>

#include "jolt/config/config.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/test_assets/clearance.h"
#include "jolt/test_assets/launch.h"
#include "jolt/test_assets/verdict_lines.h"
#include "planner_node.h"
#include "sim_node.h"

namespace jolt {
namespace {

namespace fs = std::filesystem;

const std::string kConfig = std::string(JOLT_SOURCE_DIR) + "/configs/governor.yaml";
constexpr double kDuration = 6.0;         // [s] of sim time
constexpr double kReachTolerance = 0.01;  // [m], as the in-process experiment

using test_assets::LaunchResult;

LaunchResult launch(const std::string& name) {
  return test_assets::launchScenario(kConfig, name, kDuration);
}

// Everything the checks need from one run's log (lcmlog.NN in log order).
struct LogMetrics {
  size_t state_hash = 0;  // ROBOT_STATE payloads, each seq once
  int states = 0;
  std::set<int64_t> state_seqs, answered_seqs;  // ROBOT_STATE seqs, ROBOT_COMMAND state_seqs
  int control_cycles = 0, qp_failures = 0, fallback_cycles = 0, relaxed_cycles = 0;
  std::string first_failure;
  int planner_ticks = 0, planner_failures = 0;
  double min_distance = std::numeric_limits<double>::infinity();
  double min_com_margin = std::numeric_limits<double>::infinity();
  double reach_time_s = -1.0, final_error = 0.0;
};

LogMetrics readLog(const fs::path& folder) {
  const config::Node root = config::loadFile(kConfig);
  // Robot model, goal and end-effector frame as the planner parses them.
  const control::ScenarioRobot robot = control::scenarioRobotFromConfig(root);
  const model::Model& model = *robot.model;
  const planner::PlannerConfig planner =
      planner::PlannerConfig::fromConfig(root, model, robot.profile);
  model::Data data(model);
  const config::Node com = root["controller"]["qp"]["constraints"]["com_half_plane"];
  const std::vector<double> normal = com.getVector("normal", 3);
  const Eigen::Vector3d com_normal(normal[0], normal[1], normal[2]);
  const double com_offset = com.get<double>("offset");
  // The scene as the simulator loads it; the logged q placed on its robot joints.
  sim::Simulator simulator(sim_node::parseConfig(root).sim);
  const mjModel* m = simulator.model();
  mjData* d = mj_makeData(m);
  mj_copyData(d, m, simulator.data());
  std::vector<int> qpos_adr;
  for (const std::string& joint : simulator.jointNames()) {
    qpos_adr.push_back(m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, joint.c_str())]);
  }

  LogMetrics metrics;
  int64_t last_seq = -1;
  test_assets::forEachLogEvent(folder, [&](const lcm::LogEvent& event) {
    if (event.channel == "ROBOT_STATE") {
      jolt_msgs::robot_state_t state;
      if (state.decode(event.data, 0, event.datalen) != event.datalen) {
        ADD_FAILURE() << "undecodable ROBOT_STATE in " << folder;
        return;
      }
      if (state.seq <= last_seq) return;  // a lock-step re-publish
      last_seq = state.seq;
      const std::string payload(static_cast<const char*>(event.data), event.datalen);
      metrics.state_hash = metrics.state_hash * 1000003u ^ std::hash<std::string>()(payload);
      ++metrics.states;
      metrics.state_seqs.insert(state.seq);
      const Eigen::Map<const Eigen::VectorXd> q(state.q.data(), model.nv());
      model::forwardKinematics(model, data, q);
      const double error =
          (model::framePose(model, data, planner.end_effector_frame).translation() -
           planner.goal.position)
              .norm();
      metrics.final_error = error;
      if (metrics.reach_time_s < 0 && error < kReachTolerance) {
        metrics.reach_time_s = 1e-6 * static_cast<double>(state.utime);
      }
      metrics.min_com_margin = std::min(
          metrics.min_com_margin, com_offset - com_normal.dot(model::centerOfMass(model, data, q)));
      for (size_t i = 0; i < qpos_adr.size(); ++i) d->qpos[qpos_adr[i]] = state.q[i];
      mj_kinematics(m, d);
      metrics.min_distance = std::min(metrics.min_distance, test_assets::obstacleClearance(m, d));
    } else if (event.channel == "ROBOT_COMMAND") {
      jolt_msgs::robot_command_t command;
      if (command.decode(event.data, 0, event.datalen) != event.datalen) return;
      metrics.answered_seqs.insert(command.state_seq);
    } else if (event.channel == "CONTROL_STATUS") {
      jolt_msgs::control_status_t status;
      if (status.decode(event.data, 0, event.datalen) != event.datalen) return;
      ++metrics.control_cycles;
      const bool failed =
          status.qp_status != jolt_msgs::control_status_t::QP_OPTIMAL || status.fallback_active;
      if (failed && metrics.first_failure.empty()) {
        metrics.first_failure =
            "seq " + std::to_string(status.state_seq) + ": " + status.qp_message;
      }
      metrics.qp_failures += failed;
      metrics.fallback_cycles += status.fallback_active;
      metrics.relaxed_cycles += status.qp_message.find("relax") != std::string::npos;
    } else if (event.channel == "PLANNER_STATUS") {
      jolt_msgs::planner_status_t status;
      if (status.decode(event.data, 0, event.datalen) != event.datalen) return;
      ++metrics.planner_ticks;
      metrics.planner_failures += status.status != jolt_msgs::planner_status_t::STATUS_OK;
    }
  });
  mj_deleteData(d);
  return metrics;
}

TEST(ScenarioGovernorLaunch, GovernedGroupIsSafeReachesTheGoalAndIsDeterministic) {
  const LaunchResult first = launch("governor_a");
  // 0: the run ended and every verdict of the scenario's expect: section passed.
  ASSERT_EQ(first.exitCode(), 0) << "see " << first.folder.string() << ".out";
  EXPECT_NE(first.report.find("verdict: PASS"), std::string::npos) << first.report;
  EXPECT_NE(first.report.find("states never answered 0, states missing from the log 0"),
            std::string::npos)
      << first.report;
  EXPECT_NE(first.report.find("no bound violated"), std::string::npos) << first.report;
  EXPECT_NE(first.report.find("fallback cycles 0"), std::string::npos) << first.report;
  const LogMetrics a = readLog(first.folder);
  std::cout << "governor launch: " << a.states << " states, " << a.control_cycles
            << " control cycles, QP failures " << a.qp_failures << " (relaxed " << a.relaxed_cycles
            << "), planner ticks " << a.planner_ticks << " (failed " << a.planner_failures
            << "), min distance " << a.min_distance * 1000 << " mm, min CoM margin "
            << a.min_com_margin * 1000 << " mm, reach " << a.reach_time_s << " s, final error "
            << a.final_error * 1000 << " mm" << std::endl;
  EXPECT_GE(a.states, static_cast<int>(kDuration * 1000));
  EXPECT_GE(a.control_cycles, static_cast<int>(kDuration * 1000));
  EXPECT_EQ(a.state_seqs, a.answered_seqs) << "a state without a command, or a stray command";
  EXPECT_EQ(a.qp_failures, 0) << a.first_failure;
  EXPECT_EQ(a.fallback_cycles, 0);
  EXPECT_GE(a.min_distance, 0.0);
  EXPECT_GE(a.min_com_margin, 0.0);
  EXPECT_GE(a.reach_time_s, 0.0) << "final error " << a.final_error;
  EXPECT_GE(a.planner_ticks, static_cast<int>((kDuration - 0.2) * 20));
  EXPECT_EQ(a.planner_failures, 0);

  const LaunchResult second = launch("governor_b");
  ASSERT_EQ(second.exitCode(), 0) << "see " << second.folder.string() << ".out";
  const LogMetrics b = readLog(second.folder);
  EXPECT_EQ(a.states, b.states);
  EXPECT_EQ(a.state_hash, b.state_hash) << "two lock-step launches logged different ROBOT_STATE";
}

// The broken variant (tests/scenarios/data/governor_obstacle_in_the_way.yaml): the sphere moved
// onto the goal, declared once in the scene, so simulator, controller and planner all see it
// there. The goal is never reached: the final panda_contact position FAILs with its measured
// distance and tools/launch exits 3 (logtool::kExitVerdictFail).
TEST(ScenarioGovernorLaunch, ObstacleOnTheGoalFailsTheGoalVerdict) {
  const LaunchResult run = test_assets::launchScenario(
      std::string(JOLT_SOURCE_DIR) + "/tests/scenarios/data/governor_obstacle_in_the_way.yaml",
      "governor_obstacle_in_the_way", kDuration);
  EXPECT_EQ(run.exitCode(), 3) << "see " << run.folder.string() << ".out";
  // [mm] held off the sphere (radius 0.08 m + safety) around the goal; the QP still tracks the
  // governor's reference, so the task error alone would not tell.
  EXPECT_GT(test_assets::measuredValue(run.report, "FAIL", "final panda_contact position"), 50.0);
  EXPECT_NE(run.report.find("verdict: FAIL"), std::string::npos) << run.report;
}

}  // namespace
}  // namespace jolt
