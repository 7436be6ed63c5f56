#include "jolt/vision/vision_config.h"

#include <optional>
#include <stdexcept>

#include "jolt/config/yaml_archive.h"
#include "jolt/scene/scene_config.h"

namespace jolt::vision {
namespace {

// Accepted ranges (beyond them a value is a typo, not a setting).
constexpr double kMaxDecimate = 8.0;
constexpr int kMaxThreads = 64;
constexpr double kMaxSharpening = 10.0, kMaxBlurPx = 10.0;
constexpr int kMaxHamming = 2;  // apriltag 3 corrects at most 2 bits per tag
constexpr double kMaxDecisionMargin = 1e3;
constexpr int kMaxCornerSubpixWindowPx = 20;
constexpr double kMaxEdgeOffsetPx = 5.0;
constexpr double kMinReprojectionErrorPx = 1e-3, kMaxReprojectionErrorPx = 1e3;
constexpr double kMaxAmbiguityFactor = 100.0, kMaxAmbiguityMarginPx = 100.0;
constexpr double kMaxConsistencyWindowS = 1e6;
constexpr double kMinViewAngleDeg = 1.0, kMaxViewAngleDeg = 90.0;
constexpr double kMinTagSize = 1e-4, kMaxLength = 10.0;  // [m]
constexpr int kMaxTagId = 1'000'000;
constexpr double kMinHeartbeatMs = 10, kMaxHeartbeatMs = 1e6;

config::FieldSpec axis() { return config::OneOf({"+x", "-x", "+y", "-y", "+z", "-z"}).required(); }

// Places the tags of `object` (the defaults of each tag come from the object); `node` is the
// object's YAML, for errors naming the tag.
ObjectModel placeTags(const ObjectConfig& object, const config::Node& node) {
  ObjectModel model;
  model.name = object.name;
  for (size_t i = 0; i < object.tags.size(); ++i) {
    const TagConfig& tag = object.tags[i];
    const config::Node tag_node = node["tags"][i];
    const std::string family = tag.family.value_or(object.family);
    const std::optional<double> size = tag.size ? tag.size : object.size;
    if (!size) tag_node.fail("size missing (per tag or per object)");
    try {
      model.tags.push_back(placeOnFace(family, tag.id, *size, tag.face, tag.x_axis,
                                       tag.distance.value_or(object.face_distance), tag.offset));
    } catch (const std::invalid_argument& e) {
      tag_node.fail(e.what());
    }
    for (size_t j = 0; j < i; ++j) {
      if (model.tags[j].id == tag.id && model.tags[j].family == family) {
        tag_node.fail("tag id " + std::to_string(tag.id) + " listed twice");
      }
    }
  }
  return model;
}

// The tagged boxes of the scenario's scene declaration (its tag family, size and layout:
// jolt/scene/scene.h); none without a declaration.
std::vector<ObjectModel> sceneObjects(const config::Node& root) {
  std::vector<ObjectModel> objects;
  const std::optional<scene::Scene> scene = scene::sceneFromConfig(root);
  if (!scene) return objects;
  for (const scene::TaggedObject& tagged : scene::taggedObjects(*scene)) {
    ObjectModel object;
    object.name = tagged.name;
    for (const scene::TagOnFace& tag : tagged.tags) {
      object.tags.push_back(placeOnFace(tagged.family, tag.id, tagged.tag_size, tag.face,
                                        tag.x_axis, tagged.face_distance));
    }
    objects.push_back(object);
  }
  return objects;
}

}  // namespace

void DetectorOptions::Serialize(config::Archive* a) {
  config::FieldSpec known_family;
  known_family.choices = supportedFamilies();
  a->Visit("families", &families, known_family.nonEmpty());
  a->Visit("decimate", &decimate, config::Range(1.0, kMaxDecimate));
  a->Visit("threads", &threads, config::Range(1, kMaxThreads));
  a->Visit("sharpening", &sharpening, config::Range(0.0, kMaxSharpening));
  a->Visit("blur", &blur, config::Range(0.0, kMaxBlurPx));
  a->Visit("refine_edges", &refine_edges);
  a->Visit("max_hamming", &max_hamming, config::Range(0, kMaxHamming));
  a->Visit("min_decision_margin", &min_decision_margin, config::Range(0.0, kMaxDecisionMargin));
  a->Visit("corner_subpix_window", &corner_subpix_window,
           config::Range(0, kMaxCornerSubpixWindowPx));
  a->Visit("edge_offset_px", &edge_offset_px, config::Range(-kMaxEdgeOffsetPx, kMaxEdgeOffsetPx));
  a->Visit("edge_refinement", &edge_refinement);
}

void EstimatorOptions::Serialize(config::Archive* a) {
  a->Visit("refine", &refine);
  a->Visit("max_reprojection_error_px", &max_reprojection_error_px,
           config::Range(kMinReprojectionErrorPx, kMaxReprojectionErrorPx));
  a->Visit("ambiguity_factor", &ambiguity_factor, config::Range(1.0, kMaxAmbiguityFactor));
  a->Visit("ambiguity_margin_px", &ambiguity_margin_px, config::Range(0.0, kMaxAmbiguityMarginPx));
  a->Visit("consistency_window_s", &consistency_window_s,
           config::Range(0.0, kMaxConsistencyWindowS));
  a->Visit("max_view_angle_deg", &max_view_angle_deg,
           config::Range(kMinViewAngleDeg, kMaxViewAngleDeg));
}

void TagConfig::Serialize(config::Archive* a) {
  a->Visit("id", &id, config::Range(0, kMaxTagId).required());
  a->Visit("family", &family, config::NonEmpty());
  a->Visit("size", &size, config::Range(kMinTagSize, kMaxLength));
  a->Visit("face", &face, axis());
  a->Visit("x_axis", &x_axis, axis());
  a->Visit("distance", &distance, config::Range(0.0, kMaxLength));
  a->Visit("offset", &offset);
}

void ObjectConfig::Serialize(config::Archive* a) {
  a->Visit("name", &name, config::Required().nonEmpty());
  a->Visit("family", &family, config::NonEmpty());
  a->Visit("size", &size, config::Range(kMinTagSize, kMaxLength));
  a->Visit("face_distance", &face_distance, config::Range(0.0, kMaxLength));
  a->Visit("tags", &tags, config::Required().nonEmpty());
}

void VisionConfig::Serialize(config::Archive* a) {
  a->Visit("cameras", &cameras, config::Required().nonEmpty());
  a->Visit("detector", &pipeline.detector);
  a->Visit("estimator", &pipeline.estimator);
  // Without `objects`: the tagged boxes of the scenario's scene declaration (parseVisionConfig).
  a->Visit("objects", &objects, config::NonEmpty());
  a->Visit("heartbeat_period_ms", &heartbeat_period_ms,
           config::Range(kMinHeartbeatMs, kMaxHeartbeatMs));
}

VisionConfig parseVisionConfig(const config::Node& root) {
  const config::Node node = root["vision"];
  if (!node.isMap()) node.fail("missing 'vision' section");
  VisionConfig config = config::load<VisionConfig>(node);
  for (size_t i = 0; i < config.objects.size(); ++i) {
    config.pipeline.objects.push_back(placeTags(config.objects[i], node["objects"][i]));
  }
  if (config.objects.empty()) {
    config.pipeline.objects = sceneObjects(root);
    if (config.pipeline.objects.empty()) {
      node.fail("no `objects` and no tagged object in the scene declaration");
    }
  }
  for (size_t i = 0; i < config.pipeline.objects.size(); ++i) {
    const config::Node where = config.objects.empty() ? node : node["objects"][i];
    for (const TagPlacement& tag : config.pipeline.objects[i].tags) {
      bool listed = false;
      for (const std::string& f : config.pipeline.detector.families) listed |= f == tag.family;
      if (!listed) where.fail("tag family '" + tag.family + "' is not in detector.families");
    }
  }
  return config;
}

}  // namespace jolt::vision
