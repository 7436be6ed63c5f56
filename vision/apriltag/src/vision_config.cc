#include "jolt/vision/vision_config.h"

#include <optional>
#include <stdexcept>

#include "jolt/scene/scene_config.h"

namespace jolt::vision {
namespace {

DetectorOptions parseDetector(const config::Node& node) {
  DetectorOptions d;
  if (!node.isDefined()) return d;
  node.checkKeys({"families", "decimate", "threads", "sharpening", "blur", "refine_edges",
                  "max_hamming", "min_decision_margin", "corner_subpix_window", "edge_offset_px",
                  "edge_refinement"});
  if (node.has("families")) d.families = node.getStrings("families");
  const std::vector<std::string> known = supportedFamilies();
  for (size_t i = 0; i < d.families.size(); ++i) {
    bool ok = false;
    for (const std::string& k : known) ok = ok || k == d.families[i];
    if (!ok) node["families"][i].fail("unknown tag family '" + d.families[i] + "'");
  }
  d.decimate = node.getInRange("decimate", 1.0, 8.0, d.decimate);
  d.threads = static_cast<int>(node.getInRange("threads", 1, 64, d.threads));
  d.sharpening = node.getInRange("sharpening", 0.0, 10.0, d.sharpening);
  d.blur = node.getInRange("blur", 0.0, 10.0, d.blur);
  d.refine_edges = node.get<bool>("refine_edges", d.refine_edges);
  d.max_hamming = static_cast<int>(node.getInRange("max_hamming", 0, 2, d.max_hamming));
  d.min_decision_margin = node.getInRange("min_decision_margin", 0, 1e3, d.min_decision_margin);
  d.corner_subpix_window =
      static_cast<int>(node.getInRange("corner_subpix_window", 0, 20, d.corner_subpix_window));
  d.edge_refinement = node.get<bool>("edge_refinement", d.edge_refinement);
  d.edge_offset_px = node.getInRange("edge_offset_px", -5.0, 5.0, d.edge_offset_px);
  return d;
}

EstimatorOptions parseEstimator(const config::Node& node) {
  EstimatorOptions e;
  if (!node.isDefined()) return e;
  node.checkKeys({"refine", "max_reprojection_error_px", "ambiguity_factor", "ambiguity_margin_px",
                  "consistency_window_s", "max_view_angle_deg"});
  e.refine = node.get<bool>("refine", e.refine);
  e.max_reprojection_error_px =
      node.getInRange("max_reprojection_error_px", 1e-3, 1e3, e.max_reprojection_error_px);
  e.ambiguity_factor = node.getInRange("ambiguity_factor", 1.0, 100.0, e.ambiguity_factor);
  e.ambiguity_margin_px = node.getInRange("ambiguity_margin_px", 0.0, 100.0, e.ambiguity_margin_px);
  e.consistency_window_s =
      node.getInRange("consistency_window_s", 0.0, 1e6, e.consistency_window_s);
  e.max_view_angle_deg = node.getInRange("max_view_angle_deg", 1.0, 90.0, e.max_view_angle_deg);
  return e;
}

ObjectModel parseObject(const config::Node& node) {
  node.checkKeys({"name", "family", "size", "face_distance", "tags"});
  ObjectModel object;
  object.name = node.get<std::string>("name");
  const std::string family = node.get<std::string>("family", "tag36h11");
  const double size = node.getInRange("size", 1e-4, 10.0, 0.0);
  const double face_distance = node.getInRange("face_distance", 0.0, 10.0, 0.0);
  const config::Node tags = node["tags"];
  if (!tags.isSequence() || tags.size() == 0) tags.fail("expected a non-empty list of tags");
  for (size_t i = 0; i < tags.size(); ++i) {
    const config::Node t = tags[i];
    t.checkKeys({"id", "family", "size", "face", "x_axis", "distance", "offset"});
    const int id = static_cast<int>(t.getInRange("id", 0, 1e6));
    const std::string tag_family = t.get<std::string>("family", family);
    const double tag_size = t.getInRange("size", 1e-4, 10.0, size);
    if (!(tag_size > 0)) t.fail("size missing (per tag or per object)");
    const double distance = t.getInRange("distance", 0.0, 10.0, face_distance);
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    if (t.has("offset")) {
      const std::vector<double> v = t.getVector("offset", 3);
      offset = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    try {
      object.tags.push_back(placeOnFace(
          tag_family, id, tag_size, t.getChoice("face", {"+x", "-x", "+y", "-y", "+z", "-z"}),
          t.getChoice("x_axis", {"+x", "-x", "+y", "-y", "+z", "-z"}), distance, offset));
    } catch (const std::invalid_argument& e) {
      t.fail(e.what());
    }
    for (size_t j = 0; j + 1 < object.tags.size(); ++j) {
      if (object.tags[j].id == id && object.tags[j].family == tag_family) {
        t.fail("tag id " + std::to_string(id) + " listed twice");
      }
    }
  }
  return object;
}

}  // namespace

VisionConfig parseVisionConfig(const config::Node& root) {
  const config::Node node = root["vision"];
  if (!node.isMap()) node.fail("missing 'vision' section");
  node.checkKeys({"cameras", "detector", "estimator", "objects", "heartbeat_period_ms"});
  VisionConfig config;
  config.cameras = node.getStrings("cameras");
  if (config.cameras.empty()) node["cameras"].fail("expected at least one camera");
  config.pipeline.detector = parseDetector(node["detector"]);
  config.pipeline.estimator = parseEstimator(node["estimator"]);
  const config::Node objects = node["objects"];
  // Without `objects`, the tagged boxes of the scenario's scene declaration (its tag family,
  // size and layout: jolt/scene/scene.h).
  const std::optional<scene::Scene> scene =
      objects.isDefined() ? std::nullopt : scene::sceneFromConfig(root);
  if (scene) {
    for (const scene::TaggedObject& tagged : scene::taggedObjects(*scene)) {
      ObjectModel object;
      object.name = tagged.name;
      for (const scene::TagOnFace& tag : tagged.tags) {
        object.tags.push_back(placeOnFace(tagged.family, tag.id, tagged.tag_size, tag.face,
                                          tag.x_axis, tagged.face_distance));
      }
      config.pipeline.objects.push_back(object);
    }
    if (config.pipeline.objects.empty()) {
      node.fail("no `objects` and no tagged object in the scene declaration");
    }
  } else if (!objects.isSequence() || objects.size() == 0) {
    objects.fail("expected a list of objects");
  }
  for (size_t i = 0; i < objects.size(); ++i) {
    config.pipeline.objects.push_back(parseObject(objects[i]));
    const ObjectModel& object = config.pipeline.objects.back();
    for (const TagPlacement& tag : object.tags) {
      bool listed = false;
      for (const std::string& f : config.pipeline.detector.families) listed |= f == tag.family;
      if (!listed) {
        objects[i].fail("tag family '" + tag.family + "' is not in detector.families");
      }
    }
  }
  config.heartbeat_period_ms =
      node.getInRange("heartbeat_period_ms", 10, 1e6, config.heartbeat_period_ms);
  return config;
}

}  // namespace jolt::vision
