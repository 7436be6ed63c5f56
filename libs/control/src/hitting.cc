#include "jolt/control/hitting.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

namespace jolt::control::hitting {
namespace {

void requireFinite(const Eigen::Vector3d& v, const char* what) {
  if (!v.allFinite()) throw std::invalid_argument(std::string(what) + " is not finite");
}

void requirePositive(double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string(what) + " must be > 0, got " + std::to_string(value));
  }
}

void requireNonNegative(double value, const char* what) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string(what) + " must be >= 0, got " + std::to_string(value));
  }
}

void requireRestitution(double restitution) {
  if (!(restitution >= 0.0 && restitution <= 1.0)) {
    throw std::invalid_argument("restitution must be in [0, 1], got " +
                                std::to_string(restitution));
  }
}

// Spatial motion cross product in jolt's [linear at origin; angular] convention:
// [v1; w1] x [v2; w2] = [w1 x v2 + v1 x w2; w1 x w2].
using Vector6d = Eigen::Matrix<double, 6, 1>;
Vector6d motionCross(const Vector6d& a, const Vector6d& b) {
  Vector6d out;
  out.head<3>() = a.tail<3>().cross(b.head<3>()) + a.head<3>().cross(b.tail<3>());
  out.tail<3>() = a.tail<3>().cross(b.tail<3>());
  return out;
}

// Velocity of the point p for the spatial motion m.
Eigen::Vector3d pointVelocity(const Vector6d& m, const Eigen::Vector3d& p) {
  return m.head<3>() + m.tail<3>().cross(p);
}

Vector6d motionAxis(const model::Data::Body& body) {
  Vector6d s;
  s << body.s_linear, body.s_angular;
  return s;
}

}  // namespace

Eigen::Matrix3d HittingLine::frame() const {
  Eigen::Matrix3d axes;
  axes.col(0) = direction;
  axes.col(2) = Eigen::Vector3d::UnitZ();
  axes.col(1) = axes.col(2).cross(axes.col(0));
  return axes;
}

Eigen::Vector3d HittingLine::project(const Eigen::Vector3d& x) const {
  return origin + (x - origin).dot(direction) * direction;
}

HittingLine hittingLine(const Eigen::Vector3d& object_centre, const Eigen::Vector3d& goal,
                        double height) {
  requireFinite(object_centre, "object centre");
  requireFinite(goal, "goal");
  if (!std::isfinite(height)) throw std::invalid_argument("line height is not finite");
  Eigen::Vector3d towards = goal - object_centre;
  towards.z() = 0.0;
  const double distance = towards.norm();
  if (!(distance >= kMinGoalDistance)) {
    throw std::invalid_argument("goal within " + std::to_string(kMinGoalDistance) +
                                " m of the object centre (horizontally): no hitting direction");
  }
  HittingLine line;
  line.origin = object_centre + Eigen::Vector3d(0.0, 0.0, height);
  line.direction = towards / distance;
  line.goal_distance = distance;
  return line;
}

double blending(double distance, double sigma) { return std::exp(-distance / (sigma * sigma)); }

Eigen::Vector3d hittingVelocity(const HittingLine& line, const HittingDs& ds,
                                const Eigen::Vector3d& x) {
  const Eigen::Vector3d r = x - line.project(x);
  const double alpha = blending(r.norm(), ds.sigma);
  const Eigen::Vector3d f = alpha * ds.speed * line.direction + (1.0 - alpha) * (ds.gain * r);
  if (!ds.constant_speed) return f;
  const double norm = f.norm();
  return norm > kMinDsSpeed ? Eigen::Vector3d(ds.speed * f / norm) : f;
}

