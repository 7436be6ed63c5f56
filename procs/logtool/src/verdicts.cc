#include "jolt/logtool/verdicts.h"

#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "jolt/config/yaml_archive.h"
#include "jolt/control/kinds/com_half_plane.h"
#include "jolt/control/yaml/clearance_monitor.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/logtool/messages.h"
#include "jolt/logtool/realtime_counts.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::logtool {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kMetresToMm = 1e3;
// Phases the controller reports before a sequence starts or without one.
const std::set<std::string> kNotSequencePhases = {"idle", "hold", "qp"};
constexpr const char* kDonePhase = "done";
constexpr const char* kFailedPrefix = "failed:";
constexpr size_t kMaxNamedTimeouts = 16;  // timed-out phases named in the verdict
constexpr size_t kMaxListedPhases = 24;   // phase entries listed in the verdict

std::string format(const char* fmt, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), fmt, value);
  return text;
}

std::string seconds(double t) { return format("t = %.3f s", t); }

Eigen::Isometry3d poseOf(const double* p, const double* q) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  pose.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  return pose;
}

Verdict verdictOf(std::string check, bool passed, std::string measured, std::string limit) {
  return {std::move(check), passed ? Outcome::kPass : Outcome::kFail, std::move(measured),
          std::move(limit)};
}

Verdict notApplicable(std::string check, std::string why) {
  return {std::move(check), Outcome::kNotApplicable, std::move(why), ""};
}

// The controller's com_half_plane entry (the first of that kind), if any.
std::optional<control::ComHalfPlaneSettings> comPlaneOf(const config::Node& root, int nv) {
  const config::Node constraints = root["controller"]["qp"]["constraints"];
  if (!constraints.isMap()) return std::nullopt;
  for (const std::string& name : constraints.keys()) {
    const config::Node node = constraints[name];
    if (node.get<std::string>("type", name) != control::ComHalfPlaneConstraint::kType) continue;
    return config::load<control::ComHalfPlaneConfig>(node, config::Dimensions{nv},
                                                     {"type", "enabled", "relaxable"})
        .resolved();
  }
  return std::nullopt;
}

}  // namespace

const char* outcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kPass:
      return "PASS";
    case Outcome::kFail:
      return "FAIL";
    case Outcome::kNotApplicable:
      return "n/a";
  }
  return "?";
}

void BoundCounts::add(double time, const BoundFlags& flags) {
  ++samples;
  robot_impacts += flags.robot_impacts;
  auto count = [time](bool flagged, int64_t* n, double* first) {
    if (!flagged) return;
    if (*n == 0) *first = time;
    ++*n;
  };
  // Requested: the command asked for a torque beyond tau_max (the drives clip it).
  count(flags.torque, &requested, &first_requested);
  // Carried: a robot impact loaded a joint beyond its resilience bound (the flag is set in the
  // one sample that ends the impact's impulsive phase: one count per impact).
  count(flags.carried_torque || flags.carried_peak, &carried, &first_carried);
  // Motion: the arm moved beyond qd_max or outside [q_min, q_max].
  count(flags.velocity || flags.position, &motion, &first_motion);
}

void judgeBounds(const BoundsExpect& expect, const BoundCounts& counts, std::vector<Verdict>* out) {
  const bool sampled = counts.samples > 0;
  auto judged = [&](const char* check, int64_t count, double first, int64_t max,
                    const std::string& of) {
    out->push_back(verdictOf(check, sampled && count <= max,
                             sampled ? std::to_string(count) + " of " + of +
                                           (count > 0 ? ", first at " + seconds(first) : "")
                                     : std::string("no SIM_TRUTH samples"),
                             "<= " + std::to_string(max)));
  };
  const std::string samples = std::to_string(counts.samples) + " SIM_TRUTH samples";
  if (expect.requested) {
    judged("bounds requested", counts.requested, counts.first_requested, *expect.requested,
           samples);
  }
  if (expect.carried) {
    judged("bounds carried", counts.carried, counts.first_carried, *expect.carried,
           std::to_string(counts.robot_impacts) + " robot impacts");
  }
  if (expect.motion) {
    judged("bounds motion", counts.motion, counts.first_motion, *expect.motion, samples);
  }
}

ExpectConfig expectFromConfig(const config::Node& root) {
  return config::load<ExpectConfig>(root["expect"]);
}

