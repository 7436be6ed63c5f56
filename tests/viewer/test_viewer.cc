// jolt::viewer without a window: messages to ViewState (and the bad ones rejected), the sim-time
// timeline and playback clock, the command line, and the scene rendered offscreen (OSMesa) with
// its overlays where they project; live mode over memq://.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "jolt/viewer/offscreen.h"
#include "jolt/viewer/scene_view.h"
#include "jolt/viewer/timeline.h"
#include "jolt/viewer/view_state.h"
#include "jolt/viewer/viewer.h"

namespace jolt::viewer {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
const std::vector<double> kReady = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};

config::Node reachConfig() {
  return config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml");
}

jolt_msgs::robot_state_t robotState(int64_t utime, const std::vector<double>& q = kReady) {
  jolt_msgs::robot_state_t msg{};
  msg.utime = utime;
  msg.seq = utime / 1000;
  msg.num_joints = static_cast<int32_t>(q.size());
  msg.q = q;
  msg.qd.assign(q.size(), 0.0);
  msg.tau_measured.assign(q.size(), 0.0);
  msg.tau_commanded.assign(q.size(), 0.0);
  return msg;
}

jolt_msgs::control_status_t status(int64_t utime, const std::string& phase,
                                   const std::vector<double>& target) {
  jolt_msgs::control_status_t msg{};
  msg.utime = utime;
  msg.phase = phase;
  msg.num_pose_targets = 1;
  jolt_msgs::pose_target_t pose{};
  pose.task = "ee_pose";
  pose.frame = "panda_contact";
  for (int i = 0; i < 3; ++i) pose.position[i] = target[i];
  pose.orientation[1] = 1.0;  // (0, 1, 0, 0)
  pose.active = 1;
  msg.pose_targets = {pose};
  return msg;
}

jolt_msgs::sim_truth_t truth(int64_t utime) {
  jolt_msgs::sim_truth_t msg{};
  msg.utime = utime;
  jolt_msgs::object_state_t box{};
  box.name = "box";
  box.position[0] = 0.55;
  box.position[1] = -0.1;
  box.position[2] = 0.06;
  box.orientation[0] = 1.0;
  msg.objects.push_back(box);
  msg.num_objects = 1;
  return msg;
}

// --- StateFeed: every malformed field is rejected, counted by reason, and never drawn. ---------

TEST(StateFeed, AppliesGoodMessages) {
  StateFeed feed(7);
  EXPECT_TRUE(feed.apply(robotState(2000)));
  EXPECT_TRUE(feed.apply(truth(2000)));
  EXPECT_TRUE(feed.apply(status(2000, "reach", {0.4, 0.3, 0.35})));
  EXPECT_EQ(feed.state().utime, 2000);
  EXPECT_EQ(feed.state().q, kReady);
  EXPECT_NEAR(feed.state().objects.at("box").position.x(), 0.55, 1e-12);
  ASSERT_EQ(feed.state().targets.size(), 1u);
  EXPECT_TRUE(feed.state().targets[0].pose.position.isApprox(Eigen::Vector3d(0.4, 0.3, 0.35)));
  EXPECT_EQ(feed.state().phase, "reach");
  EXPECT_EQ(feed.rejected(), 0);
}

TEST(StateFeed, RejectsMalformedRobotStates) {
  StateFeed feed(7);
  ASSERT_TRUE(feed.apply(robotState(1000)));
  EXPECT_FALSE(feed.apply(robotState(2000, {0, 0, 0})));  // 3 joints, the robot has 7
  jolt_msgs::robot_state_t inconsistent = robotState(2000);
  inconsistent.num_joints = 6;
  EXPECT_FALSE(feed.apply(inconsistent));
  std::vector<double> nan_q = kReady;
  nan_q[3] = kNan;
  EXPECT_FALSE(feed.apply(robotState(2000, nan_q)));
  EXPECT_EQ(feed.rejected("robot_state_joint_count"), 2);
  EXPECT_EQ(feed.rejected("robot_state_non_finite"), 1);
  EXPECT_EQ(feed.state().utime, 1000);  // nothing of the rejected ones was applied
  EXPECT_EQ(feed.state().q, kReady);
}

