// The hitting experiment of issue 20 (seed 000 §6, docs/hitting.md) in lock-step in one process:
// MuJoCo (jolt::sim, the scene the config declares: configs/scenes/panda_hitting_scene.yaml)
// and the QP controller of configs/hitting.yaml step together at 1 kHz, no LCM. One run: the box is
// placed at `hitting.box_centre`, yawed so that its -x face faces the goal; the arm starts at an
// inverse-kinematics posture with the pad `approach_distance` behind that face (and
// `lateral_offset` beside the line), pad normal along h; with `hitting.posture_time` > 0 the
// pad first holds that pose (task pad_hold) while the null-space option alone moves the arm
// (the posture phase, docs/hitting.md); then the hitting_ds task (+ the pad orientation, + the
// option) drives the pad through the box; once the box moves
// (SIM_TRUTH speed > kImpactSpeed) the pad brakes to rest and the run waits for the box to stop.
// The box stands where `hitting.box_centre` says plus a placement error the controller is not
// told (`hitting.placement_error`, drawn per goal index). With `hitting.box_pose_source: vision`
// (configs/hitting.yaml) the box is found by jolt-vision's pipeline (jolt/vision/pipeline.h, the
// `vision:` section, the AprilTags on the box) in one rendered `sim.cameras[0]` image before the
// approach (the aim: the hitting line starts at the estimated centre, the impact-aware
// constraints get the estimated pose) and in one after the box stopped (the result); when the
// aim image does not show the box the arm holds its start posture and the run says so
// (HitResult::aim_status). With `truth` the constraints get SIM_TRUTH's pose every cycle and
// nothing is rendered. The config's `expect:` section (jolt/logtool/verdicts.h:
// `hitting`, `bounds`, `max_fallbacks`) is judged by judge() over the hits of its
// `expect.hitting.goals`.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/logtool/verdicts.h"
#include "jolt/model/model.h"
#include "jolt/scene/scene.h"

namespace jolt::hitting_experiment {

enum class Option { kBaseline, kMaximise, kTrack, kStein };
const char* optionName(Option option);
inline constexpr Option kOptions[] = {Option::kBaseline, Option::kMaximise, Option::kTrack,
                                      Option::kStein};

struct HitResult {
  Option option = Option::kBaseline;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  bool start_ok = false;  // the inverse kinematics found the start posture
  bool impacted = false;
  double approach_time = 0.0;        // [s] start of the approach (the DS) -> impact
  double lambda_h_start = 0.0;       // [kg] at the start posture (inverse kinematics)
  double lambda_h_posture = 0.0;     // [kg] when the approach starts (after the posture phase)
  double lambda_h_impact = 0.0;      // [kg] at the last cycle before the impact
  double contact_speed = 0.0;        // [m/s] h^T v of the pad, same cycle
  double commanded_speed = 0.0;      // [m/s] the DS speed v_h, same cycle
  double pad_tilt_deg = 0.0;         // [deg] pad orientation error, same cycle
  double launch_angle_deg = 0.0;     // [deg] box velocity direction - h, at its peak speed
  double predicted_box_speed = 0.0;  // [m/s] momentum transfer at lambda_h, contact speed
  double measured_box_speed = 0.0;   // [m/s] peak box speed after the impact
  Eigen::Vector3d box_final = Eigen::Vector3d::Zero();
  double error = 0.0;            // [m] |P_xy (box_final - goal)|
  double travel = 0.0;           // [m] box centre travel
  double lateral_error = 0.0;    // [m] box final distance from the hitting line (aim)
  double distance_error = 0.0;   // [m] travel - goal distance (speed / slide)
  int64_t bound_violations = 0;  // SIM_TRUTH samples with any bound flag
  logtool::BoundCounts bounds;   // the same flags by kind (requested, carried, motion)
  int qp_fallbacks = 0;          // cycles the controller fell back to the joint hold
  // Impacts of a robot body with the world (the table top) on SIM_TRUTH: none is expected (the
  // `collision` constraint keeps the arm off the table; the pad-box impact is the only one
  // the impact-aware rows model).
  int table_impacts = 0;
  // [kg] along the posture phase and the approach, every kSamplePeriod cycles
  std::vector<double> lambda_h;
  // The box pose the run aimed at and what it saw after (box_pose_source: vision; with truth
  // the estimates are SIM_TRUTH's and the errors 0).
  bool vision = false;  // the run aimed from vision (box_pose_source: vision)
  Eigen::Vector3d box_start = Eigen::Vector3d::Zero();  // SIM_TRUTH centre at the start [m]
  bool aim_seen = false;   // the aim image gave a pose (else the arm held and did not strike)
  std::string aim_status;  // why not (the estimator's message), empty when seen
  Eigen::Vector3d box_aim = Eigen::Vector3d::Zero();  // the centre the hitting line starts at
  double aim_position_error = 0.0;                    // [m] |estimate - SIM_TRUTH| at the aim image
  double aim_plane_error = 0.0;    // [m] the same in the table plane (x, y): what aims the line
  double aim_yaw_error_deg = 0.0;  // [deg] rotation angle between estimate and SIM_TRUTH
  bool result_seen = false;        // the result image gave a pose
  Eigen::Vector3d box_final_seen = Eigen::Vector3d::Zero();  // the result estimate's centre
  double error_seen = 0.0;                                   // [m] |P_xy (box_final_seen - goal)|
  double result_position_error = 0.0;  // [m] |estimate - SIM_TRUTH| at the result image
  double result_yaw_error_deg = 0.0;   // [deg]
};

// Where the box stands, relative to `hitting.box_centre` and the yaw facing the goal: the
// placement error the controller does not know (Experiment::placementError).
struct PlacementError {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // [m] world x, y
  double yaw_deg = 0.0;
};

inline constexpr int kSamplePeriod = 10;  // cycles between lambda_h samples

// The camera and the vision pipeline's options of box_pose_source: vision (hitting_experiment.cc).
struct VisionSetup;

class Experiment {
 public:
  // `config_path`: configs/hitting.yaml; assets from JOLT_BINARY_DIR/assets.
  Experiment(const std::string& config_path, const std::string& assets_dir);
  // The same from a loaded config (a sweep that changes the prediction's model values).
  Experiment(config::Node root, const std::string& assets_dir);
  // Goals at distance d and angle a (deg, about +x) from the box centre.
  Eigen::Vector3d goal(double distance, double angle_deg) const;
  // `count` goals spread over the config's distance x angle ranges (a deterministic grid).
  std::vector<Eigen::Vector3d> goalGrid(int distances, int angles) const;
  std::vector<Eigen::Vector3d> sweepGoals() const {
    return goalGrid(sweep_distances_, sweep_angles_);
  }
  // The placement error of goal number `index` (uniform in +- hitting.placement_error, a
  // deterministic draw from its seed and the index: every option meets the same box).
  PlacementError placementError(int index) const;
  HitResult run(Option option, const Eigen::Vector3d& goal,
                const PlacementError& placement = PlacementError{}) const;
  bool usesVision() const { return vision_; }
  const Eigen::Vector3d& boxCentre() const { return box_centre_; }  // where the robot is told
  // The config's `expect:` (ConfigError naming the key when bad) and the goals of its
  // `hitting.goals` (empty when it has no `hitting:` check).
  const logtool::ExpectConfig& expect() const { return expect_; }
  std::vector<Eigen::Vector3d> expectGoals() const;

