#include "planner_node.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "jolt/config/yaml_archive.h"
#include "jolt/control/kinds/collision_avoidance.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/joint_regularisation_task.h"
#include "jolt/control/kinds/posture_task.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/lcmio/channels.h"
#include "jolt/model/algorithms.h"
#include "jolt/scene/scene_config.h"

namespace jolt::planner {
namespace {

constexpr const char* kPlannerName = "mpc_governor";

// The controller's `workspace: {min, max}` (the bounds of the position target).
struct WorkspaceBox {
  Eigen::Vector3d min, max;
  void Serialize(config::Archive* a) {
    a->Visit("min", &min, config::Required());
    a->Visit("max", &max, config::Required());
  }
};

// The `planner:` section (docs/mpc.md); the governor options' defaults are GovernorOptions'.
struct PlannerSection {
  static constexpr double kMinRate = 1.0, kMaxRate = 1000.0;  // [Hz]
  static constexpr double kMaxHorizon = 200, kMinDt = 1e-3, kMaxDt = 1.0;
  static constexpr double kMaxLockstepStart = 1e3, kMaxIterations = 1e6;
  static constexpr double kMinScale = 0.01, kMaxMargin = 1.0, kMinGain = 1e-3, kMaxGain = 1e3;
  static constexpr double kMaxSafety = 1.0, kMinInfluence = 1e-3, kMaxInfluence = 10.0;

  struct Goal {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
    Eigen::VectorXd posture;
    void Serialize(config::Archive* a) {
      a->Visit("position", &position, config::Required());
      a->Visit("orientation", &orientation, config::Required());
      a->Visit("posture", &posture, config::FieldSpec{}.sized(config::Dim::kJoints).required());
    }
  };
  struct Joints {
    mpc::GovernorOptions* options;
    std::optional<Eigen::VectorXd> acceleration_limits;  // default: the robot profile's
    void Serialize(config::Archive* a) {
      a->Visit("acceleration_limits", &acceleration_limits,
               config::FieldSpec{}.sized(config::Dim::kJoints));
      a->Visit("acceleration_scale", &options->acceleration_scale, config::Range(kMinScale, 1.0));
      a->Visit("velocity_scale", &options->velocity_scale, config::Range(kMinScale, 1.0));
      a->Visit("torque_scale", &options->torque_scale, config::Range(kMinScale, 1.0));
      a->Visit("position_margin", &options->position_margin, config::Range(0.0, kMaxMargin));
      a->Visit("position_gain", &options->position_gain, config::Range(kMinGain, kMaxGain));
    }
  };
  struct Distance {
    mpc::GovernorOptions* options;
    std::vector<std::string> capsules, obstacles;  // empty: all of the controller's
    bool enabled = true;
    void Serialize(config::Archive* a) {
      a->Visit("gain", &options->distance_gain, config::Range(kMinGain, kMaxGain));
      a->Visit("safety", &options->distance_safety, config::Range(0.0, kMaxSafety));
      a->Visit("influence", &options->distance_influence,
               config::Range(kMinInfluence, kMaxInfluence));
      a->Visit("capsules", &capsules);
      a->Visit("obstacles", &obstacles);
      a->Visit("enabled", &enabled);
    }
  };
  struct Com {
    mpc::GovernorOptions* options;
    void Serialize(config::Archive* a) {
      options->com_enabled = true;
      a->Visit("enabled", &options->com_enabled);
      a->Visit("normal", &options->com_normal, config::Unit().required());
      a->Visit("offset", &options->com_offset, config::Required());
      a->Visit("safety", &options->com_safety, config::Range(0.0, kMaxSafety));
      a->Visit("gain", &options->com_gain, config::Range(kMinGain, kMaxGain));
    }
  };

  PlannerConfig* config;
  std::string mode = "governor";
  std::string regularisation_task;
  std::optional<double> dt;
  Goal goal;
  std::optional<Joints> joints;
  std::optional<Distance> distance;
  std::optional<Com> com;

