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

template <class T>
void addArray(Columns& out, const std::string& name, const std::vector<T>& values) {
  for (size_t i = 0; i < values.size(); ++i) {
    out.emplace_back(name + "_" + std::to_string(i), static_cast<double>(values[i]));
  }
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
  return {"robot_state_t",    "robot_command_t", "sim_truth_t",
          "control_status_t", "heartbeat_t",     "procman_status_t"};
}

bool flatten(const std::string& type, const void* data, int32_t size, Columns& out) {
  out.clear();
  if (type == "robot_state_t") {
    jolt_msgs::robot_state_t m;
    if (!decodeAs(data, size, m)) return false;
    out.emplace_back("utime", m.utime);
    out.emplace_back("seq", m.seq);
    addArray(out, "q", m.q);
    addArray(out, "qd", m.qd);
    addArray(out, "tau_measured", m.tau_measured);
    addArray(out, "tau_commanded", m.tau_commanded);
    out.emplace_back("command_state", m.command_state);
    return true;
  }
  if (type == "robot_command_t") {
    jolt_msgs::robot_command_t m;
    if (!decodeAs(data, size, m)) return false;
    out.emplace_back("utime", m.utime);
    out.emplace_back("state_seq", m.state_seq);
    out.emplace_back("mode", m.mode);
    addArray(out, "tau_feedforward", m.tau_feedforward);
    addArray(out, "q_desired", m.q_desired);
    addArray(out, "qd_desired", m.qd_desired);
    addArray(out, "stiffness", m.stiffness);
    addArray(out, "damping", m.damping);
    return true;
  }
  if (type == "sim_truth_t") {
    jolt_msgs::sim_truth_t m;
    if (!decodeAs(data, size, m)) return false;
    out.emplace_back("utime", m.utime);
    out.emplace_back("seq", m.seq);
    out.emplace_back("num_contacts", m.num_contacts);
    out.emplace_back("num_impacts", m.num_impacts);
    addArray(out, "tau_actuator", m.tau_actuator);
    addArray(out, "tau_contact", m.tau_contact);
    addArray(out, "velocity_bound_exceeded", m.velocity_bound_exceeded);
    addArray(out, "torque_bound_exceeded", m.torque_bound_exceeded);
    addArray(out, "position_bound_exceeded", m.position_bound_exceeded);
    out.emplace_back("total_bound_violations", m.total_bound_violations);
    addArray(out, "carried_torque_exceeded", m.carried_torque_exceeded);
    addArray(out, "carried_peak_exceeded", m.carried_peak_exceeded);
    // The first impact that ended this step (NaN when none), for contact-velocity plots.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool impact = !m.impacts.empty();
    out.emplace_back("impact_normal_velocity_before",
                     impact ? m.impacts[0].normal_velocity_before : nan);
    out.emplace_back("impact_normal_velocity_after",
                     impact ? m.impacts[0].normal_velocity_after : nan);
    out.emplace_back("impact_peak_force", impact ? m.impacts[0].peak_force : nan);
    out.emplace_back("impact_impulse_normal", impact ? m.impacts[0].impulse_normal : nan);
    return true;
  }
  if (type == "control_status_t") {
    jolt_msgs::control_status_t m;
    if (!decodeAs(data, size, m)) return false;
    out.emplace_back("utime", m.utime);
    out.emplace_back("state_seq", m.state_seq);
    out.emplace_back("qp_status", m.qp_status);
    out.emplace_back("fallback_active", m.fallback_active);
    out.emplace_back("iterations", m.iterations);
    out.emplace_back("solve_time_us", m.solve_time_us);
    out.emplace_back("cycle_time_us", m.cycle_time_us);
    out.emplace_back("num_active", m.num_active);
    out.emplace_back("deadline_misses", m.deadline_misses);
    out.emplace_back("rejected_messages", m.rejected_messages);
    for (size_t i = 0; i < m.task_names.size() && i < m.task_errors.size(); ++i) {
      out.emplace_back("task_error_" + m.task_names[i], m.task_errors[i]);
    }
    return true;
  }
  if (type == "heartbeat_t") {
    jolt_msgs::heartbeat_t m;
    if (!decodeAs(data, size, m)) return false;
    out.emplace_back("utime", m.utime);
    out.emplace_back("sim_utime", m.sim_utime);
    out.emplace_back("pid", m.pid);
    out.emplace_back("state", m.state);
    for (const auto& counter : m.counters) {
      out.emplace_back("counter_" + counter.name, counter.value);
    }
    return true;
  }
  if (type == "procman_status_t") {
    jolt_msgs::procman_status_t m;
    if (!decodeAs(data, size, m)) return false;
    out.emplace_back("utime", m.utime);
    for (const auto& p : m.processes) {
      out.emplace_back(p.name + "_state", p.state);
      out.emplace_back(p.name + "_pid", p.pid);
      out.emplace_back(p.name + "_restarts", p.restarts);
      out.emplace_back(p.name + "_last_exit_code", p.last_exit_code);
      out.emplace_back(p.name + "_cpu_percent", p.cpu_percent);
      out.emplace_back(p.name + "_memory_mb", p.memory_mb);
    }
    return true;
  }
  return false;
}

}  // namespace jolt::logtool
