// The constraint library (seed 000 section 3 eqs. (19)-(25), design "The QP controller"). All
// act on x = [qdd; lambda] with the control period dt as the one-step horizon.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "jolt/collision/distance.h"
#include "jolt/control/constraint.h"

namespace jolt::control {

// Names "<prefix>[<joint name>]" for every joint of the model.
std::vector<std::string> jointRowNames(const model::Model& model, const std::string& prefix);

// Joint position limits as a velocity damper (seed 000 eqs. (19), (20)) integrated one step:
//   qd+ + alpha (q+ - q_max') <= 0,   qd+ + alpha (q+ - q_min') >= 0,
//   qd+ = qd + dt qdd,  q+ = q + dt qd + dt^2/2 qdd,  q_max' = q_max - margin, q_min' = q_min +
//   margin. The damper lets a joint approach its limit no faster than alpha * distance, so it
//   brakes exponentially; with alpha <= qdd_max / qd_max the braking stays within the
//   acceleration limits. The bound is never tighter than the largest deceleration
//   `max_deceleration` (the hardware limit): if a disturbance leaves the joint faster than the
//   damper allows, the joint brakes at full deceleration instead of making the QP infeasible.
// Bounds on qdd, named joint_position[<joint>].
class JointPositionLimit : public Constraint {
 public:
  JointPositionLimit(const model::Model& model, double margin, double gain,
                     const Eigen::VectorXd& max_deceleration);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

 private:
  Eigen::VectorXd q_min_, q_max_, max_deceleration_;
  double gain_;
  std::vector<std::string> bound_names_;
};

// Joint velocity limits one step ahead (seed 000 eq. (22)): |qd + dt qdd| <= scale * qd_max,
// clamped to the largest deceleration like JointPositionLimit. Bounds joint_velocity[<joint>].
class JointVelocityLimit : public Constraint {
 public:
  JointVelocityLimit(const model::Model& model, const Eigen::VectorXd& velocity_limits,
                     const Eigen::VectorXd& max_deceleration);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

 private:
  Eigen::VectorXd velocity_limits_, max_deceleration_;
  std::vector<std::string> bound_names_;
};

// |qdd| <= limits (seed 000 eq. (23)). Bounds joint_acceleration[<joint>].
class JointAccelerationLimit : public Constraint {
 public:
  JointAccelerationLimit(const model::Model& model, const Eigen::VectorXd& limits);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

 private:
  Eigen::VectorXd limits_;
  std::vector<std::string> bound_names_;
};

// Torque limits (seed 000 eq. (24)) on tau = M qdd + h - Jc^T G lambda:
//   -tau_max <= M qdd - Jc^T G lambda + h <= tau_max.   Rows torque[<joint>].
class TorqueLimit : public Constraint {
 public:
  TorqueLimit(const model::Model& model, const Eigen::VectorXd& torque_limits);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

 private:
  Eigen::VectorXd torque_limits_;
};

// Torque rate relative to the previous command: |tau - tau_prev| <= rate * dt. Rows
// torque_rate[<joint>]; inactive until a previous torque exists. Relaxable by default.
class TorqueRateLimit : public Constraint {
 public:
  TorqueRateLimit(const model::Model& model, const Eigen::VectorXd& rate_limits);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

