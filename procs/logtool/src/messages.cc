#include "jolt/logtool/messages.h"

#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/impact_event_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>
#include <jolt_msgs/planner_status_t.hpp>
#include <jolt_msgs/procman_orders_t.hpp>
#include <jolt_msgs/procman_output_t.hpp>
#include <jolt_msgs/procman_status_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>
#include <jolt_msgs/task_targets_t.hpp>

#include <cmath>
#include <cstdio>
#include <limits>

// Every jolt_msgs type the tools recognise, for the per-type code below.
// clang-format off
#define JOLT_MESSAGE_TYPES(X)                                                         \
  X(robot_state_t) X(robot_command_t) X(sim_truth_t) X(control_status_t)             \
  X(heartbeat_t) X(procman_status_t) X(procman_output_t) X(procman_orders_t)         \
  X(impact_event_t) X(object_pose_t) X(planner_status_t) X(sim_control_t)            \
  X(task_targets_t) X(camera_image_t)
// clang-format on

namespace jolt::logtool {
namespace {

template <class Msg>
bool hasHash(int64_t hash) {
  return hash == Msg::getHash();
}

void addNumber(Columns& out, const std::string& name, double value) {
  out.push_back(Column{name, value, "", false});
}

void addText(Columns& out, const std::string& name, const std::string& text) {
  out.push_back(Column{name, 0.0, text, true});
}

template <class T>
void addArray(Columns& out, const std::string& name, const std::vector<T>& values) {
  for (size_t i = 0; i < values.size(); ++i) {
    addNumber(out, name + "_" + std::to_string(i), static_cast<double>(values[i]));
  }
}

template <class T, size_t N>
void addArray(Columns& out, const std::string& name, const T (&values)[N]) {
  for (size_t i = 0; i < N; ++i) {
    addNumber(out, name + "_" + std::to_string(i), static_cast<double>(values[i]));
  }
}

// The authentication trailer (docs/security.md), without the MAC bytes.
void addAuth(Columns& out, const jolt_msgs::auth_t& auth) {
  addNumber(out, "auth_session", static_cast<double>(auth.session));
  addNumber(out, "auth_counter", static_cast<double>(auth.counter));
  addNumber(out, "auth_utime", static_cast<double>(auth.utime));
}

void flattenState(const jolt_msgs::robot_state_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "seq", m.seq);
  addArray(out, "q", m.q);
  addArray(out, "qd", m.qd);
  addArray(out, "tau_measured", m.tau_measured);
  addArray(out, "tau_commanded", m.tau_commanded);
  addNumber(out, "command_state", m.command_state);
  addNumber(out, "session_id", m.session_id);
  addNumber(out, "num_ft_sensors", m.num_ft_sensors);
  for (size_t i = 0; i < m.ft_sensors.size(); ++i) {
    const jolt_msgs::ft_wrench_t& sensor = m.ft_sensors[i];
    const std::string prefix = "ft_" + std::to_string(i) + "_";
    addText(out, prefix + "frame", sensor.frame);
    addArray(out, prefix + "force", sensor.force);
    addArray(out, prefix + "torque", sensor.torque);
  }
}

void flattenCommand(const jolt_msgs::robot_command_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "state_seq", m.state_seq);
  addArray(out, "mode", m.mode);
  addArray(out, "tau_feedforward", m.tau_feedforward);
  addArray(out, "q_desired", m.q_desired);
  addArray(out, "qd_desired", m.qd_desired);
  addArray(out, "stiffness", m.stiffness);
  addArray(out, "damping", m.damping);
  addAuth(out, m.auth);
}

