// The hitting experiment of issue 20 in lock-step (MuJoCo + the QP at 1 kHz in one process,
// tests/hitting/hitting_experiment.h): configs/hitting.yaml passes its own `expect:` section
// (the hits of expect.hitting.goals for the plain baseline and each null-space option of seed
// 000 §6), and a broken variant (tests/hitting/data/hitting_wrong_box_mass.yaml) FAILs it with
// the measured values. The 20-goal sweep: build/bin/jolt-hitting-sweep.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <iostream>
#include <sstream>

#include "hitting_experiment.h"
#include "jolt/test_assets/verdict_lines.h"

namespace jolt::hitting_experiment {
namespace {

using test_assets::verdictLine;

const std::string kAssets = std::string(JOLT_BINARY_DIR) + "/assets";

// The CI goals' placement errors (hitting.placement_error 2 cm, seed 1) move the box by more
// than this; vision finds it within kAimTolerance (measured <= 3 mm, docs/hitting.md "Vision").
constexpr double kMinPlacementOffset = 0.005;  // [m]
constexpr double kAimTolerance = 0.006;        // [m]

const Experiment& experiment() {
  static const Experiment e(std::string(JOLT_SOURCE_DIR) + "/configs/hitting.yaml", kAssets);
  return e;
}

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
  if (r.vision) {
    std::printf(
        "  vision: aim %.1f mm (table plane %.1f mm, %.2f deg), result %.1f mm (%.2f deg), "
        "error seen %.4f m\n",
        1e3 * r.aim_position_error, 1e3 * r.aim_plane_error, r.aim_yaw_error_deg,
        1e3 * r.result_position_error, r.result_yaw_error_deg, r.error_seen);
  }
}

std::string printed(const std::vector<logtool::Verdict>& verdicts) {
  std::ostringstream out;
  logtool::printVerdicts(out, verdicts);
  std::cout << out.str();
  return out.str();
}

bool passed(const std::vector<logtool::Verdict>& verdicts) {
  for (const logtool::Verdict& v : verdicts) {
    if (v.outcome == logtool::Outcome::kFail) return false;
  }
  return true;
}

TEST(HittingExperiment, PassesItsOwnVerdictsForEveryOption) {
  const std::vector<Eigen::Vector3d> goals = experiment().expectGoals();
  ASSERT_FALSE(goals.empty()) << "configs/hitting.yaml: expect.hitting.goals";
  ASSERT_TRUE(experiment().usesVision()) << "configs/hitting.yaml: hitting.box_pose_source";
  std::vector<HitResult> hits;
  for (const Option option : kOptions) {
    for (size_t i = 0; i < goals.size(); ++i) {
      const PlacementError placement = experiment().placementError(static_cast<int>(i));
      hits.push_back(experiment().run(option, goals[i], placement));
      const HitResult& r = hits.back();
      print(r);
      EXPECT_GT(r.lambda_h_impact, 0.0);
      // The box stands off where the robot was told, and the hit is aimed where vision found
      // it: the aim is near the true box, not at the nominal centre.
      const double offset = (r.box_start - experiment().boxCentre()).norm();
      EXPECT_GT(offset, kMinPlacementOffset)
          << "placement error " << placement.position.transpose();
      EXPECT_LT((r.box_aim - r.box_start).norm(), kAimTolerance) << optionName(option);
    }
  }
  const std::vector<logtool::Verdict> verdicts = judge(experiment().expect(), hits);
  const std::string text = printed(verdicts);
  EXPECT_TRUE(passed(verdicts)) << text;
  // Every check the config asks for was judged (none silently skipped).
  for (const char* check : {"hits", "goal error", "contact speed", "box speed prediction",
                            "vision estimates", "vision position", "vision orientation",
                            "bounds requested", "bounds carried", "bounds motion", "fallbacks"}) {
    EXPECT_NE(text.find(verdictLine("PASS", check)), std::string::npos) << check << "\n" << text;
  }
  EXPECT_NE(text.find("verdict: PASS"), std::string::npos) << text;
}

// The hitting DS's impact model believes the box weighs 2 kg (it is 0.5 kg): the DS asks for a
// faster hit than the pad reaches and the momentum transfer predicts a slower box than MuJoCo
// launches. The verdicts must say so with the measured values.
TEST(HittingExperiment, WrongBoxMassFailsItsVerdictsWithTheMeasuredValues) {
  const Experiment broken(
      std::string(JOLT_SOURCE_DIR) + "/tests/hitting/data/hitting_wrong_box_mass.yaml", kAssets);
  const std::vector<Eigen::Vector3d> goals = broken.expectGoals();
  ASSERT_FALSE(goals.empty());
  std::vector<HitResult> hits = {
      broken.run(Option::kBaseline, goals.front(), broken.placementError(0))};
  print(hits.front());
  const std::vector<logtool::Verdict> verdicts = judge(broken.expect(), hits);
  const std::string text = printed(verdicts);
  EXPECT_FALSE(passed(verdicts)) << text;
  EXPECT_NE(text.find(verdictLine("PASS", "hits") + "1 of 1 struck the box"), std::string::npos)
      << text;
  EXPECT_NE(text.find(verdictLine("FAIL", "contact speed")), std::string::npos) << text;
  EXPECT_NE(text.find(verdictLine("FAIL", "box speed prediction")), std::string::npos) << text;
  EXPECT_NE(text.find("verdict: FAIL"), std::string::npos) << text;
}

// Defect (the 20-goal sweep's `bounds` FAIL, docs/hitting.md "Results"): `track` at the 0.8 m,
// 30 deg goal carried 95 Nm (link7 on the table) and then 115 Nm (the hand on the table) on
// joint 2, bound 87 Nm, 60-75 ms after the box hit. Not the box impact (its carried torques
// were inside the bounds, as the impact-aware rows predict): the pad sank 1.1 cm during the
// approach (the DS pulls back onto its line only weakly near it) and 0.8 cm more while braking
// (the brake damps velocity, holds no height), until link7's and the hand's capsules, 2 cm
// above the table at the start, touched it; nothing in the controller kept the arm off the
// table. Fixed by the `collision` constraint on the table (configs/hitting.yaml). The run must
// strike the box, touch nothing else and carry no flag.
TEST(Regression_HittingArmStruckTheTable, TrackAtThe30DegreeGoalStaysOffTheTable) {
  const HitResult r = experiment().run(Option::kTrack, experiment().goal(0.8, 30.0));
  print(r);
  EXPECT_TRUE(r.start_ok && r.impacted);
  EXPECT_EQ(r.table_impacts, 0);
  EXPECT_EQ(r.bounds.carried, 0);
  EXPECT_EQ(r.bound_violations, 0);
}

// The posture phase (configs/hitting_posture.yaml, docs/hitting.md "Posture phase"): before
// the approach the option alone moves the arm's spare DoF with the pad held, so seed 000
// figure 9's ordering holds at the second CI goal (0.6 m, 20 deg): maximise raises lambda_h in
// the phase and strikes with the highest lambda_h, the baseline keeps its start posture's, and
// track reaches lambda* = 6.5 kg and holds it through the approach within 10% at the impact
// (where the baseline is 14% below it). Without the phase (configs/hitting.yaml) all three
// strike within 1% of each other.
TEST(HittingExperiment, PosturePhaseOrdersLambdaHAsSeedFigure9) {
  const Experiment posture(std::string(JOLT_SOURCE_DIR) + "/configs/hitting_posture.yaml", kAssets);
  const Eigen::Vector3d goal = posture.expectGoals().back();
  const HitResult baseline = posture.run(Option::kBaseline, goal);
  const HitResult maximise = posture.run(Option::kMaximise, goal);
  const HitResult track = posture.run(Option::kTrack, goal);
  for (const HitResult* r : {&baseline, &maximise, &track}) {
    print(*r);
    std::printf("  lambda_h start %.3f kg, after the posture phase %.3f kg\n", r->lambda_h_start,
                r->lambda_h_posture);
    EXPECT_TRUE(r->start_ok && r->impacted);
    EXPECT_EQ(r->bound_violations, 0);
    EXPECT_EQ(r->table_impacts, 0);
  }
  constexpr double kLambdaStar = 6.5, kHoldTolerance = 0.1;  // configs/hitting_posture.yaml
  EXPECT_NEAR(baseline.lambda_h_posture, baseline.lambda_h_start, 0.01);
  EXPECT_GT(maximise.lambda_h_posture, baseline.lambda_h_posture + 1.0);
  EXPECT_GT(maximise.lambda_h_impact, track.lambda_h_impact);
  EXPECT_GT(track.lambda_h_impact, baseline.lambda_h_impact);
  EXPECT_NEAR(track.lambda_h_impact, kLambdaStar, kHoldTolerance * kLambdaStar);
  EXPECT_LT(baseline.lambda_h_impact, (1.0 - kHoldTolerance) * kLambdaStar);  // not by chance
}

// When the aim image does not show the box (the camera turned away from the table),
// the arm does not strike: the run holds its start posture, counts no hit and says why; the
// verdicts FAIL naming it.
TEST(HittingExperiment, BoxNotSeenHoldsAndSaysSo) {
  config::Node root = config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/hitting.yaml");
  // Looking away from the table, level: the box cannot be in the image.
  YAML::Node yaml = root.yaml();  // a handle: edits the loaded tree
  yaml["scene"]["cameras"]["cam_side"]["look_at"] = std::vector<double>{0.9, -5.0, 1.0};
  const Experiment blind(root, kAssets);
  const HitResult r = blind.run(Option::kBaseline, blind.expectGoals().front());
  EXPECT_TRUE(r.start_ok);
  EXPECT_FALSE(r.aim_seen);
  EXPECT_FALSE(r.impacted);
  EXPECT_NE(r.aim_status.find("not_seen"), std::string::npos) << r.aim_status;
  const std::string text = printed(judge(blind.expect(), {r}));
  EXPECT_NE(text.find(verdictLine("FAIL", "hits") + "0 of 1 struck the box; missed: baseline "),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("(box not seen: not_seen"), std::string::npos) << text;
  EXPECT_NE(text.find(verdictLine("FAIL", "vision estimates") + "0 of 1 looks"), std::string::npos)
      << text;
}

// box_pose_source: vision without a camera to look through names the key.
TEST(HittingExperiment, VisionWithoutACameraNamesTheKey) {
  config::Node root = config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/hitting.yaml");
  YAML::Node yaml = root.yaml();
  yaml["sim"].remove("cameras");
  try {
    const Experiment e(root, kAssets);
    FAIL() << "accepted box_pose_source: vision without sim.cameras";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("box_pose_source: vision needs a camera"),
              std::string::npos)
        << e.what();
  }
}