TEST(StateFeed, RejectsMalformedPoseTargets) {
  StateFeed feed(7);
  ASSERT_TRUE(feed.apply(status(1000, "reach", {0.4, 0.3, 0.35})));
  jolt_msgs::control_status_t count = status(2000, "bad", {0.1, 0.1, 0.1});
  count.num_pose_targets = 2;  // the arrays hold one
  EXPECT_FALSE(feed.apply(count));
  jolt_msgs::control_status_t missing = status(2000, "bad", {0.1, 0.1, 0.1});
  missing.pose_targets.clear();
  EXPECT_FALSE(feed.apply(missing));
  jolt_msgs::control_status_t negative = status(2000, "bad", {0.1, 0.1, 0.1});
  negative.num_pose_targets = -1;
  EXPECT_FALSE(feed.apply(negative));
  EXPECT_EQ(feed.rejected("control_status_count"), 3);
  EXPECT_FALSE(feed.apply(status(2000, "bad", {kNan, 0.1, 0.1})));
  jolt_msgs::control_status_t zero_quaternion = status(2000, "bad", {0.1, 0.1, 0.1});
  for (double& c : zero_quaternion.pose_targets[0].orientation) c = 0.0;
  EXPECT_FALSE(feed.apply(zero_quaternion));
  jolt_msgs::control_status_t inf_quaternion = status(2000, "bad", {0.1, 0.1, 0.1});
  inf_quaternion.pose_targets[0].orientation[0] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(feed.apply(inf_quaternion));
  EXPECT_EQ(feed.rejected("control_status_non_finite"), 3);
  EXPECT_EQ(feed.state().phase, "reach");  // the good status is still the one shown
  ASSERT_EQ(feed.state().targets.size(), 1u);
  EXPECT_NEAR(feed.state().targets[0].pose.position.x(), 0.4, 1e-12);
  // A status without pose targets (joint_hold law) clears them.
  jolt_msgs::control_status_t hold{};
  hold.phase = "hold";
  EXPECT_TRUE(feed.apply(hold));
  EXPECT_TRUE(feed.state().targets.empty());
}

TEST(StateFeed, RejectsMalformedTruthPosesAndEvents) {
  StateFeed feed(7);
  ASSERT_TRUE(feed.apply(truth(1000)));
  jolt_msgs::sim_truth_t count = truth(2000);
  count.num_objects = 3;
  EXPECT_FALSE(feed.apply(count));
  jolt_msgs::sim_truth_t nan = truth(2000);
  nan.objects[0].position[1] = kNan;
  EXPECT_FALSE(feed.apply(nan));
  jolt_msgs::sim_truth_t zero = truth(2000);
  zero.objects[0].orientation[0] = 0.0;
  EXPECT_FALSE(feed.apply(zero));
  jolt_msgs::sim_truth_t contact = truth(2000);
  contact.contacts.push_back(jolt_msgs::contact_t{});
  contact.contacts[0].force[2] = kNan;
  contact.num_contacts = 1;
  EXPECT_FALSE(feed.apply(contact));
  EXPECT_EQ(feed.rejected("sim_truth_count"), 1);
  EXPECT_EQ(feed.rejected("sim_truth_non_finite"), 3);
  EXPECT_EQ(feed.state().truth_utime, 1000);

  jolt_msgs::object_pose_t pose{};
  pose.object_name = "box";
  pose.status = jolt_msgs::object_pose_t::STATUS_OK;
  pose.position[0] = kNan;
  pose.orientation[0] = 1.0;
  EXPECT_FALSE(feed.apply(pose));
  EXPECT_EQ(feed.rejected("object_pose_non_finite"), 1);
  pose.status = jolt_msgs::object_pose_t::STATUS_NOT_SEEN;  // nothing to draw, not an error
  EXPECT_TRUE(feed.apply(pose));
  EXPECT_TRUE(feed.state().estimates.empty());

  jolt_msgs::impact_event_t event{};
  event.residual_norm = kNan;
  EXPECT_FALSE(feed.apply(event));
  EXPECT_EQ(feed.rejected("impact_event_non_finite"), 1);
  EXPECT_TRUE(feed.state().impacts.empty());
}

