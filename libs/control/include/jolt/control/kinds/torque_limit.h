// Kinds `torque` and `torque_rate` (seed 000 eq. (24)) on tau = M qdd + h - Jc^T G lambda:
//   torque:       -scale tau_max <= M qdd - Jc^T G lambda + h <= scale tau_max   rows
//   torque[<joint>] torque_rate:  |tau - tau_prev| <= rate * dt (the torque the drives applied last
//   cycle),
//                 rows torque_rate[<joint>]; inactive until a previous torque exists; relaxable
//                 by default (dropped, and reported, before the QP falls back).
//
// YAML (controller.qp.constraints): torque: {scale: (0.95)}; torque_rate: {rate: [Nm/s] (1 or
// nv; default: the robot profile's torque_rate_limits, else kDefaultRate), relaxable: true}.
#pragma once

#include "jolt/config/archive.h"
#include "jolt/control/constraint.h"

namespace jolt::control {

struct TorqueLimitConfig {
  double scale = 0.95;
  static constexpr double kMinScale = 0.01;
  void Serialize(config::Archive* a) { a->Visit("scale", &scale, config::Range(kMinScale, 1.0)); }
};

class TorqueLimit : public Constraint {
 public:
  static constexpr const char* kType = "torque";

  TorqueLimit(const model::Model& model, const Eigen::VectorXd& torque_limits);
  void update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
              Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
              BoundSet& bounds) override;

 private:
  Eigen::VectorXd torque_limits_;
};

// Rows of tau = [M, -Jc^T G] x + h (shared by the torque rows of several kinds).
void writeTorqueRows(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A);

}  // namespace jolt::control
