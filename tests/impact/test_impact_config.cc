// Config wiring of the impact-aware constraints (`controller.qp.constraints.impact`) and the
// sequencer's impact switches (`until: {impact_detected: true}`, `on_impact: <phase>`).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "jolt/control/impact_model.h"
#include "jolt/control/kinds/ee_velocity_task.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/control/sequencer.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using test_assets::panda;
using test_assets::readyPosture;

const std::string kTasks = R"(
tasks:
  ee_pose: {type: ee_pose, frame: panda_contact, weight: 1000}
  ee_velocity: {type: ee_velocity, frame: panda_contact, weight: 0}
  posture: {type: posture, weight: 1}
)";

std::unique_ptr<QpController> build(const std::string& constraints) {
  const config::Node qp = config::loadString(kTasks + "constraints:\n" + constraints);
  return buildQpController(
      panda(), qp, JointHoldGains{Eigen::VectorXd::Zero(7), Eigen::VectorXd::Constant(7, 10.0)});
}

const std::string kTwoContacts = R"(
  impact:
    torque_resilience_fraction: 0.5
    contacts:
      - {name: wall, frame: panda_contact, normal: [-2, 0, 0], surface_point: [0.73, 0.35, 0.25],
         restitution: 0.2, impact_duration: 0.007, zone_distance: 0.6, max_impulsive_force: 800,
         impulse_model: frictionless}
      - {name: box_top, frame: panda_contact, normal: [0, 0, 1], surface_point: [0.55, -0.1, 0.12],
         restitution: 0.25, impact_duration: 0.01}
)";

TEST(ImpactConfig, CreatesOneConstraintPerExpectedContact) {
  const auto controller = build(kTwoContacts);
  const auto* wall = controller->constraintAs<ImpactConstraint>("impact[wall]");
  const auto* box = controller->constraintAs<ImpactConstraint>("impact[box_top]");
  ASSERT_NE(wall, nullptr);
  ASSERT_NE(box, nullptr);
  const ExpectedContact& contact = wall->impactModel().contact();
  EXPECT_EQ(contact.frame, panda().frameId("panda_contact"));
  EXPECT_TRUE(contact.normal.isApprox(-Eigen::Vector3d::UnitX()));  // normalised
  EXPECT_TRUE(contact.surface_point.isApprox(Eigen::Vector3d(0.73, 0.35, 0.25)));
  EXPECT_DOUBLE_EQ(contact.restitution, 0.2);
  EXPECT_DOUBLE_EQ(contact.impact_duration, 0.007);
  EXPECT_DOUBLE_EQ(contact.zone_distance, 0.6);
  EXPECT_DOUBLE_EQ(contact.max_impulsive_force, 800.0);
  EXPECT_EQ(contact.impulse_model, ImpulseModel::kFrictionless);
  // Rows: 7 velocity + 7 torque + the force row; the second contact has no force bound.
  EXPECT_EQ(wall->numRows(), 15);
  EXPECT_EQ(box->numRows(), 14);
  EXPECT_EQ(box->impactModel().contact().impulse_model, ImpulseModel::kSticking);
  EXPECT_DOUBLE_EQ(box->impactModel().contact().zone_distance, ExpectedContact{}.zone_distance);
}

TEST(ImpactConfig, ReadsTheContactPointHorizonAndBrakingEnvelope) {
  const config::Node node = config::loadString(R"(
impact:
  contacts: [{name: wall, frame: panda_contact, offset: [0.04, -0.04, 0], normal: [-1, 0, 0],
              surface_point: [0.73, 0, 0], restitution: 0.2, impact_duration: 0.007,
              prediction_horizon: 0.014, approach_deceleration: 5}]
)")["impact"];
  const auto settings = impactConstraintsFromConfig(panda(), node);
  ASSERT_EQ(settings.size(), 1u);
  const ExpectedContact& contact = settings[0].contact;
  EXPECT_TRUE(contact.offset.isApprox(Eigen::Vector3d(0.04, -0.04, 0.0)));
  EXPECT_DOUBLE_EQ(contact.prediction_horizon, 0.014);
  EXPECT_DOUBLE_EQ(contact.approach_deceleration, 5.0);
  const ImpactConstraint constraint(panda(), contact, settings[0].bounds);
  EXPECT_EQ(constraint.numRows(), 15);  // 7 + 7 + the approach row (no force bound)
  EXPECT_EQ(constraint.rowNames().back(), "impact_approach[wall]");
  // Defaults: the frame origin, the control period, no envelope.
  const ExpectedContact defaults =
      impactConstraintsFromConfig(panda(), config::loadString(kTwoContacts)["impact"])[1].contact;
  EXPECT_TRUE(defaults.offset.isZero());
  EXPECT_DOUBLE_EQ(defaults.prediction_horizon, 0.0);
  EXPECT_DOUBLE_EQ(defaults.approach_deceleration, 0.0);
}

