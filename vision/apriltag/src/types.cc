#include "jolt/vision/types.h"

#include <cmath>
#include <sstream>

namespace jolt::vision {

const char* statusName(Status status) {
  switch (status) {
    case Status::kOk:
      return "ok";
    case Status::kNotSeen:
      return "not_seen";
    case Status::kBadImage:
      return "bad_image";
    case Status::kPoorQuality:
      return "poor_quality";
  }
  return "unknown";
}

std::string validate(const ImageView& image, const PinholeCamera& camera) {
  std::ostringstream why;
  int channels = 0;
  if (image.format == PixelFormat::kRgb8) {
    channels = 3;
  } else if (image.format == PixelFormat::kGray8) {
    channels = 1;
  } else {
    why << "unknown pixel format " << static_cast<int>(image.format);
    return why.str();
  }
  if (image.width < 8 || image.height < 8 || image.width > 8192 || image.height > 8192) {
    why << "image size " << image.width << "x" << image.height << " outside [8, 8192]";
    return why.str();
  }
  if (image.row_stride < image.width * channels) {
    why << "row stride " << image.row_stride << " < width * channels = " << image.width * channels;
    return why.str();
  }
  const size_t expected = static_cast<size_t>(image.row_stride) * image.height;
  if (image.data == nullptr) return "no pixel data";
  if (image.size != expected) {
    why << "data size " << image.size << " != row_stride * height = " << expected;
    return why.str();
  }
  const bool finite = std::isfinite(camera.fx) && std::isfinite(camera.fy) &&
                      std::isfinite(camera.cx) && std::isfinite(camera.cy);
  if (!finite || camera.fx <= 0 || camera.fy <= 0) {
    why << "bad intrinsics fx " << camera.fx << " fy " << camera.fy << " cx " << camera.cx << " cy "
        << camera.cy;
    return why.str();
  }
  if (!camera.world_from_camera.matrix().allFinite()) return "camera pose not finite";
  return "";
}

Eigen::Isometry3d makePose(const double position[3], const double orientation_wxyz[4]) {
  Eigen::Quaterniond q(orientation_wxyz[0], orientation_wxyz[1], orientation_wxyz[2],
                       orientation_wxyz[3]);
  const double norm = q.norm();
  if (!(norm > 1e-9) || !std::isfinite(norm)) q = Eigen::Quaterniond::Identity();
  q.normalize();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.toRotationMatrix();
  pose.translation() = Eigen::Vector3d(position[0], position[1], position[2]);
  return pose;
}

}  // namespace jolt::vision
