// jolt-hitting-sweep --config configs/hitting.yaml [--goals N] [--box-pose-source truth|vision]
// [--model-errors]: the goal sweep of issue 20 (the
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
#include <sstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "hitting_experiment.h"
#include "jolt/cli/arg_parser.h"
#include "jolt/lcmio/process_args.h"
#include "jolt/logtool/plot.h"
#include "jolt/test_assets/experiment.h"

namespace {

using namespace jolt::hitting_experiment;

constexpr int kExitFail = 1;
constexpr const char* kCsvName = "hitting_runs.csv";

// The indices of `count` goals of a grid of `size` picked evenly (the first, then every
// size/count-th); all when count is 0 or not smaller than the grid. The index also draws the
// goal's box placement error (Experiment::placementError), so a goal meets the same box in a
// short sweep as in the full one.
std::vector<int> pick(int size, int count) {
  std::vector<int> out;
  if (count <= 0 || count >= size) count = size;
  for (int i = 0; i < count; ++i) out.push_back(i * size / count);
  return out;
}

void printRun(const HitResult& r) {
  double lo = 1e9, hi = 0.0;
  for (double l : r.lambda_h) lo = std::min(lo, l), hi = std::max(hi, l);
  std::printf(
      "%-9s %6.3f %6.3f %8.4f %9.4f %10.4f %11.3f %9.3f %10.3f %10.3f %10lld %9d %10.3f "
      "%10.3f %8.2f %10.2f %10.4f %9.1f %10.1f%s\n",
      optionName(r.option), r.goal.x(), r.goal.y(), r.error, r.lateral_error, r.distance_error,
      r.lambda_h_impact, r.contact_speed, r.predicted_box_speed, r.measured_box_speed,
      static_cast<long long>(r.bound_violations), r.qp_fallbacks, lo, hi, r.pad_tilt_deg,
      r.launch_angle_deg, r.error_seen, 1e3 * r.aim_position_error, 1e3 * r.result_position_error,
      !r.start_ok      ? "  (no start posture)"
      : !r.aim_seen    ? "  (box not seen)"
      : !r.impacted    ? "  (no impact)"
      : !r.result_seen ? "  (result not seen)"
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
  Spread error, error_seen, start, posture, impact, aim_error, result_error;
  int total = 0;
  bool vision = false;
  for (const HitResult& r : runs) {
    if (r.option != option) continue;
    ++total;
    if (!r.start_ok || !r.impacted) continue;
    vision = vision || r.vision;
    error.add(r.error);
    if (r.result_seen) error_seen.add(r.error_seen);
    aim_error.add(r.aim_position_error);
    if (r.result_seen) result_error.add(r.result_position_error);
    start.add(r.lambda_h_start);
    posture.add(r.lambda_h_posture);
    impact.add(r.lambda_h_impact);
  }
  std::printf("== %s: %d/%d hits, box error mean %.4f m, max %.4f m\n", optionName(option), error.n,
              total, error.mean(), error.n ? error.hi : 0.0);
  if (vision && error.n > 0) {
    std::printf(
        "== %s: vision: box error seen mean %.4f m, max %.4f m (%d results seen); estimate vs "
        "SIM_TRUTH at the aim mean %.1f mm, max %.1f mm; at the result mean %.1f mm, max %.1f "
        "mm\n",
        optionName(option), error_seen.mean(), error_seen.n ? error_seen.hi : 0.0, error_seen.n,
        1e3 * aim_error.mean(), 1e3 * aim_error.hi, 1e3 * result_error.mean(),
        result_error.n ? 1e3 * result_error.hi : 0.0);
  }
  if (impact.n == 0) return;
  std::printf(
      "== %s: lambda_h mean (min..max) [kg]: start %.2f (%.2f..%.2f), after the posture phase "
      "%.2f (%.2f..%.2f), at impact %.2f (%.2f..%.2f)\n",
      optionName(option), start.mean(), start.lo, start.hi, posture.mean(), posture.lo, posture.hi,
      impact.mean(), impact.lo, impact.hi);
}

// The prediction's model values off from the scene's (issue 20: the friction and mass the DS
// and the impact rows use are config values): the factor on the box mass (hitting_ds's
// object_mass and the impact contact's) and on the table friction (hitting_ds's friction).
struct ModelError {
  const char* name;
  double mass_factor, friction_factor;
};
constexpr ModelError kModelErrors[] = {
    {"as the scene", 1.0, 1.0},   {"mass x 0.5", 0.5, 1.0},       {"mass x 0.8", 0.8, 1.0},
    {"mass x 1.25", 1.25, 1.0},   {"mass x 2", 2.0, 1.0},         {"friction x 0.5", 1.0, 0.5},
    {"friction x 0.8", 1.0, 0.8}, {"friction x 1.25", 1.0, 1.25}, {"friction x 2", 1.0, 2.0},
};
constexpr const char* kBox = "box";  // the object of configs/hitting.yaml's impact contacts

// The config with the prediction's box mass and friction scaled (edited by key; every impact
// contact on the box).
jolt::config::Node withModelError(const std::string& path, const ModelError& e) {
  jolt::config::Node root = jolt::config::loadFile(path);
  YAML::Node yaml = root.yaml();
  YAML::Node hit = yaml["controller"]["qp"]["tasks"]["hit"];
  hit["object_mass"] = e.mass_factor * hit["object_mass"].as<double>();
  hit["friction"] = e.friction_factor * hit["friction"].as<double>();
  bool found = false;
  for (YAML::Node contact : yaml["controller"]["qp"]["constraints"]["impact"]["contacts"]) {
    if (!contact["object"] || contact["object"].as<std::string>() != kBox) continue;
    contact["object_mass"] = e.mass_factor * contact["object_mass"].as<double>();
    found = true;
  }
  if (!found) root.fail(std::string("no impact contact on the object '") + kBox + "'");
  return root;
}

// The baseline at `goals` for every model error: how far the box ends from the goal when the
// prediction's mass or friction is off (the scene: 0.5 kg, mu 0.1).
void modelErrorSweep(const std::string& config_path, const std::string& assets,
                     const std::vector<int>& indices) {
  std::printf(
      "\nmodel error      box error mean / max [m]  distance error mean [m]  contact speed "
      "mean [m/s]  box speed predicted / MuJoCo mean [m/s]  hits\n");
  for (const ModelError& e : kModelErrors) {
    const Experiment experiment(withModelError(config_path, e), assets);
    const std::vector<Eigen::Vector3d> grid = experiment.sweepGoals();
    Spread error, distance, contact, predicted, measured;
    for (const int i : indices) {
      const HitResult r = experiment.run(Option::kBaseline, grid[i], experiment.placementError(i));
      if (!r.start_ok || !r.impacted) continue;
      error.add(r.error);
      distance.add(r.distance_error);
      contact.add(r.contact_speed);
      predicted.add(r.predicted_box_speed);
      measured.add(r.measured_box_speed);
    }
    std::printf("%-16s %10.3f / %.3f %22.3f %22.3f %24.3f / %.3f %12d/%zu\n", e.name, error.mean(),
                error.n ? error.hi : 0.0, distance.mean(), contact.mean(), predicted.mean(),
                measured.mean(), error.n, indices.size());
    std::fflush(stdout);
  }
}

// Seed 000 figure 9's curves: lambda_h along the posture phase and the approach, the four
// options at one goal (the grid goal nearest the config's last `expect.hitting` goal, or the
// first picked), as hitting_lambda_h.csv (option, t, lambda_h) and hitting_lambda_h.png, with
// `track`'s lambda* and the approach's start marked.
constexpr const char* kLambdaCsv = "hitting_lambda_h.csv";
constexpr const char* kLambdaPlot = "hitting_lambda_h";
constexpr double kSampleTime = 0.001 * kSamplePeriod;  // [s] between lambda_h samples (1 kHz)
constexpr const char* kOptionStyles[] = {
    "with lines lw 1.5 lc rgb '#1f77b4'", "with lines lw 1.5 lc rgb '#ff7f0e'",
    "with lines lw 1.5 lc rgb '#2ca02c'", "with lines lw 1.5 lc rgb '#9467bd'"};

void writeLambdaCurves(const std::string& dir, const std::vector<HitResult>& runs,
                       const Eigen::Vector3d& goal, double posture_time, double lambda_star) {
  std::ofstream csv(dir + "/" + kLambdaCsv);
  csv << "option,t_s,lambda_h_kg\n";
  std::ostringstream script;
  script << "set terminal pngcairo size 1000,600\nset output '" << dir << "/" << kLambdaPlot
         << ".png'\nset grid\nset xlabel 't [s] (posture phase, then the approach)'\n"
         << "set ylabel 'lambda_h [kg]'\n"
         << jolt::logtool::plot::kKeyOffData << jolt::logtool::plot::kBoundsInView;
  char title[160];
  std::snprintf(title, sizeof(title),
                "directional inertia along h before the hit, goal (%.3f, %.3f) (seed 000 fig. 9)",
                goal.x(), goal.y());
  script << "set title '" << title << "'\n";
  if (posture_time > 0.0) {
    script << jolt::logtool::plot::phaseMarkers({{0.0, "posture"}, {posture_time, "approach"}});
  }
  std::string plots;
  int series = 0;
  for (const HitResult& r : runs) {
    if ((r.goal - goal).norm() > 1e-9 || r.lambda_h.empty()) continue;
    const std::string data = dir + "/" + kLambdaPlot + "_" + optionName(r.option) + ".dat";
    std::ofstream out(data);
    for (size_t i = 0; i < r.lambda_h.size(); ++i) {
      const double t = static_cast<double>(i) * kSampleTime;
      out << t << " " << r.lambda_h[i] << "\n";
      csv << optionName(r.option) << "," << t << "," << r.lambda_h[i] << "\n";
    }
    plots += (plots.empty() ? "plot '" : ", '") + data + "' using 1:2 " +
             kOptionStyles[series++ % 4] + " title '" + optionName(r.option) + "'";
  }
  if (plots.empty()) return;
  plots += ", " + std::to_string(lambda_star) + " with lines lw 1 dt 2 lc rgb '#606060' title " +
           "'lambda* of track'";
  script << plots << "\n";
  jolt::logtool::plot::runGnuplot(dir + "/" + kLambdaPlot + ".gp", script.str());
  std::printf("lambda_h along the approach: %s/%s, %s.png\n", dir.c_str(), kLambdaCsv, kLambdaPlot);
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, pose_source;
  int goals_wanted = 0;
  bool model_errors = false;
  jolt::cli::ArgParser parser("jolt-hitting-sweep",
                              "the hitting experiment's goal sweep (issue 20), lock-step");
  parser.option("--config", &config_path, "FILE", "configs/hitting.yaml").required();
  parser.option("--goals", &goals_wanted, "N",
                "N goals picked evenly from the config's grid (0: all of it)",
                jolt::cli::AtLeast(0));
  parser.option("--box-pose-source", &pose_source, "truth|vision",
                "override hitting.box_pose_source (aim from SIM_TRUTH or from vision)");
  parser.flag("--model-errors", &model_errors,
              "then the baseline again with the prediction's box mass and friction off "
              "(x 0.5 .. x 2)");
  parser.epilog(
      "Writes hitting_runs.csv into $JOLT_EXPERIMENT_DIR (else build/hitting-sweep).\n"
      "Exit status: 0 PASS, 1 FAIL, 78 usage or config error.");
  if (const int exit = parser.parseOrExitCode(argc, argv); exit >= 0) return exit;
  try {
    const std::string assets = std::string(JOLT_BINARY_DIR) + "/assets";
    jolt::config::Node root = jolt::config::loadFile(config_path);
    if (!pose_source.empty()) {
      YAML::Node yaml = root.yaml();  // a handle: edits the loaded tree
      yaml["hitting"]["box_pose_source"] = pose_source;
    }
    const Experiment experiment(root, assets);
    const std::vector<Eigen::Vector3d> grid = experiment.sweepGoals();
    const std::vector<int> indices = pick(static_cast<int>(grid.size()), goals_wanted);
    std::printf(
        "option    goal_x goal_y  error_m lateral_m distance_m  lambda_h_kg v_contact v_box_pred "
        "v_box_meas "
        "violations fallbacks lambda_min lambda_max tilt_deg launch_deg error_seen aim_mm "
        "result_mm\n");
    std::vector<HitResult> runs;
    for (const Option option : kOptions) {
      for (const int i : indices) {
        runs.push_back(experiment.run(option, grid[i], experiment.placementError(i)));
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
    // Figure 9's goal: the picked grid goal nearest the last CI goal.
    Eigen::Vector3d curve_goal = grid[indices.front()];
    const std::vector<Eigen::Vector3d> ci_goals = experiment.expectGoals();
    if (!ci_goals.empty()) {
      for (const int i : indices) {
        if ((grid[i] - ci_goals.back()).norm() < (curve_goal - ci_goals.back()).norm()) {
          curve_goal = grid[i];
        }
      }
    }
    const jolt::config::Node& track = root["controller"]["qp"]["tasks"]["track_inertia"];
    writeLambdaCurves(jolt::test_assets::experimentOutputDir("hitting-sweep"), runs, curve_goal,
                      root["hitting"].get<double>("posture_time", 0.0),
                      track.get<double>("lambda_star"));
    const std::vector<jolt::logtool::Verdict> verdicts = judgeSweep(runs);
    jolt::logtool::printVerdicts(std::cout, verdicts);
    if (model_errors) modelErrorSweep(config_path, assets, indices);
    for (const jolt::logtool::Verdict& v : verdicts) {
      if (v.outcome == jolt::logtool::Outcome::kFail) return kExitFail;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jolt-hitting-sweep: %s\n", e.what());
    return jolt::lcmio::kExitConfigError;
  }
  return 0;
}
