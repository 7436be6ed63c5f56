// The strict-priority hierarchy (jolt/qp/hierarchical.h): oracles are the pseudo-inverse
// recursion of equality hierarchies, hand-solved conflicts, and the invariance of every level
// under changes of the levels below it.
#include "jolt/qp/hierarchical.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/QR>
#include <Eigen/SVD>

namespace jolt::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// "Adding any lower-priority task changes a higher level's task error by < 1e-9" (issue 16).
constexpr double kPriorityTolerance = 1e-9;

Eigen::MatrixXd randomMatrix(int rows, int cols, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < m.size(); ++i) m(i) = normal(rng);
  return m;
}

Eigen::VectorXd randomVector(int size, std::mt19937& rng) { return randomMatrix(size, 1, rng); }

// Singular values below this (relative) are the rounding left of directions the levels above
// already fixed: they must count as zero.
constexpr double kPseudoInverseThreshold = 1e-10;

Eigen::MatrixXd pseudoInverse(const Eigen::MatrixXd& m) {
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> decomposition(m.rows(), m.cols());
  decomposition.setThreshold(kPseudoInverseThreshold);
  decomposition.compute(m);
  return decomposition.pseudoInverse();
}

// The shape of a whole-body IK stack: joint-limit-like inequality rows alone on top, then two
// 6-row tasks (the hands), then a full-size posture level. Four inequality rows leave the
// posture level at least 2 degrees of freedom when all of them are active.
constexpr double kBound = 3.0;  // |x| <= kBound at every level

struct StackSpec {
  int n = 18;
  int top_inequalities = 4;
  int first = 6;
  int second = 6;
  int posture = 18;
};

std::vector<LevelShape> shapesOf(const StackSpec& spec, int num_levels) {
  std::vector<LevelShape> shapes = {
      {0, spec.top_inequalities}, {spec.first, 0}, {spec.second, 0}, {spec.posture, 0}};
  shapes.resize(num_levels);
  return shapes;
}

// Random levels. The inequality rows hold around a random point x0 (so level 0 is feasible),
// and the first task pulls far enough that some of them end active.
HierarchicalProblem randomStack(const StackSpec& spec, int num_levels, std::mt19937& rng) {
  HierarchicalProblem problem(spec.n, shapesOf(spec, num_levels));
  Level& top = problem.levels[0];
  top.C = randomMatrix(spec.top_inequalities, spec.n, rng);
  const Eigen::VectorXd cx0 = top.C * (0.1 * randomVector(spec.n, rng));
  top.l = cx0.array() - 0.3;
  top.u = cx0.array() + 0.3;
  if (num_levels > 1) {
    problem.levels[1].A = randomMatrix(spec.first, spec.n, rng);
    problem.levels[1].b = randomVector(spec.first, rng);
  }
  if (num_levels > 2) {
    problem.levels[2].A = randomMatrix(spec.second, spec.n, rng);
    problem.levels[2].b = randomVector(spec.second, rng);
  }
  if (num_levels > 3) {
    problem.levels[3].A = Eigen::MatrixXd::Identity(spec.posture, spec.n);
    problem.levels[3].b = randomVector(spec.posture, rng);
  }
  problem.x_lower.setConstant(-kBound);
  problem.x_upper.setConstant(kBound);
  return problem;
}

HierarchicalResult solveStack(const HierarchicalProblem& problem, const StackSpec& spec) {
  HierarchicalSolver solver(spec.n, shapesOf(spec, static_cast<int>(problem.levels.size())));
  return solver.solve(problem);
}

// Equality levels only: the optimum is the classical recursion
//   x_1 = A_1^+ b_1,  x_k = x_{k-1} + (A_k N_{k-1})^+ (b_k - A_k x_{k-1}),
//   N_k = N_{k-1} - (A_k N_{k-1})^+ (A_k N_{k-1})       (Siciliano and Slotine 1991),
// with N_0 = I: each level the minimum-norm least-squares correction in the null space of the
// levels above.
TEST(HierarchicalQp, EqualityHierarchyIsThePseudoInverseRecursion) {
  std::mt19937 rng(7);
  const int n = 10;
  const std::vector<LevelShape> shapes = {{3, 0}, {4, 0}, {5, 0}};
  for (int trial = 0; trial < 20; ++trial) {
    HierarchicalProblem problem(n, shapes, /*with_bounds=*/false);
    for (int k = 0; k < 3; ++k) {
      problem.levels[k].A = randomMatrix(shapes[k].num_equality_rows, n, rng);
      problem.levels[k].b = randomVector(shapes[k].num_equality_rows, rng);
    }
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    Eigen::MatrixXd N = Eigen::MatrixXd::Identity(n, n);
    for (int k = 0; k < 3; ++k) {
      const Eigen::MatrixXd projected = problem.levels[k].A * N;
      const Eigen::MatrixXd projected_pinv = pseudoInverse(projected);
      x += projected_pinv * (problem.levels[k].b - problem.levels[k].A * x);
      N -= projected_pinv * projected;
    }
    HierarchicalSolver solver(n, shapes);
    const HierarchicalResult& result = solver.solve(problem);
    ASSERT_EQ(result.status, Status::kOptimal) << result.message;
    // The damping (kDefaultLevelDamping) biases each level by O(damping / sigma_min^2).
    EXPECT_LT((result.x - x).norm(), 1e-6 * (1.0 + x.norm())) << "trial " << trial;
  }
}

