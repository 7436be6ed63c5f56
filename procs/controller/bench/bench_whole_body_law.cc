// bench_whole_body_law: the controller process's whole cycle (ControllerNode::onState on
// memq://: state checks, sequencer, law, command) for the mobile YuMi's `whole_body` law
// (configs/mobile_yumi_reach.yaml: HQP with 3 levels incl. 101 self-collision pairs,
// joint impedance, base admittance) with the null-space stage on (joint-limit and capsule-pair
// potentials, manipulability, dynamic projection), beside the Panda's task-space QP law through
// the same node (configs/panda_reach.yaml) in the same run. The plant is the rigid-body model
// (the base an ideal velocity servo), so only the controller is timed. Prints median and p99.
//   build/bin/bench_whole_body_law [--cycles N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "controller_node.h"
#include "jolt/cli/arg_parser.h"
#include "jolt/config/config.h"
#include "jolt/model/algorithms.h"

namespace jolt {
namespace {

constexpr int kWarmup = 500;
constexpr double kDt = 1e-3;  // [s] both scenarios' control period

struct Stats {
  double median_us = 0.0, p99_us = 0.0;
};

Stats statistics(std::vector<double> samples) {
  std::sort(samples.begin(), samples.end());
  const std::size_t n = samples.size();
  return {samples[n / 2], samples[std::min(n - 1, n * 99 / 100)]};
}

// The whole-body scenario with the null-space stage (the gains of the MuJoCo test
// tests/scenario_wholebody ReachInMujoco.TheNullSpaceStage...).
config::Node wholeBodyScenario(bool null_space) {
  const std::string scenario = std::string(JOLT_SOURCE_DIR) + "/configs/mobile_yumi_reach.yaml";
  if (!null_space) return config::loadFile(scenario);
  return config::loadString("include: " + scenario + R"(
controller:
  whole_body:
    null_space:
      main_frames: [yumi_contact_r, yumi_contact_l]
      metric: dynamic
      joint_limits: {gain: 5, margin: 0.2}
      collision: {gain: 200, margin: 0.05}
      manipulability: {gain: 20, frame: yumi_contact_r}
)",
                            "bench_whole_body_law.yaml");
}

// `cycles` timed cycles of the node on `root` against the rigid-body model; base joints (the
// velocity-servo ones, MODE_VELOCITY) follow their command exactly.
std::vector<double> run(const config::Node& root, int cycles, int* rejected) {
  lcmio::Bus bus("memq://");
  controller::ControllerNode node(root, bus);
  const model::Model& model = node.model();
  const int n = model.nv();
  model::Data plant(model);
  const config::Node sim = root["sim"];
  const std::vector<double> start =
      sim.has("initial_q") ? sim.getVector("initial_q", n) : std::vector<double>(n, 0.0);
  Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(start.data(), n);
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(n), tau = Eigen::VectorXd::Zero(n);
  jolt_msgs::robot_state_t state{};
  state.num_joints = n;
  std::vector<double> samples;
  samples.reserve(cycles);
  for (int k = 0; k < cycles + kWarmup; ++k) {
    state.seq = k;
    state.utime = static_cast<int64_t>(k) * 1000;
    state.q.assign(q.data(), q.data() + n);
    state.qd.assign(qd.data(), qd.data() + n);
    state.tau_measured.assign(tau.data(), tau.data() + n);  // ideal drives
    state.tau_commanded = state.tau_measured;
    const auto start_time = std::chrono::steady_clock::now();
    const auto command = node.onState(state);
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start_time)
            .count();
    if (k >= kWarmup) samples.push_back(us);
    if (!command) {
      ++*rejected;
      continue;
    }
    Eigen::VectorXd qdd = Eigen::VectorXd::Zero(n);
    std::vector<int> free_joints;
    for (int j = 0; j < n; ++j) {
      tau[j] = command->tau_feedforward[j];
      if (command->mode[j] == int8_t{jolt_msgs::robot_command_t::MODE_VELOCITY}) {
        qdd[j] = (command->qd_desired[j] - qd[j]) / kDt;
      } else {
        free_joints.push_back(j);
      }
    }
    model::update(model, plant, q, qd);
    // M_ff qdd_f = tau_f - h_f - M_fb qdd_b (the base's acceleration given by its servo).
    const Eigen::VectorXd rhs = tau - plant.bias - plant.mass_matrix * qdd;
    const int m = static_cast<int>(free_joints.size());
    Eigen::MatrixXd M(m, m);
    Eigen::VectorXd b(m);
    for (int r = 0; r < m; ++r) {
      b[r] = rhs[free_joints[r]];
      for (int c = 0; c < m; ++c) M(r, c) = plant.mass_matrix(free_joints[r], free_joints[c]);
    }
    const Eigen::VectorXd qdd_free = M.ldlt().solve(b);
    for (int r = 0; r < m; ++r) qdd[free_joints[r]] = qdd_free[r];
    qd += kDt * qdd;
    q += kDt * qd;
  }
  return samples;
}

}  // namespace
}  // namespace jolt

int main(int argc, char** argv) {
  using namespace jolt;
  int cycles = 10000;
  cli::ArgParser parser("bench_whole_body_law",
                        "the controller node's whole-body law beside its Panda QP law");
  parser.option("--cycles", &cycles, "N", "timed cycles of each", cli::AtLeast(100));
  if (const int exit = parser.parseOrExitCode(argc, argv); exit >= 0) return exit;
  int rejected_whole_body = 0, rejected_panda = 0;
  const Stats whole_body = statistics(run(wholeBodyScenario(true), cycles, &rejected_whole_body));
  const Stats without_stage =
      statistics(run(wholeBodyScenario(false), cycles, &rejected_whole_body));
  const Stats panda =
      statistics(run(config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml"),
                     cycles, &rejected_panda));
  std::printf("bench_whole_body_law: %d cycles each (after %d warm-up), ControllerNode::onState\n",
              cycles, kWarmup);
  std::printf("%-72s %9s %9s\n", "cycle", "median", "p99");
  std::printf("%-72s %7.1f us %6.1f us\n",
              "mobile YuMi whole_body law (HQP 3 levels, 101 pairs, impedance, null space)",
              whole_body.median_us, whole_body.p99_us);
  std::printf("%-72s %7.1f us %6.1f us\n", "  the same without the null-space stage",
              without_stage.median_us, without_stage.p99_us);
  std::printf("%-72s %7.1f us %6.1f us\n", "Panda task-space QP law (configs/panda_reach.yaml)",
              panda.median_us, panda.p99_us);
  std::printf("rejected cycles: whole body %d, Panda %d\n", rejected_whole_body, rejected_panda);
  return rejected_whole_body == 0 && rejected_panda == 0 ? 0 : 1;
}