  void Serialize(config::Archive* a) {
    mpc::GovernorOptions& options = config->governor;
    a->Visit("mode", &mode, config::OneOf({"governor", "passthrough"}));
    a->Visit("rate_hz", &config->rate_hz, config::Range(kMinRate, kMaxRate));
    a->Visit("pose_task", &config->pose_task, config::NonEmpty());
    a->Visit("posture_task", &config->posture_task, config::NonEmpty());
    a->Visit("regularisation_task", &regularisation_task);
    a->Visit("goal", &goal, config::Required());
    a->Visit("horizon", &options.horizon, config::Range(1, kMaxHorizon));
    a->Visit("dt", &dt, config::Range(kMinDt, kMaxDt));
    a->Visit("weights", &options.weights);
    a->Visit("warm_start", &options.warm_start);
    a->Visit("max_iterations", &options.solver.max_iterations, config::Range(0, kMaxIterations));
    a->Visit("lockstep_start_s", &config->lockstep_start_s, config::Range(0.0, kMaxLockstepStart));
    a->Visit("lockstep_pace_sim", &config->lockstep_pace_sim);
    // Sections whose structs write into the options: present or not, they are visited with
    // the options' defaults.
    Joints joints_section{&options, std::nullopt};
    a->Visit("joints", &joints_section);
    joints = joints_section;
    if (a->present("distance")) {
      Distance distance_section{&options, {}, {}, true};
      a->Visit("distance", &distance_section);
      distance = distance_section;
    }
    if (a->present("com")) {
      Com com_section{&options};
      a->Visit("com", &com_section);
      com = com_section;
    }
  }
};

// The controller's task `name` as the kind `Config`, checked to be of `type`.
template <class Config>
Config controllerTask(const config::Node& tasks, const config::Node& planner,
                      const std::string& key, const std::string& name, const char* type, int nv) {
  const config::Node task = tasks[name];
  if (!task.isDefined()) planner[key].fail("no controller task '" + name + "'");
  if (task.get<std::string>("type") != type) {
    planner[key].fail("controller task '" + name + "' is not of type " + type);
  }
  return config::load<Config>(task, config::Dimensions{nv}, {"type"});
}

// Gains of the controller tasks the closed-loop model reproduces, read with the kinds' own
// configs (so their defaults are the controller's).
mpc::ControllerTaskGains gainsFrom(const config::Node& tasks, const config::Node& planner,
                                   const PlannerConfig& config, const std::string& regularisation,
                                   int nv) {
  mpc::ControllerTaskGains gains;
  const auto pose = controllerTask<control::EndEffectorPoseTaskConfig>(
      tasks, planner, "pose_task", config.pose_task, control::EndEffectorPoseTask::kType, nv);
  gains.pose_stiffness = pose.stiffness;
  gains.pose_damping = pose.dampingOrCritical();
  gains.pose_weight = pose.weight;
  if (pose.selection) gains.pose_weight = gains.pose_weight.cwiseProduct(*pose.selection);
  const auto posture = controllerTask<control::PostureTaskConfig>(
      tasks, planner, "posture_task", config.posture_task, control::PostureTask::kType, nv);
  gains.posture_stiffness = posture.stiffnessOrDefault(nv);
  gains.posture_damping = posture.dampingOrCritical(nv);
  gains.posture_weight = posture.weightOrDefault(nv);
  gains.regularisation_weight = Eigen::VectorXd::Zero(nv);
  if (!regularisation.empty()) {
    const auto task = controllerTask<control::JointRegularisationTaskConfig>(
        tasks, planner, "regularisation_task", regularisation,
        control::JointRegularisationTask::kType, nv);
    gains.regularisation_weight = task.weightOrDefault(nv);
    gains.regularisation_damping = task.damping;
  }
  return gains;
}

// The capsules and sphere obstacles of the controller's `collision` constraint the governor
// models (all, or those planner.distance names).
void collisionShapesFrom(const config::Node& root, const config::Node& collision,
                         const config::Node& distance_node,
                         const PlannerSection::Distance& distance, const model::Model& model,
                         const model::RobotProfile& robot, PlannerConfig* config) {
  if (!collision.isDefined()) return;
  const auto constraint = config::load<control::CollisionAvoidanceConfig>(
      collision, config::Dimensions{model.nv()}, {"type", "enabled", "relaxable"});
  auto wanted = [](const std::vector<std::string>& list, const std::string& name) {
    return list.empty() || std::find(list.begin(), list.end(), name) != list.end();
  };
  std::vector<control::RobotCapsule> capsules;
  try {
    capsules =
        control::robotCapsules(model, constraint.capsuleSpecs(robot), constraint.capsuleField());
  } catch (const control::FieldError& error) {
    control::nodeAtField(collision, error.field()).fail(error.what());
  }
  for (const control::RobotCapsule& capsule : capsules) {
    if (!wanted(distance.capsules, capsule.name)) continue;
    config->capsules.push_back({capsule.name, capsule.frame, capsule.a, capsule.b, capsule.radius});
  }
  const std::optional<scene::Scene> scene = scene::sceneFromConfig(root);
  std::vector<control::ObstacleConfig> obstacles;
  try {
    obstacles = constraint.resolvedObstacles(scene ? &*scene : nullptr);
  } catch (const control::FieldError& error) {
    control::nodeAtField(collision, error.field()).fail(error.what());
  }
  for (const control::ObstacleConfig& obstacle : obstacles) {
    // The governor models spheres.
    if (obstacle.kind != control::Obstacle::Kind::kSphere) continue;
    if (!wanted(distance.obstacles, obstacle.name)) continue;
    config->obstacles.push_back({obstacle.name, {obstacle.center, obstacle.radius}});
  }
  for (const auto& [list, key] :
       {std::pair{&distance.capsules, "capsules"}, std::pair{&distance.obstacles, "obstacles"}}) {
    for (const std::string& name : *list) {
      bool found = false;
      for (const auto& c : config->capsules) found = found || c.name == name;
      for (const auto& o : config->obstacles) found = found || o.name == name;
      if (!found)
        distance_node[key].fail("no controller collision capsule / sphere '" + name + "'");
    }
  }
}

}  // namespace

PlannerConfig PlannerConfig::fromConfig(const config::Node& root, const model::Model& model,
                                        const model::RobotProfile& robot) {
  const config::Node planner = root["planner"];
  if (!planner.isDefined()) root.fail("missing section 'planner'");
  const int nv = model.nv();
  PlannerConfig config;
  PlannerSection section;
  section.config = &config;
  config::load(planner, &section, config::Dimensions{nv});
  mpc::GovernorOptions& options = config.governor;
  config.mode = section.mode == "governor" ? Mode::kGovernor : Mode::kPassthrough;
  options.dt = section.dt ? *section.dt : 1.0 / config.rate_hz;
  config.goal.position = section.goal.position;
  config.goal.orientation = section.goal.orientation;
  config.goal.posture = section.goal.posture;
  if (section.joints->acceleration_limits) {
    options.acceleration_max = *section.joints->acceleration_limits;
  } else if (robot.acceleration_limits) {
    options.acceleration_max = *robot.acceleration_limits;
  } else {
    planner.fail(
        "missing required key 'joints.acceleration_limits' (the robot profile gives none)");
  }

  const config::Node controller = root["controller"];
  if (!controller.isDefined()) root.fail("missing section 'controller' (the governed QP)");
  const config::Node qp = controller["qp"];
  if (!qp.isDefined()) controller.fail("the governor needs the 'qp' law");
  const config::Node tasks = qp["tasks"];
  config.gains = gainsFrom(tasks, planner, config, section.regularisation_task, nv);
  const config::Node pose_task = tasks[config.pose_task];
  try {
    config.end_effector_frame = model.frameId(pose_task.get<std::string>("frame"));
  } catch (const std::out_of_range& error) {
    pose_task["frame"].fail(std::string("unknown frame: ") + error.what());
  }
  if (section.distance && section.distance->enabled) {
    collisionShapesFrom(root, qp["constraints"]["collision"], planner["distance"],
                        *section.distance, model, robot, &config);
  }
  const config::Node workspace = controller["workspace"];
  if (workspace.isDefined()) {
    options.target_min = config::load<WorkspaceBox>(workspace).min;
    options.target_max = config::load<WorkspaceBox>(workspace).max;
  }
  try {
    options.validate(nv);
  } catch (const std::invalid_argument& error) {
    planner.fail(error.what());
  }
  return config;
}

PlannerNode::PlannerNode(const config::Node& root, lcmio::Bus& bus)
    : bus_(bus),
      state_channel_(lcmio::channel(root, "ROBOT_STATE")),
      targets_channel_(lcmio::channel(root, "TASK_TARGETS")),
      status_channel_(lcmio::channel(root, "PLANNER_STATUS")),
      object_channel_(lcmio::channel(root, "OBJECT_POSE")),
      control_status_channel_(lcmio::channel(root, "CONTROL_STATUS")),
      sim_control_channel_(lcmio::channel(root, "SIM_CONTROL")),
      heartbeat_(bus, "planner", lcmio::channel(root, "HEARTBEAT")) {
  if (!root["controller"].isDefined()) root.fail("missing section 'controller'");
  control::ScenarioRobot robot = control::scenarioRobotFromConfig(root);
  model_ = std::move(robot.model);
  config_ = PlannerConfig::fromConfig(root, *model_, robot.profile);
  period_us_ = static_cast<int64_t>(std::llround(1e6 / config_.rate_hz));
  if (config_.mode == PlannerConfig::Mode::kGovernor) {
    governor_ =
        std::make_unique<mpc::Governor>(*model_, config_.end_effector_frame, config_.gains,
                                        config_.governor, config_.capsules, config_.obstacles);
  }
  status_.planner = kPlannerName;
  status_.status = jolt_msgs::planner_status_t::STATUS_IDLE;
  status_.message = "waiting for " + state_channel_;
  status_.horizon = config_.governor.horizon;
}

const mpc::GovernorResult* PlannerNode::lastResult() const {
  return governor_ && ticks_ > 0 ? &governor_->result() : nullptr;
}

jolt_msgs::task_targets_t PlannerNode::makeTargets(const Eigen::Vector3d& position,
                                                   const Eigen::VectorXd& posture, int64_t utime) {
  // Eqs. (29), (30): position targets with zero velocity / acceleration targets (the model's).
  jolt_msgs::task_targets_t targets{};
  targets.utime = utime;
  targets.seq = seq_;
  targets.source = kPlannerName;
  jolt_msgs::task_target_t pose{};
  pose.task = config_.pose_task;
  const Eigen::Quaterniond& q = config_.goal.orientation;
  pose.position = {position.x(), position.y(), position.z(), q.w(), q.x(), q.y(), q.z()};
  pose.num_position = 7;
  pose.velocity.assign(6, 0.0);
  pose.acceleration.assign(6, 0.0);
  pose.num_velocity = 6;
  jolt_msgs::task_target_t joints{};
  joints.task = config_.posture_task;
  joints.position.assign(posture.data(), posture.data() + posture.size());
  joints.num_position = static_cast<int32_t>(posture.size());
  joints.velocity.assign(posture.size(), 0.0);
  joints.acceleration.assign(posture.size(), 0.0);
  joints.num_velocity = joints.num_position;
  targets.targets = {pose, joints};
  targets.num_targets = 2;
  return targets;
}

std::optional<jolt_msgs::task_targets_t> PlannerNode::resendSafe(int64_t utime, int8_t code,
                                                                 const std::string& message) {
  ++failed_ticks_;
  status_.status = code;
  status_.message = message;
  heartbeat_.count(code == jolt_msgs::planner_status_t::STATUS_BAD_STATE ? "bad_state"
                                                                         : "mpc_infeasible");
  heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_DEGRADED, message);
  if (!last_safe_) return std::nullopt;
  jolt_msgs::task_targets_t targets = *last_safe_;
  targets.utime = utime;  // still in force: the controller expires targets by state time
  targets.seq = seq_;
  return targets;
}

