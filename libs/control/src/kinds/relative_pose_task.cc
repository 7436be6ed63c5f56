#include "jolt/control/kinds/relative_pose_task.h"

#include <stdexcept>

#include "jolt/control/kind.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/trajectory.h"
#include "jolt/control/validation.h"

namespace jolt::control {

namespace {

constexpr int kPositionOnly = 3;                              // [x, y, z]: keep the orientation
constexpr int kFullPose = RelativePoseTaskConfig::kPoseSize;  // [x, y, z, qw, qx, qy, qz]
constexpr int kTwist = 6;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

void requireFrame(const model::Model& model, int frame, const std::string& task) {
  if (frame < 0 || frame >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("task '" + task +
                                "': frame index out of range: " + std::to_string(frame));
  }
}

PoseReference poseReferenceOf(const Eigen::Isometry3d& pose) {
  PoseReference reference;
  reference.position = pose.translation();
  reference.orientation = Eigen::Quaterniond(pose.linear());
  return reference;
}

}  // namespace

RelativePoseTask::RelativePoseTask(std::string name, const model::Model& model, int frame,
                                   int relative_to_frame)
    : Task(std::move(name), 6, model.nv()),
      frame_(frame),
      relative_to_frame_(relative_to_frame),
      jacobian_a_(6, model.nv()),
      jacobian_b_(6, model.nv()),
      world_rows_(6, model.nv()) {
  requireFrame(model, frame, this->name());
  requireFrame(model, relative_to_frame, this->name());
  if (frame == relative_to_frame) {
    throw std::invalid_argument("task '" + this->name() +
                                "': frame and relative_to_frame are the same frame");
  }
  const std::string& n = this->name();
  setErrorLabels({n + ".position_m", n + ".orientation_deg", n + ".x", n + ".y", n + ".z",
                  n + ".rx", n + ".ry", n + ".rz"});
}

void RelativePoseTask::setGains(const Vector6d& stiffness, const Vector6d& damping) {
  requireFiniteVector(stiffness, 6, "relative pose task stiffness");
  requireFiniteVector(damping, 6, "relative pose task damping");
  if ((stiffness.array() < 0).any() || (damping.array() < 0).any()) {
    throw std::invalid_argument("task '" + name() + "': gains must be >= 0");
  }
  stiffness_ = stiffness;
  damping_ = damping;
}

void RelativePoseTask::setReference(const PoseReference& reference) {
  requireFiniteVector(reference.position, 3, "relative pose reference position");
  requireFiniteVector(reference.orientation.coeffs(), 4, "relative pose reference orientation");
  requireFiniteVector(reference.velocity, 6, "relative pose reference velocity");
  requireFiniteVector(reference.acceleration, 6, "relative pose reference acceleration");
  if (reference.orientation.norm() < kMinimumQuaternionNorm) {
    throw std::invalid_argument("relative pose reference orientation: zero quaternion");
  }
  reference_ = reference;
  reference_.orientation.normalize();
  has_reference_ = true;
}

Eigen::Isometry3d RelativePoseTask::relativePose(const model::Model& model,
                                                 const model::Data& data) const {
  return model::framePose(model, data, relative_to_frame_).inverse(Eigen::Isometry) *
         model::framePose(model, data, frame_);
}

void RelativePoseTask::update(const ControlContext& context) {
  const model::Model& model = *context.model;
  const model::Data& data = *context.data;
  const Eigen::Isometry3d pose_a = model::framePose(model, data, frame_);
  const Eigen::Isometry3d pose_b = model::framePose(model, data, relative_to_frame_);
  const Eigen::Matrix3d b_from_world = pose_b.linear().transpose();
  const Eigen::Vector3d d = pose_a.translation() - pose_b.translation();
  pose_.linear() = b_from_world * pose_a.linear();
  pose_.translation() = b_from_world * d;
  if (!has_reference_) setReference(poseReferenceOf(pose_));  // hold until told otherwise

  model::frameJacobian(model, data, frame_, jacobian_a_);
  model::frameJacobian(model, data, relative_to_frame_, jacobian_b_);
  // World rows: [J_a^v - J_b^v + [d]x J_b^w; J_a^w - J_b^w], then rotated into b.
  world_rows_ = jacobian_a_ - jacobian_b_;
  world_rows_.topRows<3>().noalias() += skew(d) * jacobian_b_.bottomRows<3>();
  jacobian_.topRows<3>().noalias() = b_from_world * world_rows_.topRows<3>();
  jacobian_.bottomRows<3>().noalias() = b_from_world * world_rows_.bottomRows<3>();

  const Vector6d twist_a = jacobian_a_ * data.qd, twist_b = jacobian_b_ * data.qd;
  const Eigen::Vector3d w_b = twist_b.tail<3>();
  const Eigen::Vector3d d_dot = twist_a.head<3>() - twist_b.head<3>();
  const Eigen::Vector3d w_ab = twist_a.tail<3>() - w_b;
  velocity_.head<3>() = b_from_world * (d_dot - w_b.cross(d));
  velocity_.tail<3>() = b_from_world * w_ab;

  const Vector6d drift_a = model::frameJdotQd(model, data, frame_);
  const Vector6d drift_b = model::frameJdotQd(model, data, relative_to_frame_);
  bias_.head<3>() =
      b_from_world * (drift_a.head<3>() - drift_b.head<3>() - drift_b.tail<3>().cross(d) -
                      2.0 * w_b.cross(d_dot) + w_b.cross(w_b.cross(d)));
  bias_.tail<3>() = b_from_world * (drift_a.tail<3>() - drift_b.tail<3>() - w_b.cross(w_ab));

  Vector6d error;
  error.head<3>() = reference_.position - pose_.translation();
  error.tail<3>() = orientationError(reference_.orientation.toRotationMatrix(), pose_.linear());
  desired_ = reference_.acceleration + damping_.cwiseProduct(reference_.velocity - velocity_) +
             stiffness_.cwiseProduct(error);
  error_values_[0] = error.head<3>().norm();
  error_values_[1] = error.tail<3>().norm() * kDegreesPerRadian;
  for (int row = 0; row < kTwist; ++row) error_values_[2 + row] = error[row];
}

void RelativePoseTask::hold(const model::Model& model, const model::Data& data,
                            const Eigen::VectorXd&) {
  setReference(poseReferenceOf(relativePose(model, data)));
}

namespace {

// A phase's relative goal: a min-jerk trajectory in b from the measured relative pose.
class RelativePoseGoal final : public TaskGoal {
 public:
  explicit RelativePoseGoal(const PhaseTaskSetting& setting) : duration_s_(setting.duration_s) {
    if (!setting.target) return;
    const Eigen::VectorXd& target = *setting.target;
    position_ = target.head<3>();
    if (target.size() == kFullPose) {
      orientation_ = Eigen::Quaterniond(target[3], target[4], target[5], target[6]).normalized();
    }
  }

