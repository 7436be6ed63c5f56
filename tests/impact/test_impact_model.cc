// Unit tests of the impact maps (seed 004, design "Impact-aware constraints") against
// independent evaluations and finite differences, and of ImpactConstraint in a small closed
// loop on the model.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "jolt/control/impact_identifier.h"
#include "jolt/control/impact_model.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/qp/problem.h"
#include "jolt/qp/solver.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using test_assets::panda;
using test_assets::readyPosture;

ExpectedContact boxTop(ImpulseModel impulse_model = ImpulseModel::kSticking) {
  ExpectedContact contact;
  contact.name = "box_top";
  contact.frame = panda().frameId("panda_contact");
  contact.normal = Eigen::Vector3d(0.2, 0.1, 1.0).normalized();  // not axis-aligned on purpose
  contact.surface_point = Eigen::Vector3d(0.5, 0.0, 0.12);
  contact.restitution = 0.3;
  contact.impact_duration = 0.008;
  contact.zone_distance = 0.5;
  contact.max_impulsive_force = 500.0;
  contact.impulse_model = impulse_model;
  return contact;
}

struct Sample {
  Eigen::VectorXd q, qd, qdd;
};

Sample randomSample(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Sample sample;
  sample.q = readyPosture();
  sample.qd.resize(7);
  sample.qdd.resize(7);
  for (int i = 0; i < 7; ++i) {
    sample.q[i] += 0.3 * unit(rng);
    sample.qd[i] = 0.8 * unit(rng);
    sample.qdd[i] = 5.0 * unit(rng);
  }
  return sample;
}

// Every quantity recomputed from scratch with the model's own operational-space inertia and a
// dense solve with M (independent of ImpactModel's factorisation path).
struct Reference {
  Eigen::Vector3d v_before, dv, impulse, force;
  Eigen::VectorXd joint_velocity_jump, joint_velocity_after, torque_jump;
};

Reference reference(const ExpectedContact& contact, const Eigen::VectorXd& q,
                    const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd, double dt) {
  model::Data data(panda());
  model::update(panda(), data, q, qd);
  model::Matrix6Xd frame_jacobian(6, 7);
  model::frameJacobian(panda(), data, contact.frame, frame_jacobian);
  const Eigen::MatrixXd J = frame_jacobian.topRows<3>();
  const Eigen::Vector3d jdot_qd = model::frameJdotQd(panda(), data, contact.frame).head<3>();
  model::MatrixUpTo6d lambda;
  model::operationalSpaceInertia(panda(), data, J, lambda);
  const Eigen::Vector3d& n = contact.normal;
  Reference r;
  r.v_before = J * (qd + dt * qdd) + dt * jdot_qd;
  r.dv = -(1.0 + contact.restitution) * n * n.dot(r.v_before);
  if (contact.impulse_model == ImpulseModel::kSticking) {
    r.impulse = lambda * r.dv;
  } else {
    const double effective_mass = model::effectiveMass(panda(), data, J, n);
    r.impulse = effective_mass * n * n.dot(r.dv);
  }
  r.force = r.impulse / contact.impact_duration;
  r.joint_velocity_jump = data.mass_matrix.ldlt().solve(J.transpose() * r.impulse);
  r.joint_velocity_after = qd + dt * qdd + r.joint_velocity_jump;
  r.torque_jump = J.transpose() * r.force;
  return r;
}

void expectNear(const Eigen::VectorXd& actual, const Eigen::VectorXd& expected, double tolerance,
                const char* what) {
  EXPECT_LE((actual - expected).norm(), tolerance * (1.0 + expected.norm()))
      << what << "\n actual   " << actual.transpose() << "\n expected " << expected.transpose();
}

class ImpactMapsTest : public ::testing::TestWithParam<ImpulseModel> {};

TEST_P(ImpactMapsTest, EveryMapMatchesTheDirectEvaluation) {
  std::mt19937 rng(7);
  const ExpectedContact contact = boxTop(GetParam());
  ImpactModel impact(panda(), contact);
  model::Data data(panda());
  for (int trial = 0; trial < 20; ++trial) {
    const Sample s = randomSample(rng);
    const double dt = 0.001;
    model::update(panda(), data, s.q, s.qd);
    impact.update(data, dt);
    const ImpactMaps& maps = impact.maps();
    const Reference r = reference(contact, s.q, s.qd, s.qdd, dt);
    expectNear(maps.contact_velocity_before.evaluate(s.qdd), r.v_before, 1e-10, "v-");
    expectNear(maps.velocity_jump.evaluate(s.qdd), r.dv, 1e-10, "dv");
    expectNear(maps.impulse.evaluate(s.qdd), r.impulse, 1e-9, "impulse");
    expectNear(maps.impulsive_force.evaluate(s.qdd), r.force, 1e-9, "force");
    expectNear(maps.joint_velocity_jump.evaluate(s.qdd), r.joint_velocity_jump, 1e-9, "dqd");
    expectNear(maps.joint_velocity_after.evaluate(s.qdd), r.joint_velocity_after, 1e-9, "qd+");
    expectNear(maps.torque_jump.evaluate(s.qdd), r.torque_jump, 1e-9, "dtau");
  }
}

