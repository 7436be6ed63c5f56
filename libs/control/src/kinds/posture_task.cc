#include "jolt/control/kinds/posture_task.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "jolt/control/kind.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/trajectory.h"
#include "jolt/control/validation.h"
#include "jolt/model/inverse_kinematics.h"

namespace jolt::control {

PostureTask::PostureTask(std::string name, const model::Model& model)
    : Task(std::move(name), model.nv(), model.nv()),
      stiffness_(Eigen::VectorXd::Constant(model.nv(), PostureTaskConfig::kDefaultStiffness)),
      damping_(Eigen::VectorXd::Constant(model.nv(),
                                         2.0 * std::sqrt(PostureTaskConfig::kDefaultStiffness))),
      position_(Eigen::VectorXd::Zero(model.nv())),
      velocity_(Eigen::VectorXd::Zero(model.nv())),
      acceleration_(Eigen::VectorXd::Zero(model.nv())) {
  jacobian_.setIdentity();
  setErrorLabels({this->name() + ".rad"});
}

void PostureTask::setGains(const Eigen::Ref<const Eigen::VectorXd>& stiffness,
                           const Eigen::Ref<const Eigen::VectorXd>& damping) {
  requireFiniteVector(stiffness, dimension(), "posture stiffness");
  requireFiniteVector(damping, dimension(), "posture damping");
  stiffness_ = stiffness;
  damping_ = damping;
}

void PostureTask::setReference(const Eigen::Ref<const Eigen::VectorXd>& position,
                               const Eigen::Ref<const Eigen::VectorXd>& velocity,
                               const Eigen::Ref<const Eigen::VectorXd>& acceleration) {
  requireFiniteVector(position, dimension(), "posture reference position");
  if (velocity.size() != 0) requireFiniteVector(velocity, dimension(), "posture velocity");
  if (acceleration.size() != 0) {
    requireFiniteVector(acceleration, dimension(), "posture acceleration");
  }
  position_ = position;
  if (velocity.size() != 0)
    velocity_ = velocity;
  else
    velocity_.setZero();
  if (acceleration.size() != 0)
    acceleration_ = acceleration;
  else
    acceleration_.setZero();
  has_reference_ = true;
}

void PostureTask::setReference(const Eigen::Ref<const Eigen::VectorXd>& position) {
  setReference(position, Eigen::VectorXd(), Eigen::VectorXd());
}

void PostureTask::update(const ControlContext& context) {
  if (!has_reference_) setReference(context.q());
  const Eigen::VectorXd& q = context.q();
  const Eigen::VectorXd& qd = context.qd();
  desired_ = acceleration_ + damping_.cwiseProduct(velocity_ - qd) +
             stiffness_.cwiseProduct(position_ - q);
  error_values_[0] = (position_ - q).norm();
}

void PostureTask::hold(const model::Model&, const model::Data&, const Eigen::VectorXd& q) {
  setReference(q, Eigen::VectorXd::Zero(q.size()), Eigen::VectorXd::Zero(q.size()));
}

namespace {

// A phase's posture goal: a min-jerk joint trajectory from the measured q to the target, or to
// the inverse kinematics of a frame pose (solved when the phase begins; failing fails it).
class PostureGoal final : public TaskGoal {
 public:
  explicit PostureGoal(const PhaseTaskSetting& setting)
      : target_(setting.target), ik_(setting.ik), duration_s_(setting.duration_s) {}

  std::vector<std::string> objects() const override {
    if (!ik_ || ik_->relative_to.empty()) return {};
    return {ik_->relative_to};
  }

  std::string prepare(const GoalContext& context) override {
    ik_solution_.reset();
    if (!ik_) return "";
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.translation() = ik_->position;
    target.linear() = ik_->orientation.toRotationMatrix();
    if (!ik_->relative_to.empty()) target = context.object_pose(ik_->relative_to) * target;
    const QpController& controller = *context.controller;
    const int frame = controller.task(ik_->pose_task)->frame();
    const Eigen::VectorXd seed = ik_->seed.size() ? ik_->seed : *context.q;
    const model::InverseKinematicsResult ik =
        model::inverseKinematics(controller.model(), frame, target, seed, seed);
    if (!ik.converged) {
      return "inverse kinematics for '" + ik_->pose_task + "' did not converge (" +
             std::to_string(kMillimetresPerMetre * ik.position_error) + " mm, " +
             std::to_string(ik.orientation_error * kDegreesPerRadian) + " deg left)";
    }
    ik_solution_ = ik.q;
    return "";
  }

