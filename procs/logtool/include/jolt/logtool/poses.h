// Derived poses of a run (`jolt-log poses`): what the log implies but does not carry.
//
// ee_pose.csv, one row per ROBOT_STATE (a re-published lock-step state, same seq and utime as
// the one before, is one row):
//   log_utime, phase, utime, seq, x, y, z, qw, qx, qy, qz
// the world pose of the end-effector frame by forward kinematics of the logged q with the run's
// robot model (the scenario's robot profile / controller.robot_urdf: the controller's own
// model, control::scenarioRobotFromConfig), position [m], orientation a unit quaternion (w, x,
// y, z), frame to world. phase: the sequencer phase of the last CONTROL_STATUS logged before the
// row (empty before the first), as in export.
//
// objects.csv, one row per OBJECT_POSE (the vision estimate) against SIM_TRUTH (the simulator's
// pose of the same object at the image's time):
//   log_utime, phase, object, camera, status, num_tags, quality, utime (the image's),
//   est_x, est_y, est_z, est_qw, est_qx, est_qy, est_qz, truth_utime,
//   truth_x, truth_y, truth_z, truth_qw, truth_qx, truth_qy, truth_qz,
//   position_error_m, angle_error_deg
// truth: the latest SIM_TRUTH sample of the object at or before the image time (in lock-step the
// sample of that very step, which the verdicts use too); the estimate's columns and the errors are
// empty unless status is OK, the truth's and the errors when no truth sample precedes the image.
// position_error_m = |p_est - p_truth|; angle_error_deg = the angle of R_est^T R_truth [deg].
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/logtool/log_files.h"

namespace jolt::logtool {

struct PosesResult {
  std::string frame;           // the end-effector frame used
  std::string ee_csv;          // OUT/ee_pose.csv
  std::string objects_csv;     // OUT/objects.csv
  int64_t states = 0;          // ee_pose.csv rows
  int64_t skipped_states = 0;  // states whose q does not fit the model (size, non-finite)
  int64_t estimates = 0;       // objects.csv rows
  int64_t compared = 0;        // estimates with status OK and a truth sample
  double max_position_error_m = 0.0;
  double max_angle_error_deg = 0.0;
};

// Writes OUT/ee_pose.csv and OUT/objects.csv (creating OUT). `frame`: the end-effector frame of
// the model; "" takes the frame of the controller's first pose target in the log
// (CONTROL_STATUS pose_targets, e.g. panda_contact for ee_pose). Throws config::ConfigError on a
// bad scenario, std::invalid_argument naming the frame (and the model's frames) if it is unknown
// or none is given and the log has no pose target, std::runtime_error if the log has no
// ROBOT_STATE or a file cannot be written. Malformed events are skipped and counted in `health`.
PosesResult exportPoses(const std::vector<std::string>& files, const config::Node& scenario,
                        const std::string& out_dir, const std::string& frame = "",
                        LogHealth* health = nullptr);

}  // namespace jolt::logtool
