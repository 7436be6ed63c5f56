// AprilTag detector wrapper (apriltag 3): families, decimation, threads, sharpening.
#pragma once

#include <Eigen/Core>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace jolt::config {
class Archive;
}

namespace jolt::vision {

struct DetectorOptions {
  std::vector<std::string> families{"tag36h11"};  // see supportedFamilies()
  double decimate = 1.0;     // quad_decimate: >1 is faster, less accurate corners
  int threads = 1;           // nthreads
  double sharpening = 0.25;  // decode_sharpening
  double blur = 0.0;         // quad_sigma (Gaussian blur before quad detection) [px]
  bool refine_edges = true;
  int max_hamming = 1;                // bits corrected per tag (0..2)
  double min_decision_margin = 20.0;  // detections below are dropped (and counted)
  // OpenCV cornerSubPix on the four outer corners, half window [px] (0: apriltag's corners).
  int corner_subpix_window = 0;
  // Moves every tag edge outward by this much [px] before the corners are used (compensates a
  // constant edge bias of the detector on the images at hand; 0: apriltag's corners).
  double edge_offset_px = 0.0;
  // Re-fits each border line through the sub-pixel mid-intensity crossings (bilinear profiles
  // across the edge), then intersects the lines: removes apriltag's edge bias.
  bool edge_refinement = false;

  // `vision.detector:` keys and ranges (vision_config.cc; docs/vision.md).
  void Serialize(config::Archive* a);
};

std::vector<std::string> supportedFamilies();

struct TagDetection {
  std::string family;
  int id = -1;
  int hamming = 0;
  double decision_margin = 0;
  // Pixel coordinates with the origin at the centre of the top-left pixel (apriltag's +0.5
  // convention removed). apriltag's corner order (counter-clockwise in the image): the tag-frame
  // points
  // (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2), see tagCorners().
  std::array<Eigen::Vector2d, 4> corners;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  std::array<double, 9> homography{};  // row-major, ideal (+-1) tag corners to pixels
};

struct DetectionResult {
  std::vector<TagDetection> tags;
  int rejected_low_margin = 0;  // decoded, but decision margin below the threshold
};

class TagDetector {
 public:
  // Throws std::invalid_argument naming the option (unknown family, decimate < 1, threads < 1,
  // max_hamming outside 0..2).
  explicit TagDetector(const DetectorOptions& options);
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // Detects tags in an 8-bit grey image.
  DetectionResult detect(const uint8_t* gray, int width, int height, int stride);
  const DetectorOptions& options() const { return options_; }

 private:
  struct Impl;
  DetectorOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace jolt::vision
