#include "jolt/mpc/governor.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace jolt::mpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double elapsedUs(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
      .count();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

void requirePositive(double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("governor: ") + what + " must be finite and > 0");
  }
}

void requireNonNegative(double value, const char* what) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("governor: ") + what + " must be finite and >= 0");
  }
}

Eigen::VectorXd orDefault(const Eigen::VectorXd& value, const Eigen::VectorXd& fallback) {
  return value.size() == 0 ? fallback : value;
}

}  // namespace

void GovernorOptions::validate(int nv) const {
  if (horizon < 1 || horizon > 200)
    throw std::invalid_argument("governor: horizon not in [1, 200]");
  requirePositive(dt, "dt");
  const GovernorWeights& w = weights;
  for (const auto& [value, name] : {std::pair{w.target_position, "weights.target_position"},
                                    std::pair{w.target_posture, "weights.target_posture"},
                                    std::pair{w.state_position, "weights.state_position"},
                                    std::pair{w.state_posture, "weights.state_posture"},
                                    std::pair{w.velocity_jump, "weights.velocity_jump"},
                                    std::pair{w.terminal_position, "weights.terminal_position"},
                                    std::pair{w.terminal_velocity, "weights.terminal_velocity"},
                                    std::pair{w.slack_linear, "weights.slack_linear"}}) {
    requireNonNegative(value, name);
  }
  requirePositive(w.target_position, "weights.target_position");  // keeps H positive definite
  requirePositive(w.target_posture, "weights.target_posture");
  requirePositive(w.slack_quadratic, "weights.slack_quadratic");
  for (const auto& [vector, name] :
       {std::pair{&position_min, "position_min"}, std::pair{&position_max, "position_max"},
        std::pair{&velocity_max, "velocity_max"}, std::pair{&acceleration_max, "acceleration_max"},
        std::pair{&torque_max, "torque_max"}}) {
    if (vector->size() != 0 && (vector->size() != nv || !vector->allFinite())) {
      throw std::invalid_argument(std::string("governor: ") + name + " needs " +
                                  std::to_string(nv) + " finite values");
    }
  }
  if (acceleration_max.size() == 0) {
    throw std::invalid_argument("governor: acceleration_max is required (not in the URDF)");
  }
  requireNonNegative(position_margin, "position_margin");
  requirePositive(position_gain, "position_gain");
  requirePositive(velocity_scale, "velocity_scale");
  requirePositive(torque_scale, "torque_scale");
  requirePositive(acceleration_scale, "acceleration_scale");
  requirePositive(distance_gain, "distance_gain");
  requireNonNegative(distance_safety, "distance_safety");
  requirePositive(distance_influence, "distance_influence");
  requirePositive(com_gain, "com_gain");
  requireNonNegative(com_safety, "com_safety");
  if (com_enabled && std::abs(com_normal.norm() - 1.0) > 1e-9) {
    throw std::invalid_argument("governor: com_normal must be a unit vector");
  }
  if (!std::isfinite(com_offset)) throw std::invalid_argument("governor: com_offset not finite");
  if ((target_min.array() >= target_max.array()).any()) {
    throw std::invalid_argument("governor: target_min must be below target_max");
  }
}

