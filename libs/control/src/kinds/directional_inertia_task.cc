#include "jolt/control/kinds/directional_inertia_task.h"

#include <stdexcept>

#include "jolt/control/kind.h"
#include "jolt/control/validation.h"

namespace jolt::control {

DirectionalInertiaTask::DirectionalInertiaTask(std::string name, const model::Model& model,
                                               int frame,
                                               const DirectionalInertiaTaskConfig& config)
    : Task(std::move(name), model.nv(), model.nv()),
      frame_(frame),
      config_(config),
      shaping_(model, frame, config.offset),
      direction_(config.direction.normalized()),
      posture_(Eigen::VectorXd::Zero(model.nv())),
      gradient_(model.nv()),
      field_(model.nv()),
      workspace_(model.nv()),
      projector_(model.nv(), model.nv()) {
  if (config.posture) setPosture(*config.posture);
  setErrorLabels({this->name() + ".lambda_h_kg", this->name() + ".lambda_error_kg"});
}

void DirectionalInertiaTask::setDirection(const Eigen::Vector3d& direction) {
  requireFiniteVector(direction, 3, "direction");
  if (!(direction.norm() > 0.0)) {
    throw std::invalid_argument("task '" + name() + "': direction is zero");
  }
  direction_ = direction.normalized();
}

void DirectionalInertiaTask::setPosture(const Eigen::VectorXd& posture) {
  requireFiniteVector(posture, static_cast<int>(posture_.size()), "posture");
  posture_ = posture;
  has_posture_ = true;
}

void DirectionalInertiaTask::update(const ControlContext& context) {
  shaping_.update(*context.data);
  lambda_h_ = shaping_.directionalInertiaGradient(direction_, gradient_);
  const double lambda_error =
      config_.mode == InertiaMode::kTrack ? lambda_h_ - config_.lambda_star : 0.0;
  // Seed 000 §6: s = grad lambda_h (maximise) or -grad lambda_h (lambda_h - lambda*) (track);
  // issue 21: -grad lambda_h (minimise).
  if (config_.mode == InertiaMode::kTrack) gradient_ *= -lambda_error;
  if (config_.mode == InertiaMode::kMinimise) gradient_ = -gradient_;
  field_.noalias() = config_.beta2 * gradient_;
  if (has_posture_) field_.noalias() += config_.beta1 * (posture_ - context.q());
  hitting::nullSpaceProjector(shaping_.jacobian(), projector_, workspace_);
  workspace_.noalias() = projector_ * field_;
  const double peak = workspace_.cwiseAbs().maxCoeff();
  if (peak > config_.max_joint_speed) workspace_ *= config_.max_joint_speed / peak;
  jacobian_ = projector_;
  bias_.setZero();
  desired_.noalias() = config_.damping * workspace_;
  desired_.noalias() -= config_.damping * (projector_ * context.qd());
  error_values_[0] = lambda_h_;
  error_values_[1] = lambda_error;
}

namespace {

constexpr int kGoalSize = 3;

class InertiaGoal final : public TaskGoal {
 public:
  InertiaGoal(std::string object, std::optional<Eigen::Vector3d> goal, bool latch_posture)
      : object_(std::move(object)), goal_(goal), latch_posture_(latch_posture) {}
  std::vector<std::string> objects() const override {
    if (!goal_) return {};
    return {object_};
  }
  void start(const GoalContext& context, Task& task) override {
    auto& inertia_task = static_cast<DirectionalInertiaTask&>(task);
    if (goal_) {
      inertia_task.setDirection(
          hitting::hittingLine(context.object_pose(object_).translation(), *goal_).direction);
    }
    if (latch_posture_) inertia_task.setPosture(*context.q);
  }

 private:
  std::string object_;
  std::optional<Eigen::Vector3d> goal_;
  bool latch_posture_;
};

std::unique_ptr<Task> buildDirectionalInertiaTask(const DirectionalInertiaTaskConfig& config,
                                                  const KindBuildContext& context) {
  auto task = std::make_unique<DirectionalInertiaTask>(
      context.name, *context.model, frameIdOrThrow(*context.model, config.frame), config);
  task->setWeights(config.weight ? *config.weight
                                 : Eigen::VectorXd::Zero(context.model->nv()).eval());
  return task;
}

}  // namespace

std::unique_ptr<TaskGoal> DirectionalInertiaTask::makeGoal(const PhaseTaskSetting& setting,
                                                           const QpController& controller) const {
  if (setting.ik || !setting.relative_to.empty()) {
    throw FieldError(setting.ik ? "ik" : "relative_to",
                     "directional_inertia takes a goal target [gx, gy, gz] (world) only");
  }
  if (setting.target && setting.target->size() != kGoalSize) {
    throw FieldError("target", "directional_inertia target needs the goal [gx, gy, gz]");
  }
  if (setting.target && config_.object.empty()) {
    throw FieldError("target", "directional_inertia '" + name() +
                                   "' has no `object`: set it in the task's config");
  }
  if (!setting.target && config_.posture) return Task::makeGoal(setting, controller);
  std::optional<Eigen::Vector3d> goal;
  if (setting.target) goal = setting.target->head<kGoalSize>();
  return std::make_unique<InertiaGoal>(config_.object, goal, !config_.posture.has_value());
}

JOLT_REGISTER_TASK_KIND(DirectionalInertiaTask::kType, DirectionalInertiaTaskConfig,
                        buildDirectionalInertiaTask);

}  // namespace jolt::control