// Perturb qdd one coordinate at a time: the finite difference of the directly evaluated
// quantity must equal the corresponding column of each map's linear part (they are affine).
TEST_P(ImpactMapsTest, LinearPartsMatchFiniteDifferencesInQdd) {
  std::mt19937 rng(11);
  const ExpectedContact contact = boxTop(GetParam());
  ImpactModel impact(panda(), contact);
  model::Data data(panda());
  const Sample s = randomSample(rng);
  const double dt = 0.002;
  const double step = 1e-3;
  model::update(panda(), data, s.q, s.qd);
  impact.update(data, dt);
  const ImpactMaps& maps = impact.maps();
  const Reference base = reference(contact, s.q, s.qd, s.qdd, dt);
  for (int i = 0; i < 7; ++i) {
    Eigen::VectorXd qdd = s.qdd;
    qdd[i] += step;
    const Reference perturbed = reference(contact, s.q, s.qd, qdd, dt);
    const double tolerance = 1e-6;
    expectNear((perturbed.v_before - base.v_before) / step,
               maps.contact_velocity_before.linear.col(i), tolerance, "dv-/dqdd");
    expectNear((perturbed.dv - base.dv) / step, maps.velocity_jump.linear.col(i), tolerance,
               "ddv/dqdd");
    expectNear((perturbed.impulse - base.impulse) / step, maps.impulse.linear.col(i), tolerance,
               "dI/dqdd");
    expectNear((perturbed.force - base.force) / step, maps.impulsive_force.linear.col(i), tolerance,
               "dF/dqdd");
    expectNear((perturbed.joint_velocity_jump - base.joint_velocity_jump) / step,
               maps.joint_velocity_jump.linear.col(i), tolerance, "d(dqd)/dqdd");
    expectNear((perturbed.joint_velocity_after - base.joint_velocity_after) / step,
               maps.joint_velocity_after.linear.col(i), tolerance, "dqd+/dqdd");
    expectNear((perturbed.torque_jump - base.torque_jump) / step, maps.torque_jump.linear.col(i),
               tolerance, "d(dtau)/dqdd");
  }
}

// v- is the one-step prediction of the contact velocity: integrating (q, qd) over a short step
// h with qdd and reading the frame velocity agrees to O(h^2) (checks the Jdot qd term).
TEST_P(ImpactMapsTest, PreImpactVelocityIsTheOneStepPrediction) {
  std::mt19937 rng(3);
  const ExpectedContact contact = boxTop(GetParam());
  ImpactModel impact(panda(), contact);
  model::Data data(panda());
  const Sample s = randomSample(rng);
  for (double h : {1e-3, 1e-4}) {
    model::update(panda(), data, s.q, s.qd);
    impact.update(data, h);
    const Eigen::Vector3d predicted = impact.maps().contact_velocity_before.evaluate(s.qdd);
    model::Data next(panda());
    const Eigen::VectorXd qd_next = s.qd + h * s.qdd;
    const Eigen::VectorXd q_next = s.q + h * s.qd + 0.5 * h * h * s.qdd;
    model::forwardKinematics(panda(), next, q_next, qd_next);
    const Eigen::Vector3d actual = model::frameVelocity(panda(), next, contact.frame).head<3>();
    EXPECT_LE((predicted - actual).norm(), 50.0 * h * h) << "h = " << h;
  }
}

// A contact point offset from the frame (a pad corner): J is the Jacobian of that point (its
// velocity by finite differences of its position) and v- its one-step prediction to O(h^2).
TEST_P(ImpactMapsTest, OffsetContactPointHasThePointJacobianAndPrediction) {
  std::mt19937 rng(11);
  ExpectedContact contact = boxTop(GetParam());
  contact.offset = Eigen::Vector3d(0.04, -0.04, 0.0);
  ImpactModel impact(panda(), contact);
  model::Data data(panda());
  const Sample s = randomSample(rng);
  auto point = [&](const Eigen::VectorXd& q) {
    model::Data d(panda());
    model::forwardKinematics(panda(), d, q);
    return Eigen::Vector3d(model::framePose(panda(), d, contact.frame) * contact.offset);
  };
  model::update(panda(), data, s.q, s.qd);
  impact.update(data, 0.0);
  const double eps = 1e-6;
  const Eigen::Vector3d velocity_fd =
      (point(s.q + eps * s.qd) - point(s.q - eps * s.qd)) / (2.0 * eps);
  expectNear(impact.contactJacobian() * s.qd, velocity_fd, 1e-6, "point velocity");
  for (double h : {1e-3, 1e-4}) {
    impact.update(data, h);
    const Eigen::Vector3d predicted = impact.maps().contact_velocity_before.evaluate(s.qdd);
    const Eigen::VectorXd qd_next = s.qd + h * s.qdd;
    const Eigen::VectorXd q_next = s.q + h * s.qd + 0.5 * h * h * s.qdd;
    const Eigen::Vector3d actual =
        (point(q_next + eps * qd_next) - point(q_next - eps * qd_next)) / (2.0 * eps);
    EXPECT_LE((predicted - actual).norm(), 50.0 * h * h + 1e-6) << "h = " << h;
  }
}

// Post-impact contact velocity: the normal component is -e times the pre-impact one; with the
// sticking impulse the tangential components are unchanged.
TEST_P(ImpactMapsTest, PostImpactContactVelocityFollowsNewtonsRestitutionLaw) {
  std::mt19937 rng(5);
  const ExpectedContact contact = boxTop(GetParam());
  ImpactModel impact(panda(), contact);
  model::Data data(panda());
  const Sample s = randomSample(rng);
  model::update(panda(), data, s.q, s.qd);
  impact.update(data, 0.0);  // dt = 0: the jump for the current velocity
  const Eigen::Vector3d v_before = impact.contactJacobian() * s.qd;
  const Eigen::Vector3d v_after =
      impact.contactJacobian() * (s.qd + impact.maps().joint_velocity_jump.offset);
  const Eigen::Vector3d& n = contact.normal;
  EXPECT_NEAR(n.dot(v_after), -contact.restitution * n.dot(v_before), 1e-10);
  if (GetParam() == ImpulseModel::kSticking) {
    const Eigen::Matrix3d tangent = Eigen::Matrix3d::Identity() - n * n.transpose();
    expectNear(tangent * v_after, tangent * v_before, 1e-10, "tangential velocity");
  } else {
    expectNear(Eigen::Vector3d(impact.maps().impulse.offset).cross(n), Eigen::Vector3d::Zero(),
               1e-12, "impulse along n");
  }
}

INSTANTIATE_TEST_SUITE_P(BothImpulseModels, ImpactMapsTest,
                         ::testing::Values(ImpulseModel::kSticking, ImpulseModel::kFrictionless));

