// Simultaneous impact prediction: K expected contacts that close in the same control cycle,
// each against a fixed surface or against one shared free rigid object, in ONE prediction
// (issue 18; seed 004 "impulse distribution" with several impacting contacts, "State jump =
// D qdd"; seed 000 §5.2 dual-arm grab). docs/impact.md "Simultaneous impacts" has the
// derivation, the MuJoCo comparison and its measured errors.
//
// Problem. A fixed-base robot (nv joints, mass matrix M) and optionally one free rigid object
// (6 DoF: mass m, inertia I_c about its centre of mass c, orientation R, twist nu = [v_c; w])
// meet at K point contacts in the same instant. One-step-ahead prediction as ImpactModel: the
// contacts close at the end of this cycle, so with dt the horizon and J_k the 3 x nv
// translational Jacobian of the robot's contact point p_k (frame origin + R_frame offset_k):
//
//   v_k-  = J_k (qd + dt qdd) + dt Jdot_k qd           robot contact point velocity, world
//   u_k   = G_k nu,  G_k = [I3, -[p_k - c]x]            object point velocity (0: fixed surface)
//   g_k-  = n_k^T (v_k- - u_k)                          relative normal velocity (< 0: closing)
//
// n_k: unit world normal pointing from the surface (or the object) towards the robot, the
// direction the impulse pushes the robot. Impulse I_k [N s] acts on the robot at p_k and -I_k
// on the object at p_k (equal and opposite). Impulse model (one for all contacts):
//   kFrictionless: I_k = n_k lambda_k, one unknown per contact (S_k = n_k^T);
//   kSticking:     I_k in R^3, the relative tangential velocity is kept (S_k = I3).
// Unknowns lambda = [lambda_1; ...; lambda_K] (K or 3K rows). The velocity jumps
//
//   dqd = M^-1 sum_k J_k^T I_k,    dnu = -M_o^-1 sum_{k on object} G_k^T I_k,
//   M_o = diag(m I3, R I_c R^T),
//
// change the contact coordinates S_k (v_k - u_k) by W lambda, with the Delassus matrix
//
//   W = S (J M^-1 J^T + G M_o^-1 G^T) S^T     (m x m, SPD: couples the contacts through the
//                                             robot's tree and through the object),
//
// J, G the stacked 3K x nv / 3K x 6 Jacobians (G rows zero for fixed-surface contacts), S the
// block-diagonal selection. Newton restitution on every contact at once:
//
//   S_k dv_rel,k = -(1 + e_k) S_k n_k n_k^T v_rel,k-    =>   lambda = W^-1 T v_rel-
//
// T = blockdiag(-(1 + e_k) S_k n_k n_k^T). With v_rel- affine in qdd, every output is affine in
// qdd (seed 004 "State jump = D qdd"):
//
//   impulse I = S^T lambda,  F_k = I_k / delta_t_k,  dtau = sum_k J_k^T F_k,
//   dqd = M^-1 J^T I,  qd+ = qd + dt qdd + dqd,  nu+ = nu + dnu.
//
// K = 1 against a fixed surface is ImpactModel (both impulse models); K = 1 frictionless against
// an object struck along a line through its centre (n_k parallel to p_k - c) is ImpactModel's
// two-body object_mass impact (tested).
//
// Active set (the assumption): all K contacts close in the same cycle and stay closed through
// the impulsive phase. The model solves the equality system above, not the complementarity
// problem (LCP): when a solved normal impulse n_k^T I_k comes out negative the contact would
// pull (it separates in the true impact, the others carry more) and the prediction for that
// active set is not physical. This is REPORTED, never hidden: ContactStatus::pulling at the
// state of update() (qdd = 0) and pullingAt(qdd) for a chosen qdd; the caller may also impose
// normal_impulse >= 0 as QP rows (affine in qdd). A contact whose g_k- > 0 (separating at qdd =
// 0) is flagged `separating`: no impact follows on it, the caller should leave it out.
//
// Units: SI (m, s, kg, N s for impulses, N, Nm, rad/s); every vector in world coordinates;
// the object's twist is [linear velocity of its centre of mass; angular velocity], world.
//
// Allocation: every matrix is sized at construction (K, nv and the impulse model are fixed);
// update(), setObjectState(), setContactNormal() and pullingAt() do not allocate except on their
// error paths (update, setObjectState and pullingAt counted with tests/common's counting
// allocator: test_control_allocation TheSimultaneousImpactUpdateDoesNotAllocate).
// Measured against MuJoCo (two pads on a free 2 kg box, 0.2-0.6 m/s): docs/impact.md.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "jolt/control/impact_model.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::control {

