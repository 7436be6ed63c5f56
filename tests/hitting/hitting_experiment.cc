#include "hitting_experiment.h"

#include <mujoco/mujoco.h>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <optional>
#include <random>
#include <stdexcept>
#include <string>

#include "jolt/config/archive.h"
#include "jolt/config/yaml_archive.h"
#include "jolt/control/hitting.h"
#include "jolt/control/kinds/directional_inertia_task.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/hitting_ds_task.h"
#include "jolt/control/kinds/inertia_stein_task.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/scene/scene_config.h"
#include "jolt/sim/scene_mjcf.h"
#include "jolt/sim/simulator.h"
#include "jolt/test_assets/panda.h"
#include "jolt/test_assets/sim_truth.h"
#include "jolt/vision/pipeline.h"
#include "sim_node.h"
#include "vision_node.h"

namespace jolt::hitting_experiment {

// box_pose_source: vision. The config's first `sim.cameras` entry (size, render settings) and
// its `vision:` section, as jolt-sim and jolt-vision read them.
struct VisionSetup {
  sim_node::CameraConfig camera;
  vision::PipelineOptions pipeline;
};

namespace {

using control::hitting::HittingLine;
using test_assets::panda;

constexpr double kImpactSpeed = 0.05;  // [m/s] box speed that marks the impact (SIM_TRUTH)
constexpr double kSettleTime = 0.1;    // [s] below settle_speed to count as stopped
constexpr double kDsWeight = 100.0;    // the hitting task: the priority of seed 000 §6
constexpr double kOrientationWeight = 100.0;
constexpr double kBrakeWeight = 100.0;
constexpr double kPadHoldWeight = 100.0;  // the posture phase: the pad holds its start pose
constexpr int kRollRow = 5;               // the pad_hold row of the rotation about h (task z)
constexpr int kIkIterations = 300;
constexpr double kIkTolerance = 1e-6;  // [m, rad]
constexpr double kIkDamping = 1e-3;
constexpr double kMaxIkStep = 0.2;   // [rad]
constexpr double kIkCentring = 0.1;  // null-space gain towards mid-range per iteration
constexpr double kDegrees = M_PI / 180.0;
constexpr const char* kWorldBody = "world";  // MuJoCo's world body: the table top's geom
constexpr const char* kBox = "box";          // the scene's box: SIM_TRUTH and vision name it
constexpr int64_t kUsPerSecond = 1000000;
// Draws of the placement error: seed * kSeedStride + goal index seeds the generator.
constexpr uint64_t kSeedStride = 1000003;
constexpr double kUnitScale = 0x1.0p-53;  // 53 random bits -> [0, 1)

// The experiment's `hitting:` section.
struct Section {
  Eigen::Vector3d box_centre = Eigen::Vector3d(0.65, 0.0, 0.06);
  double box_half_size = 0.06, approach_distance = 0.2, lateral_offset = 0.02;
  Eigen::Vector2d goal_distances = Eigen::Vector2d(0.2, 0.8);
  Eigen::Vector2d goal_angles_deg = Eigen::Vector2d(-30.0, 30.0);
  double settle_speed = 0.002, max_slide_time = 8.0, max_approach_time = 3.0;
  int sweep_distances = 5, sweep_angles = 4;  // the sweep's goal grid (20 goals)
  double posture_time = 0.0;                  // [s] the posture phase before the approach
  bool free_roll = false;  // the pad's roll about h is free (posture phase and approach)
  // The inertia option's weight (maximise, track, stein) against the DS's kDsWeight.
  Eigen::Vector3d null_space_weights = Eigen::Vector3d::Ones();
  // Where the controller gets the box pose: SIM_TRUTH every cycle, or jolt-vision's pipeline
  // once before the approach (and once after, for the result).
  std::string box_pose_source = "truth";
  // The box stands off box_centre by up to this (uniform, per goal index) [m] in x, y ...
  Eigen::Vector2d placement_error = Eigen::Vector2d::Zero();
  double placement_yaw_error_deg = 0.0;  // ... and turned by up to this off the goal direction
  int placement_seed = 1;
  void Serialize(config::Archive* a) {
    a->Visit("box_pose_source", &box_pose_source, config::OneOf({"truth", "vision"}));
    a->Visit("placement_error", &placement_error, config::Range(0.0, 0.1));
    a->Visit("placement_yaw_error_deg", &placement_yaw_error_deg, config::Range(0.0, 45.0));
    a->Visit("placement_seed", &placement_seed, config::Range(0, 1 << 30));
    a->Visit("posture_time", &posture_time, config::Range(0.0, 60.0));
    a->Visit("free_roll", &free_roll);
    a->Visit("null_space_weights", &null_space_weights, config::Range(0.0, 1e3));
    a->Visit("sweep_distances", &sweep_distances, config::Range(1, 100));
    a->Visit("sweep_angles", &sweep_angles, config::Range(1, 100));
    a->Visit("box_centre", &box_centre, config::Required());
    a->Visit("box_half_size", &box_half_size, config::Range(0.01, 0.5));
    a->Visit("approach_distance", &approach_distance, config::Range(0.01, 1.0));
    a->Visit("lateral_offset", &lateral_offset, config::Range(-0.2, 0.2));
    a->Visit("goal_distances", &goal_distances, config::Range(0.0, 3.0));
    a->Visit("goal_angles_deg", &goal_angles_deg, config::Range(-90.0, 90.0));
    a->Visit("settle_speed", &settle_speed, config::Range(0.0, 1.0));
    a->Visit("max_slide_time", &max_slide_time, config::Range(0.1, 60.0));
    a->Visit("max_approach_time", &max_approach_time, config::Range(0.1, 60.0));
  }
};

// The pad orientation for a horizontal hitting direction h: z (pad normal) = h, x = world -z
// or +z (`down`; the hand's finger axis horizontal, clear of the table).
Eigen::Matrix3d padOrientation(const Eigen::Vector3d& h, bool down) {
  Eigen::Matrix3d r;
  r.col(2) = h;
  r.col(0) = (down ? -1.0 : 1.0) * Eigen::Vector3d::UnitZ();
  r.col(1) = r.col(2).cross(r.col(0));
  return r;
}

// Damped least-squares inverse kinematics of panda_contact from `q`, with a null-space pull
// towards the middle of the joint ranges (the start posture keeps away from the limits).
bool inverseKinematics(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation,
                       Eigen::VectorXd& q) {
  const model::Model& m = panda();
  const int frame = m.frameId("panda_contact");
  model::Data data(m);
  model::Matrix6Xd jacobian(6, m.nv());
  const Eigen::VectorXd lo = m.lowerPositionLimits(), hi = m.upperPositionLimits();
  const Eigen::VectorXd middle = 0.5 * (lo + hi);
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(m.nv(), m.nv());
  for (int it = 0; it < kIkIterations; ++it) {
    model::forwardKinematics(m, data, q);
    const Eigen::Isometry3d pose = model::framePose(m, data, frame);
    model::Vector6d error;
    error.head<3>() = position - pose.translation();
    error.tail<3>() = control::orientationError(rotation, pose.rotation());
    if (error.norm() < kIkTolerance && it > kIkIterations / 2) return true;
    model::frameJacobian(m, data, frame, jacobian);
    const Eigen::Matrix<double, 6, 6> jjt =
        jacobian * jacobian.transpose() + kIkDamping * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::MatrixXd pinv = jacobian.transpose() * jjt.inverse();
    // Centring in the first half only: the second half converges onto the pose.
    const double centring = it < kIkIterations / 2 ? kIkCentring : 0.0;
    Eigen::VectorXd step = pinv * error + (identity - pinv * jacobian) * (centring * (middle - q));
    const double peak = step.cwiseAbs().maxCoeff();
    if (peak > kMaxIkStep) step *= kMaxIkStep / peak;
    q = (q + step).cwiseMax(lo).cwiseMin(hi);
  }
  model::forwardKinematics(m, data, q);
  const Eigen::Isometry3d pose = model::framePose(m, data, frame);
  return (position - pose.translation()).norm() < kIkTolerance &&
         control::orientationError(rotation, pose.rotation()).norm() < kIkTolerance;
}

// The smallest distance to a joint limit as a fraction of the joint's range.
double limitMargin(const Eigen::VectorXd& q) {
  const Eigen::VectorXd lo = panda().lowerPositionLimits(), hi = panda().upperPositionLimits();
  return ((q - lo).cwiseMin(hi - q).array() / (hi - lo).array()).minCoeff();
}

using test_assets::boundFlags;
using test_assets::toEigen;
using test_assets::toStd;

const sim::ObjectState& boxState(const sim::Simulator& sim) {
  return test_assets::objectState(sim, "box", "hitting experiment");
}

double uniform(std::mt19937_64& generator) {
  return static_cast<double>(generator() >> 11) * kUnitScale;
}

// The box pose of a placement: centre `centre`, yawed by `yaw` [rad] about z.
Eigen::Isometry3d placedPose(const Eigen::Vector3d& centre, double yaw) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = centre;
  pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

double angleBetweenDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() / kDegrees;
}

using test_assets::objectPose;

// One look at the box: what jolt-vision's pipeline estimates from one image of the camera, at
// the simulator's current state and time.
struct Sighting {
  bool seen = false;
  std::string status;  // the estimator's message when not seen
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

class Eye {
 public:
  Eye(const VisionSetup& setup, const sim::Simulator& sim)
      : setup_(setup),
        renderer_(sim.model(), setup.camera.width, setup.camera.height, setup.camera.render),
        camera_id_(renderer_.cameraId(setup.camera.name)),
        pipeline_(setup.pipeline),
        view_(mj_makeData(sim.model())) {}
  ~Eye() { mj_deleteData(view_); }
  Eye(const Eye&) = delete;
  Eye& operator=(const Eye&) = delete;

