// The dual-arm swift grab of seed 000 section 5.2 (issue 18, docs/grab.md) in lock-step in one
// process: MuJoCo (jolt::sim, the scene configs/grab.yaml declares) and the QP controller of
// configs/grab.yaml step together at 1 kHz, no LCM.
//
// One run (policy, contact speed v, lateness delta, box shift s):
//   1. Both arms start at inverse-kinematics postures with their pads face-on to the box's +-y
//      faces, `approach_gap` away, and hold for `hold_s`.
//   2. Each pad follows its SpreadTrajectory (jolt/control/reference_spreading.h): a quintic
//      from rest that meets the face at v along the face's entering normal at T (left arm:
//      T = hold_s + 2 gap / v; the right arm's whole reference is `delta` later), extended
//      beyond at constant velocity; the post reference from the face (post velocity 0: the
//      symmetric grab's impact map leaves the box at rest) to `squeeze_depth` inside it in
//      `squeeze_s`, extended before T at constant velocity. While the post reference is
//      tracked the pads also squeeze: a feed-forward force f = squeeze_force along the entering
//      normal (and, from the lift on, half the box's weight upwards) enters the pose task as
//      the acceleration a* += J M^-1 J^T f it gives the free arm (so each arm pushes with f
//      whatever its posture's inertia; with position errors alone the two arms' different
//      apparent inertias push the box sideways).
//   3. Per-arm impacts are detected from measured signals only: the momentum observer on
//      tau_measured (jolt/control/momentum_observer.h) and a GroupImpactDetector over the
//      profile's arm groups. ReferenceSpreading (policy of the run, nominal time T = the left
//      arm's) says which reference the pads track and whether the velocity feedback is on
//      (the tasks' damping is zeroed when it is off).
//   4. Squeezed for `settle_s`, both references rise `lift_height` in `lift_s` (min-jerk) and
//      hold `hold_lifted_s`.
// Measured (GrabResult): the input peaks (largest commanded torque step, largest commanded pad
// force along the normal, from T - kPeakLead to the last impact + report_window_s), the velocity
// tracking error over report_window_s after the last detected impact (RMS and peak), grasp
// success on SIM_TRUTH (lifted >= kLiftedFraction of lift_height, and slipped < kMaxSlip
// against the pads over the lifted hold), SIM_TRUTH bound flags, the simultaneous impact
// model's prediction of the post-impact joint velocities against MuJoCo.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/control/reference_spreading.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/logtool/verdicts.h"
#include "jolt/model/model.h"
#include "jolt/scene/scene.h"
#include "jolt/sim/types.h"

namespace jolt::grab_experiment {

struct GrabConfig {
  Eigen::Vector3d box_position{0.35, 0.0, 0.15};  // [m]
  double box_half_width = 0.15;                   // [m]
  double contact_height = 0.22;                   // [m]
  double approach_gap = 0.08;                     // [m]
  double hold_s = 0.3, squeeze_depth = 0.0, squeeze_s = 0.4, settle_s = 0.3;
  double squeeze_force = 40.0;  // [N] per pad, along its entering normal, after the impact
  double lift_height = 0.10, lift_s = 1.0, hold_lifted_s = 2.0;
  double report_window_s = 0.2;
  double observer_gain = 200.0;      // [1/s]
  double detection_threshold = 3.0;  // [Nm]
  double restitution = 0.15;         // of the impact-map prediction (docs/impact.md)
  // The box mass the controller assumes (weight feed-forward, impact map) [kg]; absent: the
  // scene's (what the simulator has).
  std::optional<double> box_mass;
  // Start of the start posture's inverse kinematics (each arm turned towards the box, elbow up,
  // hand horizontal); also the posture task's preference. Empty: the profile's home_q.
  std::vector<double> ik_seed;
  std::vector<double> speeds{0.2, 0.4, 0.6};
  std::vector<double> lateness_ms{0, 10, 30};
  // Where the real box stands off its nominal place along y [m], not told to the controller:
  // s > 0 brings the +y face s nearer the left pad (left early by s / v, right late by s / v).
  std::vector<double> box_shifts{0.0, -0.01, 0.01};
  control::ReferenceSpreadingConfig spreading;

