#include "controller_node.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "jolt/control/constraints.h"
#include "jolt/control/controller_config.h"
#include "jolt/control/impact.h"
#include "jolt/lcmio/channels.h"

namespace jolt::controller {

ControllerConfig ControllerConfig::fromConfig(const config::Node& section, int nv_hint) {
  section.checkKeys({"robot_urdf", "law", "joint_hold", "qp", "sequence", "stale_state_ms",
                     "cycle_budget_us", "target_timeout_ms", "workspace", "impact_detection"});
  ControllerConfig config;
  config.robot_urdf = config::resolveAssetPath(section.get<std::string>("robot_urdf"));
  config.law = section.getChoice("law", {"joint_hold", "qp"}, "joint_hold");
  const config::Node hold = section["joint_hold"];
  hold.checkKeys({"stiffness", "damping"});
  const std::vector<double> stiffness = hold.getVector("stiffness", nv_hint);
  const std::vector<double> damping = hold.getVector("damping", nv_hint);
  for (size_t i = 0; i < stiffness.size(); ++i) {
    if (stiffness[i] < 0) hold["stiffness"][i].fail("stiffness must be >= 0");
  }
  for (size_t i = 0; i < damping.size(); ++i) {
    if (damping[i] < 0) hold["damping"][i].fail("damping must be >= 0");
  }
  config.hold_gains.stiffness =
      Eigen::Map<const Eigen::VectorXd>(stiffness.data(), stiffness.size());
  config.hold_gains.damping = Eigen::Map<const Eigen::VectorXd>(damping.data(), damping.size());
  config.stale_state_ms = section.getInRange("stale_state_ms", 0.0, 1e6, config.stale_state_ms);
  config.cycle_budget_us = section.getInRange("cycle_budget_us", 1.0, 1e9, config.cycle_budget_us);
  config.target_timeout_ms =
      section.getInRange("target_timeout_ms", 0.0, 1e9, config.target_timeout_ms);
  const config::Node workspace = section["workspace"];
  if (workspace.isDefined()) {
    workspace.checkKeys({"min", "max"});
    const std::vector<double> lo = workspace.getVector("min", 3);
    const std::vector<double> hi = workspace.getVector("max", 3);
    config.workspace_min = Eigen::Vector3d(lo[0], lo[1], lo[2]);
    config.workspace_max = Eigen::Vector3d(hi[0], hi[1], hi[2]);
    if ((config.workspace_min.array() >= config.workspace_max.array()).any()) {
      workspace.fail("workspace min must be below max on every axis");
    }
  }
  const config::Node detection = section["impact_detection"];
  if (detection.isDefined()) {
    detection.checkKeys({"gain", "threshold", "rearm_fraction"});
    config.impact_detection = true;
    config.observer_gain = detection.getInRange("gain", 1e-3, 1e5, config.observer_gain);
    config.observer_threshold =
        detection.getInRange("threshold", 1e-6, 1e6, config.observer_threshold);
    config.observer_rearm_fraction =
        detection.getInRange("rearm_fraction", 0.0, 1.0, config.observer_rearm_fraction);
  }
  if (config.law == "qp" && !section["qp"].isDefined()) {
    section.fail("law 'qp' needs a 'qp' section");
  }
  return config;
}

ControllerNode::ControllerNode(const config::Node& root, lcmio::Bus& bus)
    : bus_(bus),
      state_channel_(lcmio::channel(root, "ROBOT_STATE")),
      command_channel_(lcmio::channel(root, "ROBOT_COMMAND")),
      status_channel_(lcmio::channel(root, "CONTROL_STATUS")),
      targets_channel_(lcmio::channel(root, "TASK_TARGETS")),
      object_channel_(lcmio::channel(root, "OBJECT_POSE")),
      impact_channel_(lcmio::channel(root, "IMPACT_EVENT")),
      heartbeat_(bus, "controller", lcmio::channel(root, "HEARTBEAT")) {
  const config::Node section = root["controller"];
  if (!section.isDefined()) root.fail("missing section 'controller'");
  // Read once without sizes to find the URDF, then check the gains against the model's size.
  const std::string urdf = config::resolveAssetPath(section.get<std::string>("robot_urdf"));
  try {
    model_ = std::make_unique<model::Model>(model::Model::fromUrdfFile(urdf));
  } catch (const std::exception& error) {
    section["robot_urdf"].fail(std::string("cannot load the robot model: ") + error.what());
  }
  config_ = ControllerConfig::fromConfig(section, model_->nv());
  hold_ = std::make_unique<control::JointHold>(*model_, config_.hold_gains);
  const int nv = model_->nv();
  q_.resize(nv);
  qd_.resize(nv);
  tau_previous_.setZero(nv);
  tau_measured_.setZero(nv);
  if (config_.impact_detection) {
    observer_ = std::make_unique<control::MomentumObserver>(
        *model_, Eigen::VectorXd::Constant(nv, config_.observer_gain), config_.observer_threshold);
  }
  if (config_.law == "qp") {
    qp_ = control::buildQpController(*model_, section["qp"], config_.hold_gains);
    const config::Node sequence = section["sequence"];
    if (sequence.isDefined()) {
      sequencer_ = std::make_unique<control::Sequencer>(control::Sequencer::fromConfig(
          sequence, *qp_, control::sequencerLimitsFromConfig(section["qp"])));
    }
    checkAttachedObjects(root);
    status_.phase = "idle";
    status_.qp_message = "waiting for " + state_channel_;
  } else {
    status_.phase = "hold";
    status_.qp_message = "joint_hold law: no QP";
  }
  status_.qp_status = jolt_msgs::control_status_t::QP_NOT_RUN;
}

void ControllerNode::checkAttachedObjects(const config::Node& root) const {
  // An impact surface attached to an object nobody names never becomes known, which would
  // silently leave the impact-aware rows off (a typo: `object: Box`). Known objects: those
  // the sequence refers to, the collision obstacles and the scenario's vision objects.
  const config::Node contacts = root["controller"]["qp"]["constraints"]["impact"]["contacts"];
  if (!contacts.isSequence()) return;
  std::vector<std::string> known;
  const config::Node vision_objects = root["vision"]["objects"];
  if (vision_objects.isSequence()) {
    for (size_t i = 0; i < vision_objects.size(); ++i) {
      known.push_back(vision_objects[i].get<std::string>("name", ""));
    }
  }
  const config::Node obstacles = root["controller"]["qp"]["constraints"]["collision"]["obstacles"];
  if (obstacles.isSequence()) {
    for (size_t i = 0; i < obstacles.size(); ++i) {
      known.push_back(obstacles[i].get<std::string>("name", ""));
    }
  }
  for (size_t i = 0; i < contacts.size(); ++i) {
    if (!contacts[i].has("object")) continue;
    const std::string object = contacts[i].get<std::string>("object");
    const bool tracked = sequencer_ && sequencer_->tracksObject(object);
    if (tracked || std::find(known.begin(), known.end(), object) != known.end()) continue;
    std::string why = "'" + object + "' is named by no phase (relative_to, object_seen),";
    why += " obstacle or vision object: its surface would never be known";
    contacts[i]["object"].fail(why);
  }
}

void ControllerNode::reject(const std::string& reason, const std::string& detail) {
  ++rejected_;
  status_.rejected_messages = rejected_ + bus_.totalDecodeFailures();
  heartbeat_.count("rejected_state_" + reason);
  heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_DEGRADED, "rejected state: " + detail);
}