  Sighting look(const sim::Simulator& sim) {
    // A copy of the state: rendering needs mj_forward, which must not touch the simulation.
    mju_copy(view_->qpos, sim.data()->qpos, sim.model()->nq);
    mju_copy(view_->qvel, sim.data()->qvel, sim.model()->nv);
    mj_forward(sim.model(), view_);
    const sim::CameraImage image =
        renderer_.render(view_, camera_id_, setup_.camera.width, setup_.camera.height, sim.utime());
    const jolt_msgs::camera_image_t message = sim_node::toMessage(image, sim.seq());
    const vision::FrameResult frame = pipeline_.process(
        vision_node::toImageView(message), vision_node::toCamera(message), message.utime);
    Sighting out;
    out.status =
        frame.status == vision::Status::kOk ? "no object 'box' in `vision:`" : frame.message;
    for (const vision::ObjectEstimate& estimate : frame.objects) {
      if (estimate.object_name != kBox) continue;
      out.seen = estimate.status == vision::Status::kOk;
      out.status = out.seen
                       ? ""
                       : std::string(vision::statusName(estimate.status)) + ": " + estimate.message;
      out.pose = estimate.world_from_object;
    }
    return out;
  }

 private:
  const VisionSetup& setup_;
  sim::CameraRenderer renderer_;
  int camera_id_;
  vision::VisionPipeline pipeline_;
  mjData* view_;
};

std::string format(const char* fmt, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), fmt, value);
  return text;
}

