#include "jolt/control/kinds/impact_constraint.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "jolt/control/kind.h"
#include "jolt/control/validation.h"

namespace jolt::control {

namespace {
// Below this normal approach speed the joint velocity direction of the approach is taken as
// qd / kApproachDirectionMinSpeed (at rest the post-impact velocity is the jump alone) [m/s].
constexpr double kApproachDirectionMinSpeed = 0.05;
// v_cap may fall at most this fraction of approach_deceleration per second: riding the
// envelope already takes the deceleration a, a falling cap adds (v_cap / v) dv_cap/dt to it.
constexpr double kCapFallFraction = 0.2;
}  // namespace

ImpactConstraint::ImpactConstraint(const model::Model& model, ExpectedContact contact,
                                   ImpactBounds bounds, ImpactLearning learning)
    : Constraint("impact[" + contact.name + "]"),
      impact_model_(model, contact),
      bounds_(std::move(bounds)),
      has_force_row_(std::isfinite(contact.max_impulsive_force)),
      has_approach_row_(contact.approach_deceleration > 0.0),
      configured_(contact.uncertainty),
      learning_(learning) {
  const int nv = model.nv();
  requireFiniteVector(bounds_.joint_velocity, nv, "impact joint_velocity bounds");
  requireFiniteVector(bounds_.torque, nv, "impact torque bounds");
  if (!(bounds_.joint_velocity.array() > 0.0).all() || !(bounds_.torque.array() > 0.0).all()) {
    throw std::invalid_argument("impact bounds of '" + contact.name + "' must be > 0");
  }
  if (learning_.window < 1 || learning_.window > ImpactLearning::kMaxWindow ||
      !(learning_.restitution_margin >= 0.0) || !(learning_.duration_margin >= 0.0) ||
      !(learning_.early_restitution_margin >= 0.0) || !(learning_.early_duration_margin >= 0.0)) {
    throw std::invalid_argument("impact learning of '" + contact.name +
                                "': window in [1, 16], margins >= 0");
  }
  if (learning_.enabled && !configured_) {
    throw std::invalid_argument("impact contact '" + contact.name +
                                "': identification narrows a robust set; give one (robust:)");
  }
  approach_direction_.setZero(nv);
  // Nominal rows: one family each. Robust rows: the same families at every vertex.
  std::vector<std::string> vertices{""};
  if (configured_) {
    vertex_normals_ = normalConeVertices(contact.normal, configured_->normal_cone_angle);
    impact_model_.resizeVertexMaps(&vertex_maps_);
    vertices.clear();
    for (const char* side : {"lo", "hi"}) {
      for (size_t k = 0; k < vertex_normals_.size(); ++k) {
        vertices.push_back(std::string("@") + side +
                           (vertex_normals_.size() > 1 ? ".n" + std::to_string(k) : ""));
      }
    }
  }
  for (const std::string& vertex : vertices) {
    const std::string contact_name = contact.name + vertex;
    for (const model::Joint& joint : model.joints()) {
      row_names_.push_back("post_impact_joint_velocity[" + contact_name + ":" + joint.name + "]");
    }
    for (const model::Joint& joint : model.joints()) {
      row_names_.push_back("post_impact_torque[" + contact_name + ":" + joint.name + "]");
    }
    if (has_force_row_) row_names_.push_back("impulsive_force[" + contact_name + "]");
  }
  if (has_approach_row_) row_names_.push_back("impact_approach[" + contact.name + "]");
}

int ImpactConstraint::rowsPerVertex() const {
  return 2 * static_cast<int>(bounds_.torque.size()) + (has_force_row_ ? 1 : 0);
}

ImpactVertex ImpactConstraint::vertex(int index) const {
  const ImpactUncertainty& set = *impact_model_.contact().uncertainty;
  const int normals = static_cast<int>(vertex_normals_.size());
  const Eigen::Vector3d& normal = vertex_normals_[index % normals];
  return index < normals ? lowVertex(set, normal) : highVertex(set, normal);
}

void ImpactConstraint::update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
                              BoundSet&) {
  const double horizon = impact_model_.contact().prediction_horizon > 0.0
                             ? impact_model_.contact().prediction_horizon
                             : context.dt;
  affordable_speed_ = allowed_approach_speed_ = kInfinity;
  if (!surface_known_) return;  // an attached object not seen yet: no rows, nothing to predict
  // The established contacts of this cycle are the supports that share the impulse.
  impact_model_.update(*context.data, horizon, context.contacts);
  const ImpactMaps& maps = impact_model_.maps();
  const ExpectedContact& contact = impact_model_.contact();
  if (!maps.in_impact_zone) {
    if (has_approach_row_) updateApproachRow(context, A, lower);
    return;
  }
  previous_cap_ = kInfinity;
  if (robust()) {
    updateRobustRows(context, A, lower, upper);
    return;
  }
  // Rows stay at -inf/+inf outside the zone and while the contact point separates from the
  // surface (n^T J qd > 0, e.g. the retreat after the impact): the linear jump model would
  // predict a "pulling" impulse there (docs/impact.md caveats).
  if (contact.normal.dot(maps.contact_velocity_before.offset) > 0.0) return;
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
  // The offset h + dtau stays an expression (a VectorXd of it was a heap temporary per cycle).
  const auto torque_offset = context.data->bias + maps.torque_jump.offset;
  lower.segment(nv, nv) = -bounds_.torque - torque_offset;
  upper.segment(nv, nv) = bounds_.torque - torque_offset;

  // Normal impulsive force n^T F <= F_max.
  if (has_force_row_) {
    const Eigen::Vector3d& n = contact.normal;
    A.block(2 * nv, 0, 1, nv).noalias() = n.transpose() * maps.impulsive_force.linear;
    upper[2 * nv] = contact.max_impulsive_force - n.dot(maps.impulsive_force.offset);
  }
}

