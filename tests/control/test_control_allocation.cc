// Allocation guarantees of the control library's 1 kHz pieces, counted with the shared counting
// allocator (operator new and the malloc family, so Eigen temporaries count): the strike
// controller of configs/vision_strike.yaml with its impact constraint active (impact_model.h:
// "no allocation without supports"; qp_controller.h: no allocation per cycle), and the
// momentum observer (momentum_observer.h), the hitting law's inertia shaping and null-space
// projector (hitting.h), the impact identifier's per-sample update (impact_identifier.h), and
// the relative_pose and manipulability kinds' update(), and the simultaneous impact model's
// update() (simultaneous_impact.h), both impulse models, and a dual-Panda QP cycle with the
// kind simultaneous_impact live (kinds/simultaneous_impact_constraint.h).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>

#include "control_fixtures.h"
#include "jolt/control/group_impact_detector.h"
#include "jolt/control/hitting.h"
#include "jolt/control/impact_identifier.h"
#include "jolt/control/kinds/ee_velocity_task.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/control/kinds/manipulability_task.h"
#include "jolt/control/kinds/relative_pose_task.h"
#include "jolt/control/kinds/simultaneous_impact_constraint.h"
#include "jolt/control/momentum_observer.h"
#include "jolt/control/reference_spreading.h"
#include "jolt/control/simultaneous_impact.h"
#include "jolt/test_assets/counting_allocator.h"