void ControllerNode::rejectTarget(const std::string& reason, const std::string& detail) {
  ++rejected_;
  status_.rejected_messages = rejected_ + bus_.totalDecodeFailures();
  heartbeat_.count("rejected_target_" + reason);
  heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_DEGRADED, "rejected target: " + detail);
}

bool ControllerNode::computeHold(const jolt_msgs::robot_state_t& state, Eigen::VectorXd* tau) {
  try {
    *tau = hold_->torque(q_, qd_);
  } catch (const std::invalid_argument& error) {
    reject("non_finite", error.what());
    return false;
  }
  status_.phase = "hold";
  status_.qp_status = jolt_msgs::control_status_t::QP_NOT_RUN;
  status_.fallback_active = false;
  status_.solve_time_us = 0.0;
  status_.num_tasks = 1;
  status_.task_names = {"joint_hold"};
  status_.task_errors = {(hold_->holdPosture() - q_).norm()};
  status_.num_active = 0;
  status_.active_rows.clear();
  (void)state;
  return true;
}

namespace {
int8_t statusCode(qp::Status status) {
  switch (status) {
    case qp::Status::kOptimal:
      return jolt_msgs::control_status_t::QP_OPTIMAL;
    case qp::Status::kInfeasible:
      return jolt_msgs::control_status_t::QP_INFEASIBLE;
    case qp::Status::kIterationLimit:
      return jolt_msgs::control_status_t::QP_ITERATION_LIMIT;
    case qp::Status::kInvalidInput:
      return jolt_msgs::control_status_t::QP_INVALID_INPUT;
  }
  return jolt_msgs::control_status_t::QP_INVALID_INPUT;
}
}  // namespace

