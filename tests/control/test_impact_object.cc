// The impact surface attached to a tracked object (ImpactConstraint::attachToObject).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "control_fixtures.h"
#include "jolt/control/impact_model.h"
#include "jolt/control/kinds/impact_constraint.h"

namespace jolt::control {
namespace {

using namespace test_fixtures;  // NOLINT(build/namespaces): the shared fixtures

// --- Impact surface attached to an object ----------------------------------------------------

ExpectedContact padContact() {
  ExpectedContact contact;
  contact.name = "pad";
  contact.frame = contactFrame();
  contact.restitution = 0.2;
  contact.impact_duration = 0.007;
  contact.zone_distance = 0.05;
  contact.max_impulsive_force = 2000.0;
  return contact;
}

ImpactBounds padBounds() { return {panda().velocityLimits(), panda().effortLimits()}; }

struct Rows {
  Eigen::MatrixXd A;
  Eigen::VectorXd lower, upper;
};

Rows updateRows(ImpactConstraint& constraint, const Evaluated& at) {
  Rows rows;
  rows.A = Eigen::MatrixXd::Zero(constraint.numRows(), at.context.numVariables());
  rows.lower = Eigen::VectorXd::Constant(constraint.numRows(), -kInfinity);
  rows.upper = Eigen::VectorXd::Constant(constraint.numRows(), kInfinity);
  BoundSet bounds;
  bounds.reset(at.context.numVariables());
  constraint.update(at.context, rows.A, rows.lower, rows.upper, bounds);
  return rows;
}

bool allInactive(const Rows& rows) {
  return (rows.lower.array() == -kInfinity).all() && (rows.upper.array() == kInfinity).all();
}

TEST(ImpactObject, AttachedSurfaceIsInactiveUntilThePoseArrivesThenFollowsIt) {
  Evaluated at(readyPosture(), movingQd());
  // A surface 2 cm ahead of the contact point, facing it as it approaches.
  model::Matrix6Xd J(6, 7);
  model::frameJacobian(panda(), at.data, contactFrame(), J);
  const Eigen::Vector3d v = J.topRows<3>() * at.data.qd;
  ASSERT_GT(v.norm(), 0.05);
  const Eigen::Vector3d n_world = -v.normalized();
  const Eigen::Vector3d s_world =
      model::framePose(panda(), at.data, contactFrame()).translation() - 0.02 * n_world;
  const Eigen::Isometry3d T = boxPose(tiltedRotation(), s_world + Eigen::Vector3d(0.05, 0.02, 0));
  const Eigen::Vector3d s_object = T.inverse() * s_world;
  const Eigen::Vector3d n_object = T.linear().transpose() * n_world;

  ExpectedContact world_contact = padContact();
  world_contact.surface_point = s_world;
  world_contact.normal = n_world;
  ImpactConstraint fixed(panda(), world_contact, padBounds());
  const Rows fixed_rows = updateRows(fixed, at);
  ASSERT_TRUE(fixed.active()) << "the reference case must be in the zone and approaching";
  ASSERT_TRUE(fixed_rows.upper.allFinite());
  EXPECT_TRUE(fixed.surfaceKnown());
  EXPECT_EQ(fixed.attachedObject(), "");
  EXPECT_FALSE(fixed.setObjectPose("box", T)) << "not attached: nothing to move";
  EXPECT_TRUE(fixed.impactModel().contact().surface_point.isApprox(s_world, 0.0));

  // The same contact attached to the box: the world surface it was built with is ignored.
  ImpactConstraint attached(panda(), world_contact, padBounds());
  attached.attachToObject("box", s_object, 3.0 * n_object);  // normalised
  EXPECT_EQ(attached.attachedObject(), "box");
  EXPECT_FALSE(attached.surfaceKnown());
  EXPECT_TRUE(allInactive(updateRows(attached, at)));
  EXPECT_FALSE(attached.active());
  EXPECT_FALSE(attached.setObjectPose("cup", T));
  EXPECT_FALSE(attached.surfaceKnown());
  EXPECT_TRUE(allInactive(updateRows(attached, at)));

  ASSERT_TRUE(attached.setObjectPose("box", T));
  EXPECT_TRUE(attached.surfaceKnown());
  const ExpectedContact& contact = attached.impactModel().contact();
  EXPECT_LT((contact.surface_point - s_world).norm(), 1e-12) << contact.surface_point.transpose();
  EXPECT_LT((contact.normal - n_world).norm(), 1e-12) << contact.normal.transpose();
  const Rows rows = updateRows(attached, at);
  EXPECT_TRUE(attached.active());
  EXPECT_TRUE(rows.A.isApprox(fixed_rows.A, 1e-9));
  EXPECT_TRUE(rows.upper.isApprox(fixed_rows.upper, 1e-9));
  EXPECT_TRUE(rows.lower.head(14).isApprox(fixed_rows.lower.head(14), 1e-9));

  // The box moves away (surface 30 cm behind the contact point): out of the zone, inactive.
  const Eigen::Isometry3d away = Eigen::Translation3d(-0.3 * n_world) * T;
  ASSERT_TRUE(attached.setObjectPose("box", away));
  EXPECT_LT((attached.impactModel().contact().surface_point - (s_world - 0.3 * n_world)).norm(),
            1e-12);
  EXPECT_TRUE(allInactive(updateRows(attached, at)));
  EXPECT_FALSE(attached.active());
}

TEST(ImpactObject, ApproachRowWaitsForTheObjectToo) {
  Evaluated at(readyPosture(), movingQd());
  model::Matrix6Xd J(6, 7);
  model::frameJacobian(panda(), at.data, contactFrame(), J);
  const Eigen::Vector3d n_world = -(J.topRows<3>() * at.data.qd).normalized();
  ExpectedContact contact = padContact();
  contact.approach_deceleration = 5.0;
  contact.normal = n_world;
  contact.surface_point =
      model::framePose(panda(), at.data, contactFrame()).translation() - 0.2 * n_world;
  ImpactConstraint fixed(panda(), contact, padBounds());
  ImpactConstraint attached(panda(), contact, padBounds());
  attached.attachToObject("box", contact.surface_point, contact.normal);
  const Rows fixed_rows = updateRows(fixed, at);
  ASSERT_TRUE(std::isfinite(fixed_rows.lower[fixed.numRows() - 1])) << "approach row active";
  EXPECT_TRUE(allInactive(updateRows(attached, at)));
  EXPECT_FALSE(std::isfinite(attached.allowedApproachSpeed()));
  ASSERT_TRUE(attached.setObjectPose("box", Eigen::Isometry3d::Identity()));
  const Rows rows = updateRows(attached, at);
  EXPECT_NEAR(rows.lower[attached.numRows() - 1], fixed_rows.lower[fixed.numRows() - 1], 1e-9);
}

TEST(ImpactObject, BadSurfacesAreRejected) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ImpactConstraint constraint(panda(), padContact(), padBounds());
  EXPECT_THROW(constraint.attachToObject("", Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()),
               std::invalid_argument);
  EXPECT_THROW(
      constraint.attachToObject("box", Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d::UnitX()),
      std::invalid_argument);
  EXPECT_THROW(constraint.attachToObject("box", Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()),
               std::invalid_argument);
  EXPECT_EQ(constraint.attachedObject(), "") << "a rejected attachment changes nothing";
  EXPECT_TRUE(constraint.surfaceKnown());

