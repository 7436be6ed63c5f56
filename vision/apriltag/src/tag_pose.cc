#include "jolt/vision/tag_pose.h"

#include <apriltag/apriltag.h>
#include <apriltag/apriltag_pose.h>
#include <apriltag/common/matd.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <cmath>
#include <cstdlib>

namespace jolt::vision {
namespace {

Eigen::Isometry3d toIsometry(const apriltag_pose_t& pose) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = MATD_EL(pose.R, i, j);
  }
  // Re-orthonormalise (orthogonal iteration leaves ~1e-12 drift).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  r = svd.matrixU() * svd.matrixV().transpose();
  out.linear() = r;
  out.translation() =
      Eigen::Vector3d(MATD_EL(pose.t, 0, 0), MATD_EL(pose.t, 1, 0), MATD_EL(pose.t, 2, 0));
  return out;
}

}  // namespace

std::array<Eigen::Vector3d, 4> tagCorners(double size) {
  const double s = size / 2;
  return {Eigen::Vector3d(-s, s, 0), Eigen::Vector3d(s, s, 0), Eigen::Vector3d(s, -s, 0),
          Eigen::Vector3d(-s, -s, 0)};
}

std::vector<TagPoseCandidate> estimateTagPoses(const TagDetection& detection, double size,
                                               const PinholeCamera& camera) {
  std::vector<TagPoseCandidate> out;
  // apriltag's estimate_tag_pose (homography + orthogonal iteration; the Debian build exports
  // only this entry point, not the two-solution variant). matd_t is one allocation.
  matd_t* h = static_cast<matd_t*>(std::malloc(sizeof(matd_t) + 9 * sizeof(double)));
  h->nrows = 3;
  h->ncols = 3;
  for (int k = 0; k < 9; ++k) h->data[k] = detection.homography[k];
  apriltag_detection_t det{};
  det.id = detection.id;
  det.H = h;
  for (int k = 0; k < 4; ++k) {
    det.p[k][0] = detection.corners[k].x();
    det.p[k][1] = detection.corners[k].y();
  }
  det.c[0] = detection.center.x();
  det.c[1] = detection.center.y();
  apriltag_detection_info_t info{&det, size, camera.fx, camera.fy, camera.cx, camera.cy};
  apriltag_pose_t pose{nullptr, nullptr};
  const double error = estimate_tag_pose(&info, &pose);
  if (pose.R && pose.t) {
    TagPoseCandidate c;
    c.camera_from_tag = toIsometry(pose);
    c.object_error = error;
    c.source = TagPoseCandidate::Source::kApriltag;
    out.push_back(c);
  }
  std::free(pose.R);
  std::free(pose.t);
  std::free(h);

  // Both local minima of the planar square (IPPE), for the ambiguity near fronto-parallel views.
  const auto corners = tagCorners(size);
  std::vector<cv::Point3d> object_points;
  std::vector<cv::Point2d> image_points;
  for (int k = 0; k < 4; ++k) {
    object_points.emplace_back(corners[k].x(), corners[k].y(), corners[k].z());
    image_points.emplace_back(detection.corners[k].x(), detection.corners[k].y());
  }
  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::solvePnPGeneric(object_points, image_points, k, cv::noArray(), rvecs, tvecs, false,
                        cv::SOLVEPNP_IPPE_SQUARE);
  } catch (const cv::Exception&) {
    rvecs.clear();
  }
  for (size_t i = 0; i < rvecs.size() && i < tvecs.size(); ++i) {
    cv::Mat rmat;
    cv::Rodrigues(rvecs[i], rmat);
    Eigen::Matrix3d r;
    Eigen::Vector3d t;
    cv::cv2eigen(rmat, r);
    cv::cv2eigen(tvecs[i], t);
    TagPoseCandidate c;
    c.camera_from_tag.linear() = r;
    c.camera_from_tag.translation() = t;
    c.source = TagPoseCandidate::Source::kIppe;
    bool duplicate = false;
    for (const TagPoseCandidate& other : out) {
      duplicate |= Eigen::Quaterniond(other.camera_from_tag.linear())
                       .angularDistance(Eigen::Quaterniond(r)) < 0.5 * M_PI / 180.0;
    }
    if (!duplicate) out.push_back(c);
  }
  return out;
}

}  // namespace jolt::vision
