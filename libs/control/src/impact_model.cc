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
  if (contact.uncertainty) validateUncertainty(contact, *contact.uncertainty);
}

void validateUncertainty(const ExpectedContact& contact, const ImpactUncertainty& uncertainty) {
  const auto interval = [&](const Eigen::Vector2d& range, const char* what) {
    std::ostringstream text;
    text << what << " [" << range[0] << ", " << range[1] << "]";
    return text.str();
  };
  const Eigen::Vector2d& e = uncertainty.restitution;
  if (!e.allFinite() || !(e[0] >= 0.0) || !(e[1] <= 1.0) || !(e[0] <= e[1])) {
    fail(contact, interval(e, "robust restitution") + " must satisfy 0 <= min <= max <= 1");
  }
  if (!(contact.restitution >= e[0] && contact.restitution <= e[1])) {
    fail(contact, "restitution " + std::to_string(contact.restitution) + " outside " +
                      interval(e, "robust restitution"));
  }
  const Eigen::Vector2d& dt = uncertainty.impact_duration;
  if (!dt.allFinite() || !(dt[0] > 0.0) || !(dt[0] <= dt[1])) {
    fail(contact, interval(dt, "robust impact_duration") + " must satisfy 0 < min <= max");
  }
  if (!(contact.impact_duration >= dt[0] && contact.impact_duration <= dt[1])) {
    fail(contact, "impact_duration " + std::to_string(contact.impact_duration) + " outside " +
                      interval(dt, "robust impact_duration"));
  }
  if (!(uncertainty.surface_tolerance >= 0.0) || !std::isfinite(uncertainty.surface_tolerance)) {
    fail(contact, "robust surface_tolerance must be >= 0, got " +
                      std::to_string(uncertainty.surface_tolerance));
  }
  if (!(uncertainty.normal_cone_angle >= 0.0 &&
        uncertainty.normal_cone_angle <= kMaxNormalConeAngle)) {
    fail(contact, "robust normal cone angle must be in [0, " + std::to_string(kMaxNormalConeAngle) +
                      "] rad, got " + std::to_string(uncertainty.normal_cone_angle));
  }
}

ImpactVertex lowVertex(const ImpactUncertainty& uncertainty, const Eigen::Vector3d& normal) {
  return {uncertainty.restitution[0], uncertainty.impact_duration[1], normal};
}

ImpactVertex highVertex(const ImpactUncertainty& uncertainty, const Eigen::Vector3d& normal) {
  return {uncertainty.restitution[1], uncertainty.impact_duration[0], normal};
}

std::vector<Eigen::Vector3d> normalConeVertices(const Eigen::Vector3d& normal, double angle) {
  std::vector<Eigen::Vector3d> normals{normal};
  if (!(angle > 0.0)) return normals;
  // Tangent basis: t1 orthogonal to n (any), t2 = n x t1.
  const Eigen::Vector3d t1 = normal.unitOrthogonal();
  const Eigen::Vector3d t2 = normal.cross(t1);
  const double half_side = std::tan(angle);  // the square circumscribing the cone's unit disc
  for (const double a : {1.0, -1.0}) {
    for (const double b : {1.0, -1.0}) {
      normals.push_back((normal + half_side * (a * t1 + b * t2)).normalized());
    }
  }
  return normals;
}

