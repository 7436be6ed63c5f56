// The verdicts of configs/impact_wall.yaml launched as processes (tools/launch, lock-step, in a
// private network namespace): the scenario passes its own expect: section at its default
// duration, and the broken variant (the obstacle sphere moved onto the approach line,
// tests/scenarios/data/impact_wall_obstacle_in_the_way.yaml) FAILs with the measured values and
// makes tools/launch exit 3. Two Pandas under one controller (configs/dual_panda_reach.yaml,
// issue 16) pass theirs; sent to one point (data/dual_panda_reach_same_target.yaml), the pairs
// between the arms keep the hands apart. The mobile YuMi's whole-body law
// (configs/mobile_yumi_reach.yaml) passes its own. The other scenarios' verdicts:
// test_scenario_demo (panda_reach), test_scenario_governor_launch, test_scenario_vision_launch.
#include <gtest/gtest.h>

#include <string>

#include "jolt/test_assets/launch.h"
#include "jolt/test_assets/verdict_lines.h"

namespace {

using jolt::test_assets::kScenarioDuration;
using jolt::test_assets::LaunchResult;
using jolt::test_assets::verdictLine;

TEST(ScenarioVerdicts, ImpactWallPassesItsOwnVerdicts) {
  const LaunchResult run =
      jolt::test_assets::launchScenario(std::string(JOLT_SOURCE_DIR) + "/configs/impact_wall.yaml",
                                        "verdicts_impact_wall", kScenarioDuration);
  EXPECT_EQ(run.exitCode(), 0) << "see " << run.folder.string() << ".out";
  EXPECT_NE(run.report.find(verdictLine("PASS", "phases") + "pre_position @"), std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find("-> retreat @"), std::string::npos) << run.report;
  EXPECT_NE(run.report.find(verdictLine("PASS", "bounds carried") + "0 of 1 robot impacts"),
            std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find("verdict: PASS"), std::string::npos) << run.report;
}

TEST(ScenarioVerdicts, ImpactWallWithTheObstacleInTheWayFailsWithTheMeasuredValues) {
  const LaunchResult run = jolt::test_assets::launchScenario(
      std::string(JOLT_SOURCE_DIR) + "/tests/scenarios/data/impact_wall_obstacle_in_the_way.yaml",
      "verdicts_impact_wall_obstacle", kScenarioDuration);
  EXPECT_EQ(run.exitCode(), 3) << "see " << run.folder.string() << ".out";
  // The CBF holds the pad off the sphere: no impact, approach times out, the sequence fails.
  EXPECT_NE(run.report.find("-> failed:approach @"), std::string::npos) << run.report;
  EXPECT_NE(run.report.find("; never entered retreat"), std::string::npos) << run.report;
  EXPECT_NE(run.report.find(verdictLine("FAIL", "phase timeouts") + "1 (approach)"),
            std::string::npos)
      << run.report;
  // The closest approach to the moved sphere, measured and named.
  EXPECT_NE(run.report.find(verdictLine("PASS", "clearance")), std::string::npos) << run.report;
  EXPECT_NE(run.report.find(" - obstacle, t = "), std::string::npos) << run.report;
  EXPECT_NE(run.report.find("verdict: FAIL"), std::string::npos) << run.report;
}

// The whole-body law in MuJoCo (configs/mobile_yumi_reach.yaml, issue 16 "Reach beyond the
// arms"): both hands of the mobile YuMi 1.5 m to its right, carried by the velocity-servoed base,
// within 10 mm (measured from the logged joint positions), with no bound violated.
TEST(ScenarioVerdicts, MobileYumiReachesBeyondItsArmsWithTheBase) {
  const LaunchResult run = jolt::test_assets::launchScenario(
      std::string(JOLT_SOURCE_DIR) + "/configs/mobile_yumi_reach.yaml",
      "verdicts_mobile_yumi_reach", kScenarioDuration);
  EXPECT_EQ(run.exitCode(), 0) << "see " << run.folder.string() << ".out";
  EXPECT_NE(run.report.find(verdictLine("PASS", "final yumi_contact_r position")),
            std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find(verdictLine("PASS", "final yumi_contact_l position")),
            std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find(verdictLine("PASS", "bounds requested") + "0 of "), std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find("verdict: PASS"), std::string::npos) << run.report;
}

TEST(ScenarioVerdicts, DualPandaReachPassesItsOwnVerdicts) {
  const LaunchResult run = jolt::test_assets::launchScenario(
      std::string(JOLT_SOURCE_DIR) + "/configs/dual_panda_reach.yaml", "verdicts_dual_panda",
      kScenarioDuration);
  EXPECT_EQ(run.exitCode(), 0) << "see " << run.folder.string() << ".out";
  EXPECT_NE(run.report.find(verdictLine("PASS", "phases") + "reach @"), std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find("-> back @"), std::string::npos) << run.report;
  EXPECT_NE(run.report.find(verdictLine("PASS", "final right_pose.position_m")), std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find(verdictLine("PASS", "bounds motion") + "0 of"), std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find("verdict: PASS"), std::string::npos) << run.report;
}

TEST(ScenarioVerdicts, DualPandaHandsSentToOnePointAreKeptApart) {
  const LaunchResult run = jolt::test_assets::launchScenario(
      std::string(JOLT_SOURCE_DIR) + "/tests/scenarios/data/dual_panda_reach_same_target.yaml",
      "verdicts_dual_panda_same_target", kScenarioDuration);
  EXPECT_EQ(run.exitCode(), 3) << "see " << run.folder.string() << ".out";
  EXPECT_NE(run.report.find(verdictLine("FAIL", "phase timeouts") + "1 (cross_over)"),
            std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find(verdictLine("FAIL", "final left_pose.position_m")), std::string::npos)
      << run.report;
  // Without the pairs between the arms the hands collide in MuJoCo (an impact between them).
  EXPECT_EQ(run.report.find("left_panda_hand/right_panda_hand"), std::string::npos) << run.report;
  EXPECT_NE(run.report.find(verdictLine("PASS", "bounds requested") + "0 of"), std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find(verdictLine("PASS", "fallbacks")), std::string::npos) << run.report;
}

}  // namespace
