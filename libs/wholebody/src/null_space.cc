#include "jolt/wholebody/null_space.h"

#include <stdexcept>
#include <string>
#include <utility>

namespace jolt::wholebody {

NullSpaceHierarchy::NullSpaceHierarchy(int n, std::vector<int> task_rows, NullSpaceMetric metric)
    : n_(n), task_rows_(std::move(task_rows)), metric_(metric), mass_factor_(n) {
  if (n <= 0) throw std::invalid_argument("null space: n is " + std::to_string(n));
  int total = 0;
  for (std::size_t i = 0; i < task_rows_.size(); ++i) {
    if (task_rows_[i] <= 0 || task_rows_[i] > n) {
      throw std::invalid_argument("null space: task " + std::to_string(i) + " has " +
                                  std::to_string(task_rows_[i]) + " rows (must be 1.." +
                                  std::to_string(n) + ")");
    }
    total += task_rows_[i];
  }
  stacked_ = Eigen::MatrixXd::Zero(total, n);
  weighted_transpose_ = Eigen::MatrixXd::Zero(n, total);
  const int r = numTasks();
  gram_.resize(r);
  solved_.resize(r);
  gram_factor_.reserve(r);
  projectors_.assign(r, Eigen::MatrixXd::Identity(n, n));
  int above = 0;  // rows of the tasks above task i
  for (int i = 0; i < r; ++i) {
    gram_[i] = Eigen::MatrixXd::Zero(above, above);
    solved_[i] = Eigen::MatrixXd::Zero(above, n);
    gram_factor_.emplace_back(above);
    above += task_rows_[i];
  }
  rank_deficient_from_ = r;
}

void NullSpaceHierarchy::setJacobian(int task, const Eigen::Ref<const Eigen::MatrixXd>& jacobian) {
  if (task < 0 || task >= numTasks()) {
    throw std::out_of_range("null space: no task " + std::to_string(task));
  }
  if (jacobian.rows() != task_rows_[task] || jacobian.cols() != n_) {
    throw std::invalid_argument("null space: task " + std::to_string(task) + "'s Jacobian is " +
                                std::to_string(jacobian.rows()) + " x " +
                                std::to_string(jacobian.cols()) + ", expected " +
                                std::to_string(task_rows_[task]) + " x " + std::to_string(n_));
  }
  int offset = 0;
  for (int i = 0; i < task; ++i) offset += task_rows_[i];
  stacked_.middleRows(offset, task_rows_[task]) = jacobian;
}

void NullSpaceHierarchy::compute(const Eigen::Ref<const Eigen::MatrixXd>& mass_matrix) {
  weighted_transpose_ = stacked_.transpose();
  if (metric_ == NullSpaceMetric::kDynamic) {
    if (mass_matrix.rows() != n_ || mass_matrix.cols() != n_) {
      throw std::invalid_argument("null space: the mass matrix is " +
                                  std::to_string(mass_matrix.rows()) + " x " +
                                  std::to_string(mass_matrix.cols()) + ", expected " +
                                  std::to_string(n_) + " x " + std::to_string(n_));
    }
    mass_factor_.compute(mass_matrix);
    if (mass_factor_.info() != Eigen::Success) {
      throw std::invalid_argument("null space: the mass matrix is not positive definite");
    }
    mass_factor_.solveInPlace(weighted_transpose_);  // W^-1 J^T
  }
  rank_deficient_from_ = numTasks();
  for (int i = 1; i < numTasks(); ++i) {
    const int above = static_cast<int>(gram_[i].rows());
    Eigen::MatrixXd& projector = projectors_[i];
    if (rank_deficient_from_ < i) {
      projector.setZero();
      continue;
    }
    gram_[i].noalias() = stacked_.topRows(above) * weighted_transpose_.leftCols(above);
    gram_factor_[i].compute(gram_[i]);
    // The diagonal expression itself: binding it to a const VectorXd& copied it to the heap.
    const auto pivots = gram_factor_[i].vectorD();
    if (!(pivots.minCoeff() > kProjectionRankTolerance * pivots.maxCoeff())) {
      rank_deficient_from_ = i;
      projector.setZero();
      continue;
    }
    // N_i = I - J_A^T G^-1 (W^-1 J_A^T)^T.
    solved_[i] = weighted_transpose_.leftCols(above).transpose();
    gram_factor_[i].solveInPlace(solved_[i]);
    projector.setIdentity();
    projector.noalias() -= stacked_.topRows(above).transpose() * solved_[i];
  }
}

void NullSpaceHierarchy::combine(const std::vector<Eigen::VectorXd>& task_torques,
                                 Eigen::VectorXd* tau) const {
  if (static_cast<int>(task_torques.size()) != numTasks()) {
    throw std::invalid_argument("null space: " + std::to_string(task_torques.size()) +
                                " task torques for " + std::to_string(numTasks()) + " tasks");
  }
  tau->setZero(n_);
  for (int i = 0; i < numTasks(); ++i) {
    if (task_torques[i].size() != n_) {
      throw std::invalid_argument("null space: task " + std::to_string(i) + "'s torque has " +
                                  std::to_string(task_torques[i].size()) + " entries, expected " +
                                  std::to_string(n_));
    }
    tau->noalias() += projectors_[i] * task_torques[i];
  }
}

}  // namespace jolt::wholebody
