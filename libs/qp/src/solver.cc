#include "jolt/qp/solver.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstddef>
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

template <typename Derived>
bool allFinite(const Eigen::MatrixBase<Derived>& v) {
  return (v.array() * 0.0).sum() == 0.0;  // x * 0 is NaN for NaN or inf
}

// Euclidean norm that does not overflow: |v|^2 overflows once an entry exceeds ~1.3e154 (the
// unconstrained minimiser of a problem with a huge gradient), and kRoundingTolerance * inf
// would excuse every violation. The scaled norm is taken only when the fast one overflowed (out
// of line, so the fast path stays as cheap as v.norm()).
template <typename Derived>
__attribute__((noinline)) double scaledNorm(const Eigen::MatrixBase<Derived>& v) {
  return v.stableNorm();
}
template <typename Derived>
inline double safeNorm(const Eigen::MatrixBase<Derived>& v) {
  const double norm = v.norm();
  if (norm <= std::numeric_limits<double>::max()) [[likely]]
    return norm;
  return scaledNorm(v);
}

// safeNorm of row i of m, without building the row's block on the fast path.
__attribute__((noinline)) double scaledRowNorm(const Eigen::MatrixXd& m, int i) {
  return m.row(i).stableNorm();
}
inline double rowNorm(const Eigen::MatrixXd& m, int i) {
  const double squared = m.row(i).squaredNorm();
  if (squared <= std::numeric_limits<double>::max()) [[likely]]
    return std::sqrt(squared);
  return scaledRowNorm(m, i);
}