logtool::Verdict verdictOf(std::string check, bool passed, std::string measured,
                           std::string limit) {
  return {std::move(check), passed ? logtool::Outcome::kPass : logtool::Outcome::kFail,
          std::move(measured), std::move(limit)};
}

// "baseline (0.400, 0.000)": which hit a worst value came from.
std::string hitName(const HitResult& r) {
  return std::string(optionName(r.option)) + " goal (" + format("%.3f", r.goal.x()) + ", " +
         format("%.3f", r.goal.y()) + ")";
}

std::string missReason(const HitResult& r) {
  if (!r.start_ok) return " (no start posture)";
  if (!r.aim_seen) return " (box not seen: " + r.aim_status + ")";
  return " (no impact)";
}

// expect.vision over the aim and result estimates of every hit against SIM_TRUTH at the image
// time (the box rests in both images): the worst position and orientation error, and the count
// of estimates (a missed look counts as none).
void judgeVision(const logtool::VisionExpect& want, const std::vector<HitResult>& hits,
                 std::vector<logtool::Verdict>* out) {
  double worst_position = 0.0, worst_angle = 0.0;
  int64_t estimates = 0, looks = 0;
  for (const HitResult& r : hits) {
    if (!r.start_ok) continue;
    looks += r.aim_seen ? 2 : 1;  // no strike after a missed aim: no result image
    estimates += (r.aim_seen ? 1 : 0) + (r.result_seen ? 1 : 0);
    if (r.aim_seen) {
      worst_position = std::max(worst_position, r.aim_position_error);
      worst_angle = std::max(worst_angle, r.aim_yaw_error_deg);
    }
    if (r.result_seen) {
      worst_position = std::max(worst_position, r.result_position_error);
      worst_angle = std::max(worst_angle, r.result_yaw_error_deg);
    }
  }
  const std::string count = std::to_string(estimates) + " of " + std::to_string(looks) + " looks";
  out->push_back(verdictOf("vision estimates",
                           estimates >= want.min_estimates && estimates == looks, count,
                           "every look, >= " + std::to_string(want.min_estimates)));
  out->push_back(verdictOf("vision position",
                           estimates > 0 && worst_position <= want.max_position_error,
                           format("%.1f mm", 1e3 * worst_position) + " worst over " + count,
                           "<= " + format("%.1f mm", 1e3 * want.max_position_error)));
  out->push_back(verdictOf("vision orientation",
                           estimates > 0 && worst_angle <= want.max_orientation_error_deg,
                           format("%.2f deg", worst_angle) + " worst over " + count,
                           "<= " + format("%.2f deg", want.max_orientation_error_deg)));
}

}  // namespace

