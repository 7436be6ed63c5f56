// What tasks and constraints read each control cycle: the model evaluated at the measured state,
// the control period, the previous torque and the established contacts.
//
// Decision variable (seed 000 section 2, design "The QP controller"): x = [qdd; lambda], lambda
// the non-negative weights of the friction-cone generators of the established contacts, so the
// contact force of contact c is f_c = G_c lambda_c and the torque is affine in x:
//   tau = M qdd + h - sum_c Jc^T G_c lambda_c = M qdd + h - contact_torque_map lambda.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::control {

// A contact point the scenario may declare established (config `friction_cone.contacts`).
struct ContactPoint {
  std::string name;
  int frame = -1;                                     // model frame at the contact point
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, world, pushes on the robot
  double friction = 0.5;                              // Coulomb coefficient mu > 0
  double max_normal_force = 1e9;                      // [N]
};

// An established contact in this cycle: where its generator weights sit in x, its linear
// Jacobian, and the linearised friction cone (4 generators n +- mu t_i: the pyramid inscribed in
// the Coulomb cone, f_n = sum lambda, |f_t| <= mu f_n).
struct EstablishedContact {
  const ContactPoint* point = nullptr;
  int lambda_offset = 0;                   // first generator weight in lambda
  Eigen::Matrix<double, 3, 4> generators;  // G_c, columns in world coordinates
  model::Matrix3Xd jacobian;               // Jc, 3 x nv (linear rows of the frame Jacobian)
  Eigen::Vector3d jdot_qd = Eigen::Vector3d::Zero();
};

inline constexpr int kGeneratorsPerContact = 4;

// The linearised cone of `point` (columns n + mu t1, n - mu t1, n + mu t2, n - mu t2).
Eigen::Matrix<double, 3, 4> frictionConeGenerators(const Eigen::Vector3d& normal, double friction);

struct ControlContext {
  const model::Model* model = nullptr;
  const model::Data* data = nullptr;  // update()d at (q, qd): M, h, FK, factorisation
  double dt = 0.001;                  // control period [s] (the one-step-ahead horizon)
  double time = 0.0;                  // [s], from the state stamps
  // Torque commanded in the previous cycle (the torque-rate reference); valid when has_...
  Eigen::VectorXd tau_previous;
  bool has_tau_previous = false;
  std::vector<EstablishedContact> contacts;
  Eigen::MatrixXd contact_torque_map;  // nv x num_lambda: sum_c Jc^T G_c

  int nv() const { return model->nv(); }
  int numLambda() const { return static_cast<int>(contact_torque_map.cols()); }
  int numVariables() const { return nv() + numLambda(); }
  const Eigen::VectorXd& q() const { return data->q; }
  const Eigen::VectorXd& qd() const { return data->qd; }
};

}  // namespace jolt::control
