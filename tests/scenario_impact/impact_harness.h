// The impact experiment's lock-step harness (docs/impact.md "Experiment"), shared by
// test_scenario_impact (the three-controller table) and test_impact_sweep (the model-mismatch
// sweep, issue 21): one run = the real simulator library + its command gate + the real
// ControllerNode on a scenario config, judged on SIM_TRUTH only.
#pragma once

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "controller_node.h"
#include "jolt/control/impact_model.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/lcmio/bus.h"
#include "jolt/test_assets/experiment.h"
#include "sim_node.h"

namespace jolt::impact_scenario {

inline const std::string kConfigDir = std::string(JOLT_SOURCE_DIR) + "/configs/";
// tools/experiment's run folder, else build/scenario_impact (test_assets/experiment.h).
inline const std::string kOutputDir = test_assets::experimentOutputDir("scenario_impact");
constexpr double kPostImpactWindow = 0.15;  // [s] after the impact start: "post-impact" peaks

// (r) is (a) with the robust rows of robustSection() (issue 21).
enum class Kind { kImpactAware, kNoImpactConstraints, kConservative, kRobust };

inline const char* label(Kind kind) {
  switch (kind) {
    case Kind::kRobust:
      return "r:robust-rows";
    case Kind::kImpactAware:
      return "a:impact-aware";
    case Kind::kNoImpactConstraints:
      return "b:no-impact-rows";
    case Kind::kConservative:
      return "c:conservative";
  }
  return "";
}
inline const char* shortLabel(Kind kind) {
  switch (kind) {
    case Kind::kImpactAware:
      return "a";
    case Kind::kNoImpactConstraints:
      return "b";
    case Kind::kConservative:
      return "c";
    case Kind::kRobust:
      return "r";
  }
  return "";
}

// The uncertainty set of (r) on the wall (docs/impact.md "Robust rows"): around the calibrated
// e ~ 0.2 and delta_t ~ 7 ms (measured phases 6-8 ms), the surface within 1 cm.
struct RobustSet {
  double e_min = 0.1, e_max = 0.3;
  double dt_min = 0.005, dt_max = 0.009;  // [s]
  double surface_tolerance = 0.01;        // [m]
  double normal_cone_deg = 0.0;
};

inline YAML::Node robustSection(const RobustSet& set) {
  YAML::Node robust;
  robust["restitution"].push_back(set.e_min);
  robust["restitution"].push_back(set.e_max);
  robust["impact_duration"].push_back(set.dt_min);
  robust["impact_duration"].push_back(set.dt_max);
  robust["surface_tolerance"] = set.surface_tolerance;
  robust["normal_cone_deg"] = set.normal_cone_deg;
  return robust;
}

// Changes the controller section of a run's config before the node is built (the believed
// impact model, the robust set, bounds); the simulator section stays as it is.
using Adjust = std::function<void(YAML::Node controller)>;

struct RunResult {
  bool hit = false, finished = false, failed = false;
  double contact_velocity = 0.0;  // -v_n before, SIM_TRUTH impact record [m/s]
  double jump_measured = 0.0, jump_predicted = 0.0, jump_error = 0.0;           // ||dqd||, relative
  double impulse_measured = 0.0, impulse_predicted = 0.0, impulse_error = 0.0;  // normal [N s]
  double peak_velocity_ratio = 0.0;  // max |qd_i| / qd_max_i after the impact
  double peak_torque_ratio = 0.0;    // max |tau_requested_i| / tau_max_i after the impact
  double peak_load_ratio = 0.0;      // max |tau_requested + tau_contact|_i / tau_res_i
  // The quantity the torque rows bound, from SIM_TRUTH's impulse: max_i |tau_requested + J^T
  // I_measured / delta_t|_i / tau_res_i at the impact (delta_t of the config).
  double average_load_ratio = 0.0;
  double free_motion_residual = 0.0;  // max ||r|| before the impact [Nm]
  double phase_ms = 0.0;              // SIM_TRUTH impulsive phase duration
  int64_t violations = 0;             // SIM_TRUTH samples with any bound flag
  // SIM_TRUTH's carried load of the robot impact (issue 21): max_i |carried_torque_average_i| /
  // tau_res_i (the phase average of tau_requested + J^T f) and the same for the peak sample;
  // carried_flags = joints flagged carried (the average over the resilience bound).
  double carried_load_ratio = 0.0, carried_peak_ratio = 0.0;
  double true_restitution = 0.0;  // -v_n after / v_n before of the impact record
  // n^T Lambda_t n of the contact point at the pre-impact state [kg] (the sticking impulse
  // n^T I = (1 + e) lambda_n |v_n|; lowered by the effective-mass posture, issue 21).
  double normal_inertia = 0.0;
  int64_t carried_flags = 0;
  int64_t velocity_flags = 0, torque_flags = 0, position_flags = 0;
  double task_time = 0.0;      // approach start -> retreat done [s]
  double approach_time = 0.0;  // approach start -> impact [s]
  double detection_delay_ms = std::nan("");
  int fallback_cycles = 0;
  std::string end_phase;
};

inline Eigen::VectorXd toEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

inline bool isRobotBody(const std::string& name) { return name.rfind("panda_", 0) == 0; }

// "impact_box" for ".../configs/impact_box.yaml".
inline std::string scenarioName(const std::string& config) {
  const size_t slash = config.find_last_of('/');
  const std::string file = config.substr(slash + 1);
  return file.substr(0, file.find('.'));
}

// The scenario geometry, read from the config: the approach start pose (first phase's pose
// target) and the expected contact (normal n, surface point).
struct Geometry {
  Eigen::Vector3d start;
  std::vector<double> start_pose;  // [x, y, z, qw, qx, qy, qz]
  Eigen::Vector3d normal, surface_point;
  Eigen::Vector3d start_contact_point;
};

inline Geometry geometryOf(const YAML::Node& controller) {
  Geometry g;
  g.start_pose = controller["sequence"][0]["tasks"]["ee_pose"]["target"].as<std::vector<double>>();
  g.start = Eigen::Vector3d(g.start_pose[0], g.start_pose[1], g.start_pose[2]);
  const YAML::Node contact = controller["qp"]["constraints"]["impact"]["contacts"][0];
  const auto n = contact["normal"].as<std::vector<double>>();
  const auto p = contact["surface_point"].as<std::vector<double>>();
  g.normal = Eigen::Vector3d(n[0], n[1], n[2]).normalized();
  g.surface_point = Eigen::Vector3d(p[0], p[1], p[2]);
  // The contact point (frame offset, e.g. the leading pad corner) at the start pose.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (contact["offset"]) {
    const auto o = contact["offset"].as<std::vector<double>>();
    offset = Eigen::Vector3d(o[0], o[1], o[2]);
  }
  const Eigen::Quaterniond rotation(g.start_pose[3], g.start_pose[4], g.start_pose[5],
                                    g.start_pose[6]);
  g.start_contact_point = g.start + rotation.normalized() * offset;
  return g;
}

