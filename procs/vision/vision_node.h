// The vision process: subscribes CAMERA_<name> (camera_image_t) for the configured cameras,
// estimates the pose of every configured tagged object with jolt::vision and publishes one
// OBJECT_POSE per object and frame (status says why when there is no pose), plus HEARTBEAT with
// counters per status. Only the newest frame of each camera is processed; older queued frames
// are dropped and counted (frames_dropped), so latency stays bounded. A frame stamped outside
// [0, kLatestPlausibleImageUtime] is rejected before it is queued: counted as
// rejected_image_time, no OBJECT_POSE (issue 22: out-of-range input is counted, never applied;
// found by the fuzz campaign under UBSan, where an INT64_MAX stamp overflowed
// utime_processed). See docs/vision.md.
#pragma once

#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/lcmio/bus.h"
#include "jolt/lcmio/heartbeat.h"
#include "jolt/vision/pipeline.h"
#include "jolt/vision/vision_config.h"

namespace jolt::vision_node {

// [us] The latest image stamp accepted: far beyond any sim time and any wall clock (microseconds
// since 1970 reach it in the year ~5100), and far enough below INT64_MAX that the stamp plus
// any processing latency stays representable.
inline constexpr int64_t kLatestPlausibleImageUtime = 100'000'000'000'000'000;

struct VisionNodeConfig {
  vision::VisionConfig vision;
  std::vector<std::string> camera_channels;  // per vision.cameras, CAMERA_<name> mapped
  std::string object_pose = "OBJECT_POSE", heartbeat = "HEARTBEAT", sim_control = "SIM_CONTROL";
  double duration = 0;  // [s] wall time; 0: until SIM_CONTROL SHUTDOWN / requestStop()
  std::string lcm_url;
  bool allow_remote = false;
};

// Reads `vision:`, `channels:` and `lcm:` of a scenario config. Throws config::ConfigError.
VisionNodeConfig parseConfig(const config::Node& root);

// Views a camera_image_t for the library (no copy).
vision::ImageView toImageView(const jolt_msgs::camera_image_t& msg);
vision::PinholeCamera toCamera(const jolt_msgs::camera_image_t& msg);
// One OBJECT_POSE; utime_processed = image utime + the time spent since the frame arrived.
jolt_msgs::object_pose_t toMessage(const vision::ObjectEstimate& estimate,
                                   const std::string& camera_name, int64_t image_utime,
                                   int64_t utime_processed);

class VisionNode {
 public:
  // Throws std::invalid_argument for bad detector options or objects.
  VisionNode(VisionNodeConfig config, lcmio::Bus& bus);
  VisionNode(const VisionNode&) = delete;
  VisionNode& operator=(const VisionNode&) = delete;

  // Handles LCM and processes frames until the duration, SHUTDOWN or requestStop(). Returns 0.
  int run();
  // Processes what is queued now (tests): returns the number of frames processed.
  int spinOnce(std::chrono::microseconds timeout);
  // Async-signal-safe.
  void requestStop() { stop_.store(true); }

  int64_t counter(const std::string& name) const { return heartbeat_.counter(name); }
  const lcmio::Heartbeat& heartbeat() const { return heartbeat_; }

 private:
  struct Pending {
    jolt_msgs::camera_image_t msg;
    std::chrono::steady_clock::time_point received;
    bool valid = false;
  };
  void onImage(size_t camera_index, const jolt_msgs::camera_image_t& msg);
  int processPending();
  void process(const Pending& frame);

  VisionNodeConfig config_;
  lcmio::Bus& bus_;
  lcmio::Heartbeat heartbeat_;
  std::unique_ptr<vision::VisionPipeline> pipeline_;
  std::vector<Pending> pending_;  // newest frame per camera
  std::atomic<bool> stop_{false};
  int8_t last_state_ = -1;
};

}  // namespace jolt::vision_node
