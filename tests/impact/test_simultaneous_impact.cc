// SimultaneousImpactModel (issue 18) on the dual Panda (build/assets/dual_panda.urdf, one tree
// of 14 joints): the maps against a direct dense recomputation at random qdd, the reduction to
// ImpactModel for one contact, momentum and restitution of the joint solution, the pulling
// flag, and the validation messages. The MuJoCo comparison is test_impact_sim's
// SimultaneousImpactSim suite.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <string>

#include "jolt/control/impact_model.h"
#include "jolt/control/simultaneous_impact.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr double kBoxMass = 2.0;    // [kg]
constexpr double kBoxSize = 0.3;    // [m]
constexpr double kHorizon = 0.001;  // [s]
constexpr int kSamples = 20;

const model::Model& dualPanda() {
  static const model::Model model =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/dual_panda.urdf");
  return model;
}

Eigen::VectorXd dualReady() {
  Eigen::VectorXd q(14);
  q << test_assets::readyPosture(), test_assets::readyPosture();
  return q;
}

FreeObject box(const Eigen::Vector3d& centre, const Vector6d& twist = Vector6d::Zero()) {
  FreeObject object;
  object.mass = kBoxMass;
  object.inertia = cuboidInertia(kBoxMass, Eigen::Vector3d::Constant(kBoxSize));
  object.pose = Eigen::Isometry3d::Identity();
  object.pose.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  object.pose.translation() = centre;
  object.twist = twist;
  return object;
}

SimultaneousContact pad(const std::string& side, const Eigen::Vector3d& normal, bool on_object,
                        double restitution = 0.2) {
  SimultaneousContact contact;
  contact.name = side;
  contact.frame = dualPanda().frameId(side + "_panda_contact");
  contact.offset = Eigen::Vector3d(0.04, -0.04, 0.0);  // a pad corner
  contact.normal = normal.normalized();
  contact.restitution = restitution;
  contact.impact_duration = 0.007;
  contact.on_object = on_object;
  return contact;
}

// The two pads on a box between them (normals object -> robot, pads closing on the box) and,
// optionally, a third contact (left link 5) on a fixed surface.
std::vector<SimultaneousContact> twoPadsOnTheBox(bool with_fixed = false) {
  std::vector<SimultaneousContact> contacts{pad("left", Eigen::Vector3d(0.1, 1, 0.2), true, 0.2),
                                            pad("right", Eigen::Vector3d(0, -1, 0.1), true, 0.4)};
  if (with_fixed) {
    SimultaneousContact wall;
    wall.name = "link5_wall";
    wall.frame = dualPanda().frameId("left_panda_link5");
    wall.normal = Eigen::Vector3d(0, 0, 1);
    wall.restitution = 0.1;
    wall.impact_duration = 0.005;
    contacts.push_back(wall);
  }
  return contacts;
}

struct State {
  Eigen::VectorXd q, qd;
};

State randomState(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  State s{dualReady(), Eigen::VectorXd(14)};
  for (int i = 0; i < 14; ++i) {
    s.q[i] += 0.3 * normal(rng);
    s.qd[i] = 0.5 * normal(rng);
  }
  return s;
}

