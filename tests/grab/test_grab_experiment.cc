// The grab experiment (grab_experiment.h) on the CI grid: 0.4 m/s, the right arm 0, 10 and
// 30 ms late, the four controllers of seed 000 Fig. 8. JOLT_GRAB_FULL=1 (tools/experiment grab)
// runs every speed and lateness of configs/grab.yaml.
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

const Experiment& experiment() {
  static const Experiment e(config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/grab.yaml"));
  return e;
}

TEST(GrabExperiment, FourControllers) {
  std::vector<GrabResult> results;
  const bool full = std::getenv("JOLT_GRAB_FULL") != nullptr;
  const std::vector<double> speeds = full ? experiment().config().speeds : std::vector<double>{0.4};
  for (double speed : speeds) {
    for (double lateness_ms : experiment().config().lateness_ms) {
      for (SpreadingPolicy policy : kPolicies) {
        results.push_back(experiment().run(policy, speed, 1e-3 * lateness_ms));
        printReport({results.back()}, std::cout);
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
  EXPECT_EQ(checks.size(), 3 * speeds.size() * experiment().config().lateness_ms.size() + 2);
}

}  // namespace
}  // namespace jolt::grab_experiment
