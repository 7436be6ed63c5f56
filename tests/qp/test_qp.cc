#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>

#include "jolt/qp/hierarchical.h"
#include "jolt/qp/problem.h"
#include "jolt/qp/soft_constraints.h"
#include "jolt/qp/solver.h"
#include "jolt/test_assets/counting_allocator.h"

// The counting global allocator proves that solve() does not touch the heap.

namespace jolt::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kKktTolerance = 1e-8;

struct RandomSpec {
  int n = 5;
  int n_eq = 0;
  int n_ineq = 10;
  bool bounds = true;
  double gradient_scale = 5.0;
};

// Feasible by construction: every row is satisfied at a random point x0. Rows are a mix of
// two-sided, one-sided, free and (rarely) l == u, so that a good share end active.
Problem randomProblem(const RandomSpec& spec, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int n = spec.n;
  Problem p(n, spec.n_eq, spec.n_ineq, spec.bounds);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < M.size(); ++i) M(i) = normal(rng);
  p.H = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i) p.g[i] = spec.gradient_scale * normal(rng);
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) x0[i] = 2.0 * uniform(rng) - 1.0;
  for (int i = 0; i < p.A_eq.size(); ++i) p.A_eq(i) = normal(rng);
  p.b_eq = p.A_eq * x0;
  for (int i = 0; i < p.C.size(); ++i) p.C(i) = normal(rng);
  const Eigen::VectorXd cx = p.C * x0;
  for (int i = 0; i < spec.n_ineq; ++i) {
    const double kind = uniform(rng);
    const double lower = cx[i] - 0.5 * uniform(rng);
    const double upper = cx[i] + 0.5 * uniform(rng);
    if (kind < 0.6) {
      p.l[i] = lower;
      p.u[i] = upper;
    } else if (kind < 0.75) {
      p.u[i] = upper;
    } else if (kind < 0.9) {
      p.l[i] = lower;
    } else if (kind < 0.95) {
      p.l[i] = p.u[i] = cx[i];
    }  // else free row
  }
  if (spec.bounds) {
    for (int k = 0; k < n; ++k) {
      if (uniform(rng) < 0.8) p.x_lower[k] = x0[k] - uniform(rng);
      if (uniform(rng) < 0.8) p.x_upper[k] = x0[k] + uniform(rng);
    }
  }
  return p;
}

double sideValue(const Eigen::VectorXd& bound, int k, double fallback) {
  return bound.size() ? bound[k] : fallback;
}

// Checks primal feasibility, stationarity, dual sign and complementarity, and that the active
// set agrees with the multipliers.
::testing::AssertionResult satisfiesKkt(const Problem& p, const Result& r,
                                        double tol = kKktTolerance) {
  if (r.status != Status::kOptimal) {
    return ::testing::AssertionFailure() << "status " << statusName(r.status) << ": " << r.message;
  }
  const int n = p.numVariables();
  const Eigen::VectorXd& x = r.x;
  Eigen::MatrixXd H = p.H;
  if (p.hessian_is_cholesky_factor) {
    const Eigen::MatrixXd factor = p.H.triangularView<Eigen::Upper>();
    H = factor.transpose() * factor;
  }
  Eigen::VectorXd stationarity = H * x + p.g;
  if (p.numEqualities() > 0) stationarity += p.A_eq.transpose() * r.y_eq;
  if (p.numInequalities() > 0) stationarity += p.C.transpose() * r.y_ineq;
  stationarity += r.y_bounds;
  const double scale = 1.0 + (H * x).cwiseAbs().maxCoeff() + p.g.cwiseAbs().maxCoeff();
  if (stationarity.cwiseAbs().maxCoeff() > tol * scale) {
    return ::testing::AssertionFailure()
           << "stationarity residual " << stationarity.cwiseAbs().maxCoeff();
  }
  for (int i = 0; i < p.numEqualities(); ++i) {
    const double residual = p.A_eq.row(i).dot(x) - p.b_eq[i];
    if (std::abs(residual) > tol) {
      return ::testing::AssertionFailure() << "equality " << i << " residual " << residual;
    }
  }
  auto check_row = [&](const char* what, int i, double value, double lower, double upper,
                       double y) -> ::testing::AssertionResult {
    if (value < lower - tol || value > upper + tol) {
      return ::testing::AssertionFailure() << what << " " << i << " value " << value << " outside ["
                                           << lower << ", " << upper << "]";
    }
    if (y > 0.0 && (!std::isfinite(upper) || y * (upper - value) > tol)) {
      return ::testing::AssertionFailure() << what << " " << i << " multiplier " << y
                                           << " > 0 but upper side gap " << upper - value;
    }
    if (y < 0.0 && (!std::isfinite(lower) || -y * (value - lower) > tol)) {
      return ::testing::AssertionFailure() << what << " " << i << " multiplier " << y
                                           << " < 0 but lower side gap " << value - lower;
    }
    return ::testing::AssertionSuccess();
  };
  const Eigen::VectorXd cx = p.C * x;
  for (int i = 0; i < p.numInequalities(); ++i) {
    auto ok = check_row("inequality", i, cx[i], p.l[i], p.u[i], r.y_ineq[i]);
    if (!ok) return ok;
  }
  for (int k = 0; k < n; ++k) {
    auto ok = check_row("bound", k, x[k], sideValue(p.x_lower, k, -kInf),
                        sideValue(p.x_upper, k, kInf), r.y_bounds[k]);
    if (!ok) return ok;
  }
  for (const ActiveConstraint& c : r.active_set) {
    double value = 0.0;
    double target = 0.0;
    if (c.type == ConstraintType::kEquality) continue;
    if (c.type == ConstraintType::kInequality) {
      value = cx[c.index];
      target = c.side == Side::kLower ? p.l[c.index] : p.u[c.index];
    } else {
      value = x[c.index];
      target = c.side == Side::kLower ? sideValue(p.x_lower, c.index, -kInf)
                                      : sideValue(p.x_upper, c.index, kInf);
    }
    if (std::abs(value - target) > tol) {
      return ::testing::AssertionFailure()
             << "active " << constraintTypeName(c.type) << " " << c.index << " " << sideName(c.side)
             << " has gap " << value - target;
    }
  }
  return ::testing::AssertionSuccess();
}

TEST(QpSolver, StatusAndNameStrings) {
  EXPECT_STREQ(statusName(Status::kOptimal), "optimal");
  EXPECT_STREQ(statusName(Status::kInfeasible), "infeasible");
  EXPECT_STREQ(statusName(Status::kIterationLimit), "iteration_limit");
  EXPECT_STREQ(statusName(Status::kInvalidInput), "invalid_input");
  EXPECT_STREQ(constraintTypeName(ConstraintType::kBound), "bound");
  EXPECT_STREQ(sideName(Side::kUpper), "upper");
}

