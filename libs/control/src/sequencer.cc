#include "jolt/control/sequencer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "jolt/control/validation.h"

namespace jolt::control {
namespace {

bool isSet(double value) { return !std::isnan(value); }

std::string formatSeconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g s", seconds);
  return text;
}

bool hasErrorLabel(const Task& task, const std::string& label) {
  const std::vector<std::string>& labels = task.errorLabels();
  return std::find(labels.begin(), labels.end(), label) != labels.end();
}

}  // namespace

void CompletionCriteria::positionErrorBelow(const std::string& pose_task, double metres) {
  errors_below.push_back({pose_task, pose_task + ".position_m", metres});
}

void CompletionCriteria::orientationErrorBelow(const std::string& pose_task, double degrees) {
  errors_below.push_back({pose_task, pose_task + ".orientation_deg", degrees});
}

Sequencer::Sequencer(std::vector<Phase> phases, const QpController& controller,
                     SequencerLimits limits)
    : phases_(std::move(phases)), limits_(limits), data_(controller.model()) {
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
    PhaseGoals goals;
    for (const PhaseTaskSetting& setting : phase.tasks) {
      const Task* task = controller.task(setting.task);
      if (!task) throw std::invalid_argument(where + ": unknown task '" + setting.task + "'");
      try {
        goals.goals.push_back(task->makeGoal(setting, controller));
      } catch (const FieldError& error) {
        throw std::invalid_argument(where + ": task '" + setting.task + "': " + error.what());
      }
    }
    auto track = [this](const std::string& object) {
      if (object.empty() || findObject(object)) return;
      objects_.emplace_back(object, TrackedObject{});
    };
    track(phase.until.object_seen);
    for (const auto& goal : goals.goals) {
      for (const std::string& object : goal->objects()) track(object);
    }
    goals_.push_back(std::move(goals));
    for (const std::string& contact : phase.contacts) {
      bool known = false;
      for (const ContactPoint& point : controller.contactPoints()) known |= point.name == contact;
      if (!known) throw std::invalid_argument(where + ": unknown contact '" + contact + "'");
    }
    for (const CompletionCriteria::ErrorBelow& criterion : phase.until.errors_below) {
      const Task* task = controller.task(criterion.task);
      if (!task || !hasErrorLabel(*task, criterion.label)) {
        throw std::invalid_argument(where + ": completion criteria need the error '" +
                                    criterion.label + "' of a task '" + criterion.task + "'");
      }
    }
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

GoalContext Sequencer::goalContext(const QpController& controller, const Eigen::VectorXd& q) const {
  GoalContext context;
  context.controller = &controller;
  context.data = &data_;
  context.q = &q;
  context.limits = &limits_;
  context.object_pose = [this](const std::string& name) {
    return findObject(name)->world_from_object;
  };
  return context;
}

void Sequencer::fail(const std::string& reason, const Eigen::Ref<const Eigen::VectorXd>& q,
                     QpController& controller) {
  failed_ = true;
  failed_name_ = "failed:" + phases_[index_].name;
  failure_reason_ = reason;
  // Hold where the arm is: nothing the failed phase asked for (a strike velocity, a pose
  // through an object) may go on.
  model::forwardKinematics(controller.model(), data_, q);
  q_ = q;
  for (const auto& task : controller.tasks()) task->hold(controller.model(), data_, q_);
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

std::string Sequencer::checkObjects(const Phase& phase, const PhaseGoals& goals,
                                    double time) const {
  for (size_t i = 0; i < phase.tasks.size(); ++i) {
    for (const std::string& name : goals.goals[i]->objects()) {
      const TrackedObject& object = *findObject(name);
      const std::string& task = phase.tasks[i].task;
      if (!object.seen) {
        return "task '" + task + "' is relative to object '" + name + "', which has not been seen";
      }
      if (time - object.time > limits_.max_object_age) {
        return "task '" + task + "' is relative to object '" + name + "', last seen " +
               formatSeconds(time - object.time) + " ago (max_object_age " +
               formatSeconds(limits_.max_object_age) + ")";
      }
    }
  }
  return "";
}

void Sequencer::enter(int index, double time, const Eigen::Ref<const Eigen::VectorXd>& q,
                      QpController& controller) {
  index_ = index;
  phase_start_ = time;
  criteria_since_ = -1.0;
  timeout_counted_ = false;
  impact_in_phase_ = false;
  if (finished()) return;  // the last references stay
  const Phase& phase = phases_[index_];
  PhaseGoals& goals = goals_[index_];
  history_.emplace_back(phase.name, time);
  for (auto& object : objects_) object.second.poses_in_phase = 0;
  // Object frames first: a phase aimed at an object that was never seen, or not lately, must
  // not start (the arm holds where it is).
  if (const std::string why = checkObjects(phase, goals, time); !why.empty()) {
    fail(why, q, controller);
    return;
  }
  q_ = q;
  const GoalContext context = goalContext(controller, q_);
  // What may fail (inverse kinematics), before anything is applied: it fails the phase.
  for (const auto& goal : goals.goals) {
    if (const std::string why = goal->prepare(context); !why.empty()) {
      fail(why, q, controller);
      return;
    }
  }
  controller.setEstablishedContacts(phase.contacts);
  model::forwardKinematics(controller.model(), data_, q);
  for (size_t i = 0; i < phase.tasks.size(); ++i) {
    const PhaseTaskSetting& setting = phase.tasks[i];
    Task* task = controller.task(setting.task);
    if (setting.weight) task->setWeight(*setting.weight);
    goals.goals[i]->start(context, *task);
  }
}

bool Sequencer::errorsBelow(double elapsed, const QpController& controller) const {
  const Phase& phase = phases_[index_];
  bool holding = true;
  for (const CompletionCriteria::ErrorBelow& criterion : phase.until.errors_below) {
    // Judge against the goal, not the moving reference: the trajectory must have ended.
    for (size_t i = 0; i < phase.tasks.size(); ++i) {
      if (phase.tasks[i].task == criterion.task) {
        holding = holding && elapsed >= goals_[index_].goals[i]->settleTime();
      }
    }
    const Task& task = *controller.task(criterion.task);
    const std::vector<std::string>& labels = task.errorLabels();
    const size_t label = std::find(labels.begin(), labels.end(), criterion.label) - labels.begin();
    holding = holding && task.errorValues()[label] < criterion.below;
  }
  return holding;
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
  if (!until.errors_below.empty()) {
    any_criterion = true;
    holding = holding && errorsBelow(elapsed, controller);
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
      if (!timeout_counted_) timed_out_.push_back(phases_[index_].name);
      timeout_counted_ = true;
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
    goals_[index_].goals[i]->apply(elapsed, *controller.task(phase.tasks[i].task));
  }
}

}  // namespace jolt::control
