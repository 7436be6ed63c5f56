// Dense strictly convex QP solver: Goldfarb-Idnani dual active-set method.
//
// The solver starts from the unconstrained minimum (or from a warm-start active set), and adds
// the most violated row at each step while keeping the multipliers dual feasible, dropping rows
// whose multiplier would turn negative. The active-set factorisation J = L^-T Q (H = L L^T,
// J^T N = [R; 0] for the active normals N) is updated on each add (one Householder reflection of
// the inactive columns) and drop (Givens rotations restoring the triangle of R).
// Two-sided rows are one row with a side flag; bounds are rows of the identity and cost no
// matrix-vector products.
//
// Usage (one control cycle):
//   jolt::qp::Solver solver(n, n_eq, n_ineq);          // allocates everything, once
//   jolt::qp::Problem problem(n, n_eq, n_ineq);        // fill H, g, C, l, u, ... each cycle
//   const jolt::qp::Result& cold = solver.solve(problem);
//   const jolt::qp::Result& warm = solver.solve(problem, options, solver.result().active_set);
//
// After construction, solve() does not touch the heap unless it fails (the failure message is a
// std::string).
#ifndef JOLT_QP_SOLVER_H_
#define JOLT_QP_SOLVER_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "jolt/qp/problem.h"

namespace jolt::qp {

class Solver {
 public:
  Solver() : Solver(0, 0, 0) {}
  // Preallocates the workspace for problems with these sizes (bounds on all n variables are
  // always supported).
  Solver(int n, int n_eq, int n_ineq);
  void resize(int n, int n_eq, int n_ineq);

  int numVariables() const { return n_; }
  int numEqualities() const { return n_eq_; }
  int numInequalities() const { return n_ineq_; }

  // Cold start from the unconstrained minimum. The returned reference stays valid until the next
  // call to solve() or resize().
  const Result& solve(const Problem& problem, const Options& options = Options());

  // Warm start: the rows of `warm_start` (typically the previous result's active_set, which may
  // be passed directly) are made active first, skipping rows that are out of range, duplicated,
  // on an infinite side or linearly dependent; rows whose multiplier then has the wrong sign are
  // dropped. The answer is the same optimum as a cold start, usually in far fewer steps; a warm
  // solve that does not end optimal is repeated cold, so a bad guess never changes the status.
  const Result& solve(const Problem& problem, const Options& options,
                      const std::vector<ActiveConstraint>& warm_start);

  const Result& result() const { return result_; }

 private:
  // Constraint ids: [0, n_eq) equalities, [n_eq, n_eq + n_ineq) inequalities, then n bounds.
  // A row enters the active set as n^T x >= b with normal n = sign * row: sign +1 for equalities
  // and lower sides, -1 for upper sides. Its internal multiplier is then >= 0 for inequalities.
  // Outcome of one attempt; kInaccurate: the final KKT check failed (numerically dependent
  // active rows), the caller retries with a larger dependency tolerance.
  enum class Attempt : std::uint8_t { kOptimal, kInfeasible, kIterationLimit, kInaccurate };
  const Result& solveImpl(const Problem& problem, const Options& options, bool warm);
  // `fresh`: J is the factor of H with no active rows (otherwise it is recomputed).
  Attempt attempt(const Problem& problem, const Options& options, bool warm, bool fresh,
                  double dependency_tolerance, int max_iterations);
  bool validate(const Problem& problem, const Options& options);
  bool factorizeHessian(const Problem& problem);
  void computeStepBasis(const Problem& problem, int id, int sign);  // d_ = J^T n
  void computeSteps();                                              // z_, r_ from d_
  double slack(const Problem& problem, int id, int sign) const;     // n^T x - b
  double rightHandSide(const Problem& problem, int id, int sign) const;
  // Needs d_ = J^T n and z_ = J2 d2 for the current J.
  // Whether the row of d_ / z_ (norm `normal_norm`, `outside` = |d2|^2) depends on the active
  // rows: its J-metric part outside the active subspace and/or (`require_both`) the cosine
  // between the row and its primal step z are below `tolerance`.
  bool isDependent(double outside, double normal_norm, double tolerance, bool require_both) const;
  double normalNorm(int id) const;  // Euclidean norm of row `id`
  // Relative stationarity residual |H x + g - N u|_inf / (max(|H x|_inf, |g|_inf) +
  // kMultiplierWeight max_k |u_k| |n_k|); leaves H x in normal_ and the residual in work_.
  double stationarityError(const Problem& problem);
  // Largest |n^T x - b| of the active rows (sides) divided by what the feasibility rule allows
  // (Options::feasibility_tolerance); <= 1 when every active row holds, inf when x is not
  // finite. `cx_ready`: C x is in cx_ and |x| in x_norm_ (right after a chooseViolated at the
  // current x), else they are computed.
  double activeRowResidual(const Problem& problem, double tolerance, bool cx_ready) const;
  // Equality rows the skipped equality `id` is a combination of (into result_.active_set).
  void listEqualityConflict(const Problem& problem, int id);
  void addActive(int id, int sign, double multiplier);
  void dropActive(int position);
  void rotateColumns(int first, int second, double cosine, double sine);
  void computeEqualityConstrainedPoint(const Problem& problem);  // x_, u_ for the active set
  bool chooseViolated(const Problem& problem, double tolerance, int* id, int* sign);
  // hx_ready: normal_ holds H x (objective without another product).
  void fillResult(const Problem& problem, Status status, bool hx_ready = false);
  void fail(Status status, std::string message);
  ActiveConstraint describe(int id, int sign) const;

  int n_ = 0;
  int n_eq_ = 0;
  int n_ineq_ = 0;
  int bound_offset_ = 0;  // n_eq + n_ineq
  int num_active_ = 0;
  int num_active_equalities_ = 0;

  Eigen::MatrixXd J_;  // n x n, L^-T Q
  Eigen::MatrixXd R_;  // n x n, upper triangular in its leading num_active_ columns
  Eigen::VectorXd d_;
  Eigen::VectorXd z_;  // primal step direction
  Eigen::VectorXd r_;  // dual step direction (active multipliers)
  Eigen::VectorXd u_;  // active multipliers, internal sign
  Eigen::VectorXd x_;
  Eigen::VectorXd normal_;
  Eigen::VectorXd work_;
  Eigen::VectorXd cx_;                // C x
  double x_norm_ = 0.0;               // |x| at the last chooseViolated
  Eigen::VectorXd row_norm_inverse_;  // 1 / |C_i|
  Eigen::VectorXd normal_norm_eq_;    // |A_eq_i| (1 for a zero row)
  std::vector<int> active_id_;
  std::vector<signed char> active_sign_;
  std::vector<int> position_;  // id -> position in the active set, -1 when inactive
  std::vector<char> skipped_equality_;
  std::vector<ActiveConstraint> warm_buffer_;
  double last_active_residual_ = 0.0;  // activeRowResidual of the last attempt's optimum
  Result result_;
};

}  // namespace jolt::qp

#endif  // JOLT_QP_SOLVER_H_
