// jolt-controller --config configs/<scenario>.yaml [--lockstep|--realtime|--fast]
// Answers every ROBOT_STATE with a ROBOT_COMMAND (see ControllerNode). --lockstep turns the
// wall-clock staleness checks off (time comes from the state stamps only); the other modes keep
// them (the default).
#include <csignal>
#include <cstring>
#include <iostream>

#include "controller_node.h"
#include "jolt/lcmio/channels.h"

namespace {
std::atomic<bool> stop_requested{false};
void onSignal(int) { stop_requested = true; }
constexpr const char* kUsage =
    "usage: jolt-controller --config configs/<scenario>.yaml [--lockstep|--realtime|--fast]\n";
}  // namespace

int main(int argc, char** argv) {
  std::string config_path;
  bool lock_step = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--config") == 0 && i + 1 < argc) {
      config_path = argv[++i];
    } else if (std::strcmp(argv[i], "--lockstep") == 0) {
      lock_step = true;
    } else if (std::strcmp(argv[i], "--realtime") == 0 || std::strcmp(argv[i], "--fast") == 0) {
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
    jolt::controller::ControllerNode node(root, bus);
    if (lock_step) node.useLockStepTiming();
    std::cout << "jolt-controller: model " << node.model().name() << " (" << node.model().nv()
              << " joints), lcm " << bus.url() << std::endl;
    node.run(stop_requested);
    // Run summary: the real-time figures (deadline misses, rejections by reason).
    std::cout << "jolt-controller: stopped after state seq " << node.lastStatus().state_seq
              << ", deadline misses " << node.deadlineMisses() << ", counters:";
    for (const auto& [name, value] : node.heartbeat().counters()) {
      std::cout << " " << name << "=" << value;
    }
    std::cout << std::endl;
  } catch (const std::exception& error) {
    std::cerr << "jolt-controller: error: " << error.what() << std::endl;
    return 1;
  }
  return 0;
}
