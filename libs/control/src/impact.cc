#include "jolt/control/impact.h"

#include <Eigen/Cholesky>
#include <cmath>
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
  if (!(contact.restitution >= 0.0 && contact.restitution <= 1.0)) {
    fail(contact, "restitution must be in [0, 1], got " + std::to_string(contact.restitution));
  }
  if (!(contact.impact_duration > 0.0) || !std::isfinite(contact.impact_duration)) {
    fail(contact, "impact_duration must be > 0, got " + std::to_string(contact.impact_duration));
  }
  if (!(contact.zone_distance >= 0.0)) {
    fail(contact, "zone_distance must be >= 0, got " + std::to_string(contact.zone_distance));
  }
  if (!(contact.max_impulsive_force > 0.0)) {
    fail(contact,
         "max_impulsive_force must be > 0, got " + std::to_string(contact.max_impulsive_force));
  }
}

// --- ImpactModel -----------------------------------------------------------------------------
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
  maps_.contact_inertia.setZero();
  frame_jacobian_.setZero(6, nv);
  jacobian_.setZero(3, nv);
  minv_jt_.setZero(nv, 3);
}

void ImpactModel::update(const model::Data& data, double dt) {
  if (!(dt >= 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("ImpactModel::update: dt must be >= 0, got " + std::to_string(dt));
  }
  const Eigen::Vector3d& n = contact_.normal;
  model::frameJacobian(model_, data, contact_.frame, frame_jacobian_);
  jacobian_ = frame_jacobian_.topRows<3>();
  const Eigen::Vector3d jdot_qd = model::frameJdotQd(model_, data, contact_.frame).head<3>();
  const Eigen::Vector3d position = model::framePose(model_, data, contact_.frame).translation();

  // Impact zone: signed distance of the contact frame to the surface plane.
  maps_.surface_distance = n.dot(position - contact_.surface_point);
  maps_.in_impact_zone = maps_.surface_distance < contact_.zone_distance;

  // v- = J (qd + dt qdd) + dt Jdot qd (seed 004 "Delta x_{k+1} = P_Delta (J qd + J qdd dt +
  // Jdot qd dt)").
  AffineMap& v_before = maps_.contact_velocity_before;
  v_before.linear = dt * jacobian_;
  v_before.offset = jacobian_ * data.qd + dt * jdot_qd;

  // dv = P_Delta v-, P_Delta = -(1 + e) n n^T (seed 004 kinematic impact model).
  const Eigen::Matrix3d projection = -(1.0 + contact_.restitution) * n * n.transpose();
  maps_.velocity_jump.linear.noalias() = projection * v_before.linear;
  maps_.velocity_jump.offset.noalias() = projection * v_before.offset;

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

  // Impulse map: I = Lambda dv (sticking) or n m_n n^T dv (frictionless).
  Eigen::Matrix3d impulse_matrix;
  if (contact_.impulse_model == ImpulseModel::kSticking) {
    impulse_matrix = maps_.contact_inertia;
  } else {
    impulse_matrix = (1.0 / n.dot(inverse_inertia * n)) * n * n.transpose();
  }
  maps_.impulse.linear.noalias() = impulse_matrix * maps_.velocity_jump.linear;
  maps_.impulse.offset.noalias() = impulse_matrix * maps_.velocity_jump.offset;

  // F = I / delta_t: average force over the impact duration.
  const double inverse_duration = 1.0 / contact_.impact_duration;
  maps_.impulsive_force.linear = inverse_duration * maps_.impulse.linear;
  maps_.impulsive_force.offset = inverse_duration * maps_.impulse.offset;

  // dqd = M^-1 J^T I (design: M^-1 J^T (J M^-1 J^T)^-1 dv).
  maps_.joint_velocity_jump.linear.noalias() = minv_jt_ * maps_.impulse.linear;
  maps_.joint_velocity_jump.offset.noalias() = minv_jt_ * maps_.impulse.offset;

  // qd+ = qd + dt qdd + dqd.
  maps_.joint_velocity_after.linear = maps_.joint_velocity_jump.linear;
  maps_.joint_velocity_after.linear.diagonal().array() += dt;
  maps_.joint_velocity_after.offset = data.qd + maps_.joint_velocity_jump.offset;

  // dtau = J^T F.
  maps_.torque_jump.linear.noalias() = jacobian_.transpose() * maps_.impulsive_force.linear;
  maps_.torque_jump.offset.noalias() = jacobian_.transpose() * maps_.impulsive_force.offset;
}

// --- ImpactConstraint ------------------------------------------------------------------------
ImpactConstraint::ImpactConstraint(const model::Model& model, ExpectedContact contact,
                                   ImpactBounds bounds)
    : Constraint("impact[" + contact.name + "]"),
      impact_model_(model, contact),
      bounds_(std::move(bounds)),
      has_force_row_(std::isfinite(contact.max_impulsive_force)) {
  const int nv = model.nv();
  requireFiniteVector(bounds_.joint_velocity, nv, "impact joint_velocity bounds");
  requireFiniteVector(bounds_.torque, nv, "impact torque bounds");
  if (!(bounds_.joint_velocity.array() > 0.0).all() || !(bounds_.torque.array() > 0.0).all()) {
    throw std::invalid_argument("impact bounds of '" + contact.name + "' must be > 0");
  }
  for (const model::Joint& joint : model.joints()) {
    row_names_.push_back("post_impact_joint_velocity[" + contact.name + ":" + joint.name + "]");
  }
  for (const model::Joint& joint : model.joints()) {
    row_names_.push_back("post_impact_torque[" + contact.name + ":" + joint.name + "]");
  }
  if (has_force_row_) row_names_.push_back("impulsive_force[" + contact.name + "]");
}

void ImpactConstraint::update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
                              BoundSet&) {
  impact_model_.update(*context.data, context.dt);
  const ImpactMaps& maps = impact_model_.maps();
  if (!maps.in_impact_zone) return;  // rows stay at -inf/+inf
  const int nv = context.nv();

  // Post-impact joint velocity (seed 004 "qd-_{k+1} + Delta qd_{k+1} <= Bounds").
  A.block(0, 0, nv, nv) = maps.joint_velocity_after.linear;
  lower.head(nv) = -bounds_.joint_velocity - maps.joint_velocity_after.offset;
  upper.head(nv) = bounds_.joint_velocity - maps.joint_velocity_after.offset;

  // Torque plus torque jump within the impact-resilience bounds.
  A.block(nv, 0, nv, nv) = context.data->mass_matrix + maps.torque_jump.linear;
  if (context.numLambda() > 0) {
    A.block(nv, nv, nv, context.numLambda()) = -context.contact_torque_map;
  }
  const Eigen::VectorXd torque_offset = context.data->bias + maps.torque_jump.offset;
  lower.segment(nv, nv) = -bounds_.torque - torque_offset;
  upper.segment(nv, nv) = bounds_.torque - torque_offset;

  // Normal impulsive force n^T F <= F_max.
  if (has_force_row_) {
    const Eigen::Vector3d& n = impact_model_.contact().normal;
    A.block(2 * nv, 0, 1, nv) = n.transpose() * maps.impulsive_force.linear;
    upper[2 * nv] =
        impact_model_.contact().max_impulsive_force - n.dot(maps.impulsive_force.offset);
  }
}

}  // namespace jolt::control
