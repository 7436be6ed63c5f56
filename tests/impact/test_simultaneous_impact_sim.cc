// SimultaneousImpactModel against MuJoCo (issue 18): the dual Panda of
// build/assets/dual_panda_scene.xml closes both pads on the free 0.3 m, 2 kg box, lifted off the
// table with gravity off (the box floats at rest: its twist before the hit is zero and no table
// friction acts in the phase), at 0.2-0.6 m/s, simultaneously and with the right arm 5 and 10 ms
// late. Each pad leads with a corner (pitched 15 deg about its diagonal, as the wall experiment
// of docs/impact.md: a face-on pad also stops the hand's rotation, which a point contact does
// not model). Prediction: SimultaneousImpactModel::update(state before the first pad-box
// SIM_TRUTH record, dt = 0) vs the state at the end of the last of the two pads' first records.
// Two drive modes: torques held through the phase (the impact model alone) and computed-torque
// tracking through it (what a controller sees). docs/impact.md "Simultaneous impacts" has the
// tables and the measured errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "jolt/control/group_impact_detector.h"
#include "jolt/control/momentum_observer.h"
#include "jolt/control/simultaneous_impact.h"
#include "jolt/sim/simulator.h"
#include "jolt/test_assets/panda.h"

namespace jolt::control {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr int kArmJoints = 7;
constexpr int kJoints = 2 * kArmJoints;
constexpr double kBoxMass = 2.0;         // [kg], configs/scenes/dual_panda_scene.yaml
constexpr double kBoxHalf = 0.15;        // [m]
constexpr double kBoxHeight = 0.35;      // [m] centre above the table (bottom 0.2 m up)
constexpr double kBoxX = 0.35;           // [m] in front of the bases' line
constexpr double kPadLeadAngle = -0.26;  // [rad] about the pad diagonal: corner (+4, -4) cm leads
constexpr double kTimestep = 0.001;      // [s]
constexpr double kHold = 0.2;            // [s] before the approach
constexpr double kKp = 400.0, kKd = 40.0;
constexpr double kPastContact = 0.03;             // [m] the reference ends this far inside the face
const Eigen::Vector3d kCorner(0.04, -0.04, 0.0);  // the leading pad corner, contact frame

const model::Model& dualPanda() {
  static const model::Model model = [] {
    model::Model m =
        model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/dual_panda.urdf");
    m.setGravity(Eigen::Vector3d::Zero());  // the test scene has gravity off
    return m;
  }();
  return model;
}

Eigen::VectorXd toEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<int>(v.size()));
}

std::string sceneWithoutGravity() {
  const std::string path = std::string(JOLT_BINARY_DIR) + "/assets/dual_panda_scene.xml";
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  std::string xml = text.str();
  const std::string gravity = "gravity=\"0 0 -9.81\"";
  const size_t at = xml.find(gravity);
  if (at == std::string::npos) throw std::runtime_error(path + ": no gravity attribute");
  xml.replace(at, gravity.size(), "gravity=\"0 0 0\"");
  return xml;
}

// One pad: its frame, its approach direction d (world, towards the box), where its corner meets
// the face, the contact frame orientation.
struct Pad {
  std::string side;
  int frame = -1;
  Eigen::Vector3d direction;
  Eigen::Vector3d touch;  // corner on the face [m]
  Eigen::Matrix3d rotation;
};

Pad makePad(const std::string& side, double sign, const Eigen::Vector3d& touch) {
  Pad pad;
  pad.side = side;
  pad.frame = dualPanda().frameId(side + "_panda_contact");
  pad.direction = Eigen::Vector3d(0, -sign, 0);
  pad.touch = touch;
  // Face-on: pad z along d, pad x down; then pitched about its diagonal so the corner leads.
  Eigen::Matrix3d face_on;
  face_on.col(2) = pad.direction;
  face_on.col(0) = -Eigen::Vector3d::UnitZ();
  face_on.col(1) = face_on.col(2).cross(face_on.col(0));
  pad.rotation =
      face_on * Eigen::AngleAxisd(kPadLeadAngle, Eigen::Vector3d(1, 1, 0).normalized()).matrix();
  return pad;
}

// The contact frame origin putting the corner at `corner`.
Eigen::Vector3d frameOrigin(const Pad& pad, const Eigen::Vector3d& corner) {
  return corner - pad.rotation * kCorner;
}

