#include "jolt/control/kinds/ee_pose_task.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "jolt/control/kind.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/trajectory.h"
#include "jolt/control/validation.h"

namespace jolt::control {

EndEffectorPoseTask::EndEffectorPoseTask(std::string name, const model::Model& model, int frame)
    : Task(std::move(name), 6, model.nv()), frame_(frame), full_jacobian_(6, model.nv()) {
  if (frame < 0 || frame >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("task '" + this->name() +
                                "': frame index out of range: " + std::to_string(frame));
  }
  setErrorLabels({this->name() + ".position_m", this->name() + ".orientation_deg"});
}

void EndEffectorPoseTask::setGains(const Vector6d& stiffness, const Vector6d& damping) {
  requireFiniteVector(stiffness, 6, "pose task stiffness");
  requireFiniteVector(damping, 6, "pose task damping");
  if ((stiffness.array() < 0).any() || (damping.array() < 0).any()) {
    throw std::invalid_argument("task '" + name() + "': gains must be >= 0");
  }
  stiffness_ = stiffness;
  damping_ = damping;
}

void EndEffectorPoseTask::setReference(const PoseReference& reference) {
  requireFiniteVector(reference.position, 3, "pose reference position");
  requireFiniteVector(reference.orientation.coeffs(), 4, "pose reference orientation");
  requireFiniteVector(reference.velocity, 6, "pose reference velocity");
  requireFiniteVector(reference.acceleration, 6, "pose reference acceleration");
  if (reference.orientation.norm() < kMinimumQuaternionNorm) {
    throw std::invalid_argument("pose reference orientation: zero quaternion");
  }
  reference_ = reference;
  reference_.orientation.normalize();
  has_reference_ = true;
}

void EndEffectorPoseTask::setTaskAxes(const Eigen::Matrix3d& world_from_task) {
  requireRotation(world_from_task, "task '" + name() + "' axes");
  task_axes_ = world_from_task;
}

void EndEffectorPoseTask::update(const ControlContext& context) {
  const model::Model& model = *context.model;
  const model::Data& data = *context.data;
  pose_ = model::framePose(model, data, frame_);
  if (!has_reference_) {  // hold where the frame is until told otherwise
    reference_ = PoseReference{};
    reference_.position = pose_.translation();
    reference_.orientation = Eigen::Quaterniond(pose_.linear());
    has_reference_ = true;
  }
  model::frameJacobian(model, data, frame_, full_jacobian_);
  const Vector6d velocity = full_jacobian_ * data.qd;
  Vector6d error;
  error.head<3>() = reference_.position - pose_.translation();
  error.tail<3>() = orientationError(reference_.orientation.toRotationMatrix(), pose_.linear());
  // Rows in the task axes: R^T on the linear and the angular halves, before the per-axis gains.
  const Eigen::Matrix3d task_from_world = task_axes_.transpose();
  const Vector6d frame_bias = model::frameJdotQd(model, data, frame_);
  // In the task axes: the reference acceleration, velocity error and pose error.
  Vector6d acceleration_reference, velocity_error, pose_error;
  const Vector6d world_velocity_error = reference_.velocity - velocity;
  for (int half = 0; half < 6; half += 3) {
    jacobian_.middleRows<3>(half).noalias() = task_from_world * full_jacobian_.middleRows<3>(half);
    bias_.segment<3>(half) = task_from_world * frame_bias.segment<3>(half);
    acceleration_reference.segment<3>(half) =
        task_from_world * reference_.acceleration.segment<3>(half);
    velocity_error.segment<3>(half) = task_from_world * world_velocity_error.segment<3>(half);
    pose_error.segment<3>(half) = task_from_world * error.segment<3>(half);
  }
  desired_ = acceleration_reference + damping_.cwiseProduct(velocity_error) +
             stiffness_.cwiseProduct(pose_error);
  error_values_[0] = error.head<3>().norm();
  error_values_[1] = error.tail<3>().norm() * kDegreesPerRadian;
}

bool EndEffectorPoseTask::referencePose(Eigen::Isometry3d* pose) const {
  pose->setIdentity();
  pose->translation() = reference_.position;
  pose->linear() = reference_.orientation.toRotationMatrix();
  return true;
}

void EndEffectorPoseTask::hold(const model::Model& model, const model::Data& data,
                               const Eigen::VectorXd&) {
  const Eigen::Isometry3d here = model::framePose(model, data, frame_);
  PoseReference hold;
  hold.position = here.translation();
  hold.orientation = Eigen::Quaterniond(here.linear());
  setReference(hold);
}

namespace {

constexpr int kPositionOnly = 3;  // target [x, y, z]: keep the orientation
constexpr int kFullPose = 7;      // target [x, y, z, qw, qx, qy, qz]

// A phase's pose goal: a min-jerk trajectory from the measured pose to the target, in the frame
// of a tracked object when relative_to is set (latched when the phase begins).
class PoseGoal final : public TaskGoal {
 public:
  explicit PoseGoal(const PhaseTaskSetting& setting)
      : relative_to_(setting.relative_to), duration_s_(setting.duration_s) {
    if (!setting.target) return;
    const Eigen::VectorXd& target = *setting.target;
    position_ = target.head<3>();
    if (target.size() == kFullPose) {
      orientation_ = Eigen::Quaterniond(target[3], target[4], target[5], target[6]).normalized();
    }
  }

  std::vector<std::string> objects() const override {
    if (relative_to_.empty()) return {};
    return {relative_to_};
  }

