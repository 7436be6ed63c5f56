#include "jolt/tray/jerk_mpc.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace jolt::tray {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kTaskRows = 12;  // y = [p; e_o; pdot; omega]

std::string Number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

void Require(bool ok, const char* key, double value, const char* rule) {
  if (!ok) {
    throw std::invalid_argument(std::string("jerk_mpc: ") + key + " = " + Number(value) + ": " +
                                rule);
  }
}

// Body rotation vector log(R0^T R) [rad].
Eigen::Vector3d RotationError(const Eigen::Matrix3d& r0, const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r0.transpose() * r);
  return aa.angle() * aa.axis();
}

void CheckConfig(const JerkMpcConfig& c, int nv) {
  Require(c.horizon >= 1 && c.horizon <= JerkMpcConfig::kMaxHorizon, "horizon", c.horizon,
          "must be in [1, 100]");
  Require(std::isfinite(c.dt) && c.dt >= JerkMpcConfig::kMinDt && c.dt <= JerkMpcConfig::kMaxDt,
          "dt", c.dt, "must be in [0.001, 1] s");
  const std::pair<const char*, double> weights[] = {
      {"position_weight", c.position_weight},
      {"orientation_weight", c.orientation_weight},
      {"velocity_weight", c.velocity_weight},
      {"angular_velocity_weight", c.angular_velocity_weight},
      {"joint_velocity_weight", c.joint_velocity_weight}};
  for (const auto& [key, w] : weights) {
    Require(std::isfinite(w) && w >= 0.0 && w <= JerkMpcConfig::kMaxWeight, key, w,
            "must be finite and >= 0");
  }
  Require(std::isfinite(c.input_weight) && c.input_weight > 0.0, "input_weight", c.input_weight,
          "must be finite and > 0 (keeps the QP's Hessian positive definite)");
  Require(std::isfinite(c.torque_rate_limit) && c.torque_rate_limit > 0.0, "torque_rate_limit",
          c.torque_rate_limit, "must be finite and > 0 [Nm/s]");
  Require(std::isfinite(c.lambda_margin) && c.lambda_margin >= 0.0, "lambda_margin",
          c.lambda_margin, "must be finite and >= 0 [N]");
  Require(std::isfinite(c.slack_weight) && c.slack_weight >= 0.0, "slack_weight", c.slack_weight,
          "must be finite and >= 0");
  Require(std::isfinite(c.slack_quadratic_weight) && c.slack_quadratic_weight > 0.0,
          "slack_quadratic_weight", c.slack_quadratic_weight, "must be finite and > 0");
  Require(std::isfinite(c.input_step_limit) && c.input_step_limit > 0.0, "input_step_limit",
          c.input_step_limit, "must be finite and > 0 [Nm/s]");
  Require(c.max_qp_iterations >= 0, "max_qp_iterations", c.max_qp_iterations, "must be >= 0");
  const std::pair<const char*, const Eigen::VectorXd*> limits[] = {
      {"velocity_limits", &c.velocity_limits}, {"effort_limits", &c.effort_limits}};
  for (const auto& [key, v] : limits) {
    if (v->size() == 0) continue;
    Require(v->size() == nv, key, static_cast<double>(v->size()),
            "has this many values, the robot has one per joint");
    for (int i = 0; i < v->size(); ++i) {
      Require(std::isfinite((*v)[i]) && (*v)[i] > 0.0, key, (*v)[i], "values must be > 0");
    }
  }
}

}  // namespace

