// The hitting task kinds (seed 000 §6) built from YAML by their `type:` and checked against the
// hitting math of jolt/control/hitting.h: hitting_ds rows, bias and desired acceleration,
// directional_inertia's null-space ascent / tracking, inertia_stein's eq. (31) reference.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "jolt/config/config.h"
#include "jolt/control/hitting.h"
#include "jolt/control/impact_model.h"
#include "jolt/control/kinds/directional_inertia_task.h"
#include "jolt/control/kinds/hitting_ds_task.h"
#include "jolt/control/kinds/inertia_stein_task.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using test_assets::panda;

constexpr const char* kQp = R"(
qp:
  period_s: 0.001
  tasks:
    hit: {type: hitting_ds, frame: panda_contact, offset: [0.01, -0.02, 0.0], object: box,
          gain: 2, sigma: 0.1, damping: 30, object_mass: 0.5, friction: 0.1, restitution: 0.1,
          max_speed: 1.5, weight: 100}
    grow: {type: directional_inertia, frame: panda_contact, object: box, mode: maximise,
           beta2: 1.0, damping: 10, max_joint_speed: 10, weight: 1}
    hold: {type: directional_inertia, frame: panda_contact, object: box, mode: track,
           lambda_star: 1.5, beta2: 1.0, damping: 10, max_joint_speed: 10, weight: 1}
    stein: {type: inertia_stein, frame: panda_contact, target: [3, 3, 3], k1: 1.0, k2: 0.5,
            damping: 10, max_joint_speed: 10, weight: 1}
  constraints: {}
)";

std::unique_ptr<QpController> controller(const std::string& yaml = kQp) {
  const config::Node root = config::loadString(yaml, "hitting_kinds.yaml");
  return buildQpController(
      panda(), root["qp"],
      {Eigen::VectorXd::Zero(panda().nv()), Eigen::VectorXd::Constant(panda().nv(), 10.0)});
}

Eigen::VectorXd posture() {
  Eigen::VectorXd q(7);
  q << 0.1, 0.3, -0.2, -2.0, 0.3, 2.2, 0.6;
  return q;
}
Eigen::VectorXd velocity() {
  Eigen::VectorXd qd(7);
  qd << 0.2, -0.3, 0.1, 0.4, -0.2, 0.3, 0.1;
  return qd;
}

struct Context {
  model::Data data{panda()};
  ControlContext context;
  Context(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    model::update(panda(), data, q, qd);
    context.model = &panda();
    context.data = &data;
    context.contact_torque_map.resize(panda().nv(), 0);
  }
};

Eigen::Vector3d pointVelocity(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                              const Eigen::Vector3d& offset) {
  model::Data data(panda());
  model::update(panda(), data, q, qd);
  hitting::InertiaShaping shaping(panda(), panda().frameId("panda_contact"), offset);
  shaping.update(data);
  return shaping.jacobian() * qd;
}

TEST(HittingKinds, BuiltFromYamlByType) {
  auto qp = controller();
  EXPECT_NE(qp->taskAs<HittingDsTask>("hit"), nullptr);
  EXPECT_NE(qp->taskAs<DirectionalInertiaTask>("grow"), nullptr);
  EXPECT_NE(qp->taskAs<InertiaSteinTask>("stein"), nullptr);
  // A bad mode names the key and the allowed values.
  std::string bad = kQp;
  bad.replace(bad.find("mode: maximise"), 14, "mode: maximize");
  try {
    controller(bad);
    FAIL() << "mode: maximize accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("mode"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("maximise"), std::string::npos) << e.what();
  }
  // A non positive definite Stein target is refused.
  std::string indefinite = kQp;
  indefinite.replace(indefinite.find("target: [3, 3, 3]"), 17, "target: [3, -1, 3]");
  EXPECT_THROW(controller(indefinite), std::exception);
}

