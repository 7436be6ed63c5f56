// Helpers shared by the distance-CBF kinds (collision, self_collision); private to the kinds.
#pragma once

#include <string>
#include <vector>

#include "jolt/control/kinds/collision_avoidance.h"
#include "jolt/model/algorithms.h"

namespace jolt::control::distance_rows {

inline void validateCollisionSettings(const model::Model& model,
                                      const std::vector<RobotCapsule>& capsules,
                                      const CollisionGains& gains, const std::string& what) {
  if (!(gains.influence > gains.safety) || gains.safety < 0.0 || !std::isfinite(gains.influence)) {
    throw std::invalid_argument(what + ": need 0 <= safety < influence (finite), got safety " +
                                std::to_string(gains.safety) + ", influence " +
                                std::to_string(gains.influence));
  }
  if (!(gains.gain_distance > 0.0) || !(gains.gain_velocity > 0.0)) {
    throw std::invalid_argument(what + ": gains must be > 0");
  }
  for (const RobotCapsule& capsule : capsules) {
    if (capsule.frame < 0 || capsule.frame >= static_cast<int>(model.frames().size())) {
      throw std::invalid_argument(what + " capsule '" + capsule.name + "': bad frame index");
    }
    collision::validate(collision::Capsule{capsule.a, capsule.b, capsule.radius},
                        what + " capsule '" + capsule.name + "'");
  }
}

// n^T v_p of a point p fixed to a frame (origin o, spatial velocity [v; w]) as a row over qd:
// v_p = v_o + w x r, r = p - o, so n^T v_p = n^T v_o + (r x n)^T w. `normal_bias` gets the
// matching n^T Jdot_p qd = n^T (a_o + alpha x r + w x (w x r)) at qdd = 0.
template <typename Row>
inline void pointNormalRow(const model::Matrix6Xd& jacobian, const model::Vector6d& velocity,
                           const model::Vector6d& bias, const Eigen::Vector3d& r,
                           const Eigen::Vector3d& n, Row&& row, double* normal_bias) {
  const Eigen::Vector3d r_cross_n = r.cross(n);
  // noalias: a sum of products is otherwise evaluated into a heap temporary row first.
  row.noalias() =
      n.transpose() * jacobian.topRows<3>() + r_cross_n.transpose() * jacobian.bottomRows<3>();
  const Eigen::Vector3d w = velocity.tail<3>();
  *normal_bias = n.dot(bias.head<3>()) + r_cross_n.dot(bias.tail<3>()) + n.dot(w.cross(w.cross(r)));
}

}  // namespace jolt::control::distance_rows
