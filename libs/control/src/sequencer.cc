#include "jolt/control/sequencer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "jolt/control/tasks.h"
#include "jolt/control/validation.h"
#include "jolt/model/inverse_kinematics.h"

namespace jolt::control {
namespace {

bool isSet(double value) { return !std::isnan(value); }

std::string formatSeconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g s", seconds);
  return text;
}

Eigen::Quaterniond quaternionFrom(const std::vector<double>& v, size_t offset,
                                  const config::Node& where) {
  const Eigen::Quaterniond q(v[offset], v[offset + 1], v[offset + 2], v[offset + 3]);
  if (!(q.norm() > 1e-6)) where.fail("quaternion (w, x, y, z) has zero norm");
  return q.normalized();
}

}  // namespace

Sequencer::Sequencer(std::vector<Phase> phases, const QpController& controller,
                     SequencerLimits limits)
    : phases_(std::move(phases)), limits_(limits), data_(controller.model()) {
  auto& mutable_controller = const_cast<QpController&>(controller);  // lookups only
  for (const Phase& phase : phases_) {
    int target = -1;
    for (size_t i = 0; i < phases_.size(); ++i) {
      if (!phase.on_impact.empty() && phases_[i].name == phase.on_impact) {
        target = static_cast<int>(i);
        break;
      }
    }
    if (!phase.on_impact.empty() && target < 0) {
      throw std::invalid_argument("phase '" + phase.name + "': on_impact names no phase: '" +
                                  phase.on_impact + "'");
    }
    on_impact_index_.push_back(target);
  }
  for (const Phase& phase : phases_) {
    const std::string where = "phase '" + phase.name + "'";
    for (const PhaseTaskSetting& setting : phase.tasks) {
      Task* task = mutable_controller.task(setting.task);
      if (!task) throw std::invalid_argument(where + ": unknown task '" + setting.task + "'");
      const bool is_pose = dynamic_cast<EndEffectorPoseTask*>(task) != nullptr;
      const bool is_posture = dynamic_cast<PostureTask*>(task) != nullptr;
      const bool is_velocity = dynamic_cast<EndEffectorVelocityTask*>(task) != nullptr;
      const bool is_force = dynamic_cast<ContactForceTask*>(task) != nullptr;
      if ((setting.position && !is_pose) || ((setting.posture || setting.ik) && !is_posture) ||
          (setting.velocity && !is_velocity) || (setting.force && !is_force)) {
        throw std::invalid_argument(where + ": the target given for task '" + setting.task +
                                    "' does not fit its kind");
      }
      if (setting.ik &&
          !dynamic_cast<EndEffectorPoseTask*>(mutable_controller.task(setting.ik->pose_task))) {
        throw std::invalid_argument(where + ": ik of task '" + setting.task +
                                    "' names no pose task: '" + setting.ik->pose_task + "'");
      }
      if (setting.ik && setting.ik->seed.size() != 0 &&
          setting.ik->seed.size() != controller.model().nv()) {
        throw std::invalid_argument(where + ": ik seed of task '" + setting.task + "' needs " +
                                    std::to_string(controller.model().nv()) + " values");
      }
      if (!setting.relative_to.empty() && !is_pose && !is_velocity) {
        throw std::invalid_argument(where + ": relative_to on task '" + setting.task +
                                    "': only pose and velocity tasks take object frames");
      }
      if (setting.posture && setting.posture->size() != controller.model().nv()) {
        throw std::invalid_argument(where + ": posture target of task '" + setting.task +
                                    "' needs " + std::to_string(controller.model().nv()) +
                                    " values");
      }
    }
    auto track = [this](const std::string& object) {
      if (object.empty() || findObject(object)) return;
      objects_.emplace_back(object, TrackedObject{});
    };
    track(phase.until.object_seen);
    for (const PhaseTaskSetting& setting : phase.tasks) {
      track(setting.relative_to);
      if (setting.ik) track(setting.ik->relative_to);
    }
    for (const std::string& contact : phase.contacts) {
      bool known = false;
      for (const ContactPoint& point : controller.contactPoints()) known |= point.name == contact;
      if (!known) throw std::invalid_argument(where + ": unknown contact '" + contact + "'");
    }
    const bool uses_pose_errors =
        isSet(phase.until.position_error_below) || isSet(phase.until.orientation_error_below_deg);
    if (uses_pose_errors &&
        !dynamic_cast<EndEffectorPoseTask*>(mutable_controller.task(phase.until.pose_task))) {
      throw std::invalid_argument(where + ": completion criteria need the pose task '" +
                                  phase.until.pose_task + "'");
    }
  }
}

