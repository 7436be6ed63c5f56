// Renders the Panda scene with the box at a chosen pose (jolt::sim, OSMesa) and converts the
// image and the true box pose for the vision library. Shared by test_vision and bench_vision.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "jolt/sim/camera.h"
#include "jolt/sim/simulator.h"
#include "jolt/vision/types.h"

namespace jolt::vision::test {

inline sim::SimOptions pandaOptions() {
  sim::SimOptions options;
  options.scene_path = std::string(JOLT_BINARY_DIR) + "/assets/panda_scene.xml";
  options.timestep = 0.001;
  options.initial_q = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
  return options;
}

inline PinholeCamera toCamera(const sim::CameraImage& image) {
  PinholeCamera camera;
  camera.fx = image.intrinsics.fx;
  camera.fy = image.intrinsics.fy;
  camera.cx = image.intrinsics.cx;
  camera.cy = image.intrinsics.cy;
  camera.world_from_camera = makePose(image.pose.position.data(), image.pose.orientation.data());
  return camera;
}

inline ImageView toView(const sim::CameraImage& image) {
  ImageView view;
  view.width = image.width;
  view.height = image.height;
  view.row_stride = image.width * 3;
  view.format = PixelFormat::kRgb8;
  view.data = image.rgb.data();
  view.size = image.rgb.size();
  return view;
}

// One simulator + renderer; place the box, render, read the truth.
class SceneRenderer {
 public:
  SceneRenderer(int max_width = 1280, int max_height = 720)
      : sim_(pandaOptions()), renderer_(sim_.model(), max_width, max_height) {
    data_ = mj_makeData(sim_.model());
    box_body_ = mj_name2id(sim_.model(), mjOBJ_BODY, "box");
    mju_copy(data_->qpos, sim_.data()->qpos, sim_.model()->nq);
    mj_forward(sim_.model(), data_);
  }
  ~SceneRenderer() { mj_deleteData(data_); }
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Teleports the box (world pose) and updates the kinematics used for rendering.
  void placeBox(const Eigen::Isometry3d& world_from_box) {
    const Eigen::Quaterniond q(world_from_box.linear());
    const Eigen::Vector3d p = world_from_box.translation();
    sim_.setObjectPose("box", {p.x(), p.y(), p.z()}, {q.w(), q.x(), q.y(), q.z()});
    mju_copy(data_->qpos, sim_.data()->qpos, sim_.model()->nq);
    mju_zero(data_->qvel, sim_.model()->nv);
    mj_forward(sim_.model(), data_);
  }
  // Rendering kinematics from the simulator's current state (after stepping it).
  void syncFromSimulator() {
    mju_copy(data_->qpos, sim_.data()->qpos, sim_.model()->nq);
    mju_copy(data_->qvel, sim_.data()->qvel, sim_.model()->nv);
    mj_forward(sim_.model(), data_);
  }
  // The box pose MuJoCo rendered (xpos/xquat of body "box").
  Eigen::Isometry3d trueBox() const {
    const double* p = data_->xpos + 3 * box_body_;
    const double* q = data_->xquat + 4 * box_body_;
    return makePose(p, q);
  }
  sim::CameraImage render(const std::string& camera, int width, int height, int64_t utime = 0) {
    return renderer_.render(data_, renderer_.cameraId(camera), width, height, utime);
  }
  // World pose of the optical frame of `camera` (independent of the image size).
  Eigen::Isometry3d cameraPose(const std::string& camera) {
    const sim::CameraPose pose = sim::opticalPose(sim_.model(), data_, renderer_.cameraId(camera));
    return makePose(pose.position.data(), pose.orientation.data());
  }
  sim::Simulator& simulator() { return sim_; }

 private:
  sim::Simulator sim_;
  sim::CameraRenderer renderer_;
  mjData* data_ = nullptr;
  int box_body_ = -1;
};

inline Eigen::Isometry3d poseFrom(const Eigen::Vector3d& position, double roll_deg,
                                  double pitch_deg, double yaw_deg) {
  const double k = M_PI / 180.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw_deg * k, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(pitch_deg * k, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(roll_deg * k, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = position;
  return pose;
}

}  // namespace jolt::vision::test
