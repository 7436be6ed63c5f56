// Reading LCM event logs, including the rotated sets jolt-logger writes (BASE.00, BASE.01, ...).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace jolt::logtool {

// The files of a log, in order. `path` may be a log file, a rotation base (BASE with BASE.00
// next to it) or a run folder (its BASE.NN files, or *.lcmlog / lcmlog* files). Throws
// std::runtime_error naming the path if nothing is found.
std::vector<std::string> resolveLogFiles(const std::string& path);

struct Event {
  int64_t utime;  // log (receive) time stamp [us]
  const std::string& channel;
  const void* data;
  int32_t size;
};

// Calls `handle` for every event of `files`, in order. A truncated last event (a crash while
// writing) ends that file quietly. Returns the number of events.
int64_t forEachEvent(const std::vector<std::string>& files,
                     const std::function<void(const Event&)>& handle);

}  // namespace jolt::logtool
