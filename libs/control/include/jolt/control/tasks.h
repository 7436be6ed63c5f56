// The task library: end-effector pose, end-effector linear velocity, posture, joint
// regularisation and contact force. References carry position, velocity and acceleration so a
// trajectory (from the planner or the sequencer) is tracked with feed-forward.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "jolt/control/task.h"

namespace jolt::control {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// Pose reference: world pose and its twist/acceleration [linear; angular] (world frame).
struct PoseReference {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Vector6d velocity = Vector6d::Zero();
  Vector6d acceleration = Vector6d::Zero();
};

// Orientation error as a world-frame rotation vector: log(R_target R^T) (angle in [0, pi]).
Eigen::Vector3d orientationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current);

// 6D pose of a frame, rows [linear; angular] world-aligned (the model's Jacobian layout):
//   desired = a* + Kd (v* - v) + Kp [p* - p; log(R* R^T)]   (seed 000 eq. (29)).
// Errors reported: position [m] and orientation [deg].
// Task axes: the rows (and so the per-row gains, weights and selection) are expressed in the
// axes of a task frame, world by default; setTaskAxes(R) with R = world_from_task makes e.g.
// selection [0, 1, 1, 1, 1, 1] free the motion along an object's x axis (mc_rtc's task
// "dimWeight" in a frame), for strikes along a face normal the camera found.
class EndEffectorPoseTask : public Task {
 public:
  EndEffectorPoseTask(std::string name, const model::Model& model, int frame);
  void setGains(const Vector6d& stiffness, const Vector6d& damping);
  void setReference(const PoseReference& reference);
  const PoseReference& reference() const { return reference_; }
  // world_from_task rotation (orthonormal, det +1; std::invalid_argument otherwise).
  void setTaskAxes(const Eigen::Matrix3d& world_from_task);
  const Eigen::Matrix3d& taskAxes() const { return task_axes_; }
  int frame() const { return frame_; }
  void update(const ControlContext& context) override;

  // Errors with respect to the reference of the last update.
  double positionError() const { return error_values_[0]; }
  double orientationErrorDeg() const { return error_values_[1]; }
  const Eigen::Isometry3d& currentPose() const { return pose_; }

 private:
  int frame_;
  Vector6d stiffness_ = Vector6d::Constant(100.0), damping_ = Vector6d::Constant(20.0);
  PoseReference reference_;
  model::Matrix6Xd full_jacobian_;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d task_axes_ = Eigen::Matrix3d::Identity();
  bool has_reference_ = false;
};

// Linear velocity of a frame (the contact-velocity reference of an impact task):
//   desired = a* + Kd (v* - v). Error reported: |v* - v| [m/s]. References are world-frame;
// the rows are expressed in the task axes (see EndEffectorPoseTask).
class EndEffectorVelocityTask : public Task {
 public:
  EndEffectorVelocityTask(std::string name, const model::Model& model, int frame);
  void setGain(const Eigen::Vector3d& damping) { damping_ = damping; }
  void setReference(const Eigen::Vector3d& velocity,
                    const Eigen::Vector3d& acceleration = Eigen::Vector3d::Zero());
  const Eigen::Vector3d& referenceVelocity() const { return velocity_; }
  void setTaskAxes(const Eigen::Matrix3d& world_from_task);
  const Eigen::Matrix3d& taskAxes() const { return task_axes_; }
  void update(const ControlContext& context) override;

 private:
  int frame_;
  Eigen::Vector3d damping_ = Eigen::Vector3d::Constant(20.0);
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero(), acceleration_ = Eigen::Vector3d::Zero();
  model::Matrix6Xd full_jacobian_;
  Eigen::Matrix3d task_axes_ = Eigen::Matrix3d::Identity();
};

// Joint posture: desired = qdd* + Kd (qd* - qd) + Kp (q* - q)   (seed 000 eq. (30)).
class PostureTask : public Task {
 public:
  PostureTask(std::string name, const model::Model& model);
  void setGains(const Eigen::Ref<const Eigen::VectorXd>& stiffness,
                const Eigen::Ref<const Eigen::VectorXd>& damping);
  // Sizes nv; velocity/acceleration empty means zero.
  void setReference(const Eigen::Ref<const Eigen::VectorXd>& position,
                    const Eigen::Ref<const Eigen::VectorXd>& velocity,
                    const Eigen::Ref<const Eigen::VectorXd>& acceleration);
  void setReference(const Eigen::Ref<const Eigen::VectorXd>& position);
  const Eigen::VectorXd& referencePosition() const { return position_; }
  bool hasReference() const { return has_reference_; }
  void update(const ControlContext& context) override;

 private:
  Eigen::VectorXd stiffness_, damping_, position_, velocity_, acceleration_;
  bool has_reference_ = false;  // without one, the first update holds the measured posture
};

// Joint-acceleration regularisation (keeps the Hessian positive definite and damps the null
// space): desired = -damping qd.
class JointRegularisationTask : public Task {
 public:
  JointRegularisationTask(std::string name, const model::Model& model, double damping = 0.0);
  void update(const ControlContext& context) override;

 private:
  double damping_;
};

// Contact force of one established contact: G_c lambda_c ~ f*, rows x, y, z (world). Inactive
// (zero rows) while the contact is not established.
class ContactForceTask : public Task {
 public:
  ContactForceTask(std::string name, const model::Model& model, std::string contact);
  void setTarget(const Eigen::Vector3d& force) { target_ = force; }
  const std::string& contact() const { return contact_; }
  void update(const ControlContext& context) override;

 private:
  std::string contact_;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
};

}  // namespace jolt::control