std::vector<logtool::Verdict> judge(const logtool::ExpectConfig& expect,
                                    const std::vector<HitResult>& hits) {
  std::vector<logtool::Verdict> out;
  auto notApplicable = [&](bool given, const char* check) {
    if (given) {
      out.push_back({check, logtool::Outcome::kNotApplicable,
                     "needs a log: the experiment runs in one process", ""});
    }
  };
  notApplicable(expect.phases.has_value(), "phases");
  notApplicable(!expect.final_errors.empty(), "final errors");
  notApplicable(!expect.final_positions.empty(), "final positions");
  notApplicable(expect.clearance.has_value(), "clearance");
  const bool used_vision =
      std::any_of(hits.begin(), hits.end(), [](const HitResult& r) { return r.vision; });
  if (expect.vision && !used_vision) {
    out.push_back({"vision", logtool::Outcome::kNotApplicable,
                   "box_pose_source: truth (no image is taken)", ""});
  } else if (expect.vision) {
    judgeVision(*expect.vision, hits, &out);
  }
  notApplicable(expect.com.has_value(), "CoM margin");
  if (expect.hitting) {
    const logtool::HittingExpect& want = *expect.hitting;
    int struck = 0;
    std::string missed;
    const HitResult* worst_error = nullptr;
    const HitResult* slowest = nullptr;
    const HitResult* worst_prediction = nullptr;
    auto fraction = [](const HitResult& r) {
      return r.commanded_speed > 0.0 ? r.contact_speed / r.commanded_speed : 0.0;
    };
    auto prediction = [](const HitResult& r) {
      return r.predicted_box_speed > 0.0
                 ? std::abs(r.measured_box_speed - r.predicted_box_speed) / r.predicted_box_speed
                 : 1.0;
    };
    for (const HitResult& r : hits) {
      if (!r.start_ok || !r.impacted) {
        missed += (missed.empty() ? "; missed: " : ", ") + hitName(r) + missReason(r);
        continue;
      }
      ++struck;
      if (!worst_error || r.error > worst_error->error) worst_error = &r;
      if (!slowest || fraction(r) < fraction(*slowest)) slowest = &r;
      if (!worst_prediction || prediction(r) > prediction(*worst_prediction)) {
        worst_prediction = &r;
      }
    }
    const int expected_hits = static_cast<int>(hits.size());
    out.push_back(verdictOf("hits", expected_hits > 0 && struck == expected_hits,
                            std::to_string(struck) + " of " + std::to_string(expected_hits) +
                                " struck the box" + missed,
                            "all, >= 1"));
    const std::string none = "no hit to judge";
    out.push_back(verdictOf("goal error", worst_error && worst_error->error <= want.max_goal_error,
                            worst_error ? format("%.1f mm", 1e3 * worst_error->error) + " (" +
                                              hitName(*worst_error) + ")"
                                        : none,
                            "<= " + format("%.1f mm", 1e3 * want.max_goal_error)));
    out.push_back(verdictOf(
        "contact speed", slowest && fraction(*slowest) >= want.min_contact_speed_fraction,
        slowest ? format("%.3f", fraction(*slowest)) + " of the DS speed (" +
                      format("%.3f", slowest->contact_speed) + " of " +
                      format("%.3f m/s", slowest->commanded_speed) + ", " + hitName(*slowest) + ")"
                : none,
        ">= " + format("%.3f", want.min_contact_speed_fraction)));
    out.push_back(verdictOf(
        "box speed prediction",
        worst_prediction && prediction(*worst_prediction) <= want.max_box_speed_error,
        worst_prediction
            ? format("%.1f%%", 100.0 * prediction(*worst_prediction)) + " (MuJoCo " +
                  format("%.3f", worst_prediction->measured_box_speed) + " vs predicted " +
                  format("%.3f m/s", worst_prediction->predicted_box_speed) + ", " +
                  hitName(*worst_prediction) + ")"
            : none,
        "<= " + format("%.1f%%", 100.0 * want.max_box_speed_error)));
  }
  logtool::BoundCounts bounds;
  int64_t fallbacks = 0;
  for (const HitResult& r : hits) {
    // Summed over the hits (each its own run from t = 0: first times are of the first hit that
    // had one).
    bounds.samples += r.bounds.samples;
    bounds.robot_impacts += r.bounds.robot_impacts;
    auto merge = [](int64_t n, double first, int64_t* total, double* total_first) {
      if (n > 0 && *total == 0) *total_first = first;
      *total += n;
    };
    merge(r.bounds.requested, r.bounds.first_requested, &bounds.requested, &bounds.first_requested);
    merge(r.bounds.carried, r.bounds.first_carried, &bounds.carried, &bounds.first_carried);
    merge(r.bounds.motion, r.bounds.first_motion, &bounds.motion, &bounds.first_motion);
    fallbacks += r.qp_fallbacks;
  }
  if (expect.bounds) logtool::judgeBounds(*expect.bounds, bounds, &out);
  if (expect.max_fallbacks) {
    out.push_back(verdictOf("fallbacks", fallbacks <= *expect.max_fallbacks,
                            std::to_string(fallbacks) + " QP fallback cycles over " +
                                std::to_string(hits.size()) + " hits",
                            "<= " + std::to_string(*expect.max_fallbacks)));
  }
  out.push_back({"real time", logtool::Outcome::kNotApplicable,
                 "lock-step in one process: no drive command gate, no wall-clock timing", ""});
  return out;
}

const char* optionName(Option option) {
  switch (option) {
    case Option::kBaseline:
      return "baseline";
    case Option::kMaximise:
      return "maximise";
    case Option::kTrack:
      return "track";
    case Option::kStein:
      return "stein";
  }
  return "?";
}

Experiment::Experiment(const std::string& config_path, const std::string& assets_dir)
    : Experiment(config::loadFile(config_path), assets_dir) {}

Experiment::Experiment(config::Node root, const std::string& assets_dir)
    : root_(std::move(root)), assets_dir_(assets_dir) {
  const Section section = config::load<Section>(root_["hitting"]);
  std::optional<std::string> mjcf = sim::mjcfFromConfig(root_);
  if (!mjcf) root_.fail("the hitting experiment needs a `scene:` declaration");
  scene_xml_ = std::move(*mjcf);
  scene_ = scene::sceneFromConfig(root_);
  expect_ = logtool::expectFromConfig(root_);
  box_centre_ = section.box_centre;
  box_half_size_ = section.box_half_size;
  approach_distance_ = section.approach_distance;
  lateral_offset_ = section.lateral_offset;
  settle_speed_ = section.settle_speed;
  max_slide_time_ = section.max_slide_time;
  max_approach_time_ = section.max_approach_time;
  posture_time_ = section.posture_time;
  free_roll_ = section.free_roll;
  null_space_weights_ = section.null_space_weights;
  distances_ = section.goal_distances;
  angles_ = section.goal_angles_deg;
  sweep_distances_ = section.sweep_distances;
  sweep_angles_ = section.sweep_angles;
  placement_range_ = Eigen::Vector3d(section.placement_error.x(), section.placement_error.y(),
                                     section.placement_yaw_error_deg);
  placement_seed_ = static_cast<uint64_t>(section.placement_seed);
  vision_ = section.box_pose_source == "vision";
  if (vision_) {
    auto setup = std::make_shared<VisionSetup>();
    const sim_node::SimNodeConfig sim_config = sim_node::parseConfig(root_);
    if (sim_config.cameras.empty()) {
      root_["hitting"].fail("box_pose_source: vision needs a camera in sim.cameras");
    }
    setup->camera = sim_config.cameras.front();
    setup->pipeline = vision_node::parseConfig(root_).vision.pipeline;
    vision_setup_ = std::move(setup);
  }
}