TEST(QpSolver, UnconstrainedMinimum) {
  std::mt19937 rng(1);
  RandomSpec spec{6, 0, 0, false};
  const Problem p = randomProblem(spec, rng);
  Solver solver(6, 0, 0);
  const Result& r = solver.solve(p);
  ASSERT_EQ(r.status, Status::kOptimal) << r.message;
  const Eigen::VectorXd expected = -p.H.llt().solve(p.g);
  EXPECT_LT((r.x - expected).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_TRUE(r.active_set.empty());
  EXPECT_NEAR(r.objective, 0.5 * r.x.dot(p.H * r.x) + p.g.dot(r.x), 1e-12);
}

// One variable: min 1/2 x^2 - 2 x, whose unconstrained minimum is x = 2.
TEST(QpSolver, MultiplierSignConvention) {
  Problem p(1, 0, 1);
  p.g[0] = -2.0;
  p.C(0, 0) = 1.0;
  p.u[0] = 1.0;  // upper side blocks: x = 1, y = +1
  Solver solver(1, 0, 1);
  const Result& upper = solver.solve(p);
  ASSERT_EQ(upper.status, Status::kOptimal);
  EXPECT_NEAR(upper.x[0], 1.0, 1e-14);
  EXPECT_NEAR(upper.y_ineq[0], 1.0, 1e-14);
  ASSERT_EQ(upper.active_set.size(), 1u);
  EXPECT_EQ(upper.active_set[0], (ActiveConstraint{ConstraintType::kInequality, 0, Side::kUpper}));

  p.u[0] = kInf;
  p.l[0] = 3.0;  // lower side blocks: x = 3, y = -1
  const Result& lower = solver.solve(p);
  EXPECT_NEAR(lower.x[0], 3.0, 1e-14);
  EXPECT_NEAR(lower.y_ineq[0], -1.0, 1e-14);
  EXPECT_EQ(lower.active_set[0].side, Side::kLower);

  p.l[0] = -kInf;
  p.x_upper[0] = 0.5;  // bound: x = 0.5, y = +1.5
  const Result& bound = solver.solve(p);
  EXPECT_NEAR(bound.x[0], 0.5, 1e-14);
  EXPECT_NEAR(bound.y_bounds[0], 1.5, 1e-14);
  EXPECT_EQ(bound.active_set[0], (ActiveConstraint{ConstraintType::kBound, 0, Side::kUpper}));
}

TEST(QpSolver, RandomFeasibleProblemsSatisfyKkt) {
  std::mt19937 rng(42);
  Solver solver;
  int solved = 0;
  const int sizes[] = {1, 2, 3, 4, 5, 7, 10, 14, 20, 30};
  for (int n : sizes) {
    for (int trial = 0; trial < 500; ++trial) {
      RandomSpec spec;
      spec.n = n;
      spec.n_eq = trial % 3 == 0 ? static_cast<int>(rng() % (n / 2 + 1)) : 0;
      spec.n_ineq = static_cast<int>(rng() % (3 * n + 2));
      spec.bounds = trial % 2 == 0;
      spec.gradient_scale = trial % 4 == 0 ? 50.0 : 5.0;
      const Problem p = randomProblem(spec, rng);
      solver.resize(spec.n, spec.n_eq, spec.n_ineq);
      const Result& r = solver.solve(p);
      ASSERT_TRUE(satisfiesKkt(p, r)) << "n=" << n << " trial " << trial;
      ++solved;
    }
  }
  EXPECT_EQ(solved, 5000);
}

TEST(QpSolver, MpcSizedProblemSatisfiesKkt) {
  std::mt19937 rng(7);
  RandomSpec spec{140, 0, 600, true, 20.0};
  const Problem p = randomProblem(spec, rng);
  Solver solver(140, 0, 600);
  const Result& r = solver.solve(p);
  ASSERT_TRUE(satisfiesKkt(p, r));
  EXPECT_GT(r.active_set.size(), 20u);
}

TEST(QpSolver, EqualityOnlyMatchesKktSystem) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 2 + trial % 12;
    const int n_eq = 1 + trial % n;
    RandomSpec spec{n, n_eq, 0, false};
    const Problem p = randomProblem(spec, rng);
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + n_eq, n + n_eq);
    kkt.topLeftCorner(n, n) = p.H;
    kkt.topRightCorner(n, n_eq) = p.A_eq.transpose();
    kkt.bottomLeftCorner(n_eq, n) = p.A_eq;
    Eigen::VectorXd rhs(n + n_eq);
    rhs << -p.g, p.b_eq;
    const Eigen::VectorXd solution = kkt.fullPivLu().solve(rhs);
    Solver solver(n, n_eq, 0);
    const Result& r = solver.solve(p);
    ASSERT_TRUE(satisfiesKkt(p, r));
    EXPECT_LT((r.x - solution.head(n)).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((r.y_eq - solution.tail(n_eq)).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_EQ(static_cast<int>(r.active_set.size()), n_eq);
  }
}

TEST(QpSolver, BoundsOnlyWithDiagonalHessianIsClamping) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 20;
    Problem p(n, 0, 0);
    for (int k = 0; k < n; ++k) {
      p.H(k, k) = 0.5 + std::abs(uniform(rng));
      p.g[k] = uniform(rng);
      const double a = uniform(rng);
      const double b = uniform(rng);
      p.x_lower[k] = std::min(a, b);
      p.x_upper[k] = trial % 5 == 0 ? kInf : std::max(a, b);
    }
    Solver solver(n, 0, 0);
    const Result& r = solver.solve(p);
    ASSERT_TRUE(satisfiesKkt(p, r));
    for (int k = 0; k < n; ++k) {
      const double free_minimum = -p.g[k] / p.H(k, k);
      EXPECT_NEAR(r.x[k], std::clamp(free_minimum, p.x_lower[k], p.x_upper[k]), 1e-12);
    }
  }
}

