// The constraint kind `simultaneous_impact` (issue 18; kinds/simultaneous_impact_constraint.h)
// on the dual Panda (build/assets/dual_panda.urdf, configs/robots/dual_panda.yaml): the YAML
// reads every field, bad keys and values are errors naming key and value, the rows equal an
// independently built SimultaneousImpactModel's prediction at random qdd, the tracked object's
// pose moves the object and the surfaces, and a QpController with the constraint keeps the
// predicted post-impact joint velocities within bounds where the unconstrained QP exceeds them.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "jolt/config/config.h"
#include "jolt/control/kinds/ee_velocity_task.h"
#include "jolt/control/kinds/simultaneous_impact_constraint.h"
#include "jolt/control/simultaneous_impact.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/robot_profile.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr int kNv = 14;
constexpr double kPeriod = 0.001;                    // [s]
constexpr double kGap = 0.01;                        // [m] pad corner to the box face at the start
constexpr double kApproachSpeed = 0.4;               // [m/s] each pad towards the box
constexpr double kBoxMass = 2.0;                     // [kg]
constexpr double kBoxDepth = 0.2;                    // [m] box edges along x and z
constexpr double kTolerance = 1e-9;                  // relative, rows vs the oracle
const Eigen::Vector3d kPadCorner(0.04, -0.04, 0.0);  // [m] in the pad frame

const model::Model& dualPanda() {
  static const model::Model model =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/dual_panda.urdf");
  return model;
}

const model::RobotProfile& dualProfile() {
  static const model::RobotProfile profile = [] {
    model::RobotProfile p = robotProfileFromConfig(config::loadString("robot: dual_panda\n"));
    p.validate(dualPanda());
    return p;
  }();
  return profile;
}

Eigen::VectorXd dualReady() {
  Eigen::VectorXd q(kNv);
  q << test_assets::readyPosture(), test_assets::readyPosture();
  return q;
}

Eigen::Vector3d padCorner(const model::Data& data, const std::string& side) {
  return model::framePose(dualPanda(), data, dualPanda().frameId(side + "_panda_contact")) *
         kPadCorner;
}

// The box between the two pad corners at the ready posture, kGap from each: centre, y width.
struct Geometry {
  Eigen::Vector3d centre;
  double half_width;
};

Geometry boxBetweenThePads() {
  model::Data data(dualPanda());
  model::update(dualPanda(), data, dualReady(), Eigen::VectorXd::Zero(kNv));
  const Eigen::Vector3d left = padCorner(data, "left"), right = padCorner(data, "right");
  return {0.5 * (left + right), 0.5 * (left.y() - right.y()) - kGap};
}

// Joint velocities closing the left and right pad corners on the box at `left_speed` and
// `right_speed` (least norm, both arms).
Eigen::VectorXd closingVelocity(const Eigen::VectorXd& q, double left_speed, double right_speed) {
  model::Data data(dualPanda());
  model::update(dualPanda(), data, q, Eigen::VectorXd::Zero(kNv));
  Eigen::MatrixXd J(6, kNv);
  model::Matrix6Xd frame_jacobian(6, kNv);
  for (int side = 0; side < 2; ++side) {
    const std::string name = side == 0 ? "left" : "right";
    const int frame = dualPanda().frameId(name + "_panda_contact");
    model::frameJacobian(dualPanda(), data, frame, frame_jacobian);
    const Eigen::Vector3d r =
        padCorner(data, name) - model::framePose(dualPanda(), data, frame).translation();
    // Linear rows of the frame Jacobian at the corner: v + w x r.
    Eigen::Matrix3d skew;
    skew << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    J.middleRows(3 * side, 3) = frame_jacobian.topRows<3>() - skew * frame_jacobian.bottomRows<3>();
  }
  Eigen::VectorXd v(6);
  v << 0, -left_speed, 0, 0, right_speed, 0;
  return J.completeOrthogonalDecomposition().solve(v);
}

Eigen::VectorXd closingVelocity(const Eigen::VectorXd& q, double speed) {
  return closingVelocity(q, speed, speed);
}