PlacementError Experiment::placementError(int index) const {
  std::mt19937_64 generator(placement_seed_ * kSeedStride + static_cast<uint64_t>(index));
  PlacementError out;
  for (int i = 0; i < 2; ++i) {
    out.position[i] = placement_range_[i] * (2.0 * uniform(generator) - 1.0);
  }
  out.yaw_deg = placement_range_.z() * (2.0 * uniform(generator) - 1.0);
  return out;
}

Eigen::Vector3d Experiment::goal(double distance, double angle_deg) const {
  const double a = angle_deg * kDegrees;
  return box_centre_ + distance * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
}

std::vector<Eigen::Vector3d> Experiment::expectGoals() const {
  std::vector<Eigen::Vector3d> goals;
  if (!expect_.hitting) return goals;
  for (const logtool::HittingGoal& g : expect_.hitting->goals) {
    goals.push_back(goal(g.distance, g.angle_deg));
  }
  return goals;
}

std::vector<Eigen::Vector3d> Experiment::goalGrid(int distances, int angles) const {
  std::vector<Eigen::Vector3d> goals;
  for (int i = 0; i < distances; ++i) {
    const double d = distances == 1
                         ? distances_[0]
                         : distances_[0] + (distances_[1] - distances_[0]) * i / (distances - 1);
    for (int j = 0; j < angles; ++j) {
      const double a =
          angles == 1 ? angles_[0] : angles_[0] + (angles_[1] - angles_[0]) * j / (angles - 1);
      goals.push_back(goal(d, a));
    }
  }
  return goals;
}