void ImpactConstraint::updateRobustRows(const ControlContext& context,
                                        Eigen::Ref<Eigen::MatrixXd> A,
                                        Eigen::Ref<Eigen::VectorXd> lower,
                                        Eigen::Ref<Eigen::VectorXd> upper) {
  const ExpectedContact& contact = impact_model_.contact();
  const int nv = context.nv();
  const int block = rowsPerVertex();
  for (int v = 0; v < numVertices(); ++v) {
    impact_model_.evaluateVertex(*context.data, vertex(v), context.contacts, &vertex_maps_);
    // Separating under this vertex's normal: no impact along it (the rows stay relaxed).
    if (vertex_maps_.normal_velocity > 0.0) continue;
    const int row = v * block;
    A.block(row, 0, nv, nv) = vertex_maps_.joint_velocity_after.linear;
    lower.segment(row, nv) = -bounds_.joint_velocity - vertex_maps_.joint_velocity_after.offset;
    upper.segment(row, nv) = bounds_.joint_velocity - vertex_maps_.joint_velocity_after.offset;
    A.block(row + nv, 0, nv, nv) = context.data->mass_matrix + vertex_maps_.torque_jump.linear;
    if (context.numLambda() > 0) {
      A.block(row + nv, nv, nv, context.numLambda()) = -context.contact_torque_map;
    }
    lower.segment(row + nv, nv) =
        -bounds_.torque - context.data->bias - vertex_maps_.torque_jump.offset;
    upper.segment(row + nv, nv) =
        bounds_.torque - context.data->bias - vertex_maps_.torque_jump.offset;
    if (has_force_row_) {
      A.block(row + 2 * nv, 0, 1, nv) = vertex_maps_.normal_force.linear;
      upper[row + 2 * nv] = contact.max_impulsive_force - vertex_maps_.normal_force.offset[0];
    }
  }
}

double ImpactConstraint::affordableSpeedOf(const ControlContext& context,
                                           const Eigen::VectorXd& torque_per_speed,
                                           double force_per_speed,
                                           const Eigen::VectorXd& jump_per_speed) const {
  const int nv = context.nv();
  // Torque and force rows: |h_i + s dtau_i(1)| <= tau_res_i, s n^T F(1) <= F_max.
  double cap = kInfinity;
  for (int i = 0; i < nv; ++i) {
    const double per_speed = std::abs(torque_per_speed[i]);
    if (per_speed <= 0.0) continue;
    const double room = bounds_.torque[i] - std::abs(context.data->bias[i]);
    cap = std::min(cap, std::max(0.0, room) / per_speed);
  }
  if (has_force_row_ && force_per_speed > 0.0) {
    cap = std::min(cap, impact_model_.contact().max_impulsive_force / force_per_speed);
  }
  // Post-impact joint velocity rows: at normal speed s the joint velocity is s u (the approach
  // velocity scaled, approach_direction_) and the jump s w: |s (u_i + w_i)| <= qd_max_i.
  for (int i = 0; i < nv; ++i) {
    const double per_speed = std::abs(approach_direction_[i] + jump_per_speed[i]);
    if (per_speed <= 0.0) continue;
    cap = std::min(cap, bounds_.joint_velocity[i] / per_speed);
  }
  return cap;
}