TEST(HierarchicalQp, LowerLevelsNeverChangeWhatAHigherLevelAchieves) {
  std::mt19937 rng(11);
  const StackSpec spec;
  const int r = 4;
  int inequalities_active = 0;
  int posture_moved = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const HierarchicalProblem full = randomStack(spec, r, rng);
    // results[k]: the hierarchy cut after level k.
    std::vector<HierarchicalResult> results;
    for (int k = 0; k < r; ++k) {
      HierarchicalProblem cut = full;
      cut.levels.resize(k + 1);
      results.push_back(solveStack(cut, spec));
      ASSERT_EQ(results.back().status, Status::kOptimal) << results.back().message;
    }
    // Level 0 (inequalities): satisfied whatever is below.
    const Level& top = full.levels[0];
    for (const HierarchicalResult& lower : results) {
      const Eigen::VectorXd cx = top.C * lower.x;
      for (int i = 0; i < spec.top_inequalities; ++i) {
        EXPECT_GE(cx[i], top.l[i] - kPriorityTolerance);
        EXPECT_LE(cx[i], top.u[i] + kPriorityTolerance);
      }
    }
    // Each task level: its task error and achieved value whatever the levels below it ask.
    for (int k = 1; k < r; ++k) {
      const Level& level = full.levels[k];
      for (int below = k + 1; below < r; ++below) {
        const Eigen::VectorXd& x = results[below].x;
        EXPECT_NEAR((level.A * x - level.b).norm(), results[k].levels[k].equality_error,
                    kPriorityTolerance)
            << "level " << k << " with " << below << " below, trial " << trial;
        EXPECT_LT((level.A * x - results[k].levels[k].achieved).norm(), kPriorityTolerance);
      }
    }
    // The lower levels do act (the test would be empty otherwise).
    posture_moved += (results[3].x - results[2].x).norm() > 1e-3;
    const Eigen::VectorXd cx = top.C * results[3].x;
    for (int i = 0; i < spec.top_inequalities; ++i) {
      inequalities_active += std::abs(cx[i] - top.l[i]) < 1e-9 || std::abs(cx[i] - top.u[i]) < 1e-9;
    }
  }
  EXPECT_GT(posture_moved, 40);
  EXPECT_GT(inequalities_active, 20);  // checked with active inequality rows, not only free ones
}

// Level 1 asks for x0 + x1 = 3 (conflicting with level 0's x0 + x1 = 1) and x0 - x1 = 0: the
// conflicting row gives way entirely (error 2), the compatible one is met.
TEST(HierarchicalQp, AConflictingLowerTaskGivesWay) {
  const std::vector<LevelShape> shapes = {{1, 0}, {2, 0}};
  HierarchicalProblem problem(2, shapes);
  problem.levels[0].A << 1.0, 1.0;
  problem.levels[0].b << 1.0;
  problem.levels[1].A << 1.0, 1.0, 1.0, -1.0;
  problem.levels[1].b << 3.0, 0.0;
  HierarchicalSolver solver(2, shapes);
  const HierarchicalResult& result = solver.solve(problem);
  ASSERT_EQ(result.status, Status::kOptimal) << result.message;
  EXPECT_NEAR(result.x[0], 0.5, 1e-7);
  EXPECT_NEAR(result.x[1], 0.5, 1e-7);
  EXPECT_NEAR(result.levels[0].equality_error, 0.0, 1e-7);
  EXPECT_NEAR(result.levels[1].equality_error, 2.0, 1e-7);
}

// Inequality rows a level cannot all meet (x0 >= 2 and x0 <= 1) end with the least violation
// (x0 = 1.5, slacks +-0.5); a lower level asking x0 = 10 cannot increase it.
TEST(HierarchicalQp, AnInfeasibleInequalityLevelKeepsItsLeastViolation) {
  const std::vector<LevelShape> shapes = {{0, 2}, {1, 0}};
  HierarchicalProblem problem(1, shapes);
  problem.levels[0].C << 1.0, 1.0;
  problem.levels[0].l << 2.0, -kInf;
  problem.levels[0].u << kInf, 1.0;
  problem.levels[1].A << 1.0;
  problem.levels[1].b << 10.0;
  HierarchicalSolver solver(1, shapes);
  const HierarchicalResult& result = solver.solve(problem);
  ASSERT_EQ(result.status, Status::kOptimal) << result.message;
  EXPECT_NEAR(result.x[0], 1.5, 1e-7);
  EXPECT_NEAR(result.levels[0].slack[0], -0.5, 1e-7);
  EXPECT_NEAR(result.levels[0].slack[1], 0.5, 1e-7);
  EXPECT_NEAR(result.levels[1].equality_error, 8.5, 1e-7);
}

