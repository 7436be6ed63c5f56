// bench_controller: one full QP controller cycle (model update + task/constraint build + solve +
// torque) for the Panda with every constraint of configs/panda_reach.yaml (joint position,
// velocity, acceleration, torque, torque rate, 29 collision pairs with the obstacle sphere in
// influence). Prints median and p99 over states sampled along a reaching motion, warm-started
// as in the running controller. --impact adds the impact-aware constraints (docs/impact.md) of
// an expected contact with a wall at x = 0.6 m facing the robot (7 post-impact velocity rows,
// 7 torque + torque-jump rows, 1 impulsive force row), always in the impact zone: the rows are
// live whenever the contact point approaches the wall (half of the circle).
//   build/bin/bench_controller [--cycles N] [--config configs/panda_reach.yaml] [--impact]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "jolt/cli/arg_parser.h"
#include "jolt/config/config.h"
#include "jolt/control/kinds/collision_avoidance.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/scene/scene_config.h"

int main(int argc, char** argv) {
  std::string config_path = std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml";
  int cycles = 20000;
  bool impact = false;
  jolt::cli::ArgParser parser("bench_controller",
                              "one full QP controller cycle of a scenario's controller");
  parser.option("--cycles", &cycles, "N", "timed cycles", jolt::cli::AtLeast(1));
  parser.option("--config", &config_path, "FILE", "scenario config");
  parser.flag("--impact", &impact, "add the impact-aware rows of a wall contact");
  if (const int exit = parser.parseOrExitCode(argc, argv); exit >= 0) return exit;
  using namespace jolt;
  const config::Node root = config::loadFile(config_path);
  const config::Node section = root["controller"];
  const control::ScenarioRobot robot = control::scenarioRobotFromConfig(root);
  const model::Model& model = *robot.model;
  control::JointHoldGains gains{Eigen::VectorXd::Zero(7), Eigen::VectorXd::Constant(7, 10.0)};
  const std::optional<scene::Scene> scene = scene::sceneFromConfig(root);  // the obstacles
  auto controller = control::buildQpController(model, section["qp"], gains, robot.profile,
                                               scene ? &*scene : nullptr);
  if (impact) {
    const config::Node impact_section = config::loadString(R"(
contacts:
  - {name: wall, frame: panda_contact, normal: [-1, 0, 0], surface_point: [0.6, 0, 0],
     restitution: 0.2, impact_duration: 0.007, zone_distance: 1.0, max_impulsive_force: 2000,
     prediction_horizon: 0.014}
torque_resilience_fraction: 2.0
)");
    for (control::ImpactConstraintSettings& settings :
         control::impactConstraintsFromConfig(model, impact_section)) {
      controller->addConstraint(std::make_unique<control::ImpactConstraint>(
          model, std::move(settings.contact), std::move(settings.bounds)));
    }
  }
  auto* pose = controller->taskAs<control::EndEffectorPoseTask>("ee_pose");
  auto* collision = controller->constraintAs<control::CollisionAvoidance>("collision");

  // Closed loop on the model's own dynamics with a target moving through the obstacle sphere,
  // so the collision rows are live and the active set changes during the timed cycles.
  Eigen::VectorXd q(7), qd = Eigen::VectorXd::Zero(7), tau_previous;
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  model::Data plant(model);
  control::PoseReference target;
  target.orientation = Eigen::Quaterniond(0, 1, 0, 0);
  std::vector<double> cycle_us, solve_us, build_us;
  cycle_us.reserve(cycles);
  int active_collision_cycles = 0, fallbacks = 0, max_iterations = 0, impact_active_cycles = 0;
  const int warmup = 500;
  for (int k = 0; k < cycles + warmup; ++k) {
    // The target circles through the sphere at 0.5 Hz: the active set keeps changing.
    const double phase = 2.0 * M_PI * 0.5 * k * 1e-3;
    target.position << 0.45 + 0.1 * std::cos(phase), -0.1 + 0.25 * std::sin(phase), 0.45;
    if (k > 0) pose->setReference(target);
    const auto start = std::chrono::steady_clock::now();
    const control::ControlResult& result = controller->compute(k * 1e-3, q, qd, tau_previous);
    const double elapsed =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    if (k >= warmup) {
      cycle_us.push_back(elapsed);
      solve_us.push_back(result.solve_time_us);
      build_us.push_back(result.build_time_us);
      active_collision_cycles += collision->minimumDistance() < 0.15;
      fallbacks += result.fallback_active;
      max_iterations = std::max(max_iterations, result.iterations);
      for (const std::string* row : result.active_rows) {
        if (row->rfind("post_impact", 0) == 0 || row->rfind("impulsive_force", 0) == 0) {
          ++impact_active_cycles;
          break;
        }
      }
    }
    model::update(model, plant, q, qd);
    const Eigen::VectorXd qdd = plant.mass_matrix.ldlt().solve(result.tau - plant.bias);
    qd += 1e-3 * qdd;
    q += 1e-3 * qd;
    tau_previous = result.tau;
  }
  auto percentile = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(p * (v.size() - 1))];
  };
  std::cout << "bench_controller" << (impact ? " --impact" : "") << ": " << cycles << " cycles, "
            << controller->numRows() << " constraint rows + "
            << controller->problem().numVariables()
            << " bounded variables, collision pairs in influence in " << active_collision_cycles
            << " cycles, impact rows active in " << impact_active_cycles
            << " cycles, max iterations " << max_iterations << ", fallbacks " << fallbacks
            << "\n  full cycle  median " << percentile(cycle_us, 0.5) << " us, p99 "
            << percentile(cycle_us, 0.99) << " us, max " << percentile(cycle_us, 1.0) << " us"
            << "\n  build       median " << percentile(build_us, 0.5) << " us, p99 "
            << percentile(build_us, 0.99) << " us"
            << "\n  solve       median " << percentile(solve_us, 0.5) << " us, p99 "
            << percentile(solve_us, 0.99) << " us" << std::endl;
  return 0;
}
