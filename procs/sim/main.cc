// jolt-sim: the MuJoCo robot on LCM.
//   jolt-sim --config configs/<scenario>.yaml [--lockstep|--realtime|--fast] [--duration S]
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "jolt/config/config.h"
#include "jolt/lcmio/bus.h"
#include "sim_node.h"

namespace {

jolt::sim_node::SimNode* g_node = nullptr;

void onSignal(int) {
  if (g_node) g_node->requestStop();
}

int usage(const char* message) {
  std::fprintf(stderr,
               "jolt-sim: %s\nusage: jolt-sim --config FILE [--lockstep|--realtime|--fast] "
               "[--duration S]\n",
               message);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_file, mode;
  double duration = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--config" && i + 1 < argc) {
      config_file = argv[++i];
    } else if (arg == "--lockstep" || arg == "--realtime" || arg == "--fast") {
      mode = arg.substr(2);
    } else if (arg == "--duration" && i + 1 < argc) {
      char* end = nullptr;
      duration = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(duration >= 0)) {
        return usage(
            ("--duration: expected seconds >= 0, got '" + std::string(argv[i]) + "'").c_str());
      }
    } else if (arg == "--help" || arg == "-h") {
      usage("help");
      return 0;
    } else {
      return usage(("unknown or incomplete argument '" + arg + "'").c_str());
    }
  }
  if (config_file.empty()) return usage("--config is required");
  try {
    const jolt::config::Node root = jolt::config::loadFile(config_file);
    jolt::sim_node::SimNodeConfig config = jolt::sim_node::parseConfig(root);
    if (!mode.empty()) config.mode = jolt::sim_node::parseMode(mode);
    if (duration >= 0) config.duration = duration;
    jolt::lcmio::Bus bus(config.lcm_url, config.allow_remote);
    jolt::sim_node::SimNode node(config, bus);
    g_node = &node;
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::fprintf(stderr, "jolt-sim: %s mode, scene %s, %d joints, dt %.4f s, lcm %s\n",
                 jolt::sim_node::modeName(config.mode), config.sim.scene_path.c_str(),
                 node.simulator().numJoints(), node.simulator().timestep(), bus.url().c_str());
    const int code = node.run();
    g_node = nullptr;
    std::fprintf(stderr, "jolt-sim: done at sim time %.3f s (seq %lld)\n",
                 node.simulator().utime() * 1e-6, static_cast<long long>(node.simulator().seq()));
    return code;
  } catch (const jolt::config::ConfigError& e) {
    std::fprintf(stderr, "jolt-sim: bad config: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "jolt-sim: bad config %s: %s\n", config_file.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jolt-sim: %s\n", e.what());
    return 1;
  }
}