Eigen::VectorXd randomVector(std::mt19937& rng, int n, double scale) {
  std::normal_distribution<double> normal(0.0, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = normal(rng);
  return v;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& r) {
  Eigen::Matrix3d m;
  m << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return m;
}

// The prediction recomputed directly at one qdd: v- at qd + dt qdd, a dense inverse of M and of
// the Delassus matrix (no solveM, no LDLT, no affine maps).
struct Direct {
  Eigen::VectorXd impulse, joint_jump, joint_after, torque_jump, twist_after, normal_before;
};

Direct directPrediction(const State& s, const Eigen::VectorXd& qdd, double dt,
                        const std::vector<SimultaneousContact>& contacts, const FreeObject& object,
                        ImpulseModel impulse_model) {
  const model::Model& m = dualPanda();
  model::Data data(m);
  model::update(m, data, s.q, s.qd);
  const Eigen::MatrixXd minv = data.mass_matrix.inverse();
  const int k = static_cast<int>(contacts.size());
  const int rows = impulse_model == ImpulseModel::kSticking ? 3 : 1;
  Eigen::MatrixXd J(3 * k, 14), G = Eigen::MatrixXd::Zero(3 * k, 6),
                                S = Eigen::MatrixXd::Zero(rows * k, 3 * k);
  Eigen::VectorXd v(3 * k), target(rows * k), normal_before(k);
  Eigen::Matrix<double, 6, 6> mo_inv = Eigen::Matrix<double, 6, 6>::Zero();
  mo_inv.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() / object.mass;
  const Eigen::Matrix3d r_obj = object.pose.linear();
  mo_inv.bottomRightCorner<3, 3>() = r_obj * object.inertia.inverse() * r_obj.transpose();
  const Eigen::VectorXd qd_next = s.qd + dt * qdd;
  for (int c = 0; c < k; ++c) {
    model::Matrix6Xd frame_j(6, 14);
    model::frameJacobian(m, data, contacts[c].frame, frame_j);
    const Eigen::Isometry3d pose = model::framePose(m, data, contacts[c].frame);
    const Eigen::Vector3d r = pose.linear() * contacts[c].offset;
    const Eigen::Vector3d p = pose.translation() + r;
    const model::Vector6d jdot = model::frameJdotQd(m, data, contacts[c].frame);
    const Eigen::Vector3d w = frame_j.bottomRows<3>() * s.qd;
    J.middleRows(3 * c, 3) = frame_j.topRows<3>() - skew(r) * frame_j.bottomRows<3>();
    const Eigen::Vector3d jdot_qd = jdot.head<3>() + jdot.tail<3>().cross(r) + w.cross(w.cross(r));
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    if (contacts[c].on_object) {
      G.block<3, 3>(3 * c, 0).setIdentity();
      G.block<3, 3>(3 * c, 3) = -skew(p - object.pose.translation());
      u = object.twist.head<3>() + object.twist.tail<3>().cross(p - object.pose.translation());
    }
    const Eigen::Vector3d n = contacts[c].normal;
    const Eigen::Vector3d v_rel = J.middleRows(3 * c, 3) * qd_next + dt * jdot_qd - u;
    v.segment<3>(3 * c) = v_rel;
    normal_before[c] = n.dot(v_rel);
    const double gain = -(1.0 + contacts[c].restitution);
    if (rows == 1) {
      S.block<1, 3>(c, 3 * c) = n.transpose();
      target[c] = gain * n.dot(v_rel);
    } else {
      S.block<3, 3>(3 * c, 3 * c).setIdentity();
      target.segment<3>(3 * c) = gain * n * n.dot(v_rel);
    }
  }
  const Eigen::MatrixXd W =
      S * (J * minv * J.transpose() + G * mo_inv * G.transpose()) * S.transpose();
  const Eigen::VectorXd lambda = W.inverse() * target;
  Direct d;
  d.impulse = S.transpose() * lambda;
  d.joint_jump = minv * J.transpose() * d.impulse;
  d.joint_after = qd_next + d.joint_jump;
  Eigen::VectorXd force = d.impulse;
  for (int c = 0; c < k; ++c) force.segment<3>(3 * c) /= contacts[c].impact_duration;
  d.torque_jump = J.transpose() * force;
  d.twist_after = object.twist - mo_inv * G.transpose() * d.impulse;
  d.normal_before = normal_before;
  return d;
}

double relativeError(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

TEST(SimultaneousImpact, MapsAreAffineInQddAndEqualADirectRecomputation) {
  std::mt19937 rng(18);
  const std::vector<SimultaneousContact> contacts = twoPadsOnTheBox(true);
  for (ImpulseModel impulse_model : {ImpulseModel::kFrictionless, ImpulseModel::kSticking}) {
    for (int sample = 0; sample < kSamples; ++sample) {
      const State s = randomState(rng);
      const Vector6d twist = randomVector(rng, 6, 0.2);
      const FreeObject object = box(Eigen::Vector3d(0.3, 0.0, 0.4), twist);
      SimultaneousImpactModel impact(dualPanda(), contacts, impulse_model, object);
      model::Data data(dualPanda());
      model::update(dualPanda(), data, s.q, s.qd);
      impact.update(data, kHorizon);
      const SimultaneousImpactMaps& maps = impact.maps();
      for (int trial = 0; trial < 3; ++trial) {
        const Eigen::VectorXd qdd = randomVector(rng, 14, 20.0);
        const Direct d = directPrediction(s, qdd, kHorizon, contacts, object, impulse_model);
        constexpr double kTight = 1e-9;
        EXPECT_LT(relativeError(maps.impulse.evaluate(qdd), d.impulse), kTight);
        EXPECT_LT(relativeError(maps.joint_velocity_jump.evaluate(qdd), d.joint_jump), kTight);
        EXPECT_LT(relativeError(maps.joint_velocity_after.evaluate(qdd), d.joint_after), kTight);
        EXPECT_LT(relativeError(maps.torque_jump.evaluate(qdd), d.torque_jump), kTight);
        EXPECT_LT(relativeError(maps.object_twist_after.evaluate(qdd), d.twist_after), kTight);
        EXPECT_LT(relativeError(maps.normal_velocity_before.evaluate(qdd), d.normal_before),
                  kTight);
      }
    }
  }
}

// The single-contact ImpactModel's description of one simultaneous contact.
ExpectedContact singleContact(const SimultaneousContact& contact, ImpulseModel impulse_model) {
  ExpectedContact single;
  single.name = contact.name;
  single.frame = contact.frame;
  single.offset = contact.offset;
  single.normal = contact.normal;
  single.restitution = contact.restitution;
  single.impact_duration = contact.impact_duration;
  single.impulse_model = impulse_model;
  return single;
}

// One contact on a fixed surface: ImpactModel's maps (both impulse models).
TEST(SimultaneousImpact, OneFixedContactIsTheImpactModel) {
  std::mt19937 rng(1);
  for (ImpulseModel impulse_model : {ImpulseModel::kFrictionless, ImpulseModel::kSticking}) {
    const State s = randomState(rng);
    model::Data data(dualPanda());
    model::update(dualPanda(), data, s.q, s.qd);
    const SimultaneousContact contact = pad("left", Eigen::Vector3d(0.2, 1, 0.1), false, 0.3);
    SimultaneousImpactModel simultaneous(dualPanda(), {contact}, impulse_model);
    simultaneous.update(data, kHorizon);
    ImpactModel reference(dualPanda(), singleContact(contact, impulse_model));
    reference.update(data, kHorizon);
    const SimultaneousImpactMaps& a = simultaneous.maps();
    const ImpactMaps& b = reference.maps();
    EXPECT_TRUE(a.impulse.linear.isApprox(b.impulse.linear, 1e-9));
    EXPECT_TRUE(a.impulse.offset.isApprox(b.impulse.offset, 1e-9));
    EXPECT_TRUE(a.joint_velocity_after.linear.isApprox(b.joint_velocity_after.linear, 1e-9));
    EXPECT_TRUE(a.joint_velocity_after.offset.isApprox(b.joint_velocity_after.offset, 1e-9));
    EXPECT_TRUE(a.torque_jump.linear.isApprox(b.torque_jump.linear, 1e-9));
    EXPECT_TRUE(a.torque_jump.offset.isApprox(b.torque_jump.offset, 1e-9));
    EXPECT_TRUE(a.impulsive_force.offset.isApprox(b.impulsive_force.offset, 1e-9));
    EXPECT_TRUE(a.object_twist_jump.offset.isZero());
  }
}

// One frictionless contact on a free object struck along a line through its centre (n parallel
// to p - c: no moment): ImpactModel's two-body impact with object_mass; the object recoils
// along -n by I / m and does not turn.
TEST(SimultaneousImpact, OneObjectContactThroughTheCentreIsTheObjectMassImpact) {
  std::mt19937 rng(2);
  const State s = randomState(rng);
  model::Data data(dualPanda());
  model::update(dualPanda(), data, s.q, s.qd);
  const SimultaneousContact contact = pad("left", Eigen::Vector3d(0.2, 1, 0.1), true, 0.25);
  const Eigen::Vector3d point = model::framePose(dualPanda(), data, contact.frame) * contact.offset;
  const FreeObject object = box(point - 0.15 * contact.normal);
  SimultaneousImpactModel simultaneous(dualPanda(), {contact}, ImpulseModel::kFrictionless, object);
  simultaneous.update(data, kHorizon);
  ExpectedContact single = singleContact(contact, ImpulseModel::kFrictionless);
  single.object_mass = kBoxMass;
  ImpactModel reference(dualPanda(), single);
  reference.update(data, kHorizon);
  const SimultaneousImpactMaps& a = simultaneous.maps();
  const ImpactMaps& b = reference.maps();
  EXPECT_TRUE(a.impulse.linear.isApprox(b.impulse.linear, 1e-9));
  EXPECT_TRUE(a.impulse.offset.isApprox(b.impulse.offset, 1e-9));
  EXPECT_TRUE(a.joint_velocity_jump.offset.isApprox(b.joint_velocity_jump.offset, 1e-9));
  EXPECT_TRUE(a.torque_jump.linear.isApprox(b.torque_jump.linear, 1e-9));
  const Eigen::Vector3d recoil = -a.impulse.offset.head<3>() / kBoxMass;
  EXPECT_TRUE(a.object_twist_jump.offset.head<3>().isApprox(recoil, 1e-9));
  EXPECT_LT(a.object_twist_jump.offset.tail<3>().norm(), 1e-9 * recoil.norm());
}

// The joint solution: the robot's generalized momentum jump M dqd is the contacts' J^T I, the
// object's momentum jump is the opposite impulses (linear and about its centre), Newton's
// restitution holds on every contact at once, the sticking model keeps the relative tangential
// velocity; frictionless with e = 1 conserves the kinetic energy, e = 0 loses some.
TEST(SimultaneousImpact, MomentumIsExchangedAndRestitutionHoldsOnEveryContact) {
  std::mt19937 rng(3);
  for (ImpulseModel impulse_model : {ImpulseModel::kFrictionless, ImpulseModel::kSticking}) {
    for (int sample = 0; sample < kSamples; ++sample) {
      const State s = randomState(rng);
      const std::vector<SimultaneousContact> contacts = twoPadsOnTheBox(true);
      const FreeObject object = box(Eigen::Vector3d(0.3, 0.0, 0.4), randomVector(rng, 6, 0.2));
      SimultaneousImpactModel impact(dualPanda(), contacts, impulse_model, object);
      model::Data data(dualPanda());
      model::update(dualPanda(), data, s.q, s.qd);
      impact.update(data, kHorizon);
      const SimultaneousImpactMaps& maps = impact.maps();
      const Eigen::VectorXd qdd = randomVector(rng, 14, 20.0);
      const Eigen::VectorXd impulse = maps.impulse.evaluate(qdd);
      const Eigen::VectorXd dqd = maps.joint_velocity_jump.evaluate(qdd);
      const Eigen::VectorXd dnu = maps.object_twist_jump.evaluate(qdd);
      const Eigen::MatrixXd& J = impact.contactJacobian();
      EXPECT_LT(relativeError(data.mass_matrix * dqd, J.transpose() * impulse), 1e-9);
      Eigen::Vector3d linear = Eigen::Vector3d::Zero(), angular = Eigen::Vector3d::Zero();
      for (int k = 0; k < impact.numContacts(); ++k) {
        if (!contacts[k].on_object) continue;
        const Eigen::Vector3d r = maps.contact_points.col(k) - object.pose.translation();
        linear -= impulse.segment<3>(3 * k);
        angular -= r.cross(impulse.segment<3>(3 * k));
      }
      const Eigen::Matrix3d rotation = object.pose.linear();
      const Eigen::Matrix3d world_inertia = rotation * object.inertia * rotation.transpose();
      EXPECT_LT((kBoxMass * dnu.head<3>() - linear).norm(), 1e-9 * std::max(1.0, linear.norm()));
      EXPECT_LT((world_inertia * dnu.tail<3>() - angular).norm(),
                1e-9 * std::max(1.0, angular.norm()));
      const Eigen::VectorXd before = maps.normal_velocity_before.evaluate(qdd);
      const Eigen::VectorXd after = maps.normal_velocity_after.evaluate(qdd);
      for (int k = 0; k < impact.numContacts(); ++k) {
        EXPECT_NEAR(after[k], -contacts[k].restitution * before[k], 1e-9) << contacts[k].name;
      }
      if (impulse_model == ImpulseModel::kSticking) {
        // Tangential relative velocity kept: v_rel+ - v_rel- is along n_k.
        const Eigen::VectorXd change = J * dqd - impact.objectJacobian() * dnu;
        for (int k = 0; k < impact.numContacts(); ++k) {
          const Eigen::Vector3d n = contacts[k].normal;
          const Eigen::Vector3d dv = change.segment<3>(3 * k);
          EXPECT_LT((dv - n * n.dot(dv)).norm(), 1e-9 * std::max(1.0, dv.norm()));
        }
      }
    }
  }
  // Energy (dt = 0: the current velocities collide; frictionless).
  for (double e : {0.0, 1.0}) {
    const State s = randomState(rng);
    std::vector<SimultaneousContact> contacts = twoPadsOnTheBox(true);
    for (SimultaneousContact& c : contacts) c.restitution = e;
    const FreeObject object = box(Eigen::Vector3d(0.3, 0.0, 0.4), randomVector(rng, 6, 0.2));
    SimultaneousImpactModel impact(dualPanda(), contacts, ImpulseModel::kFrictionless, object);
    model::Data data(dualPanda());
    model::update(dualPanda(), data, s.q, s.qd);
    impact.update(data, 0.0);
    const Eigen::Matrix3d rotation = object.pose.linear();
    const Eigen::Matrix3d world_inertia = rotation * object.inertia * rotation.transpose();
    const auto energy = [&](const Eigen::VectorXd& qd, const Vector6d& nu) {
      return 0.5 * qd.dot(data.mass_matrix * qd) + 0.5 * kBoxMass * nu.head<3>().squaredNorm() +
             0.5 * nu.tail<3>().dot(world_inertia * nu.tail<3>());
    };
    const double before = energy(s.qd, object.twist);
    const double after =
        energy(impact.maps().joint_velocity_after.offset, impact.maps().object_twist_after.offset);
    if (e == 1.0) {
      EXPECT_NEAR(after, before, 1e-9 * before);
    } else {
      EXPECT_LT(after, before);
    }
  }
}

// Joint velocities moving the two pads' contact points at v_left, v_right (least norm).
Eigen::VectorXd padVelocities(const Eigen::VectorXd& q, const std::vector<SimultaneousContact>& c,
                              const Eigen::Vector3d& v_left, const Eigen::Vector3d& v_right) {
  model::Data data(dualPanda());
  model::update(dualPanda(), data, q, Eigen::VectorXd::Zero(14));
  Eigen::MatrixXd J(6, 14);
  model::Matrix6Xd frame_j(6, 14);
  Eigen::Vector3d jdot;
  contactPointKinematics(dualPanda(), data, c[0].frame, c[0].offset, frame_j, J.topRows(3), &jdot);
  contactPointKinematics(dualPanda(), data, c[1].frame, c[1].offset, frame_j, J.bottomRows(3),
                         &jdot);
  Eigen::VectorXd v(6);
  v << v_left, v_right;
  return J.completeOrthogonalDecomposition().solve(v);
}

// Two pads on the same face of the box, one fast and one barely closing: the joint solution
// needs the slow one to pull (the box leaves it) and says so; the fast one pushes.
TEST(SimultaneousImpact, FlagsAContactWhoseImpulseWouldPull) {
  std::vector<SimultaneousContact> contacts{pad("left", Eigen::Vector3d::UnitY(), true),
                                            pad("right", Eigen::Vector3d::UnitY(), true)};
  const Eigen::VectorXd q = dualReady();
  const Eigen::VectorXd qd =
      padVelocities(q, contacts, Eigen::Vector3d(0, -0.5, 0), Eigen::Vector3d(0, -0.01, 0));
  model::Data data(dualPanda());
  model::update(dualPanda(), data, q, qd);
  const Eigen::Vector3d centre =
      0.5 * (model::framePose(dualPanda(), data, contacts[0].frame).translation() +
             model::framePose(dualPanda(), data, contacts[1].frame).translation()) -
      Eigen::Vector3d(0, 0.15, 0);
  SimultaneousImpactModel impact(dualPanda(), contacts, ImpulseModel::kFrictionless, box(centre));
  impact.update(data, 0.0);
  const Eigen::VectorXd normal_impulse = impact.maps().normal_impulse.offset;
  EXPECT_GT(normal_impulse[0], 0.0);
  EXPECT_LT(normal_impulse[1], 0.0);
  EXPECT_FALSE(impact.status()[0].pulling);
  EXPECT_TRUE(impact.status()[1].pulling);
  EXPECT_FALSE(impact.status()[1].separating);  // it closes, slowly: an impact is expected
  std::vector<bool> pulling(2);
  EXPECT_TRUE(impact.pullingAt(Eigen::VectorXd::Zero(14), 1e-9, &pulling));
  EXPECT_TRUE(pulling[1]);
  // Opposite faces, both closing: no pulling.
  contacts[1].normal = -Eigen::Vector3d::UnitY();
  const Eigen::VectorXd qd2 =
      padVelocities(q, contacts, Eigen::Vector3d(0, -0.5, 0), Eigen::Vector3d(0, 0.3, 0));
  model::update(dualPanda(), data, q, qd2);
  SimultaneousImpactModel closing(dualPanda(), contacts, ImpulseModel::kFrictionless, box(centre));
  closing.update(data, 0.0);
  EXPECT_FALSE(closing.status()[0].pulling || closing.status()[1].pulling);
  EXPECT_FALSE(closing.pullingAt(Eigen::VectorXd::Zero(14), 1e-9, nullptr));
  // A contact moving away is flagged separating.
  const Eigen::VectorXd qd3 =
      padVelocities(q, contacts, Eigen::Vector3d(0, -0.5, 0), Eigen::Vector3d(0, -0.3, 0));
  model::update(dualPanda(), data, q, qd3);
  closing.update(data, 0.0);
  EXPECT_TRUE(closing.status()[1].separating);
}

TEST(SimultaneousImpact, DependentContactsAreRejected) {
  // The same point with the same normal twice.
  std::vector<SimultaneousContact> contacts{pad("left", Eigen::Vector3d::UnitY(), false),
                                            pad("left", Eigen::Vector3d::UnitY(), false)};
  contacts[1].name = "left_again";
  model::Data data(dualPanda());
  model::update(dualPanda(), data, dualReady(), Eigen::VectorXd::Zero(14));
  SimultaneousImpactModel impact(dualPanda(), contacts);
  EXPECT_THROW(impact.update(data, 0.0), std::runtime_error);
}

void expectInvalid(const std::vector<SimultaneousContact>& contacts, const FreeObject& object,
                   const std::string& name, const std::string& field) {
  try {
    SimultaneousImpactModel impact(dualPanda(), contacts, ImpulseModel::kFrictionless, object);
    ADD_FAILURE() << "accepted: " << field;
  } catch (const std::invalid_argument& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_NE(what.find(field), std::string::npos) << what;
  }
}

TEST(SimultaneousImpact, InvalidContactsAndObjectsAreNamed) {
  const FreeObject object = box(Eigen::Vector3d(0.3, 0, 0.4));
  const auto with = [](auto change) {
    std::vector<SimultaneousContact> contacts = twoPadsOnTheBox();
    change(contacts[1]);
    return contacts;
  };
  expectInvalid(with([](SimultaneousContact& c) { c.normal = Eigen::Vector3d(0, 2, 0); }), object,
                "'right'", "normal");
  expectInvalid(with([](SimultaneousContact& c) { c.restitution = 1.5; }), object, "'right'",
                "restitution");
  expectInvalid(with([](SimultaneousContact& c) { c.impact_duration = 0.0; }), object, "'right'",
                "impact_duration");
  expectInvalid(with([](SimultaneousContact& c) { c.frame = -1; }), object, "'right'", "frame");
  expectInvalid(with([](SimultaneousContact& c) { c.offset.x() = NAN; }), object, "'right'",
                "offset");
  expectInvalid(with([](SimultaneousContact& c) { c.name = "left"; }), object, "'left'",
                "duplicate");
  FreeObject light = object;
  light.mass = 0.0;
  expectInvalid(twoPadsOnTheBox(), light, "free object", "mass");
  FreeObject flat = object;
  flat.inertia(2, 2) = -1.0;
  expectInvalid(twoPadsOnTheBox(), flat, "free object", "positive definite");
  FreeObject spinning = object;
  spinning.twist[4] = INFINITY;
  expectInvalid(twoPadsOnTheBox(), spinning, "free object", "twist");
  EXPECT_THROW(SimultaneousImpactModel(dualPanda(), {}), std::invalid_argument);
  SimultaneousImpactModel impact(dualPanda(), twoPadsOnTheBox(), ImpulseModel::kFrictionless,
                                 object);
  model::Data data(dualPanda());
  model::update(dualPanda(), data, dualReady(), Eigen::VectorXd::Zero(14));
  EXPECT_THROW(impact.update(data, -1.0), std::invalid_argument);
  EXPECT_THROW(impact.setContactNormal(0, Eigen::Vector3d::Zero()), std::invalid_argument);
}

}  // namespace
}  // namespace jolt::control
