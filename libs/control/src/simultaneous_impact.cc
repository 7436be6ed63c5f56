#include "jolt/control/simultaneous_impact.h"

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace jolt::control {

namespace {

// A normal impulse below -this is reported as pulling [N s] (round-off of a zero impulse is not).
constexpr double kPullingTolerance = 1e-9;
// Allowed deviation of a normal from unit length, and of the inertia from symmetry (relative).
constexpr double kUnitTolerance = 1e-6;
constexpr double kSymmetryTolerance = 1e-9;

[[noreturn]] void fail(const SimultaneousContact& contact, const std::string& what) {
  throw std::invalid_argument("simultaneous impact contact '" + contact.name + "': " + what);
}

[[noreturn]] void failObject(const std::string& what) {
  throw std::invalid_argument("simultaneous impact free object: " + what);
}

void validateContact(const model::Model& model, const SimultaneousContact& contact) {
  const int num_frames = static_cast<int>(model.frames().size());
  if (contact.frame < 0 || contact.frame >= num_frames) {
    fail(contact, "frame " + std::to_string(contact.frame) + " out of range [0, " +
                      std::to_string(num_frames) + ")");
  }
  if (!contact.offset.allFinite()) fail(contact, "offset must be finite");
  if (!contact.normal.allFinite() || std::abs(contact.normal.norm() - 1.0) > kUnitTolerance) {
    std::ostringstream text;
    text << "normal must be a finite unit vector, got [" << contact.normal.transpose() << "]";
    fail(contact, text.str());
  }
  if (!(contact.restitution >= 0.0 && contact.restitution <= 1.0)) {
    fail(contact, "restitution must be in [0, 1], got " + std::to_string(contact.restitution));
  }
  if (!(contact.impact_duration > 0.0) || !std::isfinite(contact.impact_duration)) {
    fail(contact, "impact_duration must be > 0, got " + std::to_string(contact.impact_duration));
  }
}

Eigen::Matrix3d cross(const Eigen::Vector3d& r) {
  Eigen::Matrix3d m;
  m << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return m;
}

}  // namespace

Eigen::Matrix3d cuboidInertia(double mass, const Eigen::Vector3d& size) {
  const Eigen::Vector3d s2 = size.cwiseAbs2();
  return (mass / 12.0) * Eigen::Vector3d(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y())
                             .asDiagonal()
                             .toDenseMatrix();
}

SimultaneousImpactModel::SimultaneousImpactModel(const model::Model& model,
                                                 std::vector<SimultaneousContact> contacts,
                                                 ImpulseModel impulse_model,
                                                 const FreeObject& object)
    : model_(model), contacts_(std::move(contacts)), impulse_model_(impulse_model) {
  if (contacts_.empty()) {
    throw std::invalid_argument("simultaneous impact: no contacts");
  }
  std::set<std::string> names;
  for (const SimultaneousContact& contact : contacts_) {
    validateContact(model_, contact);
    if (!names.insert(contact.name).second) fail(contact, "duplicate contact name");
    has_object_contacts_ = has_object_contacts_ || contact.on_object;
  }
  object_inverse_inertia_.setZero();
  if (has_object_contacts_) {
    validateObject(object);
    object_ = object;
    setObjectState(object.pose, object.twist);
  }

  const int nv = model_.nv();
  const int k = numContacts();
  const int m = k * rowsPerContact();
  status_.assign(k, ContactStatus{});
  frame_jacobian_.setZero(6, nv);
  jacobian_.setZero(3 * k, nv);
  jdot_qd_.setZero(3 * k);
  object_jacobian_.setZero(3 * k, 6);
  selection_.setZero(m, 3 * k);
  normals_.setZero(k, 3 * k);
  target_.setZero(m, 3 * k);
  selected_jacobian_.setZero(m, nv);
  minv_selected_jacobian_t_.setZero(nv, m);
  selected_object_jacobian_.setZero(m, 6);
  object_response_.setZero(6, m);
  impulse_gain_.setZero(m, 3 * k);
  // Sized by factoring I (never by copying LDLT(m): Eigen leaves a size-constructed LDLT's
  // info uninitialised, and the copy read it: UBSan, invalid ComputationInfo).
  delassus_factor_.compute(Eigen::MatrixXd::Identity(m, m));
  lambda_.resize(m, nv);
  relative_velocity_.resize(3 * k, nv);
  pulling_scratch_.setZero(k);
  point_change_.setZero(3 * k, nv);
  point_change_offset_.setZero(3 * k);

  maps_.contact_velocity_before.resize(3 * k, nv);
  maps_.normal_velocity_before.resize(k, nv);
  maps_.impulse.resize(3 * k, nv);
  maps_.normal_impulse.resize(k, nv);
  maps_.impulsive_force.resize(3 * k, nv);
  maps_.joint_velocity_jump.resize(nv, nv);
  maps_.joint_velocity_after.resize(nv, nv);
  maps_.torque_jump.resize(nv, nv);
  maps_.object_twist_jump.resize(6, nv);
  maps_.object_twist_after.resize(6, nv);
  maps_.normal_velocity_after.resize(k, nv);
  maps_.delassus.setZero(m, m);
  maps_.contact_points.setZero(3, k);
}

void SimultaneousImpactModel::validateObject(const FreeObject& object) const {
  if (!(object.mass > 0.0) || !std::isfinite(object.mass)) {
    failObject("mass must be > 0 and finite, got " + std::to_string(object.mass));
  }
  const Eigen::Matrix3d& inertia = object.inertia;
  if (!inertia.allFinite() || (inertia - inertia.transpose()).cwiseAbs().maxCoeff() >
                                  kSymmetryTolerance * inertia.cwiseAbs().maxCoeff()) {
    failObject("inertia must be finite and symmetric");
  }
  const Eigen::LLT<Eigen::Matrix3d> factor(inertia);
  if (factor.info() != Eigen::Success) failObject("inertia must be positive definite");
}

void SimultaneousImpactModel::setObjectState(const Eigen::Isometry3d& pose,
                                             const Eigen::Matrix<double, 6, 1>& twist) {
  if (!pose.matrix().allFinite()) failObject("pose must be finite");
  const Eigen::Matrix3d rotation = pose.linear();
  if (!(rotation.transpose() * rotation).isApprox(Eigen::Matrix3d::Identity(), kUnitTolerance)) {
    failObject("pose rotation must be orthonormal");
  }
  if (!twist.allFinite()) failObject("twist must be finite");
  object_.pose = pose;
  object_.twist = twist;
  // M_o^-1 = diag(m^-1 I3, R I_c^-1 R^T) (world, twist about the COM).
  object_inverse_inertia_.setZero();
  object_inverse_inertia_.topLeftCorner<3, 3>().diagonal().setConstant(1.0 / object_.mass);
  object_inverse_inertia_.bottomRightCorner<3, 3>() =
      rotation * object_.inertia.inverse() * rotation.transpose();
}

void SimultaneousImpactModel::setContactNormal(int contact, const Eigen::Vector3d& normal) {
  if (contact < 0 || contact >= numContacts()) {
    throw std::invalid_argument("simultaneous impact: contact index " + std::to_string(contact) +
                                " out of range");
  }
  if (!normal.allFinite() || !(normal.norm() > kUnitTolerance)) {
    fail(contacts_[contact], "normal must be finite and non-zero");
  }
  contacts_[contact].normal = normal.normalized();
}

void SimultaneousImpactModel::update(const model::Data& data, double dt) {
  if (!(dt >= 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("SimultaneousImpactModel::update: dt must be >= 0, got " +
                                std::to_string(dt));
  }
  computeKinematics(data, dt);
  solveImpulses(data);
  propagate(data, dt);
}

void SimultaneousImpactModel::computeKinematics(const model::Data& data, double dt) {
  const int rows = rowsPerContact();
  const Eigen::Vector3d centre = object_.pose.translation();
  object_jacobian_.setZero();
  selection_.setZero();
  normals_.setZero();
  target_.setZero();
  for (int k = 0; k < numContacts(); ++k) {
    const SimultaneousContact& contact = contacts_[k];
    const Eigen::Vector3d& n = contact.normal;
    Eigen::Vector3d jdot_qd;
    const Eigen::Vector3d point =
        contactPointKinematics(model_, data, contact.frame, contact.offset, frame_jacobian_,
                               jacobian_.middleRows(3 * k, 3), &jdot_qd);
    jdot_qd_.segment<3>(3 * k) = jdot_qd;
    maps_.contact_points.col(k) = point;
    // Object point velocity u_k = v_c + w x r = [I3, -[r]x] nu, r = p_k - c.
    if (contact.on_object) {
      object_jacobian_.block<3, 3>(3 * k, 0).setIdentity();
      object_jacobian_.block<3, 3>(3 * k, 3) = -cross(point - centre);
    }
    normals_.block<1, 3>(k, 3 * k) = n.transpose();
    // S_k and T_k = -(1 + e_k) S_k n n^T (Newton restitution along n; sticking keeps the
    // relative tangential velocity).
    const double gain = -(1.0 + contact.restitution);
    if (rows == 1) {
      selection_.block<1, 3>(k, 3 * k) = n.transpose();
      target_.block<1, 3>(k, 3 * k) = gain * n.transpose();
    } else {
      selection_.block<3, 3>(3 * k, 3 * k).setIdentity();
      target_.block<3, 3>(3 * k, 3 * k) = gain * n * n.transpose();
    }
  }
  // v- = J (qd + dt qdd) + dt Jdot qd, v_rel- = v- - G nu (seed 004 one-step prediction).
  AffineMap& v_before = maps_.contact_velocity_before;
  v_before.linear = dt * jacobian_;
  v_before.offset.noalias() = jacobian_ * data.qd;
  v_before.offset += dt * jdot_qd_;
  relative_velocity_.linear = v_before.linear;
  relative_velocity_.offset = v_before.offset;
  relative_velocity_.offset.noalias() -= object_jacobian_ * object_.twist;
  maps_.normal_velocity_before.linear.noalias() = normals_ * relative_velocity_.linear;
  maps_.normal_velocity_before.offset.noalias() = normals_ * relative_velocity_.offset;
}

void SimultaneousImpactModel::solveImpulses(const model::Data& data) {
  // W = S J M^-1 J^T S^T + S G M_o^-1 G^T S^T, M^-1 by the L^T D L factor (no explicit M^-1).
  selected_jacobian_.noalias() = selection_ * jacobian_;
  minv_selected_jacobian_t_ = selected_jacobian_.transpose();
  model::solveM(model_, data, minv_selected_jacobian_t_);
  selected_object_jacobian_.noalias() = selection_ * object_jacobian_;
  object_response_.noalias() = object_inverse_inertia_ * selected_object_jacobian_.transpose();
  maps_.delassus.noalias() = selected_jacobian_ * minv_selected_jacobian_t_;
  maps_.delassus.noalias() += selected_object_jacobian_ * object_response_;
  delassus_factor_.compute(maps_.delassus);
  const auto& pivots = delassus_factor_.vectorD();
  const double largest = pivots.cwiseAbs().maxCoeff();
  if (delassus_factor_.info() != Eigen::Success ||
      pivots.minCoeff() <= model::kTaskRankTolerance * largest) {
    throw std::runtime_error(
        "SimultaneousImpactModel: the contacts are dependent (Delassus matrix singular: two "
        "contacts at one point, or a translational singularity)");
  }
  // lambda = W^-1 T v_rel- (Newton restitution on every contact at once).
  impulse_gain_ = delassus_factor_.solve(target_);
  lambda_.linear.noalias() = impulse_gain_ * relative_velocity_.linear;
  lambda_.offset.noalias() = impulse_gain_ * relative_velocity_.offset;
}

void SimultaneousImpactModel::propagate(const model::Data& data, double dt) {
  SimultaneousImpactMaps& maps = maps_;
  // I = S^T lambda, n_k^T I_k, F_k = I_k / delta_t_k.
  maps.impulse.linear.noalias() = selection_.transpose() * lambda_.linear;
  maps.impulse.offset.noalias() = selection_.transpose() * lambda_.offset;
  maps.normal_impulse.linear.noalias() = normals_ * maps.impulse.linear;
  maps.normal_impulse.offset.noalias() = normals_ * maps.impulse.offset;
  for (int k = 0; k < numContacts(); ++k) {
    const double inverse_duration = 1.0 / contacts_[k].impact_duration;
    maps.impulsive_force.linear.middleRows(3 * k, 3) =
        inverse_duration * maps.impulse.linear.middleRows(3 * k, 3);
    maps.impulsive_force.offset.segment<3>(3 * k) =
        inverse_duration * maps.impulse.offset.segment<3>(3 * k);
  }
  // dqd = M^-1 J^T S^T lambda; qd+ = qd + dt qdd + dqd; dtau = J^T F.
  maps.joint_velocity_jump.linear.noalias() = minv_selected_jacobian_t_ * lambda_.linear;
  maps.joint_velocity_jump.offset.noalias() = minv_selected_jacobian_t_ * lambda_.offset;
  maps.joint_velocity_after.linear = maps.joint_velocity_jump.linear;
  maps.joint_velocity_after.linear.diagonal().array() += dt;
  maps.joint_velocity_after.offset = data.qd + maps.joint_velocity_jump.offset;
  maps.torque_jump.linear.noalias() = jacobian_.transpose() * maps.impulsive_force.linear;
  maps.torque_jump.offset.noalias() = jacobian_.transpose() * maps.impulsive_force.offset;
  // dnu = -M_o^-1 G^T S^T lambda (the object takes -I_k at p_k); nu+ = nu + dnu.
  maps.object_twist_jump.linear.noalias() = -object_response_ * lambda_.linear;
  maps.object_twist_jump.offset.noalias() = -object_response_ * lambda_.offset;
  maps.object_twist_after.linear = maps.object_twist_jump.linear;
  maps.object_twist_after.offset = object_.twist + maps.object_twist_jump.offset;
  // g+ = g- + N (J dqd - G dnu), from the velocity jumps (not from W lambda).
  point_change_.noalias() = jacobian_ * maps.joint_velocity_jump.linear;
  point_change_.noalias() -= object_jacobian_ * maps.object_twist_jump.linear;
  point_change_offset_.noalias() = jacobian_ * maps.joint_velocity_jump.offset;
  point_change_offset_.noalias() -= object_jacobian_ * maps.object_twist_jump.offset;
  maps.normal_velocity_after.linear = maps.normal_velocity_before.linear;
  maps.normal_velocity_after.linear.noalias() += normals_ * point_change_;
  maps.normal_velocity_after.offset = maps.normal_velocity_before.offset;
  maps.normal_velocity_after.offset.noalias() += normals_ * point_change_offset_;

  for (int k = 0; k < numContacts(); ++k) {
    status_[k].separating = maps.normal_velocity_before.offset[k] > 0.0;
    status_[k].pulling = maps.normal_impulse.offset[k] < -kPullingTolerance;
  }
}

bool SimultaneousImpactModel::pullingAt(const Eigen::Ref<const Eigen::VectorXd>& qdd,
                                        double tolerance, std::vector<bool>* pulling) const {
  Eigen::VectorXd& impulses = pulling_scratch_;
  impulses = maps_.normal_impulse.offset;
  impulses.noalias() += maps_.normal_impulse.linear * qdd;
  bool any = false;
  for (int k = 0; k < numContacts(); ++k) {
    const bool pulls = impulses[k] < -tolerance;
    any = any || pulls;
    if (pulling) (*pulling)[k] = pulls;
  }
  return any;
}

}  // namespace jolt::control
