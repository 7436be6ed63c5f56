#include "jolt/control/kinds/torque_rate_limit.h"

#include "jolt/control/kind.h"
#include "jolt/control/kinds/torque_limit.h"
#include "jolt/control/validation.h"

namespace jolt::control {

TorqueRateLimit::TorqueRateLimit(const model::Model& model, const Eigen::VectorXd& rate_limits)
    : Constraint(kType), rate_limits_(rate_limits) {
  requirePositiveVector(rate_limits_, model.nv(), "torque_rate limits");
  row_names_ = jointRowNames(model, kType);
  setRelaxable(true);
}

void TorqueRateLimit::update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                             Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper,
                             BoundSet&) {
  if (!context.has_tau_previous) return;  // rows stay inactive
  writeTorqueRows(context, A);
  lower = context.tau_previous - context.dt * rate_limits_ - context.data->bias;
  upper = context.tau_previous + context.dt * rate_limits_ - context.data->bias;
}

namespace {
std::vector<std::unique_ptr<Constraint>> buildTorqueRateLimit(const TorqueRateLimitConfig& config,
                                                              const KindBuildContext& context) {
  const int nv = context.model->nv();
  Eigen::VectorXd rate = Eigen::VectorXd::Constant(nv, TorqueRateLimitConfig::kDefaultRate);
  if (config.rate) {
    rate = *config.rate;
  } else if (context.robot->torque_rate_limits) {
    rate = *context.robot->torque_rate_limits;
  }
  return single(std::make_unique<TorqueRateLimit>(*context.model, rate));
}
}  // namespace

JOLT_REGISTER_CONSTRAINT_KIND(TorqueRateLimit::kType, TorqueRateLimitConfig, buildTorqueRateLimit);

}  // namespace jolt::control
