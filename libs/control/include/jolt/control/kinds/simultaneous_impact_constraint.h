// Kind `simultaneous_impact`: the impact-aware rows of K contacts that close in the same cycle
// (issue 18; seed 004 impulse distribution with several impacting contacts, "State jump =
// D qdd"; seed 000 §5.2 dual-arm grab), over ONE prediction of
// jolt/control/simultaneous_impact.h (SimultaneousImpactModel; docs/impact.md "Simultaneous
// impacts"). Where `impact` (kinds/impact_constraint.h) predicts each contact alone against an
// immovable surface, this kind couples the contacts through the robot's tree and through a
// shared free object (its mass and inertia matter: the box recoils and turns).
//
// YAML (controller.qp.constraints.<name>):
//   <name>:
//     type: simultaneous_impact
//     impulse_model: sticking | frictionless     (one for all contacts; default sticking)
//     zone_distance: 0.05        [m] rows live while some contact is this close to its surface
//     prediction_horizon: 0      [s] horizon of v- (0: the control period, seed 004's one step)
//     joint_velocity_bounds: [nv] | scalar       [rad/s] default: the URDF velocity limits
//     torque_resilience_fraction: 1.0            tau_res = fraction x effort limits
//     object:                    (the shared free rigid object; needed by on_object contacts)
//       name: box                tracked object: its OBJECT_POSE moves it (optional)
//       mass: 2.0                [kg]
//       size: [0.3, 0.3, 0.3]    [m] a solid cuboid (cuboidInertia), or
//       inertia: [Ixx, Iyy, Izz] [kg m^2] principal moments about the COM, object axes
//       com: [0, 0, 0]           [m] centre of mass in the object frame
//       pose: [x, y, z, qw, qx, qy, qz]   object frame -> world until a pose arrives
//       twist: [vx, vy, vz, wx, wy, wz]   [m/s, rad/s] COM velocity and angular velocity, world
//     contacts:                  (K >= 1; one normal_impulse row each)
//       - name: left_pad
//         frame: left_panda_contact
//         offset: [0.04, -0.04, 0]    [m] contact point in frame coordinates (default 0)
//         on_object: true              on the object (default false: a fixed, rigid surface)
//         normal: [0, 1, 0]            unit, surface/object -> robot; object frame if on_object
//         surface_point: [0, 0.15, 0]  [m] a point of the surface; object frame if on_object
//         restitution: 0.15            e in [0, 1]
//         impact_duration: 0.007       delta_t [s]
//         max_impulsive_force: 800     [N] F_max (default: no upper bound on the impulse)
//
// Rows over x = [qdd; lambda] (every map affine in qdd; the row count is fixed), `<name>` the
// entry's name:
//   post_impact_joint_velocity[<name>:<joint>]  -qd_max <= qd + dt qdd + dqd(qdd) <= qd_max
//   post_impact_torque[<name>:<joint>]          -tau_res <= M qdd + h - Jc^T G lambda
//                                                           + dtau(qdd) <= tau_res
//   normal_impulse[<name>:<contact>]            0 <= n_k^T I_k(qdd) <= F_max,k delta_t,k
// for every joint of the model (both arms of the dual Panda) and every contact. The bounds are
// those of `impact` (impactBoundsFromConfig: one helper for both kinds). normal_impulse >= 0 is
// the active-set assumption of the model (no contact pulls; simultaneous_impact.h) imposed on
// the QP's qdd.
//
// Activation. The rows are live (else -inf/+inf) while (a) the object's state is known (a
// tracked object: after its first pose), (b) some contact is inside its zone, d_k = n_k^T (p_k
// - s_k) < zone_distance (the first contact to close arms the rows: a late arm is still
// predicted to close in the same cycle, the model's assumption), and (c) no contact separates
// at qdd = 0 (g_k- > 0, e.g. the hold after the grab or the retreat: the equality model would
// predict a pulling impulse there, simultaneous_impact.h). A singular Delassus matrix (e.g. an
// arm at a translational singularity) relaxes the rows for that cycle and is counted
// (singularUpdates()).
//
// Object state. From the config (`pose`, `twist`); with `object.name` every OBJECT_POSE of that
// object (Constraint::setObjectPose, as `impact`'s `object:` surfaces) moves the object, the
// on_object normals and surface points with it, and the rows stay inactive until the first one
// arrives. setObjectState() sets pose and twist directly (a caller with a twist estimate).
//
// Not modelled here (docs/impact.md): the established contacts of the cycle as supports of the
// impulse (SimultaneousImpactModel has none; their lambda only enter the torque rows), robust
// parameter sets, the braking envelope of `impact`.
//
// Allocation: update() does not allocate (test_control_allocation
// TheSimultaneousImpactConstraintUpdateDoesNotAllocate), except on the singular-W error path.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/constraint.h"
#include "jolt/control/kinds/impact_constraint.h"
#include "jolt/control/simultaneous_impact.h"

