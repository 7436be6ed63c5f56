// Golden ROBOT_STATE streams of the lock-step scenarios launched as process groups
// (tools/launch --lockstep, inside a private network namespace): each stream must hash to the
// value kept in tests/golden/robot_state_hashes.txt (jolt/test_assets/golden.h says what is
// hashed and how to update it). vision_strike is kept by tests/scenario_vision, whose in-process
// lock-step loop is the deterministic form of that scenario.
#include <gtest/gtest.h>
#include <jolt_msgs/robot_state_t.hpp>

#include <string>

#include "jolt/test_assets/golden.h"
#include "jolt/test_assets/launch.h"

namespace {

struct Scenario {
  const char* name;
  double duration_s;  // the scenario's own default (its sim process's JOLT_DURATION)
};

class GoldenStream : public ::testing::TestWithParam<Scenario> {};

TEST_P(GoldenStream, RobotStateStreamMatchesTheGoldenHash) {
  const Scenario& scenario = GetParam();
  const std::string config = std::string(JOLT_SOURCE_DIR) + "/configs/" + scenario.name + ".yaml";
  const jolt::test_assets::LaunchResult run = jolt::test_assets::launchScenario(
      config, std::string("golden_") + scenario.name, scenario.duration_s);
  ASSERT_EQ(run.exit_status, 0) << "tools/launch failed; see " << run.folder.string() << ".out";
  jolt::test_assets::RobotStateStreamHash stream;
  jolt::test_assets::forEachLogEvent(run.folder, [&](const lcm::LogEvent& event) {
    if (event.channel != "ROBOT_STATE") return;
    jolt_msgs::robot_state_t state{};
    if (state.decode(event.data, 0, event.datalen) != event.datalen) {
      ADD_FAILURE() << "undecodable ROBOT_STATE in " << run.folder;
      return;
    }
    stream.add(state);
  });
  // Every state of the run is in the log (1 kHz from t = 0).
  EXPECT_GE(stream.count(), static_cast<int64_t>(scenario.duration_s * 1000.0));
  jolt::test_assets::expectGolden(scenario.name, stream);
}

INSTANTIATE_TEST_SUITE_P(LockStepScenarios, GoldenStream,
                         ::testing::Values(Scenario{"panda_reach", 15.0},
                                           Scenario{"impact_wall", 6.0}, Scenario{"governor", 6.0},
                                           Scenario{"mobile_yumi_reach", 16.0}),
                         [](const ::testing::TestParamInfo<Scenario>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