int64_t PlannerNode::nextTickSeq(int64_t seq) const {
  if (period_states_ <= 0) return -1;
  const int64_t from = std::max(seq + 1, start_seq_);
  return (from + period_states_ - 1) / period_states_ * period_states_;
}

bool PlannerNode::tickDue(const jolt_msgs::robot_state_t& state) {
  const int64_t previous_seq = last_state_seq_, previous_utime = last_state_utime_;
  last_state_utime_ = state.utime;
  last_state_seq_ = state.seq;
  heartbeat_.setSimUtime(state.utime);
  if (!lock_step_) {
    return last_tick_utime_ < 0 || state.utime - last_tick_utime_ >= period_us_;
  }
  // Lock-step: seq multiples. The state period comes from two consecutive states (the
  // simulator's fixed step), so the schedule is a function of the state stream only.
  if (period_states_ == 0 && previous_seq >= 0 && state.seq > previous_seq &&
      state.utime > previous_utime) {
    const double dt_us = static_cast<double>(state.utime - previous_utime) /
                         static_cast<double>(state.seq - previous_seq);
    period_states_ = std::max<int64_t>(1, std::llround(static_cast<double>(period_us_) / dt_us));
    const int64_t start_states =
        static_cast<int64_t>(std::ceil(config_.lockstep_start_s * 1e6 / dt_us - 1e-9));
    start_seq_ = (start_states + period_states_ - 1) / period_states_ * period_states_;
  }
  return period_states_ > 0 && state.seq > last_tick_seq_ && state.seq >= start_seq_ &&
         state.seq % period_states_ == 0;
}

