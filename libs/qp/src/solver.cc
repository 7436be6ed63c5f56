#include "jolt/qp/solver.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Jacobi>

namespace jolt::qp {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// printf-style formatting for failure messages only (allocates).
std::string format(const char* pattern, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* pattern, ...) {
  char buffer[512];
  va_list arguments;
  va_start(arguments, pattern);
  std::vsnprintf(buffer, sizeof(buffer), pattern, arguments);
  va_end(arguments);
  return buffer;
}

// Finds the first non-finite entry; returns false if there is none. The fast path is one
// vectorised reduction: x * 0 is 0 for finite x and NaN for NaN or inf.
template <typename Derived>
bool findNonFinite(const Eigen::MatrixBase<Derived>& m, int* row, int* col) {
  if ((m.array() * 0.0).sum() == 0.0) return false;
  for (int j = 0; j < m.cols(); ++j) {
    for (int i = 0; i < m.rows(); ++i) {
      if (!std::isfinite(m(i, j))) {
        *row = i;
        *col = j;
        return true;
      }
    }
  }
  return false;
}

// Scalar up-looking Cholesky H = U^T U on the upper triangle, run only to name the failing
// pivot once the fast factorisation has failed. Returns -1 if every pivot is acceptable.
int findFailingPivot(const Eigen::MatrixXd& H, double relative_tolerance, Eigen::MatrixXd* U,
                     double* pivot) {
  const int n = static_cast<int>(H.rows());
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < j; ++i) {
      (*U)(i, j) = (H(i, j) - U->col(i).head(i).dot(U->col(j).head(i))) / (*U)(i, i);
    }
    *pivot = H(j, j) - U->col(j).head(j).squaredNorm();
    if (!(*pivot > relative_tolerance * std::abs(H(j, j)))) return j;
    (*U)(j, j) = std::sqrt(*pivot);
  }
  return -1;
}

// Pivots below this fraction of their diagonal entry count as singular.
constexpr double kPivotTolerance = 1e-14;

}  // namespace

