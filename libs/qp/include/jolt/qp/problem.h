// Problem, options and result types of the dense QP solver.
//
//   minimise    1/2 x^T H x + g^T x
//   subject to  A_eq x = b_eq
//               l <= C x <= u              (either side may be -inf / +inf)
//               x_lower <= x <= x_upper    (either side may be -inf / +inf)
//
// H must be symmetric positive definite. It can instead be given as an upper-triangular factor R
// with H = R^T R (set `hessian_is_cholesky_factor`), so a least-squares task stack
// min 1/2 |R x - r|^2 can pass R directly (g = -R^T r) and the solver skips the factorisation.
//
// Multiplier sign convention (y_eq, y_ineq, y_bounds in Result): the stationarity condition is
//
//   H x + g + A_eq^T y_eq + C^T y_ineq + y_bounds = 0,
//
// so a multiplier is positive when the upper side of its row is active, negative when the lower
// side is active and zero when the row is inactive. Equality multipliers have either sign.
#ifndef JOLT_QP_PROBLEM_H_
#define JOLT_QP_PROBLEM_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace jolt::qp {

enum class Status : std::uint8_t {
  kOptimal,     // x satisfies the KKT conditions within the tolerances.
  kInfeasible,  // No x satisfies the constraints; active_set lists the conflicting rows.
  // Options::max_iterations reached, or (message "qp: numerical failure: ...") the final
  // stationarity or active-row check failed even after the retries (nearly dependent active
  // rows), or the minimiser -H^-1 g overflows the doubles; x is not optimal (and may be
  // infeasible).
  kIterationLimit,
  kInvalidInput,  // Wrong sizes, NaN/inf data, l > u, H not positive definite, ...
};

// "optimal", "infeasible", "iteration_limit", "invalid_input".
const char* statusName(Status status);

// Which block of the problem a constraint row belongs to.
enum class ConstraintType : std::uint8_t { kEquality, kInequality, kBound };

// Which side of a row is active. Equality rows always report kEqual.
enum class Side : std::uint8_t { kEqual, kLower, kUpper };

const char* constraintTypeName(ConstraintType type);  // "equality", "inequality", "bound"
const char* sideName(Side side);                      // "equal", "lower", "upper"

// One active row: `index` is the row of A_eq / C, or the variable index for a bound.
struct ActiveConstraint {
  ConstraintType type = ConstraintType::kInequality;
  int index = 0;
  Side side = Side::kLower;

  bool operator==(const ActiveConstraint& other) const {
    return type == other.type && index == other.index && side == other.side;
  }
  bool operator!=(const ActiveConstraint& other) const { return !(*this == other); }
};

struct Problem {
  Problem() = default;
  // Sizes every member: H = identity, zero g / A_eq / b_eq / C, l = -inf, u = +inf and, when
  // `with_bounds`, x_lower = -inf, x_upper = +inf (otherwise the bound vectors are empty).
  Problem(int n, int n_eq, int n_ineq, bool with_bounds = true);
  void resize(int n, int n_eq, int n_ineq, bool with_bounds = true);

  int numVariables() const { return static_cast<int>(g.size()); }
  int numEqualities() const { return static_cast<int>(b_eq.size()); }
  int numInequalities() const { return static_cast<int>(l.size()); }
  bool hasBounds() const { return x_lower.size() != 0 || x_upper.size() != 0; }

  // n x n. Symmetric; or, with hessian_is_cholesky_factor, upper triangular R with H = R^T R
  // (its strictly lower part is ignored).
  Eigen::MatrixXd H;
  bool hessian_is_cholesky_factor = false;
  Eigen::VectorXd g;        // n
  Eigen::MatrixXd A_eq;     // n_eq x n
  Eigen::VectorXd b_eq;     // n_eq
  Eigen::MatrixXd C;        // n_ineq x n
  Eigen::VectorXd l;        // n_ineq, -inf allowed
  Eigen::VectorXd u;        // n_ineq, +inf allowed
  Eigen::VectorXd x_lower;  // n, or empty for no bounds; -inf allowed
  Eigen::VectorXd x_upper;  // n, or empty for no bounds; +inf allowed
};

struct Options {
  // Maximum number of primal/dual steps. 0 selects 10 * (n + n_eq + n_ineq + n_bounds) + 10.
  int max_iterations = 0;
  // A row n^T x >= b (a side of an equality, inequality or bound row) counts as violated when
  // its violation, divided by |n|, exceeds max(feasibility_tolerance * max(1, |b| / |n|),
  // 32 eps |x|) (Euclidean norms): the residual of a dependent row at a vertex grows with |b|,
  // the rounding of n^T x with |x|. The returned x satisfies every row to this tolerance, and
  // its active rows with equality (|n^T x - b| within the same bound) whatever |H^-1 g| is.
  double feasibility_tolerance = 1e-9;
  // A row n is linearly dependent on the active rows N in the J metric when the part of J^T n
  // outside the active subspace is at most this times |J^T n| (J = L^-T Q, H = L L^T), and in
  // the original metric when n^T z <= this * |n| |z| for its primal step z (z is orthogonal to
  // N). Equalities are skipped as dependent only if both hold; in the main loop the J test
  // decides, except that a row independent in the original metric is not declared infeasible
  // while its primal step is moderate. An optimum that fails the final stationarity check is
  // solved again with this raised to 1e-8 and 1e-6. See docs/qp.md, "Tolerances".
  double dependency_tolerance = 1e-10;
  // H is rejected when |H(i,j) - H(j,i)| > symmetry_tolerance * max |H|.
  double symmetry_tolerance = 1e-9;
};

struct Result {
  Status status = Status::kInvalidInput;
  // Empty on success (so the hot path does not allocate); explains the failure otherwise.
  std::string message;
  int iterations = 0;      // primal/dual steps of the main loop (warm-start setup not counted)
  double objective = 0.0;  // 1/2 x^T H x + g^T x at x (valid for kOptimal)
  Eigen::VectorXd x;
  Eigen::VectorXd y_eq;      // multipliers, sign convention in the file comment
  Eigen::VectorXd y_ineq;    // > 0: upper side active, < 0: lower side active
  Eigen::VectorXd y_bounds;  // > 0: x_upper active, < 0: x_lower active; zero without bounds
  // kOptimal: the active rows (linearly independent), equalities first, in the order added; pass
  // it back to Solver::solve to warm start the next solve.
  // kInfeasible: the conflicting rows (the row that could not be added first, then the active
  // rows it depends on; for an inconsistent equality, the equality rows it is a combination
  // of).
  std::vector<ActiveConstraint> active_set;
};

}  // namespace jolt::qp

#endif  // JOLT_QP_PROBLEM_H_