// "x, y, z" (full precision).
std::string flat(const Eigen::Vector3d& v) {
  std::ostringstream text;
  text.precision(17);
  text << v.x() << ", " << v.y() << ", " << v.z();
  return text.str();
}

std::string number(double value) {
  std::ostringstream text;
  text.precision(17);
  text << value;
  return text.str();
}

// The grab entry: two pad corners on the free box between them, every key given. `extra`
// (entry keys) and `object_extra` (object keys, ", key: value") add or override.
std::string grabEntry(const std::string& extra = "", const std::string& object_extra = "",
                      const std::string& fraction = "0.8", const std::string& zone = "0.04") {
  const Geometry g = boxBetweenThePads();
  return "  grab:\n"
         "    type: simultaneous_impact\n"
         "    impulse_model: sticking\n"
         "    zone_distance: " +
         zone +
         "\n"
         "    prediction_horizon: 0.002\n"
         "    torque_resilience_fraction: " +
         fraction + "\n" + extra + "    object: {mass: 2.0, size: [0.2, " +
         number(2 * g.half_width) + ", 0.2], com: [0, 0, 0.01], pose: [" + flat(g.centre) +
         ", 1, 0, 0, 0], twist: [0.02, 0, 0, 0, 0, 0.1]" + object_extra +
         "}\n"
         "    contacts:\n"
         "      - {name: left_pad, frame: left_panda_contact, offset: [" +
         flat(kPadCorner) + "], on_object: true, normal: [0, 1, 0], surface_point: [0, " +
         number(g.half_width) +
         ", 0], restitution: 0.15, impact_duration: 0.007, max_impulsive_force: 900}\n"
         "      - {name: right_pad, frame: right_panda_contact, offset: [" +
         flat(kPadCorner) + "], on_object: true, normal: [0, -2, 0], surface_point: [0, " +
         number(-g.half_width) + ", 0], restitution: 0.25, impact_duration: 0.008}\n";
}

const std::string kTasks = R"(
tasks:
  left_velocity: {type: ee_velocity, frame: left_panda_contact, damping: 200, weight: 1000}
  right_velocity: {type: ee_velocity, frame: right_panda_contact, damping: 200, weight: 1000}
  posture: {type: posture, weight: 1}
)";

std::unique_ptr<QpController> build(const std::string& constraints) {
  const config::Node qp = config::loadString(kTasks + "constraints:\n" + constraints);
  return buildQpController(
      dualPanda(), qp,
      JointHoldGains{Eigen::VectorXd::Zero(kNv), Eigen::VectorXd::Constant(kNv, 10.0)},
      dualProfile());
}

std::string errorOf(const std::string& constraints) {
  try {
    build(constraints);
  } catch (const config::ConfigError& error) {
    return error.what();
  }
  return "no error";
}