// What the checks need, gathered while the log is read. Times are sim time [s] (the stamps of
// the messages, never the log's receive stamps).
struct VerdictSection::Measures {
  ExpectConfig expect;

  // Phases (CONTROL_STATUS), final task errors, fallbacks.
  int64_t statuses = 0;
  std::vector<std::pair<std::string, double>> phases;  // entered, with the time
  int32_t phase_timeouts = 0;
  std::vector<std::string> timed_out;  // the phase running when the count rose
  std::vector<std::string> task_names;
  std::vector<double> task_errors;
  double last_status_time = 0.0;
  int64_t fallbacks = 0;
  double first_fallback_time = -1.0;

  // Robot model (clearance, CoM).
  std::unique_ptr<model::Model> model;
  std::unique_ptr<model::Data> data;
  int64_t states = 0;
  std::vector<double> last_q;  // of the last ROBOT_STATE (final positions)
  double last_state_time = 0.0;

  // Clearance (the controller's obstacles, free objects at their true pose).
  std::unique_ptr<control::ClearanceMonitor> clearance;
  std::string clearance_missing;  // why there is no monitor
  control::Clearance closest;
  double closest_time = 0.0;

  // Bounds (SIM_TRUTH).
  BoundCounts bounds;

  // Vision (OBJECT_POSE against SIM_TRUTH at the image time).
  std::map<std::string, std::map<int64_t, Eigen::Isometry3d>> truth_by_object;
  std::vector<jolt_msgs::object_pose_t> estimates;

  // CoM margin.
  std::optional<control::ComHalfPlaneSettings> com_plane;
  double min_margin = kInf;
  double min_margin_time = 0.0;

  RealtimeCounts realtime;

  void onState(const jolt_msgs::robot_state_t& m);
  void onStatus(const jolt_msgs::control_status_t& m);
  void onTruth(const jolt_msgs::sim_truth_t& m);

  std::vector<Verdict> judge() const;
  void judgePhases(std::vector<Verdict>* out) const;
  void judgeFinalPositions(std::vector<Verdict>* out) const;
  void judgeVision(std::vector<Verdict>* out) const;
  void judgeRealtime(std::vector<Verdict>* out) const;
};

void VerdictSection::Measures::onState(const jolt_msgs::robot_state_t& m) {
  ++states;
  last_q = m.q;
  last_state_time = 1e-6 * static_cast<double>(m.utime);
  const double time = 1e-6 * static_cast<double>(m.utime);
  if (clearance && clearance->update(m.q)) {
    const control::Clearance& now = clearance->minimum();
    if (now.distance < closest.distance) {
      closest = now;
      closest_time = time;
    }
  }
  if (com_plane && model && static_cast<int>(m.q.size()) == model->nv()) {
    const Eigen::Map<const Eigen::VectorXd> q(m.q.data(), static_cast<Eigen::Index>(m.q.size()));
    if (!q.allFinite()) return;
    const Eigen::Vector3d& c = model::centerOfMass(*model, *data, q);
    const double margin = com_plane->offset - com_plane->normal.dot(c);
    if (margin < min_margin) {
      min_margin = margin;
      min_margin_time = time;
    }
  }
}

void VerdictSection::Measures::onStatus(const jolt_msgs::control_status_t& m) {
  ++statuses;
  const double time = 1e-6 * static_cast<double>(m.utime);
  // The count only rises; the phase running then is named (at most kMaxNamedTimeouts: a
  // forged or corrupt status may carry any count).
  if (m.phase_timeouts > phase_timeouts && !phases.empty()) {
    const int64_t rise = static_cast<int64_t>(m.phase_timeouts) - phase_timeouts;
    for (int64_t i = 0; i < rise && timed_out.size() < kMaxNamedTimeouts; ++i) {
      timed_out.push_back(phases.back().first);
    }
  }

  phase_timeouts = std::max(phase_timeouts, m.phase_timeouts);
  if (!kNotSequencePhases.count(m.phase) && (phases.empty() || phases.back().first != m.phase)) {
    phases.emplace_back(m.phase, time);
  }
  task_names = m.task_names;
  task_errors = m.task_errors;
  last_status_time = time;
  if (m.fallback_active) {
    if (fallbacks == 0) first_fallback_time = time;
    ++fallbacks;
  }
}

