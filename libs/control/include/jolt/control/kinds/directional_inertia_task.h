// Kind `directional_inertia`: the first two null-space options of seed 000 §6 as a joint task
// in the null space of the contact point's translational Jacobian J (3 x nv, the rows of the
// hitting_ds task), N = I - J^+ J (hitting::nullSpaceProjector):
//   u = clamp(N [b1 (q_m - q) + b2 s(q)], max_joint_speed)     reference null-space velocity
//   maximise:  s = grad_q lambda_h                              (seed: maximise lambda_h)
//   track:     s = -grad_q lambda_h (lambda_h - lambda*)        (seed: hold lambda*)
//   minimise:  s = -grad_q lambda_h                             (issue 21: before an impact
//              along the surface normal h = n the sticking impulse n^T I = (1 + e) lambda_h
//              |v_n| shrinks with lambda_h, so the impact rows admit a higher contact speed;
//              docs/impact.md "Effective-mass posture")
// tracked at acceleration level, N qdd ~ desired = Kd (u - N qd) (Ndot qd neglected: N varies
// slowly against Kd). In the weighted QP the hitting task's larger weight keeps the priority of
// the seed's velocity-level law. lambda_h = h^T Lambda_t h along the horizontal direction h from
// the object's centre towards the goal (latched when the phase begins, like hitting_ds), or
// `direction` of the config until a phase sets one. q_m: `posture` of the config, else the
// measured q when the phase begins. Errors: <name>.lambda_h_kg, <name>.lambda_error_kg
// (lambda_h - lambda*; 0 in maximise mode).
//
// YAML: {type: directional_inertia, frame, offset, object,
//        mode: maximise|track|minimise, lambda_star (kg), beta1 (1/s), beta2, posture [nv],
//        direction [3], damping (1/s),
//        max_joint_speed (rad/s), weight (1 or nv; default 0)}
// Phase setting: target [gx, gy, gz] (the goal: h from the object's centre towards it).
#pragma once

#include <optional>
#include <string>

#include "jolt/config/archive.h"
#include "jolt/control/hitting.h"
#include "jolt/control/task.h"

namespace jolt::control {

enum class InertiaMode { kMaximise, kTrack, kMinimise };

struct DirectionalInertiaTaskConfig {
  static constexpr double kDefaultDamping = 10.0;       // [1/s]
  static constexpr double kDefaultMaxJointSpeed = 0.5;  // [rad/s]
  std::string frame;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::string object;
  InertiaMode mode = InertiaMode::kMaximise;
  double lambda_star = 2.0;  // [kg]
  double beta1 = 0.0;        // [1/s] towards q_m
  double beta2 = 1.0;        // [rad/s per kg] (maximise), [rad/s per kg^2] (track)
  std::optional<Eigen::VectorXd> posture;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
  double damping = kDefaultDamping;
  double max_joint_speed = kDefaultMaxJointSpeed;
  std::optional<Eigen::VectorXd> weight;

  void Serialize(config::Archive* a) {
    a->Visit("frame", &frame, config::Required().nonEmpty());
    a->Visit("offset", &offset);
    a->Visit("object", &object, config::NonEmpty());
    a->VisitChoice("mode", &mode,
                   {{"maximise", InertiaMode::kMaximise},
                    {"track", InertiaMode::kTrack},
                    {"minimise", InertiaMode::kMinimise}});
    a->Visit("lambda_star", &lambda_star, config::Range(1e-3, 1e3));
    a->Visit("beta1", &beta1, config::Range(0.0, 1e3));
    a->Visit("beta2", &beta2, config::Range(0.0, 1e3));
    a->Visit("posture", &posture, config::FieldSpec{}.sized(config::Dim::kJoints));
    a->Visit("direction", &direction, config::Unit());
    a->Visit("damping", &damping, config::NonNegative());
    a->Visit("max_joint_speed", &max_joint_speed, config::Range(0.0, 10.0));
    a->Visit("weight", &weight, config::PerJoint(config::NonNegative()));
  }
};

class DirectionalInertiaTask : public Task {
 public:
  static constexpr const char* kType = "directional_inertia";

  DirectionalInertiaTask(std::string name, const model::Model& model, int frame,
                         const DirectionalInertiaTaskConfig& config);
  void setDirection(const Eigen::Vector3d& direction);  // normalised
  void setPosture(const Eigen::VectorXd& posture);      // q_m (nv)
  const Eigen::Vector3d& direction() const { return direction_; }
  double directionalInertia() const { return lambda_h_; }

  int frame() const override { return frame_; }
  void update(const ControlContext& context) override;
  std::unique_ptr<TaskGoal> makeGoal(const PhaseTaskSetting& setting,
                                     const QpController& controller) const override;

 private:
  int frame_;
  DirectionalInertiaTaskConfig config_;
  hitting::InertiaShaping shaping_;
  Eigen::Vector3d direction_;
  Eigen::VectorXd posture_, gradient_, field_, workspace_;
  Eigen::MatrixXd projector_;
  bool has_posture_ = false;
  double lambda_h_ = 0.0;
};

}  // namespace jolt::control
