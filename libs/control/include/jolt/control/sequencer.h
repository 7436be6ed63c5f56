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
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/trajectory.h"

namespace jolt::control {

// A posture goal from inverse kinematics (posture task `ik:`): the joint positions that put the
// frame of `pose_task` at the pose (object frame when relative_to is set), solved when the
// phase begins from `seed` (also the null-space preference).
struct IkGoal {
  std::string pose_task;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  std::string relative_to;
  Eigen::VectorXd seed;
};

struct PhaseTaskSetting {
  std::string task;
  std::optional<double> weight;
  std::optional<Eigen::Vector3d> position;  // ee_pose target
  std::optional<Eigen::Quaterniond> orientation;
  std::optional<Eigen::VectorXd> posture;   // posture target
  std::optional<IkGoal> ik;                 // posture target from inverse kinematics
  std::optional<Eigen::Vector3d> velocity;  // ee_velocity target
  std::optional<Eigen::Vector3d> force;     // contact_force target
  double duration_s = -1.0;                 // < 0: derived from the speed limits
  // "" = world; else the tracked object whose frame the pose/velocity target and the task axes
  // are expressed in (resolved when the phase begins).
  std::string relative_to;
};

struct CompletionCriteria {
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();
  std::string pose_task;                 // the pose task whose errors the thresholds refer to
  double position_error_below = kUnset;  // [m]
  double orientation_error_below_deg = kUnset;  // [deg]
  double elapsed_s = kUnset;                    // done after this long in the phase
  // Done once an impact was detected in this phase (Sequencer::notifyImpact, from the
  // momentum observer: measured signals only).
  bool impact_detected = false;
  // Done once a pose of this object arrived during the phase (Sequencer::setObjectPose).
  std::string object_seen;
  double settle_s = 0.0;  // criteria must hold this long
  double timeout_s = std::numeric_limits<double>::infinity();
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

struct SequencerLimits {
  double max_linear_speed = 0.25;  // [m/s] peak, for derived durations
  double max_angular_speed = 1.0;  // [rad/s] peak
  double max_joint_speed = 0.5;    // [rad/s] peak, posture trajectories
  double min_duration = 0.5;       // [s]
  // Oldest object pose a phase may latch a relative_to target from [s] (older: the phase fails).
  double max_object_age = 0.5;
};

class Sequencer {
 public:
  // Checks the phases against the controller's tasks (names, kinds) and contacts.
  Sequencer(std::vector<Phase> phases, const QpController& controller, SequencerLimits limits = {});
  // Parses `sequence` (a list of phases); ConfigError naming the key on bad values.
  static Sequencer fromConfig(const config::Node& sequence, const QpController& controller,
                              SequencerLimits limits = {});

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
  // Whether some phase refers to `object` (relative_to or object_seen).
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

 private:
  struct TrackedObject {
    Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
    bool seen = false;
    double time = std::numeric_limits<double>::quiet_NaN();  // of the last pose
    int64_t poses_in_phase = 0;
  };

  void enter(int index, double time, const Eigen::Ref<const Eigen::VectorXd>& q,
             QpController& controller);
  bool complete(double time, const QpController& controller);
  void applyReferences(double time, QpController& controller);
  const TrackedObject* findObject(const std::string& name) const;
  // Ends the sequence as failed and makes every task hold where the arm is.
  void fail(const std::string& reason, const Eigen::Ref<const Eigen::VectorXd>& q,
            QpController& controller);

  std::vector<Phase> phases_;
  SequencerLimits limits_;
  int index_ = -1;
  bool failed_ = false;
  double phase_start_ = 0.0;
  double criteria_since_ = -1.0;      // time the criteria started holding, < 0: not holding
  bool impact_in_phase_ = false;      // notifyImpact() since the running phase began
  std::vector<int> on_impact_index_;  // per phase: index of its on_impact phase, -1: none
  // Trajectories of the running phase, parallel to its `tasks`.
  std::vector<std::optional<PoseTrajectory>> pose_trajectories_;
  std::vector<std::optional<JointTrajectory>> joint_trajectories_;
  model::Data data_;
  std::vector<std::pair<std::string, double>> history_;
  std::string done_name_ = "done", failed_name_, failure_reason_;
  std::vector<std::pair<std::string, TrackedObject>> objects_;  // the objects phases refer to
  Eigen::VectorXd joint_position_, joint_velocity_, joint_acceleration_;
};

}  // namespace jolt::control