void ImpactConstraint::attachToObject(const std::string& object,
                                      const Eigen::Vector3d& surface_point,
                                      const Eigen::Vector3d& normal) {
  if (object.empty()) throw std::invalid_argument("impact contact: empty object name");
  if (!surface_point.allFinite() || !normal.allFinite() || !(normal.norm() > 1e-9)) {
    throw std::invalid_argument("impact contact '" + impact_model_.contact().name +
                                "': bad surface in the frame of object '" + object + "'");
  }
  object_ = object;
  object_surface_point_ = surface_point;
  object_normal_ = normal.normalized();
  surface_known_ = false;
}

bool ImpactConstraint::setObjectPose(const std::string& object,
                                     const Eigen::Isometry3d& world_from_object) {
  if (object_.empty() || object != object_) return false;
  requireRotation(world_from_object.linear(), "object '" + object + "' orientation");
  impact_model_.setSurface(world_from_object * object_surface_point_,
                           world_from_object.linear() * object_normal_);
  if (configured_) {
    vertex_normals_ =
        normalConeVertices(impact_model_.contact().normal, configured_->normal_cone_angle);
  }
  surface_known_ = true;
  return true;
}

void ImpactConstraint::updateApproachRow(const ControlContext& context,
                                         Eigen::Ref<Eigen::MatrixXd> A,
                                         Eigen::Ref<Eigen::VectorXd> lower) {
  const ImpactMaps& maps = impact_model_.maps();
  const ExpectedContact& contact = impact_model_.contact();
  const int nv = context.nv();
  const Eigen::Vector3d& n = contact.normal;
  const model::Matrix3Xd& J = impact_model_.contactJacobian();
  // The joint velocity per unit normal approach speed: u = qd / s, s = -n^T J qd (floored).
  const double approach_speed = -n.dot(J * context.data->qd);
  approach_direction_ = context.data->qd / std::max(approach_speed, kApproachDirectionMinSpeed);
  // v_cap: the normal speed whose impact the torque rows (with the static torque h, qdd = 0),
  // the force row and the post-impact joint velocity rows afford; over every vertex when robust.
  double cap = kInfinity;
  if (robust()) {
    for (int v = 0; v < numVertices(); ++v) {
      impact_model_.evaluateVertex(*context.data, vertex(v), context.contacts, &vertex_maps_);
      cap = std::min(cap, affordableSpeedOf(context, vertex_maps_.torque_jump_per_speed,
                                            vertex_maps_.normal_force_per_speed,
                                            vertex_maps_.joint_velocity_jump_per_speed));
    }
  } else {
    cap = affordableSpeedOf(context, maps.torque_jump_per_speed, maps.normal_force_per_speed,
                            maps.joint_velocity_jump_per_speed);
  }
  // The cap moves with the configuration and with the joint velocity direction u; falling
  // faster than the arm may brake along the envelope would ask the one-step row for more than
  // the acceleration limits give (an infeasible cycle just before the zone, measured with the
  // velocity rows at 0.4x): its fall is limited to approach_deceleration (the exact rows take
  // over inside the zone).
  const double raw_cap = kApproachCapMargin * cap;
  affordable_speed_ =
      std::isfinite(previous_cap_)
          ? std::max(raw_cap,
                     previous_cap_ - kCapFallFraction * contact.approach_deceleration * context.dt)
          : raw_cap;
  previous_cap_ = affordable_speed_;
  // Braking envelope: reach v_cap at the zone boundary with the deceleration a (the nearest
  // the surface may be).
  const double distance_to_zone =
      std::max(0.0, maps.nearest_surface_distance - contact.zone_distance);
  allowed_approach_speed_ = std::sqrt(affordable_speed_ * affordable_speed_ +
                                      2.0 * contact.approach_deceleration * distance_to_zone);
  // n^T (J (qd + dt qdd) + dt Jdot qd) >= -v_allowed (one step ahead, like the velocity limits).
  const int row = numRows() - 1;
  A.block(row, 0, 1, nv).noalias() = (context.dt * n.transpose()) * J;
  lower[row] = -allowed_approach_speed_ - n.dot(J * context.data->qd) -
               context.dt * n.dot(impact_model_.contactJdotQd());
}