  void start(const GoalContext& context, Task& task) override {
    if (!position_) return;
    auto& relative = static_cast<RelativePoseTask&>(task);
    const Eigen::Isometry3d start =
        relative.relativePose(context.controller->model(), *context.data);
    const Eigen::Quaterniond start_rotation(start.linear());
    const Eigen::Quaterniond goal_rotation = orientation_ ? *orientation_ : start_rotation;
    const SequencerLimits& limits = *context.limits;
    const double duration = duration_s_ > 0.0 ? duration_s_
                                              : PoseTrajectory::durationFor(
                                                    start.translation(), start_rotation, *position_,
                                                    goal_rotation, limits.max_linear_speed,
                                                    limits.max_angular_speed, limits.min_duration);
    trajectory_.emplace(start.translation(), start_rotation, *position_, goal_rotation, duration);
  }

  void apply(double elapsed, Task& task) override {
    if (trajectory_)
      static_cast<RelativePoseTask&>(task).setReference(trajectory_->sample(elapsed));
  }

  double settleTime() const override { return trajectory_ ? trajectory_->duration() : 0.0; }

 private:
  double duration_s_;
  std::optional<Eigen::Vector3d> position_;
  std::optional<Eigen::Quaterniond> orientation_;
  std::optional<PoseTrajectory> trajectory_;
};

class RelativePoseTargetReference final : public TaskReference {
 public:
  explicit RelativePoseTargetReference(const PoseReference& reference) : reference_(reference) {}
  void applyTo(Task& task) const override {
    static_cast<RelativePoseTask&>(task).setReference(reference_);
  }

