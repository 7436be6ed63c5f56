#include "jolt/control/validation.h"

#include <Eigen/LU>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace jolt::control {

void requireFiniteVector(const Eigen::Ref<const Eigen::VectorXd>& vector, int expected_size,
                         const char* what) {
  if (vector.size() != expected_size) {
    std::ostringstream message;
    message << what << ": expected size " << expected_size << ", got " << vector.size();
    throw std::invalid_argument(message.str());
  }
  for (int i = 0; i < vector.size(); ++i) {
    if (!std::isfinite(vector[i])) {
      std::ostringstream message;
      message << what << "[" << i << "] is not finite: " << vector[i];
      throw std::invalid_argument(message.str());
    }
  }
}

void requirePositiveVector(const Eigen::Ref<const Eigen::VectorXd>& vector, int expected_size,
                           const std::string& what) {
  requireFiniteVector(vector, expected_size, what.c_str());
  for (int i = 0; i < vector.size(); ++i) {
    if (!(vector[i] > 0.0)) {
      throw std::invalid_argument(what + "[" + std::to_string(i) + "] must be > 0, got " +
                                  std::to_string(vector[i]));
    }
  }
}

// |R^T R - I| and |det R - 1| a rotation may have: rotations from configs and messages are
// normalised quaternions (errors ~1e-15), so 1e-6 only rejects what is not a rotation.
constexpr double kRotationTolerance = 1e-6;

void requireRotation(const Eigen::Matrix3d& rotation, const std::string& what) {
  const double orthogonality =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!rotation.allFinite() || !(orthogonality < kRotationTolerance) ||
      !(std::abs(rotation.determinant() - 1.0) < kRotationTolerance)) {
    std::ostringstream message;
    message << what << ": not a rotation (|R^T R - I| = " << orthogonality
            << ", det = " << rotation.determinant() << ")";
    throw std::invalid_argument(message.str());
  }
}

}  // namespace jolt::control