std::vector<ObjectNeed> ImpactConstraint::requiredObjects() const {
  if (object_.empty()) return {};
  return {ObjectNeed{object_, object_origin_}};
}

bool ImpactConstraint::expectedImpact(const Eigen::VectorXd& qdd, ExpectedImpact* impact) const {
  if (!enabled() || !active()) return false;
  const ImpactMaps& maps = impact_model_.maps();
  impact->contact = impact_model_.contact().name;
  impact->surface_distance = maps.surface_distance;
  impact->frame = impact_model_.contact().frame;
  impact->offset = impact_model_.contact().offset;
  impact->normal = impact_model_.contact().normal;
  impact->joint_velocity_jump = qdd.size() == maps.joint_velocity_jump.linear.cols()
                                    ? maps.joint_velocity_jump.evaluate(qdd)
                                    : maps.joint_velocity_jump.offset;
  return true;
}

bool ImpactConstraint::observeImpact(const ObservedImpact& impact) {
  if (!learning_.enabled || impact.contact != impact_model_.contact().name) return false;
  const double e = impact.restitution, duration = impact.impact_duration;
  if (!std::isfinite(e) || !std::isfinite(duration) || !(duration > 0.0)) return false;
  // A restitution outside [0, 1] is a measurement artefact (e.g. the controller's own
  // acceleration during the phase): clamp it into the physical range.
  const double e_estimate = std::clamp(e, 0.0, 1.0);
  const int slot = observed_ % ImpactLearning::kMaxWindow;
  restitution_estimates_[slot] = e_estimate;
  duration_estimates_[slot] = duration;
  ++observed_;
  // The hull of the last `window` estimates, widened by the margins.
  const int count = std::min(observed_, learning_.window);
  Eigen::Vector2d e_hull(kInfinity, -kInfinity), duration_hull(kInfinity, -kInfinity);
  for (int k = 0; k < count; ++k) {
    const int index = (observed_ - 1 - k) % ImpactLearning::kMaxWindow;
    e_hull[0] = std::min(e_hull[0], restitution_estimates_[index]);
    e_hull[1] = std::max(e_hull[1], restitution_estimates_[index]);
    duration_hull[0] = std::min(duration_hull[0], duration_estimates_[index]);
    duration_hull[1] = std::max(duration_hull[1], duration_estimates_[index]);
  }
  const ImpactUncertainty& prior = *configured_;
  const bool inside = e_hull[0] >= prior.restitution[0] && e_hull[1] <= prior.restitution[1] &&
                      duration_hull[0] >= prior.impact_duration[0] &&
                      duration_hull[1] <= prior.impact_duration[1];
  if (!(e_estimate >= prior.restitution[0] && e_estimate <= prior.restitution[1] &&
        duration >= prior.impact_duration[0] && duration <= prior.impact_duration[1])) {
    ++outside_configured_;
  }
  ImpactUncertainty set = prior;
  const auto narrow = [inside](const Eigen::Vector2d& hull, double margin, double floor,
                               double ceiling, const Eigen::Vector2d& configured) {
    Eigen::Vector2d widened(std::max(floor, hull[0] - margin), std::min(ceiling, hull[1] + margin));
    if (inside) {
      return Eigen::Vector2d(std::max(widened[0], configured[0]),
                             std::min(widened[1], configured[1]));
    }
    return Eigen::Vector2d(std::min(widened[0], configured[0]),
                           std::max(widened[1], configured[1]));
  };
  // Fewer estimates than the window: wider margins (ImpactLearning).
  const double missing =
      static_cast<double>(learning_.window - count) / static_cast<double>(learning_.window);
  set.restitution =
      narrow(e_hull, learning_.restitution_margin + missing * learning_.early_restitution_margin,
             0.0, 1.0, prior.restitution);
  set.impact_duration =
      narrow(duration_hull, learning_.duration_margin + missing * learning_.early_duration_margin,
             ExpectedContactConfig::kMinImpactDuration, ExpectedContactConfig::kMaxImpactDuration,
             prior.impact_duration);
  // The nominal (IMPACT_EVENT's prediction) follows the latest estimate, inside the new set.
  impact_model_.setImpactParameters(
      std::clamp(e_estimate, set.restitution[0], set.restitution[1]),
      std::clamp(duration, set.impact_duration[0], set.impact_duration[1]));
  impact_model_.setUncertainty(set);
  return true;
}

