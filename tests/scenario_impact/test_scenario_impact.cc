// Impact experiment (design "Headline experiments" 1; docs/impact.md "Experiment"): the Panda
// hits the wall of panda_scene.xml with its pad at reference contact velocities, in lock-step
// with the real simulator (jolt::sim + its command gate) and the real ControllerNode
// (configs/impact_wall.yaml). Four controllers on identical conditions:
//   (a) impact-aware QP: the post-impact joint velocity, torque + torque jump and impulsive
//       force rows of the one-step-ahead predicted impact (seed 004 "State jump = D qdd");
//   (r) (a) with robust rows over an uncertainty set of e, delta_t and the wall (issue 21);
//   (b) the same QP without the impact constraints;
//   (c) conservative: a min-jerk approach (peak speed = reference) to 1 cm before the wall, then
//       a 0.05 m/s creep until the impact is detected.
// Every run: approach - contact (detected by the momentum observer, IMPACT_EVENT) - retreat.
// Judged on SIM_TRUTH: impact records (contact velocity, impulse, joint velocity jump) and the
// hardware-bound flags. Prints the table, bisects the largest contact velocity (b) survives
// without a bound violation, writes CSV time series and (with gnuplot) PNG plots into the
// build directory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "impact_harness.h"

namespace jolt::impact_scenario {
namespace {

struct Experiment {
  std::vector<double> references;
  std::map<Kind, std::vector<RunResult>> results;
  double bisection_reference = 0.0, bisection_contact_velocity = 0.0;
  double best_aware_contact_velocity = 0.0, best_robust_contact_velocity = 0.0;
};

Experiment runExperiment(const std::string& config) {
  std::system(("mkdir -p " + kOutputDir).c_str());
  const std::string name = scenarioName(config);
  std::printf("\n=== %s (%s)\n", name.c_str(), config.c_str());
  const std::vector<double> references = {0.2, 0.5, 0.8, 1.1, 1.5};
  const std::vector<Kind> kinds = {Kind::kImpactAware, Kind::kRobust, Kind::kNoImpactConstraints,
                                   Kind::kConservative};
  std::map<Kind, std::vector<RunResult>> results;
  std::ofstream summary(kOutputDir + "/" + name + "_summary.csv");
  summary << "controller,v_ref,contact_velocity,jump_predicted,jump_measured,jump_error,"
             "impulse_predicted,impulse_measured,impulse_error,peak_qd_ratio,peak_tau_ratio,"
             "peak_load_ratio,average_load_ratio,carried_load_ratio,carried_peak_ratio,"
             "violations,carried_flags,approach_time,task_time,detection_delay_ms,"
             "free_motion_residual,fallback_cycles\n";
  std::printf("\n%s", kRowHeader);
  for (Kind kind : kinds) {
    for (double v_ref : references) {
      const RunResult r = run(config, kind, v_ref, true);
      printRow(kind, v_ref, r);
      summary << shortLabel(kind) << "," << v_ref << "," << r.contact_velocity << ","
              << r.jump_predicted << "," << r.jump_measured << "," << r.jump_error << ","
              << r.impulse_predicted << "," << r.impulse_measured << "," << r.impulse_error << ","
              << r.peak_velocity_ratio << "," << r.peak_torque_ratio << "," << r.peak_load_ratio
              << "," << r.average_load_ratio << "," << r.carried_load_ratio << ","
              << r.carried_peak_ratio << "," << r.violations << "," << r.carried_flags << ","
              << r.approach_time << "," << r.task_time << "," << r.detection_delay_ms << ","
              << r.free_motion_residual << "," << r.fallback_cycles << "\n";
      results[kind].push_back(r);
    }
  }
  summary.close();

  // Bisection over open-loop runs ((b): no impact rows, the velocity task at a fixed
  // reference) for the largest contact velocity without any SIM_TRUTH bound violation.
  double lo = 0.05, hi = references.back();
  double best_contact_velocity = 0.0;
  if (respectsEveryBound(run(config, Kind::kNoImpactConstraints, hi, false))) {
    lo = hi;
  }
  for (int i = 0; i < 7 && hi - lo > 0.01; ++i) {
    const double mid = 0.5 * (lo + hi);
    const RunResult r = run(config, Kind::kNoImpactConstraints, mid, false);
    std::printf(
        "bisection: v_ref %.4f -> contact %.4f m/s, SIM_TRUTH flags %lld, carried load %.2f of "
        "the resilience bound\n",
        mid, r.contact_velocity, static_cast<long long>(r.violations), r.carried_load_ratio);
    if (respectsEveryBound(r)) {
      lo = mid;
      best_contact_velocity = r.contact_velocity;
    } else {
      hi = mid;
    }
  }
  std::printf("bisection result: largest bound-respecting reference %.3f m/s (contact %.3f m/s)\n",
              lo, best_contact_velocity);
  double best_aware = 0.0;
  for (const RunResult& r : results[Kind::kImpactAware]) {
    best_aware = std::max(best_aware, r.contact_velocity);
  }
  std::printf("(a) largest contact velocity %.3f m/s = %.0f%% of the bisection value\n", best_aware,
              best_contact_velocity > 0 ? 100.0 * best_aware / best_contact_velocity : 0.0);
  double best_robust = 0.0;
  for (const RunResult& r : results[Kind::kRobust]) {
    best_robust = std::max(best_robust, r.contact_velocity);
  }
  std::printf("(r) largest contact velocity %.3f m/s = %.0f%% of the bisection value\n",
              best_robust,
              best_contact_velocity > 0 ? 100.0 * best_robust / best_contact_velocity : 0.0);
  for (size_t i = 0; i < references.size(); ++i) {
    const double a = results[Kind::kImpactAware][i].task_time;
    const double c = results[Kind::kConservative][i].task_time;
    const double a_approach = results[Kind::kImpactAware][i].approach_time;
    const double c_approach = results[Kind::kConservative][i].approach_time;
    std::printf(
        "v_ref %.2f: task time (c)/(a) = %.2f / %.2f = %.2f, approach time (c)/(a) = %.2f / %.2f "
        "= %.2f\n",
        references[i], c, a, a > 0 ? c / a : 0.0, c_approach, a_approach,
        a_approach > 0 ? c_approach / a_approach : 0.0);
  }

  // Plots (gnuplot-nox, when installed).
  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
    const std::string base = kOutputDir + "/" + name;
    std::ofstream script(base + "_plots.gp");
    script << "set datafile separator ','\nset terminal png size 1000,700 noenhanced\n"
           << "set output '" << base << "_normal_velocity_1.10.png'\n"
           << "set xlabel 't [s]'\nset ylabel 'pad velocity along -n [m/s]'\n"
           << "plot '" << base << "_a_1.10.csv' using 1:(-$6) with lines title '(a)', '" << base
           << "_b_1.10.csv' using 1:(-$6) with lines title '(b)', '" << base
           << "_c_1.10.csv' using 1:(-$6) with lines title '(c)'\n"
           << "set output '" << base << "_peaks.png'\n"
           << "set xlabel 'v_ref [m/s]'\nset ylabel 'peak post-impact ratio to the bound'\n"
           << "plot '< grep ^a " << base
           << "_summary.csv' using 2:10 with linespoints title '(a) qd/qd_max', '< grep ^b " << base
           << "_summary.csv' using 2:10 with linespoints title '(b) qd/qd_max', '< grep ^a " << base
           << "_summary.csv' using 2:14 with linespoints title '(a) carried load/tau_res', "
           << "'< grep ^b " << base
           << "_summary.csv' using 2:14 with linespoints title '(b) carried load/tau_res', 1 title "
              "'bound'\n";
    script.close();
    EXPECT_EQ(std::system(("gnuplot " + base + "_plots.gp").c_str()), 0);
  } else {
    std::printf("gnuplot not found: CSV only in %s\n", kOutputDir.c_str());
  }