void flattenTruth(const jolt_msgs::sim_truth_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "seq", m.seq);
  addNumber(out, "num_objects", m.num_objects);
  addNumber(out, "num_contacts", m.num_contacts);
  addNumber(out, "num_impacts", m.num_impacts);
  addArray(out, "tau_actuator", m.tau_actuator);
  addArray(out, "tau_contact", m.tau_contact);
  addArray(out, "velocity_bound_exceeded", m.velocity_bound_exceeded);
  addArray(out, "torque_bound_exceeded", m.torque_bound_exceeded);
  addArray(out, "position_bound_exceeded", m.position_bound_exceeded);
  addNumber(out, "total_bound_violations", m.total_bound_violations);
  addNumber(out, "reflex", m.reflex);
  addNumber(out, "reflex_joint", m.reflex_joint);
  addArray(out, "carried_torque_exceeded", m.carried_torque_exceeded);
  addArray(out, "carried_peak_exceeded", m.carried_peak_exceeded);
  addNumber(out, "num_wrenches", m.num_wrenches);
  addArray(out, "tau_external", m.tau_external);
  for (size_t i = 0; i < m.wrenches.size(); ++i) {
    const jolt_msgs::external_wrench_t& wrench = m.wrenches[i];
    const std::string prefix = "wrench_" + std::to_string(i) + "_";
    addText(out, prefix + "body", wrench.body);
    addArray(out, prefix + "force", wrench.force);
    addArray(out, prefix + "torque", wrench.torque);
    addArray(out, prefix + "point", wrench.point);
    addArray(out, prefix + "point_world", wrench.point_world);
    addNumber(out, prefix + "steps_left", wrench.steps_left);
    addNumber(out, prefix + "time_left", wrench.time_left);
  }
  for (const jolt_msgs::object_state_t& object : m.objects) {
    const std::string prefix = "object_" + object.name + "_";
    addArray(out, prefix + "position", object.position);
    addArray(out, prefix + "orientation", object.orientation);
    addArray(out, prefix + "linear_velocity", object.linear_velocity);
    addArray(out, prefix + "angular_velocity", object.angular_velocity);
  }
  for (size_t i = 0; i < m.contacts.size(); ++i) {
    const jolt_msgs::contact_t& contact = m.contacts[i];
    const std::string prefix = "contact_" + std::to_string(i) + "_";
    addText(out, prefix + "body1", contact.body1);
    addText(out, prefix + "body2", contact.body2);
    addArray(out, prefix + "position", contact.position);
    addArray(out, prefix + "normal", contact.normal);
    addArray(out, prefix + "force", contact.force);
    addNumber(out, prefix + "distance", contact.distance);
  }
  // The first impact that ended this step (NaN / empty when none), for contact-velocity plots;
  // two impacts ending on the same 1 ms step are in the report's impact table.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const jolt_msgs::impact_record_t* impact = m.impacts.empty() ? nullptr : &m.impacts[0];
  addText(out, "impact_body1", impact ? impact->body1 : "");
  addText(out, "impact_body2", impact ? impact->body2 : "");
  addNumber(out, "impact_utime_start", impact ? impact->utime_start : nan);
  addNumber(out, "impact_utime_end", impact ? impact->utime_end : nan);
  addNumber(out, "impact_normal_velocity_before", impact ? impact->normal_velocity_before : nan);
  addNumber(out, "impact_normal_velocity_after", impact ? impact->normal_velocity_after : nan);
  addNumber(out, "impact_peak_force", impact ? impact->peak_force : nan);
  addNumber(out, "impact_impulse_normal", impact ? impact->impulse_normal : nan);
  if (impact) {
    addArray(out, "impact_position", impact->position);
    addArray(out, "impact_normal", impact->normal);
    addArray(out, "impact_impulse", impact->impulse);
    addArray(out, "impact_joint_velocity_before", impact->joint_velocity_before);
    addArray(out, "impact_joint_velocity_after", impact->joint_velocity_after);
    addArray(out, "impact_carried_torque_average", impact->carried_torque_average);
    addArray(out, "impact_carried_torque_peak", impact->carried_torque_peak);
  }
}

