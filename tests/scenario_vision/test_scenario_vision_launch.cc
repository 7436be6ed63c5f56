// configs/vision_strike.yaml as real processes: tools/launch starts jolt-logger, jolt-vision,
// jolt-controller and jolt-sim (lock-step, cam_front rendered with OSMesa) over UDP multicast
// inside tools/netns-run. The box pose is drawn by jolt-sim from a fixed seed; jolt-vision runs
// asynchronously on the camera frames (so, unlike the in-process test, the moment OBJECT_POSE
// arrives depends on the machine). Judged from the run's LCM log: OBJECT_POSE against SIM_TRUTH
// at the image time, the impact on the box (SIM_TRUTH record, IMPACT_EVENT from the
// controller's observer), the sequence done, no bound flag, the box pushed.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>
#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/impact_event_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "jolt/config/config.h"
#include "jolt/test_assets/launch.h"
#include "jolt/test_assets/verdict_lines.h"

namespace jolt {
namespace {

namespace fs = std::filesystem;

const std::string kConfig = std::string(JOLT_SOURCE_DIR) + "/configs/vision_strike.yaml";
constexpr int kSeed = 7;
constexpr double kDuration = 10.0;  // [s] of sim time; the sequence takes 6.5-8 s

Eigen::Isometry3d poseOf(const double* p, const double* q) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  pose.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  return pose;
}

bool isRobotBody(const std::string& name) { return name.rfind("panda_", 0) == 0; }

// The scenario with a fixed placement seed, written next to the run folder.
std::string seededConfig() {
  YAML::Node yaml = config::resolvedFile(kConfig);
  yaml["sim"]["object_poses"][0]["random"]["seed"] = kSeed;
  const fs::path path = fs::path(JOLT_BINARY_DIR) / "test-runs" / "vision_strike_seeded.yaml";
  fs::create_directories(path.parent_path());
  std::ofstream out(path);
  out << yaml << "\n";
  return path.string();
}

TEST(ScenarioVisionLaunch, ProcessGroupFindsStrikesAndPushesTheBox) {
  const test_assets::LaunchResult run =
      test_assets::launchScenario(seededConfig(), "vision_strike", kDuration);
  // 0: the run ended and every verdict of the scenario's expect: section passed.
  ASSERT_EQ(run.exitCode(), 0) << "tools/launch failed; see " << run.folder << ".out";
  EXPECT_NE(run.report.find("verdict: PASS"), std::string::npos) << run.report;

  std::map<int64_t, Eigen::Isometry3d> box_by_utime;
  int poses_ok = 0, poses_judged = 0, impact_events = 0, box_impacts = 0, other_impacts = 0;
  double max_position_error = 0, max_angle_error = 0, max_latency_ms = 0;
  int64_t last_violations = -1;
  bool done = false;
  Eigen::Isometry3d box_first = Eigen::Isometry3d::Identity(), box_last = box_first;
  bool have_box = false;
  std::vector<jolt_msgs::object_pose_t> poses;
  test_assets::forEachLogEvent(run.folder, [&](const lcm::LogEvent& event) {
    if (event.channel == "SIM_TRUTH") {
      jolt_msgs::sim_truth_t truth;
      if (truth.decode(event.data, 0, event.datalen) != event.datalen) return;
      last_violations = truth.total_bound_violations;
      for (const jolt_msgs::object_state_t& object : truth.objects) {
        if (object.name != "box") continue;
        box_last = poseOf(object.position, object.orientation);
        if (!have_box) box_first = box_last;
        have_box = true;
        box_by_utime[truth.utime] = box_last;
      }
      for (const jolt_msgs::impact_record_t& record : truth.impacts) {
        if (isRobotBody(record.body1) == isRobotBody(record.body2)) continue;
        const std::string other = isRobotBody(record.body1) ? record.body2 : record.body1;
        (other == "box" ? box_impacts : other_impacts) += 1;
      }
    } else if (event.channel == "OBJECT_POSE") {
      jolt_msgs::object_pose_t pose;
      if (pose.decode(event.data, 0, event.datalen) != event.datalen) return;
      if (pose.status == jolt_msgs::object_pose_t::STATUS_OK) poses.push_back(pose);
    } else if (event.channel == "IMPACT_EVENT") {
      ++impact_events;
    } else if (event.channel == "CONTROL_STATUS") {
      jolt_msgs::control_status_t status;
      if (status.decode(event.data, 0, event.datalen) != event.datalen) return;
      done = done || status.phase == "done";
    }
  });
  for (const jolt_msgs::object_pose_t& pose : poses) {
    ++poses_ok;
    max_latency_ms = std::max(max_latency_ms, 1e-3 * (pose.utime_processed - pose.utime));
    const auto truth = box_by_utime.find(pose.utime);
    if (truth == box_by_utime.end()) continue;
    ++poses_judged;
    const Eigen::Isometry3d seen = poseOf(pose.position, pose.orientation);
    max_position_error = std::max(max_position_error,
                                  1e3 * (seen.translation() - truth->second.translation()).norm());
    max_angle_error =
        std::max(max_angle_error,
                 Eigen::AngleAxisd(seen.linear().transpose() * truth->second.linear()).angle() *
                     180.0 / M_PI);
  }
  const double travel =
      box_first.linear().col(0).dot(box_last.translation() - box_first.translation());
  std::printf(
      "vision_strike as processes (seed %d): %d OBJECT_POSE ok (%d judged), max error "
      "%.2f mm / %.2f deg, max latency %.1f ms; %d box impact(s), %d IMPACT_EVENT, box "
      "pushed %.1f mm, %lld bound violations, sequence %s\n",
      kSeed, poses_ok, poses_judged, max_position_error, max_angle_error, max_latency_ms,
      box_impacts, impact_events, 1e3 * travel, static_cast<long long>(last_violations),
      done ? "done" : "not done");
  EXPECT_GT(poses_judged, 20);
  EXPECT_LT(max_position_error, 5.0);
  EXPECT_LT(max_angle_error, 2.0);
  EXPECT_GE(box_impacts, 1);
  EXPECT_EQ(other_impacts, 0);
  EXPECT_GE(impact_events, 1);
  EXPECT_TRUE(done) << "the controller's sequence did not finish; see " << run.folder;
  EXPECT_EQ(last_violations, 0);
  EXPECT_GT(travel, 0.04);
}

// The broken variant (tests/scenarios/data/vision_strike_wrong_tag_size.yaml): vision told the
// tags are 0.08 m instead of 0.09375 m. The vision error against SIM_TRUTH FAILs with its
// measured value and tools/launch exits 3 (logtool::kExitVerdictFail).
TEST(ScenarioVisionLaunch, WrongTagSizeFailsTheVisionVerdictWithTheMeasuredError) {
  const test_assets::LaunchResult run = test_assets::launchScenario(
      std::string(JOLT_SOURCE_DIR) + "/tests/scenarios/data/vision_strike_wrong_tag_size.yaml",
      "vision_strike_wrong_tag_size", kDuration);
  EXPECT_EQ(run.exitCode(), 3) << "see " << run.folder << ".out";
  // [mm] ~15 % of the ~1 m camera distance: far beyond the 5 mm limit.
  EXPECT_GT(test_assets::measuredValue(run.report, "FAIL", "vision position error"), 50.0);
  EXPECT_NE(run.report.find("verdict: FAIL"), std::string::npos) << run.report;
}

}  // namespace
}  // namespace jolt