Eigen::VectorXd objectPosture(CombinedDynamics& d, Eigen::VectorXd q,
                              const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation) {
  constexpr double kDamping = 1e-4;
  constexpr double kMaxPoseStep = 0.02;   // [m, rad] per iteration: stays in the linear range
  constexpr double kMaxJointStep = 0.05;  // [rad]: near-singular directions stay bounded
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(q.size());
  Matrix6Xd j(6, q.size());
  for (int it = 0; it < kPostureIterations; ++it) {
    d.update(q, zero);
    const Eigen::Isometry3d& pose = d.objectPose();
    Vector6d e;
    e.head<3>() = position - pose.translation();
    const Eigen::AngleAxisd aa(rotation * pose.linear().transpose());
    e.tail<3>() = aa.angle() * aa.axis();
    if (e.norm() > kMaxPoseStep) e *= kMaxPoseStep / e.norm();
    j.topRows<3>() = pose.linear() * d.objectJacobian().topRows<3>();
    j.bottomRows<3>() = pose.linear() * d.objectJacobian().bottomRows<3>();
    const Matrix6d jjt = j * j.transpose() + kDamping * Matrix6d::Identity();
    Eigen::VectorXd dq = j.transpose() * jjt.ldlt().solve(e);
    if (dq.norm() > kMaxJointStep) dq *= kMaxJointStep / dq.norm();
    q += dq;
  }
  return q;
}

JerkMpc::JerkMpc(const model::Model& model, std::string_view tray_frame, const ObjectConfig& object,
                 const JerkMpcConfig& config)
    : config_(config), dyn_(model, tray_frame, object) {
  nv_ = model.nv();
  CheckConfig(config_, nv_);
  n_ = config_.horizon;
  n_lambda_ = dyn_.object().numLambda();
  nz_ = 3 * nv_;
  n_var_ = nv_ * n_;
  // Per node: Lambda rows, q and qd lower and upper rows (each side its own row, as they share
  // a slack), torque rows.
  n_rows_per_node_ = n_lambda_ + 5 * nv_;
  n_total_ = n_var_ + kSlacksPerNode * n_;
  q_min_.resize(nv_);
  q_max_.resize(nv_);
  qd_max_.resize(nv_);
  tau_max_.resize(nv_);
  for (int i = 0; i < nv_; ++i) {
    const model::JointLimits& l = model.joints()[i].limits;
    q_min_[i] = l.lower;
    q_max_[i] = l.upper;
    qd_max_[i] = config_.velocity_limits.size() ? config_.velocity_limits[i] : l.velocity;
    tau_max_[i] = config_.effort_limits.size() ? config_.effort_limits[i] : l.effort;
  }
  options_.max_iterations = config_.max_qp_iterations;

  x_tau_ = x_q_ = x_qd_ = Eigen::VectorXd::Zero(nv_);
  x_lambda_ = Eigen::VectorXd::Zero(n_lambda_);
  wrench0_.setZero();
  u_ = u_nominal_ = Eigen::MatrixXd::Zero(nv_, n_);
  for (Eigen::MatrixXd* m : {&tau_nom_, &q_nom_, &qd_nom_, &tau_plan_, &q_plan_, &qd_plan_}) {
    m->setZero(nv_, n_ + 1);
  }
  lambda_nom_.setZero(n_lambda_, n_ + 1);
  lambda_plan_.setZero(n_lambda_, n_ + 1);
  wrench_nom_.setZero(6, n_ + 1);
  vel_nom_.setZero(6, n_ + 1);
  pos_nom_.assign(n_ + 1, Eigen::Vector3d::Zero());
  rot_nom_.assign(n_ + 1, Eigen::Matrix3d::Identity());
  a_.assign(n_ + 1, Eigen::MatrixXd::Zero(nz_, nz_));
  b_.assign(n_ + 1, Eigen::MatrixXd::Zero(nz_, nv_));
  wrench_jac_.assign(n_ + 1, Eigen::MatrixXd::Zero(6, nz_));
  task_jac_.assign(n_ + 1, Eigen::MatrixXd::Zero(kTaskRows, nz_));
  minv_.setZero(nv_, nv_);
  k_.setZero(6, nv_);
  qdd_q_.setZero(nv_, nv_);
  qdd_qd_.setZero(nv_, nv_);
  wrench_q_.setZero(6, nv_);
  wrench_qd_.setZero(6, nv_);
  task_q_.setZero(kTaskRows, nv_);
  task_qd_.setZero(kTaskRows, nv_);
  qdd_.setZero(nv_);
  qdd0_.setZero(nv_);
  tmp_q_.setZero(nv_);
  tmp_qd_.setZero(nv_);
  tmp_tau_.setZero(nv_);
  zeros_.setZero(nv_);
  inertia_.setOnes(nv_);
  sens_.setZero(nz_ * (n_ + 1), n_var_);
  lambda_sens_.setZero(n_lambda_ * (n_ + 1), n_var_);
  lsq_.setZero(kTaskRows + nv_, n_var_);
  lsq_rhs_.setZero(kTaskRows + nv_);
  row_block_.setZero(6, n_var_);

  const int n_rows = n_ * n_rows_per_node_;
  problem_.resize(n_total_, 0, n_rows, true);
  solver_.resize(n_total_, 0, n_rows);
  warm_.reserve(n_rows + n_total_);
  problem_.C.setZero();
  buildRowNames(model);

  // lambdaFromWrench: H = W^T W + eps I, Lambda >= 0.
  const Eigen::Matrix<double, 6, Eigen::Dynamic>& w = dyn_.object().wrenchMatrix();
  fit_problem_.resize(n_lambda_, 0, 0, true);
  fit_problem_.H = w.transpose() * w;
  fit_problem_.H.diagonal().array() += kWrenchFitRegularisation;
  fit_problem_.x_lower.setZero();
  fit_solver_.resize(n_lambda_, 0, 0);
}

