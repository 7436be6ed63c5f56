// Soft inequality rows: slack variables with a penalty, as used by the MPC for the constraints it
// may violate (CBF distances, CoM half-planes) when the hard problem would be infeasible.
//
// For each soft row i of C with slack s_k >= 0 (variable n + k of the softened problem):
//   l_i - s_k <= C_i x <= u_i + s_k,   objective += 1/2 w_quadratic s_k^2 + w_linear s_k.
// A large linear weight makes the penalty exact (s_k = 0 whenever the hard row can be met and
// the weight exceeds the row's multiplier); the quadratic weight must be > 0 to keep H positive
// definite.
#ifndef JOLT_QP_SOFT_CONSTRAINTS_H_
#define JOLT_QP_SOFT_CONSTRAINTS_H_

#include <string>
#include <vector>

#include "jolt/qp/problem.h"

namespace jolt::qp {

struct SoftConstraint {
  int row = 0;                    // row of Problem::C
  double quadratic_weight = 1e3;  // > 0
  double linear_weight = 0.0;     // >= 0
};

// The softened problem and how to map it back to the hard one.
struct SoftenedProblem {
  Problem problem;  // n + k variables; first n rows of C are the hard problem's rows
  int num_original_variables = 0;
  // soft_rows[k] is the hard row softened by slack variable num_original_variables + k.
  std::vector<int> soft_rows;
  // A two-sided soft row needs two rows (the slack enters with opposite signs): row
  // soft_rows[k] keeps the upper side and row lower_side_rows[k] (appended after the hard rows)
  // holds the lower side. -1 when row soft_rows[k] itself holds the only finite side.
  std::vector<int> lower_side_rows;
};

// Builds `softened` from `hard`. Returns false (and sets *error if given) on invalid input:
// inconsistent sizes of `hard` (including x_lower / x_upper not of size n or 0), a row out of
// range or listed twice, a non-positive quadratic weight, a negative or non-finite weight; the
// contents of `softened` are then unspecified. Reusing the same `softened` for problems of the
// same shape does not allocate (only a failure's message does).
bool softenConstraints(const Problem& hard, const std::vector<SoftConstraint>& soft,
                       SoftenedProblem* softened, std::string* error = nullptr);

}  // namespace jolt::qp

#endif  // JOLT_QP_SOFT_CONSTRAINTS_H_