 private:
  config::Node root_;
  std::string assets_dir_;
  std::string scene_xml_;  // the MJCF of the config's `scene:`
  // The same declaration for the controller's kinds (the `collision` constraint's table).
  std::optional<scene::Scene> scene_;
  logtool::ExpectConfig expect_;
  Eigen::Vector3d box_centre_;
  double box_half_size_, approach_distance_, lateral_offset_, settle_speed_, max_slide_time_,
      max_approach_time_, posture_time_ = 0.0;
  bool free_roll_ = false;
  Eigen::Vector3d null_space_weights_ = Eigen::Vector3d::Ones();
  Eigen::Vector2d distances_, angles_;
  int sweep_distances_ = 1, sweep_angles_ = 1;
  bool vision_ = false;
  Eigen::Vector3d placement_range_ = Eigen::Vector3d::Zero();  // x, y [m], yaw [deg]
  uint64_t placement_seed_ = 0;
  std::shared_ptr<const VisionSetup> vision_setup_;  // with vision_
};

// The verdicts of `expect` over `hits` (every option x goal): "hits" (each found its start
// posture and struck the box), "goal error", "contact speed", "box speed prediction" (expect.
// hitting), "vision" (expect.vision: every aim and result estimate against SIM_TRUTH, when
// the experiment used vision; n/a otherwise), the bounds counts summed over the hits (SIM_TRUTH
// in-process, the log verdicts' definitions) and the QP fallback cycles; checks that need a log
// (phases, clearance, ...) are n/a. Print them with logtool::printVerdicts.
std::vector<logtool::Verdict> judge(const logtool::ExpectConfig& expect,
                                    const std::vector<HitResult>& hits);

// The sweep's verdicts (issue 20, judged on every run whatever its goal): "hits" (every run
// found its start posture and struck the box) and "bounds" (no run has a SIM_TRUTH sample with a
// bound flag: requested, carried or motion). The goal error of the far goals is a measurement,
// not judged (docs/hitting.md "Results"). Print them with logtool::printVerdicts.
std::vector<logtool::Verdict> judgeSweep(const std::vector<HitResult>& runs);

// One CSV row per run (header first): option, goal, errors, lambda_h, speeds, bound samples by
// kind, fallbacks, the lambda_h range along the approach, pad tilt, launch angle, the robot's
// impacts on the table, and the vision columns (the true start, the aim and result estimates'
// errors, the box error as seen).
void writeRunsCsv(std::ostream& out, const std::vector<HitResult>& runs);

}  // namespace jolt::hitting_experiment