// One expected contact of a simultaneous impact.
struct SimultaneousContact {
  std::string name;
  int frame = -1;                                     // robot model frame of the contact point
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();   // contact point in `frame` coordinates [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, world, surface/object -> robot
  double restitution = 0.2;                           // e in [0, 1]
  double impact_duration = 0.007;                     // delta_t [s], > 0
  bool on_object = false;  // true: against the free object; false: a fixed, rigid surface
};

// The free rigid object the `on_object` contacts strike.
struct FreeObject {
  double mass = 1.0;                                       // m [kg], > 0
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity();   // I_c about the COM, body axes [kg m^2]
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // COM frame: body -> world
  // [v_c; w] before the impact, world (linear velocity of the COM) [m/s, rad/s].
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();
};

// Inertia of a solid cuboid of edge lengths `size` about its centre, body axes (m/12 (b^2 +
// c^2), ...).
Eigen::Matrix3d cuboidInertia(double mass, const Eigen::Vector3d& size);

// The affine maps of one prediction (all y = linear qdd + offset, world coordinates).
struct SimultaneousImpactMaps {
  AffineMap contact_velocity_before;  // v_k-, 3K rows (robot contact points)
  AffineMap normal_velocity_before;   // g_k- = n_k^T (v_k- - u_k), K rows
  AffineMap impulse;                  // I_k on the robot [N s], 3K rows
  AffineMap normal_impulse;           // n_k^T I_k [N s], K rows (>= 0 for a physical solution)
  AffineMap impulsive_force;          // F_k = I_k / delta_t_k [N], 3K rows
  AffineMap joint_velocity_jump;      // dqd [rad/s], nv rows
  AffineMap joint_velocity_after;     // qd + dt qdd + dqd, nv rows
  AffineMap torque_jump;              // dtau = sum_k J_k^T F_k [Nm], nv rows
  AffineMap object_twist_jump;        // dnu, 6 rows (zero without object contacts)
  AffineMap object_twist_after;       // nu + dnu, 6 rows
  AffineMap normal_velocity_after;    // g_k+ = g_k- + n_k^T (J_k dqd - G_k dnu), K rows
  Eigen::MatrixXd delassus;           // W (K x K or 3K x 3K)
  Eigen::MatrixXd contact_points;     // p_k, 3 x K, world [m]
};

// What the last update() found per contact (at qdd = 0).
struct ContactStatus {
  bool separating = false;  // g_k- > 0: the contact opens, no impact on it
  bool pulling = false;     // n_k^T I_k < 0: the active-set assumption fails (see the header)
};

class SimultaneousImpactModel {
 public:
  // std::invalid_argument naming the contact and the field: no contacts, frame out of range,
  // non-finite offset, non-unit or non-finite normal, e outside [0, 1], delta_t <= 0 or not
  // finite, duplicate names; object mass <= 0, inertia not symmetric positive definite or not
  // finite, non-finite pose or twist (only checked when a contact is `on_object`).
  SimultaneousImpactModel(const model::Model& model, std::vector<SimultaneousContact> contacts,
                          ImpulseModel impulse_model = ImpulseModel::kFrictionless,
                          const FreeObject& object = FreeObject{});

