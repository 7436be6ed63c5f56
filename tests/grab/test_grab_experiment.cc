// The grab experiment (grab_experiment.h) on the CI grid: 0.4 m/s, the right arm 0, 10 and
// 30 ms late, the box where it should be, the four controllers of seed 000 Fig. 8.
// JOLT_GRAB_FULL=1 (tools/experiment grab) runs every speed, lateness and box shift of
// configs/grab.yaml.
#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>

#include "grab_experiment.h"
#include "jolt/test_assets/experiment.h"

namespace jolt::grab_experiment {
namespace {

using control::SpreadingPolicy;
constexpr SpreadingPolicy kPolicies[] = {SpreadingPolicy::kNone, SpreadingPolicy::kNoInterim,
                                         SpreadingPolicy::kFeedbackWindow,
                                         SpreadingPolicy::kInterim};

constexpr double kCiSpeed = 0.4;  // [m/s]

const Experiment& experiment() {
  static const Experiment e(config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/grab.yaml"));
  return e;
}

TEST(GrabExperiment, FourControllers) {
  std::vector<GrabResult> results;
  const bool full = std::getenv("JOLT_GRAB_FULL") != nullptr;
  const GrabConfig& config = experiment().config();
  const std::vector<double> speeds = full ? config.speeds : std::vector<double>{kCiSpeed};
  const std::vector<double> shifts = full ? config.box_shifts : std::vector<double>{0.0};
  for (double shift : shifts) {
    for (double speed : speeds) {
      for (double lateness_ms : config.lateness_ms) {
        for (SpreadingPolicy policy : kPolicies) {
          results.push_back(experiment().run(policy, speed, 1e-3 * lateness_ms, shift));
          printReport({results.back()}, std::cout);
        }
      }
    }
  }
  std::cout << "\n";
  printReport(results, std::cout);
  writeCsv(results, test_assets::experimentOutputDir("grab") + "/grab_runs.csv");
  for (const GrabResult& r : results) EXPECT_TRUE(r.start_ok);
  const std::vector<Check> checks = judge(results);
  EXPECT_TRUE(printVerdicts(checks, std::cout));
  // Each condition's three checks, the grasps and the fallbacks.
  EXPECT_EQ(checks.size(), 3 * speeds.size() * config.lateness_ms.size() * shifts.size() + 2);
}

}  // namespace
}  // namespace jolt::grab_experiment