const char* statusName(Status status) {
  switch (status) {
    case Status::kOptimal:
      return "optimal";
    case Status::kInfeasible:
      return "infeasible";
    case Status::kIterationLimit:
      return "iteration_limit";
    case Status::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

const char* constraintTypeName(ConstraintType type) {
  switch (type) {
    case ConstraintType::kEquality:
      return "equality";
    case ConstraintType::kInequality:
      return "inequality";
    case ConstraintType::kBound:
      return "bound";
  }
  return "unknown";
}

const char* sideName(Side side) {
  switch (side) {
    case Side::kEqual:
      return "equal";
    case Side::kLower:
      return "lower";
    case Side::kUpper:
      return "upper";
  }
  return "unknown";
}

Problem::Problem(int n, int n_eq, int n_ineq, bool with_bounds) {
  resize(n, n_eq, n_ineq, with_bounds);
}

void Problem::resize(int n, int n_eq, int n_ineq, bool with_bounds) {
  H.setIdentity(n, n);
  g.setZero(n);
  A_eq.setZero(n_eq, n);
  b_eq.setZero(n_eq);
  C.setZero(n_ineq, n);
  l.setConstant(n_ineq, -kInfinity);
  u.setConstant(n_ineq, kInfinity);
  if (with_bounds) {
    x_lower.setConstant(n, -kInfinity);
    x_upper.setConstant(n, kInfinity);
  } else {
    x_lower.resize(0);
    x_upper.resize(0);
  }
}

Solver::Solver(int n, int n_eq, int n_ineq) { resize(n, n_eq, n_ineq); }

void Solver::resize(int n, int n_eq, int n_ineq) {
  n_ = std::max(n, 0);
  n_eq_ = std::max(n_eq, 0);
  n_ineq_ = std::max(n_ineq, 0);
  bound_offset_ = n_eq_ + n_ineq_;
  num_active_ = 0;
  num_active_equalities_ = 0;
  const int num_ids = bound_offset_ + n_;
  J_.setZero(n_, n_);
  R_.setZero(n_, n_);
  d_.setZero(n_);
  z_.setZero(n_);
  r_.setZero(n_);
  u_.setZero(n_);
  x_.setZero(n_);
  normal_.setZero(n_);
  work_.setZero(n_);
  cx_.setZero(n_ineq_);
  row_norm_inverse_.setOnes(n_ineq_);
  active_id_.assign(n_, -1);
  active_sign_.assign(n_, 0);
  position_.assign(num_ids, -1);
  skipped_equality_.assign(n_eq_, 0);
  warm_buffer_.clear();
  warm_buffer_.reserve(num_ids);
  result_.x.setZero(n_);
  result_.y_eq.setZero(n_eq_);
  result_.y_ineq.setZero(n_ineq_);
  result_.y_bounds.setZero(n_);
  result_.active_set.clear();
  // The conflicting set of an infeasible problem can hold one row more than the active set.
  result_.active_set.reserve(n_ + 1);
  result_.message.clear();
}

const Result& Solver::solve(const Problem& problem, const Options& options) {
  warm_buffer_.clear();
  return solveImpl(problem, options, false);
}

const Result& Solver::solve(const Problem& problem, const Options& options,
                            const std::vector<ActiveConstraint>& warm_start) {
  // Copy first: warm_start may be result_.active_set, which this solve overwrites.
  warm_buffer_.clear();
  const size_t count = std::min(warm_start.size(), warm_buffer_.capacity());
  warm_buffer_.insert(warm_buffer_.end(), warm_start.begin(), warm_start.begin() + count);
  return solveImpl(problem, options, true);
}

void Solver::fail(Status status, std::string message) {
  result_.status = status;
  result_.message = std::move(message);
}

bool Solver::validate(const Problem& p, const Options& options) {
  const int n = n_;
  if (p.numVariables() != n || p.numEqualities() != n_eq_ || p.numInequalities() != n_ineq_) {
    fail(Status::kInvalidInput,
         format("qp: problem sizes (n=%d, n_eq=%d, n_ineq=%d) differ from the solver's "
                "(n=%d, n_eq=%d, n_ineq=%d); call Solver::resize",
                p.numVariables(), p.numEqualities(), p.numInequalities(), n_, n_eq_, n_ineq_));
    return false;
  }
  auto check_shape = [&](const Eigen::MatrixXd& m, int rows, const char* name) {
    const bool ok = m.rows() == rows && (m.cols() == n || (rows == 0 && m.cols() == 0));
    if (!ok) {
      fail(Status::kInvalidInput,
           format("qp: %s is %dx%d, expected %dx%d", name, static_cast<int>(m.rows()),
                  static_cast<int>(m.cols()), rows, n));
    }
    return ok;
  };
  if (!check_shape(p.H, n, "H") || !check_shape(p.A_eq, n_eq_, "A_eq") ||
      !check_shape(p.C, n_ineq_, "C")) {
    return false;
  }
  if (p.u.size() != n_ineq_) {
    fail(Status::kInvalidInput, format("qp: u has size %d, expected %d (size of l)",
                                       static_cast<int>(p.u.size()), n_ineq_));
    return false;
  }
  for (const Eigen::VectorXd* bound : {&p.x_lower, &p.x_upper}) {
    if (bound->size() != 0 && bound->size() != n) {
      fail(Status::kInvalidInput,
           format("qp: %s has size %d, expected %d or 0 (no bounds)",
                  bound == &p.x_lower ? "x_lower" : "x_upper", static_cast<int>(bound->size()), n));
      return false;
    }
  }
  if (!(options.max_iterations >= 0) || !(options.feasibility_tolerance > 0.0) ||
      !(options.dependency_tolerance > 0.0) || !(options.symmetry_tolerance >= 0.0)) {
    fail(Status::kInvalidInput,
         format("qp: invalid options (max_iterations=%d, feasibility_tolerance=%g, "
                "dependency_tolerance=%g, symmetry_tolerance=%g)",
                options.max_iterations, options.feasibility_tolerance, options.dependency_tolerance,
                options.symmetry_tolerance));
    return false;
  }

  int row = 0;
  int col = 0;
  if (p.hessian_is_cholesky_factor) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i <= j; ++i) {
        if (!std::isfinite(p.H(i, j))) {
          fail(Status::kInvalidInput,
               format("qp: Cholesky factor R(%d,%d) is %g (must be finite)", i, j, p.H(i, j)));
          return false;
        }
      }
    }
  } else if (findNonFinite(p.H, &row, &col)) {
    fail(Status::kInvalidInput,
         format("qp: H(%d,%d) is %g (must be finite)", row, col, p.H(row, col)));
    return false;
  }
  if (findNonFinite(p.g, &row, &col)) {
    fail(Status::kInvalidInput, format("qp: g(%d) is %g (must be finite)", row, p.g(row)));
    return false;
  }
  if (findNonFinite(p.A_eq, &row, &col)) {
    fail(Status::kInvalidInput,
         format("qp: A_eq(%d,%d) is %g (must be finite)", row, col, p.A_eq(row, col)));
    return false;
  }
  if (findNonFinite(p.b_eq, &row, &col)) {
    fail(Status::kInvalidInput,
         format("qp: equality row %d has right-hand side %g (must be finite)", row, p.b_eq(row)));
    return false;
  }
  if (findNonFinite(p.C, &row, &col)) {
    fail(Status::kInvalidInput,
         format("qp: C(%d,%d) is %g (must be finite)", row, col, p.C(row, col)));
    return false;
  }
  auto check_interval = [&](double lower, double upper, const char* what, int index) {
    if (std::isnan(lower) || std::isnan(upper) || lower == kInfinity || upper == -kInfinity ||
        lower > upper) {
      fail(Status::kInvalidInput,
           format(lower > upper ? "qp: %s %d has lower bound %g > upper bound %g"
                                : "qp: %s %d has invalid bounds [%g, %g]",
                  what, index, lower, upper));
      return false;
    }
    return true;
  };
  for (int i = 0; i < n_ineq_; ++i) {
    if (!check_interval(p.l[i], p.u[i], "constraint row", i)) return false;
  }
  for (int k = 0; k < n; ++k) {
    const double lower = p.x_lower.size() ? p.x_lower[k] : -kInfinity;
    const double upper = p.x_upper.size() ? p.x_upper[k] : kInfinity;
    if (!check_interval(lower, upper, "variable", k)) return false;
  }
  if (!p.hessian_is_cholesky_factor && n > 0) {
    const double limit = options.symmetry_tolerance * std::max(1.0, p.H.cwiseAbs().maxCoeff());
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < j; ++i) {
        if (std::abs(p.H(i, j) - p.H(j, i)) > limit) {
          fail(Status::kInvalidInput,
               format("qp: H is not symmetric: H(%d,%d) = %.17g but H(%d,%d) = %.17g", i, j,
                      p.H(i, j), j, i, p.H(j, i)));
          return false;
        }
      }
    }
  }
  return true;
}