Sequencer Sequencer::fromConfig(const config::Node& sequence, const QpController& controller,
                                SequencerLimits limits) {
  if (!sequence.isSequence()) sequence.fail("expected a list of phases");
  std::vector<Phase> phases;
  for (size_t p = 0; p < sequence.size(); ++p) {
    const config::Node node = sequence[p];
    node.checkKeys({"name", "tasks", "contacts", "until", "on_timeout", "on_impact"});
    Phase phase;
    phase.name = node.get<std::string>("name");
    const config::Node tasks = node["tasks"];
    if (tasks.isDefined()) {
      if (!tasks.isMap()) tasks.fail("expected a map of task name -> settings");
      for (const std::string& name : tasks.keys()) {
        const config::Node entry = tasks[name];
        entry.checkKeys({"target", "weight", "duration_s", "relative_to", "ik"});
        PhaseTaskSetting setting;
        setting.task = name;
        setting.relative_to = entry.get<std::string>("relative_to", "");
        if (entry.has("relative_to") && setting.relative_to.empty()) {
          entry["relative_to"].fail("empty object name");
        }
        if (entry.has("weight")) setting.weight = entry.getInRange("weight", 0.0, 1e12);
        setting.duration_s = entry.get<double>("duration_s", -1.0);
        if (entry.has("duration_s") && !(setting.duration_s > 0.0)) {
          entry["duration_s"].fail("duration_s must be > 0");
        }
        if (entry.has("target")) {
          Task* task = const_cast<QpController&>(controller).task(name);
          if (!task) entry.fail("unknown task '" + name + "'");
          const std::vector<double> target = entry.getVector("target");
          for (size_t i = 0; i < target.size(); ++i) {
            if (!std::isfinite(target[i])) entry["target"][i].fail("target is not finite");
          }
          if (dynamic_cast<EndEffectorPoseTask*>(task)) {
            if (target.size() != 7 && target.size() != 3) {
              entry["target"].fail("pose target needs [x, y, z] or [x, y, z, qw, qx, qy, qz]");
            }
            setting.position = Eigen::Vector3d(target[0], target[1], target[2]);
            if (target.size() == 7)
              setting.orientation = quaternionFrom(target, 3, entry["target"]);
          } else if (dynamic_cast<PostureTask*>(task)) {
            if (static_cast<int>(target.size()) != controller.model().nv()) {
              entry["target"].fail("posture target needs " +
                                   std::to_string(controller.model().nv()) + " values");
            }
            setting.posture = Eigen::Map<const Eigen::VectorXd>(target.data(), target.size());
          } else if (dynamic_cast<EndEffectorVelocityTask*>(task)) {
            if (target.size() != 3) entry["target"].fail("velocity target needs [vx, vy, vz]");
            setting.velocity = Eigen::Vector3d(target[0], target[1], target[2]);
          } else if (dynamic_cast<ContactForceTask*>(task)) {
            if (target.size() != 3) entry["target"].fail("force target needs [fx, fy, fz]");
            setting.force = Eigen::Vector3d(target[0], target[1], target[2]);
          } else {
            entry["target"].fail("task '" + name + "' takes no target");
          }
        }
        if (entry.has("ik")) {
          const config::Node ik_node = entry["ik"];
          ik_node.checkKeys({"task", "target", "relative_to", "seed"});
          Task* task = const_cast<QpController&>(controller).task(name);
          if (!dynamic_cast<PostureTask*>(task)) entry["ik"].fail("ik is for posture tasks");
          if (entry.has("target")) entry["ik"].fail("give a posture target or ik, not both");
          IkGoal goal;
          goal.pose_task = ik_node.get<std::string>("task");
          if (!dynamic_cast<EndEffectorPoseTask*>(
                  const_cast<QpController&>(controller).task(goal.pose_task))) {
            ik_node["task"].fail("not a pose task: '" + goal.pose_task + "'");
          }
          const std::vector<double> pose = ik_node.getVector("target", 7);
          for (size_t i = 0; i < pose.size(); ++i) {
            if (!std::isfinite(pose[i])) ik_node["target"][i].fail("target is not finite");
          }
          goal.position = Eigen::Vector3d(pose[0], pose[1], pose[2]);
          goal.orientation = quaternionFrom(pose, 3, ik_node["target"]);
          goal.relative_to = ik_node.get<std::string>("relative_to", "");
          const int nv = controller.model().nv();
          if (ik_node.has("seed")) {
            const std::vector<double> seed = ik_node.getVector("seed", nv);
            goal.seed = Eigen::Map<const Eigen::VectorXd>(seed.data(), nv);
            if (!goal.seed.allFinite()) ik_node["seed"].fail("seed is not finite");
          }
          setting.ik = goal;
        }
        phase.tasks.push_back(setting);
      }
    }
    if (node.has("contacts")) phase.contacts = node.getStrings("contacts");
    const config::Node until = node["until"];
    if (until.isDefined()) {
      until.checkKeys({"ee_position_error_below", "ee_orientation_error_below_deg", "settle_s",
                       "timeout_s", "elapsed_s", "pose_task", "impact_detected", "object_seen"});
      CompletionCriteria& c = phase.until;
      c.pose_task = until.get<std::string>("pose_task", "ee_pose");
      if (until.has("ee_position_error_below")) {
        c.position_error_below = until.getInRange("ee_position_error_below", 0.0, 10.0);
      }
      if (until.has("ee_orientation_error_below_deg")) {
        c.orientation_error_below_deg = until.getInRange("ee_orientation_error_below_deg", 0, 180);
      }
      if (until.has("elapsed_s")) c.elapsed_s = until.getInRange("elapsed_s", 0.0, 1e9);
      c.impact_detected = until.get<bool>("impact_detected", false);
      c.object_seen = until.get<std::string>("object_seen", "");
      c.settle_s = until.getInRange("settle_s", 0.0, 1e9, 0.0);
      c.timeout_s = until.getInRange("timeout_s", 0.0, 1e9, c.timeout_s);
    } else {
      phase.until.pose_task = "ee_pose";
    }
    const std::string on_timeout = node.getChoice("on_timeout", {"next", "stay", "fail"}, "next");
    phase.on_timeout = on_timeout == "next"   ? Phase::OnTimeout::kNext
                       : on_timeout == "stay" ? Phase::OnTimeout::kStay
                                              : Phase::OnTimeout::kFail;
    phase.on_impact = node.get<std::string>("on_impact", "");
    phases.push_back(std::move(phase));
  }
  try {
    return Sequencer(std::move(phases), controller, limits);
  } catch (const std::invalid_argument& error) {
    sequence.fail(error.what());
  }
}

