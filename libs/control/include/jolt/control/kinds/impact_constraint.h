// Kind `impact`: the impact-aware constraints of seed 000 §2 / seed 004 over the impact model of
// jolt/control/impact_model.h (docs/impact.md), one ImpactConstraint per expected contact.
//
// YAML (controller.qp.constraints): impact: {contacts: [{name, frame, normal, surface_point,
// restitution, impact_duration, offset, zone_distance, max_impulsive_force, impulse_model:
// sticking|frictionless, prediction_horizon, approach_deceleration, object, object_mass (kg,
// default: a rigid fixed surface), robust: {restitution: [min, max], impact_duration: [min, max],
// surface_tolerance, normal_cone_deg, identify, restitution_margin, duration_margin,
// identification_window}}],
// joint_velocity_bounds: [rad/s] (1 or nv; default: the URDF's), torque_resilience_fraction (1)}.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/impact_model.h"

namespace jolt::control {

// Hardware bounds the post-impact state must respect (config `impact.bounds`).
struct ImpactBounds {
  Eigen::VectorXd joint_velocity;  // qd_max [rad/s], > 0 per joint
  // Impact-resilience torque bounds [Nm]: resilience fraction x effort limits.
  Eigen::VectorXd torque;
};

// How observed impacts (Constraint::observeImpact, from the controller's ImpactIdentifier) narrow
// an expected contact's uncertainty set (config `robust.identify`, docs/impact.md
// "Identification"). After each impact on this contact the set becomes the hull of the last
// `window` estimates widened by the margins, intersected with the configured set when every
// estimate lies inside it (the stated range is a prior) and joined with it otherwise (the world
// left the stated range: the rows must cover what was seen). The nominal values become the
// latest estimate (clamped into the new set). The controller node's ImpactIdentifier
// (jolt/control/impact_identifier.h) produces the estimates after each detected impact.
// While fewer than `window` estimates are in, the hull says little about the spread from hit
// to hit (after one estimate it is a point): the margins grow by early_* x (window - n) / window
// with n the estimates in (safe limits: the next hit varies as much as e 0.14-0.23 and 6-8 ms
// at the same approach in the wall experiment; docs/impact.md "Online identification").
struct ImpactLearning {
  static constexpr int kMaxWindow = 16;
  bool enabled = false;
  double restitution_margin = 0.03;  // added on both sides of the estimates' hull
  double duration_margin = 0.001;    // [s], idem (the estimate's resolution: one state period)
  int window = 3;                    // estimates spanning the set, 1..kMaxWindow
  double early_restitution_margin = 0.12;
  double early_duration_margin = 0.003;  // [s]
};

// Impact-aware constraints of one expected contact, active only while its frame is inside the
// impact zone and not separating from the surface (n^T v- >= 0 at qdd = 0 relaxes the rows:
// no impact can follow; the linear model would predict a pulling impulse). Inactive rows stay
// at -inf/+inf; the row count never changes. Rows over
// x = [qdd; lambda]:
//   post_impact_joint_velocity[<contact>:<joint>]:
//       -qd_max <= qd + dt qdd + dqd(qdd) <= qd_max
//   post_impact_torque[<contact>:<joint>]:
//       -tau_res <= M qdd + h - Jc^T G lambda + dtau(qdd) <= tau_res
//   impulsive_force[<contact>]:  n^T F(qdd) <= F_max  (omitted when F_max is infinite)
//   impact_approach[<contact>]:  n^T (J (qd + dt qdd) + dt Jdot qd) >= -v_allowed(d), outside
//       the zone only (with approach_deceleration > 0; see ExpectedContact). v_cap is the
//       largest normal speed whose impact (qdd = 0, the joint velocity scaled with the approach
//       speed) the torque, force and post-impact joint velocity rows afford.
// With an uncertainty set (ExpectedContact::uncertainty) the first three row families are
// imposed at every vertex of the set instead (robust rows, docs/impact.md), named
// post_impact_joint_velocity[<contact>@<lo|hi>[.n<k>]:<joint>] etc.: lo = (e_min, dt_max),
// hi = (e_max, dt_min), n<k> the normal cone's vertices (normalConeVertices, k = 0 the nominal
// normal); the zone and the envelope use the nearest possible surface, v_cap the smallest over
// the vertices. The row count is fixed by the set's shape (2 x normals vertices).
// The maps are linear in qdd only (seed 004); the established contacts' lambda enter the
// torque rows exactly as in TorqueLimit. The established contacts of the cycle
// (ControlContext::contacts) are supports that keep their velocity and share the impulse
// (seed 004 impulse distribution, ImpactModel::update): dqd, I and dtau = Jc^T Ibar / delta_t
// then include their impulses. (Seed 004's floating-base ZMP/CoM jump rows do not apply to
// the fixed-base arm and are not implemented.)
class ImpactConstraint : public Constraint {
 public:
  static constexpr const char* kType = "impact";

