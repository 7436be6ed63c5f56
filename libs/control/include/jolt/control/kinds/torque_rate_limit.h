// Kind `torque_rate`: |tau - tau_prev| <= rate * dt on tau = M qdd + h - Jc^T G lambda, with
// tau_prev the torque the drives applied last cycle. Rows torque_rate[<joint>]; inactive until a
// previous torque exists; relaxable by default (dropped, and reported, before the QP falls back).
//
// YAML (controller.qp.constraints): torque_rate: {rate: [Nm/s] (1 or nv; default: the robot
// profile's torque_rate_limits, else kDefaultRate), relaxable: true}.
#pragma once

#include <optional>

#include "jolt/config/archive.h"
#include "jolt/control/constraint.h"

namespace jolt::control {

struct TorqueRateLimitConfig {
  static constexpr double kDefaultRate = 1000.0;  // [Nm/s] (the Panda's datasheet value)
  std::optional<Eigen::VectorXd> rate;            // [Nm/s]
  void Serialize(config::Archive* a) {
    a->Visit("rate", &rate, config::PerJoint(config::NonNegative()));
  }
};

class TorqueRateLimit : public Constraint {
 public:
  static constexpr const char* kType = "torque_rate";

  TorqueRateLimit(const model::Model& model, const Eigen::VectorXd& rate_limits);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

 private:
  Eigen::VectorXd rate_limits_;
};

}  // namespace jolt::control