inline std::string list(const std::vector<double>& values) {
  std::ostringstream text;
  text << "[";
  for (size_t i = 0; i < values.size(); ++i) text << (i ? ", " : "") << values[i];
  text << "]";
  return text.str();
}

// The conservative sequence (c): min-jerk to 1 cm before the surface with peak speed v_ref
// (peak = 1.875 x mean speed), then a 0.05 m/s creep until the impact is detected.
inline YAML::Node conservativeSequence(const YAML::Node& sequence, const Geometry& g,
                                       double v_ref) {
  const double distance = g.normal.dot(g.start_contact_point - g.surface_point) - 0.01;
  std::vector<double> near_pose = g.start_pose;
  for (int i = 0; i < 3; ++i) near_pose[i] -= distance * g.normal[i];
  const Eigen::Vector3d creep = -0.05 * g.normal;
  std::ostringstream text;
  text << "- name: approach_fast\n"
       << "  tasks:\n"
       << "    ee_pose: {target: " << list(near_pose)
       << ", weight: 1000, duration_s: " << 1.875 * distance / v_ref << "}\n"
       << "  until: {ee_position_error_below: 0.003, timeout_s: 5}\n"
       << "- name: creep\n"
       << "  tasks:\n"
       << "    ee_pose: {weight: 0}\n"
       << "    ee_hold: {target: " << list(g.start_pose) << ", weight: 1000}\n"
       << "    ee_velocity: {target: " << list({creep.x(), creep.y(), creep.z()})
       << ", weight: 100}\n"
       << "  until: {impact_detected: true, timeout_s: 3}\n"
       << "  on_timeout: fail\n";
  YAML::Node phases = YAML::Load(text.str());
  YAML::Node result;
  result.push_back(sequence[0]);  // pre_position
  for (const YAML::Node& phase : phases) result.push_back(phase);
  result.push_back(sequence[2]);  // retreat
  return result;
}

