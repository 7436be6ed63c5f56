// jolt-vision: AprilTag object poses (OBJECT_POSE) from CAMERA_<name> images.
//   jolt-vision --config configs/vision_box.yaml [--duration S]
// Exit 0 after the duration (wall time), on SIM_CONTROL SHUTDOWN or SIGINT/SIGTERM; 2 for usage
// and config errors; 1 for other errors (e.g. LCM cannot start).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

#include "jolt/config/config.h"
#include "jolt/lcmio/bus.h"
#include "vision_node.h"

namespace {

jolt::vision_node::VisionNode* g_node = nullptr;

void onSignal(int) {
  if (g_node) g_node->requestStop();
}

int usage(const char* message) {
  std::fprintf(stderr, "jolt-vision: %s\nusage: jolt-vision --config FILE [--duration S]\n",
               message);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_file;
  double duration = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--config" && i + 1 < argc) {
      config_file = argv[++i];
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
    jolt::vision_node::VisionNodeConfig config =
        jolt::vision_node::parseConfig(jolt::config::loadFile(config_file));
    if (duration >= 0) config.duration = duration;
    jolt::lcmio::Bus bus(config.lcm_url, config.allow_remote);
    jolt::vision_node::VisionNode node(std::move(config), bus);
    g_node = &node;
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    const int code = node.run();
    g_node = nullptr;
    return code;
  } catch (const jolt::config::ConfigError& e) {
    std::fprintf(stderr, "jolt-vision: bad config: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "jolt-vision: bad config: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jolt-vision: %s\n", e.what());
    return 1;
  }
}
