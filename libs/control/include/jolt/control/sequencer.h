// Scenario sequencer: a small state machine whose phases set task references, weights and the
// established contacts, and end on completion criteria, so a scenario is configuration, not
// code (docs/controller.md has the YAML schema):
//
//   sequence:
//     - name: approach
//       tasks:
//         ee_pose: {target: [x, y, z, qw, qx, qy, qz], duration_s: 2.0}
//         posture: {target: [q1, ..., q7]}
//       contacts: []
//       until: {ee_position_error_below: 0.002, ee_orientation_error_below_deg: 1,
//               settle_s: 0.2, timeout_s: 5}
//       on_timeout: next        # next | stay | fail
//     - name: contact
//       tasks: {ee_velocity: {target: [0.5, 0, 0], weight: 100}}
//       until: {impact_detected: true, timeout_s: 3}   # or: on_impact: retreat
//
// Object-relative targets: `relative_to: <object>` on a task expresses its target (pose,
// velocity) in the frame of a tracked object (setObjectPose: OBJECT_POSE from vision), resolved
// once when the phase begins, and turns the task's rows (selection, per-axis gains) into the
// object's axes, e.g. strike along the normal of the box face the camera found:
//     - name: look
//       until: {object_seen: box, settle_s: 0.3, timeout_s: 5}
//     - name: strike
//       tasks:
//         ee_hold: {target: [-0.2, 0, 0.02, 1, 0, 0, 0], relative_to: box}
//         ee_velocity: {target: [0.5, 0, 0], relative_to: box}
// A posture task can take its goal from inverse kinematics of a pose (also relative_to an
// object): `posture: {ik: {task: ee_pose, target: [x, y, z, qw, qx, qy, qz], relative_to: box,
// seed: [q1..q7]}, duration_s: 2.5}`; a phase whose IK does not converge fails.
// A phase whose object has not been seen, or was last seen longer ago than
// SequencerLimits::max_object_age, fails.
//
// Failure ("failed:<phase>", failureReason()): every task then holds where the arm is (pose
// targets = the current pose, posture = the current q, velocity targets = 0, weights as they
// were), so a failed strike stops instead of driving on.
//
// Pose and posture targets are reached along min-jerk trajectories starting from the measured
// state when the phase begins (duration_s, or one derived from the speed limits).
// Time is the state stamp time, never the wall clock.
//
// Kind-neutral: what a phase asks of a task is a PhaseTaskSetting (jolt/control/task.h) that the
// task's kind turns into its goal (Task::makeGoal); error criteria name a task's error labels
// (Task::errorLabels); a failed sequence asks every task to hold (Task::hold). The YAML above is
// read by jolt/control/yaml/controller_config.h (sequencerFromConfig).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "jolt/control/qp_controller.h"
#include "jolt/control/task.h"

namespace jolt::control {

struct CompletionCriteria {
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();
  // A task error (one of Task::errorLabels(), e.g. "ee_pose.position_m") below `below`; judged
  // once that task's goal in the phase has settled (its trajectory ended).
  struct ErrorBelow {
    std::string task;
    std::string label;
    double below = 0.0;
  };
  std::vector<ErrorBelow> errors_below;
  double elapsed_s = kUnset;  // done after this long in the phase
  // Done once an impact was detected in this phase (Sequencer::notifyImpact, from the
  // momentum observer: measured signals only).
  bool impact_detected = false;
  // Done once a pose of this object arrived during the phase (Sequencer::setObjectPose).
  std::string object_seen;
  double settle_s = 0.0;  // criteria must hold this long
  double timeout_s = std::numeric_limits<double>::infinity();

  // The pose task thresholds of the YAML keys ee_position_error_below /
  // ee_orientation_error_below_deg: errors "<pose_task>.position_m" / ".orientation_deg".
  void positionErrorBelow(const std::string& pose_task, double metres);
  void orientationErrorBelow(const std::string& pose_task, double degrees);
};

struct Phase {
  enum class OnTimeout { kNext, kStay, kFail };
  std::string name;
  std::vector<PhaseTaskSetting> tasks;
  std::vector<std::string> contacts;  // established during this phase
  CompletionCriteria until;
  OnTimeout on_timeout = OnTimeout::kNext;
  // Post-impact phase: an impact detected while this phase runs jumps straight to the phase of
  // this name ("" = no jump), e.g. hold a contact force or retreat.
  std::string on_impact;
};

class Sequencer {
 public:
  // Checks the phases against the controller's tasks (names; each setting through its kind:
  // FieldError) and contacts; std::invalid_argument naming the phase otherwise.
  Sequencer(std::vector<Phase> phases, const QpController& controller, SequencerLimits limits = {});
  Sequencer(Sequencer&&) = default;
  Sequencer& operator=(Sequencer&&) = default;

