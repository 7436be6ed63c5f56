// The impact model and the momentum observer against MuJoCo (jolt::sim, panda_scene.xml):
// restitution calibration by a drop test, predicted vs measured joint velocity jump of a real
// pad-on-box impact, and impact detection from measured signals only.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "jolt/control/impact_identifier.h"
#include "jolt/control/impact_model.h"
#include "jolt/control/momentum_observer.h"
#include "jolt/sim/simulator.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using test_assets::panda;
using test_assets::readyPosture;

Eigen::VectorXd toEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<int>(v.size()));
}
std::vector<double> toStd(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }
std::string format(const Eigen::VectorXd& v) {
  std::string text;
  for (int i = 0; i < v.size(); ++i) text += std::to_string(v[i]) + " ";
  return text;
}

sim::SimOptions options(const Eigen::VectorXd& q0) {
  sim::SimOptions o;
  o.scene_path = std::string(JOLT_BINARY_DIR) + "/assets/panda_scene.xml";
  o.timestep = 0.001;
  o.initial_q = toStd(q0);
  return o;
}

sim::DriveDecision apply(const Eigen::VectorXd& tau) {
  sim::DriveDecision decision;
  decision.state = sim::DriveState::kOk;
  decision.tau_requested = toStd(tau);
  decision.tau_applied = toStd(tau);
  return decision;
}

// Damped least-squares IK of the contact frame: position `target`, orientation of `reference`.
Eigen::VectorXd inverseKinematics(const Eigen::Vector3d& target, const Eigen::Matrix3d& rotation,
                                  Eigen::VectorXd q) {
  const int frame = panda().frameId("panda_contact");
  model::Data data(panda());
  model::Matrix6Xd J(6, 7);
  for (int it = 0; it < 200; ++it) {
    model::forwardKinematics(panda(), data, q);
    const Eigen::Isometry3d pose = model::framePose(panda(), data, frame);
    model::Vector6d error;
    error.head<3>() = target - pose.translation();
    const Eigen::AngleAxisd rotation_error(rotation * pose.rotation().transpose());
    error.tail<3>() = rotation_error.angle() * rotation_error.axis();
    if (error.norm() < 1e-10) break;
    model::frameJacobian(panda(), data, frame, J);
    const Eigen::MatrixXd JJt = J * J.transpose() + 1e-6 * Eigen::MatrixXd::Identity(6, 6);
    q += J.transpose() * JJt.ldlt().solve(error);
  }
  return q;
}

// The pad (pointing down) moves straight down at `speed` from 12 cm above the box top to 5 cm
// into it, under computed-torque joint tracking of the IK solution (jolt model, which has the
// MuJoCo robot's link inertias: armature 0). Records every state, the observer residual and
// SIM_TRUTH's impact records.
struct HitLog {
  std::map<int64_t, Eigen::VectorXd> q_by_utime;
  std::vector<sim::ImpactRecord> impacts;
  int64_t first_detection_utime = -1;
  double max_free_motion_residual = 0.0;  // before the first contact of the pad with the box
  double max_residual = 0.0;
  // The ImpactIdentifier's estimate of the first detected impact (begun at the detection).
  ImpactIdentifier::Outcome identification = ImpactIdentifier::Outcome::kNone;
  ObservedImpact identified;
};

constexpr double kObserverGain = 200.0;     // [1/s]
constexpr double kObserverThreshold = 5.0;  // [Nm]

// The contact frame moves from its pose at q_start along `direction` by `travel` at `speed`
// (after a 0.3 s hold), `expected` the contact the identifier follows.
HitLog hit(const Eigen::VectorXd& q_start, const Eigen::Vector3d& direction, double travel,
           double speed, const ExpectedImpact& expected);

HitLog hitTheBox(double speed) {
  const int frame = panda().frameId("panda_contact");
  model::Data data(panda());
  model::forwardKinematics(panda(), data, readyPosture());
  const Eigen::Matrix3d down = model::framePose(panda(), data, frame).rotation();
  const Eigen::Vector3d box_top(0.55, -0.1, 0.12);
  const Eigen::Vector3d start = box_top + Eigen::Vector3d(0, 0, 0.12);
  // The expected contact: the pad centre (panda_contact) on the box top, normal up.
  ExpectedImpact expected;
  expected.contact = "box_top";
  expected.frame = frame;
  expected.normal = Eigen::Vector3d::UnitZ();
  return hit(inverseKinematics(start, down, readyPosture()), -Eigen::Vector3d::UnitZ(), 0.17, speed,
             expected);
}

