// Replay regression: feed a logged ROBOT_STATE stream into a controller offline and compare its
// commands with the logged ROBOT_COMMANDs that answered the same states.
//
// The controller plugs in through ReplayController. Two ways:
//  - in process: the controller library implements ReplayController (e.g. a wrapper around its
//    QP controller class fed from the scenario config) and registers a factory with
//    registerReplayController("qp", ...); `jolt-log replay LOG --controller qp --config X`.
//  - as a process: LcmReplayController publishes each state on a (private) bus and waits for
//    the ROBOT_COMMAND with its seq, so an unchanged jolt-controller binary can be checked.
//    Controllers must take time from message stamps (design: lock-step), or the replay differs.
#pragma once

#include <jolt/lcmio/bus.h>
#include <jolt/logtool/log_files.h>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace jolt::logtool {

class ReplayController {
 public:
  virtual ~ReplayController() = default;
  // Called for every logged state, in log order. Returns the command answering it, or nullopt
  // when the controller sends none for this state.
  virtual std::optional<jolt_msgs::robot_command_t> step(const jolt_msgs::robot_state_t& state) = 0;
  // Called for every logged event on one of ReplayOptions::input_channels (the controller's
  // other inputs: planner targets, vision poses), in log order between the states. The log order
  // is the order the controller received them in (one socket, handled one message at a time),
  // so a lock-step controller sees the same sequence again. Default: ignored.
  virtual void input(const Event& /*event*/) {}
};

struct ReplayOptions {
  std::string state_channel = "ROBOT_STATE";
  std::string command_channel = "ROBOT_COMMAND";
  double tolerance = 1e-9;  // max |replayed - logged| per command value
  int max_mismatch_reports = 5;
  // Logged channels passed to ReplayController::input (jolt-log: the config's TASK_TARGETS and
  // OBJECT_POSE, what jolt-controller subscribes besides ROBOT_STATE).
  std::vector<std::string> input_channels;
};

struct ReplayResult {
  int64_t states = 0;
  int64_t compared = 0;
  int64_t not_in_log = 0;            // the controller answered a state the log has no command for
  int64_t not_replayed = 0;          // the log has a command the controller did not send again
  int64_t inputs = 0;                // events passed to ReplayController::input
  int64_t mismatches = 0;            // compared commands differing beyond the tolerance
  double max_abs_difference = 0;     // over every compared value
  std::string worst_field;           // where max_abs_difference occurred, e.g. "tau_feedforward[3]"
  std::vector<std::string> reports;  // the first mismatches, readable
  LogHealth health;                  // malformed events the replay skipped
  bool passed() const {
    return compared > 0 && mismatches == 0 && not_in_log == 0 && not_replayed == 0;
  }
};

// Runs the replay over `files`. Throws std::runtime_error if the log has no states.
ReplayResult replayLog(const std::vector<std::string>& files, ReplayController& controller,
                       const ReplayOptions& options);

// Compares two commands field by field; returns the max abs difference and its field.
double compareCommands(const jolt_msgs::robot_command_t& replayed,
                       const jolt_msgs::robot_command_t& logged, std::string* worst_field);

// A controller running as a process on `bus`: publish the state, wait for the command. When
// not one command has come back by the first state's timeout, no controller is listening:
// step throws std::runtime_error saying so in one line (instead of waiting out every state).
class LcmReplayController : public ReplayController {
 public:
  LcmReplayController(lcmio::Bus& bus, std::string state_channel, std::string command_channel,
                      std::chrono::milliseconds timeout);
  std::optional<jolt_msgs::robot_command_t> step(const jolt_msgs::robot_state_t& state) override;
  // Re-publishes the logged bytes on the event's channel.
  void input(const Event& event) override;

  // A controller that is still starting (the replay's own jolt-controller loading its model):
  // the first state is re-published every kStartupResendMs (the controller answers a re-sent
  // state with the same command, as in lock-step) for up to `startup` until it answers. `gone`
  // is asked meanwhile: a non-empty answer ("jolt-controller exited with status 78: ...") means
  // it will never answer, and step throws std::runtime_error with it at once.
  void expectStartup(std::chrono::milliseconds startup, std::function<std::string()> gone);
  static constexpr int kStartupResendMs = 100;

 private:
  lcmio::Bus& bus_;
  std::string state_channel_;
  std::chrono::milliseconds timeout_;
  std::string command_channel_;
  std::chrono::milliseconds startup_{0};
  std::function<std::string()> gone_;
  bool answered_ = false;  // a command came back at least once
  std::shared_ptr<std::map<int64_t, jolt_msgs::robot_command_t>> received_;
};

// In-process controllers by name, for the CLI. The factory gets the scenario config path.
using ReplayControllerFactory =
    std::function<std::unique_ptr<ReplayController>(const std::string& config_file)>;
void registerReplayController(const std::string& name, ReplayControllerFactory factory);
std::unique_ptr<ReplayController> makeReplayController(const std::string& name,
                                                       const std::string& config_file);

}  // namespace jolt::logtool
