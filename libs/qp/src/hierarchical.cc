#include "jolt/qp/hierarchical.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace jolt::qp {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

int sumEqualityRowsAbove(const std::vector<LevelShape>& shapes, int k) {
  int rows = 0;
  for (int j = 0; j < k; ++j) rows += shapes[j].num_equality_rows;
  return rows;
}

int sumInequalityRowsAbove(const std::vector<LevelShape>& shapes, int k) {
  int rows = 0;
  for (int j = 0; j < k; ++j) rows += shapes[j].num_inequality_rows;
  return rows;
}

std::string levelLabel(const Level& level, int k) {
  return level.name.empty() ? "level " + std::to_string(k)
                            : "level " + std::to_string(k) + " '" + level.name + "'";
}

std::string sizeMismatch(const char* member, Eigen::Index rows, Eigen::Index cols,
                         Eigen::Index expected_rows, Eigen::Index expected_cols) {
  return std::string(member) + " is " + std::to_string(rows) + " x " + std::to_string(cols) +
         ", expected " + std::to_string(expected_rows) + " x " + std::to_string(expected_cols);
}

}  // namespace

Level::Level(int n, const LevelShape& shape)
    : A(Eigen::MatrixXd::Zero(shape.num_equality_rows, n)),
      b(Eigen::VectorXd::Zero(shape.num_equality_rows)),
      C(Eigen::MatrixXd::Zero(shape.num_inequality_rows, n)),
      l(Eigen::VectorXd::Constant(shape.num_inequality_rows, -kInfinity)),
      u(Eigen::VectorXd::Constant(shape.num_inequality_rows, kInfinity)) {}

HierarchicalProblem::HierarchicalProblem(int n, const std::vector<LevelShape>& shapes,
                                         bool with_bounds) {
  levels.reserve(shapes.size());
  for (const LevelShape& shape : shapes) levels.emplace_back(n, shape);
  if (with_bounds) {
    x_lower = Eigen::VectorXd::Constant(n, -kInfinity);
    x_upper = Eigen::VectorXd::Constant(n, kInfinity);
  }
}

HierarchicalSolver::HierarchicalSolver(int n, const std::vector<LevelShape>& shapes)
    : n_(n), shapes_(shapes) {
  const int r = numLevels();
  qps_.resize(r);
  solvers_.resize(r);
  warm_.resize(r);
  has_warm_.assign(r, 0);
  result_.levels.resize(r);
  result_.x = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < r; ++k) {
    const int p = shapes[k].num_inequality_rows;
    const int n_eq = sumEqualityRowsAbove(shapes, k);
    const int n_ineq = sumInequalityRowsAbove(shapes, k) + p;
    qps_[k].resize(n + p, n_eq, n_ineq, /*with_bounds=*/true);
    solvers_[k].resize(n + p, n_eq, n_ineq);
    // An active set never holds more rows than the problem has.
    warm_[k].reserve(n_eq + n_ineq + n + p);
    result_.levels[k].achieved = Eigen::VectorXd::Zero(shapes[k].num_equality_rows);
    result_.levels[k].slack = Eigen::VectorXd::Zero(p);
  }
}

void HierarchicalSolver::resetWarmStart() { std::fill(has_warm_.begin(), has_warm_.end(), 0); }

void HierarchicalSolver::failAt(int k, Status status, const std::string& reason) {
  result_.status = status;
  result_.failed_level = k;
  result_.message = "hqp: " + reason;
}

bool HierarchicalSolver::validate(const HierarchicalProblem& problem) {
  if (problem.levels.size() != shapes_.size()) {
    failAt(0, Status::kInvalidInput,
           "the problem has " + std::to_string(problem.levels.size()) +
               " levels, the solver was built for " + std::to_string(shapes_.size()));
    return false;
  }
  const bool bounds = problem.x_lower.size() != 0 || problem.x_upper.size() != 0;
  if (bounds && (problem.x_lower.size() != n_ || problem.x_upper.size() != n_)) {
    failAt(0, Status::kInvalidInput,
           "x_lower / x_upper have sizes " + std::to_string(problem.x_lower.size()) + " / " +
               std::to_string(problem.x_upper.size()) + ", expected " + std::to_string(n_) +
               " (or both empty)");
    return false;
  }
  for (int k = 0; k < numLevels(); ++k) {
    const Level& level = problem.levels[k];
    const int m = shapes_[k].num_equality_rows;
    const int p = shapes_[k].num_inequality_rows;
    std::string error;
    if (level.A.rows() != m || level.A.cols() != n_) {
      error = sizeMismatch("A", level.A.rows(), level.A.cols(), m, n_);
    } else if (level.b.size() != m) {
      error = sizeMismatch("b", level.b.size(), 1, m, 1);
    } else if (level.C.rows() != p || level.C.cols() != n_) {
      error = sizeMismatch("C", level.C.rows(), level.C.cols(), p, n_);
    } else if (level.l.size() != p || level.u.size() != p) {
      error = sizeMismatch("l / u", level.l.size(), level.u.size(), p, p);
    } else if (!(level.damping > 0.0) || !std::isfinite(level.damping)) {
      error = "damping is " + std::to_string(level.damping) + " (must be finite and > 0)";
    }
    if (!error.empty()) {
      failAt(k, Status::kInvalidInput, levelLabel(level, k) + ": " + error);
      return false;
    }
  }
  return true;
}