std::optional<jolt_msgs::task_targets_t> PlannerNode::onState(
    const jolt_msgs::robot_state_t& state) {
  const int nv = model_->nv();
  ticked_ = false;
  auto begin_tick = [&] {
    ticked_ = true;
    status_.seq = ++seq_;
    status_.utime = state.utime;
    status_.iterations = 0;
    status_.solve_time_us = 0.0;
    status_.max_slack = 0.0;
  };
  bool valid = state.num_joints == nv && static_cast<int>(state.q.size()) == nv &&
               static_cast<int>(state.qd.size()) == nv;
  for (int i = 0; valid && i < nv; ++i) {
    valid = std::isfinite(state.q[i]) && std::isfinite(state.qd[i]);
  }
  if (!valid) {
    begin_tick();
    return resendSafe(last_state_utime_ >= 0 ? last_state_utime_ : state.utime,
                      jolt_msgs::planner_status_t::STATUS_BAD_STATE,
                      "bad state: wrong joint count or non-finite values");
  }
  // Stream plausibility (jolt/lcmio/state_stream.h): a state out of order, with time going back
  // or jumping, or of an unconfirmed new session is not planned on (counted); a new session
  // (simulator restart) or a confirmed jump restarts the tick schedule.
  using Verdict = lcmio::StateStreamGuard::Verdict;
  const lcmio::StreamStamp stamp{state.session_id, state.seq, state.utime};
  const Verdict verdict = stream_.check(stamp);
  if (lcmio::StateStreamGuard::isReject(verdict)) {
    heartbeat_.count(std::string("rejected_state_") + lcmio::StateStreamGuard::reasonName(verdict));
    heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_DEGRADED,
                        "rejected state: " + stream_.describe(verdict, stamp));
    return std::nullopt;
  }
  if (verdict == Verdict::kResync && stream_.hasAnchor()) {
    heartbeat_.count(state.session_id != stream_.anchor().session_id ? "session_changes"
                                                                     : "state_resyncs");
    last_tick_utime_ = last_state_utime_ = -1;
    last_tick_seq_ = last_state_seq_ = -1;
    period_states_ = 0;
    start_seq_ = 0;
    pacing_ = Pacing::kOff;  // lock-step: pause and pace the new simulator
  }
  if (verdict != Verdict::kRepeat) stream_.commit(stamp);
  if (!tickDue(state)) return std::nullopt;
  begin_tick();
  last_tick_utime_ = state.utime;
  last_tick_seq_ = state.seq;
  ++ticks_;
  const Eigen::Map<const Eigen::VectorXd> q(state.q.data(), nv), qd(state.qd.data(), nv);

  if (config_.mode == PlannerConfig::Mode::kPassthrough) {
    status_.status = jolt_msgs::planner_status_t::STATUS_OK;
    status_.message = "passthrough: the goal goes to the QP unchanged";
    last_safe_ = makeTargets(config_.goal.position, config_.goal.posture, state.utime);
    return last_safe_;
  }
  try {
    const mpc::GovernorResult& result = governor_->solve(q, qd, config_.goal);
    status_.iterations = result.iterations;
    status_.solve_time_us = result.build_time_us + result.solve_time_us;
    if (result.status != qp::Status::kOptimal) {
      return resendSafe(
          state.utime, jolt_msgs::planner_status_t::STATUS_INFEASIBLE,
          std::string("mpc ") + qp::statusName(result.status) + ": " + result.message);
    }
    status_.max_slack = result.max_slack;
    status_.status = jolt_msgs::planner_status_t::STATUS_OK;
    std::ostringstream message;
    message << "pairs " << result.num_distance_pairs << ", d0 " << result.distance0
            << ", com margin " << result.com_margin0;
    status_.message = message.str();
    heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_READY, "governing");
    last_safe_ = makeTargets(result.position_target, result.posture_target, state.utime);
    return last_safe_;
  } catch (const std::exception& error) {
    return resendSafe(state.utime, jolt_msgs::planner_status_t::STATUS_BAD_STATE,
                      std::string("bad state: ") + error.what());
  }
}

