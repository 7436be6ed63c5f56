// VisionNode in-process over memq://: rendered frames in, OBJECT_POSE out.
#include <gtest/gtest.h>

#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "render_util.h"
#include "vision_node.h"

namespace jolt::vision_node {
namespace {

using jolt_msgs::camera_image_t;
using jolt_msgs::object_pose_t;

VisionNodeConfig boxConfig() {
  return parseConfig(config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/vision_box.yaml"));
}

camera_image_t toMessage(const sim::CameraImage& image, int64_t seq) {
  camera_image_t msg{};
  msg.utime = image.utime;
  msg.seq = seq;
  msg.camera_name = image.camera_name;
  msg.width = image.width;
  msg.height = image.height;
  msg.row_stride = image.width * 3;
  msg.pixel_format = camera_image_t::FORMAT_RGB8;
  msg.fx = image.intrinsics.fx;
  msg.fy = image.intrinsics.fy;
  msg.cx = image.intrinsics.cx;
  msg.cy = image.intrinsics.cy;
  for (int k = 0; k < 3; ++k) msg.camera_position[k] = image.pose.position[k];
  for (int k = 0; k < 4; ++k) msg.camera_orientation[k] = image.pose.orientation[k];
  msg.size = static_cast<int32_t>(image.rgb.size());
  msg.data = image.rgb;
  return msg;
}

class VisionNodeTest : public ::testing::Test {
 protected:
  // One renderer for the suite, destroyed at exit (a renderer left alive keeps its OSMesa
  // context's state, which LeakSanitizer reports: issue 22 defect 7).
  static vision::test::SceneRenderer& scene() {
    static vision::test::SceneRenderer renderer(640, 480);
    return renderer;
  }
  void SetUp() override {
    bus_.subscribe<object_pose_t>(
        "OBJECT_POSE",
        [this](const object_pose_t& m, const lcmio::ReceiveInfo&) { poses_.push_back(m); });
    bus_.subscribe<jolt_msgs::heartbeat_t>(
        "HEARTBEAT", [this](const jolt_msgs::heartbeat_t& m, const lcmio::ReceiveInfo&) {
          heartbeats_.push_back(m);
        });
  }
  camera_image_t frame(const Eigen::Isometry3d& box, int64_t utime) {
    scene().placeBox(box);
    return toMessage(scene().render("cam_front", 640, 480, utime), utime / 1000);
  }
  // Lets the node process, then delivers what it published.
  void spin(VisionNode& node) {
    node.spinOnce(std::chrono::milliseconds(10));
    bus_.handlePending();
  }
  lcmio::Bus bus_{"memq://"};
  std::vector<object_pose_t> poses_;
  std::vector<jolt_msgs::heartbeat_t> heartbeats_;
};

TEST_F(VisionNodeTest, PublishesTheBoxPoseInTheWorld) {
  VisionNode node(boxConfig(), bus_);
  const Eigen::Isometry3d poses[] = {vision::test::poseFrom({0.6, -0.1, 0.06}, 0, 0, 30),
                                     vision::test::poseFrom({0.7, -0.2, 0.06}, 0, 0, -20),
                                     vision::test::poseFrom({0.5, 0.0, 0.06}, 0, 0, 60)};
  int64_t utime = 1'000'000;
  for (const Eigen::Isometry3d& pose : poses) {
    poses_.clear();
    bus_.publish("CAMERA_cam_front", frame(pose, utime));
    bus_.handlePending();  // delivers the frame to the node's subscription
    spin(node);
    ASSERT_EQ(poses_.size(), 1u);
    const object_pose_t& m = poses_[0];
    EXPECT_EQ(m.status, int8_t{object_pose_t::STATUS_OK}) << m.status_message;
    EXPECT_EQ(m.object_name, "box");
    EXPECT_EQ(m.camera_name, "cam_front");
    EXPECT_EQ(m.utime, utime);
    EXPECT_GE(m.utime_processed, m.utime);
    EXPECT_GE(m.num_tags, 1);
    EXPECT_GT(m.quality, 0.0);
    const Eigen::Isometry3d truth = scene().trueBox();
    const Eigen::Isometry3d estimate = vision::makePose(m.position, m.orientation);
    const double position_mm = (estimate.translation() - truth.translation()).norm() * 1e3;
    const double angle_deg =
        Eigen::Quaterniond(estimate.linear()).angularDistance(Eigen::Quaterniond(truth.linear())) *
        180 / M_PI;
    std::printf("OBJECT_POSE: %d tags, rms %.3f px, %.2f mm, %.3f deg, latency %.1f ms\n",
                m.num_tags, m.reprojection_error, position_mm, angle_deg,
                (m.utime_processed - m.utime) / 1e3);
    EXPECT_LT(position_mm, 3.0);
    EXPECT_LT(angle_deg, 1.0);
    utime += 100'000;
  }
  EXPECT_EQ(node.counter("poses_ok"), 3);
  EXPECT_EQ(node.counter("frames"), 3);
}

TEST_F(VisionNodeTest, BadFramesAndMissingBoxSayWhy) {
  VisionNode node(boxConfig(), bus_);
  camera_image_t bad = frame(vision::test::poseFrom({0.6, -0.1, 0.06}, 0, 0, 30), 5000);
  bad.height = 240;  // size no longer matches
  bus_.publish("CAMERA_cam_front", bad);
  bus_.handlePending();
  spin(node);
  ASSERT_EQ(poses_.size(), 1u);
  EXPECT_EQ(poses_[0].status, int8_t{object_pose_t::STATUS_BAD_IMAGE});
  EXPECT_NE(poses_[0].status_message.find("size"), std::string::npos) << poses_[0].status_message;

  camera_image_t unknown = frame(vision::test::poseFrom({0.6, -0.1, 0.06}, 0, 0, 30), 6000);
  unknown.pixel_format = 9;
  bus_.publish("CAMERA_cam_front", unknown);
  bus_.handlePending();
  spin(node);
  ASSERT_EQ(poses_.size(), 2u);
  EXPECT_EQ(poses_[1].status, int8_t{object_pose_t::STATUS_BAD_IMAGE});
  EXPECT_NE(poses_[1].status_message.find("format"), std::string::npos);

  bus_.publish("CAMERA_cam_front", frame(vision::test::poseFrom({0.6, 3.0, 0.06}, 0, 0, 0), 7000));
  bus_.handlePending();
  spin(node);
  ASSERT_EQ(poses_.size(), 3u);
  EXPECT_EQ(poses_[2].status, int8_t{object_pose_t::STATUS_NOT_SEEN});
  EXPECT_EQ(node.counter("bad_image"), 2);
  EXPECT_EQ(node.counter("not_seen"), 1);
  bool degraded = false;
  for (const jolt_msgs::heartbeat_t& h : heartbeats_) {
    if (h.state == int8_t{jolt_msgs::heartbeat_t::STATE_DEGRADED}) {
      degraded = true;
      EXPECT_NE(h.status.find("bad_image"), std::string::npos) << h.status;
    }
  }
  EXPECT_TRUE(degraded) << "a bad frame shows as DEGRADED on HEARTBEAT";
}

TEST_F(VisionNodeTest, OnlyTheNewestFrameIsProcessed) {
  VisionNode node(boxConfig(), bus_);
  const camera_image_t msg = frame(vision::test::poseFrom({0.6, -0.1, 0.06}, 0, 0, 30), 1000);
  for (int k = 0; k < 3; ++k) {
    camera_image_t m = msg;
    m.utime = 1000 + k;
    bus_.publish("CAMERA_cam_front", m);
  }
  bus_.handlePending();
  spin(node);
  ASSERT_EQ(poses_.size(), 1u);
  EXPECT_EQ(poses_[0].utime, 1002);
  EXPECT_EQ(node.counter("frames_dropped"), 2);
}

// Issue 22 regression, found by the fuzz campaign under UBSan: an image stamped INT64_MAX
// overflowed utime_processed = utime + latency (undefined behaviour; UBSan ended the process).
// Stamps outside [0, kLatestPlausibleImageUtime] are rejected and counted; the next good frame
// is processed as usual.
TEST_F(VisionNodeTest, ImplausibleImageStampIsRejectedAndCounted) {
  VisionNode node(boxConfig(), bus_);
  const camera_image_t good = frame(vision::test::poseFrom({0.6, -0.1, 0.06}, 0, 0, 30), 1000);
  for (const int64_t utime : {std::numeric_limits<int64_t>::max(), kLatestPlausibleImageUtime + 1,
                              int64_t{-1}, std::numeric_limits<int64_t>::min()}) {
    camera_image_t m = good;
    m.utime = utime;
    bus_.publish("CAMERA_cam_front", m);
    bus_.handlePending();
    spin(node);
  }
  EXPECT_TRUE(poses_.empty()) << "a rejected frame published OBJECT_POSE";
  EXPECT_EQ(node.counter("rejected_image_time"), 4);
  EXPECT_EQ(node.counter("frames"), 0);
  bus_.publish("CAMERA_cam_front", good);
  bus_.handlePending();
  spin(node);
  ASSERT_EQ(poses_.size(), 1u);
  EXPECT_EQ(poses_[0].status, int8_t{object_pose_t::STATUS_OK}) << poses_[0].status_message;
  EXPECT_EQ(poses_[0].utime, 1000);
}

TEST_F(VisionNodeTest, ShutdownStopsRun) {
  VisionNodeConfig config = boxConfig();
  config.duration = 5.0;
  VisionNode node(config, bus_);
  jolt_msgs::sim_control_t stop{};
  stop.command = jolt_msgs::sim_control_t::COMMAND_SHUTDOWN;
  bus_.publish("SIM_CONTROL", stop);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(node.run(), 0);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
}

// The executable: usage and config errors, and a clean exit after --duration (memq://).
TEST(VisionProcess, ExitCodes) {
  const std::string exe = JOLT_VISION_EXE;
  const std::string config = std::string(JOLT_SOURCE_DIR) + "/configs/vision_box.yaml";
  auto run = [](const std::string& command) {
    const int status = std::system((command + " 2>/dev/null").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  // 78: lcmio::kExitConfigError (EX_CONFIG), which jolt-procman does not restart.
  EXPECT_EQ(run(exe), 78);
  EXPECT_EQ(run(exe + " --config /nonexistent.yaml"), 78);
  EXPECT_EQ(run(exe + " --config " + config + " --duration x"), 78);
  EXPECT_EQ(run("LCM_DEFAULT_URL=memq:// " + exe + " --config " + config + " --duration 0.2"), 0);
}

TEST(VisionNodeConfigTest, ChannelsAndErrors) {
  const VisionNodeConfig c = parseConfig(config::loadString(
      "channels: {CAMERA_cam_top: TOP, OBJECT_POSE: POSES}\n"
      "vision:\n  cameras: [cam_top]\n  objects:\n    - name: box\n      size: 0.09\n"
      "      tags:\n        - {id: 1, face: \"+z\", x_axis: \"+x\"}\n"));
  ASSERT_EQ(c.camera_channels.size(), 1u);
  EXPECT_EQ(c.camera_channels[0], "TOP");
  EXPECT_EQ(c.object_pose, "POSES");
  EXPECT_THROW(parseConfig(config::loadString("vision:\n  cameras: [c]\n  typo: 1\n")),
               config::ConfigError);
}

}  // namespace
}  // namespace jolt::vision_node