void HierarchicalSolver::buildLevel(const HierarchicalProblem& problem, int k) {
  const Level& level = problem.levels[k];
  const int p = shapes_[k].num_inequality_rows;
  Problem& qp = qps_[k];
  // Cost: 1/2 |A x - b|^2 + 1/2 |w|^2 + 1/2 damping |x|^2.
  qp.H.setZero();
  qp.H.topLeftCorner(n_, n_).noalias() = level.A.transpose() * level.A;
  qp.H.topLeftCorner(n_, n_).diagonal().array() += level.damping;
  qp.H.bottomRightCorner(p, p).diagonal().setOnes();
  qp.g.head(n_).noalias() = -level.A.transpose() * level.b;
  qp.g.tail(p).setZero();
  // The levels above, held at their optimum.
  int eq_row = 0;
  int ineq_row = 0;
  for (int j = 0; j < k; ++j) {
    const Level& above = problem.levels[j];
    const LevelResult& achieved = result_.levels[j];
    const int m_j = shapes_[j].num_equality_rows;
    const int p_j = shapes_[j].num_inequality_rows;
    qp.A_eq.block(eq_row, 0, m_j, n_) = above.A;
    qp.A_eq.block(eq_row, n_, m_j, p).setZero();
    qp.b_eq.segment(eq_row, m_j) = achieved.achieved;
    eq_row += m_j;
    qp.C.block(ineq_row, 0, p_j, n_) = above.C;
    qp.C.block(ineq_row, n_, p_j, p).setZero();
    qp.l.segment(ineq_row, p_j) = above.l + achieved.slack.cwiseMin(0.0);
    qp.u.segment(ineq_row, p_j) = above.u + achieved.slack.cwiseMax(0.0);
    ineq_row += p_j;
  }
  // This level's inequality rows: l <= C x - w <= u.
  qp.C.block(ineq_row, 0, p, n_) = level.C;
  qp.C.block(ineq_row, n_, p, p) = -Eigen::MatrixXd::Identity(p, p);
  qp.l.segment(ineq_row, p) = level.l;
  qp.u.segment(ineq_row, p) = level.u;
  // Bounds on x; the slacks are free.
  if (problem.x_lower.size() == n_) {
    qp.x_lower.head(n_) = problem.x_lower;
    qp.x_upper.head(n_) = problem.x_upper;
  } else {
    qp.x_lower.head(n_).setConstant(-kInfinity);
    qp.x_upper.head(n_).setConstant(kInfinity);
  }
  qp.x_lower.tail(p).setConstant(-kInfinity);
  qp.x_upper.tail(p).setConstant(kInfinity);
}

bool HierarchicalSolver::satisfiedAlready(const HierarchicalProblem& problem, int k) {
  if (shapes_[k].num_equality_rows != 0) return false;
  const Level& level = problem.levels[k];
  // x of the levels above (0 at level 0, where the bounds must then hold at 0 too).
  if (k == 0) {
    result_.x.setZero();
    if (problem.x_lower.size() == n_ &&
        ((problem.x_lower.array() > 0.0).any() || (problem.x_upper.array() < 0.0).any())) {
      return false;
    }
  }
  for (int i = 0; i < level.C.rows(); ++i) {
    const double value = level.C.row(i).dot(result_.x);
    if (!(value >= level.l[i] && value <= level.u[i])) return false;
  }
  LevelResult& out = result_.levels[k];
  out.status = Status::kOptimal;
  out.iterations = 0;
  out.slack.setZero();
  out.equality_error = 0.0;
  out.inequality_error = 0.0;
  return true;
}

void HierarchicalSolver::recordLevel(const HierarchicalProblem& problem, int k, const Result& qp) {
  const Level& level = problem.levels[k];
  LevelResult& out = result_.levels[k];
  out.status = qp.status;
  out.iterations = qp.iterations;
  result_.x = qp.x.head(n_);
  out.achieved.noalias() = level.A * result_.x;
  out.slack = qp.x.tail(shapes_[k].num_inequality_rows);
  out.equality_error = (out.achieved - level.b).norm();
  out.inequality_error = out.slack.norm();
}

const HierarchicalResult& HierarchicalSolver::solve(const HierarchicalProblem& problem,
                                                    const Options& options) {
  result_.status = Status::kOptimal;
  result_.failed_level = -1;
  result_.message.clear();
  for (LevelResult& level : result_.levels) level.status = Status::kInvalidInput;
  if (!validate(problem)) {
    result_.x.setZero();
    return result_;
  }
  for (int k = 0; k < numLevels(); ++k) {
    if (satisfiedAlready(problem, k)) continue;
    buildLevel(problem, k);
    const Result& qp = has_warm_[k] ? solvers_[k].solve(qps_[k], options, warm_[k])
                                    : solvers_[k].solve(qps_[k], options);
    if (qp.status != Status::kOptimal) {
      result_.levels[k].status = qp.status;
      result_.levels[k].iterations = qp.iterations;
      has_warm_[k] = 0;
      if (k == 0) result_.x.setZero();  // else x stays the last optimal level's solution
      failAt(k, qp.status, levelLabel(problem.levels[k], k) + ": " + qp.message);
      return result_;
    }
    recordLevel(problem, k, qp);
    warm_[k] = qp.active_set;  // capacity reserved: no allocation
    has_warm_[k] = 1;
  }
  return result_;
}

}  // namespace jolt::qp