const Sequencer::TrackedObject* Sequencer::findObject(const std::string& name) const {
  for (const auto& [object, tracked] : objects_) {
    if (object == name) return &tracked;
  }
  return nullptr;
}

bool Sequencer::setObjectPose(const std::string& object, const Eigen::Isometry3d& world_from_object,
                              double time) {
  requireRotation(world_from_object.linear(), "object '" + object + "' orientation");
  if (!world_from_object.translation().allFinite()) {
    throw std::invalid_argument("object '" + object + "' position is not finite");
  }
  auto it = std::find_if(objects_.begin(), objects_.end(),
                         [&](const auto& entry) { return entry.first == object; });
  if (it == objects_.end()) return false;
  it->second.world_from_object = world_from_object;
  it->second.seen = true;
  it->second.time = time;
  ++it->second.poses_in_phase;
  return true;
}

void Sequencer::fail(const std::string& reason, const Eigen::Ref<const Eigen::VectorXd>& q,
                     QpController& controller) {
  failed_ = true;
  failed_name_ = "failed:" + phases_[index_].name;
  failure_reason_ = reason;
  pose_trajectories_.assign(phases_[index_].tasks.size(), std::nullopt);
  joint_trajectories_.assign(phases_[index_].tasks.size(), std::nullopt);
  // Hold where the arm is: nothing the failed phase asked for (a strike velocity, a pose
  // through an object) may go on.
  model::forwardKinematics(controller.model(), data_, q);
  for (const auto& task : controller.tasks()) {
    if (auto* pose_task = dynamic_cast<EndEffectorPoseTask*>(task.get())) {
      const Eigen::Isometry3d here =
          model::framePose(controller.model(), data_, pose_task->frame());
      PoseReference hold;
      hold.position = here.translation();
      hold.orientation = Eigen::Quaterniond(here.linear());
      pose_task->setReference(hold);
    } else if (auto* velocity_task = dynamic_cast<EndEffectorVelocityTask*>(task.get())) {
      velocity_task->setReference(Eigen::Vector3d::Zero());
    } else if (auto* posture_task = dynamic_cast<PostureTask*>(task.get())) {
      posture_task->setReference(q, Eigen::VectorXd::Zero(q.size()),
                                 Eigen::VectorXd::Zero(q.size()));
    }
  }
}

