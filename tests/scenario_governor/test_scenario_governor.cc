// The governor experiment (seed 000 section 3, Fig. 3; configs/governor.yaml): the Panda
// end-effector goes to a target behind a sphere while its CoM stays behind a plane. The same
// QP controller (obstacle and CoM rows inserted inside their margins) runs in lock-step with the
// MuJoCo simulator twice: reactive (the planner passes the goal straight through) and governed
// (the MPC reference governor sends the targets). Judged on the simulator's state: clearance to
// the sphere from the MuJoCo geoms, CoM margin from the robot model at the simulated q.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "controller_node.h"
#include "jolt/logtool/plot.h"
#include "jolt/model/algorithms.h"
#include "jolt/test_assets/clearance.h"
#include "jolt/test_assets/experiment.h"
#include "planner_node.h"
#include "sim_node.h"

namespace jolt {
namespace {

// JOLT_GOVERNOR_CONFIG overrides the scenario (tuning aid).
const std::string kConfig = std::getenv("JOLT_GOVERNOR_CONFIG")
                                ? std::getenv("JOLT_GOVERNOR_CONFIG")
                                : std::string(JOLT_SOURCE_DIR) + "/configs/governor.yaml";
constexpr double kDuration = 6.0;         // [s] of sim time per run
constexpr double kReachTolerance = 0.01;  // [m]
constexpr int kPlotPeriod = 10;           // control cycles between plotted samples
constexpr double kMm = 1000.0;            // [mm/m]

struct RunMetrics {
  std::string name;
  int qp_failures = 0;  // control cycles not optimal (fallback or relaxed)
  int fallback_cycles = 0;
  double first_failure_s = -1.0;
  std::string first_failure_rows, first_failure_message;
  double min_distance = std::numeric_limits<double>::infinity();
  double min_com_margin = std::numeric_limits<double>::infinity();
  double reach_time_s = -1.0;  // first time within kReachTolerance of the goal
  double final_error = 0.0;
  int planner_ticks = 0, planner_failures = 0;
  std::vector<double> solve_us;
  double max_slack = 0.0;
  int bound_flags = 0;
  std::vector<double> torques;  // for the determinism check
  std::string last_tick;
  Eigen::Vector3d final_position = Eigen::Vector3d::Zero(), final_com = Eigen::Vector3d::Zero();
  // Every kPlotPeriod cycles: t [s], sphere clearance, CoM margin, end-effector error [m].
  std::vector<std::array<double, 4>> series;

