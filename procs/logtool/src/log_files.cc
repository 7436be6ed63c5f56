#include "jolt/logtool/log_files.h"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <stdexcept>

namespace jolt::logtool {
namespace fs = std::filesystem;

std::vector<std::string> resolveLogFiles(const std::string& path) {
  std::vector<std::string> files;
  if (fs::is_regular_file(path)) return {path};
  if (fs::is_regular_file(path + ".00")) {
    for (int index = 0;; ++index) {
      char suffix[16];
      std::snprintf(suffix, sizeof(suffix), ".%02d", index);
      if (!fs::is_regular_file(path + suffix)) break;
      files.push_back(path + suffix);
    }
    return files;
  }
  if (fs::is_directory(path)) {
    const std::regex rotated(R"(.*\.\d\d)");
    for (const auto& entry : fs::directory_iterator(path)) {
      if (!entry.is_regular_file()) continue;
      const std::string name = entry.path().filename().string();
      if (std::regex_match(name, rotated) || name.rfind("lcmlog", 0) == 0 ||
          entry.path().extension() == ".lcmlog") {
        files.push_back(entry.path().string());
      }
    }
    std::sort(files.begin(), files.end());
    if (!files.empty()) return files;
  }
  throw std::runtime_error("jolt-log: no LCM log at '" + path +
                           "' (give a log file, a rotation base BASE with BASE.00, or a run "
                           "folder holding BASE.NN files)");
}

int64_t forEachEvent(const std::vector<std::string>& files,
                     const std::function<void(const Event&)>& handle) {
  int64_t count = 0;
  for (const std::string& file : files) {
    lcm::LogFile log(file, "r");
    if (!log.good()) throw std::runtime_error("jolt-log: cannot open log file '" + file + "'");
    while (const lcm::LogEvent* event = log.readNextEvent()) {
      handle(Event{event->timestamp, event->channel, event->data, event->datalen});
      ++count;
    }
  }
  return count;
}

}  // namespace jolt::logtool