  Experiment experiment;
  experiment.references = references;
  experiment.results = results;
  experiment.bisection_reference = lo;
  experiment.bisection_contact_velocity = best_contact_velocity;
  experiment.best_aware_contact_velocity = best_aware;
  experiment.best_robust_contact_velocity = best_robust;
  return experiment;
}

// Must-show items (design "Headline experiments" 1) on the wall scenario.
TEST(ScenarioImpact, ImpactAwareQpHitsTheWallAsFastAsTheBoundsAllow) {
  const Experiment e = runExperiment(kConfigDir + "impact_wall.yaml");
  const auto& a_runs = e.results.at(Kind::kImpactAware);
  const auto& r_runs = e.results.at(Kind::kRobust);
  const auto& b_runs = e.results.at(Kind::kNoImpactConstraints);
  const auto& c_runs = e.results.at(Kind::kConservative);
  for (size_t i = 0; i < e.references.size(); ++i) {
    const double v_ref = e.references[i];
    const RunResult& a = a_runs[i];
    // (a) keeps the joint velocity, requested torque and position bounds and never falls back;
    // with the nominal model (delta_t = 7 ms) the carried load over the true 6-8 ms phase
    // reaches 1.18 of the bound at 1.5 m/s (SIM_TRUTH carried flag; docs/impact.md): the
    // load the rows predict (J^T I / delta_t of the model) stays within 5 %.
    EXPECT_TRUE(a.hit && a.finished) << "(a) at " << v_ref << ": " << a.end_phase;
    EXPECT_EQ(a.violations - a.carried_flags, 0) << "(a) at " << v_ref;
    EXPECT_EQ(a.fallback_cycles, 0) << "(a) at " << v_ref;
    EXPECT_LE(a.average_load_ratio, 1.05) << "(a) at " << v_ref;
    // (r), the robust rows over e in [0.1, 0.3], delta_t in [5, 9] ms, surface +- 1 cm, never
    // violates a bound, the carried load included (tolerance 5 %: the impulse prediction error).
    const RunResult& r = r_runs[i];
    EXPECT_TRUE(r.hit && r.finished) << "(r) at " << v_ref << ": " << r.end_phase;
    EXPECT_EQ(r.violations, 0) << "(r) at " << v_ref;
    EXPECT_EQ(r.fallback_cycles, 0) << "(r) at " << v_ref;
    EXPECT_LE(r.carried_load_ratio, 1.05) << "(r) at " << v_ref;
    // Predictions of the corner hit: normal impulse within 10 %, joint velocity jump within
    // 35 % (docs/impact.md has the measured values).
    EXPECT_LT(a.impulse_error, 0.10) << "(a) at " << v_ref;
    EXPECT_LT(a.jump_error, 0.35) << "(a) at " << v_ref;
    EXPECT_LE(a.detection_delay_ms, 2.0) << "(a) at " << v_ref;
    EXPECT_TRUE(c_runs[i].hit && c_runs[i].finished) << "(c) at " << v_ref;
    // (b) exceeds the impact-resilience bound from 0.5 m/s on.
    if (v_ref >= 0.5) {
      EXPECT_FALSE(respectsEveryBound(b_runs[i])) << "(b) at " << v_ref;
    }
  }
  // (b) at the highest reference also trips SIM_TRUTH's joint velocity flags.
  EXPECT_GT(b_runs.back().velocity_flags, 0);
  // (r)'s contact velocity against the largest one (b) survives (bisection, judged on every
  // SIM_TRUTH flag including the carried load): 79 % measured, the price of covering the set
  // (its worst vertex e = 0.3, delta_t = 5 ms vs the true ~0.2, 6-8 ms).
  ASSERT_GT(e.bisection_contact_velocity, 0.0);
  EXPECT_GT(e.best_robust_contact_velocity / e.bisection_contact_velocity, 0.70);
  EXPECT_LE(e.best_robust_contact_velocity / e.bisection_contact_velocity, 1.05);
  // (c) is slower than (a) at every reference (the factors are printed).
  for (size_t i = 0; i < e.references.size(); ++i) {
    EXPECT_GT(c_runs[i].task_time, a_runs[i].task_time) << e.references[i];
    EXPECT_GT(c_runs[i].approach_time, a_runs[i].approach_time) << e.references[i];
  }
}

}  // namespace
}  // namespace jolt::impact_scenario

