// Impact experiment (design "Headline experiments" 1; docs/impact.md "Experiment"): the Panda
// hits the wall of panda_scene.xml with its pad at reference contact velocities, in lock-step
// with the real simulator (jolt::sim + its command gate) and the real ControllerNode
// (configs/impact_wall.yaml). Three controllers on identical conditions:
//   (a) impact-aware QP: the post-impact joint velocity, torque + torque jump and impulsive
//       force rows of the one-step-ahead predicted impact (seed 004 "State jump = D qdd");
//   (b) the same QP without the impact constraints;
//   (c) conservative: a min-jerk approach (peak speed = reference) to 1 cm before the wall, then
//       a 0.05 m/s creep until the impact is detected.
// Every run: approach - contact (detected by the momentum observer, IMPACT_EVENT) - retreat.
// Judged on SIM_TRUTH: impact records (contact velocity, impulse, joint velocity jump) and the
// hardware-bound flags. Prints the table, bisects the largest contact velocity (b) survives
// without a bound violation, writes CSV time series and (with gnuplot) PNG plots into the
// build directory.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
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

namespace jolt {
namespace {

const std::string kConfigDir = std::string(JOLT_SOURCE_DIR) + "/configs/";
// tools/experiment's run folder, else build/scenario_impact (test_assets/experiment.h).
const std::string kOutputDir = test_assets::experimentOutputDir("scenario_impact");
constexpr double kPostImpactWindow = 0.15;  // [s] after the impact start: "post-impact" peaks

enum class Kind { kImpactAware, kNoImpactConstraints, kConservative };

const char* label(Kind kind) {
  switch (kind) {
    case Kind::kImpactAware:
      return "a:impact-aware";
    case Kind::kNoImpactConstraints:
      return "b:no-impact-rows";
    case Kind::kConservative:
      return "c:conservative";
  }
  return "";
}
const char* shortLabel(Kind kind) {
  return kind == Kind::kImpactAware ? "a" : kind == Kind::kNoImpactConstraints ? "b" : "c";
}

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
  int64_t velocity_flags = 0, torque_flags = 0, position_flags = 0;
  double task_time = 0.0;      // approach start -> retreat done [s]
  double approach_time = 0.0;  // approach start -> impact [s]
  double detection_delay_ms = std::nan("");
  int fallback_cycles = 0;
  std::string end_phase;
};

Eigen::VectorXd toEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

bool isRobotBody(const std::string& name) { return name.rfind("panda_", 0) == 0; }

// "impact_box" for ".../configs/impact_box.yaml".
std::string scenarioName(const std::string& config) {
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

Geometry geometryOf(const YAML::Node& controller) {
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

std::string list(const std::vector<double>& values) {
  std::ostringstream text;
  text << "[";
  for (size_t i = 0; i < values.size(); ++i) text << (i ? ", " : "") << values[i];
  text << "]";
  return text.str();
}

// The conservative sequence (c): min-jerk to 1 cm before the surface with peak speed v_ref
// (peak = 1.875 x mean speed), then a 0.05 m/s creep until the impact is detected.
YAML::Node conservativeSequence(const YAML::Node& sequence, const Geometry& g, double v_ref) {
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

RunResult run(const std::string& config, Kind kind, double v_ref, bool write_csv) {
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
  if (kind != Kind::kImpactAware) {
    controller["qp"]["constraints"]["impact"]["enabled"] = false;
  }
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
    std::snprintf(name, sizeof(name), "/%s_%s_%.2f.csv", scenarioName(config).c_str(),
                  shortLabel(kind), v_ref);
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
      result.phase_ms = 1e-3 * static_cast<double>(record.utime_end - record.utime_start);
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

// Every bound: no SIM_TRUTH flag (joint velocity, requested torque, joint position) and the
// impact load (requested torque + J^T of SIM_TRUTH's impulse / delta_t) within the
// impact-resilience bounds.
bool respectsEveryBound(const RunResult& r) {
  return r.hit && r.violations == 0 && r.average_load_ratio <= 1.0;
}

void printRow(Kind kind, double v_ref, const RunResult& r) {
  std::printf(
      "%-17s %5.2f | %5.3f | %6.3f %6.3f %5.0f%% | %6.3f %6.3f %5.0f%% | %5.2f %5.2f %5.2f %5.2f | "
      "%3lld (%lld/%lld/%lld) %s | %5.2f %5.2f | %4.1f %5.2f %4.1f | %4d | %s%s\n",
      label(kind), v_ref, r.contact_velocity, r.jump_predicted, r.jump_measured,
      100.0 * r.jump_error, r.impulse_predicted, r.impulse_measured, 100.0 * r.impulse_error,
      r.peak_velocity_ratio, r.peak_torque_ratio, r.average_load_ratio, r.peak_load_ratio,
      static_cast<long long>(r.violations), static_cast<long long>(r.velocity_flags),
      static_cast<long long>(r.torque_flags), static_cast<long long>(r.position_flags),
      r.average_load_ratio > 1.0 ? "+res" : "    ", r.approach_time, r.task_time,
      r.detection_delay_ms, r.free_motion_residual, r.phase_ms, r.fallback_cycles,
      r.end_phase.c_str(), r.hit ? "" : " (no hit)");
}

struct Experiment {
  std::vector<double> references;
  std::map<Kind, std::vector<RunResult>> results;
  double bisection_reference = 0.0, bisection_contact_velocity = 0.0;
  double best_aware_contact_velocity = 0.0;
};

Experiment runExperiment(const std::string& config) {
  std::system(("mkdir -p " + kOutputDir).c_str());
  const std::string name = scenarioName(config);
  std::printf("\n=== %s (%s)\n", name.c_str(), config.c_str());
  const std::vector<double> references = {0.2, 0.5, 0.8, 1.1, 1.5};
  const std::vector<Kind> kinds = {Kind::kImpactAware, Kind::kNoImpactConstraints,
                                   Kind::kConservative};
  std::map<Kind, std::vector<RunResult>> results;
  std::ofstream summary(kOutputDir + "/" + name + "_summary.csv");
  summary << "controller,v_ref,contact_velocity,jump_predicted,jump_measured,jump_error,"
             "impulse_predicted,impulse_measured,impulse_error,peak_qd_ratio,peak_tau_ratio,"
             "peak_load_ratio,average_load_ratio,violations,approach_time,task_time,"
             "detection_delay_ms,"
             "free_motion_residual\n";
  std::printf(
      "\ncontroller        v_ref | v_cont | ||dqd|| pred  meas   err | I_n pred   meas   err | "
      "qd/max tau/max avgld/res pkld/res | viol (qd/tau/q) res | T_appr T_task | det ms r_free "
      "ph_ms | fallb | "
      "end\n");
  for (Kind kind : kinds) {
    for (double v_ref : references) {
      const RunResult r = run(config, kind, v_ref, true);
      printRow(kind, v_ref, r);
      summary << shortLabel(kind) << "," << v_ref << "," << r.contact_velocity << ","
              << r.jump_predicted << "," << r.jump_measured << "," << r.jump_error << ","
              << r.impulse_predicted << "," << r.impulse_measured << "," << r.impulse_error << ","
              << r.peak_velocity_ratio << "," << r.peak_torque_ratio << "," << r.peak_load_ratio
              << "," << r.average_load_ratio << "," << r.violations << "," << r.approach_time << ","
              << r.task_time << "," << r.detection_delay_ms << "," << r.free_motion_residual
              << "\n";
      results[kind].push_back(r);
    }
  }
  summary.close();

  // Bisection over open-loop runs ((b): no impact rows, the velocity task at a fixed
  // reference) for the largest contact velocity without any SIM_TRUTH bound violation.
  double lo = 0.05, hi = references.back();
  double best_contact_velocity = 0.0;
  if (respectsEveryBound(run(config, Kind::kNoImpactConstraints, hi, false))) {
    lo = hi;
  }
  for (int i = 0; i < 7 && hi - lo > 0.01; ++i) {
    const double mid = 0.5 * (lo + hi);
    const RunResult r = run(config, Kind::kNoImpactConstraints, mid, false);
    std::printf(
        "bisection: v_ref %.4f -> contact %.4f m/s, SIM_TRUTH flags %lld, impact load %.2f of "
        "the resilience bound\n",
        mid, r.contact_velocity, static_cast<long long>(r.violations), r.average_load_ratio);
    if (respectsEveryBound(r)) {
      lo = mid;
      best_contact_velocity = r.contact_velocity;
    } else {
      hi = mid;
    }
  }
  std::printf("bisection result: largest bound-respecting reference %.3f m/s (contact %.3f m/s)\n",
              lo, best_contact_velocity);
  double best_aware = 0.0;
  for (const RunResult& r : results[Kind::kImpactAware]) {
    best_aware = std::max(best_aware, r.contact_velocity);
  }
  std::printf("(a) largest contact velocity %.3f m/s = %.0f%% of the bisection value\n", best_aware,
              best_contact_velocity > 0 ? 100.0 * best_aware / best_contact_velocity : 0.0);
  for (size_t i = 0; i < references.size(); ++i) {
    const double a = results[Kind::kImpactAware][i].task_time;
    const double c = results[Kind::kConservative][i].task_time;
    const double a_approach = results[Kind::kImpactAware][i].approach_time;
    const double c_approach = results[Kind::kConservative][i].approach_time;
    std::printf(
        "v_ref %.2f: task time (c)/(a) = %.2f / %.2f = %.2f, approach time (c)/(a) = %.2f / %.2f "
        "= %.2f\n",
        references[i], c, a, a > 0 ? c / a : 0.0, c_approach, a_approach,
        a_approach > 0 ? c_approach / a_approach : 0.0);
  }

  // Plots (gnuplot-nox, when installed).
  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
    const std::string base = kOutputDir + "/" + name;
    std::ofstream script(base + "_plots.gp");
    script << "set datafile separator ','\nset terminal png size 1000,700 noenhanced\n"
           << "set output '" << base << "_normal_velocity_1.10.png'\n"
           << "set xlabel 't [s]'\nset ylabel 'pad velocity along -n [m/s]'\n"
           << "plot '" << base << "_a_1.10.csv' using 1:(-$6) with lines title '(a)', '" << base
           << "_b_1.10.csv' using 1:(-$6) with lines title '(b)', '" << base
           << "_c_1.10.csv' using 1:(-$6) with lines title '(c)'\n"
           << "set output '" << base << "_peaks.png'\n"
           << "set xlabel 'v_ref [m/s]'\nset ylabel 'peak post-impact ratio to the bound'\n"
           << "plot '< grep ^a " << base
           << "_summary.csv' using 2:10 with linespoints title '(a) qd/qd_max', '< grep ^b " << base
           << "_summary.csv' using 2:10 with linespoints title '(b) qd/qd_max', '< grep ^a " << base
           << "_summary.csv' using 2:13 with linespoints title '(a) impact load/tau_res', "
           << "'< grep ^b " << base
           << "_summary.csv' using 2:13 with linespoints title '(b) impact load/tau_res', 1 title "
              "'bound'\n";
    script.close();
    EXPECT_EQ(std::system(("gnuplot " + base + "_plots.gp").c_str()), 0);
  } else {
    std::printf("gnuplot not found: CSV only in %s\n", kOutputDir.c_str());
  }

  Experiment experiment;
  experiment.references = references;
  experiment.results = results;
  experiment.bisection_reference = lo;
  experiment.bisection_contact_velocity = best_contact_velocity;
  experiment.best_aware_contact_velocity = best_aware;
  return experiment;
}

// Must-show items (design "Headline experiments" 1) on the wall scenario.
TEST(ScenarioImpact, ImpactAwareQpHitsTheWallAsFastAsTheBoundsAllow) {
  const Experiment e = runExperiment(kConfigDir + "impact_wall.yaml");
  const auto& a_runs = e.results.at(Kind::kImpactAware);
  const auto& b_runs = e.results.at(Kind::kNoImpactConstraints);
  const auto& c_runs = e.results.at(Kind::kConservative);
  for (size_t i = 0; i < e.references.size(); ++i) {
    const double v_ref = e.references[i];
    const RunResult& a = a_runs[i];
    // (a) never violates a bound: no SIM_TRUTH flag, no QP fallback, and the impact load from
    // SIM_TRUTH's impulse within the resilience bound. Tolerance 5 %: the measured normal
    // impulse is predicted within 0-7 % (table), and (a) sits on the bound by design.
    EXPECT_TRUE(a.hit && a.finished) << "(a) at " << v_ref << ": " << a.end_phase;
    EXPECT_EQ(a.violations, 0) << "(a) at " << v_ref;
    EXPECT_EQ(a.fallback_cycles, 0) << "(a) at " << v_ref;
    EXPECT_LE(a.average_load_ratio, 1.05) << "(a) at " << v_ref;
    // Predictions of the corner hit: normal impulse within 10 %, joint velocity jump within
    // 35 % (docs/impact.md has the measured values).
    EXPECT_LT(a.impulse_error, 0.10) << "(a) at " << v_ref;
    EXPECT_LT(a.jump_error, 0.35) << "(a) at " << v_ref;
    EXPECT_LE(a.detection_delay_ms, 2.0) << "(a) at " << v_ref;
    EXPECT_TRUE(c_runs[i].hit && c_runs[i].finished) << "(c) at " << v_ref;
    // (b) exceeds the impact-resilience bound from 0.5 m/s on.
    if (v_ref >= 0.5) {
      EXPECT_FALSE(respectsEveryBound(b_runs[i])) << "(b) at " << v_ref;
    }
  }
  // (b) at the highest reference also trips SIM_TRUTH's joint velocity flags.
  EXPECT_GT(b_runs.back().velocity_flags, 0);
  // (a)'s contact velocity is within 10 % of the largest one (b) survives (bisection).
  ASSERT_GT(e.bisection_contact_velocity, 0.0);
  EXPECT_NEAR(e.best_aware_contact_velocity / e.bisection_contact_velocity, 1.0, 0.10);
  // (c) is slower than (a) at every reference (the factors are printed).
  for (size_t i = 0; i < e.references.size(); ++i) {
    EXPECT_GT(c_runs[i].task_time, a_runs[i].task_time) << e.references[i];
    EXPECT_GT(c_runs[i].approach_time, a_runs[i].approach_time) << e.references[i];
  }
}

}  // namespace
}  // namespace jolt
