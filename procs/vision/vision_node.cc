#include "vision_node.h"

#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>

#include <algorithm>

#include "jolt/lcmio/channels.h"

namespace jolt::vision_node {

using jolt_msgs::camera_image_t;
using jolt_msgs::heartbeat_t;
using jolt_msgs::object_pose_t;

VisionNodeConfig parseConfig(const config::Node& root) {
  VisionNodeConfig c;
  c.vision = vision::parseVisionConfig(root);
  for (const std::string& camera : c.vision.cameras) {
    c.camera_channels.push_back(lcmio::channel(root, "CAMERA_" + camera));
  }
  c.object_pose = lcmio::channel(root, "OBJECT_POSE");
  c.heartbeat = lcmio::channel(root, "HEARTBEAT");
  c.sim_control = lcmio::channel(root, "SIM_CONTROL");
  c.lcm_url = lcmio::urlFromConfig(root);
  c.allow_remote = lcmio::allowRemoteFromConfig(root);
  return c;
}

vision::ImageView toImageView(const camera_image_t& msg) {
  vision::ImageView view;
  view.width = msg.width;
  view.height = msg.height;
  view.row_stride = msg.row_stride;
  view.format = static_cast<vision::PixelFormat>(msg.pixel_format);
  view.data = msg.data.empty() ? nullptr : msg.data.data();
  // The declared size must match what arrived.
  view.size = msg.size == static_cast<int32_t>(msg.data.size()) ? msg.data.size() : 0;
  return view;
}

vision::PinholeCamera toCamera(const camera_image_t& msg) {
  vision::PinholeCamera camera;
  camera.fx = msg.fx;
  camera.fy = msg.fy;
  camera.cx = msg.cx;
  camera.cy = msg.cy;
  camera.world_from_camera = vision::makePose(msg.camera_position, msg.camera_orientation);
  return camera;
}

object_pose_t toMessage(const vision::ObjectEstimate& estimate, const std::string& camera_name,
                        int64_t image_utime, int64_t utime_processed) {
  object_pose_t msg{};
  msg.utime = image_utime;
  msg.utime_processed = utime_processed;
  msg.object_name = estimate.object_name;
  msg.camera_name = camera_name;
  msg.orientation[0] = 1;
  if (estimate.status == vision::Status::kOk) {
    const Eigen::Vector3d p = estimate.world_from_object.translation();
    const Eigen::Quaterniond q(estimate.world_from_object.linear());
    for (int k = 0; k < 3; ++k) msg.position[k] = p[k];
    msg.orientation[0] = q.w();
    msg.orientation[1] = q.x();
    msg.orientation[2] = q.y();
    msg.orientation[3] = q.z();
  }
  msg.num_tags = estimate.num_tags;
  msg.reprojection_error = estimate.reprojection_error_px;
  msg.quality = estimate.quality;
  msg.status = static_cast<int8_t>(estimate.status);
  msg.status_message = estimate.message;
  return msg;
}

VisionNode::VisionNode(VisionNodeConfig config, lcmio::Bus& bus)
    : config_(std::move(config)),
      bus_(bus),
      heartbeat_(bus, "vision", config_.heartbeat,
                 static_cast<int64_t>(config_.vision.heartbeat_period_ms * 1000)),
      pipeline_(std::make_unique<vision::VisionPipeline>(config_.vision.pipeline)),
      pending_(config_.camera_channels.size()) {
  for (const char* name :
       {"frames", "frames_dropped", "poses_ok", "not_seen", "bad_image", "poor_quality"}) {
    heartbeat_.setCounter(name, 0);
  }
  for (size_t i = 0; i < config_.camera_channels.size(); ++i) {
    bus_.subscribe<camera_image_t>(
        config_.camera_channels[i],
        [this, i](const camera_image_t& msg, const lcmio::ReceiveInfo&) { onImage(i, msg); });
  }
  bus_.subscribe<jolt_msgs::sim_control_t>(
      config_.sim_control, [this](const jolt_msgs::sim_control_t& msg, const lcmio::ReceiveInfo&) {
        if (msg.command == jolt_msgs::sim_control_t::COMMAND_SHUTDOWN) requestStop();
      });
  heartbeat_.setState(heartbeat_t::STATE_STARTING, "waiting for camera images");
}

void VisionNode::onImage(size_t camera_index, const camera_image_t& msg) {
  if (msg.utime < 0 || msg.utime > kLatestPlausibleImageUtime) {
    heartbeat_.count("rejected_image_time");
    return;
  }
  Pending& slot = pending_[camera_index];
  if (slot.valid) heartbeat_.count("frames_dropped");
  slot.msg = msg;
  slot.received = std::chrono::steady_clock::now();
  slot.valid = true;
}

int VisionNode::processPending() {
  int processed = 0;
  for (Pending& slot : pending_) {
    if (!slot.valid) continue;
    process(slot);
    slot.valid = false;
    ++processed;
  }
  return processed;
}

void VisionNode::process(const Pending& frame) {
  const camera_image_t& msg = frame.msg;
  heartbeat_.count("frames");
  heartbeat_.setSimUtime(msg.utime);
  const vision::FrameResult result = pipeline_->process(toImageView(msg), toCamera(msg), msg.utime);
  const int64_t elapsed_us = std::chrono::duration_cast<std::chrono::microseconds>(
                                 std::chrono::steady_clock::now() - frame.received)
                                 .count();
  std::string status;
  bool any_ok = false;
  for (const vision::ObjectEstimate& estimate : result.objects) {
    bus_.publish(config_.object_pose,
                 toMessage(estimate, msg.camera_name, msg.utime, msg.utime + elapsed_us));
    switch (estimate.status) {
      case vision::Status::kOk:
        heartbeat_.count("poses_ok");
        any_ok = true;
        break;
      case vision::Status::kNotSeen:
        heartbeat_.count("not_seen");
        break;
      case vision::Status::kBadImage:
        heartbeat_.count("bad_image");
        break;
      case vision::Status::kPoorQuality:
        heartbeat_.count("poor_quality");
        break;
    }
    if (estimate.status != vision::Status::kOk) {
      status = estimate.object_name + ": " + vision::statusName(estimate.status) + " (" +
               estimate.message + ")";
    }
  }
  heartbeat_.setCounter("last_latency_us", elapsed_us);
  const int8_t state = result.status == vision::Status::kBadImage ? heartbeat_t::STATE_DEGRADED
                                                                  : heartbeat_t::STATE_READY;
  if (state != last_state_ || !status.empty() || any_ok) {
    heartbeat_.setState(state, status.empty() ? "ok" : msg.camera_name + ": " + status);
    last_state_ = state;
  }
}

int VisionNode::spinOnce(std::chrono::microseconds timeout) {
  if (bus_.handleOnce(timeout)) bus_.handlePending();
  const int processed = processPending();
  heartbeat_.tick();
  return processed;
}

int VisionNode::run() {
  const auto start = std::chrono::steady_clock::now();
  while (!stop_.load()) {
    if (config_.duration > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
            config_.duration) {
      break;
    }
    spinOnce(std::chrono::milliseconds(50));
  }
  heartbeat_.setState(heartbeat_t::STATE_STOPPING, "stopping");
  return 0;
}

}  // namespace jolt::vision_node