void JerkMpc::buildRowNames(const model::Model& model) {
  row_names_.clear();
  for (int k = 1; k <= n_; ++k) {
    const std::string node = "[k=" + std::to_string(k) + "]";
    const int edges = dyn_.object().numEdges();
    for (int i = 0; i < n_lambda_; ++i) {
      row_names_.push_back("non_sliding" + node + "[c=" + std::to_string(i / edges) +
                           ",e=" + std::to_string(i % edges) + "]");
    }
    for (const char* kind : {"joint_position_lower", "joint_position_upper", "joint_velocity_lower",
                             "joint_velocity_upper", "torque"}) {
      for (const model::Joint& j : model.joints()) {
        row_names_.push_back(std::string(kind) + node + "[" + j.name + "]");
      }
    }
  }
  bound_names_.clear();
  for (int k = 0; k < n_; ++k) {
    for (const model::Joint& j : model.joints()) {
      bound_names_.push_back("torque_rate[k=" + std::to_string(k) + "][" + j.name + "]");
    }
  }
  for (int k = 1; k <= n_; ++k) {
    bound_names_.push_back("slack_non_sliding[k=" + std::to_string(k) + "]");
    bound_names_.push_back("slack_joint_state[k=" + std::to_string(k) + "]");
  }
}

const std::string& JerkMpc::rowName(const qp::ActiveConstraint& row) const {
  if (row.type == qp::ConstraintType::kInequality && row.index >= 0 &&
      row.index < static_cast<int>(row_names_.size())) {
    return row_names_[row.index];
  }
  if (row.type == qp::ConstraintType::kBound && row.index >= 0 &&
      row.index < static_cast<int>(bound_names_.size())) {
    return bound_names_[row.index];
  }
  return unknown_row_;
}

void JerkMpc::checkState(const char* what, const Eigen::Ref<const Eigen::VectorXd>& v,
                         int size) const {
  if (v.size() != size) {
    throw std::invalid_argument(std::string("jerk_mpc: ") + what + " has " +
                                std::to_string(v.size()) + " entries, expected " +
                                std::to_string(size));
  }
  for (int i = 0; i < size; ++i) {
    if (!std::isfinite(v[i])) {
      throw std::invalid_argument(std::string("jerk_mpc: ") + what + "[" + std::to_string(i) +
                                  "] is not finite");
    }
  }
}

void JerkMpc::reset(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                    const Eigen::Ref<const Eigen::VectorXd>& qd,
                    const Eigen::Ref<const Eigen::VectorXd>& tau,
                    const Eigen::Ref<const Eigen::VectorXd>& lambda) {
  u_.setZero();
  warm_.clear();
  has_state_ = false;
  setState(t, q, qd, tau, lambda);
  u_nominal_.setZero();
  for (int k = 0; k <= n_; ++k) tau_plan_.col(k) = x_tau_;
}

