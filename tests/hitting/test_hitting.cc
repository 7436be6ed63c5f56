// Unit tests of the hitting math (jolt/control/hitting.h, seed 000 §6): the analytic gradients
// of the directional inertia and of the Stein divergence against central finite differences on
// the Panda model, the Stein divergence's properties, the null-space projector, the momentum
// transfer and slide formulas, and the hitting DS converging to its line.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "jolt/control/hitting.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control::hitting {
namespace {

const model::Model& panda() { return test_assets::panda(); }

// Random joint positions inside the limits (away from them by 0.2 rad).
Eigen::VectorXd randomPosture(std::mt19937& rng) {
  const Eigen::VectorXd lo = panda().lowerPositionLimits(), hi = panda().upperPositionLimits();
  Eigen::VectorXd q(panda().nv());
  for (int i = 0; i < q.size(); ++i) {
    q[i] = std::uniform_real_distribution<double>(lo[i] + 0.2, hi[i] - 0.2)(rng);
  }
  return q;
}

struct Evaluated {
  Eigen::Matrix3d inertia;
  double lambda;
};

// Lambda_t and lambda_h at q by the model's own operational-space inertia (no InertiaShaping).
Evaluated evaluate(const Eigen::VectorXd& q, int frame, const Eigen::Vector3d& offset,
                   const Eigen::Vector3d& h) {
  model::Data data(panda());
  model::update(panda(), data, q, Eigen::VectorXd::Zero(q.size()));
  model::Matrix6Xd J(6, panda().nv());
  model::frameJacobian(panda(), data, frame, J);
  const Eigen::Isometry3d pose = model::framePose(panda(), data, frame);
  const Eigen::Vector3d arm = pose.linear() * offset;
  Eigen::MatrixXd Jp(3, panda().nv());
  for (int j = 0; j < panda().nv(); ++j) {
    Jp.col(j) = J.col(j).head<3>() - arm.cross(J.col(j).tail<3>());
  }
  model::MatrixUpTo6d lambda;
  model::operationalSpaceInertia(panda(), data, Jp, lambda);
  Evaluated out;
  out.inertia = lambda;
  out.lambda = h.normalized().dot(out.inertia * h.normalized());
  return out;
}

constexpr double kStep = 1e-6;  // [rad] central differences

TEST(DirectionalInertia, AnalyticGradientMatchesFiniteDifferences) {
  std::mt19937 rng(20);
  const int frame = panda().frameId("panda_contact");
  const Eigen::Vector3d offset(0.04, -0.04, 0.0);  // an off-centre contact point
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = randomPosture(rng);
    const Eigen::Vector3d h = Eigen::Vector3d::Random().normalized();
    model::Data data(panda());
    model::update(panda(), data, q, Eigen::VectorXd::Zero(7));
    InertiaShaping shaping(panda(), frame, offset);
    shaping.update(data);
    Eigen::VectorXd gradient(7);
    const double lambda = shaping.directionalInertiaGradient(h, gradient);
    const Evaluated here = evaluate(q, frame, offset, h);
    EXPECT_NEAR(lambda, here.lambda, 1e-9 * here.lambda);
    EXPECT_TRUE(shaping.inertia().isApprox(here.inertia, 1e-9));
    Eigen::VectorXd numeric(7);
    for (int k = 0; k < 7; ++k) {
      Eigen::VectorXd plus = q, minus = q;
      plus[k] += kStep;
      minus[k] -= kStep;
      numeric[k] =
          (evaluate(plus, frame, offset, h).lambda - evaluate(minus, frame, offset, h).lambda) /
          (2.0 * kStep);
    }
    const double error = (gradient - numeric).norm() / std::max(1.0, numeric.norm());
    worst = std::max(worst, error);
    EXPECT_LT(error, 1e-5) << "trial " << trial << "\nanalytic " << gradient.transpose()
                           << "\nnumeric  " << numeric.transpose();
  }
  std::printf("directional inertia gradient: worst relative error %.2e over 20 postures\n", worst);
}

