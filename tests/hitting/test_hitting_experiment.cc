// The hitting experiment of issue 20 in lock-step (MuJoCo + the QP at 1 kHz in one process,
// tests/hitting/hitting_experiment.h): the short CI variant, two goals for the plain baseline
// and each null-space option of seed 000 §6. The 20-goal sweep: build/bin/jolt-hitting-sweep.
#include <gtest/gtest.h>

#include <cstdio>

#include "hitting_experiment.h"

namespace jolt::hitting_experiment {
namespace {

const Experiment& experiment() {
  static const Experiment e(std::string(JOLT_SOURCE_DIR) + "/configs/hitting.yaml",
                            std::string(JOLT_BINARY_DIR) + "/assets");
  return e;
}

constexpr double kSpeedTolerance = 0.1;    // relative
constexpr double kMinSpeedFraction = 0.7;  // contact speed / DS speed
constexpr double kMaxError = 0.25;         // [m]

void print(const HitResult& r) {
  double lo = 1e9, hi = 0.0;
  for (double l : r.lambda_h) lo = std::min(lo, l), hi = std::max(hi, l);
  std::printf(
      "%-9s goal (%.3f, %.3f): error %.4f m travel %.3f m, lambda_h %.3f kg (approach "
      "%.3f..%.3f), lateral %.4f m, distance %.4f m, contact %.3f m/s (DS %.3f), box %.3f m/s "
      "predicted %.3f, "
      "violations %lld, fallbacks %d, approach %.3f s\n",
      optionName(r.option), r.goal.x(), r.goal.y(), r.error, r.travel, r.lambda_h_impact, lo, hi,
      r.lateral_error, r.distance_error, r.contact_speed, r.commanded_speed, r.measured_box_speed,
      r.predicted_box_speed, static_cast<long long>(r.bound_violations), r.qp_fallbacks,
      r.approach_time);
}

TEST(HittingExperiment, TwoGoalsPerOption) {
  const std::vector<Eigen::Vector3d> goals = {experiment().goal(0.4, 0.0),
                                              experiment().goal(0.6, 20.0)};
  for (const Option option : kOptions) {
    for (const auto& goal : goals) {
      const HitResult r = experiment().run(option, goal);
      print(r);
      ASSERT_TRUE(r.start_ok);
      ASSERT_TRUE(r.impacted);
      EXPECT_EQ(r.bound_violations, 0);
      EXPECT_EQ(r.qp_fallbacks, 0);
      // The momentum transfer at the measured lambda_h and contact speed predicts the box's
      // launch speed in MuJoCo (restitution calibrated, docs/hitting.md).
      EXPECT_NEAR(r.measured_box_speed, r.predicted_box_speed,
                  kSpeedTolerance * r.predicted_box_speed);
      // Today's performance (docs/hitting.md "Results"): the pad reaches ~80% of the DS speed
      // in the 0.2 m approach and angled hits leave ~10 deg off h, so the box stops short and
      // beside the goal. Bounds that fail if the hit gets worse.
      EXPECT_GT(r.contact_speed, kMinSpeedFraction * r.commanded_speed);
      EXPECT_LT(r.error, kMaxError);
      EXPECT_GT(r.lambda_h_impact, 0.0);
    }
  }
}

}  // namespace
}  // namespace jolt::hitting_experiment