  double solvePercentile(double p) const {
    if (solve_us.empty()) return 0.0;
    std::vector<double> sorted = solve_us;
    std::sort(sorted.begin(), sorted.end());
    return sorted[std::min(sorted.size() - 1, static_cast<size_t>(p * sorted.size()))];
  }
};

RunMetrics run(const std::string& mode, double duration = kDuration,
               const std::function<void(YAML::Node&)>& tweak = nullptr) {
  YAML::Node yaml = config::resolvedFile(kConfig);  // with the robot profile merged in
  yaml["planner"]["mode"] = mode;
  if (tweak) tweak(yaml);
  const config::Node root(yaml, kConfig, "");
  sim::Simulator simulator(sim_node::parseConfig(root).sim);
  sim::CommandGate gate(simulator.limits(), sim::GatePolicy{});
  lcmio::Bus bus("memq://");
  controller::ControllerNode controller(root, bus);
  planner::PlannerNode planner(root, bus);
  const model::Model& model = planner.model();
  model::Data data(model);
  const int frame = planner.config().end_effector_frame;
  const Eigen::Vector3d goal = planner.config().goal.position;
  const config::Node com = root["controller"]["qp"]["constraints"]["com_half_plane"];
  const std::vector<double> normal = com.getVector("normal", 3);
  const Eigen::Vector3d com_normal(normal[0], normal[1], normal[2]);
  const double com_offset = com.get<double>("offset");

  RunMetrics metrics;
  metrics.name = mode == "governor" ? "governed (MPC)" : "reactive QP";
  // The lock-step protocol of the launched group (docs/mpc.md): the controller answers state k
  // with the targets it has, the planner ticks on seq multiples and its targets computed from
  // state k take effect from state k + 1.
  planner.useLockStepTiming();
  const int steps = static_cast<int>(duration * 1000);
  for (int step = 0; step < steps; ++step) {
    const jolt_msgs::robot_state_t state = sim_node::toMessage(simulator.state());
    const double time = 1e-6 * static_cast<double>(state.utime);
    const auto command = controller.onState(state);
    if (const auto targets = planner.onState(state)) controller.onTargets(*targets);
    if (planner.tickedOnLastState()) {
      ++metrics.planner_ticks;
      const jolt_msgs::planner_status_t& status = planner.lastStatus();
      if (status.status != jolt_msgs::planner_status_t::STATUS_OK) ++metrics.planner_failures;
      if (mode == "governor") metrics.solve_us.push_back(status.solve_time_us);
      metrics.max_slack = std::max(metrics.max_slack, status.max_slack);
    }
    EXPECT_TRUE(command.has_value()) << "state " << state.seq << " rejected";
    if (!command) break;
    const jolt_msgs::control_status_t& status = controller.lastStatus();
    planner.onControlStatus(status);
    const bool failed = status.qp_status != jolt_msgs::control_status_t::QP_OPTIMAL ||
                        status.fallback_active || controller.qp()->result().relaxed;
    if (failed) {
      ++metrics.qp_failures;
      if (metrics.first_failure_s < 0) {
        metrics.first_failure_s = time;
        metrics.first_failure_message = status.qp_message;
        for (const std::string& row : status.active_rows) metrics.first_failure_rows += row + " ";
      }
    }
    metrics.fallback_cycles += status.fallback_active;
    metrics.torques.insert(metrics.torques.end(), command->tau_feedforward.begin(),
                           command->tau_feedforward.end());
    gate.offer(sim_node::fromMessage(*command), simulator.seq());
    simulator.step(gate.decide(simulator.seq(), simulator.state().q, simulator.state().qd));

    const Eigen::Map<const Eigen::VectorXd> q(simulator.state().q.data(), model.nv());
    model::forwardKinematics(model, data, q);
    const double error = (model::framePose(model, data, frame).translation() - goal).norm();
    metrics.final_error = error;
    if (metrics.reach_time_s < 0 && error < kReachTolerance) metrics.reach_time_s = time;
    metrics.min_com_margin = std::min(
        metrics.min_com_margin, com_offset - com_normal.dot(model::centerOfMass(model, data, q)));
    const double clearance = test_assets::obstacleClearance(simulator.model(), simulator.data());
    metrics.min_distance = std::min(metrics.min_distance, clearance);
    if (step % kPlotPeriod == 0) {
      metrics.series.push_back({time, clearance,
                                com_offset - com_normal.dot(model::centerOfMass(model, data, q)),
                                error});
    }
  }
  metrics.bound_flags = simulator.truth().total_bound_violations;
  {
    const Eigen::Map<const Eigen::VectorXd> q(simulator.state().q.data(), model.nv());
    model::forwardKinematics(model, data, q);
    metrics.final_position = model::framePose(model, data, frame).translation();
    metrics.final_com = model::centerOfMass(model, data, q);
  }
  if (const mpc::GovernorResult* result = planner.lastResult()) {
    std::ostringstream text;
    text << "last tick: p*_0 [" << result->position_target.transpose() << "], "
         << planner.lastStatus().message << ", predicted min distance "
         << result->predicted_min_distance << ", predicted min CoM margin "
         << result->predicted_min_com_margin;
    metrics.last_tick = text.str();
  }
  return metrics;
}

void printTable(const std::vector<RunMetrics>& runs) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "\n=== governor experiment (configs/governor.yaml, seed 000 Fig. 3), " << kDuration
      << " s lock-step ===\n";
  out << std::left << std::setw(16) << "variant" << std::right << std::setw(12) << "QP fails"
      << std::setw(12) << "1st fail s" << std::setw(14) << "min dist mm" << std::setw(14)
      << "min CoM mm" << std::setw(12) << "reach s" << std::setw(12) << "final mm" << std::setw(12)
      << "MPC fails" << std::setw(14) << "solve med us" << std::setw(14) << "solve max us"
      << std::setw(12) << "max slack"
      << "\n";
  for (const RunMetrics& r : runs) {
    out << std::left << std::setw(16) << r.name << std::right << std::setw(12) << r.qp_failures
        << std::setw(12) << r.first_failure_s << std::setw(14) << r.min_distance * 1000
        << std::setw(14) << r.min_com_margin * 1000 << std::setw(12) << r.reach_time_s
        << std::setw(12) << r.final_error * 1000 << std::setw(12) << r.planner_failures
        << std::setw(14) << r.solvePercentile(0.5) << std::setw(14) << r.solvePercentile(1.0)
        << std::setw(12) << r.max_slack << "\n";
  }
  for (const RunMetrics& r : runs) {
    out << r.name << ": final end-effector [" << r.final_position.transpose() << "], CoM ["
        << r.final_com.transpose() << "]\n";
    if (!r.last_tick.empty()) out << r.name << ": " << r.last_tick << "\n";
    if (r.first_failure_s >= 0) {
      out << r.name << ": first QP failure at t = " << r.first_failure_s
          << " s: " << r.first_failure_message << " | rows: " << r.first_failure_rows << "\n";
    }
  }
  out << "(reach s = -1: target not reached within the run; 1st fail s = -1: no failure)\n";
  std::cout << out.str() << std::endl;
  // The table in the experiment's folder too (tools/experiment governor).
  std::ofstream(test_assets::experimentOutputDir("scenario_governor") + "/comparison.txt")
      << out.str();
}

// governor.png in the experiment's folder: clearance to the sphere, CoM margin and end-effector
// error over time for both variants (the expect: limits in red; dotted: each variant's first QP
// failure and the time it reached the goal), with the series as governor_<variant>.dat.
void plotRuns(const std::vector<RunMetrics>& runs) {
  namespace plot = logtool::plot;
  const std::string dir = test_assets::experimentOutputDir("scenario_governor");
  std::vector<plot::PhaseMark> marks;
  std::vector<std::string> data;
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunMetrics& r = runs[i];
    const std::string variant = i == 0 ? "reactive" : "governed";
    data.push_back(dir + "/governor_" + variant + ".dat");
    std::ofstream out(data.back());
    out << "# t_s clearance_mm com_margin_mm ee_error_mm\n";
    for (const auto& [t, clearance, com, error] : r.series) {
      out << t << " " << kMm * clearance << " " << kMm * com << " " << kMm * error << "\n";
    }
    if (r.first_failure_s >= 0) marks.push_back({r.first_failure_s, variant + ": 1st QP failure"});
    if (r.reach_time_s >= 0) marks.push_back({r.reach_time_s, variant + ": reached"});
  }
  const char* styles[] = {plot::kSecondDataStyle, plot::kDataStyle};
  auto panel = [&](const std::string& title, const std::string& unit, int column, double bound,
                   const std::string& bound_name) {
    std::ostringstream s;
    s << plot::phaseMarkers(marks) << "set title '" << title << "'\nset ylabel '" << unit
      << "'\nplot ";
    for (size_t i = 0; i < data.size(); ++i) {
      s << "'" << data[i] << "' using 1:" << column << " " << styles[i % 2] << " title '"
        << runs[i].name << "', ";
    }
    s << bound << " " << plot::kBoundStyle << " title '" << bound_name << "'\n";
    return s.str();
  };
  std::ostringstream s;
  s << "set terminal pngcairo size 1400,1100 noenhanced\nset output '" << dir
    << "/governor.png'\nset multiplot layout 3,1 title 'governor experiment "
       "(configs/governor.yaml, seed 000 Fig. 3, lock-step): reactive QP vs MPC governor'\n"
    << "set grid\nset xlabel 't [s]'\n"
    << plot::kKeyOffData << plot::kBoundsInView
    << panel("clearance, robot geoms to the sphere (MuJoCo)", "mm", 2, 0.0, "expect: >= 0")
    << panel("CoM margin behind the plane x_com <= 0.22 m", "mm", 3, 0.0, "expect: >= 0")
    << panel("end-effector distance to the goal", "mm", 4, kMm * kReachTolerance, "reached: 10 mm")
    << "unset multiplot\n";
  plot::runGnuplot(dir + "/governor.gp", s.str());
}