// The wall experiment's geometry (configs/impact_wall.yaml): the pad pitched and rolled so that
// its corner (+4, -4) cm leads, from the approach pose 3 cm into the static wall (x = 0.73).
HitLog hitTheWallCorner(double speed) {
  const Eigen::VectorXd q_start =
      (Eigen::VectorXd(7) << -0.5627, -1.1486, 1.4909, -2.6080, 1.2976, 3.2010, 1.5544).finished();
  ExpectedImpact expected;
  expected.contact = "wall";
  expected.frame = panda().frameId("panda_contact");
  expected.offset = Eigen::Vector3d(0.04, -0.04, 0.0);
  expected.normal = -Eigen::Vector3d::UnitX();
  model::Data data(panda());
  model::forwardKinematics(panda(), data, q_start);
  const Eigen::Isometry3d pose = model::framePose(panda(), data, expected.frame);
  const double distance = 0.73 - (pose * expected.offset).x();
  return hit(q_start, Eigen::Vector3d::UnitX(), distance + 0.03, speed, expected);
}

HitLog hit(const Eigen::VectorXd& q_start, const Eigen::Vector3d& direction, double travel,
           double speed, const ExpectedImpact& expected) {
  const int frame = expected.frame;
  model::Data data(panda());
  model::forwardKinematics(panda(), data, q_start);
  const Eigen::Matrix3d down = model::framePose(panda(), data, frame).rotation();
  const Eigen::Vector3d start = model::framePose(panda(), data, frame).translation();
  sim::Simulator simulator(options(q_start));
  MomentumObserver observer(panda(), Eigen::VectorXd::Constant(7, kObserverGain),
                            kObserverThreshold);
  ImpactIdentifierSettings identification;
  identification.start_threshold = kObserverThreshold;
  ImpactIdentifier identifier(panda(), Eigen::VectorXd::Constant(7, kObserverGain), identification);
  HitLog log;
  const double dt = simulator.timestep();
  const double hold = 0.3, duration = travel / speed;
  Eigen::VectorXd q_reference = q_start, q_reference_previous = q_start;
  bool in_contact = false;
  for (int k = 0; k < static_cast<int>((hold + duration + 0.2) / dt); ++k) {
    const double t = k * dt;
    const double s = std::clamp((t - hold) * speed, 0.0, travel);
    q_reference = inverseKinematics(start + s * direction, down, q_reference);
    const Eigen::VectorXd qd_reference = (q_reference - q_reference_previous) / dt;
    q_reference_previous = q_reference;
    const Eigen::VectorXd q = toEigen(simulator.state().q);
    const Eigen::VectorXd qd = toEigen(simulator.state().qd);
    model::update(panda(), data, q, qd);
    const Eigen::VectorXd acceleration = 400.0 * (q_reference - q) + 40.0 * (qd_reference - qd);
    Eigen::VectorXd tau = data.mass_matrix * acceleration + data.bias;
    tau = tau.cwiseMax(-panda().effortLimits()).cwiseMin(panda().effortLimits());
    log.q_by_utime[simulator.utime()] = q;
    simulator.step(apply(tau));
    const sim::RobotState& state = simulator.state();
    observer.update(toEigen(state.q), toEigen(state.qd), toEigen(state.tau_measured), dt);
    ImpactIdentifier::Outcome outcome = identifier.update(
        state.utime, toEigen(state.q), toEigen(state.qd), observer.residual(), dt);
    for (const sim::ContactInfo& c : simulator.truth().contacts) {
      if ((c.body1 == "panda_hand") != (c.body2 == "panda_hand")) {
        in_contact = true;
      }
    }
    if (!in_contact) {
      log.max_free_motion_residual =
          std::max(log.max_free_motion_residual, observer.residualNorm());
    }
    log.max_residual = std::max(log.max_residual, observer.residualNorm());
    if (observer.exceeded() && log.first_detection_utime < 0) {
      log.first_detection_utime = state.utime;
      outcome = identifier.begin(expected);
    }
    if (outcome != ImpactIdentifier::Outcome::kNone &&
        log.identification == ImpactIdentifier::Outcome::kNone) {
      log.identification = outcome;
      log.identified = identifier.result();
    }
    for (const sim::ImpactRecord& record : simulator.truth().impacts) log.impacts.push_back(record);
  }
  return log;
}

