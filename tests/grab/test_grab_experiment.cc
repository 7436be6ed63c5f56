// The grab experiment (grab_experiment.h) on the CI grid: 0.4 m/s, the right arm 0, 10 and
// 30 ms late, the box where it should be, the four controllers of seed 000 Fig. 8.
// JOLT_GRAB_FULL=1 (tools/experiment grab) runs every speed, lateness and box shift of
// configs/grab.yaml.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>

#include <yaml-cpp/yaml.h>

#include "grab_experiment.h"
#include "jolt/test_assets/experiment.h"

namespace jolt::grab_experiment {
namespace {

using control::SpreadingPolicy;
constexpr SpreadingPolicy kPolicies[] = {SpreadingPolicy::kNone, SpreadingPolicy::kNoInterim,
                                         SpreadingPolicy::kFeedbackWindow,
                                         SpreadingPolicy::kInterim};

constexpr double kCiSpeed = 0.4;    // [m/s]
constexpr double kLateness = 0.01;  // [s]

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
  const std::vector<logtool::Verdict> checks = judge(results);
  EXPECT_TRUE(printVerdicts(checks, std::cout));
  // Each condition's three checks, the grasps and the fallbacks.
  EXPECT_EQ(checks.size(), 3 * speeds.size() * config.lateness_ms.size() * shifts.size() + 2);
}

// The controller's model off from the simulator's, the interim mode at 0.4 m/s with the right
// arm 10 ms late: the box heavier than the controller assumes (its weight feed-forward and the
// impact map keep 2 kg), and the pad-box friction lower than the squeeze was sized for (the
// pads' and the box's geom friction: MuJoCo uses the larger of a pair's).
// Both impacts are still detected and the QP never falls back; whether the box is held is
// printed (docs/grab.md "Model errors").
TEST(GrabExperiment, ModelErrors) {
  struct Variant {
    const char* name;
    double mass, friction;  // the simulator's box mass [kg], pad-box friction
  };
  // The scene's: box 2 kg; pad-box friction 0.8, the larger of the pads' (the default contact,
  // 0.8) and the box's (0.5).
  constexpr double kNominalMass = 2.0, kNominalFriction = 0.8;
  const Variant variants[] = {{"nominal", kNominalMass, kNominalFriction},
                              {"box 2.5 kg", 2.5, kNominalFriction},
                              {"box 3 kg", 3.0, kNominalFriction},
                              {"friction 0.5", kNominalMass, 0.5},
                              {"friction 0.3", kNominalMass, 0.3}};
  for (const Variant& v : variants) {
    config::Node root = config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/grab.yaml");
    YAML::Node yaml = root.yaml();            // a handle: edits the loaded tree
    yaml["grab"]["box_mass"] = kNominalMass;  // the controller keeps its model
    yaml["scene"]["objects"]["box"]["mass"] = v.mass;
    if (v.friction != kNominalFriction) {
      yaml["scene"]["physics"]["contact"]["friction"][0] = v.friction;  // the pads'
      yaml["scene"]["objects"]["box"]["friction"][0] = v.friction;
    }
    const Experiment e(root);
    const GrabResult r = e.run(SpreadingPolicy::kInterim, kCiSpeed, kLateness);
    std::cout << v.name << ":\n";
    printReport({r}, std::cout);
    EXPECT_FALSE(std::isnan(r.detected[0]) || std::isnan(r.detected[1])) << v.name;
    EXPECT_EQ(r.qp_fallbacks, 0) << v.name;
    if (v.mass == kNominalMass && v.friction == kNominalFriction) {
      EXPECT_TRUE(r.grasped);
    }
  }
}

}  // namespace
}  // namespace jolt::grab_experiment