void JerkMpc::setState(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& qd,
                       const Eigen::Ref<const Eigen::VectorXd>& tau,
                       const Eigen::Ref<const Eigen::VectorXd>& lambda) {
  checkState("q", q, nv_);
  checkState("qd", qd, nv_);
  checkState("tau", tau, nv_);
  checkState("lambda", lambda, n_lambda_);
  if (!std::isfinite(t) || (has_state_ && t < t0_)) {
    throw std::invalid_argument("jerk_mpc: time " + Number(t) + " is before the last state's " +
                                Number(t0_));
  }
  // Shift the previous plan (RTI warm start): the input in force at the middle of each new
  // stage; zero (the torque held) beyond the plan.
  for (int k = 0; k < n_; ++k) {
    const double s = t + (k + 0.5) * config_.dt - t0_;
    const int j = static_cast<int>(std::floor(s / config_.dt));
    if (j >= 0 && j < n_) {
      u_nominal_.col(k) = u_.col(j);
    } else {
      u_nominal_.col(k).setZero();
    }
  }
  t0_ = t;
  x_q_ = q;
  x_qd_ = qd;
  x_tau_ = tau;
  x_lambda_ = lambda;
  has_state_ = true;
}

void JerkMpc::inputAt(double t, Eigen::Ref<Eigen::VectorXd> u) const {
  const int k = std::clamp(static_cast<int>(std::floor((t - t0_) / config_.dt)), 0, n_ - 1);
  if (t < t0_) {
    u.setZero();
  } else {
    u = u_.col(k);
  }
}

void JerkMpc::torqueAt(double t, Eigen::Ref<Eigen::VectorXd> tau) const {
  if (t <= t0_) {
    tau = tau_plan_.col(0);
    return;
  }
  const int k = std::clamp(static_cast<int>(std::floor((t - t0_) / config_.dt)), 0, n_ - 1);
  tau = tau_plan_.col(k) + (t - t0_ - k * config_.dt) * u_.col(k);
}

double JerkMpc::lambdaFromWrench(const Vector6d& wrench, Eigen::Ref<Eigen::VectorXd> lambda) {
  if (lambda.size() != n_lambda_) {
    throw std::invalid_argument("jerk_mpc: lambda has the wrong size");
  }
  const Eigen::Matrix<double, 6, Eigen::Dynamic>& w = dyn_.object().wrenchMatrix();
  fit_problem_.g.noalias() = -w.transpose() * wrench;
  const qp::Result& r = fit_solver_.solve(fit_problem_);
  if (r.status != qp::Status::kOptimal) {
    throw std::runtime_error("jerk_mpc: lambdaFromWrench: " + r.message);
  }
  lambda = r.x;
  return (w * r.x - wrench).norm();
}

