// Kind `hitting_ds`: the hitting dynamical system of seed 000 §6 (jolt/control/hitting.h) as a
// velocity task of a contact point p (a point fixed in `frame`, `offset` in frame coordinates):
//   J_p qdd + Jdot_p qd  ~  desired = (d f / dx) v + Kd (f(p) - v),   v = J_p qd,
// with f the hitting DS towards the line through the object's centre c and the goal g, and its
// speed v_h set every cycle from the momentum transfer at the measured directional inertia:
//   v_h = min(max_speed, (lambda_h + m) sqrt(2 mu g d) / ((1 + e) lambda_h)),
//   lambda_h = h^T Lambda_t(q) h,  d = |P_xy (g - c)|,
// (m, mu, e: the config's object mass, sliding friction and restitution, the values of the
// prediction: the report gives the error they cause). Before a line is set the task tracks
// v = 0. Errors reported: <name>.line_distance_m |p - x_v|, <name>.lambda_h_kg,
// <name>.speed_mps v_h, <name>.contact_speed_mps h^T v.
//
// YAML (controller.qp.tasks.<name>):
//   {type: hitting_ds, frame: F, offset: [3] (m), object: O (tracked object: the box centre),
//    height: line height above c (m, default 0), gain: a (A = -a I, 1/s), sigma (m^0.5),
//    constant_speed (default true), damping: Kd (1/s), weight (1 or 3; default 0),
//    object_mass (kg), friction, restitution, max_speed (m/s)}
// Phase setting: target [gx, gy, gz] (world goal); the line is latched from the object's pose
// when the phase begins (GoalContext::object_pose) and stays fixed for the phase.
#pragma once

#include <string>

#include "jolt/config/archive.h"
#include "jolt/control/hitting.h"
#include "jolt/control/task.h"

namespace jolt::control {

struct HittingDsTaskConfig {
  static constexpr double kDefaultDamping = 30.0;  // [1/s]
  static constexpr double kDefaultGain = 2.0;      // a [1/s], hitting_sim A = -2 I
  static constexpr double kDefaultSigma = 0.1;     // hitting_sim
  static constexpr double kDefaultMaxSpeed = 1.5;  // [m/s] below the Panda's 1.7 m/s
  static constexpr double kMaxSpeedLimit = 5.0;    // [m/s]
  static constexpr double kMaxMass = 100.0;        // [kg]
  std::string frame;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::string object;
  double height = 0.0;
  double gain = kDefaultGain;
  double sigma = kDefaultSigma;
  bool constant_speed = true;
  double damping = kDefaultDamping;
  Eigen::Vector3d weight = Eigen::Vector3d::Zero();
  double object_mass = 0.5;  // [kg]
  double friction = 0.1;
  double restitution = 0.2;
  double max_speed = kDefaultMaxSpeed;

  void Serialize(config::Archive* a) {
    a->Visit("frame", &frame, config::Required().nonEmpty());
    a->Visit("offset", &offset);
    a->Visit("object", &object, config::NonEmpty());
    a->Visit("height", &height, config::Range(-1.0, 1.0));
    a->Visit("gain", &gain, config::Range(1e-3, 1e3));
    a->Visit("sigma", &sigma, config::Range(1e-3, 10.0));
    a->Visit("constant_speed", &constant_speed);
    a->Visit("damping", &damping, config::NonNegative());
    a->Visit("weight", &weight, config::NonNegative().broadcast());
    a->Visit("object_mass", &object_mass, config::Range(1e-3, kMaxMass));
    a->Visit("friction", &friction, config::Range(1e-3, 2.0));
    a->Visit("restitution", &restitution, config::Range(0.0, 1.0));
    a->Visit("max_speed", &max_speed, config::Range(0.0, kMaxSpeedLimit));
  }
};

class HittingDsTask : public Task {
 public:
  static constexpr const char* kType = "hitting_ds";

  HittingDsTask(std::string name, const model::Model& model, int frame,
                const HittingDsTaskConfig& config);

  // The line through the object's centre towards the goal (hitting::hittingLine, + height).
  void setLine(const Eigen::Vector3d& object_centre, const Eigen::Vector3d& goal);
  void clearLine() { has_line_ = false; }
  bool hasLine() const { return has_line_; }
  const hitting::HittingLine& line() const { return line_; }
  const std::string& object() const { return object_; }
  // v_h of the last update [m/s] and lambda_h [kg].
  double speed() const { return ds_.speed; }
  double directionalInertia() const { return lambda_h_; }

  int frame() const override { return frame_; }
  void update(const ControlContext& context) override;
  std::unique_ptr<TaskGoal> makeGoal(const PhaseTaskSetting& setting,
                                     const QpController& controller) const override;
  void hold(const model::Model& model, const model::Data& data, const Eigen::VectorXd& q) override;

 private:
  int frame_;
  HittingDsTaskConfig config_;
  std::string object_;
  hitting::InertiaShaping shaping_;
  hitting::HittingLine line_;
  hitting::HittingDs ds_;
  bool has_line_ = false;
  double lambda_h_ = 0.0;
};

}  // namespace jolt::control