bool ImpactConstraint::impactParameterSet(const std::string& contact,
                                          ImpactParameterSet* set) const {
  const ExpectedContact& model_contact = impact_model_.contact();
  if (contact != model_contact.name) return false;
  if (model_contact.uncertainty) {
    set->restitution = model_contact.uncertainty->restitution;
    set->impact_duration = model_contact.uncertainty->impact_duration;
  } else {
    set->restitution.setConstant(model_contact.restitution);
    set->impact_duration.setConstant(model_contact.impact_duration);
  }
  return true;
}

ImpactBounds impactBoundsFromConfig(const ImpactBoundsConfig& config, const model::Model& model) {
  ImpactBounds bounds;
  bounds.joint_velocity =
      config.joint_velocity_bounds ? *config.joint_velocity_bounds : model.velocityLimits();
  if (!(bounds.joint_velocity.array() > 0.0).all()) {
    throw FieldError("joint_velocity_bounds", "joint velocity bounds must be > 0");
  }
  bounds.torque = model.effortLimits() * config.torque_resilience_fraction;
  return bounds;
}

std::vector<ImpactConstraintSettings> impactConstraintSettings(const ImpactConstraintConfig& config,
                                                               const model::Model& model) {
  const ImpactBounds bounds = impactBoundsFromConfig(config.bounds, model);
  std::vector<ImpactConstraintSettings> result;
  for (size_t i = 0; i < config.contacts.size(); ++i) {
    const ExpectedContactConfig& entry = config.contacts[i];
    const std::string field = "contacts[" + std::to_string(i) + "]";
    ExpectedContact contact = entry.contact;
    for (const ImpactConstraintSettings& other : result) {
      if (other.contact.name == contact.name) {
        throw FieldError(field + ".name", "duplicate contact name '" + contact.name + "'");
      }
    }
    contact.frame = frameIdOrThrow(model, entry.frame, field + ".frame");
    ImpactLearning learning;
    if (entry.robust) {
      const ExpectedContactConfig::Robust& robust = *entry.robust;
      ImpactUncertainty set;
      set.restitution =
          robust.restitution.value_or(Eigen::Vector2d(contact.restitution, contact.restitution));
      set.impact_duration = robust.impact_duration.value_or(
          Eigen::Vector2d(contact.impact_duration, contact.impact_duration));
      set.surface_tolerance = robust.surface_tolerance;
      set.normal_cone_angle = robust.normal_cone_deg / kDegreesPerRadian;
      learning = robust.learning;
      try {
        validateUncertainty(contact, set);
      } catch (const std::invalid_argument& error) {
        throw FieldError(field + ".robust", error.what());
      }
      contact.uncertainty = set;
    }
    try {
      validateExpectedContact(model, contact);
    } catch (const std::invalid_argument& error) {
      throw FieldError(field, error.what());
    }
    result.push_back({std::move(contact), bounds, entry.object, learning});
  }
  return result;
}

namespace {
std::vector<std::unique_ptr<Constraint>> buildImpactConstraints(
    const ImpactConstraintConfig& config, const KindBuildContext& context) {
  std::vector<std::unique_ptr<Constraint>> constraints;
  std::vector<ImpactConstraintSettings> all = impactConstraintSettings(config, *context.model);
  for (size_t i = 0; i < all.size(); ++i) {
    ImpactConstraintSettings& settings = all[i];
    const Eigen::Vector3d object_point = settings.contact.surface_point;
    const Eigen::Vector3d object_normal = settings.contact.normal;
    auto constraint = std::make_unique<ImpactConstraint>(
        *context.model, std::move(settings.contact), std::move(settings.bounds), settings.learning);
    if (!settings.object.empty()) {
      constraint->attachToObject(settings.object, object_point, object_normal);
      constraint->setObjectOrigin({context.origin.file, context.origin.path + ".contacts[" +
                                                            std::to_string(i) + "].object"});
    }
    constraints.push_back(std::move(constraint));
  }
  return constraints;
}
}  // namespace

JOLT_REGISTER_CONSTRAINT_KIND(ImpactConstraint::kType, ImpactConstraintConfig,
                              buildImpactConstraints);

}  // namespace jolt::control