void Sequencer::notifyImpact(double time) {
  if (index_ >= 0 && !finished() && !failed_ && time >= phase_start_) impact_in_phase_ = true;
}

const std::string& Sequencer::phaseName() const {
  if (failed_) return failed_name_;
  static const std::string kIdle = "idle";
  if (index_ < 0) return kIdle;
  if (finished()) return done_name_;
  return phases_[index_].name;
}

void Sequencer::enter(int index, double time, const Eigen::Ref<const Eigen::VectorXd>& q,
                      QpController& controller) {
  index_ = index;
  phase_start_ = time;
  criteria_since_ = -1.0;
  impact_in_phase_ = false;
  if (finished()) return;  // the last references stay
  const Phase& phase = phases_[index_];
  history_.emplace_back(phase.name, time);
  for (auto& object : objects_) object.second.poses_in_phase = 0;
  pose_trajectories_.assign(phase.tasks.size(), std::nullopt);
  joint_trajectories_.assign(phase.tasks.size(), std::nullopt);
  // Object frames first: a phase aimed at an object that was never seen, or not lately, must
  // not start (the arm holds where it is).
  for (const PhaseTaskSetting& setting : phase.tasks) {
    for (const std::string& name :
         {setting.relative_to, setting.ik ? setting.ik->relative_to : std::string()}) {
      if (name.empty()) continue;
      const TrackedObject& object = *findObject(name);
      if (!object.seen) {
        fail("task '" + setting.task + "' is relative to object '" + name +
                 "', which has not been seen",
             q, controller);
        return;
      }
      if (time - object.time > limits_.max_object_age) {
        fail("task '" + setting.task + "' is relative to object '" + name + "', last seen " +
                 formatSeconds(time - object.time) + " ago (max_object_age " +
                 formatSeconds(limits_.max_object_age) + ")",
             q, controller);
        return;
      }
    }
  }
  // Inverse kinematics goals, before anything is applied: one that does not converge fails
  // the phase.
  std::vector<std::optional<Eigen::VectorXd>> ik_postures(phase.tasks.size());
  for (size_t i = 0; i < phase.tasks.size(); ++i) {
    const PhaseTaskSetting& setting = phase.tasks[i];
    if (!setting.ik) continue;
    const IkGoal& goal = *setting.ik;
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.translation() = goal.position;
    target.linear() = goal.orientation.toRotationMatrix();
    if (!goal.relative_to.empty())
      target = findObject(goal.relative_to)->world_from_object * target;
    const int frame = static_cast<EndEffectorPoseTask*>(controller.task(goal.pose_task))->frame();
    const Eigen::VectorXd seed = goal.seed.size() ? goal.seed : Eigen::VectorXd(q);
    const model::InverseKinematicsResult ik =
        model::inverseKinematics(controller.model(), frame, target, seed, seed);
    if (!ik.converged) {
      fail("inverse kinematics for '" + goal.pose_task + "' did not converge (" +
               std::to_string(1e3 * ik.position_error) + " mm, " +
               std::to_string(ik.orientation_error * 180.0 / M_PI) + " deg left)",
           q, controller);
      return;
    }
    ik_postures[i] = ik.q;
  }
  controller.setEstablishedContacts(phase.contacts);
  model::forwardKinematics(controller.model(), data_, q);
  for (size_t i = 0; i < phase.tasks.size(); ++i) {
    const PhaseTaskSetting& setting = phase.tasks[i];
    Task* task = controller.task(setting.task);
    if (setting.weight) task->setWeight(*setting.weight);
    // The target frame: world, or the object's pose now (latched for the phase).
    Eigen::Isometry3d world_from_target = Eigen::Isometry3d::Identity();
    if (!setting.relative_to.empty()) {
      world_from_target = findObject(setting.relative_to)->world_from_object;
    }
    const Eigen::Matrix3d target_axes = world_from_target.linear();
    // A new target sets the task's axes (the object's, or world); a weight alone keeps them.
    const bool new_target = setting.position || setting.velocity || !setting.relative_to.empty();
    if (auto* pose_task = dynamic_cast<EndEffectorPoseTask*>(task); pose_task && new_target) {
      pose_task->setTaskAxes(target_axes);
    } else if (auto* velocity_task = dynamic_cast<EndEffectorVelocityTask*>(task);
               velocity_task && new_target) {
      velocity_task->setTaskAxes(target_axes);
    }
    if (setting.position) {
      auto* pose_task = static_cast<EndEffectorPoseTask*>(task);
      const Eigen::Isometry3d start =
          model::framePose(controller.model(), data_, pose_task->frame());
      const Eigen::Quaterniond start_rotation(start.linear());
      const Eigen::Vector3d goal_position = world_from_target * *setting.position;
      const Eigen::Quaterniond goal_rotation =
          setting.orientation
              ? Eigen::Quaterniond(target_axes * setting.orientation->toRotationMatrix())
              : start_rotation;
      const double duration =
          setting.duration_s > 0.0
              ? setting.duration_s
              : PoseTrajectory::durationFor(start.translation(), start_rotation, goal_position,
                                            goal_rotation, limits_.max_linear_speed,
                                            limits_.max_angular_speed, limits_.min_duration);
      pose_trajectories_[i].emplace(start.translation(), start_rotation, goal_position,
                                    goal_rotation, duration);
    }
    if (setting.posture || ik_postures[i]) {
      const Eigen::VectorXd& goal = ik_postures[i] ? *ik_postures[i] : *setting.posture;
      const double largest_step = (goal - q).cwiseAbs().maxCoeff();
      const double duration =
          setting.duration_s > 0.0
              ? setting.duration_s
              : std::max(limits_.min_duration, 1.875 * largest_step / limits_.max_joint_speed);
      joint_trajectories_[i].emplace(q, goal, duration);
    }
    if (setting.velocity) {
      static_cast<EndEffectorVelocityTask*>(task)->setReference(target_axes * *setting.velocity);
    }
    if (setting.force) static_cast<ContactForceTask*>(task)->setTarget(*setting.force);
  }
}

