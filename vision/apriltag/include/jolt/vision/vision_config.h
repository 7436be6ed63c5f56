// The `vision:` section of a scenario config (schema in docs/vision.md).
#pragma once

#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/vision/pipeline.h"

namespace jolt::vision {

struct VisionConfig {
  std::vector<std::string> cameras;  // subscribed as CAMERA_<name> (through `channels:`)
  PipelineOptions pipeline;
  double heartbeat_period_ms = 1000;
};

// Parses `root["vision"]`. Throws config::ConfigError naming file, key and value.
VisionConfig parseVisionConfig(const config::Node& root);

}  // namespace jolt::vision