TEST(ImpactModel, ContactInertiaEqualsTheOperationalSpaceInertia) {
  ImpactModel impact(panda(), boxTop());
  model::Data data(panda());
  model::update(panda(), data, readyPosture(), Eigen::VectorXd::Constant(7, 0.1));
  impact.update(data, 0.001);
  model::MatrixUpTo6d lambda;
  model::operationalSpaceInertia(panda(), data, impact.contactJacobian(), lambda);
  EXPECT_TRUE(impact.maps().contact_inertia.isApprox(lambda, 1e-10));
}

TEST(ImpactModel, RejectsInvalidContacts) {
  ExpectedContact contact = boxTop();
  contact.restitution = 1.5;
  EXPECT_THROW(ImpactModel(panda(), contact), std::invalid_argument);
  contact = boxTop();
  contact.normal = Eigen::Vector3d(0, 0, 2);
  EXPECT_THROW(ImpactModel(panda(), contact), std::invalid_argument);
  contact = boxTop();
  contact.impact_duration = 0.0;
  EXPECT_THROW(ImpactModel(panda(), contact), std::invalid_argument);
  contact = boxTop();
  contact.frame = 1000;
  EXPECT_THROW(ImpactModel(panda(), contact), std::invalid_argument);
}

// --- ImpactConstraint ------------------------------------------------------------------------
ImpactBounds bounds(double velocity, double torque_fraction) {
  return {Eigen::VectorXd::Constant(7, velocity), torque_fraction * panda().effortLimits()};
}

ControlContext contextAt(model::Data& data, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                         double dt) {
  model::update(panda(), data, q, qd);
  ControlContext context;
  context.model = &panda();
  context.data = &data;
  context.dt = dt;
  context.contact_torque_map.resize(7, 0);
  return context;
}

TEST(ImpactConstraint, RowsAreNamedAndRelaxedOutsideTheImpactZone) {
  ExpectedContact contact = boxTop();
  contact.normal = Eigen::Vector3d::UnitZ();
  contact.zone_distance = 0.05;
  ImpactConstraint constraint(panda(), contact, bounds(2.0, 0.5));
  ASSERT_EQ(constraint.numRows(), 15);
  EXPECT_EQ(constraint.rowNames()[0], "post_impact_joint_velocity[box_top:panda_joint1]");
  EXPECT_EQ(constraint.rowNames()[7], "post_impact_torque[box_top:panda_joint1]");
  EXPECT_EQ(constraint.rowNames()[14], "impulsive_force[box_top]");
  model::Data data(panda());
  const ControlContext context = contextAt(data, readyPosture(), Eigen::VectorXd::Zero(7), 1e-3);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(15, 7);
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(15, -kInfinity);
  Eigen::VectorXd upper = Eigen::VectorXd::Constant(15, kInfinity);
  BoundSet bound_set;
  bound_set.reset(7);
  constraint.update(context, A, lower, upper, bound_set);  // the pad is ~0.3 m above z = 0.12
  EXPECT_FALSE(constraint.active());
  EXPECT_TRUE(A.isZero());
  EXPECT_TRUE((lower.array() == -kInfinity).all());
  EXPECT_TRUE((upper.array() == kInfinity).all());
}

TEST(ImpactConstraint, RowsEvaluateThePostImpactStateInsideTheZone) {
  const ExpectedContact contact = boxTop();
  ImpactConstraint constraint(panda(), contact, bounds(2.0, 0.5));
  model::Data data(panda());
  std::mt19937 rng(13);
  Sample s = randomSample(rng);
  // Approaching the surface (a separating contact relaxes the rows, tested below).
  {
    ImpactModel probe(panda(), contact);
    model::update(panda(), data, s.q, s.qd);
    probe.update(data, 0.0);
    if (contact.normal.dot(probe.maps().contact_velocity_before.offset) > 0.0) s.qd = -s.qd;
  }
  const ControlContext context = contextAt(data, s.q, s.qd, 1e-3);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(15, 7);
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(15, -kInfinity);
  Eigen::VectorXd upper = Eigen::VectorXd::Constant(15, kInfinity);
  BoundSet bound_set;
  bound_set.reset(7);
  constraint.update(context, A, lower, upper, bound_set);
  ASSERT_TRUE(constraint.active());
  const Reference r = reference(contact, s.q, s.qd, s.qdd, 1e-3);
  const Eigen::VectorXd row_values = A * s.qdd;
  const Eigen::VectorXd limits = panda().effortLimits() * 0.5;
  // qd+ within +-2: lower = -2 - offset, so A qdd - lower = qd+ + 2.
  expectNear(row_values.head(7) - lower.head(7), r.joint_velocity_after.array() + 2.0, 1e-9,
             "velocity rows");
  const Eigen::VectorXd tau = data.mass_matrix * s.qdd + data.bias;
  expectNear(row_values.segment(7, 7) - lower.segment(7, 7), tau + r.torque_jump + limits, 1e-8,
             "torque rows");
  EXPECT_NEAR(upper[14] - row_values[14], 500.0 - contact.normal.dot(r.force), 1e-8);
}

// Inside the zone but separating (n^T J qd > 0, e.g. the retreat): no impact can follow, and
// the linear model would predict a pulling impulse, so the rows are relaxed.
TEST(ImpactConstraint, RowsAreRelaxedWhileTheContactPointSeparates) {
  ExpectedContact contact = boxTop();
  contact.zone_distance = 1.0;
  ImpactConstraint constraint(panda(), contact, bounds(2.0, 0.5));
  model::Data data(panda());
  std::mt19937 rng(17);
  Sample s = randomSample(rng);
  ImpactModel probe(panda(), contact);
  model::update(panda(), data, s.q, s.qd);
  probe.update(data, 0.0);
  if (contact.normal.dot(probe.maps().contact_velocity_before.offset) < 0.0) s.qd = -s.qd;
  const ControlContext context = contextAt(data, s.q, s.qd, 1e-3);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(15, 7);
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(15, -kInfinity);
  Eigen::VectorXd upper = Eigen::VectorXd::Constant(15, kInfinity);
  BoundSet bound_set;
  bound_set.reset(7);
  constraint.update(context, A, lower, upper, bound_set);
  EXPECT_TRUE(constraint.active());  // in the zone ...
  EXPECT_TRUE(A.isZero());           // ... but relaxed
  EXPECT_TRUE((lower.array() == -kInfinity).all());
  EXPECT_TRUE((upper.array() == kInfinity).all());
}