bool Sequencer::complete(double time, const QpController& controller) {
  const Phase& phase = phases_[index_];
  const CompletionCriteria& until = phase.until;
  const double elapsed = time - phase_start_;
  bool holding = true;
  bool any_criterion = false;
  if (isSet(until.elapsed_s)) {
    any_criterion = true;
    holding = holding && elapsed >= until.elapsed_s;
  }
  if (until.impact_detected) {
    any_criterion = true;
    holding = holding && impact_in_phase_;
  }
  if (!until.object_seen.empty()) {
    any_criterion = true;
    const TrackedObject* tracked = findObject(until.object_seen);
    holding = holding && tracked && tracked->poses_in_phase > 0;
  }
  if (isSet(until.position_error_below) || isSet(until.orientation_error_below_deg)) {
    any_criterion = true;
    // Judge against the goal, not the moving reference: the trajectory must have ended.
    for (size_t i = 0; i < phase.tasks.size(); ++i) {
      if (phase.tasks[i].task == until.pose_task && pose_trajectories_[i]) {
        holding = holding && elapsed >= pose_trajectories_[i]->duration();
      }
    }
    for (const auto& task : controller.tasks()) {
      if (task->name() != until.pose_task) continue;
      const auto* pose_task = static_cast<const EndEffectorPoseTask*>(task.get());
      if (isSet(until.position_error_below)) {
        holding = holding && pose_task->positionError() < until.position_error_below;
      }
      if (isSet(until.orientation_error_below_deg)) {
        holding = holding && pose_task->orientationErrorDeg() < until.orientation_error_below_deg;
      }
    }
  }
  if (!any_criterion) holding = false;  // only the timeout ends such a phase
  if (holding) {
    if (criteria_since_ < 0.0) criteria_since_ = time;
    if (time - criteria_since_ >= until.settle_s) return true;
  } else {
    criteria_since_ = -1.0;
  }
  return false;
}