  ImpactConstraint(const model::Model& model, ExpectedContact contact, ImpactBounds bounds,
                   ImpactLearning learning = {});
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

  const ImpactModel& impactModel() const { return impact_model_; }
  bool active() const { return surface_known_ && impact_model_.maps().in_impact_zone; }
  bool robust() const { return impact_model_.contact().uncertainty.has_value(); }
  // The set the rows hold for now (the configured one, narrowed by observed impacts).
  const std::optional<ImpactUncertainty>& uncertainty() const {
    return impact_model_.contact().uncertainty;
  }
  const std::optional<ImpactUncertainty>& configuredUncertainty() const { return configured_; }
  // Learns from an impact attributed to this contact (ImpactLearning); false for other contacts
  // or when learning is off, and for an estimate that is not finite or out of physical range.
  bool observeImpact(const ObservedImpact& impact) override;
  int observedImpacts() const { return observed_; }
  bool impactParameterSet(const std::string& contact, ImpactParameterSet* set) const override;
  // Estimates that fell outside the configured set (the set was widened to cover them).
  int estimatesOutsideConfiguredSet() const { return outside_configured_; }

  // Attaches the contact surface to a tracked object: `surface_point` and `normal` are then in
  // that object's frame and follow setObjectPose() (OBJECT_POSE from vision, never SIM_TRUTH).
  // Until the first pose arrives the surface is unknown and every row stays inactive (nothing to
  // predict an impact against; the sequencer waits for the object before it strikes).
  void attachToObject(const std::string& object, const Eigen::Vector3d& surface_point,
                      const Eigen::Vector3d& normal);
  // Moves an attached surface; false (nothing changes) when not attached to `object`.
  bool setObjectPose(const std::string& object,
                     const Eigen::Isometry3d& world_from_object) override;
  // The attached object (where it was configured: setObjectOrigin), if any.
  std::vector<ObjectNeed> requiredObjects() const override;
  void setObjectOrigin(ConfigOrigin where) { object_origin_ = std::move(where); }
  // In the zone (and the surface known): the contact, its surface distance and the joint
  // velocity jump predicted at qdd (the maps of the last update).
  bool expectedImpact(const Eigen::VectorXd& qdd, ExpectedImpact* impact) const override;
  const std::string& attachedObject() const { return object_; }
  bool surfaceKnown() const { return surface_known_; }
  // Braking envelope: the affordable contact speed v_cap estimated at the last update and the
  // allowed approach speed [m/s] (infinite when off or inside the zone).
  double affordableSpeed() const { return affordable_speed_; }
  double allowedApproachSpeed() const { return allowed_approach_speed_; }