// J = U^-1 with H = U^T U, so that J^T H J = I. With no active rows Q = I and J = L^-T.
bool Solver::factorizeHessian(const Problem& p) {
  const int n = n_;
  // U is built in R_, which holds no active rows yet.
  Eigen::MatrixXd& U = R_;
  if (p.hessian_is_cholesky_factor) {
    const double scale = n > 0 ? p.H.diagonal().cwiseAbs().maxCoeff() : 0.0;
    for (int j = 0; j < n; ++j) {
      if (!(std::abs(p.H(j, j)) > 1e-14 * scale)) {
        fail(Status::kInvalidInput,
             format("qp: Cholesky factor R is singular: R(%d,%d) = %g (max |diagonal| %g)", j, j,
                    p.H(j, j), scale));
        return false;
      }
    }
    U.triangularView<Eigen::Upper>() = p.H;
  } else {
    U.triangularView<Eigen::Upper>() = p.H;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Upper> llt(U);
    bool ok = llt.info() == Eigen::Success;
    for (int j = 0; ok && j < n; ++j) ok = U(j, j) * U(j, j) > kPivotTolerance * p.H(j, j);
    if (!ok) {
      double pivot = 0.0;
      const int j = findFailingPivot(p.H, kPivotTolerance, &U, &pivot);
      fail(Status::kInvalidInput,
           j >= 0 ? format("qp: H is not positive definite: Cholesky pivot %d is %g (H(%d,%d) "
                           "= %g)",
                           j, pivot, j, j, p.H(j, j))
                  : std::string("qp: H is not positive definite (Cholesky factorisation failed)"));
      return false;
    }
  }
  // J = U^-1: solve U J = I (J is upper triangular).
  J_.setIdentity();
  U.triangularView<Eigen::Upper>().solveInPlace(J_);
  return true;
}