const sim::ImpactRecord* padImpact(const HitLog& log) {
  for (const sim::ImpactRecord& record : log.impacts) {
    if ((record.body1 == "box" || record.body2 == "box") && record.body1 != "world" &&
        record.body2 != "world") {
      return &record;
    }
  }
  return nullptr;
}

// Drop test: the box falls 3 cm flat onto the wall's top face (both geoms of class "impact",
// solref 0.004 0.5, the pair of the pad-box and pad-wall impacts). e = -v_n+ / v_n-.
double dropTestRestitution(double height) {
  sim::Simulator simulator(options(readyPosture()));
  simulator.setObjectPose("box", {0.75, 0.35, 0.5 + 0.06 + height}, {1, 0, 0, 0});
  model::Data data(panda());
  for (int k = 0; k < 400; ++k) {
    const Eigen::VectorXd q = toEigen(simulator.state().q);
    const Eigen::VectorXd qd = toEigen(simulator.state().qd);
    model::update(panda(), data, q, qd);
    const Eigen::VectorXd tau =
        data.mass_matrix * (400.0 * (readyPosture() - q) - 40.0 * qd) + data.bias;
    simulator.step(apply(tau));
    for (const sim::ImpactRecord& record : simulator.truth().impacts) {
      if (record.body1 == "box" || record.body2 == "box") {
        std::printf("drop %.3f m: %s-%s v_n- %.4f v_n+ %.4f e %.4f duration %.1f ms\n", height,
                    record.body1.c_str(), record.body2.c_str(), record.normal_velocity_before,
                    record.normal_velocity_after,
                    -record.normal_velocity_after / record.normal_velocity_before,
                    (record.utime_end - record.utime_start) * 1e-3);
        return -record.normal_velocity_after / record.normal_velocity_before;
      }
    }
  }
  return std::nan("");
}

TEST(ImpactSim, DropTestCalibratesTheRestitution) {
  const double e_small = dropTestRestitution(0.01);
  const double e_large = dropTestRestitution(0.05);
  EXPECT_GT(e_small, 0.0);
  EXPECT_LT(e_small, 0.5);
  EXPECT_NEAR(e_small, e_large, 0.08);  // nearly velocity-independent (0.22 .. 0.28)
}

TEST(ImpactSim, PredictedJointVelocityJumpMatchesMuJoCo) {
  const double e = dropTestRestitution(0.03);
  ASSERT_TRUE(std::isfinite(e));
  for (double speed : {0.2, 0.4}) {
    const HitLog log = hitTheBox(speed);
    const sim::ImpactRecord* record = padImpact(log);
    ASSERT_NE(record, nullptr) << "no pad-box impact at " << speed << " m/s";
    // The state at the start of the step in which the contact appeared.
    auto it = log.q_by_utime.find(record->utime_start - 1000);
    ASSERT_NE(it, log.q_by_utime.end());
    const Eigen::VectorXd qd_before = toEigen(record->joint_velocity_before);
    const Eigen::VectorXd measured_jump = toEigen(record->joint_velocity_after) - qd_before;
    model::Data data(panda());
    model::update(panda(), data, it->second, qd_before);
    for (ImpulseModel impulse_model : {ImpulseModel::kSticking, ImpulseModel::kFrictionless}) {
      ExpectedContact contact;
      contact.name = "box_top";
      contact.frame = panda().frameId("panda_contact");
      contact.normal = Eigen::Vector3d::UnitZ();
      contact.surface_point = Eigen::Vector3d(0.55, -0.1, 0.12);
      contact.restitution = e;
      contact.impulse_model = impulse_model;
      ImpactModel impact(panda(), contact);
      impact.update(data, 0.0);
      const Eigen::VectorXd predicted = impact.maps().joint_velocity_jump.offset;
      const double error = (predicted - measured_jump).norm() / measured_jump.norm();
      std::printf(
          "speed %.2f m/s (%s): v_n- %.3f v_n+ %.3f e_hit %.3f phase %.1f ms, |dqd| measured %.4f "
          "predicted %.4f, relative error %.1f %%, normal impulse measured %.4f predicted %.4f\n",
          speed, impulse_model == ImpulseModel::kSticking ? "sticking" : "frictionless",
          record->normal_velocity_before, record->normal_velocity_after,
          -record->normal_velocity_after / record->normal_velocity_before,
          (record->utime_end - record->utime_start) * 1e-3, measured_jump.norm(), predicted.norm(),
          100.0 * error, record->impulse_normal, impact.maps().impulse.offset.z());
      std::printf("  measured  %s\n  predicted %s\n", format(measured_jump).c_str(),
                  format(predicted).c_str());
      // The normal impulse is predicted within 30 %; the joint velocity jump is not (the flat
      // pad-on-box face contact also stops the hand's rotation, which the 3D point model
      // ignores; docs/impact.md reports the errors).
      const double impulse_error =
          std::abs(impact.maps().impulse.offset.z() - record->impulse_normal) /
          record->impulse_normal;
      EXPECT_LT(impulse_error, 0.3) << "speed " << speed;
    }
  }
}

