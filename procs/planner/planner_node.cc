#include "planner_node.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "jolt/lcmio/channels.h"
#include "jolt/model/algorithms.h"

namespace jolt::planner {
namespace {

constexpr const char* kPlannerName = "mpc_governor";

Eigen::VectorXd toEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::Vector3d vector3(const config::Node& node, const std::string& key) {
  const std::vector<double> v = node.getVector(key, 3);
  return {v[0], v[1], v[2]};
}

// A scalar or `size` numbers >= 0, as the controller config reads them (controller_config.cc).
Eigen::VectorXd scalarOrVector(const config::Node& node, const std::string& key, int size,
                               double fallback) {
  const config::Node child = node[key];
  if (!child.isDefined()) return Eigen::VectorXd::Constant(size, fallback);
  Eigen::VectorXd values = child.isSequence() ? toEigen(node.getVector(key, size))
                                              : Eigen::VectorXd::Constant(size, child.as<double>());
  if (!values.allFinite() || (values.array() < 0.0).any()) child.fail("expected values >= 0");
  return values;
}

// The controller's task of `name`, checked to be of `type`.
config::Node controllerTask(const config::Node& tasks, const config::Node& planner,
                            const std::string& key, const std::string& name,
                            const std::string& type) {
  const config::Node task = tasks[name];
  if (!task.isDefined()) planner[key].fail("no controller task '" + name + "'");
  if (task.get<std::string>("type") != type) {
    planner[key].fail("controller task '" + name + "' is not of type " + type);
  }
  return task;
}

// Gains of the controller tasks the closed-loop model reproduces (same defaults as
// jolt::control::buildQpController: stiffness 100 / 10, damping 2 sqrt(K), weights 1, 1e-3).
mpc::ControllerTaskGains gainsFrom(const config::Node& tasks, const config::Node& planner,
                                   const PlannerConfig& config, const std::string& regularisation,
                                   int nv) {
  mpc::ControllerTaskGains gains;
  const config::Node pose =
      controllerTask(tasks, planner, "pose_task", config.pose_task, "ee_pose");
  gains.pose_stiffness = scalarOrVector(pose, "stiffness", 6, 100.0);
  gains.pose_damping = pose.has("damping")
                           ? scalarOrVector(pose, "damping", 6, 0.0)
                           : Eigen::VectorXd(2.0 * gains.pose_stiffness.cwiseSqrt());
  gains.pose_weight = scalarOrVector(pose, "weight", 6, 1.0);
  if (pose.has("selection")) {
    gains.pose_weight = gains.pose_weight.cwiseProduct(toEigen(pose.getVector("selection", 6)));
  }
  const config::Node posture =
      controllerTask(tasks, planner, "posture_task", config.posture_task, "posture");
  gains.posture_stiffness = scalarOrVector(posture, "stiffness", nv, 10.0);
  gains.posture_damping = posture.has("damping")
                              ? scalarOrVector(posture, "damping", nv, 0.0)
                              : Eigen::VectorXd(2.0 * gains.posture_stiffness.cwiseSqrt());
  gains.posture_weight = scalarOrVector(posture, "weight", nv, 1.0);
  gains.regularisation_weight = Eigen::VectorXd::Zero(nv);
  if (!regularisation.empty()) {
    const config::Node task = controllerTask(tasks, planner, "regularisation_task", regularisation,
                                             "joint_regularisation");
    gains.regularisation_weight = scalarOrVector(task, "weight", nv, 1e-3);
    gains.regularisation_damping = task.getInRange("damping", 0, 1e6, 0.0);
  }
  return gains;
}

void collisionShapesFrom(const config::Node& collision, const config::Node& distance,
                         const model::Model& model, PlannerConfig* config) {
  if (!collision.isDefined()) return;
  std::vector<std::string> wanted_capsules, wanted_obstacles;
  if (distance.has("capsules")) wanted_capsules = distance.getStrings("capsules");
  if (distance.has("obstacles")) wanted_obstacles = distance.getStrings("obstacles");
  auto wanted = [](const std::vector<std::string>& list, const std::string& name) {
    return list.empty() || std::find(list.begin(), list.end(), name) != list.end();
  };
  const config::Node capsules = collision["capsules"];
  for (size_t i = 0; capsules.isDefined() && i < capsules.size(); ++i) {
    const config::Node node = capsules[i];
    mpc::FrameCapsule capsule;
    capsule.name = node.get<std::string>("name");
    if (!wanted(wanted_capsules, capsule.name)) continue;
    try {
      capsule.frame = model.frameId(node.get<std::string>("frame"));
    } catch (const std::out_of_range& error) {
      node["frame"].fail(std::string("unknown frame: ") + error.what());
    }
    capsule.a = vector3(node, "a");
    capsule.b = vector3(node, "b");
    capsule.radius = node.getInRange("radius", 0.0, 10.0);
    config->capsules.push_back(capsule);
  }
  const config::Node obstacles = collision["obstacles"];
  for (size_t i = 0; obstacles.isDefined() && i < obstacles.size(); ++i) {
    const config::Node node = obstacles[i];
    if (node.get<std::string>("type") != "sphere") continue;  // the governor models spheres
    mpc::SphereObstacle sphere;
    sphere.name = node.get<std::string>("name");
    if (!wanted(wanted_obstacles, sphere.name)) continue;
    sphere.sphere.center = vector3(node, "center");
    sphere.sphere.radius = node.getInRange("radius", 0.0, 10.0);
    config->obstacles.push_back(sphere);
  }
  for (const auto& [list, key] :
       {std::pair{&wanted_capsules, "capsules"}, std::pair{&wanted_obstacles, "obstacles"}}) {
    for (const std::string& name : *list) {
      bool found = false;
      for (const auto& c : config->capsules) found = found || c.name == name;
      for (const auto& o : config->obstacles) found = found || o.name == name;
      if (!found) distance[key].fail("no controller collision capsule / sphere '" + name + "'");
    }
  }
}

}  // namespace

PlannerConfig PlannerConfig::fromConfig(const config::Node& root, const model::Model& model) {
  const config::Node planner = root["planner"];
  if (!planner.isDefined()) root.fail("missing section 'planner'");
  planner.checkKeys({"mode", "rate_hz", "pose_task", "posture_task", "regularisation_task", "goal",
                     "horizon", "dt", "weights", "joints", "distance", "com", "warm_start",
                     "max_iterations", "lockstep_start_s", "lockstep_pace_sim"});
  const int nv = model.nv();
  PlannerConfig config;
  config.mode = planner.getChoice("mode", {"governor", "passthrough"}, "governor") == "governor"
                    ? Mode::kGovernor
                    : Mode::kPassthrough;
  config.rate_hz = planner.getInRange("rate_hz", 1.0, 1000.0, 20.0);
  config.lockstep_start_s = planner.getInRange("lockstep_start_s", 0.0, 1e3, 0.2);
  config.lockstep_pace_sim = planner.get<bool>("lockstep_pace_sim", true);
  config.pose_task = planner.get<std::string>("pose_task", "ee_pose");
  config.posture_task = planner.get<std::string>("posture_task", "posture");
  const std::string regularisation = planner.get<std::string>("regularisation_task", "");

  const config::Node controller = root["controller"];
  if (!controller.isDefined()) root.fail("missing section 'controller' (the governed QP)");
  const config::Node qp = controller["qp"];
  if (!qp.isDefined()) controller.fail("the governor needs the 'qp' law");
  const config::Node tasks = qp["tasks"];
  config.gains = gainsFrom(tasks, planner, config, regularisation, nv);
  const config::Node pose_task = tasks[config.pose_task];
  try {
    config.end_effector_frame = model.frameId(pose_task.get<std::string>("frame"));
  } catch (const std::out_of_range& error) {
    pose_task["frame"].fail(std::string("unknown frame: ") + error.what());
  }

  const config::Node goal = planner["goal"];
  if (!goal.isDefined()) planner.fail("missing required key 'goal'");
  goal.checkKeys({"position", "orientation", "posture"});
  config.goal.position = vector3(goal, "position");
  const std::vector<double> w = goal.getVector("orientation", 4);
  config.goal.orientation = Eigen::Quaterniond(w[0], w[1], w[2], w[3]);
  if (!(config.goal.orientation.norm() > 1e-6)) goal["orientation"].fail("zero quaternion");
  config.goal.orientation.normalize();
  config.goal.posture = toEigen(goal.getVector("posture", nv));

  mpc::GovernorOptions& options = config.governor;
  options.horizon = static_cast<int>(planner.getInRange("horizon", 1, 200, 10));
  options.dt = planner.getInRange("dt", 1e-3, 1.0, 1.0 / config.rate_hz);
  options.warm_start = planner.get<bool>("warm_start", true);
  options.solver.max_iterations = static_cast<int>(planner.getInRange("max_iterations", 0, 1e6, 0));
  const config::Node weights = planner["weights"];
  if (weights.isDefined()) {
    weights.checkKeys({"target_position", "target_posture", "state_position", "state_posture",
                       "velocity_jump", "terminal_position", "terminal_velocity", "slack_quadratic",
                       "slack_linear"});
    mpc::GovernorWeights& g = options.weights;
    g.target_position = weights.getInRange("target_position", 1e-9, 1e12, g.target_position);
    g.target_posture = weights.getInRange("target_posture", 1e-9, 1e12, g.target_posture);
    g.state_position = weights.getInRange("state_position", 0, 1e12, g.state_position);
    g.state_posture = weights.getInRange("state_posture", 0, 1e12, g.state_posture);
    g.velocity_jump = weights.getInRange("velocity_jump", 0, 1e12, g.velocity_jump);
    g.terminal_position = weights.getInRange("terminal_position", 0, 1e12, g.terminal_position);
    g.terminal_velocity = weights.getInRange("terminal_velocity", 0, 1e12, g.terminal_velocity);
    g.slack_quadratic = weights.getInRange("slack_quadratic", 1e-9, 1e15, g.slack_quadratic);
    g.slack_linear = weights.getInRange("slack_linear", 0, 1e15, g.slack_linear);
  }
  const config::Node joints = planner["joints"];
  if (!joints.isDefined()) planner.fail("missing required key 'joints' (acceleration_limits)");
  joints.checkKeys({"acceleration_limits", "acceleration_scale", "velocity_scale", "torque_scale",
                    "position_margin", "position_gain"});
  options.acceleration_max = toEigen(joints.getVector("acceleration_limits", nv));
  options.acceleration_scale = joints.getInRange("acceleration_scale", 0.01, 1.0, 0.9);
  options.velocity_scale = joints.getInRange("velocity_scale", 0.01, 1.0, 0.8);
  options.torque_scale = joints.getInRange("torque_scale", 0.01, 1.0, 0.9);
  options.position_margin = joints.getInRange("position_margin", 0.0, 1.0, 0.05);
  options.position_gain = joints.getInRange("position_gain", 1e-3, 1e3, 5.0);
  const config::Node distance = planner["distance"];
  if (distance.isDefined()) {
    distance.checkKeys({"gain", "safety", "influence", "capsules", "obstacles", "enabled"});
    options.distance_gain = distance.getInRange("gain", 1e-3, 1e3, options.distance_gain);
    options.distance_safety = distance.getInRange("safety", 0.0, 1.0, options.distance_safety);
    options.distance_influence =
        distance.getInRange("influence", 1e-3, 10.0, options.distance_influence);
    if (distance.get<bool>("enabled", true)) {
      collisionShapesFrom(qp["constraints"]["collision"], distance, model, &config);
    }
  }
  const config::Node com = planner["com"];
  if (com.isDefined()) {
    com.checkKeys({"normal", "offset", "safety", "gain", "enabled"});
    options.com_enabled = com.get<bool>("enabled", true);
    options.com_normal = vector3(com, "normal");
    if (!(options.com_normal.norm() > 1e-9)) com["normal"].fail("zero normal");
    options.com_normal.normalize();
    options.com_offset = com.get<double>("offset");
    options.com_safety = com.getInRange("safety", 0.0, 1.0, 0.0);
    options.com_gain = com.getInRange("gain", 1e-3, 1e3, options.com_gain);
  }
  const config::Node workspace = controller["workspace"];
  if (workspace.isDefined()) {
    options.target_min = vector3(workspace, "min");
    options.target_max = vector3(workspace, "max");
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
  const config::Node controller = root["controller"];
  if (!controller.isDefined()) root.fail("missing section 'controller'");
  const std::string urdf = config::resolveAssetPath(controller.get<std::string>("robot_urdf"));
  try {
    model_ = std::make_unique<model::Model>(model::Model::fromUrdfFile(urdf));
  } catch (const std::exception& error) {
    controller["robot_urdf"].fail(std::string("cannot load the robot model: ") + error.what());
  }
  config_ = PlannerConfig::fromConfig(root, *model_);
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
      state_channel_, [this](const jolt_msgs::robot_state_t& state, const lcmio::ReceiveInfo&) {
        const bool repeated = state.seq == last_state_seq_;
        const std::optional<jolt_msgs::task_targets_t> targets = onState(state);
        if (targets) bus_.publish(targets_channel_, *targets);
        if (ticked_) bus_.publish(status_channel_, status_);
        if (lock_step_ && config_.lockstep_pace_sim) paceSimulator(state, repeated);
      });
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
