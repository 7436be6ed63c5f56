// Impact model and impact-aware constraints (design "Impact-aware constraints", seed 000 §2,
// seed 004 "Predict state jumps as symbolic expressions of qdd"). docs/impact.md has the
// derivation, the calibrated restitution of the simulator scene and the test list.
//
// One-step-ahead prediction: assume the expected contact happens at the end of this control
// cycle. With J the 3 x nv translational Jacobian of the contact point (world-aligned) and dt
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
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "jolt/control/constraint.h"
#include "jolt/control/context.h"

namespace jolt::control {

enum class ImpulseModel {
  kSticking,      // I = Lambda dv: the contact point keeps its tangential velocity
  kFrictionless,  // I = n (n^T Lambda^-1 n)^-1 n^T dv: impulse along the normal only
};

// One expected contact of the scenario (config `impact.contacts[]`, docs/impact.md).
struct ExpectedContact {
  std::string name;
  int frame = -1;  // model frame the contact point is attached to
  // The contact point in `frame` coordinates (default: the frame origin), e.g. the corner of
  // a tilted pad that touches first: the point-contact model only fits a point or edge contact
  // (docs/impact.md: a face-on pad also stops the hand's rotation).
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();        // unit, world, surface -> robot
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();  // a point of the contact surface
  double restitution = 0.16;                                // e in [0, 1]
  double impact_duration = 0.01;                            // delta_t [s], > 0
  // The frame is in the impact zone while its signed distance to the surface plane
  // n^T (p - surface_point) is below this [m]; the constraints are relaxed outside.
  double zone_distance = 0.05;
  double max_impulsive_force = kInfinity;  // F_max on n^T F [N]
  ImpulseModel impulse_model = ImpulseModel::kSticking;
  // Horizon h of the prediction v- = J (qd + h qdd) + h Jdot qd used by ImpactConstraint
  // [s]; 0: the control period (seed 004's one-step-ahead prediction). With h < delta_t,
  // braking (qdd against qd) raises the torque row (its M qdd grows faster than the predicted
  // jump J^T Lambda dv / delta_t falls): a velocity at the cap whose cap shrinks as the arm
  // moves (effective mass) makes the QP infeasible. h > delta_t lets braking lower the row.
  double prediction_horizon = 0.0;
  // Braking envelope outside the zone [m/s^2] (0: off). The normal approach speed at distance d
  // is kept below sqrt(v_cap^2 + 2 a (d - zone_distance)), v_cap the speed whose impact the
  // torque and force rows afford at the current configuration (x kApproachCapMargin), so a short
  // zone can be entered fast-but-brakeable instead of spanning the whole approach.
  double approach_deceleration = 0.0;
  // Mass of a free object at rest that the contact strikes [kg] (infinite: a rigid, fixed
  // surface). Finite: the two-body impact along n (issue 20, hitting a box), the robot's jump
  // is dv = -(1 + e) m / (m + m_n) n n^T v-, m_n = (n^T Lambda^-1 n)^-1 its effective mass
  // along n (exact for a frictionless contact; with kSticking the impulse Lambda dv of that
  // scaled normal jump). Not combined with established supports (validated).
  double object_mass = kInfinity;
};

// Margin on the estimated affordable contact speed of the braking envelope (the cap changes
// with the configuration between the estimate and the zone entry).
inline constexpr double kApproachCapMargin = 0.9;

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
  AffineMap torque_jump;                // dtau = J^T F [Nm], nv rows (+ supports' Js^T Fs)
  AffineMap support_impulses;           // impulses on the robot at the supports, 3 per support
  Eigen::Matrix3d contact_inertia;      // Lambda = (J M^-1 J^T)^-1 (translational)
  double surface_distance = kInfinity;  // n^T (p - surface_point) [m]
  bool in_impact_zone = false;
  // Per unit normal approach speed s (v- = -s n, qdd = 0): torque jump and normal force.
  Eigen::VectorXd torque_jump_per_speed;  // J^T I(s = 1) / delta_t [Nm / (m/s)]
  double normal_force_per_speed = 0.0;    // n^T F(s = 1) [N / (m/s)]
};

class ImpactModel {
 public:
  ImpactModel(const model::Model& model, ExpectedContact contact);

  // Recomputes the maps from `data` (model::update()d at (q, qd): FK, M factorisation) with
  // the one-step horizon dt (dt = 0 gives the jump for the current velocity, v- = J qd).
  // Uses solveM for M^-1 J^T; Lambda is the inverse of J (M^-1 J^T) (equal to
  // model::operationalSpaceInertia on the 3 translational rows, which needs a mutable Data).
  // Throws std::runtime_error at a translational singularity (kTaskRankTolerance).
  // `supports`: established contacts that keep their velocity through the impact and share
  // the impulse (seed 004 impulse distribution; see distributeImpulse); empty: all of the
  // impulse goes through the robot's joints.
  void update(const model::Data& data, double dt,
              const std::vector<EstablishedContact>& supports = {});

  const ExpectedContact& contact() const { return contact_; }
  // Moves the contact surface (world point and unit normal, surface -> robot), e.g. to the face
  // of an object seen by the camera. std::invalid_argument on a non-finite point or normal, or
  // a zero normal (normalised otherwise).
  void setSurface(const Eigen::Vector3d& surface_point, const Eigen::Vector3d& normal);
  const ImpactMaps& maps() const { return maps_; }
  // The 3 x nv translational Jacobian of the contact point at the last update.
  const model::Matrix3Xd& contactJacobian() const { return jacobian_; }
  // Jdot qd of the contact point at the last update.
  const Eigen::Vector3d& contactJdotQd() const { return jdot_qd_; }

 private:
  // The stacked impact + support solution (supports non-empty): impulse_matrix_,
  // generalized_impulse_, joint_jump_matrix_ and maps_.support_impulses.
  void distributeImpulse(const model::Data& data, const std::vector<EstablishedContact>& supports);

  const model::Model& model_;
  ExpectedContact contact_;
  ImpactMaps maps_;
  model::Matrix6Xd frame_jacobian_;
  model::Matrix3Xd jacobian_;
  Eigen::MatrixXd minv_jt_;  // M^-1 J^T, nv x 3
  Eigen::Vector3d jdot_qd_ = Eigen::Vector3d::Zero();
  // Per unit velocity jump dv: impulse on the robot at the contact (3 x 3), generalized
  // impulse Jc^T Ibar (nv x 3) and joint velocity jump (nv x 3).
  Eigen::Matrix3d impulse_matrix_;
  Eigen::MatrixXd generalized_impulse_, joint_jump_matrix_;
  Eigen::MatrixXd stacked_jacobian_, stacked_minv_jt_;  // with supports
};

}  // namespace jolt::control