// Seed 004 impulse distribution with a support contact (an established contact of the
// link-5 frame, sticking): the support keeps its velocity (J_s dqd = 0), the impacting point
// follows Newton's law, dqd = M^-1 (J^T I + J_s^T I_s), the maps stay affine in qdd (finite
// differences), and the torque jump is the generalized impulsive force of both contacts.
TEST_P(ImpactMapsTest, SupportContactsShareTheImpulse) {
  std::mt19937 rng(19);
  // A pad corner: with link 5 held, only the wrist joints move the impacting point, and the
  // pad centre lies on joint 7's axis (a sticking centre contact would be over-constrained:
  // the model rejects it as rank deficient).
  ExpectedContact contact = boxTop(GetParam());
  contact.offset = Eigen::Vector3d(0.04, -0.04, 0.0);
  ImpactModel impact(panda(), contact);
  model::Data data(panda());
  const Sample s = randomSample(rng);
  model::update(panda(), data, s.q, s.qd);
  std::vector<EstablishedContact> supports(1);
  model::Matrix6Xd frame_jacobian(6, 7);
  model::frameJacobian(panda(), data, panda().frameId("panda_link5"), frame_jacobian);
  supports[0].jacobian = frame_jacobian.topRows<3>();
  impact.update(data, 1e-3, supports);
  const ImpactMaps& maps = impact.maps();
  ASSERT_EQ(maps.support_impulses.offset.size(), 3);
  const Eigen::VectorXd dqd = maps.joint_velocity_jump.evaluate(s.qdd);
  expectNear(supports[0].jacobian * dqd, Eigen::Vector3d::Zero(), 1e-9, "support jump");
  const Eigen::Vector3d v_before = maps.contact_velocity_before.evaluate(s.qdd);
  const Eigen::Vector3d v_after = v_before + impact.contactJacobian() * dqd;
  const Eigen::Vector3d& n = contact.normal;
  EXPECT_NEAR(n.dot(v_after), -contact.restitution * n.dot(v_before), 1e-9);
  if (GetParam() == ImpulseModel::kSticking) {
    const Eigen::Matrix3d tangent = Eigen::Matrix3d::Identity() - n * n.transpose();
    expectNear(tangent * v_after, tangent * v_before, 1e-9, "tangential velocity");
  } else {
    expectNear(Eigen::Vector3d(maps.impulse.evaluate(s.qdd)).cross(n), Eigen::Vector3d::Zero(),
               1e-9, "impulse along n");
  }
  const Eigen::VectorXd generalized =
      impact.contactJacobian().transpose() * maps.impulse.evaluate(s.qdd) +
      supports[0].jacobian.transpose() * maps.support_impulses.evaluate(s.qdd);
  expectNear(data.mass_matrix * dqd, generalized, 1e-9, "M dqd = Jc^T Ibar");
  expectNear(maps.torque_jump.evaluate(s.qdd), generalized / contact.impact_duration, 1e-7,
             "torque jump");
  // Affine in qdd: finite differences of the evaluated maps equal the linear parts.
  const Eigen::VectorXd direction = Eigen::VectorXd::LinSpaced(7, 0.3, -0.2);
  const Eigen::VectorXd fd = maps.joint_velocity_jump.evaluate(s.qdd + direction) - dqd;
  expectNear(fd, maps.joint_velocity_jump.linear * direction, 1e-9, "linear jump");
  // The support takes part of the impulse: the joints' share differs from the free case.
  // A support that leaves the impacting point fewer than 3 free directions is rejected.
  ExpectedContact centre = boxTop(ImpulseModel::kSticking);
  ImpactModel over_constrained(panda(), centre);
  EXPECT_THROW(over_constrained.update(data, 1e-3, supports), std::runtime_error);
  ImpactModel free(panda(), contact);
  free.update(data, 1e-3);
  EXPECT_GT((free.maps().torque_jump.offset - maps.torque_jump.offset).norm(), 1e-6);
}

// Braking envelope: outside the zone one row keeps the normal approach speed below
// sqrt(v_cap^2 + 2 a (d - zone)), v_cap from the torque and force rows per unit speed; inside
// the zone the row is inactive and the impact rows take over.
TEST(ImpactConstraint, ApproachRowBoundsTheSpeedOutsideTheZone) {
  ExpectedContact contact = boxTop();
  contact.zone_distance = 0.05;
  contact.approach_deceleration = 5.0;
  ImpactConstraint constraint(panda(), contact, bounds(2.0, 0.5));
  ASSERT_EQ(constraint.numRows(), 16);
  EXPECT_EQ(constraint.rowNames()[15], "impact_approach[box_top]");
  model::Data data(panda());
  const Eigen::VectorXd qd = Eigen::VectorXd::Constant(7, 0.1);
  const ControlContext context = contextAt(data, readyPosture(), qd, 1e-3);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(16, 7);
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(16, -kInfinity);
  Eigen::VectorXd upper = Eigen::VectorXd::Constant(16, kInfinity);
  BoundSet bound_set;
  bound_set.reset(7);
  constraint.update(context, A, lower, upper, bound_set);  // ~0.36 m above the box top
  ASSERT_FALSE(constraint.active());
  EXPECT_TRUE(A.topRows(15).isZero());
  const ImpactMaps& maps = constraint.impactModel().maps();
  // v_cap by brute force: the largest s with |h + s dtau(1)| <= tau_res and s F(1) <= F_max.
  const Eigen::VectorXd limits = panda().effortLimits() * 0.5;
  double cap = 500.0 / maps.normal_force_per_speed;
  for (int i = 0; i < 7; ++i) {
    if (maps.torque_jump_per_speed[i] == 0.0) continue;
    cap = std::min(cap,
                   (limits[i] - std::abs(data.bias[i])) / std::abs(maps.torque_jump_per_speed[i]));
  }
  EXPECT_NEAR(constraint.affordableSpeed(), kApproachCapMargin * std::max(0.0, cap), 1e-12);
  const double allowed = std::sqrt(std::pow(constraint.affordableSpeed(), 2) +
                                   2.0 * 5.0 * (maps.surface_distance - 0.05));
  EXPECT_NEAR(constraint.allowedApproachSpeed(), allowed, 1e-12);
  // Row value + its offset = the one-step normal velocity: A qdd - lower = n^T v(qdd) + allowed.
  const Eigen::VectorXd qdd = Eigen::VectorXd::LinSpaced(7, -1.0, 1.0);
  ImpactModel probe(panda(), contact);
  probe.update(data, 1e-3);
  const double normal_velocity =
      contact.normal.dot(probe.maps().contact_velocity_before.evaluate(qdd));
  EXPECT_NEAR(A.row(15).dot(qdd) - lower[15], normal_velocity + allowed, 1e-9);
  EXPECT_EQ(upper[15], kInfinity);
  // Inside the zone: the approach row is off.
  contact.zone_distance = 1.0;
  ImpactConstraint inside(panda(), contact, bounds(2.0, 0.5));
  A.setZero();
  lower.setConstant(-kInfinity);
  inside.update(context, A, lower, upper, bound_set);
  ASSERT_TRUE(inside.active());
  EXPECT_TRUE(A.row(15).isZero());
  EXPECT_EQ(lower[15], -kInfinity);
}

