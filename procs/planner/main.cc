// jolt-planner --config configs/<scenario>.yaml [--lockstep|--realtime]
// The MPC reference governor (see PlannerNode): ticks on the ROBOT_STATE time at
// planner.rate_hz and publishes TASK_TARGETS and PLANNER_STATUS. --lockstep: ticks on state seq
// multiples and paces the simulator over SIM_CONTROL (docs/mpc.md, "Lock-step protocol").
#include <atomic>
#include <csignal>
#include <cstring>
#include <iostream>

#include "jolt/lcmio/channels.h"
#include "planner_node.h"

namespace {
std::atomic<bool> stop_requested{false};
void onSignal(int) { stop_requested = true; }
constexpr const char* kUsage =
    "usage: jolt-planner --config configs/<scenario>.yaml [--lockstep|--realtime]\n";
}  // namespace

int main(int argc, char** argv) {
  std::string config_path;
  bool lock_step = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--config") == 0 && i + 1 < argc) {
      config_path = argv[++i];
    } else if (std::strcmp(argv[i], "--lockstep") == 0) {
      lock_step = true;
    } else if (std::strcmp(argv[i], "--realtime") == 0) {
      lock_step = false;
    } else {
      std::cerr << kUsage << "unknown argument '" << argv[i] << "'\n";
      return 2;
    }
  }
  if (config_path.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    const jolt::config::Node root = jolt::config::loadFile(config_path);
    jolt::lcmio::Bus bus(jolt::lcmio::urlFromConfig(root),
                         jolt::lcmio::allowRemoteFromConfig(root));
    jolt::planner::PlannerNode node(root, bus);
    if (lock_step) node.useLockStepTiming();
    std::cout << "jolt-planner: " << node.config().rate_hz << " Hz, horizon "
              << node.config().governor.horizon << ", lcm " << bus.url() << std::endl;
    node.run(stop_requested);
    std::cout << "jolt-planner: stopped after " << node.ticks() << " ticks, " << node.failedTicks()
              << " failed (last safe targets re-sent)" << std::endl;
  } catch (const std::exception& error) {
    std::cerr << "jolt-planner: error: " << error.what() << std::endl;
    return 1;
  }
  return 0;
}