// Pivots below this fraction of their diagonal entry count as singular.
constexpr double kPivotTolerance = 1e-14;
// Warm-start rows are skipped when dependent to this tolerance (in either metric): a skipped
// row costs at most a step of the main loop, a nearly dependent one spoils the factorisation.
constexpr double kWarmDependencyTolerance = 1e-7;
// Row violations below this times |x| (per unit row norm) are rounding noise of n^T x.
constexpr double kRoundingTolerance = 32 * std::numeric_limits<double>::epsilon();
// A row that is dependent in the J metric only, with no blocking row, is still added when its
// primal step is at most this times max(1, |x|).
constexpr double kMaxRescueStep = 1e3;
// Relative stationarity residual |H x + g + A_eq^T y_eq + C^T y_ineq + y_bounds|_inf /
// (max(|H x|_inf, |g|_inf) + kMultiplierWeight max_k |y_k| |row_k|) of the final point. Above
// kRefreshTolerance, x and the multipliers are recomputed on the final active set (up to
// kRefreshPasses times) and the multipliers refined. Above kStationarityTolerance the problem is
// solved again with the larger dependency tolerances below, and reported as a numerical failure if
// it stays inaccurate. Rounding alone leaves a residual of order eps * max_k |u_k n_k|, so huge
// multipliers (tiny or nearly parallel rows) enter the scale with weight kMultiplierWeight (~5e10
// eps).
constexpr double kMultiplierWeight = 1e-5;
constexpr double kRefreshTolerance = 1e-9;
constexpr double kStationarityTolerance = 1e-5;
constexpr int kRefreshPasses = 2;
// An infeasibility verdict reached while the iterate is off its active rows is checked again
// from the closed-form point of the active set at most this often per attempt.
constexpr int kMaxVerdictRestarts = 3;
// Above this many entries of C, stationarityError uses one dense product C^T y.
constexpr long kStridedRowLimit = 8192;
constexpr double kRetryDependencyTolerance = 1e-8;
constexpr double kLastDependencyTolerance = 1e-6;
// Active rows whose entry of the infeasibility direction R^-1 d is below this fraction of the
// largest are not reported as blocking (they do not take part in the conflict).
constexpr double kBlockingRowFraction = 1e-12;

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
  normal_norm_eq_.setOnes(n_eq_);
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
    const double limit = options.symmetry_tolerance * p.H.cwiseAbs().maxCoeff();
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
      if (!(std::abs(p.H(j, j)) > kPivotTolerance * scale)) {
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
  // J = U^-1: solve U J = I. The blocked matrix solve's two packing buffers hold at most n x n
  // doubles each, on the stack up to Eigen's EIGEN_STACK_ALLOCATION_LIMIT and on the heap beyond
  // (n = 140, the MPC: 156800 bytes). There J is built column by column instead: J is upper
  // triangular, so column j involves only U's leading (j+1) x (j+1) block, and vector solves need
  // no workspace. Below the limit the blocked solve is kept, so the results (and the golden
  // streams) are unchanged.
  if (static_cast<std::size_t>(n) * n * sizeof(double) <= EIGEN_STACK_ALLOCATION_LIMIT) {
    J_.setIdentity();
    U.triangularView<Eigen::Upper>().solveInPlace(J_);
    return true;
  }
  J_.setZero();
  for (int j = 0; j < n; ++j) {
    auto column = J_.col(j).head(j + 1);
    column[j] = 1.0;
    U.topLeftCorner(j + 1, j + 1).triangularView<Eigen::Upper>().solveInPlace(column);
  }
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

double Solver::normalNorm(int id) const {
  if (id < n_eq_) return normal_norm_eq_[id];
  if (id < bound_offset_) return 1.0 / row_norm_inverse_[id - n_eq_];
  return 1.0;
}

bool Solver::isDependent(double outside, double normal_norm, double tolerance,
                         bool require_both) const {
  // |d2| small against |d| = |J^T n|: R would get a tiny diagonal entry (huge multipliers).
  const bool in_j_metric = outside <= tolerance * tolerance * d_.squaredNorm();
  if (in_j_metric != require_both) return in_j_metric;
  // n^T z = |d2|^2 small against |n| |z|: the step z barely moves the row, i.e. the row is
  // (nearly) parallel to the active rows in the original metric. With an ill-conditioned H the
  // J metric alone makes distinct rows look dependent.
  return outside <= tolerance * normal_norm * z_.norm();
}

bool Solver::chooseViolated(const Problem& p, double tolerance, int* id, int* sign) {
  // Violations are divided by the row norm and compared against max(tolerance * max(1,
  // |b| / |row|), kRoundingTolerance * |x|): the residual n^T x - b of a dependent row at a vertex
  // with more active rows than variables is of order eps cond |b|. A term proportional to |x| at
  // the size of the tolerance would excuse real violations once the iterate runs far away along
  // nearly parallel rows of an infeasible problem.
  x_norm_ = safeNorm(x_);
  const double base = std::max(tolerance, kRoundingTolerance * x_norm_);
  double worst = base;
  *id = -1;
  if (n_ineq_ > 0) {
    cx_.noalias() = p.C * x_;
    for (int i = 0; i < n_ineq_; ++i) {
      if (position_[n_eq_ + i] >= 0) continue;
      const double value = cx_[i];
      const double inverse = row_norm_inverse_[i];
      const double below = (p.l[i] - value) * inverse;
      const double above = (value - p.u[i]) * inverse;
      if (below > worst) {
        if (below > tolerance * std::abs(p.l[i]) * inverse) {
          worst = below;
          *id = n_eq_ + i;
          *sign = 1;
        }
      } else if (above > worst) {
        if (above > tolerance * std::abs(p.u[i]) * inverse) {
          worst = above;
          *id = n_eq_ + i;
          *sign = -1;
        }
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
        if (below > tolerance * std::abs(p.x_lower[k])) {
          worst = below;
          *id = bound_offset_ + k;
          *sign = 1;
        }
      } else if (above > worst) {
        if (above > tolerance * std::abs(p.x_upper[k])) {
          worst = above;
          *id = bound_offset_ + k;
          *sign = -1;
        }
      }
    }
  }
  return *id >= 0;
}

double Solver::activeRowResidual(const Problem& p, double tolerance, bool cx_ready) const {
  // Active rows hold with equality: |n^T x - b| / |n| against the feasibility rule of
  // chooseViolated, max(tolerance * max(1, |b| / |n|), kRoundingTolerance * |x|). Divisions only
  // for a row that fails. A non-finite x fails (+inf). Runs once per solve: kept lean.
  const double x_norm = cx_ready ? x_norm_ : safeNorm(x_);  // chooseViolated's, at this x
  if (!(x_norm <= std::numeric_limits<double>::max())) return kInfinity;
  const double rounding = kRoundingTolerance * x_norm;
  double worst = 0.0;
  auto check = [&](double residual, double b, double inverse_norm) {
    const double scaled = residual * inverse_norm;  // per unit row norm
    const double allowed =
        std::max(tolerance * std::max(1.0, std::abs(b) * inverse_norm), rounding);
    if (scaled > allowed) worst = std::max(worst, scaled / allowed);
  };
  for (int k = 0; k < num_active_; ++k) {
    const int id = active_id_[k];
    const bool lower = active_sign_[k] > 0;
    if (id >= bound_offset_) {
      const int j = id - bound_offset_;
      const double b = lower ? p.x_lower[j] : p.x_upper[j];
      check(std::abs(x_[j] - b), b, 1.0);
    } else if (id >= n_eq_) {
      const int i = id - n_eq_;
      const double b = lower ? p.l[i] : p.u[i];
      const double value = cx_ready ? cx_[i] : p.C.row(i).dot(x_);
      check(std::abs(value - b), b, row_norm_inverse_[i]);
    } else {
      check(std::abs(p.A_eq.row(id).dot(x_) - p.b_eq[id]), p.b_eq[id], 1.0 / normal_norm_eq_[id]);
    }
  }
  return worst;
}

double Solver::stationarityError(const Problem& p) {
  // work_ = H x + g - sum u_k n_k with the multipliers as reported (inequalities clamped >= 0).
  const int n = n_;
  Eigen::VectorXd& hx = normal_;
  if (p.hessian_is_cholesky_factor) {
    work_.noalias() = p.H.triangularView<Eigen::Upper>() * x_;
    hx.noalias() = p.H.triangularView<Eigen::Upper>().transpose() * work_;
  } else {
    hx.noalias() = p.H * x_;
  }
  double scale = 0.0;
  for (int j = 0; j < n; ++j) {
    scale = std::max({scale, std::abs(hx[j]), std::abs(p.g[j])});
    work_[j] = hx[j] + p.g[j];
  }
  double largest_term = 0.0;  // max_k |u_k| |n_k|
  double* residual = work_.data();
  // A large C (beyond the L1/L2 cache) is read once, contiguously, as C^T y (y in cx_, which is
  // free here); walking its strided rows costs a cache miss per entry.
  const bool dense_product = static_cast<long>(n_ineq_) * n > kStridedRowLimit;
  if (dense_product) cx_.setZero();
  for (int k = 0; k < num_active_; ++k) {
    const int id = active_id_[k];
    const double u = id < n_eq_ ? u_[k] : std::max(u_[k], 0.0);
    const double coefficient = active_sign_[k] * u;
    if (dense_product && id >= n_eq_ && id < bound_offset_) {
      cx_[id - n_eq_] = coefficient;
      largest_term = std::max(largest_term, u / row_norm_inverse_[id - n_eq_]);
    } else if (id < bound_offset_) {
      // Rows of the column-major A_eq / C are strided.
      const bool equality = id < n_eq_;
      const Eigen::MatrixXd& m = equality ? p.A_eq : p.C;
      const int row = equality ? id : id - n_eq_;
      const Eigen::Index stride = m.rows();
      const double* entry = m.data() + row;
      for (int j = 0; j < n; ++j) residual[j] -= coefficient * entry[j * stride];
      largest_term =
          std::max(largest_term,
                   std::abs(u) * (equality ? normal_norm_eq_[row] : 1.0 / row_norm_inverse_[row]));
    } else {
      residual[id - bound_offset_] -= coefficient;
      largest_term = std::max(largest_term, u);
    }
  }
  if (dense_product) work_.noalias() -= p.C.transpose() * cx_;
  scale += kMultiplierWeight * largest_term;
  double largest_residual = 0.0;
  for (int j = 0; j < n; ++j) largest_residual = std::max(largest_residual, std::abs(residual[j]));
  if (largest_residual == 0.0) return 0.0;
  return scale > 0.0 ? largest_residual / scale : kInfinity;
}

void Solver::listEqualityConflict(const Problem& p, int id) {
  // Equalities come first in the active set and are never dropped, so the leading block of J
  // and R is the one they were added with: a_id = N_eq r with r = R_eq^-1 (J^T a_id)_eq.
  const int q = num_active_equalities_;
  result_.active_set.clear();
  result_.active_set.push_back(describe(id, 1));
  if (q == 0) return;
  computeStepBasis(p, id, 1);
  auto r = r_.head(q);
  r = d_.head(q);
  R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r);
  const double scale = r.cwiseAbs().maxCoeff();
  for (int k = 0; k < q; ++k) {
    if (std::abs(r[k]) > kBlockingRowFraction * scale) {
      result_.active_set.push_back(describe(active_id_[k], active_sign_[k]));
    }
  }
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

void Solver::fillResult(const Problem& p, Status status, bool hx_ready) {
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
  if (hx_ready) {
    result_.objective = 0.5 * x_.dot(normal_) + p.g.dot(x_);
  } else if (p.hessian_is_cholesky_factor) {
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
  const int max_iterations = options.max_iterations > 0
                                 ? options.max_iterations
                                 : 10 * (n_ + n_eq_ + n_ineq_ + (p.hasBounds() ? n_ : 0)) + 10;
  for (int i = 0; i < n_ineq_; ++i) {
    const double norm = rowNorm(p.C, i);
    row_norm_inverse_[i] = norm > 0.0 ? 1.0 / norm : 1.0;
  }
  for (int i = 0; i < n_eq_; ++i) {
    const double norm = rowNorm(p.A_eq, i);
    normal_norm_eq_[i] = norm > 0.0 ? norm : 1.0;
  }

  const double dependency_tolerance = options.dependency_tolerance;
  Attempt outcome = attempt(p, options, warm, true, dependency_tolerance, max_iterations);
  int iterations = result_.iterations;
  // A warm start must never change the answer: anything but an optimum is confirmed cold.
  if (warm && outcome != Attempt::kOptimal) {
    outcome = attempt(p, options, false, false, dependency_tolerance, max_iterations);
    iterations += result_.iterations;
  }
  // Inaccurate optimum (nearly dependent active rows with huge multipliers): solve again with
  // nearly dependent rows treated as dependent. Such a retry can end infeasible although the
  // first attempt found a feasible point; then the first attempt is reported as a failure.
  if (outcome == Attempt::kInaccurate) {
    bool retried = false;
    for (const double larger : {kRetryDependencyTolerance, kLastDependencyTolerance}) {
      if (larger <= options.dependency_tolerance) continue;
      retried = true;
      outcome = attempt(p, options, false, false, larger, max_iterations);
      iterations += result_.iterations;
      if (outcome != Attempt::kInaccurate) break;
    }
    if (retried && outcome != Attempt::kOptimal) {
      outcome = attempt(p, options, false, false, options.dependency_tolerance, max_iterations);
      iterations += result_.iterations;
    }
  }
  result_.iterations = iterations;
  if (outcome == Attempt::kInaccurate && !allFinite(x_)) {
    // Finite data can still overflow: |H^-1 g| beyond the largest double (H tiny against g).
    // No row then counts as violated and no check passes (activeRowResidual is inf).
    fail(Status::kIterationLimit,
         format("qp: numerical failure: the iterate overflows (|H^-1 g| > %g with max |g| = %g, "
                "min diag H = %g): scale the problem",
                std::numeric_limits<double>::max(), p.g.cwiseAbs().maxCoeff(),
                p.H.diagonal().minCoeff()));
  } else if (outcome == Attempt::kInaccurate) {
    fail(Status::kIterationLimit,
         format("qp: numerical failure: relative stationarity residual %.3g (limit %.3g), "
                "active-row residual %.3g x the feasibility tolerance (limit 1) with %d active "
                "rows (nearly dependent rows; also tried dependency_tolerance %g, %g)",
                stationarityError(p), kStationarityTolerance, last_active_residual_, num_active_,
                kRetryDependencyTolerance, kLastDependencyTolerance));
  }
  return result_;
}

Solver::Attempt Solver::attempt(const Problem& p, const Options& options, bool warm, bool fresh,
                                double dependency_tolerance, int max_iterations) {
  const int n = n_;
  result_.message.clear();
  result_.iterations = 0;
  if (!fresh) {
    // A previous attempt changed J: start again from the factorisation.
    for (int k = 0; k < num_active_; ++k) position_[active_id_[k]] = -1;
    num_active_ = 0;
    num_active_equalities_ = 0;
    factorizeHessian(p);  // succeeded before on the same H
  }
  const double tolerance = options.feasibility_tolerance;
  // Failure messages allocate; a failed warm attempt is retried cold, so it reports none.
  auto report = [&](Status status, auto&& make_message) {
    if (warm) {
      result_.status = status;
    } else {
      fail(status, make_message());
    }
  };

  // Adds a row to the factorisation without moving x; false if it depends on the active rows.
  // Warm-start rows are only a guess, so they are skipped already when nearly dependent.
  const double warm_tolerance = std::max(dependency_tolerance, kWarmDependencyTolerance);
  auto try_add = [&](int id, int sign, bool guess) {
    computeStepBasis(p, id, sign);
    const int tail = n - num_active_;
    const double outside = tail > 0 ? d_.tail(tail).squaredNorm() : 0.0;
    if (tail > 0) {
      z_.noalias() = J_.rightCols(tail) * d_.tail(tail);
    } else {
      z_.setZero();
    }
    const double norm = normalNorm(id);
    if (guess ? isDependent(outside, norm, warm_tolerance, false)
              : isDependent(outside, norm, dependency_tolerance, true)) {
      return false;
    }
    addActive(id, sign, 0.0);
    return true;
  };

  // Equalities are always active. A dependent equality is redundant if consistent with the
  // others (checked at the solution) and makes the problem infeasible otherwise.
  bool any_skipped_equality = false;
  for (int i = 0; i < n_eq_; ++i) {
    skipped_equality_[i] = !try_add(i, 1, false);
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
      try_add(id, sign, true);
    }
  }
  // Closed-form point and multipliers of the current active set; dual feasibility restored by
  // dropping the most negative inequality multiplier until none is left.
  auto restart_from_active_set = [&] {
    computeEqualityConstrainedPoint(p);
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
  };
  if (warm) {
    restart_from_active_set();
  } else {
    computeEqualityConstrainedPoint(p);
  }

  int iterations = 0;
  int id = -1;
  int sign = 1;
  double error = 0.0;
  double active_residual = 0.0;
  int verdict_restarts = 0;
  for (int pass = 0;; ++pass) {
    while (chooseViolated(p, tolerance, &id, &sign)) {
      double new_multiplier = 0.0;
      while (true) {
        if (iterations >= max_iterations) {
          result_.iterations = iterations;
          fillResult(p, Status::kIterationLimit);
          report(Status::kIterationLimit, [&] {
            return format(
                "qp: iteration limit %d reached with %d active rows (last row added: %s %d)",
                max_iterations, num_active_, constraintTypeName(describe(id, sign).type),
                describe(id, sign).index);
          });
          return Attempt::kIterationLimit;
        }
        ++iterations;
        computeStepBasis(p, id, sign);
        computeSteps();
        const int q = num_active_;
        const double outside = q < n ? d_.tail(n - q).squaredNorm() : 0.0;
        // Degenerate (dual) step when the row depends on the active rows in the J metric.
        bool dependent = outside <= dependency_tolerance * dependency_tolerance * d_.squaredNorm();

        // Largest dual step keeping the active inequality multipliers nonnegative.
        double partial_step = kInfinity;
        int blocking = -1;
        for (int k = num_active_equalities_; k < q; ++k) {
          if (r_[k] > 0.0) {
            const double ratio = std::max(u_[k], 0.0) / r_[k];
            if (ratio < partial_step) {
              partial_step = ratio;
              blocking = k;
            }
          }
        }
        if (dependent && blocking < 0 && outside > 0.0 &&
            !isDependent(outside, normalNorm(id), dependency_tolerance, true)) {
          // No row blocks, so this would be infeasible; but with an ill-conditioned H the J
          // metric makes distinct rows look dependent. The row is independent in the original
          // metric: take the primal step if it is moderate (a step far beyond |x| means that the
          // row can only be met at infinity, i.e. the problem is numerically infeasible).
          const double step_length = std::abs(slack(p, id, sign)) / outside * z_.norm();
          dependent = !(step_length <= kMaxRescueStep * std::max(1.0, safeNorm(x_)));
        }
        if (dependent) {
          if (blocking < 0 && verdict_restarts < kMaxVerdictRestarts &&
              activeRowResidual(p, tolerance, false) > 1.0) {
            // The iterate has drifted off its active rows (a walk from far away, |H^-1 g| >>
            // |x*|), so this row may only look violated: judge it again from the closed-form
            // point of the active set (a valid primal-dual pair; the pending row is re-chosen).
            // When the closed form is no closer (ill-conditioned active rows), the verdict
            // stands next time.
            restart_from_active_set();
            ++verdict_restarts;
            if (activeRowResidual(p, tolerance, false) > 1.0)
              verdict_restarts = kMaxVerdictRestarts;
            break;
          }
          if (blocking < 0) {
            // n = N r with r <= 0 on inequalities: the row cannot be satisfied with the others.
            fillResult(p, Status::kInfeasible);
            result_.iterations = iterations;
            result_.active_set.clear();
            result_.active_set.push_back(describe(id, sign));
            const double scale = std::max(1.0, r_.head(q).cwiseAbs().maxCoeff());
            for (int k = 0; k < q; ++k) {
              if (std::abs(r_[k]) > kBlockingRowFraction * scale) {
                result_.active_set.push_back(describe(active_id_[k], active_sign_[k]));
              }
            }
            report(Status::kInfeasible, [&] {
              const ActiveConstraint row = describe(id, sign);
              return format(
                  "qp: infeasible: %s %d (%s side) conflicts with %d active rows (listed in "
                  "active_set)",
                  constraintTypeName(row.type), row.index, sideName(row.side),
                  static_cast<int>(result_.active_set.size()) - 1);
            });
            return Attempt::kInfeasible;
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
    // x and u accumulated over many steps can lose accuracy: with nearly dependent active rows
    // (stationarity), and when the walk started far from x* (|H^-1 g| >> |x*|) it keeps its
    // rounding, ~eps |x_start|, on the active rows, which the loop above never re-checks.
    // Recompute them in closed form on the final active set and resume if that moved anything.
    // (activeRowResidual reads C x from the last chooseViolated; stationarityError may reuse
    // that buffer, so it comes second.)
    active_residual = activeRowResidual(p, tolerance, true);
    error = stationarityError(p);
    if ((error <= kRefreshTolerance && active_residual <= 1.0) || pass == kRefreshPasses) break;
    restart_from_active_set();
  }

  // Skipped (dependent) equalities are checked at the solution, with the scaled tolerance.
  if (any_skipped_equality) {
    const double x_norm = safeNorm(x_);
    for (int i = 0; i < n_eq_; ++i) {
      if (!skipped_equality_[i]) continue;
      const double norm = normalNorm(i);
      const double residual = slack(p, i, 1);
      const double limit = std::max(tolerance * std::max(norm, std::abs(p.b_eq[i])),
                                    kRoundingTolerance * norm * x_norm);
      if (std::abs(residual) > limit) {
        fillResult(p, Status::kInfeasible);
        listEqualityConflict(p, i);
        report(Status::kInfeasible, [&] {
          return format(
              "qp: infeasible: equality row %d is a combination of %d other equality rows "
              "(listed in active_set) but its right-hand side is off by %g",
              i, static_cast<int>(result_.active_set.size()) - 1, residual);
        });
        return Attempt::kInfeasible;
      }
    }
  }
  // Last resort: refine the multipliers on the final active set (R du = J1^T residual).
  for (int refinement = 0; refinement < 3 && error > kRefreshTolerance && num_active_ > 0;
       ++refinement) {
    const int q = num_active_;
    auto du = r_.head(q);
    du.noalias() = J_.leftCols(q).transpose() * work_;
    R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(du);
    u_.head(q) += du;
    const double refined = stationarityError(p);
    if (!(refined < error)) {  // no progress: keep the previous multipliers
      u_.head(q) -= du;
      error = stationarityError(p);
      break;
    }
    error = refined;
  }
  fillResult(p, Status::kOptimal, true);  // stationarityError left H x in normal_
  last_active_residual_ = active_residual;
  if (error > kStationarityTolerance || active_residual > 1.0) {  // also: x not finite
    result_.status = Status::kIterationLimit;
    return Attempt::kInaccurate;
  }
  return Attempt::kOptimal;
}

}  // namespace jolt::qp
