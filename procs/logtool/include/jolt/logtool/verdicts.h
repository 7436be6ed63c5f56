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
//     bounds: {requested: 0, carried: 0}       # SIM_TRUTH samples with a bound flag: requested
//                                              # = the commanded torque beyond tau_max (the
//                                              # drives clip it); carried = the motion the arm
//                                              # carried out: |qd| > qd_max or q outside its
//                                              # range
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
  std::optional<int64_t> requested;  // max samples
  std::optional<int64_t> carried;
  void Serialize(config::Archive* a) {
    a->Visit("requested", &requested, config::NonNegative());
    a->Visit("carried", &carried, config::NonNegative());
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