// Damped least-squares IK of both contact frames (12 rows, 14 joints).
Eigen::VectorXd inverseKinematics(const Pad pads[2], const Eigen::Vector3d origins[2],
                                  Eigen::VectorXd q, double* residual) {
  model::Data data(dualPanda());
  model::Matrix6Xd frame_j(6, kJoints);
  Eigen::MatrixXd J(12, kJoints);
  Eigen::VectorXd error(12);
  for (int it = 0; it < 100; ++it) {
    model::forwardKinematics(dualPanda(), data, q);
    for (int a = 0; a < 2; ++a) {
      const Eigen::Isometry3d pose = model::framePose(dualPanda(), data, pads[a].frame);
      error.segment<3>(6 * a) = origins[a] - pose.translation();
      const Eigen::AngleAxisd rotation_error(pads[a].rotation * pose.rotation().transpose());
      error.segment<3>(6 * a + 3) = rotation_error.angle() * rotation_error.axis();
      model::frameJacobian(dualPanda(), data, pads[a].frame, frame_j);
      J.middleRows(6 * a, 6) = frame_j;
    }
    if (error.norm() < 1e-10) break;
    const Eigen::MatrixXd JJt = J * J.transpose() + 1e-6 * Eigen::MatrixXd::Identity(12, 12);
    q += J.transpose() * JJt.ldlt().solve(error);
    for (int i = 0; i < kJoints; ++i) {
      const model::JointLimits& limits = dualPanda().joints()[i].limits;
      q[i] = std::clamp(q[i], limits.lower, limits.upper);
    }
  }
  if (residual) *residual = error.norm();
  return q;
}

struct Sample {
  Eigen::VectorXd q, qd;
  Eigen::VectorXd tau;  // the joint torque that acted over the step ending at this sample
  Eigen::Vector3d box_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond box_orientation = Eigen::Quaterniond::Identity();
  Vector6d box_twist = Vector6d::Zero();
};

struct GrabRun {
  std::map<int64_t, Sample> samples;  // by utime, after each step
  std::vector<sim::ImpactRecord> pad_impacts;
  double ik_residual = 0.0;
};

bool isPad(const std::string& body) {
  return body == "left_panda_hand" || body == "right_panda_hand";
}