void VerdictSection::Measures::onTruth(const jolt_msgs::sim_truth_t& m) {
  const double time = 1e-6 * static_cast<double>(m.utime);
  auto any = [](const std::vector<int8_t>& flags) {
    return std::any_of(flags.begin(), flags.end(), [](int8_t f) { return f != 0; });
  };
  BoundFlags flags;
  flags.torque = any(m.torque_bound_exceeded);
  flags.velocity = any(m.velocity_bound_exceeded);
  flags.position = any(m.position_bound_exceeded);
  flags.carried_torque = any(m.carried_torque_exceeded);
  flags.carried_peak = any(m.carried_peak_exceeded);
  for (const jolt_msgs::impact_record_t& impact : m.impacts) {
    flags.robot_impacts += impact.num_carried > 0;  // robot pairs carry a load, others none
  }
  bounds.add(time, flags);
  const bool vision = expect.vision.has_value();
  for (const jolt_msgs::object_state_t& object : m.objects) {
    const Eigen::Isometry3d pose = poseOf(object.position, object.orientation);
    if (clearance) clearance->setObstaclePose(object.name, pose);
    if (vision) truth_by_object[object.name][m.utime] = pose;
  }
}

void VerdictSection::Measures::judgePhases(std::vector<Verdict>* out) const {
  if (!expect.phases) return;
  std::string measured, limit;
  for (size_t i = 0; i < phases.size() && i < kMaxListedPhases; ++i) {
    measured +=
        (measured.empty() ? "" : " -> ") + phases[i].first + format(" @%.2f s", phases[i].second);
  }
  if (phases.size() > kMaxListedPhases) {
    measured += " -> ... (" + std::to_string(phases.size() - kMaxListedPhases) + " more)";
  }
  for (const std::string& phase : *expect.phases) limit += phase + " -> ";
  limit += kDonePhase;
  if (statuses == 0) {
    out->push_back(verdictOf("phases", false, "no CONTROL_STATUS in the log", limit));
  } else {
    // The expected phases as a subsequence of the entered ones, then done.
    size_t next = 0;
    for (const auto& [phase, time] : phases) {
      if (next < expect.phases->size() && phase == (*expect.phases)[next]) ++next;
    }
    const std::string last = phases.empty() ? std::string("(none)") : phases.back().first;
    const bool done = last == kDonePhase;
    std::string why;
    if (next < expect.phases->size()) {
      why = "; never entered " + (*expect.phases)[next];
    } else if (!done) {
      why = last.rfind(kFailedPrefix, 0) == 0 ? "; the sequence failed"
                                              : "; the run ended before the sequence did";
    }
    out->push_back(
        verdictOf("phases", next == expect.phases->size() && done,
                  (measured.empty() ? std::string("(no sequence phase)") : measured) + why, limit));
  }
  const int64_t max_timeouts = expect.max_phase_timeouts.value_or(0);
  std::string which;
  for (const std::string& phase : timed_out) which += (which.empty() ? " (" : ", ") + phase;
  if (!which.empty()) which += ")";
  out->push_back(verdictOf("phase timeouts", statuses > 0 && phase_timeouts <= max_timeouts,
                           statuses > 0 ? std::to_string(phase_timeouts) + which
                                        : std::string("no CONTROL_STATUS in the log"),
                           "<= " + std::to_string(max_timeouts)));
}

void VerdictSection::Measures::judgeFinalPositions(std::vector<Verdict>* out) const {
  for (const FinalPositionExpect& want : expect.final_positions) {
    const std::string check = "final " + want.frame + " position";
    const std::string limit = "<= " + format("%.1f mm", kMetresToMm * want.max) + " from [" +
                              format("%.3f", want.target.x()) + ", " +
                              format("%.3f", want.target.y()) + ", " +
                              format("%.3f", want.target.z()) + "] m";
    if (!model) {
      out->push_back(verdictOf(check, false, clearance_missing, limit));
      continue;
    }
    const Eigen::Map<const Eigen::VectorXd> q(last_q.data(),
                                              static_cast<Eigen::Index>(last_q.size()));
    if (states == 0 || q.size() != model->nv() || !q.allFinite()) {
      out->push_back(verdictOf(check, false, "no usable ROBOT_STATE in the log", limit));
      continue;
    }
    int frame = -1;
    try {
      frame = model->frameId(want.frame);
    } catch (const std::out_of_range& error) {
      out->push_back(verdictOf(check, false, error.what(), limit));
      continue;
    }
    model::forwardKinematics(*model, *data, q);
    const Eigen::Vector3d p = model::framePose(*model, *data, frame).translation();
    const double distance = (p - want.target).norm();
    out->push_back(verdictOf(check, distance <= want.max,
                             format("%.1f mm", kMetresToMm * distance) + " (at [" +
                                 format("%.3f", p.x()) + ", " + format("%.3f", p.y()) + ", " +
                                 format("%.3f", p.z()) + "] m, " + seconds(last_state_time) + ")",
                             limit));
  }
}