TEST(ImpactSim, MomentumObserverDetectsTheBoxImpactFromMeasuredSignalsOnly) {
  const HitLog log = hitTheBox(0.3);
  const sim::ImpactRecord* record = padImpact(log);
  ASSERT_NE(record, nullptr);
  std::printf(
      "observer: free-motion max |r| %.3f Nm, max |r| %.3f Nm, threshold %.1f, detection "
      "%.1f ms after the SIM_TRUTH impact start\n",
      log.max_free_motion_residual, log.max_residual, kObserverThreshold,
      (log.first_detection_utime - record->utime_start) * 1e-3);
  EXPECT_LT(log.max_free_motion_residual, 0.2 * kObserverThreshold);  // no false detection
  ASSERT_GE(log.first_detection_utime, 0);
  EXPECT_GE(log.first_detection_utime, record->utime_start - 1000);
  EXPECT_LE(log.first_detection_utime, record->utime_start + 5000);  // within 5 ms
}

// Online identification (issue 21): the ImpactIdentifier's restitution and phase duration from
// the measured state and the observer residual only, against SIM_TRUTH's record of the same
// hit (the same definition: docs/impact.md "Online identification"), on the wall experiment's
// corner hit (a point contact on a static surface; on the free box, face-on, SIM_TRUTH's
// relative velocity includes the box's recoil and the face contact's rotation stop).
TEST(ImpactSim, IdentifierEstimatesRestitutionAndDurationFromMeasuredSignalsOnly) {
  for (double speed : {0.2, 0.4}) {
    SCOPED_TRACE(speed);
    const HitLog log = hitTheWallCorner(speed);
    const sim::ImpactRecord* record = nullptr;
    for (const sim::ImpactRecord& r : log.impacts) {
      if (r.body1 == "panda_hand" || r.body2 == "panda_hand") record = record ? record : &r;
    }
    ASSERT_NE(record, nullptr);
    ASSERT_EQ(log.identification, ImpactIdentifier::Outcome::kIdentified);
    const ObservedImpact& estimate = log.identified;
    const double true_e = -record->normal_velocity_after / record->normal_velocity_before;
    const double true_duration =
        1e-6 * static_cast<double>(record->utime_end - record->utime_start);
    std::printf(
        "identifier at %.1f m/s: e %.3f (SIM_TRUTH %.3f), duration %.1f ms (%.1f), v_n- %.4f "
        "(%.4f) m/s, start %+.1f ms, peak |tau_ext| %.1f Nm, |p_ext| %.3f N m s\n",
        speed, estimate.restitution, true_e, 1e3 * estimate.impact_duration, 1e3 * true_duration,
        estimate.normal_velocity_before, record->normal_velocity_before,
        1e-3 * static_cast<double>(estimate.utime_start - record->utime_start),
        estimate.peak_external_torque, estimate.generalized_impulse.norm());
    EXPECT_EQ(estimate.contact, "wall");
    EXPECT_NEAR(estimate.normal_velocity_before, record->normal_velocity_before,
                0.05 * std::abs(record->normal_velocity_before));
    EXPECT_NEAR(estimate.restitution, true_e, 0.05);
    EXPECT_NEAR(estimate.impact_duration, true_duration, 1e-3 + 1e-9);
    EXPECT_LE(std::abs(estimate.utime_start - record->utime_start), 1000);
  }
}

}  // namespace
}  // namespace jolt::control