 private:
  Eigen::VectorXd rate_limits_;
};

// A robot capsule fixed to a model frame (frame coordinates).
struct RobotCapsule {
  std::string name;  // for row names, usually the link name
  int frame = -1;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

// A scene obstacle. Its pose may change at run time (OBJECT_POSE).
struct Obstacle {
  enum class Kind { kSphere, kCapsule, kBox, kHalfSpace };
  std::string name;
  Kind kind = Kind::kSphere;
  collision::Sphere sphere;
  collision::Capsule capsule;
  collision::Box box;
  collision::HalfSpace half_space;
};

struct CollisionGains {
  double influence = 0.1;      // rows are active when d < influence [m]
  double safety = 0.02;        // d_safe [m]
  double gain_distance = 100;  // k2 [1/s^2]
  double gain_velocity = 20;   // k1 [1/s]
};

// Distance CBF for every (capsule, obstacle) pair not ignored, second order because the
// decision variable is qdd (seed 000 eq. (25) applied to h = d - d_safe, differentiated once
// more):   d_ddot + k1 d_dot + k2 (d - d_safe) >= 0,
// with d_dot = n^T J_p qd, d_ddot = n^T (J_p qdd + Jdot_p qd) (n: unit normal from the obstacle,
// p: the closest point on the capsule, fixed to its link for the step; the obstacle is static
// over one step and the rotation of n is neglected). k1 = 2 sqrt(k2) is critically damped.
// Rows collision[<capsule>-<obstacle>], inactive beyond the influence distance.
class CollisionAvoidance : public Constraint {
 public:
  CollisionAvoidance(const model::Model& model, std::vector<RobotCapsule> capsules,
                     std::vector<Obstacle> obstacles, CollisionGains gains,
                     const std::vector<std::pair<std::string, std::string>>& ignored_pairs);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

  // Moves an obstacle (world pose of its origin: sphere centre, box pose, capsule midpoint).
  // Returns false if no obstacle has that name.
  bool setObstaclePose(const std::string& name, const Eigen::Isometry3d& pose);
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  const std::vector<RobotCapsule>& capsules() const { return capsules_; }

  // Smallest signed distance over all pairs at the last update (+inf if none within influence)
  // and the world capsule of capsule i at the last update.
  double minimumDistance() const { return minimum_distance_; }
  collision::Capsule worldCapsule(const model::Model& model, const model::Data& data,
                                  int capsule) const;

 private:
  struct Pair {
    int capsule, obstacle;
  };
  std::vector<RobotCapsule> capsules_;
  std::vector<Obstacle> obstacles_;
  CollisionGains gains_;
  std::vector<Pair> pairs_;
  model::Matrix6Xd frame_jacobian_;
  double minimum_distance_ = kInfinity;
};

// Self-collision: the same second-order distance CBF as CollisionAvoidance (seed 000 §2 eq. (25)
// applied to h = d - d_safe and differentiated once more, since the variable is qdd) for pairs of
// robot capsules, where BOTH capsules move:
//   d_ddot + k1 d_dot + k2 (d - d_safe) >= 0,
//   d_dot  = n^T (J_pa - J_pb) qd,
//   d_ddot = n^T ((J_pa - J_pb) qdd + Jdot_pa qd - Jdot_pb qd),
// with n the unit normal from capsule b to capsule a and pa, pb the two closest points, each
// fixed to its link for the step (closed-form segment-segment distance). As for the obstacles the
// rotation of n is neglected; for convex shapes that term (|relative tangential velocity|^2 over
// the centre distance) is >= 0, so neglecting it is conservative. A capsule on a fixed frame
// (e.g. the base) has J = 0. Pairs are listed explicitly (adjacent links always overlap and are
// not listed; see configs/panda_reach.yaml). Rows self_collision[<a>-<b>], inactive beyond the
// influence distance.
class SelfCollisionAvoidance : public Constraint {
 public:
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

// Distance between a capsule and an obstacle of any kind.
collision::DistanceResult obstacleDistance(const collision::Capsule& capsule,
                                           const Obstacle& obstacle, double influence);

// Friction cones of the established contacts: lambda >= 0 (bounds friction_cone[<contact>]),
// and a normal-force ceiling sum(lambda_c) <= max_normal_force (row contact_force[<contact>]);
// plus "the contact point does not accelerate" Jc qdd + Jdot_c qd = 0 (rows
// contact[<contact>].x/y/z), which keeps the contact established while it pushes.
class ContactConstraint : public Constraint {
 public:
  ContactConstraint(const model::Model& model, std::vector<ContactPoint> points);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;
  const std::vector<ContactPoint>& points() const { return points_; }

 private:
  std::vector<ContactPoint> points_;
  std::vector<std::string> bound_names_;
};

}  // namespace jolt::control
