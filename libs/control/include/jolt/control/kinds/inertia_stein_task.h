// Kind `inertia_stein`: the third null-space option of seed 000 §6, eq. (31):
//   min_qd 1/2 |f - J qd|^2 + k1 grad_q g(q) . qd + k2 |qd|^2,  s.t. joint position/velocity
//   limits,  g(q) = Stein divergence of Lambda_t(q) to Lambda* (hitting::steinDivergence).
// Completing the square, k1 grad g . qd + k2 |qd|^2 = k2 |qd - qd*|^2 - const with
//   qd* = -(k1 / (2 k2)) grad_q g,
// so eq. (31) is the hitting task (the first term) plus this joint-velocity task of weight k2
// (relative to the hitting task's 1/2) and the QP's joint position and velocity limit
// constraints. At acceleration level (jolt's torque QP, one step dt ahead):
//   qdd ~ desired = Kd (clamp(qd*, max_joint_speed) - qd),   rows I (nv).
// Errors: <name>.stein (g), <name>.lambda_h_kg along `direction` (for the report).
//
// YAML: {type: inertia_stein, frame, offset, target: Lambda* (3 diagonal or 9 row-major, kg,
//        symmetric positive definite), k1, k2, direction [3], damping (1/s),
//        max_joint_speed (rad/s), weight (1 or nv; default 0)}
#pragma once

#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/hitting.h"
#include "jolt/control/task.h"

namespace jolt::control {

struct InertiaSteinTaskConfig {
  static constexpr double kDefaultDamping = 10.0;       // [1/s]
  static constexpr double kDefaultMaxJointSpeed = 0.5;  // [rad/s]
  std::string frame;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<double> target = {1.0, 1.0, 1.0};  // Lambda* [kg]
  double k1 = 1.0;
  double k2 = 1.0;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
  double damping = kDefaultDamping;
  double max_joint_speed = kDefaultMaxJointSpeed;
  std::optional<Eigen::VectorXd> weight;

  void Serialize(config::Archive* a) {
    a->Visit("frame", &frame, config::Required().nonEmpty());
    a->Visit("offset", &offset);
    a->Visit("target", &target, config::Range(-1e3, 1e3));
    a->Visit("k1", &k1, config::Range(0.0, 1e3));
    a->Visit("k2", &k2, config::Range(1e-6, 1e3));
    a->Visit("direction", &direction, config::Unit());
    a->Visit("damping", &damping, config::NonNegative());
    a->Visit("max_joint_speed", &max_joint_speed, config::Range(0.0, 10.0));
    a->Visit("weight", &weight, config::PerJoint(config::NonNegative()));
  }
};

class InertiaSteinTask : public Task {
 public:
  static constexpr const char* kType = "inertia_stein";

  // Throws std::invalid_argument when the target is not 3 or 9 values of an SPD matrix.
  InertiaSteinTask(std::string name, const model::Model& model, int frame,
                   const InertiaSteinTaskConfig& config);
  void setTarget(const Eigen::Matrix3d& target);
  void setDirection(const Eigen::Vector3d& direction);
  const Eigen::Matrix3d& target() const { return target_; }
  const Eigen::VectorXd& referenceVelocity() const { return reference_; }  // clamped qd*

  int frame() const override { return frame_; }
  void update(const ControlContext& context) override;

 private:
  int frame_;
  InertiaSteinTaskConfig config_;
  hitting::InertiaShaping shaping_;
  Eigen::Matrix3d target_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d direction_;
  Eigen::VectorXd gradient_, reference_;
};

}  // namespace jolt::control