Eigen::Vector3d contactPointKinematics(const model::Model& model, const model::Data& data,
                                       int frame, const Eigen::Vector3d& offset,
                                       model::Matrix6Xd& frame_jacobian,
                                       Eigen::Ref<Eigen::MatrixXd> jacobian,
                                       Eigen::Vector3d* jdot_qd) {
  model::frameJacobian(model, data, frame, frame_jacobian);
  const Eigen::Isometry3d pose = model::framePose(model, data, frame);
  const model::Vector6d frame_jdot_qd = model::frameJdotQd(model, data, frame);
  // Contact point p = o + r, r = R offset: v_p = (J_o - [r]x J_w) qd and, at qdd = 0,
  // a_p = Jdot_o qd + (Jdot_w qd) x r + w x (w x r).
  const Eigen::Vector3d r = pose.linear() * offset;
  jacobian = frame_jacobian.topRows<3>();
  *jdot_qd = frame_jdot_qd.head<3>();
  if (!offset.isZero()) {
    Eigen::Matrix3d r_cross;
    r_cross << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    jacobian.noalias() -= r_cross * frame_jacobian.bottomRows<3>();
    const Eigen::Vector3d w = frame_jacobian.bottomRows<3>() * data.qd;
    *jdot_qd += frame_jdot_qd.tail<3>().cross(r) + w.cross(w.cross(r));
  }
  return pose.translation() + r;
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
  maps_.joint_velocity_jump_per_speed.setZero(nv);
  vertex_generalized_.setZero(nv, 3);
  vertex_joint_jump_.setZero(nv, 3);
  vertex_jump_direction_.setZero(nv);
  vertex_torque_direction_.setZero(nv);
  vertex_normal_row_.setZero(nv);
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
  const Eigen::Vector3d position = contactPointKinematics(
      model_, data, contact_.frame, contact_.offset, frame_jacobian_, jacobian_, &jdot_qd_);
  const Eigen::Vector3d& jdot_qd = jdot_qd_;

  // Impact zone: signed distance of the contact point to the surface plane, and the nearest the
  // uncertain plane may be: shifted by the tolerance along n, tilted by up to the cone angle
  // about surface_point (|n'^T x - n^T x| <= |n' - n| |x| = 2 sin(angle / 2) |x|).
  horizon_ = dt;
  maps_.contact_point = position;
  maps_.surface_distance = n.dot(position - contact_.surface_point);
  maps_.nearest_surface_distance = maps_.surface_distance;
  if (contact_.uncertainty) {
    const ImpactUncertainty& u = *contact_.uncertainty;
    maps_.nearest_surface_distance -=
        u.surface_tolerance +
        2.0 * std::sin(0.5 * u.normal_cone_angle) * (position - contact_.surface_point).norm();
  }
  maps_.in_impact_zone = maps_.nearest_surface_distance < contact_.zone_distance;

  // v- = J (qd + dt qdd) + dt Jdot qd (seed 004 "Delta x_{k+1} = P_Delta (J qd + J qdd dt +
  // Jdot qd dt)").
  AffineMap& v_before = maps_.contact_velocity_before;
  v_before.linear = dt * jacobian_;
  v_before.offset = jacobian_ * data.qd + dt * jdot_qd;

  // Lambda = (J M^-1 J^T)^-1 with M^-1 J^T from the L^T D L factor (no explicit M^-1).
  minv_jt_ = jacobian_.transpose();
  model::solveM(model_, data, minv_jt_);
  inverse_inertia_.noalias() = jacobian_ * minv_jt_;  // 3 x dynamic: no aliased temporary
  const Eigen::Matrix3d& inverse_inertia = inverse_inertia_;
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
    distributeImpulse(data, supports, n, &impulse_matrix_, &generalized_impulse_,
                      &joint_jump_matrix_, &support_impulses_);
    maps_.support_impulses.linear.noalias() = support_impulses_ * maps_.velocity_jump.linear;
    maps_.support_impulses.offset.noalias() = support_impulses_ * maps_.velocity_jump.offset;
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
  maps_.joint_velocity_jump_per_speed.noalias() = joint_jump_matrix_ * unit_jump;
}

void ImpactModel::resizeVertexMaps(ImpactVertexMaps* out) const {
  const int nv = model_.nv();
  out->joint_velocity_after.resize(nv, nv);
  out->torque_jump.resize(nv, nv);
  out->normal_force.resize(1, nv);
  out->joint_velocity_jump_per_speed.setZero(nv);
  out->torque_jump_per_speed.setZero(nv);
}

