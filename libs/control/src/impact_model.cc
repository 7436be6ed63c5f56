#include "jolt/control/impact_model.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "jolt/control/joint_hold.h"

namespace jolt::control {

namespace {
void fail(const ExpectedContact& contact, const std::string& what) {
  throw std::invalid_argument("expected contact '" + contact.name + "': " + what);
}
}  // namespace

void validateExpectedContact(const model::Model& model, const ExpectedContact& contact) {
  const int num_frames = static_cast<int>(model.frames().size());
  if (contact.frame < 0 || contact.frame >= num_frames) {
    fail(contact, "frame " + std::to_string(contact.frame) + " out of range [0, " +
                      std::to_string(num_frames) + ")");
  }
  if (!contact.normal.allFinite() || std::abs(contact.normal.norm() - 1.0) > 1e-6) {
    fail(contact, "normal must be a finite unit vector");
  }
  if (!contact.surface_point.allFinite()) fail(contact, "surface_point must be finite");
  if (!contact.offset.allFinite()) fail(contact, "offset must be finite");
  if (!(contact.restitution >= 0.0 && contact.restitution <= 1.0)) {
    fail(contact, "restitution must be in [0, 1], got " + std::to_string(contact.restitution));
  }
  if (!(contact.impact_duration > 0.0) || !std::isfinite(contact.impact_duration)) {
    fail(contact, "impact_duration must be > 0, got " + std::to_string(contact.impact_duration));
  }
  if (!(contact.zone_distance >= 0.0)) {
    fail(contact, "zone_distance must be >= 0, got " + std::to_string(contact.zone_distance));
  }
  if (!(contact.prediction_horizon >= 0.0) || !std::isfinite(contact.prediction_horizon)) {
    fail(contact,
         "prediction_horizon must be >= 0, got " + std::to_string(contact.prediction_horizon));
  }
  if (!(contact.approach_deceleration >= 0.0) || !std::isfinite(contact.approach_deceleration)) {
    fail(contact, "approach_deceleration must be >= 0, got " +
                      std::to_string(contact.approach_deceleration));
  }
  if (!(contact.object_mass > 0.0)) {
    fail(contact, "object_mass must be > 0, got " + std::to_string(contact.object_mass));
  }
  if (!(contact.max_impulsive_force > 0.0)) {
    fail(contact,
         "max_impulsive_force must be > 0, got " + std::to_string(contact.max_impulsive_force));
  }
}

// --- ImpactModel -----------------------------------------------------------------------------
void ImpactModel::setSurface(const Eigen::Vector3d& surface_point, const Eigen::Vector3d& normal) {
  if (!surface_point.allFinite() || !normal.allFinite() || !(normal.norm() > 1e-9)) {
    std::ostringstream message;
    message << "expected contact '" << contact_.name << "': bad surface (point "
            << surface_point.transpose() << ", normal " << normal.transpose() << ")";
    throw std::invalid_argument(message.str());
  }
  contact_.surface_point = surface_point;
  contact_.normal = normal.normalized();
}

ImpactModel::ImpactModel(const model::Model& model, ExpectedContact contact)
    : model_(model), contact_(std::move(contact)) {
  validateExpectedContact(model_, contact_);
  const int nv = model_.nv();
  maps_.contact_velocity_before.resize(3, nv);
  maps_.velocity_jump.resize(3, nv);
  maps_.impulse.resize(3, nv);
  maps_.impulsive_force.resize(3, nv);
  maps_.joint_velocity_jump.resize(nv, nv);
  maps_.joint_velocity_after.resize(nv, nv);
  maps_.torque_jump.resize(nv, nv);
  maps_.torque_jump_per_speed.setZero(nv);
  impulse_matrix_.setZero();
  generalized_impulse_.setZero(nv, 3);
  joint_jump_matrix_.setZero(nv, 3);
  maps_.contact_inertia.setZero();
  frame_jacobian_.setZero(6, nv);
  jacobian_.setZero(3, nv);
  minv_jt_.setZero(nv, 3);
}

void ImpactModel::update(const model::Data& data, double dt,
                         const std::vector<EstablishedContact>& supports) {
  if (!(dt >= 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("ImpactModel::update: dt must be >= 0, got " + std::to_string(dt));
  }
  const Eigen::Vector3d& n = contact_.normal;
  model::frameJacobian(model_, data, contact_.frame, frame_jacobian_);
  const Eigen::Isometry3d pose = model::framePose(model_, data, contact_.frame);
  const model::Vector6d frame_jdot_qd = model::frameJdotQd(model_, data, contact_.frame);
  // Contact point p = o + r, r = R offset: v_p = (J_o - [r]x J_w) qd and, at qdd = 0,
  // a_p = Jdot_o qd + (Jdot_w qd) x r + w x (w x r).
  const Eigen::Vector3d r = pose.linear() * contact_.offset;
  const Eigen::Vector3d position = pose.translation() + r;
  jacobian_ = frame_jacobian_.topRows<3>();
  Eigen::Vector3d& jdot_qd = jdot_qd_;
  jdot_qd = frame_jdot_qd.head<3>();
  if (!contact_.offset.isZero()) {
    Eigen::Matrix3d r_cross;
    r_cross << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    jacobian_.noalias() -= r_cross * frame_jacobian_.bottomRows<3>();
    const Eigen::Vector3d w = frame_jacobian_.bottomRows<3>() * data.qd;
    jdot_qd += frame_jdot_qd.tail<3>().cross(r) + w.cross(w.cross(r));
  }

  // Impact zone: signed distance of the contact point to the surface plane.
  maps_.surface_distance = n.dot(position - contact_.surface_point);
  maps_.in_impact_zone = maps_.surface_distance < contact_.zone_distance;

  // v- = J (qd + dt qdd) + dt Jdot qd (seed 004 "Delta x_{k+1} = P_Delta (J qd + J qdd dt +
  // Jdot qd dt)").
  AffineMap& v_before = maps_.contact_velocity_before;
  v_before.linear = dt * jacobian_;
  v_before.offset = jacobian_ * data.qd + dt * jdot_qd;

  // Lambda = (J M^-1 J^T)^-1 with M^-1 J^T from the L^T D L factor (no explicit M^-1).
  minv_jt_ = jacobian_.transpose();
  model::solveM(model_, data, minv_jt_);
  const Eigen::Matrix3d inverse_inertia = jacobian_ * minv_jt_;
  const Eigen::LDLT<Eigen::Matrix3d> factor(inverse_inertia);
  const Eigen::Vector3d pivots = factor.vectorD().cwiseAbs();
  if (factor.info() != Eigen::Success ||
      pivots.minCoeff() <= model::kTaskRankTolerance * pivots.maxCoeff()) {
    throw std::runtime_error("ImpactModel '" + contact_.name +
                             "': contact Jacobian is rank deficient (singular configuration)");
  }
  maps_.contact_inertia = factor.solve(Eigen::Matrix3d::Identity());

  // dv = P_Delta v-, P_Delta = -(1 + e) n n^T (seed 004 kinematic impact model), times
  // m / (m + m_n) against a free object of mass m (two-body impact along n).
  double restitution_gain = 1.0 + contact_.restitution;
  if (std::isfinite(contact_.object_mass)) {
    if (!supports.empty()) {
      throw std::runtime_error("ImpactModel '" + contact_.name +
                               "': object_mass with established supports is not modelled");
    }
    const double normal_mass = 1.0 / n.dot(inverse_inertia * n);
    restitution_gain *= contact_.object_mass / (contact_.object_mass + normal_mass);
  }
  const Eigen::Matrix3d projection = -restitution_gain * n * n.transpose();
  maps_.velocity_jump.linear.noalias() = projection * v_before.linear;
  maps_.velocity_jump.offset.noalias() = projection * v_before.offset;

  // Impulse map: I = Lambda dv (sticking) or n m_n n^T dv (frictionless), the generalized
  // impulse J^T I and the joint velocity jump M^-1 J^T I per unit dv.
  if (supports.empty()) {
    if (contact_.impulse_model == ImpulseModel::kSticking) {
      impulse_matrix_ = maps_.contact_inertia;
    } else {
      impulse_matrix_ = (1.0 / n.dot(inverse_inertia * n)) * n * n.transpose();
    }
    generalized_impulse_.noalias() = jacobian_.transpose() * impulse_matrix_;
    joint_jump_matrix_.noalias() = minv_jt_ * impulse_matrix_;
    maps_.support_impulses.resize(0, model_.nv());
  } else {
    distributeImpulse(data, supports);
  }
  maps_.impulse.linear.noalias() = impulse_matrix_ * maps_.velocity_jump.linear;
  maps_.impulse.offset.noalias() = impulse_matrix_ * maps_.velocity_jump.offset;

  // F = I / delta_t: average force over the impact duration.
  const double inverse_duration = 1.0 / contact_.impact_duration;
  maps_.impulsive_force.linear = inverse_duration * maps_.impulse.linear;
  maps_.impulsive_force.offset = inverse_duration * maps_.impulse.offset;

  // dqd = M^-1 J^T I (design: M^-1 J^T (J M^-1 J^T)^-1 dv).
  maps_.joint_velocity_jump.linear.noalias() = joint_jump_matrix_ * maps_.velocity_jump.linear;
  maps_.joint_velocity_jump.offset.noalias() = joint_jump_matrix_ * maps_.velocity_jump.offset;

  // qd+ = qd + dt qdd + dqd.
  maps_.joint_velocity_after.linear = maps_.joint_velocity_jump.linear;
  maps_.joint_velocity_after.linear.diagonal().array() += dt;
  maps_.joint_velocity_after.offset = data.qd + maps_.joint_velocity_jump.offset;

  // dtau = J^T F (with supports: the generalized impulsive force of every contact, Jc^T I / dt).
  maps_.torque_jump.linear.noalias() =
      inverse_duration * (generalized_impulse_ * maps_.velocity_jump.linear);
  maps_.torque_jump.offset.noalias() =
      inverse_duration * (generalized_impulse_ * maps_.velocity_jump.offset);

  // Per unit approach speed (v- = -n): dv = (1 + e) n, F = impulse_matrix dv / delta_t.
  const Eigen::Vector3d unit_jump = restitution_gain * n;
  maps_.torque_jump_per_speed.noalias() = inverse_duration * (generalized_impulse_ * unit_jump);
  maps_.normal_force_per_speed = inverse_duration * n.dot(impulse_matrix_ * unit_jump);
}

void ImpactModel::distributeImpulse(const model::Data& data,
                                    const std::vector<EstablishedContact>& supports) {
  // Seed 004 impulse distribution ("Task space: end-effector momentum jump = external impulse",
  // "Controlled impacts: generalized momentum jump = known impulse"), fixed base: the
  // impacting point gets the jump dv (all of it, or its normal part for kFrictionless), the
  // established support contacts keep their velocity (jump 0, sticking), and the impulses
  // Ibar = [I_impact; I_s1; ...] solve  Jc M^-1 Jc^T Ibar = E dv,  Jc = [S J; J_s1; ...],
  // S = I (sticking) or n^T (frictionless), E = [S; 0]. Then dqd = M^-1 Jc^T Ibar and the
  // supports share the impulse the joints would otherwise take.
  const int nv = model_.nv();
  const bool sticking = contact_.impulse_model == ImpulseModel::kSticking;
  const int impact_rows = sticking ? 3 : 1;
  const int rows = impact_rows + 3 * static_cast<int>(supports.size());
  const Eigen::Vector3d& n = contact_.normal;
  stacked_jacobian_.resize(rows, nv);
  if (sticking) {
    stacked_jacobian_.topRows(3) = jacobian_;
  } else {
    stacked_jacobian_.row(0) = n.transpose() * jacobian_;
  }
  for (size_t s = 0; s < supports.size(); ++s) {
    stacked_jacobian_.middleRows(impact_rows + 3 * static_cast<int>(s), 3) = supports[s].jacobian;
  }
  stacked_minv_jt_ = stacked_jacobian_.transpose();
  model::solveM(model_, data, stacked_minv_jt_);
  const Eigen::MatrixXd inverse_inertia = stacked_jacobian_ * stacked_minv_jt_;
  const Eigen::LDLT<Eigen::MatrixXd> factor(inverse_inertia);
  const Eigen::VectorXd pivots = factor.vectorD().cwiseAbs();
  if (factor.info() != Eigen::Success ||
      pivots.minCoeff() <= model::kTaskRankTolerance * pivots.maxCoeff()) {
    throw std::runtime_error("ImpactModel '" + contact_.name +
                             "': impact and support contacts are dependent (rank deficient)");
  }
  Eigen::MatrixXd selection = Eigen::MatrixXd::Zero(rows, 3);
  if (sticking) {
    selection.topRows(3).setIdentity();
  } else {
    selection.row(0) = n.transpose();
  }
  const Eigen::MatrixXd impulses = factor.solve(selection);  // Ibar per unit dv, rows x 3
  if (sticking) {
    impulse_matrix_ = impulses.topRows(3);
  } else {
    impulse_matrix_ = n * impulses.row(0);
  }
  generalized_impulse_.noalias() = stacked_jacobian_.transpose() * impulses;
  joint_jump_matrix_.noalias() = stacked_minv_jt_ * impulses;
  const Eigen::MatrixXd support_impulses = impulses.bottomRows(rows - impact_rows);
  maps_.support_impulses.linear.noalias() = support_impulses * maps_.velocity_jump.linear;
  maps_.support_impulses.offset.noalias() = support_impulses * maps_.velocity_jump.offset;
}

}  // namespace jolt::control
