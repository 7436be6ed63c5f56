#include "grab_experiment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>

#include "jolt/config/yaml_archive.h"
#include "jolt/control/group_impact_detector.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/momentum_observer.h"
#include "jolt/control/simultaneous_impact.h"
#include "jolt/control/trajectory.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/inverse_kinematics.h"
#include "jolt/scene/scene_config.h"
#include "jolt/sim/scene_mjcf.h"
#include "jolt/sim/simulator.h"
#include "jolt/test_assets/sim_truth.h"

namespace jolt::grab_experiment {
namespace {

using control::PoseReference;
using control::SpreadingCommand;
using control::SpreadingPolicy;
using control::Vector6d;

constexpr const char* kBox = "box";
constexpr const char* kSides[2] = {"left", "right"};
constexpr const char* kPoseTasks[2] = {"left_pose", "right_pose"};
constexpr const char* kHands[2] = {"left_panda_hand", "right_panda_hand"};
constexpr const char* kGroups[2] = {"left_arm", "right_arm"};
constexpr double kMicro = 1e-6;
constexpr int kLinear = 3;            // the position rows of a pose task
constexpr double kGravity = 9.81;     // [m/s^2]
constexpr double kSupportRamp = 0.1;  // [s] the box's weight is taken over this long

using test_assets::objectPose;
using test_assets::objectPosition;
using test_assets::objectTwist;
using test_assets::toEigen;
using test_assets::toStd;

const sim::ObjectState& boxState(const sim::Simulator& sim) {
  return test_assets::objectState(sim, kBox, "grab experiment");
}

bool isPadBoxPair(const std::string& a, const std::string& b, int side) {
  return (a == kBox && b == kHands[side]) || (b == kBox && a == kHands[side]);
}

// Pad a's frame rotation: z (the pad normal) along the approach direction d, x down.
Eigen::Matrix3d padRotation(const Eigen::Vector3d& direction) {
  Eigen::Matrix3d r;
  r.col(2) = direction;
  r.col(0) = -Eigen::Vector3d::UnitZ();
  r.col(1) = r.col(2).cross(r.col(0));
  return r;
}

// The midpoint of the two pads' contact frames at q.
Eigen::Vector3d padMidpoint(const model::Model& m, const Eigen::VectorXd& q, const int frames[2]) {
  model::Data pads(m);
  model::forwardKinematics(m, pads, q);
  return 0.5 * (model::framePose(m, pads, frames[0]).translation() +
                model::framePose(m, pads, frames[1]).translation());
}

using Sample = Experiment::Sample;

}  // namespace

Experiment::Experiment(config::Node root)
    : root_(std::move(root)),
      robot_(control::scenarioRobotFromConfig(root_)),
      scene_(scene::sceneFromConfig(root_)) {
  config::load(root_["grab"], &config_);
  std::optional<std::string> mjcf = sim::mjcfFromConfig(root_);
  if (!mjcf) root_.fail("the grab experiment needs a `scene:` declaration");
  scene_xml_ = std::move(*mjcf);
}

// The impact map's prediction: the state before the first pad-box record vs after the last
// pad's first record (the impulsive phases, as test_impact_sim compares them). One prediction
// for both pads is what the model is for: the caller asks for it on the simultaneous runs (a
// late arm's impact comes tens of ms after the first, with the controller acting between).
void Experiment::predictImpact(const model::Model& m, const std::map<int64_t, Sample>& samples,
                               const std::vector<sim::ImpactRecord>& pad_records,
                               const int frames[2], const Eigen::Vector3d directions[2],
                               double box_mass, double dt, GrabResult* result) const {
  GrabResult& out = *result;
  const sim::ImpactRecord* first[2] = {nullptr, nullptr};
  for (const sim::ImpactRecord& record : pad_records) {
    for (int a = 0; a < 2; ++a) {
      if (isPadBoxPair(record.body1, record.body2, a) &&
          (!first[a] || record.utime_start < first[a]->utime_start)) {
        first[a] = &record;
      }
    }
  }
  if (!first[0] || !first[1]) return;
  {
    const int64_t start = std::min(first[0]->utime_start, first[1]->utime_start);
    const int64_t end = std::max(first[0]->utime_end, first[1]->utime_end);
    const auto before = samples.find(start - static_cast<int64_t>(std::lround(dt / kMicro)));
    const auto after = samples.find(end);
    out.impact_phase = kMicro * static_cast<double>(end - start);
    if (before != samples.end() && after != samples.end()) {
      std::vector<control::SimultaneousContact> contacts;
      for (int a = 0; a < 2; ++a) {
        control::SimultaneousContact contact;
        contact.name = kSides[a];
        contact.frame = frames[a];
        contact.normal = -directions[a];  // object -> robot
        contact.restitution = config_.restitution;
        contact.on_object = true;
        contacts.push_back(contact);
      }
      control::FreeObject object;
      object.mass = box_mass;
      object.inertia = control::cuboidInertia(
          object.mass, Eigen::Vector3d::Constant(2.0 * config_.box_half_width));
      object.pose = before->second.box_pose;
      object.twist = before->second.box_twist;
      model::Data impact_data(m);
      model::update(m, impact_data, before->second.q, before->second.qd);
      control::SimultaneousImpactModel model(m, contacts, control::ImpulseModel::kSticking, object);
      model.update(impact_data, 0.0);
      const control::SimultaneousImpactMaps& maps = model.maps();
      out.qd_after_error =
          (maps.joint_velocity_after.offset - after->second.qd).norm() / before->second.qd.norm();
      const Eigen::MatrixXd& contact_jacobian = model.contactJacobian();
      out.point_velocity_error =
          (contact_jacobian * (maps.joint_velocity_after.offset - after->second.qd)).norm() /
          (contact_jacobian * before->second.qd).norm();
      out.impulse_predicted = 0.0;
      for (int a = 0; a < 2; ++a) {
        out.impulse_predicted += contacts[a].normal.dot(maps.impulse.offset.segment<3>(3 * a));
      }
      out.impulse_measured = 0.0;
      for (int a = 0; a < 2; ++a) {
        out.impulse_measured += std::abs(first[a]->impulse_normal);
      }
    }
  }
}

GrabResult Experiment::run(SpreadingPolicy policy, double speed, double lateness,
                           double box_shift) const {
  GrabResult out;
  out.box_shift = box_shift;
  out.policy = policy;
  out.speed = speed;
  out.lateness = lateness;
  const control::ScenarioRobot& robot = robot_;
  const model::Model& m = *robot.model;
  const int nv = m.nv();

  // Where the pads meet the faces, their approach directions, the start posture.
  const GrabConfig& c = config_;
  const double approach_duration = 2.0 * c.approach_gap / speed;  // mean speed v / 2
  const double nominal = c.hold_s + approach_duration;
  out.nominal_impact_time = nominal;
  const double start_times[2] = {c.hold_s, c.hold_s + lateness};
  const double impact_times[2] = {nominal, nominal + lateness};
  std::vector<control::SpreadTrajectory> trajectories;
  Eigen::Vector3d directions[2];
  Eigen::VectorXd q0 = robot.profile.home_q ? *robot.profile.home_q : Eigen::VectorXd::Zero(nv);
  if (!c.ik_seed.empty()) {
    if (static_cast<int>(c.ik_seed.size()) != nv) {
      root_["grab"].fail("ik_seed: " + std::to_string(c.ik_seed.size()) + " values, expected " +
                         std::to_string(nv));
    }
    q0 = toEigen(c.ik_seed);
  }
  const Eigen::VectorXd q_preferred = q0;
  model::Data data(m);
  bool converged = true;
  for (int a = 0; a < 2; ++a) {
    const double sign = a == 0 ? 1.0 : -1.0;  // left pad on the +y face
    directions[a] = Eigen::Vector3d(0, -sign, 0);
    control::SpreadTrajectoryConfig t;
    t.impact_position =
        Eigen::Vector3d(c.box_position.x(), sign * c.box_half_width, c.contact_height);
    t.start_position = t.impact_position - c.approach_gap * directions[a];
    t.start_time_s = start_times[a];
    t.ante_velocity = speed * directions[a];
    t.post_velocity.setZero();
    t.end_time_s = impact_times[a] + c.squeeze_s;
    t.end_position = t.impact_position + c.squeeze_depth * directions[a];
    t.orientation = Eigen::Quaterniond(padRotation(directions[a]));
    trajectories.emplace_back(t, impact_times[a]);
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.translation() = t.start_position;
    target.linear() = padRotation(directions[a]);
    const model::InverseKinematicsResult ik = model::inverseKinematics(
        m, m.frameId(std::string(kSides[a]) + "_panda_contact"), target, q0, q_preferred);
    converged = converged && ik.converged;
    if (!ik.converged) {
      std::fprintf(stderr, "grab: %s start pose: IK error %.4f m / %.4f rad\n", kSides[a],
                   ik.position_error, ik.orientation_error);
    }
    // Only this arm's joints: the other arm's are in this frame's null space, where the IK's
    // posture pull would move them.
    for (int joint : robot.profile.jointGroup(m, kGroups[a])) q0[joint] = ik.q[joint];
  }
  out.start_ok = converged;
  if (!out.start_ok) return out;

  sim::SimOptions options;
  options.scene_xml = scene_xml_;
  options.scene_path = "scene of " + root_.source();
  options.timestep = root_["sim"].get<double>("timestep");
  options.initial_q = toStd(q0);
  options.qd_max = toStd(*robot.profile.velocity_limits);
  options.tau_max = toStd(*robot.profile.effort_limits);
  sim::ObjectPlacement placement;
  placement.object = kBox;
  placement.position = {c.box_position.x(), c.box_position.y() + box_shift, c.box_position.z()};
  options.object_placements.push_back(placement);
  sim::Simulator sim(options);
  const double dt = options.timestep;

  const config::Node& controller_section = root_["controller"];
  control::JointHoldGains gains{toEigen(controller_section["joint_hold"].getVector("stiffness")),
                                toEigen(controller_section["joint_hold"].getVector("damping"))};
  const std::optional<scene::Scene>& scene = scene_;
  auto controller = control::buildQpController(m, controller_section["qp"], gains, robot.profile,
                                               scene ? &*scene : nullptr);
  model::forwardKinematics(m, data, q0);
  for (const auto& task : controller->tasks()) task->hold(m, data, q0);
  control::EndEffectorPoseTask* pose_tasks[2];
  Vector6d stiffness[2], damping[2];
  const config::Node& tasks_section = controller_section["qp"]["tasks"];
  for (int a = 0; a < 2; ++a) {
    pose_tasks[a] = controller->taskAs<control::EndEffectorPoseTask>(kPoseTasks[a]);
    if (!pose_tasks[a])
      root_.fail(std::string("controller.qp.tasks.") + kPoseTasks[a] +
                 ": the grab needs this ee_pose task");
    const auto task_config = config::load<control::EndEffectorPoseTaskConfig>(
        tasks_section[kPoseTasks[a]], {}, {"type", "weight"});
    stiffness[a] = task_config.stiffness;
    damping[a] = task_config.dampingOrCritical();
  }

  // Per-arm impact detection on measured signals.
  std::vector<control::ImpactGroup> groups(2);
  for (int a = 0; a < 2; ++a) {
    groups[a].name = kGroups[a];
    groups[a].joints = robot.profile.jointGroup(m, kGroups[a]);
    groups[a].threshold = c.detection_threshold;
  }
  control::MomentumObserver observer(m, Eigen::VectorXd::Constant(nv, c.observer_gain),
                                     c.detection_threshold);
  control::GroupImpactDetector detector(groups, nv);
  control::ReferenceSpreadingConfig spreading_config = c.spreading;
  spreading_config.policy = control::kSpreadingPolicyNames[static_cast<int>(policy)];
  spreading_config.nominal_impact_time_s = nominal;
  spreading_config.num_contacts = 2;
  control::ReferenceSpreading spreading(spreading_config);

  const double lift_start = nominal + lateness + c.squeeze_s + c.settle_s;
  const double hold_start = lift_start + c.lift_s;
  const double end_time = hold_start + c.hold_lifted_s;
  const int frames[2] = {m.frameId("left_panda_contact"), m.frameId("right_panda_contact")};
  const double box_mass = c.box_mass ? *c.box_mass : scene->object(kBox)->mass;
  const double box_weight = box_mass * kGravity;

  Eigen::VectorXd tau_previous = Eigen::VectorXd::Zero(nv);
  std::map<int64_t, Sample> samples;
  std::vector<sim::ImpactRecord> pad_records;
  model::Data plant(m);
  model::Matrix6Xd frame_jacobian(6, nv);
  Eigen::MatrixXd jacobian(kLinear, nv);
  double velocity_square_sum[2] = {0, 0};
  int window_samples = 0;
  Eigen::Vector3d offset_at_hold = Eigen::Vector3d::Zero();
  Eigen::Isometry3d nominal_box_pose = Eigen::Isometry3d::Identity();
  nominal_box_pose.translation() = c.box_position;
  const Eigen::Vector3d box_start = c.box_position + Eigen::Vector3d(0, box_shift, 0);
  double time = 0.0, previous_state_time = NAN;
  for (int cycle = 0; time < end_time; ++cycle) {
    const sim::RobotState& state = sim.state();
    const Eigen::VectorXd q = toEigen(state.q), qd = toEigen(state.qd);
    const Eigen::VectorXd& residual =
        observer.update(q, qd, toEigen(state.tau_measured),
                        std::isnan(previous_state_time) ? 0.0 : time - previous_state_time);
    previous_state_time = time;
    const control::GroupImpactDetector::Detected& detected = detector.update(time, residual);
    const SpreadingCommand command = spreading.update(time, detected);

    // References: the spread ones, then the lift on top of the post reference, with the
    // squeeze (and from the lift on the box's weight) as a feed-forward force.
    const control::MinJerkProfile lift =
        control::minJerk(std::clamp(time - lift_start, 0.0, c.lift_s), c.lift_s);
    model::update(m, plant, q, qd);
    const Eigen::LLT<Eigen::MatrixXd> mass(plant.mass_matrix);
    const double support = std::clamp((time - lift_start) / kSupportRamp, 0.0, 1.0);
    for (int a = 0; a < 2; ++a) {
      PoseReference reference = trajectories[a].sample(time, command);
      if (command.use_post_reference) {
        if (time >= lift_start) {
          reference.position.z() += c.lift_height * lift.position;
          reference.velocity.z() += c.lift_height * lift.velocity;
          reference.acceleration.z() += c.lift_height * lift.acceleration;
        }
        // The squeeze builds up from the switch (a step would be an input peak of its own).
        const double squeeze =
            control::minJerk(std::clamp(time - spreading.postStartTime(), 0.0, c.squeeze_s),
                             c.squeeze_s)
                .position;
        const Eigen::Vector3d force = squeeze * c.squeeze_force * directions[a] +
                                      support * 0.5 * box_weight * Eigen::Vector3d::UnitZ();
        model::frameJacobian(m, plant, frames[a], frame_jacobian);
        jacobian = frame_jacobian.topRows(kLinear);
        reference.acceleration.head<kLinear>() +=
            jacobian * mass.solve(jacobian.transpose() * force);
      }
      pose_tasks[a]->setReference(reference);
      pose_tasks[a]->setGains(stiffness[a],
                              command.velocity_feedback ? damping[a] : Vector6d::Zero());
    }

    // The box as the controller knows it (its nominal place) for the rows that need it.
    for (const auto& constraint : controller->constraints()) {
      constraint->setObjectPose(kBox, nominal_box_pose);
    }
    const control::ControlResult& result = controller->compute(time, q, qd, tau_previous);
    if (result.fallback_active) ++out.qp_fallbacks;

    // Input peaks and tracking, in the window around the impacts.
    const double last_detected = std::max(detector.detectionTime(0), detector.detectionTime(1));
    const bool all_detected = detected[0] && detected[1];
    const double window_end = all_detected ? last_detected + c.report_window_s : INFINITY;
    if (time >= nominal - kPeakLead && time <= window_end) {
      out.peak_torque_step =
          std::max(out.peak_torque_step, (result.tau - tau_previous).cwiseAbs().maxCoeff());
      const Eigen::VectorXd qdd_free = mass.solve(result.tau - plant.bias);
      for (int a = 0; a < 2; ++a) {
        model::frameJacobian(m, plant, frames[a], frame_jacobian);
        jacobian = frame_jacobian.topRows(kLinear);
        const Eigen::Matrix3d inverse_inertia = jacobian * mass.solve(jacobian.transpose());
        const Eigen::Vector3d force = inverse_inertia.ldlt().solve(jacobian * qdd_free);
        out.peak_normal_force = std::max(out.peak_normal_force, std::abs(directions[a].dot(force)));
      }
    }
    if (all_detected && time > last_detected && time <= window_end) {
      for (int a = 0; a < 2; ++a) {
        model::frameJacobian(m, plant, frames[a], frame_jacobian);
        const Eigen::Vector3d velocity = frame_jacobian.topRows(kLinear) * qd;
        // Against the post-impact reference (what the pads should do after the impacts),
        // whichever reference the policy still tracks.
        const double error =
            (velocity - trajectories[a].post(time).velocity.head<kLinear>()).norm();
        velocity_square_sum[a] += error * error;
        out.velocity_peak = std::max(out.velocity_peak, error);
      }
      ++window_samples;
    }

    tau_previous = result.tau;
    test_assets::stepWithTorque(sim, result.tau);
    time += dt;

    const sim::ObjectState& box = boxState(sim);
    Sample sample;
    sample.q = toEigen(sim.state().q);
    sample.qd = toEigen(sim.state().qd);
    sample.box_pose = objectPose(box);
    sample.box_twist = objectTwist(box);
    samples.emplace(sim.utime(), std::move(sample));
    out.bounds.add(time, test_assets::boundFlags(sim.truth()));
    // SIM_TRUTH's impact records are those that ended in this step.
    for (const sim::ImpactRecord& record : sim.truth().impacts) {
      if (isPadBoxPair(record.body1, record.body2, 0) ||
          isPadBoxPair(record.body1, record.body2, 1)) {
        pad_records.push_back(record);
      }
    }
    for (const sim::ContactInfo& contact : sim.truth().contacts) {
      for (int a = 0; a < 2; ++a) {
        if (std::isnan(out.truth_contact[a]) && isPadBoxPair(contact.body1, contact.body2, a)) {
          out.truth_contact[a] = time;
        }
      }
    }
    if (std::abs(time - hold_start) < 0.5 * dt) {
      offset_at_hold = objectPosition(box) - padMidpoint(m, toEigen(sim.state().q), frames);
    }
  }
  for (int a = 0; a < 2; ++a) out.detected[a] = detector.detectionTime(a);
  out.interim_start = spreading.interimStartTime();
  out.post_start = spreading.postStartTime();
  out.missed_impact = spreading.missedImpact();
  if (window_samples > 0) {
    out.velocity_rms =
        std::sqrt(std::max(velocity_square_sum[0], velocity_square_sum[1]) / window_samples);
  }
  const sim::ObjectState& box = boxState(sim);
  out.box_lift = objectPosition(box).z() - box_start.z();
  out.slip = (objectPosition(box) - padMidpoint(m, toEigen(sim.state().q), frames) - offset_at_hold)
                 .norm();
  out.grasped = out.box_lift >= kLiftedFraction * c.lift_height && out.slip < kMaxSlip;
  out.bound_violations = sim.truth().total_bound_violations;

  if (lateness == 0.0) {
    predictImpact(m, samples, pad_records, frames, directions, box_mass, dt, &out);
  }
  return out;
}

void printReport(const std::vector<GrabResult>& results, std::ostream& out) {
  char line[512];
  out << "policy           v[m/s] late[ms] shift[mm] | det L/R [ms after T] | peak dtau[Nm] peak "
         "f_n[N] "
         "| v err RMS/peak [m/s] | lift[mm] slip[mm] grasp | bounds fb | qd+ / v+ err\n";
  for (const GrabResult& r : results) {
    if (!r.start_ok) {
      std::snprintf(line, sizeof(line), "%-16s %5.2f %6.0f %+5.0f | start posture not reachable\n",
                    control::kSpreadingPolicyNames[static_cast<int>(r.policy)], r.speed,
                    1e3 * r.lateness, 1e3 * r.box_shift);
      out << line;
      continue;
    }
    std::snprintf(
        line, sizeof(line),
        "%-16s %5.2f %6.0f %+5.0f | %6.1f %6.1f | %9.2f %11.1f | %7.3f %7.3f | %6.1f %6.1f "
        "%5s | %4lld %3d | %5.1f %5.1f %%\n",
        control::kSpreadingPolicyNames[static_cast<int>(r.policy)], r.speed, 1e3 * r.lateness,
        1e3 * r.box_shift, 1e3 * (r.detected[0] - r.nominal_impact_time),
        1e3 * (r.detected[1] - r.nominal_impact_time), r.peak_torque_step, r.peak_normal_force,
        r.velocity_rms, r.velocity_peak, 1e3 * r.box_lift, 1e3 * r.slip, r.grasped ? "yes" : "NO",
        static_cast<long long>(r.bound_violations), r.qp_fallbacks, 100.0 * r.qd_after_error,
        100.0 * r.point_velocity_error);
    out << line;
  }
}

void writeCsv(const std::vector<GrabResult>& results, const std::string& path) {
  std::ofstream csv(path);
  csv << "policy,speed_mps,lateness_s,box_shift_m,nominal_impact_s,detected_left_s,detected_right_"
         "s,"
         "contact_left_s,contact_right_s,interim_start_s,post_start_s,missed_impact,"
         "peak_torque_step_nm,peak_normal_force_n,velocity_rms_mps,velocity_peak_mps,"
         "box_lift_m,slip_m,grasped,bound_violations,qp_fallbacks,qd_after_error,"
         "point_velocity_error,"
         "impulse_predicted_ns,impulse_measured_ns\n";
  for (const GrabResult& r : results) {
    csv << control::kSpreadingPolicyNames[static_cast<int>(r.policy)] << ',' << r.speed << ','
        << r.lateness << ',' << r.box_shift << ',' << r.nominal_impact_time << ',' << r.detected[0]
        << ',' << r.detected[1] << ',' << r.truth_contact[0] << ',' << r.truth_contact[1] << ','
        << r.interim_start << ',' << r.post_start << ',' << r.missed_impact << ','
        << r.peak_torque_step << ',' << r.peak_normal_force << ',' << r.velocity_rms << ','
        << r.velocity_peak << ',' << r.box_lift << ',' << r.slip << ',' << r.grasped << ','
        << r.bound_violations << ',' << r.qp_fallbacks << ',' << r.qd_after_error << ','
        << r.point_velocity_error << ',' << r.impulse_predicted << ',' << r.impulse_measured
        << '\n';
  }
}

namespace {

std::string format(const char* pattern, double a, double b = 0.0, double c = 0.0) {
  char text[160];
  std::snprintf(text, sizeof(text), pattern, a, b, c);
  return text;
}

struct Condition {
  double speed, lateness, shift;
  bool operator==(const Condition& o) const {
    return speed == o.speed && lateness == o.lateness && shift == o.shift;
  }
};

logtool::Verdict verdict(std::string check, bool pass, std::string measured, std::string limit) {
  return {std::move(check), pass ? logtool::Outcome::kPass : logtool::Outcome::kFail,
          std::move(measured), std::move(limit)};
}

const GrabResult* find(const std::vector<GrabResult>& results, SpreadingPolicy policy,
                       const Condition& condition) {
  for (const GrabResult& r : results) {
    if (r.policy == policy && Condition{r.speed, r.lateness, r.box_shift} == condition) return &r;
  }
  return nullptr;
}

}  // namespace

std::vector<logtool::Verdict> judge(const std::vector<GrabResult>& results) {
  std::vector<logtool::Verdict> checks;
  std::vector<Condition> conditions;
  for (const GrabResult& r : results) {
    const Condition condition{r.speed, r.lateness, r.box_shift};
    if (std::find(conditions.begin(), conditions.end(), condition) == conditions.end()) {
      conditions.push_back(condition);
    }
  }
  for (const Condition& condition : conditions) {
    const GrabResult* none = find(results, SpreadingPolicy::kNone, condition);
    const GrabResult* no_interim = find(results, SpreadingPolicy::kNoInterim, condition);
    const GrabResult* window = find(results, SpreadingPolicy::kFeedbackWindow, condition);
    const GrabResult* interim = find(results, SpreadingPolicy::kInterim, condition);
    if (!none || !no_interim || !window || !interim) continue;
    std::string at = format(" %.1f m/s %2.0f ms", condition.speed, 1e3 * condition.lateness);
    if (condition.shift != 0.0) at += format(" %+.0f mm", 1e3 * condition.shift);
    const double full_feedback = std::min(none->peak_torque_step, no_interim->peak_torque_step);
    checks.push_back(verdict(
        "interim peak torque step" + at,
        interim->peak_torque_step <= kSpreadingPeakRatio * full_feedback,
        format("%.1f Nm", interim->peak_torque_step),
        format("<= %.1f x %.1f Nm (none, no_interim)", kSpreadingPeakRatio, full_feedback)));
    checks.push_back(
        verdict("interim peak vs window" + at,
                interim->peak_torque_step <= kWindowPeakTolerance * window->peak_torque_step,
                format("%.1f Nm", interim->peak_torque_step),
                format("<= %.1f x %.1f Nm (feedback_window)", kWindowPeakTolerance,
                       window->peak_torque_step)));
    checks.push_back(verdict("interim tracking" + at, interim->velocity_rms < window->velocity_rms,
                             format("%.3f m/s RMS", interim->velocity_rms),
                             format("< %.3f m/s (feedback_window)", window->velocity_rms)));
  }
  int grasped = 0, fallbacks = 0;
  for (const GrabResult& r : results) {
    grasped += r.grasped;
    fallbacks += r.qp_fallbacks;
  }
  const double runs = static_cast<double>(results.size());
  checks.push_back(verdict("grasps", grasped == static_cast<int>(results.size()),
                           format("%.0f of %.0f", grasped, runs), format("%.0f", runs)));
  checks.push_back(verdict("qp fallbacks", fallbacks == 0, format("%.0f", fallbacks), "0"));
  return checks;
}

bool printVerdicts(const std::vector<logtool::Verdict>& checks, std::ostream& out) {
  out << "seed 000 Fig. 8 (TU/e, two Franka arms, GRAB): without reference spreading and with it\n"
         "but no interim mode the desired force f_y peaks; removing the velocity feedback around\n"
         "the impact time lowers the peak but the velocity v_y vibrates; reference spreading with\n"
         "the interim mode is the only one with low peaks and no loss of tracking.\n"
         "TU/e (arXiv 2411.06319): 3.1 % mean post-impact velocity error, simulation vs robot;\n"
         "jolt's impact-map prediction vs MuJoCo is the qd+ / v+ column (simultaneous runs).\n";
  logtool::printVerdicts(out, checks);
  return std::all_of(checks.begin(), checks.end(), [](const logtool::Verdict& v) {
    return v.outcome == logtool::Outcome::kPass;
  });
}

}  // namespace jolt::grab_experiment