// The sweep's verdicts (jolt-hitting-sweep, tools/experiment hitting) on made-up runs: a run
// that missed the box and a run with a bound flag each FAIL with the run named; clean runs PASS.
TEST(HittingSweepVerdicts, FailNamesAMissedRunAndAFlaggedRun) {
  HitResult clean;
  clean.start_ok = clean.impacted = clean.aim_seen = clean.result_seen = true;
  clean.goal = Eigen::Vector3d(1.05, 0.0, 0.06);
  const std::string pass = printed(judgeSweep({clean, clean}));
  EXPECT_NE(pass.find(verdictLine("PASS", "hits") + "2 of 2 struck the box"), std::string::npos)
      << pass;
  EXPECT_NE(pass.find(verdictLine("PASS", "bounds") + "0 of 2 runs with a bound flag"),
            std::string::npos)
      << pass;

  HitResult missed = clean;
  missed.option = Option::kStein;
  missed.impacted = false;
  HitResult flagged = clean;
  flagged.option = Option::kTrack;
  flagged.bound_violations = 3;
  flagged.bounds.motion = 3;
  const std::vector<logtool::Verdict> verdicts = judgeSweep({clean, missed, flagged});
  const std::string fail = printed(verdicts);
  EXPECT_FALSE(passed(verdicts));
  EXPECT_NE(fail.find(verdictLine("FAIL", "hits") +
                      "2 of 3 struck the box; missed: stein goal (1.050, 0.000) (no impact)"),
            std::string::npos)
      << fail;
  EXPECT_NE(fail.find(verdictLine("FAIL", "bounds") +
                      "1 of 3 runs with a bound flag; worst track goal (1.050, 0.000): 3 "
                      "samples (requested 0, carried 0, motion 3)"),
            std::string::npos)
      << fail;
  EXPECT_FALSE(passed(judgeSweep({})));  // nothing run: nothing confirmed
}

}  // namespace
}  // namespace jolt::hitting_experiment