HitResult Experiment::run(Option option, const Eigen::Vector3d& goal,
                          const PlacementError& placement_error) const {
  HitResult out;
  out.option = option;
  out.goal = goal;
  out.vision = vision_;
  const model::Model& m = panda();
  // The start posture comes from what the robot is told (box_centre); the line it hits along
  // from where it finds the box (the aim, below).
  const HittingLine nominal_line = control::hitting::hittingLine(box_centre_, goal);
  const Eigen::Vector3d h_nominal = nominal_line.direction;
  const Eigen::Vector3d lateral = Eigen::Vector3d::UnitZ().cross(h_nominal);
  const Eigen::Vector3d start =
      box_centre_ - (box_half_size_ + approach_distance_) * h_nominal + lateral_offset_ * lateral;
  // Seeds: a grid over the shoulder, elbow and wrist pitch (q1 = q3 = q5 = 0) and both pad
  // rolls; the start is the solution with the largest joint-limit margin.
  Eigen::VectorXd q0;
  Eigen::Matrix3d pad;
  bool pad_down = true;
  double best = -1.0;
  for (const bool down : {true, false}) {
    const Eigen::Matrix3d rotation = padOrientation(h_nominal, down);
    for (const double q2 : {0.2, 0.6, 1.0}) {
      for (const double q4 : {-2.4, -1.8}) {
        for (const double q6 : {0.5, 1.5, 2.5, 3.5}) {
          for (const double q7 : {M_PI / 4, -M_PI / 4}) {
            Eigen::VectorXd q(m.nv());
            q << 0.0, q2, 0.0, q4, 0.0, q6, q7;
            const bool ok = inverseKinematics(start, rotation, q);
            if (ok && limitMargin(q) > best) {
              best = limitMargin(q);
              q0 = q;
              pad = rotation;
              pad_down = down;
            }
          }
        }
      }
    }
  }
  out.start_ok = best > 0.0;
  if (!out.start_ok) return out;

  sim::SimOptions options;
  options.scene_xml = scene_xml_;
  options.scene_path =
      "scene '" + root_["scene"].get<std::string>("name", "scene") + "' of " + root_.source();
  options.timestep = root_["sim"].get<double>("timestep");
  options.initial_q = toStd(q0);
  // The drive bounds of the robot profile (`robot: panda`), as jolt-sim takes them.
  options.qd_max = root_["robot"].getVector("velocity_limits", m.nv());
  options.tau_max = root_["robot"].getVector("effort_limits", m.nv());
  // The box where it really stands: box_centre and the goal direction, off by the placement
  // error nobody tells the controller.
  const Eigen::Vector3d box_true_centre =
      box_centre_ + Eigen::Vector3d(placement_error.position.x(), placement_error.position.y(), 0);
  const double yaw = std::atan2(h_nominal.y(), h_nominal.x()) + placement_error.yaw_deg * kDegrees;
  const Eigen::Isometry3d box_true_pose = placedPose(box_true_centre, yaw);
  sim::ObjectPlacement placement;
  placement.object = kBox;
  placement.position = {box_true_centre.x(), box_true_centre.y(), box_true_centre.z()};
  placement.orientation = {std::cos(yaw / 2), 0.0, 0.0, std::sin(yaw / 2)};
  options.object_placements.push_back(placement);
  sim::Simulator sim(options);
  out.box_start = box_true_centre;

  // The aim: the box pose the hit is planned on (vision: one image now, the arm at its start).
  std::optional<Eye> eye;
  Eigen::Isometry3d box_aim_pose = box_true_pose;
  if (vision_) {
    eye.emplace(*vision_setup_, sim);
    const Sighting aim = eye->look(sim);
    out.aim_seen = aim.seen;
    out.aim_status = aim.status;
    if (!aim.seen) return out;  // the arm holds its start posture: no box, no strike
    box_aim_pose = aim.pose;
    out.aim_position_error = (aim.pose.translation() - box_true_centre).norm();
    out.aim_plane_error = (aim.pose.translation() - box_true_centre).head<2>().norm();
    out.aim_yaw_error_deg = angleBetweenDeg(aim.pose.linear(), box_true_pose.linear());
  } else {
    out.aim_seen = true;
  }
  out.box_aim = box_aim_pose.translation();
  const HittingLine line = control::hitting::hittingLine(out.box_aim, goal);
  const Eigen::Vector3d h = line.direction;
  pad = padOrientation(h, pad_down);

  const config::Node& controller_section = root_["controller"];
  control::JointHoldGains gains{toEigen(controller_section["joint_hold"].getVector("stiffness")),
                                toEigen(controller_section["joint_hold"].getVector("damping"))};
  auto controller = control::buildQpController(m, controller_section["qp"], gains,
                                               control::robotProfileFromConfig(root_),
                                               scene_ ? &*scene_ : nullptr);
  const double dt = options.timestep;

  // Start: every task holds the start posture; then the hitting phase's weights.
  {
    model::Data data(m);
    model::forwardKinematics(m, data, q0);
    for (const auto& task : controller->tasks()) task->hold(m, data, q0);
  }
  auto* hit = controller->taskAs<control::HittingDsTask>("hit");
  auto* orientation = controller->taskAs<control::EndEffectorPoseTask>("orientation");
  auto* max_inertia = controller->taskAs<control::DirectionalInertiaTask>("max_inertia");
  auto* track_inertia = controller->taskAs<control::DirectionalInertiaTask>("track_inertia");
  auto* stein = controller->taskAs<control::InertiaSteinTask>("stein");
  auto* pad_hold = controller->taskAs<control::EndEffectorPoseTask>("pad_hold");
  if (!hit || !orientation || !max_inertia || !track_inertia || !stein || !pad_hold) {
    throw std::runtime_error(
        "configs/hitting.yaml: tasks hit, orientation, max_inertia, "
        "track_inertia, stein, pad_hold are required");
  }
  hit->setLine(out.box_aim, goal);
  control::PoseReference pad_reference;
  pad_reference.position = start;
  pad_reference.orientation = Eigen::Quaterniond(pad);
  orientation->setReference(pad_reference);
  max_inertia->setDirection(h);
  track_inertia->setDirection(h);
  // q_m of the seed's b1 (q_m - q): the start posture (the largest joint-limit margin).
  max_inertia->setPosture(q0);
  track_inertia->setPosture(q0);
  stein->setDirection(h);
  // The posture phase (hitting.posture_time > 0): the pad holds its start pose (rows in the
  // pad's axes, z = h) and the null-space option has the arm's spare DoF to itself; the DS
  // starts after it. With free_roll the pad's roll about h is free in both phases (the pad's
  // face stays normal to h: the strike does not depend on the roll), 2 spare DoF instead of 1.
  pad_hold->setReference(pad_reference);
  pad_hold->setTaskAxes(pad);
  if (free_roll_) {
    orientation->setTaskAxes(pad);
    Eigen::VectorXd selection = Eigen::VectorXd::Ones(6);
    selection[kRollRow] = 0.0;
    pad_hold->setSelection(selection);
    selection.head<3>().setZero();  // the orientation task: angular rows only
    orientation->setSelection(selection);
  }
  bool approaching = posture_time_ <= 0.0;
  if (approaching) {
    hit->setWeight(kDsWeight);
    orientation->setWeight(kOrientationWeight);
  } else {
    pad_hold->setWeight(kPadHoldWeight);
  }
  if (option == Option::kMaximise) max_inertia->setWeight(null_space_weights_[0]);
  if (option == Option::kTrack) track_inertia->setWeight(null_space_weights_[1]);
  if (option == Option::kStein) stein->setWeight(null_space_weights_[2]);

  const double mass = controller_section["qp"]["tasks"]["hit"].get<double>("object_mass");
  const double restitution = controller_section["qp"]["tasks"]["hit"].get<double>("restitution");
  Eigen::VectorXd tau_previous = Eigen::VectorXd::Zero(m.nv());
  double lambda_before = 0.0, contact_before = 0.0, speed_before = 0.0, tilt_before = 0.0;
  double time = 0.0, impact_time = -1.0, still_since = -1.0, approach_start = 0.0;
  const Eigen::Vector3d box_start = box_true_centre;
  control::hitting::InertiaShaping inertia(m, m.frameId("panda_contact"));
  model::Data inertia_data(m);
  auto lambdaAt = [&](const sim::RobotState& state) {
    model::update(m, inertia_data, toEigen(state.q), toEigen(state.qd));
    inertia.update(inertia_data);
    return inertia.directionalInertia(h);
  };
  out.lambda_h_start = lambdaAt(sim.state());
  out.lambda_h_posture = out.lambda_h_start;  // no posture phase: the start posture
  for (int cycle = 0;; ++cycle) {
    const sim::RobotState& state = sim.state();
    if (!approaching && time >= posture_time_) {
      // The approach: the DS and the pad orientation it reached (its roll kept).
      approaching = true;
      approach_start = time;
      out.lambda_h_posture = lambdaAt(state);
      model::Data data(m);
      model::forwardKinematics(m, data, toEigen(state.q));
      orientation->hold(m, data, toEigen(state.q));
      pad_hold->setWeight(0.0);
      hit->setWeight(kDsWeight);
      orientation->setWeight(kOrientationWeight);
    }
    const sim::ObjectState& box = boxState(sim);
    const Eigen::Vector3d box_velocity(box.linear_velocity[0], box.linear_velocity[1],
                                       box.linear_velocity[2]);
    // Vision: the aim's estimate (the box rests until the hit; no image after it reaches the
    // controller). Truth: SIM_TRUTH's pose every cycle.
    const Eigen::Isometry3d box_pose = vision_ ? box_aim_pose : objectPose(box);
    for (const auto& constraint : controller->constraints()) {
      constraint->setObjectPose(kBox, box_pose);
    }
    if (!out.impacted && box_velocity.norm() > kImpactSpeed) {
      out.impacted = true;
      impact_time = time;
      out.approach_time = time - approach_start;
      out.lambda_h_impact = lambda_before;
      out.contact_speed = contact_before;
      out.commanded_speed = speed_before;
      out.pad_tilt_deg = tilt_before;
      out.predicted_box_speed = control::hitting::boxSpeedAfterImpact(
          std::max(0.0, contact_before), lambda_before, mass, restitution);
      // The brake phase: the pad comes to rest where it is; the hit and the options stop.
      model::Data data(m);
      model::forwardKinematics(m, data, toEigen(state.q));
      controller->task("brake")->hold(m, data, toEigen(state.q));
      controller->task("brake")->setWeight(kBrakeWeight);
      // Aimed from vision, the box moves on unseen: the rows about it (the impact-aware rows)
      // keep the face where it stood. They go on braking the arm as if the pad could strike
      // it again, but become relaxable: when they conflict with the acceleration limits (the
      // pad inside the stale zone, 3 ms after the hit) the QP drops them and says so instead
      // of giving up (a joint-hold fallback cycle). With SIM_TRUTH they follow the box away.
      if (vision_) {
        for (const auto& constraint : controller->constraints()) {
          for (const control::ObjectNeed& need : constraint->requiredObjects()) {
            if (need.object == kBox) constraint->setRelaxable(true);
          }
        }
      }
      hit->setWeight(0.0);
      max_inertia->setWeight(0.0);
      track_inertia->setWeight(0.0);
      stein->setWeight(0.0);
    }
    if (out.impacted) {
      if (box_velocity.norm() > out.measured_box_speed) {
        out.measured_box_speed = box_velocity.norm();
        out.launch_angle_deg =
            std::atan2(h.cross(box_velocity).z(), h.dot(box_velocity)) / kDegrees;
      }
      if (box_velocity.norm() < settle_speed_) {
        if (still_since < 0) still_since = time;
        if (time - still_since >= kSettleTime) break;
      } else {
        still_since = -1.0;
      }
      if (time - impact_time > max_slide_time_) break;
    } else if (approaching && time - approach_start > max_approach_time_) {
      break;
    }
    const control::ControlResult& result =
        controller->compute(time, toEigen(state.q), toEigen(state.qd), tau_previous);
    if (result.fallback_active) ++out.qp_fallbacks;
    if (!approaching) {
      if (cycle % kSamplePeriod == 0) out.lambda_h.push_back(lambdaAt(state));
    } else if (!out.impacted) {
      lambda_before = hit->errorValues()[1];
      speed_before = hit->errorValues()[2];
      contact_before = hit->errorValues()[3];
      tilt_before = orientation->errorValues()[1];
      if (cycle % kSamplePeriod == 0) out.lambda_h.push_back(lambda_before);
    }
    tau_previous = result.tau;
    test_assets::stepWithTorque(sim, result.tau);
    time += dt;
    out.bounds.add(time, boundFlags(sim.truth()));
    for (const sim::ImpactRecord& impact : sim.truth().impacts) {
      const bool robot = !impact.carried_torque_average.empty();  // robot pairs only
      out.table_impacts += robot && (impact.body1 == kWorldBody || impact.body2 == kWorldBody);
    }
  }
  const sim::ObjectState& box = boxState(sim);
  out.box_final = Eigen::Vector3d(box.position[0], box.position[1], box.position[2]);
  Eigen::Vector3d miss = out.box_final - goal;
  miss.z() = 0.0;
  out.error = miss.norm();
  out.travel = (out.box_final - box_start).head<2>().norm();
  out.lateral_error =
      line.distance(Eigen::Vector3d(out.box_final.x(), out.box_final.y(), line.origin.z()));
  out.distance_error = (out.box_final - box_start).dot(h) - line.goal_distance;
  out.bound_violations = sim.truth().total_bound_violations;
  if (eye) {
    // The result: one image of the box where it stopped.
    const Sighting result = eye->look(sim);
    out.result_seen = result.seen;
    if (result.seen) {
      out.box_final_seen = result.pose.translation();
      Eigen::Vector3d seen_miss = out.box_final_seen - goal;
      seen_miss.z() = 0.0;
      out.error_seen = seen_miss.norm();
      out.result_position_error = (out.box_final_seen - out.box_final).norm();
      out.result_yaw_error_deg = angleBetweenDeg(result.pose.linear(), objectPose(box).linear());
    }
  } else {
    out.result_seen = true;
    out.box_final_seen = out.box_final;
    out.error_seen = out.error;
  }
  return out;
}