// --- Timeline and playback: sim time, not the log's wall-clock stamps. -------------------------

LogTimeline threeStates() {
  // Lock-step re-publishes state 2000 (same utime): kept once.
  std::vector<jolt_msgs::robot_state_t> states = {robotState(1000), robotState(2000),
                                                  robotState(2000), robotState(3000)};
  states[3].q[0] = 0.5;
  jolt_msgs::sim_truth_t impact = truth(2000);
  jolt_msgs::impact_record_t record{};
  record.body1 = "panda_hand";
  record.body2 = "box";
  record.utime_start = 1500;
  record.position[0] = 0.5;
  record.impulse_normal = 0.8;
  impact.impacts.push_back(record);
  impact.num_impacts = 1;
  std::vector<jolt_msgs::sim_truth_t> truths = {truth(1000), impact, truth(3000)};
  std::vector<jolt_msgs::control_status_t> statuses = {status(1000, "a", {0.4, 0, 0.3}),
                                                       status(3000, "b", {0.5, 0, 0.3})};
  jolt_msgs::object_pose_t estimate{};
  estimate.utime = 2500;
  estimate.object_name = "box";
  estimate.status = jolt_msgs::object_pose_t::STATUS_OK;
  estimate.orientation[0] = 1.0;
  return LogTimeline(7, states, truths, statuses, {estimate}, {});
}

TEST(LogTimeline, ShowsEachStreamsNewestMessageAtTheSimTime) {
  const LogTimeline timeline = threeStates();
  EXPECT_EQ(timeline.numStates(), 3u);
  EXPECT_EQ(timeline.startUtime(), 1000);
  EXPECT_EQ(timeline.endUtime(), 3000);
  const ViewState early = timeline.stateAt(2999);
  EXPECT_EQ(early.utime, 2000);
  EXPECT_EQ(early.phase, "a");
  EXPECT_EQ(early.estimates.count("box"), 1u);  // image time 2500 <= 2999
  // The impact record arrived with the truth of 2000 and stays listed after newer truths.
  const ViewState late = timeline.stateAt(3000);
  EXPECT_EQ(late.phase, "b");
  EXPECT_NEAR(late.q[0], 0.5, 1e-12);
  ASSERT_EQ(late.impacts.size(), 1u);
  EXPECT_EQ(late.impacts[0].utime, 1500);
  EXPECT_TRUE(late.impacts[0].has_position);
  EXPECT_EQ(timeline.stateAt(1999).impacts.size(), 0u);
  EXPECT_EQ(timeline.stateAt(1999).estimates.count("box"), 0u);
  // Before the first state: the first one is shown.
  EXPECT_EQ(timeline.stateAt(0).utime, 1000);
  EXPECT_EQ(timeline.stepFrom(2000, +1), 3000);
  EXPECT_EQ(timeline.stepFrom(2000, -1), 1000);
  EXPECT_EQ(timeline.stepFrom(2000, +10), 3000);  // clamped
  EXPECT_EQ(timeline.stepFrom(2500, -1), 1000);   // from the state shown at 2500 (2000)
}

TEST(Playback, AdvancesInSimTimeAtItsSpeedAndStopsAtTheEnd) {
  Playback playback(1'000'000, 3'000'000);
  EXPECT_TRUE(playback.playing());
  playback.advance(0.5);
  EXPECT_EQ(playback.time(), 1'500'000);
  playback.faster();  // x2
  playback.advance(0.25);
  EXPECT_EQ(playback.time(), 2'000'000);
  playback.pause();
  playback.advance(1.0);
  EXPECT_EQ(playback.time(), 2'000'000);
  playback.togglePause();
  playback.advance(10.0);
  EXPECT_EQ(playback.time(), 3'000'000);
  EXPECT_FALSE(playback.playing());  // paused at the end
  playback.togglePause();            // plays again from the start
  EXPECT_EQ(playback.time(), 1'000'000);
  playback.seek(-5);
  EXPECT_EQ(playback.time(), 1'000'000);
  playback.seekBy(0.1);
  EXPECT_EQ(playback.time(), 1'100'000);
  playback.setSpeed(1000.0);
  EXPECT_EQ(playback.speed(), Playback::kMaxSpeed);
  playback.setSpeed(kNan);
  EXPECT_EQ(playback.speed(), Playback::kMaxSpeed);
  for (int i = 0; i < 20; ++i) playback.slower();
  EXPECT_EQ(playback.speed(), Playback::kMinSpeed);
}