  ImpactModel model(panda(), padContact());
  model.setSurface(Eigen::Vector3d(0.5, 0, 0.1), Eigen::Vector3d(0, 0, 4));
  EXPECT_TRUE(model.contact().normal.isApprox(Eigen::Vector3d::UnitZ(), 1e-15));
  EXPECT_TRUE(model.contact().surface_point.isApprox(Eigen::Vector3d(0.5, 0, 0.1), 0.0));
  using Surface = std::pair<Eigen::Vector3d, Eigen::Vector3d>;  // point, normal
  const std::vector<Surface> bad_surfaces = {
      {Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d::UnitX()},
      {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, kInfinity, 0)},
      {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  for (const auto& [point, normal] : bad_surfaces) {
    try {
      model.setSurface(point, normal);
      ADD_FAILURE() << "accepted " << point.transpose() << " / " << normal.transpose();
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("'pad'"), std::string::npos) << error.what();
    }
    EXPECT_TRUE(model.contact().normal.isApprox(Eigen::Vector3d::UnitZ(), 1e-15));
  }
}

TEST(ImpactObject, ConfigObjectKeyAttachesTheContact) {
  const config::Node root = config::loadString(kStrikeQp, "strike.yaml");
  const config::Node impact = root["qp"]["constraints"]["impact"];
  const std::vector<ImpactConstraintSettings> settings =
      impactConstraintsFromConfig(panda(), impact);
  ASSERT_EQ(settings.size(), 1u);
  EXPECT_EQ(settings[0].object, "box");
  EXPECT_TRUE(settings[0].contact.normal.isApprox(Eigen::Vector3d(-1, 0, 0), 1e-15));
  EXPECT_TRUE(settings[0].contact.surface_point.isApprox(Eigen::Vector3d(-0.06, 0, 0), 0.0));

  auto controller = strikeController();
  auto* constraint = controller->constraintAs<ImpactConstraint>("impact[box_face]");
  ASSERT_NE(constraint, nullptr);
  EXPECT_EQ(constraint->attachedObject(), "box");
  EXPECT_FALSE(constraint->surfaceKnown());
  const Eigen::Matrix3d R = rotationZ(30.0);
  const Eigen::Isometry3d T = boxPose(R, Eigen::Vector3d(0.6, -0.1, 0.06));
  ASSERT_TRUE(constraint->setObjectPose("box", T));
  const ExpectedContact& contact = constraint->impactModel().contact();
  EXPECT_LT((contact.surface_point - T * Eigen::Vector3d(-0.06, 0, 0)).norm(), 1e-12);
  EXPECT_LT((contact.normal - R * Eigen::Vector3d(-1, 0, 0)).norm(), 1e-12);

  // Without `object:` the contact is fixed in the world.
  const config::Node world = config::loadString(R"(
contacts:
  - {name: wall, frame: panda_contact, normal: [1, 0, 0], surface_point: [0.7, 0, 0],
     restitution: 0.2, impact_duration: 0.007}
)",
                                                "impact.yaml");
  EXPECT_EQ(impactConstraintsFromConfig(panda(), world)[0].object, "");
  const config::Node empty = config::loadString(R"(
contacts:
  - {name: wall, frame: panda_contact, normal: [1, 0, 0], surface_point: [0.7, 0, 0],
     restitution: 0.2, impact_duration: 0.007, object: ''}
)",
                                                "impact.yaml");
  try {
    impactConstraintsFromConfig(panda(), empty);
    FAIL() << "empty object accepted";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("contacts[0].object"), std::string::npos)
        << error.what();
  }
}

// The shipped scenario parses: its impact contact follows the box, its sequence waits for it.
TEST(ImpactObject, VisionStrikeConfigParses) {
  const config::Node root =
      config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/vision_strike.yaml");
  auto controller = buildQpController(
      panda(), root["controller"]["qp"], strikeHoldGains(), control::robotProfileFromConfig(root),
      sceneOf(std::string(JOLT_SOURCE_DIR) + "/configs/vision_strike.yaml"));
  bool attached = false;
  for (const auto& constraint : controller->constraints()) {
    if (auto* impact = dynamic_cast<ImpactConstraint*>(constraint.get())) {
      attached |= impact->attachedObject() == "box" && !impact->surfaceKnown();
    }
  }
  EXPECT_TRUE(attached);
  const Sequencer sequencer = sequencerFromConfig(root["controller"]["sequence"], *controller);
  ASSERT_GT(sequencer.numPhases(), 0);
  EXPECT_EQ(sequencer.phases()[0].until.object_seen, "box");
}

}  // namespace
}  // namespace jolt::control