void VerdictSection::Measures::judgeVision(std::vector<Verdict>* out) const {
  if (!expect.vision) return;
  const VisionExpect& want = *expect.vision;
  std::map<std::string, int64_t> judged;
  double worst_position = 0.0, worst_angle = 0.0, worst_position_time = 0.0;
  std::string worst_object;
  int64_t unjudged = 0;
  for (const jolt_msgs::object_pose_t& pose : estimates) {
    if (!want.objects.empty() && std::find(want.objects.begin(), want.objects.end(),
                                           pose.object_name) == want.objects.end()) {
      continue;
    }
    const auto object = truth_by_object.find(pose.object_name);
    const auto truth = object == truth_by_object.end() ? decltype(object->second.end()){}
                                                       : object->second.find(pose.utime);
    if (object == truth_by_object.end() || truth == object->second.end()) {
      ++unjudged;
      continue;
    }
    ++judged[pose.object_name];
    const Eigen::Isometry3d seen = poseOf(pose.position, pose.orientation);
    const double position = (seen.translation() - truth->second.translation()).norm();
    const double angle =
        Eigen::AngleAxisd(seen.linear().transpose() * truth->second.linear()).angle() * kRadToDeg;
    if (position > worst_position) {
      worst_position = position;
      worst_position_time = 1e-6 * static_cast<double>(pose.utime);
      worst_object = pose.object_name;
    }
    worst_angle = std::max(worst_angle, angle);
  }
  int64_t total = 0;
  std::string counts;
  for (const auto& [name, count] : judged) {
    total += count;
    counts += (counts.empty() ? "" : ", ") + name + " " + std::to_string(count);
  }
  for (const std::string& name : want.objects) {
    if (!judged.count(name)) counts += (counts.empty() ? "" : ", ") + name + " 0";
  }
  bool every_object = true;
  for (const std::string& name : want.objects) {
    every_object = every_object && judged.count(name) && judged.at(name) >= want.min_estimates;
  }
  out->push_back(verdictOf("vision estimates", total >= want.min_estimates && every_object,
                           std::to_string(total) + " judged (" +
                               (counts.empty() ? "none" : counts) + ")" +
                               (unjudged ? ", " + std::to_string(unjudged) + " without truth" : ""),
                           ">= " + std::to_string(want.min_estimates) + " per object"));
  out->push_back(verdictOf("vision position error",
                           total > 0 && worst_position <= want.max_position_error,
                           total > 0 ? format("%.2f mm", kMetresToMm * worst_position) + " (" +
                                           worst_object + ", " + seconds(worst_position_time) + ")"
                                     : std::string("no estimate to judge"),
                           "<= " + format("%.2f mm", kMetresToMm * want.max_position_error)));
  out->push_back(verdictOf("vision orientation error",
                           total > 0 && worst_angle <= want.max_orientation_error_deg,
                           total > 0 ? format("%.2f deg", worst_angle) : "no estimate to judge",
                           "<= " + format("%.2f deg", want.max_orientation_error_deg)));
}