  // Call once per cycle before QpController::compute with the state time and joint positions:
  // judges the running phase on the task errors of the previous cycle, switches phase when it
  // is complete, and writes the references for `time`.
  void update(double time, const Eigen::Ref<const Eigen::VectorXd>& q, QpController& controller);

  // An impact was detected at `time` (state time [s]): the next update() ends the running phase
  // if it waits for `until: {impact_detected: true}` or jumps to its `on_impact` phase.
  void notifyImpact(double time);
  // The latest pose of an object the phases refer to (relative_to, object_seen), e.g. from
  // OBJECT_POSE, with its time on the clock of update() (the image time; NaN: unknown, no age
  // check). Returns false (and ignores it) for an object no phase refers to.
  // std::invalid_argument when the rotation is not orthonormal or the translation not finite.
  bool setObjectPose(const std::string& object, const Eigen::Isometry3d& world_from_object,
                     double time = std::numeric_limits<double>::quiet_NaN());
  // Whether some phase refers to `object` (relative_to, object_seen).
  bool tracksObject(const std::string& object) const { return findObject(object) != nullptr; }
  // Why the sequence failed ("" while it has not).
  const std::string& failureReason() const { return failure_reason_; }

  const std::string& phaseName() const;
  int phaseIndex() const { return index_; }
  bool finished() const { return index_ >= static_cast<int>(phases_.size()); }
  bool failed() const { return failed_; }
  int numPhases() const { return static_cast<int>(phases_.size()); }
  const std::vector<Phase>& phases() const { return phases_; }
  // Every phase entered so far with its start time [s].
  const std::vector<std::pair<std::string, double>>& history() const { return history_; }
  // Phases that reached their timeout_s without their criteria (whatever on_timeout then did:
  // next, stay or fail), in order; the run report's verdict counts them.
  const std::vector<std::string>& timedOut() const { return timed_out_; }

 private:
  struct TrackedObject {
    Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
    bool seen = false;
    double time = std::numeric_limits<double>::quiet_NaN();  // of the last pose
    int64_t poses_in_phase = 0;
  };
  // The goals of one phase, parallel to its `tasks`, and the tasks they drive.
  struct PhaseGoals {
    std::vector<std::unique_ptr<TaskGoal>> goals;
  };

  void enter(int index, double time, const Eigen::Ref<const Eigen::VectorXd>& q,
             QpController& controller);
  // Why the phase's objects do not allow it to start ("" when they do).
  std::string checkObjects(const Phase& phase, const PhaseGoals& goals, double time) const;
  bool complete(double time, const QpController& controller);
  bool errorsBelow(double elapsed, const QpController& controller) const;
  void applyReferences(double time, QpController& controller);
  const TrackedObject* findObject(const std::string& name) const;
  GoalContext goalContext(const QpController& controller, const Eigen::VectorXd& q) const;
  // Ends the sequence as failed and makes every task hold where the arm is.
  void fail(const std::string& reason, const Eigen::Ref<const Eigen::VectorXd>& q,
            QpController& controller);

  std::vector<Phase> phases_;
  std::vector<PhaseGoals> goals_;  // per phase
  SequencerLimits limits_;
  int index_ = -1;
  bool failed_ = false;
  double phase_start_ = 0.0;
  double criteria_since_ = -1.0;      // time the criteria started holding, < 0: not holding
  bool impact_in_phase_ = false;      // notifyImpact() since the running phase began
  std::vector<int> on_impact_index_;  // per phase: index of its on_impact phase, -1: none
  model::Data data_;
  Eigen::VectorXd q_;  // the q of the last phase entry (goal context)
  std::vector<std::pair<std::string, double>> history_;
  std::vector<std::string> timed_out_;
  bool timeout_counted_ = false;  // the running phase's timeout is in timed_out_ (on_timeout: stay)
  std::string done_name_ = "done", failed_name_, failure_reason_;
  std::vector<std::pair<std::string, TrackedObject>> objects_;  // the objects phases refer to
};

}  // namespace jolt::control
