#include "jolt/control/kinds/inertia_stein_task.h"

#include <stdexcept>

#include "jolt/control/kind.h"
#include "jolt/control/validation.h"

namespace jolt::control {
namespace {

constexpr int kDiagonal = 3, kFull = 9;

Eigen::Matrix3d targetMatrix(const std::vector<double>& values) {
  Eigen::Matrix3d target = Eigen::Matrix3d::Zero();
  if (values.size() == kDiagonal) {
    target.diagonal() = Eigen::Vector3d(values[0], values[1], values[2]);
  } else if (values.size() == kFull) {
    target = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(values.data());
  } else {
    throw FieldError("target", "inertia_stein target needs 3 (diagonal) or 9 (row-major) values");
  }
  return target;
}

}  // namespace

InertiaSteinTask::InertiaSteinTask(std::string name, const model::Model& model, int frame,
                                   const InertiaSteinTaskConfig& config)
    : Task(std::move(name), model.nv(), model.nv()),
      frame_(frame),
      config_(config),
      shaping_(model, frame, config.offset),
      direction_(config.direction.normalized()),
      gradient_(model.nv()),
      reference_(Eigen::VectorXd::Zero(model.nv())) {
  setTarget(targetMatrix(config.target));
  jacobian_.setIdentity();
  bias_.setZero();
  setErrorLabels({this->name() + ".stein", this->name() + ".lambda_h_kg"});
}

void InertiaSteinTask::setTarget(const Eigen::Matrix3d& target) {
  if (!target.isApprox(target.transpose(), 1e-12)) {
    throw FieldError("target", "inertia_stein target is not symmetric");
  }
  try {
    hitting::steinDivergence(target, target);  // throws unless positive definite
  } catch (const std::invalid_argument&) {
    throw FieldError("target", "inertia_stein target is not positive definite");
  }
  target_ = target;
}

void InertiaSteinTask::setDirection(const Eigen::Vector3d& direction) {
  requireFiniteVector(direction, 3, "direction");
  if (!(direction.norm() > 0.0)) throw std::invalid_argument("task '" + name() + "': zero h");
  direction_ = direction.normalized();
}

void InertiaSteinTask::update(const ControlContext& context) {
  shaping_.update(*context.data);
  const double divergence = shaping_.steinGradient(target_, gradient_);
  // Eq. (31) completed to a square: qd* = -(k1 / (2 k2)) grad g.
  reference_.noalias() = (-config_.k1 / (2.0 * config_.k2)) * gradient_;
  const double peak = reference_.cwiseAbs().maxCoeff();
  if (peak > config_.max_joint_speed) reference_ *= config_.max_joint_speed / peak;
  desired_.noalias() = config_.damping * (reference_ - context.qd());
  error_values_[0] = divergence;
  error_values_[1] = shaping_.directionalInertia(direction_);
}

namespace {

std::unique_ptr<Task> buildInertiaSteinTask(const InertiaSteinTaskConfig& config,
                                            const KindBuildContext& context) {
  auto task = std::make_unique<InertiaSteinTask>(
      context.name, *context.model, frameIdOrThrow(*context.model, config.frame), config);
  task->setWeights(config.weight ? *config.weight
                                 : Eigen::VectorXd::Zero(context.model->nv()).eval());
  return task;
}

}  // namespace

JOLT_REGISTER_TASK_KIND(InertiaSteinTask::kType, InertiaSteinTaskConfig, buildInertiaSteinTask);

}  // namespace jolt::control