void VerdictSection::Measures::judgeRealtime(std::vector<Verdict>* out) const {
  const RealtimeExpect& want = expect.realtime;
  if (realtime.empty()) {
    out->push_back(notApplicable("braked steps", "no ROBOT_STATE in the log"));
    return;
  }
  const int64_t steps = realtime.steps();
  const double braked = RealtimeCounts::percent(realtime.braked(), steps);
  out->push_back(verdictOf("braked steps", braked <= want.max_braked_percent,
                           std::to_string(realtime.braked()) + " of " + std::to_string(steps) +
                               format(" (%.2f%%)", braked),
                           "<= " + format("%.2f%%", want.max_braked_percent)));
  // Wall-clock timing means nothing in lock-step or fast runs (the simulator waits for, or
  // races, the controller).
  if (realtime.mode() != "realtime") {
    const std::string why =
        (realtime.mode().empty() ? std::string("unknown-mode") : realtime.mode()) +
        " run: wall-clock timing is not judged";
    out->push_back(notApplicable("overruns", why));
    out->push_back(notApplicable("deadline misses", why));
    return;
  }
  const double overruns = RealtimeCounts::percent(realtime.overruns(), steps);
  out->push_back(verdictOf("overruns", overruns <= want.max_overrun_percent,
                           std::to_string(realtime.overruns()) + format(" (%.2f%%)", overruns),
                           "<= " + format("%.2f%%", want.max_overrun_percent)));
  if (realtime.controllerCycles() == 0) {
    out->push_back(verdictOf("deadline misses", false, "no CONTROL_STATUS in the log",
                             "<= " + format("%.2f%%", want.max_deadline_miss_percent)));
    return;
  }
  const double misses =
      RealtimeCounts::percent(realtime.deadlineMisses(), realtime.controllerCycles());
  out->push_back(verdictOf("deadline misses", misses <= want.max_deadline_miss_percent,
                           std::to_string(realtime.deadlineMisses()) + " of " +
                               std::to_string(realtime.controllerCycles()) +
                               format(" cycles (%.2f%%)", misses),
                           "<= " + format("%.2f%%", want.max_deadline_miss_percent)));
}

std::vector<Verdict> VerdictSection::Measures::judge() const {
  std::vector<Verdict> out;
  judgePhases(&out);
  for (const FinalErrorExpect& want : expect.final_errors) {
    const std::string check = "final " + want.error;
    const std::string limit = "<= " + format("%.4g", want.max);
    if (statuses == 0) {
      out.push_back(verdictOf(check, false, "no CONTROL_STATUS in the log", limit));
      continue;
    }
    const auto it = std::find(task_names.begin(), task_names.end(), want.error);
    if (it == task_names.end() ||
        static_cast<size_t>(it - task_names.begin()) >= task_errors.size()) {
      std::string labels;
      for (const std::string& name : task_names) labels += (labels.empty() ? "" : ", ") + name;
      out.push_back(verdictOf(check, false,
                              "no such task error (CONTROL_STATUS has: " + labels + ")", limit));
      continue;
    }
    const double value = task_errors[it - task_names.begin()];
    out.push_back(verdictOf(check, value <= want.max,
                            format("%.4g", value) + " (" + seconds(last_status_time) + ")", limit));
  }
  judgeFinalPositions(&out);
  if (expect.clearance) {
    const std::string limit = ">= " + format("%.1f mm", kMetresToMm * expect.clearance->min);
    if (!clearance) {
      out.push_back(verdictOf("clearance", false, clearance_missing, limit));
    } else if (states == 0) {
      out.push_back(verdictOf("clearance", false, "no ROBOT_STATE in the log", limit));
    } else if (!std::isfinite(closest.distance)) {
      out.push_back(
          verdictOf("clearance", true,
                    "> " + format("%.0f mm", kMetresToMm * control::ClearanceMonitor::kReach) +
                        " (no obstacle within reach)",
                    limit));
    } else {
      out.push_back(verdictOf("clearance", closest.distance >= expect.clearance->min,
                              format("%.1f mm", kMetresToMm * closest.distance) + " (" +
                                  closest.capsule + " - " + closest.obstacle + ", " +
                                  seconds(closest_time) + ")",
                              limit));
    }
  }
  if (expect.bounds) judgeBounds(*expect.bounds, bounds, &out);
  if (expect.max_fallbacks) {
    out.push_back(verdictOf(
        "fallbacks", statuses > 0 && fallbacks <= *expect.max_fallbacks,
        statuses > 0 ? std::to_string(fallbacks) + " QP fallback cycles" +
                           (fallbacks > 0 ? ", first at " + seconds(first_fallback_time) : "")
                     : std::string("no CONTROL_STATUS in the log"),
        "<= " + std::to_string(*expect.max_fallbacks)));
  }
  judgeVision(&out);
  if (expect.hitting) {
    out.push_back(notApplicable("hitting", "judged by the hitting experiment (tests/hitting)"));
  }
  if (expect.com) {
    const std::string limit = ">= " + format("%.1f mm", kMetresToMm * expect.com->min_margin);
    if (!com_plane) {
      out.push_back(verdictOf("CoM margin", false,
                              "no plane (expect.com.normal/offset, or a com_half_plane constraint)",
                              limit));
    } else if (!std::isfinite(min_margin)) {
      out.push_back(verdictOf("CoM margin", false, "no ROBOT_STATE in the log", limit));
    } else {
      out.push_back(verdictOf(
          "CoM margin", min_margin >= expect.com->min_margin,
          format("%.1f mm", kMetresToMm * min_margin) + " (" + seconds(min_margin_time) + ")",
          limit));
    }
  }
  judgeRealtime(&out);
  return out;
}