// Both pads approach the box at `speed`; the right arm starts `right_delay` later.
// hold_in_contact: the torque stays at its last value before the first pad-box contact for
// kHeldPhase (longer than the phase), so the tracking law adds no impulse of its own.
constexpr double kHeldPhase = 0.015;  // [s]
GrabRun drive(double speed, double right_delay, const Pad pads[2], bool hold_in_contact = false) {
  const Eigen::VectorXd q_seed = [] {
    // Near the solutions: each arm turned towards the box (at the left arm's left, the right
    // arm's right), the elbow up, the hand horizontal.
    Eigen::VectorXd q(kJoints);
    q << 0.4, -0.6, 1.0, -2.8, -1.4, 1.8, 0.0, -0.4, -0.6, -1.0, -2.8, 1.4, 1.8, 1.5;
    return q;
  }();
  // Start far enough for the computed-torque transient of the ramp to settle.
  const double gap = 0.02 + 0.15 * speed;
  const double travel = gap + kPastContact;
  Eigen::Vector3d origins[2];
  for (int a = 0; a < 2; ++a) {
    origins[a] = frameOrigin(pads[a], pads[a].touch - gap * pads[a].direction);
  }
  GrabRun run;
  const Eigen::VectorXd q_start = inverseKinematics(pads, origins, q_seed, &run.ik_residual);

  sim::SimOptions options;
  options.scene_path = "dual_panda_scene.xml (gravity off)";
  options.scene_xml = sceneWithoutGravity();
  options.timestep = kTimestep;
  options.initial_q.assign(q_start.data(), q_start.data() + kJoints);
  for (const model::Joint& joint : dualPanda().joints()) options.joints.push_back(joint.name);
  options.object_placements.push_back({"box", {kBoxX, 0.0, kBoxHeight}, {1, 0, 0, 0}});
  options.drive_damping.assign(kJoints, 0.0);  // the model knows no drive losses
  options.drive_frictionloss.assign(kJoints, 0.0);
  sim::Simulator simulator(options);

  model::Data data(dualPanda());
  Eigen::VectorXd q_reference = q_start, q_reference_previous = q_start;
  const double delays[2] = {0.0, right_delay};
  double first_contact = -1.0;
  Eigen::VectorXd held_tau = Eigen::VectorXd::Zero(kJoints);
  const int steps = static_cast<int>((kHold + right_delay + travel / speed + 0.05) / kTimestep);
  for (int k = 0; k < steps; ++k) {
    const double t = k * kTimestep;
    Eigen::Vector3d targets[2];
    for (int a = 0; a < 2; ++a) {
      const double s = std::clamp((t - kHold - delays[a]) * speed, 0.0, travel);
      targets[a] = frameOrigin(pads[a], pads[a].touch + (s - gap) * pads[a].direction);
    }
    q_reference = inverseKinematics(pads, targets, q_reference, nullptr);
    const Eigen::VectorXd qd_reference = (q_reference - q_reference_previous) / kTimestep;
    q_reference_previous = q_reference;
    const Eigen::VectorXd q = toEigen(simulator.state().q);
    const Eigen::VectorXd qd = toEigen(simulator.state().qd);
    model::update(dualPanda(), data, q, qd);
    Eigen::VectorXd tau =
        data.mass_matrix * (kKp * (q_reference - q) + kKd * (qd_reference - qd)) + data.bias;
    const Eigen::VectorXd limit = dualPanda().effortLimits();
    tau = tau.cwiseMax(-limit).cwiseMin(limit);
    if (hold_in_contact && first_contact >= 0 && t < first_contact + kHeldPhase) {
      tau = held_tau;
    }
    held_tau = tau;
    sim::DriveDecision decision;
    decision.state = sim::DriveState::kOk;
    decision.tau_requested.assign(tau.data(), tau.data() + kJoints);
    decision.tau_applied = decision.tau_requested;
    simulator.step(decision);
    for (const sim::ContactInfo& contact : simulator.truth().contacts) {
      const bool box = contact.body1 == "box" || contact.body2 == "box";
      if (box && first_contact < 0 && (isPad(contact.body1) || isPad(contact.body2))) {
        first_contact = t;
      }
    }
    Sample sample;
    sample.tau = tau;
    sample.q = toEigen(simulator.state().q);
    sample.qd = toEigen(simulator.state().qd);
    for (const sim::ObjectState& object : simulator.truth().objects) {
      if (object.name != "box") continue;
      sample.box_position =
          Eigen::Vector3d(object.position[0], object.position[1], object.position[2]);
      sample.box_orientation = Eigen::Quaterniond(object.orientation[0], object.orientation[1],
                                                  object.orientation[2], object.orientation[3]);
      sample.box_twist << object.linear_velocity[0], object.linear_velocity[1],
          object.linear_velocity[2], object.angular_velocity[0], object.angular_velocity[1],
          object.angular_velocity[2];
    }
    run.samples[simulator.utime()] = sample;
    for (const sim::ImpactRecord& record : simulator.truth().impacts) {
      const bool box = record.body1 == "box" || record.body2 == "box";
      if (box && (isPad(record.body1) || isPad(record.body2))) run.pad_impacts.push_back(record);
    }
  }
  return run;
}

struct Comparison {
  double speed = 0, delay = 0;
  double v_left = 0, v_right = 0;  // normal approach speeds before [m/s]
  double e_left = 0, e_right = 0;  // SIM_TRUTH restitution per record
  double phase_ms = 0;             // first start to last end
  double start_gap_ms = 0;         // right record start - left record start
  double qd_after_error = 0;       // ||qd+ pred - meas|| / ||qd+ meas||
  double qd_after_error_pre = 0;   // ||qd+ pred - meas|| / ||qd- meas|| (of the speed before)
  double jump_error = 0;           // ||dqd pred - meas|| / ||dqd meas||
  // The two contact points' velocity after: ||J (qd+ pred - qd+ meas)|| / ||J qd-|| (the
  // task-space error, J the stacked 6 x 14 point Jacobian before the impact).
  double point_velocity_error = 0;
  double box_linear_error = 0;   // ||v_c+ pred - meas|| / ||v_c+ meas||
  double box_angular_error = 0;  // ||w+ pred - meas|| / max(||w+ meas||, ...)
  Eigen::Vector3d box_v_pred, box_v_meas, box_w_pred, box_w_meas;
  // Each contact predicted alone (its own K = 1 model against the free box, the two jumps
  // summed): what the per-contact ImpactModel rows of today see, no coupling.
  double independent_qd_after_error = 0, independent_box_linear_error = 0;
  double tangential_ratio = 0;  // largest predicted |I_t| / I_n of the two contacts
  bool pulling = false;
  int records = 0;
};