double Solver::rightHandSide(const Problem& p, int id, int sign) const {
  if (id < n_eq_) return p.b_eq[id];
  if (id < bound_offset_) {
    const int i = id - n_eq_;
    return sign > 0 ? p.l[i] : -p.u[i];
  }
  const int k = id - bound_offset_;
  return sign > 0 ? p.x_lower[k] : -p.x_upper[k];
}

double Solver::slack(const Problem& p, int id, int sign) const {
  double value;
  if (id < n_eq_) {
    value = p.A_eq.row(id).dot(x_);
  } else if (id < bound_offset_) {
    value = p.C.row(id - n_eq_).dot(x_);
  } else {
    value = x_[id - bound_offset_];
  }
  return sign * value - rightHandSide(p, id, sign);
}

void Solver::computeStepBasis(const Problem& p, int id, int sign) {
  if (id >= bound_offset_) {
    // n = sign * e_k, so J^T n is a row of J.
    const int k = id - bound_offset_;
    if (sign > 0) {
      d_.noalias() = J_.row(k).transpose();
    } else {
      d_.noalias() = -J_.row(k).transpose();
    }
    return;
  }
  // Copy the (strided) row once so the product below runs on contiguous memory.
  if (id < n_eq_) {
    normal_.noalias() = p.A_eq.row(id).transpose();
  } else {
    normal_.noalias() = p.C.row(id - n_eq_).transpose();
  }
  if (sign < 0) normal_ = -normal_;
  d_.noalias() = J_.transpose() * normal_;
}

void Solver::computeSteps() {
  const int q = num_active_;
  if (q < n_) {
    z_.noalias() = J_.rightCols(n_ - q) * d_.tail(n_ - q);
  } else {
    z_.setZero();
  }
  if (q > 0) {
    auto r = r_.head(q);
    r = d_.head(q);
    R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r);
  }
}

void Solver::rotateColumns(int first, int second, double cosine, double sine) {
  // Columns (a, b) <- (c a + s b, -s a + c b). Eigen's applyOnTheRight applies the transpose
  // of the rotation it is given, hence the negated sine.
  J_.applyOnTheRight(first, second, Eigen::JacobiRotation<double>(cosine, -sine));
}

void Solver::addActive(int id, int sign, double multiplier) {
  const int q = num_active_;
  const int tail = n_ - q;
  // One Householder reflection P on the inactive columns J2 maps d2 = J2^T n to alpha e1, so
  // that J^T N = [R; 0] holds for the enlarged set. With v = d2 - alpha e1, J2 P =
  // J2 - beta (J2 v) v^T and J2 v = z - alpha J2 e1 reuses the step direction z = J2 d2: the
  // update costs one rank-1 product (cheaper than n - q - 1 Givens rotations).
  auto v = d_.tail(tail);
  const double first = v[0];
  const double norm = v.norm();
  const double alpha = first > 0.0 ? -norm : norm;
  const double v_norm2 = 2.0 * norm * (norm + std::abs(first));  // |d2 - alpha e1|^2
  R_.col(q).head(q) = d_.head(q);
  if (tail > 1 && v_norm2 > 0.0) {
    R_(q, q) = alpha;
    v[0] = first - alpha;
    Eigen::VectorXd& w = work_;
    w.noalias() = (2.0 / v_norm2) * (z_ - alpha * J_.col(q));
    J_.rightCols(tail).noalias() -= w * v.transpose();
  } else {
    R_(q, q) = first;
  }
  active_id_[q] = id;
  active_sign_[q] = static_cast<signed char>(sign);
  u_[q] = multiplier;
  position_[id] = q;
  ++num_active_;
  if (id < n_eq_) ++num_active_equalities_;
}