// --- Command line ------------------------------------------------------------------------------

ViewerArgs parse(std::vector<const char*> words) {
  words.insert(words.begin(), "jolt-viewer");
  return parseViewerArgs(static_cast<int>(words.size()), words.data());
}

std::string parseError(std::vector<const char*> words) {
  try {
    parse(std::move(words));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ViewerArgs, ParsesAndNamesTheBadArgument) {
  const ViewerArgs replay = parse({"--log", "runs/x", "--speed", "2", "--start", "1.5"});
  EXPECT_EQ(replay.log, "runs/x");
  EXPECT_EQ(replay.speed, 2.0);
  EXPECT_EQ(replay.width, kWindowWidth);
  const ViewerArgs video = parse({"--log", "runs/x", "--video", "o.mp4", "--camera", "cam_top"});
  EXPECT_EQ(video.width, kVideoWidth);
  EXPECT_EQ(video.camera, "cam_top");
  EXPECT_NE(parseError({"--log", "r", "--fps", "0"}).find("--fps"), std::string::npos);
  EXPECT_NE(parseError({"--log", "r", "--speed", "fast"}).find("fast"), std::string::npos);
  EXPECT_NE(parseError({"--log", "r", "--speed", "1000"}).find("--speed"), std::string::npos);
  EXPECT_NE(parseError({"--log", "r", "--width"}).find("--width needs a value"), std::string::npos);
  EXPECT_NE(parseError({"--lgo", "r"}).find("--lgo"), std::string::npos);
  EXPECT_NE(parseError({"--speed", "2"}).find("--config"), std::string::npos);
  EXPECT_NE(parseError({"--config", "c.yaml", "--video", "o.mp4"}).find("--log"),
            std::string::npos);
  EXPECT_NE(parseError({"--log", "r", "--video", "o.mp4", "--width", "641"}).find("even"),
            std::string::npos);
}

// --- The scene offscreen ----------------------------------------------------------------------

constexpr int kWidth = 640, kHeight = 360;

// Pixels of colour `rgb` (exactly, as flat overlays render) within `radius` px of `at`.
int countColor(const std::vector<uint8_t>& image, const Eigen::Vector2d& at, int radius,
               const std::array<uint8_t, 3>& rgb) {
  int count = 0;
  for (int y = static_cast<int>(at.y()) - radius; y <= static_cast<int>(at.y()) + radius; ++y) {
    for (int x = static_cast<int>(at.x()) - radius; x <= static_cast<int>(at.x()) + radius; ++x) {
      if (x < 0 || y < 0 || x >= kWidth || y >= kHeight) continue;
      const uint8_t* p = image.data() + 3 * (static_cast<size_t>(y) * kWidth + x);
      if (p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2]) ++count;
    }
  }
  return count;
}

TEST(SceneView, LoadsTheScenarioSceneAsTheSimulatorDoes) {
  SceneView view(reachConfig());
  EXPECT_EQ(view.numJoints(), 7);
  EXPECT_EQ(view.jointNames()[0], "panda_joint1");
  ASSERT_NE(view.clearance(), nullptr);
  EXPECT_EQ(view.clearance()->obstacles().size(), 3u);  // obstacle, wall, table
  EXPECT_TRUE(view.useCamera("cam_front"));
  EXPECT_EQ(view.cameraName(), "cam_front");
  EXPECT_FALSE(view.useCamera("cam_nope"));
  view.nextCamera(+1);  // cam_front -> cam_top
  EXPECT_EQ(view.cameraName(), "cam_top");
  view.nextCamera(+1);  // -> free
  EXPECT_EQ(view.cameraName(), "free");
}

