// Launching a scenario through tools/launch and reading its LCM log, for the tests that run a
// whole process group (run them with NETNS).
#pragma once

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

namespace jolt::test_assets {

struct LaunchResult {
  int exit_status = -1;  // std::system's status of tools/launch
  // tools/launch's exit code (-1 when it did not exit normally): 0 ran and every verdict
  // PASSed, 3 a verdict FAILed (logtool::kExitVerdictFail), 78 a config error, ...
  int exitCode() const { return WIFEXITED(exit_status) ? WEXITSTATUS(exit_status) : -1; }
  std::string report;            // the run's report.txt
  std::filesystem::path folder;  // build/test-runs/<name>; tools/launch's output in <folder>.out
};

// Pass as duration_s: the scenario's own default duration (no --duration). A run cut shorter
// than its scenario's sequence FAILs its verdicts (exit 3): tests that cut runs short on purpose
// pass "--no-judge".
inline constexpr double kScenarioDuration = 0.0;

// tools/launch <config> --lockstep --headless --duration <s> [extra options] into
// build/test-runs/<name>.
inline LaunchResult launchScenario(const std::string& config, const std::string& name,
                                   double duration_s, const std::string& extra_options = "") {
  namespace fs = std::filesystem;
  LaunchResult run;
  run.folder = fs::path(JOLT_BINARY_DIR) / "test-runs" / name;
  fs::remove_all(run.folder);
  fs::create_directories(run.folder.parent_path());
  std::ostringstream duration;
  if (duration_s > kScenarioDuration) duration << " --duration " << duration_s;
  const std::string command =
      std::string("JOLT_BUILD_DIR=") + JOLT_BINARY_DIR + " " + JOLT_SOURCE_DIR + "/tools/launch " +
      config + " --lockstep --headless" + duration.str() + " --run-dir " + run.folder.string() +
      " " + extra_options + " > " + run.folder.string() + ".out 2>&1";
  run.exit_status = std::system(command.c_str());
  std::ifstream report(run.folder / "report.txt");
  std::stringstream text;
  text << report.rdbuf();
  run.report = text.str();
  return run;
}

// A tools/launch started in the background (startScenario), for tests that act on the bus while
// the group runs.
struct StartedScenario {
  pid_t pid = -1;
  std::filesystem::path folder;
};

// tools/launch <config> --<mode> --headless --duration <s> [extra options] into
// build/test-runs/<name>, started in the background; finishScenario() waits for it.
inline StartedScenario startScenario(const std::string& config, const std::string& name,
                                     double duration_s, const std::string& mode,
                                     const std::string& extra_options = "") {
  namespace fs = std::filesystem;
  StartedScenario started;
  started.folder = fs::path(JOLT_BINARY_DIR) / "test-runs" / name;
  fs::remove_all(started.folder);
  fs::create_directories(started.folder.parent_path());
  std::ostringstream duration;
  duration << duration_s;
  const std::string command = std::string("JOLT_BUILD_DIR=") + JOLT_BINARY_DIR + " exec " +
                              JOLT_SOURCE_DIR + "/tools/launch " + config + " --" + mode +
                              " --headless --duration " + duration.str() + " --run-dir " +
                              started.folder.string() + " " + extra_options + " > " +
                              started.folder.string() + ".out 2>&1";
  started.pid = fork();
  if (started.pid == 0) {
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return started;
}

inline LaunchResult finishScenario(const StartedScenario& started) {
  LaunchResult run;
  run.folder = started.folder;
  int status = 0;
  while (waitpid(started.pid, &status, 0) < 0 && errno == EINTR) {
  }
  run.exit_status = status;
  std::ifstream report(run.folder / "report.txt");
  std::stringstream text;
  text << report.rdbuf();
  run.report = text.str();
  return run;
}

// Calls `visit` for every event of the run's log files (lcmlog.00, lcmlog.01, ...) in order.
inline void forEachLogEvent(const std::filesystem::path& folder,
                            const std::function<void(const lcm::LogEvent&)>& visit) {
  for (int index = 0;; ++index) {
    char name[32];
    std::snprintf(name, sizeof(name), "lcmlog.%02d", index);
    if (!std::filesystem::exists(folder / name)) break;
    lcm::LogFile log((folder / name).string(), "r");
    EXPECT_TRUE(log.good()) << folder / name;
    while (const lcm::LogEvent* event = log.readNextEvent()) visit(*event);
  }
}

}  // namespace jolt::test_assets
