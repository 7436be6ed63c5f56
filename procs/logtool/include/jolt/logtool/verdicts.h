// Verdicts: whether a run did what its scenario expects, judged from its LCM log against the
// scenario's `expect:` section. The report prints one line per check, PASS or FAIL with the
// measured value and the limit (n/a where the run has no such quantity: wall-clock timing in a
// lock-step run, a counter SIM_TRUTH does not carry), then `verdict: PASS|FAIL`; `jolt-log
// report` and `tools/launch` exit with kExitVerdictFail when one check fails.
//
//   expect:
//     phases: [reach_left, through_obstacle]   # the sequencer enters these in this order
//                                              # (others may come between) and then finishes
//                                              # ("done"; "failed:<phase>" fails)
//     max_phase_timeouts: 0                    # phases ended on their timeout_s (default 0
//                                              # when `phases` is given)
//     final_errors:                            # task errors of the last CONTROL_STATUS
//       - {error: ee_pose.position_m, max: 0.002}   # (labels: Task::errorLabels)
//     final_positions:                         # a frame's position at the last ROBOT_STATE
//       - {frame: panda_contact, target: [0.62, -0.1, 0.4], max: 0.01}   # (FK of the logged q)
//                                              # to a goal of the scenario's own (a planner
//                                              # goal the task reference only approaches)
//     clearance: {min: 0.0}                    # [m] robot capsules to the controller's
//                                              # obstacles over the run: FK of the logged q,
//                                              # free objects at their SIM_TRUTH pose
//     bounds: {requested: 0, carried: 0, motion: 0}
//                                              # SIM_TRUTH's bound flags (BoundCounts below;
//                                              # jolt-log report's "torque violations" count
//                                              # the same): requested = samples whose
//                                              # commanded torque exceeds tau_max (the drives
//                                              # clip it); carried = robot impacts whose
//                                              # carried joint load, requested + J^T f over
//                                              # the impulsive phase, exceeds the resilience
//                                              # bound (its average; its peak too when the sim
//                                              # sets impact.peak_load_factor: issue 21);
//                                              # motion = samples with |qd| > qd_max or q
//                                              # outside [q_min, q_max]
//     max_fallbacks: 0                         # QP fallback cycles (CONTROL_STATUS)
//     vision: {objects: [box], max_position_error: 0.005, max_orientation_error_deg: 2,
//              min_estimates: 10}              # OBJECT_POSE (status OK) against SIM_TRUTH at
//                                              # the image time
//     com: {min_margin: 0.0}                   # [m] offset - normal^T c of the CoM (FK of the
//                                              # logged q); plane: normal/offset given here,
//                                              # else the controller's com_half_plane
//     realtime: {max_braked_percent: 1, max_overrun_percent: 1, max_deadline_miss_percent: 1}
//                                              # always judged (these defaults): braked steps
//                                              # in every mode, overruns and deadline misses
//                                              # in real-time runs
//     hitting: {goals: [{distance: 0.4, angle_deg: 0}], max_goal_error: 0.25, ...}
//                                              # the hitting experiment's own checks
//                                              # (HittingExpect below): judged by the
//                                              # experiment, which runs MuJoCo and the QP in
//                                              # one process (tests/hitting); n/a in a log
// Every key but `realtime` is optional; a scenario without `expect:` gets the real-time checks
// only. A check asked for whose data the log lacks (no CONTROL_STATUS for final_errors, ...)
// FAILs: it cannot be confirmed.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/config/config.h"
#include "jolt/logtool/report.h"

