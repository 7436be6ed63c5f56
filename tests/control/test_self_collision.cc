// Self-collision CBF (SelfCollisionAvoidance, seed 000 §2 eq. (25) on robot capsule pairs): the
// relative distance Jacobian n^T (J_pa - J_pb) and its Jdot qd terms against finite differences,
// config errors, and a closed loop on the model's own dynamics that presses two capsules together.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "control_fixtures.h"
#include "jolt/config/config.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/posture_task.h"
#include "jolt/control/kinds/self_collision_avoidance.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/test_assets/counting_allocator.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using test_assets::panda;

RobotCapsule capsule(const std::string& name, const std::string& frame, Eigen::Vector3d a,
                     Eigen::Vector3d b, double radius) {
  return {name, panda().frameId(frame), a, b, radius};
}

// Some capsules of configs/panda_reach.yaml (frame coordinates) and the fixed base.
std::vector<RobotCapsule> pandaCapsules() {
  return {capsule("link0", "panda_link0", {-0.09, 0, 0.06}, {-0.06, 0, 0.06}, 0.06),
          capsule("link1", "panda_link1", {0, 0, -0.333}, {0, 0, -0.05}, 0.06),
          capsule("link3", "panda_link3", {0, 0, -0.22}, {0, 0, -0.07}, 0.06),
          capsule("link5", "panda_link5", {0, 0, -0.31}, {0, 0, -0.21}, 0.06),
          capsule("link5_1", "panda_link5", {0, 0.08, -0.2}, {0, 0.08, -0.06}, 0.025),
          capsule("link7", "panda_link7", {0, 0, -0.06}, {0, 0, 0.08}, 0.04),
          capsule("hand", "panda_hand", {0, -0.05, 0.04}, {0, 0.05, 0.04}, 0.04)};
}

const std::vector<std::pair<std::string, std::string>> kPairs = {
    {"link1", "link3"}, {"link0", "hand"}, {"link1", "link7"},
    {"link3", "hand"},  {"link5", "hand"}, {"link5_1", "link7"}};

struct Evaluated {
  Eigen::MatrixXd A;
  Eigen::VectorXd lower, upper;
};

Evaluated evaluate(SelfCollisionAvoidance& constraint, model::Data& data, const Eigen::VectorXd& q,
                   const Eigen::VectorXd& qd) {
  model::update(panda(), data, q, qd);
  ControlContext context;
  context.model = &panda();
  context.data = &data;
  Evaluated out{Eigen::MatrixXd::Zero(constraint.numRows(), 7),
                Eigen::VectorXd::Constant(constraint.numRows(), -kInfinity),
                Eigen::VectorXd::Constant(constraint.numRows(), kInfinity)};
  BoundSet bounds;
  bounds.reset(7);
  constraint.update(context, out.A, out.lower, out.upper, bounds);
  return out;
}

TEST(SelfCollision, RowNamesAndConfigErrors) {
  CollisionGains gains;
  SelfCollisionAvoidance constraint(panda(), pandaCapsules(), gains, kPairs);
  ASSERT_EQ(constraint.numRows(), 6);
  EXPECT_EQ(constraint.rowNames()[0], "self_collision[link1-link3]");
  EXPECT_EQ(constraint.name(), "self_collision");
  using Pairs = std::vector<std::pair<std::string, std::string>>;
  EXPECT_THROW(SelfCollisionAvoidance(panda(), pandaCapsules(), gains, Pairs{{"link1", "nope"}}),
               std::invalid_argument);
  // Same frame: the distance can not change, the row would be constant.
  EXPECT_THROW(SelfCollisionAvoidance(panda(), pandaCapsules(), gains, Pairs{{"link5", "link5_1"}}),
               std::invalid_argument);
  EXPECT_THROW(SelfCollisionAvoidance(panda(), pandaCapsules(), gains,
                                      Pairs{{"link1", "link3"}, {"link3", "link1"}}),
               std::invalid_argument);
  gains.safety = gains.influence;
  EXPECT_THROW(SelfCollisionAvoidance(panda(), pandaCapsules(), gains, kPairs),
               std::invalid_argument);
}

