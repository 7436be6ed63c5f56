// The model-mismatch sweep (issue 21, docs/impact.md "Mismatch sweep"): the simulator stays as
// it is (the wall of configs/impact_wall.yaml: e ~ 0.2, impulsive phase 6-8 ms), the controller
// believes another restitution, impact duration and wall position. Per cell, the nominal
// impact-aware rows (a) and the robust rows (r) over an interval around the belief:
//   e in [e_b - kRestitutionHalfWidth, e_b + kRestitutionHalfWidth] (within [0, 1]),
//   delta_t in [dt_b / kDurationFactor, dt_b x kDurationFactor], surface +- kSurfaceTolerance.
// Judged on SIM_TRUTH only: the carried load (phase average of tau_requested + J^T f over the
// resilience bound), the violations (requested torque, carried, any), the contact speed, the
// QP fallbacks. A cell's truth is "inside" when the run's own SIM_TRUTH restitution and phase
// duration lie inside its intervals and the wall offset within the tolerance; there the robust
// rows must keep carried <= 1.05 of the bound and 0 violations.
//
// CI runs the short variant (kShortCells); the full 3 x 3 x 2 table:
//   JOLT_IMPACT_SWEEP=full build/bin/test_impact_sweep
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "impact_harness.h"

namespace jolt::impact_scenario {
namespace {

constexpr double kReference = 0.8;             // [m/s] v_ref, above every controller's cap
constexpr double kRestitutionHalfWidth = 0.2;  // robust interval around the believed e
constexpr double kDurationFactor = 2.5;        // robust interval [dt_b / f, dt_b f]
constexpr double kSurfaceTolerance = 0.015;    // [m] covers the +-1 cm offsets
constexpr double kCarriedTolerance = 1.05;     // the impulse prediction error (0-7 %)

struct Cell {
  double restitution;  // believed e
  double duration;     // believed delta_t [s]
  // Believed wall minus true wall along the normal (surface -> robot) [m]: + believes the wall
  // nearer to the robot than it is, - farther.
  double surface_offset;
};

struct CellResult {
  Cell cell;
  RunResult nominal, robust;
  RobustSet set;
  double true_restitution = 0.0, true_duration = 0.0;  // from the robust run's record
  bool inside = false;
};

std::vector<Cell> fullCells() {
  std::vector<Cell> cells;
  for (double e : {0.0, 0.2, 0.5}) {
    for (double dt : {0.003, 0.007, 0.015}) {
      for (double offset : {-0.01, 0.01}) cells.push_back({e, dt, offset});
    }
  }
  return cells;
}

// The failing beliefs (delta_t 15 ms, e = 0), the exact belief, one cell outside.
const std::vector<Cell> kShortCells = {
    {0.2, 0.015, 0.01}, {0.0, 0.007, -0.01}, {0.2, 0.007, 0.01}, {0.5, 0.007, -0.01}};

RobustSet robustSetFor(const Cell& cell) {
  RobustSet set;
  set.e_min = std::max(0.0, cell.restitution - kRestitutionHalfWidth);
  set.e_max = std::min(1.0, cell.restitution + kRestitutionHalfWidth);
  set.dt_min = cell.duration / kDurationFactor;
  set.dt_max = cell.duration * kDurationFactor;
  set.surface_tolerance = kSurfaceTolerance;
  return set;
}

// The believed model of the cell (and with `set`, its robust rows) on the wall contact.
Adjust believe(const Cell& cell, const RobustSet* set) {
  return [cell, set](YAML::Node controller) {
    YAML::Node contact = controller["qp"]["constraints"]["impact"]["contacts"][0];
    contact["restitution"] = cell.restitution;
    contact["impact_duration"] = cell.duration;
    const auto n = contact["normal"].as<std::vector<double>>();
    for (int k = 0; k < 3; ++k) {
      contact["surface_point"][k] =
          contact["surface_point"][k].as<double>() + cell.surface_offset * n[k];
    }
    if (set) {
      contact["robust"] = robustSection(*set);
    } else {
      contact.remove("robust");
    }
  };
}

CellResult runCell(const Cell& cell) {
  CellResult result;
  result.cell = cell;
  result.set = robustSetFor(cell);
  const std::string config = kConfigDir + "impact_wall.yaml";
  result.nominal = run(config, Kind::kImpactAware, kReference, false, believe(cell, nullptr));
  result.robust = run(config, Kind::kImpactAware, kReference, false, believe(cell, &result.set));
  // The truth of the cell: the robust run's impact, or the nominal run's when the robust rows
  // allowed too little speed to reach the wall within the phase timeout (the sim is the same).
  const RunResult& judged = result.robust.hit ? result.robust : result.nominal;
  result.true_restitution = judged.true_restitution;
  result.true_duration = 1e-3 * judged.phase_ms;
  result.inside = judged.hit && result.true_restitution >= result.set.e_min &&
                  result.true_restitution <= result.set.e_max &&
                  result.true_duration >= result.set.dt_min &&
                  result.true_duration <= result.set.dt_max &&
                  std::abs(cell.surface_offset) <= result.set.surface_tolerance;
  return result;
}

void printCell(const CellResult& c, std::ofstream& csv) {
  const auto row = [&](const char* rows, const RunResult& r) {
    std::printf(
        "%4.2f %5.1f %+5.1f | %-7s | %5.2f %5.2f | %3lld %3lld %3lld | %5.3f | %4d | %-6s\n",
        c.cell.restitution, 1e3 * c.cell.duration, 1e2 * c.cell.surface_offset, rows,
        r.carried_load_ratio, r.carried_peak_ratio, static_cast<long long>(r.torque_flags),
        static_cast<long long>(r.carried_flags), static_cast<long long>(r.violations),
        r.contact_velocity, r.fallback_cycles, r.hit ? r.end_phase.c_str() : "no hit");
    csv << c.cell.restitution << "," << c.cell.duration << "," << c.cell.surface_offset << ","
        << rows << "," << r.carried_load_ratio << "," << r.carried_peak_ratio << ","
        << r.torque_flags << "," << r.carried_flags << "," << r.violations << ","
        << r.contact_velocity << "," << r.fallback_cycles << "," << c.inside << "\n";
  };
  row("nominal", c.nominal);
  row("robust", c.robust);
  std::printf(
      "               | set e [%.2f, %.2f] dt [%.1f, %.1f] ms +-%.1f cm; truth e %.3f, phase %.0f "
      "ms: %s | price %.0f%%\n",
      c.set.e_min, c.set.e_max, 1e3 * c.set.dt_min, 1e3 * c.set.dt_max,
      1e2 * c.set.surface_tolerance, c.true_restitution, 1e3 * c.true_duration,
      c.inside ? "inside" : "OUTSIDE",
      c.nominal.contact_velocity > 0
          ? 100.0 * (1.0 - c.robust.contact_velocity / c.nominal.contact_velocity)
          : 0.0);
}

std::vector<CellResult> sweep(const std::vector<Cell>& cells, const std::string& name) {
  std::system(("mkdir -p " + kOutputDir).c_str());
  std::ofstream csv(kOutputDir + "/" + name + ".csv");
  csv << "believed_e,believed_duration,surface_offset,rows,carried_load_ratio,"
         "carried_peak_ratio,requested_torque_flags,carried_flags,violations,contact_velocity,"
         "fallback_cycles,truth_inside\n";
  std::printf(
      "\nMismatch sweep (v_ref %.1f m/s, sim fixed: e ~ 0.2, phase 6-8 ms, wall x = 0.73)\n"
      "e_b  dt_ms dx_cm | rows    | carr/res cpk/res | req carr viol | v_cont | fallb | end\n",
      kReference);
  std::vector<CellResult> results;
  for (const Cell& cell : cells) {
    results.push_back(runCell(cell));
    printCell(results.back(), csv);
  }
  return results;
}

void expectRobustInside(const std::vector<CellResult>& results) {
  int inside = 0;
  for (const CellResult& c : results) {
    SCOPED_TRACE(testing::Message() << "cell e " << c.cell.restitution << ", dt " << c.cell.duration
                                    << ", offset " << c.cell.surface_offset);
    if (!c.inside) continue;
    ++inside;
    EXPECT_LE(c.robust.carried_load_ratio, kCarriedTolerance);
    EXPECT_EQ(c.robust.violations, 0);
    EXPECT_EQ(c.robust.fallback_cycles, 0);
  }
  EXPECT_GT(inside, 0) << "no cell has its truth inside the intervals: the sweep tests nothing";
}

TEST(ImpactSweep, RobustRowsHoldWheneverTheTruthIsInsideTheirIntervals) {
  const char* variant = std::getenv("JOLT_IMPACT_SWEEP");
  const bool full = variant && std::string(variant) == "full";
  const std::vector<CellResult> results =
      sweep(full ? fullCells() : kShortCells, full ? "impact_sweep_full" : "impact_sweep_short");
  expectRobustInside(results);
  // The finding holds for the nominal rows: believing delta_t = 15 ms (the sim's ~7)
  // overloads the joints (carried flag), the robust rows over [6, 37.5] ms do not.
  const auto it = std::find_if(results.begin(), results.end(), [](const CellResult& c) {
    return c.cell.restitution == 0.2 && c.cell.duration == 0.015 && c.cell.surface_offset > 0.0;
  });
  ASSERT_NE(it, results.end());
  const CellResult& long_duration = *it;
  EXPECT_GT(long_duration.nominal.carried_load_ratio, 1.5);
  EXPECT_GT(long_duration.nominal.carried_flags, 0);
  EXPECT_TRUE(long_duration.inside);
}

}  // namespace
}  // namespace jolt::impact_scenario