void Sequencer::update(double time, const Eigen::Ref<const Eigen::VectorXd>& q,
                       QpController& controller) {
  if (index_ < 0) {
    enter(0, time, q, controller);
  } else if (!finished() && !failed_) {
    if (impact_in_phase_ && on_impact_index_[index_] >= 0) {
      enter(on_impact_index_[index_], time, q, controller);
    } else if (complete(time, controller)) {
      enter(index_ + 1, time, q, controller);
    } else if (time - phase_start_ >= phases_[index_].until.timeout_s) {
      switch (phases_[index_].on_timeout) {
        case Phase::OnTimeout::kNext:
          enter(index_ + 1, time, q, controller);
          break;
        case Phase::OnTimeout::kStay:
          break;
        case Phase::OnTimeout::kFail:
          fail("timeout after " + formatSeconds(phases_[index_].until.timeout_s), q, controller);
          break;
      }
    }
  }
  if (!finished() && !failed_) applyReferences(time, controller);
}

void Sequencer::applyReferences(double time, QpController& controller) {
  const Phase& phase = phases_[index_];
  const double elapsed = time - phase_start_;
  for (size_t i = 0; i < phase.tasks.size(); ++i) {
    if (pose_trajectories_[i]) {
      static_cast<EndEffectorPoseTask*>(controller.task(phase.tasks[i].task))
          ->setReference(pose_trajectories_[i]->sample(elapsed));
    }
    if (joint_trajectories_[i]) {
      joint_trajectories_[i]->sample(elapsed, &joint_position_, &joint_velocity_,
                                     &joint_acceleration_);
      static_cast<PostureTask*>(controller.task(phase.tasks[i].task))
          ->setReference(joint_position_, joint_velocity_, joint_acceleration_);
    }
  }
}

}  // namespace jolt::control
