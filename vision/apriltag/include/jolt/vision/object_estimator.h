// Tagged objects: where each tag sits on the object, and the fusion of all visible tags of an
// object into one pose (hypotheses from every tag's two pose solutions, scored by the
// reprojection error of all corners, the one closest to the previous estimate kept among near
// ties, then solvePnP over all corners).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "jolt/vision/detector.h"
#include "jolt/vision/types.h"

namespace jolt::vision {

struct TagPlacement {
  std::string family = "tag36h11";
  int id = 0;
  double size = 0;  // [m] between the outer border corners
  Eigen::Isometry3d object_from_tag = Eigen::Isometry3d::Identity();
};

// Placement of a tag on the face of a box-like object. `face` and `x_axis` are object axes
// ("+x", "-x", "+y", "-y", "+z", "-z"): the face's outward normal, and the direction of the tag
// frame's x axis (see tagCorners()). The tag centre sits at distance * normal + offset. Throws
// std::invalid_argument naming the bad value (unknown axis, x_axis not in the face plane).
TagPlacement placeOnFace(const std::string& family, int id, double size, const std::string& face,
                         const std::string& x_axis, double distance,
                         const Eigen::Vector3d& offset = Eigen::Vector3d::Zero());

struct ObjectModel {
  std::string name;
  std::vector<TagPlacement> tags;
};

struct EstimatorOptions {
  bool refine = true;                      // solvePnP (LM) over all corners of all tags
  double max_reprojection_error_px = 2.0;  // RMS above: STATUS_POOR_QUALITY
  // Hypotheses whose RMS is within factor * best + margin count as ties (the ambiguity); among
  // ties the one closest to the previous orientation wins.
  double ambiguity_factor = 1.5;
  double ambiguity_margin_px = 0.5;
  double consistency_window_s = 1.0;  // previous estimates older than this are ignored
  // Tags viewed more obliquely than this (angle between the line of sight and the tag normal)
  // are left out of the fusion unless no other tag is visible.
  double max_view_angle_deg = 60.0;

  // `vision.estimator:` keys and ranges (vision_config.cc; docs/vision.md).
  void Serialize(config::Archive* a);
};

struct ObjectEstimate {
  std::string object_name;
  Status status = Status::kNotSeen;
  std::string message;  // why no pose (or a summary when OK)
  Eigen::Isometry3d camera_from_object = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  int num_tags = 0;
  std::vector<int> tag_ids;
  double reprojection_error_px = 0;  // RMS over all corners of the fused tags
  double quality = 0;                // 0..1
  int grazing_tags_dropped = 0;      // detected but left out (max_view_angle_deg)
  bool ambiguous = false;            // a near-tie between hypotheses was resolved by history
};

class ObjectEstimator {
 public:
  ObjectEstimator(ObjectModel model, EstimatorOptions options);

  // Fuses the detections that belong to this object (others are ignored). `utime` [us] is the
  // image time, for the temporal consistency of the ambiguity resolution.
  ObjectEstimate estimate(const std::vector<TagDetection>& detections, const PinholeCamera& camera,
                          int64_t utime);
  void reset() { previous_.reset(); }
  const ObjectModel& model() const { return model_; }

 private:
  struct Previous {
    Eigen::Quaterniond world_orientation;
    int64_t utime;
  };
  ObjectModel model_;
  EstimatorOptions options_;
  std::optional<Previous> previous_;
};

// RMS reprojection error [px] of the corners of `tags` (placements matched to detections) for
// camera_from_object; +inf if a corner is behind the camera.
double reprojectionRms(const Eigen::Isometry3d& camera_from_object,
                       const std::vector<const TagPlacement*>& placements,
                       const std::vector<const TagDetection*>& detections,
                       const PinholeCamera& camera);

// Angle between two rotations [rad].
double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace jolt::vision
