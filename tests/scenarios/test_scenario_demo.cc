// The default scenario (configs/panda_reach.yaml, what tools/demo runs) end to end: tools/launch
// starts logger, QP controller and simulator through jolt-procman in lock-step; the run of its
// default duration must finish its sequence and pass every verdict of its expect: section, answer
// every state, violate no bound, and two runs must log identical ROBOT_STATE streams (the design's
// lock-step determinism). A target outside the workspace FAILs the verdicts with the measured
// values and tools/launch exits 3.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>
#include <jolt_msgs/robot_state_t.hpp>
#include <lcm/lcm-cpp.hpp>

#include "jolt/test_assets/launch.h"
#include "jolt/test_assets/verdict_lines.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <sys/wait.h>

namespace {

namespace fs = std::filesystem;

using jolt::test_assets::LaunchResult;
using jolt::test_assets::verdictLine;

LaunchResult launchDemo(const std::string& name, double duration_s) {
  return jolt::test_assets::launchScenario(
      std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml", name, duration_s);
}

// Hash and count of the ROBOT_STATE payloads in the run's log, in log order. A state the
// simulator re-published while waiting (same seq) is counted once, so a slow answer does not
// change the stream.
std::pair<size_t, int> robotStateStream(const fs::path& folder) {
  size_t hash = 0;
  int count = 0;
  int64_t last_seq = -1;
  jolt::test_assets::forEachLogEvent(folder, [&](const lcm::LogEvent& event) {
    if (event.channel != "ROBOT_STATE") return;
    jolt_msgs::robot_state_t state;
    if (state.decode(event.data, 0, event.datalen) != event.datalen) {
      ADD_FAILURE() << "undecodable ROBOT_STATE in " << folder;
      return;
    }
    if (state.seq <= last_seq) return;
    last_seq = state.seq;
    const std::string payload(static_cast<const char*>(event.data), event.datalen);
    hash = hash * 1000003u ^ std::hash<std::string>()(payload);
    ++count;
  });
  return {hash, count};
}

TEST(ScenarioDemo, LockStepRunOfTheDefaultDurationPassesItsVerdictsSafeAndDeterministic) {
  const LaunchResult first = launchDemo("demo_a", jolt::test_assets::kScenarioDuration);
  ASSERT_EQ(first.exitCode(), 0) << "see " << first.folder.string() << ".out";
  EXPECT_NE(first.report.find("states never answered 0, states missing from the log 0"),
            std::string::npos)
      << first.report;
  EXPECT_NE(first.report.find("no bound violated"), std::string::npos) << first.report;
  EXPECT_NE(first.report.find("fallback cycles 0"), std::string::npos) << first.report;
  // The sequence finished inside the default duration, and every check passed.
  EXPECT_NE(first.report.find("-> reach_rotated @"), std::string::npos) << first.report;
  EXPECT_NE(first.report.find("-> done @"), std::string::npos) << first.report;
  EXPECT_NE(first.report.find("verdict: PASS"), std::string::npos) << first.report;
  EXPECT_EQ(first.report.find("  FAIL  "), std::string::npos) << first.report;
  // tools/launch plotted the run with its config: the clearance plot, phases marked.
  EXPECT_TRUE(fs::exists(first.folder / "plots" / "clearance.png")) << first.folder;
  std::ifstream clearance_script(first.folder / "plots" / "clearance.gp");
  std::stringstream gp;
  gp << clearance_script.rdbuf();
  EXPECT_NE(gp.str().find("set label 'through_obstacle' at "), std::string::npos) << gp.str();

  const LaunchResult second = launchDemo("demo_b", jolt::test_assets::kScenarioDuration);
  ASSERT_EQ(second.exitCode(), 0) << "see " << second.folder.string() << ".out";
  const auto [hash_a, count_a] = robotStateStream(first.folder);
  const auto [hash_b, count_b] = robotStateStream(second.folder);
  // The default 15 s at 1 kHz: states 0..15000.
  EXPECT_GE(count_a, 15000);
  EXPECT_EQ(count_a, count_b);
  EXPECT_EQ(hash_a, hash_b) << "two lock-step runs logged different ROBOT_STATE streams";
}

TEST(ScenarioDemo, TargetOutsideTheWorkspaceFailsItsVerdictsWithTheMeasuredValues) {
  const LaunchResult run = jolt::test_assets::launchScenario(
      std::string(JOLT_SOURCE_DIR) +
          "/tests/scenarios/data/panda_reach_target_outside_workspace.yaml",
      "demo_outside_workspace", jolt::test_assets::kScenarioDuration);
  EXPECT_EQ(run.exitCode(), 3) << "see " << run.folder.string() << ".out";
  // reach_left cannot reach z = 1.4 m: it ends on its 8 s timeout, said by the controller.
  EXPECT_NE(run.report.find(verdictLine("FAIL", "phase timeouts") + "1 (reach_left)"),
            std::string::npos)
      << run.report;
  EXPECT_NE(run.report.find("verdict: FAIL"), std::string::npos) << run.report;
  std::ifstream controller_log(run.folder / "output" / "controller.log");
  std::stringstream controller;
  controller << controller_log.rdbuf();
  // Said once, when the moving reference leaves the workspace (z > 1.2 m) on its way up.
  const size_t said = controller.str().find("phase reach_left: ee_pose reference (");
  ASSERT_NE(said, std::string::npos) << controller.str();
  EXPECT_NE(controller.str().find(") m is outside the workspace", said), std::string::npos)
      << controller.str();
  EXPECT_NE(controller.str().find("phase reach_left timed out at t = "), std::string::npos)
      << controller.str();
  std::ifstream out(run.folder.string() + ".out");
  std::stringstream launch;
  launch << out.rdbuf();
  EXPECT_NE(launch.str().find("(verdict FAIL, exit status 3)"), std::string::npos) << launch.str();
}

// Replays the logged ROBOT_STATE stream of `run` into a fresh jolt-controller started with
// `config` and returns jolt-log replay's exit status (0: every command matched the log).
// jolt-log replay --lcm starts that controller itself (--lockstep, on its private URL).
int replayInto(const LaunchResult& run, const fs::path& config, const std::string& tag) {
  const std::string out = run.folder.string() + "." + tag + ".replay.out";
  const std::string command = std::string(JOLT_BINARY_DIR) + "/bin/jolt-log replay " +
                              run.folder.string() + " --lcm --config " + config.string() + " > " +
                              out + " 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A 5 % gain change: small, but the replayed commands must differ beyond the replay's tolerance.
constexpr double kChangedGainFactor = 1.05;

TEST(ScenarioDemo, ReplayRegressionPassesUnchangedAndFailsOnAChangedGain) {
  const LaunchResult run = launchDemo("demo_replay", 1.0);
  // Cut at 1 s, in the first phase: the verdicts say so (exit 3), the log is whole.
  ASSERT_EQ(run.exitCode(), 3) << "see " << run.folder.string() << ".out";
  EXPECT_NE(run.report.find("; never entered through_obstacle"), std::string::npos) << run.report;
  const fs::path config = run.folder / "config.yaml";  // the launch's snapshot
  EXPECT_EQ(replayInto(run, config, "unchanged"), 0)
      << "see " << run.folder.string() << ".unchanged.replay.out";

  // The same scenario with the posture task's stiffness changed by 5 % must be caught.
  YAML::Node changed = YAML::LoadFile(config.string());
  YAML::Node stiffness = changed["controller"]["qp"]["tasks"]["posture"]["stiffness"];
  ASSERT_TRUE(stiffness.IsScalar())
      << "panda_reach.yaml has no posture stiffness; update this test";
  stiffness = stiffness.as<double>() * kChangedGainFactor;
  const fs::path changed_config = run.folder / "changed_gain.yaml";
  std::ofstream(changed_config) << changed;
  EXPECT_EQ(replayInto(run, changed_config, "changed"), 1)
      << "see " << run.folder.string() << ".changed.replay.out";
}

}  // namespace
