// Non-prehensile manipulation by hitting (seed 000 §6; docs/hitting.md): the hitting dynamical
// system, the momentum transfer that sets its pre-impact speed, and the inertia-shaping
// quantities of the three null-space options (directional inertia and its gradient, the Stein
// divergence to a desired inertia matrix and its gradient). Pure math on jolt::model: no YAML,
// no LCM; the task kinds hitting_ds, directional_inertia and inertia_stein
// (jolt/control/kinds/) put it into the QP.
//
// Frames and units: world frame, z up (the table is horizontal); SI units; inertias in kg.
//
// Hitting line. The object's centre c (as seen by vision) and the goal g define the unit
// hitting direction h = P_xy (g - c) / |P_xy (g - c)| (horizontal: the object slides on the
// table) and the line {c + s h}. The hitting frame H has x = h, z = world z, origin c.
//
// Hitting DS (seed 000 §6 "hitting dynamical system", hitting_sim linear_hitting_ds):
//   x_v   = c + ((x - c)^T h) h                       projection of x onto the line
//   alpha = exp(-|x - x_v| / sigma^2)                 1 on the line, -> 0 away from it
//   f(x)  = alpha v_h h + (1 - alpha) A (x - x_v)     A negative definite (A = -a I)
// Away from the line f pulls x onto it (A), on it f is the hitting velocity v_h h. Near the line
// the pull (1 - alpha) A r ~ -(a / sigma^2) |r| r is quadratic in |r|: the distance decays like
// sigma^2 / (a t) (algebraically, not exponentially) and alpha < 1 keeps |f| below v_h. With
// `constant_speed` (hitting_sim linear_hitting_ds_pre_impact) the DS keeps the direction of f
// and the speed v_h: f_c = v_h f / |f|, so the contact speed is v_h wherever the hit happens.
//
// Momentum transfer (1D along h, the robot's contact point of directional inertia
// lambda_h = h^T Lambda_t h hits a free box of mass m at rest, restitution e):
//   v_box = (1 + e) lambda_h / (lambda_h + m) v_h,   v_robot+ = (lambda_h - e m)/(lambda_h + m) v_h
// and a box sliding with Coulomb friction mu stops after d = v_box^2 / (2 mu g). Reaching a goal
// at distance d therefore asks for v_box = sqrt(2 mu g d) and the pre-impact speed
//   v_h = sqrt(2 mu g d) (lambda_h + m) / ((1 + e) lambda_h).
//
// Directional inertia (seed 000 §6): Lambda_t = (J M^-1 J^T)^-1 with J the 3 x nv translational
// Jacobian of the contact point, lambda_h = h^T Lambda_t h. Its gradient is analytic: with
// u = Lambda_t h and w = M^-1 J^T u,
//   d lambda_h / d q_k = -u^T (d Lambda_t^-1 / d q_k) u = -2 u^T (dJ/dq_k) w + w^T (dM/dq_k) w,
// where (dJ/dq_k) w = [S_k x (V_e - V_k)] at p + omega_e x J_k (V: spatial velocities of the
// bodies for joint velocities w, S_k joint k's motion axis, e the contact body) and
// w^T (dM/dq_k) w = 2 (V_k x S_k) . H_k (H_k: spatial momentum of the subtree of k for w), from
// dT/dq_k of the kinetic energy T = w^T M w / 2 under joint k's rigid motion of its subtree.
//
// Stein divergence (seed 000 eq. (31), the Jensen-Bregman LogDet divergence):
//   g(A, B) = log det((A + B) / 2) - log det(A B) / 2 >= 0,  g = 0 iff A = B,
//   dg/dA = (A + B)^-1 - A^-1 / 2,
// and with G = dg/dLambda_t at Lambda_t(q), K = Lambda_t G Lambda_t = sum_j s_j u_j u_j^T:
//   d g(Lambda_t(q), B) / d q_k = -sum_j s_j u_j^T (d Lambda_t^-1 / d q_k) u_j.
//
// Allocation: InertiaShaping allocates in its constructor only.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::control::hitting {

inline constexpr double kStandardGravity = 9.81;  // [m/s^2]
// Below this horizontal distance from the object the goal defines no direction [m].
inline constexpr double kMinGoalDistance = 1e-3;
// Below this |f| the constant-speed DS has no direction and returns f unscaled [m/s].
inline constexpr double kMinDsSpeed = 1e-9;

struct HittingLine {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();      // c, world [m]
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  // h, unit, horizontal
  double goal_distance = 0.0;                            // |P_xy (g - c)| [m]
  // The hitting frame's axes (columns x = h, y = z x h, z = world z).
  Eigen::Matrix3d frame() const;
  // x_v = c + ((x - c)^T h) h.
  Eigen::Vector3d project(const Eigen::Vector3d& x) const;
  // |x - x_v| [m].
  double distance(const Eigen::Vector3d& x) const { return (x - project(x)).norm(); }
};

// The line through `object_centre` (plus `height` above it) towards `goal`. Throws
// std::invalid_argument when the goal is within kMinGoalDistance of the centre horizontally or
// an input is not finite.
HittingLine hittingLine(const Eigen::Vector3d& object_centre, const Eigen::Vector3d& goal,
                        double height = 0.0);