TEST(SimultaneousImpactConfig, CreatesTheConstraintWithEveryField) {
  const auto controller = build(grabEntry());
  const auto* grab =
      controller->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
  ASSERT_NE(grab, nullptr);
  const SimultaneousImpactSettings& s = grab->settings();
  const Geometry g = boxBetweenThePads();
  EXPECT_EQ(s.impulse_model, ImpulseModel::kSticking);
  EXPECT_DOUBLE_EQ(s.zone_distance, 0.04);
  EXPECT_DOUBLE_EQ(s.prediction_horizon, 0.002);
  ASSERT_EQ(s.contacts.size(), 2u);
  const SimultaneousContactSpec& left = s.contacts[0];
  EXPECT_EQ(left.contact.name, "left_pad");
  EXPECT_EQ(left.contact.frame, dualPanda().frameId("left_panda_contact"));
  EXPECT_TRUE(left.contact.offset.isApprox(kPadCorner));
  EXPECT_TRUE(left.contact.on_object);
  EXPECT_TRUE(left.contact.normal.isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(left.surface_point.y(), g.half_width, 1e-6);
  EXPECT_DOUBLE_EQ(left.contact.restitution, 0.15);
  EXPECT_DOUBLE_EQ(left.contact.impact_duration, 0.007);
  EXPECT_DOUBLE_EQ(left.max_impulsive_force, 900.0);
  EXPECT_TRUE(s.contacts[1].contact.normal.isApprox(-Eigen::Vector3d::UnitY()));  // normalised
  EXPECT_DOUBLE_EQ(s.contacts[1].contact.restitution, 0.25);
  EXPECT_TRUE(std::isinf(s.contacts[1].max_impulsive_force));  // default: no upper bound
  // The object: COM frame = pose * com, cuboid inertia, the twist.
  const FreeObject& box = grab->impactModel().object();
  EXPECT_DOUBLE_EQ(box.mass, kBoxMass);
  EXPECT_TRUE(box.inertia.isApprox(
      cuboidInertia(kBoxMass, Eigen::Vector3d(kBoxDepth, 2 * g.half_width, kBoxDepth))));
  EXPECT_TRUE(box.pose.translation().isApprox(g.centre + Eigen::Vector3d(0, 0, 0.01), 1e-6));
  Vector6d twist;
  twist << 0.02, 0, 0, 0, 0, 0.1;
  EXPECT_TRUE(box.twist.isApprox(twist));
  EXPECT_TRUE(grab->objectKnown());  // not tracked: the configured pose
  EXPECT_TRUE(grab->requiredObjects().empty());
  // Bounds: the URDF velocity limits and the fraction x effort limits (impact's helper).
  EXPECT_TRUE(s.bounds.joint_velocity.isApprox(dualPanda().velocityLimits()));
  EXPECT_TRUE(s.bounds.torque.isApprox(0.8 * dualPanda().effortLimits()));
  // Rows: 14 joint velocities, 14 torques, one normal impulse per contact, each named.
  ASSERT_EQ(grab->numRows(), 2 * kNv + 2);
  EXPECT_EQ(grab->rowNames()[0], "post_impact_joint_velocity[grab:left_panda_joint1]");
  EXPECT_EQ(grab->rowNames()[kNv - 1], "post_impact_joint_velocity[grab:right_panda_joint7]");
  EXPECT_EQ(grab->rowNames()[kNv], "post_impact_torque[grab:left_panda_joint1]");
  EXPECT_EQ(grab->rowNames()[2 * kNv], "normal_impulse[grab:left_pad]");
  EXPECT_EQ(grab->rowNames()[2 * kNv + 1], "normal_impulse[grab:right_pad]");
}

TEST(SimultaneousImpactConfig, DefaultsAndBoundsAreTheImpactKinds) {
  const auto controller = build(
      "  grab:\n    type: simultaneous_impact\n    joint_velocity_bounds: 1.5\n"
      "    contacts: [{name: wall, frame: left_panda_link5, normal: [0, 0, 1], "
      "surface_point: [0, 0, 0], restitution: 0.2, impact_duration: 0.01}]\n");
  const auto* grab =
      controller->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
  ASSERT_NE(grab, nullptr);
  const SimultaneousImpactSettings& s = grab->settings();
  EXPECT_EQ(s.impulse_model, ImpulseModel::kSticking);  // as `impact`
  EXPECT_DOUBLE_EQ(s.zone_distance, ExpectedContact{}.zone_distance);
  EXPECT_DOUBLE_EQ(s.prediction_horizon, 0.0);
  EXPECT_TRUE(s.contacts[0].contact.offset.isZero());
  EXPECT_FALSE(s.contacts[0].contact.on_object);
  EXPECT_TRUE(s.bounds.joint_velocity.isApprox(Eigen::VectorXd::Constant(kNv, 1.5)));
  EXPECT_TRUE(s.bounds.torque.isApprox(dualPanda().effortLimits()));
  // The same helper resolves `impact`'s bounds.
  ImpactBoundsConfig bounds;
  bounds.torque_resilience_fraction = 0.5;
  const ImpactBounds resolved = impactBoundsFromConfig(bounds, dualPanda());
  EXPECT_TRUE(resolved.joint_velocity.isApprox(dualPanda().velocityLimits()));
  EXPECT_TRUE(resolved.torque.isApprox(0.5 * dualPanda().effortLimits()));
  EXPECT_EQ(grab->numRows(), 2 * kNv + 1);
}

TEST(SimultaneousImpactConfig, ErrorsNameTheKeyAndTheValue) {
  struct Case {
    std::string extra, object_extra, key, value;
  };
  const std::vector<Case> cases{
      {"    bounce: 1\n", "", "bounce", "bounce"},
      {"    impulse_model: plastic\n", "", "impulse_model", "plastic"},
      {"    zone_distance: -0.1\n", "", "zone_distance", "-0.1"},
      {"    torque_resilience_fraction: 0\n", "", "torque_resilience_fraction", "0"},
      {"    joint_velocity_bounds: [1, 2]\n", "", "joint_velocity_bounds", "2"},
      {"", ", inertia: [0.1, 0.1, 0.1]", "inertia", "size"},
      {"", ", colour: red", "colour", "colour"},
  };
  for (const Case& c : cases) {
    const std::string message = errorOf(grabEntry(c.extra, c.object_extra));
    EXPECT_NE(message.find(c.key), std::string::npos) << c.key << ": " << message;
    EXPECT_NE(message.find(c.value), std::string::npos) << c.value << ": " << message;
  }
  const std::string good = grabEntry();
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return errorOf(text.replace(at, from.size(), to));
  };
  const std::string restitution = replaced("restitution: 0.15", "restitution: 1.5");
  EXPECT_NE(restitution.find("contacts[0].restitution"), std::string::npos) << restitution;
  EXPECT_NE(restitution.find("1.5"), std::string::npos) << restitution;
  const std::string frame = replaced("frame: right_panda_contact", "frame: nope_link");
  EXPECT_NE(frame.find("contacts[1].frame"), std::string::npos) << frame;
  EXPECT_NE(frame.find("nope_link"), std::string::npos) << frame;
  const std::string duplicate = replaced("name: right_pad", "name: left_pad");
  EXPECT_NE(duplicate.find("contacts[1].name"), std::string::npos) << duplicate;
  EXPECT_NE(duplicate.find("left_pad"), std::string::npos) << duplicate;
  const std::string mass = replaced("mass: 2.0", "mass: 0");
  EXPECT_NE(mass.find("object.mass"), std::string::npos) << mass;
  EXPECT_NE(mass.find("'0'"), std::string::npos) << mass;
  const std::string duration = replaced("impact_duration: 0.008", "impact_duration: 0");
  EXPECT_NE(duration.find("contacts[1].impact_duration"), std::string::npos) << duration;
  EXPECT_NE(duration.find("'0'"), std::string::npos) << duration;
  const std::string normal = replaced("normal: [0, 1, 0]", "normal: [0, 0, 0]");
  EXPECT_NE(normal.find("contacts[0].normal"), std::string::npos) << normal;
  // An on_object contact without an object, an object without on_object contacts.
  const std::string no_object = errorOf(
      "  grab:\n    type: simultaneous_impact\n    contacts: [{name: pad, frame: "
      "left_panda_contact, on_object: true, normal: [0, 1, 0], surface_point: [0, 0, 0], "
      "restitution: 0.2, impact_duration: 0.01}]\n");
  EXPECT_NE(no_object.find("contacts[0].on_object"), std::string::npos) << no_object;
  EXPECT_NE(no_object.find("'pad'"), std::string::npos) << no_object;
  const std::string unused = errorOf(
      "  grab:\n    type: simultaneous_impact\n    object: {mass: 1, size: [0.1, 0.1, 0.1]}\n"
      "    contacts: [{name: wall, frame: left_panda_link5, normal: [0, 0, 1], "
      "surface_point: [0, 0, 0], restitution: 0.2, impact_duration: 0.01}]\n");
  EXPECT_NE(unused.find("object"), std::string::npos) << unused;
  EXPECT_NE(unused.find("no contact is on_object"), std::string::npos) << unused;
  const std::string neither = replaced("size: [0.2, ", "colour: [0.2, ");
  EXPECT_NE(neither.find("colour"), std::string::npos) << neither;  // an unknown key first
}

