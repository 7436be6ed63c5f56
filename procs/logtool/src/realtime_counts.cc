#include "jolt/logtool/realtime_counts.h"

#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>

#include <algorithm>

#include "jolt/logtool/messages.h"

namespace jolt::logtool {
namespace {

// jolt-sim's heartbeat status starts with its mode (procs/sim: modeName + ": ..." or " (paused)").
std::string modeOf(const std::string& status) {
  for (const char* mode : {"lockstep", "realtime", "fast"}) {
    const std::string name = mode;
    if (status.compare(0, name.size(), name) == 0 &&
        (status.size() == name.size() || status[name.size()] == ':' ||
         status[name.size()] == ' ')) {
      return name;
    }
  }
  return "";
}

}  // namespace

void RealtimeCounts::consume(const Event& event, const std::string& type) {
  if (type == "robot_state_t") {
    jolt_msgs::robot_state_t m;
    if (!decodeAs(event.data, event.size, m)) return;
    seqs_.insert(m.seq);
    if (m.command_state == jolt_msgs::robot_state_t::COMMAND_BRAKING) braked_.insert(m.seq);
  } else if (type == "control_status_t") {
    jolt_msgs::control_status_t m;
    if (!decodeAs(event.data, event.size, m)) return;
    ++cycles_;
    deadline_misses_ = std::max(deadline_misses_, m.deadline_misses);
  } else if (type == "heartbeat_t") {
    jolt_msgs::heartbeat_t m;
    if (!decodeAs(event.data, event.size, m)) return;
    bool is_simulator = false;
    for (const auto& counter : m.counters) {
      if (counter.name == kBrakingCounter) braking_counter_[m.process] = counter.value;
      if (counter.name == kOverrunCounter) overruns_[m.process] = counter.value;
      if (counter.name == kResyncCounter) resyncs_[m.process] = counter.value;
    }
    const std::string mode = modeOf(m.status);
    is_simulator = !mode.empty();
    if (is_simulator && mode_.empty()) mode_ = mode;
  }
}

int64_t RealtimeCounts::braked() const {
  return std::max(static_cast<int64_t>(braked_.size()), sum(braking_counter_));
}

int64_t RealtimeCounts::sum(const std::map<std::string, int64_t>& by_process) {
  int64_t total = 0;
  for (const auto& [process, value] : by_process) total += value;
  return total;
}

}  // namespace jolt::logtool