// Every scenario with a simulator loads (scene, joints, the controller's obstacles if any).
TEST(SceneView, LoadsEveryScenarioWithASimulator) {
  int loaded = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(JOLT_SOURCE_DIR) + "/configs")) {
    if (entry.path().extension() != ".yaml") continue;
    const config::Node root = config::loadFile(entry.path().string());
    // A simulator with a scene: a declaration (`scene:`) or an MJCF file (sim.scene); not
    // test_launch.yaml.
    if (!root["sim"].isDefined() || (!root["scene"].isDefined() && !root["sim"].has("scene"))) {
      continue;
    }
    SCOPED_TRACE(entry.path().string());
    SceneView view(root);
    // The robot profile's joints (14 for the composed dual_panda; issue 16: this said 7).
    EXPECT_EQ(view.numJoints(), root["robot"].getVector("home_q").size());
    ++loaded;
  }
  EXPECT_GE(loaded, 5);  // panda_reach, impact_wall, governor, vision_strike, sim_panda, ...
  // A controller without a QP (joint_hold) has no obstacles to show.
  EXPECT_EQ(ClearanceMonitor::fromConfig(config::loadString(
                "controller: {robot_urdf: panda.urdf, law: joint_hold}\n", "hold.yaml")),
            nullptr);
}

// Two configurations of the arm differ in the arm's image region; the target marker shows in
// its colour where its reference projects; the clearance is the controller's distance.
TEST(SceneView, DrawsTheArmWhereItIsAndTheTargetMarkerWhereItProjects) {
  SceneView view(reachConfig());
  OffscreenContext offscreen(view.model(), kWidth, kHeight);
  PlaybackText text;
  StateFeed feed(7);
  ASSERT_TRUE(feed.apply(robotState(1000)));
  // A target away from the arm and the obstacles, in front of the camera.
  const Eigen::Vector3d target(0.45, 0.35, 0.25);
  ASSERT_TRUE(feed.apply(status(1000, "reach", {target.x(), target.y(), target.z()})));
  view.setState(feed.state());
  const std::vector<uint8_t> first = offscreen.render(view, text);
  const std::optional<Eigen::Vector2d> marker = view.project(target, kWidth, kHeight);
  ASSERT_TRUE(marker.has_value());
  ASSERT_TRUE(marker->x() > 10 && marker->x() < kWidth - 10 && marker->y() > 10 &&
              marker->y() < kHeight - 10)
      << marker->transpose();
  // kTargetColor is flat magenta (255, 0, 255): the marker's disc, radius ~kTargetRadius.
  EXPECT_GE(countColor(first, *marker, 4, {255, 0, 255}), 20) << marker->transpose();
  EXPECT_GT(view.overlayGeoms(), 0);
  EXPECT_EQ(view.droppedGeoms(), 0);
  // Without overlays the marker colour is gone (the colour is the overlay's, not the scene's).
  view.setOverlays(false);
  const std::vector<uint8_t> bare = offscreen.render(view, text);
  EXPECT_EQ(countColor(bare, *marker, 12, {255, 0, 255}), 0);
  view.setOverlays(true);

  // Second configuration: joints 1, 2 and 4 moved.
  std::vector<double> moved = kReady;
  moved[0] = 0.9;
  moved[1] = 0.3;
  moved[3] = -1.2;
  ASSERT_TRUE(feed.apply(robotState(2000, moved)));
  view.setState(feed.state());
  const std::vector<uint8_t> second = offscreen.render(view, text);
  // The arm's region: the bounding box of its bodies' projections in both poses.
  Eigen::AlignedBox2d region;
  for (const std::vector<double>& q : {kReady, moved}) {
    StateFeed pose(7);
    pose.apply(robotState(1000, q));
    view.setState(pose.state());
    view.updateScene();
    for (const Eigen::Vector3d& p : view.robotBodyPositions()) {
      const auto pixel = view.project(p, kWidth, kHeight);
      if (pixel) region.extend(*pixel);
    }
  }
  ASSERT_FALSE(region.isEmpty());
  double inside = 0;
  int pixels = 0;
  for (int y = std::max(0, static_cast<int>(region.min().y()));
       y < std::min(kHeight, static_cast<int>(region.max().y())); ++y) {
    for (int x = std::max(0, static_cast<int>(region.min().x()));
         x < std::min(kWidth, static_cast<int>(region.max().x())); ++x) {
      const size_t i = 3 * (static_cast<size_t>(y) * kWidth + x);
      for (int c = 0; c < 3; ++c) inside += std::abs(int{first[i + c]} - int{second[i + c]});
      ++pixels;
    }
  }
  ASSERT_GT(pixels, 1000);
  // Mean absolute difference per pixel and channel in the arm's region: well above the noise
  // of an identical render (0: the renderer is deterministic).
  EXPECT_GT(inside / (3.0 * pixels), 5.0)
      << "region " << region.min().transpose() << " - " << region.max().transpose();
  view.setState(feed.state());
  EXPECT_EQ(offscreen.render(view, text), second);
}

