// Inverse kinematics of one frame: damped least squares (Levenberg-Marquardt style) on the 6D
// pose error, with a null-space pull towards a preferred posture and joint limits kept with a
// margin. For joint-space goals computed once (e.g. a posture to move to before a Cartesian
// approach, from an object pose seen by the camera), not for the 1 kHz loop.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "jolt/model/model.h"

namespace jolt::model {

struct InverseKinematicsOptions {
  int max_iterations = 300;
  double position_tolerance = 1e-4;     // [m]
  double orientation_tolerance = 1e-3;  // [rad]
  double damping = 1e-2;                // lambda of (J J^T + lambda^2 I), [m] / [rad] scale
  double limit_margin = 0.05;           // [rad] kept from every finite joint limit
  double posture_gain = 0.1;            // null-space pull towards the preferred posture
};

struct InverseKinematicsResult {
  Eigen::VectorXd q;
  bool converged = false;
  double position_error = 0;     // [m]
  double orientation_error = 0;  // [rad]
  int iterations = 0;
};

// Joint positions that put `frame` at `target` (world), starting from `q_start`, preferring
// `q_preferred` in the null space (both nv). std::invalid_argument on a bad frame index, wrong
// sizes or non-finite input, naming the quantity.
InverseKinematicsResult inverseKinematics(const Model& model, int frame,
                                          const Eigen::Isometry3d& target,
                                          const Eigen::Ref<const Eigen::VectorXd>& q_start,
                                          const Eigen::Ref<const Eigen::VectorXd>& q_preferred,
                                          const InverseKinematicsOptions& options = {});

}  // namespace jolt::model