namespace jolt::logtool {

// Exit status of jolt-log report and tools/launch when a verdict FAILs.
inline constexpr int kExitVerdictFail = 3;

struct FinalErrorExpect {
  std::string error;  // a task error label, e.g. "ee_pose.position_m"
  double max = 0.0;
  void Serialize(config::Archive* a) {
    a->Visit("error", &error, config::Required().nonEmpty());
    a->Visit("max", &max, config::NonNegative().required());
  }
};

struct FinalPositionExpect {
  static constexpr double kMaxDistance = 10.0;       // [m]
  std::string frame;                                 // a frame of the controller's robot model
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // [m] world
  double max = 0.0;                                  // [m]
  void Serialize(config::Archive* a) {
    a->Visit("frame", &frame, config::Required().nonEmpty());
    a->Visit("target", &target, config::Range(-kMaxDistance, kMaxDistance).required());
    a->Visit("max", &max, config::Range(0.0, kMaxDistance).required());
  }
};

struct ClearanceExpect {
  static constexpr double kMinClearance = -1.0, kMaxClearance = 10.0;  // [m]
  double min = 0.0;                                                    // [m]
  void Serialize(config::Archive* a) {
    a->Visit("min", &min, config::Range(kMinClearance, kMaxClearance));
  }
};

struct BoundsExpect {
  std::optional<int64_t> requested;  // max SIM_TRUTH samples
  std::optional<int64_t> carried;    // max robot impacts
  std::optional<int64_t> motion;     // max SIM_TRUTH samples
  void Serialize(config::Archive* a) {
    a->Visit("requested", &requested, config::NonNegative());
    a->Visit("carried", &carried, config::NonNegative());
    a->Visit("motion", &motion, config::NonNegative());
  }
};

struct VisionExpect {
  static constexpr double kMaxPositionError = 10.0;  // [m]
  std::vector<std::string> objects;                  // empty: every object OBJECT_POSE names
  double max_position_error = 0.01;                  // [m]
  double max_orientation_error_deg = 5.0;
  int64_t min_estimates = 1;  // judged estimates (status OK, truth at the image time)
  void Serialize(config::Archive* a) {
    a->Visit("objects", &objects);
    a->Visit("max_position_error", &max_position_error, config::Range(0.0, kMaxPositionError));
    a->Visit("max_orientation_error_deg", &max_orientation_error_deg, config::Range(0.0, 180.0));
    a->Visit("min_estimates", &min_estimates, config::NonNegative());
  }
};

struct ComExpect {
  static constexpr double kMaxMargin = 10.0;  // [m]
  double min_margin = 0.0;                    // [m]
  std::optional<Eigen::Vector3d> normal;      // unit, towards the forbidden side
  std::optional<double> offset;               // [m] the plane normal^T c = offset
  void Serialize(config::Archive* a) {
    a->Visit("min_margin", &min_margin, config::Range(-kMaxMargin, kMaxMargin));
    a->Visit("normal", &normal, config::Unit());
    a->Visit("offset", &offset);
  }
};

// A goal of the hitting experiment: at `distance` from the box centre, `angle_deg` about the
// robot's forward (+x) direction (hitting_experiment::Experiment::goal).
struct HittingGoal {
  static constexpr double kMaxDistance = 3.0;  // [m]
  double distance = 0.0;                       // [m]
  double angle_deg = 0.0;
  void Serialize(config::Archive* a) {
    a->Visit("distance", &distance, config::Range(0.0, kMaxDistance).required());
    a->Visit("angle_deg", &angle_deg, config::Range(-90.0, 90.0).required());
  }
};

// The hitting experiment (docs/hitting.md): every option of the experiment hits every goal;
// each hit must find its start posture and strike the box, and over all hits:
struct HittingExpect {
  static constexpr double kMaxError = 3.0;  // [m]
  std::vector<HittingGoal> goals;           // the hits judged
  double max_goal_error = 0.0;              // [m] |P_xy (box_final - goal)|, every hit
  // The pad's contact speed h^T v over the DS speed v_h, at the last cycle before the impact.
  double min_contact_speed_fraction = 0.0;
  // |measured - predicted| / predicted box launch speed (the momentum transfer at the
  // measured lambda_h and contact speed against MuJoCo's peak box speed).
  double max_box_speed_error = 0.0;
  void Serialize(config::Archive* a) {
    a->Visit("goals", &goals, config::Required().nonEmpty());
    a->Visit("max_goal_error", &max_goal_error, config::Range(0.0, kMaxError).required());
    a->Visit("min_contact_speed_fraction", &min_contact_speed_fraction,
             config::Range(0.0, 1.0).required());
    a->Visit("max_box_speed_error", &max_box_speed_error, config::Range(0.0, 1.0).required());
  }
};

struct RealtimeExpect {
  double max_braked_percent = 1.0;
  double max_overrun_percent = 1.0;
  double max_deadline_miss_percent = 1.0;
  void Serialize(config::Archive* a) {
    a->Visit("max_braked_percent", &max_braked_percent, config::Range(0.0, 100.0));
    a->Visit("max_overrun_percent", &max_overrun_percent, config::Range(0.0, 100.0));
    a->Visit("max_deadline_miss_percent", &max_deadline_miss_percent, config::Range(0.0, 100.0));
  }
};

struct ExpectConfig {
  std::optional<std::vector<std::string>> phases;
  std::optional<int64_t> max_phase_timeouts;
  std::vector<FinalErrorExpect> final_errors;
  std::vector<FinalPositionExpect> final_positions;
  std::optional<ClearanceExpect> clearance;
  std::optional<BoundsExpect> bounds;
  std::optional<int64_t> max_fallbacks;
  std::optional<VisionExpect> vision;
  std::optional<ComExpect> com;
  std::optional<HittingExpect> hitting;
  RealtimeExpect realtime;

