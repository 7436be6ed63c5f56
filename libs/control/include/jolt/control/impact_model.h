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
//
// Robust rows (issue 21, docs/impact.md "Robust rows"): e, delta_t, the surface position and
// the normal are uncertain. For a fixed normal the jump is affine in (1 + e) (velocity rows) and
// in c = (1 + e) / delta_t (torque and force rows), so a row holds for every e in [e_min, e_max]
// and delta_t in [dt_min, dt_max] iff it holds at the two vertices (e_min, dt_max) and
// (e_max, dt_min) (ImpactVertex, evaluateVertex). The normal enters as n n^T (quadratic): the
// rows are imposed at the nominal normal and the 4 edges of the square pyramid circumscribing
// the normal cone (normalConeVertices), exact to first order in the cone angle.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "jolt/control/constraint.h"
#include "jolt/control/context.h"

namespace jolt::control {

enum class ImpulseModel {
  kSticking,      // I = Lambda dv: the contact point keeps its tangential velocity
  kFrictionless,  // I = n (n^T Lambda^-1 n)^-1 n^T dv: impulse along the normal only
};

// The set an expected contact's uncertain impact parameters lie in (config `robust:`): the robust
// rows hold for every value in it (docs/impact.md "Robust rows").
struct ImpactUncertainty {
  Eigen::Vector2d restitution{0.0, 0.0};      // [e_min, e_max], within [0, 1]
  Eigen::Vector2d impact_duration{0.0, 0.0};  // [delta_t_min, delta_t_max] [s], > 0
  // The surface plane lies within +- this along n of surface_point [m]: the impact can come
  // this much earlier (the zone and the braking envelope use the nearest possible plane).
  double surface_tolerance = 0.0;
  // The true normal lies within this angle of `normal` [rad], the cone's apex at surface_point.
  double normal_cone_angle = 0.0;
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
  // Robust rows over this set instead of the nominal rows (none: the nominal rows, as before).
  std::optional<ImpactUncertainty> uncertainty;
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
// negative zone distance or force bound; an uncertainty interval with min > max, outside [0, 1]
// or delta_t <= 0, or not containing the nominal value, a negative tolerance, a cone angle
// outside [0, kMaxNormalConeAngle]).
void validateExpectedContact(const model::Model& model, const ExpectedContact& contact);
void validateUncertainty(const ExpectedContact& contact, const ImpactUncertainty& uncertainty);

// Largest normal cone half angle of the robust rows [rad] (the first-order vertex argument).
inline constexpr double kMaxNormalConeAngle = 0.35;  // ~20 deg

// One point of the uncertainty set at which the robust rows are imposed.
struct ImpactVertex {
  double restitution = 0.0;
  double impact_duration = 0.01;  // [s]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

// The two parameter vertices of the set, low (e_min, dt_max: the smallest jump and force) and
// high (e_max, dt_min), at `normal`.
ImpactVertex lowVertex(const ImpactUncertainty& uncertainty, const Eigen::Vector3d& normal);
ImpactVertex highVertex(const ImpactUncertainty& uncertainty, const Eigen::Vector3d& normal);

// The normals at which the robust rows hold: `normal` itself, and for angle > 0 the 4 edges of
// the square pyramid circumscribing the circular cone of that half angle (unit vectors
// n + tan(angle) (+-t1 +-t2), normalised; t1, t2 an orthonormal basis of the tangent plane).
// The jump is quadratic in the normal; to first order in the tilt delta it is affine in delta,
// whose worst case over the square (which contains the cone's disc) is at a corner.
std::vector<Eigen::Vector3d> normalConeVertices(const Eigen::Vector3d& normal, double angle);

// The kinematics of the contact point p = o + R offset of `frame` (o, R its pose) at `data`
// (FK and velocities updated): returns p (world [m]); J = J_o - [R offset]x J_w (3 x nv,
// world-aligned) and, at qdd = 0, Jdot qd = Jdot_o qd + (Jdot_w qd) x r + w x (w x r), r = R
// offset. `frame_jacobian` is 6 x nv scratch. No allocation (sizes fixed by the caller).
Eigen::Vector3d contactPointKinematics(const model::Model& model, const model::Data& data,
                                       int frame, const Eigen::Vector3d& offset,
                                       model::Matrix6Xd& frame_jacobian,
                                       Eigen::Ref<Eigen::MatrixXd> jacobian,
                                       Eigen::Vector3d* jdot_qd);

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

// The maps of the rows at one vertex, all affine in qdd (ImpactModel::evaluateVertex).
struct ImpactVertexMaps {
  AffineMap joint_velocity_after;  // qd + dt qdd + dqd, nv rows
  AffineMap torque_jump;           // dtau, nv rows
  AffineMap normal_force;          // n_k^T F, 1 row
  double normal_velocity = 0.0;    // n_k^T v- at qdd = 0 (> 0: separating under this normal)
  // Per unit approach speed along this normal (v- = -s n_k, qdd = 0).
  Eigen::VectorXd joint_velocity_jump_per_speed;  // dqd(s = 1) [rad/s / (m/s)]
  Eigen::VectorXd torque_jump_per_speed;          // dtau(s = 1) [Nm / (m/s)]
  double normal_force_per_speed = 0.0;            // n_k^T F(s = 1) [N / (m/s)]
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
  // The nearest the surface may be: surface_distance less the uncertainty's tolerance and the
  // cone's tilt over |p - surface_point| (equal to surface_distance without uncertainty).
  double nearest_surface_distance = kInfinity;
  bool in_impact_zone = false;  // nearest_surface_distance < zone_distance
  Eigen::Vector3d contact_point = Eigen::Vector3d::Zero();  // p, world [m]
  // Per unit normal approach speed s (v- = -s n, qdd = 0): torque jump, normal force and joint
  // velocity jump.
  Eigen::VectorXd torque_jump_per_speed;          // J^T I(s = 1) / delta_t [Nm / (m/s)]
  double normal_force_per_speed = 0.0;            // n^T F(s = 1) [N / (m/s)]
  Eigen::VectorXd joint_velocity_jump_per_speed;  // dqd(s = 1) [rad/s / (m/s)]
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