 private:
  void updateApproachRow(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                         Eigen::Ref<Eigen::VectorXd> lower);
  void updateRobustRows(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                        Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper);
  // The largest normal speed whose impact the rows afford (qdd = 0): torque, force and joint
  // velocity per unit speed of one vertex (or of the nominal maps).
  double affordableSpeedOf(const ControlContext& context, const Eigen::VectorXd& torque_per_speed,
                           double force_per_speed, const Eigen::VectorXd& jump_per_speed) const;
  // The vertex `index` of the current set (lo/hi outer, normals inner).
  ImpactVertex vertex(int index) const;
  int numVertices() const { return 2 * static_cast<int>(vertex_normals_.size()); }
  int rowsPerVertex() const;

  ImpactModel impact_model_;
  ImpactBounds bounds_;
  bool has_force_row_, has_approach_row_;
  // Robust rows: the configured set, the normals of the vertices, a vertex's maps (scratch) and
  // the joint velocity direction of the approach (scratch).
  std::optional<ImpactUncertainty> configured_;
  std::vector<Eigen::Vector3d> vertex_normals_;
  ImpactVertexMaps vertex_maps_;
  Eigen::VectorXd approach_direction_;
  // Learning: the last estimates (ring of ImpactLearning::kMaxWindow), how many were seen.
  ImpactLearning learning_;
  std::array<double, ImpactLearning::kMaxWindow> restitution_estimates_{}, duration_estimates_{};
  int observed_ = 0, outside_configured_ = 0;
  std::string object_;  // "" = fixed in the world
  ConfigOrigin object_origin_;
  Eigen::Vector3d object_surface_point_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d object_normal_ = Eigen::Vector3d::UnitZ();
  bool surface_known_ = true;
  double affordable_speed_ = kInfinity, allowed_approach_speed_ = kInfinity;
  double previous_cap_ = kInfinity;  // the last cycle's v_cap (rate limit), inf inside the zone
};

// One expected contact of the YAML (impact.contacts[]).
struct ExpectedContactConfig {
  static constexpr double kMinImpactDuration = 1e-4, kMaxImpactDuration = 1.0;  // [s]
  static constexpr double kMaxZoneDistance = 100.0;                             // [m]
  static constexpr double kMinForce = 1e-3, kMaxForce = 1e9;                    // [N]
  static constexpr double kMaxHorizon = 1.0;                                    // [s]
  static constexpr double kMaxDeceleration = 1e3;                               // [m/s^2]
  static constexpr double kMinObjectMass = 1e-3;                                // [kg]
  ExpectedContact contact;
  std::string frame;
  std::string object;

  // `robust:` (optional): the uncertainty set of the robust rows and its online identification.
  struct Robust {
    static constexpr double kMaxConeDeg = 20.0;   // kMaxNormalConeAngle
    static constexpr double kMaxTolerance = 1.0;  // [m]
    static constexpr double kMaxMargin = 1.0;
    std::optional<Eigen::Vector2d> restitution;      // [min, max]; default [e, e]
    std::optional<Eigen::Vector2d> impact_duration;  // [s]; default [delta_t, delta_t]
    double surface_tolerance = 0.0;                  // [m]
    double normal_cone_deg = 0.0;                    // [deg]
    ImpactLearning learning;
    void Serialize(config::Archive* a) {
      a->Visit("restitution", &restitution, config::Range(0.0, 1.0));
      a->Visit("impact_duration", &impact_duration,
               config::Range(kMinImpactDuration, kMaxImpactDuration));
      a->Visit("surface_tolerance", &surface_tolerance, config::Range(0.0, kMaxTolerance));
      a->Visit("normal_cone_deg", &normal_cone_deg, config::Range(0.0, kMaxConeDeg));
      a->Visit("identify", &learning.enabled);
      a->Visit("restitution_margin", &learning.restitution_margin, config::Range(0.0, kMaxMargin));
      a->Visit("duration_margin", &learning.duration_margin,
               config::Range(0.0, kMaxImpactDuration));
      a->Visit("identification_window", &learning.window,
               config::Range(1, ImpactLearning::kMaxWindow));
      a->Visit("early_restitution_margin", &learning.early_restitution_margin,
               config::Range(0.0, kMaxMargin));
      a->Visit("early_duration_margin", &learning.early_duration_margin,
               config::Range(0.0, kMaxImpactDuration));
    }
  };
  std::optional<Robust> robust;