TEST(ImpactConfig, BoundsDefaultToTheUrdfVelocityLimitsAndTheResilienceFraction) {
  const config::Node node = config::loadString(kTwoContacts)["impact"];
  const std::vector<ImpactConstraintSettings> settings = impactConstraintsFromConfig(panda(), node);
  ASSERT_EQ(settings.size(), 2u);
  EXPECT_TRUE(settings[0].bounds.joint_velocity.isApprox(panda().velocityLimits()));
  EXPECT_TRUE(settings[0].bounds.torque.isApprox(0.5 * panda().effortLimits()));
  const config::Node explicit_bounds = config::loadString(R"(
impact:
  joint_velocity_bounds: [1, 1, 1, 1, 2, 2, 2]
  contacts: [{name: wall, frame: panda_contact, normal: [-1, 0, 0], surface_point: [0.73, 0, 0],
              restitution: 0.2, impact_duration: 0.007}]
)")["impact"];
  const auto scalar = impactConstraintsFromConfig(panda(), explicit_bounds);
  Eigen::VectorXd expected(7);
  expected << 1, 1, 1, 1, 2, 2, 2;
  EXPECT_TRUE(scalar[0].bounds.joint_velocity.isApprox(expected));
  EXPECT_TRUE(scalar[0].bounds.torque.isApprox(panda().effortLimits()));
}

TEST(ImpactConfig, ConstraintRowsEqualThePredictedPostImpactStateInsideTheZone) {
  const auto controller = build(kTwoContacts);
  auto* wall = controller->constraintAs<ImpactConstraint>("impact[wall]");
  model::Data data(panda());
  Eigen::VectorXd qd = Eigen::VectorXd::Constant(7, 0.1);
  model::update(panda(), data, readyPosture(), qd);
  ControlContext context;
  context.model = &panda();
  context.data = &data;
  context.dt = 0.001;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(wall->numRows(), 7);
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(wall->numRows(), -kInfinity);
  Eigen::VectorXd upper = Eigen::VectorXd::Constant(wall->numRows(), kInfinity);
  BoundSet bounds;
  bounds.reset(7);
  wall->update(context, A, lower, upper, bounds);
  ASSERT_TRUE(wall->active());  // the pad at the ready pose is 0.42 m from the wall plane
  const Eigen::VectorXd qdd = Eigen::VectorXd::LinSpaced(7, -1.0, 1.0);
  const ImpactMaps& maps = wall->impactModel().maps();
  const Eigen::VectorXd after = maps.joint_velocity_after.evaluate(qdd);
  // Row value + its offset: upper bound = qd_max - offset, so A x - upper = after - qd_max.
  EXPECT_TRUE((A.topRows(7) * qdd - upper.head(7)).isApprox(after - panda().velocityLimits()));
}