bool PlannerNode::onObjectPose(const jolt_msgs::object_pose_t& pose) {
  if (!governor_ || pose.status != jolt_msgs::object_pose_t::STATUS_OK) return false;
  const Eigen::Vector3d center(pose.position[0], pose.position[1], pose.position[2]);
  if (!center.allFinite()) {
    heartbeat_.count("rejected_object_pose");
    return false;
  }
  return governor_->setObstacleCenter(pose.object_name, center);
}

void PlannerNode::onControlStatus(const jolt_msgs::control_status_t& status) {
  if (status.fallback_active) {
    ++controller_fallback_cycles_;
    heartbeat_.setCounter("controller_fallback_cycles", controller_fallback_cycles_);
  }
}

void PlannerNode::publishSimControl(int8_t command, int32_t steps) {
  jolt_msgs::sim_control_t control{};
  control.utime = last_state_utime_;
  control.command = command;
  control.num_steps = steps;
  control.orientation[0] = 1.0;
  bus_.publish(sim_control_channel_, control);
}

void PlannerNode::paceSimulator(const jolt_msgs::robot_state_t& state, bool repeated) {
  // Lock-step protocol (docs/mpc.md): the simulator holds at every tick state k (SIM_CONTROL
  // step grants) until this process has published the targets computed from k; they leave on
  // the same socket before the step grant, so the controller receives them before state k + 1.
  // Start: PAUSE on the first state; the simulator then holds at some seq j and re-publishes
  // it (lockstep_republish_ms); from j we grant the steps to the first tick seq. States before
  // the first tick carry the controller's own targets (hold the start pose), so j does not
  // change the stream as long as j < the first tick seq (else counted: lockstep_late_start).
  using jolt_msgs::sim_control_t;
  switch (pacing_) {
    case Pacing::kOff:
      publishSimControl(sim_control_t::COMMAND_PAUSE, 0);
      pacing_ = Pacing::kPauseSent;
      heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_READY, "lock-step: pausing the simulator");
      return;
    case Pacing::kPauseSent: {
      if (!repeated || period_states_ <= 0) return;  // a second copy: the simulator holds
      const int64_t next = nextTickSeq(state.seq);
      if (last_tick_seq_ >= 0) heartbeat_.count("lockstep_late_start");
      publishSimControl(sim_control_t::COMMAND_STEP, static_cast<int32_t>(next - state.seq));
      pacing_ = Pacing::kPaced;
      heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_READY, "lock-step: pacing the simulator");
      return;
    }
    case Pacing::kPaced:
      if (ticked_ && last_tick_seq_ == state.seq && !repeated) {  // a scheduled tick
        publishSimControl(sim_control_t::COMMAND_STEP,
                          static_cast<int32_t>(nextTickSeq(state.seq) - state.seq));
      }
      return;
  }
}