Comparison compare(double speed, double delay, double restitution, ImpulseModel impulse_model,
                   const Pad pads[2], const GrabRun& run) {
  Comparison c;
  c.speed = speed;
  c.delay = delay;
  c.records = static_cast<int>(run.pad_impacts.size());
  if (c.records == 0) return c;
  // The first pad-box record of each pad is its impulsive phase (later records are the squeeze
  // that follows, or a second touch).
  const sim::ImpactRecord* by_side[2] = {nullptr, nullptr};
  for (const sim::ImpactRecord& record : run.pad_impacts) {
    const bool left = record.body1 == "left_panda_hand" || record.body2 == "left_panda_hand";
    const sim::ImpactRecord*& slot = by_side[left ? 0 : 1];
    if (!slot || record.utime_start < slot->utime_start) slot = &record;
  }
  int64_t start = INT64_MAX, end = 0;
  for (const sim::ImpactRecord* record : by_side) {
    if (!record) continue;
    start = std::min(start, record->utime_start);
    end = std::max(end, record->utime_end);
  }
  if (by_side[0])
    c.e_left = -by_side[0]->normal_velocity_after / by_side[0]->normal_velocity_before;
  if (by_side[1])
    c.e_right = -by_side[1]->normal_velocity_after / by_side[1]->normal_velocity_before;
  if (by_side[0] && by_side[1]) {
    c.start_gap_ms = 1e-3 * static_cast<double>(by_side[1]->utime_start - by_side[0]->utime_start);
  }
  c.phase_ms = 1e-3 * static_cast<double>(end - start);
  const Sample& before = run.samples.at(start - 1000);
  const Sample& after = run.samples.at(end);

  std::vector<SimultaneousContact> contacts;
  for (int a = 0; a < 2; ++a) {
    SimultaneousContact contact;
    contact.name = pads[a].side;
    contact.frame = pads[a].frame;
    contact.offset = kCorner;
    contact.normal = -pads[a].direction;  // object -> robot
    contact.restitution = restitution;
    contact.on_object = true;
    contacts.push_back(contact);
  }
  FreeObject box;
  box.mass = kBoxMass;
  box.inertia = cuboidInertia(kBoxMass, Eigen::Vector3d::Constant(2 * kBoxHalf));
  box.pose = Eigen::Isometry3d::Identity();
  box.pose.linear() = before.box_orientation.normalized().toRotationMatrix();
  box.pose.translation() = before.box_position;
  box.twist = before.box_twist;
  model::Data data(dualPanda());
  model::update(dualPanda(), data, before.q, before.qd);
  SimultaneousImpactModel impact(dualPanda(), contacts, impulse_model, box);
  impact.update(data, 0.0);
  const SimultaneousImpactMaps& maps = impact.maps();
  c.v_left = -maps.normal_velocity_before.offset[0];
  c.v_right = -maps.normal_velocity_before.offset[1];
  c.pulling = impact.status()[0].pulling || impact.status()[1].pulling;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector3d impulse = maps.impulse.offset.segment<3>(3 * k);
    const double normal = contacts[k].normal.dot(impulse);
    c.tangential_ratio = std::max(
        c.tangential_ratio, (impulse - normal * contacts[k].normal).norm() / std::abs(normal));
  }
  const Eigen::VectorXd qd_pred = maps.joint_velocity_after.offset;
  c.qd_after_error = (qd_pred - after.qd).norm() / after.qd.norm();
  c.qd_after_error_pre = (qd_pred - after.qd).norm() / before.qd.norm();
  const Eigen::MatrixXd& J = impact.contactJacobian();
  c.point_velocity_error = (J * (qd_pred - after.qd)).norm() / (J * before.qd).norm();
  c.jump_error = (maps.joint_velocity_jump.offset - (after.qd - before.qd)).norm() /
                 (after.qd - before.qd).norm();
  c.box_v_pred = maps.object_twist_after.offset.head<3>();
  c.box_w_pred = maps.object_twist_after.offset.tail<3>();
  c.box_v_meas = after.box_twist.head<3>();
  c.box_w_meas = after.box_twist.tail<3>();
  c.box_linear_error = (c.box_v_pred - c.box_v_meas).norm() / c.box_v_meas.norm();
  c.box_angular_error = (c.box_w_pred - c.box_w_meas).norm() / c.box_w_meas.norm();
  Eigen::VectorXd qd_independent = before.qd;
  Vector6d twist_independent = before.box_twist;
  for (const SimultaneousContact& contact : contacts) {
    SimultaneousImpactModel alone(dualPanda(), {contact}, impulse_model, box);
    alone.update(data, 0.0);
    qd_independent += alone.maps().joint_velocity_jump.offset;
    twist_independent += alone.maps().object_twist_jump.offset;
  }
  c.independent_qd_after_error = (qd_independent - after.qd).norm() / after.qd.norm();
  c.independent_box_linear_error =
      (twist_independent.head<3>() - c.box_v_meas).norm() / c.box_v_meas.norm();
  return c;
}

