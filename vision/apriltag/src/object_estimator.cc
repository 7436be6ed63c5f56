#include "jolt/vision/object_estimator.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "jolt/vision/tag_pose.h"

namespace jolt::vision {
namespace {

Eigen::Vector3d axisByName(const std::string& name, const std::string& what) {
  static const std::map<std::string, Eigen::Vector3d> kAxes = {
      {"+x", Eigen::Vector3d::UnitX()}, {"-x", -Eigen::Vector3d::UnitX()},
      {"+y", Eigen::Vector3d::UnitY()}, {"-y", -Eigen::Vector3d::UnitY()},
      {"+z", Eigen::Vector3d::UnitZ()}, {"-z", -Eigen::Vector3d::UnitZ()}};
  const auto it = kAxes.find(name);
  if (it == kAxes.end()) {
    throw std::invalid_argument(what + ": expected one of +x -x +y -y +z -z, got '" + name + "'");
  }
  return it->second;
}

}  // namespace

TagPlacement placeOnFace(const std::string& family, int id, double size, const std::string& face,
                         const std::string& x_axis, double distance,
                         const Eigen::Vector3d& offset) {
  const Eigen::Vector3d normal = axisByName(face, "face");
  const Eigen::Vector3d x = axisByName(x_axis, "x_axis");
  if (std::abs(x.dot(normal)) > 0.5) {
    throw std::invalid_argument("x_axis: '" + x_axis + "' is not in the plane of face '" + face +
                                "'");
  }
  if (!(size > 0)) throw std::invalid_argument("size: expected > 0");
  TagPlacement placement;
  placement.family = family;
  placement.id = id;
  placement.size = size;
  const Eigen::Vector3d z = -normal;  // into the face
  const Eigen::Vector3d y = z.cross(x);
  placement.object_from_tag.linear().col(0) = x;
  placement.object_from_tag.linear().col(1) = y;
  placement.object_from_tag.linear().col(2) = z;
  placement.object_from_tag.translation() = distance * normal + offset;
  return placement;
}

double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

double reprojectionRms(const Eigen::Isometry3d& camera_from_object,
                       const std::vector<const TagPlacement*>& placements,
                       const std::vector<const TagDetection*>& detections,
                       const PinholeCamera& camera) {
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < placements.size(); ++i) {
    const auto corners = tagCorners(placements[i]->size);
    const Eigen::Isometry3d camera_from_tag = camera_from_object * placements[i]->object_from_tag;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d p = camera_from_tag * corners[k];
      if (p.z() <= 1e-6) return std::numeric_limits<double>::infinity();
      const Eigen::Vector2d uv(camera.fx * p.x() / p.z() + camera.cx,
                               camera.fy * p.y() / p.z() + camera.cy);
      sum += (uv - detections[i]->corners[k]).squaredNorm();
      ++n;
    }
  }
  return n > 0 ? std::sqrt(sum / n) : std::numeric_limits<double>::infinity();
}

ObjectEstimator::ObjectEstimator(ObjectModel model, EstimatorOptions options)
    : model_(std::move(model)), options_(options) {
  for (size_t i = 0; i < model_.tags.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (model_.tags[i].id == model_.tags[j].id &&
          model_.tags[i].family == model_.tags[j].family) {
        throw std::invalid_argument("object '" + model_.name + "': tag " + model_.tags[i].family +
                                    " id " + std::to_string(model_.tags[i].id) + " listed twice");
      }
    }
  }
}