 private:
  PoseReference reference_;
};

std::unique_ptr<Task> buildRelativePoseTask(const RelativePoseTaskConfig& config,
                                            const KindBuildContext& context) {
  const model::Model& model = *context.model;
  const int frame = frameIdOrThrow(model, config.frame, "frame");
  const int reference_frame = frameIdOrThrow(model, config.relative_to_frame, "relative_to_frame");
  if (frame == reference_frame) {
    throw FieldError("relative_to_frame", "relative_to_frame '" + config.relative_to_frame +
                                              "' is the task's own frame");
  }
  auto task = std::make_unique<RelativePoseTask>(context.name, model, frame, reference_frame);
  task->setGains(config.stiffness, config.dampingOrCritical());
  task->setWeights(config.weight);
  if (config.selection) task->setSelection(*config.selection);
  if (config.target) {
    const Eigen::VectorXd& target = *config.target;
    const Eigen::Quaterniond rotation(target[3], target[4], target[5], target[6]);
    if (!(rotation.norm() > kMinimumQuaternionNorm)) {
      throw FieldError("target", "quaternion (w, x, y, z) has zero norm");
    }
    PoseReference reference;
    reference.position = target.head<3>();
    reference.orientation = rotation;
    task->setReference(reference);
  }
  return task;
}

}  // namespace

std::unique_ptr<TaskGoal> RelativePoseTask::makeGoal(const PhaseTaskSetting& setting,
                                                     const QpController&) const {
  if (setting.ik) throw FieldError("ik", "ik is for posture tasks");
  if (!setting.relative_to.empty()) {
    throw FieldError("relative_to",
                     "task '" + name() + "' is relative to its relative_to_frame, not an object");
  }
  if (setting.target && setting.target->size() != kPositionOnly &&
      setting.target->size() != kFullPose) {
    throw FieldError("target", "relative pose target needs [x, y, z] or [x, y, z, qw, qx, qy, qz]");
  }
  if (setting.target && setting.target->size() == kFullPose &&
      !(setting.target->tail<4>().norm() > kMinimumQuaternionNorm)) {
    throw FieldError("target", "quaternion (w, x, y, z) has zero norm");
  }
  return std::make_unique<RelativePoseGoal>(setting);
}

TargetDecode RelativePoseTask::decodeTarget(const TargetValues& values, const TargetLimits&) const {
  const std::vector<double>& position = *values.position;
  const std::vector<double>& velocity = *values.velocity;
  const std::vector<double>& acceleration = *values.acceleration;
  if (static_cast<int>(position.size()) != kFullPose ||
      (!velocity.empty() && static_cast<int>(velocity.size()) != kTwist)) {
    return TargetDecode::rejected(
        "size", "relative pose target for '" + name() + "' needs 7 positions, 0 or 6 rates");
  }
  const Eigen::Quaterniond rotation(position[3], position[4], position[5], position[6]);
  if (!(rotation.norm() > kMinimumQuaternionNorm)) {
    return TargetDecode::rejected("bad_quaternion",
                                  "relative pose target for '" + name() + "': zero quaternion");
  }
  PoseReference reference;
  reference.position = Eigen::Vector3d(position[0], position[1], position[2]);
  reference.orientation = rotation.normalized();
  if (static_cast<int>(velocity.size()) == kTwist) {
    reference.velocity = Eigen::Map<const Vector6d>(velocity.data());
    // acceleration: empty or the size of velocity (task.h); empty reads as 0.
    if (static_cast<int>(acceleration.size()) == kTwist) {
      reference.acceleration = Eigen::Map<const Vector6d>(acceleration.data());
    }
  }
  TargetDecode result;
  result.reference = std::make_unique<RelativePoseTargetReference>(reference);
  return result;
}

JOLT_REGISTER_TASK_KIND(RelativePoseTask::kType, RelativePoseTaskConfig, buildRelativePoseTask);

}  // namespace jolt::control