void Solver::dropActive(int position) {
  const int q = num_active_;
  position_[active_id_[position]] = -1;
  if (active_id_[position] < n_eq_) --num_active_equalities_;
  for (int k = position; k + 1 < q; ++k) {
    active_id_[k] = active_id_[k + 1];
    active_sign_[k] = active_sign_[k + 1];
    u_[k] = u_[k + 1];
    position_[active_id_[k]] = k;
    R_.col(k).head(k + 2) = R_.col(k + 1).head(k + 2);
  }
  num_active_ = q - 1;
  // R is now upper Hessenberg from column `position`; restore the triangle row by row.
  for (int k = position; k < num_active_; ++k) {
    const double a = R_(k, k);
    const double b = R_(k + 1, k);
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);
    const double c = a / h;
    const double s = b / h;
    R_(k, k) = h;
    R_(k + 1, k) = 0.0;
    for (int col = k + 1; col < num_active_; ++col) {
      const double top = R_(k, col);
      const double bottom = R_(k + 1, col);
      R_(k, col) = c * top + s * bottom;
      R_(k + 1, col) = c * bottom - s * top;
    }
    rotateColumns(k, k + 1, c, s);
  }
}

// Minimiser of the objective with every active row held as an equality, and its multipliers:
// with x = J y the objective is 1/2 |y|^2 + (J^T g)^T y and the active rows read R^T y1 = b, so
// y1 = R^-T b, y2 = -(J^T g)_2 and R u = y1 + (J^T g)_1.
void Solver::computeEqualityConstrainedPoint(const Problem& p) {
  const int q = num_active_;
  work_.noalias() = J_.transpose() * p.g;
  if (q < n_) {
    x_.noalias() = -J_.rightCols(n_ - q) * work_.tail(n_ - q);
  } else {
    x_.setZero();
  }
  if (q == 0) return;
  auto y = r_.head(q);
  for (int k = 0; k < q; ++k) y[k] = rightHandSide(p, active_id_[k], active_sign_[k]);
  R_.topLeftCorner(q, q).transpose().triangularView<Eigen::Lower>().solveInPlace(y);
  x_.noalias() += J_.leftCols(q) * y;
  auto u = u_.head(q);
  u = y + work_.head(q);
  R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(u);
}

bool Solver::chooseViolated(const Problem& p, double tolerance, int* id, int* sign) {
  double worst = tolerance;
  *id = -1;
  if (n_ineq_ > 0) {
    cx_.noalias() = p.C * x_;
    for (int i = 0; i < n_ineq_; ++i) {
      if (position_[n_eq_ + i] >= 0) continue;
      const double value = cx_[i];
      const double below = (p.l[i] - value) * row_norm_inverse_[i];
      const double above = (value - p.u[i]) * row_norm_inverse_[i];
      if (below > worst) {
        worst = below;
        *id = n_eq_ + i;
        *sign = 1;
      } else if (above > worst) {
        worst = above;
        *id = n_eq_ + i;
        *sign = -1;
      }
    }
  }
  if (p.hasBounds()) {
    const bool has_lower = p.x_lower.size() != 0;
    const bool has_upper = p.x_upper.size() != 0;
    for (int k = 0; k < n_; ++k) {
      if (position_[bound_offset_ + k] >= 0) continue;
      const double below = has_lower ? p.x_lower[k] - x_[k] : -kInfinity;
      const double above = has_upper ? x_[k] - p.x_upper[k] : -kInfinity;
      if (below > worst) {
        worst = below;
        *id = bound_offset_ + k;
        *sign = 1;
      } else if (above > worst) {
        worst = above;
        *id = bound_offset_ + k;
        *sign = -1;
      }
    }
  }
  return *id >= 0;
}

ActiveConstraint Solver::describe(int id, int sign) const {
  ActiveConstraint c;
  if (id < n_eq_) {
    c.type = ConstraintType::kEquality;
    c.index = id;
    c.side = Side::kEqual;
  } else if (id < bound_offset_) {
    c.type = ConstraintType::kInequality;
    c.index = id - n_eq_;
    c.side = sign > 0 ? Side::kLower : Side::kUpper;
  } else {
    c.type = ConstraintType::kBound;
    c.index = id - bound_offset_;
    c.side = sign > 0 ? Side::kLower : Side::kUpper;
  }
  return c;
}

