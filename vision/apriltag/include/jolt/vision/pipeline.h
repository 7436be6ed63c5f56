// One camera frame in, one estimate per configured object out: validation, grey conversion
// (OpenCV), detection, per-object fusion and the world transform. Not thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "jolt/vision/detector.h"
#include "jolt/vision/object_estimator.h"
#include "jolt/vision/types.h"

namespace jolt::vision {

struct PipelineOptions {
  DetectorOptions detector;
  EstimatorOptions estimator;
  std::vector<ObjectModel> objects;
};

struct FrameResult {
  Status status = Status::kOk;  // kBadImage if the frame was rejected, else kOk
  std::string message;
  std::vector<TagDetection> detections;
  int rejected_low_margin = 0;
  std::vector<ObjectEstimate> objects;  // one per configured object, in config order
  double convert_ms = 0, detect_ms = 0, estimate_ms = 0;
};

class VisionPipeline {
 public:
  // Throws std::invalid_argument for bad detector options or objects (duplicate tag ids).
  explicit VisionPipeline(PipelineOptions options);
  ~VisionPipeline();

  FrameResult process(const ImageView& image, const PinholeCamera& camera, int64_t utime);
  const PipelineOptions& options() const { return options_; }

 private:
  PipelineOptions options_;
  TagDetector detector_;
  std::vector<ObjectEstimator> estimators_;
  std::vector<uint8_t> gray_;
};

}  // namespace jolt::vision