// Nominal values at node k (x^_k, u^_k), the next node's nominal state and, with
// `with_jacobians`, the node's output Jacobians and its stage's (file comment, RTI step 2).
void JerkMpc::evaluateNode(int k, bool with_jacobians) {
  const double dt = config_.dt;
  const auto q = q_nom_.col(k);
  const auto qd = qd_nom_.col(k);
  const auto tau = tau_nom_.col(k);
  // The stage's mean torque (the torque is linear over the stage); at the last node no stage.
  tmp_tau_ = tau;
  if (k < n_) tmp_tau_ += 0.5 * dt * u_nominal_.col(k);

  dyn_.update(q, qd);
  dyn_.forwardDynamics(tmp_tau_, qdd0_);
  const Vector6d wrench = dyn_.objectWrench(tau);
  wrench_nom_.col(k) = wrench;
  if (k == 0) inertia_ = dyn_.massMatrix().diagonal();
  const Eigen::Isometry3d& pose = dyn_.objectPose();
  pos_nom_[k] = pose.translation();
  rot_nom_[k] = pose.linear();
  vel_nom_.col(k).head<3>() = rot_nom_[k] * dyn_.objectTwist().head<3>();
  vel_nom_.col(k).tail<3>() = rot_nom_[k] * dyn_.objectTwist().tail<3>();
  if (k < n_) {
    tau_nom_.col(k + 1) = tau + dt * u_nominal_.col(k);
    qd_nom_.col(k + 1) = qd + dt * qdd0_;
    q_nom_.col(k + 1) = q + dt * qd + 0.5 * dt * dt * qdd0_;
  }
  if (!with_jacobians) return;  // simulate(): values only

  // Exact in tau (affine): M~^-1 and K = M_o J_o M~^-1 column by column.
  for (int i = 0; i < nv_; ++i) {
    tmp_tau_[i] += 1.0;
    dyn_.forwardDynamics(tmp_tau_, qdd_);
    minv_.col(i) = qdd_ - qdd0_;
    tmp_tau_[i] -= 1.0;
    tmp_q_ = tau;
    tmp_q_[i] += 1.0;
    k_.col(i) = dyn_.objectWrench(tmp_q_) - wrench;
  }
  // Forward differences in q and qd.
  for (int i = 0; i < nv_; ++i) {
    for (int pass = 0; pass < 2; ++pass) {
      const bool in_q = pass == 0;
      const double h = in_q ? kPositionStep : kVelocityStep;
      tmp_q_ = q;
      tmp_qd_ = qd;
      (in_q ? tmp_q_ : tmp_qd_)[i] += h;
      dyn_.update(tmp_q_, tmp_qd_);
      dyn_.forwardDynamics(tmp_tau_, qdd_);
      (in_q ? qdd_q_ : qdd_qd_).col(i) = (qdd_ - qdd0_) / h;
      (in_q ? wrench_q_ : wrench_qd_).col(i) = (dyn_.objectWrench(tau) - wrench) / h;
      Eigen::MatrixXd& task = in_q ? task_q_ : task_qd_;
      const Eigen::Isometry3d& p = dyn_.objectPose();
      task.col(i).segment<3>(0) = (p.translation() - pos_nom_[k]) / h;
      task.col(i).segment<3>(3) = RotationError(rot_nom_[k], p.linear()) / h;
      task.col(i).segment<3>(6) =
          (p.linear() * dyn_.objectTwist().head<3>() - vel_nom_.col(k).head<3>()) / h;
      task.col(i).segment<3>(9) =
          (p.linear() * dyn_.objectTwist().tail<3>() - vel_nom_.col(k).tail<3>()) / h;
    }
  }
  // Outputs at node k, z = [tau; q; qd].
  Eigen::MatrixXd& wj = wrench_jac_[k];
  wj.leftCols(nv_) = k_;
  wj.middleCols(nv_, nv_) = wrench_q_;
  wj.rightCols(nv_) = wrench_qd_;
  Eigen::MatrixXd& tj = task_jac_[k];
  tj.leftCols(nv_).setZero();
  tj.middleCols(nv_, nv_) = task_q_;
  tj.rightCols(nv_) = task_qd_;
  if (k == n_) return;
  // Stage Jacobians of f (file comment): rows tau, q, qd.
  Eigen::MatrixXd& a = a_[k];
  Eigen::MatrixXd& b = b_[k];
  const double h2 = 0.5 * dt * dt;
  a.setZero();
  a.block(0, 0, nv_, nv_).setIdentity();
  a.block(nv_, 0, nv_, nv_) = h2 * minv_;
  a.block(nv_, nv_, nv_, nv_) = h2 * qdd_q_;
  a.block(nv_, nv_, nv_, nv_).diagonal().array() += 1.0;
  a.block(nv_, 2 * nv_, nv_, nv_) = h2 * qdd_qd_;
  a.block(nv_, 2 * nv_, nv_, nv_).diagonal().array() += dt;
  a.block(2 * nv_, 0, nv_, nv_) = dt * minv_;
  a.block(2 * nv_, nv_, nv_, nv_) = dt * qdd_q_;
  a.block(2 * nv_, 2 * nv_, nv_, nv_) = dt * qdd_qd_;
  a.block(2 * nv_, 2 * nv_, nv_, nv_).diagonal().array() += 1.0;
  b.setZero();
  b.block(0, 0, nv_, nv_).diagonal().setConstant(dt);
  b.block(nv_, 0, nv_, nv_) = (h2 * 0.5 * dt) * minv_;
  b.block(2 * nv_, 0, nv_, nv_) = (0.5 * dt * dt) * minv_;
}

