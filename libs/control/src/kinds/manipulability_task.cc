#include "jolt/control/kinds/manipulability_task.h"

#include <cmath>
#include <stdexcept>

#include "jolt/control/kind.h"

namespace jolt::control {

namespace {

constexpr int kPositionRows = 3;
constexpr int kPoseRows = 6;

}  // namespace

ManipulabilityTask::ManipulabilityTask(std::string name, const model::Model& model, int frame,
                                       int rows, std::vector<bool> columns)
    : Task(std::move(name), 1, model.nv()),
      frame_(frame),
      rows_(rows),
      column_mask_(Eigen::VectorXd::Ones(model.nv())),
      full_jacobian_(6, model.nv()),
      selected_(rows, model.nv()),
      k_(rows, model.nv()),
      gram_(rows, rows),
      factor_(rows),
      gradient_(Eigen::VectorXd::Zero(model.nv())) {
  if (frame < 0 || frame >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("task '" + this->name() +
                                "': frame index out of range: " + std::to_string(frame));
  }
  if (rows != kPositionRows && rows != kPoseRows) {
    throw std::invalid_argument("task '" + this->name() + "': rows must be 3 or 6, got " +
                                std::to_string(rows));
  }
  if (!columns.empty()) {
    if (static_cast<int>(columns.size()) != model.nv()) {
      throw std::invalid_argument("task '" + this->name() + "': column mask needs " +
                                  std::to_string(model.nv()) + " entries");
    }
    for (int j = 0; j < model.nv(); ++j) column_mask_[j] = columns[j] ? 1.0 : 0.0;
  }
  // The frame's chain, root first. The derivative formula orders ancestors by index.
  for (int j = model.frames()[frame].body; j >= 0; j = model.parent(j)) {
    if (model.parent(j) >= j) {
      throw std::invalid_argument("task '" + this->name() +
                                  "': the model is not topologically ordered");
    }
    chain_.insert(chain_.begin(), j);
  }
  setErrorLabels({this->name() + ".manipulability"});
}

void ManipulabilityTask::setGains(double gain, double damping) {
  if (!(gain >= 0.0) || !(damping >= 0.0) || !std::isfinite(gain) || !std::isfinite(damping)) {
    throw std::invalid_argument("task '" + name() + "': gains must be finite and >= 0");
  }
  gain_ = gain;
  damping_ = damping;
}

double ManipulabilityTask::evaluate(const model::Model& model, const model::Data& data,
                                    Eigen::Ref<Eigen::VectorXd> gradient) {
  gradient.setZero();
  model::frameJacobian(model, data, frame_, full_jacobian_);
  selected_.noalias() = full_jacobian_.topRows(rows_) * column_mask_.asDiagonal();
  gram_.noalias() = selected_ * selected_.transpose();
  factor_.compute(gram_);
  if (factor_.info() != Eigen::Success) return 0.0;
  // det A = prod(diag L)^2, so w = prod(diag L).
  const double w = factor_.matrixLLT().diagonal().prod();
  if (!(w >= kMinManipulability)) return w;
  k_ = selected_;
  factor_.solveInPlace(k_);
  for (const int i : chain_) {
    const Eigen::Vector3d axis_i = full_jacobian_.col(i).tail<3>();
    double sum = 0.0;
    for (const int j : chain_) {
      if (column_mask_[j] == 0.0) continue;
      // dJ_j / dq_i = [linear; angular]
      const auto column_j = full_jacobian_.col(j);
      if (i <= j) {
        sum += k_.col(j).head<3>().dot(axis_i.cross(column_j.head<3>()));
        if (rows_ == kPoseRows) sum += k_.col(j).tail<3>().dot(axis_i.cross(column_j.tail<3>()));
      } else {  // the angular half is 0
        const Eigen::Vector3d axis_j = column_j.tail<3>();
        sum += k_.col(j).head<3>().dot(axis_j.cross(full_jacobian_.col(i).head<3>()));
      }
    }
    gradient[i] = w * sum;
  }
  return w;
}

void ManipulabilityTask::update(const ControlContext& context) {
  const double w = evaluate(*context.model, *context.data, gradient_);
  bias_.setZero();  // qd^T Hess(w) qd neglected (header)
  if (!(w >= kMinManipulability)) {
    jacobian_.setZero();
    desired_.setZero();
  } else {
    jacobian_.row(0) = gradient_.transpose();
    desired_[0] = gain_ * gradient_.squaredNorm() - damping_ * gradient_.dot(context.data->qd);
  }
  error_values_[0] = w;
}

namespace {

std::unique_ptr<Task> buildManipulabilityTask(const ManipulabilityTaskConfig& config,
                                              const KindBuildContext& context) {
  const model::Model& model = *context.model;
  std::vector<bool> columns;
  if (!config.joints.empty()) {
    columns.assign(model.nv(), false);
    for (const std::string& joint : config.joints) {
      try {
        columns[model.jointId(joint)] = true;
      } catch (const std::out_of_range& error) {
        throw FieldError("joints", std::string("unknown joint: ") + error.what());
      }
    }
  }
  auto task = std::make_unique<ManipulabilityTask>(
      context.name, model, frameIdOrThrow(model, config.frame, "frame"),
      config.rows == "pose" ? kPoseRows : kPositionRows, std::move(columns));
  task->setGains(config.gain, config.damping);
  task->setWeight(config.weight);
  return task;
}

}  // namespace

JOLT_REGISTER_TASK_KIND(ManipulabilityTask::kType, ManipulabilityTaskConfig,
                        buildManipulabilityTask);

}  // namespace jolt::control