std::string vec(const Eigen::Vector3d& v) {
  char text[64];
  std::snprintf(text, sizeof(text), "%+.3f %+.3f %+.3f", v.x(), v.y(), v.z());
  return text;
}

const Pad* grabPads() {
  // The corners meet the faces off the box's centre (x and z offsets): the box also turns.
  static const Pad pads[2] = {
      makePad("left", 1.0, Eigen::Vector3d(kBoxX + 0.03, kBoxHalf, kBoxHeight + 0.02)),
      makePad("right", -1.0, Eigen::Vector3d(kBoxX - 0.02, -kBoxHalf, kBoxHeight - 0.01))};
  return pads;
}

// Calibration: the restitution minimising the joint velocity jump error of the simultaneous
// 0.4 m/s hit (sticking), as docs/impact.md calibrates its e on one reference hit; every other
// run is predicted with it. Grid of kRestitutionStep.
constexpr double kCalibrationSpeed = 0.4;  // [m/s]
constexpr double kRestitutionStep = 0.025;
constexpr double kMaxRestitution = 0.5;

double calibrateRestitution(const GrabRun& run) {
  double best = 0.0, best_error = INFINITY;
  std::printf("calibration (%.1f m/s, simultaneous, sticking): e -> joint velocity jump error\n",
              kCalibrationSpeed);
  for (double e = 0.0; e <= kMaxRestitution + 1e-9; e += kRestitutionStep) {
    const Comparison c =
        compare(kCalibrationSpeed, 0.0, e, ImpulseModel::kSticking, grabPads(), run);
    std::printf("  e %.3f: dqd err %5.1f %%, qd+ err %5.1f %%\n", e, 100 * c.jump_error,
                100 * c.qd_after_error);
    if (c.jump_error < best_error) {
      best_error = c.jump_error;
      best = e;
    }
  }
  return best;
}

// Bounds on the sticking model's errors, about 2x the largest measured (docs/impact.md
// "Simultaneous impacts"), for the simultaneous runs and the late ones (record starts 3-6 ms
// apart: the phases overlap).
struct ErrorBounds {
  double qd_after = 0, jump = 0, box_linear = 0, box_angular = 0, point = 0;
};
struct ModeBounds {
  ErrorBounds simultaneous, late;
};

// The restitution of the impact model alone: calibrated once on the held-torque hit.
double heldCalibration() {
  static const double e = [] {
    const GrabRun reference = drive(kCalibrationSpeed, 0.0, grabPads(), true);
    EXPECT_LT(reference.ik_residual, 1e-6) << "the start pose is not reachable";
    return calibrateRestitution(reference);
  }();
  return e;
}

