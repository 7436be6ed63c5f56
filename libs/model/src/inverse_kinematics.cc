#include "jolt/model/inverse_kinematics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "jolt/model/algorithms.h"

namespace jolt::model {
namespace {

void requireFinite(const Eigen::Ref<const Eigen::VectorXd>& v, int size, const char* what) {
  if (v.size() != size) {
    throw std::invalid_argument(std::string(what) + ": expected size " + std::to_string(size) +
                                ", got " + std::to_string(v.size()));
  }
  if (!v.allFinite()) throw std::invalid_argument(std::string(what) + " is not finite");
}

// World-frame rotation vector of R_target R^T (angle in [0, pi]).
Eigen::Vector3d rotationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  const Eigen::AngleAxisd error(target * current.transpose());
  return error.angle() * error.axis();
}

}  // namespace

InverseKinematicsResult inverseKinematics(const Model& model, int frame,
                                          const Eigen::Isometry3d& target,
                                          const Eigen::Ref<const Eigen::VectorXd>& q_start,
                                          const Eigen::Ref<const Eigen::VectorXd>& q_preferred,
                                          const InverseKinematicsOptions& options) {
  const int nv = model.nv();
  if (frame < 0 || frame >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("inverse kinematics: frame index out of range: " +
                                std::to_string(frame));
  }
  requireFinite(q_start, nv, "inverse kinematics q_start");
  requireFinite(q_preferred, nv, "inverse kinematics q_preferred");
  if (!target.matrix().allFinite()) {
    throw std::invalid_argument("inverse kinematics: target pose is not finite");
  }
  const Eigen::VectorXd lower =
      (model.lowerPositionLimits().array() + options.limit_margin).matrix();
  const Eigen::VectorXd upper =
      (model.upperPositionLimits().array() - options.limit_margin).matrix();

  InverseKinematicsResult result;
  result.q = q_start.cwiseMax(lower).cwiseMin(upper);
  Data data(model);
  Matrix6Xd jacobian(6, nv);
  Eigen::Matrix<double, 6, 1> error;
  const double lambda2 = options.damping * options.damping;
  for (result.iterations = 0;; ++result.iterations) {
    forwardKinematics(model, data, result.q);
    const Eigen::Isometry3d pose = framePose(model, data, frame);
    error.head<3>() = target.translation() - pose.translation();
    error.tail<3>() = rotationError(target.linear(), pose.linear());
    result.position_error = error.head<3>().norm();
    result.orientation_error = error.tail<3>().norm();
    result.converged = result.position_error < options.position_tolerance &&
                       result.orientation_error < options.orientation_tolerance;
    if (result.converged || result.iterations >= options.max_iterations) break;
    frameJacobian(model, data, frame, jacobian);
    // dq = J^T (J J^T + lambda^2 I)^-1 e + (I - J^+ J) k (q_preferred - q), with the damped
    // pseudo-inverse J^+ = J^T (J J^T + lambda^2 I)^-1.
    const Eigen::Matrix<double, 6, 6> JJt =
        jacobian * jacobian.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> factor(JJt);
    Eigen::VectorXd task_step = jacobian.transpose() * factor.solve(error);
    // Far from the goal the linearisation is poor: at most 0.2 rad per iteration.
    const double step_norm = task_step.lpNorm<Eigen::Infinity>();
    if (step_norm > 0.2) task_step *= 0.2 / step_norm;
    const Eigen::VectorXd pull = options.posture_gain * (q_preferred - result.q);
    const Eigen::VectorXd null_step = pull - jacobian.transpose() * factor.solve(jacobian * pull);
    result.q = (result.q + task_step + null_step).cwiseMax(lower).cwiseMin(upper);
  }
  return result;
}

}  // namespace jolt::model