// --- rows vs the model ------------------------------------------------------------------------

struct Rows {
  Eigen::MatrixXd A;
  Eigen::VectorXd lower, upper;
};

Rows updateRows(SimultaneousImpactConstraint& constraint, const model::Data& data) {
  ControlContext context;
  context.model = &dualPanda();
  context.data = &data;
  context.dt = kPeriod;
  Rows rows{Eigen::MatrixXd::Zero(constraint.numRows(), kNv),
            Eigen::VectorXd::Constant(constraint.numRows(), -kInfinity),
            Eigen::VectorXd::Constant(constraint.numRows(), kInfinity)};
  BoundSet bounds;
  bounds.reset(kNv);
  constraint.update(context, rows.A, rows.lower, rows.upper, bounds);
  return rows;
}

bool near(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() <= kTolerance * std::max(1.0, b.norm());
}

// The oracle: a SimultaneousImpactModel built directly (world normals of the box faces, the COM
// frame, the cuboid inertia), updated at the same state with the entry's horizon.
TEST(SimultaneousImpactConfig, RowsEqualTheModelsPredictionAtRandomQdd) {
  auto controller = build(grabEntry());
  auto* grab = controller->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
  ASSERT_NE(grab, nullptr);
  const Geometry g = boxBetweenThePads();
  std::vector<SimultaneousContact> contacts(2);
  for (int c = 0; c < 2; ++c) {
    contacts[c] = grab->settings().contacts[c].contact;
    contacts[c].normal = (c == 0 ? 1.0 : -1.0) * Eigen::Vector3d::UnitY();
  }
  FreeObject box;
  box.mass = kBoxMass;
  box.inertia = cuboidInertia(kBoxMass, Eigen::Vector3d(kBoxDepth, 2 * g.half_width, kBoxDepth));
  box.pose.translation() = g.centre + Eigen::Vector3d(0, 0, 0.01);
  box.twist << 0.02, 0, 0, 0, 0, 0.1;
  SimultaneousImpactModel oracle(dualPanda(), contacts, ImpulseModel::kSticking, box);
  const Eigen::VectorXd bound = dualPanda().velocityLimits();
  const Eigen::VectorXd torque_bound = 0.8 * dualPanda().effortLimits();
  std::mt19937 rng(18);
  std::normal_distribution<double> normal(0.0, 1.0);
  int compared = 0;
  for (int sample = 0; sample < 10; ++sample) {
    Eigen::VectorXd q = dualReady();
    for (int i = 0; i < kNv; ++i) q[i] += 0.003 * normal(rng);
    Eigen::VectorXd qd = closingVelocity(q, kApproachSpeed);
    for (int i = 0; i < kNv; ++i) qd[i] += 0.01 * normal(rng);
    model::Data data(dualPanda());
    model::update(dualPanda(), data, q, qd);
    const Rows rows = updateRows(*grab, data);
    ASSERT_TRUE(grab->active()) << sample << ": both pads close, in the 4 cm zone";
    oracle.update(data, 0.002);
    const SimultaneousImpactMaps& m = oracle.maps();
    for (int k = 0; k < 2; ++k) ASSERT_GT(m.normal_impulse.offset[k], 0.0);
    for (int trial = 0; trial < 3; ++trial) {
      Eigen::VectorXd qdd(kNv);
      for (int i = 0; i < kNv; ++i) qdd[i] = 5.0 * normal(rng);
      const Eigen::VectorXd value = rows.A * qdd;
      // Velocity rows: A qdd - upper = qd+ - qd_max, A qdd - lower = qd+ + qd_max.
      EXPECT_TRUE(near(value.head(kNv) - rows.upper.head(kNv),
                       m.joint_velocity_after.evaluate(qdd) - bound));
      EXPECT_TRUE(near(value.head(kNv) - rows.lower.head(kNv),
                       m.joint_velocity_after.evaluate(qdd) + bound));
      // Torque rows: tau + dtau with tau = M qdd + h (no established contacts).
      const Eigen::VectorXd torque_after =
          data.mass_matrix * qdd + data.bias + m.torque_jump.evaluate(qdd);
      EXPECT_TRUE(near(value.segment(kNv, kNv) - rows.upper.segment(kNv, kNv),
                       torque_after - torque_bound));
      // Impulse rows: A qdd - lower = n_k^T I_k; the upper side F_max delta_t (left only).
      const Eigen::VectorXd impulse = m.normal_impulse.evaluate(qdd);
      EXPECT_TRUE(near(value.tail(2) - rows.lower.tail(2), impulse));
      EXPECT_NEAR(value[2 * kNv] - rows.upper[2 * kNv], impulse[0] - 900.0 * 0.007, 1e-9);
      EXPECT_TRUE(std::isinf(rows.upper[2 * kNv + 1]));
      ++compared;
    }
  }
  EXPECT_EQ(compared, 30);
}

