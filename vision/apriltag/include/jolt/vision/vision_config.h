// The `vision:` section of a scenario config (schema in docs/vision.md): typed structs read by
// the one generic loader (config::load, jolt/config/yaml_archive.h), defaults written once here.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/config/config.h"
#include "jolt/vision/pipeline.h"

namespace jolt::vision {

// One tag on an object face (placeOnFace): family, size and distance default to the object's.
struct TagConfig {
  int id = 0;
  std::optional<std::string> family;  // default: the object's
  std::optional<double> size;         // [m] outer border; default: the object's
  std::string face;                   // outward normal, an object axis: +x -x +y -y +z -z
  std::string x_axis;                 // tag frame x axis, an object axis in the face plane
  std::optional<double> distance;     // [m] face from the object origin; default: the object's
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // [m] in the object frame
  void Serialize(config::Archive* a);
};

struct ObjectConfig {
  std::string name;
  std::string family = "tag36h11";
  std::optional<double> size;  // [m] every tag's, unless the tag says
  double face_distance = 0.0;  // [m] every tag's, unless the tag says
  std::vector<TagConfig> tags;
  void Serialize(config::Archive* a);
};

struct VisionConfig {
  std::vector<std::string> cameras;   // subscribed as CAMERA_<name> (through `channels:`)
  std::vector<ObjectConfig> objects;  // as written; pipeline.objects are the placed tags
  PipelineOptions pipeline;
  double heartbeat_period_ms = 1000;
  void Serialize(config::Archive* a);
};

// Parses `root["vision"]` and places every tag (pipeline.objects). Throws config::ConfigError
// naming file, key path and value (e.g. vision.objects[0].tags[1].face).
VisionConfig parseVisionConfig(const config::Node& root);

}  // namespace jolt::vision