  // The rows' maps at one vertex of the uncertainty set, for the state of the last update()
  // (call it first with the same data, dt and supports). No allocation without supports.
  void evaluateVertex(const model::Data& data, const ImpactVertex& vertex,
                      const std::vector<EstablishedContact>& supports, ImpactVertexMaps* out);
  // Sizes `out` for this model (once, outside the control loop).
  void resizeVertexMaps(ImpactVertexMaps* out) const;

  const ExpectedContact& contact() const { return contact_; }
  // The nominal restitution and impact duration (e.g. from online identification);
  // std::invalid_argument outside [0, 1] / not > 0.
  void setImpactParameters(double restitution, double impact_duration);
  // The uncertainty set (narrowed by identification); validated like the config's.
  void setUncertainty(const ImpactUncertainty& uncertainty);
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
  // The stacked impact + support solution (supports non-empty) for the normal n: per unit
  // velocity jump, the impulse on the robot at the contact, the generalized impulse and the
  // joint velocity jump, and (when not null) the supports' impulses.
  void distributeImpulse(const model::Data& data, const std::vector<EstablishedContact>& supports,
                         const Eigen::Vector3d& n, Eigen::Matrix3d* impulse_matrix,
                         Eigen::MatrixXd* generalized_impulse, Eigen::MatrixXd* joint_jump_matrix,
                         Eigen::MatrixXd* support_impulses);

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
  Eigen::MatrixXd support_impulses_;  // per unit dv, 3 per support (supports non-empty)
  Eigen::MatrixXd stacked_jacobian_, stacked_minv_jt_;         // with supports
  Eigen::Matrix3d inverse_inertia_ = Eigen::Matrix3d::Zero();  // J M^-1 J^T
  double horizon_ = 0.0;                                       // dt of the last update
  // evaluateVertex scratch: the impulse response at a vertex normal and its columns along it.
  Eigen::Matrix3d vertex_impulse_matrix_ = Eigen::Matrix3d::Zero();
  Eigen::MatrixXd vertex_generalized_, vertex_joint_jump_;
  Eigen::VectorXd vertex_jump_direction_, vertex_torque_direction_;
  Eigen::RowVectorXd vertex_normal_row_;
};

}  // namespace jolt::control