namespace jolt::control {
namespace {

using namespace test_fixtures;  // NOLINT(build/namespaces): the shared fixtures

constexpr int kCountedCycles = 100;
constexpr double kPeriod = 1e-3;            // [s]
constexpr double kApproachSpeed = 0.3;      // [m/s] of the contact point towards the face
constexpr double kGapToTheFace = 0.02;      // [m], inside the contact's impact zone
constexpr double kFaceOffset = 0.06;        // [m], the face's -x offset in the box (kStrikeQp)
constexpr double kObserverGain = 50.0;      // [1/s]
constexpr double kObserverThreshold = 5.0;  // [Nm]

ImpactConstraint* impactConstraintOf(QpController& controller) {
  for (const auto& constraint : controller.constraints()) {
    if (auto* impact = dynamic_cast<ImpactConstraint*>(constraint.get())) return impact;
  }
  return nullptr;
}

// Joint velocities moving the contact point at `velocity` (least norm).
Eigen::VectorXd jointVelocityFor(const Eigen::VectorXd& q, const Eigen::Vector3d& velocity) {
  model::Data data(panda());
  model::update(panda(), data, q, Eigen::VectorXd::Zero(panda().nv()));
  model::Matrix6Xd J(6, panda().nv());
  model::frameJacobian(panda(), data, contactFrame(), J);
  return J.topRows<3>().completeOrthogonalDecomposition().solve(velocity);
}

// The strike: the contact point approaches the box's -x face 2 cm ahead, so the impact rows are
// live (in the zone, approaching) in every counted cycle.
TEST(ControlAllocation, TheStrikeControllerCycleWithTheImpactActiveDoesNotAllocate) {
  std::unique_ptr<QpController> controller = strikeController();
  ImpactConstraint* impact = impactConstraintOf(*controller);
  ASSERT_NE(impact, nullptr);
  const Eigen::VectorXd q0 = readyPosture();
  Eigen::VectorXd qd = jointVelocityFor(q0, Eigen::Vector3d(kApproachSpeed, 0.0, 0.0));
  Eigen::VectorXd q = q0;
  {
    model::Data data(panda());
    model::update(panda(), data, q, qd);
    const Eigen::Vector3d contact = model::framePose(panda(), data, contactFrame()).translation();
    const Eigen::Vector3d box = contact + Eigen::Vector3d(kGapToTheFace + kFaceOffset, 0.0, 0.0);
    ASSERT_TRUE(impact->setObjectPose("box", boxPose(Eigen::Matrix3d::Identity(), box)));
  }
  Eigen::VectorXd tau_previous = controller->compute(0.0, q, qd, Eigen::VectorXd()).tau;
  ASSERT_TRUE(impact->active()) << "the strike must be in the impact zone";
  int active_cycles = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 1; cycle <= kCountedCycles; ++cycle) {
    const ControlResult& result = controller->compute(cycle * kPeriod, q, qd, tau_previous);
    active_cycles += impact->active();
    tau_previous = result.tau;
    q += kPeriod * qd;  // keeps approaching: the impact rows stay live
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(active_cycles, kCountedCycles);
  EXPECT_TRUE(tau_previous.allFinite());
}

TEST(ControlAllocation, TheMomentumObserverUpdateDoesNotAllocate) {
  MomentumObserver observer(panda(), Eigen::VectorXd::Constant(panda().nv(), kObserverGain),
                            kObserverThreshold);
  Eigen::VectorXd q = movingQ();
  const Eigen::VectorXd qd = movingQd();
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(panda().nv(), 1.0);
  observer.update(q, qd, tau, kPeriod);  // the first sample initialises p(0)
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 0; cycle < kCountedCycles; ++cycle) {
    q += kPeriod * qd;
    observer.update(q, qd, tau, kPeriod);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(observer.residualNorm(), 0.0);  // tau is not the dynamics: the residual moved
}

// hitting.h: InertiaShaping allocates in its constructor only; nullSpaceProjector not at all.
TEST(ControlAllocation, TheInertiaShapingAndTheNullSpaceProjectorDoNotAllocate) {
  hitting::InertiaShaping shaping(panda(), contactFrame());
  model::Data data(panda());
  Eigen::VectorXd q = movingQ();
  const Eigen::VectorXd qd = movingQd();
  Eigen::VectorXd gradient(panda().nv()), workspace(panda().nv());
  Eigen::MatrixXd projector(panda().nv(), panda().nv());
  const Eigen::Matrix3d target = 2.0 * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d direction(1.0, 0.5, 0.0);
  model::update(panda(), data, q, qd);
  shaping.update(data);  // warm-up
  double objectives = 0.0;
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 0; cycle < kCountedCycles; ++cycle) {
    q += kPeriod * qd;
    model::update(panda(), data, q, qd);
    shaping.update(data);
    objectives += shaping.directionalInertiaGradient(direction, gradient);
    objectives += shaping.steinGradient(target, gradient);
    hitting::nullSpaceProjector(shaping.jacobian(), projector, workspace);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(std::isfinite(objectives));
  EXPECT_NEAR(projector.trace(), panda().nv() - 3, 1e-9);  // rank-3 J: a 4-dim null space
}

// impact_identifier.h: update() allocates nothing (the history ring is sized at construction).
TEST(ControlAllocation, TheImpactIdentifierUpdateDoesNotAllocate) {
  ImpactIdentifier identifier(panda(), Eigen::VectorXd::Constant(panda().nv(), kObserverGain));
  Eigen::VectorXd q = movingQ();
  const Eigen::VectorXd qd = movingQd();
  const Eigen::VectorXd residual = Eigen::VectorXd::Constant(panda().nv(), 0.1);
  identifier.update(0, q, qd, residual, kPeriod);  // the first sample
  int outcomes = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 1; cycle <= 2 * ImpactIdentifier::kHistory; ++cycle) {
    q += kPeriod * qd;
    outcomes += identifier.update(1000 * cycle, q, qd, residual, kPeriod) !=
                ImpactIdentifier::Outcome::kNone;
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(outcomes, 0);  // no phase followed: a quiet stream
  EXPECT_FALSE(identifier.following());
}

// reference_spreading.h: the mode machine and the spread references do not touch the heap.
TEST(ControlAllocation, ReferenceSpreadingDoesNotAllocate) {
  ReferenceSpreadingConfig config;
  config.nominal_impact_time_s = 1.0;
  ReferenceSpreading spreading(config);
  SpreadTrajectoryConfig trajectory_config;
  trajectory_config.impact_position.x() = 0.1;
  trajectory_config.ante_velocity.x() = 0.4;
  trajectory_config.end_time_s = 2.0;
  const SpreadTrajectory trajectory(trajectory_config, config.nominal_impact_time_s);
  double sum = 0.0;
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 0; cycle < 2000; ++cycle) {
    const double t = cycle * kPeriod;
    std::bitset<ReferenceSpreadingConfig::kMaxContacts> detected;
    detected[0] = t > 1.0;
    detected[1] = t > 1.02;
    sum += trajectory.sample(t, spreading.update(t, detected)).position.x();
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(spreading.command().mode, SpreadingMode::kPost);
  EXPECT_TRUE(std::isfinite(sum));
}

// group_impact_detector.h: update() does not touch the heap.
TEST(ControlAllocation, TheGroupImpactDetectorUpdateDoesNotAllocate) {
  GroupImpactDetector detector({{"a", {0, 1, 2}, 1.0}, {"b", {3, 4, 5, 6}, 1.0}}, 7);
  Eigen::VectorXd residual = Eigen::VectorXd::Zero(7);
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 0; cycle < 100; ++cycle) {
    residual[cycle % 7] = 0.02 * cycle;
    detector.update(cycle * kPeriod, residual);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(detector.detected()[0] && detector.detected()[1]);
}

// relative_pose_task.h and manipulability_task.h: update() does not touch the heap once built.
TEST(TaskKindsAllocation, UpdatesDoNotAllocate) {
  const model::Model model =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/mobile_yumi.urdf");
  model::Data data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(model.nv(), 0.3);
  const Eigen::VectorXd qd = Eigen::VectorXd::Constant(model.nv(), 0.2);
  model::forwardKinematics(model, data, q, qd);
  ControlContext context;
  context.model = &model;
  context.data = &data;
  RelativePoseTask relative("rel", model, model.frameId("yumi_contact_l"),
                            model.frameId("yumi_contact_r"));
  ManipulabilityTask position("m3", model, model.frameId("yumi_contact_r"), 3);
  ManipulabilityTask pose("m6", model, model.frameId("yumi_contact_r"), 6);
  for (Task* task :
       {static_cast<Task*>(&relative), static_cast<Task*>(&position), static_cast<Task*>(&pose)}) {
    task->update(context);  // the first update latches the relative reference
    g_allocations = 0;
    g_count_allocations = true;
    for (int k = 0; k < 100; ++k) task->update(context);
    g_count_allocations = false;
    EXPECT_EQ(g_allocations.load(), 0) << task->name();
  }
  // The counter sees Eigen's heap (a vacuous zero would pass the loop above).
  g_allocations = 0;
  g_count_allocations = true;
  const Eigen::MatrixXd copy = relative.jacobian();
  g_count_allocations = false;
  EXPECT_GT(g_allocations.load(), 0);
  EXPECT_EQ(copy.rows(), 6);
  EXPECT_GT(position.value(), ManipulabilityTask::kMinManipulability);  // not the singular path
  EXPECT_GT(pose.value(), ManipulabilityTask::kMinManipulability);
}

// Two contacts, the pad corner on a free box and link 5 on a fixed surface, both impulse models:
// update(), setObjectState() and pullingAt() after construction do not allocate.
TEST(ControlAllocation, TheSimultaneousImpactUpdateDoesNotAllocate) {
  std::vector<SimultaneousContact> contacts(2);
  contacts[0].name = "pad";
  contacts[0].frame = contactFrame();
  contacts[0].offset = Eigen::Vector3d(0.04, -0.04, 0.0);
  contacts[0].normal = -Eigen::Vector3d::UnitX();
  contacts[0].on_object = true;
  contacts[1].name = "link5";
  contacts[1].frame = panda().frameId("panda_link5");
  contacts[1].normal = Eigen::Vector3d::UnitZ();
  FreeObject box;
  box.mass = 2.0;
  box.inertia = cuboidInertia(box.mass, Eigen::Vector3d::Constant(0.3));
  box.pose.translation() = Eigen::Vector3d(0.7, 0.0, 0.4);
  const Eigen::VectorXd q0 = readyPosture();
  const Eigen::VectorXd qd = jointVelocityFor(q0, Eigen::Vector3d(kApproachSpeed, 0.0, 0.0));
  for (ImpulseModel impulse_model : {ImpulseModel::kFrictionless, ImpulseModel::kSticking}) {
    SimultaneousImpactModel impact(panda(), contacts, impulse_model, box);
    model::Data data(panda());
    Eigen::VectorXd q = q0;
    const Eigen::VectorXd qdd = Eigen::VectorXd::Constant(panda().nv(), 0.5);
    std::vector<bool> pulling(contacts.size());
    model::update(panda(), data, q, qd);
    impact.update(data, kPeriod);  // warm-up outside the window
    g_allocations = 0;
    g_count_allocations = true;
    for (int cycle = 0; cycle < kCountedCycles; ++cycle) {
      q += kPeriod * qd;
      model::update(panda(), data, q, qd);
      box.pose.translation().x() += 1e-5;
      impact.setObjectState(box.pose, box.twist);
      impact.update(data, kPeriod);
      impact.pullingAt(qdd, 1e-9, &pulling);
    }
    g_count_allocations = false;
    EXPECT_EQ(g_allocations.load(), 0) << (impulse_model == ImpulseModel::kSticking);
    EXPECT_TRUE(impact.maps().joint_velocity_after.offset.allFinite());
    EXPECT_GT(impact.maps().normal_impulse.offset[0], 0.0);  // the pad closes on the box
    EXPECT_FALSE(pulling[0]);                                // the pad pushes on the box
  }
}

// The dual Panda (build/assets/dual_panda.urdf) closing both pads on a free 2 kg box between
// them (1 cm gap, 0.3 m/s each): every QP cycle with the simultaneous_impact rows live.
TEST(ControlAllocation, TheSimultaneousImpactConstraintUpdateDoesNotAllocate) {
  static const model::Model dual =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/dual_panda.urdf");
  const model::RobotProfile profile =
      robotProfileFromConfig(config::loadString("robot: dual_panda\n"));
  const int nv = dual.nv();
  Eigen::VectorXd q(nv);
  q << readyPosture(), readyPosture();
  model::Data data(dual);
  model::update(dual, data, q, Eigen::VectorXd::Zero(nv));
  const int left = dual.frameId("left_panda_contact"), right = dual.frameId("right_panda_contact");
  const Eigen::Vector3d p_left = model::framePose(dual, data, left).translation();
  const Eigen::Vector3d p_right = model::framePose(dual, data, right).translation();
  const double half_width = 0.5 * (p_left.y() - p_right.y()) - kGapToTheFace;
  std::ostringstream yaml;
  yaml.precision(17);
  yaml << "tasks:\n"
          "  left_velocity: {type: ee_velocity, frame: left_panda_contact, damping: 50}\n"
          "  right_velocity: {type: ee_velocity, frame: right_panda_contact, damping: 50}\n"
          "  posture: {type: posture, weight: 1}\n"
          "constraints:\n"
          "  torque: {scale: 0.95}\n"
          "  grab:\n"
          "    type: simultaneous_impact\n"
          "    torque_resilience_fraction: 5\n"
          "    object: {name: box, mass: 2, size: [0.2, "
       << 2 * half_width
       << ", 0.2]}\n"
          "    contacts:\n"
          "      - {name: left_pad, frame: left_panda_contact, on_object: true, normal: [0, 1, 0],"
          " surface_point: [0, "
       << half_width
       << ", 0], restitution: 0.15, impact_duration: 0.007, max_impulsive_force: 2000}\n"
          "      - {name: right_pad, frame: right_panda_contact, on_object: true, normal: [0, -1,"
          " 0], surface_point: [0, "
       << -half_width << ", 0], restitution: 0.15, impact_duration: 0.007}\n";
  for (const char* impulse_model : {"sticking", "frictionless"}) {
    std::string text = yaml.str();
    text.replace(text.find("type: simultaneous_impact"), 25,
                 std::string("type: simultaneous_impact\n    impulse_model: ") + impulse_model);
    std::unique_ptr<QpController> controller = buildQpController(
        dual, config::loadString(text),
        JointHoldGains{Eigen::VectorXd::Zero(nv), Eigen::VectorXd::Constant(nv, 10.0)}, profile);
    auto* grab =
        controller->constraintAs<SimultaneousImpactConstraint>("simultaneous_impact[grab]");
    ASSERT_NE(grab, nullptr);
    controller->taskAs<EndEffectorVelocityTask>("left_velocity")
        ->setReference(Eigen::Vector3d(0, -kApproachSpeed, 0));
    controller->taskAs<EndEffectorVelocityTask>("right_velocity")
        ->setReference(Eigen::Vector3d(0, kApproachSpeed, 0));
    Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
    box.translation() = 0.5 * (p_left + p_right);
    ASSERT_TRUE(grab->setObjectPose("box", box));
    // Both pads closing at the approach speed (least norm over the two arms).
    model::Matrix6Xd J(6, nv);
    Eigen::MatrixXd stacked(6, nv);
    model::frameJacobian(dual, data, left, J);
    stacked.topRows<3>() = J.topRows<3>();
    model::frameJacobian(dual, data, right, J);
    stacked.bottomRows<3>() = J.topRows<3>();
    Eigen::VectorXd v(6);
    v << 0, -kApproachSpeed, 0, 0, kApproachSpeed, 0;
    const Eigen::VectorXd qd = stacked.completeOrthogonalDecomposition().solve(v);
    Eigen::VectorXd q_cycle = q;
    Eigen::VectorXd tau_previous = controller->compute(0.0, q_cycle, qd, Eigen::VectorXd()).tau;
    ASSERT_TRUE(grab->active()) << impulse_model;
    int active_cycles = 0, fallbacks = 0;
    g_allocations = 0;
    g_count_allocations = true;
    for (int cycle = 1; cycle <= kCountedCycles; ++cycle) {
      const ControlResult& result = controller->compute(cycle * kPeriod, q_cycle, qd, tau_previous);
      active_cycles += grab->active();
      fallbacks += result.fallback_active;
      tau_previous = result.tau;
      q_cycle += kPeriod * qd;  // keeps closing: the rows stay live
    }
    g_count_allocations = false;
    EXPECT_EQ(g_allocations.load(), 0) << impulse_model;
    EXPECT_EQ(active_cycles, kCountedCycles) << impulse_model;
    EXPECT_EQ(fallbacks, 0) << impulse_model;
    EXPECT_TRUE(tau_previous.allFinite());
  }
}

}  // namespace
}  // namespace jolt::control
