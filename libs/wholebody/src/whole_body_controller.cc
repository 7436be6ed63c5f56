#include "jolt/wholebody/whole_body_controller.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace jolt::wholebody {
namespace {

// The observer only estimates; it never triggers anything here.
constexpr double kObserverThreshold = 1e9;  // [Nm]

// Every joint but the velocity-servoed base takes torque.
std::vector<bool> torqueJoints(int n, const std::vector<int>& base_joints) {
  std::vector<bool> torque(n, true);
  for (int joint : base_joints) {
    if (joint >= 0 && joint < n) torque[joint] = false;
  }
  return torque;
}

}  // namespace

WholeBodyController::WholeBodyController(const model::Model& model, WholeBodyIk* ik,
                                         std::vector<int> base_joints,
                                         const WholeBodyControlConfig& config, double dt,
                                         const model::RobotProfile* robot)
    : model_(&model),
      ik_(ik),
      base_joints_(std::move(base_joints)),
      config_(config),
      dt_(dt),
      data_(model),
      observer_(model, Eigen::VectorXd::Constant(model.nv(), config.observer_gain),
                kObserverThreshold),
      impedance_(model, base_joints_, config.impedance),
      friction_observer_(config.friction_observer, torqueJoints(model.nv(), base_joints_), dt) {
  if (!ik) throw std::invalid_argument("whole-body controller: no IK");
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("whole-body controller: dt is " + std::to_string(dt));
  }
  const int n = model.nv();
  const int nb = static_cast<int>(base_joints_.size());
  if (nb > 0) admittance_ = std::make_unique<BaseAdmittance>(nb, config.admittance);
  if (config.null_space.enabled()) {
    null_space_ = std::make_unique<NullSpacePotentials>(model, impedance_.upperBodyJoints(),
                                                        config.null_space, robot);
  }
  command_.tau = Eigen::VectorXd::Zero(n);
  command_.base_velocity = Eigen::VectorXd::Zero(n);
  q_ = Eigen::VectorXd::Zero(n);
  qd_ = Eigen::VectorXd::Zero(n);
  external_torque_ = Eigen::VectorXd::Zero(n);
  base_acceleration_ = Eigen::VectorXd::Zero(n);
  base_external_ = Eigen::VectorXd::Zero(nb);
  base_q_ = base_q_d_ = base_qd_d_ = base_qdd_d_ = Eigen::VectorXd::Zero(nb);
  previous_base_velocity_ = Eigen::VectorXd::Zero(nb);
}

void WholeBodyController::reset(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd) {
  ik_->reset(q, qd);
  observer_.reset();
  friction_observer_.reset();
  has_previous_base_velocity_ = false;
  if (admittance_) {
    Eigen::VectorXd base_velocity(base_joints_.size());
    for (int i = 0; i < static_cast<int>(base_joints_.size()); ++i) {
      base_velocity[i] = qd[base_joints_[i]];
    }
    admittance_->reset(base_velocity);
  }
}

const WholeBodyController::Command& WholeBodyController::compute(
    double time, const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd,
    const Eigen::Ref<const Eigen::VectorXd>& tau_measured,
    const Eigen::Ref<const Eigen::VectorXd>& tau_applied) {
  q_ = q;
  qd_ = qd;
  // 5. (of the last step) What the drives lost beyond the friction model's feed-forward.
  if (!drives_obeyed_) {
    friction_observer_.reset();
  } else if (!friction_observer_.update(tau_applied, tau_measured,
                                        impedance_.frictionFeedforward())) {
    throw std::invalid_argument("whole-body controller: non-finite drive torques");
  }
  // 1. tau_ext (seed load convention) from the observer's residual.
  const Eigen::VectorXd& residual = observer_.update(q_, qd_, tau_measured, dt_);
  external_torque_ = -residual;
  // 2. The reference.
  ik_->step(time);
  // 3. The base.
  const int nb = static_cast<int>(base_joints_.size());
  for (int i = 0; i < nb; ++i) {
    const int j = base_joints_[i];
    base_q_[i] = q_[j];
    base_q_d_[i] = ik_->q()[j];
    base_qd_d_[i] = ik_->qd()[j];
    base_qdd_d_[i] = ik_->qdd()[j];
    base_external_[i] = residual[j];
  }
  command_.base_velocity.setZero();
  if (admittance_) {
    admittance_->step(dt_, base_q_, base_q_d_, base_qd_d_, base_qdd_d_,
                      config_.base_external_from_observer ? &base_external_ : nullptr);
    const bool measured = config_.base_acceleration == BaseAccelerationUse::kMeasured;
    for (int i = 0; i < nb; ++i) {
      const int j = base_joints_[i];
      const double measured_acceleration =
          has_previous_base_velocity_ ? (qd_[j] - previous_base_velocity_[i]) / dt_ : 0.0;
      base_acceleration_[j] = measured ? measured_acceleration : admittance_->acceleration()[i];
      command_.base_velocity[j] = admittance_->velocity()[i];
      previous_base_velocity_[i] = qd_[j];
    }
    has_previous_base_velocity_ = true;
  }
  // 4. The upper body.
  const ImpedanceInput input{
      &q_, &qd_, &ik_->q(), &ik_->qd(), &ik_->qdd(), &base_acceleration_, &external_torque_};
  impedance_.compute(*model_, data_, input, &command_.tau);
  // 5. The drives' friction correction (0 on the base joints).
  if (config_.friction_observer.enabled()) command_.tau += friction_observer_.correction();
  // 6. The null-space potentials.
  if (null_space_) command_.tau += null_space_->compute(q_, qd_);
  return command_;
}

}  // namespace jolt::wholebody