// A satisfiable inequality level with a lower task pulling across it: the lower task stops on
// the boundary (the classic joint limit above an end-effector task).
TEST(HierarchicalQp, ASatisfiedInequalityStaysSatisfiedBelowIt) {
  const std::vector<LevelShape> shapes = {{0, 1}, {2, 0}};
  HierarchicalProblem problem(2, shapes);
  problem.levels[0].C << 1.0, 0.0;
  problem.levels[0].l << -kInf;
  problem.levels[0].u << 0.25;
  problem.levels[1].A = Eigen::MatrixXd::Identity(2, 2);
  problem.levels[1].b << 1.0, -1.0;
  HierarchicalSolver solver(2, shapes);
  const HierarchicalResult& result = solver.solve(problem);
  ASSERT_EQ(result.status, Status::kOptimal) << result.message;
  EXPECT_NEAR(result.x[0], 0.25, 1e-7);
  EXPECT_NEAR(result.x[1], -1.0, 1e-7);
  EXPECT_NEAR(result.levels[0].slack[0], 0.0, 1e-12);
}

TEST(HierarchicalQp, BoundsHoldAtEveryLevel) {
  std::mt19937 rng(3);
  const StackSpec spec;
  int bounds_active = 0;
  for (int trial = 0; trial < 20; ++trial) {
    HierarchicalProblem problem = randomStack(spec, 4, rng);
    problem.levels[3].b *= 10.0;  // a posture far outside the bounds
    const HierarchicalResult result = solveStack(problem, spec);
    ASSERT_EQ(result.status, Status::kOptimal) << result.message;
    EXPECT_LE(result.x.maxCoeff(), kBound + 1e-9);
    EXPECT_GE(result.x.minCoeff(), -kBound - 1e-9);
    bounds_active += result.x.cwiseAbs().maxCoeff() > kBound - 1e-9;
  }
  EXPECT_GT(bounds_active, 10);  // the posture pushed x onto the bounds
}

// Warm starts change the work, never the answer: a sequence of slowly varying problems solved
// by one solver equals fresh cold solves, and repeats need fewer steps.
TEST(HierarchicalQp, WarmStartsGiveTheColdAnswer) {
  std::mt19937 rng(5);
  const StackSpec spec;
  HierarchicalProblem problem = randomStack(spec, 4, rng);
  HierarchicalSolver warm(spec.n, shapesOf(spec, 4));
  int cold_iterations = 0;
  int warm_iterations = 0;
  for (int cycle = 0; cycle < 30; ++cycle) {
    problem.levels[1].b += 0.01 * randomVector(spec.first, rng);
    problem.levels[2].b += 0.01 * randomVector(spec.second, rng);
    const HierarchicalResult cold = solveStack(problem, spec);
    const HierarchicalResult& warmed = warm.solve(problem);
    ASSERT_EQ(warmed.status, Status::kOptimal) << warmed.message;
    EXPECT_LT((warmed.x - cold.x).norm(), 1e-8 * (1.0 + cold.x.norm())) << "cycle " << cycle;
    if (cycle > 0) {
      for (int k = 0; k < 4; ++k) {
        cold_iterations += cold.levels[k].iterations;
        warm_iterations += warmed.levels[k].iterations;
      }
    }
  }
  EXPECT_LT(warm_iterations, cold_iterations);
}

TEST(HierarchicalQp, WrongSizesNameTheLevelAndTheMember) {
  const StackSpec spec;
  std::mt19937 rng(1);
  HierarchicalProblem problem = randomStack(spec, 4, rng);
  problem.levels[1].name = "left_hand";
  problem.levels[1].A.resize(5, spec.n);
  HierarchicalSolver solver(spec.n, shapesOf(spec, 4));
  const HierarchicalResult& result = solver.solve(problem);
  EXPECT_EQ(result.status, Status::kInvalidInput);
  EXPECT_EQ(result.failed_level, 1);
  EXPECT_NE(result.message.find("level 1 'left_hand': A is 5 x 18, expected 6 x 18"),
            std::string::npos)
      << result.message;
}

// A level whose own QP fails (NaN in its target) stops the hierarchy there: the levels above
// keep their solution, which is what x holds.
TEST(HierarchicalQp, AFailingLevelKeepsTheSolutionOfTheLevelsAbove) {
  const StackSpec spec;
  std::mt19937 rng(2);
  HierarchicalProblem problem = randomStack(spec, 4, rng);
  HierarchicalProblem top_three = problem;
  top_three.levels.resize(3);
  const HierarchicalResult reference = solveStack(top_three, spec);
  problem.levels[3].b[4] = std::numeric_limits<double>::quiet_NaN();
  problem.levels[3].name = "posture";
  HierarchicalSolver solver(spec.n, shapesOf(spec, 4));
  const HierarchicalResult& result = solver.solve(problem);
  EXPECT_EQ(result.status, Status::kInvalidInput);
  EXPECT_EQ(result.failed_level, 3);
  EXPECT_NE(result.message.find("level 3 'posture'"), std::string::npos) << result.message;
  EXPECT_EQ(result.levels[2].status, Status::kOptimal);
  EXPECT_LT((result.x - reference.x).norm(), 1e-12);
}

}  // namespace
}  // namespace jolt::qp