// Closed loop on the model: a QP drives the pad towards a horizontal surface as fast as the
// task asks (1.5 m/s), subject to the impact rows with a tight post-impact velocity bound.
// When the pad crosses the surface the impact is applied (the model's own jump at the crossing
// state): the post-impact joint velocity stays within the bound, while without the constraint
// it does not.
double peakPostImpactVelocity(bool with_constraint, double velocity_bound, double* contact_speed) {
  ExpectedContact contact;
  contact.name = "surface";
  contact.frame = panda().frameId("panda_contact");
  contact.normal = Eigen::Vector3d::UnitZ();
  contact.restitution = 0.16;
  contact.impact_duration = 0.01;
  // The zone covers the whole approach: entering it at full speed would need a one-step
  // deceleration beyond any torque bound (the QP is infeasible then, see docs/impact.md).
  contact.zone_distance = 1.0;
  model::Data data(panda());
  Eigen::VectorXd q = readyPosture();
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(7);
  model::forwardKinematics(panda(), data, q);
  const double start_height = model::framePose(panda(), data, contact.frame).translation().z();
  contact.surface_point = Eigen::Vector3d(0, 0, start_height - 0.15);
  ImpactConstraint constraint(panda(), contact, bounds(velocity_bound, 10.0));
  ImpactModel jump_at_contact(panda(), contact);
  const double dt = 0.001;
  qp::Solver solver(7, 0, constraint.numRows());
  qp::Problem problem(7, 0, constraint.numRows());
  const Eigen::Vector3d desired_velocity(0, 0, -1.5);
  for (int k = 0; k < 2000; ++k) {
    const ControlContext context = contextAt(data, q, qd, dt);
    const double height = model::framePose(panda(), data, contact.frame).translation().z();
    if (height <= contact.surface_point.z()) {
      jump_at_contact.update(data, 0.0);
      *contact_speed = -model::frameVelocity(panda(), data, contact.frame)[2];
      return (qd + jump_at_contact.maps().joint_velocity_jump.offset).lpNorm<Eigen::Infinity>();
    }
    // Task: contact-frame acceleration Kd (v* - v), posture regularisation.
    model::Matrix6Xd J(6, 7);
    model::frameJacobian(panda(), data, contact.frame, J);
    const Eigen::Vector3d v = J.topRows<3>() * qd;
    const Eigen::Vector3d jdot_qd = model::frameJdotQd(panda(), data, contact.frame).head<3>();
    const Eigen::Vector3d desired_acceleration = 20.0 * (desired_velocity - v) - jdot_qd;
    const Eigen::MatrixXd Jv = J.topRows<3>();
    problem.H = Jv.transpose() * Jv + 1e-3 * Eigen::MatrixXd::Identity(7, 7);
    problem.g = -Jv.transpose() * desired_acceleration + 1e-3 * 10.0 * qd;
    problem.C.setZero();
    problem.l.setConstant(-kInfinity);
    problem.u.setConstant(kInfinity);
    BoundSet bound_set;
    bound_set.reset(7);
    if (with_constraint) constraint.update(context, problem.C, problem.l, problem.u, bound_set);
    const qp::Result& result = solver.solve(problem);
    EXPECT_EQ(result.status, qp::Status::kOptimal) << result.message;
    if (result.status != qp::Status::kOptimal) return kInfinity;
    const Eigen::VectorXd qdd = result.x;
    q += dt * qd + 0.5 * dt * dt * qdd;
    qd += dt * qdd;
  }
  ADD_FAILURE() << "the pad never reached the surface";
  return kInfinity;
}

TEST(ImpactConstraint, ClosedLoopKeepsThePostImpactVelocityWithinBounds) {
  const double bound = 1.0;
  double speed_unconstrained = 0, speed_constrained = 0;
  const double peak_unconstrained = peakPostImpactVelocity(false, bound, &speed_unconstrained);
  const double peak_constrained = peakPostImpactVelocity(true, bound, &speed_constrained);
  std::printf("post-impact max |qd|: without %.3f rad/s at %.3f m/s, with %.3f rad/s at %.3f m/s\n",
              peak_unconstrained, speed_unconstrained, peak_constrained, speed_constrained);
  EXPECT_GT(peak_unconstrained, bound);  // the scenario does need the constraint
  // One-step-ahead prediction: the state at the crossing differs from the predicted one by the
  // fraction of a step (measured: 3 % over at 1.4 m/s); allow 5 %.
  EXPECT_LE(peak_constrained, 1.05 * bound);
  EXPECT_GT(speed_constrained, 0.05);  // still hits the surface (the QP "filters" v_ref)
}

}  // namespace
}  // namespace jolt::control