Eigen::Matrix3d hittingVelocityJacobian(const HittingLine& line, const HittingDs& ds,
                                        const Eigen::Vector3d& x) {
  const Eigen::Vector3d r = x - line.project(x);
  const double d = r.norm();
  const double alpha = blending(d, ds.sigma);
  const Eigen::Matrix3d projector =
      Eigen::Matrix3d::Identity() - line.direction * line.direction.transpose();
  Eigen::Matrix3d jacobian = (1.0 - alpha) * ds.gain * projector;
  // d alpha / dx = -(alpha / sigma^2) r^T / d (r is in the projector's range); the cusp at
  // d = 0 has no derivative: take 0 there.
  constexpr double kCusp = 1e-12;  // [m]
  if (d > kCusp) {
    const Eigen::RowVector3d dalpha = -(alpha / (ds.sigma * ds.sigma)) * r.transpose() / d;
    jacobian += (ds.speed * line.direction - ds.gain * r) * dalpha;
  }
  if (!ds.constant_speed) return jacobian;
  const Eigen::Vector3d f = alpha * ds.speed * line.direction + (1.0 - alpha) * (ds.gain * r);
  const double norm = f.norm();
  if (!(norm > kMinDsSpeed)) return jacobian;
  const Eigen::Vector3d unit = f / norm;
  return (ds.speed / norm) * (Eigen::Matrix3d::Identity() - unit * unit.transpose()) * jacobian;
}

double boxSpeedAfterImpact(double robot_speed, double lambda_h, double mass, double restitution) {
  requireNonNegative(robot_speed, "robot speed");
  requirePositive(lambda_h, "directional inertia");
  requirePositive(mass, "box mass");
  requireRestitution(restitution);
  return (1.0 + restitution) * lambda_h / (lambda_h + mass) * robot_speed;
}

double robotSpeedAfterImpact(double robot_speed, double lambda_h, double mass, double restitution) {
  requireNonNegative(robot_speed, "robot speed");
  requirePositive(lambda_h, "directional inertia");
  requirePositive(mass, "box mass");
  requireRestitution(restitution);
  return (lambda_h - restitution * mass) / (lambda_h + mass) * robot_speed;
}

double preImpactSpeed(double box_speed, double lambda_h, double mass, double restitution) {
  requireNonNegative(box_speed, "box speed");
  requirePositive(lambda_h, "directional inertia");
  requirePositive(mass, "box mass");
  requireRestitution(restitution);
  return box_speed * (lambda_h + mass) / ((1.0 + restitution) * lambda_h);
}

double launchSpeed(double distance, double friction, double gravity) {
  requireNonNegative(distance, "slide distance");
  requirePositive(friction, "friction coefficient");
  requirePositive(gravity, "gravity");
  return std::sqrt(2.0 * friction * gravity * distance);
}

double slideDistance(double box_speed, double friction, double gravity) {
  requireNonNegative(box_speed, "box speed");
  requirePositive(friction, "friction coefficient");
  requirePositive(gravity, "gravity");
  return box_speed * box_speed / (2.0 * friction * gravity);
}

namespace {
Eigen::LLT<Eigen::Matrix3d> positiveDefinite(const Eigen::Matrix3d& m, const char* what) {
  Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (m + m.transpose()));
  if (!m.allFinite() || llt.info() != Eigen::Success) {
    throw std::invalid_argument(std::string(what) + " is not symmetric positive definite");
  }
  return llt;
}
double logDet(const Eigen::LLT<Eigen::Matrix3d>& llt) {
  return 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
}
}  // namespace

double steinDivergence(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const auto la = positiveDefinite(a, "Stein divergence: A");
  const auto lb = positiveDefinite(b, "Stein divergence: B");
  const auto mean = positiveDefinite(0.5 * (a + b), "Stein divergence: (A + B) / 2");
  return logDet(mean) - 0.5 * (logDet(la) + logDet(lb));
}

Eigen::Matrix3d steinDivergenceGradient(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const auto la = positiveDefinite(a, "Stein divergence: A");
  positiveDefinite(b, "Stein divergence: B");
  const auto sum = positiveDefinite(a + b, "Stein divergence: A + B");
  const Eigen::Matrix3d gradient =
      sum.solve(Eigen::Matrix3d::Identity()) - 0.5 * la.solve(Eigen::Matrix3d::Identity());
  return 0.5 * (gradient + gradient.transpose());
}

