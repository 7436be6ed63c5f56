#include "jolt/control/tasks.h"

#include <cmath>
#include <stdexcept>

#include "jolt/control/joint_hold.h"

namespace jolt::control {

Eigen::Vector3d orientationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  const Eigen::AngleAxisd error(target * current.transpose());
  return error.angle() * error.axis();
}

// ---------------------------------------------------------------------------------------------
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
  if (reference.orientation.norm() < 1e-9) {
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
  error_values_[1] = error.tail<3>().norm() * 180.0 / M_PI;
}

// ---------------------------------------------------------------------------------------------
EndEffectorVelocityTask::EndEffectorVelocityTask(std::string name, const model::Model& model,
                                                 int frame)
    : Task(std::move(name), 3, model.nv()), frame_(frame), full_jacobian_(6, model.nv()) {
  if (frame < 0 || frame >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("task '" + this->name() +
                                "': frame index out of range: " + std::to_string(frame));
  }
  setErrorLabels({this->name() + ".velocity_mps"});
}

void EndEffectorVelocityTask::setReference(const Eigen::Vector3d& velocity,
                                           const Eigen::Vector3d& acceleration) {
  requireFiniteVector(velocity, 3, "velocity reference");
  requireFiniteVector(acceleration, 3, "velocity reference acceleration");
  velocity_ = velocity;
  acceleration_ = acceleration;
}

void EndEffectorVelocityTask::setTaskAxes(const Eigen::Matrix3d& world_from_task) {
  requireRotation(world_from_task, "task '" + name() + "' axes");
  task_axes_ = world_from_task;
}

void EndEffectorVelocityTask::update(const ControlContext& context) {
  model::frameJacobian(*context.model, *context.data, frame_, full_jacobian_);
  const Eigen::Matrix3d task_from_world = task_axes_.transpose();
  jacobian_.noalias() = task_from_world * full_jacobian_.topRows<3>();
  bias_ = task_from_world * model::frameJdotQd(*context.model, *context.data, frame_).head<3>();
  const Eigen::Vector3d error = velocity_ - full_jacobian_.topRows<3>() * context.qd();
  desired_ = task_from_world * acceleration_ + damping_.cwiseProduct(task_from_world * error);
  error_values_[0] = error.norm();
}

// ---------------------------------------------------------------------------------------------
PostureTask::PostureTask(std::string name, const model::Model& model)
    : Task(std::move(name), model.nv(), model.nv()),
      stiffness_(Eigen::VectorXd::Constant(model.nv(), 10.0)),
      damping_(Eigen::VectorXd::Constant(model.nv(), 2.0 * std::sqrt(10.0))),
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

// ---------------------------------------------------------------------------------------------
JointRegularisationTask::JointRegularisationTask(std::string name, const model::Model& model,
                                                 double damping)
    : Task(std::move(name), model.nv(), model.nv()), damping_(damping) {
  if (!std::isfinite(damping) || damping < 0.0) {
    throw std::invalid_argument("joint regularisation damping must be >= 0, got " +
                                std::to_string(damping));
  }
  jacobian_.setIdentity();
  setErrorLabels({});
}

void JointRegularisationTask::update(const ControlContext& context) {
  desired_ = -damping_ * context.qd();
}

// ---------------------------------------------------------------------------------------------
ContactForceTask::ContactForceTask(std::string name, const model::Model& model, std::string contact)
    : Task(std::move(name), 3, model.nv()), contact_(std::move(contact)) {
  setErrorLabels({});
}

void ContactForceTask::update(const ControlContext& context) {
  force_jacobian_.setZero(3, context.numLambda());
  desired_.setZero();
  for (const EstablishedContact& contact : context.contacts) {
    if (contact.point->name != contact_) continue;
    force_jacobian_.middleCols<kGeneratorsPerContact>(contact.lambda_offset) = contact.generators;
    desired_ = target_;
  }
}

}  // namespace jolt::control