Governor::Governor(const model::Model& model, int end_effector_frame, ControllerTaskGains gains,
                   GovernorOptions options, std::vector<FrameCapsule> capsules,
                   std::vector<SphereObstacle> obstacles)
    : model_(model),
      options_(std::move(options)),
      closed_loop_(model, end_effector_frame, std::move(gains)),
      capsules_(std::move(capsules)),
      obstacles_(std::move(obstacles)),
      scratch_(model),
      nv_(model.nv()),
      nx_(2 * model.nv()),
      nu_(closed_loop_.numInputs()),
      horizon_(options_.horizon) {
  options_.validate(nv_);
  for (const FrameCapsule& capsule : capsules_) {
    if (capsule.frame < 0 || capsule.frame >= static_cast<int>(model.frames().size())) {
      throw std::invalid_argument("governor: capsule '" + capsule.name + "' has no valid frame");
    }
    collision::validate(collision::Capsule{capsule.a, capsule.b, capsule.radius},
                        "governor capsule '" + capsule.name + "'");
  }
  for (const SphereObstacle& obstacle : obstacles_) {
    collision::validate(obstacle.sphere, "governor obstacle '" + obstacle.name + "'");
  }
  position_min_ = orDefault(options_.position_min, model.lowerPositionLimits());
  position_max_ = orDefault(options_.position_max, model.upperPositionLimits());
  velocity_max_ =
      orDefault(options_.velocity_max, model.velocityLimits()) * options_.velocity_scale;
  acceleration_max_ = options_.acceleration_max * options_.acceleration_scale;
  torque_max_ = orDefault(options_.torque_max, model.effortLimits()) * options_.torque_scale;

  const int N = horizon_;
  num_inputs_total_ = nu_ * N;
  int num_variables = num_inputs_total_;
  max_pairs_ = static_cast<int>(capsules_.size() * obstacles_.size());
  if (max_pairs_ > 0) {
    distance_slack_offset_ = num_variables;
    num_variables += N;
  }
  if (options_.com_enabled) {
    com_slack_offset_ = num_variables;
    num_variables += N;
  }
  const int num_rows = 4 * nv_ * N + max_pairs_ * N + (options_.com_enabled ? N : 0);
  problem_.resize(num_variables, 0, num_rows, true);
  solver_.resize(num_variables, 0, num_rows);
  gamma_.setZero(nx_ * N, nu_ * N);
  free_.setZero(nx_ * N);
  frame_jacobian_.resize(6, nv_);
  result_.posture_target.setZero(nv_);
  result_.predicted_states.setZero(nx_, N);
}

bool Governor::setObstacleCenter(const std::string& name, const Eigen::Vector3d& center) {
  for (SphereObstacle& obstacle : obstacles_) {
    if (obstacle.name == name) {
      if (!center.allFinite()) return false;
      obstacle.sphere.center = center;
      return true;
    }
  }
  return false;
}

double Governor::minimumDistance(const Eigen::Ref<const Eigen::VectorXd>& q) {
  model::forwardKinematics(model_, scratch_, q);
  double minimum = kInf;
  for (const FrameCapsule& capsule : capsules_) {
    const Eigen::Isometry3d pose = model::framePose(model_, scratch_, capsule.frame);
    const collision::Capsule world{pose * capsule.a, pose * capsule.b, capsule.radius};
    for (const SphereObstacle& obstacle : obstacles_) {
      minimum = std::min(minimum, collision::distance(world, obstacle.sphere, kInf).distance);
    }
  }
  return minimum;
}

double Governor::comMargin(const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (!options_.com_enabled) return kInf;
  const Eigen::Vector3d& com = model::centerOfMass(model_, scratch_, q);
  return options_.com_offset - options_.com_normal.dot(com);
}

void Governor::condense(const Eigen::VectorXd& x0) {
  // Eqs. (11)-(14): block row k-1 holds x_k. Gamma_{k,j} = A_d Gamma_{k-1,j} (j < k-1),
  // Gamma_{k,k-1} = B_d; F_k = A_d F_{k-1} + e_d.
  const Eigen::MatrixXd& Ad = closed_loop_.Ad();
  const Eigen::MatrixXd& Bd = closed_loop_.Bd();
  const Eigen::VectorXd& ed = closed_loop_.ed();
  for (int k = 1; k <= horizon_; ++k) {
    const int row = (k - 1) * nx_;
    if (k == 1) {
      free_.segment(0, nx_).noalias() = Ad * x0 + ed;
    } else {
      free_.segment(row, nx_).noalias() = Ad * free_.segment(row - nx_, nx_) + ed;
      gamma_.block(row, 0, nx_, nu_ * (k - 1)).noalias() =
          Ad * gamma_.block(row - nx_, 0, nx_, nu_ * (k - 1));
    }
    gamma_.block(row, nu_ * (k - 1), nx_, nu_) = Bd;
  }
}

