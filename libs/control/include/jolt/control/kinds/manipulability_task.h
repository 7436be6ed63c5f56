// Kind `manipulability`: climbs Yoshikawa's manipulability of a frame (issue 16; seed 003
// section 2.2.1, a performance task at the bottom of the hierarchy),
//   w(q) = sqrt(det(J_s J_s^T))                       [m^3 for both row sets]
// J_s: the frame's world-aligned Jacobian (model::frameJacobian), its position rows (rows:
// position, 3 x n) or all 6 (rows: pose), restricted to the columns of `joints` (default every
// joint; e.g. the arm's joints only on a mobile robot, where the base would otherwise make the
// hand trivially dexterous). w is invariant to a rotation of the whole robot (det(R A R^T) =
// det A), so base joints get a zero gradient when they are not in `joints`.
//
// Gradient (analytic; d det A = det A tr(A^-1 dA), A = J_s J_s^T):
//   dw/dq_i = w tr(A^-1 dJ_s/dq_i J_s^T) = w <K, dJ_s/dq_i>_F,   K = A^-1 J_s
// with the Jacobian's derivative column by column, for joints i, j on the frame's chain (a
// joint's ancestors have smaller indices: the model is topologically ordered), w_k = J_k^w
// (the joint's world axis for a revolute joint, 0 for a prismatic one):
//   i ancestor of j or i == j:  dJ_j/dq_i = [w_i x J_j^v;  w_i x J_j^w]
//   i descendant of j:          dJ_j/dq_i = [w_j x J_i^v;  0]
// and 0 for joints off the chain. Cost O(m n^2), m = 3 or 6.
//
// Task (1 row): J_w = grad w^T, so J_w qdd + (qd^T Hess(w) qd) = w_ddot, and
//   desired = gain |grad w|^2 - damping w_dot,          w_dot = grad w . qd
// a velocity-damped gradient ascent: once the row is met in steady state, the joint velocity
// along grad w is (gain / damping) grad w, the classical gradient-projection step
// qd = alpha grad w (Yoshikawa 1985) with alpha = gain / damping [rad^2 / (m^3 s)], realised at
// the acceleration level; at a maximum (grad w = 0) the task only damps w_dot. The drift
// qd^T Hess(w) qd is NOT computed (bias = 0): the ascent needs the direction of climb, not a
// tracked w(t), and the term only shifts the damped climb rate by O(|qd|^2 |Hess w|).
// Near a singularity of J_s (w < kMinManipulability) the gradient of sqrt(det) is unbounded:
// the row is set to 0 (J_w = 0, desired = 0) and the value reported as w.
// Units: gain [rad^2 / (m^3 s^2)], damping [1/s].
// Error reported: <name>.manipulability (w, m^3; larger is better).
// Allocation: none in update() (Jacobian, K and the m x m factorisation preallocated).
//
// YAML (controller.qp.tasks.<name>):
//   {type: manipulability, frame: F, rows: position | pose (default position),
//    joints: [names] (default all), gain: (default 10), damping: (default 10), weight: 1}
// Phase setting: a weight only.
#pragma once

#include <Eigen/Cholesky>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/task.h"

namespace jolt::control {

struct ManipulabilityTaskConfig {
  static constexpr double kDefaultGain = 10.0;     // [rad^2 / (m^3 s^2)]
  static constexpr double kDefaultDamping = 10.0;  // [1/s]
  std::string frame;
  std::string rows = "position";
  std::vector<std::string> joints;  // empty: every joint
  double gain = kDefaultGain;
  double damping = kDefaultDamping;
  double weight = 1.0;

  void Serialize(config::Archive* a) {
    a->Visit("frame", &frame, config::Required().nonEmpty());
    a->Visit("rows", &rows, config::OneOf({"position", "pose"}));
    a->Visit("joints", &joints);
    a->Visit("gain", &gain, config::NonNegative());
    a->Visit("damping", &damping, config::NonNegative());
    a->Visit("weight", &weight, config::NonNegative());
  }
};

class ManipulabilityTask : public Task {
 public:
  static constexpr const char* kType = "manipulability";
  static constexpr double kMinManipulability = 1e-9;  // [m^3] below: treated as singular

  // rows: 3 (position) or 6 (pose). columns: one flag per joint (empty: every joint).
  // std::invalid_argument for a bad frame, row count or column mask.
  ManipulabilityTask(std::string name, const model::Model& model, int frame, int rows,
                     std::vector<bool> columns = {});
  void setGains(double gain, double damping);
  int frame() const override { return frame_; }
  void update(const ControlContext& context) override;

  // w and grad w at a state (forward kinematics in `data`); the gradient is written into
  // `gradient` (size nv). Does not allocate once the task is built.
  double evaluate(const model::Model& model, const model::Data& data,
                  Eigen::Ref<Eigen::VectorXd> gradient);
  double value() const { return error_values_[0]; }  // w of the last update

 private:
  int frame_;
  int rows_;
  std::vector<int> chain_;  // the frame's joints, root first (ascending indices)
  Eigen::VectorXd column_mask_;
  double gain_ = ManipulabilityTaskConfig::kDefaultGain;
  double damping_ = ManipulabilityTaskConfig::kDefaultDamping;
  model::Matrix6Xd full_jacobian_;      // 6 x nv
  Eigen::MatrixXd selected_;            // rows x nv, J_s (masked columns zero)
  Eigen::MatrixXd k_;                   // rows x nv, A^-1 J_s
  Eigen::MatrixXd gram_;                // rows x rows, A
  Eigen::LLT<Eigen::MatrixXd> factor_;  // of A
  Eigen::VectorXd gradient_;            // nv
};

}  // namespace jolt::control