void PlannerNode::run(const std::atomic<bool>& stop) {
  bus_.subscribe<jolt_msgs::robot_state_t>(
      state_channel_,
      [this](const jolt_msgs::robot_state_t& state, const lcmio::ReceiveInfo&) {
        const bool repeated = state.seq == last_state_seq_;
        const std::optional<jolt_msgs::task_targets_t> targets = onState(state);
        if (targets) bus_.publish(targets_channel_, *targets);
        if (ticked_) bus_.publish(status_channel_, status_);
        if (lock_step_ && config_.lockstep_pace_sim) paceSimulator(state, repeated);
      },
      lcmio::robotLimits(model_->nv()));
  bus_.subscribe<jolt_msgs::object_pose_t>(
      object_channel_, [this](const jolt_msgs::object_pose_t& pose, const lcmio::ReceiveInfo&) {
        onObjectPose(pose);
      });
  bus_.subscribe<jolt_msgs::control_status_t>(
      control_status_channel_, [this](const jolt_msgs::control_status_t& status,
                                      const lcmio::ReceiveInfo&) { onControlStatus(status); });
  heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_READY, "waiting for " + state_channel_);
  while (!stop.load()) {
    bus_.handleOnce(std::chrono::milliseconds(50));
    heartbeat_.setCounter("ticks", ticks_);
    heartbeat_.setCounter("failed_ticks", failed_ticks_);
    heartbeat_.tick();
  }
  heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_STOPPING, "stopping");
}

}  // namespace jolt::planner