  void start(const GoalContext& context, Task&) override {
    trajectory_.reset();
    if (!target_ && !ik_solution_) return;
    const Eigen::VectorXd& q = *context.q;
    const Eigen::VectorXd& goal = ik_solution_ ? *ik_solution_ : *target_;
    const double largest_step = (goal - q).cwiseAbs().maxCoeff();
    const SequencerLimits& limits = *context.limits;
    const double duration =
        duration_s_ > 0.0 ? duration_s_
                          : std::max(limits.min_duration, kMinJerkPeakOverMeanSpeed * largest_step /
                                                              limits.max_joint_speed);
    trajectory_.emplace(q, goal, duration);
  }

  void apply(double elapsed, Task& task) override {
    if (!trajectory_) return;
    trajectory_->sample(elapsed, &position_, &velocity_, &acceleration_);
    static_cast<PostureTask&>(task).setReference(position_, velocity_, acceleration_);
  }

  double settleTime() const override { return trajectory_ ? trajectory_->duration() : 0.0; }

 private:
  std::optional<Eigen::VectorXd> target_;
  std::optional<IkGoal> ik_;
  double duration_s_;
  std::optional<Eigen::VectorXd> ik_solution_;
  std::optional<JointTrajectory> trajectory_;
  Eigen::VectorXd position_, velocity_, acceleration_;  // sampled each cycle
};

class PostureTargetReference final : public TaskReference {
 public:
  PostureTargetReference(Eigen::VectorXd position, Eigen::VectorXd velocity,
                         Eigen::VectorXd acceleration)
      : position_(std::move(position)),
        velocity_(std::move(velocity)),
        acceleration_(std::move(acceleration)) {}
  void applyTo(Task& task) const override {
    static_cast<PostureTask&>(task).setReference(position_, velocity_, acceleration_);
  }

 private:
  Eigen::VectorXd position_, velocity_, acceleration_;
};

std::unique_ptr<Task> buildPostureTask(const PostureTaskConfig& config,
                                       const KindBuildContext& context) {
  const int nv = context.model->nv();
  auto task = std::make_unique<PostureTask>(context.name, *context.model);
  task->setGains(config.stiffnessOrDefault(nv), config.dampingOrCritical(nv));
  if (config.target) task->setReference(*config.target);
  task->setWeights(config.weightOrDefault(nv));
  return task;
}

}  // namespace

std::unique_ptr<TaskGoal> PostureTask::makeGoal(const PhaseTaskSetting& setting,
                                                const QpController& controller) const {
  const int nv = dimension();
  if (!setting.relative_to.empty()) {
    throw FieldError("relative_to", "relative_to on task '" + name() +
                                        "': only pose and velocity tasks take object frames");
  }
  if (setting.target && setting.target->size() != nv) {
    throw FieldError("target", "posture target needs " + std::to_string(nv) + " values");
  }
  if (setting.target && setting.ik) {
    throw FieldError("ik", "give a posture target or ik, not both");
  }
  if (setting.ik) {
    const Task* frame_task = controller.task(setting.ik->pose_task);
    if (!frame_task || frame_task->frame() < 0) {
      throw FieldError("ik.task", "ik of task '" + name() + "' names no pose task: '" +
                                      setting.ik->pose_task + "'");
    }
    if (setting.ik->seed.size() != 0 && setting.ik->seed.size() != nv) {
      throw FieldError("ik.seed",
                       "ik seed of task '" + name() + "' needs " + std::to_string(nv) + " values");
    }
  }
  return std::make_unique<PostureGoal>(setting);
}

TargetDecode PostureTask::decodeTarget(const TargetValues& values, const TargetLimits&) const {
  const int nv = dimension();
  const std::vector<double>& position = *values.position;
  const std::vector<double>& velocity = *values.velocity;
  const std::vector<double>& acceleration = *values.acceleration;
  // acceleration: empty (zero) or the size of velocity (task.h).
  if (static_cast<int>(position.size()) != nv ||
      (!velocity.empty() && static_cast<int>(velocity.size()) != nv) ||
      (!acceleration.empty() && acceleration.size() != velocity.size())) {
    return TargetDecode::rejected(
        "size", "posture target for '" + name() + "' needs " + std::to_string(nv) + " values");
  }
  Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(position.data(), nv);
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(nv), qdd = Eigen::VectorXd::Zero(nv);
  if (static_cast<int>(velocity.size()) == nv) {
    qd = Eigen::Map<const Eigen::VectorXd>(velocity.data(), nv);
    if (!acceleration.empty()) qdd = Eigen::Map<const Eigen::VectorXd>(acceleration.data(), nv);
  }
  TargetDecode result;
  result.reference =
      std::make_unique<PostureTargetReference>(std::move(q), std::move(qd), std::move(qdd));
  return result;
}

JOLT_REGISTER_TASK_KIND(PostureTask::kType, PostureTaskConfig, buildPostureTask);

}  // namespace jolt::control