void Solver::fillResult(const Problem& p, Status status) {
  result_.status = status;
  result_.x = x_;
  result_.y_eq.setZero();
  result_.y_ineq.setZero();
  result_.y_bounds.setZero();
  result_.active_set.clear();
  for (int k = 0; k < num_active_; ++k) {
    const int id = active_id_[k];
    const int sign = active_sign_[k];
    // Internal form: H x + g = sum u_k n_k with n_k = sign * row, so y = -sign * u. Inequality
    // multipliers are >= 0 up to rounding; clamp so the reported sign is never wrong.
    const double u = id < n_eq_ ? u_[k] : std::max(u_[k], 0.0);
    const double y = -sign * u;
    if (id < n_eq_) {
      result_.y_eq[id] = y;
    } else if (id < bound_offset_) {
      result_.y_ineq[id - n_eq_] = y;
    } else {
      result_.y_bounds[id - bound_offset_] = y;
    }
    result_.active_set.push_back(describe(id, sign));
  }
  if (p.hessian_is_cholesky_factor) {
    work_.noalias() = p.H.triangularView<Eigen::Upper>() * x_;
    result_.objective = 0.5 * work_.squaredNorm() + p.g.dot(x_);
  } else {
    work_.noalias() = p.H * x_;
    result_.objective = 0.5 * x_.dot(work_) + p.g.dot(x_);
  }
}