// --- Robust rows (issue 21, docs/impact.md "Robust rows") -----------------------------------
namespace jolt::control {
namespace {

ExpectedContact robustBoxTop(double cone_angle) {
  ExpectedContact contact = boxTop();
  ImpactUncertainty set;
  set.restitution = Eigen::Vector2d(0.1, 0.5);
  set.impact_duration = Eigen::Vector2d(0.004, 0.016);
  set.surface_tolerance = 0.01;
  set.normal_cone_angle = cone_angle;
  contact.uncertainty = set;
  return contact;
}

// An approaching state inside the zone and its robust rows.
struct RobustRows {
  Sample s;
  Eigen::MatrixXd A;
  Eigen::VectorXd lower, upper;
};

RobustRows robustRowsAt(ImpactConstraint& constraint, const ExpectedContact& contact,
                        model::Data& data, unsigned seed) {
  RobustRows rows;
  std::mt19937 rng(seed);
  rows.s = randomSample(rng);
  ImpactModel probe(panda(), contact);
  model::update(panda(), data, rows.s.q, rows.s.qd);
  probe.update(data, 0.0);
  if (contact.normal.dot(probe.maps().contact_velocity_before.offset) > 0.0) rows.s.qd *= -1.0;
  const ControlContext context = contextAt(data, rows.s.q, rows.s.qd, 1e-3);
  const int m = constraint.numRows();
  rows.A = Eigen::MatrixXd::Zero(m, 7);
  rows.lower = Eigen::VectorXd::Constant(m, -kInfinity);
  rows.upper = Eigen::VectorXd::Constant(m, kInfinity);
  BoundSet bound_set;
  bound_set.reset(7);
  constraint.update(context, rows.A, rows.lower, rows.upper, bound_set);
  return rows;
}

// Each vertex block equals the nominal rows of a contact with that vertex's e, delta_t, n
// (evaluated independently by reference()): lo = (e_min, dt_max), hi = (e_max, dt_min).
TEST(RobustImpactRows, EachVertexBlockIsTheNominalRowOfThatVertex) {
  const ExpectedContact contact = robustBoxTop(0.0);
  ImpactConstraint constraint(panda(), contact, bounds(2.0, 0.5));
  ASSERT_EQ(constraint.numRows(), 2 * 15);
  EXPECT_EQ(constraint.rowNames()[0], "post_impact_joint_velocity[box_top@lo:panda_joint1]");
  EXPECT_EQ(constraint.rowNames()[15 + 7], "post_impact_torque[box_top@hi:panda_joint1]");
  EXPECT_EQ(constraint.rowNames()[29], "impulsive_force[box_top@hi]");
  model::Data data(panda());
  const RobustRows rows = robustRowsAt(constraint, contact, data, 21);
  ASSERT_TRUE(constraint.active());
  const Eigen::VectorXd limits = panda().effortLimits() * 0.5;
  const Eigen::VectorXd tau = data.mass_matrix * rows.s.qdd + data.bias;
  const Eigen::VectorXd values = rows.A * rows.s.qdd;
  const ImpactUncertainty& set = *contact.uncertainty;
  for (int v = 0; v < 2; ++v) {
    ExpectedContact vertex = contact;
    vertex.restitution = v == 0 ? set.restitution[0] : set.restitution[1];
    vertex.impact_duration = v == 0 ? set.impact_duration[1] : set.impact_duration[0];
    const Reference r = reference(vertex, rows.s.q, rows.s.qd, rows.s.qdd, 1e-3);
    const int row = 15 * v;
    expectNear(values.segment(row, 7) - rows.lower.segment(row, 7),
               r.joint_velocity_after.array() + 2.0, 1e-9, "velocity rows");
    expectNear(values.segment(row + 7, 7) - rows.lower.segment(row + 7, 7),
               tau + r.torque_jump + limits, 1e-8, "torque rows");
    EXPECT_NEAR(rows.upper[row + 14] - values[row + 14], 500.0 - contact.normal.dot(r.force), 1e-8);
  }
}

// The rows hold for every (e, delta_t) of the set: at any sampled pair the nominal row value
// lies between the two vertex values (affine in 1 + e and in (1 + e) / delta_t).
TEST(RobustImpactRows, EveryParameterOfTheSetLiesBetweenTheVertexRows) {
  const ExpectedContact contact = robustBoxTop(0.0);
  ImpactConstraint constraint(panda(), contact, bounds(2.0, 0.5));
  model::Data data(panda());
  const RobustRows rows = robustRowsAt(constraint, contact, data, 22);
  const Eigen::VectorXd values = rows.A * rows.s.qdd;
  const Eigen::VectorXd tau = data.mass_matrix * rows.s.qdd + data.bias;
  // Row values in physical units: qd+ and tau + dtau, both vertices.
  Eigen::MatrixXd vertex_values(14, 2);
  for (int v = 0; v < 2; ++v) {
    vertex_values.col(v).head(7) = values.segment(15 * v, 7) - rows.lower.segment(15 * v, 7) -
                                   Eigen::VectorXd::Constant(7, 2.0);
    vertex_values.col(v).tail(7) = values.segment(15 * v + 7, 7) -
                                   rows.lower.segment(15 * v + 7, 7) - panda().effortLimits() * 0.5;
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> e(0.1, 0.5), dt(0.004, 0.016);
  for (int k = 0; k < 50; ++k) {
    ExpectedContact sample = contact;
    sample.restitution = e(rng);
    sample.impact_duration = dt(rng);
    const Reference r = reference(sample, rows.s.q, rows.s.qd, rows.s.qdd, 1e-3);
    Eigen::VectorXd value(14);
    value << r.joint_velocity_after, tau + r.torque_jump;
    for (int i = 0; i < 14; ++i) {
      EXPECT_GE(value[i], vertex_values.row(i).minCoeff() - 1e-9) << "row " << i;
      EXPECT_LE(value[i], vertex_values.row(i).maxCoeff() + 1e-9) << "row " << i;
    }
  }
}

// The normal cone: 5 normals (nominal + the square pyramid's 4 edges at the cone angle's
// tangent), each named; the zone uses the nearest possible surface.
TEST(RobustImpactRows, NormalConeVerticesAreNamedAndCoverTheCone) {
  const double angle = 0.1;
  const std::vector<Eigen::Vector3d> normals = normalConeVertices(Eigen::Vector3d::UnitZ(), angle);
  ASSERT_EQ(normals.size(), 5u);
  for (size_t k = 1; k < normals.size(); ++k) {
    EXPECT_NEAR(normals[k].norm(), 1.0, 1e-12);
    // An edge of the pyramid circumscribing the cone: tilt atan(sqrt(2) tan(angle)).
    EXPECT_NEAR(std::acos(normals[k].z()), std::atan(std::sqrt(2.0) * std::tan(angle)), 1e-12);
  }
  const ExpectedContact contact = robustBoxTop(angle);
  ImpactConstraint constraint(panda(), contact, bounds(2.0, 0.5));
  ASSERT_EQ(constraint.numRows(), 2 * 5 * 15);
  EXPECT_EQ(constraint.rowNames()[15 * 4],
            "post_impact_joint_velocity[box_top@lo.n4:panda_joint1]");
  EXPECT_EQ(constraint.rowNames()[2 * 5 * 15 - 1], "impulsive_force[box_top@hi.n4]");
  model::Data data(panda());
  robustRowsAt(constraint, contact, data, 23);
  const ImpactMaps& maps = constraint.impactModel().maps();
  const double tilt =
      2.0 * std::sin(0.5 * angle) * (maps.contact_point - contact.surface_point).norm();
  EXPECT_NEAR(maps.nearest_surface_distance, maps.surface_distance - 0.01 - tilt, 1e-12);
}

TEST(RobustImpactRows, RejectsASetThatDoesNotHoldTheNominal) {
  ExpectedContact contact = robustBoxTop(0.0);
  contact.restitution = 0.6;  // outside [0.1, 0.5]
  EXPECT_THROW(ImpactModel(panda(), contact), std::invalid_argument);
  contact = robustBoxTop(0.0);
  contact.uncertainty->impact_duration = Eigen::Vector2d(0.02, 0.01);
  EXPECT_THROW(ImpactModel(panda(), contact), std::invalid_argument);
  contact = robustBoxTop(kMaxNormalConeAngle + 0.1);
  EXPECT_THROW(ImpactModel(panda(), contact), std::invalid_argument);
}

}  // namespace
}  // namespace jolt::control

namespace jolt::control {
namespace {

// The constraint side of online identification (ImpactLearning; the node-side identifier is
// not written yet, docs/impact.md "Remains"): estimates narrow the set to their hull widened by
// the margins, inside the configured set; an estimate outside it widens the set to cover it.
TEST(RobustImpactRows, ObservedImpactsNarrowTheSetWithinTheConfiguredOne) {
  ExpectedContact contact = robustBoxTop(0.0);
  contact.uncertainty->impact_duration = Eigen::Vector2d(0.004, 0.016);
  ImpactLearning learning;
  learning.enabled = true;
  learning.restitution_margin = 0.03;
  learning.duration_margin = 0.001;
  learning.window = 3;
  ImpactConstraint constraint(panda(), contact, bounds(2.0, 0.5), learning);
  const auto observe = [&](const std::string& name, double e, double duration) {
    ObservedImpact impact;
    impact.contact = name;
    impact.restitution = e;
    impact.impact_duration = duration;
    return constraint.observeImpact(impact);
  };
  EXPECT_FALSE(observe("other_contact", 0.2, 0.007));
  EXPECT_TRUE(observe("box_top", 0.2, 0.007));
  EXPECT_TRUE(observe("box_top", 0.22, 0.006));
  EXPECT_TRUE(observe("box_top", 0.18, 0.008));
  const ImpactUncertainty& set = *constraint.uncertainty();
  EXPECT_NEAR(set.restitution[0], 0.15, 1e-12);
  EXPECT_NEAR(set.restitution[1], 0.25, 1e-12);
  EXPECT_NEAR(set.impact_duration[0], 0.005, 1e-12);
  EXPECT_NEAR(set.impact_duration[1], 0.009, 1e-12);
  EXPECT_DOUBLE_EQ(constraint.impactModel().contact().restitution, 0.18);  // the latest
  EXPECT_EQ(constraint.estimatesOutsideConfiguredSet(), 0);
  // An estimate outside the configured [0.1, 0.5]: the rows must cover what was seen.
  EXPECT_TRUE(observe("box_top", 0.6, 0.007));
  EXPECT_EQ(constraint.estimatesOutsideConfiguredSet(), 1);
  EXPECT_NEAR(constraint.uncertainty()->restitution[0], 0.1, 1e-12);
  EXPECT_NEAR(constraint.uncertainty()->restitution[1], 0.63, 1e-12);
  EXPECT_FALSE(observe("box_top", std::nan(""), 0.007));
  // Learning off: the set stays the configured one.
  ImpactConstraint fixed(panda(), contact, bounds(2.0, 0.5));
  ObservedImpact impact;
  impact.contact = "box_top";
  impact.restitution = 0.2;
  impact.impact_duration = 0.007;
  EXPECT_FALSE(fixed.observeImpact(impact));
  EXPECT_TRUE(fixed.uncertainty()->restitution.isApprox(contact.uncertainty->restitution));
}

}  // namespace
}  // namespace jolt::control

namespace jolt::control {
namespace {

// ImpactIdentifier on synthetic signals (residual given directly): joint 2 moves the pad frame
// at unit joint speed with contact-point velocity v; the surface normal is -v / |v|, so the
// normal velocity is -|v| qd_2.
struct SyntheticHit {
  ExpectedImpact contact;
  double normal_speed_per_joint_speed = 0.0;
  Eigen::VectorXd direction = Eigen::VectorXd::Zero(7);
};

SyntheticHit syntheticHit() {
  SyntheticHit hit;
  hit.contact.contact = "surface";
  hit.contact.frame = panda().frameId("panda_contact");
  hit.direction[1] = 1.0;
  model::Data data(panda());
  model::forwardKinematics(panda(), data, readyPosture(), hit.direction);
  const Eigen::Vector3d v = model::frameVelocity(panda(), data, hit.contact.frame).head<3>();
  hit.normal_speed_per_joint_speed = v.norm();
  hit.contact.normal = -v.normalized();
  return hit;
}

constexpr int64_t kPeriodUs = 1000;
constexpr double kPeriod = 1e-3;
constexpr double kGain = 200.0;

// Feeds one sample per normal velocity of `v_n`, the residual `residual` on joint 1.
ImpactIdentifier::Outcome feed(ImpactIdentifier& identifier, const SyntheticHit& hit, int64_t* seq,
                               const std::vector<double>& v_n, double residual) {
  ImpactIdentifier::Outcome outcome = ImpactIdentifier::Outcome::kNone;
  Eigen::VectorXd r = Eigen::VectorXd::Zero(7);
  r[0] = residual;
  for (double v : v_n) {
    const Eigen::VectorXd qd = -v / hit.normal_speed_per_joint_speed * hit.direction;
    const auto step = identifier.update(kPeriodUs * (*seq)++, readyPosture(), qd, r, kPeriod);
    if (step != ImpactIdentifier::Outcome::kNone) outcome = step;
  }
  return outcome;
}

TEST(ImpactIdentifier, EstimatesRestitutionAndDurationOfASyntheticHit) {
  const SyntheticHit hit = syntheticHit();
  ImpactIdentifier identifier(panda(), Eigen::VectorXd::Constant(7, kGain));
  int64_t seq = 1;
  EXPECT_EQ(feed(identifier, hit, &seq, std::vector<double>(10, -0.3), 0.0),
            ImpactIdentifier::Outcome::kNone);
  // The contact torque from seq 11 on (the residual steps to 50 Nm: tau_ext (1) = 250 Nm in the
  // first sample, then 50), the velocity rising to +0.06 and staying there.
  EXPECT_EQ(feed(identifier, hit, &seq, {-0.1}, 50.0), ImpactIdentifier::Outcome::kNone);
  EXPECT_EQ(identifier.begin(hit.contact), ImpactIdentifier::Outcome::kNone);
  EXPECT_TRUE(identifier.following());
  EXPECT_EQ(feed(identifier, hit, &seq, {0.0, 0.04, 0.06, 0.06}, 50.0),
            ImpactIdentifier::Outcome::kIdentified);
  const ObservedImpact& estimate = identifier.result();
  EXPECT_EQ(estimate.contact, "surface");
  EXPECT_NEAR(estimate.normal_velocity_before, -0.3, 1e-9);
  EXPECT_NEAR(estimate.restitution, 0.2, 1e-9);
  EXPECT_EQ(estimate.utime_start, 11 * kPeriodUs);
  EXPECT_EQ(estimate.utime_end, 15 * kPeriodUs);
  EXPECT_NEAR(estimate.impact_duration, 5 * kPeriod, 1e-12);  // steps 10 -> 15
  // Generalized impulse: sum of (1) over the phase's steps 11..15: 250 + 4 x 50 Nm x 1 ms.
  EXPECT_NEAR(estimate.generalized_impulse[0], 0.45, 1e-9);
  EXPECT_NEAR(estimate.peak_external_torque, 250.0, 1e-9);
  EXPECT_FALSE(identifier.following());
}

TEST(ImpactIdentifier, GivesNoEstimateForWhatIsNoImpact) {
  const SyntheticHit hit = syntheticHit();
  EXPECT_THROW(ImpactIdentifier(panda(), Eigen::VectorXd::Constant(6, kGain)),
               std::invalid_argument);
  ImpactIdentifierSettings bad;
  bad.max_duration = 0.0;
  EXPECT_THROW(ImpactIdentifier(panda(), Eigen::VectorXd::Constant(7, kGain), bad),
               std::invalid_argument);
  using Outcome = ImpactIdentifier::Outcome;
  {
    ImpactIdentifier identifier(panda(), Eigen::VectorXd::Constant(7, kGain));
    EXPECT_EQ(identifier.begin(hit.contact), Outcome::kRejected);  // no history
    int64_t seq = 1;
    feed(identifier, hit, &seq, std::vector<double>(5, -0.3), 0.0);
    EXPECT_EQ(identifier.begin(hit.contact), Outcome::kRejected);  // no contact torque
  }
  {
    // Moving away from the surface when the torque appears: not an impact on it.
    ImpactIdentifier identifier(panda(), Eigen::VectorXd::Constant(7, kGain));
    int64_t seq = 1;
    feed(identifier, hit, &seq, std::vector<double>(5, 0.2), 0.0);
    feed(identifier, hit, &seq, {0.2}, 50.0);
    EXPECT_EQ(identifier.begin(hit.contact), Outcome::kRejected);
  }
  {
    // A phase that never ends (still approaching): no estimate after max_duration.
    ImpactIdentifierSettings settings;
    settings.max_duration = 0.01;
    ImpactIdentifier identifier(panda(), Eigen::VectorXd::Constant(7, kGain), settings);
    int64_t seq = 1;
    feed(identifier, hit, &seq, std::vector<double>(5, -0.3), 0.0);
    feed(identifier, hit, &seq, {-0.25}, 50.0);
    EXPECT_EQ(identifier.begin(hit.contact), Outcome::kNone);
    EXPECT_EQ(feed(identifier, hit, &seq, std::vector<double>(12, -0.2), 50.0), Outcome::kRejected);
    EXPECT_FALSE(identifier.following());
  }
}

}  // namespace
}  // namespace jolt::control
