#include "jolt/qp/soft_constraints.h"

#include <cmath>
#include <limits>
#include <string>

namespace jolt::qp {
namespace {
constexpr double kInfinity = std::numeric_limits<double>::infinity();
}  // namespace

bool softenConstraints(const Problem& hard, const std::vector<SoftConstraint>& soft,
                       SoftenedProblem* softened, std::string* error) {
  const int n = hard.numVariables();
  const int m = hard.numInequalities();
  const int n_eq = hard.numEqualities();
  const int k_soft = static_cast<int>(soft.size());
  auto reject = [&](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (hard.H.rows() != n || hard.H.cols() != n || hard.C.rows() != m ||
      (m > 0 && hard.C.cols() != n) || hard.u.size() != m ||
      (n_eq > 0 && (hard.A_eq.rows() != n_eq || hard.A_eq.cols() != n))) {
    return reject("qp: softenConstraints: inconsistent problem sizes");
  }
  for (const Eigen::VectorXd* bound : {&hard.x_lower, &hard.x_upper}) {
    if (bound->size() != 0 && bound->size() != n) {
      return reject(std::string("qp: softenConstraints: ") +
                    (bound == &hard.x_lower ? "x_lower" : "x_upper") + " has size " +
                    std::to_string(bound->size()) + ", expected " + std::to_string(n) +
                    " or 0 (no bounds)");
    }
  }
  // Duplicate detection without a per-call allocation: lower_side_rows (resized to k_soft below)
  // serves as the row -> "listed" marker; its capacity is kept across calls.
  std::vector<int>& seen = softened->lower_side_rows;
  seen.assign(m, 0);
  int extra_rows = 0;
  for (int k = 0; k < k_soft; ++k) {
    const SoftConstraint& s = soft[k];
    if (s.row < 0 || s.row >= m) {
      return reject("qp: softenConstraints: soft row " + std::to_string(s.row) +
                    " is out of range [0, " + std::to_string(m) + ")");
    }
    if (seen[s.row]) {
      return reject("qp: softenConstraints: row " + std::to_string(s.row) + " listed twice");
    }
    seen[s.row] = 1;
    if (!(s.quadratic_weight > 0.0) || !std::isfinite(s.quadratic_weight) ||
        !(s.linear_weight >= 0.0) || !std::isfinite(s.linear_weight)) {
      return reject("qp: softenConstraints: row " + std::to_string(s.row) +
                    " has invalid weights (quadratic " + std::to_string(s.quadratic_weight) +
                    " must be > 0, linear " + std::to_string(s.linear_weight) + " >= 0)");
    }
    if (std::isfinite(hard.l[s.row]) && std::isfinite(hard.u[s.row])) ++extra_rows;
  }

  const int n_total = n + k_soft;
  const int m_total = m + extra_rows;
  Problem& p = softened->problem;
  softened->num_original_variables = n;
  softened->soft_rows.resize(k_soft);
  softened->lower_side_rows.resize(k_soft);

  p.hessian_is_cholesky_factor = hard.hessian_is_cholesky_factor;
  p.H.setZero(n_total, n_total);
  p.H.topLeftCorner(n, n) = hard.H;
  p.g.resize(n_total);
  p.g.head(n) = hard.g;
  p.A_eq.setZero(n_eq, n_total);
  if (n_eq > 0) p.A_eq.leftCols(n) = hard.A_eq;
  p.b_eq = hard.b_eq;
  p.C.setZero(m_total, n_total);
  if (m > 0) p.C.topLeftCorner(m, n) = hard.C;
  p.l.resize(m_total);
  p.u.resize(m_total);
  p.l.head(m) = hard.l;
  p.u.head(m) = hard.u;
  p.x_lower.resize(n_total);
  p.x_upper.resize(n_total);
  if (hard.x_lower.size() != 0) {
    p.x_lower.head(n) = hard.x_lower;
  } else {
    p.x_lower.head(n).setConstant(-kInfinity);
  }
  if (hard.x_upper.size() != 0) {
    p.x_upper.head(n) = hard.x_upper;
  } else {
    p.x_upper.head(n).setConstant(kInfinity);
  }
  p.x_lower.tail(k_soft).setZero();
  p.x_upper.tail(k_soft).setConstant(kInfinity);

  int next_row = m;
  for (int k = 0; k < k_soft; ++k) {
    const SoftConstraint& s = soft[k];
    const int slack = n + k;
    const int i = s.row;
    // With H given as its factor R (H = R^T R), the slack block of R is sqrt(w).
    p.H(slack, slack) =
        hard.hessian_is_cholesky_factor ? std::sqrt(s.quadratic_weight) : s.quadratic_weight;
    p.g[slack] = s.linear_weight;
    softened->soft_rows[k] = i;
    softened->lower_side_rows[k] = -1;
    const bool lower_finite = std::isfinite(hard.l[i]);
    const bool upper_finite = std::isfinite(hard.u[i]);
    if (upper_finite) {
      p.C(i, slack) = -1.0;  // C_i x - s <= u_i
      if (lower_finite) {
        p.l[i] = -kInfinity;
        p.C.row(next_row).head(n) = hard.C.row(i);
        p.C(next_row, slack) = 1.0;  // C_i x + s >= l_i
        p.l[next_row] = hard.l[i];
        p.u[next_row] = kInfinity;
        softened->lower_side_rows[k] = next_row;
        ++next_row;
      }
    } else if (lower_finite) {
      p.C(i, slack) = 1.0;
    }
  }
  return true;
}

}  // namespace jolt::qp