VerdictSection::VerdictSection(std::unique_ptr<Measures> measures)
    : measures_(std::move(measures)) {}
VerdictSection::~VerdictSection() = default;

void VerdictSection::consume(const Event& event, const std::string& type) {
  Measures& m = *measures_;
  m.realtime.consume(event, type);
  if (type == "robot_state_t") {
    jolt_msgs::robot_state_t msg;
    if (decodeAs(event.data, event.size, msg)) m.onState(msg);
  } else if (type == "control_status_t") {
    jolt_msgs::control_status_t msg;
    if (decodeAs(event.data, event.size, msg)) m.onStatus(msg);
  } else if (type == "sim_truth_t") {
    jolt_msgs::sim_truth_t msg;
    if (decodeAs(event.data, event.size, msg)) m.onTruth(msg);
  } else if (type == "object_pose_t" && m.expect.vision) {
    jolt_msgs::object_pose_t msg;
    if (decodeAs(event.data, event.size, msg) &&
        msg.status == jolt_msgs::object_pose_t::STATUS_OK) {
      m.estimates.push_back(msg);
    }
  }
}

std::vector<Verdict> VerdictSection::verdicts() const { return measures_->judge(); }

bool VerdictSection::passed() const {
  for (const Verdict& verdict : verdicts()) {
    if (verdict.outcome == Outcome::kFail) return false;
  }
  return true;
}

void VerdictSection::print(std::ostream& out) const { printVerdicts(out, verdicts()); }

void printVerdicts(std::ostream& out, const std::vector<Verdict>& all) {
  std::vector<std::string> failed;
  int judged = 0;
  for (const Verdict& verdict : all) {
    char line[96];
    std::snprintf(line, sizeof(line), "  %-4s  %-30s ", outcomeName(verdict.outcome),
                  verdict.check.c_str());
    out << line << verdict.measured;
    if (!verdict.limit.empty()) out << "  [expected " << verdict.limit << "]";
    out << "\n";
    if (verdict.outcome != Outcome::kNotApplicable) ++judged;
    if (verdict.outcome == Outcome::kFail) failed.push_back(verdict.check);
  }
  if (failed.empty()) {
    out << "  verdict: PASS (" << judged << " checks)\n";
  } else {
    out << "  verdict: FAIL (" << failed.size() << " of " << judged << " checks failed:";
    for (size_t i = 0; i < failed.size(); ++i) out << (i ? "," : "") << " " << failed[i];
    out << ")\n";
  }
}

std::unique_ptr<VerdictSection> makeVerdictSection(const config::Node& root) {
  auto measures = std::make_unique<VerdictSection::Measures>();
  measures->expect = expectFromConfig(root);
  const ExpectConfig& expect = measures->expect;
  const bool needs_model = expect.clearance || expect.com || !expect.final_positions.empty();
  if (needs_model) {
    if (!root["controller"].isDefined()) {
      measures->clearance_missing = "no controller section: no robot model";
    } else {
      control::ScenarioRobot robot = control::scenarioRobotFromConfig(root);
      measures->model = std::move(robot.model);
      measures->data = std::make_unique<model::Data>(*measures->model);
    }
  }
  if (expect.clearance && measures->model) {
    measures->clearance = control::ClearanceMonitor::fromConfig(root);
    if (!measures->clearance) {
      measures->clearance_missing = "the controller has no collision constraint (no obstacles)";
    }
  }
  if (expect.com && measures->model) {
    std::optional<control::ComHalfPlaneSettings> plane = comPlaneOf(root, measures->model->nv());
    if (expect.com->normal && expect.com->offset) {
      plane = plane.value_or(control::ComHalfPlaneSettings{});
      plane->normal = *expect.com->normal;
      plane->offset = *expect.com->offset;
    } else if (expect.com->normal || expect.com->offset) {
      root["expect"]["com"].fail("give both normal and offset, or neither (the controller's)");
    }
    measures->com_plane = plane;
  }
  return std::unique_ptr<VerdictSection>(new VerdictSection(std::move(measures)));
}

}  // namespace jolt::logtool
