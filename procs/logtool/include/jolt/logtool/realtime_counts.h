// The loop's real-time health measured from a log (issue 22, defect 8), shared by the report's
// "Real time" section (the numbers) and the verdicts (expect.realtime): simulator steps the
// drives braked for want of a fresh command (ROBOT_STATE command_state, and the simulator's own
// braking counter in case the log lost states), step-period overruns of the simulator,
// cycle-budget misses of the controller, and the simulator's mode (its heartbeat status starts
// with it: lockstep, realtime or fast).
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>

#include "jolt/logtool/log_files.h"

namespace jolt::logtool {

class RealtimeCounts {
 public:
  void consume(const Event& event, const std::string& type);

  bool empty() const { return seqs_.empty(); }
  int64_t firstSeq() const { return *seqs_.begin(); }
  int64_t lastSeq() const { return *seqs_.rbegin(); }
  int64_t steps() const { return empty() ? 0 : lastSeq() - firstSeq() + 1; }
  int64_t missingStates() const { return steps() - static_cast<int64_t>(seqs_.size()); }
  int64_t braked() const;
  int64_t overruns() const { return sum(overruns_); }
  int64_t resyncs() const { return sum(resyncs_); }
  int64_t controllerCycles() const { return cycles_; }
  int64_t deadlineMisses() const { return deadline_misses_; }
  // "lockstep", "realtime", "fast", or "" when no simulator heartbeat said.
  const std::string& mode() const { return mode_; }
  static double percent(int64_t part, int64_t whole) {
    return whole > 0 ? 100.0 * static_cast<double>(part) / static_cast<double>(whole) : 0.0;
  }

 private:
  // Heartbeat counters of jolt-sim (sim/engine command_gate.h, procs/sim).
  static constexpr const char* kBrakingCounter = "braking_no_valid_command";
  static constexpr const char* kOverrunCounter = "realtime_overruns";
  static constexpr const char* kResyncCounter = "realtime_resyncs";
  static int64_t sum(const std::map<std::string, int64_t>& by_process);

  std::set<int64_t> seqs_;
  std::set<int64_t> braked_;
  int64_t cycles_ = 0;
  int64_t deadline_misses_ = 0;  // CONTROL_STATUS carries the running count
  std::map<std::string, int64_t> braking_counter_, overruns_, resyncs_;  // latest, by process
  std::string mode_;
};

}  // namespace jolt::logtool