TEST(SimultaneousImpactConfig, RowsAreRelaxedOutsideTheZoneAndWhileAPadSeparates) {
  auto controller = build(grabEntry());
  auto* grab = controller->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
  const Eigen::VectorXd q = dualReady();
  model::Data data(dualPanda());
  // Opening (both pads moving away): separating, no rows.
  model::update(dualPanda(), data, q, -closingVelocity(q, kApproachSpeed));
  Rows rows = updateRows(*grab, data);
  EXPECT_FALSE(grab->active());
  EXPECT_TRUE(rows.A.isZero());
  EXPECT_TRUE(std::isinf(rows.lower[0]) && std::isinf(rows.upper[0]));
  // Closing: live.
  model::update(dualPanda(), data, q, closingVelocity(q, kApproachSpeed));
  rows = updateRows(*grab, data);
  EXPECT_TRUE(grab->active());
  EXPECT_NEAR(grab->surfaceDistance(0), kGap, 1e-6);
  EXPECT_NEAR(grab->surfaceDistance(1), kGap, 1e-6);
  ExpectedImpact expected;
  EXPECT_TRUE(grab->expectedImpact(Eigen::VectorXd(), &expected));
  EXPECT_TRUE(
      expected.joint_velocity_jump.isApprox(grab->impactModel().maps().joint_velocity_jump.offset));
  // A zone of 5 mm leaves both pads (1 cm from their faces) outside.
  auto narrow = build(grabEntry("", "", "0.8", "0.005"));
  auto* narrow_grab =
      narrow->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
  rows = updateRows(*narrow_grab, data);
  EXPECT_FALSE(narrow_grab->active());
  EXPECT_TRUE(rows.A.isZero());
}