// Every speed and delay: prints the table, asserts the bounds and that the frictionless and the
// per-contact (uncoupled) predictions are clearly worse.
void compareAll(bool hold, const ModeBounds& bounds) {
  const Pad* pads = grabPads();
  const double e = heldCalibration();
  EXPECT_GT(e, 0.0);
  EXPECT_LT(e, kMaxRestitution);
  std::printf(
      "Simultaneous impact, two pads on the free 2 kg box (MuJoCo 2.2, dt 1 ms), %s; sticking "
      "model, e %.3f;\nerrors relative: qd+ (of ||qd+||, of ||qd-||), dqd, box v_c+, w+, contact "
      "points v_p+ (of ||v_p-||); frictionless and uncoupled (each pad alone) beside\n"
      " v_ref delay | gap ph_ms | v_n L  v_n R | e_L   e_R   | qd+/qd+ qd+/qd-  dqd  | box v  "
      "box w | |It|/In | frict qd+ box v | alone qd+ box v | v_p+\n",
      hold ? "drive torques held through the phase" : "computed-torque tracking through the phase",
      e);
  double sum_pre = 0.0, sum_point = 0.0;
  int runs = 0;
  for (double speed : {0.2, 0.4, 0.6}) {
    for (double delay : {0.0, 0.005, 0.010}) {
      SCOPED_TRACE(testing::Message() << speed << " m/s, right arm " << 1e3 * delay << " ms late");
      const GrabRun run = drive(speed, delay, pads, hold);
      ASSERT_LT(run.ik_residual, 1e-6);
      const Comparison c = compare(speed, delay, e, ImpulseModel::kSticking, pads, run);
      const Comparison f = compare(speed, delay, e, ImpulseModel::kFrictionless, pads, run);
      ASSERT_GE(c.records, 2) << "both pads must hit the box";
      std::printf(
          "  %.1f  %4.0f  | %3.0f %5.0f | %.3f  %.3f | %.3f %.3f | %5.1f%%  %5.1f%% %5.1f%% | "
          "%5.1f%% %5.1f%% |  %.2f  | %5.1f%% %5.1f%% | %5.1f%% %5.1f%% | %4.1f%%\n",
          speed, 1e3 * delay, c.start_gap_ms, c.phase_ms, c.v_left, c.v_right, c.e_left, c.e_right,
          100 * c.qd_after_error, 100 * c.qd_after_error_pre, 100 * c.jump_error,
          100 * c.box_linear_error, 100 * c.box_angular_error, c.tangential_ratio,
          100 * f.qd_after_error, 100 * f.box_linear_error, 100 * c.independent_qd_after_error,
          100 * c.independent_box_linear_error, 100 * c.point_velocity_error);
      std::printf("      box v_c+ pred %s meas %s | w+ pred %s meas %s\n",
                  vec(c.box_v_pred).c_str(), vec(c.box_v_meas).c_str(), vec(c.box_w_pred).c_str(),
                  vec(c.box_w_meas).c_str());
      const ErrorBounds& b = delay < 1e-3 ? bounds.simultaneous : bounds.late;
      EXPECT_FALSE(c.pulling) << "both pads push: the active set holds";
      EXPECT_LT(c.qd_after_error, b.qd_after);
      EXPECT_LT(c.jump_error, b.jump);
      EXPECT_LT(c.box_linear_error, b.box_linear);
      EXPECT_LT(c.box_angular_error, b.box_angular);
      EXPECT_LT(c.point_velocity_error, b.point);
      // The tilted corners carry tangential impulse: a frictionless model misses it.
      EXPECT_GT(f.qd_after_error, 2.0 * c.qd_after_error);
      // The coupling matters: each pad alone against the box misses the other's push.
      EXPECT_GT(c.independent_qd_after_error, 2.0 * c.qd_after_error);
      EXPECT_GT(c.independent_box_linear_error, 2.0 * c.box_linear_error);
      if (delay < 1e-3) {
        sum_pre += c.qd_after_error_pre;
        sum_point += c.point_velocity_error;
        ++runs;
      }
    }
  }
  std::printf(
      "mean post-impact velocity error (simultaneous runs), of the pre-impact velocity: joints "
      "%.1f %%, contact points %.1f %% (TU/e sim vs real, arXiv 2411.06319: 3.1 %%)\n",
      100 * sum_pre / runs, 100 * sum_point / runs);
}

// The impact model alone: the drives hold their pre-contact torque through the phase (kHeldPhase
// from the first pad-box contact), so only the contact acts on the jump.
TEST(SimultaneousImpactSim, TwoPadsOnAFreeBoxWithHeldTorquesMatchMuJoCo) {
  // Measured at most: simultaneous qd+ 8.5, dqd 6.7, box v 5.5, w 7.4, v_p 11.0 %; late 10.1,
  // 8.0, 18.6, 8.4, 11.7 %.
  compareAll(true, {{0.17, 0.14, 0.11, 0.15, 0.22}, {0.20, 0.16, 0.37, 0.17, 0.24}});
}

