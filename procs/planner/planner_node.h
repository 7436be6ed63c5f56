// The planner process logic: the MPC reference governor of seed 000 section 3 (jolt::mpc) at a
// fixed rate on the state time. Each tick it predicts the closed loop "QP controller + robot"
// from ROBOT_STATE and publishes the first constraint-compatible targets (end-effector position
// with the held goal orientation, posture) on TASK_TARGETS for the controller's tasks (eqs.
// (29), (30)), and a PLANNER_STATUS. A bad state or an infeasible MPC re-sends the last safe
// targets and says so in PLANNER_STATUS (STATUS_BAD_STATE / STATUS_INFEASIBLE).
// Mode `passthrough` sends the goal itself every tick: the reactive-QP baseline of the
// governor experiment, through the same channels.
// Tests drive it directly through onState() / onObjectPose() / onControlStatus().
#pragma once

#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>
#include <jolt_msgs/planner_status_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>
#include <jolt_msgs/task_targets_t.hpp>

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/lcmio/bus.h"
#include "jolt/lcmio/heartbeat.h"
#include "jolt/lcmio/state_stream.h"
#include "jolt/model/model.h"
#include "jolt/model/robot_profile.h"
#include "jolt/mpc/governor.h"

namespace jolt::planner {

// The `planner:` section of a scenario config (schema in docs/mpc.md). The closed-loop gains,
// the robot capsules and the sphere obstacles come from the `controller:` section of the same
// file, so the prediction uses the controller's own tasks.
struct PlannerConfig {
  enum class Mode { kGovernor, kPassthrough };
  Mode mode = Mode::kGovernor;
  double rate_hz = 20.0;
  // Lock-step (useLockStepTiming): the first tick is at the first state seq that is a multiple
  // of the tick period in states and at least lockstep_start_s of state time; run() paces a
  // lock-step simulator over SIM_CONTROL so each tick's targets reach the controller before the
  // next state (docs/mpc.md, "Lock-step protocol").
  double lockstep_start_s = 0.2;
  bool lockstep_pace_sim = true;
  std::string pose_task = "ee_pose", posture_task = "posture";
  mpc::GovernorReference goal;
  mpc::GovernorOptions governor;
  mpc::ControllerTaskGains gains;
  int end_effector_frame = -1;
  std::vector<mpc::FrameCapsule> capsules;
  std::vector<mpc::SphereObstacle> obstacles;
  // Parses `root["planner"]` and the controller tasks/collision sections (with the kinds' own
  // configs); `robot` gives the acceleration limits and capsules they leave out. ConfigError
  // naming the key on bad values.
  static PlannerConfig fromConfig(const config::Node& root, const model::Model& model,
                                  const model::RobotProfile& robot = {});
};

class PlannerNode {
 public:
  // Loads the robot model named by `controller.robot_urdf` and builds the governor.
  PlannerNode(const config::Node& root, lcmio::Bus& bus);

  // Targets to publish when a tick is due at this state's time, nothing otherwise. Real time:
  // every 1 / rate_hz of state time, the first state ticks. Lock-step: on the states whose seq
  // is a multiple of K = round(1 / (rate_hz dt_state)) and >= lockstep_start_s of state time
  // (dt_state from consecutive states), each seq once. After a tick, lastStatus() describes it.
  // A bad state (joint count, non-finite) ticks at once with STATUS_BAD_STATE and the last safe
  // targets (nothing if there are none yet). A state the stream guard finds implausible (out of
  // order, time going back, a seq/utime jump, an unconfirmed new session:
  // jolt/lcmio/state_stream.h) is not planned on and counted (rejected_state_<reason>); a new
  // session or a confirmed jump restarts the tick schedule (session_changes, state_resyncs).
  std::optional<jolt_msgs::task_targets_t> onState(const jolt_msgs::robot_state_t& state);
  // Vision: moves the sphere obstacle of the same name (status OK, finite position).
  bool onObjectPose(const jolt_msgs::object_pose_t& pose);
  void onControlStatus(const jolt_msgs::control_status_t& status);

  const jolt_msgs::planner_status_t& lastStatus() const { return status_; }
  const mpc::GovernorResult* lastResult() const;  // governor mode, after a tick
  const PlannerConfig& config() const { return config_; }
  const model::Model& model() const { return *model_; }
  mpc::Governor* governor() { return governor_.get(); }
  const lcmio::Heartbeat& heartbeat() const { return heartbeat_; }
  int64_t ticks() const { return ticks_; }
  bool tickedOnLastState() const { return ticked_; }
  int64_t failedTicks() const { return failed_ticks_; }
  // Lock-step runs: ticks on state seq multiples (see onState) and, in run(), paces the
  // simulator (SIM_CONTROL pause / step) so that the targets computed from tick state k are in
  // the controller's queue before state k + 1: they take effect from state k + 1, whatever the
  // processes' speeds.
  void useLockStepTiming() { lock_step_ = true; }
  // Lock-step: the tick period in states (0 until two consecutive states were seen) and the
  // first seq > `seq` that ticks.
  int64_t tickPeriodStates() const { return period_states_; }
  int64_t nextTickSeq(int64_t seq) const;

  // Subscribes and serves until `stop` is set: publishes TASK_TARGETS and PLANNER_STATUS per
  // tick, HEARTBEAT at 1 Hz.
  void run(const std::atomic<bool>& stop);

 private:
  jolt_msgs::task_targets_t makeTargets(const Eigen::Vector3d& position,
                                        const Eigen::VectorXd& posture, int64_t utime);
  std::optional<jolt_msgs::task_targets_t> resendSafe(int64_t utime, int8_t code,
                                                      const std::string& message);
  bool tickDue(const jolt_msgs::robot_state_t& state);
  void publishSimControl(int8_t command, int32_t steps);
  // Lock-step pacing of the simulator, after this state's targets went out (run()).
  void paceSimulator(const jolt_msgs::robot_state_t& state, bool repeated);

  lcmio::Bus& bus_;
  lcmio::StateStreamGuard stream_;
  std::string state_channel_, targets_channel_, status_channel_, object_channel_,
      control_status_channel_, sim_control_channel_;
  std::unique_ptr<model::Model> model_;
  PlannerConfig config_;
  std::unique_ptr<mpc::Governor> governor_;
  lcmio::Heartbeat heartbeat_;
  jolt_msgs::planner_status_t status_{};
  std::optional<jolt_msgs::task_targets_t> last_safe_;
  int64_t last_tick_utime_ = -1, last_state_utime_ = -1, period_us_ = 50000;
  int64_t ticks_ = 0, failed_ticks_ = 0, seq_ = 0;
  int64_t controller_fallback_cycles_ = 0;
  bool lock_step_ = false;
  // Lock-step tick schedule (seq based) and simulator pacing.
  int64_t last_tick_seq_ = -1, last_state_seq_ = -1, period_states_ = 0, start_seq_ = 0;
  enum class Pacing { kOff, kPauseSent, kPaced };
  Pacing pacing_ = Pacing::kOff;
  bool ticked_ = false;  // the last onState() ticked (a PLANNER_STATUS is due)
};

}  // namespace jolt::planner