void ImpactModel::evaluateVertex(const model::Data& data, const ImpactVertex& vertex,
                                 const std::vector<EstablishedContact>& supports,
                                 ImpactVertexMaps* out) {
  const Eigen::Vector3d& n = vertex.normal;
  // The impulse response per unit velocity jump: for sticking it does not depend on the normal
  // (Lambda dv, or the stacked solution with E = [I; 0]); frictionless keeps it along n.
  const Eigen::Matrix3d* impulse_matrix = &impulse_matrix_;
  const Eigen::MatrixXd* generalized = &generalized_impulse_;
  const Eigen::MatrixXd* joint_jump = &joint_jump_matrix_;
  if (contact_.impulse_model == ImpulseModel::kFrictionless) {
    if (supports.empty()) {
      vertex_impulse_matrix_ = (1.0 / n.dot(inverse_inertia_ * n)) * n * n.transpose();
      vertex_generalized_.noalias() = jacobian_.transpose() * vertex_impulse_matrix_;
      vertex_joint_jump_.noalias() = minv_jt_ * vertex_impulse_matrix_;
    } else {
      distributeImpulse(data, supports, n, &vertex_impulse_matrix_, &vertex_generalized_,
                        &vertex_joint_jump_, nullptr);
    }
    impulse_matrix = &vertex_impulse_matrix_;
    generalized = &vertex_generalized_;
    joint_jump = &vertex_joint_jump_;
  }
  // dv = -(1 + e) n (n^T v-(qdd)), v- = L qdd + o: every row is a column along n times the
  // scalar n^T v-, so the maps are outer products (one per row family).
  const AffineMap& v_before = maps_.contact_velocity_before;
  vertex_normal_row_.noalias() = n.transpose() * v_before.linear;
  out->normal_velocity = n.dot(v_before.offset);
  const double jump_scale = 1.0 + vertex.restitution;
  const double force_scale = jump_scale / vertex.impact_duration;
  vertex_jump_direction_.noalias() = *joint_jump * n;     // dqd per unit dv along n
  vertex_torque_direction_.noalias() = *generalized * n;  // Jc^T Ibar per unit dv along n
  const double normal_impulse = n.dot(*impulse_matrix * n);

  out->joint_velocity_after.linear.noalias() =
      -jump_scale * vertex_jump_direction_ * vertex_normal_row_;
  out->joint_velocity_after.linear.diagonal().array() += horizon_;
  out->joint_velocity_after.offset =
      data.qd - jump_scale * out->normal_velocity * vertex_jump_direction_;
  out->torque_jump.linear.noalias() = -force_scale * vertex_torque_direction_ * vertex_normal_row_;
  out->torque_jump.offset = -force_scale * out->normal_velocity * vertex_torque_direction_;
  out->normal_force.linear.noalias() = (-force_scale * normal_impulse) * vertex_normal_row_;
  out->normal_force.offset[0] = -force_scale * normal_impulse * out->normal_velocity;
  // Per unit approach speed (n^T v- = -1).
  out->joint_velocity_jump_per_speed = jump_scale * vertex_jump_direction_;
  out->torque_jump_per_speed = force_scale * vertex_torque_direction_;
  out->normal_force_per_speed = force_scale * normal_impulse;
}

void ImpactModel::setImpactParameters(double restitution, double impact_duration) {
  ExpectedContact changed = contact_;
  changed.restitution = restitution;
  changed.impact_duration = impact_duration;
  changed.uncertainty.reset();  // the nominal alone (the set is changed by setUncertainty)
  validateExpectedContact(model_, changed);
  contact_.restitution = restitution;
  contact_.impact_duration = impact_duration;
}

void ImpactModel::setUncertainty(const ImpactUncertainty& uncertainty) {
  validateUncertainty(contact_, uncertainty);
  contact_.uncertainty = uncertainty;
}

void ImpactModel::distributeImpulse(const model::Data& data,
                                    const std::vector<EstablishedContact>& supports,
                                    const Eigen::Vector3d& n, Eigen::Matrix3d* impulse_matrix,
                                    Eigen::MatrixXd* generalized_impulse,
                                    Eigen::MatrixXd* joint_jump_matrix,
                                    Eigen::MatrixXd* support_impulses) {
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
    *impulse_matrix = impulses.topRows(3);
  } else {
    *impulse_matrix = n * impulses.row(0);
  }
  generalized_impulse->noalias() = stacked_jacobian_.transpose() * impulses;
  joint_jump_matrix->noalias() = stacked_minv_jt_ * impulses;
  if (support_impulses) *support_impulses = impulses.bottomRows(rows - impact_rows);
}

}  // namespace jolt::control