std::vector<logtool::Verdict> judgeSweep(const std::vector<HitResult>& runs) {
  std::vector<logtool::Verdict> out;
  int struck = 0, flagged = 0;
  std::string missed;
  const HitResult* worst = nullptr;  // the run with the most flagged samples
  for (const HitResult& r : runs) {
    if (r.start_ok && r.impacted) {
      ++struck;
    } else {
      missed += (missed.empty() ? "; missed: " : ", ") + hitName(r) + missReason(r);
    }
    if (r.bound_violations > 0) ++flagged;
    if (!worst || r.bound_violations > worst->bound_violations) worst = &r;
  }
  const std::string total = std::to_string(runs.size());
  out.push_back(verdictOf("hits", !runs.empty() && struck == static_cast<int>(runs.size()),
                          std::to_string(struck) + " of " + total + " struck the box" + missed,
                          "all, >= 1"));
  std::string measured = std::to_string(flagged) + " of " + total + " runs with a bound flag";
  if (worst && worst->bound_violations > 0) {
    measured += "; worst " + hitName(*worst) + ": " + std::to_string(worst->bound_violations) +
                " samples (requested " + std::to_string(worst->bounds.requested) + ", carried " +
                std::to_string(worst->bounds.carried) + ", motion " +
                std::to_string(worst->bounds.motion) + ")";
  }
  out.push_back(verdictOf("bounds", !runs.empty() && flagged == 0, measured,
                          "0 flagged SIM_TRUTH samples per run"));
  return out;
}

