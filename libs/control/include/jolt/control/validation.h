// Argument checks at the control library's boundary: messages name the quantity and its value.
#pragma once

#include <Eigen/Core>
#include <string>

namespace jolt::control {

// Throws std::invalid_argument("<what>: expected size <n>, got <m>") or
// ("<what>[i] is not finite: <value>"). Shared by the controller's boundary checks.
void requireFiniteVector(const Eigen::Ref<const Eigen::VectorXd>& vector, int expected_size,
                         const char* what);
// Throws std::invalid_argument("<what>: not a rotation (...)") unless R is finite, orthonormal
// and right-handed to 1e-6.
void requireRotation(const Eigen::Matrix3d& rotation, const std::string& what);

}  // namespace jolt::control