void nullSpaceProjector(const Eigen::Ref<const Eigen::MatrixXd>& jacobian,
                        Eigen::Ref<Eigen::MatrixXd> projector,
                        Eigen::Ref<Eigen::VectorXd> workspace) {
  const int rows = static_cast<int>(jacobian.rows());
  const int nv = static_cast<int>(jacobian.cols());
  if (rows > 6 || projector.rows() != nv || projector.cols() != nv || workspace.size() != nv) {
    throw std::invalid_argument(
        "nullSpaceProjector: J must have <= 6 rows, N be nv x nv and the "
        "workspace nv");
  }
  projector.setIdentity();
  if (rows == 0) return;
  model::MatrixUpTo6d gram = jacobian * jacobian.transpose();
  Eigen::SelfAdjointEigenSolver<model::MatrixUpTo6d> eigen(gram);
  const double largest = eigen.eigenvalues().maxCoeff();
  if (!(largest > 0.0)) return;  // J = 0: everything is null space
  const double threshold = kNullSpaceRankTolerance * kNullSpaceRankTolerance * largest;
  // J^+ J = sum_i (J^T v_i)(J^T v_i)^T / mu_i over the non-zero eigenpairs (mu_i, v_i) of J J^T.
  for (int i = 0; i < rows; ++i) {
    const double mu = eigen.eigenvalues()[i];
    if (!(mu > threshold)) continue;
    workspace.noalias() = jacobian.transpose() * eigen.eigenvectors().col(i);
    projector.noalias() -= workspace * (workspace.transpose() / mu);
  }
}

InertiaShaping::InertiaShaping(const model::Model& model, int frame, const Eigen::Vector3d& offset)
    : model_(model),
      frame_(frame),
      offset_(offset),
      frame_jacobian_(6, model.nv()),
      jacobian_(3, model.nv()),
      minv_jt_(model.nv(), 3),
      velocity_(6, model.nv()),
      momentum_(6, model.nv()),
      w_(model.nv()) {
  if (frame < 0 || frame >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("InertiaShaping: frame index out of range: " +
                                std::to_string(frame));
  }
  body_ = model.frames()[frame].body;
  if (body_ < 0) {
    throw std::invalid_argument("InertiaShaping: frame '" + model.frames()[frame].name +
                                "' is fixed to the base (no inertia to shape)");
  }
  if (!offset.allFinite()) throw std::invalid_argument("InertiaShaping: offset is not finite");
}

void InertiaShaping::update(const model::Data& data) {
  if (!(data.computed & model::Data::kFactor) || !(data.computed & model::Data::kMassMatrix)) {
    throw std::logic_error("InertiaShaping::update needs model::update() (M and its factor)");
  }
  data_ = &data;
  model::frameJacobian(model_, data, frame_, frame_jacobian_);
  const Eigen::Isometry3d pose = model::framePose(model_, data, frame_);
  arm_ = pose.linear() * offset_;
  const Eigen::Vector3d& arm = arm_;
  point_ = pose.translation() + arm;
  // Linear velocity of p: v_o + w x arm = J_v qd - arm x (J_w qd).
  for (int j = 0; j < model_.nv(); ++j) {
    jacobian_.col(j) =
        frame_jacobian_.col(j).head<3>() - arm.cross(frame_jacobian_.col(j).tail<3>());
  }
  minv_jt_ = jacobian_.transpose();
  model::solveM(model_, data, minv_jt_);
  const Eigen::Matrix3d inverse = jacobian_ * minv_jt_;
  Eigen::LDLT<Eigen::Matrix3d> ldlt(inverse);
  const Eigen::Vector3d pivots = ldlt.vectorD().cwiseAbs();
  if (!(pivots.minCoeff() > model::kTaskRankTolerance * pivots.maxCoeff())) {
    throw std::runtime_error(
        "InertiaShaping: J M^-1 J^T rank deficient (translational "
        "singularity)");
  }
  inertia_ = ldlt.solve(Eigen::Matrix3d::Identity());
  inertia_ = 0.5 * (inertia_ + inertia_.transpose());
}

double InertiaShaping::directionalInertia(const Eigen::Vector3d& direction) const {
  const Eigen::Vector3d h = direction.normalized();
  return h.dot(inertia_ * h);
}