void ControllerNode::applyTargets(int64_t state_utime) {
  const int64_t timeout_us = static_cast<int64_t>(config_.target_timeout_ms * 1000.0);
  // Stamped ahead of the state time by more than the window (INT64_MAX): never fresh.
  auto fresh = [&](int64_t utime) {
    return state_utime - utime <= timeout_us && utime - state_utime <= kStampWindowUs;
  };
  for (const auto& [name, target] : pose_overrides_) {
    if (fresh(target.utime))
      qp_->taskAs<control::EndEffectorPoseTask>(name)->setReference(target.reference);
  }
  for (const auto& [name, target] : posture_overrides_) {
    if (fresh(target.utime)) {
      qp_->taskAs<control::PostureTask>(name)->setReference(target.position, target.velocity,
                                                            target.acceleration);
    }
  }
  for (const auto& [name, target] : velocity_overrides_) {
    if (fresh(target.utime)) {
      qp_->taskAs<control::EndEffectorVelocityTask>(name)->setReference(target.velocity,
                                                                        target.acceleration);
    }
  }
}

void ControllerNode::fillQpStatus(const control::ControlResult& result) {
  status_.phase = sequencer_ ? sequencer_->phaseName() : "qp";
  status_.qp_status = statusCode(result.status);
  status_.qp_message = result.message;
  status_.fallback_active = result.fallback_active;
  status_.iterations = result.iterations;
  status_.solve_time_us = result.solve_time_us;
  status_.active_rows.clear();
  for (const std::string* row : result.active_rows) status_.active_rows.push_back(*row);
  status_.num_active = static_cast<int32_t>(status_.active_rows.size());
  status_.task_names.clear();
  status_.task_errors.clear();
  for (const auto& task : qp_->tasks()) {
    for (size_t i = 0; i < task->errorLabels().size(); ++i) {
      status_.task_names.push_back(task->errorLabels()[i]);
      status_.task_errors.push_back(task->errorValues()[i]);
    }
  }
  status_.num_tasks = static_cast<int32_t>(status_.task_names.size());
}

void ControllerNode::detectImpact(const jolt_msgs::robot_state_t& state) {
  const int nv = model_->nv();
  if (static_cast<int>(state.tau_measured.size()) != nv) return;  // no torque sensor
  for (int i = 0; i < nv; ++i) tau_measured_[i] = state.tau_measured[i];
  const double dt =
      observer_utime_ >= 0 ? 1e-6 * static_cast<double>(state.utime - observer_utime_) : 0.0;
  observer_utime_ = state.utime;
  const Eigen::VectorXd& residual = observer_->update(q_, qd_, tau_measured_, dt);
  const double norm = residual.norm();
  if (!impact_armed_) {
    impact_armed_ = norm < config_.observer_rearm_fraction * config_.observer_threshold;
    return;
  }
  if (!observer_->exceeded()) return;
  impact_armed_ = false;
  ++impact_events_;
  heartbeat_.count("impact_events");
  jolt_msgs::impact_event_t event{};
  event.utime = state.utime;
  event.state_seq = state.seq;
  event.residual_norm = norm;
  event.threshold = config_.observer_threshold;
  event.num_joints = nv;
  event.residual.assign(residual.data(), residual.data() + nv);
  event.predicted_velocity_jump.assign(nv, 0.0);
  // Attribute the impact to the expected contact nearest to its surface among those in their
  // impact zone; its predicted jump is the one-step prediction of the previous cycle evaluated
  // at the accelerations the QP chose then (docs/impact.md "Maps").
  if (qp_) {
    double nearest = control::kInfinity;
    for (const auto& constraint : qp_->constraints()) {
      const auto* impact = dynamic_cast<const control::ImpactConstraint*>(constraint.get());
      if (!impact || !impact->enabled() || !impact->active()) continue;
      const control::ImpactMaps& maps = impact->impactModel().maps();
      if (maps.surface_distance >= nearest) continue;
      nearest = maps.surface_distance;
      event.contact = impact->impactModel().contact().name;
      const Eigen::VectorXd& qdd = qp_->result().qdd;
      const Eigen::VectorXd jump = qdd.size() == nv ? maps.joint_velocity_jump.evaluate(qdd)
                                                    : maps.joint_velocity_jump.offset;
      event.predicted_velocity_jump.assign(jump.data(), jump.data() + nv);
    }
  }
  last_impact_event_ = event;
  bus_.publish(impact_channel_, event);
  if (sequencer_) {
    sequencer_->notifyImpact(1e-6 * static_cast<double>(state.utime - first_utime_));
  }
}