namespace jolt::impact_scenario {
namespace {

// Regression (issue 21): with the post-impact joint velocity bounds at 0.4x and v_ref 1.5 m/s
// the braking envelope's v_cap, which looked at the torque and force rows only, let the arm
// enter the zone faster than the velocity rows afford: one infeasible QP cycle (fallback) at
// zone entry. v_cap now also bounds |s (u + w)| <= qd_max (ImpactConstraint::updateApproachRow).
TEST(ScenarioImpact, BrakingEnvelopeCapIgnoredThePostImpactVelocityRows) {
  constexpr double kBoundScale = 0.4;
  const Adjust slow_joints = [](YAML::Node controller) {
    YAML::Node bounds = controller["qp"]["constraints"]["impact"]["joint_velocity_bounds"];
    for (size_t i = 0; i < bounds.size(); ++i) bounds[i] = kBoundScale * bounds[i].as<double>();
  };
  for (const Kind kind : {Kind::kImpactAware, Kind::kRobust}) {
    const RunResult r = run(kConfigDir + "impact_wall.yaml", kind, 1.5, false, slow_joints);
    std::printf(
        "%s, joint velocity bounds x%.1f, v_ref 1.5: contact %.3f m/s, peak qd/max %.2f, "
        "fallbacks %d, SIM_TRUTH violations %lld\n",
        label(kind), kBoundScale, r.contact_velocity, r.peak_velocity_ratio, r.fallback_cycles,
        static_cast<long long>(r.violations));
    EXPECT_TRUE(r.hit && r.finished) << label(kind) << ": " << r.end_phase;
    EXPECT_EQ(r.fallback_cycles, 0) << label(kind);
  }
}

}  // namespace
}  // namespace jolt::impact_scenario