// `tag` names the CSV time series (<scenario>_<kind><tag>_<v_ref>.csv, written when not null).
inline RunResult run(const std::string& config, Kind kind, double v_ref, bool write_csv,
                     const Adjust& adjust = {}, const std::string& tag = "") {
  const config::Node root = config::loadFile(config);
  YAML::Node yaml = root.yaml();
  YAML::Node controller = yaml["controller"];
  const Geometry geometry = geometryOf(controller);
  if (kind == Kind::kConservative) {
    controller["sequence"] = conservativeSequence(controller["sequence"], geometry, v_ref);
  } else {
    YAML::Node target = controller["sequence"][1]["tasks"]["ee_velocity"]["target"];
    for (int i = 0; i < 3; ++i) target[i] = -v_ref * geometry.normal[i];
  }
  if (kind != Kind::kImpactAware && kind != Kind::kRobust) {
    controller["qp"]["constraints"]["impact"]["enabled"] = false;
  }
  if (kind == Kind::kRobust) {
    controller["qp"]["constraints"]["impact"]["contacts"][0]["robust"] = robustSection({});
  }
  if (adjust) adjust(controller);
  sim_node::SimNodeConfig sim_config = sim_node::parseConfig(root);
  sim::Simulator simulator(sim_config.sim);
  sim::CommandGate gate(simulator.limits(), sim::GatePolicy{});
  lcmio::Bus bus("memq://");
  controller::ControllerNode node(root, bus);
  control::QpController& qp = *node.qp();
  const control::ImpactConstraint* expected = nullptr;
  for (const auto& constraint : qp.constraints()) {
    if (!expected) expected = dynamic_cast<const control::ImpactConstraint*>(constraint.get());
  }
  const control::ExpectedContact contact = expected->impactModel().contact();
  const model::Model& model = node.model();
  const Eigen::VectorXd tau_resilience =
      model.effortLimits() * root["controller"]["qp"]["constraints"]["impact"].get<double>(
                                 "torque_resilience_fraction", 1.0);
  const std::vector<double>& qd_max = simulator.limits().qd_max;
  const std::vector<double>& tau_max = simulator.limits().tau_max;

  std::ofstream csv;
  if (write_csv) {
    char name[128];
    std::snprintf(name, sizeof(name), "/%s_%s%s_%.2f.csv", scenarioName(config).c_str(),
                  shortLabel(kind), tag.c_str(), v_ref);
    csv.open(kOutputDir + name);
    csv << "t,phase,pad_x,pad_y,pad_z,pad_normal_velocity,max_qd_ratio,max_tau_ratio,"
           "residual_norm,contact_force\n";
  }

  RunResult result;
  struct Sample {
    double time, velocity_ratio, torque_ratio, load_ratio, residual;
  };
  std::vector<Sample> samples;
  std::map<int64_t, Eigen::VectorXd> q_by_utime, tau_by_utime;
  double approach_start = -1.0, impact_time = -1.0;
  int64_t detection_utime = -1;
  const int pad_frame = contact.frame;
  const int max_steps = 15000;
  for (int step = 0; step < max_steps; ++step) {
    const jolt_msgs::robot_state_t state = sim_node::toMessage(simulator.state());
    const auto command = node.onState(state);
    if (!command) {
      ADD_FAILURE() << label(kind) << " " << v_ref << ": state rejected at step " << step;
      break;
    }
    result.fallback_cycles += node.lastStatus().fallback_active;
    if (node.impactEventCount() > 0 && detection_utime < 0) detection_utime = state.utime;
    const control::Sequencer& sequencer = *node.sequencer();
    const double time = 1e-6 * static_cast<double>(simulator.utime());
    if (approach_start < 0.0 && sequencer.phaseIndex() >= 1) approach_start = time;
    if (sequencer.finished() || sequencer.failed()) {
      result.finished = sequencer.finished() && !sequencer.failed();
      result.failed = sequencer.failed();
      result.task_time = time - approach_start;
      break;
    }
    q_by_utime[simulator.utime()] = toEigen(simulator.state().q);
    gate.offer(sim_node::fromMessage(*command), simulator.seq());
    const sim::DriveDecision decision =
        gate.decide(simulator.seq(), simulator.state().q, simulator.state().qd);
    simulator.step(decision);
    const sim::SimTruth& truth = simulator.truth();
    const sim::RobotState& measured = simulator.state();
    double max_qd_ratio = 0.0, max_tau_ratio = 0.0, max_load_ratio = 0.0;
    for (size_t j = 0; j < qd_max.size(); ++j) {
      result.velocity_flags += truth.velocity_bound_exceeded[j];
      result.torque_flags += truth.torque_bound_exceeded[j];
      result.position_flags += truth.position_bound_exceeded[j];
      max_qd_ratio = std::max(max_qd_ratio, std::abs(measured.qd[j]) / qd_max[j]);
      max_tau_ratio = std::max(max_tau_ratio, std::abs(decision.tau_requested[j]) / tau_max[j]);
      const double load = decision.tau_requested[j] + truth.tau_contact[j];
      max_load_ratio = std::max(max_load_ratio, std::abs(load) / tau_resilience[j]);
    }
    samples.push_back({time, max_qd_ratio, max_tau_ratio, max_load_ratio,
                       node.observer() ? node.observer()->residualNorm() : 0.0});
    tau_by_utime[truth.utime - 1000] = toEigen(decision.tau_requested);
    double contact_force = 0.0;
    for (const sim::ContactInfo& c : truth.contacts) {
      if (isRobotBody(c.body1) != isRobotBody(c.body2)) {
        contact_force +=
            std::abs(geometry.normal.dot(Eigen::Vector3d(c.force[0], c.force[1], c.force[2])));
      }
    }
    for (const sim::ImpactRecord& record : truth.impacts) {
      // The robot against the target (the box on the table is no robot impact).
      const bool robot_target = isRobotBody(record.body1) != isRobotBody(record.body2);
      if (!robot_target || result.hit) continue;
      result.hit = true;
      impact_time = 1e-6 * static_cast<double>(record.utime_start);
      result.contact_velocity = -record.normal_velocity_before;
      result.true_restitution = -record.normal_velocity_after / record.normal_velocity_before;
      result.phase_ms = 1e-3 * static_cast<double>(record.utime_end - record.utime_start);
      for (size_t j = 0; j < record.carried_torque_average.size(); ++j) {
        result.carried_load_ratio =
            std::max(result.carried_load_ratio,
                     std::abs(record.carried_torque_average[j]) / tau_resilience[j]);
        result.carried_peak_ratio =
            std::max(result.carried_peak_ratio, record.carried_torque_peak[j] / tau_resilience[j]);
      }
      for (bool flag : truth.carried_torque_exceeded) result.carried_flags += flag;
      const Eigen::VectorXd qd_before = toEigen(record.joint_velocity_before);
      const Eigen::VectorXd measured_jump = toEigen(record.joint_velocity_after) - qd_before;
      auto it = q_by_utime.find(record.utime_start - 1000);
      if (it == q_by_utime.end()) it = q_by_utime.find(record.utime_start);
      if (it != q_by_utime.end()) {
        // The model's jump for the measured pre-impact state (dt = 0: v- = J qd).
        model::Data data(model);
        model::update(model, data, it->second, qd_before);
        control::ImpactModel impact(model, contact);
        impact.update(data, 0.0);
        const Eigen::VectorXd predicted = impact.maps().joint_velocity_jump.offset;
        result.normal_inertia =
            model::directionalInertia(model, data, impact.contactJacobian(), contact.normal);
        result.jump_measured = measured_jump.norm();
        result.jump_predicted = predicted.norm();
        result.jump_error = (predicted - measured_jump).norm() / measured_jump.norm();
        result.impulse_predicted = contact.normal.dot(impact.maps().impulse.offset);
        result.impulse_measured = std::abs(record.impulse_normal);
        result.impulse_error =
            std::abs(result.impulse_predicted - result.impulse_measured) / result.impulse_measured;
        // SIM_TRUTH impulse is body1 on body2: on the robot when the robot is body2.
        Eigen::Vector3d impulse(record.impulse[0], record.impulse[1], record.impulse[2]);
        if (isRobotBody(record.body1)) impulse = -impulse;
        const Eigen::VectorXd torque_jump =
            impact.contactJacobian().transpose() * impulse / contact.impact_duration;
        auto tau = tau_by_utime.find(record.utime_start - 1000);
        const Eigen::VectorXd tau_before =
            tau != tau_by_utime.end() ? tau->second : Eigen::VectorXd::Zero(model.nv());
        result.average_load_ratio =
            ((tau_before + torque_jump).cwiseAbs().array() / tau_resilience.array()).maxCoeff();
      }
    }
    if (write_csv) {
      const Eigen::Vector3d pad = model::framePose(model, qp.data(), pad_frame).translation();
      const double pad_normal_velocity =
          geometry.normal.dot(model::frameVelocity(model, qp.data(), pad_frame).head<3>());
      csv << time << "," << sequencer.phaseIndex() << "," << pad.x() << "," << pad.y() << ","
          << pad.z() << "," << pad_normal_velocity << "," << max_qd_ratio << "," << max_tau_ratio
          << "," << (node.observer() ? node.observer()->residualNorm() : 0.0) << ","
          << contact_force << "\n";
    }
  }
  // Post-impact peaks: from the start of the impulsive phase (SIM_TRUTH publishes the record at
  // its end) over kPostImpactWindow.
  for (const Sample& sample : samples) {
    if (impact_time < 0.0 || sample.time < impact_time - 0.002) {
      result.free_motion_residual = std::max(result.free_motion_residual, sample.residual);
    }
    if (impact_time < 0.0 || sample.time < impact_time ||
        sample.time > impact_time + kPostImpactWindow) {
      continue;
    }
    result.peak_velocity_ratio = std::max(result.peak_velocity_ratio, sample.velocity_ratio);
    result.peak_torque_ratio = std::max(result.peak_torque_ratio, sample.torque_ratio);
    result.peak_load_ratio = std::max(result.peak_load_ratio, sample.load_ratio);
  }
  result.violations = simulator.truth().total_bound_violations;
  result.end_phase = node.sequencer()->phaseName();
  if (impact_time >= 0.0 && approach_start >= 0.0) {
    result.approach_time = impact_time - approach_start;
  }
  if (detection_utime >= 0 && impact_time >= 0.0) {
    result.detection_delay_ms = 1e-3 * static_cast<double>(detection_utime) - 1e3 * impact_time;
  }
  return result;
}