// Tuning aid: JOLT_GOVERNOR_PROBE=1 runs the governed loop without the CoM plane too.
TEST(ScenarioGovernor, Probe) {
  if (!std::getenv("JOLT_GOVERNOR_PROBE")) GTEST_SKIP();
  auto no_com = [](YAML::Node& y) {
    y["planner"]["com"]["enabled"] = false;
    y["controller"]["qp"]["constraints"]["com_half_plane"]["enabled"] = false;
  };
  printTable({run("passthrough", kDuration, no_com), run("governor", kDuration, no_com)});
  // The Fig. 3 tuning attempt (docs/mpc.md): a stiffer position task (P_p 400) and the CoM row
  // inserted within 1 cm. The reactive QP then crosses the CoM plane; the governed loop stays
  // feasible and safe but settles ~15 mm from the goal.
  auto stiff = [](YAML::Node& y) {
    y["controller"]["qp"]["tasks"]["ee_pose"]["stiffness"] =
        std::vector<double>{400, 400, 400, 400, 400, 400};
    y["controller"]["qp"]["constraints"]["com_half_plane"]["margin"] = 0.01;
  };
  printTable({run("passthrough", kDuration, stiff), run("governor", kDuration, stiff)});
}

TEST(ScenarioGovernor, GovernedLoopStaysFeasibleWhereTheReactiveQpFails) {
  const RunMetrics reactive = run("passthrough");
  const RunMetrics governed = run("governor");
  printTable({reactive, governed});
  plotRuns({reactive, governed});
  EXPECT_TRUE(std::filesystem::is_regular_file(
      test_assets::experimentOutputDir("scenario_governor") + "/governor.png"));

  // Governed: zero QP failures, distance and CoM margin never negative, target reached.
  EXPECT_EQ(governed.qp_failures, 0) << governed.first_failure_message;
  EXPECT_EQ(governed.fallback_cycles, 0);
  EXPECT_GE(governed.min_distance, 0.0);
  EXPECT_GE(governed.min_com_margin, 0.0);
  EXPECT_GE(governed.reach_time_s, 0.0) << "final error " << governed.final_error;
  EXPECT_EQ(governed.planner_failures, 0);
  EXPECT_EQ(governed.bound_flags, 0);
  // The reactive QP fails on the same run (the comparison the experiment is about).
  EXPECT_GT(reactive.qp_failures, 0);
}

// Lock-step and stamps only: the governed run is reproducible torque for torque.
TEST(ScenarioGovernor, GovernedRunIsDeterministic) {
  EXPECT_EQ(run("governor", 1.0).torques, run("governor", 1.0).torques);
}

}  // namespace
}  // namespace jolt
