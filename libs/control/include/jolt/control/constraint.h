// Constraint interface: a constraint fills a block of named rows  l <= A x <= u  over
// x = [qdd; lambda], and/or tightens per-variable bounds (cheaper for the solver than rows).
// Every row and every bound side carries the name of what put it there, e.g.
// "joint_velocity[panda_joint3]" or "collision[panda_link5-obstacle]", so a failed solve can
// say which rows block. Adding a constraint never touches the stacking or the solver.
//
// Besides its rows, a constraint answers the controller node kind-neutrally: the object poses it
// takes (setObjectPose, OBJECT_POSE from vision), the objects it needs (requiredObjects), and the
// impact it expects (expectedImpact, to attribute a detected impact). Kinds live in
// jolt/control/kinds/ (docs/controller.md "How to add a task or constraint kind").
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "jolt/control/context.h"

namespace jolt::control {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Per-variable bounds gathered from every constraint; the tightest side wins and remembers
// whose it is. No allocation per cycle (names are pointers to the constraints' strings).
class BoundSet {
 public:
  void reset(int num_variables);
  // Intersects variable i's bounds with [lower, upper]; `name` must outlive the cycle.
  void tighten(int variable, double lower, double upper, const std::string* name);
  int size() const { return static_cast<int>(lower_.size()); }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const std::string* lowerName(int variable) const { return lower_name_[variable]; }
  const std::string* upperName(int variable) const { return upper_name_[variable]; }
  // First variable whose lower bound exceeds its upper bound, or -1.
  int firstEmpty() const;

 private:
  Eigen::VectorXd lower_, upper_;
  std::vector<const std::string*> lower_name_, upper_name_;
};

// Names "<prefix>[<joint name>]" for every joint of the model.
std::vector<std::string> jointRowNames(const model::Model& model, const std::string& prefix);

// Where something was configured, for error messages: "<file>: <path>: ...".
struct ConfigOrigin {
  std::string file;
  std::string path;
};

// An object a constraint needs a pose of (e.g. an impact surface attached to a tracked object).
struct ObjectNeed {
  std::string object;
  ConfigOrigin where;  // the key that names it
};

// An impact a constraint expects now (impact-aware rows inside their zone).
struct ExpectedImpact {
  std::string contact;                  // the expected contact's name
  double surface_distance = kInfinity;  // [m] from its surface
  Eigen::VectorXd joint_velocity_jump;  // predicted at the qdd given [rad/s]
  // The contact point (model frame and offset in frame coordinates) and the surface normal
  // (world, surface -> robot): what identifying the impact from measured signals needs.
  int frame = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

// An impact the controller observed and identified from measured signals only (the momentum
// observer residual's shape and the measured velocity jump; ImpactIdentifier), attributed to an
// expected contact.
struct ObservedImpact {
  std::string contact;       // the expected contact it was attributed to
  int64_t utime_start = 0;   // first state sample carrying the contact torque [us]
  int64_t utime_end = 0;     // the sample at which the impulsive phase had ended [us]
  double restitution = 0.0;  // e = -v_n+ / v_n-
  // The steps from the last pre-impact sample to utime_end [s] (utime_end - utime_start + one
  // state period: the first step of the phase ends at utime_start).
  double impact_duration = 0.0;
  double normal_velocity_before = 0.0;  // contact point along the normal [m/s] (< 0 approaching)
  double normal_velocity_after = 0.0;
  double peak_external_torque = 0.0;  // largest ||tau_ext|| sample of the phase [Nm]
  // Generalized impulse of the contact over the phase, from the residual [N m s].
  Eigen::VectorXd generalized_impulse;
};

// The restitution and impact-duration intervals the impact rows of a contact hold for now
// (robust rows: the set, narrowed by observed impacts; nominal rows: [e, e] and [dt, dt]).
struct ImpactParameterSet {
  Eigen::Vector2d restitution = Eigen::Vector2d::Zero();
  Eigen::Vector2d impact_duration = Eigen::Vector2d::Zero();  // [s]
};

class Constraint {
 public:
  explicit Constraint(std::string name) : name_(std::move(name)) {}
  virtual ~Constraint() = default;
  Constraint(const Constraint&) = delete;
  Constraint& operator=(const Constraint&) = delete;

  const std::string& name() const { return name_; }
  // Rows this constraint owns in the QP (fixed after construction) and their names.
  int numRows() const { return static_cast<int>(row_names_.size()); }
  const std::vector<std::string>& rowNames() const { return row_names_; }

  // Writes its rows into `A` (numRows x numVariables, zeroed by the caller), `lower`, `upper`
  // (initialised to -inf/+inf: an untouched row is inactive) and tightens `bounds`.
  virtual void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                      Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
                      BoundSet& bounds) = 0;

  // A relaxable constraint (e.g. the torque rate) is dropped, and reported, when the QP with it
  // is infeasible, before the controller resorts to the fallback.
  bool relaxable() const { return relaxable_; }
  void setRelaxable(bool relaxable) { relaxable_ = relaxable; }
  bool enabled() const { return enabled_; }
  void setEnabled(bool enabled) { enabled_ = enabled; }

  // --- kind-neutral hooks (the defaults: the kind takes none of it) ---
  // A tracked object's pose (OBJECT_POSE). Returns whether this constraint uses the object.
  virtual bool setObjectPose(const std::string& /*object*/,
                             const Eigen::Isometry3d& /*world_from_object*/) {
    return false;
  }
  // Objects this constraint takes poses of (obstacles that follow OBJECT_POSE).
  virtual std::vector<std::string> trackedObjects() const { return {}; }
  // Objects without whose pose this constraint stays inactive (someone must name them).
  virtual std::vector<ObjectNeed> requiredObjects() const { return {}; }
  // The impact expected now, with the joint velocity jump predicted at `qdd` (size nv, or empty:
  // at qdd = 0). false when none is expected.
  virtual bool expectedImpact(const Eigen::VectorXd& /*qdd*/, ExpectedImpact* /*impact*/) const {
    return false;
  }
  // An impact was observed with these estimates (every constraint hears every one; those that
  // model its contact may learn from it). Returns whether this constraint used it.
  virtual bool observeImpact(const ObservedImpact& /*impact*/) { return false; }
  // The parameter set of `contact` if this constraint models it.
  virtual bool impactParameterSet(const std::string& /*contact*/,
                                  ImpactParameterSet* /*set*/) const {
    return false;
  }

 protected:
  std::vector<std::string> row_names_;

 private:
  std::string name_;
  bool relaxable_ = false;
  bool enabled_ = true;
};

}  // namespace jolt::control
