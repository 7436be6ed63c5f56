// jolt-hitting-sweep --config configs/hitting.yaml [--goals N]: the goal sweep of issue 20 (the
// config's goal grid, 20 goals; `--goals N` picks N of them evenly) for the plain baseline and
// the three null-space options of seed 000 §6, in lock-step (tests/hitting/hitting_experiment.h).
// Prints one line per run, the mean / max box error per option and the sweep's verdicts
// (judgeSweep: every run struck the box, no bound flag in any run); writes the per-run table as
// hitting_runs.csv into the output folder ($JOLT_EXPERIMENT_DIR, tools/experiment hitting; else
// build/hitting-sweep). Exit status: 0 PASS, 1 FAIL, 78 on a usage or config error.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "hitting_experiment.h"
#include "jolt/cli/arg_parser.h"
#include "jolt/lcmio/process_args.h"
#include "jolt/test_assets/experiment.h"

namespace {

using namespace jolt::hitting_experiment;

constexpr int kExitFail = 1;
constexpr const char* kCsvName = "hitting_runs.csv";

// `count` of `grid` picked evenly (the first, then every size/count-th); all when count is 0 or
// not smaller than the grid.
std::vector<Eigen::Vector3d> pick(const std::vector<Eigen::Vector3d>& grid, int count) {
  if (count <= 0 || count >= static_cast<int>(grid.size())) return grid;
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < count; ++i) out.push_back(grid[i * grid.size() / count]);
  return out;
}

void printRun(const HitResult& r) {
  double lo = 1e9, hi = 0.0;
  for (double l : r.lambda_h) lo = std::min(lo, l), hi = std::max(hi, l);
  std::printf(
      "%-9s %6.3f %6.3f %8.4f %9.4f %10.4f %11.3f %9.3f %10.3f %10.3f %10lld %9d %10.3f "
      "%10.3f %8.2f %10.2f%s\n",
      optionName(r.option), r.goal.x(), r.goal.y(), r.error, r.lateral_error, r.distance_error,
      r.lambda_h_impact, r.contact_speed, r.predicted_box_speed, r.measured_box_speed,
      static_cast<long long>(r.bound_violations), r.qp_fallbacks, lo, hi, r.pad_tilt_deg,
      r.launch_angle_deg,
      !r.start_ok   ? "  (no start posture)"
      : !r.impacted ? "  (no impact)"
                    : "");
  std::fflush(stdout);
}

// Mean, min and max of one quantity over runs.
struct Spread {
  double sum = 0.0, lo = 1e300, hi = -1e300;
  int n = 0;
  void add(double v) { sum += v, lo = std::min(lo, v), hi = std::max(hi, v), ++n; }
  double mean() const { return n ? sum / n : 0.0; }
};

void printSummary(Option option, const std::vector<HitResult>& runs) {
  Spread error, start, posture, impact;
  int total = 0;
  for (const HitResult& r : runs) {
    if (r.option != option) continue;
    ++total;
    if (!r.start_ok || !r.impacted) continue;
    error.add(r.error);
    start.add(r.lambda_h_start);
    posture.add(r.lambda_h_posture);
    impact.add(r.lambda_h_impact);
  }
  std::printf("== %s: %d/%d hits, box error mean %.4f m, max %.4f m\n", optionName(option), error.n,
              total, error.mean(), error.n ? error.hi : 0.0);
  if (impact.n == 0) return;
  std::printf(
      "== %s: lambda_h mean (min..max) [kg]: start %.2f (%.2f..%.2f), after the posture phase "
      "%.2f (%.2f..%.2f), at impact %.2f (%.2f..%.2f)\n",
      optionName(option), start.mean(), start.lo, start.hi, posture.mean(), posture.lo, posture.hi,
      impact.mean(), impact.lo, impact.hi);
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path;
  int goals_wanted = 0;
  jolt::cli::ArgParser parser("jolt-hitting-sweep",
                              "the hitting experiment's goal sweep (issue 20), lock-step");
  parser.option("--config", &config_path, "FILE", "configs/hitting.yaml").required();
  parser.option("--goals", &goals_wanted, "N",
                "N goals picked evenly from the config's grid (0: all of it)",
                jolt::cli::AtLeast(0));
  parser.epilog(
      "Writes hitting_runs.csv into $JOLT_EXPERIMENT_DIR (else build/hitting-sweep).\n"
      "Exit status: 0 PASS, 1 FAIL, 78 usage or config error.");
  if (const int exit = parser.parseOrExitCode(argc, argv); exit >= 0) return exit;
  try {
    const Experiment experiment(config_path, std::string(JOLT_BINARY_DIR) + "/assets");
    const auto goals = pick(experiment.sweepGoals(), goals_wanted);
    std::printf(
        "option    goal_x goal_y  error_m lateral_m distance_m  lambda_h_kg v_contact v_box_pred "
        "v_box_meas "
        "violations fallbacks lambda_min lambda_max tilt_deg launch_deg\n");
    std::vector<HitResult> runs;
    for (const Option option : kOptions) {
      for (const auto& goal : goals) {
        runs.push_back(experiment.run(option, goal));
        printRun(runs.back());
      }
      printSummary(option, runs);
    }
    const std::string csv =
        jolt::test_assets::experimentOutputDir("hitting-sweep") + "/" + kCsvName;
    std::ofstream file(csv);
    writeRunsCsv(file, runs);
    file.close();
    if (!file) {
      std::fprintf(stderr, "jolt-hitting-sweep: cannot write %s\n", csv.c_str());
      return kExitFail;
    }
    std::printf("runs: %s (%zu rows)\n", csv.c_str(), runs.size());
    const std::vector<jolt::logtool::Verdict> verdicts = judgeSweep(runs);
    jolt::logtool::printVerdicts(std::cout, verdicts);
    for (const jolt::logtool::Verdict& v : verdicts) {
      if (v.outcome == jolt::logtool::Outcome::kFail) return kExitFail;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jolt-hitting-sweep: %s\n", e.what());
    return jolt::lcmio::kExitConfigError;
  }
  return 0;
}
