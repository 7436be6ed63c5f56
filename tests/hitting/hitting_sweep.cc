// jolt-hitting-sweep --config configs/hitting.yaml: the full goal sweep of issue 20 (the
// config's goal grid, 20 goals) for the plain baseline and the three null-space options of
// seed 000 §6, in lock-step (tests/hitting/hitting_experiment.h). Prints one line per run and
// the mean / max box error per option.
#include <cstdio>
#include <exception>
#include <map>

#include "hitting_experiment.h"
#include "jolt/lcmio/process_args.h"

int main(int argc, char** argv) {
  using namespace jolt::hitting_experiment;
  jolt::lcmio::ProcessArgs args;
  jolt::lcmio::ProcessArgsSpec spec;
  spec.modes = false;
  const int exit_code =
      jolt::lcmio::parseProcessArgsOrExitCode(argc, argv, "jolt-hitting-sweep", spec, &args);
  if (exit_code >= 0) return exit_code;
  try {
    const Experiment experiment(args.config_path, std::string(JOLT_BINARY_DIR) + "/assets");
    const auto goals = experiment.sweepGoals();
    std::printf(
        "option    goal_x goal_y  error_m lateral_m distance_m  lambda_h_kg v_contact v_box_pred "
        "v_box_meas "
        "violations fallbacks lambda_min lambda_max tilt_deg launch_deg\n");
    for (const Option option : kOptions) {
      double sum = 0.0, worst = 0.0;
      int count = 0;
      for (const auto& goal : goals) {
        const HitResult r = experiment.run(option, goal);
        double lo = 1e9, hi = 0.0;
        for (double l : r.lambda_h) lo = std::min(lo, l), hi = std::max(hi, l);
        std::printf(
            "%-9s %6.3f %6.3f %8.4f %9.4f %10.4f %11.3f %9.3f %10.3f %10.3f %10lld %9d %10.3f "
            "%10.3f %8.2f %10.2f%s\n",
            optionName(option), r.goal.x(), r.goal.y(), r.error, r.lateral_error, r.distance_error,
            r.lambda_h_impact, r.contact_speed, r.predicted_box_speed, r.measured_box_speed,
            static_cast<long long>(r.bound_violations), r.qp_fallbacks, lo, hi, r.pad_tilt_deg,
            r.launch_angle_deg,
            !r.start_ok   ? "  (no start posture)"
            : !r.impacted ? "  (no impact)"
                          : "");
        std::fflush(stdout);
        if (!r.start_ok || !r.impacted) continue;
        sum += r.error;
        worst = std::max(worst, r.error);
        ++count;
      }
      std::printf("== %s: %d/%zu hits, box error mean %.4f m, max %.4f m\n", optionName(option),
                  count, goals.size(), count ? sum / count : 0.0, worst);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jolt-hitting-sweep: %s\n", e.what());
    return jolt::lcmio::kExitConfigError;
  }
  return 0;
}