// d_dot = A qd and d_ddot = A qdd + Jdot qd, with Jdot qd recovered from the lower bound
// lower = -Jdot qd - k1 d_dot - k2 (d - d_safe). Both capsules move (or one is the fixed base).
TEST(SelfCollision, RelativeJacobianAndBiasMatchFiniteDifferences) {
  CollisionGains gains;
  gains.influence = 10.0;  // every pair active
  SelfCollisionAvoidance constraint(panda(), pandaCapsules(), gains, kPairs);
  model::Data data(panda()), probe(panda());
  std::mt19937 rng(7);
  const Eigen::VectorXd lo = panda().lowerPositionLimits(), hi = panda().upperPositionLimits();
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<>(a, b)(rng); };
  int checked = 0;
  for (int sample = 0; sample < 20; ++sample) {
    Eigen::VectorXd q(7), qd(7), qdd(7);
    for (int i = 0; i < 7; ++i) {
      q[i] = uniform(lo[i] + 0.1, hi[i] - 0.1);
      qd[i] = uniform(-1.5, 1.5);
      qdd[i] = uniform(-5, 5);
    }
    const Evaluated at = evaluate(constraint, data, q, qd);
    std::vector<double> distance(kPairs.size());
    for (size_t row = 0; row < kPairs.size(); ++row) distance[row] = constraint.pairDistance(row);
    // d_dot: central difference of the distance along qd.
    const double h = 1e-6;
    std::vector<double> plus(kPairs.size()), minus(kPairs.size());
    evaluate(constraint, probe, q + h * qd, qd);
    for (size_t row = 0; row < kPairs.size(); ++row) plus[row] = constraint.pairDistance(row);
    evaluate(constraint, probe, q - h * qd, qd);
    for (size_t row = 0; row < kPairs.size(); ++row) minus[row] = constraint.pairDistance(row);
    evaluate(constraint, data, q, qd);  // restore
    for (size_t row = 0; row < kPairs.size(); ++row) {
      const double rate = at.A.row(row).dot(qd);
      EXPECT_NEAR(rate, (plus[row] - minus[row]) / (2 * h), 1e-6 * (1 + std::abs(rate)))
          << "sample " << sample << " " << constraint.rowNames()[row];
      // d_ddot of the two closest points, each fixed to its link, along a fixed normal:
      // f(t) = n^T (v_pa - v_pb) on q(t) = q + t qd + t^2/2 qdd, qd(t) = qd + t qdd.
      const auto [a, b] = constraint.pair(row);
      const collision::DistanceResult closest =
          collision::distance(constraint.worldCapsule(panda(), data, a),
                              constraint.worldCapsule(panda(), data, b), kInfinity);
      const int frame_a = constraint.capsules()[a].frame, frame_b = constraint.capsules()[b].frame;
      const Eigen::Vector3d local_a =
          model::framePose(panda(), data, frame_a).inverse() * closest.robot_point;
      const Eigen::Vector3d local_b =
          model::framePose(panda(), data, frame_b).inverse() * closest.obstacle_point;
      auto normal_velocity = [&](double t) {
        const Eigen::VectorXd qt = q + t * qd + 0.5 * t * t * qdd, qdt = qd + t * qdd;
        model::forwardKinematics(panda(), probe, qt, qdt);
        auto point_velocity = [&](int frame, const Eigen::Vector3d& local) {
          const Eigen::Isometry3d pose = model::framePose(panda(), probe, frame);
          const model::Vector6d twist = model::frameVelocity(panda(), probe, frame);
          return Eigen::Vector3d(twist.head<3>() + twist.tail<3>().cross(pose.linear() * local));
        };
        return closest.normal.dot(point_velocity(frame_a, local_a) -
                                  point_velocity(frame_b, local_b));
      };
      const double dt = 1e-5;
      const double d_ddot = (normal_velocity(dt) - normal_velocity(-dt)) / (2 * dt);
      const double bias = -at.lower[row] - gains.gain_velocity * rate -
                          gains.gain_distance * (distance[row] - gains.safety);
      EXPECT_NEAR(at.A.row(row).dot(qdd) + bias, d_ddot, 1e-5 * (1 + std::abs(d_ddot)))
          << "sample " << sample << " " << constraint.rowNames()[row];
      EXPECT_TRUE(std::isinf(at.upper[row]));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 20 * 6);
}

// self_collision_avoidance.h: no allocation per cycle, every pair active (the capsule poses,
// the distance, the relative Jacobian and Jdot qd of each row), counted with the malloc family.
TEST(SelfCollision, UpdateDoesNotAllocate) {
  constexpr int kCycles = 20;
  constexpr double kPeriod = 1e-3;  // [s]
  CollisionGains gains;
  gains.influence = 10.0;  // every pair active
  SelfCollisionAvoidance constraint(panda(), pandaCapsules(), gains, kPairs);
  model::Data data(panda());
  Eigen::VectorXd q = test_assets::readyPosture();
  const Eigen::VectorXd qd =
      (Eigen::VectorXd(7) << 0.1, -0.2, 0.15, 0.3, -0.1, 0.2, 0.05).finished();
  ControlContext context;
  context.model = &panda();
  context.data = &data;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(constraint.numRows(), 7);
  Eigen::VectorXd lower(constraint.numRows()), upper(constraint.numRows());
  BoundSet bounds;
  bounds.reset(7);
  model::update(panda(), data, q, qd);
  constraint.update(context, A, lower, upper, bounds);  // warm-up
  int finite_rows = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 0; cycle < kCycles; ++cycle) {
    q += kPeriod * qd;
    model::update(panda(), data, q, qd);
    A.setZero();
    lower.setConstant(-kInfinity);
    upper.setConstant(kInfinity);
    constraint.update(context, A, lower, upper, bounds);
    finite_rows += (lower.array() > -kInfinity).count();
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(finite_rows, kCycles * constraint.numRows());
}

