// The controller process logic: answers every ROBOT_STATE with one ROBOT_COMMAND and a
// CONTROL_STATUS. Three laws: `joint_hold` (damped hold with gravity compensation), `qp` (the
// task-space QP of seed 000 section 2 with the scenario sequencer; docs/controller.md) and
// `whole_body` (seed 003 section 2: the same tasks and constraints in the priority levels of a
// hierarchical IK, joint impedance and base admittance; docs/wholebody.md). The whole-body law
// commands the velocity-servoed base joints (robot profile `velocity_servo`) in MODE_VELOCITY.
// Tests drive it directly through onState() / onTargets() / onObjectPose() without a network.
#pragma once

#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/impact_event_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/task_targets_t.hpp>

#include <atomic>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "jolt/config/archive.h"
#include "jolt/config/config.h"
#include "jolt/control/impact_identifier.h"
#include "jolt/control/joint_hold.h"
#include "jolt/control/momentum_observer.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/sequencer.h"
#include "jolt/control/task.h"
#include "jolt/lcmio/bus.h"
#include "jolt/lcmio/heartbeat.h"
#include "jolt/lcmio/state_stream.h"
#include "jolt/model/model.h"
#include "jolt/model/robot_profile.h"
#include "jolt/scene/scene.h"
#include "jolt/wholebody/whole_body_controller.h"
#include "jolt/wholebody/whole_body_ik.h"

namespace jolt::controller {

// The `controller:` section of a scenario config (`qp` and `sequence` are read by the control
// YAML builder).
struct ControllerConfig {
  std::string robot_urdf;  // "": the robot profile's urdf; resolved (config::resolveAssetPath)
  std::string law = "joint_hold";  // "joint_hold" | "qp" | "whole_body"
  control::JointHoldGains hold_gains;
  double stale_state_ms = 20.0;         // real time: reject states older than this (0: off)
  double cycle_budget_us = 1000.0;      // a cycle over this is a deadline miss
  double target_timeout_ms = 200.0;     // TASK_TARGETS older than this (state time) are ignored
  control::TargetLimits target_limits;  // `workspace: {min, max}`: pose targets outside rejected
  // `impact_detection` (optional): generalized momentum observer on the measured state and
  // joint torques (docs/impact.md). Detection when ||r|| rises above the threshold; re-armed
  // once ||r|| fell below rearm_fraction x threshold.
  struct ImpactDetection {
    double gain = 200.0;     // K [1/s], all joints
    double threshold = 5.0;  // [Nm]
    double rearm_fraction = 0.5;
    static constexpr double kMinGain = 1e-3, kMaxGain = 1e5, kMinThreshold = 1e-6,
                            kMaxThreshold = 1e6;
    void Serialize(config::Archive* a) {
      a->Visit("gain", &gain, config::Range(kMinGain, kMaxGain));
      a->Visit("threshold", &threshold, config::Range(kMinThreshold, kMaxThreshold));
      a->Visit("rearm_fraction", &rearm_fraction, config::Range(0.0, 1.0));
    }
  };
  std::optional<ImpactDetection> impact_detection;

  static constexpr double kMaxMilliseconds = 1e6, kMaxBudgetUs = 1e9, kMaxTimeoutMs = 1e9;
  void Serialize(config::Archive* a);
  // `section` with per-joint sizes checked against `nv`; ConfigError naming the key.
  static ControllerConfig fromConfig(const config::Node& section, int nv);
};

// TASK_TARGETS and OBJECT_POSE stamped further than this from the latest state time are
// implausible (a planner or camera on another clock, a forged INT64_MAX that would never
// expire).
inline constexpr int64_t kStampWindowUs = 1'000'000;

class ControllerNode {
 public:
  // Reads `root["controller"]` (ConfigError naming the key on bad values) and loads the model.
  ControllerNode(const config::Node& root, lcmio::Bus& bus);

