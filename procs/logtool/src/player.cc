#include "jolt/logtool/player.h"

#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <thread>

#include "jolt/logtool/messages.h"

namespace jolt::logtool {
namespace {

class SteadyPlayClock : public PlayClock {
 public:
  int64_t nowUs() override {
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  void sleepUntilUs(int64_t wake) override {
    std::this_thread::sleep_until(std::chrono::steady_clock::time_point(
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::microseconds(wake))));
  }
};

// The sim time an event carries (ROBOT_STATE / SIM_TRUTH utime), if any.
std::optional<int64_t> simTimeOf(const Event& event) {
  const std::string type = typeName(event.data, event.size);
  if (type == "robot_state_t") {
    jolt_msgs::robot_state_t state;
    if (decodeAs(event.data, event.size, state)) return state.utime;
  } else if (type == "sim_truth_t") {
    jolt_msgs::sim_truth_t truth;
    if (decodeAs(event.data, event.size, truth)) return truth.utime;
  }
  return std::nullopt;
}

bool selected(const PlayOptions& options, const std::string& channel) {
  return options.channels.empty() || std::find(options.channels.begin(), options.channels.end(),
                                               channel) != options.channels.end();
}

}  // namespace

PlayClock& steadyPlayClock() {
  static SteadyPlayClock clock;
  return clock;
}

PlayResult playLog(const std::vector<std::string>& files, const PlayOptions& options,
                   const std::function<void(const Event&)>& publish, PlayClock& clock) {
  if (!(options.speed >= PlayOptions::kMinSpeed && options.speed <= PlayOptions::kMaxSpeed)) {
    throw std::invalid_argument("jolt-log play: --speed " + std::to_string(options.speed) +
                                " outside [" + std::to_string(PlayOptions::kMinSpeed) + ", " +
                                std::to_string(PlayOptions::kMaxSpeed) + "]");
  }
  // Whether the log has sim time at all (else its log stamps pace it).
  bool has_sim_time = false;
  forEachEvent(files, [&](const Event& event) {
    if (!has_sim_time) has_sim_time = simTimeOf(event).has_value();
  });
  PlayResult result;
  result.paced_by_log_stamps = !has_sim_time;
  const int64_t start = clock.nowUs();
  bool anchored = false;
  int64_t anchor_wall = 0, anchor_time = 0, last_time = 0;
  forEachEvent(
      files,
      [&](const Event& event) {
        // The pacing clock: sim time of the selected and the unselected events alike.
        const std::optional<int64_t> time =
            has_sim_time ? simTimeOf(event) : std::optional<int64_t>(event.utime);
        if (time) {
          if (!anchored || *time < last_time) {
            if (anchored) {
              ++result.sim_restarts;
              result.sim_span_us += last_time - anchor_time;
            }
            anchored = true;
            anchor_wall = clock.nowUs();
            anchor_time = *time;
          }
          last_time = *time;
          const double offset_us = static_cast<double>(*time - anchor_time) / options.speed;
          clock.sleepUntilUs(anchor_wall + static_cast<int64_t>(std::llround(offset_us)));
        }
        if (!selected(options, event.channel)) return;
        publish(event);
        ++result.published;
      },
      &result.health);
  if (anchored) result.sim_span_us += last_time - anchor_time;
  result.wall_us = clock.nowUs() - start;
  return result;
}

}  // namespace jolt::logtool