bool ControllerNode::computeQp(const jolt_msgs::robot_state_t& state, Eigen::VectorXd* tau) {
  if (first_utime_ < 0) first_utime_ = state.utime;
  const double time = 1e-6 * static_cast<double>(state.utime - first_utime_);
  // The torque-rate reference is our own command for the previous state, when we sent one.
  const bool has_previous = has_previous_command_ && state.seq == last_seq_ + 1;
  try {
    if (sequencer_) {
      sequencer_->update(time, q_, *qp_);
      if (sequencer_->failed() && !reported_sequence_failure_) {
        reported_sequence_failure_ = true;
        std::fprintf(stderr, "jolt-controller: sequence %s at t = %.3f s: %s\n",
                     sequencer_->phaseName().c_str(), time, sequencer_->failureReason().c_str());
      }
    }
    applyTargets(state.utime);
    static const Eigen::VectorXd kNoPreviousTorque;
    const control::ControlResult& result =
        qp_->compute(time, q_, qd_, has_previous ? tau_previous_ : kNoPreviousTorque);
    *tau = result.tau;
    fillQpStatus(result);
  } catch (const std::invalid_argument& error) {
    reject("non_finite", error.what());
    return false;
  }
  return true;
}

void ControllerNode::resynchronise(const jolt_msgs::robot_state_t& state) {
  const bool new_session = state.session_id != stream_.anchor().session_id;
  heartbeat_.count(new_session ? "session_changes" : "state_resyncs");
  // Nothing carries over from the other stream: no torque-rate reference, no observer history.
  has_previous_command_ = false;
  if (observer_) observer_->reset();
  observer_utime_ = -1;
  if (new_session && first_utime_ >= 0) {
    // The new session's clock starts again: keep the sequencer's time continuous, and drop the
    // planner targets stamped on the old clock (they would look fresh once it caught up).
    first_utime_ = state.utime - (last_utime_ - first_utime_);
    pose_overrides_.clear();
    posture_overrides_.clear();
    velocity_overrides_.clear();
  }
}

bool ControllerNode::plausibleStamp(int64_t utime) const {
  if (!stream_.hasAnchor()) return true;  // no state time yet: applyTargets checks at use
  const int64_t state_utime = stream_.anchor().utime;
  return utime >= state_utime - kStampWindowUs && utime <= state_utime + kStampWindowUs;
}

