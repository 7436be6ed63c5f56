#include "jolt/vision/pipeline.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>

namespace jolt::vision {
namespace {

double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

VisionPipeline::VisionPipeline(PipelineOptions options)
    : options_(std::move(options)), detector_(options_.detector) {
  for (const ObjectModel& object : options_.objects) {
    estimators_.emplace_back(object, options_.estimator);
  }
}

VisionPipeline::~VisionPipeline() = default;

FrameResult VisionPipeline::process(const ImageView& image, const PinholeCamera& camera,
                                    int64_t utime) {
  FrameResult result;
  const std::string why = validate(image, camera);
  if (!why.empty()) {
    result.status = Status::kBadImage;
    result.message = why;
    for (const ObjectModel& object : options_.objects) {
      ObjectEstimate estimate;
      estimate.object_name = object.name;
      estimate.status = Status::kBadImage;
      estimate.message = why;
      result.objects.push_back(estimate);
    }
    return result;
  }
  auto start = std::chrono::steady_clock::now();
  const uint8_t* gray = image.data;
  int stride = image.row_stride;
  if (image.format == PixelFormat::kRgb8) {
    gray_.resize(static_cast<size_t>(image.width) * image.height);
    const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.data),
                      image.row_stride);
    cv::Mat out(image.height, image.width, CV_8UC1, gray_.data(), image.width);
    cv::cvtColor(rgb, out, cv::COLOR_RGB2GRAY);
    gray = gray_.data();
    stride = image.width;
  }
  result.convert_ms = msSince(start);
  start = std::chrono::steady_clock::now();
  DetectionResult detected = detector_.detect(gray, image.width, image.height, stride);
  result.detect_ms = msSince(start);
  result.detections = std::move(detected.tags);
  result.rejected_low_margin = detected.rejected_low_margin;
  start = std::chrono::steady_clock::now();
  for (ObjectEstimator& estimator : estimators_) {
    ObjectEstimate estimate = estimator.estimate(result.detections, camera, utime);
    if (estimate.status == Status::kNotSeen && result.rejected_low_margin > 0) {
      estimate.message += "; " + std::to_string(result.rejected_low_margin) +
                          " candidate(s) below the decision margin (blur/occlusion?)";
    }
    result.objects.push_back(std::move(estimate));
  }
  result.estimate_ms = msSince(start);
  result.status = Status::kOk;
  result.message = std::to_string(result.detections.size()) + " tag(s) detected";
  return result;
}

}  // namespace jolt::vision