void InertiaShaping::addInverseInertiaDerivative(const Eigen::Vector3d& u, double scale,
                                                 Eigen::Ref<Eigen::VectorXd> gradient) {
  const model::Data& data = *data_;
  const int nv = model_.nv();
  w_.noalias() = minv_jt_ * u;
  // Spatial velocities of every body for joint velocities w (root to leaves) and their momenta.
  for (int i = 0; i < nv; ++i) {
    const model::Data::Body& body = data.bodies[i];
    const int parent = model_.parent(i);
    velocity_.col(i) = motionAxis(body) * w_[i];
    if (parent >= 0) velocity_.col(i) += velocity_.col(parent);
    const Eigen::Vector3d v = velocity_.col(i).head<3>(), omega = velocity_.col(i).tail<3>();
    momentum_.col(i).head<3>() = body.mass * v - body.first_moment.cross(omega);
    momentum_.col(i).tail<3>() = body.inertia_origin * omega + body.first_moment.cross(v);
  }
  // Subtree momenta (leaves to root: parent(i) < i).
  for (int i = nv - 1; i >= 0; --i) {
    const int parent = model_.parent(i);
    if (parent >= 0) momentum_.col(parent) += momentum_.col(i);
  }
  const Vector6d velocity_e = velocity_.col(body_);
  const Eigen::Vector3d omega_e = velocity_e.tail<3>();
  // Which joints move the contact body (its ancestors and itself).
  for (int k = 0; k < nv; ++k) {
    const Vector6d axis = motionAxis(data.bodies[k]);
    const Vector6d velocity_k = velocity_.col(k);
    // w^T (dM/dq_k) w = 2 (V_k x S_k) . H_k
    const Vector6d moved = motionCross(velocity_k, axis);
    const double mass_term = 2.0 * moved.dot(momentum_.col(k));
    double jacobian_term = 0.0;
    bool ancestor = false;
    for (int j = body_; j >= 0; j = model_.parent(j)) {
      if (j == k) {
        ancestor = true;
        break;
      }
    }
    if (ancestor) {
      // (dJ/dq_k) w = [S_k x (V_e - V_k)] at p + omega_e x J_k
      const Eigen::Vector3d djw =
          pointVelocity(motionCross(axis, velocity_e - velocity_k), point_) +
          omega_e.cross(jacobian_.col(k));
      jacobian_term = 2.0 * u.dot(djw);
    }
    gradient[k] += scale * (jacobian_term - mass_term);
  }
}

double InertiaShaping::directionalInertiaGradient(const Eigen::Vector3d& direction,
                                                  Eigen::Ref<Eigen::VectorXd> gradient) {
  if (!data_) throw std::logic_error("InertiaShaping: update() first");
  if (gradient.size() != model_.nv()) {
    throw std::invalid_argument("directionalInertiaGradient: gradient must have nv entries");
  }
  const Eigen::Vector3d h = direction.normalized();
  const Eigen::Vector3d u = inertia_ * h;
  gradient.setZero();
  // d lambda_h = -u^T d(Lambda^-1) u.
  addInverseInertiaDerivative(u, -1.0, gradient);
  return h.dot(u);
}

double InertiaShaping::steinGradient(const Eigen::Matrix3d& target,
                                     Eigen::Ref<Eigen::VectorXd> gradient) {
  if (!data_) throw std::logic_error("InertiaShaping: update() first");
  if (gradient.size() != model_.nv()) {
    throw std::invalid_argument("steinGradient: gradient must have nv entries");
  }
  const double value = steinDivergence(inertia_, target);
  const Eigen::Matrix3d g = steinDivergenceGradient(inertia_, target);
  // dg = tr(G dLambda) = -tr(K dLambda^-1), K = Lambda G Lambda = sum_j s_j u_j u_j^T.
  const Eigen::Matrix3d k = inertia_ * g * inertia_;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(0.5 * (k + k.transpose()));
  gradient.setZero();
  for (int j = 0; j < 3; ++j) {
    addInverseInertiaDerivative(eigen.eigenvectors().col(j), -eigen.eigenvalues()[j], gradient);
  }
  return value;
}

}  // namespace jolt::control::hitting
