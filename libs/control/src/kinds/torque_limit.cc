#include "jolt/control/kinds/torque_limit.h"

#include "jolt/control/kind.h"
#include "jolt/control/validation.h"

namespace jolt::control {

TorqueLimit::TorqueLimit(const model::Model& model, const Eigen::VectorXd& torque_limits)
    : Constraint(kType), torque_limits_(torque_limits) {
  requirePositiveVector(torque_limits_, model.nv(), "torque limits");
  row_names_ = jointRowNames(model, kType);
}

void writeTorqueRows(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A) {
  const int nv = context.nv();
  A.leftCols(nv) = context.data->mass_matrix;
  if (context.numLambda() > 0) A.rightCols(context.numLambda()) = -context.contact_torque_map;
}

void TorqueLimit::update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                         Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
                         BoundSet&) {
  writeTorqueRows(context, A);
  lower = -torque_limits_ - context.data->bias;
  upper = torque_limits_ - context.data->bias;
}

namespace {
std::vector<std::unique_ptr<Constraint>> buildTorqueLimit(const TorqueLimitConfig& config,
                                                          const KindBuildContext& context) {
  return single(
      std::make_unique<TorqueLimit>(*context.model, context.model->effortLimits() * config.scale));
}
}  // namespace

JOLT_REGISTER_CONSTRAINT_KIND(TorqueLimit::kType, TorqueLimitConfig, buildTorqueLimit);

}  // namespace jolt::control
