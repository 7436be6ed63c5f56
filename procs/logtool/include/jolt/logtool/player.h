// Playing a run back onto LCM in sim time (`jolt-log play LOG [--speed S]`).
//
// Why a player and not sim-time log stamps: an event log's stamps are the logger's receive time
// (wall clock). A lock-step run steps as fast as the processes answer (e.g. 15 s of sim time in
// 4.3 s of wall time), so lcm-logplayer, which paces by those stamps, plays it at the wrong
// speed. Re-stamping lock-step logs in sim time would make the logger decode what it records
// (it stores raw bytes and must keep doing so for any channel), lose the wall-clock stamps the
// report's latency and real-time sections read, and the files would no longer say when things
// were received. The sim time is already in the log: every ROBOT_STATE and SIM_TRUTH carries it
// (`utime`, the simulator's clock in lock-step). So the player keeps the log as it is and paces
// by that.
//
// Pacing: the sim clock of the log at an event is the utime of the last ROBOT_STATE or
// SIM_TRUTH at or before it. An event carrying sim time t is published at wall time
//   T0 + (t - t0) / speed
// where (T0, t0) is the anchor: the wall time and sim time of the first sim-stamped event.
// Every other event goes out right after the event before it (at the same sim time), so log
// order is kept. Events before the first sim stamp go out at once. When the sim time goes back
// (a simulator reset or restart in the same log) the anchor is set again at that event
// (counted: sim_restarts). A log without any ROBOT_STATE / SIM_TRUTH is paced by its log stamps
// instead (said in PlayResult::paced_by_log_stamps).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "jolt/logtool/log_files.h"

namespace jolt::logtool {

// Wall time for the player; tests inject a fake one.
class PlayClock {
 public:
  virtual ~PlayClock() = default;
  virtual int64_t nowUs() = 0;                  // monotonic [us]
  virtual void sleepUntilUs(int64_t wake) = 0;  // returns at once if wake <= nowUs()
};
// std::chrono::steady_clock.
PlayClock& steadyPlayClock();

struct PlayOptions {
  static constexpr double kMinSpeed = 1e-3, kMaxSpeed = 1e3;
  double speed = 1.0;                 // sim seconds per wall second
  std::vector<std::string> channels;  // play only these (exact names); empty: every channel
};

struct PlayResult {
  int64_t published = 0;     // events published
  int64_t sim_span_us = 0;   // sim time covered (summed over restarts) [us]
  int64_t wall_us = 0;       // wall time the play took [us]
  int64_t sim_restarts = 0;  // times the sim time went back (re-anchored)
  bool paced_by_log_stamps = false;
  LogHealth health;  // malformed events skipped (never published)
};

// Publishes every well-formed event of `files` (or of options.channels) through `publish`,
// paced as above. Throws std::invalid_argument if the speed is outside [kMinSpeed, kMaxSpeed].
PlayResult playLog(const std::vector<std::string>& files, const PlayOptions& options,
                   const std::function<void(const Event&)>& publish, PlayClock& clock);

}  // namespace jolt::logtool