ObjectEstimate ObjectEstimator::estimate(const std::vector<TagDetection>& detections,
                                         const PinholeCamera& camera, int64_t utime) {
  ObjectEstimate out;
  out.object_name = model_.name;
  // Match detections to placements (the best decision margin if an id is seen twice).
  std::vector<const TagPlacement*> placements;
  std::vector<const TagDetection*> matched;
  for (const TagPlacement& tag : model_.tags) {
    const TagDetection* best = nullptr;
    for (const TagDetection& d : detections) {
      if (d.id == tag.id && d.family == tag.family &&
          (best == nullptr || d.decision_margin > best->decision_margin)) {
        best = &d;
      }
    }
    if (best != nullptr) {
      placements.push_back(&tag);
      matched.push_back(best);
    }
  }
  if (matched.empty()) {
    out.status = Status::kNotSeen;
    std::ostringstream why;
    if (detections.empty()) {
      why << "no tag detected";
    } else {
      why << detections.size() << " tag(s) detected, none of object '" << model_.name << "' (ids";
      for (const TagDetection& d : detections) why << " " << d.family << ":" << d.id;
      why << ")";
    }
    out.message = why.str();
    return out;
  }

  const bool have_previous =
      previous_.has_value() && std::abs(static_cast<double>(utime - previous_->utime)) <=
                                   options_.consistency_window_s * 1e6;

  // Hypotheses: each tag's candidate poses, expressed as the object's pose.
  struct Hypothesis {
    Eigen::Isometry3d camera_from_object;
    double rms;
    double angle_to_previous;
  };
  std::vector<Hypothesis> hypotheses;
  for (size_t i = 0; i < matched.size(); ++i) {
    for (const TagPoseCandidate& c : estimateTagPoses(*matched[i], placements[i]->size, camera)) {
      Hypothesis h;
      h.camera_from_object = c.camera_from_tag * placements[i]->object_from_tag.inverse();
      h.rms = reprojectionRms(h.camera_from_object, placements, matched, camera);
      h.angle_to_previous = 0;
      if (have_previous) {
        const Eigen::Quaterniond q((camera.world_from_camera * h.camera_from_object).linear());
        h.angle_to_previous = rotationAngle(q, previous_->world_orientation);
      }
      if (std::isfinite(h.rms)) hypotheses.push_back(h);
    }
  }
  if (hypotheses.empty()) {
    out.status = Status::kPoorQuality;
    out.message = "no tag pose solution in front of the camera";
    return out;
  }
  std::sort(hypotheses.begin(), hypotheses.end(),
            [](const Hypothesis& a, const Hypothesis& b) { return a.rms < b.rms; });
  const double tie_rms =
      hypotheses[0].rms * options_.ambiguity_factor + options_.ambiguity_margin_px;
  const Hypothesis* chosen = &hypotheses[0];
  for (const Hypothesis& h : hypotheses) {
    if (h.rms > tie_rms) break;
    // A tie with a clearly different orientation (> 5 deg) is the planar ambiguity.
    if (rotationAngle(Eigen::Quaterniond(h.camera_from_object.linear()),
                      Eigen::Quaterniond(hypotheses[0].camera_from_object.linear())) >
        5.0 * M_PI / 180.0) {
      out.ambiguous = true;
    }
    if (have_previous && h.angle_to_previous < chosen->angle_to_previous) chosen = &h;
  }
  Eigen::Isometry3d camera_from_object = chosen->camera_from_object;

  // Tags seen at a grazing angle have foreshortened, biased corners: leave them out of the
  // fusion when a better-viewed tag is present.
  {
    std::vector<double> angles;
    double min_angle = M_PI;
    for (const TagPlacement* p : placements) {
      const Eigen::Isometry3d camera_from_tag = camera_from_object * p->object_from_tag;
      const Eigen::Vector3d to_tag = camera_from_tag.translation().normalized();
      // The tag's z points into the face: a tag faces the camera when z is along the ray.
      const double angle =
          std::acos(std::clamp(to_tag.dot(camera_from_tag.linear().col(2)), -1.0, 1.0));
      angles.push_back(angle);
      min_angle = std::min(min_angle, angle);
    }
    const double limit = options_.max_view_angle_deg * M_PI / 180.0;
    std::vector<const TagPlacement*> kept_placements;
    std::vector<const TagDetection*> kept;
    for (size_t i = 0; i < placements.size(); ++i) {
      if (angles[i] <= limit || angles[i] == min_angle) {
        kept_placements.push_back(placements[i]);
        kept.push_back(matched[i]);
      } else {
        ++out.grazing_tags_dropped;
      }
    }
    placements.swap(kept_placements);
    matched.swap(kept);
  }
  const double chosen_rms = reprojectionRms(camera_from_object, placements, matched, camera);

  if (options_.refine) {
    std::vector<cv::Point3d> object_points;
    std::vector<cv::Point2d> image_points;
    for (size_t i = 0; i < matched.size(); ++i) {
      const auto corners = tagCorners(placements[i]->size);
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d p = placements[i]->object_from_tag * corners[k];
        object_points.emplace_back(p.x(), p.y(), p.z());
        image_points.emplace_back(matched[i]->corners[k].x(), matched[i]->corners[k].y());
      }
    }
    const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    cv::Mat rmat, rvec, tvec;
    cv::eigen2cv(Eigen::Matrix3d(camera_from_object.linear()), rmat);
    cv::Rodrigues(rmat, rvec);
    cv::eigen2cv(Eigen::Vector3d(camera_from_object.translation()), tvec);
    const bool ok = cv::solvePnP(object_points, image_points, k, cv::noArray(), rvec, tvec, true,
                                 cv::SOLVEPNP_ITERATIVE);
    if (ok) {
      cv::Rodrigues(rvec, rmat);
      Eigen::Matrix3d r;
      Eigen::Vector3d t;
      cv::cv2eigen(rmat, r);
      cv::cv2eigen(tvec, t);
      Eigen::Isometry3d refined = Eigen::Isometry3d::Identity();
      refined.linear() = r;
      refined.translation() = t;
      const double rms = reprojectionRms(refined, placements, matched, camera);
      if (rms <= chosen_rms) camera_from_object = refined;
    }
  }

  out.camera_from_object = camera_from_object;
  out.world_from_object = camera.world_from_camera * camera_from_object;
  out.num_tags = static_cast<int>(matched.size());
  for (const TagDetection* d : matched) out.tag_ids.push_back(d->id);
  out.reprojection_error_px = reprojectionRms(camera_from_object, placements, matched, camera);
  const double fit =
      std::clamp(1.0 - out.reprojection_error_px / options_.max_reprojection_error_px, 0.0, 1.0);
  // A single tag with an unresolved near-tie may be the mirror solution.
  out.quality = fit * ((out.ambiguous && out.num_tags == 1 && !have_previous) ? 0.5 : 1.0);
  std::ostringstream summary;
  summary << out.num_tags << " tag(s), rms " << out.reprojection_error_px << " px";
  if (out.reprojection_error_px > options_.max_reprojection_error_px) {
    out.status = Status::kPoorQuality;
    out.quality = 0;
    summary << " > " << options_.max_reprojection_error_px << " px";
    out.message = "reprojection error too large: " + summary.str();
    return out;
  }
  out.status = Status::kOk;
  out.message = summary.str();
  previous_ = Previous{Eigen::Quaterniond(out.world_from_object.linear()), utime};
  return out;
}

}  // namespace jolt::vision
