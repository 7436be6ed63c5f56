// Plain data of the vision library: image views, the pinhole camera with its pose, statuses.
// Conventions: pixel origin at the centre of the top-left pixel, rows top-down; camera (optical)
// frame x right, y down, z forward; poses map child coordinates into the parent frame
// (world_from_camera * p_camera = p_world).
#pragma once

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <string>

namespace jolt::vision {

// Same values as camera_image_t::FORMAT_*.
enum class PixelFormat : int8_t { kRgb8 = 0, kGray8 = 1 };

// A borrowed image buffer (row-major, top row first).
struct ImageView {
  int width = 0, height = 0;
  int row_stride = 0;  // bytes per row
  PixelFormat format = PixelFormat::kRgb8;
  const uint8_t* data = nullptr;
  size_t size = 0;  // bytes available at data (must be row_stride * height)
};

struct PinholeCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // [px]
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
};

// Same values as object_pose_t::STATUS_*.
enum class Status : int8_t { kOk = 0, kNotSeen = 1, kBadImage = 2, kPoorQuality = 3 };
const char* statusName(Status status);

// Empty if `image` and `camera` can be processed, else why not (size, stride, format,
// intrinsics, pose).
std::string validate(const ImageView& image, const PinholeCamera& camera);

// Pose from a position and a (w, x, y, z) quaternion (normalised here).
Eigen::Isometry3d makePose(const double position[3], const double orientation_wxyz[4]);

}  // namespace jolt::vision