  // The command answering `state`, or nothing when the state is rejected (counted by reason on
  // the heartbeat: joint_count, non_finite, stale_wall, and the stream plausibility of
  // jolt/lcmio/state_stream.h: out_of_order, stale_utime, seq_jump, utime_jump, new_session).
  // A re-sent state (same session, seq and utime, e.g. the lock-step re-publish) gets the same
  // command again. A new session (simulator restart) or a confirmed jump resynchronises
  // (session_changes, state_resyncs): no torque-rate reference or observer history carries over,
  // and on a new session the sequencer time continues and planner targets are dropped.
  // Never returns a non-finite torque or one beyond the effort limits, nor a base velocity
  // command (whole-body law) that is not finite or beyond the joint velocity limit (clamped).
  std::optional<jolt_msgs::robot_command_t> onState(const jolt_msgs::robot_state_t& state);
  // The same cycle without a copy: the command filled in place (valid until the next call), or
  // nullptr where onState returns none. The 1 kHz loop's entry: no heap allocation after
  // warm-up (tested, the QP law).
  const jolt_msgs::robot_command_t* step(const jolt_msgs::robot_state_t& state);
  // Planner targets for the QP tasks; each bad target (unknown task, wrong size, NaN, pose out
  // of the workspace) is rejected and counted (rejected_target_<reason>), the whole message when
  // its utime is more than kStampWindowUs from the state time (implausible_time). Returns the
  // number accepted.
  int onTargets(const jolt_msgs::task_targets_t& targets);
  // Vision: moves the collision obstacle of the same name (status OK, finite pose, utime within
  // kStampWindowUs of the state time: else rejected_target_object_pose_time).
  bool onObjectPose(const jolt_msgs::object_pose_t& pose);

  const jolt_msgs::control_status_t& lastStatus() const { return status_; }

  // Lock-step: time comes from message stamps only, so the wall-clock staleness checks are off
  // (a state that waited in the queue is still the one the simulator waits an answer for).
  void useLockStepTiming() { config_.stale_state_ms = 0.0; }

  // Subscribes and serves until `stop` is set. Publishes the heartbeat at 1 Hz.
  void run(const std::atomic<bool>& stop);

  const lcmio::Heartbeat& heartbeat() const { return heartbeat_; }
  const model::Model& model() const { return *model_; }
  const ControllerConfig& config() const { return config_; }
  // QP and whole-body laws (their tasks and constraints; nullptr for joint_hold).
  control::QpController* qp() { return qp_.get(); }
  // Whole-body law only (nullptr otherwise).
  const wholebody::WholeBodyController* wholeBody() const { return whole_body_.get(); }
  const control::Sequencer* sequencer() const { return sequencer_.get(); }
  // Impact detection (nullptr when `impact_detection` is absent).
  const control::MomentumObserver* observer() const { return observer_.get(); }
  // Online identification (with impact_detection): nullptr otherwise.
  const control::ImpactIdentifier* identifier() const { return identifier_.get(); }
  // IMPACT_EVENTs published so far and the last one.
  int64_t impactEventCount() const { return impact_events_; }
  const jolt_msgs::impact_event_t& lastImpactEvent() const { return last_impact_event_; }
  int64_t deadlineMisses() const { return deadline_misses_; }

