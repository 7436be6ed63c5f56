// Kind `relative_pose`: the pose of robot frame a (`frame`) expressed in robot frame b
// (`relative_to_frame`), e.g. one hand in the other for a bimanual hold (issue 16; seed 003
// section 2.2.1, "relative pose of the hands"). Both frames move with q; 6 rows [linear; angular]
// in the axes of b.
//
// Quantities (world-aligned model Jacobians J_a, J_b = [J^v; J^w] at the frames' origins, their
// drifts Jdot qd = [a0^v; a0^w] (model::frameJdotQd), R_b = world_from_b):
//   d = p_a - p_b                                  [m, world]
//   p_rel = R_b^T d,  R_rel = R_b^T R_a            (pose of a in b)
//   v_rel = R_b^T (d_dot - w_b x d)                [m/s, b axes]  (d/dt of p_rel)
//   w_rel = R_b^T (w_a - w_b)                      [rad/s, b axes] (R_rel_dot = [w_rel]x R_rel)
// so the task Jacobian is the difference of the two Jacobians, b's taken at a's origin
// (v_b + w_b x d = (J_b^v - [d]x J_b^w) qd), rotated into b:
//   J_rel = blockdiag(R_b^T, R_b^T) [J_a^v - J_b^v + [d]x J_b^w;  J_a^w - J_b^w]
// and differentiating v_rel and w_rel once more at qdd = 0 gives the drift (bias):
//   (Jdot qd)_rel^v = R_b^T (a0_a^v - a0_b^v - a0_b^w x d - 2 w_b x d_dot + w_b x (w_b x d))
//   (Jdot qd)_rel^w = R_b^T (a0_a^w - a0_b^w - w_b x (w_a - w_b))
// The error dynamics are ee_pose's (ee_pose_task.h) with world replaced by b:
//   desired = a* + Kd (v* - v_rel) + Kp [p* - p_rel;  log(R* R_rel^T)]      (b axes)
// with the reference (p*, R*, v*, a*) in b. The selection, weights and gains are per axis of b:
// e.g. selection [1, 1, 1, 0, 0, 0] keeps the hands' distance vector and frees their relative
// orientation.
// Errors reported: <name>.position_m [m], <name>.orientation_deg [deg] (norms, the sequencer's
// ee_position_error_below / ee_orientation_error_below read them), then the signed per-row
// errors <name>.x, .y, .z [m] and .rx, .ry, .rz [rad] (b axes).
// Allocation: none in update() (the Jacobians are preallocated).
//
// YAML (controller.qp.tasks.<name>):
//   {type: relative_pose, frame: A, relative_to_frame: B, stiffness: Kp (1 or 6, 1/s^2),
//    damping: Kd (default 2 sqrt(Kp)), weight: (1 or 6), selection: [6 of 0/1],
//    target: [x, y, z, qw, qx, qy, qz] (a in b; default: the relative pose at the first update)}
// Phase setting: target [x, y, z] or [x, y, z, qw, qx, qy, qz] in b (a min-jerk trajectory from
// the measured relative pose over duration_s or a duration from the speed limits).
// Planner target: position [x, y, z, qw, qx, qy, qz] in b, velocity/acceleration 0 or 6 values.
// hold(): the relative pose at the given state.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include "jolt/config/archive.h"
#include "jolt/control/pose_reference.h"
#include "jolt/control/task.h"

namespace jolt::control {

struct RelativePoseTaskConfig {
  static constexpr double kDefaultStiffness = 100.0;  // [1/s^2]
  static constexpr int kPoseSize = 7;                 // [x, y, z, qw, qx, qy, qz]
  std::string frame;
  std::string relative_to_frame;
  Vector6d stiffness = Vector6d::Constant(kDefaultStiffness);
  std::optional<Vector6d> damping;  // default: critical, 2 sqrt(stiffness)
  Vector6d weight = Vector6d::Ones();
  std::optional<Vector6d> selection;
  std::optional<Eigen::VectorXd> target;

  void Serialize(config::Archive* a) {
    a->Visit("frame", &frame, config::Required().nonEmpty());
    a->Visit("relative_to_frame", &relative_to_frame, config::Required().nonEmpty());
    a->Visit("stiffness", &stiffness, config::NonNegative().broadcast());
    a->Visit("damping", &damping, config::NonNegative().broadcast());
    a->Visit("weight", &weight, config::NonNegative().broadcast());
    a->Visit("selection", &selection, config::Range(0.0, 1.0));
    a->Visit("target", &target, config::FieldSpec{}.sized(kPoseSize));
  }
  Vector6d dampingOrCritical() const {
    return damping ? *damping : Vector6d(2.0 * stiffness.cwiseSqrt());
  }
};

class RelativePoseTask : public Task {
 public:
  static constexpr const char* kType = "relative_pose";

  // std::invalid_argument for a frame index out of range or frame == relative_to_frame.
  RelativePoseTask(std::string name, const model::Model& model, int frame, int relative_to_frame);
  void setGains(const Vector6d& stiffness, const Vector6d& damping);
  // The pose of `frame` in `relative_to_frame`, its velocity and acceleration in b's axes.
  void setReference(const PoseReference& reference);
  const PoseReference& reference() const { return reference_; }
  int frame() const override { return frame_; }
  int relativeToFrame() const { return relative_to_frame_; }
  void update(const ControlContext& context) override;

  std::unique_ptr<TaskGoal> makeGoal(const PhaseTaskSetting& setting,
                                     const QpController& controller) const override;
  TargetDecode decodeTarget(const TargetValues& values, const TargetLimits& limits) const override;
  void hold(const model::Model& model, const model::Data& data, const Eigen::VectorXd& q) override;

  // The pose of a in b at a state (forward kinematics in `data`).
  Eigen::Isometry3d relativePose(const model::Model& model, const model::Data& data) const;
  // Of the last update.
  const Eigen::Isometry3d& currentPose() const { return pose_; }
  const Vector6d& currentVelocity() const { return velocity_; }  // [v_rel; w_rel], b axes
  double positionError() const { return error_values_[0]; }
  double orientationErrorDeg() const { return error_values_[1]; }

 private:
  int frame_, relative_to_frame_;
  Vector6d stiffness_ = Vector6d::Constant(RelativePoseTaskConfig::kDefaultStiffness),
           damping_ =
               Vector6d::Constant(2.0 * std::sqrt(RelativePoseTaskConfig::kDefaultStiffness));
  PoseReference reference_;
  bool has_reference_ = false;
  model::Matrix6Xd jacobian_a_, jacobian_b_, world_rows_;  // 6 x nv each
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
  Vector6d velocity_ = Vector6d::Zero();
};

}  // namespace jolt::control