std::optional<jolt_msgs::robot_command_t> ControllerNode::onState(
    const jolt_msgs::robot_state_t& state) {
  const int nv = model_->nv();
  if (state.num_joints != nv || static_cast<int>(state.q.size()) != nv ||
      static_cast<int>(state.qd.size()) != nv) {
    reject("joint_count",
           "num_joints " + std::to_string(state.num_joints) + " != model nv " + std::to_string(nv));
    return std::nullopt;
  }
  // Stream plausibility (session, seq, utime: jolt/lcmio/state_stream.h): one spoofed state
  // must not lock the real stream out, and a restarted simulator is followed.
  using Verdict = lcmio::StateStreamGuard::Verdict;
  const lcmio::StreamStamp stamp{state.session_id, state.seq, state.utime};
  const Verdict verdict = stream_.check(stamp);
  if (verdict == Verdict::kRepeat && has_previous_command_) {
    return last_command_;  // re-sent (lock-step re-publish): same answer, no second cycle
  }
  if (lcmio::StateStreamGuard::isReject(verdict)) {
    reject(lcmio::StateStreamGuard::reasonName(verdict), stream_.describe(verdict, stamp));
    return std::nullopt;
  }
  if (verdict == Verdict::kResync && stream_.hasAnchor()) resynchronise(state);
  if (has_previous_command_) {
    // End-to-end real-time misses as the drives saw them: states we never answered, and steps
    // the drives braked because our command did not arrive in time.
    if (state.seq > last_seq_ + 1) heartbeat_.count("missed_states", state.seq - last_seq_ - 1);
    if (state.command_state == jolt_msgs::robot_state_t::COMMAND_BRAKING) {
      heartbeat_.count("drives_braked");
    }
  }
  if (state.command_state == jolt_msgs::robot_state_t::COMMAND_REFLEX) {
    heartbeat_.count("drives_reflex");  // a drive reflex holds the brake: we are not obeyed
  }
  for (int i = 0; i < nv; ++i) {
    q_[i] = state.q[i];
    qd_[i] = state.qd[i];
  }
  const auto start = std::chrono::steady_clock::now();
  if (first_utime_ < 0) first_utime_ = state.utime;
  if (observer_) detectImpact(state);
  Eigen::VectorXd tau;
  const bool ok = qp_ ? computeQp(state, &tau) : computeHold(state, &tau);
  if (!ok) return std::nullopt;
  // Last line of defence before the drives: finite and within the effort limits.
  const Eigen::VectorXd effort = model_->effortLimits();
  for (int i = 0; i < nv; ++i) {
    if (!std::isfinite(tau[i]) || std::abs(tau[i]) > effort[i]) {
      reject("bad_torque", "torque[" + std::to_string(i) + "] = " + std::to_string(tau[i]));
      return std::nullopt;
    }
  }
  const double cycle_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  if (cycle_us > config_.cycle_budget_us) {
    ++deadline_misses_;
    heartbeat_.count("deadline_miss");
  }
  last_seq_ = state.seq;
  last_utime_ = state.utime;
  stream_.commit(stamp);
  tau_previous_ = tau;
  has_previous_command_ = true;

  jolt_msgs::robot_command_t command{};
  command.utime = state.utime;
  command.state_seq = state.seq;
  command.num_joints = nv;
  command.mode = jolt_msgs::robot_command_t::MODE_TORQUE;
  command.tau_feedforward.assign(tau.data(), tau.data() + nv);
  command.q_desired.assign(nv, 0.0);
  command.qd_desired.assign(nv, 0.0);
  command.stiffness.assign(nv, 0.0);
  command.damping.assign(nv, 0.0);
  last_command_ = command;

  status_.utime = state.utime;
  status_.state_seq = state.seq;
  status_.cycle_time_us = cycle_us;
  status_.deadline_misses = deadline_misses_;
  status_.rejected_messages = rejected_ + bus_.totalDecodeFailures();
  heartbeat_.setSimUtime(state.utime);
  if (status_.fallback_active) {
    heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_DEGRADED,
                        "QP fallback: " + status_.qp_message);
  } else {
    heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_READY, "serving " + state_channel_);
  }
  return command;
}