void JerkMpc::rollout(const Eigen::Ref<const Eigen::MatrixXd>& inputs, bool with_jacobians) {
  if (!has_state_) throw std::logic_error("jerk_mpc: no state (call reset first)");
  if (inputs.rows() != nv_ || inputs.cols() != n_) {
    throw std::invalid_argument("jerk_mpc: inputs must be nv x horizon");
  }
  u_nominal_ = inputs;
  tau_nom_.col(0) = x_tau_;
  q_nom_.col(0) = x_q_;
  qd_nom_.col(0) = x_qd_;
  for (int k = 0; k <= n_; ++k) evaluateNode(k, with_jacobians);
  for (int k = 0; k <= n_; ++k) {
    // A fixed-size change: a dynamic expression as the product's right side would be
    // evaluated into a heap temporary.
    const Vector6d change = wrench_nom_.col(k) - wrench_nom_.col(0);
    lambda_nom_.col(k) = x_lambda_;
    lambda_nom_.col(k).noalias() += dyn_.object().wrenchPseudoInverse() * change;
  }
}

void JerkMpc::simulate(const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                       Eigen::Ref<Eigen::MatrixXd> tau, Eigen::Ref<Eigen::MatrixXd> q,
                       Eigen::Ref<Eigen::MatrixXd> qd, Eigen::Ref<Eigen::MatrixXd> lambda) {
  rollout(inputs, false);
  tau = tau_nom_;
  q = q_nom_;
  qd = qd_nom_;
  lambda = lambda_nom_;
}

void JerkMpc::condense() {
  sens_.setZero();
  lambda_sens_.setZero();
  for (int k = 0; k < n_; ++k) {
    const int cols = k * nv_;
    if (cols > 0) {
      sens_.block((k + 1) * nz_, 0, nz_, cols).noalias() =
          a_[k] * sens_.block(k * nz_, 0, nz_, cols);
    }
    sens_.block((k + 1) * nz_, cols, nz_, nv_) = b_[k];
  }
  const auto& pinv = dyn_.object().wrenchPseudoInverse();
  for (int k = 1; k <= n_; ++k) {
    const int cols = k * nv_;
    row_block_.leftCols(cols).noalias() = wrench_jac_[k] * sens_.block(k * nz_, 0, nz_, cols);
    lambda_sens_.block(k * n_lambda_, 0, n_lambda_, cols).noalias() =
        pinv * row_block_.leftCols(cols);
  }
}

void JerkMpc::linearize(const Eigen::Ref<const Eigen::MatrixXd>& inputs) {
  rollout(inputs, true);
  condense();
}