// As a controller sees it: the computed-torque tracking law keeps pushing the pads along their
// references through the 6-7 ms phase, an impulse the one-step prediction does not contain.
TEST(SimultaneousImpactSim, TwoPadsOnAFreeBoxUnderTrackingAgainstMuJoCo) {
  // Measured at most: simultaneous qd+ 14.9, dqd 12.1, box v 10.8, w 10.3, v_p 12.5 %; late
  // 19.9, 16.2, 15.7, 11.1, 12.6 %.
  compareAll(false, {{0.30, 0.25, 0.22, 0.21, 0.25}, {0.40, 0.32, 0.32, 0.23, 0.26}});
}

// GroupImpactDetector (group_impact_detector.h) on the momentum observer's residual of these
// grabs, measured signals only (q, qd and the applied torque; gravity and drive losses are off in
// this scene, so the model is the simulator's): each arm is detected at its own pad's impact,
// within kDetectionLatency of SIM_TRUTH's record start, and the late arm's detection follows the
// first by its lateness. Before the first contact neither group fires.
constexpr double kObserverGain = 200.0;      // [1/s]
constexpr double kDetectionThreshold = 1.0;  // [Nm] on ||r_arm||
constexpr double kDetectionLatency = 0.003;  // [s]

TEST(GroupImpactDetectorSim, EachArmIsDetectedAtItsOwnPadImpact) {
  const Pad* pads = grabPads();
  std::vector<ImpactGroup> groups(2);
  for (int a = 0; a < 2; ++a) {
    groups[a].name = pads[a].side;
    groups[a].threshold = kDetectionThreshold;
    for (int j = 0; j < kArmJoints; ++j) groups[a].joints.push_back(a * kArmJoints + j);
  }
  std::printf(
      "speed delay | SIM_TRUTH start left right [ms] | detected left right [ms] | "
      "max ||r|| before contact [Nm]\n");
  for (double speed : {0.2, 0.4, 0.6}) {
    for (double delay : {0.0, 0.010, 0.030}) {
      const GrabRun run = drive(speed, delay, pads);
      double truth_start[2] = {NAN, NAN};
      for (const sim::ImpactRecord& record : run.pad_impacts) {
        const bool left = record.body1 == "left_panda_hand" || record.body2 == "left_panda_hand";
        double& start = truth_start[left ? 0 : 1];
        const double t = 1e-6 * static_cast<double>(record.utime_start);
        if (std::isnan(start) || t < start) start = t;
      }
      ASSERT_FALSE(std::isnan(truth_start[0]) || std::isnan(truth_start[1]))
          << speed << " " << delay;
      MomentumObserver observer(dualPanda(), Eigen::VectorXd::Constant(kJoints, kObserverGain),
                                kDetectionThreshold);
      GroupImpactDetector detector(groups, kJoints);
      double before_contact = 0.0, previous = NAN;
      for (const auto& [utime, sample] : run.samples) {
        const double t = 1e-6 * static_cast<double>(utime);
        const Eigen::VectorXd& residual = observer.update(
            sample.q, sample.qd, sample.tau, std::isnan(previous) ? 0.0 : t - previous);
        previous = t;
        detector.update(t, residual);
        if (t < std::min(truth_start[0], truth_start[1])) {
          before_contact = std::max(before_contact, residual.norm());
        }
      }
      std::printf("%.1f %2.0f | %7.1f %7.1f | %7.1f %7.1f | %.3f\n", speed, 1e3 * delay,
                  1e3 * truth_start[0], 1e3 * truth_start[1], 1e3 * detector.detectionTime(0),
                  1e3 * detector.detectionTime(1), before_contact);
      EXPECT_LT(before_contact, 0.5 * kDetectionThreshold) << speed << " " << delay;
      for (int a = 0; a < 2; ++a) {
        ASSERT_TRUE(detector.detected()[a]) << pads[a].side << " " << speed << " " << delay;
        EXPECT_GE(detector.detectionTime(a), truth_start[a] - 1e-9) << pads[a].side;
        EXPECT_LE(detector.detectionTime(a), truth_start[a] + kDetectionLatency) << pads[a].side;
      }
      EXPECT_NEAR(detector.detectionTime(1) - detector.detectionTime(0),
                  truth_start[1] - truth_start[0], kDetectionLatency)
          << speed << " " << delay;
    }
  }
}

}  // namespace
}  // namespace jolt::control
