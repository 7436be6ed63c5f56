// Task interface (mc_rtc-like, seed 000 section 3 eqs. (4), (29), (30)): a task is a linear
// function of the joint accelerations (and optionally of the contact-force weights) whose value
// should follow a desired task acceleration given by error dynamics,
//
//   J qdd + F lambda + Jdot qd  ~  desired = a* + Kd (v* - v) + Kp (x* - x),
//
// weighted per row (weight * selection). The controller stacks every task into
//   min sum_tasks || J qdd + F lambda + Jdot qd - desired ||^2_W
// without knowing the task kinds: adding a task never touches the stacking or the solver.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "jolt/control/context.h"

namespace jolt::control {

class Task {
 public:
  Task(std::string name, int dimension, int nv);
  virtual ~Task() = default;
  Task(const Task&) = delete;
  Task& operator=(const Task&) = delete;

  const std::string& name() const { return name_; }
  int dimension() const { return static_cast<int>(bias_.size()); }

  // Fills jacobian(), forceJacobian() (only tasks acting on contact forces), bias(), desired()
  // and the error metrics for the current context.
  virtual void update(const ControlContext& context) = 0;

  const Eigen::MatrixXd& jacobian() const { return jacobian_; }  // dimension x nv
  // dimension x num_lambda, or 0 columns when the task does not act on contact forces.
  const Eigen::MatrixXd& forceJacobian() const { return force_jacobian_; }
  const Eigen::VectorXd& bias() const { return bias_; }        // Jdot qd
  const Eigen::VectorXd& desired() const { return desired_; }  // desired task acceleration

  // Row weights: weight * selection (0 removes a row from the cost). Scalar weight 0 disables.
  void setWeight(double weight);
  void setWeights(const Eigen::Ref<const Eigen::VectorXd>& weights);
  void setSelection(const Eigen::Ref<const Eigen::VectorXd>& selection);  // 0/1 per row
  const Eigen::VectorXd& weights() const { return weights_; }
  const Eigen::VectorXd& selection() const { return selection_; }
  const Eigen::VectorXd& rowWeights() const { return row_weights_; }
  bool active() const { return row_weights_.maxCoeff() > 0.0; }

  // Error metrics for CONTROL_STATUS: labels fixed at construction, values set by update().
  const std::vector<std::string>& errorLabels() const { return error_labels_; }
  const std::vector<double>& errorValues() const { return error_values_; }

 protected:
  void setErrorLabels(std::vector<std::string> labels);

  Eigen::MatrixXd jacobian_;
  Eigen::MatrixXd force_jacobian_;
  Eigen::VectorXd bias_;
  Eigen::VectorXd desired_;
  std::vector<double> error_values_;

 private:
  void refreshRowWeights();

  std::string name_;
  Eigen::VectorXd weights_, selection_, row_weights_;
  std::vector<std::string> error_labels_;
};

}  // namespace jolt::control