TEST(SceneView, ClearanceIsTheControllersDistanceToTheNearestObstacle) {
  SceneView view(reachConfig());
  StateFeed feed(7);
  ASSERT_TRUE(feed.apply(robotState(1000)));
  view.setState(feed.state());
  const Clearance& c = view.clearance()->minimum();
  ASSERT_TRUE(std::isfinite(c.distance));
  // Oracle: the closest points' separation is the distance (both on the surfaces).
  EXPECT_NEAR((c.robot_point - c.obstacle_point).norm(), std::abs(c.distance), 1e-6);
  EXPECT_GT(c.distance, 0.0);  // the ready pose touches nothing
  // The table is ignored for panda_link1 (it stands on it), so never the nearest pair.
  EXPECT_FALSE(c.capsule == "panda_link1" && c.obstacle == "table");
  // Moving the sphere obstacle onto the hand (as an OBJECT_POSE would) makes it the nearest,
  // penetrating.
  ViewState state = feed.state();
  EstimatedPose onto;
  onto.pose.position = c.robot_point;
  state.estimates["obstacle"] = onto;
  view.setState(state);
  EXPECT_LT(view.clearance()->minimum().distance, 0.0);
  EXPECT_EQ(view.clearance()->minimum().obstacle, "obstacle");
}

