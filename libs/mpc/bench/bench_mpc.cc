// One MPC reference-governor solve (closed-loop linearisation, eq. (10) discretisation,
// condensing, cost/constraint build and the jolt::qp solve) for N = 10 and N = 20 on the
// governor scenario geometry (configs/governor.yaml): the Panda moving from its ready pose
// towards the target behind the sphere, sphere pairs within influence and the CoM plane active.
// Prints median and p99 over the ticks of a closed-loop run on the model's own prediction.
//   build/bin/bench_mpc [ticks]
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/mpc/governor.h"

namespace {

using jolt::mpc::ControllerTaskGains;
using jolt::mpc::FrameCapsule;
using jolt::mpc::Governor;
using jolt::mpc::GovernorOptions;
using jolt::mpc::GovernorReference;
using jolt::mpc::SphereObstacle;

double percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<size_t>(p * values.size()))];
}

void bench(const jolt::model::Model& model, int horizon, int ticks) {
  const int nv = model.nv();
  ControllerTaskGains gains;  // configs/governor.yaml
  gains.pose_stiffness << 100, 100, 100, 400, 400, 400;
  gains.pose_damping = 2.0 * gains.pose_stiffness.cwiseSqrt();
  gains.pose_weight.setConstant(1000.0);
  gains.posture_stiffness = Eigen::VectorXd::Constant(nv, 10.0);
  gains.posture_damping = 2.0 * gains.posture_stiffness.cwiseSqrt();
  gains.posture_weight = Eigen::VectorXd::Constant(nv, 1.0);
  gains.regularisation_weight = Eigen::VectorXd::Constant(nv, 0.001);
  gains.regularisation_damping = 1.0;
  GovernorOptions options;
  options.horizon = horizon;
  options.dt = 0.05;
  options.acceleration_max = (Eigen::VectorXd(7) << 15, 7.5, 10, 12.5, 15, 20, 20).finished();
  options.com_enabled = true;
  options.com_offset = 0.10;
  options.com_safety = 0.005;
  auto capsule = [&](const char* name, const char* frame, Eigen::Vector3d a, Eigen::Vector3d b,
                     double r) {
    return FrameCapsule{name, model.frameId(frame), a, b, r};
  };
  std::vector<FrameCapsule> capsules = {
      capsule("panda_link5", "panda_link5", {0, 0, -0.31}, {0, 0, -0.21}, 0.06),
      capsule("panda_link6", "panda_link6", {0, 0, -0.07}, {0, 0, 0.01}, 0.05),
      capsule("panda_link7", "panda_link7", {0, 0, -0.06}, {0, 0, 0.08}, 0.04),
      capsule("panda_hand", "panda_hand", {0, -0.05, 0.04}, {0, 0.05, 0.04}, 0.04),
      capsule("panda_pad", "panda_hand", {-0.03, 0, 0.0934}, {0.03, 0, 0.0934}, 0.045)};
  std::vector<SphereObstacle> obstacles = {{"obstacle", {{0.45, -0.1, 0.45}, 0.08}}};
  Governor governor(model, model.frameId("panda_contact"), gains, options, capsules, obstacles);
  GovernorReference reference;
  reference.position = {0.62, -0.10, 0.40};
  reference.orientation = Eigen::Quaterniond(0, 1, 0, 0);
  reference.posture = (Eigen::VectorXd(7) << 0, -0.785, 0, -2.356, 0, 1.571, 0.785).finished();
  Eigen::VectorXd q = reference.posture, qd = Eigen::VectorXd::Zero(nv);
  std::vector<double> total_us, solve_us;
  int failures = 0, iterations = 0;
  for (int tick = 0; tick < ticks; ++tick) {
    const auto start = std::chrono::steady_clock::now();
    const jolt::mpc::GovernorResult& result = governor.solve(q, qd, reference);
    total_us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count());
    solve_us.push_back(result.solve_time_us);
    iterations = std::max(iterations, result.iterations);
    if (result.status != jolt::qp::Status::kOptimal) {
      ++failures;
      continue;
    }
    // Move along the predicted closed loop (the first predicted state), restart every 60 ticks.
    q = result.predicted_states.col(0).head(nv);
    qd = result.predicted_states.col(0).tail(nv);
    if (tick % 60 == 59) {
      q = reference.posture;
      qd.setZero();
    }
  }
  std::cout << std::fixed << std::setprecision(1) << "N = " << std::setw(2) << horizon << ": "
            << governor.numVariables() << " variables, " << governor.numRows()
            << " rows | full tick median " << percentile(total_us, 0.5) << " us, p99 "
            << percentile(total_us, 0.99) << " us | qp solve median " << percentile(solve_us, 0.5)
            << " us, p99 " << percentile(solve_us, 0.99) << " us | max iterations " << iterations
            << ", failures " << failures << "/" << ticks << std::endl;
}

}  // namespace

int main(int argc, char** argv) {
  const int ticks = argc > 1 ? std::atoi(argv[1]) : 600;
  const jolt::model::Model model =
      jolt::model::Model::fromUrdfFile(jolt::config::resolveAssetPath("panda.urdf"));
  for (int horizon : {10, 20}) bench(model, horizon, ticks);
  return 0;
}
