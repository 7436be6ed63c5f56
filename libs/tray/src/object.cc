#include "jolt/tray/object.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace jolt::tray {
namespace {

// Rank test of W = G F^_c: its smallest singular value relative to the largest.
constexpr double kRankTolerance = 1e-9;

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

[[noreturn]] void Fail(const std::string& key, const std::string& value, const std::string& what) {
  throw std::invalid_argument("tray object: " + key + " = " + value + ": " + what);
}

std::string Text(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return out.str();
}

void Validate(const ObjectConfig& c) {
  if (!(c.mass > 0.0) || !std::isfinite(c.mass)) {
    Fail("mass", std::to_string(c.mass), "must be finite and > 0");
  }
  if (!(c.size.array() > 0.0).all() || !c.size.allFinite()) {
    Fail("size", Text(c.size), "must be finite and > 0");
  }
  if (!(c.inertia.array() > 0.0).all() || !c.inertia.allFinite()) {
    Fail("inertia", Text(c.inertia), "must be finite and > 0");
  }
  const Eigen::Vector3d& i = c.inertia;
  // A rigid body's principal moments satisfy I_a <= I_b + I_c for every permutation.
  if (i.x() > i.y() + i.z() || i.y() > i.x() + i.z() || i.z() > i.x() + i.y()) {
    Fail("inertia", Text(i), "violates the triangle inequality I_a <= I_b + I_c");
  }
  if (!(c.friction > 0.0) || !std::isfinite(c.friction)) {
    Fail("friction", std::to_string(c.friction), "must be finite and > 0");
  }
  if (c.cone_edges < kMinConeEdges || c.cone_edges > kMaxConeEdges) {
    Fail("cone_edges", std::to_string(c.cone_edges),
         "must be in [" + std::to_string(kMinConeEdges) + ", " + std::to_string(kMaxConeEdges) +
             "]");
  }
  if (!c.pose_in_tray.position.allFinite() || !c.pose_in_tray.orientation.coeffs().allFinite() ||
      !(c.pose_in_tray.orientation.norm() > config::Archive::kMinimumQuaternionNorm)) {
    Fail("pose_in_tray", Text(c.pose_in_tray.position),
         "must be finite with a non-zero quaternion");
  }
}

}  // namespace

TrayObject::TrayObject(const ObjectConfig& config) : config_(config) {
  Validate(config_);
  config_.pose_in_tray.orientation.normalize();
  pose_in_tray_ = config_.pose_in_tray.isometry();

  const double m = config_.mass;
  mass_matrix_.setZero();
  mass_matrix_.topLeftCorner<3, 3>() = m * Eigen::Matrix3d::Identity();
  mass_matrix_.bottomRightCorner<3, 3>() = config_.inertia.asDiagonal();

  // Bottom vertices, counter-clockwise seen from +z_O: (-,-), (+,-), (+,+), (-,+).
  const Eigen::Vector3d half = config_.size / 2.0;
  constexpr double kSigns[kNumContacts][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (int i = 0; i < kNumContacts; ++i) {
    contacts_.col(i) << kSigns[i][0] * half.x(), kSigns[i][1] * half.y(), -half.z();
  }

  // Edges on the cone boundary (inscribed pyramid), unit length.
  const int k = numEdges();
  const double mu = config_.friction;
  const double norm = std::sqrt(1.0 + mu * mu);
  edges_.resize(3, k);
  for (int j = 0; j < k; ++j) {
    const double theta = 2.0 * M_PI * j / k;
    edges_.col(j) << mu * std::cos(theta) / norm, mu * std::sin(theta) / norm, 1.0 / norm;
  }
  edge_matrix_.setZero(3 * kNumContacts, numLambda());
  for (int i = 0; i < kNumContacts; ++i) edge_matrix_.block(3 * i, k * i, 3, k) = edges_;

  for (int i = 0; i < kNumContacts; ++i) {
    grasp_.block<3, 3>(0, 3 * i).setIdentity();
    grasp_.block<3, 3>(3, 3 * i) = Skew(contacts_.col(i));
  }
  wrench_ = grasp_ * edge_matrix_;

  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(wrench_, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  if (!(sigma[5] > kRankTolerance * sigma[0])) {
    Fail("cone_edges", std::to_string(k), "the contact wrench map G F^_c has rank < 6");
  }
  pinv_ = svd.matrixV() * sigma.cwiseInverse().asDiagonal() * svd.matrixU().transpose();

  // min 1/2 |Lambda|^2 s.t. W Lambda = F_o, Lambda >= 0.
  problem_.resize(numLambda(), 6, 0, true);
  problem_.H.setIdentity();
  problem_.g.setZero();
  problem_.A_eq = wrench_;
  problem_.x_lower.setZero();
  solver_.resize(numLambda(), 6, 0);
}

Vector6d TrayObject::objectBias(const Vector6d& twist, const Eigen::Matrix3d& rotation,
                                const Eigen::Vector3d& gravity) const {
  const Eigen::Vector3d v = twist.head<3>();
  const Eigen::Vector3d w = twist.tail<3>();
  const double m = config_.mass;
  Vector6d bias;
  bias.head<3>() = m * w.cross(v) - m * rotation.transpose() * gravity;
  bias.tail<3>() = w.cross(config_.inertia.asDiagonal() * w);
  return bias;
}

void TrayObject::contactForces(const Eigen::Ref<const Eigen::VectorXd>& lambda,
                               Eigen::Ref<Eigen::VectorXd> forces) const {
  if (lambda.size() != numLambda() || forces.size() != 3 * kNumContacts) {
    throw std::invalid_argument("tray object: contactForces: lambda has " +
                                std::to_string(lambda.size()) + " entries (expected " +
                                std::to_string(numLambda()) + "), forces " +
                                std::to_string(forces.size()) + " (expected 12)");
  }
  forces.noalias() = edge_matrix_ * lambda;
}

void TrayObject::leastNormLambda(const Vector6d& wrench, Eigen::Ref<Eigen::VectorXd> lambda) const {
  if (lambda.size() != numLambda()) {
    throw std::invalid_argument("tray object: leastNormLambda: lambda has " +
                                std::to_string(lambda.size()) + " entries, expected " +
                                std::to_string(numLambda()));
  }
  lambda.noalias() = pinv_ * wrench;
}

bool TrayObject::nonnegativeLambda(const Vector6d& wrench, Eigen::Ref<Eigen::VectorXd> lambda) {
  if (lambda.size() != numLambda()) {
    throw std::invalid_argument("tray object: nonnegativeLambda: lambda has " +
                                std::to_string(lambda.size()) + " entries, expected " +
                                std::to_string(numLambda()));
  }
  if (!wrench.allFinite()) {
    throw std::invalid_argument("tray object: nonnegativeLambda: non-finite wrench");
  }
  problem_.b_eq = wrench;
  const qp::Result& result = solver_.solve(problem_);
  if (result.status != qp::Status::kOptimal) return false;
  lambda = result.x;
  return true;
}

bool TrayObject::insideFrictionCone(const Eigen::Vector3d& force, double tolerance) const {
  return force.head<2>().norm() <= config_.friction * force.z() + tolerance;
}

}  // namespace jolt::tray
