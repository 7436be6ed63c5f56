// Kind `self_collision`: the distance CBF of kind `collision` (collision_avoidance.h) for pairs of
// robot capsules, where BOTH capsules move (seed 000 §2 eq. (25) applied to h = d - d_safe and
// differentiated once more, since the variable is qdd):
//   d_ddot + k1 d_dot + k2 (d - d_safe) >= 0,
//   d_dot  = n^T (J_pa - J_pb) qd,
//   d_ddot = n^T ((J_pa - J_pb) qdd + Jdot_pa qd - Jdot_pb qd),
// with n the unit normal from capsule b to capsule a and pa, pb the two closest points, each
// fixed to its link for the step (closed-form segment-segment distance). As for the obstacles the
// rotation of n is neglected; for convex shapes that term (|relative tangential velocity|^2 over
// the centre distance) is >= 0, so neglecting it is conservative. A capsule on a fixed frame
// (e.g. the base) has J = 0. Pairs are listed explicitly (adjacent links always overlap and are
// not listed; see configs/robots/panda.yaml). Rows self_collision[<a>-<b>], inactive beyond the
// influence distance.
//
// YAML: self_collision: {influence, safety, gain_distance, gain_velocity (as collision),
// capsules: extra capsules (default: the robot profile's fixed_capsules), pairs: [[a, b], ...]
// (default: the robot profile's self_collision_pairs)}; the robot's link capsules take part too.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/constraint.h"
#include "jolt/control/kinds/collision_avoidance.h"

namespace jolt::control {

struct SelfCollisionAvoidanceConfig {
  CollisionGainsConfig gains;
  std::optional<std::vector<model::CapsuleSpec>> capsules;  // extra; default: robot fixed_capsules
  std::optional<std::vector<std::pair<std::string, std::string>>> pairs;  // default: the robot's

  void Serialize(config::Archive* a) {
    gains.Serialize(a);
    a->Visit("capsules", &capsules);
    a->Visit("pairs", &pairs);
  }
};

class SelfCollisionAvoidance : public Constraint {
 public:
  static constexpr const char* kType = "self_collision";

  SelfCollisionAvoidance(const model::Model& model, std::vector<RobotCapsule> capsules,
                         CollisionGains gains,
                         const std::vector<std::pair<std::string, std::string>>& pairs);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

  const std::vector<RobotCapsule>& capsules() const { return capsules_; }
  const CollisionGains& gains() const { return gains_; }
  // The capsule indices (a, b) of pair i, in the order of the rows.
  std::pair<int, int> pair(int i) const { return {pairs_[i].a, pairs_[i].b}; }
  // Smallest signed distance over all pairs at the last update (+inf if none within influence),
  // and the distance of pair i (+inf beyond the influence distance).
  double minimumDistance() const { return minimum_distance_; }
  double pairDistance(int i) const { return pair_distance_[i]; }
  collision::Capsule worldCapsule(const model::Model& model, const model::Data& data,
                                  int capsule) const;

 private:
  struct Pair {
    int a, b;
  };
  // Per model frame carrying a capsule, evaluated lazily once per update.
  struct FrameState {
    int frame = -1;
    bool posed = false, differentiated = false;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    model::Matrix6Xd jacobian;
    model::Vector6d velocity = model::Vector6d::Zero(), bias = model::Vector6d::Zero();
  };
  FrameState& posed(const model::Model& model, const model::Data& data, int capsule);
  void differentiate(const model::Model& model, const model::Data& data, FrameState& state);

  std::vector<RobotCapsule> capsules_;
  CollisionGains gains_;
  std::vector<Pair> pairs_;
  std::vector<int> frame_slot_;  // capsule -> frames_ index
  std::vector<FrameState> frames_;
  std::vector<collision::Capsule> world_;  // world capsules of the current update
  std::vector<char> placed_;               // world_[c] is current (no allocation per cycle)
  Eigen::RowVectorXd row_b_;
  std::vector<double> pair_distance_;
  double minimum_distance_ = kInfinity;
};

}  // namespace jolt::control