TEST(ImpactConfig, ErrorsNameTheKey) {
  auto message = [](const std::string& constraints) {
    try {
      build(constraints);
    } catch (const config::ConfigError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("  impact: {contacts: []}\n").find("contacts"), std::string::npos);
  EXPECT_NE(message("  impact: {contacts: [{name: a, frame: nope, normal: [1, 0, 0], "
                    "surface_point: [0, 0, 0], restitution: 0.2, impact_duration: 0.01}]}\n")
                .find("frame"),
            std::string::npos);
  EXPECT_NE(message("  impact: {contacts: [{name: a, frame: panda_contact, normal: [1, 0, 0], "
                    "surface_point: [0, 0, 0], restitution: 1.5, impact_duration: 0.01}]}\n")
                .find("restitution"),
            std::string::npos);
  EXPECT_NE(message("  impact: {contacts: [{name: a, frame: panda_contact, normal: [1, 0, 0], "
                    "surface_point: [0, 0, 0], restitution: 0.2, impact_duration: 0.01, "
                    "impulse_model: plastic}]}\n")
                .find("impulse_model"),
            std::string::npos);
  EXPECT_NE(message("  impact: {contacts: [{name: a, frame: panda_contact, normal: [1, 0, 0], "
                    "surface_point: [0, 0, 0], restitution: 0.2, impact_duration: 0.01, "
                    "bounce: 1}]}\n")
                .find("bounce"),
            std::string::npos);
  EXPECT_NE(message("  impact: {torque_resilience_fraction: 0, contacts: [{name: a, frame: "
                    "panda_contact, normal: [1, 0, 0], surface_point: [0, 0, 0], restitution: "
                    "0.2, impact_duration: 0.01}]}\n")
                .find("torque_resilience_fraction"),
            std::string::npos);
}

// Issue 21: `robust:` gives the uncertainty set of the robust rows (typed config inside the
// impact kind); every key is read, the set is validated against the nominal values.
TEST(ImpactConfig, ReadsTheRobustSetAndNamesItsErrors) {
  const std::string contact =
      "  impact: {contacts: [{name: wall, frame: panda_contact, normal: [-1, 0, 0], "
      "surface_point: [0.73, 0, 0], restitution: 0.2, impact_duration: 0.007, ";
  const auto controller = build(contact +
                                "robust: {restitution: [0.1, 0.3], impact_duration: [0.005, "
                                "0.009], surface_tolerance: 0.01, normal_cone_deg: 5}}]}\n");
  const auto* wall = controller->constraintAs<ImpactConstraint>("impact[wall]");
  ASSERT_NE(wall, nullptr);
  ASSERT_TRUE(wall->robust());
  const ImpactUncertainty& set = *wall->uncertainty();
  EXPECT_TRUE(set.restitution.isApprox(Eigen::Vector2d(0.1, 0.3)));
  EXPECT_TRUE(set.impact_duration.isApprox(Eigen::Vector2d(0.005, 0.009)));
  EXPECT_DOUBLE_EQ(set.surface_tolerance, 0.01);
  EXPECT_NEAR(set.normal_cone_angle, 5.0 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(wall->numRows(), 2 * 5 * 14);  // lo/hi x 5 normals x (7 + 7), no force bound
  // Omitted intervals default to the nominal value (a point).
  const auto point = build(contact + "robust: {surface_tolerance: 0.02}}]}\n");
  const auto* point_wall = point->constraintAs<ImpactConstraint>("impact[wall]");
  EXPECT_TRUE(point_wall->uncertainty()->restitution.isApprox(Eigen::Vector2d(0.2, 0.2)));
  EXPECT_EQ(point_wall->numRows(), 2 * 14);
  auto message = [&](const std::string& robust) {
    try {
      build(contact + "robust: " + robust + "}]}\n");
    } catch (const config::ConfigError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  const std::string outside = message("{restitution: [0.3, 0.5]}");
  EXPECT_NE(outside.find("robust"), std::string::npos) << outside;
  EXPECT_NE(outside.find("restitution"), std::string::npos) << outside;
  EXPECT_NE(message("{normal_cone_deg: 45}").find("normal_cone_deg"), std::string::npos);
  EXPECT_NE(message("{restitution: [0.1, 0.3], bounce: 1}").find("bounce"), std::string::npos);
}

// --- Sequencer impact switches ---------------------------------------------------------------
const std::string kSequence = R"(
- name: approach
  tasks: {ee_velocity: {target: [0.5, 0, 0], weight: 100}}
  until: {impact_detected: true, timeout_s: 10}
  on_timeout: fail
- name: press
  tasks: {ee_velocity: {target: [0.01, 0, 0]}}
  until: {timeout_s: 10}
  on_impact: retreat
- name: retreat
  tasks: {ee_velocity: {target: [-0.1, 0, 0]}}
  until: {elapsed_s: 1.0}
)";

TEST(ImpactSequencer, ImpactDetectedEndsThePhaseAndOnImpactJumps) {
  const auto controller = build("  torque: {scale: 0.95}\n");
  Sequencer sequencer = sequencerFromConfig(config::loadString(kSequence), *controller);
  const Eigen::VectorXd q = readyPosture();
  sequencer.update(0.0, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "approach");
  sequencer.update(0.5, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "approach");  // no impact yet: waits (timeout 10 s)
  sequencer.notifyImpact(0.6);
  sequencer.update(0.6, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "press");
  // The impact of the previous phase does not carry over.
  sequencer.update(0.7, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "press");
  sequencer.notifyImpact(0.8);
  sequencer.update(0.8, q, *controller);
  EXPECT_EQ(sequencer.phaseName(), "retreat");
  EXPECT_TRUE(controller->taskAs<EndEffectorVelocityTask>("ee_velocity")
                  ->referenceVelocity()
                  .isApprox(Eigen::Vector3d(-0.1, 0, 0)));
  ASSERT_EQ(sequencer.history().size(), 3u);
  EXPECT_DOUBLE_EQ(sequencer.history()[2].second, 0.8);
}

TEST(ImpactSequencer, UnknownOnImpactPhaseIsAConfigError) {
  const auto controller = build("  torque: {scale: 0.95}\n");
  EXPECT_THROW(
      sequencerFromConfig(config::loadString("- {name: a, on_impact: nowhere}\n"), *controller),
      config::ConfigError);
  EXPECT_THROW(sequencerFromConfig(
                   config::loadString("- {name: a, until: {impact_detected: 1.5}}\n"), *controller),
               config::ConfigError);
}

}  // namespace
}  // namespace jolt::control