// `object.name`: the rows wait for the first OBJECT_POSE, which moves the COM and turns the
// on_object normals and surface points with the object.
TEST(SimultaneousImpactConfig, TrackedObjectPoseMovesTheObjectAndItsSurfaces) {
  auto controller = build(grabEntry("", ", name: box"));
  auto* grab = controller->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
  ASSERT_EQ(grab->requiredObjects().size(), 1u);
  EXPECT_EQ(grab->requiredObjects()[0].object, "box");
  EXPECT_NE(grab->requiredObjects()[0].where.path.find("object.name"), std::string::npos);
  EXPECT_FALSE(grab->objectKnown());
  const Eigen::VectorXd q = dualReady();
  model::Data data(dualPanda());
  model::update(dualPanda(), data, q, closingVelocity(q, kApproachSpeed));
  updateRows(*grab, data);
  EXPECT_FALSE(grab->active());  // no pose yet
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  pose.translation() = boxBetweenThePads().centre;
  EXPECT_FALSE(grab->setObjectPose("other", pose));
  EXPECT_TRUE(grab->setObjectPose("box", pose));
  EXPECT_TRUE(grab->objectKnown());
  EXPECT_TRUE(
      grab->impactModel().object().pose.translation().isApprox(pose * Eigen::Vector3d(0, 0, 0.01)));
  EXPECT_TRUE(grab->impactModel().object().pose.linear().isApprox(pose.linear()));
  EXPECT_TRUE(
      grab->impactModel().contacts()[0].normal.isApprox(pose.linear() * Eigen::Vector3d::UnitY()));
  Vector6d twist;
  twist << 0.02, 0, 0, 0, 0, 0.1;
  EXPECT_TRUE(grab->impactModel().object().twist.isApprox(twist));  // OBJECT_POSE has none
  updateRows(*grab, data);
  EXPECT_TRUE(grab->active());
  // setObjectState also sets the twist.
  grab->setObjectState(pose, Vector6d::Zero());
  EXPECT_TRUE(grab->impactModel().object().twist.isZero());
  Eigen::Isometry3d bad = pose;
  bad.linear() *= 2.0;
  EXPECT_THROW(grab->setObjectState(bad, Vector6d::Zero()), std::invalid_argument);
}