void Governor::stateRows(int k, const Eigen::Ref<const Eigen::MatrixXd>& L, Eigen::MatrixXd* rows,
                         Eigen::VectorXd* offset) const {
  if (k == 0) {
    rows->resize(L.rows(), 0);
    offset->noalias() = L * x0_;
    return;
  }
  const int row = (k - 1) * nx_;
  rows->noalias() = L * gamma_.block(row, 0, nx_, nu_ * k);
  offset->noalias() = L * free_.segment(row, nx_);
}

void Governor::addLeastSquares(const Eigen::Ref<const Eigen::MatrixXd>& rows,
                               const Eigen::Ref<const Eigen::VectorXd>& offset,
                               const Eigen::Ref<const Eigen::VectorXd>& target, double weight) {
  // weight |rows U + offset - target|^2 (the factor 1/2 of the seed's costs is common to all).
  if (weight <= 0.0 || rows.cols() == 0) return;
  const int width = static_cast<int>(rows.cols());
  problem_.H.topLeftCorner(width, width)
      .selfadjointView<Eigen::Lower>()
      .rankUpdate(rows.transpose(), weight);
  problem_.g.head(width).noalias() += weight * rows.transpose() * (offset - target);
}

void Governor::buildCosts(const GovernorReference& reference) {
  const GovernorWeights& w = options_.weights;
  const int N = horizon_;
  const Linearisation& lin = closed_loop_.linearisation();
  problem_.H.setZero();
  problem_.g.setZero();
  // (15) target tracking, directly on U.
  for (int i = 0; i < N; ++i) {
    for (int a = 0; a < 3; ++a) {
      problem_.H(nu_ * i + a, nu_ * i + a) += w.target_position;
      problem_.g(nu_ * i + a) -= w.target_position * reference.position[a];
    }
    for (int j = 0; j < nv_; ++j) {
      problem_.H(nu_ * i + 3 + j, nu_ * i + 3 + j) += w.target_posture;
      problem_.g(nu_ * i + 3 + j) -= w.target_posture * reference.posture[j];
    }
  }
  // State selections.
  Eigen::MatrixXd position_map = Eigen::MatrixXd::Zero(3, nx_);  // p_k - p0 + J_p q0
  position_map.leftCols(nv_) = lin.jacobian.topRows<3>();
  const Eigen::Vector3d position_target =
      reference.position - lin.p0 + lin.jacobian.topRows<3>() * lin.q0;
  Eigen::MatrixXd posture_map = Eigen::MatrixXd::Zero(nv_, nx_);
  posture_map.leftCols(nv_).setIdentity();
  Eigen::MatrixXd velocity_map = Eigen::MatrixXd::Zero(nv_, nx_);
  velocity_map.rightCols(nv_).setIdentity();
  Eigen::MatrixXd ee_velocity_map = Eigen::MatrixXd::Zero(3, nx_);
  ee_velocity_map.rightCols(nv_) = lin.jacobian.topRows<3>();
  const Eigen::VectorXd zero_nv = Eigen::VectorXd::Zero(nv_);

  Eigen::MatrixXd next_rows;
  Eigen::VectorXd next_offset;
  for (int k = 1; k <= N; ++k) {
    // (16) state tracking.
    stateRows(k, position_map, &rows_buffer_, &offset_buffer_);
    addLeastSquares(rows_buffer_, offset_buffer_, position_target, w.state_position);
    stateRows(k, posture_map, &rows_buffer_, &offset_buffer_);
    addLeastSquares(rows_buffer_, offset_buffer_, reference.posture, w.state_posture);
    // (17) joint velocity jump qd_k - qd_{k-1}.
    stateRows(k, velocity_map, &next_rows, &next_offset);
    stateRows(k - 1, velocity_map, &rows_buffer_, &offset_buffer_);
    next_rows.leftCols(rows_buffer_.cols()) -= rows_buffer_;
    next_offset -= offset_buffer_;
    addLeastSquares(next_rows, next_offset, zero_nv, w.velocity_jump);
  }
  // (18) terminal point.
  stateRows(N, position_map, &rows_buffer_, &offset_buffer_);
  addLeastSquares(rows_buffer_, offset_buffer_, position_target, w.terminal_position);
  stateRows(N, ee_velocity_map, &rows_buffer_, &offset_buffer_);
  addLeastSquares(rows_buffer_, offset_buffer_, Eigen::Vector3d::Zero(), w.terminal_velocity);
  // (27) slack penalties.
  for (int offset : {distance_slack_offset_, com_slack_offset_}) {
    if (offset < 0) continue;
    for (int k = 0; k < N; ++k) {
      problem_.H(offset + k, offset + k) += w.slack_quadratic;
      problem_.g(offset + k) += w.slack_linear;
    }
  }
  problem_.H.triangularView<Eigen::StrictlyUpper>() = problem_.H.transpose();
}