  void Serialize(config::Archive* a) {
    a->Visit("name", &contact.name, config::Required().nonEmpty());
    a->Visit("frame", &frame, config::Required().nonEmpty());
    a->Visit("normal", &contact.normal, config::Unit().required());
    a->Visit("surface_point", &contact.surface_point, config::Required());
    a->Visit("offset", &contact.offset);
    a->Visit("restitution", &contact.restitution, config::Range(0.0, 1.0).required());
    a->Visit("impact_duration", &contact.impact_duration,
             config::Range(kMinImpactDuration, kMaxImpactDuration).required());
    a->Visit("zone_distance", &contact.zone_distance, config::Range(0.0, kMaxZoneDistance));
    a->Visit("max_impulsive_force", &contact.max_impulsive_force,
             config::Range(kMinForce, kMaxForce));
    a->VisitChoice(
        "impulse_model", &contact.impulse_model,
        {{"sticking", ImpulseModel::kSticking}, {"frictionless", ImpulseModel::kFrictionless}});
    a->Visit("prediction_horizon", &contact.prediction_horizon, config::Range(0.0, kMaxHorizon));
    a->Visit("approach_deceleration", &contact.approach_deceleration,
             config::Range(0.0, kMaxDeceleration));
    a->Visit("object_mass", &contact.object_mass, config::Range(kMinObjectMass, kInfinity));
    a->Visit("object", &object, config::NonEmpty());
    a->Visit("robust", &robust);
  }
};

// The post-impact bounds' keys, shared by the kinds `impact` and `simultaneous_impact` (visited
// flat into the kind's own section).
struct ImpactBoundsConfig {
  static constexpr double kMinResilience = 1e-3, kMaxResilience = 10.0;
  std::optional<Eigen::VectorXd> joint_velocity_bounds;  // [rad/s]; default: the URDF's
  // Impact-resilience torque bounds: a fraction of the effort limits (design "torque + torque
  // jump within torque (or impact-resilience) bounds"); above 1 when the hardware is known to
  // survive short impulsive loads beyond its continuous rating.
  double torque_resilience_fraction = 1.0;

  void Serialize(config::Archive* a) {
    a->Visit("joint_velocity_bounds", &joint_velocity_bounds,
             config::PerJoint(config::NonNegative()));
    a->Visit("torque_resilience_fraction", &torque_resilience_fraction,
             config::Range(kMinResilience, kMaxResilience));
  }
};

// The bounds of `config` against `model`: the given joint velocity bounds or the URDF velocity
// limits, and fraction x effort limits. FieldError("joint_velocity_bounds") unless all > 0.
ImpactBounds impactBoundsFromConfig(const ImpactBoundsConfig& config, const model::Model& model);

struct ImpactConstraintConfig {
  std::vector<ExpectedContactConfig> contacts;
  ImpactBoundsConfig bounds;

  void Serialize(config::Archive* a) {
    a->Visit("contacts", &contacts, config::Required().nonEmpty());
    bounds.Serialize(a);
  }
};

// One expected contact with the shared bounds, resolved against a model.
struct ImpactConstraintSettings {
  ExpectedContact contact;
  ImpactBounds bounds;
  // `object: <name>`: contact.normal and contact.surface_point are in that object's frame and
  // the surface follows its OBJECT_POSE (ImpactConstraint::attachToObject).
  std::string object;
  ImpactLearning learning;
};

// The settings of every contact: frames resolved, bounds from the model (velocity limits,
// fraction x effort limits). std::invalid_argument naming the contact on a bad value or a
// duplicate name.
std::vector<ImpactConstraintSettings> impactConstraintSettings(const ImpactConstraintConfig& config,
                                                               const model::Model& model);

}  // namespace jolt::control