void JerkMpc::buildQp(const ObjectReference& reference) {
  // Input scaling (file comment): u_i / M~_ii(q_0), the joint jerk it causes [rad/s^3].
  problem_.H.setZero();
  for (int k = 0; k < n_; ++k) {
    for (int i = 0; i < nv_; ++i) {
      const int v = k * nv_ + i;
      const double w = config_.input_weight / (inertia_[i] * inertia_[i]);
      problem_.H(v, v) = w;
      problem_.g[v] = w * u_nominal_(i, k);
      const double step = config_.input_step_limit * inertia_[i];
      problem_.x_lower[v] = std::max(-config_.torque_rate_limit - u_nominal_(i, k), -step);
      problem_.x_upper[v] = std::min(config_.torque_rate_limit - u_nominal_(i, k), step);
    }
  }
  problem_.H.diagonal().tail(n_total_ - n_var_).setConstant(config_.slack_quadratic_weight);
  problem_.g.tail(n_total_ - n_var_).setConstant(config_.slack_weight);
  const double sp = std::sqrt(config_.position_weight);
  const double so = std::sqrt(config_.orientation_weight);
  const double sv = std::sqrt(config_.velocity_weight);
  const double sw = std::sqrt(config_.angular_velocity_weight);
  const double sq = std::sqrt(config_.joint_velocity_weight);
  for (int k = 1; k <= n_; ++k) {
    const int cols = k * nv_;
    const ObjectSample ref = reference.sample(t0_ + k * config_.dt);
    // Nominal residual y^_k - y*_k.
    Eigen::Matrix<double, kTaskRows, 1> e;
    e.segment<3>(0) = pos_nom_[k] - ref.position;
    e.segment<3>(3) = RotationError(ref.orientation.toRotationMatrix(), rot_nom_[k]);
    e.segment<3>(6) = vel_nom_.col(k).head<3>() - ref.linear_velocity;
    e.segment<3>(9) = vel_nom_.col(k).tail<3>() - ref.angular_velocity;
    Eigen::Matrix<double, kTaskRows, 1> scale;
    scale << sp, sp, sp, so, so, so, sv, sv, sv, sw, sw, sw;
    // Rows: scale (Y_k S_k du + e) (the orientation error's Jacobian taken as I, exact at e = 0).
    auto rows = lsq_.leftCols(cols);
    rows.topRows(kTaskRows).noalias() = task_jac_[k] * sens_.block(k * nz_, 0, nz_, cols);
    rows.topRows(kTaskRows) = scale.asDiagonal() * rows.topRows(kTaskRows);
    lsq_rhs_.head(kTaskRows) = -scale.cwiseProduct(e);
    rows.bottomRows(nv_) = sq * sens_.block(k * nz_ + 2 * nv_, 0, nv_, cols);
    lsq_rhs_.tail(nv_) = -sq * qd_nom_.col(k);
    problem_.H.topLeftCorner(cols, cols).noalias() += rows.transpose() * rows;
    problem_.g.head(cols).noalias() -= rows.transpose() * lsq_rhs_;

    // Constraint rows of node k (file comment); the columns beyond `cols` and the slack
    // columns other than the node's stay zero from the constructor.
    const int r0 = (k - 1) * n_rows_per_node_;
    const int slack_lambda = n_var_ + kSlacksPerNode * (k - 1), slack_joint = slack_lambda + 1;
    problem_.C.block(r0, 0, n_lambda_, cols) =
        lambda_sens_.block(k * n_lambda_, 0, n_lambda_, cols);
    problem_.C.block(r0, slack_lambda, n_lambda_, 1).setOnes();
    const double margin = config_.lambda_margin;
    for (int i = 0; i < n_lambda_; ++i) {
      problem_.l[r0 + i] = config_.non_sliding_rows ? margin - lambda_nom_(i, k) : -kInf;
      problem_.u[r0 + i] = kInf;
    }
    const int rq = r0 + n_lambda_, rv = rq + 2 * nv_, rt = rv + 2 * nv_;
    const auto sq_k = sens_.block(k * nz_ + nv_, 0, nv_, cols);
    const auto sv_k = sens_.block(k * nz_ + 2 * nv_, 0, nv_, cols);
    problem_.C.block(rq, 0, nv_, cols) = sq_k;  // q_k + s >= q_min
    problem_.C.block(rq, slack_joint, nv_, 1).setOnes();
    problem_.C.block(rq + nv_, 0, nv_, cols) = sq_k;  // q_k - s <= q_max
    problem_.C.block(rq + nv_, slack_joint, nv_, 1).setConstant(-1.0);
    problem_.C.block(rv, 0, nv_, cols) = sv_k;
    problem_.C.block(rv, slack_joint, nv_, 1).setOnes();
    problem_.C.block(rv + nv_, 0, nv_, cols) = sv_k;
    problem_.C.block(rv + nv_, slack_joint, nv_, 1).setConstant(-1.0);
    problem_.C.block(rt, 0, nv_, cols) = sens_.block(k * nz_, 0, nv_, cols);
    problem_.l.segment(rq, nv_) = q_min_ - q_nom_.col(k);
    problem_.u.segment(rq, nv_).setConstant(kInf);
    problem_.l.segment(rq + nv_, nv_).setConstant(-kInf);
    problem_.u.segment(rq + nv_, nv_) = q_max_ - q_nom_.col(k);
    problem_.l.segment(rv, nv_) = -qd_max_ - qd_nom_.col(k);
    problem_.u.segment(rv, nv_).setConstant(kInf);
    problem_.l.segment(rv + nv_, nv_).setConstant(-kInf);
    problem_.u.segment(rv + nv_, nv_) = qd_max_ - qd_nom_.col(k);
    problem_.l.segment(rt, nv_) = -tau_max_ - tau_nom_.col(k);
    problem_.u.segment(rt, nv_) = tau_max_ - tau_nom_.col(k);
  }
  // Relative regularisation: far from rest the tracking part of H reaches 1e11 and more (the
  // light wrist joints' sensitivities over the horizon), where the absolute input weight alone
  // is lost in rounding and the Cholesky factorisation fails.
  const double floor = kHessianRegularisation * problem_.H.diagonal().head(n_var_).maxCoeff();
  problem_.H.diagonal().head(n_var_).array() += floor;
  problem_.x_lower.tail(n_total_ - n_var_).setZero();
  problem_.x_upper.tail(n_total_ - n_var_).setConstant(kInf);
}

