#include "controller_node.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "jolt/config/yaml_archive.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/lcmio/channels.h"
#include "jolt/scene/scene_config.h"
#include "jolt/wholebody/whole_body_config.h"

namespace jolt::controller {

void ControllerConfig::Serialize(config::Archive* a) {
  a->Visit("robot_urdf", &robot_urdf, config::NonEmpty());
  a->Visit("law", &law, config::OneOf({"joint_hold", "qp", "whole_body"}));
  a->Visit("stale_state_ms", &stale_state_ms, config::Range(0.0, kMaxMilliseconds));
  a->Visit("cycle_budget_us", &cycle_budget_us, config::Range(1.0, kMaxBudgetUs));
  a->Visit("target_timeout_ms", &target_timeout_ms, config::Range(0.0, kMaxTimeoutMs));
  a->Visit("impact_detection", &impact_detection);
}

namespace {

// `joint_hold: {stiffness, damping}`: one value >= 0 per joint.
struct JointHoldConfig {
  Eigen::VectorXd stiffness, damping;
  void Serialize(config::Archive* a) {
    const config::FieldSpec per_joint =
        config::NonNegative().sized(config::Dim::kJoints).required();
    a->Visit("stiffness", &stiffness, per_joint);
    a->Visit("damping", &damping, per_joint);
  }
};

// `workspace: {min, max}` [m].
struct WorkspaceConfig {
  Eigen::Vector3d min, max;
  void Serialize(config::Archive* a) {
    a->Visit("min", &min, config::Required());
    a->Visit("max", &max, config::Required());
  }
};

// What the builders read from the section themselves.
const std::vector<std::string> kBuilderKeys = {"joint_hold", "workspace", "qp", "sequence",
                                               "whole_body"};

}  // namespace

ControllerConfig ControllerConfig::fromConfig(const config::Node& section, int nv) {
  const config::Dimensions dimensions{nv};
  ControllerConfig config = config::load<ControllerConfig>(section, dimensions, kBuilderKeys);
  if (!config.robot_urdf.empty()) config.robot_urdf = config::resolveAssetPath(config.robot_urdf);
  const JointHoldConfig hold = config::load<JointHoldConfig>(section["joint_hold"], dimensions);
  config.hold_gains.stiffness = hold.stiffness;
  config.hold_gains.damping = hold.damping;
  const config::Node workspace = section["workspace"];
  if (workspace.isDefined()) {
    const WorkspaceConfig box = config::load<WorkspaceConfig>(workspace, dimensions);
    if ((box.min.array() >= box.max.array()).any()) {
      workspace.fail("workspace min must be below max on every axis");
    }
    config.target_limits.workspace_min = box.min;
    config.target_limits.workspace_max = box.max;
  }
  if ((config.law == "qp" || config.law == "whole_body") && !section["qp"].isDefined()) {
    section.fail("law '" + config.law + "' needs a 'qp' section (its tasks and constraints)");
  }
  if (config.law == "whole_body" && !section["whole_body"].isDefined()) {
    section.fail("law 'whole_body' needs a 'whole_body' section (its priority levels)");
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
  // The model first (from the controller's robot_urdf or the robot profile's), then the
  // section with its per-joint sizes checked against it.
  control::ScenarioRobot robot = control::scenarioRobotFromConfig(root);
  robot_ = std::move(robot.profile);
  model_ = std::move(robot.model);
  config_ = ControllerConfig::fromConfig(section, model_->nv());
  config_.robot_urdf = robot.urdf;
  hold_ = std::make_unique<control::JointHold>(*model_, config_.hold_gains);
  const int nv = model_->nv();
  q_.resize(nv);
  qd_.resize(nv);
  tau_previous_.setZero(nv);
  tau_measured_.setZero(nv);
  tau_.setZero(nv);
  velocity_limits_ = model_->velocityLimits();
  effort_limits_ = model_->effortLimits();
  serving_status_ = "serving " + state_channel_;
  tau_applied_.setZero(nv);
  if (config_.impact_detection) {
    observer_ = std::make_unique<control::MomentumObserver>(
        *model_, Eigen::VectorXd::Constant(nv, config_.impact_detection->gain),
        config_.impact_detection->threshold);
    control::ImpactIdentifierSettings identification;
    identification.start_threshold = config_.impact_detection->threshold;
    identifier_ = std::make_unique<control::ImpactIdentifier>(
        *model_, Eigen::VectorXd::Constant(nv, config_.impact_detection->gain), identification);
  }
  velocity_joints_.assign(nv, 0);
  if (config_.law == "qp" || config_.law == "whole_body") {
    scene_ = scene::sceneFromConfig(root);
    qp_ = control::buildQpController(*model_, section["qp"], config_.hold_gains, robot_,
                                     scene_ ? &*scene_ : nullptr);
    const config::Node sequence = section["sequence"];
    if (sequence.isDefined()) {
      sequencer_ = std::make_unique<control::Sequencer>(control::sequencerFromConfig(
          sequence, *qp_, control::sequencerLimitsFromConfig(section["qp"])));
    }
    checkRequiredObjects(root);
    if (config_.law == "whole_body") buildWholeBody(section);
    status_.phase = "idle";
    status_.qp_message = "waiting for " + state_channel_;
  } else {
    status_.phase = "hold";
    status_.qp_message = "joint_hold law: no QP";
  }
  status_.qp_status = jolt_msgs::control_status_t::QP_NOT_RUN;
}

void ControllerNode::checkRequiredObjects(const config::Node& root) const {
  // An impact surface attached to an object nobody names never becomes known, which would
  // silently leave the impact-aware rows off (a typo: `object: Box`). Known objects: those
  // the sequence refers to, the objects constraints track (obstacles) and the scenario's
  // vision objects.
  std::vector<std::string> known;
  const config::Node vision_objects = root["vision"]["objects"];
  if (vision_objects.isSequence()) {
    for (size_t i = 0; i < vision_objects.size(); ++i) {
      known.push_back(vision_objects[i].get<std::string>("name", ""));
    }
  }
  for (const auto& constraint : qp_->constraints()) {
    for (const std::string& object : constraint->trackedObjects()) known.push_back(object);
  }
  if (scene_) {
    for (const scene::TaggedObject& tagged : scene::taggedObjects(*scene_)) {
      known.push_back(tagged.name);  // vision's objects when `vision.objects` is absent
    }
  }
  for (const auto& constraint : qp_->constraints()) {
    for (const control::ObjectNeed& need : constraint->requiredObjects()) {
      const bool tracked = sequencer_ && sequencer_->tracksObject(need.object);
      if (tracked || std::find(known.begin(), known.end(), need.object) != known.end()) continue;
      throw config::ConfigError(need.where.file + ": " + need.where.path + ": '" + need.object +
                                "' is named by no phase (relative_to, object_seen), obstacle or "
                                "vision object: its surface would never be known");
    }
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
  for (const auto& [name, target] : target_overrides_) {
    if (fresh(target.utime)) target.reference->applyTo(*qp_->task(name));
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
  fillTaskErrors();
}

void ControllerNode::fillTaskErrors() {
  // Assigned into the existing entries: the label strings keep their capacity (no allocation per
  // cycle once the set of labels is stable).
  std::size_t count = 0;
  for (const auto& task : qp_->tasks()) {
    for (size_t i = 0; i < task->errorLabels().size(); ++i, ++count) {
      if (count < status_.task_names.size()) {
        status_.task_names[count] = task->errorLabels()[i];
        status_.task_errors[count] = task->errorValues()[i];
      } else {
        status_.task_names.push_back(task->errorLabels()[i]);
        status_.task_errors.push_back(task->errorValues()[i]);
      }
    }
  }
  status_.task_names.resize(count);
  status_.task_errors.resize(count);
  status_.num_tasks = static_cast<int32_t>(count);
  fillPoseTargets();
}

void ControllerNode::reportTimeouts(double time) {
  const std::vector<std::string>& timed_out = sequencer_->timedOut();
  for (size_t i = status_.phase_timeouts; i < timed_out.size(); ++i) {
    // Not silent: a phase that ends on its timeout did not do what it was for.
    std::fprintf(stderr, "jolt-controller: phase %s timed out at t = %.3f s (now: %s)\n",
                 timed_out[i].c_str(), time, sequencer_->phaseName().c_str());
    heartbeat_.count("phase_timeouts");
    heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_DEGRADED,
                        "phase " + timed_out[i] + " timed out");
  }
  status_.phase_timeouts = static_cast<int32_t>(timed_out.size());
}

void ControllerNode::warnOutsideWorkspace(const std::string& task,
                                          const Eigen::Vector3d& position) {
  const control::TargetLimits& limits = config_.target_limits;
  const bool inside = (position.array() >= limits.workspace_min.array()).all() &&
                      (position.array() <= limits.workspace_max.array()).all();
  if (inside) return;
  const std::string key = status_.phase + "/" + task;
  if (!warned_outside_.insert(key).second) return;
  char text[256];
  std::snprintf(text, sizeof(text),
                "phase %s: %s reference (%.3f, %.3f, %.3f) m is outside the workspace",
                status_.phase.c_str(), task.c_str(), position.x(), position.y(), position.z());
  std::fprintf(stderr, "jolt-controller: %s\n", text);
  heartbeat_.count("references_outside_workspace");
  heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_DEGRADED, text);
}

void ControllerNode::fillPoseTargets() {
  // Filled into the existing entries (their strings keep their capacity), as fillTaskErrors.
  std::size_t count = 0;
  Eigen::Isometry3d reference = Eigen::Isometry3d::Identity();
  for (const auto& task : qp_->tasks()) {
    if (!task->referencePose(&reference)) continue;
    const Eigen::Quaterniond q(reference.linear());
    if (count == status_.pose_targets.size()) status_.pose_targets.emplace_back();
    jolt_msgs::pose_target_t& target = status_.pose_targets[count++];
    target.task = task->name();
    target.frame = model_->frames()[task->frame()].name;
    for (int i = 0; i < 3; ++i) target.position[i] = reference.translation()[i];
    target.orientation[0] = q.w();
    target.orientation[1] = q.x();
    target.orientation[2] = q.y();
    target.orientation[3] = q.z();
    target.active = task->active();
    if (target.active) warnOutsideWorkspace(task->name(), reference.translation());
  }
  status_.pose_targets.resize(count);
  status_.num_pose_targets = static_cast<int32_t>(count);
}

void ControllerNode::detectImpact(const jolt_msgs::robot_state_t& state) {
  using Outcome = control::ImpactIdentifier::Outcome;
  const int nv = model_->nv();
  if (static_cast<int>(state.tau_measured.size()) != nv) return;  // no torque sensor
  for (int i = 0; i < nv; ++i) tau_measured_[i] = state.tau_measured[i];
  const double dt =
      observer_utime_ >= 0 ? 1e-6 * static_cast<double>(state.utime - observer_utime_) : 0.0;
  observer_utime_ = state.utime;
  const Eigen::VectorXd& residual = observer_->update(q_, qd_, tau_measured_, dt);
  // The identifier follows every sample (the phase start lies a few samples before detection).
  Outcome identified = identifier_->update(state.utime, q_, qd_, residual, dt);
  const double norm = residual.norm();
  if (!impact_armed_) {
    impact_armed_ =
        norm < config_.impact_detection->rearm_fraction * config_.impact_detection->threshold;
  } else if (observer_->exceeded()) {
    impact_armed_ = false;
    ++impact_events_;
    heartbeat_.count("impact_events");
    jolt_msgs::impact_event_t event{};
    event.utime = state.utime;
    event.state_seq = state.seq;
    event.residual_norm = norm;
    event.threshold = config_.impact_detection->threshold;
    event.num_joints = nv;
    event.residual.assign(residual.data(), residual.data() + nv);
    event.predicted_velocity_jump.assign(nv, 0.0);
    // Attribute the impact to the expected contact nearest to its surface among those in their
    // impact zone; its predicted jump is the one-step prediction of the previous cycle evaluated
    // at the accelerations the QP chose then (docs/impact.md "Maps").
    bool attributed = false;
    if (qp_) {
      double nearest = control::kInfinity;
      control::ExpectedImpact expected;
      for (const auto& constraint : qp_->constraints()) {
        if (!constraint->expectedImpact(qp_->result().qdd, &expected)) continue;
        if (expected.surface_distance >= nearest) continue;
        nearest = expected.surface_distance;
        attributed_ = expected;
        attributed = true;
      }
    }
    if (attributed) {
      event.contact = attributed_.contact;
      event.predicted_velocity_jump.assign(
          attributed_.joint_velocity_jump.data(),
          attributed_.joint_velocity_jump.data() + attributed_.joint_velocity_jump.size());
      // Identify it from the measured signals (the phase may already be over).
      identified = identifier_->begin(attributed_);
    }
    last_impact_event_ = event;
    bus_.publish(impact_channel_, event);
    if (sequencer_) {
      sequencer_->notifyImpact(1e-6 * static_cast<double>(state.utime - first_utime_));
    }
  }
  if (identified == Outcome::kIdentified) {
    learnFrom(identifier_->result());
  } else if (identified == Outcome::kRejected) {
    ++status_.impacts_rejected;
    heartbeat_.count("impacts_unidentified");
  }
}

void ControllerNode::learnFrom(const control::ObservedImpact& impact) {
  bool learned = false;
  for (const auto& constraint : qp_->constraints()) learned |= constraint->observeImpact(impact);
  ++status_.impacts_identified;
  heartbeat_.count("impacts_identified");
  status_.identified_contact = impact.contact;
  status_.identified_utime_start = impact.utime_start;
  status_.identified_utime_end = impact.utime_end;
  status_.identified_restitution = impact.restitution;
  status_.identified_impact_duration = impact.impact_duration;
  status_.identified_normal_velocity_before = impact.normal_velocity_before;
  status_.identified_learned = learned;
  control::ImpactParameterSet set;
  for (const auto& constraint : qp_->constraints()) {
    if (!constraint->impactParameterSet(impact.contact, &set)) continue;
    for (int k = 0; k < 2; ++k) {
      status_.restitution_set[k] = set.restitution[k];
      status_.impact_duration_set[k] = set.impact_duration[k];
    }
    break;
  }
}

void ControllerNode::advanceTasks(double time, int64_t state_utime) {
  if (sequencer_) {
    sequencer_->update(time, q_, *qp_);
    if (sequencer_->failed() && !reported_sequence_failure_) {
      reported_sequence_failure_ = true;
      std::fprintf(stderr, "jolt-controller: sequence %s at t = %.3f s: %s\n",
                   sequencer_->phaseName().c_str(), time, sequencer_->failureReason().c_str());
    }
    reportTimeouts(time);
  }
  applyTargets(state_utime);
}

bool ControllerNode::computeQp(const jolt_msgs::robot_state_t& state, Eigen::VectorXd* tau) {
  if (first_utime_ < 0) first_utime_ = state.utime;
  const double time = 1e-6 * static_cast<double>(state.utime - first_utime_);
  // The torque-rate reference is our own command for the previous state, when we sent one.
  const bool has_previous = has_previous_command_ && state.seq == last_seq_ + 1;
  try {
    advanceTasks(time, state.utime);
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

void ControllerNode::buildWholeBody(const config::Node& section) {
  const config::Node node = section["whole_body"];
  const config::Dimensions dimensions{model_->nv()};
  const wholebody::WholeBodyConfig config =
      config::load<wholebody::WholeBodyConfig>(node, dimensions);
  // Each declared task and constraint in exactly one level.
  std::map<std::string, std::string> placed;  // name -> level
  auto place = [&](const std::string& name, const std::string& level, const config::Node& key) {
    const auto [it, inserted] = placed.emplace(name, level);
    if (!inserted) key.fail("'" + name + "' is already in level '" + it->second + "'");
  };
  std::vector<wholebody::IkLevel> levels;
  const config::Node level_nodes = node["levels"];
  for (size_t k = 0; k < config.levels.size(); ++k) {
    const wholebody::IkLevelConfig& level_config = config.levels[k];
    wholebody::IkLevel level{level_config.name, {}, {}, level_config.damping};
    for (size_t i = 0; i < level_config.tasks.size(); ++i) {
      const std::string& name = level_config.tasks[i];
      const config::Node key = level_nodes[k]["tasks"][i];
      control::Task* task = nullptr;
      std::string declared;
      for (const auto& candidate : qp_->tasks()) {
        if (candidate->name() == name) task = candidate.get();
        declared += (declared.empty() ? "" : ", ") + candidate->name();
      }
      if (!task)
        key.fail("no task '" + name + "' in controller.qp.tasks (declared: " + declared + ")");
      place(name, level_config.name, key);
      level.tasks.push_back(task);
    }
    for (size_t i = 0; i < level_config.constraints.size(); ++i) {
      const std::string& name = level_config.constraints[i];
      const config::Node key = level_nodes[k]["constraints"][i];
      std::string declared;
      bool found = false;
      for (const auto& candidate : qp_->constraints()) {
        declared += (declared.empty() ? "" : ", ") + candidate->name();
        if (candidate->name() != name) continue;
        level.constraints.push_back(candidate.get());
        found = true;
      }
      if (!found) {
        key.fail("no constraint '" + name +
                 "' in controller.qp.constraints (declared: " + declared + ")");
      }
      place(name, level_config.name, key);
    }
    levels.push_back(std::move(level));
  }
  for (const auto& task : qp_->tasks()) {
    if (!placed.count(task->name()))
      node["levels"].fail("task '" + task->name() + "' is in no level");
  }
  for (const auto& constraint : qp_->constraints()) {
    if (!placed.count(constraint->name())) {
      node["levels"].fail("constraint '" + constraint->name() + "' is in no level");
    }
  }
  std::vector<int> base_joints;
  if (robot_.velocity_servo) {
    for (const std::string& joint : robot_.velocity_servo->joints) {
      const int index = model_->jointId(joint);
      base_joints.push_back(index);
      velocity_joints_[index] = 1;
    }
  }
  measured_data_ = std::make_unique<model::Data>(*model_);
  try {
    ik_ = std::make_unique<wholebody::WholeBodyIk>(*model_, std::move(levels), qp_->options().dt);
    whole_body_ = std::make_unique<wholebody::WholeBodyController>(
        *model_, ik_.get(), base_joints, config.control, qp_->options().dt, &robot_);
    // The friction the QP law would compensate (controller.qp.joint_friction), the seed's F_q.
    whole_body_->setFriction(qp_->options().friction);
  } catch (const std::invalid_argument& error) {
    node.fail(error.what());
  }
}

void ControllerNode::measureTaskErrors() {
  // The IK evaluated the tasks on its reference state; what the robot achieved is judged at the
  // measured one (CONTROL_STATUS, the sequencer's completion criteria of the next cycle).
  model::update(*model_, *measured_data_, q_, qd_);
  measured_context_.model = model_.get();
  measured_context_.data = measured_data_.get();
  measured_context_.dt = qp_->options().dt;
  measured_context_.contact_torque_map.setZero(model_->nv(), 0);
  for (const auto& task : qp_->tasks()) task->update(measured_context_);
}

bool ControllerNode::computeWholeBody(const jolt_msgs::robot_state_t& state, Eigen::VectorXd* tau) {
  if (first_utime_ < 0) first_utime_ = state.utime;
  const double time = 1e-6 * static_cast<double>(state.utime - first_utime_);
  const int nv = model_->nv();
  for (int i = 0; i < nv; ++i) {
    tau_measured_[i] = state.tau_measured[i];
    tau_applied_[i] = state.tau_commanded[i];
  }
  try {
    if (!whole_body_started_ || !has_previous_command_) {
      whole_body_->reset(q_, qd_);  // the reference starts where the robot is
      whole_body_started_ = true;
    }
    advanceTasks(time, state.utime);
    whole_body_->setDrivesObeyed(state.command_state == jolt_msgs::robot_state_t::COMMAND_OK ||
                                 state.command_state == jolt_msgs::robot_state_t::COMMAND_CLAMPED);
    const wholebody::WholeBodyController::Command& command =
        whole_body_->compute(time, q_, qd_, tau_measured_, tau_applied_);
    *tau = command.tau;
    base_velocity_ = command.base_velocity;
    measureTaskErrors();
    const qp::HierarchicalResult& result = ik_->result();
    status_.phase = sequencer_ ? sequencer_->phaseName() : "whole_body";
    status_.qp_status = result.status == qp::Status::kOptimal
                            ? jolt_msgs::control_status_t::QP_OPTIMAL
                            : jolt_msgs::control_status_t::QP_INFEASIBLE;
    status_.qp_message = result.message;
    status_.fallback_active = result.failed_level == 0;
    int iterations = 0;
    for (const qp::LevelResult& level : result.levels) iterations += level.iterations;
    status_.iterations = iterations;
    fillTaskErrors();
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
  if (identifier_) identifier_->reset();
  observer_utime_ = -1;
  if (new_session && first_utime_ >= 0) {
    // The new session's clock starts again: keep the sequencer's time continuous, and drop the
    // planner targets stamped on the old clock (they would look fresh once it caught up).
    first_utime_ = state.utime - (last_utime_ - first_utime_);
    target_overrides_.clear();
  }
}

bool ControllerNode::plausibleStamp(int64_t utime) const {
  if (!stream_.hasAnchor()) return true;  // no state time yet: applyTargets checks at use
  const int64_t state_utime = stream_.anchor().utime;
  return utime >= state_utime - kStampWindowUs && utime <= state_utime + kStampWindowUs;
}

std::optional<jolt_msgs::robot_command_t> ControllerNode::onState(
    const jolt_msgs::robot_state_t& state) {
  const jolt_msgs::robot_command_t* command = step(state);
  if (!command) return std::nullopt;
  return *command;
}

const jolt_msgs::robot_command_t* ControllerNode::step(const jolt_msgs::robot_state_t& state) {
  const int nv = model_->nv();
  if (state.num_joints != nv || static_cast<int>(state.q.size()) != nv ||
      static_cast<int>(state.qd.size()) != nv) {
    reject("joint_count",
           "num_joints " + std::to_string(state.num_joints) + " != model nv " + std::to_string(nv));
    return nullptr;
  }
  // Every value the observer and the QP read must be finite before either sees it (the fuzz
  // campaign's forged -inf made the momentum observer throw out of the handler: issue 22).
  const std::pair<const char*, const std::vector<double>*> arrays[] = {
      {"q", &state.q},
      {"qd", &state.qd},
      {"tau_measured", &state.tau_measured},
      {"tau_commanded", &state.tau_commanded}};
  for (const auto& [name, values] : arrays) {
    for (size_t i = 0; i < values->size(); ++i) {
      if (!std::isfinite((*values)[i])) {
        reject("non_finite", "state seq " + std::to_string(state.seq) + ": " + name + "[" +
                                 std::to_string(i) + "] = " + std::to_string((*values)[i]));
        return nullptr;
      }
    }
  }
  // The wrist wrenches (robot_state_t ft_sensors) too: nothing reads them yet (issue 19's MPC
  // will seed Lambda from them), but a state carrying a non-finite one is as malformed.
  for (size_t k = 0; k < state.ft_sensors.size(); ++k) {
    const jolt_msgs::ft_wrench_t& sensor = state.ft_sensors[k];
    for (int a = 0; a < 6; ++a) {
      const double value = a < 3 ? sensor.force[a] : sensor.torque[a - 3];
      if (!std::isfinite(value)) {
        reject("non_finite", "state seq " + std::to_string(state.seq) + ": ft_sensors[" +
                                 std::to_string(k) + "]." + (a < 3 ? "force[" : "torque[") +
                                 std::to_string(a % 3) + "] = " + std::to_string(value));
        return nullptr;
      }
    }
  }
  // Stream plausibility (session, seq, utime: jolt/lcmio/state_stream.h): one spoofed state
  // must not lock the real stream out, and a restarted simulator is followed.
  using Verdict = lcmio::StateStreamGuard::Verdict;
  const lcmio::StreamStamp stamp{state.session_id, state.seq, state.utime};
  const Verdict verdict = stream_.check(stamp);
  if (verdict == Verdict::kRepeat && has_previous_command_) {
    return &last_command_;  // re-sent (lock-step re-publish): same answer, no second cycle
  }
  if (lcmio::StateStreamGuard::isReject(verdict)) {
    reject(lcmio::StateStreamGuard::reasonName(verdict), stream_.describe(verdict, stamp));
    return nullptr;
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
  Eigen::VectorXd& tau = tau_;
  base_velocity_.setZero(nv);
  const bool ok = whole_body_ ? computeWholeBody(state, &tau)
                  : qp_       ? computeQp(state, &tau)
                              : computeHold(state, &tau);
  if (!ok) return nullptr;
  // Last line of defence before the drives: finite and within the effort limits; a base velocity
  // command finite and clamped to the joint's velocity limit (the admittance yields to pushes).
  const Eigen::VectorXd& velocity_limit = velocity_limits_;
  for (int i = 0; i < nv; ++i) {
    if (!velocity_joints_[i]) continue;
    if (!std::isfinite(base_velocity_[i])) {
      reject("bad_velocity",
             "velocity[" + std::to_string(i) + "] = " + std::to_string(base_velocity_[i]));
      return nullptr;
    }
    base_velocity_[i] = std::clamp(base_velocity_[i], -velocity_limit[i], velocity_limit[i]);
  }
  const Eigen::VectorXd& effort = effort_limits_;
  for (int i = 0; i < nv; ++i) {
    // The whole-body law's impedance torques have no bound of their own (the QP law's do: its
    // torque rows): a large tracking error saturates at the drive's limit, counted, instead of
    // stopping the robot.
    if (whole_body_ && std::isfinite(tau[i]) && std::abs(tau[i]) > effort[i]) {
      tau[i] = std::clamp(tau[i], -effort[i], effort[i]);
      heartbeat_.count("torque_saturated");
    }
    if (!std::isfinite(tau[i]) || std::abs(tau[i]) > effort[i]) {
      reject("bad_torque", "torque[" + std::to_string(i) + "] = " + std::to_string(tau[i]));
      return nullptr;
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

  // Filled in place: the vectors keep their capacity, no allocation after the first cycle.
  jolt_msgs::robot_command_t& command = last_command_;
  command.utime = state.utime;
  command.state_seq = state.seq;
  command.num_joints = nv;
  command.mode.assign(nv, int8_t{jolt_msgs::robot_command_t::MODE_TORQUE});
  command.tau_feedforward.assign(tau.data(), tau.data() + nv);
  command.q_desired.assign(nv, 0.0);
  command.qd_desired.assign(nv, 0.0);
  for (int i = 0; i < nv; ++i) {
    if (!velocity_joints_[i]) continue;
    // A velocity-servoed joint (the mobile base) follows qd_desired; no torque is sent.
    command.mode[i] = int8_t{jolt_msgs::robot_command_t::MODE_VELOCITY};
    command.qd_desired[i] = base_velocity_[i];
    command.tau_feedforward[i] = 0.0;
  }
  command.stiffness.assign(nv, 0.0);
  command.damping.assign(nv, 0.0);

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
    heartbeat_.setState(jolt_msgs::heartbeat_t::STATE_READY, serving_status_);
  }
  return &command;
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
    const control::Task* task = qp_->task(name);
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
    // The task's kind decodes its own target.
    const control::TargetValues values{&target.position, &target.velocity, &target.acceleration};
    control::TargetDecode decoded = task->decodeTarget(values, config_.target_limits);
    if (!decoded.reference) {
      rejectTarget(decoded.reason, decoded.detail);
      continue;
    }
    target_overrides_[name] = TargetOverride{std::move(decoded.reference), targets.utime};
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
  for (const auto& constraint : qp_->constraints()) {
    used |= constraint->setObjectPose(pose.object_name, transform);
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
      state_channel_,
      [&](const jolt_msgs::robot_state_t& state, const lcmio::ReceiveInfo& info) {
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
        if (const jolt_msgs::robot_command_t* command = step(state)) {
          bus_.publish(command_channel_, *command);
          bus_.publish(status_channel_, status_);
        }
      },
      lcmio::robotLimits(model_->nv()));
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
