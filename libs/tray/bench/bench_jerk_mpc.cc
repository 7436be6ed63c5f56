// One real-time iteration of the jerk MPC (JerkMpc::solve: rollout, linearisation, condensing,
// QP build and the jolt::qp solve) on the seed's line (seed 003 section 4.4: 0.65 m, T = 1.5 s,
// the panda_tray robot and the seed's cuboid, as test_jerk_mpc): the states of a closed loop on
// the MPC's own model at 100 Hz are recorded first, then every benchmark iteration replays one
// cycle (setState + solve) in order, so the warm starts are the controller's. Reports the median
// and p99 solve time per horizon N and stage dt.
//   build/bin/bench_jerk_mpc [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/config/yaml_archive.h"
#include "jolt/model/model.h"
#include "jolt/model/robot_profile.h"
#include "jolt/tray/jerk_mpc.h"

namespace {

using Eigen::VectorXd;
using jolt::tray::CombinedDynamics;
using jolt::tray::JerkMpc;
using jolt::tray::JerkMpcConfig;
using jolt::tray::ObjectConfig;
using jolt::tray::QuinticLine;

constexpr char kTrayFrame[] = "tray_frame";
constexpr double kPlantDt = 1e-3;     // [s]
constexpr int kSolveEvery = 10;       // plant steps per MPC cycle (100 Hz)
constexpr double kLineLength = 0.65;  // [m]
constexpr double kDuration = 1.5;     // [s]
constexpr double kRecorded = 2.0;     // [s] of closed loop recorded

const jolt::model::Model& PandaTray() {
  static const jolt::model::Model model =
      jolt::model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/panda_tray.urdf");
  return model;
}

struct Cycle {
  double t;
  VectorXd q, qd, tau, lambda;
};

struct Scenario {
  QuinticLine line;
  std::vector<Cycle> cycles;
};

// The closed loop of test_jerk_mpc (semi-implicit Euler at 1 kHz on the combined dynamics).
Scenario Record(const JerkMpcConfig& config) {
  const jolt::model::Model& model = PandaTray();
  const jolt::model::RobotProfile profile = jolt::config::load<jolt::model::RobotProfile>(
      jolt::config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/robots/panda_tray.yaml"), {},
      {"mujoco"});
  CombinedDynamics plant(model, kTrayFrame, ObjectConfig{});
  const VectorXd home = *profile.home_q;
  plant.update(home, VectorXd::Zero(model.nv()));
  const Eigen::Isometry3d pose = plant.objectPose();
  const Eigen::Vector3d half(0.0, 0.5 * kLineLength, 0.0);
  Scenario s{QuinticLine(pose.translation() - half, pose.translation() + half,
                         Eigen::Quaterniond(pose.linear()), 0.0, kDuration),
             {}};
  VectorXd q = jolt::tray::objectPosture(plant, home, pose.translation() - half, pose.linear());
  VectorXd qd = VectorXd::Zero(model.nv()), qdd(model.nv()), tau(model.nv());
  JerkMpc mpc(model, kTrayFrame, ObjectConfig{}, config);
  VectorXd lambda(mpc.numLambda());
  plant.update(q, qd);
  tau = plant.gravity();
  mpc.lambdaFromWrench(plant.objectWrench(tau), lambda);
  mpc.reset(0.0, q, qd, tau, lambda);
  const int steps = static_cast<int>(kRecorded / kPlantDt);
  for (int i = 0; i <= steps; ++i) {
    const double t = i * kPlantDt;
    plant.update(q, qd);
    if (i % kSolveEvery == 0) {
      if (i > 0) mpc.torqueAt(t, tau);
      mpc.lambdaFromWrench(plant.objectWrench(tau), lambda);
      s.cycles.push_back({t, q, qd, tau, lambda});
      mpc.setState(t, q, qd, tau, lambda);
      mpc.solve(s.line);
    }
    mpc.torqueAt(t, tau);
    plant.forwardDynamics(tau, qdd);
    qd += kPlantDt * qdd;
    q += kPlantDt * qd;
  }
  return s;
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))];
}

void BM_JerkMpcSolve(benchmark::State& state) {
  JerkMpcConfig config;
  config.horizon = static_cast<int>(state.range(0));
  config.dt = 1e-3 * static_cast<double>(state.range(1));
  const Scenario scenario = Record(config);
  JerkMpc mpc(PandaTray(), kTrayFrame, ObjectConfig{}, config);
  const Cycle& first = scenario.cycles.front();
  mpc.reset(first.t, first.q, first.qd, first.tau, first.lambda);
  std::vector<double> times, qp_times;
  size_t next = 0;
  for (auto _ : state) {
    if (next == scenario.cycles.size()) {  // replay from the start
      state.PauseTiming();
      mpc.reset(first.t, first.q, first.qd, first.tau, first.lambda);
      next = 0;
      state.ResumeTiming();
    }
    const Cycle& c = scenario.cycles[next++];
    mpc.setState(c.t, c.q, c.qd, c.tau, c.lambda);
    const jolt::tray::JerkMpcStats& s = mpc.solve(scenario.line);
    times.push_back(s.solve_time);
    qp_times.push_back(s.qp_time);
    benchmark::DoNotOptimize(s.status);
  }
  state.counters["median_ms"] = 1e3 * Percentile(times, 0.5);
  state.counters["p99_ms"] = 1e3 * Percentile(times, 0.99);
  state.counters["max_ms"] = 1e3 * Percentile(times, 1.0);
  state.counters["qp_median_ms"] = 1e3 * Percentile(qp_times, 0.5);
  state.counters["qp_p99_ms"] = 1e3 * Percentile(qp_times, 0.99);
  state.counters["variables"] = config.horizon * PandaTray().nv();
}

// {N, dt [ms]}: N = 12, dt = 40 ms is the default (JerkMpcConfig); the others for the scaling
// with N (look-ahead 0.32 - 0.5 s).
BENCHMARK(BM_JerkMpcSolve)
    ->Args({8, 40})
    ->Args({12, 40})
    ->Args({16, 30})
    ->Args({20, 25})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1000);

}  // namespace

BENCHMARK_MAIN();
