#include "jolt/vision/detector.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <apriltag/apriltag.h>
#include <apriltag/common/matd.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagStandard41h12.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace jolt::vision {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag36h10", tag36h10_create, tag36h10_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
};

// Bilinear intensity at (x, y), pixel centres at integer coordinates; -1 outside the image.
double sample(const uint8_t* gray, int width, int height, int stride, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= width || y0 + 1 >= height) return -1;
  const double fx = x - x0, fy = y - y0;
  const uint8_t* row0 = gray + static_cast<size_t>(y0) * stride;
  const uint8_t* row1 = row0 + stride;
  return (1 - fy) * ((1 - fx) * row0[x0] + fx * row0[x0 + 1]) +
         fy * ((1 - fx) * row1[x0] + fx * row1[x0 + 1]);
}

// Re-fits the four border lines through the sub-pixel mid-intensity crossings (black border to
// white surround) along each edge, and intersects them. Leaves the corners alone if an edge
// does not give enough crossings.
void refineEdgesMidpoint(TagDetection& tag, const uint8_t* gray, int width, int height,
                         int stride) {
  std::array<Eigen::Vector3d, 4> lines;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = tag.corners[k], b = tag.corners[(k + 1) % 4];
    const double length = (b - a).norm();
    if (length < 8) return;
    Eigen::Vector2d n(b.y() - a.y(), a.x() - b.x());
    n.normalize();
    if (n.dot(a - tag.center) < 0) n = -n;  // outward
    const double range = std::min(2.5, length / 20);
    const int samples = std::max(8, static_cast<int>(length / 2));
    std::vector<Eigen::Vector2d> points;
    std::vector<double> profile;
    for (int s = 0; s < samples; ++s) {
      const double alpha = 0.15 + 0.7 * (s + 0.5) / samples;  // away from the corners
      const Eigen::Vector2d base = a + alpha * (b - a);
      profile.clear();
      bool inside = true;
      for (double t = -range; t <= range + 1e-9; t += 0.1) {
        const Eigen::Vector2d q = base + t * n;
        const double v = sample(gray, width, height, stride, q.x(), q.y());
        if (v < 0) inside = false;
        profile.push_back(v);
      }
      if (!inside) continue;
      const auto [lo, hi] = std::minmax_element(profile.begin(), profile.end());
      if (*hi - *lo < 20) continue;
      const double threshold = 0.5 * (*lo + *hi);
      // The rising crossing nearest to the current edge (t = 0).
      double best_t = 1e9;
      for (size_t i = 0; i + 1 < profile.size(); ++i) {
        if (profile[i] < threshold && profile[i + 1] >= threshold) {
          const double t =
              -range + 0.1 * (i + (threshold - profile[i]) / (profile[i + 1] - profile[i]));
          if (std::abs(t) < std::abs(best_t)) best_t = t;
        }
      }
      if (std::abs(best_t) <= range) points.push_back(base + best_t * n);
    }
    if (points.size() < 4) return;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Eigen::Vector2d normal = eig.eigenvectors().col(0);  // smallest eigenvalue
    lines[k] = Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(mean));
  }
  std::array<Eigen::Vector2d, 4> refined;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d x = lines[(k + 3) % 4].cross(lines[k]);
    if (std::abs(x.z()) < 1e-12) return;
    refined[k] = Eigen::Vector2d(x.x() / x.z(), x.y() / x.z());
    if ((refined[k] - tag.corners[k]).norm() > 2.0) return;  // ran away: keep apriltag's
  }
  tag.corners = refined;
}

}  // namespace

std::vector<std::string> supportedFamilies() {
  std::vector<std::string> names;
  for (const FamilyEntry& f : kFamilies) names.push_back(f.name);
  return names;
}

struct TagDetector::Impl {
  apriltag_detector_t* detector = nullptr;
  std::vector<std::pair<apriltag_family_t*, const FamilyEntry*>> families;
  ~Impl() {
    if (detector) apriltag_detector_destroy(detector);
    for (auto& [family, entry] : families) entry->destroy(family);
  }
};

TagDetector::TagDetector(const DetectorOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  if (options.families.empty()) throw std::invalid_argument("detector.families: empty");
  if (!(options.decimate >= 1.0)) {
    throw std::invalid_argument("detector.decimate: expected >= 1, got " +
                                std::to_string(options.decimate));
  }
  if (options.threads < 1 || options.threads > 64) {
    throw std::invalid_argument("detector.threads: expected 1..64, got " +
                                std::to_string(options.threads));
  }
  if (options.max_hamming < 0 || options.max_hamming > 2) {
    throw std::invalid_argument("detector.max_hamming: expected 0..2, got " +
                                std::to_string(options.max_hamming));
  }
  if (!(options.blur >= 0.0)) throw std::invalid_argument("detector.blur: expected >= 0");
  impl_->detector = apriltag_detector_create();
  for (const std::string& name : options.families) {
    const FamilyEntry* entry = nullptr;
    for (const FamilyEntry& f : kFamilies) {
      if (name == f.name) entry = &f;
    }
    if (entry == nullptr) {
      std::string known;
      for (const std::string& n : supportedFamilies()) known += " " + n;
      throw std::invalid_argument("detector.families: unknown family '" + name +
                                  "' (supported:" + known + ")");
    }
    apriltag_family_t* family = entry->create();
    impl_->families.emplace_back(family, entry);
    apriltag_detector_add_family_bits(impl_->detector, family, options.max_hamming);
  }
  impl_->detector->quad_decimate = static_cast<float>(options.decimate);
  impl_->detector->quad_sigma = static_cast<float>(options.blur);
  impl_->detector->nthreads = options.threads;
  impl_->detector->refine_edges = options.refine_edges;
  impl_->detector->decode_sharpening = options.sharpening;
}