namespace jolt::control {

// One contact as the constraint keeps it: the model's contact plus the surface and bound the
// rows need. contact.normal and surface_point are world vectors, or object-frame vectors for an
// on_object contact (the constraint hands the model the world normal of the current pose).
struct SimultaneousContactSpec {
  SimultaneousContact contact;
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();
  double max_impulsive_force = kInfinity;  // [N]
};

// The object as configured: its inertial data and the pose/twist until the runtime overrides.
struct SimultaneousObjectSpec {
  std::string name;                                        // "" = not tracked
  FreeObject object;                                       // pose = the COM frame, world
  Eigen::Vector3d com = Eigen::Vector3d::Zero();           // in the object frame [m]
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // object frame -> world
};

struct SimultaneousImpactSettings {
  std::string name;  // the entry's name (row names)
  std::vector<SimultaneousContactSpec> contacts;
  ImpulseModel impulse_model = ImpulseModel::kSticking;
  double zone_distance = ExpectedContact{}.zone_distance;  // [m]
  double prediction_horizon = 0.0;                         // [s], 0: the control period
  SimultaneousObjectSpec object;
  ImpactBounds bounds;
};

class SimultaneousImpactConstraint : public Constraint {
 public:
  static constexpr const char* kType = "simultaneous_impact";

  // std::invalid_argument naming the contact/field (SimultaneousImpactModel's checks, bounds of
  // the wrong size or not > 0, zone_distance < 0, F_max <= 0).
  SimultaneousImpactConstraint(const model::Model& model, SimultaneousImpactSettings settings);

  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

  // OBJECT_POSE of the tracked object: moves the object and its contacts' surfaces.
  bool setObjectPose(const std::string& object,
                     const Eigen::Isometry3d& world_from_object) override;
  std::vector<ObjectNeed> requiredObjects() const override;
  void setObjectOrigin(ConfigOrigin where) { object_origin_ = std::move(where); }
  // Pose (object frame -> world) and twist ([v_com; w], world) before the impact; the object
  // is then known. Validated as SimultaneousImpactModel::setObjectState.
  void setObjectState(const Eigen::Isometry3d& world_from_object,
                      const Eigen::Matrix<double, 6, 1>& twist);
  // The nearest contact in its zone with the joint velocity jump of the whole prediction.
  bool expectedImpact(const Eigen::VectorXd& qdd, ExpectedImpact* impact) const override;

  const SimultaneousImpactModel& impactModel() const { return model_; }
  const SimultaneousImpactSettings& settings() const { return settings_; }
  bool active() const { return active_; }
  bool objectKnown() const { return object_known_; }
  // Signed distance of contact k to its surface at the last update [m].
  double surfaceDistance(int contact) const { return distances_[contact]; }
  int singularUpdates() const { return singular_updates_; }

 private:
  // World normals and surface points of the on_object contacts for the current object pose.
  void placeObjectContacts();