// The hitting DS of the header: speed v_h [m/s], A (3x3, negative definite for convergence),
// sigma [m^0.5] (alpha = exp(-d / sigma^2), d in m).
struct HittingDs {
  double speed = 0.0;
  Eigen::Matrix3d gain = -2.0 * Eigen::Matrix3d::Identity();  // A [1/s] (hitting_sim: -2 I)
  double sigma = 0.1;
  bool constant_speed = false;  // f_c = v_h f / |f| (|f| > 0)
};

double blending(double distance, double sigma);  // alpha = exp(-distance / sigma^2)
Eigen::Vector3d hittingVelocity(const HittingLine& line, const HittingDs& ds,
                                const Eigen::Vector3d& x);
// d f / d x (3x3) at x, for the feed-forward acceleration (d f / dx) xdot of the velocity task.
// v_h is held constant (its dependence on lambda_h(q) is left out); with constant_speed,
// d f_c / dx = (v_h / |f|) (I - f^ f^T) d f / dx.
Eigen::Matrix3d hittingVelocityJacobian(const HittingLine& line, const HittingDs& ds,
                                        const Eigen::Vector3d& x);

// Momentum transfer and sliding of the header. Inputs are checked (std::invalid_argument
// naming the quantity: lambda_h, mass, friction, gravity > 0, restitution in [0, 1], speeds and
// distances >= 0).
double boxSpeedAfterImpact(double robot_speed, double lambda_h, double mass, double restitution);
double robotSpeedAfterImpact(double robot_speed, double lambda_h, double mass, double restitution);
double preImpactSpeed(double box_speed, double lambda_h, double mass, double restitution);
double launchSpeed(double distance, double friction, double gravity = kStandardGravity);
double slideDistance(double box_speed, double friction, double gravity = kStandardGravity);

// Stein divergence of two symmetric positive definite 3x3 matrices and its gradient w.r.t. the
// first (std::invalid_argument when either is not positive definite).
double steinDivergence(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);
Eigen::Matrix3d steinDivergenceGradient(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// I - J^+ J for a Jacobian J (rows <= 6, any rank): the projector onto J's null space (the
// seed's N = I - J^+ J), from the eigen decomposition of J J^T (singular values below
// kNullSpaceRankTolerance times the largest count as zero). No allocation.
inline constexpr double kNullSpaceRankTolerance = 1e-6;
// `projector` is nv x nv, `workspace` nv (both preallocated by the caller).
void nullSpaceProjector(const Eigen::Ref<const Eigen::MatrixXd>& jacobian,
                        Eigen::Ref<Eigen::MatrixXd> projector,
                        Eigen::Ref<Eigen::VectorXd> workspace);

// The translational inertia of a contact point (a point fixed in a model frame, `offset` in
// frame coordinates) and the joint gradients of the inertia-shaping objectives. update() needs
// `data` model::update()d at q (positions, mass matrix and its factorisation; velocities are
// not used). Throws std::runtime_error at a translational singularity (J M^-1 J^T rank
// deficient, model::kTaskRankTolerance).
class InertiaShaping {
 public:
  InertiaShaping(const model::Model& model, int frame,
                 const Eigen::Vector3d& offset = Eigen::Vector3d::Zero());

  void update(const model::Data& data);

  const Eigen::Vector3d& point() const { return point_; }         // p, world [m]
  const model::Matrix3Xd& jacobian() const { return jacobian_; }  // J (3 x nv)
  // The frame's 6 x nv Jacobian [linear; angular] and the lever arm p - frame origin (world).
  const model::Matrix6Xd& frameJacobian() const { return frame_jacobian_; }
  const Eigen::Vector3d& arm() const { return arm_; }
  const Eigen::Matrix3d& inertia() const { return inertia_; }  // Lambda_t [kg]
  // lambda_h = h^T Lambda_t h for a unit h (normalised here).
  double directionalInertia(const Eigen::Vector3d& direction) const;
  // lambda_h and d lambda_h / dq (nv).
  double directionalInertiaGradient(const Eigen::Vector3d& direction,
                                    Eigen::Ref<Eigen::VectorXd> gradient);
  // g(Lambda_t, target) and dg/dq (nv); `target` symmetric positive definite.
  double steinGradient(const Eigen::Matrix3d& target, Eigen::Ref<Eigen::VectorXd> gradient);

 private:
  // gradient_k += scale * u^T (d Lambda_t^-1 / d q_k) u.
  void addInverseInertiaDerivative(const Eigen::Vector3d& u, double scale,
                                   Eigen::Ref<Eigen::VectorXd> gradient);

  const model::Model& model_;
  int frame_;
  Eigen::Vector3d offset_;
  int body_ = -1;
  const model::Data* data_ = nullptr;
  Eigen::Vector3d point_ = Eigen::Vector3d::Zero(), arm_ = Eigen::Vector3d::Zero();
  model::Matrix6Xd frame_jacobian_;
  model::Matrix3Xd jacobian_;
  Eigen::MatrixXd minv_jt_;  // M^-1 J^T (nv x 3)
  Eigen::Matrix3d inertia_ = Eigen::Matrix3d::Identity();
  // Per body, for one joint velocity w: spatial velocity [linear at origin; angular] and the
  // spatial momentum of the subtree [linear; angular about origin].
  Eigen::Matrix<double, 6, Eigen::Dynamic> velocity_, momentum_;
  Eigen::VectorXd w_;
};

}  // namespace jolt::control::hitting
