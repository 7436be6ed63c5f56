// Null-space torque hierarchy (seed 003 section 2.2.4): task torques tau_1 .. tau_r in strict
// priority (1 highest),
//
//   tau = tau_1 + sum_{i=2..r} N_i tau_i,
//   N_i = I - J_{A,i}^T (J_{A,i} W^+)^T,   J_{A,i} = [J_1; ...; J_{i-1}]  (augmented Jacobian),
//   J W^+ = W^-1 J^T (J W^-1 J^T)^-1       (W-weighted pseudo-inverse),
//
// with W = I (static consistency: J_j N_i = 0 for j < i, so N_i tau_i has no static task force
// F_j = (J_j^T)^+ tau on any task above it) or W = M, the mass matrix (dynamic consistency:
// J_j M^-1 N_i = 0, so N_i tau_i causes no task acceleration above it). Both properties are
// tested against these definitions.
//
// Why the augmented Jacobian: the seed writes the recursion N_i = N_{i-1}(I - J_{i-1}^T
// (J_{i-1} W^+)^T), which projects out only the task right above; N_{i-1} and the new factor do
// not commute, so from three tasks on the third can disturb the second (J_2 M^-1 N_3 != 0; a
// test shows it). Projecting out the stacked Jacobian of every task above is strict at any
// depth and equals the seed's form for two tasks.
//
// A stacked Jacobian that loses rank (J W^-1 J^T's smallest LDLT pivot below
// kProjectionRankTolerance of its largest: dependent tasks, or a singular configuration) cannot
// be projected out safely: N_i is then zero for it and every level below (those tasks get no
// torque; the tasks above are never disturbed), and rankDeficientFrom() says from which level.
// Allocation: the constructor sizes everything; compute() and combine() do not allocate.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

namespace jolt::wholebody {

enum class NullSpaceMetric {
  kStatic,   // W = I
  kDynamic,  // W = M
};

inline constexpr double kProjectionRankTolerance = 1e-10;

class NullSpaceHierarchy {
 public:
  // n joints; task_rows[i] = m_i, the rows of task i's Jacobian (i = 0 is the top task).
  NullSpaceHierarchy(int n, std::vector<int> task_rows, NullSpaceMetric metric);

  int numJoints() const { return n_; }
  int numTasks() const { return static_cast<int>(task_rows_.size()); }
  NullSpaceMetric metric() const { return metric_; }

  // J_i (m_i x n) of task i, every cycle before compute().
  void setJacobian(int task, const Eigen::Ref<const Eigen::MatrixXd>& jacobian);
  // The projectors for the Jacobians set; `mass_matrix` (n x n, symmetric positive definite)
  // is W for kDynamic and ignored for kStatic. Throws std::invalid_argument for a mass matrix
  // of the wrong size or one that is not positive definite (kDynamic).
  void compute(const Eigen::Ref<const Eigen::MatrixXd>& mass_matrix);

  // N_i (n x n) of task i (N_0 = I).
  const Eigen::MatrixXd& projector(int task) const { return projectors_[task]; }
  // The first task whose projector is zero because the tasks above lost rank; numTasks() when
  // none.
  int rankDeficientFrom() const { return rank_deficient_from_; }

  // tau = tau_1 + sum_{i>=2} N_i tau_i for the task torques (one n-vector per task, in priority
  // order).
  void combine(const std::vector<Eigen::VectorXd>& task_torques, Eigen::VectorXd* tau) const;

 private:
  int n_;
  std::vector<int> task_rows_;
  NullSpaceMetric metric_;
  Eigen::MatrixXd stacked_;             // [J_1; ...; J_r] (sum m_i x n)
  Eigen::MatrixXd weighted_transpose_;  // W^-1 J_A^T (n x sum m_i)
  std::vector<Eigen::MatrixXd> gram_;   // J_A W^-1 J_A^T per level (m_A x m_A)
  std::vector<Eigen::LDLT<Eigen::MatrixXd>> gram_factor_;
  std::vector<Eigen::MatrixXd> solved_;  // G^-1 (W^-1 J_A^T)^T per level (m_A x n)
  Eigen::LLT<Eigen::MatrixXd> mass_factor_;
  std::vector<Eigen::MatrixXd> projectors_;
  int rank_deficient_from_;
};

}  // namespace jolt::wholebody