TEST(DirectionalInertia, GradientAtTheFrameOriginToo) {
  // offset 0 and the hand frame (another body): the formula does not depend on the pad point.
  std::mt19937 rng(3);
  const int frame = panda().frameId("panda_link7");
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = randomPosture(rng);
    const Eigen::Vector3d h = Eigen::Vector3d::UnitX();
    model::Data data(panda());
    model::update(panda(), data, q, Eigen::VectorXd::Zero(7));
    InertiaShaping shaping(panda(), frame);
    shaping.update(data);
    Eigen::VectorXd gradient(7);
    shaping.directionalInertiaGradient(h, gradient);
    for (int k = 0; k < 7; ++k) {
      Eigen::VectorXd plus = q, minus = q;
      plus[k] += kStep;
      minus[k] -= kStep;
      const double numeric = (evaluate(plus, frame, Eigen::Vector3d::Zero(), h).lambda -
                              evaluate(minus, frame, Eigen::Vector3d::Zero(), h).lambda) /
                             (2.0 * kStep);
      EXPECT_NEAR(gradient[k], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << k;
    }
  }
}

Eigen::Matrix3d randomSpd(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3d a;
  for (int i = 0; i < 9; ++i) a(i) = u(rng);
  return a * a.transpose() + 0.5 * Eigen::Matrix3d::Identity();
}

TEST(SteinDivergence, IsADivergence) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d a = randomSpd(rng), b = randomSpd(rng);
    EXPECT_NEAR(steinDivergence(a, a), 0.0, 1e-12);
    EXPECT_GT(steinDivergence(a, b), 0.0);
    EXPECT_NEAR(steinDivergence(a, b), steinDivergence(b, a), 1e-12);
    // Invariant under congruence X -> C X C^T (a property of the S-divergence).
    const Eigen::Matrix3d c = randomSpd(rng);
    EXPECT_NEAR(steinDivergence(c * a * c.transpose(), c * b * c.transpose()),
                steinDivergence(a, b), 1e-10);
    // The closed form for commuting (diagonal) matrices: sum log((a_i + b_i) / (2 sqrt(a_i b_i))).
    const Eigen::Vector3d da(2.0, 5.0, 0.7), db(6.0, 1.0, 0.7);
    double expected = 0.0;
    for (int i = 0; i < 3; ++i)
      expected += std::log((da[i] + db[i]) / (2.0 * std::sqrt(da[i] * db[i])));
    EXPECT_NEAR(steinDivergence(da.asDiagonal().toDenseMatrix(), db.asDiagonal().toDenseMatrix()),
                expected, 1e-12);
  }
  EXPECT_THROW(steinDivergence(-Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()),
               std::invalid_argument);
}

TEST(SteinDivergence, MatrixGradientMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  constexpr double kEps = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d a = randomSpd(rng), b = randomSpd(rng);
    const Eigen::Matrix3d g = steinDivergenceGradient(a, b);
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j) {
        Eigen::Matrix3d e = Eigen::Matrix3d::Zero();
        e(i, j) = e(j, i) = 1.0;
        const double numeric =
            (steinDivergence(a + kEps * e, b) - steinDivergence(a - kEps * e, b)) / (2.0 * kEps);
        EXPECT_NEAR((g.array() * e.array()).sum(), numeric, 1e-7);
      }
    }
  }
}

TEST(SteinDivergence, JointGradientMatchesFiniteDifferences) {
  std::mt19937 rng(31);
  const int frame = panda().frameId("panda_contact");
  const Eigen::Vector3d offset(0.04, -0.04, 0.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = randomPosture(rng);
    const Eigen::Matrix3d target = randomSpd(rng) * 3.0;
    model::Data data(panda());
    model::update(panda(), data, q, Eigen::VectorXd::Zero(7));
    InertiaShaping shaping(panda(), frame, offset);
    shaping.update(data);
    Eigen::VectorXd gradient(7);
    const double value = shaping.steinGradient(target, gradient);
    EXPECT_NEAR(
        value,
        steinDivergence(evaluate(q, frame, offset, Eigen::Vector3d::UnitX()).inertia, target),
        1e-9);
    Eigen::VectorXd numeric(7);
    for (int k = 0; k < 7; ++k) {
      Eigen::VectorXd plus = q, minus = q;
      plus[k] += kStep;
      minus[k] -= kStep;
      numeric[k] = (steinDivergence(evaluate(plus, frame, offset, Eigen::Vector3d::UnitX()).inertia,
                                    target) -
                    steinDivergence(
                        evaluate(minus, frame, offset, Eigen::Vector3d::UnitX()).inertia, target)) /
                   (2.0 * kStep);
    }
    EXPECT_LT((gradient - numeric).norm() / std::max(1.0, numeric.norm()), 1e-5)
        << "analytic " << gradient.transpose() << "\nnumeric  " << numeric.transpose();
  }
}