void Governor::setRow(int row, const Eigen::Ref<const Eigen::RowVectorXd>& coefficients,
                      double lower, double upper) {
  problem_.C.row(row).setZero();
  problem_.C.row(row).head(coefficients.size()) = coefficients;
  problem_.l[row] = lower;
  problem_.u[row] = upper;
}

void Governor::buildConstraints() {
  const int N = horizon_;
  const Linearisation& lin = closed_loop_.linearisation();
  const double alpha = options_.position_gain;
  const Eigen::VectorXd q_low = position_min_.array() + options_.position_margin;
  const Eigen::VectorXd q_high = position_max_.array() - options_.position_margin;
  Eigen::MatrixXd cbf_map(nv_, nx_), velocity_map = Eigen::MatrixXd::Zero(nv_, nx_);
  cbf_map << alpha * Eigen::MatrixXd::Identity(nv_, nv_), Eigen::MatrixXd::Identity(nv_, nv_);
  velocity_map.rightCols(nv_).setIdentity();
  const Eigen::MatrixXd& kx = closed_loop_.accelerationStateMap();
  const Eigen::MatrixXd& ku = closed_loop_.accelerationInputMap();
  const Eigen::VectorXd& kc = closed_loop_.accelerationOffset();
  int row = 0;
  Eigen::MatrixXd acceleration_rows;
  Eigen::VectorXd acceleration_offset;
  for (int k = 0; k < N; ++k) {
    // (21), (22) on x_{k+1}.
    stateRows(k + 1, cbf_map, &rows_buffer_, &offset_buffer_);
    for (int j = 0; j < nv_; ++j, ++row) {
      setRow(row, rows_buffer_.row(j), alpha * q_low[j] - offset_buffer_[j],
             alpha * q_high[j] - offset_buffer_[j]);
    }
    stateRows(k + 1, velocity_map, &rows_buffer_, &offset_buffer_);
    for (int j = 0; j < nv_; ++j, ++row) {
      setRow(row, rows_buffer_.row(j), -velocity_max_[j] - offset_buffer_[j],
             velocity_max_[j] - offset_buffer_[j]);
    }
    // (23) qdd_k = K_x x_k + K_u u_k + k, and (24) tau_k = M0 qdd_k + h0.
    stateRows(k, kx, &rows_buffer_, &offset_buffer_);
    acceleration_rows.setZero(nv_, nu_ * (k + 1));
    acceleration_rows.leftCols(nu_ * k) = rows_buffer_;
    acceleration_rows.rightCols(nu_) = ku;
    acceleration_offset = offset_buffer_ + kc;
    for (int j = 0; j < nv_; ++j, ++row) {
      setRow(row, acceleration_rows.row(j), -acceleration_max_[j] - acceleration_offset[j],
             acceleration_max_[j] - acceleration_offset[j]);
    }
    const Eigen::MatrixXd torque_rows = lin.mass_matrix * acceleration_rows;
    const Eigen::VectorXd torque_offset = lin.mass_matrix * acceleration_offset + lin.bias;
    for (int j = 0; j < nv_; ++j, ++row) {
      setRow(row, torque_rows.row(j), -torque_max_[j] - torque_offset[j],
             torque_max_[j] - torque_offset[j]);
    }
  }

  // (25) + (27): d_dot + alpha_d (d - d_safe) + delta_k >= 0 per pair within influence, with
  // d ~ d0 + n^T J_pt (q - q0), d_dot = n^T J_pt qd (J_pt: Jacobian of the closest robot point).
  result_.num_distance_pairs = 0;
  result_.distance0 = kInf;
  linearised_distances_.clear();
  const double alpha_d = options_.distance_gain;
  Eigen::MatrixXd pair_map(1, nx_);
  int pair = 0;
  for (const FrameCapsule& capsule : capsules_) {
    const Eigen::Isometry3d pose = model::framePose(model_, closed_loop_.data(), capsule.frame);
    const collision::Capsule world{pose * capsule.a, pose * capsule.b, capsule.radius};
    bool have_jacobian = false;
    for (const SphereObstacle& obstacle : obstacles_) {
      const int first_row = row + pair * N;
      ++pair;
      const collision::DistanceResult d =
          collision::distance(world, obstacle.sphere, options_.distance_influence);
      if (d.within_influence) result_.distance0 = std::min(result_.distance0, d.distance);
      if (!d.within_influence) {
        for (int k = 0; k < N; ++k) {
          problem_.C.row(first_row + k).setZero();
          problem_.l[first_row + k] = -kInf;
          problem_.u[first_row + k] = kInf;
        }
        continue;
      }
      if (!have_jacobian) {
        model::frameJacobian(model_, closed_loop_.data(), capsule.frame, frame_jacobian_);
        have_jacobian = true;
      }
      const Eigen::Vector3d lever = d.robot_point - pose.translation();
      const Eigen::RowVectorXd gradient =
          d.normal.transpose() *
          (frame_jacobian_.topRows<3>() - skew(lever) * frame_jacobian_.bottomRows<3>());
      pair_map.leftCols(nv_) = alpha_d * gradient;
      pair_map.rightCols(nv_) = gradient;
      const double constant =
          alpha_d * (d.distance - options_.distance_safety - gradient.dot(lin.q0));
      for (int k = 0; k < N; ++k) {
        stateRows(k + 1, pair_map, &rows_buffer_, &offset_buffer_);
        setRow(first_row + k, rows_buffer_.row(0), -constant - offset_buffer_[0], kInf);
        problem_.C(first_row + k, distance_slack_offset_ + k) = 1.0;
      }
      ++result_.num_distance_pairs;
      linearised_distances_.push_back({gradient, d.distance});
    }
  }
  row += max_pairs_ * N;

  // CoM half-plane CBF: h = offset - safety - n^T c,  h_dot + alpha_c h + sigma_k >= 0.
  result_.com_margin0 = kInf;
  if (options_.com_enabled) {
    const double alpha_c = options_.com_gain;
    const Eigen::RowVectorXd gradient = -options_.com_normal.transpose() * lin.com_jacobian;
    const double h0 = options_.com_offset - options_.com_safety - options_.com_normal.dot(lin.com0);
    result_.com_margin0 = options_.com_offset - options_.com_normal.dot(lin.com0);
    Eigen::MatrixXd com_map(1, nx_);
    com_map.leftCols(nv_) = alpha_c * gradient;
    com_map.rightCols(nv_) = gradient;
    const double constant = alpha_c * (h0 - gradient.dot(lin.q0));
    for (int k = 0; k < N; ++k, ++row) {
      stateRows(k + 1, com_map, &rows_buffer_, &offset_buffer_);
      setRow(row, rows_buffer_.row(0), -constant - offset_buffer_[0], kInf);
      problem_.C(row, com_slack_offset_ + k) = 1.0;
    }
  }

  // Bounds: p* in the workspace, q* within the joint limits, slacks >= 0.
  for (int i = 0; i < N; ++i) {
    problem_.x_lower.segment<3>(nu_ * i) = options_.target_min;
    problem_.x_upper.segment<3>(nu_ * i) = options_.target_max;
    problem_.x_lower.segment(nu_ * i + 3, nv_) = q_low;
    problem_.x_upper.segment(nu_ * i + 3, nv_) = q_high;
  }
  problem_.x_lower.tail(problem_.numVariables() - num_inputs_total_).setZero();
  problem_.x_upper.tail(problem_.numVariables() - num_inputs_total_).setConstant(kInf);
}