  // Recomputes the maps from `data` (model::update()d at (q, qd): FK, velocities, M factor)
  // with the horizon dt >= 0 (0: the jump for the current velocity, v- = J qd).
  // std::invalid_argument on a bad dt; std::runtime_error when W is singular (dependent
  // contacts, e.g. two contacts at one point, or a translational singularity of the arm).
  void update(const model::Data& data, double dt);

  // The object's pose and twist before the impact (e.g. from perception); validated as in the
  // constructor. Takes effect at the next update().
  void setObjectState(const Eigen::Isometry3d& pose, const Eigen::Matrix<double, 6, 1>& twist);
  // A contact's world normal (normalised; std::invalid_argument if zero or non-finite).
  void setContactNormal(int contact, const Eigen::Vector3d& normal);

  // True when some contact's normal impulse at `qdd` (maps of the last update) is negative
  // (< -tolerance [N s]); `pulling` (size K, may be null) gets the per-contact flags.
  bool pullingAt(const Eigen::Ref<const Eigen::VectorXd>& qdd, double tolerance,
                 std::vector<bool>* pulling) const;

  const SimultaneousImpactMaps& maps() const { return maps_; }
  const std::vector<ContactStatus>& status() const { return status_; }
  const std::vector<SimultaneousContact>& contacts() const { return contacts_; }
  const FreeObject& object() const { return object_; }
  ImpulseModel impulseModel() const { return impulse_model_; }
  int numContacts() const { return static_cast<int>(contacts_.size()); }
  // Rows of lambda per contact: 1 (frictionless) or 3 (sticking).
  int rowsPerContact() const { return impulse_model_ == ImpulseModel::kSticking ? 3 : 1; }
  // The stacked 3K x nv contact Jacobian and 3K x 6 object Jacobian G of the last update.
  const Eigen::MatrixXd& contactJacobian() const { return jacobian_; }
  const Eigen::MatrixXd& objectJacobian() const { return object_jacobian_; }

 private:
  void validateObject(const FreeObject& object) const;
  void computeKinematics(const model::Data& data, double dt);
  void solveImpulses(const model::Data& data);
  void propagate(const model::Data& data, double dt);

  const model::Model& model_;
  std::vector<SimultaneousContact> contacts_;
  ImpulseModel impulse_model_;
  FreeObject object_;
  bool has_object_contacts_ = false;
  Eigen::Matrix<double, 6, 6> object_inverse_inertia_;  // M_o^-1, world
  SimultaneousImpactMaps maps_;
  std::vector<ContactStatus> status_;

  // Scratch, sized at construction (m = rows of lambda).
  model::Matrix6Xd frame_jacobian_;
  Eigen::MatrixXd jacobian_;                  // J, 3K x nv
  Eigen::VectorXd jdot_qd_;                   // 3K
  Eigen::MatrixXd object_jacobian_;           // G, 3K x 6
  Eigen::MatrixXd selection_;                 // S, m x 3K
  Eigen::MatrixXd normals_;                   // N = blockdiag(n_k^T), K x 3K
  Eigen::MatrixXd target_;                    // T, m x 3K
  Eigen::MatrixXd selected_jacobian_;         // S J, m x nv
  Eigen::MatrixXd minv_selected_jacobian_t_;  // M^-1 J^T S^T, nv x m
  Eigen::MatrixXd selected_object_jacobian_;  // S G, m x 6
  Eigen::MatrixXd object_response_;           // M_o^-1 G^T S^T, 6 x m
  Eigen::MatrixXd impulse_gain_;              // W^-1 T, m x 3K
  Eigen::LDLT<Eigen::MatrixXd> delassus_factor_;
  AffineMap lambda_;                         // m rows
  AffineMap relative_velocity_;              // v_rel- = v- - u, 3K rows
  Eigen::MatrixXd point_change_;             // J dqd - G dnu per unit qdd, 3K x nv
  Eigen::VectorXd point_change_offset_;      // 3K
  mutable Eigen::VectorXd pulling_scratch_;  // K (pullingAt)
};

}  // namespace jolt::control