// --- closed loop --------------------------------------------------------------------------------

// Both pads 1 cm from the box closing at 0.4 m/s; the ee_velocity tasks ask for 2 m/s (an
// unconstrained QP accelerates hard into the box). Joint velocity bounds: 2 % above the largest
// post-impact velocity predicted at qdd = 0 in the first cycle, so the bound is reachable by
// braking and exceeded by the tasks' acceleration. With the rows, the post-impact joint
// velocities predicted at the QP's qdd stay within the bounds in every cycle of the approach;
// without them (enabled: false) they exceed the bounds: the test fails if the rows are removed.
struct Approach {
  double worst_ratio = 0.0;  // max over cycles and joints of |qd+_i(qdd)| / qd_max_i
  int active_cycles = 0, optimal_cycles = 0, cycles = 0;
};

Approach runApproach(bool rows_enabled, double bound) {
  // Torque bounds 5 x effort: the velocity rows are the ones under test.
  auto controller =
      build(grabEntry("    joint_velocity_bounds: " + number(bound) +
                          "\n    enabled: " + (rows_enabled ? "true" : "false") + "\n",
                      "", "5.0") +
            "  torque: {scale: 0.95}\n");
  auto* grab = controller->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
  // The oracle of the maps (the constraint's own model only updates while enabled).
  const Eigen::Vector3d reference(0, -2.0, 0);
  controller->taskAs<EndEffectorVelocityTask>("left_velocity")->setReference(reference);
  controller->taskAs<EndEffectorVelocityTask>("right_velocity")->setReference(-reference);
  Eigen::VectorXd q = dualReady();
  Eigen::VectorXd qd = closingVelocity(q, kApproachSpeed);
  Eigen::VectorXd tau_previous;
  SimultaneousImpactModel oracle(dualPanda(), grab->impactModel().contacts(),
                                 ImpulseModel::kSticking, grab->impactModel().object());
  Approach result;
  // Until the pads reach the faces (about 1 cm at 0.4-0.5 m/s: ~20 cycles).
  for (int cycle = 0; cycle < 15; ++cycle) {
    const ControlResult& out = controller->compute(cycle * kPeriod, q, qd, tau_previous);
    ++result.cycles;
    result.optimal_cycles += out.status == qp::Status::kOptimal && !out.fallback_active;
    result.active_cycles += grab->active();
    model::Data data(dualPanda());
    model::update(dualPanda(), data, q, qd);
    oracle.update(data, 0.002);
    const Eigen::VectorXd after = oracle.maps().joint_velocity_after.evaluate(out.qdd);
    result.worst_ratio =
        std::max(result.worst_ratio, (after.cwiseAbs().array() / bound).maxCoeff());
    tau_previous = out.tau;
    qd += kPeriod * out.qdd;
    q += kPeriod * qd;
  }
  return result;
}

