// jolt::vision against the simulator's truth on rendered images: the box texture's face layout,
// static poses at 0.5-1.5 m, a moving box, the two-solution ambiguity, bad inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/vision/pipeline.h"
#include "jolt/vision/tag_pose.h"
#include "jolt/vision/vision_config.h"
#include "render_util.h"

namespace jolt::vision {
namespace {

constexpr double kDeg = M_PI / 180.0;

VisionConfig boxConfig() {
  return parseVisionConfig(
      config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/vision_box.yaml"));
}

// One renderer for the whole suite (creating an OSMesa context and loading the scene is slow).
// Destroyed at exit, in this (the creating) thread: a renderer left alive keeps its OSMesa
// context's state, which LeakSanitizer reports (141 KB in 285 objects, issue 22 defect 7).
test::SceneRenderer& scene() {
  static test::SceneRenderer renderer(1280, 720);
  return renderer;
}

const char* axisName(const Eigen::Vector3d& v) {
  static const char* kNames[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  int best = 0;
  double best_dot = -2;
  for (int i = 0; i < 6; ++i) {
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    axis[i / 2] = (i % 2 == 0) ? 1 : -1;
    if (axis.dot(v) > best_dot) {
      best_dot = axis.dot(v);
      best = i;
    }
  }
  return kNames[best];
}

struct ErrorPair {
  double position_mm, orientation_deg;
};

ErrorPair poseError(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth) {
  return {
      (estimate.translation() - truth.translation()).norm() * 1e3,
      Eigen::Quaterniond(estimate.linear()).angularDistance(Eigen::Quaterniond(truth.linear())) /
          kDeg};
}

// Rotation taking the box face `face` (outward normal) to world +x (towards cam_front), then a
// yaw so that the view is oblique (no fronto-parallel ambiguity).
Eigen::Matrix3d faceTowardsFrontCamera(const std::string& face, double yaw_deg) {
  Eigen::Matrix3d r;
  if (face == "+x") r = Eigen::Matrix3d::Identity();
  if (face == "-x") r = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (face == "+y") r = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (face == "-y") r = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (face == "+z") r = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  if (face == "-z") r = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix() * r;
}

// The tag on each face as MuJoCo textures it: which id decodes, and the tag frame's axes in the
// box frame (from estimate_tag_pose and the true box pose). Checks the config's layout.
TEST(FaceLayout, MatchesTheRenderedTexture) {
  const VisionConfig config = boxConfig();
  const ObjectModel& box = config.pipeline.objects.at(0);
  TagDetector detector(config.pipeline.detector);
  test::SceneRenderer& s = scene();
  std::printf("face | id decoded | tag z (into face) | tag x | config x_axis\n");
  const char* faces[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  for (int f = 0; f < 6; ++f) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = faceTowardsFrontCamera(faces[f], 25.0);
    pose.translation() = Eigen::Vector3d(0.75, -0.1, 0.15);
    s.placeBox(pose);
    const sim::CameraImage image = s.render("cam_front", 640, 480);
    const PinholeCamera camera = test::toCamera(image);
    std::vector<uint8_t> gray(640 * 480);
    for (size_t i = 0; i < gray.size(); ++i) {
      gray[i] = static_cast<uint8_t>(
          (77 * image.rgb[3 * i] + 150 * image.rgb[3 * i + 1] + 29 * image.rgb[3 * i + 2]) >> 8);
    }
    const DetectionResult found = detector.detect(gray.data(), 640, 480, 640);
    // The tag of this face: the detection nearest the projected face centre.
    const Eigen::Isometry3d camera_from_box = camera.world_from_camera.inverse() * s.trueBox();
    Eigen::Vector3d face_centre = Eigen::Vector3d::Zero();
    face_centre[f / 2] = (f % 2 == 0) ? 0.06 : -0.06;
    const Eigen::Vector3d c = camera_from_box * face_centre;
    const Eigen::Vector2d uv(camera.fx * c.x() / c.z() + camera.cx,
                             camera.fy * c.y() / c.z() + camera.cy);
    const TagDetection* tag = nullptr;
    for (const TagDetection& d : found.tags) {
      if ((d.center - uv).norm() < 20 && (!tag || d.decision_margin > tag->decision_margin)) {
        tag = &d;
      }
    }
    ASSERT_NE(tag, nullptr) << "no tag decoded on face " << faces[f] << " (" << found.tags.size()
                            << " elsewhere): mirrored texture?";
    const auto candidates = estimateTagPoses(*tag, 0.09375, camera);
    ASSERT_FALSE(candidates.empty());
    const Eigen::Isometry3d box_from_tag =
        camera_from_box.inverse() * candidates[0].camera_from_tag;
    const Eigen::Vector3d z = box_from_tag.linear().col(2), x = box_from_tag.linear().col(0);
    const TagPlacement* placement = nullptr;
    for (const TagPlacement& p : box.tags) {
      if (p.id == tag->id) placement = &p;
    }
    std::printf("  %s | %d | %s (%.3f) | %s (%.3f) | %s\n", faces[f], tag->id, axisName(z),
                z.cwiseAbs().maxCoeff(), axisName(x), x.cwiseAbs().maxCoeff(),
                placement ? axisName(placement->object_from_tag.linear().col(0)) : "none");
    EXPECT_EQ(tag->id, f) << "face " << faces[f];
    EXPECT_STREQ(axisName(-z), faces[f]) << "tag z must point into face " << faces[f];
    ASSERT_NE(placement, nullptr);
    const double angle = Eigen::Quaterniond(placement->object_from_tag.linear())
                             .angularDistance(Eigen::Quaterniond(box_from_tag.linear()));
    EXPECT_LT(angle, 3 * kDeg) << "face " << faces[f] << ": measured x " << axisName(x);
    EXPECT_LT((placement->object_from_tag.translation() - box_from_tag.translation()).norm(),
              0.005);
  }
}

// Writes the image as PPM when $JOLT_VISION_SAVE_DIR is set (to look at the test cases).
void maybeSave(const sim::CameraImage& image, const std::string& name) {
  const char* dir = std::getenv("JOLT_VISION_SAVE_DIR");
  if (!dir) return;
  std::ofstream out(std::string(dir) + "/" + name + ".ppm", std::ios::binary);
  out << "P6\n" << image.width << " " << image.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(image.rgb.data()),
            static_cast<std::streamsize>(image.rgb.size()));
}

struct StaticCase {
  const char* camera;
  int width, height;
  double distance;          // along the ray through pixel (u, v) [m]
  double u, v;              // pixel offset from the principal point, fraction of width/height
  double roll, pitch, yaw;  // box orientation [deg]
};

// Box placed at `distance` from the camera along the ray through (u, v).
Eigen::Isometry3d placeAlongRay(test::SceneRenderer& s, const StaticCase& c) {
  const Eigen::Isometry3d world_from_camera = s.cameraPose(c.camera);
  const Eigen::Vector3d ray =
      Eigen::Vector3d(c.u * c.width / (c.height / 2 / std::tan(22.5 * kDeg)),
                      c.v * c.height / (c.height / 2 / std::tan(22.5 * kDeg)), 1.0)
          .normalized();
  return test::poseFrom(world_from_camera * (c.distance * ray), c.roll, c.pitch, c.yaw);
}

TEST(StaticBox, PoseErrorAgainstTruth) {
  const VisionConfig config = boxConfig();
  test::SceneRenderer& s = scene();
  const StaticCase cases[] = {
      {"cam_front", 640, 480, 0.50, 0.00, 0.00, 0, 0, 30},
      {"cam_front", 640, 480, 0.60, -0.15, 0.05, 10, 0, -35},
      {"cam_front", 640, 480, 0.75, 0.10, -0.10, 0, 15, 45},
      {"cam_front", 640, 480, 0.90, -0.20, 0.00, -10, 0, 20},
      {"cam_front", 640, 480, 1.00, 0.00, 0.00, 0, 0, 0},
      {"cam_front", 640, 480, 1.00, 0.15, -0.05, 0, 0, -50},
      {"cam_top", 640, 480, 0.60, 0.10, 0.10, 20, 10, 30},
      // Offset so that the (visual-only, translucent) obstacle sphere does not cover the tag.
      {"cam_top", 640, 480, 0.90, 0.12, 0.12, 0, 25, -60},
      {"cam_front", 640, 480, 1.25, -0.30, -0.25, 0, 0, 35},
      {"cam_front", 640, 480, 1.50, -0.35, -0.30, 0, 10, -30},
      {"cam_front", 1280, 720, 1.50, -0.35, -0.30, 0, 10, -30},
      {"cam_top", 1280, 720, 1.20, 0.05, -0.10, 15, 0, 10},
  };
  std::printf(
      "case | camera    | image     | dist [m] | tags | rms [px] | pos err [mm] | ori err [deg] "
      "| ms\n");
  int index = 0;
  for (const StaticCase& c : cases) {
    VisionPipeline pipeline(config.pipeline);
    const Eigen::Isometry3d pose = placeAlongRay(s, c);
    s.placeBox(pose);
    const sim::CameraImage image = s.render(c.camera, c.width, c.height, 1000 * index);
    maybeSave(image, "static_" + std::to_string(index));
    const Eigen::Isometry3d truth = s.trueBox();
    const PinholeCamera camera = test::toCamera(image);
    const double distance = (truth.translation() - camera.world_from_camera.translation()).norm();
    const FrameResult result = pipeline.process(test::toView(image), camera, image.utime);
    ASSERT_EQ(result.objects.size(), 1u);
    const ObjectEstimate& e = result.objects[0];
    const ErrorPair err = poseError(e.world_from_object, truth);
    std::printf("%4d | %-9s | %4dx%-4d | %8.2f | %4d | %8.3f | %12.2f | %13.3f | %.1f\n", index,
                c.camera, c.width, c.height, distance, e.num_tags, e.reprojection_error_px,
                err.position_mm, err.orientation_deg,
                result.convert_ms + result.detect_ms + result.estimate_ms);
    {
      // The error in the camera frame: z is depth.
      const Eigen::Vector3d d = camera.world_from_camera.linear().transpose() *
                                (e.world_from_object.translation() - truth.translation());
      std::printf("     error in camera frame x %.2f y %.2f z %.2f mm\n", d.x() * 1e3, d.y() * 1e3,
                  d.z() * 1e3);
    }
    ASSERT_EQ(e.status, Status::kOk) << "case " << index << ": " << e.message;
    EXPECT_GE(e.num_tags, 1);
    // The targets (3 mm, 1 deg at 640x480 within 1 m) hold for every case, up to 1.5 m
    // and at 1280x720 (beyond 1 m the bound was 8 mm / 2 deg while white clipped on the box:
    // docs/vision.md "Accuracy").
    EXPECT_LT(err.position_mm, 3.0) << "case " << index << " at " << distance << " m";
    EXPECT_LT(err.orientation_deg, 1.0) << "case " << index << " at " << distance << " m";
    ++index;
  }
}

// The box slides and turns on the table in front of cam_front (kinematic trajectory, 30 Hz):
// error over time, with the estimator's history in use.
TEST(MovingBox, ErrorOverTime) {
  const VisionConfig config = boxConfig();
  test::SceneRenderer& s = scene();
  VisionPipeline pipeline(config.pipeline);
  std::printf("frame | t [s] | tags | pos err [mm] | ori err [deg]\n");
  double worst_position = 0, worst_orientation = 0;
  for (int k = 0; k < 12; ++k) {
    const double t = k / 30.0;
    s.placeBox(test::poseFrom({0.62 - 0.3 * t, -0.15 + 0.2 * t, 0.06}, 0, 0, 10 + 90 * t));
    const sim::CameraImage image = s.render("cam_front", 640, 480, static_cast<int64_t>(t * 1e6));
    const FrameResult result =
        pipeline.process(test::toView(image), test::toCamera(image), image.utime);
    const ObjectEstimate& e = result.objects.at(0);
    ASSERT_EQ(e.status, Status::kOk) << "frame " << k << ": " << e.message;
    const ErrorPair err = poseError(e.world_from_object, s.trueBox());
    std::printf("%5d | %5.3f | %4d | %12.2f | %13.3f\n", k, t, e.num_tags, err.position_mm,
                err.orientation_deg);
    worst_position = std::max(worst_position, err.position_mm);
    worst_orientation = std::max(worst_orientation, err.orientation_deg);
  }
  EXPECT_LT(worst_position, 3.0);
  EXPECT_LT(worst_orientation, 1.0);
}

// Real physics: the box dropped tilted from 0.25 m falls, hits the table and tumbles to rest
// (arm braked). Each 33 ms frame is compared with SIM_TRUTH's box pose at the image time.
TEST(MovingBox, FallingBoxAgainstSimTruth) {
  const VisionConfig config = boxConfig();
  test::SceneRenderer& s = scene();
  sim::Simulator& sim = s.simulator();
  sim.reset();
  sim.setObjectPose("box", {0.62, -0.12, 0.25}, {0.9, 0.3, 0.25, 0.2});
  VisionPipeline pipeline(config.pipeline);
  sim::DriveDecision brake;
  brake.state = sim::DriveState::kBraking;
  brake.tau_requested.assign(sim.numJoints(), 0.0);
  brake.tau_applied.assign(sim.numJoints(), 0.0);
  std::printf("frame | t [ms] | box speed [m/s] | tags | pos err [mm] | ori err [deg]\n");
  double worst_position = 0, worst_orientation = 0;
  int ok = 0;
  for (int k = 0; k < 15; ++k) {
    for (int i = 0; i < 33; ++i) sim.step(brake);
    s.syncFromSimulator();
    const sim::CameraImage image = s.render("cam_front", 640, 480, sim.utime());
    const FrameResult result =
        pipeline.process(test::toView(image), test::toCamera(image), image.utime);
    const ObjectEstimate& e = result.objects.at(0);
    const sim::ObjectState* truth = nullptr;
    for (const sim::ObjectState& o : sim.truth().objects) {
      if (o.name == "box") truth = &o;
    }
    ASSERT_NE(truth, nullptr);
    const Eigen::Isometry3d true_pose = makePose(truth->position.data(), truth->orientation.data());
    const double speed = Eigen::Vector3d(truth->linear_velocity[0], truth->linear_velocity[1],
                                         truth->linear_velocity[2])
                             .norm();
    if (e.status != Status::kOk) {
      std::printf("%5d | %6.0f | %15.3f | %s: %s\n", k, sim.utime() / 1e3, speed,
                  statusName(e.status), e.message.c_str());
      continue;
    }
    ++ok;
    const ErrorPair err = poseError(e.world_from_object, true_pose);
    std::printf("%5d | %6.0f | %15.3f | %4d | %12.2f | %13.3f\n", k, sim.utime() / 1e3, speed,
                e.num_tags, err.position_mm, err.orientation_deg);
    worst_position = std::max(worst_position, err.position_mm);
    worst_orientation = std::max(worst_orientation, err.orientation_deg);
  }
  EXPECT_GE(ok, 12) << "poses in 15 frames";
  // No motion blur in the renderer. While the box rests tilted on the table two tags at
  // 45-60 deg are fused: <= 1.2 mm (4.7 mm while white clipped: docs/vision.md "Accuracy").
  EXPECT_LT(worst_position, 2.0);
  EXPECT_LT(worst_orientation, 1.0);
  sim.reset();
}

// cam_top straight above the box: only the +z tag, fronto-parallel (the two pose solutions are
// nearly tied). Over a sequence the estimate must not flip between them.
TEST(Ambiguity, FrontoParallelSingleTagStaysConsistent) {
  const VisionConfig config = boxConfig();
  test::SceneRenderer& s = scene();
  VisionPipeline pipeline(config.pipeline);
  double worst = 0;
  int ambiguous = 0;
  for (int k = 0; k < 8; ++k) {
    s.placeBox(test::poseFrom({0.65, -0.1, 0.06}, 0.3 * (k % 3), 0.2 * (k % 2), 5.0 * k));
    const sim::CameraImage image = s.render("cam_top", 640, 480, 33000 * k);
    const FrameResult result =
        pipeline.process(test::toView(image), test::toCamera(image), image.utime);
    const ObjectEstimate& e = result.objects.at(0);
    ASSERT_EQ(e.status, Status::kOk) << e.message;
    EXPECT_EQ(e.num_tags, 1);
    ambiguous += e.ambiguous ? 1 : 0;
    worst = std::max(worst, poseError(e.world_from_object, s.trueBox()).orientation_deg);
  }
  std::printf("fronto-parallel: worst orientation error %.3f deg, %d/8 frames ambiguous\n", worst,
              ambiguous);
  // One 47 px tag seen face-on from 1.24 m: orientation is weakly observable (no flip: a flip
  // to the mirror solution shows as an error of twice the tilt).
  EXPECT_LT(worst, 3.0);
}

// --- bad inputs -------------------------------------------------------------------------------

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    test::SceneRenderer& s = scene();
    s.placeBox(test::poseFrom({0.6, -0.1, 0.06}, 0, 0, 30));
    image_ = s.render("cam_front", 640, 480, 5);
    camera_ = test::toCamera(image_);
  }
  ObjectEstimate run(const ImageView& view, const PinholeCamera& camera) {
    VisionPipeline pipeline(boxConfig().pipeline);
    FrameResult result = pipeline.process(view, camera, 5);
    EXPECT_EQ(result.objects.size(), 1u);
    std::printf("  -> %s: %s\n", statusName(result.objects.at(0).status),
                result.objects.at(0).message.c_str());
    return result.objects.at(0);
  }
  sim::CameraImage image_;
  PinholeCamera camera_;
};

TEST_F(BadInput, WrongSizeOrFormatIsBadImage) {
  const ImageView good = test::toView(image_);
  std::vector<ImageView> bad(6, good);
  bad[0].width = 0;
  bad[1].row_stride = 100;
  bad[2].size = good.size - 1;
  bad[3].format = static_cast<PixelFormat>(7);
  bad[4].data = nullptr;
  bad[5].height = 481;
  for (const ImageView& view : bad) {
    const ObjectEstimate e = run(view, camera_);
    EXPECT_EQ(e.status, Status::kBadImage);
    EXPECT_FALSE(e.message.empty());
  }
  PinholeCamera no_focal = camera_;
  no_focal.fx = 0;
  EXPECT_EQ(run(good, no_focal).status, Status::kBadImage);
  EXPECT_EQ(run(good, camera_).status, Status::kOk);
}

TEST_F(BadInput, GrayImageWorksAndBlankImageIsNotSeen) {
  std::vector<uint8_t> gray(640 * 480);
  for (size_t i = 0; i < gray.size(); ++i) gray[i] = image_.rgb[3 * i + 1];
  ImageView view{640, 480, 640, PixelFormat::kGray8, gray.data(), gray.size()};
  EXPECT_EQ(run(view, camera_).status, Status::kOk);
  std::fill(gray.begin(), gray.end(), 200);
  const ObjectEstimate e = run(view, camera_);
  EXPECT_EQ(e.status, Status::kNotSeen);
  EXPECT_NE(e.message.find("no tag"), std::string::npos) << e.message;
}

TEST_F(BadInput, BoxOutOfViewIsNotSeen) {
  test::SceneRenderer& s = scene();
  s.placeBox(test::poseFrom({0.6, 3.0, 0.06}, 0, 0, 0));
  const sim::CameraImage image = s.render("cam_front", 640, 480, 5);
  EXPECT_EQ(run(test::toView(image), test::toCamera(image)).status, Status::kNotSeen);
}

TEST_F(BadInput, OtherObjectsTagsAreNamed) {
  ObjectModel other{"other", {placeOnFace("tag36h11", 17, 0.05, "+z", "+x", 0.02)}};
  ObjectEstimator estimator(other, EstimatorOptions{});
  TagDetector detector(boxConfig().pipeline.detector);
  std::vector<uint8_t> gray(640 * 480);
  for (size_t i = 0; i < gray.size(); ++i) gray[i] = image_.rgb[3 * i + 1];
  const ObjectEstimate e =
      estimator.estimate(detector.detect(gray.data(), 640, 480, 640).tags, camera_, 5);
  EXPECT_EQ(e.status, Status::kNotSeen);
  EXPECT_NE(e.message.find("none of object 'other'"), std::string::npos) << e.message;
}

TEST_F(BadInput, PartialOcclusionAndMotionBlurDoNotCrash) {
  // Occlusion: a dark bar over the left half of the largest tag (others stay visible).
  sim::CameraImage occluded = image_;
  VisionPipeline reference(boxConfig().pipeline);
  const FrameResult clean = reference.process(test::toView(image_), camera_, 5);
  ASSERT_FALSE(clean.detections.empty());
  const TagDetection* largest = &clean.detections[0];
  auto area = [](const TagDetection& d) {
    return std::abs((d.corners[2] - d.corners[0]).x() * (d.corners[3] - d.corners[1]).y() -
                    (d.corners[2] - d.corners[0]).y() * (d.corners[3] - d.corners[1]).x());
  };
  for (const TagDetection& d : clean.detections) {
    if (area(d) > area(*largest)) largest = &d;
  }
  int x_min = 640, x_max = 0, y_min = 480, y_max = 0;
  for (const auto& c : largest->corners) {
    x_min = std::min(x_min, static_cast<int>(c.x()));
    x_max = std::max(x_max, static_cast<int>(c.x()));
    y_min = std::min(y_min, static_cast<int>(c.y()));
    y_max = std::max(y_max, static_cast<int>(c.y()));
  }
  for (int y = y_min; y <= y_max; ++y) {
    for (int x = x_min; x < (x_min + x_max) / 2; ++x) {
      for (int ch = 0; ch < 3; ++ch) occluded.rgb[3 * (y * 640 + x) + ch] = 40;
    }
  }
  std::printf("  occluding half of tag %d (%zu tags visible before):", largest->id,
              clean.detections.size());
  const ObjectEstimate o = run(test::toView(occluded), camera_);
  EXPECT_TRUE(o.status == Status::kOk || o.status == Status::kNotSeen);
  if (o.status == Status::kOk) {
    const ErrorPair err = poseError(o.world_from_object, scene().trueBox());
    std::printf("  occluded: %d tag(s), %.2f mm, %.3f deg\n", o.num_tags, err.position_mm,
                err.orientation_deg);
    EXPECT_LT(err.position_mm, 10.0);
  }
  // Motion blur: horizontal box filters of growing length.
  for (int length : {5, 11, 21}) {
    sim::CameraImage blurred = image_;
    for (int y = 0; y < 480; ++y) {
      for (int x = 0; x < 640; ++x) {
        for (int ch = 0; ch < 3; ++ch) {
          int sum = 0, n = 0;
          for (int dx = -length / 2; dx <= length / 2; ++dx) {
            const int xx = std::clamp(x + dx, 0, 639);
            sum += image_.rgb[3 * (y * 640 + xx) + ch];
            ++n;
          }
          blurred.rgb[3 * (y * 640 + x) + ch] = static_cast<uint8_t>(sum / n);
        }
      }
    }
    std::printf("  blur %d px:", length);
    const ObjectEstimate b = run(test::toView(blurred), camera_);
    EXPECT_NE(b.status, Status::kBadImage);
    if (b.status == Status::kOk) {
      std::printf("  blurred %d px: %.2f mm\n", length,
                  poseError(b.world_from_object, scene().trueBox()).position_mm);
    }
  }
}

TEST(Config, ErrorsNameTheKey) {
  const std::string base =
      "vision:\n  cameras: [cam_front]\n  objects:\n    - name: box\n      size: 0.09\n"
      "      tags:\n";
  EXPECT_THROW(parseVisionConfig(config::loadString(base + "        - {id: 0, face: \"+x\", "
                                                           "x_axis: \"+x\"}\n")),
               config::ConfigError);
  EXPECT_THROW(parseVisionConfig(config::loadString(base + "        - {id: 0, face: \"+q\", "
                                                           "x_axis: \"+y\"}\n")),
               config::ConfigError);
  try {
    parseVisionConfig(config::loadString(
        "vision:\n  cameras: [c]\n  detector: {families: [tag99]}\n  objects: []\n"));
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tag99"), std::string::npos) << e.what();
  }
  const auto error_of = [](const std::string& text) -> std::string {
    try {
      parseVisionConfig(config::loadString(text, "v.yaml"));
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const std::string bad_face = error_of(base + "        - {id: 0, face: \"+x\", x_axis: \"+y\"}\n" +
                                        "        - {id: 1, face: \"+q\", x_axis: \"+y\"}\n");
  EXPECT_NE(bad_face.find("v.yaml: vision.objects[0].tags[1].face"), std::string::npos) << bad_face;
  EXPECT_NE(bad_face.find("+q"), std::string::npos) << bad_face;
  const std::string twice = error_of(base + "        - {id: 2, face: \"+x\", x_axis: \"+y\"}\n" +
                                     "        - {id: 2, face: \"-x\", x_axis: \"+y\"}\n");
  EXPECT_NE(twice.find("tags[1]"), std::string::npos) << twice;
  EXPECT_NE(twice.find("listed twice"), std::string::npos) << twice;
  const std::string typo = error_of(base + "        - {id: 0, face: \"+x\", x_axis: \"+y\"}\n" +
                                    "  detector: {decimat: 2}\n");
  EXPECT_NE(typo.find("vision.detector"), std::string::npos) << typo;
  EXPECT_NE(typo.find("decimate"), std::string::npos) << "allowed keys listed: " << typo;
  const VisionConfig ok = parseVisionConfig(
      config::loadString(base + "        - {id: 3, face: \"-y\", x_axis: \"+z\"}\n" +
                         "        - {id: 4, face: \"+y\", x_axis: \"+z\", size: 0.05}\n"));
  EXPECT_EQ(ok.pipeline.objects.at(0).tags.at(0).id, 3);
  EXPECT_DOUBLE_EQ(ok.pipeline.objects.at(0).tags.at(0).size, 0.09) << "the object's size";
  EXPECT_DOUBLE_EQ(ok.pipeline.objects.at(0).tags.at(1).size, 0.05) << "the tag's own size";
  EXPECT_EQ(ok.pipeline.objects.at(0).tags.at(1).family, "tag36h11");
}

}  // namespace
}  // namespace jolt::vision