TEST(HittingKinds, HittingDsRowsBiasAndDesired) {
  auto qp = controller();
  auto& hit = *qp->taskAs<HittingDsTask>("hit");
  const Eigen::Vector3d offset(0.01, -0.02, 0.0);
  const Eigen::VectorXd q = posture(), qd = velocity();
  Context c(q, qd);
  hit.update(c.context);  // no line yet: damp to rest
  EXPECT_TRUE(hit.desired().isApprox(-30.0 * hit.jacobian() * qd, 1e-12));

  hitting::InertiaShaping shaping(panda(), panda().frameId("panda_contact"), offset);
  shaping.update(c.data);
  const Eigen::Vector3d box = shaping.point() + Eigen::Vector3d(0.3, 0.05, 0.02);
  const Eigen::Vector3d goal = box + Eigen::Vector3d(0.4, 0.1, 0.0);
  hit.setLine(box, goal);
  hit.update(c.context);
  EXPECT_TRUE(hit.jacobian().isApprox(Eigen::MatrixXd(shaping.jacobian()), 1e-12));
  // The bias is Jdot qd of the offset point: d/dt (J_p(q) qd) along q + t qd.
  constexpr double kStep = 1e-6;
  const Eigen::Vector3d numeric =
      (pointVelocity(q + kStep * qd, qd, offset) - pointVelocity(q - kStep * qd, qd, offset)) /
      (2 * kStep);
  EXPECT_LT((hit.bias() - numeric).norm(), 1e-6) << hit.bias().transpose();
  // The speed from the momentum transfer at the measured lambda_h, and desired = Df v + Kd (f - v).
  const hitting::HittingLine line = hitting::hittingLine(box, goal);
  const double lambda = shaping.directionalInertia(line.direction);
  EXPECT_NEAR(hit.directionalInertia(), lambda, 1e-12);
  const double speed =
      hitting::preImpactSpeed(hitting::launchSpeed(line.goal_distance, 0.1), lambda, 0.5, 0.1);
  EXPECT_NEAR(hit.speed(), speed, 1e-12);
  hitting::HittingDs ds;
  ds.speed = speed;
  ds.constant_speed = true;
  const Eigen::Vector3d v = shaping.jacobian() * qd;
  const Eigen::Vector3d expected = hitting::hittingVelocityJacobian(line, ds, shaping.point()) * v +
                                   30.0 * (hitting::hittingVelocity(line, ds, shaping.point()) - v);
  EXPECT_LT((hit.desired() - expected).norm(), 1e-10);
}

// The joint velocity a null-space kind asks for: desired = Kd (u - N qd) => u.
Eigen::VectorXd reference(const Task& task, const Eigen::VectorXd& qd, double damping) {
  return task.desired() / damping + task.jacobian() * qd;
}

double lambdaAt(const Eigen::VectorXd& q, const Eigen::Vector3d& h) {
  model::Data data(panda());
  model::update(panda(), data, q, Eigen::VectorXd::Zero(7));
  hitting::InertiaShaping shaping(panda(), panda().frameId("panda_contact"));
  shaping.update(data);
  return shaping.directionalInertia(h);
}

TEST(HittingKinds, DirectionalInertiaAscendsInTheNullSpaceOrTracks) {
  auto qp = controller();
  auto& grow = *qp->taskAs<DirectionalInertiaTask>("grow");
  auto& hold = *qp->taskAs<DirectionalInertiaTask>("hold");
  const Eigen::Vector3d h(1.0, 0.0, 0.0);
  grow.setDirection(h);
  hold.setDirection(h);
  const Eigen::VectorXd q = posture(), qd = velocity();
  Context c(q, qd);
  grow.update(c.context);
  hold.update(c.context);
  hitting::InertiaShaping shaping(panda(), panda().frameId("panda_contact"));
  shaping.update(c.data);
  // Rows N: the contact point does not move for N qdd (the hitting task keeps priority).
  EXPECT_LT((shaping.jacobian() * grow.jacobian()).norm(), 1e-9);
  const Eigen::VectorXd up = reference(grow, qd, 10.0);
  EXPECT_LT((shaping.jacobian() * up).norm(), 1e-9);
  constexpr double kStep = 1e-3;
  const double lambda = lambdaAt(q, h);
  EXPECT_GT(lambdaAt(q + kStep * up, h), lambda);  // maximise: lambda_h grows
  // track: lambda_h moves towards lambda* = 1.5.
  const Eigen::VectorXd toward = reference(hold, qd, 10.0);
  EXPECT_LT(std::abs(lambdaAt(q + kStep * toward, h) - 1.5), std::abs(lambda - 1.5));
  EXPECT_NEAR(hold.errorValues()[1], lambda - 1.5, 1e-12);
}

