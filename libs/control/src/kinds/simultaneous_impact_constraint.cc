#include "jolt/control/kinds/simultaneous_impact_constraint.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "jolt/control/kind.h"
#include "jolt/control/validation.h"

namespace jolt::control {

namespace {

std::vector<SimultaneousContact> modelContacts(const SimultaneousImpactSettings& settings) {
  std::vector<SimultaneousContact> contacts;
  for (const SimultaneousContactSpec& spec : settings.contacts) contacts.push_back(spec.contact);
  return contacts;
}

// The COM frame of an object whose frame is at `world_from_object` (the model's FreeObject pose).
Eigen::Isometry3d comPose(const Eigen::Isometry3d& world_from_object, const Eigen::Vector3d& com) {
  Eigen::Isometry3d pose = world_from_object;
  pose.translation() = world_from_object * com;
  return pose;
}

}  // namespace

SimultaneousImpactConstraint::SimultaneousImpactConstraint(const model::Model& model,
                                                           SimultaneousImpactSettings settings)
    : Constraint(std::string(kType) + "[" + settings.name + "]"),
      settings_(std::move(settings)),
      model_(model, modelContacts(settings_), settings_.impulse_model, settings_.object.object) {
  const int nv = model.nv();
  requirePositiveVector(settings_.bounds.joint_velocity, nv, name() + " joint_velocity bounds");
  requirePositiveVector(settings_.bounds.torque, nv, name() + " torque bounds");
  if (!(settings_.zone_distance >= 0.0) || !(settings_.prediction_horizon >= 0.0) ||
      !std::isfinite(settings_.prediction_horizon)) {
    throw std::invalid_argument(name() + ": zone_distance and prediction_horizon must be >= 0");
  }
  const int k = static_cast<int>(settings_.contacts.size());
  world_normals_.resize(k);
  world_surface_points_.resize(k);
  distances_.assign(k, kInfinity);
  for (int c = 0; c < k; ++c) {
    const SimultaneousContactSpec& spec = settings_.contacts[c];
    if (!spec.surface_point.allFinite()) {
      throw std::invalid_argument(name() + " contact '" + spec.contact.name +
                                  "': surface_point must be finite");
    }
    if (!(spec.max_impulsive_force > 0.0)) {
      throw std::invalid_argument(name() + " contact '" + spec.contact.name +
                                  "': max_impulsive_force must be > 0");
    }
    world_normals_[c] = spec.contact.normal;
    world_surface_points_[c] = spec.surface_point;
  }
  placeObjectContacts();
  // A tracked object is unknown until its first pose (nothing to predict an impact against).
  object_known_ = settings_.object.name.empty();
  for (const model::Joint& joint : model.joints()) {
    row_names_.push_back("post_impact_joint_velocity[" + settings_.name + ":" + joint.name + "]");
  }
  for (const model::Joint& joint : model.joints()) {
    row_names_.push_back("post_impact_torque[" + settings_.name + ":" + joint.name + "]");
  }
  for (const SimultaneousContactSpec& spec : settings_.contacts) {
    row_names_.push_back("normal_impulse[" + settings_.name + ":" + spec.contact.name + "]");
  }
}

void SimultaneousImpactConstraint::placeObjectContacts() {
  const Eigen::Isometry3d& pose = settings_.object.pose;
  for (size_t c = 0; c < settings_.contacts.size(); ++c) {
    const SimultaneousContactSpec& spec = settings_.contacts[c];
    if (!spec.contact.on_object) continue;
    world_normals_[c] = pose.linear() * spec.contact.normal;
    world_surface_points_[c] = pose * spec.surface_point;
    model_.setContactNormal(static_cast<int>(c), world_normals_[c]);
  }
}

void SimultaneousImpactConstraint::setObjectState(const Eigen::Isometry3d& world_from_object,
                                                  const Eigen::Matrix<double, 6, 1>& twist) {
  requireRotation(world_from_object.linear(), name() + " object orientation");
  if (!world_from_object.translation().allFinite()) {
    throw std::invalid_argument(name() + ": object position must be finite");
  }
  model_.setObjectState(comPose(world_from_object, settings_.object.com), twist);
  settings_.object.pose = world_from_object;
  settings_.object.object.twist = twist;
  placeObjectContacts();
  object_known_ = true;
}

bool SimultaneousImpactConstraint::setObjectPose(const std::string& object,
                                                 const Eigen::Isometry3d& world_from_object) {
  if (settings_.object.name.empty() || object != settings_.object.name) return false;
  // OBJECT_POSE carries no twist: the configured one (at rest by default) is kept.
  setObjectState(world_from_object, settings_.object.object.twist);
  return true;
}

std::vector<ObjectNeed> SimultaneousImpactConstraint::requiredObjects() const {
  if (settings_.object.name.empty()) return {};
  return {ObjectNeed{settings_.object.name, object_origin_}};
}

void SimultaneousImpactConstraint::update(const ControlContext& context,
                                          Eigen::Ref<Eigen::MatrixXd> A,
                                          Eigen::Ref<Eigen::VectorXd> lower,
                                          Eigen::Ref<Eigen::VectorXd> upper, BoundSet&) {
  active_ = false;
  if (!object_known_) return;  // a tracked object not seen yet: no rows
  // (b) some contact inside its zone.
  double nearest = kInfinity;
  for (size_t c = 0; c < settings_.contacts.size(); ++c) {
    const SimultaneousContact& contact = settings_.contacts[c].contact;
    const Eigen::Vector3d point =
        model::framePose(*context.model, *context.data, contact.frame) * contact.offset;
    distances_[c] = world_normals_[c].dot(point - world_surface_points_[c]);
    nearest = std::min(nearest, distances_[c]);
  }
  if (!(nearest < settings_.zone_distance)) return;
  const double horizon =
      settings_.prediction_horizon > 0.0 ? settings_.prediction_horizon : context.dt;
  try {
    model_.update(*context.data, horizon);
  } catch (const std::runtime_error&) {
    ++singular_updates_;  // W singular (dependent contacts, an arm singularity): rows relaxed
    return;
  }
  // (c) no contact separating at qdd = 0 (the model would predict a pulling impulse on it).
  for (const ContactStatus& status : model_.status()) {
    if (status.separating) return;
  }
  active_ = true;
  const SimultaneousImpactMaps& maps = model_.maps();
  const int nv = context.nv();
  const int k = model_.numContacts();

  // Post-impact joint velocity of every joint (seed 004 "qd-_{k+1} + Delta qd_{k+1} <= Bounds").
  A.block(0, 0, nv, nv) = maps.joint_velocity_after.linear;
  lower.head(nv) = -settings_.bounds.joint_velocity - maps.joint_velocity_after.offset;
  upper.head(nv) = settings_.bounds.joint_velocity - maps.joint_velocity_after.offset;

  // Torque plus torque jump within the impact-resilience bounds (as ImpactConstraint).
  A.block(nv, 0, nv, nv) = context.data->mass_matrix + maps.torque_jump.linear;
  if (context.numLambda() > 0) {
    A.block(nv, nv, nv, context.numLambda()) = -context.contact_torque_map;
  }
  const auto torque_offset = context.data->bias + maps.torque_jump.offset;
  lower.segment(nv, nv) = -settings_.bounds.torque - torque_offset;
  upper.segment(nv, nv) = settings_.bounds.torque - torque_offset;

  // Normal impulses: no contact pulls (the model's active set), at most F_max delta_t.
  A.block(2 * nv, 0, k, nv) = maps.normal_impulse.linear;
  for (int c = 0; c < k; ++c) {
    const SimultaneousContactSpec& spec = settings_.contacts[c];
    lower[2 * nv + c] = -maps.normal_impulse.offset[c];
    upper[2 * nv + c] =
        spec.max_impulsive_force * spec.contact.impact_duration - maps.normal_impulse.offset[c];
  }
}

bool SimultaneousImpactConstraint::expectedImpact(const Eigen::VectorXd& qdd,
                                                  ExpectedImpact* impact) const {
  if (!enabled() || !active_) return false;
  int nearest = 0;
  for (size_t c = 1; c < distances_.size(); ++c) {
    if (distances_[c] < distances_[nearest]) nearest = static_cast<int>(c);
  }
  const SimultaneousContact& contact = settings_.contacts[nearest].contact;
  const AffineMap& jump = model_.maps().joint_velocity_jump;
  impact->contact = contact.name;
  impact->surface_distance = distances_[nearest];
  impact->frame = contact.frame;
  impact->offset = contact.offset;
  impact->normal = world_normals_[nearest];
  impact->joint_velocity_jump = qdd.size() == jump.linear.cols() ? jump.evaluate(qdd) : jump.offset;
  return true;
}

SimultaneousImpactSettings simultaneousImpactSettings(
    const SimultaneousImpactConstraintConfig& config, const model::Model& model,
    const std::string& name) {
  SimultaneousImpactSettings settings;
  settings.name = name;
  settings.impulse_model = config.impulse_model;
  settings.zone_distance = config.zone_distance;
  settings.prediction_horizon = config.prediction_horizon;
  settings.bounds = impactBoundsFromConfig(config.bounds, model);
  bool any_on_object = false;
  for (size_t i = 0; i < config.contacts.size(); ++i) {
    const SimultaneousContactConfig& entry = config.contacts[i];
    const std::string field = "contacts[" + std::to_string(i) + "]";
    for (const SimultaneousContactSpec& other : settings.contacts) {
      if (other.contact.name == entry.contact.name) {
        throw FieldError(field + ".name", "duplicate contact name '" + entry.contact.name + "'");
      }
    }
    if (entry.contact.on_object && !config.object) {
      throw FieldError(field + ".on_object", "contact '" + entry.contact.name +
                                                 "' is on the object but no 'object' is given");
    }
    any_on_object |= entry.contact.on_object;
    SimultaneousContactSpec spec;
    spec.contact = entry.contact;
    spec.contact.frame = frameIdOrThrow(model, entry.frame, field + ".frame");
    spec.surface_point = entry.surface_point;
    spec.max_impulsive_force = entry.max_impulsive_force;
    settings.contacts.push_back(std::move(spec));
  }
  if (config.object) {
    const SimultaneousObjectConfig& object = *config.object;
    if (!any_on_object) {
      throw FieldError("object", "an object is given but no contact is on_object");
    }
    if (object.size.has_value() == object.inertia.has_value()) {
      throw FieldError(object.size ? "object.inertia" : "object.size",
                       "give exactly one of 'size' (a solid cuboid) and 'inertia'");
    }
    SimultaneousObjectSpec& spec = settings.object;
    spec.name = object.name;
    spec.com = object.com;
    spec.pose = object.pose.isometry();
    spec.object.mass = object.mass;
    spec.object.inertia = object.size ? cuboidInertia(object.mass, *object.size)
                                      : Eigen::Matrix3d(object.inertia->asDiagonal());
    spec.object.pose = comPose(spec.pose, spec.com);
    spec.object.twist = object.twist;
  }
  return settings;
}

namespace {
std::vector<std::unique_ptr<Constraint>> buildSimultaneousImpactConstraint(
    const SimultaneousImpactConstraintConfig& config, const KindBuildContext& context) {
  SimultaneousImpactSettings settings =
      simultaneousImpactSettings(config, *context.model, context.name);
  std::unique_ptr<SimultaneousImpactConstraint> constraint;
  try {
    constraint =
        std::make_unique<SimultaneousImpactConstraint>(*context.model, std::move(settings));
  } catch (const std::invalid_argument& error) {
    // The model's checks name the contact and the field (e.g. an inertia not positive
    // definite); the entry's contacts or object is where to look.
    const bool about_object = std::string(error.what()).find("object") != std::string::npos;
    throw FieldError(about_object && config.object ? "object" : "contacts", error.what());
  }
  constraint->setObjectOrigin({context.origin.file, context.origin.path + ".object.name"});
  return single(std::move(constraint));
}
}  // namespace

JOLT_REGISTER_CONSTRAINT_KIND(SimultaneousImpactConstraint::kType,
                              SimultaneousImpactConstraintConfig,
                              buildSimultaneousImpactConstraint);

}  // namespace jolt::control
