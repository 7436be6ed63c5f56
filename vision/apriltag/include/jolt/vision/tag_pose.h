// Pose of one tag from its detection: apriltag's estimate_tag_pose, plus both local minima of
// the planar square from OpenCV's IPPE (the two-solution ambiguity, strongest near
// fronto-parallel views). Debian's libapriltag exports estimate_tag_pose only (not
// estimate_tag_pose_orthogonal_iteration nor matd_*), hence IPPE for the second solution.
#pragma once

#include <array>
#include <vector>

#include "jolt/vision/detector.h"
#include "jolt/vision/types.h"

namespace jolt::vision {

// The tag frame (apriltag's): origin at the tag centre, x right and y down as the tag is read,
// z into the tag (away from a camera that sees it). `size` between the outer border corners.
std::array<Eigen::Vector3d, 4> tagCorners(double size);

struct TagPoseCandidate {
  Eigen::Isometry3d camera_from_tag = Eigen::Isometry3d::Identity();
  double object_error = 0;  // apriltag's object-space error (kApriltag only)
  enum class Source { kApriltag, kIppe } source = Source::kApriltag;
};

// apriltag's solution first, then the IPPE solutions that differ from it by > 0.5 deg
// (usually one: the mirror solution). Callers score them by reprojection error.
std::vector<TagPoseCandidate> estimateTagPoses(const TagDetection& detection, double size,
                                               const PinholeCamera& camera);

}  // namespace jolt::vision