TEST(SelfCollision, RowsInactiveBeyondTheInfluenceDistance) {
  CollisionGains gains;
  gains.influence = 0.05;
  SelfCollisionAvoidance constraint(panda(), pandaCapsules(), gains, {{"link0", "hand"}});
  model::Data data(panda());
  Eigen::VectorXd q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;  // ready pose: hand far from the base
  const Evaluated at = evaluate(constraint, data, q, Eigen::VectorXd::Zero(7));
  EXPECT_TRUE(std::isinf(at.lower[0]) && at.lower[0] < 0);
  EXPECT_TRUE(at.A.isZero());
  EXPECT_TRUE(std::isinf(constraint.minimumDistance()));
}

// Closed loop on the model (panda_reach.yaml controller): a strong posture target with
// q2 = -1.6 rad drives the link3 capsule into the link1 capsule (they touch at |q2| = 1.287);
// the CBF stops it at the safety distance. Without the constraint the capsules do intersect.
double closestLink1Link3(bool self_collision_enabled, double* final_q2) {
  // The Panda profile leaves link1-link3 out (the scene excludes the pair: the real links cannot
  // touch), but its capsules are the best test of two moving capsules closing on each other, so
  // the pair is added here.
  static const config::Node root =
      config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml");
  control::ScenarioRobot robot = control::scenarioRobotFromConfig(root);
  robot.profile.self_collision_pairs.emplace_back("panda_link1", "panda_link3");
  auto controller =
      buildQpController(panda(), root["controller"]["qp"],
                        {Eigen::VectorXd::Zero(7), Eigen::VectorXd::Constant(7, 10.0)},
                        robot.profile, test_fixtures::reachScene());
  auto* self = controller->constraintAs<SelfCollisionAvoidance>("self_collision");
  EXPECT_NE(self, nullptr);
  if (!self) return 0.0;
  self->setEnabled(self_collision_enabled);
  int row = -1;
  for (int i = 0; i < self->numRows(); ++i) {
    if (self->rowNames()[i] == "self_collision[panda_link1-panda_link3]") row = i;
  }
  EXPECT_GE(row, 0);
  const auto [a, b] = self->pair(row);
  controller->taskAs<EndEffectorPoseTask>("ee_pose")->setWeight(0.0);
  auto* posture = controller->taskAs<PostureTask>("posture");
  posture->setGains(Eigen::VectorXd::Constant(7, 100.0), Eigen::VectorXd::Constant(7, 20.0));
  posture->setWeight(100.0);
  Eigen::VectorXd q(7), target(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  target = q;
  target[1] = -1.6;
  posture->setReference(target);
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(7), tau_previous;
  model::Data data(panda());
  double closest = kInfinity;
  for (int k = 0; k < 3000; ++k) {
    const ControlResult& result = controller->compute(k * 1e-3, q, qd, tau_previous);
    EXPECT_FALSE(result.fallback_active) << k << ": " << result.message;
    if (result.fallback_active) break;
    tau_previous = result.tau;
    model::update(panda(), data, q, qd);
    const Eigen::VectorXd qdd = data.mass_matrix.ldlt().solve(result.tau - data.bias);
    qd += 1e-3 * qdd;
    q += 1e-3 * qd;
    model::forwardKinematics(panda(), data, q);
    closest = std::min(closest, collision::distance(self->worldCapsule(panda(), data, a),
                                                    self->worldCapsule(panda(), data, b), kInfinity)
                                    .distance);
  }
  *final_q2 = q[1];
  return closest;
}

TEST(SelfCollision, CbfKeepsLink1AndLink3ApartInClosedLoop) {
  double q2 = 0.0;
  const double with = closestLink1Link3(true, &q2);
  EXPECT_GT(with, 0.0);
  EXPECT_LT(with, 0.01);  // it did press: stopped near the 5 mm safety distance
  EXPECT_LT(q2, -1.1);
  const double without = closestLink1Link3(false, &q2);
  EXPECT_LT(without, -0.005);  // the target really makes them intersect
  EXPECT_LT(q2, -1.5);
}

}  // namespace
}  // namespace jolt::control