  SimultaneousImpactSettings settings_;
  SimultaneousImpactModel model_;
  std::vector<Eigen::Vector3d> world_normals_, world_surface_points_;
  std::vector<double> distances_;
  bool object_known_ = true;
  bool active_ = false;
  int singular_updates_ = 0;
  ConfigOrigin object_origin_;
};

// --- config ----------------------------------------------------------------------------------

struct SimultaneousContactConfig {
  SimultaneousContact contact;
  std::string frame;
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();
  double max_impulsive_force = kInfinity;

  void Serialize(config::Archive* a) {
    a->Visit("name", &contact.name, config::Required().nonEmpty());
    a->Visit("frame", &frame, config::Required().nonEmpty());
    a->Visit("offset", &contact.offset);
    a->Visit("on_object", &contact.on_object);
    a->Visit("normal", &contact.normal, config::Unit().required());
    a->Visit("surface_point", &surface_point, config::Required());
    a->Visit("restitution", &contact.restitution, config::Range(0.0, 1.0).required());
    a->Visit("impact_duration", &contact.impact_duration,
             config::Range(ExpectedContactConfig::kMinImpactDuration,
                           ExpectedContactConfig::kMaxImpactDuration)
                 .required());
    a->Visit("max_impulsive_force", &max_impulsive_force,
             config::Range(ExpectedContactConfig::kMinForce, ExpectedContactConfig::kMaxForce));
  }
};

struct SimultaneousObjectConfig {
  static constexpr double kMaxMass = 1e4;     // [kg]
  static constexpr double kMaxSize = 10.0;    // [m]
  static constexpr double kMaxInertia = 1e4;  // [kg m^2]
  static constexpr double kMaxSpeed = 100.0;  // [m/s, rad/s] twist components
  std::string name;
  double mass = 1.0;
  std::optional<Eigen::Vector3d> size;     // a solid cuboid's edges [m]
  std::optional<Eigen::Vector3d> inertia;  // principal moments, object axes [kg m^2]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  config::Pose pose;
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();

  void Serialize(config::Archive* a) {
    a->Visit("name", &name, config::NonEmpty());
    a->Visit("mass", &mass,
             config::Range(ExpectedContactConfig::kMinObjectMass, kMaxMass).required());
    a->Visit("size", &size, config::Range(0.0, kMaxSize));
    a->Visit("inertia", &inertia, config::Range(0.0, kMaxInertia));  // one of the two
    a->Visit("com", &com);
    a->VisitPose("pose", &pose);
    a->Visit("twist", &twist, config::Range(-kMaxSpeed, kMaxSpeed));
  }
};

struct SimultaneousImpactConstraintConfig {
  std::vector<SimultaneousContactConfig> contacts;
  ImpulseModel impulse_model = ImpulseModel::kSticking;
  double zone_distance = ExpectedContact{}.zone_distance;
  double prediction_horizon = 0.0;
  std::optional<SimultaneousObjectConfig> object;
  ImpactBoundsConfig bounds;

  void Serialize(config::Archive* a) {
    a->Visit("contacts", &contacts, config::Required().nonEmpty());
    a->VisitChoice(
        "impulse_model", &impulse_model,
        {{"sticking", ImpulseModel::kSticking}, {"frictionless", ImpulseModel::kFrictionless}});
    a->Visit("zone_distance", &zone_distance,
             config::Range(0.0, ExpectedContactConfig::kMaxZoneDistance));
    a->Visit("prediction_horizon", &prediction_horizon,
             config::Range(0.0, ExpectedContactConfig::kMaxHorizon));
    a->Visit("object", &object);
    bounds.Serialize(a);
  }
};

// The settings of an entry resolved against a model: frames, the object (COM pose from `pose`
// and `com`, inertia from `size` or `inertia`), the bounds (impactBoundsFromConfig). FieldError
// naming the key: unknown frame ("contacts[i].frame"), duplicate contact names, an on_object
// contact without `object`, an `object` no contact is on, both or neither of size/inertia.
SimultaneousImpactSettings simultaneousImpactSettings(
    const SimultaneousImpactConstraintConfig& config, const model::Model& model,
    const std::string& name);

}  // namespace jolt::control