TEST(SceneView, DrawsTheVisionEstimateContactsAndImpactsAndListsThemInTheText) {
  SceneView view(reachConfig());
  OffscreenContext offscreen(view.model(), kWidth, kHeight);
  StateFeed feed(7);
  ASSERT_TRUE(feed.apply(robotState(1'000'000)));
  ASSERT_TRUE(feed.apply(truth(1'000'000)));
  view.setState(feed.state());
  view.updateScene();
  const int base = view.overlayGeoms();
  ViewState state = feed.state();
  EstimatedPose estimate;
  estimate.pose.position = Eigen::Vector3d(0.553, -0.1, 0.06);
  estimate.utime = 900'000;
  state.estimates["box"] = estimate;
  state.contacts.push_back({"world", "box", Eigen::Vector3d(0.5, -0.1, 0.0), {0, 0, 10.0}});
  ImpactMark impact;
  impact.utime = 950'000;
  impact.has_position = true;
  impact.position = Eigen::Vector3d(0.5, -0.1, 0.1);
  impact.label = "panda_hand-box 0.5 Ns";
  state.impacts.push_back(impact);
  view.setState(state);
  view.updateScene();
  // Estimate: the box geom + 3 axes + a dot; truth: 3 axes + a dot; contact: dot + arrow;
  // impact: one sphere.
  EXPECT_EQ(view.overlayGeoms() - base, (1 + 3 + 1) + (3 + 1) + 2 + 1);
  PlaybackText text;
  const std::vector<std::string> lines = view.statusLines(text);
  auto has = [&](const std::string& piece) {
    for (const std::string& line : lines) {
      if (line.find(piece) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("vision box: 0.10 s old, error 3.0 mm 0.00 deg"));
  EXPECT_TRUE(has("IMPACT: panda_hand-box 0.5 Ns"));
  EXPECT_TRUE(has("clearance: "));
  // After the flash the impact is neither drawn nor listed.
  state.utime = 2'000'000;
  view.setState(state);
  view.updateScene();
  EXPECT_EQ(view.overlayGeoms() - base, (1 + 3 + 1) + (3 + 1) + 2);
  for (const std::string& line : view.statusLines(text)) {
    EXPECT_EQ(line.find("IMPACT"), std::string::npos) << line;
  }
  // The estimate is drawn where it projects: the image there changes when it is added.
  const std::vector<uint8_t> with_estimate = offscreen.render(view, text);
  state.estimates.clear();
  view.setState(state);
  const std::vector<uint8_t> without = offscreen.render(view, text);
  const auto at = view.project(estimate.pose.position, kWidth, kHeight);
  ASSERT_TRUE(at.has_value());
  int changed = 0;
  for (int dy = -3; dy <= 3; ++dy) {
    for (int dx = -3; dx <= 3; ++dx) {
      const size_t i =
          3 * (static_cast<size_t>(at->y() + dy) * kWidth + static_cast<size_t>(at->x() + dx));
      changed += with_estimate[i] != without[i] || with_estimate[i + 2] != without[i + 2];
    }
  }
  EXPECT_GT(changed, 40);  // of 49 pixels around the estimated centre
}

// Live: messages published on the bus reach the view at the next frame.
TEST(Viewer, LiveModeShowsWhatArrivesOnTheBus) {
  lcmio::Bus bus("memq://");
  ViewerArgs args;
  args.config = "configs/panda_reach.yaml";
  Viewer viewer(reachConfig(), args, &bus);
  EXPECT_FALSE(viewer.replay());
  bus.publish("ROBOT_STATE", robotState(5000));
  bus.publish("CONTROL_STATUS", status(5000, "through_obstacle", {0.45, -0.1, 0.45}));
  jolt_msgs::robot_state_t bad = robotState(6000, {0, 0});
  bus.publish("ROBOT_STATE", bad);
  const uint8_t junk[5] = {1, 2, 3, 4, 5};  // not a robot_state_t
  bus.raw().publish("ROBOT_STATE", junk, sizeof(junk));
  viewer.frame(0.01);
  EXPECT_EQ(viewer.view().state().utime, 5000);
  EXPECT_EQ(viewer.view().state().phase, "through_obstacle");
  EXPECT_EQ(viewer.feed()->rejected("robot_state_joint_count"), 1);
  EXPECT_EQ(viewer.undecodable(), 1);
  EXPECT_EQ(viewer.text().rejected, 2);
  viewer.onKey(Key::kNextCamera);
  EXPECT_EQ(viewer.view().cameraName(), "cam_front");
  viewer.onKey(Key::kFreeCamera);
  EXPECT_EQ(viewer.view().cameraName(), "free");
  viewer.onKey(Key::kPlayPause);  // no replay clock live: ignored, no crash
}

// Mouse: a drag on a scene camera continues from its view with the free camera (a point stays
// where it was), rotating moves the image, zooming in enlarges it.
TEST(SceneView, MouseHandsTheSceneCameraToTheFreeCameraAndMovesIt) {
  SceneView view(reachConfig());
  StateFeed feed(7);
  ASSERT_TRUE(feed.apply(robotState(1000)));
  view.setState(feed.state());
  ASSERT_TRUE(view.useCamera("cam_front"));
  view.updateScene();
  const Eigen::Vector3d point(0.55, -0.1, 0.06);  // the box
  const auto fixed = view.project(point, kWidth, kHeight);
  ASSERT_TRUE(fixed.has_value());
  view.moveCamera(mjMOUSE_ROTATE_V, 0, 0, kHeight);  // a drag of zero pixels
  EXPECT_EQ(view.cameraName(), "free");
  view.updateScene();
  const auto handed = view.project(point, kWidth, kHeight);
  ASSERT_TRUE(handed.has_value());
  EXPECT_LT((*handed - *fixed).norm(), 2.0) << fixed->transpose() << " vs " << handed->transpose();
  // Rotating about the lookat (1 m ahead of the camera) moves a point off that centre.
  const Eigen::Vector3d corner(0.0, 0.5, 0.0);
  const auto corner_before = view.project(corner, kWidth, kHeight);
  view.moveCamera(mjMOUSE_ROTATE_V, 100, 0, kHeight);
  view.updateScene();
  const auto corner_after = view.project(corner, kWidth, kHeight);
  ASSERT_TRUE(corner_before && corner_after);
  EXPECT_GT((*corner_after - *corner_before).norm(), 20.0);
  // Scroll as in simulate (negative: in): two points spread further apart in the image.
  const double before =
      (*view.project(corner, kWidth, kHeight) - *view.project(point, kWidth, kHeight)).norm();
  view.zoom(-5.0);
  view.updateScene();
  const double after =
      (*view.project(corner, kWidth, kHeight) - *view.project(point, kWidth, kHeight)).norm();
  EXPECT_GT(after, 1.1 * before);
}

// Replay of a log on disk (written here with lcm::LogFile, wall-clock event stamps unrelated to
// sim time): the keys step, play, change speed and seek in sim time.
TEST(Viewer, ReplayKeysStepPlayAndSeekInSimTime) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::path(JOLT_BINARY_DIR) / "test-runs" / "viewer_replay_keys";
  fs::remove_all(folder);
  fs::create_directories(folder);
  fs::copy_file(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml", folder / "config.yaml");
  {
    lcm::LogFile log((folder / "lcmlog.00").string(), "w");
    ASSERT_TRUE(log.good());
    for (int k = 0; k <= 100; ++k) {  // states every 10 ms of sim time, 0 .. 1 s
      std::vector<double> q = kReady;
      q[0] = 0.01 * k;
      const jolt_msgs::robot_state_t state = robotState(10'000 * k, q);
      std::vector<uint8_t> bytes(state.getEncodedSize());
      state.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
      lcm::LogEvent event;
      event.eventnum = k;
      event.timestamp = 1'700'000'000'000'000 + 777 * k;  // wall clock, not sim time
      event.channel = "ROBOT_STATE";
      event.datalen = static_cast<int32_t>(bytes.size());
      event.data = bytes.data();
      ASSERT_EQ(log.writeEvent(&event), 0);
    }
  }
  ViewerArgs args;
  args.log = folder.string();
  args.paused = true;
  Viewer viewer(config::loadFile(scenarioPath(args)), args, nullptr);
  ASSERT_TRUE(viewer.replay());
  EXPECT_EQ(viewer.playback()->start(), 0);
  EXPECT_EQ(viewer.playback()->end(), 1'000'000);
  viewer.frame(0.5);  // paused: no time passes
  EXPECT_EQ(viewer.view().state().utime, 0);
  viewer.onKey(Key::kStepForward);
  viewer.frame(0.0);
  EXPECT_EQ(viewer.view().state().utime, 10'000);
  EXPECT_NEAR(viewer.view().state().q[0], 0.01, 1e-12);
  viewer.onKey(Key::kStepBack);
  viewer.onKey(Key::kStepBack);  // clamped at the first state
  viewer.frame(0.0);
  EXPECT_EQ(viewer.view().state().utime, 0);
  viewer.onKey(Key::kFaster);  // x2
  viewer.onKey(Key::kPlayPause);
  viewer.frame(0.1);  // 0.2 s of sim time
  EXPECT_EQ(viewer.view().state().utime, 200'000);
  viewer.onKey(Key::kSkipForward);  // + 0.1 s
  viewer.frame(0.0);
  EXPECT_EQ(viewer.view().state().utime, 300'000);
  viewer.onKey(Key::kEnd);
  viewer.frame(0.1);  // playing at the end: pauses there
  EXPECT_EQ(viewer.view().state().utime, 1'000'000);
  EXPECT_FALSE(viewer.playback()->playing());
  EXPECT_FALSE(viewer.text().playing);
  viewer.onKey(Key::kStart);
  viewer.frame(0.0);
  EXPECT_EQ(viewer.view().state().utime, 0);
  EXPECT_EQ(viewer.text().end_s, 1.0);
}

TEST(Viewer, UnknownCameraIsNamedWithTheScenesCameras) {
  ViewerArgs args;
  args.config = "x";
  args.camera = "cam_side";
  lcmio::Bus bus("memq://");
  try {
    Viewer viewer(reachConfig(), args, &bus);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cam_side"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cam_front, cam_top"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jolt::viewer
