#include "jolt/control/kinds/hitting_ds_task.h"

#include <algorithm>
#include <stdexcept>

#include "jolt/control/kind.h"
#include "jolt/control/validation.h"

namespace jolt::control {

HittingDsTask::HittingDsTask(std::string name, const model::Model& model, int frame,
                             const HittingDsTaskConfig& config)
    : Task(std::move(name), 3, model.nv()),
      frame_(frame),
      config_(config),
      object_(config.object),
      shaping_(model, frame, config.offset) {
  ds_.gain = -config.gain * Eigen::Matrix3d::Identity();
  ds_.sigma = config.sigma;
  ds_.constant_speed = config.constant_speed;
  setErrorLabels({this->name() + ".line_distance_m", this->name() + ".lambda_h_kg",
                  this->name() + ".speed_mps", this->name() + ".contact_speed_mps"});
}

void HittingDsTask::setLine(const Eigen::Vector3d& object_centre, const Eigen::Vector3d& goal) {
  line_ = hitting::hittingLine(object_centre, goal, config_.height);
  has_line_ = true;
}

void HittingDsTask::update(const ControlContext& context) {
  shaping_.update(*context.data);
  jacobian_ = shaping_.jacobian();
  // Bias of the point p = o + arm: a_p(qdd = 0) = a_o + alpha x arm + w x (w x arm).
  const model::Vector6d jdot_qd = model::frameJdotQd(*context.model, *context.data, frame_);
  const Eigen::Vector3d omega = shaping_.frameJacobian().bottomRows<3>() * context.qd();
  const Eigen::Vector3d& arm = shaping_.arm();
  bias_ = jdot_qd.head<3>() + jdot_qd.tail<3>().cross(arm) + omega.cross(omega.cross(arm));
  const Eigen::Vector3d v = jacobian_ * context.qd();
  const Eigen::Vector3d& x = shaping_.point();
  if (!has_line_) {
    lambda_h_ = 0.0;
    ds_.speed = 0.0;
    desired_ = -config_.damping * v;
    std::fill(error_values_.begin(), error_values_.end(), 0.0);
    return;
  }
  lambda_h_ = shaping_.directionalInertia(line_.direction);
  // Seed 000 §6 / hitting_sim's pre-impact DS: the box must leave at sqrt(2 mu g d).
  const double launch = hitting::launchSpeed(line_.goal_distance, config_.friction);
  ds_.speed = std::min(
      config_.max_speed,
      hitting::preImpactSpeed(launch, lambda_h_, config_.object_mass, config_.restitution));
  const Eigen::Vector3d f = hitting::hittingVelocity(line_, ds_, x);
  desired_ = hitting::hittingVelocityJacobian(line_, ds_, x) * v + config_.damping * (f - v);
  error_values_[0] = line_.distance(x);
  error_values_[1] = lambda_h_;
  error_values_[2] = ds_.speed;
  error_values_[3] = line_.direction.dot(v);
}

void HittingDsTask::hold(const model::Model&, const model::Data&, const Eigen::VectorXd&) {
  clearLine();
}

namespace {

constexpr int kGoalSize = 3;

// A phase's hitting goal: the world goal of the object; the line is latched from the object's
// pose when the phase begins.
class HittingGoal final : public TaskGoal {
 public:
  HittingGoal(std::string object, const Eigen::Vector3d& goal)
      : object_(std::move(object)), goal_(goal) {}
  std::vector<std::string> objects() const override { return {object_}; }
  void start(const GoalContext& context, Task& task) override {
    auto& hitting_task = static_cast<HittingDsTask&>(task);
    hitting_task.setLine(context.object_pose(object_).translation(), goal_);
  }

 private:
  std::string object_;
  Eigen::Vector3d goal_;
};

std::unique_ptr<Task> buildHittingDsTask(const HittingDsTaskConfig& config,
                                         const KindBuildContext& context) {
  auto task = std::make_unique<HittingDsTask>(context.name, *context.model,
                                              frameIdOrThrow(*context.model, config.frame), config);
  task->setWeights(config.weight);
  return task;
}

}  // namespace

std::unique_ptr<TaskGoal> HittingDsTask::makeGoal(const PhaseTaskSetting& setting,
                                                  const QpController& controller) const {
  if (setting.ik || !setting.relative_to.empty()) {
    throw FieldError(setting.ik ? "ik" : "relative_to",
                     "hitting_ds takes a goal target [gx, gy, gz] (world) only");
  }
  if (!setting.target) return Task::makeGoal(setting, controller);  // a weight alone
  if (setting.target->size() != kGoalSize) {
    throw FieldError("target", "hitting_ds target needs the goal [gx, gy, gz]");
  }
  if (object_.empty()) {
    throw FieldError("target", "hitting_ds '" + name() +
                                   "' has no `object` to hit: set it in the task's config");
  }
  return std::make_unique<HittingGoal>(object_, setting.target->head<kGoalSize>());
}

JOLT_REGISTER_TASK_KIND(HittingDsTask::kType, HittingDsTaskConfig, buildHittingDsTask);

}  // namespace jolt::control
