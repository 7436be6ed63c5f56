// The null-space torque stage of the whole-body cycle (seed 003 section 2.2.4: "the task torques
// are usually chosen using artificial potentials for obstacle avoidance, singularity avoidance
// (safety), manipulability maximization (performance)... safety tasks have always been a greater
// priority than performance ones"), on the upper body (the base takes velocity commands):
//
//   tau_ns = N_2 tau_safety + N_3 tau_performance            (null_space.h, W = I or M_qq)
//   level 1 (main):        the hands: J_1 = the 6-D frame Jacobians of `main_frames`
//   level 2 (safety):      tau_safety = -grad V_s,  V_s = V_limits + V_collision, J_2 = grad V_s^T
//   level 3 (performance): tau_performance = gain_w grad w  (Yoshikawa's w, manipulability_task.h)
//
// Potentials (each 0 outside its margin, so tau is continuous):
//   V_limits    = 1/2 k_q sum_j [max(0, rho_q - (q_j - q_min,j))^2 + max(0, rho_q - (q_max,j -
//   q_j))^2] V_collision = 1/2 k_d sum_pairs max(0, rho_d - d_p)^2 -grad V_collision = k_d sum_p
//   max(0, rho_d - d_p) (grad d_p),  grad d_p^T = n^T (J_pa - J_pb)
// with d_p the signed distance of capsule pair p (the robot profile's self_collision_pairs,
// self_collision_avoidance.h: its rows are grad d_p^T) and n from b to a: the torque pushes the
// pair apart. When no safety potential is active (grad V_s = 0), level 2 has no Jacobian to
// project out (a zero row is rank-deficient and would zero everything below): the performance
// torque is then projected in the null space of the main task alone.
//
// Units: k_q [Nm/rad], rho_q [rad]; k_d [N/m], rho_d [m]; gain_w [Nm/m^3] (w in m^3).
// Sign convention: torques in the driving sense (added to the command). Allocation: none in
// compute() after construction.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/kinds/manipulability_task.h"
#include "jolt/control/kinds/self_collision_avoidance.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/model/robot_profile.h"
#include "jolt/wholebody/null_space.h"

namespace jolt::wholebody {

struct JointLimitPotentialConfig {
  double gain = 0.0;                             // k_q [Nm/rad]; 0 = off
  double margin = kDefaultMargin;                // rho_q [rad]
  static constexpr double kDefaultMargin = 0.1;  // [rad]
  static constexpr double kMaxGain = 1e5, kMaxMargin = 3.0;
  void Serialize(config::Archive* a) {
    a->Visit("gain", &gain, config::Range(0.0, kMaxGain));
    a->Visit("margin", &margin, config::Range(0.0, kMaxMargin));
  }
};

struct CollisionPotentialConfig {
  double gain = 0.0;                              // k_d [N/m]; 0 = off
  double margin = kDefaultMargin;                 // rho_d [m]
  static constexpr double kDefaultMargin = 0.05;  // [m]
  static constexpr double kMaxGain = 1e6, kMaxMargin = 1.0;
  void Serialize(config::Archive* a) {
    a->Visit("gain", &gain, config::Range(0.0, kMaxGain));
    a->Visit("margin", &margin, config::Range(0.0, kMaxMargin));
  }
};

struct ManipulabilityPotentialConfig {
  double gain = 0.0;  // gain_w [Nm/m^3]; 0 = off
  std::string frame;
  std::string rows = "position";
  std::vector<std::string> joints;  // default: the upper body
  static constexpr double kMaxGain = 1e6;
  void Serialize(config::Archive* a) {
    a->Visit("gain", &gain, config::Range(0.0, kMaxGain));
    a->Visit("frame", &frame);
    a->Visit("rows", &rows, config::OneOf({"position", "pose"}));
    a->Visit("joints", &joints);
  }
};

// YAML controller.whole_body.null_space (absent or no main_frames: the stage is off).
struct NullSpacePotentialsConfig {
  std::vector<std::string> main_frames;
  NullSpaceMetric metric = NullSpaceMetric::kDynamic;
  JointLimitPotentialConfig joint_limits;
  CollisionPotentialConfig collision;
  ManipulabilityPotentialConfig manipulability;

  bool enabled() const { return !main_frames.empty(); }
  void Serialize(config::Archive* a) {
    a->Visit("main_frames", &main_frames);
    a->VisitChoice("metric", &metric,
                   {{"static", NullSpaceMetric::kStatic}, {"dynamic", NullSpaceMetric::kDynamic}});
    a->Visit("joint_limits", &joint_limits);
    a->Visit("collision", &collision);
    a->Visit("manipulability", &manipulability);
  }
};

class NullSpacePotentials {
 public:
  // `upper_joints`: the model joints the stage acts on (the upper body); `robot`: the profile
  // whose capsules, fixed_capsules and self_collision_pairs the collision potential uses
  // (required when collision.gain > 0). Throws std::invalid_argument naming the key
  // (main_frames[1], manipulability.frame, collision: no pairs, ...).
  NullSpacePotentials(const model::Model& model, std::vector<int> upper_joints,
                      const NullSpacePotentialsConfig& config, const model::RobotProfile* robot);
  ~NullSpacePotentials();

  // The projected torques at the measured state (n, 0 off the upper body).
  const Eigen::VectorXd& compute(const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Eigen::VectorXd>& qd);

  // Of the last compute(), n-vectors: -grad V_s, gain_w grad w (unprojected), and the sum.
  const Eigen::VectorXd& safetyTorque() const { return safety_; }
  const Eigen::VectorXd& performanceTorque() const { return performance_; }
  const Eigen::VectorXd& torque() const { return torque_; }
  bool safetyActive() const { return safety_active_; }
  // V_s = V_limits + V_collision at the last compute() [J].
  double safetyPotential() const { return safety_potential_; }
  double manipulability() const { return manipulability_; }
  // The last state's data (kinematics, M at q) and the main task's Jacobian (rows x upper body).
  const model::Data& data() const { return data_; }
  const Eigen::MatrixXd& mainJacobian() const { return main_jacobian_; }
  const std::vector<int>& upperJoints() const { return upper_joints_; }
  const NullSpaceHierarchy& hierarchy() const {
    return safety_active_ ? with_safety_ : without_safety_;
  }

 private:
  void jointLimitTorque(const Eigen::Ref<const Eigen::VectorXd>& q);
  void collisionTorque();
  void gatherUpper(const Eigen::VectorXd& full, Eigen::VectorXd* upper) const;

  const model::Model* model_;
  std::vector<int> upper_joints_;
  NullSpacePotentialsConfig config_;
  std::vector<int> main_frames_;
  std::unique_ptr<control::SelfCollisionAvoidance> collision_;
  std::unique_ptr<control::ManipulabilityTask> manipulability_task_;
  model::Data data_;
  control::ControlContext context_;
  Eigen::VectorXd q_min_, q_max_;
  model::Matrix6Xd frame_jacobian_;
  Eigen::MatrixXd main_jacobian_, upper_mass_, collision_rows_, potential_row_;
  Eigen::VectorXd collision_lower_, collision_upper_;
  control::BoundSet collision_bounds_;
  NullSpaceHierarchy with_safety_, without_safety_;
  Eigen::VectorXd safety_, performance_, torque_, gradient_;
  std::vector<Eigen::VectorXd> torques_with_, torques_without_;  // per level, upper body
  Eigen::VectorXd combined_;
  bool safety_active_ = false;
  double safety_potential_ = 0.0;
  double manipulability_ = 0.0;
};

}  // namespace jolt::wholebody