void writeRunsCsv(std::ostream& out, const std::vector<HitResult>& runs) {
  out << "option,goal_x_m,goal_y_m,start_ok,impacted,error_m,lateral_m,distance_m,travel_m,"
         "lambda_h_kg,lambda_h_min_kg,lambda_h_max_kg,contact_speed_mps,ds_speed_mps,"
         "box_speed_predicted_mps,box_speed_measured_mps,bound_samples,bounds_requested,"
         "bounds_carried,bounds_motion,qp_fallbacks,approach_s,pad_tilt_deg,launch_deg,"
         "table_impacts,lambda_h_start_kg,lambda_h_posture_kg,vision,box_start_x_m,box_start_y_m,"
         "aim_seen,aim_error_mm,aim_plane_error_mm,aim_yaw_error_deg,result_seen,"
         "result_error_mm,result_yaw_error_deg,error_seen_m\n";
  for (const HitResult& r : runs) {
    double lo = r.lambda_h.empty() ? 0.0 : r.lambda_h.front(), hi = lo;
    for (const double l : r.lambda_h) lo = std::min(lo, l), hi = std::max(hi, l);
    char row[640];
    std::snprintf(
        row, sizeof(row),
        "%s,%.4f,%.4f,%d,%d,%.5f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%lld,"
        "%lld,%lld,%lld,%d,%.4f,%.3f,%.3f,%d,%.4f,%.4f",
        optionName(r.option), r.goal.x(), r.goal.y(), r.start_ok ? 1 : 0, r.impacted ? 1 : 0,
        r.error, r.lateral_error, r.distance_error, r.travel, r.lambda_h_impact, lo, hi,
        r.contact_speed, r.commanded_speed, r.predicted_box_speed, r.measured_box_speed,
        static_cast<long long>(r.bound_violations), static_cast<long long>(r.bounds.requested),
        static_cast<long long>(r.bounds.carried), static_cast<long long>(r.bounds.motion),
        r.qp_fallbacks, r.approach_time, r.pad_tilt_deg, r.launch_angle_deg, r.table_impacts,
        r.lambda_h_start, r.lambda_h_posture);
    out << row;
    std::snprintf(row, sizeof(row), ",%d,%.4f,%.4f,%d,%.2f,%.2f,%.3f,%d,%.2f,%.3f,%.5f\n",
                  r.vision ? 1 : 0, r.box_start.x(), r.box_start.y(), r.aim_seen ? 1 : 0,
                  1e3 * r.aim_position_error, 1e3 * r.aim_plane_error, r.aim_yaw_error_deg,
                  r.result_seen ? 1 : 0, 1e3 * r.result_position_error, r.result_yaw_error_deg,
                  r.error_seen);
    out << row;
  }
}

}  // namespace jolt::hitting_experiment