TEST(SimultaneousImpactConfig, QpControllerKeepsThePostImpactVelocitiesWithinBounds) {
  // The bound: 2 % above the largest |qd+| the first cycle predicts at qdd = 0.
  auto probe = build(grabEntry());
  auto* grab = probe->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
  const Eigen::VectorXd q = dualReady();
  model::Data data(dualPanda());
  model::update(dualPanda(), data, q, closingVelocity(q, kApproachSpeed));
  SimultaneousImpactModel oracle(dualPanda(), grab->impactModel().contacts(),
                                 ImpulseModel::kSticking, grab->impactModel().object());
  oracle.update(data, 0.002);
  const double bound = 1.02 * oracle.maps().joint_velocity_after.offset.cwiseAbs().maxCoeff();
  const Approach free_run = runApproach(false, bound);
  const Approach constrained = runApproach(true, bound);
  std::printf(
      "bound %.4f rad/s: worst |qd+|/bound without the rows %.3f, with %.6f; active "
      "%d/%d cycles, optimal %d/%d\n",
      bound, free_run.worst_ratio, constrained.worst_ratio, constrained.active_cycles,
      constrained.cycles, constrained.optimal_cycles, constrained.cycles);
  EXPECT_GT(free_run.worst_ratio, 1.05) << "the tasks must drive the prediction beyond bounds";
  EXPECT_LE(constrained.worst_ratio, 1.0 + 1e-6);
  EXPECT_EQ(constrained.active_cycles, constrained.cycles);
  EXPECT_EQ(constrained.optimal_cycles, constrained.cycles);
}

// The left pad closes at 0.4 m/s, the right one barely (5 mm/s) while its task pulls it back
// out at 1 m/s: the unconstrained QP's qdd makes the right pad's predicted normal impulse
// negative (it would pull on the box). normal_impulse >= 0 keeps every contact pushing (the
// model's active set); the test fails if those rows were removed.
TEST(SimultaneousImpactConfig, NormalImpulseRowsKeepEveryContactPushing) {
  auto pulling_at_the_qp = [](bool rows_enabled, double* right_impulse) {
    auto controller =
        build(grabEntry(std::string("    enabled: ") + (rows_enabled ? "true" : "false") + "\n", "",
                        "5.0") +
              "  torque: {scale: 0.95}\n");
    auto* grab =
        controller->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
    controller->taskAs<EndEffectorVelocityTask>("left_velocity")
        ->setReference(Eigen::Vector3d(0, -kApproachSpeed, 0));
    controller->taskAs<EndEffectorVelocityTask>("right_velocity")
        ->setReference(Eigen::Vector3d(0, -1.0, 0));  // away from the box
    const Eigen::VectorXd q = dualReady();
    const Eigen::VectorXd qd = closingVelocity(q, kApproachSpeed, 0.005);
    const ControlResult& out = controller->compute(0.0, q, qd, Eigen::VectorXd());
    EXPECT_EQ(out.status, qp::Status::kOptimal);
    EXPECT_FALSE(out.fallback_active);
    model::Data data(dualPanda());
    model::update(dualPanda(), data, q, qd);
    SimultaneousImpactModel oracle(dualPanda(), grab->impactModel().contacts(),
                                   ImpulseModel::kSticking, grab->impactModel().object());
    oracle.update(data, 0.002);
    EXPECT_FALSE(oracle.status()[1].separating);  // closing at qdd = 0: the rows are live
    *right_impulse = oracle.maps().normal_impulse.evaluate(out.qdd)[1];
    return oracle.pullingAt(out.qdd, 1e-9, nullptr);
  };
  double free_impulse = 0.0, constrained_impulse = 0.0;
  EXPECT_TRUE(pulling_at_the_qp(false, &free_impulse));
  EXPECT_FALSE(pulling_at_the_qp(true, &constrained_impulse));
  std::printf("right pad normal impulse at the QP's qdd: %.4f N s without the rows, %.6f with\n",
              free_impulse, constrained_impulse);
  EXPECT_LT(free_impulse, 0.0);
  EXPECT_GE(constrained_impulse, -1e-9);
}

}  // namespace
}  // namespace jolt::control
