#include "jolt/logtool/replay.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "jolt/logtool/log_files.h"
#include "jolt/logtool/messages.h"

namespace jolt::logtool {
namespace {

void compareArray(const char* name, const std::vector<double>& a, const std::vector<double>& b,
                  double& worst, std::string* worst_field) {
  if (a.size() != b.size()) {
    worst = INFINITY;
    if (worst_field)
      *worst_field = std::string(name) + " (size " + std::to_string(a.size()) + " vs " +
                     std::to_string(b.size()) + ")";
    return;
  }
  for (size_t i = 0; i < a.size(); ++i) {
    const double difference = std::abs(a[i] - b[i]);
    if (difference > worst || std::isnan(difference)) {
      worst = std::isnan(difference) ? INFINITY : difference;
      if (worst_field) *worst_field = std::string(name) + "[" + std::to_string(i) + "]";
    }
  }
}

std::map<std::string, ReplayControllerFactory>& registry() {
  static std::map<std::string, ReplayControllerFactory> factories;
  return factories;
}

}  // namespace

double compareCommands(const jolt_msgs::robot_command_t& replayed,
                       const jolt_msgs::robot_command_t& logged, std::string* worst_field) {
  double worst = 0.0;
  if (worst_field) worst_field->clear();
  if (replayed.mode != logged.mode) {
    if (worst_field) *worst_field = "mode";
    return INFINITY;
  }
  compareArray("tau_feedforward", replayed.tau_feedforward, logged.tau_feedforward, worst,
               worst_field);
  // By value: lcm-gen declares the MODE_ constants without a definition, so binding one to
  // std::count's const reference fails to link where the call is not inlined (sanitizer builds).
  const int8_t impedance = jolt_msgs::robot_command_t::MODE_JOINT_IMPEDANCE;
  const int8_t velocity = jolt_msgs::robot_command_t::MODE_VELOCITY;
  const auto& modes = logged.mode;
  if (std::count(modes.begin(), modes.end(), impedance) > 0 ||
      std::count(modes.begin(), modes.end(), velocity) > 0) {
    compareArray("q_desired", replayed.q_desired, logged.q_desired, worst, worst_field);
    compareArray("qd_desired", replayed.qd_desired, logged.qd_desired, worst, worst_field);
    compareArray("stiffness", replayed.stiffness, logged.stiffness, worst, worst_field);
    compareArray("damping", replayed.damping, logged.damping, worst, worst_field);
  }
  return worst;
}

ReplayResult replayLog(const std::vector<std::string>& files, ReplayController& controller,
                       const ReplayOptions& options) {
  // First pass: the logged commands by the state they answer.
  std::map<int64_t, jolt_msgs::robot_command_t> logged;
  forEachEvent(files, [&](const Event& event) {
    if (event.channel != options.command_channel) return;
    jolt_msgs::robot_command_t command;
    if (decodeAs(event.data, event.size, command)) logged[command.state_seq] = command;
  });
  ReplayResult result;
  std::map<int64_t, bool> answered;
  forEachEvent(
      files,
      [&](const Event& event) {
        if (std::find(options.input_channels.begin(), options.input_channels.end(),
                      event.channel) != options.input_channels.end()) {
          controller.input(event);
          ++result.inputs;
          return;
        }
        if (event.channel != options.state_channel) return;
        jolt_msgs::robot_state_t state;
        if (!decodeAs(event.data, event.size, state)) return;
        ++result.states;
        const std::optional<jolt_msgs::robot_command_t> replayed = controller.step(state);
        const auto it = logged.find(state.seq);
        if (!replayed) return;
        if (it == logged.end()) {
          ++result.not_in_log;
          return;
        }
        answered[state.seq] = true;
        ++result.compared;
        std::string field;
        const double difference = compareCommands(*replayed, it->second, &field);
        if (difference > result.max_abs_difference) {
          result.max_abs_difference = difference;
          result.worst_field = field;
        }
        if (difference > options.tolerance) {
          ++result.mismatches;
          if (static_cast<int>(result.reports.size()) < options.max_mismatch_reports) {
            std::ostringstream text;
            text << "state seq " << state.seq << ": " << field << " differs by " << difference;
            result.reports.push_back(text.str());
          }
        }
      },
      &result.health);
  if (result.states == 0) {
    throw std::runtime_error("jolt-log replay: no " + options.state_channel +
                             " messages in the log");
  }
  for (const auto& [seq, command] : logged) {
    if (!answered.count(seq)) ++result.not_replayed;
  }
  return result;
}

LcmReplayController::LcmReplayController(lcmio::Bus& bus, std::string state_channel,
                                         std::string command_channel,
                                         std::chrono::milliseconds timeout)
    : bus_(bus),
      state_channel_(std::move(state_channel)),
      timeout_(timeout),
      command_channel_(command_channel),
      received_(std::make_shared<std::map<int64_t, jolt_msgs::robot_command_t>>()) {
  auto received = received_;
  bus_.subscribe<jolt_msgs::robot_command_t>(
      command_channel,
      [received](const jolt_msgs::robot_command_t& command, const lcmio::ReceiveInfo&) {
        (*received)[command.state_seq] = command;
      });
}

void LcmReplayController::input(const Event& event) {
  bus_.raw().publish(event.channel, event.data, static_cast<unsigned>(event.size));
}

void LcmReplayController::expectStartup(std::chrono::milliseconds startup,
                                        std::function<std::string()> gone) {
  startup_ = startup;
  gone_ = std::move(gone);
}

std::optional<jolt_msgs::robot_command_t> LcmReplayController::step(
    const jolt_msgs::robot_state_t& state) {
  // Before the first answer: up to the startup time, re-sending the state meanwhile.
  const bool starting = !answered_ && startup_ > timeout_;
  const auto now = std::chrono::steady_clock::now();
  const auto deadline = now + (starting ? startup_ : timeout_);
  const auto resend_period = std::chrono::milliseconds(kStartupResendMs);
  auto next_send = now;
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::chrono::steady_clock::now() >= next_send) {
      bus_.publish(state_channel_, state);
      // Once running, each state is sent once; re-sent only while the controller starts.
      next_send = starting ? next_send + resend_period : deadline;
    }
    const auto it = received_->find(state.seq);
    if (it != received_->end()) {
      jolt_msgs::robot_command_t command = it->second;
      received_->erase(received_->begin(), std::next(it));
      answered_ = true;
      return command;
    }
    if (!answered_ && gone_) {
      const std::string why = gone_();
      if (!why.empty()) throw std::runtime_error(why);
    }
    bus_.handleOnce(std::chrono::milliseconds(5));
  }
  if (!answered_ && received_->empty()) {
    const auto waited = starting ? startup_ : timeout_;
    throw std::runtime_error(
        "no controller answers: nothing on " + command_channel_ + " within " +
        std::to_string(waited.count()) + " ms of the first " + state_channel_ + " on " +
        bus_.url() +
        (gone_ ? std::string(" (the replay's own controller did not answer)")
               : std::string(" (without --no-start the replay starts its own controller; or "
                             "start one on this bus: jolt-controller --lockstep --config "
                             "RUN/config.yaml)")));
  }
  return std::nullopt;
}

void registerReplayController(const std::string& name, ReplayControllerFactory factory) {
  registry()[name] = std::move(factory);
}

std::unique_ptr<ReplayController> makeReplayController(const std::string& name,
                                                       const std::string& config_file) {
  const auto it = registry().find(name);
  if (it == registry().end()) {
    std::string known;
    for (const auto& [key, factory] : registry()) known += " " + key;
    throw std::invalid_argument(
        "jolt-log replay: no in-process controller named '" + name + "' (registered:" +
        (known.empty() ? " none; use --lcm with a running controller process" : known) + ")");
  }
  return it->second(config_file);
}

}  // namespace jolt::logtool
