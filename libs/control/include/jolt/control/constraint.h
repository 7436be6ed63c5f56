// Constraint interface: a constraint fills a block of named rows  l <= A x <= u  over
// x = [qdd; lambda], and/or tightens per-variable bounds (cheaper for the solver than rows).
// Every row and every bound side carries the name of what put it there, e.g.
// "joint_velocity[panda_joint3]" or "collision[panda_link5-obstacle]", so a failed solve can
// say which rows block. Adding a constraint never touches the stacking or the solver.
#pragma once

#include <Eigen/Core>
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

 protected:
  std::vector<std::string> row_names_;

 private:
  std::string name_;
  bool relaxable_ = false;
  bool enabled_ = true;
};

}  // namespace jolt::control
