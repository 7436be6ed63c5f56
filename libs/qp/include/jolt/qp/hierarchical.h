// Strict-priority (lexicographic) least-squares hierarchy on top of the dense solver: the
// hierarchical QP of seed 003 section 2.2.1 (refs [27, 32]; Kanoun et al., Escande et al.).
//
// Level k = 0 .. r-1 (0 = highest priority) holds equality-task rows A_k x ~ b_k (m_k rows) and
// inequality-task rows l_k <= C_k x <= u_k (p_k rows). The bounds x_lower <= x <= x_upper are hard
// at every level. Level k solves, over x (n) and one slack w_k (p_k) per inequality-task row,
//
//   minimise    1/2 |A_k x - b_k|^2 + 1/2 |w_k|^2 + 1/2 damping_k |x|^2
//   subject to  A_j x = t_j*                                 for every j < k
//               l_j + min(w_j*, 0) <= C_j x <= u_j + max(w_j*, 0)   for every j < k
//               l_k <= C_k x - w_k <= u_k
//               x_lower <= x <= x_upper
//
// where t_j* = A_j x_j* and w_j* are level j's achieved task values and slacks. The equalities
// hold each level above at its optimum, so a lower level can only move x inside the set of
// optima of the levels above: adding or changing a lower level never changes what a higher
// level achieves (tested to 1e-9). An inequality row that level j could not satisfy keeps the
// violation w_j* it ended with, and no more; one it satisfied (w_j* = 0) stays satisfied.
// w_k is the violation of level k's inequality rows: 0 where C_k x is within [l_k, u_k], else
// the distance outside (positive above u_k, negative below l_k).
//
// damping_k > 0 makes each level strictly convex (the dense solver needs H positive definite)
// and is the damped-least-squares regularisation of the level at singular configurations; it
// biases level k's own optimum by O(damping_k), never a level above it.
//
// Rows of A_j that depend on rows above them (a task that repeats or conflicts with a higher
// one) are consistent by construction (t_j* was achieved) and the solver skips them.
//
// Each level is one qp::Solver solve, warm-started from the same level's active set of the
// previous call (the rows are in the same order every call, so it stays meaningful).
// Shortcut: a level without equality rows whose inequality rows the solution of the levels above
// already meets (x = 0, with the bounds holding at 0, at level 0) keeps that solution without a
// solve: it minimises damping |x|^2 over the optima of the levels above, hence level k's
// objective with w = 0. Exact at level 0 and below levels without inequality rows; below a level
// with violated inequality rows, to within the O(damping) bias of that level. Joint limits on
// top of an IK usually take this path.
// Allocation: the constructor sizes everything; solve() does not touch the heap unless it fails
// (the failure message).
#ifndef JOLT_QP_HIERARCHICAL_H_
#define JOLT_QP_HIERARCHICAL_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "jolt/qp/problem.h"
#include "jolt/qp/solver.h"

namespace jolt::qp {

// Default damping_k: small enough to leave a well-conditioned task untouched (relative bias
// ~1e-8 for unit-scale rows). The dense solver rejects H when a Cholesky pivot falls below
// 1e-14 of its diagonal entry, so damping_k must exceed ~1e-14 |A_k|^2 (rows scaled up to ~1e3
// with this default).
inline constexpr double kDefaultLevelDamping = 1e-8;

struct LevelShape {
  int num_equality_rows = 0;    // m_k
  int num_inequality_rows = 0;  // p_k
};

// One priority level, filled by the caller every cycle (sizes fixed at construction).
struct Level {
  Level() = default;
  Level(int n, const LevelShape& shape);

  std::string name;   // names the level in failure messages ("" prints its index)
  Eigen::MatrixXd A;  // m_k x n
  Eigen::VectorXd b;  // m_k
  Eigen::MatrixXd C;  // p_k x n
  Eigen::VectorXd l;  // p_k, -inf allowed
  Eigen::VectorXd u;  // p_k, +inf allowed
  double damping = kDefaultLevelDamping;  // > 0
};

struct HierarchicalProblem {
  HierarchicalProblem() = default;
  // Sizes every level (zeros, l = -inf, u = +inf) and the bounds (+-inf; empty when
  // !with_bounds).
  HierarchicalProblem(int n, const std::vector<LevelShape>& shapes, bool with_bounds = true);

  std::vector<Level> levels;
  Eigen::VectorXd x_lower;  // n, or empty for no bounds
  Eigen::VectorXd x_upper;
};

struct LevelResult {
  Status status = Status::kInvalidInput;
  int iterations = 0;             // of the level's QP solve
  Eigen::VectorXd achieved;       // t_k* = A_k x_k* (m_k)
  Eigen::VectorXd slack;          // w_k* (p_k): violation of the inequality rows
  double equality_error = 0.0;    // |A_k x_k* - b_k|
  double inequality_error = 0.0;  // |w_k*|
};

struct HierarchicalResult {
  // kOptimal when every level is; otherwise the first failing level's status, and x is the
  // solution of the last level that succeeded (every level above the failure still holds), or
  // zero when level 0 failed.
  Status status = Status::kInvalidInput;
  int failed_level = -1;  // -1 when every level is optimal
  std::string message;    // empty on success; names the level and the solver's reason
  Eigen::VectorXd x;      // n
  std::vector<LevelResult> levels;
};

class HierarchicalSolver {
 public:
  HierarchicalSolver() = default;
  // Preallocates the problems and solvers of every level (n variables, levels shaped `shapes`).
  HierarchicalSolver(int n, const std::vector<LevelShape>& shapes);

  int numVariables() const { return n_; }
  int numLevels() const { return static_cast<int>(shapes_.size()); }

  // Solves the levels in priority order; each level warm-starts from its previous active set.
  // A problem whose sizes differ from the construction's is kInvalidInput (message names the
  // level and the member). The returned reference stays valid until the next solve().
  const HierarchicalResult& solve(const HierarchicalProblem& problem,
                                  const Options& options = Options());
  // Forgets the active sets: the next solve() is cold at every level.
  void resetWarmStart();

  const HierarchicalResult& result() const { return result_; }

 private:
  bool validate(const HierarchicalProblem& problem);
  // Builds level k's QP from the problem and the results of the levels above.
  void buildLevel(const HierarchicalProblem& problem, int k);
  void recordLevel(const HierarchicalProblem& problem, int k, const Result& qp);
  // The shortcut above: true (and level k recorded) when it applies.
  bool satisfiedAlready(const HierarchicalProblem& problem, int k);
  void failAt(int k, Status status, const std::string& reason);

  int n_ = 0;
  std::vector<LevelShape> shapes_;
  std::vector<Problem> qps_;  // level k's QP: variables [x; w_k]
  std::vector<Solver> solvers_;
  std::vector<std::vector<ActiveConstraint>> warm_;
  std::vector<char> has_warm_;
  HierarchicalResult result_;
};

}  // namespace jolt::qp

#endif  // JOLT_QP_HIERARCHICAL_H_