void flattenStatus(const jolt_msgs::control_status_t& m, Columns& out) {
  // The phase is export's own `phase` column (this status's phase on its own row).
  addNumber(out, "utime", m.utime);
  addNumber(out, "state_seq", m.state_seq);
  addNumber(out, "qp_status", m.qp_status);
  addText(out, "qp_message", m.qp_message);
  addNumber(out, "fallback_active", m.fallback_active);
  addNumber(out, "iterations", m.iterations);
  addNumber(out, "solve_time_us", m.solve_time_us);
  addNumber(out, "cycle_time_us", m.cycle_time_us);
  addNumber(out, "num_active", m.num_active);
  addNumber(out, "deadline_misses", m.deadline_misses);
  addNumber(out, "rejected_messages", m.rejected_messages);
  addNumber(out, "phase_timeouts", m.phase_timeouts);
  for (size_t i = 0; i < m.task_names.size() && i < m.task_errors.size(); ++i) {
    addNumber(out, "task_error_" + m.task_names[i], m.task_errors[i]);
  }
  for (const jolt_msgs::pose_target_t& target : m.pose_targets) {
    const std::string prefix = "pose_target_" + target.task + "_";
    addText(out, prefix + "frame", target.frame);
    addArray(out, prefix + "position", target.position);
    addArray(out, prefix + "orientation", target.orientation);
    addNumber(out, prefix + "active", target.active);
  }
  // Online impact identification (docs/impact.md "Online identification").
  addNumber(out, "impacts_identified", m.impacts_identified);
  addNumber(out, "impacts_rejected", m.impacts_rejected);
  addText(out, "identified_contact", m.identified_contact);
  addNumber(out, "identified_utime_start", m.identified_utime_start);
  addNumber(out, "identified_utime_end", m.identified_utime_end);
  addNumber(out, "identified_restitution", m.identified_restitution);
  addNumber(out, "identified_impact_duration", m.identified_impact_duration);
  addNumber(out, "identified_normal_velocity_before", m.identified_normal_velocity_before);
  addNumber(out, "identified_learned", m.identified_learned);
  addArray(out, "restitution_set", m.restitution_set);
  addArray(out, "impact_duration_set", m.impact_duration_set);
}

void flattenHeartbeat(const jolt_msgs::heartbeat_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "sim_utime", m.sim_utime);
  addText(out, "process", m.process);
  addNumber(out, "pid", m.pid);
  addNumber(out, "state", m.state);
  addText(out, "status", m.status);
  for (const auto& counter : m.counters) addNumber(out, "counter_" + counter.name, counter.value);
}

void flattenProcman(const jolt_msgs::procman_status_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addText(out, "host", m.host);
  for (const auto& p : m.processes) {
    addNumber(out, p.name + "_state", p.state);
    addNumber(out, p.name + "_pid", p.pid);
    addNumber(out, p.name + "_restarts", p.restarts);
    addNumber(out, p.name + "_last_exit_code", p.last_exit_code);
    addNumber(out, p.name + "_cpu_percent", p.cpu_percent);
    addNumber(out, p.name + "_memory_mb", p.memory_mb);
    addNumber(out, p.name + "_started_utime", p.started_utime);
    addText(out, p.name + "_detail", p.detail);
  }
}

void flattenOutput(const jolt_msgs::procman_output_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addText(out, "host", m.host);
  addText(out, "process", m.process);
  addNumber(out, "stream", m.stream);
  addText(out, "text", m.text);
}

void flattenOrders(const jolt_msgs::procman_orders_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addText(out, "host", m.host);
  addNumber(out, "order", m.order);
  addText(out, "process", m.process);
  addAuth(out, m.auth);
}

void flattenImpactEvent(const jolt_msgs::impact_event_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "state_seq", m.state_seq);
  addText(out, "contact", m.contact);
  addNumber(out, "residual_norm", m.residual_norm);
  addNumber(out, "threshold", m.threshold);
  addArray(out, "residual", m.residual);
  addArray(out, "predicted_velocity_jump", m.predicted_velocity_jump);
}

void flattenObjectPose(const jolt_msgs::object_pose_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "utime_processed", m.utime_processed);
  addText(out, "object_name", m.object_name);
  addText(out, "camera_name", m.camera_name);
  addArray(out, "position", m.position);
  addArray(out, "orientation", m.orientation);
  addNumber(out, "num_tags", m.num_tags);
  addNumber(out, "reprojection_error", m.reprojection_error);
  addNumber(out, "quality", m.quality);
  addNumber(out, "status", m.status);
  addText(out, "status_message", m.status_message);
}

void flattenPlanner(const jolt_msgs::planner_status_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "seq", m.seq);
  addText(out, "planner", m.planner);
  addNumber(out, "status", m.status);
  addText(out, "message", m.message);
  addNumber(out, "iterations", m.iterations);
  addNumber(out, "solve_time_us", m.solve_time_us);
  addNumber(out, "max_slack", m.max_slack);
  addNumber(out, "horizon", m.horizon);
}

void flattenSimControl(const jolt_msgs::sim_control_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "command", m.command);
  addNumber(out, "num_steps", m.num_steps);
  addText(out, "object_name", m.object_name);
  addArray(out, "position", m.position);
  addArray(out, "orientation", m.orientation);
  addText(out, "body_name", m.body_name);
  addArray(out, "force", m.force);
  addArray(out, "torque", m.torque);
  addArray(out, "point", m.point);
  addNumber(out, "duration", m.duration);
  addAuth(out, m.auth);
}