int ControllerNode::onTargets(const jolt_msgs::task_targets_t& targets) {
  if (!qp_) {
    rejectTarget("no_qp", "the joint_hold law has no tasks");
    return 0;
  }
  if (!plausibleStamp(targets.utime)) {
    rejectTarget("implausible_time", "TASK_TARGETS utime " + std::to_string(targets.utime) +
                                         " is more than 1 s from the state time " +
                                         std::to_string(stream_.anchor().utime));
    return 0;
  }
  int accepted = 0;
  for (const jolt_msgs::task_target_t& target : targets.targets) {
    const std::string& name = target.task;
    control::Task* task = qp_->task(name);
    if (!task) {
      rejectTarget("unknown_task", "no task '" + name + "'");
      continue;
    }
    bool finite = static_cast<int>(target.position.size()) == target.num_position &&
                  static_cast<int>(target.velocity.size()) == target.num_velocity &&
                  static_cast<int>(target.acceleration.size()) == target.num_velocity;
    for (double v : target.position) finite = finite && std::isfinite(v);
    for (double v : target.velocity) finite = finite && std::isfinite(v);
    for (double v : target.acceleration) finite = finite && std::isfinite(v);
    if (!finite) {
      rejectTarget("non_finite", "target for '" + name + "' has non-finite or missing values");
      continue;
    }
    if (dynamic_cast<control::EndEffectorPoseTask*>(task)) {
      if (target.num_position != 7 || (target.num_velocity != 0 && target.num_velocity != 6)) {
        rejectTarget("size", "pose target for '" + name + "' needs 7 positions, 0 or 6 rates");
        continue;
      }
      PoseOverride pose;
      pose.reference.position =
          Eigen::Vector3d(target.position[0], target.position[1], target.position[2]);
      const Eigen::Quaterniond rotation(target.position[3], target.position[4], target.position[5],
                                        target.position[6]);
      if (!(rotation.norm() > 1e-6)) {
        rejectTarget("bad_quaternion", "pose target for '" + name + "': zero quaternion");
        continue;
      }
      if ((pose.reference.position.array() < config_.workspace_min.array()).any() ||
          (pose.reference.position.array() > config_.workspace_max.array()).any()) {
        std::ostringstream detail;
        detail << "pose target for '" << name << "' at [" << pose.reference.position.transpose()
               << "] is outside the workspace";
        rejectTarget("out_of_workspace", detail.str());
        continue;
      }
      pose.reference.orientation = rotation.normalized();
      if (target.num_velocity == 6) {
        pose.reference.velocity = Eigen::Map<const control::Vector6d>(target.velocity.data());
        pose.reference.acceleration =
            Eigen::Map<const control::Vector6d>(target.acceleration.data());
      }
      pose.utime = targets.utime;
      pose_overrides_[name] = pose;
    } else if (dynamic_cast<control::PostureTask*>(task)) {
      const int nv = model_->nv();
      if (target.num_position != nv || (target.num_velocity != 0 && target.num_velocity != nv)) {
        rejectTarget("size",
                     "posture target for '" + name + "' needs " + std::to_string(nv) + " values");
        continue;
      }
      PostureOverride posture;
      posture.position = Eigen::Map<const Eigen::VectorXd>(target.position.data(), nv);
      posture.velocity = Eigen::VectorXd::Zero(nv);
      posture.acceleration = Eigen::VectorXd::Zero(nv);
      if (target.num_velocity == nv) {
        posture.velocity = Eigen::Map<const Eigen::VectorXd>(target.velocity.data(), nv);
        posture.acceleration = Eigen::Map<const Eigen::VectorXd>(target.acceleration.data(), nv);
      }
      posture.utime = targets.utime;
      posture_overrides_[name] = posture;
    } else if (dynamic_cast<control::EndEffectorVelocityTask*>(task)) {
      if (target.num_velocity != 3) {
        rejectTarget("size", "velocity target for '" + name + "' needs 3 velocities");
        continue;
      }
      VelocityOverride velocity;
      velocity.velocity =
          Eigen::Vector3d(target.velocity[0], target.velocity[1], target.velocity[2]);
      velocity.acceleration =
          Eigen::Vector3d(target.acceleration[0], target.acceleration[1], target.acceleration[2]);
      velocity.utime = targets.utime;
      velocity_overrides_[name] = velocity;
    } else {
      rejectTarget("unsupported", "task '" + name + "' takes no planner target");
      continue;
    }
    ++accepted;
  }
  return accepted;
}