  void Serialize(config::Archive* a) {
    a->Visit("phases", &phases, config::NonEmpty());
    a->Visit("max_phase_timeouts", &max_phase_timeouts, config::NonNegative());
    a->Visit("final_errors", &final_errors);
    a->Visit("final_positions", &final_positions);
    a->Visit("clearance", &clearance);
    a->Visit("bounds", &bounds);
    a->Visit("max_fallbacks", &max_fallbacks, config::NonNegative());
    a->Visit("vision", &vision);
    a->Visit("com", &com);
    a->Visit("hitting", &hitting);
    a->Visit("realtime", &realtime);
  }
};

// `root.expect` (defaults when absent); ConfigError naming file, key and value.
ExpectConfig expectFromConfig(const config::Node& root);

enum class Outcome { kPass, kFail, kNotApplicable };
const char* outcomeName(Outcome outcome);  // "PASS", "FAIL", "n/a"

struct Verdict {
  std::string check;  // "phases", "final ee_pose.position_m", "clearance", ...
  Outcome outcome = Outcome::kNotApplicable;
  std::string measured;  // the measured value with its unit and where / when
  std::string limit;     // "<= 0.002 m", "reach_left -> ... -> done"
};

// The SIM_TRUTH bound flags of one sample by kind (sim_truth_t; sim::SimTruth in-process).
struct BoundFlags {
  bool torque = false;                      // torque_bound_exceeded (requested)
  bool velocity = false, position = false;  // velocity_ / position_bound_exceeded (motion)
  // carried_torque_exceeded / carried_peak_exceeded: set in the sample that ended a robot
  // impact's impulsive phase.
  bool carried_torque = false, carried_peak = false;
  int robot_impacts = 0;  // robot impacts that ended in this sample (their carried load known)
};

// The counts the `bounds:` checks judge: the one definition of requested, carried and motion,
// shared by the log verdicts and the in-process experiments (tests/hitting).
struct BoundCounts {
  int64_t samples = 0, robot_impacts = 0;
  int64_t requested = 0, carried = 0, motion = 0;
  double first_requested = -1.0, first_carried = -1.0, first_motion = -1.0;  // [s]
  void add(double time, const BoundFlags& flags);
};

// One verdict per count `expect` gives: "bounds requested", "bounds carried", "bounds motion"
// (FAIL without samples: nothing to confirm).
void judgeBounds(const BoundsExpect& expect, const BoundCounts& counts, std::vector<Verdict>* out);

// The verdict lines, then "verdict: PASS (n checks)" or "verdict: FAIL (k of n checks failed:
// ...)".
void printVerdicts(std::ostream& out, const std::vector<Verdict>& verdicts);

// The report section "Verdicts (expect:)": measures what the checks need while the log is read
// (the robot model and the controller's obstacles come from `root`: a run's config.yaml), then
// judges. Build it with makeVerdictSection; read the outcome after Report::run.
class VerdictSection : public ReportSection {
 public:
  ~VerdictSection() override;
  std::string title() const override { return "Verdicts (expect:)"; }
  void consume(const Event& event, const std::string& type) override;
  void print(std::ostream& out) const override;

  std::vector<Verdict> verdicts() const;
  bool passed() const;  // no check FAILs

 private:
  friend std::unique_ptr<VerdictSection> makeVerdictSection(const config::Node& root);
  struct Measures;
  explicit VerdictSection(std::unique_ptr<Measures> measures);
  std::unique_ptr<Measures> measures_;
};

// ConfigError naming the key for a bad `expect:` (or a controller section the measures need).
std::unique_ptr<VerdictSection> makeVerdictSection(const config::Node& root);

}  // namespace jolt::logtool