 private:
  // ConfigError when a constraint needs an object (an impact surface attached to it) that no
  // part of the scenario names.
  void checkRequiredObjects(const config::Node& root) const;
  void reject(const std::string& reason, const std::string& detail);
  // A new session or a confirmed jump of the ROBOT_STATE stream (before acting on `state`).
  void resynchronise(const jolt_msgs::robot_state_t& state);
  // Whether a TASK_TARGETS / OBJECT_POSE stamp is within kStampWindowUs of the state time.
  bool plausibleStamp(int64_t utime) const;
  void rejectTarget(const std::string& reason, const std::string& detail);
  bool computeHold(const jolt_msgs::robot_state_t& state, Eigen::VectorXd* tau);
  bool computeQp(const jolt_msgs::robot_state_t& state, Eigen::VectorXd* tau);
  // The whole-body law: torques for the upper body, velocity commands for the base joints.
  bool computeWholeBody(const jolt_msgs::robot_state_t& state, Eigen::VectorXd* tau);
  // Builds the IK levels and the controller from `section["whole_body"]` (ConfigError naming
  // the key: unknown task / constraint, one in two levels or in none).
  void buildWholeBody(const config::Node& section);
  // Whole-body law: the tasks' errors at the measured state (the IK computes them at its
  // reference state).
  void measureTaskErrors();
  // Sequencer, timeouts and planner targets: what both task laws do before computing.
  void advanceTasks(double time, int64_t state_utime);
  void applyTargets(int64_t state_utime);
  void fillQpStatus(const control::ControlResult& result);
  // CONTROL_STATUS task errors (every task's labels and values) and pose targets.
  void fillTaskErrors();
  // CONTROL_STATUS pose_targets: the reference of every task with a pose (Task::referencePose).
  void fillPoseTargets();
  // Phases that ended on their timeout: a stderr line and a heartbeat counter each, and
  // CONTROL_STATUS phase_timeouts.
  void reportTimeouts(double time);
  // A pose reference outside `workspace` (TASK_TARGETS there are rejected; a sequence's own
  // target is not, but it is said, once per phase and task, on stderr and the heartbeat).
  void warnOutsideWorkspace(const std::string& task, const Eigen::Vector3d& position);
  // Feeds the observer with `state`; on a new detection publishes IMPACT_EVENT and tells the
  // sequencer. Runs before the QP cycle of the same state.
  void detectImpact(const jolt_msgs::robot_state_t& state);
  // An identified impact (ImpactIdentifier): every constraint hears it (those whose contact it
  // is may narrow their set) and CONTROL_STATUS carries it with the contact's set.
  void learnFrom(const control::ObservedImpact& impact);

  lcmio::Bus& bus_;
  std::string state_channel_, command_channel_, status_channel_, targets_channel_, object_channel_,
      impact_channel_;
  ControllerConfig config_;
  model::RobotProfile robot_;
  std::optional<scene::Scene> scene_;  // the scenario's declaration (obstacles), if any
  std::unique_ptr<model::Model> model_;
  std::unique_ptr<control::JointHold> hold_;
  std::unique_ptr<control::QpController> qp_;
  std::unique_ptr<control::Sequencer> sequencer_;
  std::unique_ptr<wholebody::WholeBodyIk> ik_;
  std::unique_ptr<wholebody::WholeBodyController> whole_body_;
  std::vector<char> velocity_joints_;           // per joint: commanded in MODE_VELOCITY
  bool whole_body_started_ = false;             // its reference starts at the first state
  Eigen::VectorXd base_velocity_;               // the whole-body law's base velocity command
  std::unique_ptr<model::Data> measured_data_;  // the model at the measured state
  control::ControlContext measured_context_;
  std::unique_ptr<control::MomentumObserver> observer_;
  std::unique_ptr<control::ImpactIdentifier> identifier_;
  control::ExpectedImpact attributed_;  // scratch: the contact a detection is attributed to
  bool impact_armed_ = true;
  int64_t observer_utime_ = -1;  // utime of the last state the observer saw
  int64_t impact_events_ = 0;
  jolt_msgs::impact_event_t last_impact_event_{};
  Eigen::VectorXd tau_measured_, tau_applied_;  // robot_state_t tau_measured, tau_commanded
  lcmio::Heartbeat heartbeat_;
  jolt_msgs::control_status_t status_{};
  jolt_msgs::robot_command_t last_command_{};
  lcmio::StateStreamGuard stream_;
  int64_t last_seq_ = -1;
  int64_t last_utime_ = -1;
  int64_t first_utime_ = -1;
  bool reported_sequence_failure_ = false;
  std::set<std::string> warned_outside_;  // "<phase>/<task>" warned about the workspace
  int64_t rejected_ = 0;
  int64_t deadline_misses_ = 0;
  Eigen::VectorXd q_, qd_, tau_previous_;
  Eigen::VectorXd tau_;                              // this cycle's torque
  Eigen::VectorXd velocity_limits_, effort_limits_;  // the model's, read once
  std::string serving_status_;                       // "serving <state channel>"
  bool has_previous_command_ = false;

  // Planner overrides, by task name (decoded by the task's kind), with the state utime they
  // were computed from.
  struct TargetOverride {
    std::unique_ptr<control::TaskReference> reference;
    int64_t utime = 0;
  };
  std::map<std::string, TargetOverride> target_overrides_;
};

}  // namespace jolt::controller