const GovernorResult& Governor::solve(const Eigen::Ref<const Eigen::VectorXd>& q,
                                      const Eigen::Ref<const Eigen::VectorXd>& qd,
                                      const GovernorReference& reference) {
  const auto start = std::chrono::steady_clock::now();
  if (reference.posture.size() != nv_ || !reference.posture.allFinite() ||
      !reference.position.allFinite() || !reference.orientation.coeffs().allFinite()) {
    throw std::invalid_argument("governor: reference needs a finite position and " +
                                std::to_string(nv_) + " posture values");
  }
  closed_loop_.update(q, qd, reference.orientation, options_.dt);  // validates q, qd
  x0_.resize(nx_);
  x0_ << q, qd;
  condense(x0_);
  buildCosts(reference);
  buildConstraints();
  result_.build_time_us = elapsedUs(start);

  const auto solve_start = std::chrono::steady_clock::now();
  const qp::Result& solution = options_.warm_start && has_warm_start_
                                   ? solver_.solve(problem_, options_.solver, warm_start_)
                                   : solver_.solve(problem_, options_.solver);
  result_.solve_time_us = elapsedUs(solve_start);
  result_.status = solution.status;
  result_.message = solution.message;
  result_.iterations = solution.iterations;
  if (solution.status != qp::Status::kOptimal) {
    has_warm_start_ = false;
    return result_;
  }
  warm_start_ = solution.active_set;
  has_warm_start_ = true;
  const Eigen::VectorXd& x = solution.x;
  result_.position_target = x.head<3>();
  result_.posture_target = x.segment(3, nv_);
  result_.max_slack = 0.0;
  if (problem_.numVariables() > num_inputs_total_) {
    result_.max_slack = x.tail(problem_.numVariables() - num_inputs_total_).maxCoeff();
  }
  // Predicted states and the linearised margins along them.
  const Eigen::VectorXd states = free_ + gamma_ * x.head(num_inputs_total_);
  result_.predicted_states = Eigen::Map<const Eigen::MatrixXd>(states.data(), nx_, horizon_);
  result_.predicted_min_distance = kInf;
  result_.predicted_min_com_margin = kInf;
  const Linearisation& lin = closed_loop_.linearisation();
  for (int k = 0; k < horizon_; ++k) {
    const Eigen::VectorXd qk = result_.predicted_states.col(k).head(nv_);
    for (const LinearisedDistance& pair : linearised_distances_) {
      result_.predicted_min_distance =
          std::min(result_.predicted_min_distance, pair.distance0 + pair.gradient.dot(qk - lin.q0));
    }
    if (options_.com_enabled) {
      result_.predicted_min_com_margin =
          std::min(result_.predicted_min_com_margin,
                   options_.com_offset -
                       options_.com_normal.dot(lin.com0 + lin.com_jacobian * (qk - lin.q0)));
    }
  }
  result_.build_time_us = elapsedUs(start) - result_.solve_time_us;
  return result_;
}

}  // namespace jolt::mpc