const Result& Solver::solveImpl(const Problem& p, const Options& options, bool warm) {
  result_.message.clear();
  result_.iterations = 0;
  result_.objective = 0.0;
  // Reset the active set.
  for (int k = 0; k < num_active_; ++k) position_[active_id_[k]] = -1;
  num_active_ = 0;
  num_active_equalities_ = 0;

  if (!validate(p, options) || !factorizeHessian(p)) {
    result_.x.setZero();
    result_.y_eq.setZero();
    result_.y_ineq.setZero();
    result_.y_bounds.setZero();
    result_.active_set.clear();
    return result_;
  }
  const int n = n_;
  const double dependency2 = options.dependency_tolerance * options.dependency_tolerance;
  const double tolerance = options.feasibility_tolerance;
  const int max_iterations = options.max_iterations > 0
                                 ? options.max_iterations
                                 : 10 * (n_ + n_eq_ + n_ineq_ + (p.hasBounds() ? n_ : 0)) + 10;
  for (int i = 0; i < n_ineq_; ++i) {
    const double norm = p.C.row(i).norm();
    row_norm_inverse_[i] = norm > 0.0 ? 1.0 / norm : 1.0;
  }

  // Adds a row to the factorisation without moving x; false if it depends on the active rows.
  auto try_add = [&](int id, int sign) {
    computeStepBasis(p, id, sign);
    const double outside = num_active_ < n ? d_.tail(n - num_active_).squaredNorm() : 0.0;
    if (outside <= dependency2 * d_.squaredNorm()) return false;
    z_.noalias() = J_.rightCols(n - num_active_) * d_.tail(n - num_active_);
    addActive(id, sign, 0.0);
    return true;
  };

  // Equalities are always active. A dependent equality is redundant if consistent with the
  // others (checked below, once x is known) and makes the problem infeasible otherwise.
  bool any_skipped_equality = false;
  for (int i = 0; i < n_eq_; ++i) {
    skipped_equality_[i] = !try_add(i, 1);
    any_skipped_equality |= skipped_equality_[i] != 0;
  }
  if (warm) {
    for (const ActiveConstraint& c : warm_buffer_) {
      int id = -1;
      int sign = c.side == Side::kUpper ? -1 : 1;
      if (c.type == ConstraintType::kInequality && c.index >= 0 && c.index < n_ineq_ &&
          c.side != Side::kEqual) {
        id = n_eq_ + c.index;
        if (!std::isfinite(sign > 0 ? p.l[c.index] : p.u[c.index])) id = -1;
      } else if (c.type == ConstraintType::kBound && c.index >= 0 && c.index < n &&
                 c.side != Side::kEqual) {
        const Eigen::VectorXd& bound = sign > 0 ? p.x_lower : p.x_upper;
        if (bound.size() != 0 && std::isfinite(bound[c.index])) id = bound_offset_ + c.index;
      }
      if (id < 0 || position_[id] >= 0 || num_active_ == n) continue;
      try_add(id, sign);
    }
  }
  computeEqualityConstrainedPoint(p);
  if (warm) {
    // Keep dual feasibility: drop the most negative inequality multiplier until none is left.
    while (true) {
      int worst = -1;
      double most_negative = 0.0;
      for (int k = num_active_equalities_; k < num_active_; ++k) {
        if (u_[k] < most_negative) {
          most_negative = u_[k];
          worst = k;
        }
      }
      if (worst < 0) break;
      dropActive(worst);
      computeEqualityConstrainedPoint(p);
    }
  }
  if (any_skipped_equality) {
    for (int i = 0; i < n_eq_; ++i) {
      if (!skipped_equality_[i]) continue;
      const double residual = slack(p, i, 1);
      const double scale = std::max(1.0, p.A_eq.row(i).norm());
      if (std::abs(residual) > tolerance * scale) {
        fillResult(p, Status::kInfeasible);
        fail(Status::kInfeasible,
             format("qp: infeasible: equality row %d is a combination of the other equality "
                    "rows but its right-hand side is off by %g",
                    i, residual));
        return result_;
      }
    }
  }

  int iterations = 0;
  int id = -1;
  int sign = 1;
  while (chooseViolated(p, tolerance, &id, &sign)) {
    double new_multiplier = 0.0;
    while (true) {
      if (iterations >= max_iterations) {
        result_.iterations = iterations;
        fillResult(p, Status::kIterationLimit);
        fail(Status::kIterationLimit,
             format("qp: iteration limit %d reached with %d active rows (last row added: %s %d)",
                    max_iterations, num_active_, constraintTypeName(describe(id, sign).type),
                    describe(id, sign).index));
        return result_;
      }
      ++iterations;
      computeStepBasis(p, id, sign);
      computeSteps();
      const int q = num_active_;
      const double outside = q < n ? d_.tail(n - q).squaredNorm() : 0.0;
      const bool dependent = outside <= dependency2 * d_.squaredNorm();

      // Largest dual step keeping the active inequality multipliers nonnegative.
      double partial_step = kInfinity;
      int blocking = -1;
      for (int k = num_active_equalities_; k < q; ++k) {
        if (r_[k] > 0.0) {
          const double ratio = u_[k] / r_[k];
          if (ratio < partial_step) {
            partial_step = ratio;
            blocking = k;
          }
        }
      }
      if (dependent) {
        if (blocking < 0) {
          // n = N r with r <= 0 on inequalities: the row cannot be satisfied with the others.
          fillResult(p, Status::kInfeasible);
          result_.iterations = iterations;
          result_.active_set.clear();
          result_.active_set.push_back(describe(id, sign));
          const double scale = std::max(1.0, r_.head(q).cwiseAbs().maxCoeff());
          for (int k = 0; k < q; ++k) {
            if (std::abs(r_[k]) > 1e-12 * scale) {
              result_.active_set.push_back(describe(active_id_[k], active_sign_[k]));
            }
          }
          const ActiveConstraint row = describe(id, sign);
          fail(Status::kInfeasible,
               format("qp: infeasible: %s %d (%s side) conflicts with %d active rows (listed "
                      "in active_set)",
                      constraintTypeName(row.type), row.index, sideName(row.side),
                      static_cast<int>(result_.active_set.size()) - 1));
          return result_;
        }
        // Dual step only, then drop the blocking row and retry.
        u_.head(q).noalias() -= partial_step * r_.head(q);
        new_multiplier += partial_step;
        dropActive(blocking);
        continue;
      }
      const double full_step = -slack(p, id, sign) / outside;
      const double step = std::min(full_step, partial_step);
      x_.noalias() += step * z_;
      u_.head(q).noalias() -= step * r_.head(q);
      new_multiplier += step;
      if (full_step <= partial_step) {
        addActive(id, sign, new_multiplier);
        break;
      }
      dropActive(blocking);
    }
  }
  result_.iterations = iterations;
  fillResult(p, Status::kOptimal);
  return result_;
}

}  // namespace jolt::qp