void flattenTargets(const jolt_msgs::task_targets_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "seq", m.seq);
  addText(out, "source", m.source);
  for (const jolt_msgs::task_target_t& target : m.targets) {
    const std::string prefix = "target_" + target.task + "_";
    addArray(out, prefix + "position", target.position);
    addArray(out, prefix + "velocity", target.velocity);
    addArray(out, prefix + "acceleration", target.acceleration);
  }
}

void flattenImage(const jolt_msgs::camera_image_t& m, Columns& out) {
  addNumber(out, "utime", m.utime);
  addNumber(out, "seq", m.seq);
  addText(out, "camera_name", m.camera_name);
  addNumber(out, "width", m.width);
  addNumber(out, "height", m.height);
  addNumber(out, "row_stride", m.row_stride);
  addNumber(out, "pixel_format", m.pixel_format);
  addNumber(out, "fx", m.fx);
  addNumber(out, "fy", m.fy);
  addNumber(out, "cx", m.cx);
  addNumber(out, "cy", m.cy);
  addArray(out, "camera_position", m.camera_position);
  addArray(out, "camera_orientation", m.camera_orientation);
  addNumber(out, "size", m.size);
}

// Decodes as Msg and flattens with `flattener`.
template <class Msg>
bool decodeAndFlatten(const void* data, int32_t size, void (*flattener)(const Msg&, Columns&),
                      Columns& out) {
  Msg message;
  if (!decodeAs(data, size, message)) return false;
  flattener(message, out);
  return true;
}

}  // namespace

std::string typeName(const void* data, int32_t size) {
  if (size < 8) return "";
  const auto* bytes = static_cast<const uint8_t*>(data);
  uint64_t raw = 0;
  for (int i = 0; i < 8; ++i) raw = (raw << 8) | bytes[i];
  const auto hash = static_cast<int64_t>(raw);
#define JOLT_TYPE(name) \
  if (hasHash<jolt_msgs::name>(hash)) return #name;
  JOLT_MESSAGE_TYPES(JOLT_TYPE)
#undef JOLT_TYPE
  return "";
}

std::string csvNumber(double value) {
  if (std::isnan(value)) return "";
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::string csvText(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

bool decodesAs(const std::string& type, const void* data, int32_t size) {
#define JOLT_DECODES(name)                \
  if (type == #name) {                    \
    jolt_msgs::name message;              \
    return decodeAs(data, size, message); \
  }
  JOLT_MESSAGE_TYPES(JOLT_DECODES)
#undef JOLT_DECODES
  return false;
}

std::vector<std::string> flattenableTypes() {
  std::vector<std::string> names;
#define JOLT_NAME(name) names.push_back(#name);
  JOLT_MESSAGE_TYPES(JOLT_NAME)
#undef JOLT_NAME
  return names;
}

bool flatten(const std::string& type, const void* data, int32_t size, Columns& out) {
  out.clear();
  if (type == "robot_state_t") return decodeAndFlatten(data, size, &flattenState, out);
  if (type == "robot_command_t") return decodeAndFlatten(data, size, &flattenCommand, out);
  if (type == "sim_truth_t") return decodeAndFlatten(data, size, &flattenTruth, out);
  if (type == "control_status_t") return decodeAndFlatten(data, size, &flattenStatus, out);
  if (type == "heartbeat_t") return decodeAndFlatten(data, size, &flattenHeartbeat, out);
  if (type == "procman_status_t") return decodeAndFlatten(data, size, &flattenProcman, out);
  if (type == "procman_output_t") return decodeAndFlatten(data, size, &flattenOutput, out);
  if (type == "procman_orders_t") return decodeAndFlatten(data, size, &flattenOrders, out);
  if (type == "impact_event_t") return decodeAndFlatten(data, size, &flattenImpactEvent, out);
  if (type == "object_pose_t") return decodeAndFlatten(data, size, &flattenObjectPose, out);
  if (type == "planner_status_t") return decodeAndFlatten(data, size, &flattenPlanner, out);
  if (type == "sim_control_t") return decodeAndFlatten(data, size, &flattenSimControl, out);
  if (type == "task_targets_t") return decodeAndFlatten(data, size, &flattenTargets, out);
  if (type == "camera_image_t") return decodeAndFlatten(data, size, &flattenImage, out);
  return false;
}

}  // namespace jolt::logtool
