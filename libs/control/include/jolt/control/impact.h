// Impact model and impact-aware constraints (design "Impact-aware constraints", seed 000 §2,
// seed 004 "Predict state jumps as symbolic expressions of qdd"). docs/impact.md has the
// derivation, the calibrated restitution of the simulator scene and the test list.
//
// One-step-ahead prediction: assume the expected contact happens at the end of this control
// cycle. With J the 3 x nv translational Jacobian of the contact frame (world-aligned) and dt
// the control period, every post-impact quantity is affine in the decision variable qdd:
//
//   v-   = J (qd + dt qdd) + dt Jdot qd                    pre-impact contact velocity
//   dv   = -(1 + e) n n^T v-                                 velocity jump (seed 004 P_Delta)
//   I    = Lambda dv,  Lambda = (J M^-1 J^T)^-1              impulse on the robot
//   dqd  = M^-1 J^T I = M^-1 J^T Lambda dv                   joint velocity jump
//   F    = I / delta_t                                       average impulsive force
//   dtau = J^T F                                             joint torque jump
//
// so the constraints "post-impact state within bounds" stay linear (seed 004: "State jump =
// D qdd"). n is the unit contact normal in world coordinates pointing from the surface
// towards the robot (the direction the impulse pushes the robot); n^T v- < 0 while approaching.
// Lambda dv is the sticking 3D impulse of the design (tangential contact velocity unchanged);
// ImpulseModel::kFrictionless keeps the impulse along n (I = n m_n dv_n, m_n = 1/(n^T Lambda^-1
// n), the effective mass of model::effectiveMass).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "jolt/control/constraint.h"

namespace jolt::control {

enum class ImpulseModel {
  kSticking,      // I = Lambda dv: the contact point keeps its tangential velocity
  kFrictionless,  // I = n (n^T Lambda^-1 n)^-1 n^T dv: impulse along the normal only
};

// One expected contact of the scenario (config `impact.contacts[]`, docs/impact.md).
struct ExpectedContact {
  std::string name;
  int frame = -1;                                           // model frame of the contact point
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();        // unit, world, surface -> robot
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();  // a point of the contact surface
  double restitution = 0.16;                                // e in [0, 1]
  double impact_duration = 0.01;                            // delta_t [s], > 0
  // The frame is in the impact zone while its signed distance to the surface plane
  // n^T (p - surface_point) is below this [m]; the constraints are relaxed outside.
  double zone_distance = 0.05;
  double max_impulsive_force = kInfinity;  // F_max on n^T F [N]
  ImpulseModel impulse_model = ImpulseModel::kSticking;
};

// Validates an expected contact against a model: std::invalid_argument naming the contact and
// the field (frame out of range, non-unit or non-finite normal, e outside [0, 1], delta_t <= 0,
// negative zone distance or force bound).
void validateExpectedContact(const model::Model& model, const ExpectedContact& contact);

// y = linear * qdd + offset.
struct AffineMap {
  Eigen::MatrixXd linear;
  Eigen::VectorXd offset;
  Eigen::VectorXd evaluate(const Eigen::Ref<const Eigen::VectorXd>& qdd) const {
    return linear * qdd + offset;
  }
  void resize(int rows, int nv) {
    linear.setZero(rows, nv);
    offset.setZero(rows);
  }
};

// The affine maps of one expected contact at the current state (all in world coordinates).
struct ImpactMaps {
  AffineMap contact_velocity_before;    // v-, 3 rows
  AffineMap velocity_jump;              // dv, 3 rows
  AffineMap impulse;                    // I [N s], 3 rows
  AffineMap impulsive_force;            // F = I / delta_t [N], 3 rows
  AffineMap joint_velocity_jump;        // dqd [rad/s], nv rows
  AffineMap joint_velocity_after;       // qd + dt qdd + dqd, nv rows
  AffineMap torque_jump;                // dtau = J^T F [Nm], nv rows
  Eigen::Matrix3d contact_inertia;      // Lambda = (J M^-1 J^T)^-1 (translational)
  double surface_distance = kInfinity;  // n^T (p - surface_point) [m]
  bool in_impact_zone = false;
};

class ImpactModel {
 public:
  ImpactModel(const model::Model& model, ExpectedContact contact);

  // Recomputes the maps from `data` (model::update()d at (q, qd): FK, M factorisation) with
  // the one-step horizon dt (dt = 0 gives the jump for the current velocity, v- = J qd).
  // Uses solveM for M^-1 J^T; Lambda is the inverse of J (M^-1 J^T) (equal to
  // model::operationalSpaceInertia on the 3 translational rows, which needs a mutable Data).
  // Throws std::runtime_error at a translational singularity (kTaskRankTolerance).
  void update(const model::Data& data, double dt);

  const ExpectedContact& contact() const { return contact_; }
  const ImpactMaps& maps() const { return maps_; }
  // The 3 x nv translational Jacobian of the contact frame at the last update.
  const model::Matrix3Xd& contactJacobian() const { return jacobian_; }

 private:
  const model::Model& model_;
  ExpectedContact contact_;
  ImpactMaps maps_;
  model::Matrix6Xd frame_jacobian_;
  model::Matrix3Xd jacobian_;
  Eigen::MatrixXd minv_jt_;  // M^-1 J^T, nv x 3
};

// Hardware bounds the post-impact state must respect (config `impact.bounds`).
struct ImpactBounds {
  Eigen::VectorXd joint_velocity;  // qd_max [rad/s], > 0 per joint
  // Impact-resilience torque bounds [Nm]: resilience fraction x effort limits.
  Eigen::VectorXd torque;
};

// Impact-aware constraints of one expected contact, active only while its frame is inside the
// impact zone (outside, the rows stay at -inf/+inf; the row count never changes). Rows over
// x = [qdd; lambda]:
//   post_impact_joint_velocity[<contact>:<joint>]:
//       -qd_max <= qd + dt qdd + dqd(qdd) <= qd_max
//   post_impact_torque[<contact>:<joint>]:
//       -tau_res <= M qdd + h - Jc^T G lambda + dtau(qdd) <= tau_res
//   impulsive_force[<contact>]:  n^T F(qdd) <= F_max  (omitted when F_max is infinite)
// The maps are linear in qdd only (seed 004); the established contacts' lambda enter the
// torque rows exactly as in TorqueLimit. TODO(impact): the impulse distribution among
// established support contacts (seed 004 IDQP) is not modelled: all of the impulse is taken by
// the robot's joints (conservative for fixed-base arms without support contacts).
class ImpactConstraint : public Constraint {
 public:
  ImpactConstraint(const model::Model& model, ExpectedContact contact, ImpactBounds bounds);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

  const ImpactModel& impactModel() const { return impact_model_; }
  bool active() const { return impact_model_.maps().in_impact_zone; }

 private:
  ImpactModel impact_model_;
  ImpactBounds bounds_;
  bool has_force_row_;
};

}  // namespace jolt::control