// Every bound: no SIM_TRUTH flag: joint velocity, requested torque, joint position, and the
// carried load (the phase average of requested torque + J^T f_contact within the
// impact-resilience bounds, issue 21).
inline bool respectsEveryBound(const RunResult& r) { return r.hit && r.violations == 0; }

inline constexpr const char* kRowHeader =
    "controller        v_ref | v_cont | ||dqd|| pred  meas   err | I_n pred   meas   err | "
    "qd/max tau/max carr/res cpk/res | viol (qd/tau/carr/q) | T_appr T_task | det ms r_free "
    "ph_ms | fallb | end\n";

inline void printRow(Kind kind, double v_ref, const RunResult& r) {
  std::printf(
      "%-17s %5.2f | %5.3f | %6.3f %6.3f %5.0f%% | %6.3f %6.3f %5.0f%% | %5.2f %5.2f %5.2f %5.2f | "
      "%3lld (%lld/%lld/%lld/%lld) | %5.2f %5.2f | %4.1f %5.2f %4.1f | %4d | %s%s\n",
      label(kind), v_ref, r.contact_velocity, r.jump_predicted, r.jump_measured,
      100.0 * r.jump_error, r.impulse_predicted, r.impulse_measured, 100.0 * r.impulse_error,
      r.peak_velocity_ratio, r.peak_torque_ratio, r.carried_load_ratio, r.carried_peak_ratio,
      static_cast<long long>(r.violations), static_cast<long long>(r.velocity_flags),
      static_cast<long long>(r.torque_flags), static_cast<long long>(r.carried_flags),
      static_cast<long long>(r.position_flags), r.approach_time, r.task_time, r.detection_delay_ms,
      r.free_motion_residual, r.phase_ms, r.fallback_cycles, r.end_phase.c_str(),
      r.hit ? "" : " (no hit)");
}

}  // namespace jolt::impact_scenario