bool ControllerNode::onObjectPose(const jolt_msgs::object_pose_t& pose) {
  if (!qp_ || pose.status != jolt_msgs::object_pose_t::STATUS_OK) return false;
  const Eigen::Vector3d position(pose.position[0], pose.position[1], pose.position[2]);
  const Eigen::Quaterniond rotation(pose.orientation[0], pose.orientation[1], pose.orientation[2],
                                    pose.orientation[3]);
  if (!position.allFinite() || !rotation.coeffs().allFinite() || !(rotation.norm() > 1e-6)) {
    rejectTarget("object_pose", "non-finite pose for object '" + pose.object_name + "'");
    return false;
  }
  if (!plausibleStamp(pose.utime)) {
    rejectTarget("object_pose_time", "OBJECT_POSE of '" + pose.object_name + "' utime " +
                                         std::to_string(pose.utime) +
                                         " is more than 1 s from the state time " +
                                         std::to_string(stream_.anchor().utime));
    return false;
  }
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  transform.translation() = position;
  transform.linear() = rotation.normalized().toRotationMatrix();
  // Every consumer of tracked objects: obstacles, impact surfaces attached to the object, and
  // the sequencer's object-relative targets.
  bool used = false;
  if (auto* collision = qp_->constraintAs<control::CollisionAvoidance>("collision")) {
    used |= collision->setObstaclePose(pose.object_name, transform);
  }
  for (const auto& constraint : qp_->constraints()) {
    if (auto* impact = dynamic_cast<control::ImpactConstraint*>(constraint.get())) {
      used |= impact->setObjectPose(pose.object_name, transform);
    }
  }
  if (sequencer_) {
    // The image time on the sequencer's clock (state time since the first state).
    const double time = first_utime_ >= 0 ? 1e-6 * static_cast<double>(pose.utime - first_utime_)
                                          : std::numeric_limits<double>::quiet_NaN();
    used |= sequencer_->setObjectPose(pose.object_name, transform, time);
  }
  return used;
}

void ControllerNode::run(const std::atomic<bool>& stop) {
  const int64_t stale_us = static_cast<int64_t>(config_.stale_state_ms * 1000.0);
  int64_t last_state_wall_utime = 0;
  bool reported_silence = false;
  bus_.subscribe<jolt_msgs::robot_state_t>(
      state_channel_, [&](const jolt_msgs::robot_state_t& state, const lcmio::ReceiveInfo& info) {
        // Real-time staleness: a state that waited in the queue longer than the budget is
        // history; answering it would command the drives with an outdated plan.
        if (stale_us > 0 && lcmio::wallUtime() - info.receive_utime > stale_us) {
          reject("stale_wall", "state seq " + std::to_string(state.seq) + " received " +
                                   std::to_string(lcmio::wallUtime() - info.receive_utime) +
                                   " us ago");
          return;
        }
        last_state_wall_utime = lcmio::wallUtime();
        reported_silence = false;
        if (const auto command = onState(state)) {
          bus_.publish(command_channel_, *command);
          bus_.publish(status_channel_, status_);
        }
      });
  if (qp_) {
    bus_.subscribe<jolt_msgs::task_targets_t>(
        targets_channel_, [this](const jolt_msgs::task_targets_t& targets,
                                 const lcmio::ReceiveInfo&) { onTargets(targets); });
    bus_.subscribe<jolt_msgs::object_pose_t>(
        object_channel_, [this](const jolt_msgs::object_pose_t& pose, const lcmio::ReceiveInfo&) {
          onObjectPose(pose);
        });
  }
  heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_READY, "waiting for " + state_channel_);
  while (!stop.load()) {
    bus_.handleOnce(std::chrono::milliseconds(50));
    if (bus_.totalDecodeFailures() > 0) {
      heartbeat_.setCounter("rejected_undecodable", bus_.totalDecodeFailures());
    }
    // No state for longer than the budget: we are not commanding (there is nothing to answer);
    // say so once so a supervisor sees it.
    if (stale_us > 0 && last_state_wall_utime > 0 && !reported_silence &&
        lcmio::wallUtime() - last_state_wall_utime > 10 * stale_us) {
      reported_silence = true;
      heartbeat_.count("state_silence");
      heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_DEGRADED,
                          "no " + state_channel_ + " for " +
                              std::to_string((lcmio::wallUtime() - last_state_wall_utime) / 1000) +
                              " ms: not commanding");
    }
    heartbeat_.tick();
  }
  heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_STOPPING, "stopping");
}

}  // namespace jolt::controller