TagDetector::~TagDetector() = default;

DetectionResult TagDetector::detect(const uint8_t* gray, int width, int height, int stride) {
  image_u8_t image{width, height, stride, const_cast<uint8_t*>(gray)};
  zarray_t* found = apriltag_detector_detect(impl_->detector, &image);
  DetectionResult result;
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(found, i, &det);
    if (det->decision_margin < options_.min_decision_margin) {
      ++result.rejected_low_margin;
      continue;
    }
    TagDetection tag;
    tag.family = det->family->name;
    tag.id = det->id;
    tag.hamming = det->hamming;
    tag.decision_margin = det->decision_margin;
    // apriltag puts pixel centres at (i + 0.5, j + 0.5); jolt (camera_image_t) at (i, j).
    for (int k = 0; k < 4; ++k) {
      tag.corners[k] = Eigen::Vector2d(det->p[k][0] - 0.5, det->p[k][1] - 0.5);
    }
    tag.center = Eigen::Vector2d(det->c[0] - 0.5, det->c[1] - 0.5);
    // Homography in jolt pixel coordinates: translate by (-0.5, -0.5).
    const double* h = det->H->data;
    for (int k = 0; k < 3; ++k) {
      tag.homography[k] = h[k] - 0.5 * h[6 + k];
      tag.homography[3 + k] = h[3 + k] - 0.5 * h[6 + k];
      tag.homography[6 + k] = h[6 + k];
    }
    result.tags.push_back(tag);
  }
  apriltag_detections_destroy(found);
  if (options_.edge_refinement) {
    for (TagDetection& tag : result.tags) refineEdgesMidpoint(tag, gray, width, height, stride);
  }
  if (options_.edge_offset_px != 0.0) {
    for (TagDetection& tag : result.tags) {
      // Shift each edge line outward (away from the centre) by edge_offset_px, intersect.
      std::array<Eigen::Vector3d, 4> lines;  // homogeneous a x + b y + c = 0, (a, b) unit
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d p = tag.corners[k], q = tag.corners[(k + 1) % 4];
        Eigen::Vector2d n(q.y() - p.y(), p.x() - q.x());
        if (n.norm() < 1e-9) continue;
        n.normalize();
        double c = -n.dot(p);
        if (n.dot(tag.center) + c > 0) {  // make the centre lie on the negative side
          n = -n;
          c = -c;
        }
        lines[k] = Eigen::Vector3d(n.x(), n.y(), c - options_.edge_offset_px);
      }
      std::array<Eigen::Vector2d, 4> shifted = tag.corners;
      for (int k = 0; k < 4; ++k) {
        // Corner k joins edge k-1 (corner k-1 to k) and edge k (corner k to k+1).
        const Eigen::Vector3d x = lines[(k + 3) % 4].cross(lines[k]);
        if (std::abs(x.z()) > 1e-12) shifted[k] = Eigen::Vector2d(x.x() / x.z(), x.y() / x.z());
      }
      tag.corners = shifted;
    }
  }
  if (options_.corner_subpix_window > 0 && !result.tags.empty()) {
    const cv::Mat image_mat(height, width, CV_8UC1, const_cast<uint8_t*>(gray), stride);
    for (TagDetection& tag : result.tags) {
      // Window no larger than a sixth of the shortest side (stays within the black border).
      double side = 1e9;
      for (int k = 0; k < 4; ++k) {
        side = std::min(side, (tag.corners[k] - tag.corners[(k + 1) % 4]).norm());
      }
      const int window = std::min(options_.corner_subpix_window, static_cast<int>(side / 6));
      if (window < 1) continue;
      std::vector<cv::Point2f> points;
      for (const auto& c : tag.corners) {
        points.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
      }
      cv::cornerSubPix(image_mat, points, cv::Size(window, window), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 20, 0.01));
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d refined(points[k].x, points[k].y);
        // Keep apriltag's corner if the refinement ran away (occlusion, clutter).
        if ((refined - tag.corners[k]).norm() < 1.5) tag.corners[k] = refined;
      }
    }
  }
  return result;
}

}  // namespace jolt::vision
