// The controller a `jolt-log replay --lcm` starts for itself: the unchanged jolt-controller
// binary with the run's config in lock-step (time from the state stamps only, so the replayed
// states, paced by the replay, are answered exactly as in the run), on the replay's own LCM URL
// ($LCM_DEFAULT_URL of the child; a scenario's lcm.url, when it sets one, wins in the child as in
// every jolt process), its stdout and stderr in a file.
#pragma once

#include <sys/types.h>

#include <string>

namespace jolt::logtool {

// The replay's bus when it starts its own controller: another port than jolt's default
// (lcmio::kDefaultUrl, 7667), so a live group on the same machine neither sees the replayed
// states nor answers them.
inline constexpr const char* kReplayUrl = "udpm://239.255.76.67:7668?ttl=0";

// <folder of the running jolt-log>/jolt-controller (the build's bin/).
std::string defaultControllerBinary();

class ControllerProcess {
 public:
  struct Options {
    std::string binary;       // jolt-controller
    std::string config;       // --config
    std::string lcm_url;      // $LCM_DEFAULT_URL of the child
    std::string output_file;  // stdout and stderr (truncated)
  };
  // Starts it. Throws std::runtime_error naming the binary if it is not executable or the
  // fork fails, or naming the output file if it cannot be created.
  explicit ControllerProcess(const Options& options);
  ~ControllerProcess();  // stop()
  ControllerProcess(const ControllerProcess&) = delete;
  ControllerProcess& operator=(const ControllerProcess&) = delete;

  pid_t pid() const { return pid_; }
  // False once it has exited (reaped here); exitStatus() then holds its status.
  bool running();
  // The exit code, or -signal when a signal ended it. Meaningful once running() is false.
  int exitStatus() const { return exit_status_; }
  // The last non-empty line it printed ("" if none).
  std::string lastOutputLine() const;
  // "exited with status 78: <last line> (output: FILE)", once it has exited.
  std::string exitSummary() const;
  const std::string& outputFile() const { return options_.output_file; }
  // SIGTERM, then SIGKILL after kStopTimeoutMs; reaps it. Returns the exit status.
  int stop();
  static constexpr int kStopTimeoutMs = 3000;

 private:
  Options options_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int exit_status_ = 0;
};

}  // namespace jolt::logtool