TEST(QpSolver, CholeskyFactorInputMatchesHessianInput) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    RandomSpec spec{3 + trial % 15, trial % 2, 20, true};
    const Problem p = randomProblem(spec, rng);
    Problem factored = p;
    factored.H = p.H.llt().matrixU();
    factored.hessian_is_cholesky_factor = true;
    Solver solver(spec.n, spec.n_eq, spec.n_ineq);
    const Eigen::VectorXd x = solver.solve(p).x;
    const Result& r = solver.solve(factored);
    ASSERT_TRUE(satisfiesKkt(factored, r));
    EXPECT_LT((r.x - x).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(QpSolver, FactorWithNegativeDiagonalAndOneSidedBounds) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 50; ++trial) {
    RandomSpec spec{2 + trial % 10, 0, 10, true};
    Problem p = randomProblem(spec, rng);
    p.x_upper.resize(0);  // lower bounds only
    Problem factored = p;
    Eigen::MatrixXd R = p.H.llt().matrixU();
    for (int i = 0; i < R.rows(); i += 2) R.row(i) *= -1.0;  // as a QR may return it
    factored.H = R;
    factored.hessian_is_cholesky_factor = true;
    Solver solver(spec.n, 0, 10);
    const Eigen::VectorXd x = solver.solve(p).x;
    ASSERT_TRUE(satisfiesKkt(p, solver.result()));
    const Result& r = solver.solve(factored);
    ASSERT_TRUE(satisfiesKkt(factored, r));
    EXPECT_LT((r.x - x).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(QpSolver, IllConditionedHessian) {
  std::mt19937 rng(43);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 4 + trial % 12;
    RandomSpec spec{n, trial % 2, 2 * n, true};
    Problem p = randomProblem(spec, rng);
    // Eigenvalues from 1e-4 to 1e2 (condition number 1e6).
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(p.H).householderQ();
    Eigen::VectorXd eigenvalues(n);
    for (int k = 0; k < n; ++k) eigenvalues[k] = std::pow(10.0, -4.0 + 6.0 * k / (n - 1));
    p.H = Q * eigenvalues.asDiagonal() * Q.transpose();
    p.H = 0.5 * (p.H + p.H.transpose()).eval();
    Solver solver(n, spec.n_eq, spec.n_ineq);
    ASSERT_TRUE(satisfiesKkt(p, solver.solve(p))) << "trial " << trial;
  }
}

TEST(QpSolver, EmptyProblem) {
  Solver solver(0, 0, 0);
  const Result& r = solver.solve(Problem(0, 0, 0));
  EXPECT_EQ(r.status, Status::kOptimal) << r.message;
  EXPECT_EQ(r.x.size(), 0);
}

TEST(QpSolver, WarmStartGivesColdStartAnswerOnDriftingData) {
  std::mt19937 rng(13);
  std::normal_distribution<double> noise(0.0, 1e-3);
  long warm_iterations = 0;
  long cold_iterations = 0;
  for (int sequence = 0; sequence < 60; ++sequence) {
    RandomSpec spec{4 + sequence % 20, sequence % 3, 3 * (4 + sequence % 20), sequence % 2 == 0};
    Problem p = randomProblem(spec, rng);
    Solver warm_solver(spec.n, spec.n_eq, spec.n_ineq);
    Solver cold_solver(spec.n, spec.n_eq, spec.n_ineq);
    warm_solver.solve(p);
    for (int step = 0; step < 20; ++step) {
      for (int i = 0; i < p.g.size(); ++i) p.g[i] += noise(rng);
      for (int i = 0; i < p.l.size(); ++i) {
        const double shift = noise(rng);
        p.l[i] += shift;  // infinite sides stay infinite
        p.u[i] += shift;
      }
      const Result& cold = cold_solver.solve(p);
      const Result& warm = warm_solver.solve(p, Options(), warm_solver.result().active_set);
      ASSERT_TRUE(satisfiesKkt(p, warm)) << "sequence " << sequence << " step " << step;
      ASSERT_EQ(cold.status, Status::kOptimal);
      EXPECT_LT((warm.x - cold.x).cwiseAbs().maxCoeff(), 1e-8);
      EXPECT_LT((warm.y_ineq - cold.y_ineq).cwiseAbs().maxCoeff(), 1e-6);
      warm_iterations += warm.iterations;
      cold_iterations += cold.iterations;
    }
  }
  // Warm starts must save most of the work on slowly drifting data.
  EXPECT_LT(warm_iterations * 3, cold_iterations);
}

TEST(QpSolver, WarmStartToleratesGarbageActiveSets) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 200; ++trial) {
    RandomSpec spec{2 + trial % 10, trial % 2, 15, true};
    const Problem p = randomProblem(spec, rng);
    std::vector<ActiveConstraint> garbage;
    for (int k = 0; k < 25; ++k) {
      ActiveConstraint c;
      c.type = static_cast<ConstraintType>(rng() % 3);
      c.index = static_cast<int>(rng() % 30) - 5;  // some out of range
      c.side = static_cast<Side>(rng() % 3);
      garbage.push_back(c);
    }
    Solver solver(spec.n, spec.n_eq, spec.n_ineq);
    const Eigen::VectorXd cold = solver.solve(p).x;
    const Result& warm = solver.solve(p, Options(), garbage);
    ASSERT_TRUE(satisfiesKkt(p, warm)) << "trial " << trial;
    EXPECT_LT((warm.x - cold).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(QpSolver, InfeasibleContradictoryRows) {
  Problem p(2, 0, 3);
  p.C << 1, 1, 1, 1, 1, -1;
  p.l << 1, -kInf, -5;  // x0 + x1 >= 1
  p.u << kInf, -1, 5;   // x0 + x1 <= -1
  Solver solver(2, 0, 3);
  const Result& r = solver.solve(p);
  EXPECT_EQ(r.status, Status::kInfeasible);
  EXPECT_NE(r.message.find("infeasible"), std::string::npos) << r.message;
  // Both conflicting rows are reported, the unrelated row is not.
  std::vector<int> rows;
  for (const ActiveConstraint& c : r.active_set) rows.push_back(c.index);
  EXPECT_EQ(rows.size(), 2u);
  EXPECT_NE(std::find(rows.begin(), rows.end(), 0), rows.end());
  EXPECT_NE(std::find(rows.begin(), rows.end(), 1), rows.end());
}

TEST(QpSolver, InfeasibleBoundsAgainstInequality) {
  Problem p(3, 0, 1);
  p.C << 1, 1, 1;
  p.l[0] = 4.0;  // sum x >= 4 but every x <= 1
  p.x_upper.setOnes();
  Solver solver(3, 0, 1);
  const Result& r = solver.solve(p);
  EXPECT_EQ(r.status, Status::kInfeasible) << r.message;
  EXPECT_EQ(r.active_set.size(), 4u);
}

TEST(QpSolver, InfeasibleInconsistentEqualities) {
  Problem p(3, 2, 0);
  p.A_eq << 1, 2, 3, 2, 4, 6;
  p.b_eq << 1, 3;  // second row is twice the first, rhs is not
  Solver solver(3, 2, 0);
  const Result& r = solver.solve(p);
  EXPECT_EQ(r.status, Status::kInfeasible);
  EXPECT_NE(r.message.find("equality row 1"), std::string::npos) << r.message;
}

TEST(QpSolver, InfeasibleEqualityAgainstBounds) {
  Problem p(2, 1, 0);
  p.A_eq << 1, 1;
  p.b_eq << 3;
  p.x_lower.setConstant(-1);
  p.x_upper.setConstant(1);
  Solver solver(2, 1, 0);
  EXPECT_EQ(solver.solve(p).status, Status::kInfeasible);
}

// Random infeasible problems: a row that is the sum of two others with bounds out of reach.
TEST(QpSolver, RandomInfeasibleProblemsAreReported) {
  std::mt19937 rng(19);
  for (int trial = 0; trial < 300; ++trial) {
    RandomSpec spec{2 + trial % 15, trial % 2, 10, trial % 3 == 0};
    Problem p = randomProblem(spec, rng);
    // Rows 0 and 1 get finite upper sides; row 2 = row 0 + row 1 must exceed their sum.
    for (int i : {0, 1}) {
      if (!std::isfinite(p.u[i])) p.u[i] = std::max(p.l[i], 0.0) + 1.0;
    }
    p.C.row(2) = p.C.row(0) + p.C.row(1);
    p.l[2] = p.u[0] + p.u[1] + 0.1;
    p.u[2] = kInf;
    Solver solver(spec.n, spec.n_eq, spec.n_ineq);
    const Result& r = solver.solve(p);
    ASSERT_EQ(r.status, Status::kInfeasible) << "trial " << trial << ": " << r.message;
    EXPECT_FALSE(r.message.empty());
  }
}

TEST(QpSolver, DuplicateAndRedundantRows) {
  // min |x - (2, 2)|^2 with x0 + x1 <= 1 given three times, x0 <= 0.5 and x0 + x1 = 1 twice.
  Problem p(2, 2, 4);
  p.g << -2, -2;
  p.A_eq << 1, 1, 2, 2;
  p.b_eq << 1, 2;
  p.C << 1, 1, 1, 1, 2, 2, 1, 0;
  p.u << 1, 1, 2, 0.5;
  Solver solver(2, 2, 4);
  const Result& r = solver.solve(p);
  ASSERT_TRUE(satisfiesKkt(p, r));
  EXPECT_NEAR(r.x[0], 0.5, 1e-12);
  EXPECT_NEAR(r.x[1], 0.5, 1e-12);
}

TEST(QpSolver, MoreActiveRowsThanVariablesAtAVertex) {
  // Many lines through the point (1, 1), all binding at the optimum of |x - (3, 3)|^2.
  const int m = 12;
  Problem p(2, 0, m);
  p.g << -3, -3;
  for (int i = 0; i < m; ++i) {
    const double angle = 0.1 + 1.35 * i / (m - 1);  // normals in the positive quadrant
    p.C(i, 0) = std::cos(angle);
    p.C(i, 1) = std::sin(angle);
    p.u[i] = p.C.row(i).sum();
  }
  Solver solver(2, 0, m);
  const Result& r = solver.solve(p);
  ASSERT_TRUE(satisfiesKkt(p, r));
  EXPECT_NEAR(r.x[0], 1.0, 1e-10);
  EXPECT_NEAR(r.x[1], 1.0, 1e-10);
  EXPECT_LE(r.active_set.size(), 2u);
}

// Degenerate random problems: every row passes through one point, half of them duplicated or
// scaled copies, plus equal-sided rows and zero rows.
TEST(QpSolver, RandomDegenerateProblemsSatisfyKkt) {
  std::mt19937 rng(23);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    const int n = 2 + trial % 12;
    const int m = 3 * n;
    RandomSpec spec{n, trial % 3 == 0 ? 1 : 0, m, trial % 2 == 0, 10.0};
    Problem p = randomProblem(spec, rng);
    Eigen::VectorXd vertex(n);
    for (int k = 0; k < n; ++k) vertex[k] = 0.1 * normal(rng);
    if (spec.n_eq) p.b_eq = p.A_eq * vertex;
    for (int i = 0; i < m; ++i) {
      if (i >= m / 2) p.C.row(i) = (1.0 + (i % 3)) * p.C.row(i - m / 2);
      if (i % 7 == 6) p.C.row(i).setZero();
      const double value = p.C.row(i).dot(vertex);
      p.l[i] = i % 5 == 0 ? value : -kInf;
      p.u[i] = value;
    }
    if (spec.bounds) {
      p.x_lower = vertex.array() - 1.0;
      p.x_upper = vertex;
    }
    Solver solver(n, spec.n_eq, m);
    const Result& r = solver.solve(p);
    ASSERT_TRUE(satisfiesKkt(p, r)) << "trial " << trial;
    const Result& warm = solver.solve(p, Options(), solver.result().active_set);
    ASSERT_TRUE(satisfiesKkt(p, warm)) << "warm trial " << trial;
  }
}

TEST(QpSolver, IterationLimitIsReported) {
  std::mt19937 rng(29);
  RandomSpec spec{20, 0, 60, true, 50.0};
  const Problem p = randomProblem(spec, rng);
  Solver solver(20, 0, 60);
  ASSERT_GT(solver.solve(p).iterations, 2);
  Options options;
  options.max_iterations = 2;
  const Result& r = solver.solve(p, options);
  EXPECT_EQ(r.status, Status::kIterationLimit);
  EXPECT_EQ(r.iterations, 2);
  EXPECT_NE(r.message.find("iteration limit 2"), std::string::npos) << r.message;
}

TEST(QpSolver, InvalidInputIsRejectedWithMessages) {
  Solver solver(3, 1, 5);
  const Problem good(3, 1, 5);
  ASSERT_EQ(solver.solve(good).status, Status::kOptimal);
  auto expect_invalid = [&](const Problem& p, const std::string& fragment) {
    const Result& r = solver.solve(p);
    EXPECT_EQ(r.status, Status::kInvalidInput) << fragment;
    EXPECT_NE(r.message.find(fragment), std::string::npos)
        << "message '" << r.message << "' lacks '" << fragment << "'";
  };
  Problem p = good;
  p.l[4] = 1.5;
  p.u[4] = 1.2;
  expect_invalid(p, "qp: constraint row 4 has lower bound 1.5 > upper bound 1.2");
  p = good;
  p.H(2, 2) = -1.0;
  expect_invalid(p, "H is not positive definite: Cholesky pivot 2 is -1");
  p = good;
  p.H(0, 1) = p.H(1, 0) = 1.0;  // singular [[1, 1], [1, 1]] block
  expect_invalid(p, "Cholesky pivot 1");
  p = good;
  p.g[2] = std::nan("");
  expect_invalid(p, "g(2) is nan");
  p = good;
  p.C(3, 1) = kInf;
  expect_invalid(p, "C(3,1) is inf");
  p = good;
  p.H(0, 2) = 0.5;
  expect_invalid(p, "H is not symmetric");
  p = good;
  p.x_lower[1] = 2.0;
  p.x_upper[1] = 1.0;
  expect_invalid(p, "variable 1 has lower bound 2 > upper bound 1");
  p = good;
  p.l[0] = kInf;
  expect_invalid(p, "constraint row 0 has invalid bounds");
  p = good;
  p.b_eq[0] = kInf;
  expect_invalid(p, "equality row 0");
  p = good;
  p.C.resize(5, 2);
  expect_invalid(p, "C is 5x2, expected 5x3");
  p = Problem(4, 1, 5);
  expect_invalid(p, "call Solver::resize");
  p = good;
  p.H.setIdentity();
  p.H(1, 1) = 0.0;
  p.hessian_is_cholesky_factor = true;
  expect_invalid(p, "Cholesky factor R is singular: R(1,1) = 0");
  Options bad_options;
  bad_options.feasibility_tolerance = -1.0;
  EXPECT_EQ(solver.solve(good, bad_options).status, Status::kInvalidInput);
  // A valid problem is solved again after failures.
  EXPECT_EQ(solver.solve(good).status, Status::kOptimal);
  EXPECT_TRUE(solver.result().message.empty());
}

TEST(QpSolver, NoHeapAllocationPerSolve) {
  std::mt19937 rng(31);
  std::normal_distribution<double> noise(0.0, 1e-3);
  RandomSpec spec{14, 2, 40, true};
  Problem p = randomProblem(spec, rng);
  Solver solver(14, 2, 40);
  Problem factored = p;
  factored.H = p.H.llt().matrixU();
  factored.hessian_is_cholesky_factor = true;
  g_allocations = 0;
  g_count_allocations = true;
  int optimal = 0;
  for (int step = 0; step < 200; ++step) {
    for (int i = 0; i < p.g.size(); ++i) p.g[i] += noise(rng);
    for (int i = 0; i < p.l.size(); ++i) {
      const double shift = noise(rng);
      p.l[i] += shift;
      p.u[i] += shift;
    }
    const Result& r =
        step % 2 ? solver.solve(p) : solver.solve(p, Options(), solver.result().active_set);
    optimal += r.status == Status::kOptimal;
    if (r.status != Status::kOptimal) ADD_FAILURE() << r.message;
    const Result& f = solver.solve(factored, Options(), solver.result().active_set);
    optimal += f.status == Status::kOptimal;
    if (f.status != Status::kOptimal) ADD_FAILURE() << f.message;
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(optimal, 400);

  // MPC size: Eigen's blocked kernels must not fall back to the heap either.
  RandomSpec mpc_spec{140, 0, 600, true, 20.0};
  const Problem mpc = randomProblem(mpc_spec, rng);
  Solver mpc_solver(140, 0, 600);
  g_count_allocations = true;
  const Status mpc_cold = mpc_solver.solve(mpc).status;
  const Status mpc_warm = mpc_solver.solve(mpc, Options(), mpc_solver.result().active_set).status;
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(mpc_cold, Status::kOptimal);
  EXPECT_EQ(mpc_warm, Status::kOptimal);
  // The counter works: a failing solve allocates its message.
  g_allocations = 0;
  g_count_allocations = true;
  p.g[0] = std::nan("");
  solver.solve(p);
  g_count_allocations = false;
  EXPECT_GT(g_allocations.load(), 0);
}

// The hierarchy's guarantee (jolt/qp/hierarchical.h): after construction, solve() does not
// touch the heap, cold or warm, with active inequality rows (the whole-body IK's 3 levels).
TEST(HierarchicalQp, NoHeapAllocationPerSolve) {
  std::mt19937 rng(41);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int n = 18;
  const std::vector<LevelShape> shapes = {{0, 18}, {12, 0}, {18, 0}};
  HierarchicalProblem problem(n, shapes);
  for (Level& level : problem.levels) {
    for (int i = 0; i < level.A.size(); ++i) level.A(i) = normal(rng);
    for (int i = 0; i < level.b.size(); ++i) level.b[i] = 3.0 * normal(rng);
  }
  problem.levels[0].C = Eigen::MatrixXd::Identity(18, n);
  problem.levels[0].l.setConstant(-0.3);
  problem.levels[0].u.setConstant(0.3);
  HierarchicalSolver solver(n, shapes);
  solver.solve(problem);  // warm-up, so the next cycles are warm starts
  g_allocations = 0;
  g_count_allocations = true;
  int optimal = 0;
  int active_limits = 0;
  for (int cycle = 0; cycle < 100; ++cycle) {
    for (int i = 0; i < problem.levels[1].b.size(); ++i) {
      problem.levels[1].b[i] += 0.05 * normal(rng);
    }
    if (cycle == 50) solver.resetWarmStart();
    const HierarchicalResult& result = solver.solve(problem);
    optimal += result.status == Status::kOptimal;
    active_limits += (result.x.cwiseAbs().array() > 0.3 - 1e-9).count();
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(optimal, 100);
  EXPECT_GT(active_limits, 0);
}

TEST(QpSoftConstraints, SlackAbsorbsTheViolationOfAnInfeasibleRow) {
  // x0 + x1 >= 4 (soft) against bounds x <= 1: the slack takes the violation of 2.
  Problem hard(2, 0, 2);
  hard.C << 1, 1, 1, -1;
  hard.l << 4, -1;
  hard.u << kInf, 1;
  hard.x_upper.setOnes();
  Solver hard_solver(2, 0, 2);
  ASSERT_EQ(hard_solver.solve(hard).status, Status::kInfeasible);

  SoftenedProblem soft;
  std::string error;
  ASSERT_TRUE(softenConstraints(hard, {{0, 10.0, 1.0}}, &soft, &error)) << error;
  ASSERT_EQ(soft.problem.numVariables(), 3);
  EXPECT_EQ(soft.soft_rows, std::vector<int>{0});
  EXPECT_EQ(soft.lower_side_rows, std::vector<int>{-1});
  Solver solver(3, 0, 2);
  const Result& r = solver.solve(soft.problem);
  ASSERT_TRUE(satisfiesKkt(soft.problem, r));
  EXPECT_NEAR(r.x[0], 1.0, 1e-10);
  EXPECT_NEAR(r.x[1], 1.0, 1e-10);
  EXPECT_NEAR(r.x[2], 2.0, 1e-10);
}

TEST(QpSoftConstraints, TwoSidedRowsAndExactPenalty) {
  std::mt19937 rng(37);
  for (int trial = 0; trial < 50; ++trial) {
    RandomSpec spec{3 + trial % 8, trial % 2, 12, true};
    Problem hard = randomProblem(spec, rng);
    hard.l[1] = hard.C.row(1).dot(Eigen::VectorXd::Zero(spec.n)) - 1.0;
    hard.u[1] = hard.l[1] + 0.5;
    std::vector<SoftConstraint> soft_rows = {{1, 1.0, 1e4}, {3, 1.0, 1e4}, {5, 1.0, 1e4}};
    SoftenedProblem soft;
    ASSERT_TRUE(softenConstraints(hard, soft_rows, &soft));
    EXPECT_GE(soft.lower_side_rows[0], spec.n_ineq);  // row 1 is two-sided
    Solver hard_solver(spec.n, spec.n_eq, spec.n_ineq);
    Solver soft_solver(spec.n + 3, spec.n_eq, soft.problem.numInequalities());
    const Result& h = hard_solver.solve(hard);
    const Result& s = soft_solver.solve(soft.problem);
    ASSERT_TRUE(satisfiesKkt(soft.problem, s));
    if (h.status == Status::kOptimal) {
      // Feasible hard problem and a linear weight above the multipliers: slacks are zero.
      EXPECT_LT(s.x.tail(3).cwiseAbs().maxCoeff(), 1e-8);
      EXPECT_LT((s.x.head(spec.n) - h.x).cwiseAbs().maxCoeff(), 1e-7);
    }
    // The cached factor form gives the same answer.
    SoftenedProblem factored;
    Problem hard_factored = hard;
    hard_factored.H = hard.H.llt().matrixU();
    hard_factored.hessian_is_cholesky_factor = true;
    ASSERT_TRUE(softenConstraints(hard_factored, soft_rows, &factored));
    EXPECT_LT((soft_solver.solve(factored.problem).x - s.x).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(QpSoftConstraints, RejectsInvalidRequests) {
  Problem hard(2, 0, 2);
  SoftenedProblem soft;
  std::string error;
  EXPECT_FALSE(softenConstraints(hard, {{2, 1.0, 0.0}}, &soft, &error));
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
  EXPECT_FALSE(softenConstraints(hard, {{0, 0.0, 0.0}}, &soft, &error));
  EXPECT_NE(error.find("invalid weights"), std::string::npos) << error;
  EXPECT_FALSE(softenConstraints(hard, {{0, 1.0, 0.0}, {0, 1.0, 0.0}}, &soft, &error));
  EXPECT_NE(error.find("listed twice"), std::string::npos) << error;
}

// ---------------------------------------------------------------------------------------------
// Regression tests from the review's fuzzers (/tmp/review/fuzz_qp.cc, fuzz2.cc): the generator
// below reproduces their problems seed for seed. Families: 0 many equalities, 1 nearly parallel
// rows, 2 scaling (H, variables, rows; cond(H) up to ~1e13), 3 duplicates, 4 everything mixed.
// Every problem is feasible by construction (all rows hold at x0).

struct ReviewCase {
  Problem p;
  Eigen::VectorXd x0;
};

// `mask` selects the scalings of families 2 and 4: 1 overall H scale, 2 variable scaling,
// 4 solution scale, 8 row scaling.
ReviewCase reviewCase(int family, unsigned seed, int mask = 15) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int n = 1 + static_cast<int>(rng() % 25);
  int n_eq = 0;
  int n_ineq = 0;
  if (family == 0) {
    n = 2 + static_cast<int>(rng() % 25);
    n_eq = std::max(0, n - static_cast<int>(rng() % 3));
    if (rng() % 4 == 0) n_eq = n + 1 + static_cast<int>(rng() % 2);
    n_ineq = static_cast<int>(rng() % (2 * n + 2));
  } else {
    n_eq = static_cast<int>(rng() % (n / 2 + 1));
    n_ineq = static_cast<int>(rng() % (3 * n + 2));
  }
  const bool bounds = rng() % 2;
  const bool scaled = family == 2 || family == 4;
  ReviewCase c;
  Problem& p = c.p;
  p.resize(n, n_eq, n_ineq, bounds);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < M.size(); ++i) M(i) = normal(rng);
  p.H = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  double h_scale = 1.0;
  if (scaled) {
    h_scale = std::pow(10.0, -6 + 12 * uniform(rng));
    Eigen::VectorXd D(n);
    for (int i = 0; i < n; ++i) D[i] = std::pow(10.0, -3 + 6 * uniform(rng));
    if ((mask & 2) && rng() % 2) p.H = D.asDiagonal() * p.H * D.asDiagonal();
    if (!(mask & 1)) h_scale = 1;
    p.H *= h_scale;
    p.H = 0.5 * (p.H + p.H.transpose()).eval();
  }
  for (int i = 0; i < n; ++i) p.g[i] = 5 * h_scale * normal(rng);
  c.x0.resize(n);
  double x_scale = scaled ? std::pow(10.0, -3 + 6 * uniform(rng)) : 1.0;
  if (!(mask & 4)) x_scale = 1;
  for (int i = 0; i < n; ++i) c.x0[i] = x_scale * (2 * uniform(rng) - 1);
  for (int i = 0; i < p.A_eq.size(); ++i) p.A_eq(i) = normal(rng);
  for (int i = 0; i < p.C.size(); ++i) p.C(i) = normal(rng);
  if (family == 1 || family == 4) {
    for (int i = 1; i < n_ineq; ++i) {
      if (uniform(rng) < 0.5) {
        const int j = static_cast<int>(rng() % i);
        const double eps = std::pow(10.0, -12 + 10 * uniform(rng));
        for (int k = 0; k < n; ++k) p.C(i, k) = p.C(j, k) + eps * normal(rng);
      }
    }
    for (int i = 0; i < n_ineq && n_eq > 0; ++i) {
      if (uniform(rng) < 0.2) {
        const int j = static_cast<int>(rng() % n_eq);
        const double eps = std::pow(10.0, -12 + 10 * uniform(rng));
        for (int k = 0; k < n; ++k) p.C(i, k) = p.A_eq(j, k) + eps * normal(rng);
      }
    }
  }
  if (scaled) {
    for (int i = 0; i < n_ineq; ++i) {
      const double f = std::pow(10.0, -6 + 12 * uniform(rng));
      if (mask & 8) p.C.row(i) *= f;
    }
    for (int i = 0; i < n_eq; ++i) {
      const double f = std::pow(10.0, -6 + 12 * uniform(rng));
      if (mask & 8) p.A_eq.row(i) *= f;
    }
  }
  if (family == 3 || family == 4) {
    for (int i = 1; i < n_ineq; ++i) {
      const double r = uniform(rng);
      if (r < 0.3) {
        p.C.row(i) = p.C.row(rng() % i);
      } else if (r < 0.4) {
        p.C.row(i) = -p.C.row(rng() % i);
      } else if (r < 0.5 && n_eq > 0) {
        p.C.row(i) = p.A_eq.row(rng() % n_eq);
      }
    }
    for (int i = 1; i < n_eq; ++i) {
      if (uniform(rng) < 0.2) p.A_eq.row(i) = p.A_eq.row(rng() % i) * (1 + rng() % 3);
    }
  }
  p.b_eq = p.A_eq * c.x0;
  const Eigen::VectorXd cx = p.C * c.x0;
  for (int i = 0; i < n_ineq; ++i) {
    const double kind = uniform(rng);
    const double width = p.C.row(i).norm() * x_scale;
    const double lower = cx[i] - 0.5 * width * uniform(rng);
    const double upper = cx[i] + 0.5 * width * uniform(rng);
    if (kind < 0.5) {
      p.l[i] = lower;
      p.u[i] = upper;
    } else if (kind < 0.65) {
      p.u[i] = upper;
    } else if (kind < 0.8) {
      p.l[i] = lower;
    } else if (kind < 0.95) {
      p.l[i] = p.u[i] = cx[i];
    }
    if ((family == 3 || family == 4) && i > 0 && uniform(rng) < 0.3) {
      for (int j = 0; j < i; ++j) {
        if (p.C.row(j) == p.C.row(i)) {
          p.l[i] = p.l[j];
          p.u[i] = p.u[j];
          break;
        }
      }
    }
  }
  if (bounds) {
    for (int k = 0; k < n; ++k) {
      if (uniform(rng) < 0.7) p.x_lower[k] = c.x0[k] - x_scale * uniform(rng);
      if (uniform(rng) < 0.7) p.x_upper[k] = c.x0[k] + x_scale * uniform(rng);
      if (uniform(rng) < 0.1) p.x_lower[k] = p.x_upper[k] = c.x0[k];
    }
  }
  if (rng() % 4 == 0) {
    const Eigen::MatrixXd R = p.H.llt().matrixU();
    p.H = R;
    p.hessian_is_cholesky_factor = true;
  }
  return c;
}

// The review fuzzer's scale-aware KKT check: the largest of the relative stationarity error
// (`strict`: relative to 1 + |H x| + |g|, otherwise to the largest term |H||x| + |g| + |N^T||y|),
// relative equality / row / bound violations and relative complementarity gaps.
double reviewKktError(const Problem& p, const Result& r, bool strict) {
  const int n = p.numVariables();
  Eigen::MatrixXd H = p.H;
  if (p.hessian_is_cholesky_factor) {
    const Eigen::MatrixXd factor = p.H.triangularView<Eigen::Upper>();
    H = factor.transpose() * factor;
  }
  const Eigen::VectorXd& x = r.x;
  Eigen::VectorXd stationarity = H * x + p.g + r.y_bounds;
  Eigen::VectorXd scale = (H.cwiseAbs() * x.cwiseAbs()) + p.g.cwiseAbs() + r.y_bounds.cwiseAbs();
  if (p.numEqualities() > 0) {
    stationarity += p.A_eq.transpose() * r.y_eq;
    scale += p.A_eq.cwiseAbs().transpose() * r.y_eq.cwiseAbs();
  }
  if (p.numInequalities() > 0) {
    stationarity += p.C.transpose() * r.y_ineq;
    scale += p.C.cwiseAbs().transpose() * r.y_ineq.cwiseAbs();
  }
  double worst = 0.0;
  auto update = [&](double e) { worst = std::isnan(e) ? kInf : std::max(worst, e); };
  const double stationarity_scale =
      strict ? 1.0 + (H * x).cwiseAbs().maxCoeff() + p.g.cwiseAbs().maxCoeff()
             : scale.maxCoeff() + 1e-300;
  update(stationarity.cwiseAbs().maxCoeff() / stationarity_scale);
  for (int i = 0; i < p.numEqualities(); ++i) {
    const double s = p.A_eq.row(i).cwiseAbs().dot(x.cwiseAbs()) + std::abs(p.b_eq[i]) + 1e-300;
    update(std::abs(p.A_eq.row(i).dot(x) - p.b_eq[i]) / s);
  }
  double y_scale = 1e-300;
  if (p.numEqualities() > 0) y_scale = std::max(y_scale, r.y_eq.cwiseAbs().maxCoeff());
  if (p.numInequalities() > 0) y_scale = std::max(y_scale, r.y_ineq.cwiseAbs().maxCoeff());
  if (n > 0) y_scale = std::max(y_scale, r.y_bounds.cwiseAbs().maxCoeff());
  auto finite_abs = [](double v) { return std::isfinite(v) ? std::abs(v) : 0.0; };
  auto row = [&](double value, double s, double lower, double upper, double y) {
    s += 1e-300;
    update(std::max(lower - value, value - upper) / s);
    if (y > 0) update(std::isfinite(upper) ? y * (upper - value) / (y_scale * s + 1e-300) : kInf);
    if (y < 0) update(std::isfinite(lower) ? -y * (value - lower) / (y_scale * s + 1e-300) : kInf);
  };
  for (int i = 0; i < p.numInequalities(); ++i) {
    const double s =
        p.C.row(i).cwiseAbs().dot(x.cwiseAbs()) + std::max(finite_abs(p.l[i]), finite_abs(p.u[i]));
    row(p.C.row(i).dot(x), s, p.l[i], p.u[i], r.y_ineq[i]);
  }
  for (int k = 0; k < n; ++k) {
    const double lower = sideValue(p.x_lower, k, -kInf);
    const double upper = sideValue(p.x_upper, k, kInf);
    row(x[k], std::abs(x[k]) + std::max(finite_abs(lower), finite_abs(upper)), lower, upper,
        r.y_bounds[k]);
  }
  return worst;
}

// Defect 1: the feasibility tolerance was absolute, so the dependent one of four consistent
// l == u rows through a point with |x| ~ 1e7 kept a residual ~eps cond |x| above it and the
// problem was reported infeasible (357 of these 1000 at 1e7, 2 at 1e6).
TEST(QpReview, FeasibilityToleranceScalesWithTheSolution) {
  for (const double x_scale : {1e6, 1e7}) {
    int non_optimal = 0;
    for (int seed = 0; seed < 1000; ++seed) {
      std::mt19937 rng(seed);
      std::normal_distribution<double> normal(0.0, 1.0);
      Problem p(3, 0, 4, false);
      Eigen::Vector3d x0(normal(rng), normal(rng), normal(rng));
      x0 *= x_scale;
      for (int i = 0; i < 4; ++i) {
        for (int k = 0; k < 3; ++k) p.C(i, k) = normal(rng);
        p.l[i] = p.u[i] = p.C.row(i).dot(x0);
      }
      Solver solver(3, 0, 4);
      const Result& r = solver.solve(p);
      if (r.status != Status::kOptimal) {
        ++non_optimal;
        continue;
      }
      EXPECT_LT((r.x - x0).norm(), 1e-6 * x0.norm()) << "seed " << seed;
    }
    EXPECT_EQ(non_optimal, 0) << "|x*| ~ " << x_scale;
  }
}

// Defect 1 with cond(H) ~ 1e13 (variable scaling): false infeasibility at |x| ~ 100
// (`fuzz_qp 1 3000 2 1e-6 6`).
TEST(QpReview, IllConditionedScaledProblemsAreFeasible) {
  for (const unsigned seed : {100u, 789u, 1451u, 2509u}) {
    const ReviewCase c = reviewCase(2, seed, 6);
    Solver solver(c.p.numVariables(), c.p.numEqualities(), c.p.numInequalities());
    const Result& r = solver.solve(c.p);
    ASSERT_EQ(r.status, Status::kOptimal) << "seed " << seed << ": " << r.message;
    EXPECT_LT(reviewKktError(c.p, r, false), 1e-6) << "seed " << seed;
  }
}

// Defect 2: nearly parallel active rows (smallest singular value ~1e-9, multipliers ~1e9) were
// accepted as independent and kOptimal came with a stationarity error of up to 9%
// (`STRICT=1 fuzz_qp 1 5000 1`; 727 is `diag2 1 727`).
TEST(QpReview, NearlyParallelActiveRowsGiveAccurateMultipliers) {
  for (const unsigned seed : {727u, 1644u, 2042u, 2170u, 2696u}) {
    const ReviewCase c = reviewCase(1, seed);
    Solver solver(c.p.numVariables(), c.p.numEqualities(), c.p.numInequalities());
    const Result& r = solver.solve(c.p);
    ASSERT_EQ(r.status, Status::kOptimal) << "seed " << seed << ": " << r.message;
    EXPECT_LT(reviewKktError(c.p, r, true), 1e-6) << "seed " << seed;
  }
}

// Defect 3: a garbage warm start (the review's fuzz2 set for family 4 seed 1438) made a
// feasible problem infeasible: a nearly dependent warm row was accepted and the skipped
// duplicate equality was checked at the intermediate point with an absolute tolerance.
TEST(QpReview, GarbageWarmStartNeverChangesTheAnswer) {
  const int family = 4;
  const unsigned seed = 1438;
  const ReviewCase c = reviewCase(family, seed);
  const Problem& p = c.p;
  std::mt19937 rng(seed * 7 + family);
  std::vector<ActiveConstraint> garbage;
  const int count = static_cast<int>(rng() % (p.numVariables() + 3));
  for (int t = 0; t < count; ++t) {
    ActiveConstraint a;
    const int type = static_cast<int>(rng() % 3);
    a.type = static_cast<ConstraintType>(type);
    const int limit = type == 0   ? p.numEqualities()
                      : type == 1 ? p.numInequalities()
                                  : p.numVariables();
    a.index = static_cast<int>(rng() % (limit + 2)) - 1;
    a.side = static_cast<Side>(rng() % 3);
    garbage.push_back(a);
  }
  Solver solver(p.numVariables(), p.numEqualities(), p.numInequalities());
  const Result cold = solver.solve(p);
  ASSERT_EQ(cold.status, Status::kOptimal) << cold.message;
  const Result& warm = solver.solve(p, Options(), garbage);
  ASSERT_EQ(warm.status, Status::kOptimal) << warm.message;
  EXPECT_LT(reviewKktError(p, warm, false), 1e-6);
  EXPECT_LT((warm.x - cold.x).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + cold.x.cwiseAbs().maxCoeff()));
}

// Defect 4: rows ~1e-8 apart with cond(H) ~ 1e11 looked dependent in the J metric and the
// problem was reported infeasible (`diag 4 22`).
TEST(QpReview, NearlyParallelRowsWithIllConditionedHessianAreFeasible) {
  const ReviewCase c = reviewCase(4, 22);
  Solver solver(c.p.numVariables(), c.p.numEqualities(), c.p.numInequalities());
  const Result& r = solver.solve(c.p);
  ASSERT_EQ(r.status, Status::kOptimal) << r.message;
  EXPECT_LT(reviewKktError(c.p, r, false), 1e-6);
}

// Broad sweep over the review's families: families 0-3 always solve to the fuzzer's strict
// KKT check. The pathological family 4 (cond(H) ~ 1e13, rows scaled by 1e+-6 and nearly
// parallel) had 59 of these 1000 feasible problems reported infeasible; a few remain (a
// violation at the tolerance on a row dependent in both metrics) plus numerical failures, and
// every reported optimum passes the KKT check.
TEST(QpReview, ReviewFuzzFamilies) {
  Solver solver;
  for (int family = 0; family < 5; ++family) {
    int infeasible = 0;
    int numerical_failures = 0;
    for (unsigned seed = 1; seed <= 1000; ++seed) {
      const ReviewCase c = reviewCase(family, seed);
      solver.resize(c.p.numVariables(), c.p.numEqualities(), c.p.numInequalities());
      const Result& r = solver.solve(c.p);
      if (family == 4 && r.status == Status::kInfeasible) {
        ++infeasible;
        continue;
      }
      if (family == 4 && r.status == Status::kIterationLimit) {
        EXPECT_NE(r.message.find("numerical failure"), std::string::npos) << r.message;
        ++numerical_failures;
        continue;
      }
      ASSERT_EQ(r.status, Status::kOptimal)
          << "family " << family << " seed " << seed << ": " << r.message;
      const double error = reviewKktError(c.p, r, family != 4);
      if (error > 1e-6) {
        ADD_FAILURE() << "family " << family << " seed " << seed << ": KKT error " << error;
      }
    }
    EXPECT_LE(infeasible, 4) << "family " << family;
    EXPECT_LE(numerical_failures, 2) << "family " << family;
  }
}

// An inconsistent equality reports the equality rows it is a combination of, not every active
// row.
TEST(QpReview, InconsistentEqualityListsOnlyTheConflictingRows) {
  Problem p(3, 3, 0);
  p.A_eq << 1, 2, 3, 0, 1, 0, 2, 4, 6;
  p.b_eq << 1, 5, 3;  // row 2 = 2 * row 0, right-hand side 3 != 2
  Solver solver(3, 3, 0);
  const Result& r = solver.solve(p);
  ASSERT_EQ(r.status, Status::kInfeasible) << r.message;
  EXPECT_NE(r.message.find("equality row 2"), std::string::npos) << r.message;
  const std::vector<ActiveConstraint> expected = {{ConstraintType::kEquality, 2, Side::kEqual},
                                                  {ConstraintType::kEquality, 0, Side::kEqual}};
  EXPECT_EQ(r.active_set, expected);
  // Consistent again: the dependent row is redundant.
  p.b_eq[2] = 2.0;
  ASSERT_TRUE(satisfiesKkt(p, solver.solve(p)));
}

// The symmetry check is relative to max |H| (it was relative to max(1, max |H|), so a tiny H
// could be far from symmetric).
TEST(QpReview, SymmetryToleranceIsRelative) {
  Problem p(3, 0, 0);
  p.H *= 1e-6;
  p.H(0, 1) = 1e-13;  // relative asymmetry 1e-7
  Solver solver(3, 0, 0);
  const Result& r = solver.solve(p);
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("H is not symmetric"), std::string::npos) << r.message;
  p.H(0, 1) = 1e-16;  // relative 1e-10: accepted
  EXPECT_EQ(solver.solve(p).status, Status::kOptimal);
}

// Defect 5: softenConstraints allocated a marker vector on every call, and did not check the
// sizes of x_lower / x_upper.
TEST(QpSoftConstraints, ReuseDoesNotAllocateAndBoundSizesAreChecked) {
  std::mt19937 rng(53);
  RandomSpec spec{6, 1, 12, true};
  Problem hard = randomProblem(spec, rng);
  const std::vector<SoftConstraint> soft_rows = {{1, 1.0, 1e3}, {4, 2.0, 0.0}, {7, 1.0, 10.0}};
  SoftenedProblem soft;
  ASSERT_TRUE(softenConstraints(hard, soft_rows, &soft));
  g_allocations = 0;
  g_count_allocations = true;
  for (int step = 0; step < 10; ++step) {
    hard.g[0] += 1e-3;
    if (!softenConstraints(hard, soft_rows, &soft)) break;
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(soft.soft_rows, (std::vector<int>{1, 4, 7}));
  EXPECT_EQ(soft.lower_side_rows.size(), 3u);

  std::string error;
  Problem bad = hard;
  bad.x_lower.resize(2);
  EXPECT_FALSE(softenConstraints(bad, soft_rows, &soft, &error));
  EXPECT_NE(error.find("x_lower has size 2"), std::string::npos) << error;
  bad = hard;
  bad.x_upper.resize(7);
  EXPECT_FALSE(softenConstraints(bad, soft_rows, &soft, &error));
  EXPECT_NE(error.find("x_upper has size 7"), std::string::npos) << error;
  bad = hard;
  bad.x_upper.resize(0);  // no upper bounds is fine
  EXPECT_TRUE(softenConstraints(bad, soft_rows, &soft, &error)) << error;
}

// Issue 22 defect 6 (a): with |H^-1 g| >~ 1.3e154 the rounding term of the feasibility test,
// kRoundingTolerance * |x|, overflowed (|x|^2 = inf), so no row counted as violated and the
// unconstrained minimum, outside every bound, came back "optimal" after 0 steps. The box
// problems below have the optimum at a vertex, x* = -sign(g), whatever the size of g.
TEST(QpIssue22Defect6, HugeUnconstrainedMinimumOutsideEveryBoundIsNotOptimal) {
  const Eigen::Vector3d direction(1.0, -2.0, 3.0);
  const Eigen::Vector3d vertex(-1.0, 1.0, -1.0);
  for (const double scale : {1e150, 1e155, 1e200, 1e300}) {
    for (const bool as_rows : {false, true}) {
      Problem p(3, 0, as_rows ? 3 : 0, !as_rows);
      p.g = scale * direction;
      if (as_rows) {
        p.C.setIdentity();
        p.l.setConstant(-1.0);
        p.u.setConstant(1.0);
      } else {
        p.x_lower.setConstant(-1.0);
        p.x_upper.setConstant(1.0);
      }
      Solver solver(3, 0, as_rows ? 3 : 0);
      const Result& r = solver.solve(p);
      ASSERT_EQ(r.status, Status::kOptimal) << "g = " << scale << " x (1, -2, 3), "
                                            << (as_rows ? "rows" : "bounds") << ": " << r.message;
      EXPECT_GT(r.iterations, 0);
      EXPECT_LT((r.x - vertex).cwiseAbs().maxCoeff(), 1e-12)
          << "g = " << scale << ": x = " << r.x.transpose();
      EXPECT_EQ(r.active_set.size(), 3u);
    }
  }
}

// Defect 6 (a), beyond the range of doubles: the unconstrained minimiser -H^-1 g itself
// overflows. That is no optimum and no infeasibility: a numerical failure naming the cause.
TEST(QpIssue22Defect6, OverflowingUnconstrainedMinimiserIsANumericalFailure) {
  Problem p(2, 0, 0);
  p.H *= 1e-10;
  p.g.setConstant(1e300);
  p.x_lower.setConstant(-1.0);
  p.x_upper.setConstant(1.0);
  Solver solver(2, 0, 0);
  const Result& r = solver.solve(p);
  EXPECT_EQ(r.status, Status::kIterationLimit) << r.message;
  EXPECT_NE(r.message.find("numerical failure"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("overflows"), std::string::npos) << r.message;
}

// Largest violation of the documented feasibility rule (Options::feasibility_tolerance) over
// every row side of `p` at r.x, active rows included: violation / |n| divided by the allowed
// max(tolerance * max(1, |b| / |n|), 32 eps |x|). <= 1 means the rule holds.
double feasibilityRuleRatio(const Problem& p, const Result& r, double tolerance = 1e-9) {
  const double rounding = 32 * std::numeric_limits<double>::epsilon() * r.x.norm();
  double worst = 0.0;
  auto side = [&](double violation, double bound, double norm) {
    if (!std::isfinite(bound) || !(violation > 0.0)) return;
    const double allowed = std::max(tolerance * std::max(1.0, std::abs(bound) / norm), rounding);
    worst = std::max(worst, violation / norm / allowed);
  };
  for (int i = 0; i < p.numEqualities(); ++i) {
    const double norm = std::max(p.A_eq.row(i).norm(), 1e-300);
    const double value = p.A_eq.row(i).dot(r.x);
    side(std::abs(value - p.b_eq[i]), p.b_eq[i], norm);
  }
  for (int i = 0; i < p.numInequalities(); ++i) {
    const double norm = std::max(p.C.row(i).norm(), 1e-300);
    const double value = p.C.row(i).dot(r.x);
    side(p.l[i] - value, p.l[i], norm);
    side(value - p.u[i], p.u[i], norm);
  }
  for (int k = 0; k < p.numVariables(); ++k) {
    side(sideValue(p.x_lower, k, -kInf) - r.x[k], sideValue(p.x_lower, k, -kInf), 1.0);
    side(r.x[k] - sideValue(p.x_upper, k, kInf), sideValue(p.x_upper, k, kInf), 1.0);
  }
  return worst;
}

// Defect 6 (b): docs/qp.md promises that the returned x satisfies every row to the feasibility
// tolerance. When |H^-1 g| >> |x*| the iterate walks from the far unconstrained minimum to x*
// and keeps the rounding of that walk (~eps |H^-1 g|) on the active rows, which the main loop
// never re-checks: active-row violations of 7.4e-6 at g x 1e10, 1e-3 at g x 1e12.
TEST(QpIssue22Defect6, ReturnedPointSatisfiesEveryRowWhenTheGradientIsHuge) {
  Solver solver;
  for (const double factor : {1e6, 1e10, 1e12}) {
    int optimal = 0;
    double worst = 0.0;
    for (int seed = 0; seed < 300; ++seed) {
      std::mt19937 rng(seed);
      RandomSpec spec;
      spec.n = 3 + seed % 8;
      spec.n_eq = seed % 3 == 0 ? 1 : 0;
      spec.n_ineq = 2 * spec.n;
      spec.bounds = seed % 2 == 0;
      Problem p = randomProblem(spec, rng);
      p.g *= factor;
      solver.resize(p.numVariables(), p.numEqualities(), p.numInequalities());
      const Result& r = solver.solve(p);
      // Huge gradients make the problem's data ill-posed only in the free directions; the
      // solver must still find these feasible problems' optima.
      ASSERT_EQ(r.status, Status::kOptimal)
          << "g x " << factor << ", seed " << seed << ": " << r.message;
      ++optimal;
      const double ratio = feasibilityRuleRatio(p, r);
      worst = std::max(worst, ratio);
      EXPECT_LE(ratio, 1.0) << "g x " << factor << ", seed " << seed
                            << ": a row is violated beyond the feasibility tolerance";
    }
    EXPECT_EQ(optimal, 300);
    std::printf("g x %g: worst row violation / allowed = %.3g\n", factor, worst);
  }
}

}  // namespace
}  // namespace jolt::qp