TEST(NullSpace, ProjectorAnnihilatesTheJacobianAndIsIdempotent) {
  std::mt19937 rng(5);
  Eigen::MatrixXd n(7, 7);
  Eigen::VectorXd workspace(7);
  for (int rows : {3, 6}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::VectorXd q = randomPosture(rng);
      model::Data data(panda());
      model::forwardKinematics(panda(), data, q);
      model::Matrix6Xd J(6, 7);
      model::frameJacobian(panda(), data, panda().frameId("panda_contact"), J);
      const Eigen::MatrixXd Jr = J.topRows(rows);
      nullSpaceProjector(Jr, n, workspace);
      EXPECT_LT((Jr * n).norm(), 1e-10);
      EXPECT_LT((n * n - n).norm(), 1e-10);
      EXPECT_LT((n - n.transpose()).norm(), 1e-12);
      EXPECT_NEAR(n.trace(), 7.0 - rows, 1e-9);  // rank nv - rows
      // Equals I - J^+ J from the SVD pseudo-inverse.
      const Eigen::MatrixXd pinv = Jr.completeOrthogonalDecomposition().pseudoInverse();
      EXPECT_LT((n - (Eigen::MatrixXd::Identity(7, 7) - pinv * Jr)).norm(), 1e-9);
    }
  }
  // A rank-deficient J (two equal rows): the projector keeps the rank-2 null complement.
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(3, 7);
  j(0, 0) = j(1, 0) = 1.0;
  j(2, 3) = 2.0;
  nullSpaceProjector(j, n, workspace);
  EXPECT_NEAR(n.trace(), 5.0, 1e-9);
  EXPECT_LT((j * n).norm(), 1e-12);
}

TEST(MomentumTransfer, ConservesMomentumWithRestitution) {
  const double lambda = 5.0, mass = 0.5, e = 0.2, v = 1.1;
  const double box = boxSpeedAfterImpact(v, lambda, mass, e);
  const double robot = robotSpeedAfterImpact(v, lambda, mass, e);
  EXPECT_NEAR(lambda * v, lambda * robot + mass * box, 1e-12);  // momentum along h
  EXPECT_NEAR(box - robot, e * v, 1e-12);                       // Newton's restitution
  EXPECT_NEAR(preImpactSpeed(box, lambda, mass, e), v, 1e-12);
  // A very heavy robot gives (1 + e) v, an elastic equal-mass hit all of v.
  EXPECT_NEAR(boxSpeedAfterImpact(1.0, 1e9, mass, e), 1.2, 1e-8);
  EXPECT_NEAR(boxSpeedAfterImpact(1.0, 1.0, 1.0, 1.0), 1.0, 1e-12);
  // Sliding: v^2 / (2 mu g), and the launch speed inverts it.
  EXPECT_NEAR(slideDistance(launchSpeed(0.5, 0.1), 0.1), 0.5, 1e-12);
  EXPECT_NEAR(launchSpeed(0.5, 0.1, 9.81), std::sqrt(2 * 0.1 * 9.81 * 0.5), 1e-12);
  EXPECT_THROW(boxSpeedAfterImpact(1.0, 0.0, mass, e), std::invalid_argument);
  EXPECT_THROW(boxSpeedAfterImpact(1.0, lambda, mass, 1.5), std::invalid_argument);
  EXPECT_THROW(launchSpeed(0.5, 0.0), std::invalid_argument);
  EXPECT_THROW(slideDistance(-1.0, 0.1), std::invalid_argument);
}

TEST(HittingLine, DirectionIsHorizontalTowardsTheGoal) {
  const HittingLine line =
      hittingLine(Eigen::Vector3d(0.6, -0.1, 0.06), Eigen::Vector3d(1.0, 0.3, 0.5), 0.01);
  EXPECT_NEAR(line.direction.z(), 0.0, 1e-15);
  EXPECT_TRUE(line.direction.isApprox(Eigen::Vector3d(1, 1, 0).normalized()));
  EXPECT_NEAR(line.goal_distance, std::sqrt(0.32), 1e-12);
  EXPECT_NEAR(line.origin.z(), 0.07, 1e-15);
  const Eigen::Matrix3d axes = line.frame();
  EXPECT_TRUE((axes.transpose() * axes).isIdentity(1e-12));
  EXPECT_NEAR(axes.determinant(), 1.0, 1e-12);
  EXPECT_THROW(hittingLine(Eigen::Vector3d(0.6, 0, 0), Eigen::Vector3d(0.6, 0, 1.0)),
               std::invalid_argument);
}

