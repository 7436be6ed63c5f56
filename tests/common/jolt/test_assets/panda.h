// Shared test fixtures: the Panda model from the generated assets, loaded once per test binary.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <string>

#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::test_assets {

// build/assets/panda.urdf (the jolt_assets target), as the controller loads it.
inline const model::Model& panda() {
  static const model::Model model =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/panda.urdf");
  return model;
}

// The Panda "ready" posture [rad], the scenes' initial configuration.
inline Eigen::VectorXd readyPosture() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

// Rigid-body Panda plant for controller tests without MuJoCo: semi-implicit Euler on the
// model's forward dynamics, starting at the ready posture at rest.
struct PandaPlant {
  Eigen::VectorXd q = readyPosture(), qd = Eigen::VectorXd::Zero(7), tau_applied;
  model::Data data{panda()};
  void step(const Eigen::VectorXd& tau, double dt) {
    model::update(panda(), data, q, qd);
    const Eigen::VectorXd qdd = data.mass_matrix.ldlt().solve(tau - data.bias);
    qd += dt * qdd;
    q += dt * qd;
    tau_applied = tau;
  }
};

}  // namespace jolt::test_assets