  void Serialize(config::Archive* a) {
    a->Visit("box_position", &box_position);
    a->Visit("box_half_width", &box_half_width, config::Range(0.01, 1.0));
    a->Visit("contact_height", &contact_height, config::Range(0.0, 2.0));
    a->Visit("approach_gap", &approach_gap, config::Range(0.005, 0.5));
    a->Visit("hold_s", &hold_s, config::Range(0.0, 10.0));
    a->Visit("squeeze_depth", &squeeze_depth, config::Range(0.0, 0.1));
    a->Visit("squeeze_force", &squeeze_force, config::Range(0.0, 500.0));
    a->Visit("squeeze_s", &squeeze_s, config::Range(0.01, 10.0));
    a->Visit("settle_s", &settle_s, config::Range(0.0, 10.0));
    a->Visit("lift_height", &lift_height, config::Range(0.0, 0.5));
    a->Visit("lift_s", &lift_s, config::Range(0.01, 10.0));
    a->Visit("hold_lifted_s", &hold_lifted_s, config::Range(0.0, 30.0));
    a->Visit("report_window_s", &report_window_s, config::Range(0.01, 5.0));
    a->Visit("observer_gain", &observer_gain, config::Range(1.0, 1e4));
    a->Visit("detection_threshold", &detection_threshold, config::Range(1e-3, 1e3));
    a->Visit("restitution", &restitution, config::Range(0.0, 1.0));
    a->Visit("box_mass", &box_mass, config::Range(0.01, 100.0));
    a->Visit("ik_seed", &ik_seed);
    a->Visit("speeds", &speeds, config::Range(0.01, 2.0).nonEmpty());
    a->Visit("lateness_ms", &lateness_ms, config::Range(0.0, 200.0).nonEmpty());
    a->Visit("box_shifts", &box_shifts, config::Range(-0.05, 0.05).nonEmpty());
    a->Visit("spreading", &spreading);
  }
};

struct GrabResult {
  control::SpreadingPolicy policy = control::SpreadingPolicy::kNone;
  double speed = 0.0, lateness = 0.0;    // [m/s], [s]
  double box_shift = 0.0;                // [m]
  bool start_ok = false;                 // both inverse kinematics converged
  double nominal_impact_time = 0.0;      // T [s]
  double detected[2] = {NAN, NAN};       // per arm (left, right) [s]
  double truth_contact[2] = {NAN, NAN};  // first pad-box SIM_TRUTH contact [s]
  double interim_start = NAN, post_start = NAN;
  bool missed_impact = false;
  double peak_torque_step = 0.0;   // [Nm] max_k ||tau_k - tau_k-1||_inf in the peak window
  double peak_normal_force = 0.0;  // [N] max |n^T f_cmd| of either pad, same window
  double velocity_rms = 0.0;       // [m/s] pad velocity - reference, RMS over the window, worst arm
  double velocity_peak = 0.0;      // [m/s] the same, peak
  double box_lift = 0.0;           // [m] box centre rise at the end of the hold
  double slip = 0.0;               // [m] box vs the pads' midpoint over the lifted hold
  bool grasped = false;
  int64_t bound_violations = 0;  // SIM_TRUTH samples with a bound flag
  // The same by kind, as the verdicts count them (requested, motion, carried).
  logtool::BoundCounts bounds;
  int qp_fallbacks = 0;
  // The simultaneous impact model (sticking, `restitution`) at the state before the first
  // pad-box SIM_TRUTH record against the state after the last pad's first record (simultaneous
  // runs only, NaN for a late arm):
  // ||qd+ pred - qd+ meas|| / ||qd- meas||, and the sum of the normal impulses [N s] both ways.
  double impact_phase = NAN;  // [s] first record start -> last pad's first record end
  double qd_after_error = NAN;
  // The same for the two contact points' velocity: ||J (qd+ pred - qd+ meas)|| / ||J qd-||.
  double point_velocity_error = NAN;
  double impulse_predicted = NAN, impulse_measured = NAN;
};

class Experiment {
 public:
  static constexpr double kPeakLead = 0.05;       // [s] the peak window opens at T - this
  static constexpr double kLiftedFraction = 0.9;  // of lift_height
  static constexpr double kMaxSlip = 0.005;       // [m]

  explicit Experiment(config::Node root);
  const GrabConfig& config() const { return config_; }
  GrabResult run(control::SpreadingPolicy policy, double speed, double lateness,
                 double box_shift = 0.0) const;

  // One cycle's record for the post-run analysis.
  struct Sample {
    Eigen::VectorXd q, qd;
    Eigen::Isometry3d box_pose;
    Eigen::Matrix<double, 6, 1> box_twist;
  };

 private:
  void predictImpact(const model::Model& m, const std::map<int64_t, Sample>& samples,
                     const std::vector<sim::ImpactRecord>& pad_records, const int frames[2],
                     const Eigen::Vector3d directions[2], double box_mass, double dt,
                     GrabResult* result) const;

  config::Node root_;
  // The robot model and the scene, read once (every run builds its controller and simulator
  // from them).
  control::ScenarioRobot robot_;
  std::optional<scene::Scene> scene_;
  GrabConfig config_;
  std::string scene_xml_;
};

// What seed 000 Fig. 8 reports, judged per condition (speed, lateness, box shift) over the four
// policies' runs:
//   "interim peak torque step"  interim <= kSpreadingPeakRatio x min(none, no_interim)
//   "interim peak vs window"    interim <= kWindowPeakTolerance x feedback_window
//   "interim tracking"          velocity RMS: interim < feedback_window (which cuts the peak
//                               by giving up the velocity feedback: the vibration of Fig. 8)
// and over every run: "grasps" (all lifted and held), "qp fallbacks" (0).
inline constexpr double kSpreadingPeakRatio = 0.5;
inline constexpr double kWindowPeakTolerance = 1.1;
// The checks as the project's verdict lines (logtool::Verdict).
std::vector<logtool::Verdict> judge(const std::vector<GrabResult>& results);
// Prints the seed's own statements, then the checks and the verdict line
// (logtool::printVerdicts); returns whether all passed.
bool printVerdicts(const std::vector<logtool::Verdict>& checks, std::ostream& out);

// The report table (one row per run) and, per speed and lateness, which policy had the smallest
// input peaks; `out` gets plain text.
void printReport(const std::vector<GrabResult>& results, std::ostream& out);
// The per-run CSV.
void writeCsv(const std::vector<GrabResult>& results, const std::string& path);

}  // namespace jolt::grab_experiment