TEST(HittingKinds, SteinReferenceIsEquation31CompletedToASquare) {
  auto qp = controller();
  auto& stein = *qp->taskAs<InertiaSteinTask>("stein");
  const Eigen::VectorXd q = posture(), qd = velocity();
  Context c(q, qd);
  stein.update(c.context);
  hitting::InertiaShaping shaping(panda(), panda().frameId("panda_contact"));
  shaping.update(c.data);
  Eigen::VectorXd gradient(7);
  const double g = shaping.steinGradient(3.0 * Eigen::Matrix3d::Identity(), gradient);
  EXPECT_NEAR(stein.errorValues()[0], g, 1e-12);
  EXPECT_TRUE(stein.referenceVelocity().isApprox(-(1.0 / (2 * 0.5)) * gradient, 1e-12));
  EXPECT_TRUE(stein.desired().isApprox(10.0 * (stein.referenceVelocity() - qd), 1e-12));
  // A step along the reference lowers the divergence.
  model::Data data(panda());
  model::update(panda(), data, q + 1e-3 * stein.referenceVelocity(), Eigen::VectorXd::Zero(7));
  shaping.update(data);
  EXPECT_LT(hitting::steinDivergence(shaping.inertia(), 3.0 * Eigen::Matrix3d::Identity()), g);
}

// ExpectedContact.object_mass: the impact model's velocity jump against a free box is the
// two-body momentum transfer of jolt/control/hitting.h at lambda = m_n (frictionless model).
TEST(HittingKinds, ImpactModelObjectMassIsTheMomentumTransfer) {
  const Eigen::VectorXd q = posture(), qd = velocity();
  Context c(q, qd);
  ExpectedContact contact;
  contact.name = "box_face";
  contact.frame = panda().frameId("panda_contact");
  contact.restitution = 0.2;
  contact.impulse_model = ImpulseModel::kFrictionless;
  hitting::InertiaShaping shaping(panda(), contact.frame);
  shaping.update(c.data);
  const Eigen::Vector3d v = shaping.jacobian() * qd;
  contact.normal = -v.normalized();  // the contact point approaches the surface head-on
  contact.surface_point = shaping.point() - 0.01 * contact.normal;
  ImpactModel rigid(panda(), contact);
  contact.object_mass = 0.5;
  ImpactModel box(panda(), contact);
  rigid.update(c.data, 0.0);
  box.update(c.data, 0.0);
  const Eigen::Vector3d& n = contact.normal;
  const Eigen::Vector3d v_before = box.maps().contact_velocity_before.offset;
  const Eigen::Vector3d jump = box.maps().velocity_jump.offset;
  const double normal_mass = 1.0 / n.dot(shaping.inertia().inverse() * n);
  const double speed = -n.dot(v_before);
  // Robot normal speed after = (m_n - e m) / (m_n + m) v (hitting::robotSpeedAfterImpact).
  EXPECT_NEAR(-n.dot(v_before + jump), hitting::robotSpeedAfterImpact(speed, normal_mass, 0.5, 0.2),
              1e-9);
  // The rigid surface: the full (1 + e) reversal, unchanged by the new field's default.
  EXPECT_NEAR(-n.dot(v_before + rigid.maps().velocity_jump.offset), -0.2 * speed, 1e-9);
  // The box's joint velocity jump is the rigid one scaled by m / (m + m_n).
  EXPECT_TRUE(box.maps().joint_velocity_jump.offset.isApprox(
      (0.5 / (0.5 + normal_mass)) * rigid.maps().joint_velocity_jump.offset, 1e-9));
}

}  // namespace
}  // namespace jolt::control