  void start(const GoalContext& context, Task& task) override {
    auto& pose_task = static_cast<EndEffectorPoseTask&>(task);
    const Eigen::Isometry3d world_from_target =
        relative_to_.empty() ? Eigen::Isometry3d::Identity() : context.object_pose(relative_to_);
    const Eigen::Matrix3d target_axes = world_from_target.linear();
    // A new target sets the task's axes (the object's, or world); a weight alone keeps them.
    if (position_ || !relative_to_.empty()) pose_task.setTaskAxes(target_axes);
    if (!position_) return;
    const model::Model& model = context.controller->model();
    const Eigen::Isometry3d start = model::framePose(model, *context.data, pose_task.frame());
    const Eigen::Quaterniond start_rotation(start.linear());
    const Eigen::Vector3d goal_position = world_from_target * *position_;
    const Eigen::Quaterniond goal_rotation =
        orientation_ ? Eigen::Quaterniond(target_axes * orientation_->toRotationMatrix())
                     : start_rotation;
    const SequencerLimits& limits = *context.limits;
    const double duration =
        duration_s_ > 0.0
            ? duration_s_
            : PoseTrajectory::durationFor(start.translation(), start_rotation, goal_position,
                                          goal_rotation, limits.max_linear_speed,
                                          limits.max_angular_speed, limits.min_duration);
    trajectory_.emplace(start.translation(), start_rotation, goal_position, goal_rotation,
                        duration);
  }

  void apply(double elapsed, Task& task) override {
    if (trajectory_) {
      static_cast<EndEffectorPoseTask&>(task).setReference(trajectory_->sample(elapsed));
    }
  }

  double settleTime() const override { return trajectory_ ? trajectory_->duration() : 0.0; }

 private:
  std::string relative_to_;
  double duration_s_;
  std::optional<Eigen::Vector3d> position_;
  std::optional<Eigen::Quaterniond> orientation_;
  std::optional<PoseTrajectory> trajectory_;
};

class PoseTargetReference final : public TaskReference {
 public:
  explicit PoseTargetReference(const PoseReference& reference) : reference_(reference) {}
  void applyTo(Task& task) const override {
    static_cast<EndEffectorPoseTask&>(task).setReference(reference_);
  }

 private:
  PoseReference reference_;
};

std::unique_ptr<Task> buildEndEffectorPoseTask(const EndEffectorPoseTaskConfig& config,
                                               const KindBuildContext& context) {
  auto task = std::make_unique<EndEffectorPoseTask>(context.name, *context.model,
                                                    frameIdOrThrow(*context.model, config.frame));
  task->setGains(config.stiffness, config.dampingOrCritical());
  task->setWeights(config.weight);
  if (config.selection) task->setSelection(*config.selection);
  return task;
}

}  // namespace

std::unique_ptr<TaskGoal> EndEffectorPoseTask::makeGoal(const PhaseTaskSetting& setting,
                                                        const QpController&) const {
  if (setting.ik) throw FieldError("ik", "ik is for posture tasks");
  if (setting.target && setting.target->size() != kPositionOnly &&
      setting.target->size() != kFullPose) {
    throw FieldError("target", "pose target needs [x, y, z] or [x, y, z, qw, qx, qy, qz]");
  }
  if (setting.target && setting.target->size() == kFullPose &&
      !(setting.target->tail<4>().norm() > kMinimumQuaternionNorm)) {
    throw FieldError("target", "quaternion (w, x, y, z) has zero norm");
  }
  return std::make_unique<PoseGoal>(setting);
}

TargetDecode EndEffectorPoseTask::decodeTarget(const TargetValues& values,
                                               const TargetLimits& limits) const {
  const std::vector<double>& position = *values.position;
  const std::vector<double>& velocity = *values.velocity;
  const std::vector<double>& acceleration = *values.acceleration;
  constexpr int kTwist = 6;
  // acceleration: empty (zero) or the size of velocity (task.h).
  if (static_cast<int>(position.size()) != kFullPose ||
      (!velocity.empty() && static_cast<int>(velocity.size()) != kTwist) ||
      (!acceleration.empty() && acceleration.size() != velocity.size())) {
    return TargetDecode::rejected(
        "size", "pose target for '" + name() + "' needs 7 positions, 0 or 6 rates");
  }
  PoseReference reference;
  reference.position = Eigen::Vector3d(position[0], position[1], position[2]);
  const Eigen::Quaterniond rotation(position[3], position[4], position[5], position[6]);
  if (!(rotation.norm() > kMinimumQuaternionNorm)) {
    return TargetDecode::rejected("bad_quaternion",
                                  "pose target for '" + name() + "': zero quaternion");
  }
  if ((reference.position.array() < limits.workspace_min.array()).any() ||
      (reference.position.array() > limits.workspace_max.array()).any()) {
    std::ostringstream detail;
    detail << "pose target for '" << name() << "' at [" << reference.position.transpose()
           << "] is outside the workspace";
    return TargetDecode::rejected("out_of_workspace", detail.str());
  }
  reference.orientation = rotation.normalized();
  if (static_cast<int>(velocity.size()) == kTwist) {
    reference.velocity = Eigen::Map<const Vector6d>(velocity.data());
    if (!acceleration.empty()) {
      reference.acceleration = Eigen::Map<const Vector6d>(acceleration.data());
    }
  }
  TargetDecode result;
  result.reference = std::make_unique<PoseTargetReference>(reference);
  return result;
}

JOLT_REGISTER_TASK_KIND(EndEffectorPoseTask::kType, EndEffectorPoseTaskConfig,
                        buildEndEffectorPoseTask);

}  // namespace jolt::control