const JerkMpcStats& JerkMpc::solve(const ObjectReference& reference) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  linearize(u_nominal_);
  buildQp(reference);
  const Clock::time_point qp_start = Clock::now();
  const qp::Result& r = solver_.solve(problem_, options_, warm_);
  stats_.qp_time = std::chrono::duration<double>(Clock::now() - qp_start).count();
  stats_.status = r.status;
  stats_.qp_iterations = r.iterations;
  stats_.applied = r.status == qp::Status::kOptimal;
  const double dt = config_.dt;
  stats_.max_slack = stats_.max_joint_slack = 0.0;
  if (stats_.applied) {
    warm_ = r.active_set;
    stats_.active_rows = static_cast<int>(r.active_set.size());
    u_ = u_nominal_ + Eigen::Map<const Eigen::MatrixXd>(r.x.data(), nv_, n_);
    const auto du = r.x.head(n_var_);
    for (int k = 0; k <= n_; ++k) {
      q_plan_.col(k) = q_nom_.col(k);
      q_plan_.col(k).noalias() += sens_.block(k * nz_ + nv_, 0, nv_, n_var_) * du;
      qd_plan_.col(k) = qd_nom_.col(k);
      qd_plan_.col(k).noalias() += sens_.block(k * nz_ + 2 * nv_, 0, nv_, n_var_) * du;
      lambda_plan_.col(k) = lambda_nom_.col(k);
      lambda_plan_.col(k).noalias() += lambda_sens_.block(k * n_lambda_, 0, n_lambda_, n_var_) * du;
    }
    for (int k = 0; k < n_; ++k) {
      stats_.max_slack = std::max(stats_.max_slack, r.x[n_var_ + kSlacksPerNode * k]);
      stats_.max_joint_slack =
          std::max(stats_.max_joint_slack, r.x[n_var_ + kSlacksPerNode * k + 1]);
    }
  } else {
    warm_.clear();
    stats_.active_rows = 0;
    // Hold the torque (u = 0): the shifted plan may be what made the QP fail (a diverging
    // rollout gives non-finite rows).
    u_.setZero();
    for (int k = 0; k <= n_; ++k) {
      q_plan_.col(k) = x_q_;
      qd_plan_.col(k) = x_qd_;
      lambda_plan_.col(k) = x_lambda_;
    }
  }
  // The torque is exactly linear in u: tau_k = tau_0 + dt sum_{j<k} u_j.
  tau_plan_.col(0) = x_tau_;
  for (int k = 0; k < n_; ++k) tau_plan_.col(k + 1) = tau_plan_.col(k) + dt * u_.col(k);
  stats_.min_lambda = lambda_plan_.rightCols(n_).minCoeff();
  stats_.solve_time = std::chrono::duration<double>(Clock::now() - start).count();
  return stats_;
}

}  // namespace jolt::tray