// Integrates xdot = f(x) from several starts (seed 000 §6: the DS converges onto the hitting
// line and moves along it). With A = -a I the offset r = x - x_v keeps its direction and its
// length obeys the scalar ODE d' = -a (1 - exp(-d / sigma^2)) d: the 3D distance must follow that
// ODE (the oracle), decrease monotonically, and stay below the comparison bound
// d(t) <= 1 / (1 / d0 + a t / (2 sigma^2)) (from 1 - exp(-u) >= u / 2 for u <= 1; faster above).
TEST(HittingDs, ConvergesToTheHittingLineAndMovesAlongIt) {
  const HittingLine line =
      hittingLine(Eigen::Vector3d(0.6, -0.1, 0.06), Eigen::Vector3d(1.2, 0.2, 0.06));
  constexpr double kGain = 2.0, dt = 1e-3, kDuration = 6.0;
  constexpr int kSteps = static_cast<int>(kDuration / dt);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (const bool constant_speed : {false, true}) {
    HittingDs ds;
    ds.speed = 0.8;
    ds.gain = -kGain * Eigen::Matrix3d::Identity();
    ds.sigma = 0.1;
    ds.constant_speed = constant_speed;
    for (int trial = 0; trial < 10; ++trial) {
      Eigen::Vector3d x =
          line.origin - 0.5 * line.direction + Eigen::Vector3d(u(rng), u(rng), u(rng));
      const double start = line.distance(x);
      double previous = start, scalar = start;
      bool monotone = true;
      for (int step = 0; step < kSteps; ++step) {
        const Eigen::Vector3d f = hittingVelocity(line, ds, x);
        x += dt * f;
        // The scalar ODE, with the same time scaling (|f_c| / |f|) for the constant-speed DS.
        const double alpha = blending(scalar, ds.sigma);
        ds.constant_speed = false;
        const double raw = hittingVelocity(line, ds, x - dt * f).norm();
        ds.constant_speed = constant_speed;
        const double scale = constant_speed ? ds.speed / raw : 1.0;
        scalar -= dt * scale * kGain * (1.0 - alpha) * scalar;
        const double d = line.distance(x);
        monotone = monotone && d <= previous + 1e-12;
        previous = d;
      }
      EXPECT_TRUE(monotone) << "trial " << trial;
      EXPECT_NEAR(previous, scalar, 1e-9) << "trial " << trial;
      const double sigma2 = ds.sigma * ds.sigma;
      const double bound = 1.0 / (1.0 / start + kGain * kDuration / (2.0 * sigma2));
      EXPECT_LT(previous, bound) << "trial " << trial;
      const Eigen::Vector3d v = hittingVelocity(line, ds, x);
      // Along the line: the direction is h to 1e-3 rad; the raw DS is slower than v_h by
      // alpha (exp(-d / sigma^2)), the constant-speed DS moves at exactly v_h.
      EXPECT_GT(v.normalized().dot(line.direction), std::cos(1e-3)) << "trial " << trial;
      if (constant_speed) {
        EXPECT_NEAR(v.norm(), ds.speed, 1e-12);
      } else {
        EXPECT_NEAR(v.dot(line.direction), blending(previous, ds.sigma) * ds.speed, 1e-9);
      }
    }
  }
}

TEST(HittingDs, JacobianMatchesFiniteDifferences) {
  const HittingLine line =
      hittingLine(Eigen::Vector3d(0.6, -0.1, 0.06), Eigen::Vector3d(1.2, 0.2, 0.06));
  HittingDs ds;
  ds.speed = 0.8;
  ds.gain = Eigen::Vector3d(-2.0, -3.0, -4.0).asDiagonal();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  constexpr double kEps = 1e-7;
  for (int trial = 0; trial < 40; ++trial) {
    ds.constant_speed = trial % 2 == 1;
    const Eigen::Vector3d x = line.origin + Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d analytic = hittingVelocityJacobian(line, ds, x);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = kEps * Eigen::Vector3d::Unit(k);
      const Eigen::Vector3d numeric =
          (hittingVelocity(line, ds, x + e) - hittingVelocity(line, ds, x - e)) / (2 * kEps);
      EXPECT_LT((analytic.col(k) - numeric).norm(), 1e-5) << trial << " column " << k;
    }
  }
}

}  // namespace
}  // namespace jolt::control::hitting
